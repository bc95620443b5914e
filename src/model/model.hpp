#pragma once
// The robot as an immutable kinematic tree, rooted at its support link.
//
// Numbering: joints (and their child bodies) k = 0..nq-1 in topological order, parents first.
// Body k hangs from body parent[k] (−1 = the root body) through joint k:
//   X_parent_k(q_k) = X_parent_joint[k] · Rot(axis[k], q_k)
// Body k's frame is its joint frame after the rotation. For a joint that the re-rooting reversed
// (the URDF child is now the parent) the axis is negated, so q_k keeps its URDF value and sign and
// the torque conjugate to q_k is the URDF joint torque.
// The world frame is the root link's URDF frame; gravity is −9.81 m/s² along its z.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "model/spatial.hpp"

namespace motopt {

/// Actuator data URDF cannot hold (robots/<name>.actuators.toml), at one joint.
struct Actuator {
  double gear_ratio = 1.0;          // reduction ratio (-)
  double torque_constant = 0.0;     // N·m/A at the motor shaft
  double winding_resistance = 0.0;  // Ω, R_j of eq. (20)
  double stall_torque = 0.0;        // N·m at the joint, eq. (14) line at q̇ = 0
  double no_load_speed = 0.0;       // rad/s at the joint, eq. (14) line at u = 0
  /// Electromechanical constant seen at the joint, Kem_j of eq. (20), N·m/A.
  double kem() const { return torque_constant * gear_ratio; }
};

/// A URDF <visual> of a link: drawing only, never part of the dynamics. Shapes as URDF defines
/// them in the visual frame: a box centred, a cylinder along z centred, a sphere at the origin.
struct Visual {
  enum class Shape { kBox, kCylinder, kSphere, kMesh };
  Shape shape = Shape::kBox;
  Pose X_link_visual;                       // the <visual><origin> in the link frame
  Vector3 size = Vector3::Zero();           // box edges x, y, z, m
  double radius = 0.0, length = 0.0;        // cylinder, sphere (radius only), m
  std::string mesh;                         // mesh filename as the URDF gives it
  Vector3 scale = Vector3::Ones();          // mesh scale
  std::optional<Eigen::Vector4d> rgba;      // the material's colour, when it has one
};

/// A URDF link's frame, rigidly attached to a model body (fixed joints are merged).
struct LinkFrame {
  std::string name;
  int body = -1;              // −1 = root body
  Pose X_body_link;           // pose of the link frame in the body frame
  std::string urdf_parent;    // the link's parent in the URDF tree ("" for the URDF root)
  std::vector<Visual> visuals;  // the link's own <visual>s, in file order (kept per URDF link when merged)
};

struct Model {
  std::string name;           // URDF robot name
  std::string urdf_path;
  std::string actuators_path; // empty when no sidecar was found
  std::string root_link;      // the link fixed to the world
  int nq = 0;

  std::vector<std::string> joint_names;  // model order
  std::vector<int> urdf_joint_order;     // the model indices of the joints in the URDF file's order
  std::vector<int> parent;               // parent body of body k, −1 = root
  std::vector<Pose> X_parent_joint;      // constant part of X_parent_k
  std::vector<Vector3> axis;             // unit axis in the joint frame, reversal folded in
  std::vector<bool> reversed;            // joint reversed by the re-rooting
  std::vector<Inertia> inertia;          // body k in its own frame
  Inertia root_inertia;                  // root body, in the world frame

  // Per joint, in model order, URDF meaning.
  Eigen::VectorXd q_min, q_max;   // rad (±inf for continuous joints)
  Eigen::VectorXd qd_max;         // rad/s (inf when absent)
  Eigen::VectorXd effort;         // N·m (inf when absent)
  Eigen::VectorXd ud, uv;         // eq. (12): dry friction torque N·m, viscous N·m·s/rad

  bool has_actuators = false;
  std::vector<Actuator> actuators;  // model order, when has_actuators

  std::vector<LinkFrame> links;     // every URDF link

  // Tree structure, fixed at load time.
  std::vector<std::vector<int>> support;     // support[k]: ancestors of k and k, root side first
  std::vector<std::vector<int>> subtree;     // subtree[k]: k and its descendants, ascending
  /// related(i, j): joint i is an ancestor or a descendant of joint j (or i == j); otherwise
  /// ∂τ_i/∂(q_j, q̇_j, q̈_j) = 0 (paper §III-C.2).
  Eigen::Matrix<bool, Eigen::Dynamic, Eigen::Dynamic> related;

  /// Index of a joint by URDF name; throws InputError naming the joint.
  int joint_index(const std::string& joint) const;
  /// Index into links by URDF name; throws InputError naming the link.
  int link_index(const std::string& link) const;
  double total_mass() const;

  std::map<std::string, int> joint_by_name;
  std::map<std::string, int> link_by_name;
};

/// Loads a URDF with urdfdom, merges fixed joints, re-roots the tree at `root_link` (default: the
/// URDF root) and reads the actuator sidecar (default: <dir>/<stem>.actuators.toml next to the
/// URDF, optional). Throws InputError naming the file and the element on any problem.
Model load_model(const std::string& urdf_path, const std::optional<std::string>& root_link = {},
                 const std::optional<std::string>& actuators_path = {});

/// Default sidecar path for a URDF: same directory, <stem>.actuators.toml.
std::string default_actuators_path(const std::string& urdf_path);

}  // namespace motopt
