#pragma once
// The NLP's analytic derivatives against finite differences, shared by the problem tests and the
// fixture over every registered family and criterion (family_fixture_test.cpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "problem/motion_problem.hpp"

namespace motopt::problem {

// Central differences, h = 1e-6 on O(1) variables: truncation h²·f''' ≈ 1e-10 relative, but
// atan(cr q̇) with cr = 50 has |f'''| up to ~1e5 near q̇ = 0, hence a 1e-5 relative bound.
inline constexpr double kStep = 1e-6;
inline constexpr double kRelTol = 1e-5;


/// A random point near the initial guess (every joint moving, tf inside its bounds).
inline std::vector<double> random_point(MotionProblem& p, std::mt19937& rng) {
  std::vector<double> x(p.num_variables()), lo(x.size()), hi(x.size());
  p.initial_point(x.data());
  p.variable_bounds(lo.data(), hi.data());
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  for (size_t i = 0; i < x.size(); ++i) x[i] = std::clamp(x[i] + u(rng), lo[i], hi[i]);
  if (p.tf_free()) x.back() = 0.5 * (lo.back() + hi.back());
  return x;
}

inline void check_derivatives(MotionProblem& p, const std::vector<double>& x0) {
  const int n = p.num_variables(), m = p.num_constraints(), nnz = p.num_jacobian_nonzeros();
  std::vector<double> x = x0, grad(n), jac(nnz), gp(m), gm(m);
  std::vector<int> rows(nnz), cols(nnz);
  p.jacobian_structure(rows.data(), cols.data());
  p.objective_gradient(x.data(), grad.data());
  p.jacobian(x.data(), jac.data());
  Eigen::MatrixXd J_analytic = Eigen::MatrixXd::Zero(m, n);
  Eigen::Matrix<bool, Eigen::Dynamic, Eigen::Dynamic> declared = Eigen::Matrix<bool, Eigen::Dynamic, Eigen::Dynamic>::Constant(m, n, false);
  for (int e = 0; e < nnz; ++e) {
    ASSERT_FALSE(declared(rows[e], cols[e])) << "duplicate entry " << rows[e] << "," << cols[e];
    declared(rows[e], cols[e]) = true;
    J_analytic(rows[e], cols[e]) = jac[e];
  }
  Eigen::MatrixXd J_fd(m, n);
  Eigen::VectorXd grad_fd(n);
  for (int i = 0; i < n; ++i) {
    const double h = kStep * std::max(1.0, std::abs(x0[i]));
    x = x0;
    x[i] = x0[i] + h;
    const double fp = p.objective(x.data());
    p.constraints(x.data(), gp.data());
    x[i] = x0[i] - h;
    const double fm = p.objective(x.data());
    p.constraints(x.data(), gm.data());
    grad_fd[i] = (fp - fm) / (2 * h);
    for (int r = 0; r < m; ++r) J_fd(r, i) = (gp[r] - gm[r]) / (2 * h);
  }
  const double gscale = std::max(1.0, grad_fd.cwiseAbs().maxCoeff());
  for (int i = 0; i < n; ++i) ASSERT_NEAR(grad[i], grad_fd[i], kRelTol * gscale) << "objective gradient, variable " << i;
  for (int r = 0; r < m; ++r) {
    const double rscale = std::max(1.0, J_fd.row(r).cwiseAbs().maxCoeff());
    for (int i = 0; i < n; ++i) {
      if (!declared(r, i))
        ASSERT_LT(std::abs(J_fd(r, i)), 1e-7 * rscale)
            << "undeclared nonzero: row " << r << " (" << p.row_family(r) << "), variable " << i;
      else
        ASSERT_NEAR(J_analytic(r, i), J_fd(r, i), kRelTol * rscale)
            << "row " << r << " (" << p.row_family(r) << "), variable " << i;
    }
  }
}

inline std::vector<double> random_multipliers(const MotionProblem& p, std::mt19937& rng) {
  std::vector<double> lambda(p.num_constraints());
  std::uniform_real_distribution<double> u(-1, 1);
  for (double& l : lambda) l = u(rng);
  return lambda;
}

/// `expect_curvature` false: the Lagrangian is linear in x (linear rows), so H must be zero.
inline void check_hessian(MotionProblem& p, const std::vector<double>& x, double sigma, const std::vector<double>& lambda,
                   const std::string& what, bool expect_curvature = true) {
  const int n = p.num_variables(), nnz = p.num_jacobian_nonzeros();
  std::vector<double> H(p.num_hessian_nonzeros());
  p.lagrangian_hessian(x.data(), sigma, lambda.data(), H.data());
  std::vector<int> rows(nnz), cols(nnz);
  p.jacobian_structure(rows.data(), cols.data());
  auto grad_L = [&](const std::vector<double>& xx) {
    std::vector<double> g(n), jac(nnz);
    p.objective_gradient(xx.data(), g.data());
    for (double& v : g) v *= sigma;
    p.jacobian(xx.data(), jac.data());
    for (int e = 0; e < nnz; ++e) g[cols[e]] += lambda[rows[e]] * jac[e];
    return g;
  };
  Eigen::MatrixXd ref(n, n);
  for (int v = 0; v < n; ++v) {
    const double h = 1e-5 * std::max(1.0, std::abs(x[v]));
    std::vector<double> xp = x, xm = x;
    xp[v] += h, xm[v] -= h;
    const auto gp = grad_L(xp), gm = grad_L(xm);
    for (int k = 0; k < n; ++k) ref(k, v) = (gp[k] - gm[k]) / (2 * h);
  }
  ref = 0.5 * (ref + ref.transpose()).eval();
  const double scale = ref.cwiseAbs().maxCoeff();
  if (!expect_curvature) {
    for (size_t e = 0; e < H.size(); ++e) ASSERT_EQ(H[e], 0.0) << what << ": a linear Lagrangian has no curvature";
    ASSERT_LT(scale, 1e-6) << what << ": the differences see curvature";
    return;
  }
  ASSERT_GT(scale, 0.0) << what << ": no curvature to check";
  int e = 0;
  for (int r = 0; r < n; ++r)
    for (int col = 0; col <= r; ++col, ++e)
      // Forward differences with h ≈ 1.5e-8: error ≈ h·|∇³L| + ε·|∇L|/h ≈ 1e-6 relative.
      ASSERT_NEAR(H[e], ref(r, col), 1e-4 * scale) << "H(" << r << "," << col << ") " << what;
  // The tf row (closed form, its entries much smaller than the q–q block's) against its own scale.
  if (p.tf_free()) {
    const double tf_scale = ref.row(n - 1).cwiseAbs().maxCoeff();
    const int first = (n - 1) * n / 2;
    for (int col = 0; col < n; ++col)
      ASSERT_NEAR(H[first + col], ref(n - 1, col), 1e-5 * tf_scale + 1e-9 * scale) << "H(tf," << col << ") " << what;
  }
}


}  // namespace motopt::problem
