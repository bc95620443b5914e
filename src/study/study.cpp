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
#include "study/design.hpp"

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

/// A value as TOML text; a non-integral double in the shortest text that reads back to it (0.7,
/// not toml++'s 0.69999999999999996).
std::string node_text(const toml::node& n) {
  if (const auto d = n.value_exact<double>(); d && std::isfinite(*d) && *d != std::floor(*d))
    return tu::number_text(*d);
  std::ostringstream s;
  n.visit([&](const auto& v) {
    if constexpr (toml::is_string<decltype(v)>) s << toml::value<std::string>(v.get());
    else s << v;
  });
  return s.str();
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
  tu::check_keys(path, doc, "", {"name", "description", "base", "set", "max_cases", "sensitivities", "grid"});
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

  // Fields whose dJ*/dθ every case stores besides its grid's continuous ones.
  std::vector<std::string> listed_sensitivities;
  if (const toml::node* sn = doc.get("sensitivities")) {
    const toml::array* sa = sn->as_array();
    if (!sa) throw tu::key_error(path, sn, "sensitivities", "expected a list of dotted case paths");
    for (const auto& e : *sa) {
      const auto* f = e.as_string();
      if (!f || f->get().empty()) throw tu::key_error(path, &e, "sensitivities", "expected a list of dotted case paths");
      if (std::find(listed_sensitivities.begin(), listed_sensitivities.end(), f->get()) != listed_sensitivities.end())
        throw tu::key_error(path, &e, "sensitivities", "'" + f->get() + "' listed twice");
      listed_sensitivities.push_back(f->get());
    }
  }
  st.sensitivity_fields = listed_sensitivities;

  std::set<std::string> names;
  std::set<std::string> swept;
  long long total = 0;
  for (size_t gi = 0; gi < grid_tables.size(); ++gi) {
    const toml::table& g = *grid_tables[gi];
    const std::string gp = "grid[" + std::to_string(gi) + "].";
    // The design kind: "grid" unless a points file is named.
    const std::string kind = tu::get_string_or(path, g, gp, "kind", g.contains("points") ? "points" : "grid");
    const DesignEntry* entry = nullptr;
    std::string kinds;
    for (const auto& e : design_registry()) {
      kinds += (kinds.empty() ? "" : ", ") + std::string(e.kind);
      if (kind == e.kind) entry = &e;
    }
    if (!entry) throw tu::key_error(path, g.get("kind"), gp + "kind", "unknown design kind '" + kind + "' (expected one of: " + kinds + ")");
    std::set<std::string> keys = {"name", "kind"};
    keys.insert(entry->keys.begin(), entry->keys.end());
    tu::check_keys(path, g, gp, keys);
    const std::string gname = tu::get_string_or(path, g, gp, "name", "grid" + std::to_string(gi));
    if (!is_plain_name(gname))
      throw tu::key_error(path, g.get("name") ? g.get("name") : &g, gp + "name", "'" + gname +
                       "' must be 1 to " + std::to_string(kMaxNameLength) +
                       " letters, digits, '.', '_' or '-', not starting with '.'");
    if (!names.insert(gname).second)
      throw tu::key_error(path, g.get("name") ? g.get("name") : &g, gp + "name", "duplicate grid name '" + gname + "'");

    DesignInput in;
    in.file = path, in.dir = dir, in.grid = &g, in.prefix = gp, in.name = gname;
    in.max_cases = max_cases;
    in.limit = static_cast<int>(max_cases - total);
    in.base = &base, in.base_file = base_file;
    const DesignPoints design = entry->expand(in);
    const long long count = static_cast<long long>(design.values.size());
    if (total + count > max_cases)
      throw InputError(path + ": grid '" + gname + "' makes the study exceed max_cases = " + std::to_string(max_cases) +
                       " (raise max_cases if this is intended)");
    std::set<std::string> grid_keys;
    for (const auto& k : design.fields) {
      if (!grid_keys.insert(k).second) throw InputError(path + ": grid '" + gname + "' sweeps '" + k + "' twice");
      if (swept.insert(k).second) st.swept_fields.push_back(k);
    }
    for (long long c = 0; c < count; ++c) {
      const auto& values = design.values[static_cast<size_t>(c)];
      const std::string origin = design.origin.empty() ? "" : design.origin[static_cast<size_t>(c)];
      toml::table t = base;
      StudyCase sc;
      sc.grid = gname;
      sc.index = static_cast<int>(total + c);
      sc.position = design.position[static_cast<size_t>(c)];
      for (size_t k = 0; k < design.fields.size(); ++k) {
        problem::set_path(t, design.fields[k], *values[k],
                          origin.empty() ? path + ": grid '" + gname + "' axis '" + design.fields[k] + "'" : origin);
        sc.fields.emplace_back(design.fields[k], node_text(*values[k]));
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
        if (!origin.empty())
          throw InputError(origin + ": point (" + fields + "): " + e.what() + " (grid '" + gname + "' of " + path + ")");
        throw tu::key_error(path, &g, gp.substr(0, gp.size() - 1), "grid '" + gname + "' case " +
                         std::to_string(c) + " (" + fields + "): " + e.what());
      }
      // dJ*/dθ is stored for every swept field that is floating-point in the resolved case, and
      // for the listed ones, which must be.
      for (const auto& f : design.fields)
        if (const toml::node* n = pc.resolved.at_path(f).node(); n && n->is_floating_point()) sc.sensitivity_fields.push_back(f);
      for (const auto& f : listed_sensitivities) {
        if (std::find(sc.sensitivity_fields.begin(), sc.sensitivity_fields.end(), f) == sc.sensitivity_fields.end())
          sc.sensitivity_fields.push_back(f);
        const toml::node* n = pc.resolved.at_path(f).node();
        if (!n || !n->is_floating_point())
          throw tu::key_error(path, doc.get("sensitivities"), "sensitivities",
                              "'" + f + "' is " + (n ? "not a floating-point field" : "not a key") + " of grid '" + gname +
                              "' case " + std::to_string(c) + " (dJ*/dθ needs a continuous field)");
      }
      st.cases.push_back(std::move(sc));
    }
    total += count;
  }
  return st;
}

}  // namespace motopt::study
