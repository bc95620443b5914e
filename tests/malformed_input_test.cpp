// Issue 9's acceptance table: malformed inputs to every file motopt reads (URDF, actuator sidecar,
// case, study, --set, state JSON, results database, SQL), each run as a `motopt` process. A row
// asserts the exit status and, for exit 2, ONE stderr line `motopt: error: …` naming the file and the
// key or element; a row that touches a database asserts its folder byte-for-byte unchanged (no
// -wal/-shm/-journal appeared, no VACUUM INTO or ATTACH target). A second test runs every input
// through every command it fits and accepts only the documented exit statuses (0, 2, 3, 4, 130);
// a third holds a database in use by a real `motopt run` and opens it under other names.
//
// Every process runs under coreutils `timeout` (a hang fails the row instead of blocking CI) and a
// 4 GB address-space limit (an unbounded allocation fails as bad_alloc instead of taking the
// machine). Static fixtures are tests/data/malformed/ (each names its defect in its first line);
// hostile ones (huge, binary, NUL bytes, FIFOs, symlink loops, directories) are made at run time.
#include <fcntl.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "cli_util.hpp"
#include "model/model.hpp"
#include "problem/case.hpp"
#include "problem/motion_problem.hpp"
#include "solver/solve.hpp"
#include "store/database.hpp"
#include "study/study.hpp"

namespace motopt {
namespace {

namespace fs = std::filesystem;
using test::RunResult;
using test::shell_quote;
using test::slurp;

/// Seconds a row may take before `timeout` kills it: every input fails at parse time, and an input
/// that is accidentally valid solves a tiny case in well under a second.
constexpr int kLimit = 60;
/// Rows whose input blocks an unfixed motopt (a FIFO opened for reading, a query that never ends):
/// a fixed motopt refuses them at once, so a short limit keeps the failing run short.
constexpr int kShortLimit = 5;
/// Rows a fixed motopt ends by a limit of its own (a query's time or row limit, a study's count of
/// cases), which must fire first.
constexpr int kOwnLimit = 20;
/// Address-space limit of every process, KiB (ulimit -v): 4 GB.
constexpr long kAddressSpaceKiB = 4L * 1024 * 1024;

/// Expected outcomes besides a plain exit status.
constexpr int kUsage = -10;          // exit 2 with the usage text (no subcommand, unknown subcommand)
constexpr int kErrorOrFinite = -11;  // exit 2 naming the file, or exit 0 with only finite numbers

struct Row {
  std::string name;                       // gtest name: [a-z0-9_]
  std::string args;                       // shell text after `motopt`, with the placeholders below
  int exit;                               // expected exit status, or kUsage / kErrorOrFinite
  std::vector<std::string> must_contain;  // in the error line (exit 2) or stdout (exit 0)
  std::string db;                         // database variant copied to {DB} and checked unchanged, or ""
  int limit = kLimit;                     // s
};

// Placeholders: {D} the static fixtures (relative to the source dir, where motopt runs), {AD} the
// same absolute, {TINY} the tiny valid case, {TSTUDY} the tiny valid study, {ZERO} a zero state,
// {P2} robots/planar2.urdf, {T} the run-time fixtures, {SC} URDF copies next to the static sidecars,
// {OUT} an empty per-row folder, {DB} the row's database copy, {DBDIR} its folder, {DBNAME} its
// file name, {OTHER} a second good database in {DBDIR}.

std::string clip(const std::string& s, size_t n = 400) {
  return s.size() <= n ? s : s.substr(0, n) + "… (" + std::to_string(s.size()) + " bytes)";
}

void PrintTo(const Row& r, std::ostream* os) { *os << r.name << ": motopt " << clip(r.args, 200); }

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size())) s.replace(at, from.size(), to);
  return s;
}

/// Like test::run_motopt (from the source dir, no stdin), under `timeout LIMIT` and `ulimit -v`.
RunResult run_limited(const std::string& args, int limit) {
  static std::atomic<int> counter{0};
  const std::string stem = "motopt_malformed_" + std::to_string(::getpid()) + "_" + std::to_string(counter++);
  const fs::path out = fs::temp_directory_path() / (stem + ".out");
  const fs::path err = fs::temp_directory_path() / (stem + ".err");
  const std::string cmd = "cd " + shell_quote(MOTOPT_SOURCE_DIR) + " && ulimit -v " + std::to_string(kAddressSpaceKiB) +
                          " && exec timeout -k 5 " + std::to_string(limit) + " " + shell_quote(MOTOPT_BINARY) + " " +
                          args + " >" + shell_quote(out.string()) + " 2>" + shell_quote(err.string()) + " </dev/null";
  const auto t0 = std::chrono::steady_clock::now();
  const int status = std::system(cmd.c_str());
  RunResult r;
  r.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // timeout reports a hang as 124, and a child killed by signal N by dying of N itself: 128 + N here.
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : WIFSIGNALED(status) ? 128 + WTERMSIG(status) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  fs::remove(out);
  fs::remove(err);
  return r;
}

std::string status_text(int code) {
  if (code == 124) return "124 (timed out: a hang)";
  if (code > 128 && code < 128 + 65) return std::to_string(code) + " (killed by signal " + std::to_string(code - 128) + ")";
  if (code == 1) return "1 (internal error)";
  return std::to_string(code);
}

/// Exit 2, nothing on stdout, one line on stderr starting "motopt: error:" containing each string.
void expect_error_line(const RunResult& r, const std::vector<std::string>& must_contain) {
  EXPECT_EQ(r.exit_code, 2) << "exit " << status_text(r.exit_code) << "; stderr: " << clip(r.err);
  EXPECT_TRUE(r.out.empty()) << "stdout: " << clip(r.out);
  EXPECT_EQ(r.err.rfind("motopt: error:", 0), 0u) << "stderr: " << clip(r.err);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "stderr: " << clip(r.err);
  EXPECT_TRUE(!r.err.empty() && r.err.back() == '\n') << "stderr: " << clip(r.err);
  for (const auto& m : must_contain)
    EXPECT_NE(r.err.find(m), std::string::npos) << "stderr: " << clip(r.err) << "\nexpected to contain: " << clip(m, 80);
}

/// Every number finite and no null (nlohmann dumps NaN and ±inf as null).
void expect_finite_json(const nlohmann::json& j, const std::string& where) {
  if (j.is_null()) {
    ADD_FAILURE() << where << ": null (a non-finite number)";
  }
  if (j.is_number_float()) {
    EXPECT_TRUE(std::isfinite(j.get<double>())) << where;
  }
  if (j.is_object())
    for (const auto& [k, v] : j.items()) expect_finite_json(v, where + "." + k);
  if (j.is_array())
    for (size_t k = 0; k < j.size(); ++k) expect_finite_json(j[k], where + "[" + std::to_string(k) + "]");
}

/// Exit-0 output: dynamics prints JSON of finite numbers; any other command prints no nan or inf.
void expect_finite_output(const std::string& args, const RunResult& r) {
  if (args.rfind("dynamics", 0) == 0) {
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(r.out);
    } catch (const std::exception& e) {
      ADD_FAILURE() << "stdout is not JSON: " << e.what() << "\n" << clip(r.out);
      return;
    }
    expect_finite_json(j, "stdout");
    return;
  }
  static const std::regex non_finite(R"(\b(nan|inf|infinity)\b)", std::regex::icase);
  EXPECT_FALSE(std::regex_search(r.out, non_finite)) << "non-finite number on stdout: " << clip(r.out);
}

/// A folder's files (name → bytes; folders and special files by kind), the runner's *.lock files
/// left out (they are no database content).
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> s;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.size() > 5 && name.compare(name.size() - 5, 5, ".lock") == 0) continue;
    s[name] = e.is_regular_file() ? slurp(e.path()) : "<not a regular file>";
  }
  return s;
}

void expect_same_folder(const std::map<std::string, std::string>& before, const std::map<std::string, std::string>& after) {
  for (const auto& [name, bytes] : after) {
    auto it = before.find(name);
    if (it == before.end())
      ADD_FAILURE() << "database folder: " << name << " appeared (" << bytes.size() << " bytes)";
    else if (it->second != bytes)
      ADD_FAILURE() << "database folder: " << name << " changed (" << it->second.size() << " → " << bytes.size()
                    << " bytes)";
  }
  for (const auto& [name, bytes] : before)
    if (!after.count(name)) ADD_FAILURE() << "database folder: " << name << " disappeared";
}

void write_file(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary);
  out << bytes;
  if (!out) throw std::runtime_error("cannot write " + p.string());
}

