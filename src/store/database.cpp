#include "store/database.hpp"

#include <sqlite3.h>
#include <toml++/toml.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <stdexcept>

#include "model/errors.hpp"
#include "model/stop_signal.hpp"
#include "model/toml_util.hpp"
#include "motopt/version.hpp"
#include "store/sqlite_util.hpp"

namespace motopt::store {
using namespace sqlite_util;
namespace {

// Shortest hash prefix `find_case` accepts: 16⁶ ≈ 1.7e7 values, unique in any realistic study.
constexpr size_t kMinHashPrefix = 6;

// The schema of version 2 (documented column by column in store/schema.md). The swept-field
// columns of `cases` are added by register_cases.
constexpr const char* kSchemaSql = R"sql(
CREATE TABLE meta (
  key   TEXT PRIMARY KEY,
  value TEXT NOT NULL
);
CREATE TABLE studies (
  id             INTEGER PRIMARY KEY,
  name           TEXT NOT NULL,
  file           TEXT NOT NULL,
  description    TEXT NOT NULL,
  text           TEXT NOT NULL,
  motopt_version TEXT NOT NULL,
  git_commit     TEXT NOT NULL,
  host           TEXT NOT NULL,
  started_at     TEXT NOT NULL
);
CREATE TABLE cases (
  id              INTEGER PRIMARY KEY,
  hash            TEXT NOT NULL UNIQUE,
  grid            TEXT NOT NULL,
  study_index     INTEGER NOT NULL,
  fields          TEXT NOT NULL,
  case_toml       TEXT NOT NULL,
  status          TEXT NOT NULL DEFAULT 'pending' CHECK (status IN ('pending', 'running', 'done', 'failed')),
  reason          TEXT,
  attempts        INTEGER NOT NULL DEFAULT 0,
  warm_start_from TEXT,
  started_at      TEXT,
  finished_at     TEXT,
  wall_time       REAL
);
CREATE INDEX cases_status ON cases(status);
CREATE TABLE study_cases (
  study_id    INTEGER NOT NULL REFERENCES studies(id),
  case_id     INTEGER NOT NULL REFERENCES cases(id),
  grid        TEXT NOT NULL,
  study_index INTEGER NOT NULL,
  fields      TEXT NOT NULL,
  PRIMARY KEY (study_id, study_index)
);
CREATE INDEX study_cases_case ON study_cases(case_id);
CREATE TABLE results (
  case_id              INTEGER PRIMARY KEY REFERENCES cases(id),
  ipopt_status         TEXT NOT NULL,
  status_code          INTEGER NOT NULL,
  optimal              INTEGER NOT NULL,
  iterations           INTEGER NOT NULL,
  energy               REAL,
  objective            REAL,
  tf                   REAL,
  primal_infeasibility REAL,
  dual_infeasibility   REAL,
  violation_instants   REAL,
  violation_dense      REAL,
  violations_json      TEXT NOT NULL,
  time_total           REAL,
  time_ipopt           REAL,
  time_evaluations     REAL,
  evaluations          INTEGER,
  n_variables          INTEGER,
  n_constraints        INTEGER,
  jacobian_nonzeros    INTEGER
);
CREATE TABLE iterations (
  case_id     INTEGER NOT NULL REFERENCES cases(id),
  iter        INTEGER NOT NULL,
  restoration INTEGER NOT NULL,
  objective   REAL,
  inf_pr      REAL,
  inf_du      REAL,
  mu          REAL,
  alpha_pr    REAL,
  wall        REAL
);
CREATE INDEX iterations_case ON iterations(case_id);
CREATE TABLE trajectories (
  case_id INTEGER PRIMARY KEY REFERENCES cases(id),
  joints  TEXT NOT NULL,
  npj     INTEGER NOT NULL,
  tf      REAL NOT NULL,
  x       TEXT NOT NULL,
  z_L     TEXT NOT NULL,
  z_U     TEXT NOT NULL,
  lambda  TEXT NOT NULL
);
CREATE TABLE sensitivities (
  case_id INTEGER NOT NULL REFERENCES cases(id),
  field   TEXT NOT NULL,
  value   REAL,
  method  TEXT,
  regular INTEGER NOT NULL,
  note    TEXT NOT NULL,
  PRIMARY KEY (case_id, field)
);
CREATE VIEW case_results AS SELECT * FROM cases LEFT JOIN results ON results.case_id = cases.id;
)sql";

constexpr std::array<const char*, 8> kTables = {"meta",    "studies",    "cases",        "study_cases",
                                                "results", "iterations", "trajectories", "sensitivities"};
// The columns of `cases` that are not swept fields (a swept field may not take these names).
const std::set<std::string> kFixedCaseColumns = {
    "id",         "hash",        "grid",     "study_index", "fields",
    "case_toml",  "status",      "reason",   "attempts",    "warm_start_from",
    "started_at", "finished_at", "wall_time"};

/// ISO-8601 UTC with milliseconds, e.g. 2024-05-01T12:34:56.789Z.
std::string now_utc() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[40];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  char out[48];
  std::snprintf(out, sizeof out, "%s.%03dZ", buf, static_cast<int>(ms));
  return out;
}

std::string host_name() {
  char buf[256] = {};
  if (gethostname(buf, sizeof buf - 1) != 0) return "unknown";
  return buf;
}

/// A swept field's value as SQLite stores it: numbers as INTEGER/REAL, booleans as 0/1, strings as
/// TEXT, anything else (arrays, tables, dates) as its TOML text.
struct SqlValue {
  ValueType type = ValueType::kNull;
  int64_t i = 0;
  double d = 0;
  std::string s;
};

SqlValue value_of_node(const toml::node& n) {
  SqlValue v;
  if (const auto* x = n.as_integer()) {
    v.type = ValueType::kInteger, v.i = x->get();
  } else if (const auto* x = n.as_floating_point()) {
    v.type = ValueType::kReal, v.d = x->get();
  } else if (const auto* x = n.as_boolean()) {
    v.type = ValueType::kInteger, v.i = x->get() ? 1 : 0;
  } else if (const auto* x = n.as_string()) {
    v.type = ValueType::kText, v.s = x->get();
  } else {
    std::ostringstream s;
    n.visit([&](const auto& node) { s << node; });
    v.type = ValueType::kText, v.s = s.str();
  }
  return v;
}

