// URDF → Model: fixed-joint merging, re-rooting at the support link, actuator sidecar.
#include <cmath>
#include <filesystem>
#include <array>
#include <functional>
#include <set>
#include <limits>
#include <sstream>

#include <Eigen/Eigenvalues>
#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include "model/errors.hpp"
#include "model/limits.hpp"
#include "model/model.hpp"
#include "model/toml_util.hpp"
#include "model/input_file.hpp"
#include "model/urdf_check.hpp"

namespace motopt {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Relative tolerance of the inertia checks (eigenvalues ≥ −tol·trace, λ_i + λ_j ≥ λ_k − tol·trace):
// room for inertias written with 6 significant digits, far below any physical error.
constexpr double kInertiaTolerance = 1e-9;

/// Captures urdfdom's console_bridge messages so a parse failure gives one line with its reason.
class CaptureHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level < console_bridge::CONSOLE_BRIDGE_LOG_ERROR) return;
    std::string line = text;
    while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.pop_back();
    errors += (errors.empty() ? "" : "; ") + line;  // all of them: the last ones name the element
  }
  std::string errors;
};

Pose to_pose(const urdf::Pose& u) {
  Pose X;
  X.p = Vector3(u.position.x, u.position.y, u.position.z);
  Eigen::Quaterniond qr(u.rotation.w, u.rotation.x, u.rotation.y, u.rotation.z);
  X.R = qr.normalized().toRotationMatrix();
  return X;
}

/// The whole URDF file; a missing, unreadable or empty file or a directory is an InputError.
std::string read_urdf_text(const std::string& file) {
  const std::string text = read_input_file(file, "URDF file", kMaxUrdfBytes);
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) throw InputError(file, 0, "", "URDF file is empty");
  return text;
}

bool finite_pose(const urdf::Pose& u) {
  return std::isfinite(u.position.x) && std::isfinite(u.position.y) && std::isfinite(u.position.z) &&
         std::isfinite(u.rotation.x) && std::isfinite(u.rotation.y) && std::isfinite(u.rotation.z) &&
         std::isfinite(u.rotation.w);
}

/// Inertia of a URDF link in the link frame; throws on an invalid <inertial>.
Inertia link_inertia(const std::string& file, const urdf::Link& link) {
  if (!link.inertial) return {};
  const urdf::Inertial& in = *link.inertial;
  const double vals[] = {in.mass, in.ixx, in.ixy, in.ixz, in.iyy, in.iyz, in.izz};
  for (double v : vals)
    if (!std::isfinite(v))
      throw InputError(file, 0, "", "link '" + link.name + "': <inertial> has a non-finite value");
  if (!finite_pose(in.origin))
    throw InputError(file, 0, "", "link '" + link.name + "': <inertial><origin> has a non-finite value");
  if (in.mass < 0.0) throw InputError(file, 0, "", "link '" + link.name + "' inertial/mass: negative mass");
  // URDF gives the six independent entries, so I (about the CoM) is symmetric by construction.
  Matrix3 I;
  I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  const std::string what = file + ": link '" + link.name + "' inertial/inertia: ";
  if (in.mass == 0.0 && !I.isZero(0.0))
    throw InputError(what + "a massless link (mass 0) must have a zero inertia");
  const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Matrix3>(I).eigenvalues();  // ascending
  const double tol = kInertiaTolerance * std::max(std::abs(I.trace()), std::numeric_limits<double>::min());
  auto moments = [&] {
    std::ostringstream s;
    s << "principal moments " << ev[0] << ", " << ev[1] << ", " << ev[2] << " kg·m²";
    return s.str();
  };
  if (ev[0] < -tol) throw InputError(what + "not positive semi-definite (" + moments() + ")");
  // Principal moments of a real body: λ0 + λ1 ≥ λ2 (the other two follow from the ordering).
  if (ev[0] + ev[1] < ev[2] - tol)
    throw InputError(what + "violates the triangle inequality λ1 + λ2 ≥ λ3 (" + moments() + ")");
  const Pose X_link_com = to_pose(in.origin);
  Inertia out;
  out.mass = in.mass;
  out.com = X_link_com.p;
  out.I_com = X_link_com.R * I * X_link_com.R.transpose();
  return out;
}

