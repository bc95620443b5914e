// motopt export: a stored case's optimal motion, resampled, in the formats of src/export
// (exporter_registry; formats and their files in src/export/README.md).
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "cli/commands.hpp"
#include "cli/output.hpp"
#include "export/exporter.hpp"
#include "model/errors.hpp"
#include "problem/motion_problem.hpp"
#include "store/database.hpp"
#include "study/stored_case.hpp"

namespace motopt::cli {
namespace {

struct ExportOptions {
  std::string db, case_key, format = "csv", out, csv, links;
  double rate = 0.0;
  bool rate_given = false;  // otherwise each format's default rate
};

/// One format to one PATH (--out, or the --csv / --links shorthands).
struct Target {
  const exports::Exporter* exporter;
  std::string out, option;
};

/// The files of every target, opened before anything is written. A failure to open one, or any
/// error later, removes the files this export created: a bad path leaves no half-done export.
class OpenedFiles {
 public:
  /// Throws InputError naming `option` and the path when `path` cannot be a new or replaced file
  /// (a folder, a missing or unwritable folder), before any file is opened (opening truncates).
  static void check(const std::string& path, const std::string& option) {
    if (path == "-") return;
    namespace fs = std::filesystem;
    std::error_code ec;
    if (fs::is_directory(path, ec)) throw InputError(option + " " + path + ": is a folder, not a file");
    const fs::path parent = fs::path(path).parent_path().empty() ? fs::path(".") : fs::path(path).parent_path();
    if (!fs::is_directory(parent, ec))
      throw InputError(option + " " + path + ": cannot write (no folder " + parent.string() + ")");
    if (::access(parent.c_str(), W_OK) != 0)
      throw InputError(option + " " + path + ": cannot write (" + std::strerror(errno) + ")");
  }
  void open(const std::string& path, const std::string& option) {
    std::error_code ec;
    const bool existed = path != "-" && std::filesystem::exists(path, ec);
    files_.push_back(std::make_unique<OutputFile>(path, option));
    if (!existed && path != "-") created_.push_back(path);
  }
  OutputFile& operator[](size_t i) { return *files_[i]; }
  void commit() { created_.clear(); }
  ~OpenedFiles() {
    files_.clear();
    for (const auto& p : created_) {
      std::error_code ec;
      std::filesystem::remove(p, ec);
    }
  }

