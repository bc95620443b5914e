#pragma once
// Spatial algebra in Featherstone's convention (RBDA ch. 2), used in world-frame form:
// a motion vector is (ω, v_O) — angular velocity and the velocity of the body point at the frame
// origin O; a force vector is (n_O, f) — the moment about O and the force.
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace motopt {

using Vector3 = Eigen::Vector3d;
using Matrix3 = Eigen::Matrix3d;
using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix6 = Eigen::Matrix<double, 6, 6>;

/// [x]× such that skew(x) y = x × y.
inline Matrix3 skew(const Vector3& x) {
  Matrix3 s;
  s << 0.0, -x.z(), x.y(), x.z(), 0.0, -x.x(), -x.y(), x.x(), 0.0;
  return s;
}

/// Rigid transform X_A_B: pose of frame B in frame A (p_AoBo_A, R_A_B).
struct Pose {
  Matrix3 R = Matrix3::Identity();
  Vector3 p = Vector3::Zero();

  Pose operator*(const Pose& X_B_C) const { return {R * X_B_C.R, p + R * X_B_C.p}; }
  Pose inverse() const { return {R.transpose(), -(R.transpose() * p)}; }
  Vector3 act(const Vector3& p_BoQ_B) const { return p + R * p_BoQ_B; }
  static Pose identity() { return {}; }
};

/// Rotation by angle q about unit axis a (Rodrigues).
inline Matrix3 axis_rotation(const Vector3& a, double q) {
  return Eigen::AngleAxisd(q, a).toRotationMatrix();
}

/// Spatial cross product for motion vectors, m1 × m2 (RBDA eq. 2.31).
inline Vector6 cross_motion(const Vector6& m1, const Vector6& m2) {
  const Vector3 w1 = m1.head<3>(), v1 = m1.tail<3>(), w2 = m2.head<3>(), v2 = m2.tail<3>();
  Vector6 r;
  r.head<3>() = w1.cross(w2);
  r.tail<3>() = w1.cross(v2) + v1.cross(w2);
  return r;
}

/// Spatial cross product of a motion with a force, m ×* f (RBDA eq. 2.32).
inline Vector6 cross_force(const Vector6& m, const Vector6& f) {
  const Vector3 w = m.head<3>(), v = m.tail<3>(), n = f.head<3>(), fl = f.tail<3>();
  Vector6 r;
  r.head<3>() = w.cross(n) + v.cross(fl);
  r.tail<3>() = w.cross(fl);
  return r;
}

/// Matrix of m ×* (·): crf(m) f = m ×* f.
inline Matrix6 crf_matrix(const Vector6& m) {
  Matrix6 X;
  const Matrix3 sw = skew(m.head<3>()), sv = skew(m.tail<3>());
  X << sw, sv, Matrix3::Zero(), sw;
  return X;
}

/// Matrix of (·) × m: crm_right(m) x = x × m for a motion x.
inline Matrix6 crm_right_matrix(const Vector6& m) {
  Matrix6 X;
  const Matrix3 sw = skew(m.head<3>()), sv = skew(m.tail<3>());
  X << -sw, Matrix3::Zero(), -sv, -sw;
  return X;
}

/// Matrix of (·) ×* h: X(h) x = x ×* h for a motion x and a fixed force h.
inline Matrix6 crf_right_matrix(const Vector6& h) {
  Matrix6 X;
  const Matrix3 sn = skew(h.head<3>()), sf = skew(h.tail<3>());
  X << -sn, -sf, -sf, Matrix3::Zero();
  return X;
}

/// Rigid-body inertia: mass, centre of mass and rotational inertia about the CoM, in one frame.
struct Inertia {
  double mass = 0.0;
  Vector3 com = Vector3::Zero();        // p_FoCm_F
  Matrix3 I_com = Matrix3::Zero();      // about the CoM, axes of F

  /// The same inertia expressed in frame A, given X_A_F.
  Inertia expressed_in(const Pose& X_A_F) const {
    return {mass, X_A_F.act(com), X_A_F.R * I_com * X_A_F.R.transpose()};
  }
  Inertia operator+(const Inertia& o) const {
    const double m = mass + o.mass;
    if (m <= 0.0) return {};
    const Vector3 c = (mass * com + o.mass * o.com) / m;
    const Vector3 d1 = com - c, d2 = o.com - c;
    // Parallel-axis theorem: I_c = Σ I_i + m_i ([d]ᵀ[d]).
    const Matrix3 I = I_com + o.I_com - mass * skew(d1) * skew(d1) - o.mass * skew(d2) * skew(d2);
    return {m, c, I};
  }
  /// 6×6 spatial inertia about the frame origin (RBDA eq. 2.63).
  Matrix6 matrix() const {
    Matrix6 M;
    const Matrix3 sc = skew(com);
    M.topLeftCorner<3, 3>() = I_com - mass * sc * sc;
    M.topRightCorner<3, 3>() = mass * sc;
    M.bottomLeftCorner<3, 3>() = -mass * sc;
    M.bottomRightCorner<3, 3>() = mass * Matrix3::Identity();
    return M;
  }
};

}  // namespace motopt
