#pragma once
// The results database (SQLite): one writer (the study runner), WAL, one transaction per finished
// case, a schema version. See store/schema.md for the tables.
#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "solver/solve.hpp"
#include "study/study.hpp"

struct sqlite3;

namespace motopt::store {

inline constexpr int kSchemaVersion = 2;
/// A case's result tables (a `case_id` column, one or more rows per case): replaced together when
/// it is solved again, removed when it fails, moved together by `motopt merge` (store/merge.hpp).
inline constexpr std::array<const char*, 4> kResultTables = {"results", "iterations", "trajectories", "sensitivities"};
/// meta.application of a motopt results database.
inline constexpr const char* kApplication = "motopt";
/// How long a statement waits for another connection's lock before giving up, ms.
inline constexpr int kBusyTimeoutMs = 5000;
/// `motopt query --timeout` default, s: far above any query of a study's database, and a bound
/// on a runaway one (a recursive CTE without end).
inline constexpr double kDefaultQueryTimeout = 10.0;
/// `motopt query --max-rows` default: 1000× the largest study in studies/, and a bound on memory.
inline constexpr int64_t kDefaultQueryMaxRows = 1'000'000;
/// A query's result is held in memory before it is printed (column widths): at most this many
/// bytes, counting 48 bytes of bookkeeping per value.
inline constexpr int64_t kMaxQueryBytes = int64_t{1} << 30;
/// Longest string or BLOB a read-only connection builds (SQLITE_LIMIT_LENGTH), bytes: ~1000× the
/// largest value motopt stores (a trajectory's multipliers), so `printf('%.*c', 1e9, 'x')` cannot
/// take a gigabyte.
inline constexpr int kMaxValueBytes = 64 << 20;

/// SQLite's storage class of a query value.
enum class ValueType { kNull, kInteger, kReal, kText, kBlob };

/// A table of query results, every value as text (NULL as std::nullopt). REALs are printed in the
/// shortest form that reads back to the same double; BLOBs as x'hex'.
struct QueryTable {
  std::vector<std::string> columns;
  std::vector<std::vector<std::optional<std::string>>> rows;
  std::vector<std::vector<ValueType>> types;  // same shape as rows
};

/// Minimum, median and maximum of a set of values (count 0: the others are NaN).
struct Stats {
  int count = 0;
  double min = 0, median = 0, max = 0;
};

/// What `motopt show` prints about one study run.
struct StudySummary {
  int64_t id = 0;
  std::string name, file, description, started_at, motopt_version, git_commit, host;
  int cases = 0;                                   // distinct cases linked to the study
  std::map<std::string, int> by_status;            // status → distinct cases
  std::vector<std::pair<std::string, int>> grids;  // grid → cases, in study order
  int optimal = 0;                                 // done cases whose result is optimal
  Stats energy;                                    // J, done cases with an energy
  Stats iterations, time_total;                    // -, s; done cases
};

/// A stored case as `motopt export`, `motopt view` and `motopt show DB CASE` need it.
struct StoredCase {
  int64_t id = 0;
  std::string hash, grid, status, case_toml;
  std::string fields;  // cases.fields: JSON object, swept dotted path → value
  std::string study;   // name of the first study run that registered it ("" when none)
  /// Its results row, for a done case.
  struct Result {
    std::string ipopt_status;
    int iterations = 0;
    std::optional<double> energy, objective, tf;  // J, criterion units, s; nullopt when NULL
  };
  std::optional<Result> result;
  /// The optimal trajectory, for a done case.
  struct Trajectory {
    std::vector<std::string> joints;  // model order when it was solved
    int npj = 0;
    double tf = 0;          // s
    std::vector<double> x;  // the optimal variables (MotionProblem layout)
  };
  std::optional<Trajectory> trajectory;
  /// Its stored dJ*/dθ (table sensitivities), by field name.
  std::vector<solver::Sensitivity> sensitivities;
};

/// kReadOnly: query, show, export (SQLITE_OPEN_READONLY; never creates a file, never writes).
/// kWrite: the runner (creates the file and the schema when missing, WAL journal).
enum class Access { kReadOnly, kWrite };

/// Bounds on one Database::query.
struct QueryLimits {
  double timeout = kDefaultQueryTimeout;  // s of wall-clock, > 0
  int64_t max_rows = kDefaultQueryMaxRows;
};

class Database {
 public:
  /// Opens a motopt database. Throws InputError naming the file for a missing file (kReadOnly), a
  /// directory, a file that is not SQLite or is corrupt, a database of another application or
  /// schema version, or one locked by another process (after a 5 s busy timeout). Tables are only
  /// ever created (kWrite) in a new or empty file: a foreign database is never modified.
  /// kReadOnly leaves no -wal/-shm behind that was not there, and reads a WAL database in a
  /// read-only directory (see schema.md).
  static Database open(const std::string& path, Access access);
  ~Database();
  Database(Database&&) noexcept;
  Database& operator=(Database&&) noexcept;
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  const std::string& path() const { return path_; }

