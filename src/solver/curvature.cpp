#include "solver/curvature.hpp"

#include <Eigen/Eigenvalues>

namespace motopt::solver {

void reflect_negative_curvature(Eigen::MatrixXd& H) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(H);
  const Eigen::MatrixXd& V = eig.eigenvectors();
  H.noalias() = V * eig.eigenvalues().cwiseAbs().asDiagonal() * V.transpose();
}

}  // namespace motopt::solver