/// StudyCase::fields holds TOML text ("0.5", "9", "\"name\""): parse it as TOML; text that does not
/// parse is kept as it is.
SqlValue value_of_toml_text(const std::string& text) {
  try {
    const toml::table t = toml::parse("v = " + text);
    if (const toml::node* n = t.get("v")) return value_of_node(*n);
  } catch (const toml::parse_error&) {
  }
  SqlValue v;
  v.type = ValueType::kText, v.s = text;
  return v;
}

/// JSON has no NaN or infinity: non-finite numbers are written as null.
nlohmann::ordered_json num(double v) {
  return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr);
}

nlohmann::ordered_json json_of(const SqlValue& v) {
  switch (v.type) {
    case ValueType::kInteger:
      return v.i;
    case ValueType::kReal:
      return num(v.d);
    case ValueType::kText:
      return v.s;
    default:
      return nullptr;
  }
}

void bind_value(Statement& st, int i, const SqlValue& v) {
  switch (v.type) {
    case ValueType::kInteger:
      st.bind(i, v.i);
      break;
    case ValueType::kReal:
      st.bind(i, v.d);
      break;
    case ValueType::kText:
      st.bind(i, v.s);
      break;
    default:
      st.bind_null(i);
      break;
  }
}

/// The case's value of a dotted path, from its resolved TOML (null when the text is not TOML or
/// has no such key).
SqlValue value_at_path(const std::optional<toml::table>& doc, const std::string& path) {
  if (!doc) return {};
  const toml::node_view<const toml::node> n = doc->at_path(path);
  return n ? value_of_node(*n.node()) : SqlValue{};
}

std::optional<toml::table> parse_or_null(const std::string& text) {
  try {
    return toml::parse(text);
  } catch (const toml::parse_error&) {
    return std::nullopt;
  }
}

std::string json_array(const std::vector<double>& v) {
  nlohmann::ordered_json a = nlohmann::ordered_json::array();
  for (double x : v) a.push_back(num(x));
  return a.dump();
}

/// Inverse of json_array (null as NaN). Throws InputError naming the column (a damaged database).
std::vector<double> doubles_of_json(const std::string& text, const std::string& what) {
  try {
    const nlohmann::json a = nlohmann::json::parse(text);
    if (!a.is_array()) throw InputError(what + ": not a JSON array of numbers (a damaged database)");
    std::vector<double> v;
    v.reserve(a.size());
    for (const auto& x : a) v.push_back(x.is_null() ? std::numeric_limits<double>::quiet_NaN() : x.get<double>());
    return v;
  } catch (const nlohmann::json::exception& e) {
    throw InputError(what + ": not a JSON array of numbers (a damaged database): " + e.what());
  }
}


Stats stats_of(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return std::isnan(x); }), v.end());
  Stats s;
  s.count = static_cast<int>(v.size());
  if (v.empty()) {
    s.min = s.median = s.max = std::numeric_limits<double>::quiet_NaN();
    return s;
  }
  std::sort(v.begin(), v.end());
  s.min = v.front(), s.max = v.back();
  const size_t h = v.size() / 2;
  s.median = v.size() % 2 ? v[h] : 0.5 * (v[h - 1] + v[h]);
  return s;
}

int64_t case_id(sqlite3* db, const std::string& path, const std::string& hash) {
  Statement st(db, "SELECT id FROM cases WHERE hash = ?1", path);
  st.bind(1, hash);
  if (!st.step()) throw std::logic_error(path + ": no case with hash " + hash);
  return st.integer(0);
}

/// Checks that an existing database is a motopt database of our schema version.
void check_motopt_database(sqlite3* db, const std::string& path) {
  std::set<std::string> tables;
  {
    Statement st(db, "SELECT name FROM sqlite_master WHERE type = 'table'", path);
    while (st.step()) tables.insert(st.text(0));
  }
  const std::string bad = path + ": not a motopt results database";
  if (!tables.count("meta")) throw InputError(bad + " (no meta table)");
  std::map<std::string, std::string> meta;
  {
    sqlite3_stmt* raw = nullptr;
    const char* sql = "SELECT key, value FROM meta";
    if (sqlite3_prepare_v2(db, sql, -1, &raw, nullptr) != SQLITE_OK) {
      sqlite3_finalize(raw);
      throw InputError(bad + " (its meta table has no key/value columns)");
    }
    sqlite3_finalize(raw);
    Statement st(db, sql, path);
    while (st.step()) meta[st.text(0)] = st.text(1);
  }
  if (meta["application"] != kApplication)
    throw InputError(bad + (meta.count("application") ? " (application '" + meta["application"] + "')"
                                                      : " (no application in meta)"));
  const std::string& v = meta["schema_version"];
  if (v != std::to_string(kSchemaVersion))
    throw InputError(path + ": schema version " + (v.empty() ? "missing" : v) + ", this motopt reads " +
                     std::to_string(kSchemaVersion));
  for (const char* t : kTables)
    if (!tables.count(t)) throw InputError(bad + " (table '" + std::string(t) + "' is missing)");
}

void create_schema(sqlite3* db, const std::string& path) {
  exec(db, kSchemaSql, path);
  Statement st(db, "INSERT INTO meta (key, value) VALUES (?1, ?2)", path);
  st.bind(1, "application").bind(2, kApplication).run();
  st.reset();
  st.bind(1, "schema_version").bind(2, std::to_string(kSchemaVersion)).run();
}

}  // namespace

