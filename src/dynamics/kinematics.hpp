#pragma once
// Kinematics of points fixed in links: position, Jacobian, the speed along a world direction and
// its exact derivatives. Everything in W at its origin, as in data.hpp; nothing is allocated.
#include <Eigen/Core>

#include "dynamics/data.hpp"

namespace motopt::dynamics {

/// p_W = X_W_link · p_link of the point p_link (link frame, m), after forward_kinematics.
Vector3 point_position(const Model& model, const Data& data, int link, const Vector3& p_link);

/// ∂p_W/∂q (3 × nq) of the point p_link, after forward_kinematics: column j = v_j + ω_j × p_W
/// with S_j = (ω_j, v_j) for the joints j supporting the link, zero for the others.
void point_jacobian(const Model& model, const Data& data, int link, const Vector3& p_link,
                    Eigen::Ref<Eigen::Matrix<double, 3, Eigen::Dynamic>> J_out);

/// d_W·ṗ_W (m/s) of the point p_link: ṗ_W = v_Wo + ω × p_W with (ω, v_Wo) = data.v of the link's
/// body. data.v is filled by rnea, rnea_derivatives and rnea_derivatives_update (not by
/// forward_kinematics): call one of those at (q, qd) first. d_W is a direction in W (unit for a
/// speed), held fixed.
double point_velocity(const Model& model, const Data& data, int link, const Vector3& p_link, const Vector3& d_W);

/// ∂(d_W·ṗ_W)/∂q and ∂(d_W·ṗ_W)/∂q̇ (nq each, into dq_out and dqd_out; zero for joints that do not
/// support the link), at the state of the last rnea (as point_velocity). With V = (ω, v_Wo) the
/// body's velocity, for a joint j supporting it:
///   ∂/∂q̇_j = d_W·(v_j + ω_j × p_W)
///   ∂/∂q_j  = d_W·(∂v_Wo + ∂ω × p_W + ω × ∂p_W),  ∂V/∂q_j = S_j × (V − V_parent(j)),
///             ∂p_W/∂q_j = ω_j × p_W + v_j.
/// The outputs may be rows of a matrix (any inner stride).
void point_velocity_gradient(const Model& model, const Data& data, int link, const Vector3& p_link,
                             const Vector3& d_W, Eigen::Ref<Eigen::VectorXd, 0, Eigen::InnerStride<>> dq_out,
                             Eigen::Ref<Eigen::VectorXd, 0, Eigen::InnerStride<>> dqd_out);

/// H (nq × nq, both triangles) += scale · d_W·∂²p_W/∂q² of the point p_link, after
/// forward_kinematics. Joint a turns every axis below it, so for joints b ≼ a supporting the link
/// (b an ancestor of a, or a itself): ∂²p_W/∂q_a∂q_b = ω_b × (v_a + ω_a × p_W), ω_b crossed with
/// the point's Jacobian column a; zero for the other pairs.
void add_point_hessian(const Model& model, const Data& data, int link, const Vector3& p_link, const Vector3& d_W,
                       double scale, Eigen::Ref<Eigen::MatrixXd> H);

/// H += scale · d_W·∂²c_W/∂q² of the centre of mass c_W, from its Jacobian J_com
/// (center_of_mass_jacobian at the same state): ∂²c_W/∂q_a∂q_b = ω_b × J_com,a for b ≼ a, the
/// subtree-mass-weighted sum of the points' second derivatives.
void add_com_hessian(const Model& model, const Data& data, const Eigen::Ref<const Eigen::Matrix<double, 3, Eigen::Dynamic>>& J_com,
                     const Vector3& d_W, double scale, Eigen::Ref<Eigen::MatrixXd> H);

/// H += scale · ∂²tr(Mᵀ R_W_link)/∂q² for a constant 3 × 3 M, after forward_kinematics: with
/// ∂R/∂q_a = [ω_a]× R, ∂²R/∂q_a∂q_b = [ω_b]×[ω_a]× R for b ≼ a, so with N = R Mᵀ the entry is
/// ω_bᵀ N ω_a − (ω_b·ω_a) tr N ([x]×[y]× = y xᵀ − (x·y) I).
void add_rotation_hessian(const Model& model, const Data& data, int link, const Matrix3& M, double scale,
                          Eigen::Ref<Eigen::MatrixXd> H);

}  // namespace motopt::dynamics