  /// Records a run of a study (file text, motopt version, git commit, host, start time); returns its
  /// id. A study already recorded with the same name, file, text and cases (study index → hash) is
  /// reused: its id is returned and nothing is written.
  int64_t begin_study(const study::Study& s);
  /// Registers the study's cases (idempotent by hash; a case already present keeps its status and
  /// results), adds a column per swept field to `cases`, and links the cases to the study.
  /// Throws InputError when a swept field's name is that of a fixed column of `cases`.
  void register_cases(int64_t study_id, const study::Study& s);
  /// Cases left 'running' by a runner that died are set back to 'pending'. Returns how many.
  int reset_running();
  /// Status of a case: "pending", "running", "done" or "failed"; nullopt when unknown.
  std::optional<std::string> status(const std::string& hash);
  /// Status running, one more attempt, started_at now. Throws std::logic_error for an unknown hash.
  void mark_running(const std::string& hash);
  /// Status pending (an interrupted run). Throws std::logic_error for an unknown hash.
  void mark_pending(const std::string& hash);
  /// One transaction: result row, iteration log, optimal trajectory (x, multipliers), the
  /// sensitivities r carries, status done.
  /// A previous result of the case is replaced. `warm_start_from` is a hash or empty (none).
  /// Throws std::logic_error for an unknown hash.
  void record_result(const std::string& hash, const solver::SolveResult& r, const std::vector<std::string>& joints,
                     int npj, const std::string& warm_start_from, double wall_seconds);
  /// Status failed with the reason (kept for --retry-failed); a previous result of the case is
  /// removed. Throws std::logic_error for an unknown hash.
  void record_failure(const std::string& hash, const std::string& reason, double wall_seconds);
  /// The stored optimum of a done case (x and multipliers), for warm starts.
  std::optional<solver::WarmStart> warm_start(const std::string& hash);

  /// Runs one read-only statement (SELECT or WITH … SELECT; a trailing ';' and comments are fine)
  /// and returns its rows. Throws InputError naming the file for bad SQL, a second statement, a
  /// statement that could write or that needs more than SELECT, READ, FUNCTION and RECURSIVE (plus
  /// the schema pragmas table_info, table_xinfo, index_list, index_info, index_xinfo and
  /// foreign_key_list, statement or table-valued function): ATTACH, other PRAGMAs, transactions,
  /// VACUUM, load_extension, … are refused. Also throws past `max_rows` rows, kMaxQueryBytes or
  /// `timeout`. The same on a kWrite connection: writes go through the methods above.
  QueryTable query(const std::string& sql, const QueryLimits& limits = {});

  /// Every study run, oldest first, with counts and statistics of its cases.
  std::vector<StudySummary> study_summaries();
  /// A case by id (decimal) or by a unique prefix of its hash (≥ 6 hex digits). Throws InputError
  /// when no case or several cases match.
  StoredCase find_case(const std::string& id_or_hash_prefix);
  /// The Ipopt iteration log of a case's result (table iterations), in iteration order; empty
  /// without a result. NULL values read as NaN.
  std::vector<solver::IterationLog> iteration_log(int64_t case_id);

  // For src/store/merge.cpp, which copies rows between databases in its own transactions.
  /// The SQLite connection.
  sqlite3* handle() const { return db_; }
  /// Makes each field a column of `cases`, filled for every case from its resolved TOML, as
  /// register_cases does for a study's swept fields (InputError naming `origin` for a field named
  /// like a fixed column). Runs in the caller's transaction.
  void add_swept_columns(const std::vector<std::string>& fields, const std::string& origin);
  /// Sets the case's column of each field to the field's value in its resolved TOML (NULL when it
  /// has none), what register_cases stores for a field the case's grid does not sweep.
  void fill_swept_columns(int64_t case_id, const std::vector<std::string>& fields);

 private:
  Database(sqlite3* db, std::string path) : db_(db), path_(std::move(path)) {}
  void ensure_swept_columns(const study::Study& s);
  void close();
  sqlite3* db_ = nullptr;
  std::string path_;
  /// kReadOnly: remove on close the -wal and -shm our connection created (see close()).
  bool remove_sidecars_ = false;
};

}  // namespace motopt::store