namespace {

/// `file:` URI of a path (absolute, every byte outside [A-Za-z0-9/._~-] percent-encoded).
std::string file_uri(const std::string& path) {
  std::error_code ec;
  std::filesystem::path abs = std::filesystem::absolute(path, ec);
  if (ec) abs = path;
  std::string uri = "file:";
  for (unsigned char c : abs.string()) {
    if (std::isalnum(c) || c == '/' || c == '.' || c == '_' || c == '~' || c == '-') {
      uri += static_cast<char>(c);
    } else {
      char b[4];
      std::snprintf(b, sizeof b, "%%%02X", c);
      uri += b;
    }
  }
  return uri;
}

bool exists(const std::string& path) {
  std::error_code ec;
  return std::filesystem::exists(std::filesystem::symlink_status(path, ec)) && !ec;
}

/// Settings of every connection; the read-only one also gets its bounds on values.
void configure(sqlite3* raw, const std::string& path, Access access) {
  sqlite3_extended_result_codes(raw, 1);
  // A double-quoted name that is no column is an error, not a string literal: `"motion.npj"` in a
  // query of a database whose studies never swept it must not silently read as the text.
  check(raw, sqlite3_db_config(raw, SQLITE_DBCONFIG_DQS_DML, 0, nullptr), path, "disable double-quoted strings");
  check(raw, sqlite3_db_config(raw, SQLITE_DBCONFIG_DQS_DDL, 0, nullptr), path, "disable double-quoted strings");
  // No writable_schema, no extensions, no side-effecting functions called from a file's views.
  check(raw, sqlite3_db_config(raw, SQLITE_DBCONFIG_DEFENSIVE, 1, nullptr), path, "defensive mode");
  check(raw, sqlite3_db_config(raw, SQLITE_DBCONFIG_ENABLE_LOAD_EXTENSION, 0, nullptr), path, "no extensions");
  check(raw, sqlite3_db_config(raw, SQLITE_DBCONFIG_TRUSTED_SCHEMA, 0, nullptr), path, "untrusted schema");
  check(raw, sqlite3_busy_timeout(raw, kBusyTimeoutMs), path, "busy timeout");
  if (access == Access::kReadOnly) sqlite3_limit(raw, SQLITE_LIMIT_LENGTH, kMaxValueBytes);
}

/// SQLite could not make the -shm (and -wal) of a WAL database it may only read: a read-only
/// directory.
bool cannot_make_wal_index(int rc) {
  return rc == SQLITE_READONLY_DIRECTORY || rc == SQLITE_READONLY_CANTINIT || (rc & 0xff) == SQLITE_CANTOPEN;
}

}  // namespace

Database Database::open(const std::string& path, Access access) {
  namespace fs = std::filesystem;
  const bool write = access == Access::kWrite;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (!write && !fs::exists(st)) throw InputError(path + ": no such results database");
  if (fs::is_directory(st)) throw InputError(path + ": is a directory, not a results database");
  if (fs::exists(st) && !fs::is_regular_file(st)) throw InputError(path + ": not a regular file, not a results database");
  const bool had_wal = exists(path + "-wal"), had_shm = exists(path + "-shm");
  sqlite3* raw = nullptr;
  const int flags = write ? SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE : SQLITE_OPEN_READONLY;
  int rc = sqlite3_open_v2(path.c_str(), &raw, flags, nullptr);
  Database db(raw, path);  // closes the handle if anything below throws
  if (rc != SQLITE_OK) fail(raw, rc, path, "cannot open");
  configure(raw, path, access);
  if (!write) {
    // A WAL database needs its -shm, which a read-only directory cannot hold: without a -wal (no
    // transaction waiting to be checkpointed) and with nobody able to write there, the file is
    // all there is, and `immutable=1` reads it without -shm or locks (sqlite.org/uri.html).
    rc = sqlite3_exec(raw, "SELECT count(*) FROM sqlite_master", nullptr, nullptr, nullptr);
    if (cannot_make_wal_index(sqlite3_extended_errcode(raw)) && rc != SQLITE_OK && !exists(path + "-wal")) {
      sqlite3_close_v2(raw);
      db.db_ = raw = nullptr;
      rc = sqlite3_open_v2((file_uri(path) + "?mode=ro&immutable=1").c_str(), &raw,
                           SQLITE_OPEN_READONLY | SQLITE_OPEN_URI, nullptr);
      db.db_ = raw;
      if (rc != SQLITE_OK) fail(raw, rc, path, "cannot open");
      configure(raw, path, access);
    } else {
      // A read-only connection cannot checkpoint, so as the last one it leaves the -wal and -shm
      // it made: close() removes them as SQLite would (see there).
      db.remove_sidecars_ = !had_wal && !had_shm;
    }
  }
  if (write) exec(raw, "PRAGMA foreign_keys = ON", path);
  const bool writable = sqlite3_db_readonly(raw, "main") == 0;
  if (!writable && write) throw InputError(path + ": cannot write the results database (read-only)");
  {
    // Under the write lock: nobody creates the tables between our check and our creation, and a
    // database another process holds is reported now rather than at the first result.
    Transaction tx(raw, path, write);
    int objects = 0;
    {
      Statement q(raw, "SELECT count(*) FROM sqlite_master", path);
      if (q.step()) objects = static_cast<int>(q.integer(0));
    }
    if (objects == 0) {
      if (!write) throw InputError(path + ": not a motopt results database (empty file)");
      create_schema(raw, path);
    } else {
      check_motopt_database(raw, path);
    }
    tx.commit();
  }
  if (write) {
    Statement q(raw, "PRAGMA journal_mode = WAL", path);
    if (!q.step() || lower(q.text(0)) != "wal")
      throw InputError(path + ": cannot switch the database to WAL journal mode");
  }
  return db;
}

void Database::close() {
  if (!db_) return;
  sqlite3_close_v2(db_);
  db_ = nullptr;
  if (!remove_sidecars_ || !exists(path_ + "-wal") || exists(path_ + "-journal")) return;
  // The -wal and -shm our read-only connection made: a read-write connection that only reads
  // deletes them on close, as the last connection always does, and leaves them when another
  // connection (a runner) still has the database open. It writes nothing to a WAL that is empty.
  sqlite3* rw = nullptr;
  if (sqlite3_open_v2(path_.c_str(), &rw, SQLITE_OPEN_READWRITE, nullptr) == SQLITE_OK &&
      sqlite3_db_readonly(rw, "main") == 0)
    sqlite3_exec(rw, "SELECT count(*) FROM sqlite_master", nullptr, nullptr, nullptr);
  sqlite3_close_v2(rw);
}

Database::~Database() { close(); }

Database::Database(Database&& o) noexcept
    : db_(o.db_), path_(std::move(o.path_)), remove_sidecars_(o.remove_sidecars_) {
  o.db_ = nullptr;
}

Database& Database::operator=(Database&& o) noexcept {
  if (this != &o) {
    close();
    db_ = o.db_;
    path_ = std::move(o.path_);
    remove_sidecars_ = o.remove_sidecars_;
    o.db_ = nullptr;
  }
  return *this;
}

