// Point-to-point cubic B-splines: boundary conditions, partition of unity, derivatives by FD.
#include <gtest/gtest.h>

#include <random>

#include "trajectory/bspline.hpp"

namespace motopt::trajectory {
namespace {

TEST(PointToPointSpline, RestAtBothEndsAndHitsEndpoints) {
  for (int npj : {6, 7, 9, 12}) {
    PointToPointSpline sp(npj);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-1, 1);
    Eigen::MatrixXd P(sp.num_params(), 2);
    for (int i = 0; i < P.size(); ++i) P.data()[i] = u(rng);
    Eigen::VectorXd q(2), qd(2), qdd(2);
    sp.evaluate(P, 1.7, 0.0, q, qd, qdd);
    EXPECT_NEAR((q - P.row(0).transpose()).norm(), 0, 1e-14);
    EXPECT_NEAR(qd.norm(), 0, 1e-12);
    EXPECT_NEAR(qdd.norm(), 0, 1e-12);
    sp.evaluate(P, 1.7, 1.7, q, qd, qdd);
    EXPECT_NEAR((q - P.row(sp.num_params() - 1).transpose()).norm(), 0, 1e-14);
    EXPECT_NEAR(qd.norm(), 0, 1e-12);
    EXPECT_NEAR(qdd.norm(), 0, 1e-12);
  }
}

TEST(PointToPointSpline, PartitionOfUnityAndAtMostFourLiveParameters) {
  PointToPointSpline sp(9);
  for (double s = 0; s <= 1.0; s += 0.01) {
    const SplineWeights w = sp.weights(s);
    ASSERT_LE(w.count, 4);
    double sum = 0, dsum = 0, ddsum = 0;
    for (int l = 0; l < w.count; ++l) sum += w.w[l], dsum += w.dw[l], ddsum += w.ddw[l];
    EXPECT_NEAR(sum, 1.0, 1e-14);
    EXPECT_NEAR(dsum, 0.0, 1e-12);
    EXPECT_NEAR(ddsum, 0.0, 1e-10);
  }
}

TEST(PointToPointSpline, DerivativesMatchFiniteDifferences) {
  PointToPointSpline sp(9);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::MatrixXd P(sp.num_params(), 1);
  for (int i = 0; i < P.size(); ++i) P.data()[i] = u(rng);
  const double tf = 1.3, h = 1e-6;
  Eigen::VectorXd q(1), qd(1), qdd(1), qp(1), qdp(1), qddp(1), qm(1), qdm(1), qddm(1);
  // Away from the knots (multiples of tf/6), where q''' jumps and the FD of q̇ is only O(h).
  for (double t : {0.05, 0.2, 0.433, 0.6, 0.9, 1.2}) {
    sp.evaluate(P, tf, t, q, qd, qdd);
    sp.evaluate(P, tf, t + h, qp, qdp, qddp);
    sp.evaluate(P, tf, t - h, qm, qdm, qddm);
    EXPECT_NEAR(qd[0], (qp[0] - qm[0]) / (2 * h), 1e-6);
    EXPECT_NEAR(qdd[0], (qdp[0] - qdm[0]) / (2 * h), 1e-5);
  }
}

TEST(PointToPointSpline, DerivativeControlPointsBoundTheSlopeAndIntegrateToTheRise) {
  for (int npj : {6, 7, 9, 14}) {
    PointToPointSpline sp(npj);
    std::mt19937 rng(npj);
    std::uniform_real_distribution<double> u(-1, 1);
    Eigen::MatrixXd P(sp.num_params(), 1);
    for (int i = 0; i < P.size(); ++i) P.data()[i] = u(rng);
    const auto points = sp.derivative_points();
    ASSERT_EQ(static_cast<int>(points.size()), sp.num_params() - 1);  // the repeated end coefficients add none
    double lo = 0.0, hi = 0.0, integral = 0.0;  // the repeated end coefficients give Q = 0 at both ends
    const int m = npj - 3;  // uniform intervals; the derivative's knots are the spline's without its ends
    for (size_t i = 0; i < points.size(); ++i) {
      const double Q = points[i].scale * (P(points[i].to, 0) - P(points[i].from, 0));
      lo = std::min(lo, Q), hi = std::max(hi, Q);
      // ∫ N_{i,2} = (support of N_{i,2}) / 3 = 3/scale · 1/3: so Σ Q_i ∫N_i = Σ (p_to − p_from).
      integral += Q / points[i].scale;
    }
    EXPECT_NEAR(integral, P(sp.num_params() - 1, 0) - P(0, 0), 1e-12) << npj;
    Eigen::VectorXd q(1), qd(1), qdd(1);
    double seen_lo = INFINITY, seen_hi = -INFINITY;
    for (int k = 0; k <= 20000; ++k) {  // tf = 1: q̇ = q'(s)
      sp.evaluate(P, 1.0, k / 20000.0, q, qd, qdd);
      ASSERT_LE(qd[0], hi + 1e-12) << npj;  // the convex hull
      ASSERT_GE(qd[0], lo - 1e-12) << npj;
      seen_lo = std::min(seen_lo, qd[0]), seen_hi = std::max(seen_hi, qd[0]);
    }
    // The hull is not loose by more than the spread of the control points (the bound is useful).
    EXPECT_GT(seen_hi - seen_lo, 0.25 * (hi - lo)) << npj << " over " << m << " intervals";
  }
}

TEST(PointToPointSpline, ConstantParametersGiveConstantMotion) {
  PointToPointSpline sp(9);
  Eigen::MatrixXd P = Eigen::MatrixXd::Constant(sp.num_params(), 1, 0.7);
  Eigen::VectorXd q(1), qd(1), qdd(1);
  for (double t = 0; t <= 2.0; t += 0.1) {
    sp.evaluate(P, 2.0, t, q, qd, qdd);
    EXPECT_NEAR(q[0], 0.7, 1e-14);
    EXPECT_NEAR(qd[0], 0.0, 1e-12);
  }
}

TEST(PointToPointSpline, RejectsTooFewBasisFunctions) { EXPECT_THROW(PointToPointSpline(5), std::invalid_argument); }

}  // namespace
}  // namespace motopt::trajectory