void sql_exec(const fs::path& p, const std::string& sql) {
  sqlite3* db = nullptr;
  if (sqlite3_open(p.c_str(), &db) != SQLITE_OK) throw std::runtime_error("sqlite3_open " + p.string());
  char* msg = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &msg);
  const std::string text = msg ? msg : "";
  sqlite3_free(msg);
  sqlite3_close(db);
  if (rc != SQLITE_OK) throw std::runtime_error(p.string() + ": " + text);
}

const char* const kDbVariants[] = {"good", "truncated", "text", "empty", "foreign", "v99", "garbage",
                                   "x_garbage", "x_overflow", "x_null", "x_object", "joints_garbage"};

/// The run-time fixtures, made once per test binary run, removed at exit.
struct Env {
  fs::path t;  // root
  fs::path d = fs::path(MOTOPT_SOURCE_DIR) / "tests/data/malformed";
  std::string zero_state = "tests/data/malformed/valid_state_zero.json";
  std::string planar2 = slurp(fs::path(MOTOPT_SOURCE_DIR) / "robots/planar2.urdf");
  std::string tiny = slurp(d / "tiny.toml");

  /// The small fixtures now; the big ones (`ensure`) and the databases (`databases`) when first
  /// asked for: under ctest every row is a process of its own.
  Env() {
    t = fs::temp_directory_path() / ("motopt_malformed_" + std::to_string(::getpid()));
    try {
      make_small();
    } catch (...) {
      std::error_code ec;
      fs::remove_all(t, ec);
      throw;
    }
  }
  ~Env() {
    std::error_code ec;
    fs::remove_all(t, ec);
  }

  void make_small() {
    fs::remove_all(t);
    fs::create_directories(t / "rows");
    fs::create_directories(t / "out");
    // A directory, a symlink loop and a FIFO where a file is expected, binary garbage, NUL bytes.
    std::mt19937 rng(9);
    std::string garbage(8192, '\0');
    for (char& c : garbage) c = static_cast<char>(rng() & 0xff);
    for (const char* ext : {"urdf", "toml", "json", "sqlite"}) {
      fs::create_directories(t / (std::string("dir.") + ext));
      fs::create_symlink(std::string("loop.") + ext, t / (std::string("loop.") + ext));
      if (::mkfifo((t / (std::string("fifo.") + ext)).c_str(), 0644) != 0) throw std::runtime_error("mkfifo");
      write_file(t / (std::string("garbage.") + ext), garbage);
    }
    write_file(t / "regular_file", "a regular file where a folder is expected\n");
    // NUL inside the XML, and after a complete document (a parser reading up to the NUL would see a
    // valid one-link robot).
    write_file(t / "nul_inside.urdf", planar2.substr(0, planar2.find("<joint")) + std::string(1, '\0') +
                                          planar2.substr(planar2.find("<joint")));
    write_file(t / "nul_after.urdf", slurp(d / "valid_single_link.urdf") + std::string(1, '\0') + "<joint name=\"x\"/>\n");
    write_file(t / "nul.toml", std::string("name = \"ti") + '\0' + "ny\"\n" + tiny.substr(tiny.find("[robot]")));
    write_file(t / "nul.json", std::string("{\"q\": {\"joint1\"") + '\0' + ": 0.5}}\n");
    // A sidecar sits next to its URDF as NAME.actuators.toml: planar2 under each sidecar's stem.
    fs::create_directories(t / "sidecar");
    for (const auto& e : fs::directory_iterator(d)) {
      const std::string name = e.path().filename().string();
      const std::string suffix = ".actuators.toml";
      if (name.size() <= suffix.size() || name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) continue;
      const std::string stem = name.substr(0, name.size() - suffix.size());
      fs::copy_file(e.path(), t / "sidecar" / name);
      write_file(t / "sidecar" / (stem + ".urdf"), planar2);
    }
  }

  static const std::vector<std::string>& big_files() {
    static const std::vector<std::string> names = {"line_10mb.urdf", "key_10mb.toml", "key_10mb.json", "deep.urdf",
                                                   "deep.toml",      "deep.json",     "chain_100k.urdf"};
    return names;
  }

  /// Writes the big fixture `name` (one of big_files()) unless it is there.
  void ensure(const std::string& name) {
    const fs::path p = t / name;
    if (fs::exists(p)) return;
    // One 10 MB line: as a whole URDF, as a TOML key, as a JSON key.
    const std::string ten_mb(10 * 1000 * 1000, 'a');
    if (name == "line_10mb.urdf") write_file(p, ten_mb);
    if (name == "key_10mb.toml") write_file(p, ten_mb + " = 1\n" + tiny.substr(tiny.find("[robot]")));
    if (name == "key_10mb.json") write_file(p, "{\"q\": {\"" + ten_mb + "\": 1.0}}\n");
    // Nesting a recursive-descent parser would follow down the stack (40,000 XML levels overflow
    // it; parsing them takes seconds, so the URDF is in the table only, not in the sweep).
    if (name == "deep.urdf")
      write_file(p, "<?xml version=\"1.0\"?>\n<robot name=\"deep\">" + repeat("<a>", 40000) + repeat("</a>", 40000) +
                        "</robot>\n");
    if (name == "deep.toml") write_file(p, "name = " + repeat("[", 200000) + repeat("]", 200000) + "\n");
    if (name == "deep.json") write_file(p, repeat("[", 1000000) + repeat("]", 1000000) + "\n");
    // A 100,000-joint chain rooted at `base` (massless links: only its length matters).
    if (name == "chain_100k.urdf") {
      std::string s = "<?xml version=\"1.0\"?>\n<robot name=\"chain\">\n<link name=\"base\"/>\n";
      for (int k = 1; k <= 100000; ++k) {
        const std::string parent = k == 1 ? "base" : "l" + std::to_string(k - 1), child = "l" + std::to_string(k);
        s += "<joint name=\"j" + std::to_string(k) + "\" type=\"revolute\"><parent link=\"" + parent +
             "\"/><child link=\"" + child +
             "\"/><axis xyz=\"0 1 0\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\n<link name=\"" +
             child + "\"/>\n";
      }
      write_file(p, s + "</robot>\n");
    }
    if (!fs::exists(p)) throw std::logic_error("no big fixture " + name);
  }

  /// The folder of the database variants, <variant>.sqlite, made on first use.
  const fs::path& databases() {
    if (db_variants.empty()) make_databases();
    return db_variants;
  }

  static std::string repeat(const std::string& s, int n) {
    std::string out;
    out.reserve(s.size() * n);
    for (int k = 0; k < n; ++k) out += s;
    return out;
  }

  /// good: tiny_study.toml's one case, "solved" with its initial point (id 1, exportable), through
  /// the store API; the others are files a results database must be told apart from.
  void make_databases() {
    const fs::path dir = t / "db";
    fs::create_directories(dir);
    db_variants = dir;
    const fs::path good = db_variants / "good.sqlite";
    {
      const study::Study s = study::load_study((d / "tiny_study.toml").string());
      const problem::Case c = study::parse_case_text(s.cases.at(0).case_toml, "tiny");
      const Model model = solver::load_case_model(c);
      problem::MotionProblem problem(c, model);
      solver::SolveResult r;
      r.status = "Solve_Succeeded";
      r.optimal = true;
      r.iterations = 3;
      r.x.resize(problem.num_variables());
      problem.initial_point(r.x.data());
      r.tf = problem.tf(r.x.data());
      r.energy = r.objective = 0.0;
      store::Database db = store::Database::open(good.string(), store::Access::kWrite);
      db.register_cases(db.begin_study(s), s);
      db.record_result(s.cases[0].hash, r, model.joint_names, c.npj, "", 1.0);
    }
    for (const char* side : {"-wal", "-shm", "-journal"})
      if (fs::exists(good.string() + side)) throw std::runtime_error(good.string() + side + " left after close");
    const std::string bytes = slurp(good);
    write_file(db_variants / "truncated.sqlite", bytes.substr(0, bytes.size() / 2));
    write_file(db_variants / "text.sqlite", "This is not a database.\n");
    write_file(db_variants / "empty.sqlite", "");
    write_file(db_variants / "garbage.sqlite", slurp(t / "garbage.sqlite"));
    sql_exec(db_variants / "foreign.sqlite", "CREATE TABLE x (a INTEGER); INSERT INTO x VALUES (1);");
    // Databases damaged by hand (the sqlite3 shell): a stored trajectory that is not numbers.
    for (const auto& [name, sql] : std::vector<std::pair<std::string, std::string>>{
             {"x_garbage", "UPDATE trajectories SET x = 'garbage'"},
             {"x_overflow", "UPDATE trajectories SET x = '[1e999]'"},
             {"x_null", "UPDATE trajectories SET x = (SELECT json_group_array(NULL) FROM json_each(x))"},
             {"x_object", "UPDATE trajectories SET x = '{\"a\": 1}'"},
             {"joints_garbage", "UPDATE trajectories SET joints = '[1, 2'"}}) {
      fs::copy_file(good, db_variants / (name + ".sqlite"));
      sql_exec(db_variants / (name + ".sqlite"), sql);
    }
    fs::copy_file(good, db_variants / "v99.sqlite");
    sql_exec(db_variants / "v99.sqlite", "UPDATE meta SET value = '99' WHERE key = 'schema_version'");
  }