int64_t Database::begin_study(const study::Study& s) {
  Transaction tx(db_, path_);
  // The same study run again (a resume, or a finished study checked once more) keeps its row;
  // changed robot files or another motopt version give other hashes, hence a new row.
  Statement same(db_, "SELECT id FROM studies WHERE name = ?1 AND file = ?2 AND text = ?3 ORDER BY id", path_);
  same.bind(1, s.name).bind(2, s.file).bind(3, s.text);
  std::vector<int64_t> candidates;
  while (same.step()) candidates.push_back(same.integer(0));
  for (const int64_t id : candidates) {
    Statement linked(db_,
                     "SELECT sc.study_index, c.hash FROM study_cases sc JOIN cases c ON c.id = sc.case_id "
                     "WHERE sc.study_id = ?1 ORDER BY sc.study_index",
                     path_);
    linked.bind(1, id);
    size_t k = 0;
    bool equal = true;
    while (equal && linked.step()) {
      equal = k < s.cases.size() && linked.integer(0) == s.cases[k].index && linked.text(1) == s.cases[k].hash;
      ++k;
    }
    if (equal && (k == s.cases.size() || k == 0)) {  // k = 0: a run stopped before registering
      tx.commit();
      return id;
    }
  }
  Statement st(db_,
               "INSERT INTO studies (name, file, description, text, motopt_version, git_commit, host, started_at) "
               "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)",
               path_);
  st.bind(1, s.name).bind(2, s.file).bind(3, s.description).bind(4, s.text).bind(5, kVersion).bind(6, kGitCommit);
  st.bind(7, host_name()).bind(8, now_utc()).run();
  const int64_t id = sqlite3_last_insert_rowid(db_);
  tx.commit();
  return id;
}

void Database::ensure_swept_columns(const study::Study& s) {
  std::map<std::string, std::string> existing;  // lower-case name → name
  {
    Statement st(db_, "PRAGMA table_info(cases)", path_);
    while (st.step()) existing[lower(st.text(1))] = st.text(1);
  }
  std::vector<std::string> added;
  for (const auto& field : s.swept_fields) {
    if (field.empty() || field.find('\0') != std::string::npos)
      throw InputError(s.file + ": swept field '" + field + "': not a usable column name");
    if (kFixedCaseColumns.count(lower(field)))
      throw InputError(s.file + ": swept field '" + field + "' has the name of a column of table cases");
    const auto it = existing.find(lower(field));
    if (it != existing.end()) {
      if (it->second != field)
        throw InputError(s.file + ": swept field '" + field + "' differs only in case from column '" + it->second +
                         "' (SQLite column names ignore case)");
      continue;
    }
    // No type: values keep the storage class they are bound with (INTEGER, REAL or TEXT).
    exec(db_, "ALTER TABLE cases ADD COLUMN " + quote_identifier(field), path_);
    existing[lower(field)] = field;
    added.push_back(field);
  }
  if (added.empty()) return;
  // Cases stored before hold the new fields too (their base values): fill them in from each
  // case's resolved TOML, read once.
  std::string set_sql;
  for (size_t k = 0; k < added.size(); ++k)
    set_sql += (k ? ", " : "") + quote_identifier(added[k]) + " = ?" + std::to_string(k + 1);
  const int id_param = static_cast<int>(added.size()) + 1;
  std::vector<std::pair<int64_t, std::vector<SqlValue>>> fill;  // read all first, then write
  {
    Statement st(db_, "SELECT id, case_toml FROM cases", path_);
    while (st.step()) {
      const std::optional<toml::table> doc = parse_or_null(st.text(1));
      if (!doc) continue;
      std::vector<SqlValue> values;
      for (const auto& field : added) values.push_back(value_at_path(doc, field));
      fill.emplace_back(st.integer(0), std::move(values));
    }
  }
  Statement up(db_, "UPDATE cases SET " + set_sql + " WHERE id = ?" + std::to_string(id_param), path_);
  for (const auto& [id, values] : fill) {
    for (size_t k = 0; k < values.size(); ++k) bind_value(up, static_cast<int>(k) + 1, values[k]);
    up.bind(id_param, id).run();
    up.reset();
  }
}

void Database::register_cases(int64_t study_id, const study::Study& s) {
  Transaction tx(db_, path_);
  ensure_swept_columns(s);
  Statement insert(db_,
                   "INSERT INTO cases (hash, grid, study_index, fields, case_toml) VALUES (?1, ?2, ?3, ?4, ?5) "
                   "ON CONFLICT (hash) DO NOTHING",
                   path_);
  Statement link(db_,
                 "INSERT INTO study_cases (study_id, case_id, grid, study_index, fields) VALUES (?1, ?2, ?3, ?4, ?5) "
                 "ON CONFLICT DO NOTHING",
                 path_);
  std::string set_sql;
  for (size_t k = 0; k < s.swept_fields.size(); ++k) {
    const std::string col = quote_identifier(s.swept_fields[k]);
    const std::string p = "?" + std::to_string(k + 1);
    set_sql += (k ? ", " : "") + col + " = coalesce(" + p + ", " + col + ")";
  }
  const int id_param = static_cast<int>(s.swept_fields.size()) + 1;
  std::optional<Statement> update;
  if (!s.swept_fields.empty())
    update.emplace(db_, "UPDATE cases SET " + set_sql + " WHERE id = ?" + std::to_string(id_param), path_);

  for (const auto& c : s.cases) {
    std::map<std::string, SqlValue> values;
    nlohmann::ordered_json fields = nlohmann::ordered_json::object();
    for (const auto& [k, text] : c.fields) {
      values[k] = value_of_toml_text(text);
      fields[k] = json_of(values[k]);
    }
    const std::string fields_json = fields.dump();
    insert.bind(1, c.hash).bind(2, c.grid).bind(3, c.index).bind(4, fields_json).bind(5, c.case_toml).run();
    insert.reset();
    const int64_t id = case_id(db_, path_, c.hash);
    link.bind(1, study_id).bind(2, id).bind(3, c.grid).bind(4, c.index).bind(5, fields_json).run();
    link.reset();
    if (update) {
      // Fields the case's grid does not sweep hold the case's (base) value of that field.
      std::optional<toml::table> doc;
      bool parsed = false;
      for (size_t k = 0; k < s.swept_fields.size(); ++k) {
        const auto it = values.find(s.swept_fields[k]);
        if (it != values.end()) {
          bind_value(*update, static_cast<int>(k) + 1, it->second);
          continue;
        }
        if (!parsed) doc = parse_or_null(c.case_toml), parsed = true;
        bind_value(*update, static_cast<int>(k) + 1, value_at_path(doc, s.swept_fields[k]));
      }
      update->bind(id_param, id).run();
      update->reset();
    }
  }
  tx.commit();
}

