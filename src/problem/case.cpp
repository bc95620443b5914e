#include "problem/case.hpp"

#include <algorithm>
#include <cmath>
#include <cctype>
#include <charconv>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <numbers>
#include <sstream>

#include "model/errors.hpp"
#include "model/toml_util.hpp"
#include "problem/case_reader.hpp"
#include "problem/constraint.hpp"
#include "problem/criterion.hpp"

namespace motopt::problem {
namespace tu = toml_util;
namespace {

static_assert(kMinDenseCheckRate * kMaxTf <= kMaxDenseCheckSamples, "the default dense check must fit its bound");

/// Integer range of an Ipopt option: motopt's own limit for those it sets, else Ipopt's Index.
std::pair<int, int> ipopt_int_range(const std::string& key) {
  if (key == "max_iter") return {0, kMaxIterations};
  if (key == "limited_memory_max_history") return {0, kMaxLbfgsHistory};
  return {std::numeric_limits<int>::min(), std::numeric_limits<int>::max()};
}

/// An Ipopt option given as text that reads as a number (Ipopt converts it with strtod or
/// strtol): finite, and an integer within ipopt_int_range.
void check_ipopt_number_text(const std::string& file, const toml::node& v, const std::string& key,
                             const std::string& text) {
  if (text.empty()) return;
  char* end = nullptr;
  const double x = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size()) return;  // not a number: a string option such as "mumps"
  if (!std::isfinite(x)) throw tu::key_error(file, &v, key, "not a finite number: '" + text + "'");
  const auto [lo, hi] = ipopt_int_range(key.substr(key.rfind('.') + 1));
  if (text.find_first_not_of("+-0123456789") == std::string::npos && (x < lo || x > hi))
    throw tu::key_error(file, &v, key, "must be an integer in [" + std::to_string(lo) + ", " +
                     std::to_string(hi) + "], got " + text);
}

std::string resolve(const std::string& base_dir, const std::string& p) {
  if (p.empty()) return p;
  std::filesystem::path path(p);
  if (path.is_absolute() || base_dir.empty()) return path.lexically_normal().string();
  return (std::filesystem::path(base_dir) / path).lexically_normal().string();
}

/// Text of a raw Ipopt option (Ipopt reads every option from text).
std::string ipopt_option_text(const std::string& file, const toml::node& v, const std::string& key) {
  const std::string name = key.substr(key.rfind('.') + 1);
  if (auto str = v.as_string()) {
    // Ipopt reads a numeric option from this text (strtod, strtol): the checks below apply too.
    check_ipopt_number_text(file, v, key, str->get());
    return str->get();
  }
  if (v.is_integer() || v.is_floating_point()) {
    toml::table one;
    one.insert("v", v);
    if (v.is_integer()) {
      // Ipopt's integer options are 32-bit (Index); motopt's own limits hold for the ones it sets.
      const auto [lo, hi] = ipopt_int_range(name);
      try {
        return std::to_string(tu::get_int_in(file, one, "", "v", lo, hi));
      } catch (const InputError& e) {
        throw tu::key_error(file, &v, key, e.problem());
      }
    }
    const double x = *v.value<double>();
    if (!std::isfinite(x)) throw tu::key_error(file, &v, key, "not a finite number");
    return tu::number_text(x);
  }
  if (auto b = v.as_boolean()) return b->get() ? "yes" : "no";
  throw tu::key_error(file, &v, key, "expected a string or number");
}

/// Every key of a case, in reading order; `c` receives the values. Documenting mode (no table)
/// runs every family's and criterion's declarations for the key reference.
void read_case(CaseReader& r, Case& c, const std::string& base_dir) {
  r.informative_string("name", "the case's name (not part of its definition)");
  r.informative_string("description", "one line about it (not part of its definition)");

  CaseReader robot = r.section("robot", "the robot and its support foot");
  if (!r.is_documenting() && !r.contains("robot")) throw r.error("robot", "missing table");
  c.urdf = resolve(base_dir, robot.string("urdf", "URDF file, relative to the case file"));
  c.actuators = resolve(base_dir, robot.optional_string(
                                      "actuators", "actuator sidecar (default: the URDF's name with .actuators.toml)"));
  c.support_link = robot.string("support_link", "the support foot's link: the model is rooted there (the world frame)");

  CaseReader contact = r.section("contact", "the support sole and its contact with the floor (eq. 15)");
  c.z_surf = contact.number("z_surf", 0.0, Range::magnitude(kMaxLength), "m",
                            "height of the support frame above the sole (the CoP's plane)");

  CaseReader friction = r.section("friction", "joint friction u = um + (2 ud/π) atan(cr q̇) + uv q̇ (eq. 12)");
  c.ud_scale = friction.number("ud_scale", 1.0, Range::closed(0, kMaxFrictionScale), "",
                               "factor on every joint's dry friction (URDF <dynamics friction>)");
  c.uv_scale = friction.number("uv_scale", 1.0, Range::closed(0, kMaxFrictionScale), "",
                               "factor on every joint's viscous coefficient (URDF <dynamics damping>)");
  c.uv = friction.optional_number("uv", Range::closed(0, kMaxViscous), "N·m·s/rad",
                                  "one viscous coefficient for every joint instead of the URDF's");
  c.cr = friction.number("cr", 100.0, Range::closed(0, kMaxCr), "s/rad", "regularization stiffness of atan(cr q̇)");

  CaseReader motion = r.section("motion", "the spline and the duration (§4)");
  c.npj = motion.integer("npj", 9, kMinNpj, kMaxNpj, "control points per joint (npj − 4 free parameters)");
  c.tf = motion.number("tf", 1.5, Range::above(0), "s", "duration: initial guess, or the duration when tf_free = false");
  c.tf_free = motion.boolean("tf_free", true, "whether the duration is optimized");
  c.tf_min = motion.number("tf_min", c.tf_free ? 0.5 : c.tf, Range::above(0), "s",
                           "lower bound of tf (default 0.5 s; tf when tf_free = false)");
  c.tf_max = motion.number("tf_max", c.tf_free ? 4.0 : c.tf, Range::above(0), "s",
                           "upper bound of tf, ≤ 600 s (default 4 s; tf when tf_free = false)");
  if (!r.is_documenting()) {
    if (!(c.tf_min <= c.tf_max)) throw motion.error("tf_min", "must satisfy 0 < tf_min ≤ tf_max");
    if (!(c.tf_max <= kMaxTf))
      throw motion.error(motion.contains("tf_max") ? "tf_max" : "tf", "must be ≤ " + tu::number_text(kMaxTf) + " s");
    if (c.tf_free && !(c.tf >= c.tf_min && c.tf <= c.tf_max))
      throw motion.error("tf", "initial tf must lie in [tf_min, tf_max]");
  }
  c.initial_deg = motion.number_map("initial_deg", Range::magnitude(kMaxAngleDeg), "deg",
                                    "initial-guess posture per joint, held still (others 0)");

  CaseReader disc = r.section("discretization", "where the rows and the integral are evaluated (§5)");
  c.constraint_instants = disc.integer("constraint_instants", 13, 2, kMaxConstraintInstants,
                                       "N + 1 evenly spaced instants of the path constraints");
  c.integration_points = disc.integer("integration_points", 61, 2, kMaxIntegrationPoints,
                                      "M + 1 points of the trapezoidal rule");

  CaseReader constraints = r.section("constraints", "the constraint families (src/problem/constraints/)");
  const auto& families = constraint_registry();
  for (size_t f = 0; f < families.size(); ++f)
    if (auto spec = families[f].read(r, constraints)) c.constraints.push_back({static_cast<int>(f), std::move(spec)});

  CaseReader criterion = r.section("criterion", "what the motion minimizes (src/problem/criteria/)");
  std::vector<std::string> names;
  for (const CriterionEntry& e : criterion_registry()) names.push_back(e.name);
  c.criterion_type = criterion.choice("type", "energy", names, "the criterion");
  for (const CriterionEntry& e : criterion_registry())
    if (r.is_documenting() || c.criterion_type == e.name) {
      auto spec = e.read(criterion);
      if (c.criterion_type == e.name) c.criterion = std::move(spec);
    }

  CaseReader solver = r.section("solver", "how Ipopt solves the case (changes how, not what)");
  SolverOptions& o = c.solver;
  o.hessian = solver.choice("hessian", "exact", {"exact", "lbfgs", "lbfgs-then-exact"},
                            "exact Lagrangian Hessian, L-BFGS, or L-BFGS then exact");
  o.lbfgs_iterations = solver.integer("lbfgs_iterations", 100, 0, kMaxIterations,
                                      "L-BFGS iterations before the exact Hessian (lbfgs-then-exact)");
  o.lbfgs_history = solver.integer("lbfgs_history", 70, 1, kMaxLbfgsHistory, "L-BFGS memory (pairs kept)");
  o.max_iter = solver.integer("max_iter", 1000, 0, kMaxIterations, "Ipopt iteration limit");
  o.tol = solver.number("tol", 1e-6, Range::above(0), "", "Ipopt's convergence tolerance");
  o.constr_viol_tol = solver.number("constr_viol_tol", 1e-6, Range::above(0), "", "largest constraint violation accepted");
  o.acceptable_tol = solver.number("acceptable_tol", 1e-4, Range::above(0), "",
                                   "Ipopt's 'acceptable' tolerance (Solved To Acceptable Level)");
  o.max_cpu_time = solver.number("max_cpu_time", 600.0, Range::above(0), "s", "CPU time limit of one solve");
  o.threads = solver.integer("threads", 1, 1, kMaxThreads, "OpenMP threads of one solve (changes no result)");
  o.dense_check_rate = solver.number("dense_check_rate", 1000.0, Range::closed(kMinDenseCheckRate, kMaxDenseCheckRate),
                                     "Hz", "rate of the dense check of the path rows after the solve");
  // Each sample costs one evaluation of the path rows: bounded over the longest motion allowed.
  if (!r.is_documenting() && !(o.dense_check_rate * c.tf_max <= kMaxDenseCheckSamples))
    throw solver.error("dense_check_rate", "dense_check_rate × motion.tf_max = " +
                                               tu::number_text(o.dense_check_rate * c.tf_max) + " samples exceed " +
                                               tu::number_text(kMaxDenseCheckSamples));
  // Written to the resolved table only when given, so the cases that leave it out keep their hash.
  o.inertia_carry = solver.optional_number("inertia_carry", Range::closed(0.0, 1.0), "",
                                           "exact Hessian: the diagonal shift carried from one iteration's "
                                           "inertia correction to the next, times this after an iteration that "
                                           "needed none (default 0.7; 0: Ipopt's inertia correction alone)")
                        .value_or(0.7);
  // Written to the resolved table only when given, so the cases that leave it out keep their hash.
  o.deferred_family = solver.optional_choice(
      "deferred_family", "actuator", {"none", "actuator"},
      "a family solved without at first: its rows are added, and the case solved again from there, only "
      "when that optimum violates them at the constraint instants (the same optimum conditions; none: "
      "every row from the start)");
  // Written to the resolved table only when given, so the cases that leave it out keep their hash.
  o.friction_curvature = solver.optional_choice(
      "friction_curvature", "convex_early", {"convex_early", "exact"},
      "exact Hessian: the friction's curvature in q̇ (y_j times the second derivative of eq. 12's atan, "
      "negative where y_j q̇_j > 0). convex_early: only its nonnegative part while μ ≥ 1e-4 outside "
      "restoration, the exact one afterwards; exact: the exact one throughout");
  // Written to the resolved table only when given, so the cases that leave it out keep their hash.
  o.initial_curvature = solver.optional_choice(
      "initial_curvature", "reflected", {"reflected", "exact"},
      "exact Hessian from a cold start: the curvature of the first Newton step. reflected: the Hessian "
      "at the initial point with each negative eigenvalue replaced by its magnitude, the later steps "
      "on the Hessian as it is; exact: as it is from the first step (Ipopt's inertia correction)");
  const std::string& file = r.file();
  o.ipopt_options = solver.text_map("ipopt", "raw Ipopt options (they override motopt's)",
                                    [&](const toml::node& v, const std::string& key) { return ipopt_option_text(file, v, key); });
  r.check_unknown_keys();
}

}  // namespace

