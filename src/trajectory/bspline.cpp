#include "trajectory/bspline.hpp"

#include <algorithm>
#include <stdexcept>

namespace motopt::trajectory {

PointToPointSpline::PointToPointSpline(int npj) : npj_(npj), intervals_(npj - 3) {
  if (npj < 6)
    throw std::invalid_argument("npj must be at least 6 for a point-to-point motion (got " + std::to_string(npj) + ")");
  // Clamped uniform knot vector of degree 3: 4 knots at 0, interior knots k/m, 4 at 1.
  knots_.assign(npj_ + 4, 0.0);
  for (int i = 0; i < npj_ + 4; ++i) {
    const int k = std::clamp(i - 3, 0, intervals_);
    knots_[i] = static_cast<double>(k) / intervals_;
  }
}

int PointToPointSpline::param_of_coefficient(int i) const {
  if (i <= 2) return 0;                   // c_1..c_3 = q_init
  if (i >= npj_ - 3) return num_params() - 1;  // c_{npj-2}..c_npj = q_final
  return i - 2;                           // c_4.. → p_1..
}

std::vector<PointToPointSpline::DerivativePoint> PointToPointSpline::derivative_points() const {
  std::vector<DerivativePoint> out;
  for (int i = 0; i + 1 < npj_; ++i) {
    const int from = param_of_coefficient(i), to = param_of_coefficient(i + 1);
    if (from != to) out.push_back({from, to, 3.0 / (knots_[i + 4] - knots_[i + 1])});
  }
  return out;
}

void PointToPointSpline::basis(double s, int& first, std::array<double, 4>& B, std::array<double, 4>& dB,
                               std::array<double, 4>& ddB) const {
  s = std::clamp(s, 0.0, 1.0);
  // Knot span μ with knots_[μ] ≤ s < knots_[μ+1], μ ∈ [3, npj−1].
  int span = 3 + std::min(static_cast<int>(s * intervals_), intervals_ - 1);
  first = span - 3;
  // Cox–de Boor with derivatives (The NURBS Book, algorithm A2.3), degree p = 3.
  constexpr int p = 3;
  double ndu[p + 1][p + 1];
  double left[p + 1], right[p + 1];
  ndu[0][0] = 1.0;
  for (int j = 1; j <= p; ++j) {
    left[j] = s - knots_[span + 1 - j];
    right[j] = knots_[span + j] - s;
    double saved = 0.0;
    for (int r = 0; r < j; ++r) {
      ndu[j][r] = right[r + 1] + left[j - r];
      const double temp = ndu[r][j - 1] / ndu[j][r];
      ndu[r][j] = saved + right[r + 1] * temp;
      saved = left[j - r] * temp;
    }
    ndu[j][j] = saved;
  }
  double ders[3][p + 1];
  for (int j = 0; j <= p; ++j) ders[0][j] = ndu[j][p];
  double a[2][p + 1];
  for (int r = 0; r <= p; ++r) {
    int s1 = 0, s2 = 1;
    a[0][0] = 1.0;
    for (int k = 1; k <= 2; ++k) {
      double d = 0.0;
      const int rk = r - k, pk = p - k;
      if (r >= k) {
        a[s2][0] = a[s1][0] / ndu[pk + 1][rk];
        d = a[s2][0] * ndu[rk][pk];
      }
      const int j1 = rk >= -1 ? 1 : -rk;
      const int j2 = (r - 1 <= pk) ? k - 1 : p - r;
      for (int j = j1; j <= j2; ++j) {
        a[s2][j] = (a[s1][j] - a[s1][j - 1]) / ndu[pk + 1][rk + j];
        d += a[s2][j] * ndu[rk + j][pk];
      }
      if (r <= pk) {
        a[s2][k] = -a[s1][k - 1] / ndu[pk + 1][r];
        d += a[s2][k] * ndu[r][pk];
      }
      ders[k][r] = d;
      std::swap(s1, s2);
    }
  }
  const double f1 = p, f2 = p * (p - 1);
  for (int j = 0; j <= p; ++j) {
    B[j] = ders[0][j];
    dB[j] = ders[1][j] * f1;
    ddB[j] = ders[2][j] * f2;
  }
}

SplineWeights PointToPointSpline::weights(double s) const {
  int first;
  std::array<double, 4> B, dB, ddB;
  basis(s, first, B, dB, ddB);
  SplineWeights out;
  for (int r = 0; r < 4; ++r) {
    const int l = param_of_coefficient(first + r);
    int slot = 0;
    while (slot < out.count && out.index[slot] != l) ++slot;
    if (slot == out.count) {
      out.index[slot] = l;
      out.w[slot] = out.dw[slot] = out.ddw[slot] = 0.0;
      ++out.count;
    }
    out.w[slot] += B[r];
    out.dw[slot] += dB[r];
    out.ddw[slot] += ddB[r];
  }
  return out;
}

void PointToPointSpline::evaluate(const Eigen::MatrixXd& P, double tf, double t, Eigen::Ref<Eigen::VectorXd> q,
                                  Eigen::Ref<Eigen::VectorXd> qd, Eigen::Ref<Eigen::VectorXd> qdd) const {
  const SplineWeights sw = weights(t / tf);
  q.setZero(), qd.setZero(), qdd.setZero();
  for (int l = 0; l < sw.count; ++l) {
    q += sw.w[l] * P.row(sw.index[l]).transpose();
    qd += sw.dw[l] * P.row(sw.index[l]).transpose();
    qdd += sw.ddw[l] * P.row(sw.index[l]).transpose();
  }
  qd /= tf;
  qdd /= tf * tf;
}

}  // namespace motopt::trajectory