/// The <visual>s of a URDF link in its frame. urdf_check has bounded every number; a material given
/// by name only is the robot-level <material> of that name.
std::vector<Visual> link_visuals(const std::string& file, const urdf::ModelInterface& urdf_model, const urdf::Link& link) {
  std::vector<Visual> out;
  std::vector<urdf::VisualSharedPtr> all = link.visual_array;
  if (all.empty() && link.visual) all.push_back(link.visual);
  for (const auto& v : all) {
    if (!v || !v->geometry) continue;
    if (!finite_pose(v->origin))
      throw InputError(file, 0, "", "link '" + link.name + "': <visual><origin> has a non-finite value");
    Visual vis;
    vis.X_link_visual = to_pose(v->origin);
    switch (v->geometry->type) {
      case urdf::Geometry::BOX: {
        const auto& b = static_cast<const urdf::Box&>(*v->geometry);
        vis.shape = Visual::Shape::kBox;
        vis.size = Vector3(b.dim.x, b.dim.y, b.dim.z);
        break;
      }
      case urdf::Geometry::CYLINDER: {
        const auto& c = static_cast<const urdf::Cylinder&>(*v->geometry);
        vis.shape = Visual::Shape::kCylinder;
        vis.radius = c.radius;
        vis.length = c.length;
        break;
      }
      case urdf::Geometry::SPHERE:
        vis.shape = Visual::Shape::kSphere;
        vis.radius = static_cast<const urdf::Sphere&>(*v->geometry).radius;
        break;
      case urdf::Geometry::MESH: {
        const auto& m = static_cast<const urdf::Mesh&>(*v->geometry);
        vis.shape = Visual::Shape::kMesh;
        vis.mesh = m.filename;
        vis.scale = Vector3(m.scale.x, m.scale.y, m.scale.z);
        break;
      }
    }
    urdf::MaterialSharedPtr mat = v->material;
    if (!mat && !v->material_name.empty()) mat = urdf_model.getMaterial(v->material_name);
    // A texture-only material has urdfdom's default colour (0, 0, 0, 1), which is no colour given.
    if (mat && !(mat->color.r == 0 && mat->color.g == 0 && mat->color.b == 0 && mat->color.a == 1 &&
                 !mat->texture_filename.empty()))
      vis.rgba = Eigen::Vector4d(mat->color.r, mat->color.g, mat->color.b, mat->color.a);
    if (!vis.size.allFinite() || !std::isfinite(vis.radius) || !std::isfinite(vis.length) || !vis.scale.allFinite() ||
        (vis.rgba && !vis.rgba->allFinite()))
      throw InputError(file, 0, "", "link '" + link.name + "': <visual> has a non-finite value");
    out.push_back(std::move(vis));
  }
  return out;
}

}  // namespace

std::string default_actuators_path(const std::string& urdf_path) {
  std::filesystem::path p(urdf_path);
  return (p.parent_path() / (p.stem().string() + ".actuators.toml")).string();
}

int Model::joint_index(const std::string& joint) const {
  auto it = joint_by_name.find(joint);
  if (it == joint_by_name.end())
    throw InputError("unknown joint '" + joint + "' (robot '" + name + "' has " + std::to_string(nq) +
                     " movable joints)");
  return it->second;
}

int Model::link_index(const std::string& link) const {
  auto it = link_by_name.find(link);
  if (it == link_by_name.end()) throw InputError("unknown link '" + link + "' in robot '" + name + "'");
  return it->second;
}

double Model::total_mass() const {
  double m = root_inertia.mass;
  for (const auto& I : inertia) m += I.mass;
  return m;
}