Case parse_case(const toml::table& doc, const std::string& file, const std::string& base_dir) {
  Case c;
  c.file = file;
  c.base_dir = base_dir;
  CaseReader r(doc, file, base_dir);
  read_case(r, c, base_dir);
  r.prune_empty_sections();
  c.resolved = r.resolved();
  return c;
}

std::vector<KeyDoc> case_keys() {
  Case c;
  CaseReader r = CaseReader::documenting();
  read_case(r, c, "");
  return r.docs();
}

namespace {

struct KeyPart {
  std::string name;
  std::optional<size_t> index;
};

/// Splits a dotted key: bare TOML names joined by single dots, each with at most one [N].
std::vector<KeyPart> split_key(const std::string& path, const std::string& origin) {
  const auto bad = [&](const std::string& why) { return InputError(origin + ": bad key '" + path + "': " + why); };
  if (path.empty()) throw InputError(origin + ": empty key");
  std::vector<KeyPart> parts;
  size_t i = 0;
  while (true) {
    KeyPart part;
    const size_t begin = i;
    while (i < path.size() && (std::isalnum(static_cast<unsigned char>(path[i])) || path[i] == '_' || path[i] == '-')) ++i;
    part.name = path.substr(begin, i - begin);
    if (part.name.empty()) {
      if (i < path.size() && path[i] != '.' && path[i] != '[')
        throw bad("character " + std::to_string(static_cast<unsigned char>(path[i])) +
                  " is not allowed (names are letters, digits, '_' and '-')");
      throw bad("empty name at position " + std::to_string(i + 1));
    }
    if (i < path.size() && path[i] == '[') {
      const size_t close = path.find(']', i);
      if (close == std::string::npos) throw bad("'[' without ']'");
      const std::string digits = path.substr(i + 1, close - i - 1);
      if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos)
        throw bad("an index is a non-negative decimal integer, got [" + digits + "]");
      size_t index = 0;
      const auto r = std::from_chars(digits.data(), digits.data() + digits.size(), index);
      if (r.ec != std::errc() || r.ptr != digits.data() + digits.size()) throw bad("index [" + digits + "] is too large");
      part.index = index;
      i = close + 1;
    }
    parts.push_back(std::move(part));
    if (i == path.size()) return parts;
    if (path[i] != '.') {
      const unsigned char ch = static_cast<unsigned char>(path[i]);
      throw bad(ch > 32 && ch < 127 ? std::string("unexpected '") + path[i] + "' at position " + std::to_string(i + 1)
                                    : "character " + std::to_string(ch) + " is not allowed (names are letters, digits, '_' and '-')");
    }
    if (++i == path.size()) throw bad("ends with '.'");
  }
}

