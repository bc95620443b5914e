// motopt dynamics: inverse dynamics of one state, printed as JSON.
#include <cmath>
#include <cstdio>
#include <set>
#include <iostream>

#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "dynamics/rnea.hpp"
#include "model/errors.hpp"
#include "model/input_file.hpp"
#include "model/model.hpp"

namespace motopt::cli {
namespace {

struct DynamicsOptions {
  std::string robot, root, state;
  double cr = 100.0;
};

// Largest |q| (rad), |q̇| (rad/s), |q̈| (rad/s²) a state may hold: far beyond any joint (a
// continuous joint's 160 turns, 10⁴ rpm, 10⁵ g at 1 m), and with the URDF's bounds on lengths and
// masses every torque of the RNEA stays finite.
constexpr double kMaxAbsQ = 1e3, kMaxAbsQd = 1e3, kMaxAbsQdd = 1e6;
// A state names each joint at most three times: 1 MiB is thousands of robots' worth.
constexpr std::size_t kMaxStateFileBytes = 1u << 20;

/// Reads {"q": {JOINT: rad}, "qd": {...}, "qdd": {...}}; joints left out are 0. A key given twice
/// (at any depth) is an error, not "the last one wins".
void read_state(const std::string& path, const Model& model, Eigen::VectorXd& q, Eigen::VectorXd& qd,
                Eigen::VectorXd& qdd) {
  const std::string text = read_input_file(path, "state file", kMaxStateFileBytes);
  nlohmann::json doc;
  std::vector<std::set<std::string>> keys_at_depth;
  std::string duplicate;
  const nlohmann::json::parser_callback_t no_duplicates = [&](int, nlohmann::json::parse_event_t event,
                                                               nlohmann::json& parsed) {
    using E = nlohmann::json::parse_event_t;
    if (event == E::object_start) keys_at_depth.emplace_back();
    if (event == E::object_end && !keys_at_depth.empty()) keys_at_depth.pop_back();
    if (event == E::key && !keys_at_depth.empty() && !keys_at_depth.back().insert(parsed.get<std::string>()).second &&
        duplicate.empty())
      duplicate = parsed.get<std::string>();
    return true;
  };
  try {
    doc = nlohmann::json::parse(text, no_duplicates);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": invalid JSON: " + e.what());
  }
  if (!duplicate.empty()) throw InputError(path + ": key '" + duplicate + "' is given twice");
  if (!doc.is_object()) throw InputError(path + ": expected an object with keys q, qd, qdd");
  q.setZero(model.nq), qd.setZero(model.nq), qdd.setZero(model.nq);
  for (const auto& [key, value] : doc.items()) {
    Eigen::VectorXd* target = key == "q" ? &q : key == "qd" ? &qd : key == "qdd" ? &qdd : nullptr;
    if (!target) throw InputError(path + ": unknown key '" + key + "' (expected q, qd, qdd)");
    if (!value.is_object()) throw InputError(path + ": '" + key + "' must be an object {joint: value}");
    for (const auto& [joint, x] : value.items()) {
      int k;
      try {
        k = model.joint_index(joint);
      } catch (const InputError& e) {
        throw InputError(path + ": '" + key + "': " + e.what());
      }
      if (!x.is_number() || !std::isfinite(x.get<double>()))
        throw InputError(path + ": '" + key + "." + joint + "': expected a finite number");
      const double limit = key == "q" ? kMaxAbsQ : key == "qd" ? kMaxAbsQd : kMaxAbsQdd;
      if (std::fabs(x.get<double>()) > limit) {
        char msg[96];
        std::snprintf(msg, sizeof msg, "': |%s| must be at most %g, got %g", key.c_str(), limit, x.get<double>());
        throw InputError(path + ": '" + key + "." + joint + msg);
      }
      (*target)[k] = x.get<double>();
    }
  }
}

void run_dynamics(const DynamicsOptions& o) {
  if (!std::isfinite(o.cr) || o.cr < 0.0) throw InputError("--cr: must be a finite number ≥ 0");
  const Model model = load_model(o.robot, o.root.empty() ? std::nullopt : std::optional<std::string>(o.root));
  Eigen::VectorXd q, qd, qdd;
  read_state(o.state, model, q, qd, qdd);
  dynamics::Data data(model);
  const auto friction = dynamics::JointFriction::from_model(model, o.cr);
  dynamics::rnea(model, data, friction, q, qd, qdd);
  if (!data.tau_rigid.allFinite() || !data.tau.allFinite() || !data.base_wrench.allFinite())
    throw InputError(o.state + " on " + o.robot + ": the torques or the base wrench are not finite numbers");

  nlohmann::ordered_json out;
  out["robot"] = model.name;
  out["tau_rigid"] = nlohmann::ordered_json::object();  // {} for a robot without joints
  out["tau"] = nlohmann::ordered_json::object();
  for (int k = 0; k < model.nq; ++k) out["tau_rigid"][model.joint_names[k]] = data.tau_rigid[k];
  for (int k = 0; k < model.nq; ++k) out["tau"][model.joint_names[k]] = data.tau[k];
  out["base_wrench"]["link"] = model.root_link;
  out["base_wrench"]["force"] = {data.base_wrench[3], data.base_wrench[4], data.base_wrench[5]};
  out["base_wrench"]["moment"] = {data.base_wrench[0], data.base_wrench[1], data.base_wrench[2]};
  std::cout << out.dump(2) << "\n";
}

}  // namespace

void add_dynamics_command(CLI::App& app) {
  auto o = std::make_shared<DynamicsOptions>();
  CLI::App* sub = app.add_subcommand("dynamics", "Inverse dynamics (joint torques, base wrench) of one state, as JSON");
  sub->add_option("--robot", o->robot, "URDF file")->required();
  sub->add_option("--root", o->root, "link fixed to the world (default: the URDF root)");
  sub->add_option("--cr", o->cr, "regularization stiffness of the dry friction, eq. (12), s/rad")->capture_default_str();
  sub->add_option("--state", o->state, "STATE.json: {\"q\": {JOINT: rad}, \"qd\": {...}, \"qdd\": {...}}")->required();
  sub->callback([o] { run_dynamics(*o); });
}

}  // namespace motopt::cli
