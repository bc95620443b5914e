// solver/curvature: the reflected Hessian against the matrix absolute value |H| = (H²)^½ computed
// by the Schur method (Eigen's matrix functions), on random symmetric matrices.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>
#include <unsupported/Eigen/MatrixFunctions>

#include "solver/curvature.hpp"

namespace motopt::solver {
namespace {

Eigen::MatrixXd random_symmetric(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  Eigen::MatrixXd A(n, n);
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) A(r, c) = g(rng);
  return 0.5 * (A + A.transpose());
}

TEST(ReflectNegativeCurvature, GivesTheMatrixAbsoluteValue) {
  for (int n : {1, 2, 7, 40}) {
    for (unsigned seed = 1; seed <= 3; ++seed) {
      const Eigen::MatrixXd H = random_symmetric(n, seed);
      Eigen::MatrixXd R = H;
      reflect_negative_curvature(R);
      const Eigen::MatrixXd abs_H = (H * H).sqrt();
      EXPECT_LT((R - abs_H).cwiseAbs().maxCoeff(), 1e-9 * (1.0 + abs_H.cwiseAbs().maxCoeff())) << "n " << n << " seed " << seed;
      EXPECT_LT((R - R.transpose()).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + R.cwiseAbs().maxCoeff()));
      // The eigenvalues' magnitudes, sorted, are the reflected matrix's eigenvalues.
      Eigen::VectorXd expected = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(H).eigenvalues().cwiseAbs();
      std::sort(expected.data(), expected.data() + n);
      const Eigen::VectorXd got = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(R).eigenvalues();
      EXPECT_LT((got - expected).cwiseAbs().maxCoeff(), 1e-10 * (1.0 + expected.maxCoeff()));
    }
  }
}

TEST(ReflectNegativeCurvature, LeavesAPositiveSemidefiniteMatrixAsItIs) {
  const Eigen::MatrixXd B = random_symmetric(12, 9);
  Eigen::MatrixXd H = B * B.transpose();  // positive semidefinite
  H.col(3).setZero(), H.row(3).setZero();  // with a zero eigenvalue
  Eigen::MatrixXd R = H;
  reflect_negative_curvature(R);
  EXPECT_LT((R - H).cwiseAbs().maxCoeff(), 1e-12 * H.cwiseAbs().maxCoeff());
  Eigen::MatrixXd N = -H;  // negative semidefinite: reflected to H
  reflect_negative_curvature(N);
  EXPECT_LT((N - H).cwiseAbs().maxCoeff(), 1e-12 * H.cwiseAbs().maxCoeff());
}

}  // namespace
}  // namespace motopt::solver
