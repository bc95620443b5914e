#include "dynamics/kinematics.hpp"

#include "dynamics/rnea.hpp"

namespace motopt::dynamics {

namespace {

/// Velocity of the body point at p_W under the spatial motion m = (ω, v_Wo): v_Wo + ω × p_W.
inline Vector3 point_motion(const Vector6& m, const Vector3& p_W) {
  return m.tail<3>() + m.head<3>().cross(p_W);
}

/// H(a, b) and H(b, a) += ω_b·c for the joints b ≼ a (a's ancestors and a itself, once on the
/// diagonal): the pattern of every second derivative below, where turning b turns the axes below it.
void add_ancestor_axis_products(const Model& model, const Data& data, int a, const Vector3& c,
                                Eigen::Ref<Eigen::MatrixXd> H) {
  for (int b : model.support[a]) {
    const double h = data.S[b].head<3>().dot(c);
    H(a, b) += h;
    if (b != a) H(b, a) += h;
  }
}

}  // namespace

Vector3 point_position(const Model& model, const Data& data, int link, const Vector3& p_link) {
  return link_pose(model, data, link).act(p_link);
}

void point_jacobian(const Model& model, const Data& data, int link, const Vector3& p_link,
                    Eigen::Ref<Eigen::Matrix<double, 3, Eigen::Dynamic>> J_out) {
  J_out.setZero();
  const int body = model.links[link].body;
  if (body < 0) return;  // the root body does not move
  const Vector3 p_W = point_position(model, data, link, p_link);
  for (int j : model.support[body]) J_out.col(j) = point_motion(data.S[j], p_W);
}

double point_velocity(const Model& model, const Data& data, int link, const Vector3& p_link, const Vector3& d_W) {
  const int body = model.links[link].body;
  if (body < 0) return 0.0;
  return d_W.dot(point_motion(data.v[body], point_position(model, data, link, p_link)));
}

void point_velocity_gradient(const Model& model, const Data& data, int link, const Vector3& p_link,
                             const Vector3& d_W, Eigen::Ref<Eigen::VectorXd, 0, Eigen::InnerStride<>> dq_out,
                             Eigen::Ref<Eigen::VectorXd, 0, Eigen::InnerStride<>> dqd_out) {
  dq_out.setZero();
  dqd_out.setZero();
  const int body = model.links[link].body;
  if (body < 0) return;
  const Vector3 p_W = point_position(model, data, link, p_link);
  const Vector6& V = data.v[body];
  const Vector3 w = V.head<3>();
  // V = Σ_{i ≼ body} S_i q̇_i, and q_j turns every axis at or below joint j about S_j
  // (∂S_i/∂q_j = S_j × S_i for j ≼ i), so ∂V/∂q_j = S_j × (V − V_parent(j)); the point moves with S_j.
  for (int j : model.support[body]) {
    const int parent = model.parent[j];
    const Vector6 dV = cross_motion(data.S[j], parent < 0 ? V : Vector6(V - data.v[parent]));
    const Vector3 dp_W = point_motion(data.S[j], p_W);
    dq_out[j] = d_W.dot(point_motion(dV, p_W) + w.cross(dp_W));
    dqd_out[j] = d_W.dot(dp_W);
  }
}

void add_point_hessian(const Model& model, const Data& data, int link, const Vector3& p_link, const Vector3& d_W,
                       double scale, Eigen::Ref<Eigen::MatrixXd> H) {
  const int body = model.links[link].body;
  if (body < 0) return;
  const Vector3 p_W = point_position(model, data, link, p_link);
  // d·(ω_b × J_a) = ω_b·(J_a × d).
  for (int a : model.support[body])
    add_ancestor_axis_products(model, data, a, scale * point_motion(data.S[a], p_W).cross(d_W), H);
}

void add_com_hessian(const Model& model, const Data& data, const Eigen::Ref<const Eigen::Matrix<double, 3, Eigen::Dynamic>>& J_com,
                     const Vector3& d_W, double scale, Eigen::Ref<Eigen::MatrixXd> H) {
  for (int a = 0; a < model.nq; ++a)
    add_ancestor_axis_products(model, data, a, scale * Vector3(J_com.col(a)).cross(d_W), H);
}

void add_rotation_hessian(const Model& model, const Data& data, int link, const Matrix3& M, double scale,
                          Eigen::Ref<Eigen::MatrixXd> H) {
  const int body = model.links[link].body;
  if (body < 0) return;
  const Matrix3 N = scale * (link_pose(model, data, link).R * M.transpose());
  const double trace = N.trace();
  for (int a : model.support[body]) {
    const Vector3 w_a = data.S[a].head<3>();
    add_ancestor_axis_products(model, data, a, N * w_a - trace * w_a, H);
  }
}

}  // namespace motopt::dynamics