namespace {

void read_actuators(Model& model, const std::string& path) {
  const toml::table doc = toml_util::parse_file(path);
  toml_util::check_keys(path, doc, "", {"robot", "joints"});
  if (doc.contains("robot")) {
    const toml::table& robot = toml_util::get_table(path, doc, "", "robot");
    toml_util::check_keys(path, robot, "robot.", {"urdf"});
    toml_util::get_string_or(path, robot, "robot.", "urdf", "");
  }
  // A robot without movable joints (nq = 0) needs no [joints] table.
  static const toml::table kNoJoints;
  const toml::table& joints =
      model.nq == 0 && !doc.contains("joints") ? kNoJoints : toml_util::get_table(path, doc, "", "joints");
  model.actuators.assign(model.nq, Actuator{});
  std::vector<bool> seen(model.nq, false);
  for (const auto& [k, node] : joints) {
    const std::string jname(k.str());
    const std::string prefix = "joints." + jname + ".";
    auto it = model.joint_by_name.find(jname);
    if (it == model.joint_by_name.end())
      throw toml_util::key_error(path, &node, "joints." + jname, "no movable joint of that name in " +
                       model.urdf_path);
    const toml::table* t = node.as_table();
    if (!t) throw toml_util::key_error(path, &node, "joints." + jname, "expected a table");
    toml_util::check_keys(path, *t, prefix,
                          {"gear_ratio", "torque_constant", "winding_resistance", "stall_torque", "no_load_speed"});
    Actuator a;
    a.gear_ratio = toml_util::get_number(path, *t, prefix, "gear_ratio");
    a.torque_constant = toml_util::get_number(path, *t, prefix, "torque_constant");
    a.winding_resistance = toml_util::get_number(path, *t, prefix, "winding_resistance");
    a.stall_torque = toml_util::get_number(path, *t, prefix, "stall_torque");
    a.no_load_speed = toml_util::get_number(path, *t, prefix, "no_load_speed");
    // Each value in (0, hi], or [0, hi] when allow_zero (robots/README.md, limits).
    auto in_range = [&](const char* key, double v, bool allow_zero, double hi, const char* unit) {
      if (v < 0.0 || (!allow_zero && v == 0.0) || v > hi) {
        std::ostringstream s;
        s << "must be in " << (allow_zero ? "[0, " : "(0, ") << hi << "]" << unit << ", got " << v;
        throw toml_util::key_error(path, t->get(key), prefix + key, s.str());
      }
    };
    in_range("gear_ratio", a.gear_ratio, false, kMaxGearRatio, "");
    in_range("torque_constant", a.torque_constant, false, kMaxTorqueConstant, " N·m/A");
    in_range("winding_resistance", a.winding_resistance, true, kMaxWindingResistance, " Ω");
    in_range("stall_torque", a.stall_torque, false, kMaxEffort, " N·m");
    in_range("no_load_speed", a.no_load_speed, false, kMaxVelocity, " rad/s");
    model.actuators[it->second] = a;
    seen[it->second] = true;
  }
  for (int k = 0; k < model.nq; ++k)
    if (!seen[k])
      throw InputError(path, 0, "", "joint '" + model.joint_names[k] + "' of " + model.urdf_path +
                       " has no [joints." + model.joint_names[k] + "] table");
  model.has_actuators = true;
  model.actuators_path = path;
}

}  // namespace

