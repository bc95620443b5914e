#include "dynamics/rnea.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace motopt::dynamics {

JointFriction JointFriction::from_model(const Model& model, double cr, double ud_scale, double uv_scale) {
  return {model.ud * ud_scale, model.uv * uv_scale, cr};
}

Data::Data(const Model& model)
    : X_W_body(model.nq),
      S(model.nq, Vector6::Zero()),
      v(model.nq, Vector6::Zero()),
      a(model.nq, Vector6::Zero()),
      f(model.nq, Vector6::Zero()),
      F(model.nq, Vector6::Zero()),
      tau_rigid(Eigen::VectorXd::Zero(model.nq)),
      tau(Eigen::VectorXd::Zero(model.nq)),
      base_wrench(Vector6::Zero()),
      dS_dt(model.nq, Vector6::Zero()),
      d2S_dt2(model.nq, Vector6::Zero()),
      Ic(model.nq, Matrix6::Zero()),
      Bc(model.nq, Matrix6::Zero()),
      I_body(model.nq, Matrix6::Zero()),
      B_body(model.nq, Matrix6::Zero()),
      moved(model.nq, 0),
      touched(model.nq, 0),
      G(model.nq, Vector6::Zero()),
      H(model.nq, Vector6::Zero()),
      K(model.nq, Vector6::Zero()),
      SI(model.nq, Vector6::Zero()),
      SB(model.nq, Vector6::Zero()),
      dtau_dq(Eigen::MatrixXd::Zero(model.nq, model.nq)),
      dtau_dqd(Eigen::MatrixXd::Zero(model.nq, model.nq)),
      dtau_dqdd(Eigen::MatrixXd::Zero(model.nq, model.nq)),
      dwrench_dq(Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, model.nq)),
      dwrench_dqd(Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, model.nq)),
      dwrench_dqdd(Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, model.nq)),
      scratch{std::vector<Vector6>(model.nq, Vector6::Zero()), std::vector<Vector6>(model.nq, Vector6::Zero()),
              std::vector<Vector6>(model.nq, Vector6::Zero()), std::vector<Vector6>(model.nq, Vector6::Zero()),
              std::vector<Vector6>(model.nq, Vector6::Zero()), std::vector<Matrix6>(model.nq, Matrix6::Zero()),
              Eigen::VectorXd::Zero(model.nq), Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, model.nq)} {}

