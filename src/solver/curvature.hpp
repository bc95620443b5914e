#pragma once
// Curvature modifications of the Lagrangian Hessian that Ipopt is given (solver layer: they change
// Ipopt's steps, not the problem's optimum).
#include <Eigen/Core>

namespace motopt::solver {

/// H = V Λ Vᵀ (symmetric) ← V |Λ| Vᵀ: every negative eigenvalue replaced by its magnitude, the
/// eigenvectors kept. A Newton step on it descends along each eigenvector, scaled by that
/// direction's own curvature, where a shift δ·I large enough to make H positive shortens it in all.
void reflect_negative_curvature(Eigen::MatrixXd& H);

}  // namespace motopt::solver
