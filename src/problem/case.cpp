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

namespace motopt::problem {
namespace tu = toml_util;
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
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
  if (!std::isfinite(x)) throw InputError(tu::where(file, &v, key) + ": not a finite number: '" + text + "'");
  const auto [lo, hi] = ipopt_int_range(key.substr(key.rfind('.') + 1));
  if (text.find_first_not_of("+-0123456789") == std::string::npos && (x < lo || x > hi))
    throw InputError(tu::where(file, &v, key) + ": must be an integer in [" + std::to_string(lo) + ", " +
                     std::to_string(hi) + "], got " + text);
}

std::string resolve(const std::string& base_dir, const std::string& p) {
  if (p.empty()) return p;
  std::filesystem::path path(p);
  if (path.is_absolute() || base_dir.empty()) return path.lexically_normal().string();
  return (std::filesystem::path(base_dir) / path).lexically_normal().string();
}

/// |v| ≤ max_abs, else an InputError naming the key; `unit` ("m", "deg") is for the message.
void check_magnitude(double v, double max_abs, const std::string& unit, const std::string& file, const toml::node* n,
                     const std::string& key) {
  if (std::fabs(v) > max_abs)
    throw InputError(tu::where(file, n, key) + ": |value| must be at most " + tu::number_text(max_abs) + " " + unit +
                     ", got " + tu::number_text(v));
}

Vector3 get_vec3(const std::string& file, const toml::table& t, const std::string& prefix, const std::string& key,
                 double max_abs, const std::string& unit) {
  const auto v = tu::get_number_list(file, t, prefix, key);
  if (v.size() != 3) throw InputError(tu::where(file, t.get(key), prefix + key) + ": expected 3 numbers");
  for (double x : v) check_magnitude(x, max_abs, unit, file, t.get(key), prefix + key);
  return {v[0], v[1], v[2]};
}

std::map<std::string, double> get_joint_map(const std::string& file, const toml::table& t, const std::string& prefix,
                                            const std::string& key) {
  std::map<std::string, double> out;
  if (!t.contains(key)) return out;
  const toml::table& m = tu::get_table(file, t, prefix, key);
  for (const auto& [k, v] : m) {
    const double deg = tu::get_number(file, m, prefix + key + ".", std::string(k.str()));
    check_magnitude(deg, kMaxAngleDeg, "deg", file, &v, prefix + key + "." + std::string(k.str()));
    out[std::string(k.str())] = deg;
  }
  return out;
}

void require(bool ok, const std::string& file, const toml::table& t, const std::string& prefix, const std::string& key,
             const std::string& what) {
  if (!ok) throw InputError(tu::where(file, t.get(key) ? t.get(key) : &t, prefix + key) + ": " + what);
}

const toml::table* optional_table(const std::string& file, const toml::table& t, const std::string& prefix,
                                  const std::string& key) {
  if (!t.contains(key)) return nullptr;
  return &tu::get_table(file, t, prefix, key);
}

/// Calls f(element, "PREFIX.KEY[i].") for each table of the optional array of tables t[key].
template <class F>
void for_each_table(const std::string& file, const toml::table& t, const std::string& prefix, const std::string& key,
                    F&& f) {
  const toml::node* n = t.get(key);
  if (!n) return;
  const toml::array* a = n->as_array();
  if (!a || !a->is_array_of_tables())
    throw InputError(tu::where(file, n, prefix + key) + ": expected an array of tables ([[" + prefix + key + "]])");
  for (size_t i = 0; i < a->size(); ++i) f(*(*a)[i].as_table(), prefix + key + "[" + std::to_string(i) + "].");
}

toml::array vec3_array(const Vector3& v) { return toml::array{v.x(), v.y(), v.z()}; }

toml::table joint_map_table(const std::map<std::string, double>& m) {
  toml::table t;
  for (const auto& [k, v] : m) t.insert(k, v);
  return t;
}

