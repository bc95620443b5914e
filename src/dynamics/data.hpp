#pragma once
// Workspace of the dynamics algorithms: every buffer sized once from the Model, so the algorithms
// allocate nothing per call (Pinocchio's Model/Data split).
#include <vector>

#include <Eigen/Core>

#include "model/model.hpp"

namespace motopt::dynamics {

/// Gravity −9.81 m/s² along the world (= root link frame) z.
inline constexpr double kGravity = 9.81;

/// Joint friction of eq. (12), per joint in model order.
struct JointFriction {
  Eigen::VectorXd ud;  // dry friction torque, N·m
  Eigen::VectorXd uv;  // viscous coefficient, N·m·s/rad
  double cr = 0.0;     // regularization stiffness of atan(cr·q̇), s/rad
  /// The model's URDF friction, scaled, with regularization cr.
  static JointFriction from_model(const Model& model, double cr, double ud_scale = 1.0, double uv_scale = 1.0);
};

/// Everything is expressed in the world frame W (= root link frame) at its origin: motion vectors
/// (ω, v_Wo), force vectors (n_Wo, f).
struct Data {
  explicit Data(const Model& model);

  // Kinematics (forward pass).
  std::vector<Pose> X_W_body;         // pose of body k in W
  std::vector<Vector6> S;             // joint k's motion axis in W
  std::vector<Vector6> v, a;          // body spatial velocity, acceleration (a includes −g)
  std::vector<Vector6> f;             // body k's own I a + v ×* I v
  std::vector<Vector6> F;             // force transmitted across joint k (subtree sum)

  Eigen::VectorXd tau_rigid;          // um of eq. (11), N·m
  Eigen::VectorXd tau;                // u of eq. (12): um + friction
  Vector6 base_wrench;                // (moment at W origin, force) the environment exerts on the root

  // Derivatives (rnea_derivatives). Row i, column j: ∂τ_i/∂x_j; zero where !model.related(i,j).
  std::vector<Vector6> dS_dt;         // Ψ̇_k = v_parent × S_k
  std::vector<Vector6> d2S_dt2;       // Ψ̈_k = a_parent × S_k + v_parent × Ψ̇_k
  std::vector<Matrix6> Ic;            // composite spatial inertia of subtree k, in W
  std::vector<Matrix6> Bc;            // composite of B = v×* I − I v× + (I v)×̄*, in W
  // For rnea_derivatives_update: with keep_body_inertias, rnea_derivatives also keeps each body's
  // own I and B (in W) before compositing; moved/touched are its scratch (bodies below a changed
  // joint; bodies with such a body in their subtree).
  bool keep_body_inertias = false;
  std::vector<Matrix6> I_body, B_body;
  std::vector<char> moved, touched;
  std::vector<Vector6> G, H, K;       // per-joint columns shared by its ancestors and the base
  std::vector<Vector6> SI, SB;        // S_kᵀ Ic_k and S_kᵀ Bc_k (as columns), shared by k's row
  Eigen::MatrixXd dtau_dq, dtau_dqd, dtau_dqdd;  // of u (friction included in dtau_dqd)
  bool matrices_current = false;      // dtau_* are those of the last state (false after an update without them)
  Eigen::Matrix<double, 6, Eigen::Dynamic> dwrench_dq, dwrench_dqd, dwrench_dqdd;

  // Workspace of rnea_vjp, velocity_hessian and center_of_mass_jacobian (nq entries each): what
  // they hold between calls means nothing.
  struct Scratch {
    std::vector<Vector6> A, B, P;  // rnea_vjp: the subtree sums A_j, B_j and the ancestor sums P_j
    std::vector<Vector6> Y, h;     // velocity_hessian: Y_i per body and the subtree sums Γ_k
    std::vector<Matrix6> N;        // velocity_hessian: the subtree sums N_k
    Eigen::VectorXd m_sub;                            // center_of_mass_jacobian: subtree mass
    Eigen::Matrix<double, 3, Eigen::Dynamic> mc_sub;  // center_of_mass_jacobian: subtree Σ m_k c_k
  } scratch;
};

}  // namespace motopt::dynamics
