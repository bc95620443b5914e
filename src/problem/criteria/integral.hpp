#pragma once
// Criteria of the integral form C = ∫₀^tf φ(u, q̇) dt ≈ tf Σ_i w_i φ(u_i, q̇_i) (trapezoid weights w_i
// over the integration points), φ at most quadratic in u with a diagonal curvature and at most
// linear in q̇: energy (eq. 20) and the torque norm. Each concrete criterion gives φ's parts.
#include "problem/criterion.hpp"

namespace motopt::problem {

class IntegralCriterion : public Criterion {
 public:
  Curvature curvature() const override { return Curvature::kDynamics; }
  bool has_share(const InstantInfo& i) const override { return i.quad_weight != 0.0; }
  double value(const std::vector<InstantState>& instants, const std::vector<double>& quad_weight,
               double tf) const override;
  void add_share_gradient(const InstantInfo& i, const InstantState& st, double tf, double scale, RowScratch& s,
                          double* out) const override;
  double share_tf_partial(const InstantInfo& i, const InstantState& st, double tf, double scale) const override;
  bool shares_linear_in_tf() const override { return true; }  // c_i = tf · w_i · φ_i
  void add_dynamics_weights(const InstantInfo& i, const InstantState& st, double tf, double scale,
                            DynamicsWeights& w) const override;
  /// φ(u, q̇) at one state (for the energy: the power drawn, W).
  virtual double integrand(const InstantState& st) const = 0;

 protected:
  /// out (nq) += k · ∂φ/∂u.
  virtual void add_integrand_du(const InstantState& st, double k, Eigen::VectorXd& out) const = 0;
  /// out (nq) += k · the diagonal of ∂²φ/∂u².
  virtual void add_integrand_d2u(double k, Eigen::VectorXd& out) const = 0;
  /// Whether φ has the term u·q̇ (then ∂φ/∂q̇ = u and ∂²φ/∂u_j∂q̇_j = 1).
  virtual bool has_power_term() const = 0;
};

}  // namespace motopt::problem
