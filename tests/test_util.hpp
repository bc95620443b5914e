#pragma once
// Shared helpers for tests: robot paths, seeded random states.
#include <random>
#include <string>

#include <Eigen/Core>

#include "model/model.hpp"

namespace motopt::test {

inline std::string robot_path(const std::string& file) { return std::string(MOTOPT_SOURCE_DIR) + "/robots/" + file; }

/// A random state within the joint limits (±1 rad where unlimited), velocities ±2 rad/s,
/// accelerations ±5 rad/s².
struct RandomState {
  Eigen::VectorXd q, qd, qdd;
};

inline RandomState random_state(const Model& model, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  RandomState s{Eigen::VectorXd(model.nq), Eigen::VectorXd(model.nq), Eigen::VectorXd(model.nq)};
  for (int k = 0; k < model.nq; ++k) {
    const double lo = std::isfinite(model.q_min[k]) ? model.q_min[k] : -1.0;
    const double hi = std::isfinite(model.q_max[k]) ? model.q_max[k] : 1.0;
    s.q[k] = lo + (hi - lo) * 0.5 * (u(rng) + 1.0);
    s.qd[k] = 2.0 * u(rng);
    s.qdd[k] = 5.0 * u(rng);
  }
  return s;
}

}  // namespace motopt::test
