#include "store/merge.hpp"

#include <sqlite3.h>
#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <utility>

#include "model/errors.hpp"
#include "model/stop_signal.hpp"
#include "store/database.hpp"
#include "store/runner_lock.hpp"
#include "store/sqlite_util.hpp"

namespace motopt::store {
using namespace sqlite_util;
namespace {

/// One database of the merge: its connection, and its path for the messages.
struct Db {
  sqlite3* h;
  std::string path;
};

/// A statement on one of the merge's databases.
class Stmt : public Statement {
 public:
  Stmt(const Db& db, const std::string& sql) : Statement(db.h, sql, db.path) {}
};

std::set<std::string> table_names(const Db& db) {
  std::set<std::string> out;
  Stmt st(db, "SELECT name FROM sqlite_master WHERE type = 'table'");
  while (st.step()) out.insert(st.text(0));
  return out;
}

/// A table's columns in order, `id` (the row's own key) left out.
std::vector<std::string> columns(const Db& db, const std::string& table) {
  std::vector<std::string> out;
  Stmt st(db, "SELECT name FROM pragma_table_info(?1) ORDER BY cid");
  st.bind(1, table);
  while (st.step())
    if (lower(st.text(0)) != "id") out.push_back(st.text(0));
  return out;
}

/// Index of a column by name (SQLite's: ignoring case); throws InputError naming the file when
/// the table has none (a damaged database).
size_t column_index(const std::vector<std::string>& cols, const std::string& name, const Db& db,
                    const std::string& table) {
  for (size_t k = 0; k < cols.size(); ++k)
    if (lower(cols[k]) == name) return k;
  throw InputError(db.path + ": not a motopt results database (table '" + table + "' has no column '" + name + "')");
}

std::string column_list(const std::vector<std::string>& cols) {
  std::string s;
  for (const auto& c : cols) s += (s.empty() ? "" : ", ") + quote_identifier(c);
  return s;
}

std::string placeholders(size_t n) {
  std::string s;
  for (size_t k = 1; k <= n; ++k) s += (k > 1 ? ", ?" : "?") + std::to_string(k);
  return s;
}

/// The study a database holds runs of, and the texts of those runs.
struct StudyInfo {
  std::string name;  // "" when it holds no run
  std::set<std::string> texts;
};

StudyInfo study_info(const Db& db, bool may_be_empty) {
  std::set<std::string> names;
  StudyInfo info;
  {
    Stmt st(db, "SELECT name, text FROM studies");
    while (st.step()) names.insert(st.text(0)), info.texts.insert(st.text(1));
  }
  if (names.empty() && !may_be_empty) throw InputError(db.path + ": holds no study run (nothing to merge)");
  if (names.size() > 1) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "'" : ", '") + n + "'";
    throw InputError(db.path + ": holds runs of several studies (" + list +
                     "); merge takes the databases of one study");
  }
  if (!names.empty()) info.name = *names.begin();
  return info;
}

/// The file's identity (device, inode), nullopt when it does not exist.
std::optional<std::pair<dev_t, ino_t>> identity(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return std::nullopt;
  return std::make_pair(st.st_dev, st.st_ino);
}

void check_not_out(const std::string& in, const std::string& out) {
  const auto a = identity(in), b = identity(out);
  if (a && b && *a == *b) throw InputError(in + ": is the output database " + out + " itself");
}

int rank(const CaseOutcome& c) {
  if (c.status == "done" && c.has_result) return 2;
  if (c.status == "failed") return 1;
  return 0;  // pending, running (a runner's case that never finished), or a done case without its result
}

/// x strictly better than y when lower; NaN (NULL) is worse than any number, two NaNs equal.
int compare_lower(double x, double y) {
  if (std::isnan(x) || std::isnan(y)) return std::isnan(x) == std::isnan(y) ? 0 : (std::isnan(x) ? -1 : 1);
  return x < y ? 1 : (y < x ? -1 : 0);
}

/// Per-case table copied from the input to OUT: its rows of one case, with case_id renumbered.
struct TableCopy {
  std::string table;
  size_t case_col = 0;
  std::unique_ptr<Stmt> select, insert;
  size_t ncols = 0;
  void copy(int64_t in_id, int64_t out_id) {
    select->bind(1, in_id);
    while (select->step()) {
      for (size_t k = 0; k < ncols; ++k) {
        const int p = static_cast<int>(k) + 1;
        if (k == case_col)
          insert->bind(p, out_id);
        else
          insert->bind(p, select->value(static_cast<int>(k)));
      }
      insert->run();
      insert->reset();
    }
    select->reset();
  }
};

