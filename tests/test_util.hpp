#pragma once
// Shared helpers for tests: robot paths, seeded random states, random trees.
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "dynamics/data.hpp"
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

/// The model's URDF friction plus some on every joint (ud + 0.5 N·m, uv + 0.2 N·m·s/rad, cr 10 s/rad),
/// so eq. (12) is exercised everywhere.
inline dynamics::JointFriction friction_on_every_joint(const Model& model) {
  dynamics::JointFriction fr = dynamics::JointFriction::from_model(model, 10.0);
  fr.ud.array() += 0.5;
  fr.uv.array() += 0.2;
  return fr;
}

/// Weights y (per joint) and z (on the base wrench), uniform in [−1, 1].
struct RandomWeights {
  Eigen::VectorXd y;
  Eigen::Matrix<double, 6, 1> z;
};
inline RandomWeights random_weights(const Model& model, std::mt19937& rng) {
  std::uniform_real_distribution<double> w(-1.0, 1.0);
  RandomWeights r{Eigen::VectorXd(model.nq), {}};
  for (int k = 0; k < model.nq; ++k) r.y[k] = w(rng);
  for (int k = 0; k < 6; ++k) r.z[k] = w(rng);
  return r;
}

/// A tree of nq revolute joints: each body hangs from a uniformly drawn earlier body or the root,
/// with a random joint placement (rotation, offset ≤ 0.5 m per axis), a random unit axis, a random
/// inertia, and a link frame placed at random in it; a root link frame stays on the root body.
/// Half the joints are limited to a random range, the others unlimited.
inline Model random_tree(unsigned seed, int nq) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const auto unit = [&] {
    Vector3 x;
    do x = Vector3(u(rng), u(rng), u(rng));
    while (x.norm() < 0.1);
    return Vector3(x.normalized());
  };
  const auto pose = [&] {
    return Pose{Eigen::AngleAxisd(std::numbers::pi * u(rng), unit()).toRotationMatrix(),
                0.5 * Vector3(u(rng), u(rng), u(rng))};
  };
  Model m;
  m.name = "random_tree";
  m.nq = nq;
  m.root_link = "root";
  m.root_inertia = {1.0, Vector3::Zero(), 0.01 * Matrix3::Identity()};
  const double inf = std::numeric_limits<double>::infinity();
  m.q_min.resize(nq), m.q_max.resize(nq), m.qd_max.setConstant(nq, inf), m.effort.setConstant(nq, inf);
  m.ud.setZero(nq), m.uv.setZero(nq);
  m.links.push_back({"root", -1, Pose::identity(), "", {}});
  for (int k = 0; k < nq; ++k) {
    m.joint_names.push_back("j" + std::to_string(k));
    m.urdf_joint_order.push_back(k);
    m.parent.push_back(std::uniform_int_distribution<int>(-1, k - 1)(rng));
    m.X_parent_joint.push_back(pose());
    m.axis.push_back(unit());
    m.reversed.push_back(false);
    Matrix3 A;
    for (int e = 0; e < 9; ++e) A(e / 3, e % 3) = 0.1 * u(rng);
    m.inertia.push_back({0.5 + 0.5 * (u(rng) + 1.0), 0.2 * Vector3(u(rng), u(rng), u(rng)),
                         A * A.transpose() + 0.01 * Matrix3::Identity()});
    if (k % 2 == 0) {
      m.q_min[k] = -2.0 + 0.5 * u(rng), m.q_max[k] = 2.0 + 0.5 * u(rng);
    } else {
      m.q_min[k] = -inf, m.q_max[k] = inf;
    }
    const int body_parent = m.parent[k];
    m.links.push_back(
        {"l" + std::to_string(k), k, pose(), body_parent < 0 ? "root" : "l" + std::to_string(body_parent), {}});
  }
  for (int i = 0; i < static_cast<int>(m.links.size()); ++i) m.link_by_name[m.links[i].name] = i;
  for (int k = 0; k < nq; ++k) m.joint_by_name[m.joint_names[k]] = k;
  m.support.assign(nq, {});
  m.subtree.assign(nq, {});
  m.related.setConstant(nq, nq, false);
  for (int k = 0; k < nq; ++k) {
    for (int a = k; a >= 0; a = m.parent[a]) m.support[k].insert(m.support[k].begin(), a);
    for (int a : m.support[k]) {
      m.subtree[a].push_back(k);
      m.related(a, k) = m.related(k, a) = true;
    }
  }
  return m;
}

/// SQL that changes a database or the file system, or needs more than one SELECT: `motopt query`
/// and Database::query refuse every one. `other_db` is a database file ATTACH would open and
/// change, `copy_path` a file VACUUM INTO would write.
inline std::vector<std::string> hostile_sql(const std::string& other_db, const std::string& copy_path) {
  return {
      "DROP TABLE iterations",
      "DELETE FROM cases",
      "UPDATE cases SET status = 'pending'",
      "INSERT INTO meta VALUES ('x', 'y')",
      "SELECT 1; DELETE FROM cases",
      "SELECT 1; SELECT 2",
      "ATTACH DATABASE ':memory:' AS other",
      "DETACH DATABASE main",
      "VACUUM",
      "PRAGMA user_version = 5",
      "PRAGMA main.journal_mode = DELETE",
      "PRAGMA journal_mode = DELETE",
      "PRAGMA foreign_keys = OFF",
      "PRAGMA writable_schema = ON",
      "PRAGMA wal_checkpoint(TRUNCATE)",
      "PRAGMA optimize",
      "PRAGMA journal_mode",  // SQLite does not count it as read-only: read it as pragma_journal_mode
      "SELECT * FROM pragma_journal_mode('delete')",  // no such argument: an SQL error
      "CREATE TABLE t (a)",
      "CREATE TEMP TABLE t (a)",
      "CREATE TEMP VIEW v AS SELECT 1",
      "BEGIN",
      "BEGIN; DELETE FROM cases; COMMIT",
      "SAVEPOINT s",
      "REINDEX",
      "ANALYZE",
      "SELECT load_extension('libm.so.6')",
      "SELECT * FROM pragma_quick_check",
      "WITH x AS (SELECT 1) DELETE FROM cases",
      "REPLACE INTO meta VALUES ('application', 'other')",
      "ATTACH DATABASE '" + other_db + "' AS other",
      "ATTACH DATABASE '" + other_db + "' AS other; DELETE FROM other.t",
      "VACUUM INTO '" + copy_path + "'",
      "WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM c) DELETE FROM cases",
  };
}

}  // namespace motopt::test
