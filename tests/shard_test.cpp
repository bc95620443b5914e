// Shards of a study (src/study/shard.cpp): `--shard i/N` parsing, `--shard auto` from Slurm's
// job-array variables, a case's shard from its hash, and shards of studies/ci-small.toml that are
// disjoint, cover the study, and keep each case where it was when the study grows.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "model/errors.hpp"
#include "study/shard.hpp"
#include "study/study.hpp"

namespace motopt::study {
namespace {

const std::string kSource = MOTOPT_SOURCE_DIR;

Environment env_of(const std::map<std::string, std::string>& vars) {
  return [vars](const std::string& name) -> std::optional<std::string> {
    const auto it = vars.find(name);
    if (it == vars.end()) return std::nullopt;
    return it->second;
  };
}

const Environment kNoEnv = env_of({});

/// The InputError's message, or "" when `f` throws none.
template <class F>
std::string error_of(F f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ShardTest, ParsesIOfNZeroBased) {
  for (const auto& [text, i, n] : std::vector<std::tuple<std::string, int, int>>{
           {"0/1", 0, 1}, {"0/2", 0, 2}, {"1/2", 1, 2}, {"3/4", 3, 4}, {"99999/100000", 99999, 100000}, {"07/10", 7, 10}}) {
    const Shard s = parse_shard(text, kNoEnv);
    EXPECT_EQ(s.index, i) << text;
    EXPECT_EQ(s.count, n) << text;
    EXPECT_EQ(to_string(s), std::to_string(i) + "/" + std::to_string(n));
  }
}

TEST(ShardTest, MalformedShardIsOneErrorNamingTheOption) {
  for (const std::string bad : {"", "1", "/", "1/", "/2", "1/1", "2/2", "5/4", "-1/2", "+0/2", "0/-2", "1/0", "0/0",
                                "a/b", "0x1/2", " 0/2", "0/2 ", "0 /2", "1/2/3", "0.5/2", "0/100001",
                                "0/99999999999999999999", "Auto", "auto "}) {
    const std::string e = error_of([&] { parse_shard(bad, kNoEnv); });
    EXPECT_EQ(e.rfind("--shard: '" + bad + "': ", 0), 0u) << "'" << bad << "' gave: " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  }
  EXPECT_NE(error_of([] { parse_shard("2/2", kNoEnv); }).find("0-based"), std::string::npos);
}

TEST(ShardTest, AutoTakesTheTaskIndexFromTheArraysMinimumAndCount) {
  // --array=0-3, --array=4-7 (a later array of the same study: the offset does not matter), 1-7:2.
  for (const auto& [id, min, count, step, max, want] :
       std::vector<std::tuple<std::string, std::string, std::string, std::string, std::string, int>>{
           {"0", "0", "4", "", "3", 0},
           {"3", "0", "4", "1", "3", 3},
           {"5", "4", "4", "", "7", 1},
           {"1", "1", "4", "2", "7", 0},
           {"7", "1", "4", "2", "7", 3},
           {"12", "12", "1", "", "", 0}}) {
    std::map<std::string, std::string> vars = {
        {"SLURM_ARRAY_TASK_ID", id}, {"SLURM_ARRAY_TASK_MIN", min}, {"SLURM_ARRAY_TASK_COUNT", count}};
    if (!step.empty()) vars["SLURM_ARRAY_TASK_STEP"] = step;
    if (!max.empty()) vars["SLURM_ARRAY_TASK_MAX"] = max;
    const Shard s = parse_shard("auto", env_of(vars));
    EXPECT_EQ(s.index, want) << id << " of " << min << "+" << step << "×" << count;
    EXPECT_EQ(s.count, std::stoi(count));
  }
}

TEST(ShardTest, AutoWithoutOrWithUnusableSlurmVariablesIsAnErrorNamingTheVariable) {
  const std::map<std::string, std::string> ok = {
      {"SLURM_ARRAY_TASK_ID", "2"}, {"SLURM_ARRAY_TASK_MIN", "0"}, {"SLURM_ARRAY_TASK_COUNT", "4"}};
  auto without = [&](const std::string& name) {
    auto v = ok;
    v.erase(name);
    return v;
  };
  auto with = [&](const std::string& name, const std::string& value) {
    auto v = ok;
    v[name] = value;
    return v;
  };
  for (const auto& [vars, must] : std::vector<std::pair<std::map<std::string, std::string>, std::string>>{
           {{}, "SLURM_ARRAY_TASK_ID is not set"},
           {without("SLURM_ARRAY_TASK_MIN"), "SLURM_ARRAY_TASK_MIN is not set"},
           {without("SLURM_ARRAY_TASK_COUNT"), "SLURM_ARRAY_TASK_COUNT is not set"},
           {with("SLURM_ARRAY_TASK_ID", ""), "SLURM_ARRAY_TASK_ID=''"},
           {with("SLURM_ARRAY_TASK_ID", "two"), "SLURM_ARRAY_TASK_ID='two'"},
           {with("SLURM_ARRAY_TASK_ID", "-1"), "SLURM_ARRAY_TASK_ID='-1'"},
           {with("SLURM_ARRAY_TASK_COUNT", "0"), "SLURM_ARRAY_TASK_COUNT=0"},
           {with("SLURM_ARRAY_TASK_COUNT", "4x"), "SLURM_ARRAY_TASK_COUNT='4x'"},
           {with("SLURM_ARRAY_TASK_STEP", "0"), "SLURM_ARRAY_TASK_STEP=0"},
           {with("SLURM_ARRAY_TASK_ID", "4"), "SLURM_ARRAY_TASK_ID=4"},     // past the count: a list with gaps
           {with("SLURM_ARRAY_TASK_MIN", "3"), "SLURM_ARRAY_TASK_ID=2"},    // below the minimum
           {with("SLURM_ARRAY_TASK_MAX", "7"), "SLURM_ARRAY_TASK_MAX=7"},   // --array=0,1,2,7: uneven
       }) {
    const std::string e = error_of([&, v = vars] { parse_shard("auto", env_of(v)); });
    EXPECT_EQ(e.rfind("--shard auto: ", 0), 0u) << e;
    EXPECT_NE(e.find(must), std::string::npos) << e << "\nexpected: " << must;
  }
  // Not set at all: the message says what to do instead.
  EXPECT_NE(error_of([&] { parse_shard("auto", kNoEnv); }).find("--shard i/N"), std::string::npos);
}

TEST(ShardTest, ACasesShardIsTheFirst64BitsOfItsHashModN) {
  EXPECT_EQ(shard_of("00000000000000000000000000000000", 7), 0);
  EXPECT_EQ(shard_of("000000000000000affffffffffffffff", 7), 10 % 7);  // the low 64 bits do not count
  EXPECT_EQ(shard_of("ffffffffffffffff0000000000000000", 10), static_cast<int>(UINT64_MAX % 10));
  EXPECT_EQ(shard_of("8000000000000000ffffffffffffffff", 3), static_cast<int>((uint64_t{1} << 63) % 3));
  for (int n = 1; n < 5; ++n) EXPECT_EQ(shard_of("0123456789abcdef0123456789abcdef", n), static_cast<int>(0x0123456789abcdefULL % n));
  EXPECT_THROW(shard_of("0123", 2), std::invalid_argument);
  EXPECT_THROW(shard_of("0123456789abcdeX0123456789abcdef", 2), std::invalid_argument);
  EXPECT_THROW(shard_of("00000000000000000000000000000000", 0), std::invalid_argument);
}

TEST(ShardTest, ShardsOfCiSmallAreDisjointAndCoverItForEveryN) {
  const Study s = load_study(kSource + "/studies/ci-small.toml");
  ASSERT_EQ(s.cases.size(), 4u);
  for (int n = 1; n <= 6; ++n) {
    std::multiset<int> seen;  // study indices over all shards
    for (int i = 0; i < n; ++i) {
      const Study part = select_shard(s, {i, n});
      EXPECT_EQ(part.name, s.name);
      EXPECT_EQ(part.text, s.text);
      EXPECT_EQ(part.swept_fields, s.swept_fields);
      for (const StudyCase& c : part.cases) {
        seen.insert(c.index);
        EXPECT_EQ(shard_of(c.hash, n), i);
        EXPECT_EQ(c.hash, s.cases.at(c.index).hash);  // indices kept
      }
    }
    EXPECT_EQ(seen, (std::multiset<int>{0, 1, 2, 3})) << "N = " << n;
  }
  // tests/cli_merge_test.cpp runs the smallest N ≤ 8 that gives two shards with cases (today 4: the
  // four hashes are all even, so 0/2 holds all of them, and all ≡ 2 mod 3).
  bool split = false;
  for (int n = 2; n <= 8 && !split; ++n) {
    int with_cases = 0;
    for (int i = 0; i < n; ++i) with_cases += !select_shard(s, {i, n}).cases.empty();
    split = with_cases >= 2;
  }
  EXPECT_TRUE(split);
}

TEST(ShardTest, ACaseKeepsItsShardWhenTheStudyGrows) {
  // ci-two is the knee-bent half of ci-small: the same cases, in a smaller study.
  const Study small = load_study(kSource + "/tests/data/studies/ci-two.toml");
  const Study big = load_study(kSource + "/studies/ci-small.toml");
  std::map<std::string, int> in_big;
  for (const StudyCase& c : big.cases) in_big[c.hash] = c.index;
  int shared = 0;
  for (int n = 2; n <= 4; ++n)
    for (int i = 0; i < n; ++i)
      for (const StudyCase& c : select_shard(small, {i, n}).cases) {
        if (!in_big.count(c.hash)) continue;
        ++shared;
        const auto part = select_shard(big, {i, n}).cases;
        EXPECT_TRUE(std::any_of(part.begin(), part.end(), [&](const StudyCase& b) { return b.hash == c.hash; }))
            << c.hash << " left shard " << i << "/" << n;
      }
  EXPECT_EQ(shared, 2 * 3) << "ci-two's cases are no longer ci-small's";
}

}  // namespace
}  // namespace motopt::study
