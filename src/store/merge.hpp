#pragma once
// `motopt merge OUT IN...`: the databases of one study (shards of a job array, or any) merged
// into one, by case hash, idempotently. The rule is documented in store/schema.md ("Merging").
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace motopt::store {

/// A case's state in one database, as the merge rule compares them.
struct CaseOutcome {
  std::string status;      // pending, running, done or failed
  bool has_result = false; // a `results` row (a done case has one)
  bool optimal = false;
  double objective = NAN;  // NULL as NaN
  double violation_dense = NAN;
};

/// The merge rule: true when `candidate` (an input's) is strictly better than `kept` (OUT's).
/// A result (done) beats failed, which beats pending or running. Between two results: optimal
/// beats not optimal; two optimal ones by the lower objective, then the smaller violation_dense;
/// two non-optimal ones by the smaller violation_dense, then the lower objective; NULL is worse
/// than any number. Anything equal keeps OUT's (so merging again changes nothing).
bool better(const CaseOutcome& candidate, const CaseOutcome& kept);

/// What merging one input did to OUT.
struct MergeCounts {
  std::string input;
  int cases_added = 0;     // cases OUT did not have (with their rows)
  int cases_replaced = 0;  // cases both had, the input's better: OUT's state and rows replaced
  int cases_kept = 0;      // cases both had, OUT's as good or better (nothing written)
  int studies_added = 0;   // `studies` rows added (a study run OUT had no row for)
  int links_added = 0;     // `study_cases` rows added
};

struct MergeSummary {
  std::string study;       // the study's name
  bool created = false;    // OUT did not exist (or was empty) and was made
  std::vector<MergeCounts> inputs;  // in the order given; fewer when stopped by a signal
  std::vector<std::string> notes;   // one line each, for stderr
  bool stopped = false;    // SIGINT/SIGTERM: the inputs merged so far are committed, the rest not read
  int64_t cases = 0, done = 0, failed = 0, pending = 0;  // OUT's cases afterwards
};

/// Merges `inputs` into `out` (made, with the schema, when missing). Every input is opened
/// read-only and left unchanged; OUT is held with a RunnerLock (no `motopt run` or other merge
/// writes it meanwhile) and gets one transaction per input, so a killed merge leaves it as it was
/// or with whole inputs merged. Before OUT is touched every input is checked: a motopt database
/// of this schema version (Database::open's errors), holding runs of exactly one study, the same
/// for all inputs and OUT (by the study's name); an input that is OUT itself is refused. Throws
/// InputError naming the file; OUT is then unchanged.
MergeSummary merge(const std::string& out, const std::vector<std::string>& inputs);

}  // namespace motopt::store