/// The columns of `cases` that hold a case's state (what `better` compares and a better input
/// replaces), besides its per-case tables' rows.
const char* const kStateColumns[] = {"status", "reason", "attempts", "warm_start_from",
                                     "started_at", "finished_at", "wall_time"};

/// One input into OUT, in one transaction of each.
MergeCounts merge_one(Database& out_db, Database& in_db, const std::string& study, std::vector<std::string>& notes) {
  const Db o{out_db.handle(), out_db.path()}, i{in_db.handle(), in_db.path()};
  MergeCounts n;
  n.input = i.path;
  Transaction in_tx(i.h, i.path, false);  // one snapshot of the input, even while a runner writes it
  Transaction out_tx(o.h, o.path);
  const StudyInfo in_info = study_info(i, false);
  if (in_info.name != study)
    throw InputError(i.path + ": holds study '" + in_info.name + "', not '" + study + "'");
  {
    const StudyInfo out_info = study_info(o, true);
    const bool shared = std::any_of(in_info.texts.begin(), in_info.texts.end(),
                                    [&](const std::string& t) { return out_info.texts.count(t) > 0; });
    if (!out_info.texts.empty() && !shared)
      notes.push_back(i.path + ": its runs of study '" + study + "' had another study file text than " + o.path +
                      "'s (a study that grew, or another file of that name): cases are merged by content hash");
  }

  // cases: every column of the input's, made in OUT when missing (a swept field OUT never had);
  // the swept fields OUT has and the input has not are filled from each added case's TOML.
  const std::vector<std::string> in_cols = columns(i, "cases");
  std::set<std::string> in_lower, out_lower;
  for (const auto& c : in_cols) in_lower.insert(lower(c));
  for (const auto& c : columns(o, "cases")) out_lower.insert(lower(c));
  std::vector<std::string> missing;
  for (const auto& c : in_cols)
    if (!out_lower.count(lower(c))) missing.push_back(c);
  out_db.add_swept_columns(missing, i.path);
  std::vector<std::string> out_only;
  for (const auto& c : columns(o, "cases"))
    if (!in_lower.count(lower(c))) out_only.push_back(c);
  const size_t hash_col = column_index(in_cols, "hash", i, "cases");
  const size_t status_col = column_index(in_cols, "status", i, "cases");
  std::vector<size_t> state_cols;
  for (const char* c : kStateColumns) state_cols.push_back(column_index(in_cols, c, i, "cases"));

  // a case's result tables (kResultTables) both have; a replaced case's go from every one OUT has
  const std::set<std::string> in_tables = table_names(i), out_tables = table_names(o);
  std::vector<TableCopy> copies;
  std::vector<std::unique_ptr<Stmt>> erase;
  for (const char* t : kResultTables) {
    if (!out_tables.count(t)) continue;
    erase.push_back(std::make_unique<Stmt>(o, std::string("DELETE FROM ") + quote_identifier(t) + " WHERE case_id = ?1"));
    if (!in_tables.count(t)) continue;
    const std::vector<std::string> cols = columns(i, t);
    std::set<std::string> out_cols;
    for (const auto& c : columns(o, t)) out_cols.insert(lower(c));
    for (const auto& c : cols)
      if (!out_cols.count(lower(c)))
        throw InputError(i.path + ": table '" + std::string(t) + "' has a column '" + c + "' that " + o.path +
                         "'s has not");
    TableCopy tc;
    tc.table = t;
    tc.case_col = column_index(cols, "case_id", i, t);
    tc.ncols = cols.size();
    tc.select = std::make_unique<Stmt>(i, "SELECT " + column_list(cols) + " FROM " + quote_identifier(t) +
                                              " WHERE case_id = ?1 ORDER BY rowid");
    tc.insert = std::make_unique<Stmt>(
        o, "INSERT INTO " + quote_identifier(t) + " (" + column_list(cols) + ") VALUES (" + placeholders(cols.size()) + ")");
    copies.push_back(std::move(tc));
  }

  const std::string outcome_sql = "r.case_id IS NOT NULL, r.optimal, r.objective, r.violation_dense";
  std::string qualified;
  for (const auto& c : in_cols) qualified += ", c." + quote_identifier(c);
  Stmt in_cases(i, "SELECT c.id" + qualified + ", " + outcome_sql +
                       " FROM cases c LEFT JOIN results r ON r.case_id = c.id ORDER BY c.id");
  const int outcome_at = 1 + static_cast<int>(in_cols.size());
  Stmt find(o, "SELECT c.id, c.status, " + outcome_sql +
                   " FROM cases c LEFT JOIN results r ON r.case_id = c.id WHERE c.hash = ?1");
  Stmt insert_case(o, "INSERT INTO cases (" + column_list(in_cols) + ") VALUES (" + placeholders(in_cols.size()) + ")");
  std::string set_sql;
  for (size_t k = 0; k < std::size(kStateColumns); ++k)
    set_sql += (k ? ", " : "") + quote_identifier(kStateColumns[k]) + " = ?" + std::to_string(k + 2);
  Stmt update_state(o, "UPDATE cases SET " + set_sql + " WHERE id = ?1");
  const std::string kPending = "pending";
  while (in_cases.step()) {
    const int64_t in_id = in_cases.integer(0);
    auto in_value = [&](size_t col) { return in_cases.value(1 + static_cast<int>(col)); };
    const std::string hash = in_cases.text(1 + static_cast<int>(hash_col));
    const std::string status = in_cases.text(1 + static_cast<int>(status_col));
    // A case left running by the input's runner has no result: pending in OUT.
    const bool running = status == "running";
    CaseOutcome candidate{status, in_cases.integer(outcome_at) != 0, in_cases.integer(outcome_at + 1) != 0,
                          in_cases.real(outcome_at + 2), in_cases.real(outcome_at + 3)};
    find.bind(1, hash);
    if (!find.step()) {
      find.reset();
      for (size_t k = 0; k < in_cols.size(); ++k) {
        if (k == status_col && running)
          insert_case.bind(static_cast<int>(k) + 1, kPending);
        else
          insert_case.bind(static_cast<int>(k) + 1, in_value(k));
      }
      insert_case.run();
      insert_case.reset();
      const int64_t out_id = sqlite3_last_insert_rowid(o.h);
      for (auto& c : copies) c.copy(in_id, out_id);
      out_db.fill_swept_columns(out_id, out_only);
      ++n.cases_added;
      continue;
    }
    const int64_t out_id = find.integer(0);
    const CaseOutcome kept{find.text(1), find.integer(2) != 0, find.integer(3) != 0, find.real(4), find.real(5)};
    find.reset();
    if (!better(candidate, kept)) {
      ++n.cases_kept;
      continue;
    }
    for (auto& e : erase) {
      e->bind(1, out_id).run();
      e->reset();
    }
    update_state.bind(1, out_id);
    for (size_t k = 0; k < state_cols.size(); ++k) {
      if (state_cols[k] == status_col && running)
        update_state.bind(static_cast<int>(k) + 2, kPending);
      else
        update_state.bind(static_cast<int>(k) + 2, in_value(state_cols[k]));
    }
    update_state.run();
    update_state.reset();
    for (auto& c : copies) c.copy(in_id, out_id);
    ++n.cases_replaced;
  }

  // studies: a run maps onto OUT's row of the same name, file and text whose cases agree with its
  // own at every study index both list (the shards of one run have one row), else it is added;
  // then its links are added to that row.
  const std::vector<std::string> study_cols = columns(i, "studies");
  {
    std::set<std::string> out_cols;
    for (const auto& c : columns(o, "studies")) out_cols.insert(lower(c));
    for (const auto& c : study_cols)
      if (!out_cols.count(lower(c)))
        throw InputError(i.path + ": table 'studies' has a column '" + c + "' that " + o.path + "'s has not");
  }
  const size_t name_col = column_index(study_cols, "name", i, "studies");
  const size_t file_col = column_index(study_cols, "file", i, "studies");
  const size_t text_col = column_index(study_cols, "text", i, "studies");
  Stmt in_studies(i, "SELECT id, " + column_list(study_cols) + " FROM studies ORDER BY id");
  Stmt in_links(i,
                "SELECT c.hash, sc.grid, sc.study_index, sc.fields FROM study_cases sc JOIN cases c ON c.id = sc.case_id "
                "WHERE sc.study_id = ?1 ORDER BY sc.study_index");
  Stmt candidates(o, "SELECT id FROM studies WHERE name = ?1 AND file = ?2 AND text = ?3 ORDER BY id");
  Stmt linked(o,
              "SELECT c.hash FROM study_cases sc JOIN cases c ON c.id = sc.case_id "
              "WHERE sc.study_id = ?1 AND sc.study_index = ?2");
  Stmt insert_study(o, "INSERT INTO studies (" + column_list(study_cols) + ") VALUES (" +
                           placeholders(study_cols.size()) + ")");
  Stmt link(o,
            "INSERT INTO study_cases (study_id, case_id, grid, study_index, fields) "
            "VALUES (?1, (SELECT id FROM cases WHERE hash = ?2), ?3, ?4, ?5) ON CONFLICT DO NOTHING");
  struct Link {
    std::string hash, grid;
    int64_t index;
    std::string fields;
  };
  while (in_studies.step()) {
    std::vector<Link> links;
    in_links.bind(1, in_studies.integer(0));
    while (in_links.step()) links.push_back({in_links.text(0), in_links.text(1), in_links.integer(2), in_links.text(3)});
    in_links.reset();
    std::vector<int64_t> rows;
    candidates.bind(1, in_studies.text(1 + static_cast<int>(name_col)))
        .bind(2, in_studies.text(1 + static_cast<int>(file_col)))
        .bind(3, in_studies.text(1 + static_cast<int>(text_col)));
    while (candidates.step()) rows.push_back(candidates.integer(0));
    candidates.reset();
    std::optional<int64_t> target;
    for (const int64_t id : rows) {
      bool agree = true;
      for (const Link& l : links) {
        linked.bind(1, id).bind(2, l.index);
        if (linked.step() && linked.text(0) != l.hash) agree = false;
        linked.reset();
        if (!agree) break;
      }
      if (agree) {
        target = id;
        break;
      }
    }
    if (!target) {
      for (size_t k = 0; k < study_cols.size(); ++k)
        insert_study.bind(static_cast<int>(k) + 1, in_studies.value(1 + static_cast<int>(k)));
      insert_study.run();
      insert_study.reset();
      target = sqlite3_last_insert_rowid(o.h);
      ++n.studies_added;
    }
    for (const Link& l : links) {
      link.bind(1, *target).bind(2, l.hash).bind(3, l.grid).bind(4, l.index).bind(5, l.fields).run();
      n.links_added += sqlite3_changes(o.h);
      link.reset();
    }
  }
  out_tx.commit();
  return n;  // the input's read transaction ends with in_tx
}

}  // namespace