Model load_model(const std::string& urdf_path, const std::optional<std::string>& root_link,
                 const std::optional<std::string>& actuators_path) {
  const std::string& file = urdf_path;
  const std::string text = read_urdf_text(file);
  // Numbers, repeated elements, the tree and its size, before urdfdom (lenient) reads anything.
  const urdf_check::Summary summary = urdf_check::check_urdf_text(file, text);

  CaptureHandler handler;
  console_bridge::useOutputHandler(&handler);
  urdf::ModelInterfaceSharedPtr urdf_model;
  try {
    urdf_model = urdf::parseURDF(text);
  } catch (const std::exception& e) {
    console_bridge::restorePreviousOutputHandler();
    throw InputError(file, 0, "", std::string("invalid URDF: ") + e.what());
  }
  console_bridge::restorePreviousOutputHandler();
  if (!urdf_model)
    throw InputError(file, 0, "", "invalid URDF" + (handler.errors.empty() ? "" : ": " + handler.errors));

  const urdf::LinkConstSharedPtr urdf_root = urdf_model->getRoot();
  if (!urdf_root) throw InputError(file, 0, "", "URDF has no root link");
  // urdfdom parses with TinyXML 1, the check with TinyXML2: both must have seen the same elements.
  if (urdf_model->links_.size() != static_cast<size_t>(summary.links) ||
      urdf_model->joints_.size() != static_cast<size_t>(summary.joints))
    throw InputError(file, 0, "", "urdfdom read " + std::to_string(urdf_model->links_.size()) + " links and " +
                     std::to_string(urdf_model->joints_.size()) + " joints where the XML has " +
                     std::to_string(summary.links) + " and " + std::to_string(summary.joints));

  // Link groups: links joined by fixed joints form one rigid body; its representative ("rep") is
  // the group's link nearest the URDF root.
  std::map<std::string, std::string> rep_of;  // link → rep link
  std::map<std::string, Pose> X_rep_link;
  std::map<std::string, std::vector<std::string>> group_links;
  std::function<void(const urdf::LinkConstSharedPtr&, const std::string&, const Pose&)> walk =
      [&](const urdf::LinkConstSharedPtr& link, const std::string& rep, const Pose& X) {
        rep_of[link->name] = rep;
        X_rep_link[link->name] = X;
        group_links[rep].push_back(link->name);
        for (const auto& child : link->child_links) {
          const urdf::JointConstSharedPtr& j = child->parent_joint;
          if (!finite_pose(j->parent_to_joint_origin_transform))
            throw InputError(file, 0, "", "joint '" + j->name + "': <origin> has a non-finite value");
          switch (j->type) {
            case urdf::Joint::FIXED:
              walk(child, rep, X * to_pose(j->parent_to_joint_origin_transform));
              break;
            case urdf::Joint::REVOLUTE:
            case urdf::Joint::CONTINUOUS:
              if (j->mimic) throw InputError(file, 0, "", "joint '" + j->name + "': <mimic> joints are not supported");
              walk(child, child->name, Pose::identity());
              break;
            default:
              throw InputError(file, 0, "", "joint '" + j->name +
                               "': only revolute, continuous and fixed joints are supported");
          }
        }
      };
  walk(urdf_root, urdf_root->name, Pose::identity());

  Model model;
  model.name = urdf_model->getName();
  model.urdf_path = file;
  model.root_link = root_link.value_or(urdf_root->name);
  if (!rep_of.count(model.root_link))
    throw UnknownRootLink(file, 0, "", "root link '" + model.root_link + "' is not a link of robot '" + model.name + "'");

  std::map<std::string, Inertia> group_inertia;  // in the rep frame
  for (const auto& [rep, links] : group_links) {
    Inertia sum;
    for (const auto& l : links) {
      const Inertia Il = link_inertia(file, *urdf_model->getLink(l));
      if (Il.mass > 0.0) sum = sum + Il.expressed_in(X_rep_link[l]);
    }
    group_inertia[rep] = sum;
  }

  // Depth-first traversal of the group graph from the root group. Each group gets a body index
  // (−1 for the root) and X_body_rep; the root body's frame is the world = root link frame.
  const std::string root_rep = rep_of[model.root_link];
  std::map<std::string, int> body_of;
  std::map<std::string, Pose> X_body_rep;
  body_of[root_rep] = -1;
  X_body_rep[root_rep] = X_rep_link[model.root_link].inverse();
  model.root_inertia = group_inertia[root_rep].expressed_in(X_body_rep[root_rep]);

  auto add_joint = [&](const urdf::JointConstSharedPtr& j, const std::string& from_rep, bool reversed,
                       const std::string& to_rep) {
    const int k = model.nq++;
    const Pose X_pbody_prep = X_body_rep[from_rep];
    const Pose X_origin = to_pose(j->parent_to_joint_origin_transform);
    Vector3 a(j->axis.x, j->axis.y, j->axis.z);
    if (!a.allFinite() || a.norm() < 1e-12)
      throw InputError(file, 0, "", "joint '" + j->name + "': <axis> must be a finite non-zero vector");
    a.normalize();
    if (!reversed) {
      // X_parent_k = X_pbody_prep · X_prep_parentlink · X_origin · Rot(a, q); body frame = child link.
      model.X_parent_joint.push_back(X_pbody_prep * X_rep_link[j->parent_link_name] * X_origin);
      model.axis.push_back(a);
      X_body_rep[to_rep] = Pose::identity();
    } else {
      // The URDF child C is now the parent: X_C_P = (X_origin · Rot(a, q))⁻¹ = Rot(−a, q) · X_origin⁻¹.
      model.X_parent_joint.push_back(X_pbody_prep * X_rep_link[j->child_link_name]);
      model.axis.push_back(-a);
      X_body_rep[to_rep] = X_origin.inverse() * X_rep_link[j->parent_link_name].inverse();
    }
    model.parent.push_back(body_of[from_rep]);
    model.reversed.push_back(reversed);
    model.joint_names.push_back(j->name);
    body_of[to_rep] = k;
    model.inertia.push_back(group_inertia[to_rep].expressed_in(X_body_rep[to_rep]));

    double lo = -kInf, hi = kInf, vel = kInf, eff = kInf;
    if (j->type == urdf::Joint::REVOLUTE) {
      if (!j->limits) throw InputError(file, 0, "", "joint '" + j->name + "': revolute joint without <limit>");
      lo = j->limits->lower;
      hi = j->limits->upper;
      if (!std::isfinite(lo) || !std::isfinite(hi) || lo > hi)
        throw InputError(file, 0, "", "joint '" + j->name + "': <limit lower upper> must be finite with lower ≤ upper");
    }
    if (j->limits) {
      if (!std::isfinite(j->limits->velocity) || !std::isfinite(j->limits->effort))
        throw InputError(file, 0, "", "joint '" + j->name + "': <limit> has a non-finite value");
      if (j->limits->velocity > 0.0) vel = j->limits->velocity;
      if (j->limits->effort > 0.0) eff = j->limits->effort;
    }
    double ud = 0.0, uv = 0.0;
    if (j->dynamics) {
      ud = j->dynamics->friction;
      uv = j->dynamics->damping;
      if (!std::isfinite(ud) || !std::isfinite(uv) || ud < 0.0 || uv < 0.0)
        throw InputError(file, 0, "", "joint '" + j->name + "': <dynamics friction damping> must be finite and ≥ 0");
    }
    return std::array<double, 6>{lo, hi, vel, eff, ud, uv};
  };

  std::vector<std::array<double, 6>> joint_data;
  std::set<std::string> visited{root_rep};
  std::function<void(const std::string&)> visit = [&](const std::string& rep) {
    // Upward neighbour first (the joint above this group in the URDF), then the children.
    const urdf::LinkConstSharedPtr rep_link = urdf_model->getLink(rep);
    if (const auto& pj = rep_link->parent_joint) {
      const std::string up = rep_of[pj->parent_link_name];
      if (!visited.count(up)) {
        visited.insert(up);
        joint_data.push_back(add_joint(pj, rep, /*reversed=*/true, up));
        visit(up);
      }
    }
    for (const auto& l : group_links[rep]) {
      for (const auto& child : urdf_model->getLink(l)->child_links) {
        const auto& cj = child->parent_joint;
        if (cj->type == urdf::Joint::FIXED) continue;
        if (visited.count(child->name)) continue;
        visited.insert(child->name);
        joint_data.push_back(add_joint(cj, rep, /*reversed=*/false, child->name));
        visit(child->name);
      }
    }
  };
  visit(root_rep);

  const int n = model.nq;
  model.q_min.resize(n), model.q_max.resize(n), model.qd_max.resize(n), model.effort.resize(n);
  model.ud.resize(n), model.uv.resize(n);
  for (int k = 0; k < n; ++k) {
    model.q_min[k] = joint_data[k][0];
    model.q_max[k] = joint_data[k][1];
    model.qd_max[k] = joint_data[k][2];
    model.effort[k] = joint_data[k][3];
    model.ud[k] = joint_data[k][4];
    model.uv[k] = joint_data[k][5];
    model.joint_by_name[model.joint_names[k]] = k;
  }
  for (const std::string& j : summary.joint_order)
    if (const auto it = model.joint_by_name.find(j); it != model.joint_by_name.end())
      model.urdf_joint_order.push_back(it->second);

  for (const auto& [link, rep] : rep_of) {
    LinkFrame f;
    f.name = link;
    f.body = body_of[rep];
    f.X_body_link = X_body_rep[rep] * X_rep_link[link];
    if (const auto parent = urdf_model->getLink(link)->getParent()) f.urdf_parent = parent->name;
    f.visuals = link_visuals(file, *urdf_model, *urdf_model->getLink(link));
    model.link_by_name[link] = static_cast<int>(model.links.size());
    model.links.push_back(f);
  }

  model.support.assign(n, {});
  model.subtree.assign(n, {});
  model.related.setConstant(n, n, false);
  for (int k = 0; k < n; ++k) {
    for (int a = k; a >= 0; a = model.parent[a]) model.support[k].insert(model.support[k].begin(), a);
    for (int a : model.support[k]) {
      model.subtree[a].push_back(k);
      model.related(a, k) = model.related(k, a) = true;
    }
  }

  const std::string act = actuators_path.value_or(default_actuators_path(file));
  std::error_code ec;  // a default sidecar that cannot even be looked at is read, and reported
  if (actuators_path || std::filesystem::exists(act, ec) || ec) read_actuators(model, act);
  return model;
}

}  // namespace motopt
