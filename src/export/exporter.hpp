#pragma once
// Writing a sampled optimal motion in the formats a controller or a plot takes (src/export/README.md).
// One format is one Exporter in formats/, registered in one line of exporter.cpp; the CLI opens
// the files an exporter names (all before anything is written) and hands it their streams.
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "model/model.hpp"
#include "problem/case.hpp"
#include "problem/motion_problem.hpp"

namespace motopt::exports {

/// What every format is written from: the solved case's motion, sampled at t_i = i/rate.
struct ExportInput {
  const Model& model;                                    // rooted at c.support_link
  const problem::Case& c;                                // z_surf, support_link
  const std::vector<problem::TrajectorySample>& samples;
  double rate;                                           // Hz, the samples' rate
  std::string source;                                    // where the motion came from ("DB: case 1 (hash)"), for headers
};

class Exporter {
 public:
  virtual ~Exporter() = default;
  /// The --format value, e.g. "seqplay".
  virtual const char* name() const = 0;
  /// One line for --help.
  virtual const char* description() const = 0;
  /// Hz, when --rate is not given.
  virtual double default_rate() const = 0;
  /// The files written for --out PATH, in the order write() takes their streams.
  virtual std::vector<std::string> files(const std::string& out) const { return {out}; }
  /// Whether --out - (standard output) is allowed (a format of one file).
  virtual bool allows_stdout() const { return true; }
  /// Writes the motion to `out` (one stream per files() entry). Throws InputError when the motion
  /// cannot be written in this format (a ZMP that does not exist, say).
  virtual void write(const ExportInput& in, const std::vector<std::ostream*>& out) const = 0;
};

/// Every format, in --help order.
const std::vector<std::unique_ptr<Exporter>>& exporter_registry();
/// The format named `name`, or null.
const Exporter* find_exporter(const std::string& name);

}  // namespace motopt::exports
