#include "problem/case.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <sstream>

#include "model/errors.hpp"
#include "model/toml_util.hpp"

namespace motopt::problem {
namespace tu = toml_util;
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

std::string resolve(const std::string& base_dir, const std::string& p) {
  if (p.empty()) return p;
  std::filesystem::path path(p);
  if (path.is_absolute() || base_dir.empty()) return path.lexically_normal().string();
  return (std::filesystem::path(base_dir) / path).lexically_normal().string();
}

Vector3 get_vec3(const std::string& file, const toml::table& t, const std::string& prefix, const std::string& key) {
  const auto v = tu::get_number_list(file, t, prefix, key);
  if (v.size() != 3) throw InputError(tu::where(file, t.get(key), prefix + key) + ": expected 3 numbers");
  return {v[0], v[1], v[2]};
}

std::map<std::string, double> get_joint_map(const std::string& file, const toml::table& t, const std::string& prefix,
                                            const std::string& key) {
  std::map<std::string, double> out;
  if (!t.contains(key)) return out;
  const toml::table& m = tu::get_table(file, t, prefix, key);
  for (const auto& [k, v] : m) out[std::string(k.str())] = tu::get_number(file, m, prefix + key + ".", std::string(k.str()));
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
    require(c.mu > 0, file, *t, p, "mu", "must be > 0");
    c.z_surf = tu::get_number_or(file, *t, p, "z_surf", c.z_surf);
    c.fz_min = tu::get_number_or(file, *t, p, "fz_min", c.fz_min);
    require(c.fz_min >= 0, file, *t, p, "fz_min", "must be ≥ 0");
    for (const char* key : {"sole_x", "sole_y"}) {
      if (!t->contains(key)) continue;
      const auto v = tu::get_number_list(file, *t, p, key);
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
    require(c.ud_scale >= 0, file, *t, p, "ud_scale", "must be ≥ 0");
    c.uv_scale = tu::get_number_or(file, *t, p, "uv_scale", c.uv_scale);
    require(c.uv_scale >= 0, file, *t, p, "uv_scale", "must be ≥ 0");
    if (t->contains("uv")) {
      c.uv = tu::get_number(file, *t, p, "uv");
      require(*c.uv >= 0, file, *t, p, "uv", "must be ≥ 0");
    }
    c.cr = tu::get_number_or(file, *t, p, "cr", c.cr);
    require(c.cr >= 0, file, *t, p, "cr", "must be ≥ 0");
  }

  if (const toml::table* t = optional_table(file, doc, "", "motion")) {
    const std::string p = "motion.";
    tu::check_keys(file, *t, p, {"npj", "tf", "tf_min", "tf_max", "tf_free", "initial_deg"});
    c.npj = static_cast<int>(tu::get_integer_or(file, *t, p, "npj", c.npj));
    require(c.npj >= 6 && c.npj <= 200, file, *t, p, "npj", "must be an integer in [6, 200] (point-to-point needs ≥ 6)");
    c.tf = tu::get_number_or(file, *t, p, "tf", c.tf);
    c.tf_free = tu::get_bool_or(file, *t, p, "tf_free", c.tf_free);
    c.tf_min = tu::get_number_or(file, *t, p, "tf_min", c.tf_free ? c.tf_min : c.tf);
    c.tf_max = tu::get_number_or(file, *t, p, "tf_max", c.tf_free ? c.tf_max : c.tf);
    require(c.tf > 0, file, *t, p, "tf", "must be > 0 s");
    require(c.tf_min > 0 && c.tf_min <= c.tf_max, file, *t, p, "tf_min", "must satisfy 0 < tf_min ≤ tf_max");
    require(!c.tf_free || (c.tf >= c.tf_min && c.tf <= c.tf_max), file, *t, p, "tf",
            "initial tf must lie in [tf_min, tf_max]");
    c.initial_deg = get_joint_map(file, *t, p, "initial_deg");
  }

  if (const toml::table* t = optional_table(file, doc, "", "discretization")) {
    const std::string p = "discretization.";
    tu::check_keys(file, *t, p, {"constraint_instants", "integration_points"});
    c.constraint_instants = static_cast<int>(tu::get_integer_or(file, *t, p, "constraint_instants", c.constraint_instants));
    require(c.constraint_instants >= 2 && c.constraint_instants <= 2000, file, *t, p, "constraint_instants",
            "must be an integer in [2, 2000]");
    c.integration_points = static_cast<int>(tu::get_integer_or(file, *t, p, "integration_points", c.integration_points));
    require(c.integration_points >= 2 && c.integration_points <= 20000, file, *t, p, "integration_points",
            "must be an integer in [2, 20000]");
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
                        get_vec3(file, e, pe, "position"), tu::get_string_or(file, e, pe, "axes", "xyz")};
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
      HalfSpaceSpec h{tu::get_string(file, e, pe, "link"), get_vec3(file, e, pe, "normal"), get_vec3(file, e, pe, "point")};
      require(h.normal.norm() > 1e-9, file, e, pe, "normal", "must be non-zero");
      h.normal.normalize();
      c.half_spaces.push_back(h);
    });
    for_each_table(file, *t, p, "orientation", [&](const toml::table& e, const std::string& pe) {
      tu::check_keys(file, e, pe, {"link", "at", "rpy_deg"});
      OrientationSpec o{tu::get_string(file, e, pe, "link"), read_at(e, pe), Matrix3::Identity(), Vector3::Zero()};
      if (e.contains("rpy_deg")) {
        o.rpy_deg = get_vec3(file, e, pe, "rpy_deg");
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
    c.lbfgs_iterations = static_cast<int>(tu::get_integer_or(file, *t, p, "lbfgs_iterations", c.lbfgs_iterations));
    require(c.lbfgs_iterations >= 0, file, *t, p, "lbfgs_iterations", "must be ≥ 0");
    c.lbfgs_history = static_cast<int>(tu::get_integer_or(file, *t, p, "lbfgs_history", c.lbfgs_history));
    require(c.lbfgs_history >= 1 && c.lbfgs_history <= 1000, file, *t, p, "lbfgs_history", "must be in [1, 1000]");
    c.max_iter = static_cast<int>(tu::get_integer_or(file, *t, p, "max_iter", c.max_iter));
    require(c.max_iter >= 0, file, *t, p, "max_iter", "must be ≥ 0");
    c.tol = tu::get_number_or(file, *t, p, "tol", c.tol);
    require(c.tol > 0, file, *t, p, "tol", "must be > 0");
    c.constr_viol_tol = tu::get_number_or(file, *t, p, "constr_viol_tol", c.constr_viol_tol);
    require(c.constr_viol_tol > 0, file, *t, p, "constr_viol_tol", "must be > 0");
    c.acceptable_tol = tu::get_number_or(file, *t, p, "acceptable_tol", c.acceptable_tol);
    require(c.acceptable_tol > 0, file, *t, p, "acceptable_tol", "must be > 0");
    c.max_cpu_time = tu::get_number_or(file, *t, p, "max_cpu_time", c.max_cpu_time);
    require(c.max_cpu_time > 0, file, *t, p, "max_cpu_time", "must be > 0 s");
    c.threads = static_cast<int>(tu::get_integer_or(file, *t, p, "threads", c.threads));
    require(c.threads >= 1 && c.threads <= 256, file, *t, p, "threads", "must be in [1, 256]");
    c.dense_check_rate = tu::get_number_or(file, *t, p, "dense_check_rate", c.dense_check_rate);
    require(c.dense_check_rate >= 1000.0, file, *t, p, "dense_check_rate", "must be ≥ 1000 Hz");
    if (const toml::table* ip = optional_table(file, *t, p, "ipopt")) {
      for (const auto& [k, v] : *ip) {
        std::ostringstream s;
        if (auto str = v.as_string()) s << str->get();
        else if (auto i = v.as_integer()) s << i->get();
        else if (auto d = v.as_floating_point()) s << d->get();
        else if (auto b = v.as_boolean()) s << (b->get() ? "yes" : "no");
        else throw InputError(tu::where(file, &v, p + "ipopt." + std::string(k.str())) + ": expected a string or number");
        c.ipopt_options[std::string(k.str())] = s.str();
      }
    }
  }
  c.resolved = to_table(c, urdf_given, act_given);
  return c;
}

void set_path(toml::table& doc, const std::string& path, const toml::node& value, const std::string& origin) {
  // Components: name or name[index], separated by '.'.
  std::vector<std::string> parts;
  std::stringstream ss(path);
  for (std::string part; std::getline(ss, part, '.');) parts.push_back(part);
  if (parts.empty() || path.empty()) throw InputError(origin + ": empty key");
  toml::table* t = &doc;
  for (size_t i = 0; i < parts.size(); ++i) {
    std::string name = parts[i];
    std::optional<size_t> index;
    if (auto lb = name.find('['); lb != std::string::npos) {
      const auto rb = name.find(']', lb);
      if (rb == std::string::npos || rb != name.size() - 1) throw InputError(origin + ": bad key '" + path + "'");
      try {
        index = std::stoul(name.substr(lb + 1, rb - lb - 1));
      } catch (const std::exception&) {
        throw InputError(origin + ": bad index in key '" + path + "'");
      }
      name = name.substr(0, lb);
    }
    if (name.empty()) throw InputError(origin + ": bad key '" + path + "'");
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
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError(origin + ": expected key=value, got '" + assignment + "'");
  const std::string key = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + text);
  } catch (const toml::parse_error&) {
    parsed = toml::table{{"v", text}};  // a bare word is a string
  }
  set_path(doc, key, *parsed.get("v"), origin + " '" + assignment + "'");
}

Case load_case(const std::string& path, const std::vector<std::string>& overrides) {
  toml::table doc = toml_util::parse_file(path);
  for (const auto& o : overrides) apply_override(doc, o, "--set");
  const std::string dir = std::filesystem::path(path).parent_path().string();
  return parse_case(doc, path, dir);
}

}  // namespace motopt::problem
