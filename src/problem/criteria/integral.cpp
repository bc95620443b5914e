#include "problem/criteria/integral.hpp"

namespace motopt::problem {

double IntegralCriterion::value(const std::vector<InstantState>& instants, const std::vector<double>& quad_weight,
                                double tf) const {
  double sum = 0.0;  // trapezoidal rule over the integration points
  for (size_t i = 0; i < instants.size(); ++i)
    if (quad_weight[i] != 0.0) sum += quad_weight[i] * integrand(instants[i]);
  return tf * sum;
}

void IntegralCriterion::add_share_gradient(const InstantInfo& i, const InstantState& st, double tf, double scale,
                                           RowScratch& s, double* out) const {
  // c_i = tf · w_i · φ(u, q̇), u = u(q, q̇, q̈).
  const int nq = static_cast<int>(st.q.size());
  Eigen::Map<Eigen::VectorXd> g(out, 3 * nq);
  Eigen::VectorXd& dphi_du = s.a;
  dphi_du.setZero();
  add_integrand_du(st, 1.0, dphi_du);
  const double k = scale * tf * i.quad_weight;
  g.segment(0, nq).noalias() += k * (st.data.dtau_dq.transpose() * dphi_du);
  g.segment(nq, nq).noalias() += k * (st.data.dtau_dqd.transpose() * dphi_du);
  if (has_power_term()) g.segment(nq, nq) += k * st.data.tau;
  g.segment(2 * nq, nq).noalias() += k * (st.data.dtau_dqdd.transpose() * dphi_du);
}

double IntegralCriterion::share_tf_partial(const InstantInfo& i, const InstantState& st, double, double scale) const {
  return scale * i.quad_weight * integrand(st);
}

void IntegralCriterion::add_dynamics_weights(const InstantInfo& i, const InstantState& st, double tf, double scale,
                                             DynamicsWeights& w) const {
  const double k = scale * tf * i.quad_weight;
  // y += k ∂φ/∂u, d2u += k ∂²φ/∂u², and the power term's ∂²(k u·q̇)/∂u_j∂q̇_j = k.
  add_integrand_du(st, k, w.y);
  add_integrand_d2u(k, w.d2u);
  if (has_power_term()) w.u_qd += k;
}

}  // namespace motopt::problem
