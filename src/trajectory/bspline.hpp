#pragma once
// Clamped uniform cubic B-splines on s = t/tf ∈ [0, 1] with the point-to-point parameterization
// of paper §III-B (src/problem/README.md §4, M5–M7):
//   q_j(t) = Σ_{i=1..npj} B_i(t/tf) c_ij                                          eq. (10)
//   c_1 = c_2 = c_3 = q_init,  c_{npj-2} = c_{npj-1} = c_npj = q_final
// so q̇ = q̈ = 0 at both ends. The free parameters of one joint are
//   p = (q_init, c_4, …, c_{npj-3}, q_final),  npj − 4 of them.
// q̇ = q'(s)/tf, q̈ = q''(s)/tf², so ∂q̇/∂tf = −q̇/tf, ∂q̈/∂tf = −2q̈/tf.
#include <array>
#include <vector>

#include <Eigen/Core>

namespace motopt::trajectory {

/// The weights of the (at most 4) live free parameters of one joint at one s:
///   q(s) = Σ w[l] p[index[l]],  q'(s) = Σ dw[l] p[index[l]],  q''(s) = Σ ddw[l] p[index[l]].
struct SplineWeights {
  int count = 0;
  std::array<int, 4> index{};
  std::array<double, 4> w{}, dw{}, ddw{};  // d/ds, d²/ds²
};

class PointToPointSpline {
 public:
  /// npj ≥ 6 basis functions (npj − 3 uniform intervals). Throws std::invalid_argument otherwise.
  explicit PointToPointSpline(int npj);

  int npj() const { return npj_; }
  /// Free parameters per joint, npj − 4.
  int num_params() const { return npj_ - 4; }

  /// Weights at s ∈ [0, 1] (clamped to it).
  SplineWeights weights(double s) const;

  /// Values of all 3 cubic basis functions' coefficient-space derivative at s: B_i(s), B_i'(s),
  /// B_i''(s) for the 4 live i (first index returned in `first`).
  void basis(double s, int& first, std::array<double, 4>& B, std::array<double, 4>& dB,
             std::array<double, 4>& ddB) const;

  /// q'(s) is a quadratic B-spline with control points Q_i = 3 (c_{i+1} − c_i) / (u_{i+4} − u_{i+1})
  /// (u the knots), so by the convex hull |q'(s)| ≤ max_i |Q_i| at every s. Each Q_i that is not
  /// identically zero (the repeated end coefficients give zeros) is scale · (p[to] − p[from]).
  struct DerivativePoint {
    int from = 0, to = 0;
    double scale = 0.0;
  };
  std::vector<DerivativePoint> derivative_points() const;

  /// Evaluates q, q̇, q̈ at t for parameters P (num_params × nq, column j = joint j) and duration tf.
  void evaluate(const Eigen::MatrixXd& P, double tf, double t, Eigen::Ref<Eigen::VectorXd> q,
                Eigen::Ref<Eigen::VectorXd> qd, Eigen::Ref<Eigen::VectorXd> qdd) const;

 private:
  int npj_;
  int intervals_;
  std::vector<double> knots_;
  /// Free-parameter index of coefficient i (0-based), the point-to-point map.
  int param_of_coefficient(int i) const;
};

}  // namespace motopt::trajectory
