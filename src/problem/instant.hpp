#pragma once
// The motion at one instant, and what a constraint family or criterion sees of the problem it is
// bound into (src/problem/README.md §4–§9).
#include <functional>
#include <vector>

#include <Eigen/Core>

#include "dynamics/data.hpp"
#include "model/model.hpp"
#include "trajectory/bspline.hpp"

namespace motopt::problem {

struct Case;

/// The state and dynamics of the motion at one instant.
struct InstantState {
  explicit InstantState(const Model& model);
  double s = 0.0;                       // t / tf
  trajectory::SplineWeights w;
  Eigen::VectorXd q, qd, qdd;
  dynamics::Data data;
};

/// The robot and case a family or criterion is bound to, valid for the problem's lifetime.
struct ProblemContext {
  const Case& c;
  const Model& model;
  const dynamics::JointFriction& friction;
  double weight;                     // m g, N: the scale of wrench rows
  const std::vector<int>& all_joints;  // 0 … nq − 1
};

/// Index of the instant at s = t/tf (the instant list holds every s a family or criterion asked for).
using InstantOf = std::function<int(double s)>;

/// How a row or criterion depends on the state (q, q̇, q̈) at its instant; it decides how the
/// Lagrangian Hessian gets its curvature (src/problem/README.md §11).
enum class Curvature {
  kNone,      // linear in (q, q̇, q̈): constant gradient, no curvature
  kDynamics,  // through the joint torques u and the base wrench W, with diagonal curvature in them,
              // plus terms linear in q̇ alone (add_dynamics_weights)
  kState,     // a function of q, at most linear in q̇ and q̈ with q-dependent coefficients
};

/// A row's or criterion's dependence on u and W at one instant, for the Hessian: y = ∂ℓ/∂u,
/// z = ∂ℓ/∂W, the diagonal curvatures ∂²ℓ/∂u², ∂²ℓ/∂W², and ∂²ℓ/∂u_j∂q̇_j (the same for every j).
struct DynamicsWeights {
  Eigen::VectorXd y, d2u;
  Vector6 z, d2W;
  double u_qd = 0.0;
};

/// One thread's workspace for rows and criteria, sized once from the model (nothing is allocated
/// per call). What it holds between calls means nothing.
struct RowScratch {
  explicit RowScratch(int nq);
  Eigen::Matrix<double, 6, Eigen::Dynamic> J_link;  // a link's Jacobian, 6 × nq
  Eigen::Matrix<double, 3, Eigen::Dynamic> J_com;   // the centre of mass's Jacobian, 3 × nq
  Eigen::Matrix<double, 3, Eigen::Dynamic> J_a, J_b;  // two points' Jacobians, 3 × nq
  Eigen::VectorXd a, b;                             // nq each
};

}  // namespace motopt::problem

namespace motopt::problem {

/// Model indices of names a case gives; an unknown name is an InputError naming the case's key.
int joint_index(const ProblemContext& ctx, const std::string& name, const std::string& key);
int link_index(const ProblemContext& ctx, const std::string& name, const std::string& key);
/// The joints that move a link (its body's support), or none for a link of the root body.
std::vector<int> joints_moving(const ProblemContext& ctx, int link);

/// The link of each element of a family's list (`element.link`, named `KEY[i].link` in errors)
/// and the joints that move it.
struct BoundLinks {
  std::vector<int> link;
  std::vector<std::vector<int>> joints;
};
template <class Element>
BoundLinks bind_links(const ProblemContext& ctx, const std::vector<Element>& elements, const std::string& key) {
  BoundLinks b;
  for (size_t i = 0; i < elements.size(); ++i) {
    b.link.push_back(link_index(ctx, elements[i].link, key + "[" + std::to_string(i) + "].link"));
    b.joints.push_back(joints_moving(ctx, b.link.back()));
  }
  return b;
}

inline constexpr double kDeg = 3.14159265358979323846 / 180.0;
/// Ipopt treats |bound| ≥ 1e19 as no bound.
inline constexpr double kIpoptInf = 1e19;

}  // namespace motopt::problem
