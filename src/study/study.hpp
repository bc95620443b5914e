#pragma once
// Study files: a base case and grids of axes over any case field (dotted path), expanded to the
// list of fully resolved cases, each with a content hash.
//
//   name = "friction"                    # optional, default: file stem
//   description = "..."
//   base = "kick.toml"                   # a case file (relative to the study), or an inline [base] table
//   set = { "motion.npj" = 7 }           # optional fixed changes to the base for every case
//   max_cases = 1000                     # optional limit (default 10000, at most kMaxCases)
//   [[grid]]                             # one or more named grids, each a Cartesian product
//   name = "ud"
//   [grid.axes]                          # one axis per field: list, range, linspace or logspace
//   "friction.ud_scale" = [0.0, 0.5, 1.0]
//   "friction.cr" = { logspace = [1.0, 3.0, 5] }       # 10^1 … 10^3, 5 values
//   "motion.npj" = { range = [7, 13, 2] }              # start, stop (inclusive), step
//   "friction.uv" = { linspace = [0.0, 1.0, 5] }
//   [[grid.zip]]                         # fields varied together (equal lengths), one more axis
//   "discretization.constraint_instants" = [7, 13, 25]
//   "discretization.integration_points" = [31, 61, 121]
#include <map>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "problem/case.hpp"

namespace motopt::study {

/// Most cases a study may expand to (max_cases ≤ this): each keeps its resolved TOML (~3 kB) in
/// memory and in the database, and each is parsed and hashed before anything runs.
inline constexpr int kMaxCases = 100000;

/// One point of a grid: the fields it sets and the case they give.
struct StudyCase {
  std::string grid;                          // grid name
  int index = 0;                             // position in the whole study (0-based)
  std::vector<int> axis_position;            // index along each axis of its grid (for neighbours)
  std::vector<std::pair<std::string, std::string>> fields;  // swept dotted path → value as TOML text
  std::string case_toml;                     // the fully resolved case (TOML text)
  std::string hash;                          // 32 hex digits: content hash (see case_hash)
  std::vector<std::string> sensitivity_fields;  // fields whose dJ*/dθ is stored with the result
};

struct Study {
  std::string file;                          // the study file
  std::string name;
  std::string description;
  std::string text;                          // the study file's text, as read
  std::vector<std::string> swept_fields;     // every field any grid sweeps, in first-seen order
  std::vector<StudyCase> cases;
};

/// Reads and expands a study file (a case file is a study of that one case); every case is parsed and validated (so a bad value in an axis
/// is reported before anything runs). Throws InputError naming the file, the line and the key.
Study load_study(const std::string& path);

/// XXH3-128 of the case's resolved TOML with its robot and actuator paths replaced by the hashes
/// of those files' contents, plus motopt's version: equal cases on any machine hash equally.
std::string case_hash(const problem::Case& c);

/// Parses a resolved case TOML text as produced by load_study (robot paths absolute).
problem::Case parse_case_text(const std::string& toml_text, const std::string& origin);

}  // namespace motopt::study