 private:
  fs::path db_variants;
};

Env& env() {
  static Env e;
  return e;
}

std::string expand(std::string s, const std::map<std::string, std::string>& vars) {
  for (const auto& [k, v] : vars) s = replace_all(s, k, v);
  return s;
}

// ---------------------------------------------------------------------------------------------
// The table

std::vector<Row> table() {
  std::vector<Row> t;
  auto add = [&](std::string name, std::string args, int exit, std::vector<std::string> must, std::string db = "",
                 int limit = kLimit) {
    t.push_back({std::move(name), std::move(args), exit, std::move(must), std::move(db), limit});
  };
  const std::string solve = "solve {TINY} --quiet --out {OUT}";
  const std::string dyn = "dynamics --robot {P2} --state ";

  // 1. query never changes a database (every row: the folder is compared byte for byte).
  const std::pair<const char*, const char*> writes[] = {
      {"q_drop_table", "DROP TABLE iterations"},
      {"q_drop_table_cases", "DROP TABLE cases"},
      {"q_delete", "DELETE FROM meta"},
      {"q_delete_cases", "DELETE FROM cases"},
      {"q_foreign_keys_off_delete", "PRAGMA foreign_keys = OFF; DELETE FROM cases"},
      {"q_update", "UPDATE cases SET status = 'failed'"},
      {"q_insert", "INSERT INTO meta VALUES ('x', 'y')"},
      {"q_replace", "REPLACE INTO meta (key, value) VALUES ('schema_version', '2')"},
      {"q_with_insert", "WITH v(k) AS (SELECT 'x') INSERT INTO meta SELECT k, k FROM v"},
      {"q_delete_returning", "DELETE FROM trajectories RETURNING case_id"},
      {"q_select_then_delete", "SELECT 1; DELETE FROM meta"},
      {"q_select_comment_then_drop", "SELECT 1 /* ; */; DROP TABLE meta"},
      {"q_attach_delete", "ATTACH '{OTHER}' AS o; DELETE FROM o.meta"},
      {"q_attach_creates_file", "ATTACH '{DBDIR}/new.sqlite' AS n; CREATE TABLE n.t (a)"},
      {"q_vacuum", "VACUUM"},
      {"q_vacuum_into", "VACUUM INTO '{DBDIR}/copy.sqlite'"},
      {"q_pragma_user_version", "PRAGMA user_version = 7"},
      {"q_pragma_application_id", "PRAGMA application_id = 42"},
      {"q_pragma_journal_mode", "PRAGMA journal_mode = DELETE"},
      {"q_writable_schema", "PRAGMA writable_schema = ON; UPDATE sqlite_master SET sql = 'x' WHERE name = 'cases'"},
      {"q_create_table", "CREATE TABLE t (a)"},
      {"q_create_index", "CREATE INDEX i ON cases (grid)"},
      {"q_create_temp", "CREATE TEMP TABLE t AS SELECT * FROM cases"},
      {"q_create_view", "CREATE VIEW v AS SELECT 1"},
      {"q_create_trigger", "CREATE TRIGGER tr AFTER INSERT ON meta BEGIN DELETE FROM cases; END"},
      {"q_begin_commit", "BEGIN; DELETE FROM meta; COMMIT"},
      {"q_savepoint_release", "SAVEPOINT s; DELETE FROM meta; RELEASE s"},
      {"q_analyze", "ANALYZE"},
      {"q_reindex", "REINDEX"},
      {"q_load_extension", "SELECT load_extension('/nonexistent/x.so')"},
  };
  for (const auto& [name, sql] : writes) add(name, std::string("query {DB} \"") + sql + "\"", 2, {"{DBNAME}"}, "good");
  // A query that never ends must be stopped by motopt (a time or row limit), with exit 2.
  add("q_recursive_cte_count",
      "query {DB} \"WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM c) SELECT count(*) FROM c\"", 2,
      {"{DBNAME}"}, "good", kOwnLimit);
  add("q_recursive_cte_rows", "query {DB} \"WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM c) SELECT x FROM c\"",
      2, {"{DBNAME}"}, "good", kOwnLimit);
  // What reading must still do, leaving no trace.
  add("q_select_ok", "query {DB} \"SELECT count(*) AS n FROM cases\"", 0, {"(1 row)"}, "good");
  add("q_select_json_ok", "query {DB} \"SELECT id, status FROM cases\" --format json", 0, {"\"done\""}, "good");
  add("q_pragma_read_ok", "query {DB} \"PRAGMA user_version\"", 0, {"user_version"}, "good");
  add("show_ok", "show {DB}", 0, {"tiny_study"}, "good");
  add("export_ok", "export {DB} 1 --csv {OUT}/t.csv", 0, {"t.csv"}, "good");
  add("export_links_ok", "export {DB} 1 --links {OUT}/links.csv", 0, {"links.csv"}, "good");
  add("export_seqplay_ok", "export {DB} 1 --format seqplay --out {OUT}/p", 0, {"p.pos", "p.hip"}, "good");
  add("export_joint_trajectory_ok", "export {DB} 1 --format joint-trajectory --out {OUT}/t.yaml", 0, {"t.yaml"}, "good");
  // Files a results database must be told apart from, by every reader and by the runner.
  for (const std::string v : {"truncated", "text", "empty", "foreign", "v99", "garbage"}) {
    add("query_db_" + v, "query {DB} \"SELECT 1\"", 2, {"{DBNAME}"}, v);
    add("show_db_" + v, "show {DB}", 2, {"{DBNAME}"}, v);
    add("export_db_" + v, "export {DB} 1 --csv {OUT}/t.csv", 2, {"{DBNAME}"}, v);
    if (v != "empty") add("run_db_" + v, "run {TSTUDY} --db {DB} --jobs 1 --quiet", 2, {"{DBNAME}"}, v);
    // merge: as an input (OUT is not made), and as the output (an empty file is a new database).
    add("merge_in_db_" + v, "merge {OUT}/m.sqlite {DB}", 2, {"{DBNAME}"}, v);
    if (v != "empty") add("merge_out_db_" + v, "merge {DB} {OTHER}", 2, {"{DBNAME}"}, v);
  }
  add("merge_ok", "merge {OUT}/m.sqlite {DB}", 0, {"1 case(s) added"}, "good");
  add("merge_same_ok", "merge {DB} {OTHER}", 0, {"0 case(s) added, 0 replaced by a better result, 1 kept"}, "good");
  add("merge_into_itself", "merge {DB} {DB}", 2, {"{DBNAME}", "is the output database"}, "good");
  add("merge_without_input", "merge {DB}", 2, {"inputs"}, "good");
  add("merge_in_missing", "merge {OUT}/m.sqlite {T}/no_such.sqlite", 2, {"no_such.sqlite"});
  add("merge_in_directory", "merge {OUT}/m.sqlite {T}/dir.sqlite", 2, {"dir.sqlite"});
  add("merge_out_directory", "merge {T}/dir.sqlite {DB}", 2, {"dir.sqlite"}, "good");
  add("merge_out_under_file", "merge {T}/regular_file/m.sqlite {DB}", 2, {"regular_file"}, "good");
  for (const std::string bad : {"1/1", "-1/2", "a/b", "1/0", "1", "1/2/3", "0/100001"})
    add("run_shard_" + replace_all(replace_all(replace_all(bad, "/", "_of_"), "-", "minus"), ".", "_"),
        "run {TSTUDY} --jobs 1 --quiet --shard " + bad + " --db {OUT}/r.sqlite", 2, {"--shard: '" + bad + "'"});
  for (const std::string v : {"x_garbage", "x_overflow", "x_null", "x_object", "joints_garbage"})
    add("export_db_" + v, "export {DB} 1 --csv {OUT}/t.csv", 2, {"{DBNAME}", "damaged"}, v);
  add("query_db_directory", "query {T}/dir.sqlite \"SELECT 1\"", 2, {"dir.sqlite"});
  add("query_db_missing", "query {T}/no_such.sqlite \"SELECT 1\"", 2, {"no_such.sqlite"});
  add("show_db_symlink_loop", "show {T}/loop.sqlite", 2, {"loop.sqlite"});
  add("show_db_fifo", "show {T}/fifo.sqlite", 2, {"fifo.sqlite"}, "", kShortLimit);
  add("export_unknown_case", "export {DB} 99 --csv {OUT}/t.csv", 2, {"{DBNAME}", "99"}, "good");

  // 3. Numbers: out of range, wrapping at 32 bits, non-finite, floats for integers, huge sizes.
  const std::pair<const char*, const char*> sets[] = {
      {"set_npj_4294967303", "motion.npj=4294967303"},
      {"set_npj_zero", "motion.npj=0"},
      {"set_npj_negative", "motion.npj=-1"},
      {"set_npj_1e6", "motion.npj=1000000"},
      {"set_npj_float", "motion.npj=7.5"},
      {"set_npj_float_1e6", "motion.npj=1e6"},
      {"set_constraint_instants_huge", "discretization.constraint_instants=1000000000"},
      {"set_constraint_instants_wrap", "discretization.constraint_instants=4294967299"},
      {"set_integration_points_huge", "discretization.integration_points=4294967307"},
      {"set_integration_points_float", "discretization.integration_points=11.5"},
      {"set_dense_check_rate_1e10", "solver.dense_check_rate=1e10"},
      {"set_dense_check_rate_inf", "solver.dense_check_rate=inf"},
      {"set_tf_nan", "motion.tf=nan"},
      {"set_tf_inf", "motion.tf=inf"},
      {"set_tf_max_inf", "motion.tf_max=inf"},
      {"set_cr_nan", "friction.cr=nan"},
      {"set_uv_inf", "friction.uv_scale=inf"},
      {"set_ud_scale_negative_inf", "friction.ud_scale=-inf"},
      {"set_mu_nan", "contact.mu=nan"},
      {"set_z_surf_inf", "contact.z_surf=inf"},
      {"set_sole_x_nan", "contact.sole_x=[nan,0.1]"},
      {"set_position_nan", "constraints.position[1].position=[nan,0.0,-1.0]"},
      {"set_at_nan", "constraints.position[1].at=nan"},
      {"set_initial_deg_inf", "motion.initial_deg.joint1=inf"},
      {"set_tol_inf", "solver.tol=inf"},
      {"set_max_iter_float", "solver.max_iter=7.5"},
      {"set_max_iter_wrap", "solver.max_iter=4294967346"},
      {"set_lbfgs_history_wrap", "solver.lbfgs_history=4294967297"},
      {"set_threads_wrap", "solver.threads=4294967297"},
      {"set_max_cpu_time_nan", "solver.max_cpu_time=nan"},
      {"set_inertia_carry_negative", "solver.inertia_carry=-0.1"},
      {"set_inertia_carry_2", "solver.inertia_carry=2"},
      {"set_inertia_carry_nan", "solver.inertia_carry=nan"},
      {"set_deferred_family_unknown", "solver.deferred_family=\"contact_rows\""},
      {"set_friction_curvature_unknown", "solver.friction_curvature=\"concave\""},
      {"set_initial_curvature_unknown", "solver.initial_curvature=\"flipped\""},
  };
  for (const auto& [name, kv] : sets) {
    const std::string key = std::string(kv).substr(0, std::string(kv).find('='));
    add(name, solve + " --set '" + kv + "'", 2, {key});
  }
  for (const auto& [name, v] : std::vector<std::pair<std::string, std::string>>{
           {"1e9", "1e9"}, {"zero", "0"}, {"negative", "-1"}, {"nan", "nan"}, {"inf", "inf"}}) {
    add("solve_rate_" + name, solve + " --rate " + v, 2, {"--rate"});
    add("export_rate_" + name, "export {DB} 1 --csv {OUT}/t.csv --rate " + v, 2, {"--rate"}, "good");
    add("export_seqplay_rate_" + name, "export {DB} 1 --format seqplay --out {OUT}/p --rate " + v, 2, {"--rate"}, "good");
  }
  add("solve_threads_huge", solve + " --threads 100000", 2, {"--threads"});
  add("solve_threads_negative", solve + " --threads -1", 2, {"--threads"});
  add("run_jobs_negative", "run {TSTUDY} --db {OUT}/r.sqlite --jobs -1 --quiet", 2, {"--jobs"});
  add("run_jobs_wrap", "run {TSTUDY} --db {OUT}/r.sqlite --jobs 4294967297 --quiet", 2, {"--jobs"});
  add("run_timeout_nan", "run {TSTUDY} --db {OUT}/r.sqlite --timeout nan --quiet", 2, {"--timeout"});
  add("run_timeout_negative", "run {TSTUDY} --db {OUT}/r.sqlite --timeout -1 --quiet", 2, {"--timeout"});
  add("dynamics_cr_nan", dyn + "{ZERO} --cr nan", 2, {"--cr"});
  add("dynamics_cr_negative", dyn + "{ZERO} --cr -1", 2, {"--cr"});
  add("dynamics_cr_overflow", dyn + "{ZERO} --cr 1e400", 2, {"--cr"});
  // Case files with one bad number each (the key in the file's first line).
  const std::pair<const char*, const char*> cases[] = {
      {"case_npj_float", "motion.npj"},
      {"case_npj_huge", "motion.npj"},
      {"case_npj_zero", "motion.npj"},
      {"case_tf_nan", "motion.tf"},
      {"case_tf_inf", "motion.tf"},
      {"case_cr_negative_inf", "friction.cr"},
      {"case_ud_scale_nan", "friction.ud_scale"},
      {"case_mu_inf", "contact.mu"},
      {"case_position_nan", "position"},
      {"case_at_inf", "at"},
      {"case_instants_huge", "discretization.constraint_instants"},
      {"case_points_huge", "discretization.integration_points"},
      {"case_points_float", "discretization.integration_points"},
      {"case_dense_check_rate_huge", "solver.dense_check_rate"},
      {"case_tol_nan", "solver.tol"},
      {"case_max_iter_float", "solver.max_iter"},
      {"case_max_iter_huge", "solver.max_iter"},
      {"case_max_cpu_time_nan", "solver.max_cpu_time"},
      {"case_threads_huge", "solver.threads"},
  };
  for (const auto& [name, key] : cases)
    add(name, std::string("solve {D}/") + name + ".toml --quiet --out {OUT}", 2, {std::string(name) + ".toml", key});
  // Study axes too large to expand, non-finite, or of the wrong type.
  const std::pair<const char*, const char*> studies[] = {
      {"study_range_tiny_step", "friction.cr"},
      {"study_range_inf", "friction.cr"},
      {"study_range_nan", "friction.cr"},
      {"study_linspace_huge", "friction.cr"},
      {"study_linspace_int_huge", "friction.cr"},
      {"study_logspace_1e400", "study_logspace_1e400.toml"},
      {"study_logspace_overflow", "friction.cr"},
      {"study_axis_nan", "friction.cr"},
      {"study_axis_npj_float", "motion.npj"},
      {"study_axis_npj_huge", "motion.npj"},
      {"study_set_npj_huge", "motion.npj"},
      {"study_set_tf_nan", "motion.tf"},
      {"study_max_cases_float", "max_cases"},
      {"study_max_cases_huge_product", "max_cases"},
      {"study_axis_unknown_key", "friction.crr"},
      {"study_sample_zero", "grid[0].samples"},
      {"study_sample_lo_above_hi", "grid[0].axes.friction.cr.uniform"},
      {"study_sample_log_nonpositive", "grid[0].axes.friction.cr.log_uniform"},
      {"study_points_unknown_column", "study_points_unknown_column.csv:1: column 'friction.crr'"},
      {"study_points_nan", "study_points_nan.csv:3: column 'friction.cr'"},
  };
  for (const auto& [name, key] : studies)
    add(name, std::string("plan {D}/") + name + ".toml", 2, {std::string(name) + ".toml", key}, "",
        std::string(name) == "study_max_cases_huge_product" ? kOwnLimit : kLimit);

  // 4. URDF strictness (dynamics; a few through the case's robot.urdf too).
  const std::pair<const char*, const char*> urdfs[] = {
      {"urdf_iyy_nan", "link1"},
      {"urdf_mass_inf", "link1"},
      {"urdf_mass_negative", "link1"},
      {"urdf_mass_empty", "link1"},
      {"urdf_mass_junk", "link1"},
      {"urdf_inertia_not_psd", "link1"},
      {"urdf_inertia_triangle", "link1"},
      {"urdf_origin_two", "joint2"},
      {"urdf_origin_four", "joint2"},
      {"urdf_origin_junk", "joint2"},
      {"urdf_origin_empty", "joint2"},
      {"urdf_rpy_nan", "joint2"},
      {"urdf_axis_zero", "joint1"},
      {"urdf_axis_nan", "joint1"},
      {"urdf_limit_reversed", "joint1"},
      {"urdf_velocity_zero", "joint1"},
      {"urdf_effort_negative", "joint1"},
      {"urdf_limit_inf", "joint1"},
      {"urdf_damping_negative", "joint1"},
      {"urdf_friction_nan", "joint1"},
      {"urdf_two_parents", "link2"},
      {"urdf_loop", "link1"},
      {"urdf_missing_link", "nowhere"},
      {"urdf_two_roots", "orphan"},
      {"urdf_duplicate_link", "link1"},
      {"urdf_duplicate_joint", "joint1"},
      {"urdf_joint_type_unknown", "joint1"},
      {"urdf_no_links", "urdf_no_links.urdf"},
      {"urdf_not_xml", "urdf_not_xml.urdf"},
      {"urdf_empty", "urdf_empty.urdf"},
      {"urdf_unclosed", "urdf_unclosed.urdf"},
  };
  for (const auto& [name, element] : urdfs)
    add(name, std::string("dynamics --robot {D}/") + name + ".urdf --state {ZERO}", 2,
        {std::string(name) + ".urdf", element});
  for (const char* name : {"urdf_iyy_nan", "urdf_two_parents", "urdf_limit_reversed", "urdf_not_xml"})
    add(std::string("case_") + name, solve + " --set 'robot.urdf=\"" + name + ".urdf\"'", 2,
        {std::string(name) + ".urdf"});
  add("urdf_root_unknown", "dynamics --robot {P2} --root nowhere --state {ZERO}", 2, {"nowhere"});
  add("urdf_missing", "dynamics --robot {T}/no_such.urdf --state {ZERO}", 2, {"no_such.urdf"});
  add("urdf_directory", "dynamics --robot {T}/dir.urdf --state {ZERO}", 2, {"dir.urdf"});
  add("urdf_symlink_loop", "dynamics --robot {T}/loop.urdf --state {ZERO}", 2, {"loop.urdf"});
  add("urdf_fifo", "dynamics --robot {T}/fifo.urdf --state {ZERO}", 2, {"fifo.urdf"}, "", kShortLimit);
  add("urdf_garbage", "dynamics --robot {T}/garbage.urdf --state {ZERO}", 2, {"garbage.urdf"});
  add("urdf_nul_inside", "dynamics --robot {T}/nul_inside.urdf --state {ZERO}", 2, {"nul_inside.urdf"});
  add("urdf_nul_after_document", "dynamics --robot {T}/nul_after.urdf --state {ZERO}", 2, {"nul_after.urdf"});
  add("urdf_line_10mb", "dynamics --robot {T}/line_10mb.urdf --state {ZERO}", 2, {"line_10mb.urdf"});
  add("urdf_deep_nesting", "dynamics --robot {T}/deep.urdf --state {ZERO}", 2, {"deep.urdf"});
  add("urdf_chain_100k", "dynamics --robot {T}/chain_100k.urdf --state {ZERO}", 2, {"chain_100k.urdf"});
  add("case_urdf_chain_100k", solve + " --set 'robot.urdf=\"{T}/chain_100k.urdf\"'", 2, {"chain_100k.urdf"});
  add("case_urdf_directory", "solve {D}/case_urdf_directory.toml --quiet --out {OUT}", 2, {"case_urdf_directory.toml", "robot.urdf"});
  add("case_urdf_missing", "solve {D}/case_urdf_missing.toml --quiet --out {OUT}", 2, {"no_such_robot.urdf"});
  add("case_support_unknown", "solve {D}/case_support_unknown.toml --quiet --out {OUT}", 2, {"case_support_unknown.toml", "nowhere"});
  add("urdf_bom_crlf_ok", "dynamics --robot {D}/valid_bom_crlf.urdf --state {ZERO}", 0, {"tau_rigid"});

  // Actuator sidecars (next to a copy of planar2.urdf; or given by the case's robot.actuators).
  const std::pair<const char*, const char*> sidecars[] = {
      {"sc_unknown_key", "gear_efficiency"},
      {"sc_missing_joint", "joint2"},
      {"sc_unknown_joint", "elbow"},
      {"sc_gear_nan", "gear_ratio"},
      {"sc_gear_negative", "gear_ratio"},
      {"sc_stall_inf", "stall_torque"},
      {"sc_resistance_negative", "winding_resistance"},
      {"sc_resistance_inf", "winding_resistance"},
      {"sc_speed_zero", "no_load_speed"},
      {"sc_torque_constant_string", "torque_constant"},
      {"sc_duplicate_key", "gear_ratio"},
      {"sc_joint_not_table", "joint2"},
      {"sc_unknown_section", "motors"},
      {"sc_not_toml", "sc_not_toml.actuators.toml"},
  };
  for (const auto& [name, key] : sidecars)
    add(name, std::string("dynamics --robot {SC}/") + name + ".urdf --state {ZERO}", 2,
        {std::string(name) + ".actuators.toml", key});
  for (const char* name : {"sc_gear_nan", "sc_missing_joint", "sc_unknown_key"})
    add(std::string("case_") + name, solve + " --set 'robot.actuators=\"" + name + ".actuators.toml\"'", 2,
        {std::string(name) + ".actuators.toml"});
  add("case_actuators_directory", "solve {D}/case_actuators_directory.toml --quiet --out {OUT}", 2,
      {"case_actuators_directory.toml", "robot.actuators"});
  add("case_actuators_missing", solve + " --set 'robot.actuators=\"no_such.actuators.toml\"'", 2, {"no_such.actuators.toml"});
  add("case_actuators_fifo", solve + " --set 'robot.actuators=\"{T}/fifo.toml\"'", 2, {"fifo.toml"}, "", kShortLimit);

  // 5. No non-finite output with exit 0.
  add("state_qd_1e200", dyn + "{D}/state_qd_1e200.json", kErrorOrFinite, {"state_qd_1e200.json"});
  add("state_qdd_1e308", dyn + "{D}/state_qdd_1e308.json", kErrorOrFinite, {"state_qdd_1e308.json"});
  add("state_q_1e300", dyn + "{D}/state_q_1e300.json", kErrorOrFinite, {"state_q_1e300.json"});
  add("urdf_origin_1e200", "dynamics --robot {D}/urdf_origin_1e200.urdf --state {ZERO}", kErrorOrFinite,
      {"urdf_origin_1e200.urdf"});
  add("urdf_mass_huge", "dynamics --robot {D}/urdf_mass_huge.urdf --state {D}/state_qd_1e200.json", kErrorOrFinite, {});
  add("case_sc_gear_huge_energy",
      solve + " --set 'robot.actuators=\"sc_gear_huge.actuators.toml\"' --set 'criterion.type=\"energy\"'",
      kErrorOrFinite, {"sc_gear_huge.actuators.toml"});
  add("dynamics_zero_dof_ok", "dynamics --robot {D}/valid_single_link.urdf --state {ZERO}", 0,
      {"\"robot\"", "\"tau_rigid\"", "\"tau\"", "\"base_wrench\""});

  // 6. Every error names its file: directories, folders under regular files, missing folders.
  add("case_directory", "solve {T}/dir.toml --quiet --out {OUT}", 2, {"dir.toml"});
  add("study_directory", "plan {T}/dir.toml", 2, {"dir.toml"});
  add("run_study_directory", "run {T}/dir.toml --db {OUT}/r.sqlite --quiet", 2, {"dir.toml"});
  add("study_base_directory", "plan {D}/study_base_directory.toml", 2, {"study_base_directory.toml", "base"});
  add("state_directory", dyn + "{T}/dir.json", 2, {"dir.json"});
  add("run_db_directory", "run {TSTUDY} --db {T}/dir.sqlite --jobs 1 --quiet", 2, {"dir.sqlite"});
  add("run_db_under_file", "run {TSTUDY} --db {T}/regular_file/r.sqlite --jobs 1 --quiet", 2, {"regular_file"});
  add("solve_out_under_file", solve.substr(0, solve.find(" --out")) + " --out {T}/regular_file/o", 2, {"regular_file"});
  add("solve_out_is_file", solve.substr(0, solve.find(" --out")) + " --out {T}/regular_file", 2, {"regular_file"});
  add("export_csv_missing_folder", "export {DB} 1 --csv {OUT}/no_such_folder/t.csv", 2, {"no_such_folder"}, "good");
  add("export_csv_under_file", "export {DB} 1 --csv {T}/regular_file/t.csv", 2, {"regular_file"}, "good");
  add("export_csv_is_directory", "export {DB} 1 --csv {OUT}", 2, {"{OUT}"}, "good");
  add("export_links_under_file", "export {DB} 1 --links {T}/regular_file/l.csv", 2, {"regular_file"}, "good");
  add("export_seqplay_missing_folder", "export {DB} 1 --format seqplay --out {OUT}/no_such_folder/p", 2,
      {"no_such_folder"}, "good");
  add("export_seqplay_under_file", "export {DB} 1 --format seqplay --out {T}/regular_file/p", 2, {"regular_file"}, "good");
  add("export_yaml_under_file", "export {DB} 1 --format joint-trajectory --out {T}/regular_file/t.yaml", 2,
      {"regular_file"}, "good");
  add("export_yaml_is_directory", "export {DB} 1 --format joint-trajectory --out {OUT}", 2, {"{OUT}"}, "good");

  // 7. --set keys are strict.
  const std::pair<const char*, const char*> keys[] = {
      {"set_key_junk_index", "constraints.position[1junk].at=0.0"},
      {"set_key_trailing_dot", "motion.npj.=7"},
      {"set_key_leading_dot", ".motion=1"},
      {"set_key_double_dot", "a..b=1"},
      {"set_key_negative_index", "constraints.position[-1].at=0.0"},
      {"set_key_open_bracket", "constraints.position[=0.0"},
      {"set_key_index_out_of_range", "constraints.position[9].at=0.0"},
      {"set_key_index_wrap", "constraints.position[4294967297].at=0.0"},
      {"set_key_index_on_table", "motion[1].npj=7"},
      {"set_key_unknown_section", "nosuch.key=1"},  // names 'nosuch'
      {"set_key_without_section", "npj=7"},
      {"set_value_empty", "motion.npj="},
      {"set_value_not_toml", "motion.npj=seven"},
      {"set_value_string_for_integer", "motion.npj=\"7\""},
      {"set_value_table_as_scalar", "motion=5"},
  };
  for (const auto& [name, kv] : keys) {
    std::string key = std::string(kv).substr(0, std::string(kv).find('='));
    if (key.find('[') != std::string::npos) key = key.substr(0, key.find(']') == std::string::npos ? key.size() : key.find(']') + 1);
    if (key == "nosuch.key") key = "nosuch";
    add(name, solve + " --set '" + kv + "'", 2, {key});
  }
  add("set_key_empty", solve + " --set '=5'", 2, {"=5"});
  add("set_no_equals", solve + " --set motion.npj", 2, {"motion.npj"});
  add("set_value_newline_injection", solve + " --set \"$(printf 'motion.npj=5\\nmotion.tf=2.0')\"", 2, {"motion.npj"});
  // Magnitudes that made the rows or Ipopt overflow (NaN, Unrecoverable_Exception) are bounded.
  add("set_cr_1e300", solve + " --set friction.cr=1e300", 2, {"friction.cr"});
  add("set_mu_1e300", solve + " --set contact.mu=1e300", 2, {"contact.mu"});
  add("set_uv_1e300", solve + " --set friction.uv=1e300", 2, {"friction.uv"});
  add("set_ud_scale_1e300", solve + " --set friction.ud_scale=1e300", 2, {"friction.ud_scale"});
  add("set_z_surf_1e300", solve + " --set contact.z_surf=1e300", 2, {"contact.z_surf"});
  add("set_sole_1e300", solve + " --set 'contact.sole_x=[-1e300, 0.1]'", 2, {"contact.sole_x"});
  add("set_position_1e300", solve + " --set 'constraints.position[0].position=[1e300, 0, 0]'", 2,
      {"constraints.position[0].position"});
  add("set_initial_deg_1e300", solve + " --set motion.initial_deg.joint1=1e300", 2, {"motion.initial_deg.joint1"});
  add("set_key_100k", solve + " --set motion." + std::string(100000, 'x') + "=1", 2, {"motion.xxxxxxxx"});

  // 8. Usage.
  add("no_subcommand", "", kUsage, {});
  add("unknown_subcommand", "frobnicate", kUsage, {});
  add("solve_without_case", "solve", 2, {"case"});
  add("dynamics_without_state", "dynamics --robot {P2}", 2, {"--state"});
  add("query_without_sql", "query {DB}", 2, {"sql"}, "good");
  add("export_without_output", "export {DB} 1", 2, {"--csv"}, "good");
  add("export_unknown_format", "export {DB} 1 --format xml --out {OUT}/t", 2, {"xml"}, "good");
  add("export_format_without_out", "export {DB} 1 --format seqplay", 2, {"--out"}, "good");
  add("export_seqplay_to_stdout", "export {DB} 1 --format seqplay --out -", 2, {"--out -"}, "good");
  add("solve_unknown_option", solve + " --sett motion.npj=5", 2, {"--sett"});
  add("solve_set_without_equals_value", solve + " --set motion.npj 7", 2, {"motion.npj"});
  // A user's first mistakes: one file kind for another.
  add("solve_given_a_study", "solve {TSTUDY} --quiet --out {OUT}", 2, {"tiny_study.toml"});
  add("run_given_a_urdf", "run {P2} --db {OUT}/r.sqlite --quiet", 2, {"planar2.urdf"});
  add("plan_given_a_json", "plan {ZERO}", 2, {"valid_state_zero.json"});
  add("dynamics_robot_is_a_case", "dynamics --robot {TINY} --state {ZERO}", 2, {"tiny.toml"});
  add("dynamics_state_is_a_urdf", "dynamics --robot {P2} --state {P2}", 2, {"planar2.urdf"});
  add("query_given_a_case", "query {DB} \"SELECT 1\"", 2, {"{DBNAME}"}, "text");
  add("export_case_is_sql", "export {DB} \"1 OR 1=1\" --csv {OUT}/t.csv", 2, {"1 OR 1=1"}, "good");

  // 9. State JSON (dynamics of planar2).
  const std::pair<const char*, const char*> states[] = {
      {"state_not_json", "state_not_json.json"},
      {"state_array", "state_array.json"},
      {"state_unknown_key", "qdot"},
      {"state_unknown_joint", "elbow"},
      {"state_null_value", "joint1"},
      {"state_string_value", "joint1"},
      {"state_nested_array", "joint1"},
      {"state_bool_value", "joint2"},
      {"state_q_array", "state_q_array.json"},
      {"state_nan_literal", "state_nan_literal.json"},
      {"state_overflow_literal", "state_overflow_literal.json"},
      {"state_duplicate_joint", "joint1"},
      {"state_duplicate_key", "state_duplicate_key.json"},
      {"state_trailing_garbage", "state_trailing_garbage.json"},
      {"state_empty", "state_empty.json"},
  };
  for (const auto& [name, key] : states) add(name, dyn + "{D}/" + name + ".json", 2, {std::string(name) + ".json", key});
  add("state_missing", dyn + "{T}/no_such.json", 2, {"no_such.json"});
  add("state_symlink_loop", dyn + "{T}/loop.json", 2, {"loop.json"});
  add("state_fifo", dyn + "{T}/fifo.json", 2, {"fifo.json"}, "", kShortLimit);
  add("state_garbage", dyn + "{T}/garbage.json", 2, {"garbage.json"});
  add("state_nul", dyn + "{T}/nul.json", 2, {"nul.json"});
  add("state_key_10mb", dyn + "{T}/key_10mb.json", 2, {"key_10mb.json"});
  add("state_deep_nesting", dyn + "{T}/deep.json", 2, {"deep.json"});
  add("state_bom_crlf_ok", dyn + "{D}/valid_state_bom_crlf.json", 0, {"tau"});

  // Case and study files that are not what they claim to be.
  add("case_not_toml", "solve {D}/case_not_toml.toml --quiet --out {OUT}", 2, {"case_not_toml.toml"});
  add("case_empty", "solve {D}/case_empty.toml --quiet --out {OUT}", 2, {"case_empty.toml", "empty"});
  add("case_syntax", "solve {D}/case_syntax.toml --quiet --out {OUT}", 2, {"case_syntax.toml:"});
  add("case_duplicate_key", "solve {D}/case_duplicate_key.toml --quiet --out {OUT}", 2, {"case_duplicate_key.toml", "npj"});
  add("case_unknown_key", "solve {D}/case_unknown_key.toml --quiet --out {OUT}", 2, {"case_unknown_key.toml", "npjj"});
  add("case_robot_not_table", "solve {D}/case_robot_not_table.toml --quiet --out {OUT}", 2, {"case_robot_not_table.toml", "robot"});
  add("case_missing", "solve {T}/no_such.toml --quiet --out {OUT}", 2, {"no_such.toml"});
  add("case_symlink_loop", "solve {T}/loop.toml --quiet --out {OUT}", 2, {"loop.toml"});
  add("case_fifo", "solve {T}/fifo.toml --quiet --out {OUT}", 2, {"fifo.toml"}, "", kShortLimit);
  add("case_garbage", "solve {T}/garbage.toml --quiet --out {OUT}", 2, {"garbage.toml"});
  add("case_nul", "solve {T}/nul.toml --quiet --out {OUT}", 2, {"nul.toml"});
  add("case_key_10mb", "solve {T}/key_10mb.toml --quiet --out {OUT}", 2, {"key_10mb.toml"});
  add("case_deep_nesting", "solve {T}/deep.toml --quiet --out {OUT}", 2, {"deep.toml"});
  add("study_garbage", "plan {T}/garbage.toml", 2, {"garbage.toml"});
  // The study's name is the default database's file name: no path, no hidden file, one line.
  add("study_name_path", "plan {D}/study_name_path.toml", 2, {"study_name_path.toml", "name"});
  add("study_name_newline", "plan {D}/study_name_newline.toml", 2, {"study_name_newline.toml", "name"});
  add("study_grid_name_empty", "plan {D}/study_grid_name_empty.toml", 2, {"study_grid_name_empty.toml", "grid[0].name"});
  add("study_axis_urdf_missing", "plan {D}/study_axis_urdf_missing.toml", 2, {"study_axis_urdf_missing.toml", "grid[0]",
                                                                            "no_such.urdf"});
  add("study_fifo", "plan {T}/fifo.toml", 2, {"fifo.toml"}, "", kShortLimit);
  add("case_bom_crlf_ok", "plan {D}/valid_case_bom_crlf.toml", 0, {"1 cases"});
  return t;
}

