#include "study/study.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <xxhash.h>

#include "model/errors.hpp"
#include "model/input_file.hpp"
#include "model/model.hpp"
#include "model/toml_util.hpp"
#include "motopt/version.hpp"

namespace motopt::study {
namespace tu = toml_util;
namespace {

/// Longest study or grid name: it becomes a file name and a column value.
constexpr size_t kMaxNameLength = 100;

/// 1 to kMaxNameLength of [A-Za-z0-9._-], not starting with '.' (no path, no hidden file).
bool is_plain_name(const std::string& s) {
  if (s.empty() || s.size() > kMaxNameLength || s[0] == '.') return false;
  return std::all_of(s.begin(), s.end(), [](unsigned char ch) {
    return std::isalnum(ch) || ch == '.' || ch == '_' || ch == '-';
  });
}

constexpr int kDefaultMaxCases = 10000;
constexpr double kMaxIntegerAxisValue = 9007199254740992.0;  // 2^53: integers exact in a double

std::string hex128(const XXH128_hash_t& h) {
  char buf[33];
  std::snprintf(buf, sizeof buf, "%016llx%016llx", static_cast<unsigned long long>(h.high64),
                static_cast<unsigned long long>(h.low64));
  return buf;
}

std::string file_hash(const std::string& path) {
  const std::string text = read_input_file(path, "robot file (needed for the case hash)", toml_util::kMaxInputFileBytes);
  return hex128(XXH3_128bits(text.data(), text.size()));
}

std::string node_text(const toml::node& n) {
  std::ostringstream s;
  n.visit([&](const auto& v) {
    if constexpr (toml::is_string<decltype(v)>) s << toml::value<std::string>(v.get());
    else s << v;
  });
  return s.str();
}

/// Values of one axis: a list, or {range = [start, stop, step]}, {linspace = [a, b, n]},
/// {logspace = [a, b, n]} (10^a … 10^b). The count is checked against `limit` (max_cases) in
/// double before anything is allocated, and every value generated must be a finite double.
std::vector<std::shared_ptr<toml::node>> axis_values(const std::string& file, const toml::node& spec,
                                                     const std::string& key, int limit) {
  std::vector<std::shared_ptr<toml::node>> out;
  auto where = tu::where(file, &spec, key);
  const auto too_many = [&](double count) {
    if (!(count <= limit))  // also NaN
      throw InputError(where + ": " + tu::number_text(count) + " values exceed max_cases = " + std::to_string(limit));
  };
  if (const toml::array* a = spec.as_array()) {
    too_many(static_cast<double>(a->size()));
    for (const auto& e : *a) {
      if (e.is_table() || e.is_array_of_tables()) throw InputError(where + ": axis values must be plain values");
      std::shared_ptr<toml::node> copy;
      e.visit([&](const auto& v) { copy = std::make_shared<std::decay_t<decltype(v)>>(v); });
      out.push_back(copy);
    }
  } else if (const toml::table* t = spec.as_table()) {
    if (t->size() != 1) throw InputError(where + ": expected a list or one of {range, linspace, logspace}");
    const std::string kind(t->cbegin()->first.str());
    const std::string p = key + ".";
    if (kind != "range" && kind != "linspace" && kind != "logspace")
      throw InputError(where + ": unknown axis kind '" + kind + "' (expected range, linspace or logspace)");
    const auto v = tu::get_number_list(file, *t, p, kind);  // finite numbers
    if (kind == "range") {
      if (v.size() != 3 || v[2] == 0 || (v[1] - v[0]) / v[2] < 0)
        throw InputError(where + ": range = [start, stop, step] with a step of the direction of stop − start");
      const bool integers = std::all_of(v.begin(), v.end(), [](double x) { return x == std::floor(x); }) &&
                            t->get(kind)->as_array()->is_homogeneous(toml::node_type::integer);
      if (integers && (std::abs(v[0]) > kMaxIntegerAxisValue || std::abs(v[1]) > kMaxIntegerAxisValue))
        throw InputError(where + ": integer range beyond ±2^53 (not exact in a double)");
      const double span = (v[1] - v[0]) / v[2];  // ≥ 0; +inf when stop − start overflows
      too_many(std::floor(span + 1e-9) + 1.0);
      const auto count = static_cast<long long>(std::floor(span + 1e-9)) + 1;
      for (long long i = 0; i < count; ++i) {
        double x = v[0] + static_cast<double>(i) * v[2];
        if (std::abs(x - v[1]) <= 1e-9 * std::abs(v[2])) x = v[1];  // the stop as written, not start + i·step
        if (!std::isfinite(x)) throw InputError(where + ": value " + std::to_string(i) + " is not a finite number");
        if (integers) out.push_back(std::make_shared<toml::value<int64_t>>(static_cast<int64_t>(std::llround(x))));
        else out.push_back(std::make_shared<toml::value<double>>(x));
      }
    } else {
      if (v.size() != 3 || !(v[2] >= 1) || v[2] != std::floor(v[2]))
        throw InputError(where + ": " + kind + " = [start, stop, count] with an integer count ≥ 1");
      too_many(v[2]);
      const auto count = static_cast<long long>(v[2]);
      for (long long i = 0; i < count; ++i) {
        const double f = count == 1 ? 0.0 : static_cast<double>(i) / static_cast<double>(count - 1);
        const double x = i == count - 1 && count > 1 ? v[1] : v[0] * (1.0 - f) + v[1] * f;  // both ends exact
        const double value = kind == "logspace" ? std::pow(10.0, x) : x;
        // 10^x must be a normal double: 10^400 is inf, 10^-400 is 0.
        if (!std::isfinite(value) || (kind == "logspace" && !std::isnormal(value)))
          throw InputError(where + ": value " + std::to_string(i) + " (" + (kind == "logspace" ? "10^" : "") +
                           tu::number_text(x) + ") is not a finite non-zero double");
        out.push_back(std::make_shared<toml::value<double>>(value));
      }
    }
  } else {
    throw InputError(where + ": an axis is a list of values or a table {range|linspace|logspace = [...]}");
  }
  if (out.empty()) throw InputError(where + ": empty axis");
  return out;
}

/// robot.urdf, robot.actuators and constraints.self_collision.capsules (a sidecar) made absolute
/// against `dir` when relative.
void absolutize_robot_paths(toml::table& t, const std::string& dir) {
  const std::pair<toml::table*, const char*> paths[] = {{t["robot"].as_table(), "urdf"},
                                                        {t["robot"].as_table(), "actuators"},
                                                        {t["constraints"]["self_collision"].as_table(), "capsules"}};
  for (const auto& [table, key] : paths)
    if (auto* v = table ? table->get_as<std::string>(key) : nullptr;
        v && !v->get().empty() && std::filesystem::path(v->get()).is_relative())
      table->insert_or_assign(key, std::filesystem::absolute(std::filesystem::path(dir) / v->get()).lexically_normal().string());
}

struct Axis {
  std::vector<std::string> keys;                               // 1 key, or several for a zip
  std::vector<std::vector<std::shared_ptr<toml::node>>> values;  // values[key][i]
  size_t size() const { return values.front().size(); }
};

}  // namespace

std::string case_hash(const problem::Case& c) {
  toml::table t = c.resolved;
  // Resources, not results: the thread count changes no result (README), so cases differing only
  // in it are one case.
  if (toml::table* solver = t["solver"].as_table()) solver->erase("threads");
  toml::table& robot = *t["robot"].as_table();
  robot.insert_or_assign("urdf", file_hash(c.urdf));
  const std::string act = c.actuators.empty() ? default_actuators_path(c.urdf) : c.actuators;
  std::error_code ec;
  if (std::filesystem::exists(act, ec) || ec) robot.insert_or_assign("actuators", file_hash(act));
  std::ostringstream s;
  s << t << "\nmotopt " << kVersion << "\n";
  const std::string text = s.str();
  return hex128(XXH3_128bits(text.data(), text.size()));
}

problem::Case parse_case_text(const std::string& toml_text, const std::string& origin) {
  toml::table doc;
  try {
    doc = toml::parse(toml_text, origin);
  } catch (const toml::parse_error& e) {
    throw InputError(origin + ": stored case does not parse: " + std::string(e.description()));
  }
  return problem::parse_case(doc, origin, "");
}

Study load_study(const std::string& path) {
  Study st;
  st.file = path;
  toml::table doc = tu::parse_file(path, &st.text);
  const bool case_file = !doc.contains("base") && doc.contains("robot");
  if (case_file) {
    // A case file is a study of one case: itself.
    toml::table one{{"base", std::filesystem::path(path).filename().string()}};
    if (auto n = doc.get_as<std::string>("name")) one.insert("name", n->get());
    if (auto d = doc.get_as<std::string>("description")) one.insert("description", d->get());
    doc = one;
  }
  tu::check_keys(path, doc, "", {"name", "description", "base", "set", "max_cases", "grid"});
  st.name = tu::get_string_or(path, doc, "", "name", std::filesystem::path(path).stem().string());
  // The name is the default database's file name (results/<name>.sqlite): one plain file name.
  if (!is_plain_name(st.name))
    throw tu::key_error(path, doc.get("name") ? doc.get("name") : &doc, "name", "'" + st.name +
                     "' must be 1 to " + std::to_string(kMaxNameLength) +
                     " letters, digits, '.', '_' or '-', not starting with '.' (it names results/<name>.sqlite)");
  st.description = tu::get_string_or(path, doc, "", "description", "");
  const int max_cases = tu::get_int_in_or(path, doc, "", "max_cases", 1, kMaxCases, kDefaultMaxCases);
  const std::string dir = std::filesystem::path(path).parent_path().string();

  // The base case: a file (its paths relative to itself) or an inline table (relative to the study).
  toml::table base;
  std::string base_file = path, base_dir = dir;
  const toml::node* b = doc.get("base");
  if (!b) throw InputError(path + ": key 'base': missing (a case file name or an inline [base] table)");
  if (const auto* s = b->as_string()) {
    base_file = (std::filesystem::path(dir) / s->get()).lexically_normal().string();
    const std::string at = tu::where(path, b, "base");
    std::error_code ec;
    if (s->get().empty()) throw InputError(at + ": empty (a case file name)");
    if (!std::filesystem::exists(base_file, ec)) throw InputError(at + ": no such case file: " + base_file);
    if (std::filesystem::is_directory(base_file, ec)) throw InputError(at + ": " + base_file + " is a directory, not a case file");
    if (!case_file && std::filesystem::equivalent(base_file, path, ec))
      throw InputError(at + ": names the study file itself (a study's base is a case file)");
    try {
      base = tu::parse_file(base_file);
    } catch (const TomlSyntaxError&) {
      throw;  // its own FILE:LINE:COL first
    } catch (const InputError& e) {
      // Unreadable or empty.
      throw InputError(at + ": " + e.what());
    }
    if (!base.contains("robot") && (base.contains("base") || base.contains("grid")))
      throw InputError(at + ": " + base_file + " is a study file, not a case file");
    base_dir = std::filesystem::path(base_file).parent_path().string();
  } else if (const auto* t = b->as_table()) {
    base = *t;
  } else {
    throw tu::key_error(path, b, "base", "expected a case file name or a table");
  }
  // Resolve the robot paths once, so stored cases do not depend on where they were read from:
  // the base's against the base's directory, those a `set` or an axis gives against the study's.
  absolutize_robot_paths(base, base_dir);
  // Validate the base itself first: its errors name its own file.
  problem::parse_case(base, base_file, "");
  // Fixed changes to the base for every case of the study: set = { "dotted.key" = value, … }.
  if (const toml::node* sn = doc.get("set")) {
    const toml::table* st_set = sn->as_table();
    if (!st_set) throw tu::key_error(path, sn, "set", "expected a table { \"dotted.key\" = value }");
    for (const auto& [k, v] : *st_set) problem::set_path(base, std::string(k.str()), v, tu::where(path, &v, "set." + std::string(k.str())));
    absolutize_robot_paths(base, dir);
    try {
      problem::parse_case(base, base_file, "");
    } catch (const InputError& e) {
      throw tu::key_error(path, sn, "set", std::string(e.what()));
    }
  }

  const toml::array* grids = nullptr;
  if (const toml::node* g = doc.get("grid")) {
    grids = g->as_array();
    if (!grids || !grids->is_array_of_tables())
      throw tu::key_error(path, g, "grid", "expected [[grid]] tables");
  }
  // The grids are used in place: toml++ copies lose the source positions errors cite.
  const toml::table base_only{{"name", "base"}};  // no grid: the base case alone
  std::vector<const toml::table*> grid_tables;
  if (grids) for (const auto& g : *grids) grid_tables.push_back(g.as_table());
  if (grid_tables.empty()) grid_tables.push_back(&base_only);

  std::set<std::string> names;
  std::set<std::string> swept;
  long long total = 0;
  for (size_t gi = 0; gi < grid_tables.size(); ++gi) {
    const toml::table& g = *grid_tables[gi];
    const std::string gp = "grid[" + std::to_string(gi) + "].";
    tu::check_keys(path, g, gp, {"name", "axes", "zip"});
    const std::string gname = tu::get_string_or(path, g, gp, "name", "grid" + std::to_string(gi));
    if (!is_plain_name(gname))
      throw tu::key_error(path, g.get("name") ? g.get("name") : &g, gp + "name", "'" + gname +
                       "' must be 1 to " + std::to_string(kMaxNameLength) +
                       " letters, digits, '.', '_' or '-', not starting with '.'");
    if (!names.insert(gname).second)
      throw tu::key_error(path, g.get("name") ? g.get("name") : &g, gp + "name", "duplicate grid name '" + gname + "'");
    std::vector<Axis> axes;
    if (const toml::node* a = g.get("axes")) {
      const toml::table* at = a->as_table();
      if (!at) throw tu::key_error(path, a, gp + "axes", "expected a table of axes");
      // In the order of the file (toml++ iterates tables by key): the last axis varies fastest.
      std::vector<std::pair<std::string, const toml::node*>> ordered;
      for (const auto& [k, v] : *at) ordered.emplace_back(std::string(k.str()), &v);
      std::stable_sort(ordered.begin(), ordered.end(), [](const auto& a, const auto& b) {
        const auto &pa = a.second->source().begin, &pb = b.second->source().begin;
        return pa.line != pb.line ? pa.line < pb.line : pa.column < pb.column;
      });
      for (const auto& [key, v] : ordered) axes.push_back({{key}, {axis_values(path, *v, gp + "axes." + key, max_cases)}});
    }
    if (const toml::node* z = g.get("zip")) {
      const toml::array* za = z->as_array();
      if (!za || !za->is_array_of_tables()) throw tu::key_error(path, z, gp + "zip", "expected [[grid.zip]] tables");
      for (size_t zi = 0; zi < za->size(); ++zi) {
        const toml::table& zt = *(*za)[zi].as_table();
        Axis axis;
        for (const auto& [k, v] : zt) {
          const std::string key(k.str());
          axis.keys.push_back(key);
          axis.values.push_back(axis_values(path, v, gp + "zip[" + std::to_string(zi) + "]." + key, max_cases));
          if (axis.values.back().size() != axis.values.front().size())
            throw tu::key_error(path, &v, gp + "zip[" + std::to_string(zi) + "]." + key, "zipped fields must have equal lengths (" + std::to_string(axis.values.back().size()) +
                             " vs " + std::to_string(axis.values.front().size()) + ")");
        }
        if (axis.keys.empty()) throw tu::key_error(path, &zt, gp + "zip[" + std::to_string(zi) + "]", "empty zip");
        axes.push_back(std::move(axis));
      }
    }
    long long count = 1;
    for (const auto& a : axes) {
      count *= static_cast<long long>(a.size());
      if (total + count > max_cases)
        throw InputError(path + ": grid '" + gname + "' makes the study exceed max_cases = " + std::to_string(max_cases) +
                         " (raise max_cases if this is intended)");
    }
    std::set<std::string> grid_keys;
    for (const auto& a : axes)
      for (const auto& k : a.keys) {
        if (!grid_keys.insert(k).second) throw InputError(path + ": grid '" + gname + "' sweeps '" + k + "' twice");
        if (swept.insert(k).second) st.swept_fields.push_back(k);
      }
    // Cartesian product, last axis fastest.
    std::vector<int> pos(axes.size(), 0);
    for (long long c = 0; c < count; ++c) {
      long long rest = c;
      for (int a = static_cast<int>(axes.size()) - 1; a >= 0; --a) {
        pos[a] = static_cast<int>(rest % static_cast<long long>(axes[a].size()));
        rest /= static_cast<long long>(axes[a].size());
      }
      toml::table t = base;
      StudyCase sc;
      sc.grid = gname;
      sc.index = static_cast<int>(total + c);
      sc.axis_position = pos;
      for (size_t a = 0; a < axes.size(); ++a)
        for (size_t k = 0; k < axes[a].keys.size(); ++k) {
          const toml::node& value = *axes[a].values[k][pos[a]];
          problem::set_path(t, axes[a].keys[k], value, path + ": grid '" + gname + "' axis '" + axes[a].keys[k] + "'");
          sc.fields.emplace_back(axes[a].keys[k], node_text(value));
        }
      absolutize_robot_paths(t, dir);
      problem::Case pc;
      try {
        pc = problem::parse_case(t, base_file, "");
        std::ostringstream s;
        s << pc.resolved;
        sc.case_toml = s.str();
        sc.hash = case_hash(pc);  // reads the robot files: a missing one is this case's error
      } catch (const InputError& e) {
        std::string fields;
        for (const auto& [k, v] : sc.fields) fields += (fields.empty() ? "" : ", ") + k + " = " + v;
        throw tu::key_error(path, &g, gp.substr(0, gp.size() - 1), "grid '" + gname + "' case " +
                         std::to_string(c) + " (" + fields + "): " + e.what());
      }
      st.cases.push_back(std::move(sc));
    }
    total += count;
  }
  return st;
}

}  // namespace motopt::study