/// Canonical table of a parsed case, every default present.
toml::table to_table(const Case& c, const std::string& urdf_given, const std::string& actuators_given) {
  toml::table robot{{"urdf", urdf_given}, {"support_link", c.support_link}};
  if (!actuators_given.empty()) robot.insert("actuators", actuators_given);
  toml::table friction{{"ud_scale", c.ud_scale}, {"uv_scale", c.uv_scale}, {"cr", c.cr}};
  if (c.uv) friction.insert("uv", *c.uv);
  toml::table constraints{
      {"joint_limits", toml::table{{"enabled", c.joint_limits}, {"lower_deg", joint_map_table(c.lower_deg)},
                                   {"upper_deg", joint_map_table(c.upper_deg)}}},
      {"actuator", toml::table{{"enabled", c.actuator_limits}, {"velocity_limits", c.velocity_limits}}},
      {"fixed_joints", toml::table{{"value_deg", joint_map_table(c.fixed_deg)}}}};
  toml::array pos, com, com_eq, hs, ori;
  for (const auto& p : c.positions)
    pos.push_back(toml::table{{"link", p.link}, {"at", p.at}, {"position", vec3_array(p.position)}, {"axes", p.axes}});
  for (const auto& p : c.com_positions)
    com.push_back(toml::table{{"at", p.at}, {"position", vec3_array(p.position)}, {"axes", p.axes}});
  for (const auto& q : c.com_equalities)
    com_eq.push_back(toml::table{{"at", toml::array{q.at_a, q.at_b}}, {"axes", q.axes}});
  for (const auto& h : c.half_spaces)
    hs.push_back(toml::table{{"link", h.link}, {"normal", vec3_array(h.normal)}, {"point", vec3_array(h.point)}});
  for (const auto& o : c.orientations) {
    ori.push_back(toml::table{{"link", o.link}, {"at", o.at}, {"rpy_deg", vec3_array(o.rpy_deg)}});
  }
  if (!pos.empty()) constraints.insert("position", pos);
  if (!com.empty()) constraints.insert("com", com);
  if (!com_eq.empty()) constraints.insert("com_equal", com_eq);
  if (!hs.empty()) constraints.insert("half_space", hs);
  if (!ori.empty()) constraints.insert("orientation", ori);
  toml::table ipopt;
  for (const auto& [k, v] : c.ipopt_options) ipopt.insert(k, v);
  return toml::table{
      {"robot", robot},
      {"contact", toml::table{{"enabled", c.contact}, {"mu", c.mu}, {"z_surf", c.z_surf},
                              {"sole_x", toml::array{c.sole_x_min, c.sole_x_max}},
                              {"sole_y", toml::array{c.sole_y_min, c.sole_y_max}}, {"fz_min", c.fz_min}}},
      {"friction", friction},
      {"motion", toml::table{{"npj", c.npj}, {"tf", c.tf}, {"tf_min", c.tf_min}, {"tf_max", c.tf_max},
                             {"tf_free", c.tf_free}, {"initial_deg", joint_map_table(c.initial_deg)}}},
      {"discretization", toml::table{{"constraint_instants", c.constraint_instants},
                                     {"integration_points", c.integration_points}}},
      {"constraints", constraints},
      {"criterion", toml::table{{"type", c.criterion == Criterion::kEnergy ? "energy" : "torque_squared"}}},
      {"solver", toml::table{{"hessian", c.hessian}, {"lbfgs_iterations", c.lbfgs_iterations},
                             {"lbfgs_history", c.lbfgs_history}, {"max_iter", c.max_iter}, {"tol", c.tol},
                             {"constr_viol_tol", c.constr_viol_tol}, {"acceptable_tol", c.acceptable_tol},
                             {"max_cpu_time", c.max_cpu_time}, {"threads", c.threads},
                             {"dense_check_rate", c.dense_check_rate}, {"ipopt", ipopt}}}};
}

}  // namespace

