// motopt query / show: reading a results database (src/store, schema in store/schema.md); export is cmd_export.cpp.

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "cli/commands.hpp"
#include "cli/output.hpp"
#include "model/errors.hpp"
#include "solver/solve.hpp"
#include "store/database.hpp"

namespace motopt::cli {
namespace {

using store::QueryTable;
using store::ValueType;

// ---------------------------------------------------------------------------------------------
// query

/// Display width of UTF-8 text: one column per code point (continuation bytes do not count).
size_t display_width(const std::string& s) {
  size_t n = 0;
  for (unsigned char c : s) n += (c & 0xC0) != 0x80;
  return n;
}

/// One line per row in the table format: control characters shown as escapes.
std::string escape_for_table(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '\n')
      out += "\\n";
    else if (c == '\r')
      out += "\\r";
    else if (c == '\t')
      out += "\\t";
    else
      out += c;
  }
  return out;
}

void print_table(std::ostream& os, const QueryTable& t) {
  const size_t n = t.columns.size();
  std::vector<std::vector<std::string>> cells;
  std::vector<size_t> width(n, 0);
  std::vector<bool> numeric(n, true);  // right-aligned: every non-NULL value is a number
  for (size_t c = 0; c < n; ++c) width[c] = display_width(t.columns[c]);
  for (size_t r = 0; r < t.rows.size(); ++r) {
    std::vector<std::string> row;
    for (size_t c = 0; c < n; ++c) {
      row.push_back(t.rows[r][c] ? escape_for_table(*t.rows[r][c]) : "NULL");
      width[c] = std::max(width[c], display_width(row.back()));
      const ValueType ty = t.types[r][c];
      if (ty != ValueType::kInteger && ty != ValueType::kReal && ty != ValueType::kNull) numeric[c] = false;
    }
    cells.push_back(std::move(row));
  }
  auto print_row = [&](const std::vector<std::string>& row) {
    std::string line;
    for (size_t c = 0; c < n; ++c) {
      const std::string pad(width[c] - display_width(row[c]), ' ');
      if (c) line += "  ";
      line += numeric[c] ? pad + row[c] : row[c] + (c + 1 < n ? pad : "");
    }
    os << line << "\n";
  };
  print_row(t.columns);
  std::string rule;
  for (size_t c = 0; c < n; ++c) rule += (c ? "  " : "") + std::string(width[c], '-');
  os << rule << "\n";
  for (const auto& row : cells) print_row(row);
  os << "(" << t.rows.size() << (t.rows.size() == 1 ? " row)\n" : " rows)\n");
}

void print_csv(std::ostream& os, const QueryTable& t) {
  for (size_t c = 0; c < t.columns.size(); ++c) os << (c ? "," : "") << csv_field(t.columns[c]);
  os << "\n";
  for (const auto& row : t.rows) {
    for (size_t c = 0; c < row.size(); ++c) os << (c ? "," : "") << csv_field(row[c]);
    os << "\n";
  }
}

/// An array of objects, one per row; numbers stay numbers (non-finite REALs become null, as JSON
/// has none); a repeated column name gets ":2", ":3", … appended.
void print_json(std::ostream& os, const QueryTable& t) {
  std::vector<std::string> keys;
  std::map<std::string, int> seen;
  for (const auto& c : t.columns) {
    const int k = ++seen[c];
    keys.push_back(k == 1 ? c : c + ":" + std::to_string(k));
  }
  os << "[";
  for (size_t r = 0; r < t.rows.size(); ++r) {
    nlohmann::ordered_json o = nlohmann::ordered_json::object();
    for (size_t c = 0; c < keys.size(); ++c) {
      const auto& v = t.rows[r][c];
      switch (t.types[r][c]) {
        case ValueType::kNull:
          o[keys[c]] = nullptr;
          break;
        case ValueType::kInteger:
          o[keys[c]] = std::stoll(*v);
          break;
        case ValueType::kReal: {
          const double d = std::strtod(v->c_str(), nullptr);
          o[keys[c]] = std::isfinite(d) ? nlohmann::ordered_json(d) : nlohmann::ordered_json(nullptr);
          break;
        }
        default:
          o[keys[c]] = *v;
      }
    }
    os << (r ? ",\n " : "\n ") << o.dump();
  }
  os << (t.rows.empty() ? "]\n" : "\n]\n");
}

struct QueryOptions {
  std::string db, sql, format = "table";
  store::QueryLimits limits;
};

void run_query(const QueryOptions& o) {
  store::Database db = store::Database::open(o.db, store::Access::kReadOnly);
  const QueryTable t = db.query(o.sql, o.limits);
  if (o.format == "csv")
    print_csv(std::cout, t);
  else if (o.format == "json")
    print_json(std::cout, t);
  else
    print_table(std::cout, t);
}

// ---------------------------------------------------------------------------------------------
// show