int Database::reset_running() {
  Statement st(db_, "UPDATE cases SET status = 'pending' WHERE status = 'running'", path_);
  st.run();
  return sqlite3_changes(db_);
}

std::optional<std::string> Database::status(const std::string& hash) {
  Statement st(db_, "SELECT status FROM cases WHERE hash = ?1", path_);
  st.bind(1, hash);
  if (!st.step()) return std::nullopt;
  return st.text(0);
}

void Database::mark_running(const std::string& hash) {
  Statement st(db_,
               "UPDATE cases SET status = 'running', attempts = attempts + 1, started_at = ?2, finished_at = NULL "
               "WHERE hash = ?1",
               path_);
  st.bind(1, hash).bind(2, now_utc()).run();
  if (sqlite3_changes(db_) == 0) throw std::logic_error(path_ + ": mark_running: no case with hash " + hash);
}

void Database::mark_pending(const std::string& hash) {
  Statement st(db_, "UPDATE cases SET status = 'pending' WHERE hash = ?1", path_);
  st.bind(1, hash).run();
  if (sqlite3_changes(db_) == 0) throw std::logic_error(path_ + ": mark_pending: no case with hash " + hash);
}

void Database::record_result(const std::string& hash, const solver::SolveResult& r,
                             const std::vector<std::string>& joints, int npj, const std::string& warm_start_from,
                             double wall_seconds) {
  Transaction tx(db_, path_);
  const int64_t id = case_id(db_, path_, hash);
  for (const char* table : kResultTables) {
    Statement del(db_, std::string("DELETE FROM ") + table + " WHERE case_id = ?1", path_);
    del.bind(1, id).run();
  }

  double worst_instants = 0.0, worst_dense = 0.0;
  nlohmann::ordered_json by_family = nlohmann::ordered_json::object();
  for (const problem::FamilyViolation& v : r.violations) {
    worst_instants = std::max(worst_instants, v.at_instants);
    worst_dense = std::max(worst_dense, v.dense);
    by_family[v.family] = {{"at_instants", num(v.at_instants)}, {"dense", num(v.dense)}};
  }
  {
    Statement st(
        db_,
        "INSERT INTO results (case_id, ipopt_status, status_code, optimal, iterations, energy, objective, tf, "
        "primal_infeasibility, dual_infeasibility, violation_instants, violation_dense, violations_json, "
        "time_total, time_ipopt, time_evaluations, evaluations, n_variables, n_constraints, jacobian_nonzeros) "
        "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, ?19, ?20)",
        path_);
    st.bind(1, id).bind(2, r.status).bind(3, r.status_code).bind(4, r.optimal).bind(5, r.iterations);
    st.bind(6, r.energy)
        .bind(7, r.objective)
        .bind(8, r.tf)
        .bind(9, r.primal_infeasibility)
        .bind(10, r.dual_infeasibility);
    st.bind(11, worst_instants).bind(12, worst_dense).bind(13, by_family.dump());
    st.bind(14, r.time_total).bind(15, r.time_ipopt).bind(16, r.time_evaluations).bind(17, r.evaluations);
    st.bind(18, r.n).bind(19, r.m).bind(20, r.nnz_jacobian).run();
  }
  {
    Statement st(db_,
                 "INSERT INTO iterations (case_id, iter, restoration, objective, inf_pr, inf_du, mu, alpha_pr, wall) "
                 "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9)",
                 path_);
    for (const auto& it : r.log) {
      st.bind(1, id).bind(2, it.iter).bind(3, it.restoration).bind(4, it.objective).bind(5, it.inf_pr);
      st.bind(6, it.inf_du).bind(7, it.mu).bind(8, it.alpha_pr).bind(9, it.wall).run();
      st.reset();
    }
  }
  {
    Statement st(db_,
                 "INSERT INTO trajectories (case_id, joints, npj, tf, x, z_L, z_U, lambda) "
                 "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)",
                 path_);
    st.bind(1, id).bind(2, nlohmann::json(joints).dump()).bind(3, npj).bind(4, r.tf).bind(5, json_array(r.x));
    st.bind(6, json_array(r.z_L)).bind(7, json_array(r.z_U)).bind(8, json_array(r.lambda)).run();
  }
  {
    // A field listed twice keeps its last value (solver::sensitivities lists each once).
    Statement st(db_,
                 "INSERT OR REPLACE INTO sensitivities (case_id, field, value, method, regular, note) "
                 "VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
                 path_);
    for (const solver::Sensitivity& x : r.sensitivities) {
      st.bind(1, id).bind(2, x.field).bind(3, x.value).bind_or_null(4, x.method).bind(5, x.regular).bind(6, x.note).run();
      st.reset();
    }
  }
  {
    Statement st(
        db_,
        "UPDATE cases SET status = 'done', reason = NULL, warm_start_from = ?2, finished_at = ?3, wall_time = ?4 "
        "WHERE id = ?1",
        path_);
    st.bind(1, id).bind_or_null(2, warm_start_from).bind(3, now_utc()).bind(4, wall_seconds).run();
  }
  tx.commit();
}

void Database::record_failure(const std::string& hash, const std::string& reason, double wall_seconds) {
  Transaction tx(db_, path_);
  const int64_t id = case_id(db_, path_, hash);
  for (const char* table : kResultTables) {
    Statement del(db_, std::string("DELETE FROM ") + table + " WHERE case_id = ?1", path_);
    del.bind(1, id).run();
  }
  Statement st(
      db_,
      "UPDATE cases SET status = 'failed', reason = ?2, warm_start_from = NULL, finished_at = ?3, wall_time = ?4 "
      "WHERE id = ?1",
      path_);
  st.bind(1, id).bind(2, reason).bind(3, now_utc()).bind(4, wall_seconds).run();
  tx.commit();
}

std::optional<solver::WarmStart> Database::warm_start(const std::string& hash) {
  Statement st(db_,
               "SELECT t.x, t.z_L, t.z_U, t.lambda FROM trajectories t JOIN cases c ON c.id = t.case_id "
               "WHERE c.hash = ?1 AND c.status = 'done'",
               path_);
  st.bind(1, hash);
  if (!st.step()) return std::nullopt;
  const std::string where = path_ + ": case " + hash + ": trajectories.";
  solver::WarmStart w;
  w.x = doubles_of_json(st.text(0), where + "x");
  w.z_L = doubles_of_json(st.text(1), where + "z_L");
  w.z_U = doubles_of_json(st.text(2), where + "z_U");
  w.lambda = doubles_of_json(st.text(3), where + "lambda");
  return w;
}