namespace {

/// Spatial acceleration of the fixed root: −g (RBDA §5.3, gravity as a fictitious base acceleration).
Vector6 root_acceleration() {
  Vector6 a0 = Vector6::Zero();
  a0[5] = kGravity;
  return a0;
}

/// I·m for an inertia given by mass, CoM c and I_com in W (RBDA eq. 2.63 applied without forming 6×6).
inline Vector6 inertia_times(double mass, const Vector3& c, const Matrix3& I_com, const Vector6& m) {
  const Vector3 w = m.head<3>();
  const Vector3 lin = mass * (m.tail<3>() + w.cross(c));  // m · (velocity of the CoM point)
  Vector6 h;
  h.head<3>() = I_com * w + c.cross(lin);
  h.tail<3>() = lin;
  return h;
}

/// Pose of body k in W and its joint axis S_k in W, from its parent's pose (RBDA §4.1).
inline void place_body(const Model& model, Data& d, int k, double q_k) {
  const int p = model.parent[k];
  const Pose& X_W_p = p < 0 ? Pose{} : d.X_W_body[p];
  const Pose& X_p_j = model.X_parent_joint[k];
  d.X_W_body[k].R.noalias() = X_W_p.R * (X_p_j.R * axis_rotation(model.axis[k], q_k));
  d.X_W_body[k].p = X_W_p.p + X_W_p.R * X_p_j.p;
  const Vector3 w = d.X_W_body[k].R * model.axis[k];
  d.S[k].head<3>() = w;
  d.S[k].tail<3>() = d.X_W_body[k].p.cross(w);  // axis through the joint origin: v_Wo = p × ω
}

/// place_body and body k's velocity, as forward_body computes it (its parent's already done).
inline void place_and_move_body(const Model& model, Data& d, int k, double q_k, double qd_k) {
  place_body(model, d, k, q_k);
  const int p = model.parent[k];
  const Vector6 v_p = p < 0 ? Vector6::Zero() : d.v[p];
  d.v[k] = v_p + d.S[k] * qd_k;
}

/// Forward pass of body k (its parent's already done), shared by rnea, rnea_derivatives and
/// rnea_derivatives_update; fills the body force f_k and starts the composite F_k = f_k. With
/// `keep_inertia`, also starts Ic_k and Bc_k with body k's own 6×6 inertia in W and B_k, and keeps
/// copies in data.I_body, data.B_body when data.keep_body_inertias.
[[gnu::always_inline]] inline void forward_body(const Model& model, Data& d, int k,
                                                const Eigen::Ref<const Eigen::VectorXd>& q,
                                                const Eigen::Ref<const Eigen::VectorXd>& qd,
                                                const Eigen::Ref<const Eigen::VectorXd>& qdd, bool keep_inertia,
                                                const Vector6& a0) {
  const int p = model.parent[k];
  place_body(model, d, k, q[k]);
  const Pose& X_W_k = d.X_W_body[k];

  const Vector6 v_p = p < 0 ? Vector6::Zero() : d.v[p];
  const Vector6 a_p = p < 0 ? a0 : d.a[p];
  d.v[k] = v_p + d.S[k] * qd[k];
  d.dS_dt[k] = cross_motion(v_p, d.S[k]);  // Ψ̇_k = v_p × S_k = v_k × S_k
  d.a[k] = a_p + d.S[k] * qdd[k] + d.dS_dt[k] * qd[k];

  const Inertia& Ib = model.inertia[k];
  const Vector3 c = X_W_k.act(Ib.com);
  const Matrix3 I_com = X_W_k.R * Ib.I_com * X_W_k.R.transpose();
  const Vector6 h = inertia_times(Ib.mass, c, I_com, d.v[k]);
  d.f[k] = inertia_times(Ib.mass, c, I_com, d.a[k]) + cross_force(d.v[k], h);
  d.F[k] = d.f[k];

  if (keep_inertia) {
    d.d2S_dt2[k] = cross_motion(a_p, d.S[k]) + cross_motion(v_p, d.dS_dt[k]);
    const Inertia Iw{Ib.mass, c, I_com};
    const Matrix6 I6 = Iw.matrix();
    d.Ic[k] = I6;
    // B_k x = v ×* (I x) − I (v × x) + x ×* (I v). With X = (v×*) I and (v×*) = −(v×)ᵀ, I = Iᵀ:
    // −I (v×) = Xᵀ, so one 6×6 product serves both terms.
    const Matrix6 X = crf_matrix(d.v[k]) * I6;
    d.Bc[k] = X + X.transpose();
    d.Bc[k] += crf_right_matrix(h);
    if (d.keep_body_inertias) d.I_body[k] = d.Ic[k], d.B_body[k] = d.Bc[k];
  }
}

void forward_pass(const Model& model, Data& d, const Eigen::Ref<const Eigen::VectorXd>& q,
                  const Eigen::Ref<const Eigen::VectorXd>& qd, const Eigen::Ref<const Eigen::VectorXd>& qdd,
                  bool keep_inertia) {
  const Vector6 a0 = root_acceleration();
  for (int k = 0; k < model.nq; ++k) forward_body(model, d, k, q, qd, qdd, keep_inertia, a0);
}

/// Backward pass: subtree forces, joint torques, base wrench. With `only`, bodies k with !only[k]
/// keep their torques and composites from the previous pass (their subtrees did not change); the
/// additions into each composite still run in the same order, so the results are bitwise those of
/// a full pass.
[[gnu::always_inline]] inline void backward_pass(const Model& model, Data& d, const JointFriction& fr, const Eigen::Ref<const Eigen::VectorXd>& qd,
                   bool composite, const char* only = nullptr) {
  d.base_wrench = inertia_times(model.root_inertia.mass, model.root_inertia.com, model.root_inertia.I_com,
                                root_acceleration());
  for (int k = model.nq - 1; k >= 0; --k) {
    if (!only || only[k]) d.tau_rigid[k] = d.S[k].dot(d.F[k]);
    const int p = model.parent[k];
    if (p >= 0) {
      if (only && !only[p]) continue;
      d.F[p] += d.F[k];
      if (composite) {
        d.Ic[p] += d.Ic[k];
        d.Bc[p] += d.Bc[k];
      }
    } else {
      d.base_wrench += d.F[k];
    }
  }
  // eq. (12)
  for (int k = 0; k < model.nq; ++k)
    if (!only || only[k])
      d.tau[k] = d.tau_rigid[k] + (2.0 * fr.ud[k] / std::numbers::pi) * std::atan(fr.cr * qd[k]) + fr.uv[k] * qd[k];
}

/// The derivative entries of rnea_derivatives from the composites (identities in rnea.hpp). With
/// `only`, just the joints i with only[i]: their columns G_i, H_i, K_i, their S_iᵀIc_i, S_iᵀBc_i
/// and their loops over j ≼ i, which write entries (i, j) and (j, i); every other entry reads
/// nothing that changed. Without `matrices`, the loops (the matrices dtau_*) are skipped.
[[gnu::always_inline]] inline void derivative_entries(const Model& model, Data& d, const JointFriction& fr,
                                                      const Eigen::Ref<const Eigen::VectorXd>& qd,
                                                      const char* only = nullptr, bool matrices = true) {
  for (int j = 0; j < model.nq; ++j) {
    if (only && !only[j]) continue;
    const Vector6 IcS = d.Ic[j] * d.S[j];
    d.K[j] = IcS;
    d.G[j].noalias() = d.Ic[j] * d.d2S_dt2[j] + d.Bc[j] * d.dS_dt[j];
    d.G[j] += cross_force(d.S[j], d.F[j]);
    d.H[j].noalias() = 2.0 * (d.Ic[j] * d.dS_dt[j]) + d.Bc[j] * d.S[j];
    d.dwrench_dq.col(j) = d.G[j];
    d.dwrench_dqd.col(j) = d.H[j];
    d.dwrench_dqdd.col(j) = d.K[j];
  }
  for (int i = 0; i < model.nq; ++i) {
    if (only && !only[i]) continue;
    d.SI[i].noalias() = d.Ic[i] * d.S[i];                // Ic symmetric: S_iᵀ Ic_i
    d.SB[i].noalias() = d.Bc[i].transpose() * d.S[i];    // (S_iᵀ Bc_i)ᵀ
  }
  if (!matrices) return;
  for (int i = 0; i < model.nq; ++i) {
    if (only && !only[i]) continue;
    const Vector6& SI = d.SI[i];
    const Vector6& SB = d.SB[i];
    for (int j : model.support[i]) {                     // j ≼ i
      d.dtau_dq(i, j) = SI.dot(d.d2S_dt2[j]) + SB.dot(d.dS_dt[j]);
      d.dtau_dqd(i, j) = 2.0 * SI.dot(d.dS_dt[j]) + SB.dot(d.S[j]);
      d.dtau_dqdd(i, j) = SI.dot(d.S[j]);
      if (j != i) {                                      // j ≺ i: row j, column i
        d.dtau_dq(j, i) = d.S[j].dot(d.G[i]);
        d.dtau_dqd(j, i) = d.S[j].dot(d.H[i]);
        d.dtau_dqdd(j, i) = d.S[j].dot(d.K[i]);
      }
    }
  }
  // eq. (12): ∂/∂q̇ of the friction terms (the loop above has just rewritten the diagonal).
  for (int k = 0; k < model.nq; ++k) {
    if (only && !only[k]) continue;
    const double x = fr.cr * qd[k];
    d.dtau_dqd(k, k) += (2.0 * fr.ud[k] / std::numbers::pi) * fr.cr / (1.0 + x * x) + fr.uv[k];
  }
}

}  // namespace