 private:
  std::vector<std::unique_ptr<OutputFile>> files_;
  std::vector<std::string> created_;
};

std::vector<Target> targets_of(const ExportOptions& o) {
  std::vector<Target> t;
  const exports::Exporter* format = exports::find_exporter(o.format);
  if (!format) throw InputError("--format " + o.format + ": unknown format");  // CLI11's check comes first
  if (!o.out.empty()) t.push_back({format, o.out, "--out"});
  else if (o.format != "csv") throw InputError("--format " + o.format + ": give --out PATH");
  if (!o.csv.empty()) t.push_back({exports::find_exporter("csv"), o.csv, "--csv"});
  if (!o.links.empty()) t.push_back({exports::find_exporter("links"), o.links, "--links"});
  if (t.empty()) throw InputError("export: give --out PATH (or --csv FILE and/or --links FILE)");
  int to_stdout = 0;
  for (const Target& x : t) {
    if (x.out != "-") continue;
    if (!x.exporter->allows_stdout())
      throw InputError(x.option + " -: --format " + x.exporter->name() + " writes " +
                       std::to_string(x.exporter->files("PATH").size()) + " files: give a path");
    ++to_stdout;
  }
  if (to_stdout > 1) throw InputError("export: only one output can go to standard output (-)");
  return t;
}

void run_export(const ExportOptions& o) {
  if (o.rate_given) check_sample_rate(o.rate);
  const std::vector<Target> targets = targets_of(o);
  store::Database db = store::Database::open(o.db, store::Access::kReadOnly);
  const store::StoredCase sc = db.find_case(o.case_key);
  const study::RebuiltCase rc = study::rebuild_stored_case(o.db, sc);
  const std::string& name = rc.name;
  const problem::Case& c = *rc.c;
  const Model& model = *rc.model;
  const problem::MotionProblem& problem = *rc.problem;
  const double* x = rc.x.data();

  std::map<std::string, std::string> seen;  // file (as an absolute path) → the option naming it
  for (const Target& t : targets)
    for (const std::string& path : t.exporter->files(t.out)) {
      OpenedFiles::check(path, t.option);
      if (path == "-") continue;
      std::error_code ec;
      const std::string key = std::filesystem::weakly_canonical(path, ec).string();
      if (!seen.emplace(ec ? path : key, t.option).second)
        throw InputError(t.option + " " + path + ": also written by " + seen[ec ? path : key] + ": give another path");
    }
  OpenedFiles files;
  std::vector<std::vector<size_t>> file_of(targets.size());
  size_t n = 0;
  for (size_t k = 0; k < targets.size(); ++k)
    for (const std::string& path : targets[k].exporter->files(targets[k].out)) {
      files.open(path, targets[k].option);
      file_of[k].push_back(n++);
    }
  bool any_stdout = false;
  for (size_t i = 0; i < n; ++i) any_stdout |= files[i].is_stdout();
  // With an output on standard output, it carries only that output; the report goes to stderr.
  FILE* report = any_stdout ? stderr : stdout;
  std::map<double, std::vector<problem::TrajectorySample>> samples;  // by rate
  std::vector<std::string> lines;
  for (size_t k = 0; k < targets.size(); ++k) {
    const exports::Exporter& e = *targets[k].exporter;
    const double rate = o.rate_given ? o.rate : e.default_rate();
    if (!samples.count(rate)) samples[rate] = problem.sample(x, rate);
    const exports::ExportInput in{model, c, samples[rate], rate, name};
    std::vector<std::ostream*> streams;
    for (size_t i : file_of[k]) streams.push_back(&files[i].stream());
    e.write(in, streams);
    std::string written;
    for (size_t i : file_of[k]) {
      files[i].close();
      written += (written.empty() ? "" : ", ") + (files[i].is_stdout() ? std::string("to standard output") : files[i].path());
    }
    char line[512];
    std::snprintf(line, sizeof line, " (%s, %zu samples at %g Hz, tf %.4f s)\n", e.name(), samples[rate].size(), rate,
                  problem.tf(x));
    lines.push_back("wrote " + written + line);
  }
  files.commit();
  for (const auto& l : lines) std::fputs(l.c_str(), report);
}

}  // namespace

void add_export_command(CLI::App& app) {
  auto o = std::make_shared<ExportOptions>();
  std::vector<std::string> names;
  std::string formats;
  for (const auto& e : exports::exporter_registry()) {
    names.push_back(e->name());
    char rate[32];
    std::snprintf(rate, sizeof rate, "%g", e->default_rate());
    formats += std::string("\n  ") + e->name() + " (" + rate + " Hz): " + e->description();
  }
  CLI::App* sub = app.add_subcommand(
      "export", "Resample a stored case's optimal motion: a CSV, link positions, hrpsys seqplay files, a ROS JointTrajectory");
  sub->add_option("db", o->db, "results database (.sqlite)")->required();
  sub->add_option("case", o->case_key, "case id, or at least 6 hex digits of its hash")->required();
  sub->add_option("--format", o->format, "what to write to --out (default csv):" + formats)
      ->check(CLI::IsMember(names));
  sub->add_option("--out", o->out,
                  "the file (csv, joint-trajectory; - for standard output), FILE and FILE.parents.json (links), or "
                  "PREFIX of PREFIX.pos, .zmp, .waist, .hip (seqplay)");
  sub->add_option("--csv", o->csv, "shorthand for --format csv --out FILE (with another --out too)");
  sub->add_option("--links", o->links, "shorthand for --format links --out FILE (with another --out too)");
  CLI::Option* rate = sub->add_option("--rate", o->rate,
                  "sample rate, Hz (samples at t = k/rate; at most 10000); default: the format's (csv 100, seqplay 200)");
  sub->callback([o, rate] {
    o->rate_given = rate->count() > 0;
    run_export(*o);
  });
}

}  // namespace motopt::cli