namespace {

// PRAGMAs a query may use, as a statement or a table-valued function (pragma_table_info('cases')):
// those that describe a table named by their argument, and those that read a setting when given
// no value. Any other (wal_checkpoint, optimize, integrity_check, …) does work or writes.
const std::set<std::string> kTablePragmas = {"table_info", "table_xinfo", "index_list",
                                             "index_info", "index_xinfo", "foreign_key_list"};
const std::set<std::string> kSettingPragmas = {"journal_mode", "foreign_keys",   "user_version", "application_id",
                                               "schema_version", "page_size",    "page_count",   "encoding"};

/// What a query's statement is refused for, for the message ("" while nothing was).
struct QueryGuard {
  std::string refused;
  std::chrono::steady_clock::time_point deadline;
  bool timed_out = false;
  bool stopped = false;  // by SIGINT/SIGTERM
};

const char* action_name(int code) {
  switch (code) {
    case SQLITE_ATTACH: return "ATTACH";
    case SQLITE_DETACH: return "DETACH";
    case SQLITE_PRAGMA: return "PRAGMA";
    case SQLITE_TRANSACTION: return "a transaction";
    case SQLITE_SAVEPOINT: return "a savepoint";
    case SQLITE_INSERT: return "INSERT";
    case SQLITE_UPDATE: return "UPDATE";
    case SQLITE_DELETE: return "DELETE";
    case SQLITE_REINDEX: return "REINDEX";
    case SQLITE_ANALYZE: return "ANALYZE";
    default: return "a statement that is not a SELECT";
  }
}

/// Allows what a SELECT needs and nothing else (sqlite.org/c3ref/set_authorizer.html).
int authorize(void* user, int code, const char* a, const char* b, const char*, const char*) {
  auto* g = static_cast<QueryGuard*>(user);
  const std::string x = a ? a : "", y = b ? b : "";
  switch (code) {
    case SQLITE_SELECT:
    case SQLITE_READ:
    case SQLITE_RECURSIVE:
      return SQLITE_OK;
    case SQLITE_FUNCTION:
      if (lower(y) != "load_extension") return SQLITE_OK;
      g->refused = "function load_extension";
      return SQLITE_DENY;
    case SQLITE_PRAGMA:
      if (kTablePragmas.count(lower(x)) || (b == nullptr && kSettingPragmas.count(lower(x)))) return SQLITE_OK;
      g->refused = "PRAGMA " + x + (b ? " = " + y : std::string());
      return SQLITE_DENY;
    case SQLITE_UPDATE:
      // `SELECT *` over a table-valued function (json_each, pragma_table_info) asks for this while
      // it lists the columns; no statement can change sqlite_master (SQLite refuses, defensive
      // mode), and sqlite3_stmt_readonly catches any real write.
      if (lower(x) == "sqlite_master" || lower(x) == "sqlite_temp_master") return SQLITE_OK;
      [[fallthrough]];
    default:
      if (g->refused.empty()) g->refused = action_name(code);
      return SQLITE_DENY;
  }
}

int past_deadline(void* user) {
  auto* g = static_cast<QueryGuard*>(user);
  if (stop_signal()) {  // Ctrl-C or SIGTERM: the command ends with 130
    g->stopped = true;
    return 1;
  }
  if (std::chrono::steady_clock::now() < g->deadline) return 0;
  g->timed_out = true;
  return 1;  // interrupts the statement: SQLITE_INTERRUPT
}

/// A result code that is the database's fault (locked, corrupt, not a database), not the SQL's.
bool database_fault(int rc) {
  const int primary = rc & 0xff;
  return primary == SQLITE_BUSY || primary == SQLITE_LOCKED || primary == SQLITE_CORRUPT || primary == SQLITE_NOTADB;
}

/// The first word of a statement, upper-case ("DROP", "VACUUM"), for the message.
std::string first_keyword(const char* sql) {
  std::string w;
  for (const char* p = sql; *p; ++p) {
    if (std::isalpha(static_cast<unsigned char>(*p)))
      w += static_cast<char>(std::toupper(static_cast<unsigned char>(*p)));
    else if (!w.empty())
      break;
  }
  return w.empty() ? "the statement" : w;
}

}  // namespace