Case parse_case(const toml::table& doc, const std::string& file, const std::string& base_dir) {
  Case c;
  c.file = file;
  tu::check_keys(file, doc, "",
                 {"name", "description", "robot", "contact", "friction", "motion", "discretization", "constraints",
                  "criterion", "solver"});
  if (doc.contains("name")) tu::get_string(file, doc, "", "name");
  if (doc.contains("description")) tu::get_string(file, doc, "", "description");

  const toml::table& robot = tu::get_table(file, doc, "", "robot");
  tu::check_keys(file, robot, "robot.", {"urdf", "actuators", "support_link"});
  const std::string urdf_given = tu::get_string(file, robot, "robot.", "urdf");
  const std::string act_given = tu::get_string_or(file, robot, "robot.", "actuators", "");
  c.urdf = resolve(base_dir, urdf_given);
  c.actuators = resolve(base_dir, act_given);
  c.support_link = tu::get_string(file, robot, "robot.", "support_link");

  if (const toml::table* t = optional_table(file, doc, "", "contact")) {
    const std::string p = "contact.";
    tu::check_keys(file, *t, p, {"enabled", "mu", "z_surf", "sole_x", "sole_y", "fz_min"});
    c.contact = tu::get_bool_or(file, *t, p, "enabled", true);
    c.mu = tu::get_number_or(file, *t, p, "mu", c.mu);
    require(c.mu > 0 && c.mu <= kMaxMu, file, *t, p, "mu", "must be in (0, " + tu::number_text(kMaxMu) + "]");
    c.z_surf = tu::get_number_or(file, *t, p, "z_surf", c.z_surf);
    check_magnitude(c.z_surf, kMaxLength, "m", file, t->get("z_surf"), p + "z_surf");
    c.fz_min = tu::get_number_or(file, *t, p, "fz_min", c.fz_min);
    require(c.fz_min >= 0 && c.fz_min <= kMaxForce, file, *t, p, "fz_min", "must be in [0, " + tu::number_text(kMaxForce) + "] N");
    for (const char* key : {"sole_x", "sole_y"}) {
      if (!t->contains(key)) continue;
      const auto v = tu::get_number_list(file, *t, p, key);
      for (double x : v) check_magnitude(x, kMaxLength, "m", file, t->get(key), p + key);
      require(v.size() == 2 && v[0] < 0.0 && v[1] > 0.0, file, *t, p, key,
              "expected [min, max] with min < 0 < max (the sole around the support frame's origin)");
      (std::string(key) == "sole_x" ? c.sole_x_min : c.sole_y_min) = v[0];
      (std::string(key) == "sole_x" ? c.sole_x_max : c.sole_y_max) = v[1];
    }
  }

  if (const toml::table* t = optional_table(file, doc, "", "friction")) {
    const std::string p = "friction.";
    tu::check_keys(file, *t, p, {"ud_scale", "uv_scale", "uv", "cr"});
    c.ud_scale = tu::get_number_or(file, *t, p, "ud_scale", c.ud_scale);
    require(c.ud_scale >= 0 && c.ud_scale <= kMaxFrictionScale, file, *t, p, "ud_scale", "must be in [0, " + tu::number_text(kMaxFrictionScale) + "]");
    c.uv_scale = tu::get_number_or(file, *t, p, "uv_scale", c.uv_scale);
    require(c.uv_scale >= 0 && c.uv_scale <= kMaxFrictionScale, file, *t, p, "uv_scale", "must be in [0, " + tu::number_text(kMaxFrictionScale) + "]");
    if (t->contains("uv")) {
      c.uv = tu::get_number(file, *t, p, "uv");
      require(*c.uv >= 0 && *c.uv <= kMaxViscous, file, *t, p, "uv", "must be in [0, " + tu::number_text(kMaxViscous) + "] N·m·s/rad");
    }
    c.cr = tu::get_number_or(file, *t, p, "cr", c.cr);
    require(c.cr >= 0 && c.cr <= kMaxCr, file, *t, p, "cr", "must be in [0, " + tu::number_text(kMaxCr) + "] s/rad");
  }

  if (const toml::table* t = optional_table(file, doc, "", "motion")) {
    const std::string p = "motion.";
    tu::check_keys(file, *t, p, {"npj", "tf", "tf_min", "tf_max", "tf_free", "initial_deg"});
    c.npj = tu::get_int_in_or(file, *t, p, "npj", kMinNpj, kMaxNpj, c.npj);
    c.tf = tu::get_number_or(file, *t, p, "tf", c.tf);
    c.tf_free = tu::get_bool_or(file, *t, p, "tf_free", c.tf_free);
    c.tf_min = tu::get_number_or(file, *t, p, "tf_min", c.tf_free ? c.tf_min : c.tf);
    c.tf_max = tu::get_number_or(file, *t, p, "tf_max", c.tf_free ? c.tf_max : c.tf);
    require(c.tf > 0, file, *t, p, "tf", "must be > 0 s");
    require(c.tf_min > 0 && c.tf_min <= c.tf_max, file, *t, p, "tf_min", "must satisfy 0 < tf_min ≤ tf_max");
    require(c.tf_max <= kMaxTf, file, *t, p, t->contains("tf_max") ? "tf_max" : "tf",
            "must be ≤ " + tu::number_text(kMaxTf) + " s");
    require(!c.tf_free || (c.tf >= c.tf_min && c.tf <= c.tf_max), file, *t, p, "tf",
            "initial tf must lie in [tf_min, tf_max]");
    c.initial_deg = get_joint_map(file, *t, p, "initial_deg");
  }

  if (const toml::table* t = optional_table(file, doc, "", "discretization")) {
    const std::string p = "discretization.";
    tu::check_keys(file, *t, p, {"constraint_instants", "integration_points"});
    c.constraint_instants =
        tu::get_int_in_or(file, *t, p, "constraint_instants", 2, kMaxConstraintInstants, c.constraint_instants);
    c.integration_points =
        tu::get_int_in_or(file, *t, p, "integration_points", 2, kMaxIntegrationPoints, c.integration_points);
  }

  if (const toml::table* t = optional_table(file, doc, "", "constraints")) {
    const std::string p = "constraints.";
    tu::check_keys(file, *t, p,
                   {"joint_limits", "actuator", "fixed_joints", "position", "com", "com_equal", "half_space", "orientation"});
    if (const toml::table* j = optional_table(file, *t, p, "joint_limits")) {
      const std::string pj = p + "joint_limits.";
      tu::check_keys(file, *j, pj, {"enabled", "lower_deg", "upper_deg"});
      c.joint_limits = tu::get_bool_or(file, *j, pj, "enabled", true);
      c.lower_deg = get_joint_map(file, *j, pj, "lower_deg");
      c.upper_deg = get_joint_map(file, *j, pj, "upper_deg");
    }
    if (const toml::table* a = optional_table(file, *t, p, "actuator")) {
      const std::string pa = p + "actuator.";
      tu::check_keys(file, *a, pa, {"enabled", "velocity_limits"});
      c.actuator_limits = tu::get_bool_or(file, *a, pa, "enabled", true);
      c.velocity_limits = tu::get_bool_or(file, *a, pa, "velocity_limits", true);
    }
    if (const toml::table* f = optional_table(file, *t, p, "fixed_joints")) {
      tu::check_keys(file, *f, p + "fixed_joints.", {"value_deg"});
      c.fixed_deg = get_joint_map(file, *f, p + "fixed_joints.", "value_deg");
    }
    auto read_at = [&](const toml::table& e, const std::string& pe) {
      const double at = tu::get_number(file, e, pe, "at");
      require(at >= 0.0 && at <= 1.0, file, e, pe, "at", "must be in [0, 1] (fraction of tf)");
      return at;
    };
    auto require_axes = [&](const toml::table& e, const std::string& pe, const std::string& axes) {
      const bool axes_ok = !axes.empty() && axes.size() <= 3 && std::all_of(axes.begin(), axes.end(), [&](char a) {
        return (a == 'x' || a == 'y' || a == 'z') && std::count(axes.begin(), axes.end(), a) == 1;
      });
      require(axes_ok, file, e, pe, "axes", "expected a subset of \"xyz\" such as \"z\" or \"xy\"");
    };
    for (const std::string family : {"position", "com"}) {
      const bool com = family == "com";
      for_each_table(file, *t, p, family, [&](const toml::table& e, const std::string& pe) {
        if (com) tu::check_keys(file, e, pe, {"at", "position", "axes"});
        else tu::check_keys(file, e, pe, {"link", "at", "position", "axes"});
        PositionSpec ps{com ? "" : tu::get_string(file, e, pe, "link"), read_at(e, pe),
                        get_vec3(file, e, pe, "position", kMaxLength, "m"), tu::get_string_or(file, e, pe, "axes", "xyz")};
        require_axes(e, pe, ps.axes);
        (com ? c.com_positions : c.positions).push_back(ps);
      });
    }
    for_each_table(file, *t, p, "com_equal", [&](const toml::table& e, const std::string& pe) {
      tu::check_keys(file, e, pe, {"at", "axes"});
      const std::vector<double> at = tu::get_number_list(file, e, pe, "at");
      require(at.size() == 2 && at[0] >= 0.0 && at[0] <= 1.0 && at[1] >= 0.0 && at[1] <= 1.0 &&
                  std::abs(at[0] - at[1]) > 1e-6,
              file, e, pe, "at", "expected two different fractions of tf in [0, 1], such as [0.0, 1.0]");
      ComEqualSpec q{at[0], at[1], tu::get_string_or(file, e, pe, "axes", "z")};
      require_axes(e, pe, q.axes);
      c.com_equalities.push_back(q);
    });
    for_each_table(file, *t, p, "half_space", [&](const toml::table& e, const std::string& pe) {
      tu::check_keys(file, e, pe, {"link", "normal", "point"});
      HalfSpaceSpec h{tu::get_string(file, e, pe, "link"), get_vec3(file, e, pe, "normal", std::numeric_limits<double>::max(), ""), get_vec3(file, e, pe, "point", kMaxLength, "m")};
      const double norm = h.normal.stableNorm();  // no overflow for huge components
      require(norm > 1e-9, file, e, pe, "normal", "must be non-zero");
      h.normal /= norm;
      c.half_spaces.push_back(h);
    });
    for_each_table(file, *t, p, "orientation", [&](const toml::table& e, const std::string& pe) {
      tu::check_keys(file, e, pe, {"link", "at", "rpy_deg"});
      OrientationSpec o{tu::get_string(file, e, pe, "link"), read_at(e, pe), Matrix3::Identity(), Vector3::Zero()};
      if (e.contains("rpy_deg")) {
        o.rpy_deg = get_vec3(file, e, pe, "rpy_deg", kMaxAngleDeg, "deg");
        const Vector3 rpy = o.rpy_deg * kDeg;
        // URDF convention: R = Rz(yaw) Ry(pitch) Rx(roll).
        o.R_target = (Eigen::AngleAxisd(rpy.z(), Vector3::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Vector3::UnitY()) *
                      Eigen::AngleAxisd(rpy.x(), Vector3::UnitX()))
                         .toRotationMatrix();
      }
      c.orientations.push_back(o);
    });
  }

  if (const toml::table* t = optional_table(file, doc, "", "criterion")) {
    tu::check_keys(file, *t, "criterion.", {"type"});
    const std::string type = tu::get_string_or(file, *t, "criterion.", "type", "energy");
    if (type == "energy") c.criterion = Criterion::kEnergy;
    else if (type == "torque_squared") c.criterion = Criterion::kTorqueSquared;
    else throw InputError(tu::where(file, t->get("type"), "criterion.type") + ": expected \"energy\" or \"torque_squared\"");
  }

  if (const toml::table* t = optional_table(file, doc, "", "solver")) {
    const std::string p = "solver.";
    tu::check_keys(file, *t, p,
                   {"hessian", "lbfgs_iterations", "lbfgs_history", "max_iter", "tol", "constr_viol_tol", "acceptable_tol", "max_cpu_time", "threads",
                    "dense_check_rate", "ipopt"});
    c.hessian = tu::get_string_or(file, *t, p, "hessian", c.hessian);
    require(c.hessian == "lbfgs" || c.hessian == "exact" || c.hessian == "lbfgs-then-exact", file, *t, p, "hessian",
            "expected \"lbfgs\", \"exact\" or \"lbfgs-then-exact\"");
    c.lbfgs_iterations = tu::get_int_in_or(file, *t, p, "lbfgs_iterations", 0, kMaxIterations, c.lbfgs_iterations);
    c.lbfgs_history = tu::get_int_in_or(file, *t, p, "lbfgs_history", 1, kMaxLbfgsHistory, c.lbfgs_history);
    c.max_iter = tu::get_int_in_or(file, *t, p, "max_iter", 0, kMaxIterations, c.max_iter);
    c.tol = tu::get_number_or(file, *t, p, "tol", c.tol);
    require(c.tol > 0, file, *t, p, "tol", "must be > 0");
    c.constr_viol_tol = tu::get_number_or(file, *t, p, "constr_viol_tol", c.constr_viol_tol);
    require(c.constr_viol_tol > 0, file, *t, p, "constr_viol_tol", "must be > 0");
    c.acceptable_tol = tu::get_number_or(file, *t, p, "acceptable_tol", c.acceptable_tol);
    require(c.acceptable_tol > 0, file, *t, p, "acceptable_tol", "must be > 0");
    c.max_cpu_time = tu::get_number_or(file, *t, p, "max_cpu_time", c.max_cpu_time);
    require(c.max_cpu_time > 0, file, *t, p, "max_cpu_time", "must be > 0 s");
    c.threads = tu::get_int_in_or(file, *t, p, "threads", 1, kMaxThreads, c.threads);
    c.dense_check_rate = tu::get_number_or(file, *t, p, "dense_check_rate", c.dense_check_rate);
    require(c.dense_check_rate >= kMinDenseCheckRate && c.dense_check_rate <= kMaxDenseCheckRate, file, *t, p,
            "dense_check_rate",
            "must be in [" + tu::number_text(kMinDenseCheckRate) + ", " + tu::number_text(kMaxDenseCheckRate) +
                "] Hz, got " + tu::number_text(c.dense_check_rate));
    // Each sample costs one evaluation of the path rows: bounded over the longest motion allowed
    // ([motion] is read first; with the default rate kMaxTf keeps it within the bound).
    require(c.dense_check_rate * c.tf_max <= kMaxDenseCheckSamples, file, *t, p, "dense_check_rate",
            "dense_check_rate × motion.tf_max = " + tu::number_text(c.dense_check_rate * c.tf_max) +
                " samples exceed " + tu::number_text(kMaxDenseCheckSamples));
    if (const toml::table* ip = optional_table(file, *t, p, "ipopt")) {
      const std::string pi = p + "ipopt.";
      for (const auto& [k, v] : *ip) {
        const std::string key(k.str());
        std::string text;
        if (auto str = v.as_string()) {
          text = str->get();
          // Ipopt reads a numeric option from this text (strtod, strtol): the checks below apply too.
          check_ipopt_number_text(file, v, pi + key, text);
        } else if (v.is_integer()) {
          // Ipopt's integer options are 32-bit (Index); motopt's own limits hold for the ones it sets.
          const auto [lo, hi] = ipopt_int_range(key);
          text = std::to_string(tu::get_int_in(file, *ip, pi, key, lo, hi));
        } else if (v.is_floating_point()) {
          text = tu::number_text(tu::get_number(file, *ip, pi, key));
        } else if (auto b = v.as_boolean()) {
          text = b->get() ? "yes" : "no";
        } else {
          throw InputError(tu::where(file, &v, pi + key) + ": expected a string or number");
        }
        c.ipopt_options[key] = text;
      }
    }
  }

  c.resolved = to_table(c, urdf_given, act_given);
  return c;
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
