#pragma once
// Files and tables the CLI writes for a solved case, and the checks on where they go.
#include <fstream>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "problem/case.hpp"
#include "problem/motion_problem.hpp"
#include "solver/solve.hpp"

namespace motopt::cli {

/// A sample rate from the command line: a number of Hz in (0, problem::kMaxSampleRateHz].
/// Throws InputError naming --rate.
void check_sample_rate(double rate);

/// --threads: 0 (the default: chosen by motopt) or in [1, problem::kMaxThreads]. Throws InputError.
void check_threads_option(int threads);

/// Creates the folder `dir` and its parents. Throws InputError naming `what` (e.g. "--out") and
/// the folder when it cannot (a parent is a file, no permission).
void make_output_folder(const std::string& dir, const std::string& what);

/// A file opened for writing, or standard output for "-". Throws InputError naming the path (and
/// `what`, the option it came from) when it cannot be opened; close() reports a failed write.
class OutputFile {
 public:
  OutputFile(const std::string& path, const std::string& what);
  std::ostream& stream() { return *os_; }
  /// Flushes; throws InputError when anything could not be written (a full disk, a closed pipe).
  void close();
  bool is_stdout() const { return !file_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_, what_;
  std::unique_ptr<std::ofstream> file_;
  std::ostream* os_ = nullptr;
};

void write_result_json(const std::string& path, const problem::Case& c, const Model& model, const solver::SolveResult& r);
/// The trajectory CSV (exports::write_trajectory_csv, src/export/README.md "csv") into the file `path`.
void write_trajectory_csv(const std::string& path, const Model& model, const std::vector<problem::TrajectorySample>& s);
void print_result_summary(std::ostream& os, const problem::Case& c, const solver::SolveResult& r);

/// One CSV field by RFC 4180: a field with a comma, a quote or a line break is quoted, quotes
/// doubled. NULL (nullopt) is an empty field, an empty string "".
std::string csv_field(const std::optional<std::string>& v);
/// One line per sensitivity: field, dJ*/dθ (criterion units per unit of the field), method, regular
/// or not, and its note.
void print_sensitivities(std::ostream& os, const std::vector<solver::Sensitivity>& s);

}  // namespace motopt::cli
