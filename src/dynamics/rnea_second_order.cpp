#include "dynamics/rnea_second_order.hpp"

namespace motopt::dynamics {

SecondOrderWorkspace::SecondOrderWorkspace(int nq)
    : P(nq, Vector6::Zero()),
      sigma(nq, Vector6::Zero()),
      A(nq, Vector6::Zero()),
      B(nq, Vector6::Zero()),
      U(nq, Vector6::Zero()),
      V(nq, Vector6::Zero()),
      W(nq, Vector6::Zero()),
      Q(nq, Matrix6::Zero()) {}

namespace {

/// out = (m ×*) M by 3×3 blocks: (m ×*) = [[ω]× [v]×; 0 [ω]×] (RBDA eq. 2.32).
inline void crf_times(const Vector6& m, const Matrix6& M, Matrix6& out) {
  const Matrix3 sw = skew(m.head<3>()), sv = skew(m.tail<3>());
  out.topRows<3>().noalias() = sw * M.topRows<3>();
  out.topRows<3>().noalias() += sv * M.bottomRows<3>();
  out.bottomRows<3>().noalias() = sw * M.bottomRows<3>();
}

}  // namespace

void rnea_vjp_q_jacobian(const Model& model, const Data& d, const Eigen::Ref<const Eigen::VectorXd>& y,
                         const Vector6& z, SecondOrderWorkspace& ws, Eigen::Ref<Eigen::MatrixXd> out) {
  const int n = model.nq;
  // P_j = z + Σ_{i ≺ j} y_i S_i, σ_j = S_j × P_j, and the own terms of the subtree sums.
  for (int j = 0; j < n; ++j) {
    const int p = model.parent[j];
    ws.P[j] = p < 0 ? z : Vector6(ws.P[p] + y[p] * d.S[p]);
    ws.sigma[j] = cross_motion(d.S[j], ws.P[j]);
    ws.A[j] = y[j] * d.SI[j];
    ws.B[j] = y[j] * d.SB[j];
    crf_times(y[j] * d.S[j], d.Ic[j], ws.Q[j]);
  }
  for (int j = n - 1; j >= 0; --j)  // subtree sums, leaves first
    if (const int p = model.parent[j]; p >= 0) ws.A[p] += ws.A[j], ws.B[p] += ws.B[j], ws.Q[p] += ws.Q[j];

  // The tangents U_j = δα_j, V_j = δβ_j along q_j and W_j (header).
  Eigen::Matrix<double, 6, 4> x, Icx;
  Eigen::Matrix<double, 6, 2> r, Bcr;
  for (int j = 0; j < n; ++j) {
    const Matrix6& Ic = d.Ic[j];
    const Vector6 &S = d.S[j], &Sd = d.dS_dt[j], &P = ws.P[j], &sg = ws.sigma[j];
    x.col(0) = P, x.col(1) = sg, x.col(2) = Sd, x.col(3) = cross_motion(Sd, P);
    Icx.noalias() = Ic * x;  // Ic P, Ic σ, Ic Ψ̇, Ic (Ψ̇ × P)
    r.col(0) = P, r.col(1) = sg;
    Bcr.noalias() = d.Bc[j].transpose() * r;  // Bcᵀ P, Bcᵀ σ
    const Vector6 alpha = Icx.col(0) + ws.A[j];
    const Vector6 beta = Bcr.col(0) + ws.B[j];
    const Matrix6 Qs = ws.Q[j] + ws.Q[j].transpose();
    // D x = N x + Nᵀ x with N = (P ×*) Ic + Q: (P ×*)(Ic x) + Ic (x × P) + (Q + Qᵀ) x.
    const Vector6 D_Sd = cross_force(P, Icx.col(2)) + Icx.col(3) + Qs * Sd;
    const Vector6 D_S = cross_force(P, d.K[j]) + Icx.col(1) + Qs * S;  // Ic (S × P) = Ic σ
    const Vector6 S_alpha = cross_force(S, alpha);
    ws.U[j] = S_alpha - Icx.col(1);
    ws.V[j] = cross_force(S, beta) + cross_force(Sd, alpha) - D_Sd - Bcr.col(1);
    ws.W[j] = S_alpha - D_S;
  }

  // The related pairs a ≼ b; every other entry is zero.
  out.setZero();
  for (int b = 0; b < n; ++b) {
    for (int a : model.support[b]) {
      const Vector6 &sa = ws.sigma[a], &Sda = d.dS_dt[a];
      const double h = -sa.dot(d.G[b]) + Sda.dot(ws.V[b]) + d.d2S_dt2[a].dot(ws.U[b]);
      out(a, b) = h;
      out(b, a) = h;
      out(n + b, a) = -sa.dot(d.H[b]) + Sda.dot(ws.W[b]);
      out(2 * n + b, a) = -sa.dot(d.K[b]);
      if (a != b) {
        out(n + a, b) = 2.0 * Sda.dot(ws.U[b]) + d.S[a].dot(ws.V[b]);
        out(2 * n + a, b) = d.S[a].dot(ws.U[b]);
      }
    }
  }
}

}  // namespace motopt::dynamics