void forward_kinematics(const Model& model, Data& d, const Eigen::Ref<const Eigen::VectorXd>& q) {
  for (int k = 0; k < model.nq; ++k) place_body(model, d, k, q[k]);
}

void forward_kinematics(const Model& model, Data& d, const Eigen::Ref<const Eigen::VectorXd>& q,
                        const Eigen::Ref<const Eigen::VectorXd>& qd) {
  for (int k = 0; k < model.nq; ++k) place_and_move_body(model, d, k, q[k], qd[k]);
}

void forward_kinematics_update(const Model& model, Data& d, const Eigen::Ref<const Eigen::VectorXd>& q,
                               const Eigen::Ref<const Eigen::VectorXd>& qd, std::span<const int> changed) {
  std::fill(d.moved.begin(), d.moved.end(), 0);
  for (int c : changed) d.moved[c] = 1;
  for (int k = 0; k < model.nq; ++k) {
    const int p = model.parent[k];
    if (p >= 0 && d.moved[p]) d.moved[k] = 1;
    if (d.moved[k]) place_and_move_body(model, d, k, q[k], qd[k]);
  }
}

void rnea(const Model& model, Data& d, const JointFriction& fr, const Eigen::Ref<const Eigen::VectorXd>& q,
          const Eigen::Ref<const Eigen::VectorXd>& qd, const Eigen::Ref<const Eigen::VectorXd>& qdd) {
  forward_pass(model, d, q, qd, qdd, false);
  backward_pass(model, d, fr, qd, false);
}