/// Throws when a parsed override value holds a NaN or an infinity (also inside lists and tables).
void require_finite(const toml::node& n, const std::string& origin) {
  if (const auto* d = n.as_floating_point(); d && !std::isfinite(d->get()))
    throw InputError(origin + ": not a finite number");
  if (const auto* a = n.as_array())
    for (const auto& e : *a) require_finite(e, origin);
  if (const auto* t = n.as_table())
    for (const auto& [k, v] : *t) require_finite(v, origin);
}

}  // namespace

void set_path(toml::table& doc, const std::string& path, const toml::node& value, const std::string& origin) {
  const std::vector<KeyPart> parts = split_key(path, origin);
  toml::table* t = &doc;
  for (size_t i = 0; i < parts.size(); ++i) {
    const std::string& name = parts[i].name;
    const std::optional<size_t>& index = parts[i].index;
    const bool last = i + 1 == parts.size();
    if (index) {
      toml::array* arr = t->get_as<toml::array>(name);
      if (!arr || *index >= arr->size())
        throw InputError(origin + ": key '" + path + "': no element " + std::to_string(*index) + " in '" + name + "'");
      if (last) {
        arr->replace(arr->cbegin() + static_cast<std::ptrdiff_t>(*index), value);
        return;
      }
      t = (*arr)[*index].as_table();
      if (!t) throw InputError(origin + ": key '" + path + "': element " + std::to_string(*index) + " is not a table");
      continue;
    }
    if (last) {
      t->insert_or_assign(name, value);
      return;
    }
    toml::node* n = t->get(name);
    if (!n) {
      t->insert(name, toml::table{});
      n = t->get(name);
    }
    t = n->as_table();
    if (!t) throw InputError(origin + ": key '" + path + "': '" + name + "' is not a table");
  }
}

