#pragma once
// Running the built motopt binary from tests, and the scratch folders and text helpers the tests
// around it share: one copy for every test file.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace motopt::test {

/// A fresh, empty folder for one test: <temp>/motopt_<tag>_<pid>_<n>, n counting in this process.
inline std::filesystem::path fresh_dir(const std::string& tag) {
  static int counter = 0;
  const std::filesystem::path d = std::filesystem::temp_directory_path() /
                                  ("motopt_" + tag + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

/// The lines of a text, without their line breaks.
inline std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

/// The cells of one line split at `sep` (a CSV row at ',', a seqplay row at ' '); a trailing
/// separator gives a last empty cell.
inline std::vector<std::string> split(const std::string& line, char sep) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, sep)) cells.push_back(cell);
  if (!line.empty() && line.back() == sep) cells.push_back("");
  return cells;
}

/// A whole file's bytes ("" when it cannot be read).
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

struct RunResult {
  int exit_code = -1;  // -1 when killed by a signal
  std::string out, err;
  double wall = 0;     // s
};

inline std::string shell_quote(const std::string& s) { return "'" + s + "'"; }

/// Runs `motopt ARGS` from the source directory with no stdin, stdout and stderr redirected to
/// temp files. ARGS is shell text: quote paths that need it.
inline RunResult run_motopt(const std::string& args) {
  static int counter = 0;
  const std::string stem = "motopt_cli_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++);
  const std::filesystem::path out = std::filesystem::temp_directory_path() / (stem + ".out");
  const std::filesystem::path err = std::filesystem::temp_directory_path() / (stem + ".err");
  const std::string cmd = "cd " + shell_quote(MOTOPT_SOURCE_DIR) + " && " + shell_quote(MOTOPT_BINARY) + " " + args +
                          " >" + shell_quote(out.string()) + " 2>" + shell_quote(err.string()) + " </dev/null";
  const auto t0 = std::chrono::steady_clock::now();
  const int status = std::system(cmd.c_str());
  RunResult r;
  r.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  std::filesystem::remove(out);
  std::filesystem::remove(err);
  return r;
}

/// Exit code 2, nothing on stdout, exactly one line on stderr starting with "motopt: error:".
inline void expect_one_line_error(const RunResult& r, const std::string& must_contain) {
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_EQ(r.err.rfind("motopt: error:", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  ASSERT_FALSE(r.err.empty());
  EXPECT_EQ(r.err.back(), '\n');
  EXPECT_NE(r.err.find(must_contain), std::string::npos) << "stderr: " << r.err << "expected to contain: " << must_contain;
}

/// The statuses listed in README.md's "Errors and exit statuses" table (rows "| N | meaning |").
inline std::set<int> readme_exit_statuses() {
  const std::string readme = slurp(std::string(MOTOPT_SOURCE_DIR) + "/README.md");
  const auto start = readme.find("### Errors and exit statuses");
  std::set<int> out;
  if (start == std::string::npos) return out;
  std::istringstream in(readme.substr(start, readme.find("\n#", start + 1) - start));
  for (std::string line; std::getline(in, line);)
    if (line.size() > 2 && line[0] == '|' && std::isdigit(static_cast<unsigned char>(line[2])))
      out.insert(std::stoi(line.substr(2)));
  return out;
}

}  // namespace motopt::test