void rnea_derivatives(const Model& model, Data& d, const JointFriction& fr, const Eigen::Ref<const Eigen::VectorXd>& q,
                      const Eigen::Ref<const Eigen::VectorXd>& qd, const Eigen::Ref<const Eigen::VectorXd>& qdd) {
  forward_pass(model, d, q, qd, qdd, true);
  backward_pass(model, d, fr, qd, true);
  derivative_entries(model, d, fr, qd);
  d.matrices_current = true;
}

void rnea_derivatives_update(const Model& model, Data& d, const JointFriction& fr,
                             const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
                             const Eigen::Ref<const Eigen::VectorXd>& qdd, std::span<const int> changed,
                             bool matrices) {
  if (!d.keep_body_inertias) throw std::logic_error("rnea_derivatives_update: data.keep_body_inertias is off");
  // moved: the bodies at or below a changed joint (their poses change); touched: the bodies with a
  // moved body in their subtree (their composites change), i.e. moved bodies and their ancestors.
  std::fill(d.moved.begin(), d.moved.end(), 0);
  for (int c : changed) d.moved[c] = 1;
  for (int k = 0; k < model.nq; ++k)
    if (const int p = model.parent[k]; p >= 0 && d.moved[p]) d.moved[k] = 1;
  d.touched = d.moved;
  for (int k = model.nq - 1; k >= 0; --k)
    if (const int p = model.parent[k]; p >= 0 && d.touched[k]) d.touched[p] = 1;

  const Vector6 a0 = root_acceleration();
  for (int k = 0; k < model.nq; ++k) {
    if (d.moved[k]) forward_body(model, d, k, q, qd, qdd, true, a0);
    else if (d.touched[k]) d.F[k] = d.f[k], d.Ic[k] = d.I_body[k], d.Bc[k] = d.B_body[k];  // composites restart
  }
  backward_pass(model, d, fr, qd, true, d.touched.data());
  derivative_entries(model, d, fr, qd, d.touched.data(), matrices);
  d.matrices_current = matrices;
}

void rnea_vjp(const Model& model, Data& d, const JointFriction& fr, const Eigen::Ref<const Eigen::VectorXd>& qd,
              const Eigen::Ref<const Eigen::VectorXd>& y, const Vector6& z, double* out_q, double* out_qd,
              double* out_qdd) {
  std::vector<Vector6>& A = d.scratch.A;
  std::vector<Vector6>& B = d.scratch.B;
  std::vector<Vector6>& P = d.scratch.P;
  for (int j = 0; j < model.nq; ++j) A[j] = y[j] * d.SI[j], B[j] = y[j] * d.SB[j];
  for (int j = model.nq - 1; j >= 0; --j)  // subtree sums
    if (const int p = model.parent[j]; p >= 0) A[p] += A[j], B[p] += B[j];
  for (int j = 0; j < model.nq; ++j) {
    const int p = model.parent[j];
    P[j] = p < 0 ? z : Vector6(P[p] + y[p] * d.S[p]);  // z + Σ_{i ≺ j} y_i S_i
    out_q[j] = d.d2S_dt2[j].dot(A[j]) + d.dS_dt[j].dot(B[j]) + d.G[j].dot(P[j]);
    out_qd[j] = 2.0 * d.dS_dt[j].dot(A[j]) + d.S[j].dot(B[j]) + d.H[j].dot(P[j]);
    out_qdd[j] = d.S[j].dot(A[j]) + d.K[j].dot(P[j]);
    const double x = fr.cr * qd[j];  // eq. (12)
    out_qd[j] += y[j] * ((2.0 * fr.ud[j] / std::numbers::pi) * fr.cr / (1.0 + x * x) + fr.uv[j]);
  }
}