class MalformedInput : public ::testing::TestWithParam<Row> {};

TEST_P(MalformedInput, Row) {
  const Row& row = GetParam();
  Env& e = env();
  const fs::path out = e.t / "out" / row.name;
  fs::remove_all(out);
  fs::create_directories(out);
  std::map<std::string, std::string> vars = {
      {"{D}", "tests/data/malformed"},
      {"{AD}", std::string(MOTOPT_SOURCE_DIR) + "/tests/data/malformed"},
      {"{TINY}", "tests/data/malformed/tiny.toml"},
      {"{TSTUDY}", "tests/data/malformed/tiny_study.toml"},
      {"{ZERO}", e.zero_state},
      {"{P2}", "robots/planar2.urdf"},
      {"{T}", e.t.string()},
      {"{SC}", (e.t / "sidecar").string()},
      {"{OUT}", out.string()},
  };
  fs::path db_dir;
  if (!row.db.empty()) {
    db_dir = e.t / "rows" / row.name;
    fs::remove_all(db_dir);
    fs::create_directories(db_dir);
    const fs::path db = db_dir / (row.name + ".sqlite");
    fs::copy_file(e.databases() / (row.db + ".sqlite"), db);
    if (row.args.find("{OTHER}") != std::string::npos) fs::copy_file(e.databases() / "good.sqlite", db_dir / "other.sqlite");
    vars["{DB}"] = db.string();
    vars["{DBDIR}"] = db_dir.string();
    vars["{DBNAME}"] = db.filename().string();
    vars["{OTHER}"] = (db_dir / "other.sqlite").string();
  }
  for (const auto& big : Env::big_files())
    if (row.args.find("{T}/" + big) != std::string::npos) e.ensure(big);
  const std::string args = expand(row.args, vars);
  std::vector<std::string> must;
  for (const auto& m : row.must_contain) must.push_back(expand(m, vars));
  const auto before = db_dir.empty() ? std::map<std::string, std::string>{} : snapshot(db_dir);

  const RunResult r = run_limited(args, row.limit);

  ASSERT_NE(r.exit_code, 124) << "no answer within " << row.limit << " s";
  if (row.exit == kUsage) {
    EXPECT_EQ(r.exit_code, 2) << "exit " << status_text(r.exit_code) << "; stderr: " << clip(r.err);
    EXPECT_TRUE((r.out + r.err).find("sage") != std::string::npos) << "no usage text: " << clip(r.out + r.err);
  } else if (row.exit == kErrorOrFinite && r.exit_code == 0) {
    expect_finite_output(args, r);
  } else if (row.exit == 2 || row.exit == kErrorOrFinite) {
    expect_error_line(r, must);
  } else {
    EXPECT_EQ(r.exit_code, row.exit) << "exit " << status_text(r.exit_code) << "; stderr: " << clip(r.err);
    for (const auto& m : must) EXPECT_NE(r.out.find(m), std::string::npos) << "stdout: " << clip(r.out) << "\nexpected: " << m;
    if (r.exit_code == 0) expect_finite_output(args, r);
  }
  if (!db_dir.empty()) expect_same_folder(before, snapshot(db_dir));
  fs::remove_all(out);
  if (!db_dir.empty()) fs::remove_all(db_dir);
}