void apply_override(toml::table& doc, const std::string& assignment, const std::string& origin) {
  const std::string where = origin + " '" + assignment + "'";
  const auto eq = assignment.find('=');
  if (eq == std::string::npos) throw InputError(where + ": expected KEY=VALUE");
  if (eq == 0) throw InputError(where + ": empty key (expected KEY=VALUE)");
  const std::string key = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  if (text.empty()) throw InputError(where + ": empty value (a string is written \"\" or as a bare word)");
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + text + "\n");
    if (parsed.size() != 1) throw InputError(where + ": the value is more than one TOML value");
  } catch (const toml::parse_error& e) {
    // A bare word is a string (--set robot.support_link=RLEG_LINK5): a letter or '_', '.', '/'
    // first, then no blank, control character, quote, bracket or '='. Anything else was meant as
    // TOML, e.g. a number too large for a double (1e999) or a malformed list.
    const unsigned char first = static_cast<unsigned char>(text[0]);
    const bool bare = (std::isalpha(first) || first == '_' || first == '.' || first == '/' || first >= 128) &&
                      std::none_of(text.begin(), text.end(), [](char ch) {
                        const unsigned char u = static_cast<unsigned char>(ch);
                        return u <= 32 || u == 127 || std::strchr("\"'[]{}=#,", ch) != nullptr;
                      });
    char* end = nullptr;
    const double x = std::strtod(text.c_str(), &end);
    if (end == text.c_str() + text.size())  // a number TOML does not read: "1e999", "Infinity", "1."
      throw InputError(where + (std::isfinite(x) ? ": not a TOML number: " + std::string(e.description())
                                                 : std::string(": not a finite number")));
    if (!bare) throw InputError(where + ": not a TOML value: " + std::string(e.description()));
    parsed = toml::table{{"v", text}};
  }
  require_finite(*parsed.get("v"), where);
  set_path(doc, key, *parsed.get("v"), where);
}

