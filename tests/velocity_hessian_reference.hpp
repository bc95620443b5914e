#pragma once
// The former velocity_hessian (commit 193bb99), kept as the reference of the subtree-sum version:
// per body i, every pair (m, k) of its support chain, O(nq · depth²).
#include <numbers>
#include <vector>

#include <Eigen/Core>

#include "dynamics/rnea.hpp"

namespace motopt::test {

/// ∂²(yᵀu + zᵀW)/∂q̇², summed body by body over the pairs of its chain:
///   Σ_i [ (I_i Y_i)·(S_m × S_k) (m ≺ k) + Y_i·(S_m ×* I_i S_k) + Y_i·(S_k ×* I_i S_m) ] + friction.
/// Workspace of velocity_hessian_reference: Y_i per body; I_i S_k and S_k × Y_i per joint of a chain.
struct VelocityHessianReferenceWorkspace {
  explicit VelocityHessianReferenceWorkspace(const Model& model) : Y(model.nq), h(model.nq), u(model.nq) {}
  std::vector<Vector6> Y, h, u;
};

inline void velocity_hessian_reference(const Model& model, const dynamics::Data& d, const dynamics::JointFriction& fr,
                                       const Eigen::Ref<const Eigen::VectorXd>& qd,
                                       const Eigen::Ref<const Eigen::VectorXd>& y, const Vector6& z,
                                       VelocityHessianReferenceWorkspace& ws, Eigen::Ref<Eigen::MatrixXd> out) {
  // I·m for an inertia given by mass, CoM c and I_com in W.
  const auto inertia_times = [](double mass, const Vector3& c, const Matrix3& I_com, const Vector6& m) {
    const Vector3 w = m.head<3>();
    const Vector3 lin = mass * (m.tail<3>() + w.cross(c));
    Vector6 h;
    h.head<3>() = I_com * w + c.cross(lin);
    h.tail<3>() = lin;
    return h;
  };
  out.setZero();
  std::vector<Vector6>&Y = ws.Y, &h = ws.h, &u = ws.u;
  for (int i = 0; i < model.nq; ++i) {
    const int p = model.parent[i];
    Y[i] = (p < 0 ? z : Y[p]) + y[i] * d.S[i];
    const Inertia& Ib = model.inertia[i];
    const Pose& X = d.X_W_body[i];
    const Vector3 c = X.act(Ib.com);
    const Matrix3 I_com = X.R * Ib.I_com * X.R.transpose();
    const Vector6 g = inertia_times(Ib.mass, c, I_com, Y[i]);
    const std::vector<int>& chain = model.support[i];
    for (int k : chain) {
      h[k] = inertia_times(Ib.mass, c, I_com, d.S[k]);
      u[k] = cross_motion(d.S[k], Y[i]);
    }
    const int n = static_cast<int>(chain.size());
    for (int a = 0; a < n; ++a) {
      const int m = chain[a];
      out(m, m) -= 2.0 * h[m].dot(u[m]);
      for (int b = a + 1; b < n; ++b) {
        const int k = chain[b];
        const double e = g.dot(cross_motion(d.S[m], d.S[k])) - h[k].dot(u[m]) - h[m].dot(u[k]);
        out(m, k) += e;
        out(k, m) += e;
      }
    }
  }
  for (int k = 0; k < model.nq; ++k) {
    const double x = fr.cr * qd[k];
    out(k, k) -= y[k] * (4.0 * fr.ud[k] / std::numbers::pi) * fr.cr * fr.cr * x / ((1.0 + x * x) * (1.0 + x * x));
  }
}

}  // namespace motopt::test