INSTANTIATE_TEST_SUITE_P(Issue9, MalformedInput, ::testing::ValuesIn(table()),
                         [](const ::testing::TestParamInfo<Row>& info) { return info.param.name; });

TEST(MalformedInputTable, HasAtLeast100RowsWithDistinctNames) {
  const std::vector<Row> t = table();
  EXPECT_GE(t.size(), 100u);
  std::set<std::string> names;
  for (const Row& r : t) {
    EXPECT_TRUE(names.insert(r.name).second) << "duplicate row " << r.name;
    EXPECT_TRUE(std::all_of(r.name.begin(), r.name.end(), [](char c) { return std::islower(c) || std::isdigit(c) || c == '_'; }))
        << r.name;
  }
}

// ---------------------------------------------------------------------------------------------
// Every input through every command it fits: only documented exit statuses.

/// A status of README.md's "Errors and exit statuses" table, other than 1 (an internal error: a bug).
bool documented_status(int code) {
  static const std::set<int> documented = test::readme_exit_statuses();
  return code != 1 && documented.count(code) > 0;
}

TEST(MalformedInputEveryCommand, ExitsWithADocumentedStatus) {
  Env& e = env();
  for (const auto& big : Env::big_files())
    if (big != "deep.urdf") e.ensure(big);
  const fs::path sweep = e.t / "sweep";
  fs::create_directories(sweep);
  const std::string d = "tests/data/malformed";
  const std::string ad = std::string(MOTOPT_SOURCE_DIR) + "/" + d;
  int counter = 0;
  std::vector<std::string> commands;
  auto fresh = [&](const std::string& ext) { return (sweep / ("s" + std::to_string(counter++) + ext)).string(); };
  // A study of the tiny case with one key set: how plan and run see a URDF or a sidecar.
  auto study_setting = [&](const std::string& key, const std::string& abs_path) {
    const std::string f = fresh(".toml");
    nlohmann::json path = abs_path;  // a JSON string is a TOML basic string
    write_file(f, "name = \"sweep\"\nbase = \"" + ad + "/tiny.toml\"\nset = { \"" + key + "\" = " + path.dump() + " }\n");
    return f;
  };
  auto as_urdf = [&](const std::string& p, const std::string& abs) {
    commands.push_back("dynamics --robot " + shell_quote(p) + " --state " + e.zero_state);
    commands.push_back("solve " + d + "/tiny.toml --quiet --out " + fresh("") + " --set " +
                       shell_quote("robot.urdf=" + nlohmann::json(abs).dump()));
    const std::string s = study_setting("robot.urdf", abs);
    commands.push_back("plan " + s);
    commands.push_back("run " + s + " --db " + fresh(".sqlite") + " --jobs 1 --quiet --timeout 30");
  };
  auto as_sidecar = [&](const std::string& abs) {
    commands.push_back("solve " + d + "/tiny.toml --quiet --out " + fresh("") + " --set " +
                       shell_quote("robot.actuators=" + nlohmann::json(abs).dump()));
    commands.push_back("plan " + study_setting("robot.actuators", abs));
  };
  auto as_case = [&](const std::string& p) {
    commands.push_back("plan " + shell_quote(p));
    commands.push_back("solve " + shell_quote(p) + " --quiet --out " + fresh(""));
    commands.push_back("run " + shell_quote(p) + " --db " + fresh(".sqlite") + " --jobs 1 --quiet --timeout 30");
  };
  auto as_state = [&](const std::string& p) {
    commands.push_back("dynamics --robot robots/planar2.urdf --state " + shell_quote(p));
  };
  auto as_db = [&](const std::string& p) {
    commands.push_back("query " + shell_quote(p) + " \"SELECT * FROM cases\"");
    commands.push_back("show " + shell_quote(p));
    commands.push_back("export " + shell_quote(p) + " 1 --csv " + fresh(".csv") + " --links " + fresh(".csv"));
    commands.push_back("view " + shell_quote(p) + " 1 --out " + fresh(".html"));
    commands.push_back("merge " + fresh(".sqlite") + " " + shell_quote(p));
  };

  for (const auto& entry : fs::directory_iterator(fs::path(MOTOPT_SOURCE_DIR) / d)) {
    const std::string name = entry.path().filename().string();
    const std::string rel = d + "/" + name, abs = entry.path().string();
    if (name.find(".actuators.toml") != std::string::npos) {
      as_sidecar(abs);
      const std::string stem = name.substr(0, name.find(".actuators.toml"));
      commands.push_back("dynamics --robot " + (e.t / "sidecar" / (stem + ".urdf")).string() + " --state " + e.zero_state);
    } else if (entry.path().extension() == ".urdf") {
      as_urdf(rel, abs);
    } else if (entry.path().extension() == ".toml") {
      as_case(rel);
    } else if (entry.path().extension() == ".json") {
      as_state(rel);
    }
  }
  for (const char* f : {"chain_100k.urdf", "nul_inside.urdf", "nul_after.urdf", "line_10mb.urdf"})
    as_urdf((e.t / f).string(), (e.t / f).string());
  for (const char* f : {"nul.toml", "key_10mb.toml", "deep.toml"}) as_case((e.t / f).string());
  for (const char* f : {"nul.json", "key_10mb.json", "deep.json"}) as_state((e.t / f).string());
  // Hostile non-files in every role (the FIFOs only in the table's rows, under a short limit: an
  // unfixed motopt blocks on them in every command).
  for (const char* stem : {"dir", "loop", "garbage", "no_such"}) {
    for (const char* ext : {"urdf", "toml", "json", "sqlite"}) {
      const std::string p = (e.t / (std::string(stem) + "." + ext)).string();
      as_urdf(p, p);
      as_sidecar(p);
      as_case(p);
      as_state(p);
      if (std::string(ext) == "sqlite" && std::string(stem) != "garbage") as_db(p);
    }
  }
  // Databases: each variant copied per command, and left unchanged.
  std::vector<std::pair<std::string, std::string>> db_commands;  // command, database copy
  for (const char* v : kDbVariants) {
    const size_t first = commands.size();
    const std::string base = (e.databases() / (std::string(v) + ".sqlite")).string();
    as_db("@DB@");
    for (size_t k = first; k < commands.size(); ++k) {
      const fs::path dir = sweep / ("db" + std::to_string(counter++));
      fs::create_directories(dir);
      const fs::path copy = dir / (std::string(v) + ".sqlite");
      fs::copy_file(base, copy);
      db_commands.push_back({replace_all(commands[k], "'@DB@'", copy.string()), dir.string()});
    }
    commands.resize(first);
  }

  // Two at a time (the machine's cores); failures reported from this thread, in order.
  std::vector<std::pair<std::string, std::string>> runs;  // command, database folder or ""
  for (const auto& cmd : commands) runs.push_back({cmd, ""});
  runs.insert(runs.end(), db_commands.begin(), db_commands.end());
  struct Outcome {
    RunResult r;
    bool same_folder = true;
  };
  std::vector<Outcome> outcomes(runs.size());
  std::atomic<size_t> next{0};
  auto worker = [&] {
    for (size_t k; (k = next++) < runs.size();) {
      const auto& [cmd, db_dir] = runs[k];
      const auto before = db_dir.empty() ? std::map<std::string, std::string>{} : snapshot(db_dir);
      outcomes[k].r = run_limited(cmd, kLimit);
      if (!db_dir.empty()) outcomes[k].same_folder = before == snapshot(db_dir);
    }
  };
  std::thread other(worker);
  worker();
  other.join();
  int bad = 0;
  for (size_t k = 0; k < runs.size(); ++k) {
    const RunResult& r = outcomes[k].r;
    if (!documented_status(r.exit_code)) {
      ++bad;
      ADD_FAILURE() << "motopt " << clip(runs[k].first, 300) << "\n  exit " << status_text(r.exit_code)
                    << "; stderr: " << clip(r.err, 300);
    }
    EXPECT_TRUE(outcomes[k].same_folder) << "motopt " << clip(runs[k].first, 300) << "\n  changed its database folder";
  }
  std::cout << "[ sweep    ] " << runs.size() << " runs, " << bad << " with an undocumented exit status; slowest:\n";
  std::vector<size_t> order(runs.size());
  for (size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return outcomes[a].r.wall > outcomes[b].r.wall; });
  for (size_t k = 0; k < std::min<size_t>(5, order.size()); ++k)
    std::cout << "[ sweep    ]   " << outcomes[order[k]].r.wall << " s  motopt " << clip(runs[order[k]].first, 160) << "\n";
  fs::remove_all(sweep);
}