Case load_case(const std::string& path, const std::vector<std::string>& overrides) {
  toml::table doc = toml_util::parse_file(path);  // in place: toml++ copies lose the lines errors cite
  for (const auto& o : overrides) apply_override(doc, o, "--set");
  const std::string dir = std::filesystem::path(path).parent_path().string();
  try {
    return parse_case(doc, path, dir);
  } catch (const InputError& e) {
    if (overrides.empty()) throw;
    parse_case(toml_util::parse_file(path), path, dir);  // the file's own error, if it has one
    // Otherwise the overrides (together: one may need another) made the case invalid.
    std::string given;
    for (const auto& o : overrides) given += (given.empty() ? "--set '" : " --set '") + o + "'";
    throw InputError(given + ": " + e.what());
  }
}

}  // namespace motopt::problem

namespace motopt::problem {

std::string key_reference_markdown() {
  std::string out = "| key | type | default | range | unit | meaning |\n|---|---|---|---|---|---|\n";
  for (const KeyDoc& k : case_keys()) {
    if (k.type == "table") continue;  // sections: their keys follow
    auto cell = [](const std::string& s) {
      std::string out;
      for (char ch : s) out += ch == '|' ? std::string("\\|") : std::string(1, ch);  // a '|' would end the cell
      return out.empty() ? std::string("—") : out;
    };
    out += "| `" + k.key + "` | " + k.type + " | " + (k.default_text.empty() ? "required" : cell(k.default_text)) + " | " +
           cell(k.range) + " | " + cell(k.unit) + " | " + cell(k.doc) + " |\n";
  }
  return out;
}

}  // namespace motopt::problem
