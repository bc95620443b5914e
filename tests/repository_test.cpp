// The repository stands alone: no file in it may point to a file outside it (issue 10). The math
// of the method is in src/problem/README.md, the published robot figures in robots/README.md; a
// reference to the notes the project started from would be a dangling link in any other checkout.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

// Written in pieces so that this file does not contain what it looks for.
const std::vector<std::string>& forbidden() {
  static const std::vector<std::string> list = {std::string("../") + "shared", std::string("/work/") + "shared",
                                                std::string("PROBLEM") + ".md", std::string("IPOPT") + ".md"};
  return list;
}

/// The repository's files, relative to its root: those git tracks plus the untracked ones it does
/// not ignore (a new file is checked before its first commit); without git, a walk of the tree
/// that skips build*, .git and results.
std::vector<std::string> repository_files(const fs::path& root) {
  std::vector<std::string> files;
  const std::string cmd = "git -C '" + root.string() + "' ls-files -z --cached --others --exclude-standard 2>/dev/null";
  if (FILE* p = popen(cmd.c_str(), "r")) {
    std::string out;
    char buf[65536];
    for (size_t n; (n = fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
    if (pclose(p) == 0) {
      for (size_t b = 0, e; (e = out.find('\0', b)) != std::string::npos; b = e + 1) files.push_back(out.substr(b, e - b));
      return files;
    }
  }
  for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator(); ++it) {
    const std::string name = it->path().filename().string();
    if (it->is_directory() && (name.rfind("build", 0) == 0 || name == ".git" || name == "results")) {
      it.disable_recursion_pending();
      continue;
    }
    if (it->is_regular_file()) files.push_back(fs::relative(it->path(), root).string());
  }
  return files;
}

TEST(Repository, NoFilePointsOutsideTheRepository) {
  const fs::path root = MOTOPT_SOURCE_DIR;
  const std::vector<std::string> files = repository_files(root);
  ASSERT_GT(files.size(), 50u) << "found too few files under " << root;
  int checked = 0;
  for (const std::string& rel : files) {
    std::ifstream in(root / rel, std::ios::binary);
    if (!in) continue;  // deleted in the work tree but still in the index
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (text.substr(0, 8192).find('\0') != std::string::npos) continue;  // binary (figures)
    ++checked;
    for (const std::string& needle : forbidden())
      for (size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1)) {
        const long line = 1 + std::count(text.begin(), text.begin() + static_cast<long>(at), '\n');
        ADD_FAILURE() << rel << ":" << line << ": refers to '" << needle
                      << "' outside the repository (cite src/problem/README.md or robots/README.md instead)";
      }
  }
  EXPECT_GT(checked, 50);
}

}  // namespace

#include "problem/case_reader.hpp"

namespace {

// README's key reference is `motopt keys`, generated from the case schema's declarations: a key
// added, renamed or re-documented in the code changes it, and this test says where.
TEST(Repository, ReadmeKeyReferenceIsTheCaseSchemas) {
  std::ifstream in(std::string(MOTOPT_SOURCE_DIR) + "/README.md");
  const std::string readme((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string begin = "<!-- motopt keys: begin -->\n", end = "<!-- motopt keys: end -->";
  const size_t b = readme.find(begin), e = readme.find(end);
  ASSERT_NE(b, std::string::npos);
  ASSERT_NE(e, std::string::npos);
  const std::string in_readme = readme.substr(b + begin.size(), e - b - begin.size());
  EXPECT_EQ(in_readme, motopt::problem::key_reference_markdown())
      << "README.md's key reference differs from the schema: replace it with `motopt keys`";
  // The keys an earlier README left undocumented are in it.
  for (const char* key : {"`contact.enabled`", "`solver.acceptable_tol`", "`solver.dense_check_rate`"})
    EXPECT_NE(in_readme.find(key), std::string::npos) << key;
}

}  // namespace
