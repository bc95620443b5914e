#include "study/designs/points.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include <boost/tokenizer.hpp>

#include "model/errors.hpp"
#include "model/input_file.hpp"
#include "model/toml_util.hpp"
#include "problem/case.hpp"

namespace motopt::study {
namespace tu = toml_util;
namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

std::vector<std::string> split_csv_line(const std::string& line, const std::string& where) {
  using Tokenizer = boost::tokenizer<boost::escaped_list_separator<char>>;
  std::vector<std::string> cells;
  // Boost's tokenizer takes an unclosed quote to the end of the line: a quote left open is an error.
  if (std::count(line.begin(), line.end(), '"') % 2 != 0) throw InputError(where + ": not a CSV line (a quote is not closed)");
  try {
    // Backslash is no escape in CSV: '\0' stands for "none".
    Tokenizer tok(line, boost::escaped_list_separator<char>('\0', ',', '"'));
    for (const auto& t : tok) cells.push_back(trim(t));
  } catch (const boost::escaped_list_error& e) {
    throw InputError(where + ": not a CSV line (" + e.what() + ")");
  }
  return cells;
}

/// A cell as a TOML value: an integer, a finite decimal number, true/false, else text.
std::shared_ptr<toml::node> cell_value(const std::string& s, const std::string& where) {
  if (s.empty()) throw InputError(where + ": empty value");
  const char* b = s.data();
  const char* e = b + s.size();
  int64_t i = 0;
  if (auto r = std::from_chars(b, e, i); r.ec == std::errc() && r.ptr == e) return std::make_shared<toml::value<int64_t>>(i);
  double d = 0;
  if (auto r = std::from_chars(b, e, d); r.ptr == e && (r.ec == std::errc() || r.ec == std::errc::result_out_of_range)) {
    if (r.ec != std::errc() || !std::isfinite(d)) throw InputError(where + ": '" + s + "' is not a finite double");
    return std::make_shared<toml::value<double>>(d);
  }
  if (s == "true" || s == "false") return std::make_shared<toml::value<bool>>(s == "true");
  return std::make_shared<toml::value<std::string>>(s);
}

/// The points of a CSV text (`csv` names it in errors).
DesignPoints read_points(const DesignInput& in, const std::string& csv, const std::string& text) {
  DesignPoints out;
  std::istringstream lines(text);
  std::string line;
  int line_no = 0, header_line = 0;
  std::vector<int> row_line;
  std::vector<std::vector<std::string>> cells;
  while (std::getline(lines, line)) {
    ++line_no;
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    const std::string where = csv + ":" + std::to_string(line_no);
    std::vector<std::string> c = split_csv_line(t, where);
    if (!header_line) {
      header_line = line_no;
      std::set<std::string> seen;
      for (const auto& name : c) {
        if (name.empty()) throw InputError(where + ": an empty column name (each column names a dotted case path)");
        if (!seen.insert(name).second) throw InputError(where + ": column '" + name + "' appears twice");
      }
      out.fields = c;
      continue;
    }
    if (c.size() != out.fields.size())
      throw InputError(where + ": " + std::to_string(c.size()) + " values for " + std::to_string(out.fields.size()) + " columns");
    if (static_cast<int>(cells.size()) >= in.limit)
      throw InputError(where + ": more points than max_cases = " + std::to_string(in.max_cases) +
                       " allows (raise max_cases if this is intended)");
    cells.push_back(std::move(c));
    row_line.push_back(line_no);
  }
  if (!header_line) throw InputError(csv + ": no header row (one dotted case path per column)");
  if (cells.empty()) throw InputError(csv + ": no design points below the header");

  for (size_t r = 0; r < cells.size(); ++r) {
    std::vector<std::shared_ptr<toml::node>> values;
    for (size_t k = 0; k < out.fields.size(); ++k)
      values.push_back(cell_value(cells[r][k], csv + ":" + std::to_string(row_line[r]) + ": column '" + out.fields[k] + "'"));
    out.values.push_back(std::move(values));
    out.origin.push_back(csv + ":" + std::to_string(row_line[r]));
  }

  // Every column must be a key of the case: set alone on the base, it must not be unknown.
  const std::string header_where = csv + ":" + std::to_string(header_line);
  for (size_t k = 0; k < out.fields.size(); ++k) {
    toml::table t = *in.base;
    try {
      problem::set_path(t, out.fields[k], *out.values[0][k], header_where);
      problem::parse_case(t, in.base_file, "");
    } catch (const InputError& e) {
      if (e.key() == out.fields[k] && e.problem().rfind("unknown key", 0) == 0)
        throw InputError(header_where + ": column '" + out.fields[k] + "': not a case key (" + e.problem() + ")");
      if (e.problem().rfind(header_where, 0) == 0) throw InputError(header_where + ": column '" + out.fields[k] + "': " +
                                                                   e.problem().substr(header_where.size() + 2));
      // Other errors are about the value: reported with the point's line when its case is read.
    }
  }

  // Positions: each numeric column scaled to [0, 1] by its range; other columns by the rank of
  // their distinct values.
  const size_t n = out.values.size();
  out.position.assign(n, std::vector<double>(out.fields.size(), 0.0));
  for (size_t k = 0; k < out.fields.size(); ++k) {
    bool numeric = true;
    std::vector<double> v(n);
    for (size_t r = 0; r < n && numeric; ++r) {
      const auto x = out.values[r][k]->value<double>();
      numeric = x.has_value() && !out.values[r][k]->is_boolean();
      if (numeric) v[r] = *x;
    }
    if (!numeric) {
      std::map<std::string, size_t> rank;
      for (size_t r = 0; r < n; ++r) rank.emplace(cells[r][k], 0);
      size_t i = 0;
      for (auto& [s, idx] : rank) idx = i++;
      for (size_t r = 0; r < n; ++r) v[r] = static_cast<double>(rank[cells[r][k]]);
    }
    const double lo = *std::min_element(v.begin(), v.end()), hi = *std::max_element(v.begin(), v.end());
    for (size_t r = 0; r < n; ++r) out.position[r][k] = hi > lo ? (v[r] - lo) / (hi - lo) : 0.0;
  }
  return out;
}

}  // namespace

DesignPoints expand_points(const DesignInput& in) {
  const toml::table& g = *in.grid;
  const std::string key = in.prefix + "points";
  const toml::node* pn = g.get("points");
  if (!pn) throw tu::key_error(in.file, &g, key, "missing: a CSV file of design points");
  const auto* ps = pn->as_string();
  if (!ps || ps->get().empty()) throw tu::key_error(in.file, pn, key, "expected the name of a CSV file");
  const std::filesystem::path p(ps->get());
  const std::string csv = (p.is_relative() ? std::filesystem::path(in.dir) / p : p).lexically_normal().string();
  std::string text;
  try {
    text = read_input_file(csv, "points file", tu::kMaxInputFileBytes);
  } catch (const InputError& e) {
    throw tu::key_error(in.file, pn, key, e.what());
  }

  // Errors name the CSV file and line first, then the study key that named the file.
  const std::string named_by = " (points of " + tu::where(in.file, pn, key) + ")";
  try {
    return read_points(in, csv, text);
  } catch (const InputError& e) {
    throw InputError(std::string(e.what()) + named_by);
  }
}

}  // namespace motopt::study
