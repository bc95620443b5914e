#include "cli/output.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "export/formats/formats.hpp"
#include "model/errors.hpp"
#include "solver/result_json.hpp"
#include "solver/sensitivity.hpp"

namespace motopt::cli {

void check_sample_rate(double rate) {
  if (!(rate > 0.0 && rate <= problem::kMaxSampleRateHz)) {
    char got[64];
    std::snprintf(got, sizeof got, "%g", rate);
    throw InputError("--rate: must be a number of Hz in (0, " + std::to_string(static_cast<int>(problem::kMaxSampleRateHz)) +
                     "], got " + got);
  }
}

void check_threads_option(int threads) {
  if (threads < 0 || threads > problem::kMaxThreads)
    throw InputError("--threads: must be in [1, " + std::to_string(problem::kMaxThreads) + "], got " + std::to_string(threads));
}

void make_output_folder(const std::string& dir, const std::string& what) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InputError(what + " " + dir + ": cannot create the folder: " + ec.message());
  if (!std::filesystem::is_directory(dir, ec)) throw InputError(what + " " + dir + ": not a folder");
}

OutputFile::OutputFile(const std::string& path, const std::string& what)
    : path_(path), what_(what.empty() ? "" : what + " ") {
  if (path == "-") {
    os_ = &std::cout;
    return;
  }
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(what_ + path + ": is a folder, not a file");
  file_ = std::make_unique<std::ofstream>(path, std::ios::binary);
  if (!*file_) throw InputError(what_ + path + ": cannot write (" + std::strerror(errno) + ")");
  os_ = file_.get();
}

void OutputFile::close() {
  os_->flush();
  if (file_) file_->close();
  if (!*os_ || (file_ && file_->fail())) throw InputError(what_ + path_ + ": writing failed");
}

void write_result_json(const std::string& path, const problem::Case& c, const Model& model, const solver::SolveResult& r) {
  nlohmann::ordered_json j;
  j["case_file"] = c.file;
  std::ostringstream toml_text;
  toml_text << c.resolved;
  j["case"] = toml_text.str();
  j["result"] = solver::result_to_json(r, model);
  OutputFile out(path, "");
  out.stream() << j.dump(1) << "\n";
  out.close();
}

void write_trajectory_csv(const std::string& path, const Model& model, const std::vector<problem::TrajectorySample>& s) {
  OutputFile out(path, "");
  exports::write_trajectory_csv(out.stream(), model, s);
  out.close();
}

void print_result_summary(std::ostream& os, const problem::Case& c, const solver::SolveResult& r) {
  char line[256];
  os << "case        " << c.file << "\n";
  std::snprintf(line, sizeof line, "status      %s (%d iterations)\n", r.status.c_str(), r.iterations);
  os << line;
  std::snprintf(line, sizeof line, "energy      %.4f J   objective %.6g   tf %.4f s\n", r.energy, r.objective, r.tf);
  os << line;
  std::snprintf(line, sizeof line, "size        %d variables, %d constraints, %d Jacobian nonzeros\n", r.n, r.m,
                r.nnz_jacobian);
  os << line;
  std::snprintf(line, sizeof line, "infeas.     primal %.2e   dual %.2e\n", r.primal_infeasibility, r.dual_infeasibility);
  os << line;
  std::snprintf(line, sizeof line, "time        %.3f s total = %.3f s Ipopt + %.3f s evaluations (%d)\n", r.time_total,
                r.time_ipopt, r.time_evaluations, r.evaluations);
  os << line;
  os << "violation   family         at instants   dense grid\n";
  for (const problem::FamilyViolation& v : r.violations) {
    std::snprintf(line, sizeof line, "            %-14s %11.2e   %10.2e\n", v.family.c_str(), v.at_instants, v.dense);
    os << line;
  }
}

void print_sensitivities(std::ostream& os, const std::vector<solver::Sensitivity>& s) {
  if (s.empty()) return;
  size_t width = 5;
  for (const solver::Sensitivity& x : s) width = std::max(width, x.field.size());
  char line[512];
  std::snprintf(line, sizeof line, "dJ*/dθ      %-*s  %16s  %-9s  %s\n", static_cast<int>(width), "field", "value", "method",
                "regular  note");
  os << line;
  for (const solver::Sensitivity& x : s) {
    const char* method = x.method == solver::kCentralDifference    ? "central"
                         : x.method == solver::kOneSidedDifference ? "one-sided"
                                                                   : "none";
    char value[32];
    if (std::isnan(x.value)) std::snprintf(value, sizeof value, "%s", "-");
    else std::snprintf(value, sizeof value, "%.9e", x.value);
    std::snprintf(line, sizeof line, "            %-*s  %16s  %-9s  %s", static_cast<int>(width), x.field.c_str(), value,
                  method, x.regular ? "yes" : "no ");
    os << line << (x.note.empty() ? "" : "      " + x.note) << "\n";
  }
}

std::string csv_field(const std::optional<std::string>& v) {
  if (!v) return "";
  if (!v->empty() && v->find_first_of(",\"\r\n") == std::string::npos) return *v;
  std::string q = "\"";
  for (char c : *v) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

}  // namespace motopt::cli