// ---------------------------------------------------------------------------------------------
// 2. One runner per database, by file identity.

TEST(MalformedInputRunner, ADatabaseInUseIsRefusedUnderAnyOfItsNames) {
  Env& e = env();
  const fs::path dir = e.t / "runner";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path db = dir / "x.sqlite";
  const fs::path bg_err = dir / "bg.err", bg_out = dir / "bg.out";
  // A real runner on two coarse kicks (a few seconds on one job), holding the database.
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    if (::chdir(MOTOPT_SOURCE_DIR) != 0) ::_exit(127);
    const int out = ::open(bg_out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = ::open(bg_err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int in = ::open("/dev/null", O_RDONLY);
    ::dup2(in, 0), ::dup2(out, 1), ::dup2(err, 2);
    ::execl(MOTOPT_BINARY, MOTOPT_BINARY, "run", "tests/data/studies/ci-two.toml", "--db", db.c_str(), "--jobs", "1",
            "--threads", "1", "--quiet", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  int status = 0;
  bool ended = false;
  auto still_running = [&] {
    if (!ended && ::waitpid(pid, &status, WNOHANG) == pid) ended = true;
    return !ended;
  };
  const auto t0 = std::chrono::steady_clock::now();
  while (still_running() && slurp(bg_err).find("to solve with") == std::string::npos &&
         std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_TRUE(still_running()) << "the background runner ended early: " << slurp(bg_err);
  ASSERT_NE(slurp(bg_err).find("to solve with"), std::string::npos) << slurp(bg_err);

  fs::create_symlink("x.sqlite", dir / "link.sqlite");
  fs::create_hard_link(db, dir / "hard.sqlite");
  // The names the lock must see through (the first two share the lock file's name today).
  const std::pair<std::string, std::string> aliases[] = {
      {"dot", (dir / "." / "x.sqlite").string()},
      {"dotdot", (dir / ".." / dir.filename() / "x.sqlite").string()},
      {"symlink", (dir / "link.sqlite").string()},
      {"hard_link", (dir / "hard.sqlite").string()},
  };
  for (const auto& [name, path] : aliases) {
    SCOPED_TRACE("db in use, given as " + name + ": " + path);
    if (!still_running()) {
      ADD_FAILURE() << "the background runner ended before this row (the database is no longer in use)";
      continue;
    }
    const RunResult r = run_limited("run tests/data/malformed/tiny_study.toml --db " + shell_quote(path) + " --jobs 1 --quiet", kLimit);
    ASSERT_NE(r.exit_code, 124);
    expect_error_line(r, {fs::path(path).filename().string()});
  }
  // Reading while the runner writes is fine.
  const RunResult q = run_limited("query " + db.string() + " \"SELECT count(*) FROM cases\"", kLimit);
  EXPECT_EQ(q.exit_code, 0) << q.err;

  if (still_running()) ::kill(pid, SIGTERM);
  if (!ended) ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status)) << "the runner died by a signal";
  EXPECT_TRUE(WEXITSTATUS(status) == 130 || WEXITSTATUS(status) == 0) << "runner exit " << WEXITSTATUS(status) << ": "
                                                                       << slurp(bg_err);
  fs::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------
// 1. A read-only database in a read-only folder can still be read.

TEST(MalformedInputReadOnly, AReadOnlyDatabaseInAReadOnlyFolderCanBeRead) {
  // As root, chmod stops no write: the permission-dependent check means nothing there.
  if (::geteuid() == 0) GTEST_SKIP() << "running as root: file permissions do not stop writes";
  Env& e = env();
  const fs::path dir = e.t / "readonly";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path db = dir / "r.sqlite";
  fs::copy_file(e.databases() / "good.sqlite", db);
  const fs::path out = e.t / "readonly_out";
  fs::create_directories(out);
  fs::permissions(db, fs::perms::owner_read | fs::perms::group_read | fs::perms::others_read);
  fs::permissions(dir, fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read | fs::perms::group_exec |
                           fs::perms::others_read | fs::perms::others_exec);
  const auto before = snapshot(dir);
  for (const std::string& args : {"query " + db.string() + " \"SELECT count(*) FROM cases\"", "show " + db.string(),
                                 "export " + db.string() + " 1 --csv " + (out / "t.csv").string()}) {
    SCOPED_TRACE(args);
    const RunResult r = run_limited(args, kLimit);
    EXPECT_EQ(r.exit_code, 0) << r.err;
  }
  expect_same_folder(before, snapshot(dir));
  fs::permissions(dir, fs::perms::owner_all);
  fs::remove_all(dir);
  fs::remove_all(out);
}

}  // namespace
}  // namespace motopt