bool better(const CaseOutcome& candidate, const CaseOutcome& kept) {
  const int a = rank(candidate), b = rank(kept);
  if (a != b) return a > b;
  if (a != 2) return false;  // two failures, or two cases without a result: OUT's
  if (candidate.optimal != kept.optimal) return candidate.optimal;
  const bool optimal = candidate.optimal;
  const int first = optimal ? compare_lower(candidate.objective, kept.objective)
                            : compare_lower(candidate.violation_dense, kept.violation_dense);
  if (first != 0) return first > 0;
  const int second = optimal ? compare_lower(candidate.violation_dense, kept.violation_dense)
                             : compare_lower(candidate.objective, kept.objective);
  return second > 0;
}

MergeSummary merge(const std::string& out_path, const std::vector<std::string>& inputs) {
  if (inputs.empty()) throw InputError("merge: no input database (motopt merge OUT IN...)");
  MergeSummary sum;
  // 1. Every input, read-only, before OUT is made or touched.
  for (const std::string& in : inputs) {
    check_not_out(in, out_path);
    Database db = Database::open(in, Access::kReadOnly);
    const Db d{db.handle(), in};
    const StudyInfo info = study_info(d, false);
    if (sum.study.empty())
      sum.study = info.name;
    else if (info.name != sum.study)
      throw InputError(in + ": holds study '" + info.name + "', not '" + sum.study + "' as " + inputs.front() +
                       " does (merge takes the databases of one study)");
  }
  // 2. OUT, under the runner lock (declared before the Database: released after it is closed).
  {
    std::error_code ec;
    sum.created = !std::filesystem::exists(out_path, ec) || std::filesystem::file_size(out_path, ec) == 0;
  }
  const RunnerLock lock(out_path);
  Database out = Database::open(out_path, Access::kWrite);
  {
    const Db o{out.handle(), out_path};
    const StudyInfo info = study_info(o, true);
    if (!info.name.empty() && info.name != sum.study)
      throw InputError(out_path + ": holds study '" + info.name + "', not the inputs' study '" + sum.study +
                       "' (merge takes the databases of one study)");
  }
  // 3. One transaction per input.
  for (size_t k = 0; k < inputs.size(); ++k) {
    if (stop_signal()) {
      sum.stopped = true;
      break;
    }
    try {
      check_not_out(inputs[k], out_path);
      Database in = Database::open(inputs[k], Access::kReadOnly);
      sum.inputs.push_back(merge_one(out, in, sum.study, sum.notes));
    } catch (const std::exception& e) {
      if (k == 0) throw;
      const std::string what = std::string(e.what()) + " (" + out_path + " holds the " + std::to_string(k) +
                               " input(s) before it, merged)";
      if (dynamic_cast<const InputError*>(&e)) throw InputError(what);
      throw std::runtime_error(what);
    }
  }
  const Db o{out.handle(), out_path};
  Stmt st(o, "SELECT status, count(*) FROM cases GROUP BY status");
  while (st.step()) {
    const int64_t c = st.integer(1);
    sum.cases += c;
    const std::string s = st.text(0);
    (s == "done" ? sum.done : s == "failed" ? sum.failed : sum.pending) += c;
  }
  return sum;
}

}  // namespace motopt::store