void velocity_hessian(const Model& model, Data& d, const JointFriction& fr,
                      const Eigen::Ref<const Eigen::VectorXd>& qd, const Eigen::Ref<const Eigen::VectorXd>& y,
                      const Vector6& z, Eigen::Ref<Eigen::MatrixXd> out, FrictionCurvature friction_curvature) {
  out.setZero();
  std::vector<Vector6>& Y = d.scratch.Y;      // per body: Y_i
  std::vector<Vector6>& Gamma = d.scratch.h;  // Γ_k = Σ_{i ⪰ k} I_i Y_i
  std::vector<Matrix6>& N = d.scratch.N;      // N_k = Σ_{i ⪰ k} (C_i + C_iᵀ), C_i = (Y_i ×*) I_i
  for (int i = 0; i < model.nq; ++i) {
    const int p = model.parent[i];
    Y[i] = (p < 0 ? z : Y[p]) + y[i] * d.S[i];
    const Inertia& Ib = model.inertia[i];
    const Pose& X = d.X_W_body[i];
    const Matrix6 I6 = Inertia{Ib.mass, X.act(Ib.com), X.R * Ib.I_com * X.R.transpose()}.matrix();
    Gamma[i].noalias() = I6 * Y[i];
    const Matrix6 C = crf_matrix(Y[i]) * I6;
    N[i] = C + C.transpose();
  }
  // Leaves first (parents precede children): when k is reached, Γ_k and N_k hold its subtree.
  for (int k = model.nq - 1; k >= 0; --k) {
    const Vector6 NS = N[k] * d.S[k];
    // ∂²/∂q̇_m∂q̇_k = S_m · c_k for m ≼ k (derivation in rnea.hpp); S_k × S_k = 0 on the diagonal.
    const Vector6 c = cross_force(d.S[k], Gamma[k]) - NS;
    out(k, k) = -d.S[k].dot(NS);
    const std::vector<int>& chain = model.support[k];  // root side first, k last
    for (int a = 0, n = static_cast<int>(chain.size()) - 1; a < n; ++a) {
      const int m = chain[a];
      out(m, k) = out(k, m) = d.S[m].dot(c);
    }
    if (const int p = model.parent[k]; p >= 0) Gamma[p] += Gamma[k], N[p] += N[k];
  }
  // eq. (12): d²/dq̇² of (2 ud/π) atan(cr q̇) (the viscous term is linear).
  for (int k = 0; k < model.nq; ++k) {
    const double x = fr.cr * qd[k];
    const double curvature = -y[k] * (4.0 * fr.ud[k] / std::numbers::pi) * fr.cr * fr.cr * x / ((1.0 + x * x) * (1.0 + x * x));
    out(k, k) += friction_curvature == FrictionCurvature::kConvex ? std::max(curvature, 0.0) : curvature;
  }
}

Pose link_pose(const Model& model, const Data& d, int link) {
  const LinkFrame& lf = model.links[link];
  if (lf.body < 0) return lf.X_body_link;
  return d.X_W_body[lf.body] * lf.X_body_link;
}

void link_jacobian(const Model& model, const Data& d, int link, Eigen::Ref<Eigen::Matrix<double, 6, Eigen::Dynamic>> J) {
  J.setZero();
  const LinkFrame& lf = model.links[link];
  if (lf.body < 0) return;
  const Vector3 p = link_pose(model, d, link).p;
  for (int j : model.support[lf.body]) {
    const Vector3 w = d.S[j].head<3>();
    J.col(j).head<3>() = w;
    J.col(j).tail<3>() = d.S[j].tail<3>() + w.cross(p);  // velocity of the point p: v_O + ω × p
  }
}

Vector3 center_of_mass(const Model& model, const Data& d) {
  Vector3 mc = model.root_inertia.mass * model.root_inertia.com;
  double m = model.root_inertia.mass;
  for (int k = 0; k < model.nq; ++k) {
    mc += model.inertia[k].mass * d.X_W_body[k].act(model.inertia[k].com);
    m += model.inertia[k].mass;
  }
  return mc / m;
}

void center_of_mass_jacobian(const Model& model, Data& d, Eigen::Ref<Eigen::Matrix<double, 3, Eigen::Dynamic>> J) {
  const double m_total = model.total_mass();
  // Subtree sums of m and m·c, accumulated leaves first (bodies are in topological order).
  Eigen::VectorXd& m_sub = d.scratch.m_sub;
  Eigen::Matrix<double, 3, Eigen::Dynamic>& mc_sub = d.scratch.mc_sub;
  for (int k = 0; k < model.nq; ++k) {
    m_sub[k] = model.inertia[k].mass;
    mc_sub.col(k) = model.inertia[k].mass * d.X_W_body[k].act(model.inertia[k].com);
  }
  for (int k = model.nq - 1; k >= 0; --k) {
    J.col(k) = (m_sub[k] * d.S[k].tail<3>() + d.S[k].head<3>().cross(Vector3(mc_sub.col(k)))) / m_total;
    if (const int p = model.parent[k]; p >= 0) {
      m_sub[p] += m_sub[k];
      mc_sub.col(p) += mc_sub.col(k);
    }
  }
}

}  // namespace motopt::dynamics
