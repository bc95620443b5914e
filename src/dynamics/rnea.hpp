#pragma once
// Recursive Newton–Euler inverse dynamics (RBDA §5.3) in the world frame, with the base wrench
// and regularized joint friction, and its analytic derivatives.
#include <span>

#include <Eigen/Core>

#include "dynamics/data.hpp"

namespace motopt::dynamics {

/// Forward kinematics: data.X_W_body and data.S from q (model order, rad).
void forward_kinematics(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q);

/// forward_kinematics plus the body velocities data.v = Σ_{k ≼ i} S_k q̇_k (what the kinematic rows
/// read, point_velocity among them); nothing else of data changes.
void forward_kinematics(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q,
                        const Eigen::Ref<const Eigen::VectorXd>& qd);

/// The same for `data` that holds it (or a full rnea) at the same qd and a q differing only in the
/// joints `changed`: redoes the bodies at or below them, bitwise a full call. Uses data.moved.
void forward_kinematics_update(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q,
                               const Eigen::Ref<const Eigen::VectorXd>& qd, std::span<const int> changed);

/// Eq. (11)–(12): fills data.tau_rigid (um), data.tau (u) and data.base_wrench for the motion
/// (q, qd, qdd) (rad, rad/s, rad/s²). The base wrench includes the root body's own weight.
void rnea(const Model& model, Data& data, const JointFriction& friction,
          const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
          const Eigen::Ref<const Eigen::VectorXd>& qdd);

/// rnea() plus the derivatives of u and of the base wrench with respect to q, qd and qdd.
/// Only the pairs (i, j) with model.related(i, j) are computed (a joint's torque depends only on its
/// ancestors' and descendants' joints); the other entries stay zero.
/// The identities used, with j ≼ i meaning j is an ancestor of i or i itself (derived in world frame,
/// cf. Carpentier & Mansard, RSS 2018):
///   j ≼ i: ∂τ_i/∂q_j = S_iᵀ(Ic_i Ψ̈_j + Bc_i Ψ̇_j),  ∂τ_i/∂q̇_j = S_iᵀ(2 Ic_i Ψ̇_j + Bc_i S_j)
///   i ≺ j: ∂τ_i/∂q_j = S_iᵀ G_j,  G_j = Ic_j Ψ̈_j + Bc_j Ψ̇_j + S_j ×* F_j
///          ∂τ_i/∂q̇_j = S_iᵀ H_j,  H_j = 2 Ic_j Ψ̇_j + Bc_j S_j
///   ∂τ/∂q̈ = M (CRBA), ∂(base wrench)/∂(q_j, q̇_j, q̈_j) = (G_j, H_j, Ic_j S_j).
void rnea_derivatives(const Model& model, Data& data, const JointFriction& friction,
                      const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
                      const Eigen::Ref<const Eigen::VectorXd>& qdd);

/// rnea_derivatives at (q, qd, qdd) for `data` that holds a rnea_derivatives (or _update) result
/// at the same qd and qdd and a q differing only in the joints `changed`. Recomputes the bodies at
/// or below a changed joint, the composites of their ancestors, and the derivative entries of
/// those joints; the rest of `data` cannot have changed. Bitwise equal to a full call (the
/// Hessian's differences along q rely on it; tested), and cheaper the farther the changed joints
/// are from the root: a wrist joint moves one hand and touches the chain from it to the root, a
/// support-ankle joint moves the whole robot. `data.keep_body_inertias` must be on (else
/// std::logic_error).
void rnea_derivatives_update(const Model& model, Data& data, const JointFriction& friction,
                             const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
                             const Eigen::Ref<const Eigen::VectorXd>& qdd, std::span<const int> changed,
                             bool matrices = true);
// With matrices = false the update skips the matrices dtau_* (left stale, data.matrices_current
// false) and keeps what rnea_vjp reads.

/// (∂u/∂(q, q̇, q̈))ᵀ y + (∂W/∂(q, q̇, q̈))ᵀ z (nq values into each of out_q, out_qd, out_qdd) at the
/// state of the last rnea_derivatives or rnea_derivatives_update, in O(nq) from the identities
/// above without the matrices: with A_j = Σ_{i ⪰ j} y_i Ic_i S_i, B_j = Σ_{i ⪰ j} y_i Bc_iᵀ S_i and
/// P_j = z + Σ_{i ≺ j} y_i S_i,
///   out_q[j] = Ψ̈_j·A_j + Ψ̇_j·B_j + G_j·P_j,  out_qd[j] = 2Ψ̇_j·A_j + S_j·B_j + H_j·P_j + y_j u_f,j',
///   out_qdd[j] = S_j·A_j + K_j·P_j.
/// Uses data.scratch (A, B, P); changes nothing else in data.
void rnea_vjp(const Model& model, Data& data, const JointFriction& friction,
              const Eigen::Ref<const Eigen::VectorXd>& qd, const Eigen::Ref<const Eigen::VectorXd>& y,
              const Vector6& z, double* out_q, double* out_qd, double* out_qdd);

/// ∂²(yᵀu + zᵀW)/∂q̇² (nq × nq) at the state of the last rnea or rnea_derivatives call, for fixed
/// weights y (per joint) and z (on the base wrench W): the curvature of the velocity-product terms
/// and of the friction of eq. (12). With Y_i = z + Σ_{j ≼ i} y_j S_j and I_i body i's inertia in W,
/// yᵀu + zᵀW = Σ_i Y_i · f_i + Σ_j y_j u_f,j(q̇_j), f_i = I_i a_i + v_i ×* I_i v_i, where
/// v_i = Σ_{k ≼ i} S_k q̇_k and a_i holds Σ_{m ≺ k ≼ i} (S_m × S_k) q̇_m q̇_k; hence, summed over the
/// bodies i with m, k ≼ i:
///   ∂²/∂q̇_m∂q̇_k = Σ_i [ (I_i Y_i)·(S_m × S_k) (m ≺ k) + Y_i·(S_m ×* I_i S_k) + Y_i·(S_k ×* I_i S_m) ]
/// plus y_j u_f,j'' on the diagonal. With C_i = (Y_i ×*) I_i, Y·(S_m ×* I S_k) + Y·(S_k ×* I S_m)
/// = −S_m·(C_i + C_iᵀ) S_k and Γ·(S_m × S_k) = S_m·(S_k ×* Γ); the bodies i ⪰ k are k's subtree, so
///   ∂²/∂q̇_m∂q̇_k = S_m · (S_k ×* Γ_k − N_k S_k)  (m ≼ k; S_k × S_k = 0),
/// Γ_k = Σ_{i ⪰ k} I_i Y_i, N_k = Σ_{i ⪰ k} (C_i + C_iᵀ), summed leaves first: O(nq · depth) dot
/// products. Writes every entry of `out`. Uses data.scratch (Y, h, N); changes nothing else in data.
/// `FrictionCurvature::kConvex` keeps only the nonnegative part of each y_j u_f,j'' (the friction's
/// atan is concave in q̇_j for q̇_j > 0 and convex below): the curvature of a convex model of the
/// friction terms, which an optimizer may use where it wants descent more than Newton's step.
enum class FrictionCurvature { kExact, kConvex };
void velocity_hessian(const Model& model, Data& data, const JointFriction& friction,
                      const Eigen::Ref<const Eigen::VectorXd>& qd, const Eigen::Ref<const Eigen::VectorXd>& y,
                      const Vector6& z, Eigen::Ref<Eigen::MatrixXd> out,
                      FrictionCurvature friction_curvature = FrictionCurvature::kExact);

/// Pose of a URDF link frame in W, after forward_kinematics.
Pose link_pose(const Model& model, const Data& data, int link);

/// Jacobian of a link frame (rows: angular velocity, then the velocity of the link origin, in W)
/// with respect to q, after forward_kinematics. J_out is 6 × nq; columns of joints that are not
/// ancestors of the link are zero.
void link_jacobian(const Model& model, const Data& data, int link, Eigen::Ref<Eigen::Matrix<double, 6, Eigen::Dynamic>> J_out);

/// Whole-robot centre of mass in W, after forward_kinematics.
Vector3 center_of_mass(const Model& model, const Data& data);

/// ∂(centre of mass)/∂q (3 × nq) after forward_kinematics:
///   ∂c/∂q_j = (m_sub(j) v_j + ω_j × Σ_{k ∈ sub(j)} m_k c_k) / m_total, with S_j = (ω_j, v_j).
/// Uses data.scratch (m_sub, mc_sub); changes nothing else in data.
void center_of_mass_jacobian(const Model& model, Data& data, Eigen::Ref<Eigen::Matrix<double, 3, Eigen::Dynamic>> J_out);

}  // namespace motopt::dynamics
