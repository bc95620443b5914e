#pragma once
// Shared helpers for tests: robot paths, seeded random states.
#include <random>
#include <string>
#include <vector>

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
