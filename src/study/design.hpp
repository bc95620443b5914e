#pragma once
// A design: the points of the case space one [[grid]] of a study asks for. Each kind is one file
// under src/study/designs/ behind this interface, listed once in src/study/design.cpp:
//
//   kind = "grid"     (default)   the Cartesian product of [grid.axes] and [[grid.zip]]
//   kind = "sample"               method = "random" | "latin_hypercube" | "sobol", samples = N
//   kind = "points"               points = "file.csv": one column per dotted path, one row per point
//
// The study layer turns every point into a case (base + the point's values) and hashes it; a point
// is the same case, with the same hash, whichever design produced it.
#include <memory>
#include <string>
#include <vector>

#include <toml++/toml.h>

namespace motopt::study {

/// What a design reads: its [[grid]] table inside the study file, and the base case its points
/// change (to check a points file's columns against the case schema).
struct DesignInput {
  std::string file;             // the study file (errors name it)
  std::string dir;              // its folder: relative paths in the grid table are relative to it
  const toml::table* grid = nullptr;
  std::string prefix;           // "grid[i]." for the keys errors name
  std::string name;             // the grid's name
  int max_cases = 0;            // the study's max_cases
  int limit = 0;                // most points this design may have (max_cases less the grids before it)
  const toml::table* base = nullptr;  // the base case, as the study resolved it
  std::string base_file;        // where the base case came from
};

/// The points of one design.
struct DesignPoints {
  std::vector<std::string> fields;                               // dotted paths, one per column
  std::vector<std::vector<std::shared_ptr<toml::node>>> values;  // values[point][field]
  /// Each point's position in the design's own scaled space, [0, 1] per coordinate (the unit cube
  /// a sample is drawn in; a grid axis scaled by its value range): warm starts take the nearest
  /// finished point of the same grid by Euclidean distance here.
  std::vector<std::vector<double>> position;
  /// Where each point was written, for errors about its case ("points.csv:7"); empty: the grid's
  /// table in the study file.
  std::vector<std::string> origin;
};

/// One kind of design: the keys it reads from its [[grid]] table (besides name and kind) and how
/// it expands. expand throws InputError naming the file, the line and the key.
struct DesignEntry {
  const char* kind;
  const char* summary;
  std::vector<std::string> keys;
  DesignPoints (*expand)(const DesignInput& in);
};

/// Every design kind (src/study/design.cpp).
const std::vector<DesignEntry>& design_registry();

/// A copy of a plain TOML value (not a table or an array of tables).
std::shared_ptr<toml::node> copy_value(const toml::node& n);

/// A table's entries in the order of the file (toml++ iterates tables by key): designs take their
/// axes as written.
std::vector<std::pair<std::string, const toml::node*>> entries_in_file_order(const toml::table& t);

}  // namespace motopt::study