QueryTable Database::query(const std::string& sql, const QueryLimits& limits) {
  if (!(limits.timeout > 0) || !std::isfinite(limits.timeout))
    throw InputError("--timeout: must be a positive number of seconds");
  if (limits.max_rows < 1) throw InputError("--max-rows: must be ≥ 1");
  QueryGuard guard;
  auto refused = [&](const std::string& why) {
    return InputError(path_ + ": query refused: " + why + " (query runs one read-only SELECT or WITH … SELECT)");
  };
  // "DROP is not a read-only SELECT", "SELECT needs function load_extension".
  auto denied = [&](const char* sql) {
    const std::string k = first_keyword(sql);
    return refused(k == "SELECT" || k == "WITH" || k == "VALUES" ? k + " needs " + guard.refused
                                                                   : k + " is not a read-only SELECT");
  };
  guard.deadline = std::chrono::steady_clock::now() +
                   std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                       std::chrono::duration<double>(std::min(limits.timeout, 1e9)));
  // Both hooks only while the user's SQL is prepared and run (the writer's own statements do not
  // pass through here).
  sqlite3_set_authorizer(db_, authorize, &guard);
  sqlite3_progress_handler(db_, 1000, past_deadline, &guard);
  struct Unhook {
    sqlite3* db;
    ~Unhook() {
      sqlite3_set_authorizer(db, nullptr, nullptr);
      sqlite3_progress_handler(db, 0, nullptr, nullptr);
    }
  } unhook{db_};
  using Stmt = std::unique_ptr<sqlite3_stmt, int (*)(sqlite3_stmt*)>;
  auto prepare = [&](const char*& next, const char* end) -> Stmt {
    sqlite3_stmt* raw = nullptr;
    const char* start = next;
    const int rc = sqlite3_prepare_v2(db_, next, static_cast<int>(end - next), &raw, &next);
    Stmt s(raw, sqlite3_finalize);
    if (rc == SQLITE_OK) return s;
    if (!guard.refused.empty()) throw denied(start);
    if (database_fault(rc)) fail(db_, rc, path_, "query");
    throw InputError(path_ + ": SQL error: " + sqlite3_errmsg(db_));
  };
  const char* next = sql.c_str();
  const char* end = next + sql.size();
  Stmt stmt(nullptr, sqlite3_finalize);
  while (!stmt && next < end) stmt = prepare(next, end);  // skips whitespace, comments and ';'
  if (!stmt) throw InputError(path_ + ": SQL error: empty statement");
  if (!sqlite3_stmt_readonly(stmt.get()))
    throw refused(first_keyword(sqlite3_sql(stmt.get())) + " is not a read-only SELECT");
  while (next < end) {
    bool second = false;
    try {
      second = prepare(next, end) != nullptr;
    } catch (const InputError&) {
      second = true;  // whatever follows, it is a second statement
    }
    if (second) throw refused("a second statement follows the first");
  }

  sqlite3_stmt* raw = stmt.get();
  const int ncol = sqlite3_column_count(raw);
  QueryTable t;
  for (int c = 0; c < ncol; ++c) t.columns.emplace_back(sqlite3_column_name(raw, c));
  int64_t bytes = 0;
  for (;;) {
    const int step = sqlite3_step(raw);
    if (step == SQLITE_DONE) break;
    if (step != SQLITE_ROW) {
      if (guard.stopped) throw InputError(path_ + ": query stopped by a signal");
      if (guard.timed_out)
        throw InputError(path_ + ": query stopped after the " + toml_util::number_text(limits.timeout) + " s limit (--timeout)");
      if (!guard.refused.empty()) throw denied(sqlite3_sql(raw));
      if (database_fault(step)) fail(db_, step, path_, "query");
      throw InputError(path_ + ": SQL error: " + sqlite3_errmsg(db_));
    }
    if (static_cast<int64_t>(t.rows.size()) >= limits.max_rows)
      throw InputError(path_ + ": query returns more than " + std::to_string(limits.max_rows) +
                       " rows (--max-rows; or add a LIMIT)");
    std::vector<std::optional<std::string>> row;
    std::vector<ValueType> types;
    for (int c = 0; c < ncol; ++c) {
      switch (sqlite3_column_type(raw, c)) {
        case SQLITE_NULL:
          row.emplace_back(std::nullopt), types.push_back(ValueType::kNull);
          break;
        case SQLITE_INTEGER:
          row.emplace_back(std::to_string(sqlite3_column_int64(raw, c))), types.push_back(ValueType::kInteger);
          break;
        case SQLITE_FLOAT:
          row.emplace_back(toml_util::number_text(sqlite3_column_double(raw, c))), types.push_back(ValueType::kReal);
          break;
        case SQLITE_BLOB: {
          const auto* p = static_cast<const unsigned char*>(sqlite3_column_blob(raw, c));
          const int n = sqlite3_column_bytes(raw, c);
          std::string hex = "x'";
          char b[3];
          for (int k = 0; k < n; ++k) std::snprintf(b, sizeof b, "%02x", p[k]), hex += b;
          row.emplace_back(hex + "'"), types.push_back(ValueType::kBlob);
          break;
        }
        default: {
          const auto* p = sqlite3_column_text(raw, c);
          row.emplace_back(
              std::string(reinterpret_cast<const char*>(p), static_cast<size_t>(sqlite3_column_bytes(raw, c))));
          types.push_back(ValueType::kText);
        }
      }
    }
    for (const auto& v : row) bytes += 48 + static_cast<int64_t>(v ? v->size() : 0);
    if (bytes > kMaxQueryBytes)
      throw InputError(path_ + ": query result exceeds " + std::to_string(kMaxQueryBytes >> 20) +
                       " MiB (select fewer rows or columns)");
    t.rows.push_back(std::move(row));
    t.types.push_back(std::move(types));
  }
  return t;
}

std::vector<StudySummary> Database::study_summaries() {
  std::vector<StudySummary> out;
  {
    Statement st(
        db_,
        "SELECT id, name, file, description, started_at, motopt_version, git_commit, host FROM studies ORDER BY id",
        path_);
    while (st.step()) {
      StudySummary s;
      s.id = st.integer(0);
      s.name = st.text(1), s.file = st.text(2), s.description = st.text(3), s.started_at = st.text(4);
      s.motopt_version = st.text(5), s.git_commit = st.text(6), s.host = st.text(7);
      out.push_back(std::move(s));
    }
  }
  Statement by_status(db_,
                      "SELECT c.status, count(DISTINCT c.id) FROM study_cases sc JOIN cases c ON c.id = sc.case_id "
                      "WHERE sc.study_id = ?1 GROUP BY c.status",
                      path_);
  Statement by_grid(
      db_, "SELECT grid, count(*) FROM study_cases WHERE study_id = ?1 GROUP BY grid ORDER BY min(study_index)", path_);
  Statement done(
      db_,
      "SELECT r.optimal, r.energy, r.iterations, r.time_total FROM results r JOIN cases c ON c.id = r.case_id "
      "WHERE c.status = 'done' AND c.id IN (SELECT case_id FROM study_cases WHERE study_id = ?1)",
      path_);
  for (auto& s : out) {
    by_status.bind(1, s.id);
    while (by_status.step()) {
      s.by_status[by_status.text(0)] = static_cast<int>(by_status.integer(1));
      s.cases += static_cast<int>(by_status.integer(1));
    }
    by_status.reset();
    by_grid.bind(1, s.id);
    while (by_grid.step()) s.grids.emplace_back(by_grid.text(0), static_cast<int>(by_grid.integer(1)));
    by_grid.reset();
    std::vector<double> energy, iterations, time;
    done.bind(1, s.id);
    while (done.step()) {
      s.optimal += done.integer(0) != 0 ? 1 : 0;
      energy.push_back(done.real(1));
      iterations.push_back(done.real(2));
      time.push_back(done.real(3));
    }
    done.reset();
    s.energy = stats_of(energy);
    s.iterations = stats_of(iterations);
    s.time_total = stats_of(time);
  }
  return out;
}