std::string stats_text(const store::Stats& s, const char* format) {
  char buf[160];
  std::snprintf(buf, sizeof buf, format, s.min, s.median, s.max);
  return buf;
}

/// `show DB CASE`: the case's status and its stored sensitivities.
void show_case(store::Database& db, const std::string& key) {
  const store::StoredCase sc = db.find_case(key);
  std::cout << db.path() << ": case " << sc.id << " (" << sc.hash << "), grid " << sc.grid << ", " << sc.status << "\n";
  if (sc.sensitivities.empty()) {
    std::cout << "no sensitivities stored\n";
    return;
  }
  print_sensitivities(std::cout, sc.sensitivities);
}

void run_show(const std::string& path, const std::string& case_key) {
  store::Database db = store::Database::open(path, store::Access::kReadOnly);
  if (!case_key.empty()) return show_case(db, case_key);
  const QueryTable totals = db.query("SELECT status, count(*) FROM cases GROUP BY status ORDER BY status");
  int cases = 0;
  std::string by_status;
  for (const auto& row : totals.rows) {
    cases += std::stoi(*row[1]);
    by_status += (by_status.empty() ? "" : ", ") + *row[1] + " " + *row[0];
  }
  const std::vector<store::StudySummary> studies = db.study_summaries();
  std::printf("%s: %zu stud%s, %d case%s%s%s%s\n", path.c_str(), studies.size(), studies.size() == 1 ? "y" : "ies",
              cases, cases == 1 ? "" : "s", by_status.empty() ? "" : " (", by_status.c_str(),
              by_status.empty() ? "" : ")");
  for (const auto& s : studies) {
    std::printf("\nstudy %lld  %s  (%s)\n", static_cast<long long>(s.id), s.name.c_str(), s.file.c_str());
    if (!s.description.empty()) std::printf("  description  %s\n", s.description.c_str());
    std::printf("  started      %s on %s, motopt %s (git %s)\n", s.started_at.c_str(), s.host.c_str(),
                s.motopt_version.c_str(), s.git_commit.c_str());
    std::string grids;
    for (const auto& [g, n] : s.grids) grids += (grids.empty() ? "" : ", ") + g + " (" + std::to_string(n) + ")";
    if (!grids.empty()) std::printf("  grids        %s\n", grids.c_str());
    std::string statuses;
    for (const char* st : {"done", "failed", "running", "pending"})
      if (auto it = s.by_status.find(st); it != s.by_status.end())
        statuses += (statuses.empty() ? "" : ", ") + std::to_string(it->second) + " " + st;
    std::printf("  cases        %d%s%s\n", s.cases, statuses.empty() ? "" : ": ", statuses.c_str());
    const int done = s.by_status.count("done") ? s.by_status.at("done") : 0;
    if (done == 0) continue;
    std::printf("  optimal      %d of %d done\n", s.optimal, done);
    if (s.energy.count > 0)
      std::printf("  energy       %s J (%d cases)\n", stats_text(s.energy, "min %.4g / median %.4g / max %.4g").c_str(),
                  s.energy.count);
    else
      std::printf("  energy       none (no actuator data)\n");
    std::printf("  iterations   median %.0f (min %.0f, max %.0f)\n", s.iterations.median, s.iterations.min,
                s.iterations.max);
    std::printf("  time total   median %.3g s (min %.3g, max %.3g)\n", s.time_total.median, s.time_total.min,
                s.time_total.max);
  }
}

}  // namespace

void add_query_command(CLI::App& app) {
  auto o = std::make_shared<QueryOptions>();
  CLI::App* sub = app.add_subcommand("query", "Run one read-only SQL statement on a results database and print the rows");
  sub->add_option("db", o->db, "results database (.sqlite), opened read-only")->required();
  sub->add_option("sql", o->sql,
                  "one read-only statement, e.g. \"SELECT hash, energy FROM case_results WHERE status = 'done'\"")
      ->required();
  sub->add_option("--format", o->format, "table, csv or json")
      ->check(CLI::IsMember({"table", "csv", "json"}))
      ->capture_default_str();
  sub->add_option("--timeout", o->limits.timeout, "stop the query after S seconds of wall-clock (> 0)")
      ->capture_default_str();
  sub->add_option("--max-rows", o->limits.max_rows, "refuse a result of more than N rows (≥ 1)")
      ->capture_default_str();
  sub->callback([o] { run_query(*o); });
}

void add_show_command(CLI::App& app) {
  auto db = std::make_shared<std::string>();
  auto case_key = std::make_shared<std::string>();
  CLI::App* sub = app.add_subcommand(
      "show", "Summarize a results database: each study, its cases and results; or one case and its dJ*/dθ");
  sub->add_option("db", *db, "results database (.sqlite)")->required();
  sub->add_option("case", *case_key, "a case id, or at least 6 hex digits of its hash: its stored sensitivities");
  sub->callback([db, case_key] { run_show(*db, *case_key); });
}

}  // namespace motopt::cli