StoredCase Database::find_case(const std::string& key) {
  const bool digits =
      !key.empty() && std::all_of(key.begin(), key.end(), [](unsigned char c) { return std::isdigit(c); });
  const bool hex =
      !key.empty() && std::all_of(key.begin(), key.end(), [](unsigned char c) { return std::isxdigit(c); });
  const bool prefix = hex && key.size() >= kMinHashPrefix;
  if (!digits && !prefix)
    throw InputError(path_ + ": case '" + key + "': expected a case id or at least " + std::to_string(kMinHashPrefix) +
                     " hex digits of its hash");
  std::vector<int64_t> ids;
  if (digits) {
    Statement st(db_, "SELECT id FROM cases WHERE id = ?1", path_);
    int64_t id = 0;
    const auto r = std::from_chars(key.data(), key.data() + key.size(), id);
    if (r.ec == std::errc()) {
      st.bind(1, id);
      if (st.step()) ids.push_back(st.integer(0));
    }
  }
  if (prefix) {
    const std::string p = lower(key);
    Statement st(db_, "SELECT id FROM cases WHERE substr(hash, 1, length(?1)) = ?1 ORDER BY id LIMIT 6", path_);
    st.bind(1, p);
    while (st.step())
      if (std::find(ids.begin(), ids.end(), st.integer(0)) == ids.end()) ids.push_back(st.integer(0));
  }
  if (ids.empty()) throw InputError(path_ + ": no case with id or hash prefix '" + key + "'");
  if (ids.size() > 1) {
    std::string list;
    for (size_t k = 0; k < ids.size() && k < 5; ++k) list += (k ? ", " : "") + std::to_string(ids[k]);
    throw InputError(path_ + ": case '" + key + "' is ambiguous: it matches cases " + list +
                     (ids.size() > 5 ? ", …" : "") + " (give more hash digits or the id)");
  }
  StoredCase c;
  {
    Statement st(db_, "SELECT id, hash, grid, status, case_toml, fields FROM cases WHERE id = ?1", path_);
    st.bind(1, ids.front());
    if (!st.step()) throw std::logic_error(path_ + ": case vanished during find_case");
    c.id = st.integer(0), c.hash = st.text(1), c.grid = st.text(2), c.status = st.text(3), c.case_toml = st.text(4);
    c.fields = st.text(5);
  }
  {
    Statement st(db_,
                 "SELECT s.name FROM study_cases sc JOIN studies s ON s.id = sc.study_id WHERE sc.case_id = ?1 "
                 "ORDER BY s.id LIMIT 1",
                 path_);
    st.bind(1, c.id);
    if (st.step()) c.study = st.text(0);
  }
  {
    Statement st(db_, "SELECT ipopt_status, iterations, energy, objective, tf FROM results WHERE case_id = ?1", path_);
    st.bind(1, c.id);
    if (st.step()) {
      StoredCase::Result r;
      r.ipopt_status = st.text(0);
      r.iterations = static_cast<int>(st.integer(1));
      auto real_or_null = [&](int col) { return st.is_null(col) ? std::nullopt : std::optional<double>(st.real(col)); };
      r.energy = real_or_null(2), r.objective = real_or_null(3), r.tf = real_or_null(4);
      c.result = r;
    }
  }
  Statement st(db_, "SELECT joints, npj, tf, x FROM trajectories WHERE case_id = ?1", path_);
  st.bind(1, c.id);
  if (st.step()) {
    StoredCase::Trajectory t;
    const std::string where = path_ + ": case " + std::to_string(c.id) + ": trajectories.";
    try {
      t.joints = nlohmann::json::parse(st.text(0)).get<std::vector<std::string>>();
    } catch (const nlohmann::json::exception& e) {
      throw InputError(where + "joints: not a JSON array of names (a damaged database): " + e.what());
    }
    t.npj = static_cast<int>(st.integer(1));
    t.tf = st.real(2);
    t.x = doubles_of_json(st.text(3), where + "x");
    if (!std::all_of(t.x.begin(), t.x.end(), [](double v) { return std::isfinite(v); }))
      throw InputError(where + "x: holds a value that is not a finite number (a damaged database)");
    c.trajectory = std::move(t);
  }
  Statement sens(db_, "SELECT field, value, method, regular, note FROM sensitivities WHERE case_id = ?1 ORDER BY field",
                 path_);
  sens.bind(1, c.id);
  while (sens.step())
    c.sensitivities.push_back({sens.text(0), sens.real(1), sens.text(2), sens.integer(3) != 0, sens.text(4)});
  return c;
}

std::vector<solver::IterationLog> Database::iteration_log(int64_t case_id) {
  Statement st(db_,
               "SELECT iter, restoration, objective, inf_pr, inf_du, mu, alpha_pr, wall FROM iterations "
               "WHERE case_id = ?1 ORDER BY rowid",
               path_);
  st.bind(1, case_id);
  std::vector<solver::IterationLog> log;
  while (st.step()) {
    solver::IterationLog it;
    it.iter = static_cast<int>(st.integer(0));
    it.restoration = st.integer(1) != 0;
    it.objective = st.real(2), it.inf_pr = st.real(3), it.inf_du = st.real(4), it.mu = st.real(5);
    it.alpha_pr = st.real(6), it.wall = st.real(7);
    log.push_back(it);
  }
  return log;
}

void Database::add_swept_columns(const std::vector<std::string>& fields, const std::string& origin) {
  study::Study s;
  s.file = origin;
  s.swept_fields = fields;
  ensure_swept_columns(s);
}

void Database::fill_swept_columns(int64_t id, const std::vector<std::string>& fields) {
  if (fields.empty()) return;
  std::optional<toml::table> doc;
  {
    Statement st(db_, "SELECT case_toml FROM cases WHERE id = ?1", path_);
    st.bind(1, id);
    if (!st.step()) throw std::logic_error(path_ + ": fill_swept_columns: no case with id " + std::to_string(id));
    doc = parse_or_null(st.text(0));
  }
  std::string set_sql;
  for (size_t k = 0; k < fields.size(); ++k)
    set_sql += (k ? ", " : "") + quote_identifier(fields[k]) + " = ?" + std::to_string(k + 1);
  const int id_param = static_cast<int>(fields.size()) + 1;
  Statement up(db_, "UPDATE cases SET " + set_sql + " WHERE id = ?" + std::to_string(id_param), path_);
  for (size_t k = 0; k < fields.size(); ++k) bind_value(up, static_cast<int>(k) + 1, value_at_path(doc, fields[k]));
  up.bind(id_param, id).run();
}

}  // namespace motopt::store
