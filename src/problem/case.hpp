#pragma once
// One case = one fully specified motion-optimization problem, read from TOML (src/problem/README.md).
// Every key is declared once in the case schema (problem/case_reader.hpp): the parse, its
// validation, the canonical table the hash reads and the key reference all come from it.
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "model/spatial.hpp"
#include "problem/case_reader.hpp"

namespace motopt::problem {

// Limits on the sizes a case may ask for, so that a typo cannot exhaust memory or time; checked
// when the case is parsed (documented in studies/kick.toml and README.md).
inline constexpr int kMinNpj = 6;                      // a point-to-point cubic B-spline needs ≥ 6 control points
inline constexpr int kMaxNpj = 200;                    // 200 × 30 joints = 6,000 variables, far past any gain
inline constexpr int kMaxConstraintInstants = 2001;    // 1 ms over 2 s; each adds ~90 rows, ~2,500 Jacobian entries (~1 GB at the limit)
inline constexpr int kMaxIntegrationPoints = 10001;    // each keeps its instant's RNEA derivative matrices (~80 kB on HRP-2)
inline constexpr double kMaxTf = 600.0;                // s: a motion of a robot, not a schedule
inline constexpr double kMinDenseCheckRate = 1000.0;   // Hz: the check is at least as fine as 1 ms
inline constexpr double kMaxDenseCheckRate = 1e5;      // Hz: 10 µs steps, far below any dynamics of the robot
inline constexpr double kMaxDenseCheckSamples = 1e6;   // rate × tf_max: ~10 µs each, at most ~10 s per check
inline constexpr int kMaxIterations = 100000;          // max_iter, lbfgs_iterations: result.json logs each iteration
inline constexpr int kMaxLbfgsHistory = 1000;          // Ipopt stores 2 × history vectors and works O(history²) per iteration
inline constexpr int kMaxThreads = 256;                // OpenMP threads of one solve
// Magnitudes a case may give: far beyond any humanoid's, and small enough that no product in the
// rows, their derivatives or Ipopt's scaling overflows (at 1e300 the friction rows gave NaN).
inline constexpr double kMaxLength = 1e3;          // m: positions, points, z_surf, the sole (as URDF origins)
inline constexpr double kMaxAngleDeg = 1e5;        // deg: postures, limits, fixed values, rpy (~280 turns)
inline constexpr double kMaxMu = 1e3;              // friction coefficient of the contact
inline constexpr double kMaxForce = 1e6;           // N: fz_min
inline constexpr double kMaxFrictionScale = 1e3;   // ud_scale, uv_scale
inline constexpr double kMaxViscous = 1e4;         // N·m·s/rad: friction.uv
inline constexpr double kMaxCr = 1e6;              // s/rad: friction.cr (atan(cr·q̇) a step at 1 µrad/s)

class ConstraintSpec;
class CriterionSpec;

/// How a case is solved (Crocoddyl's split of a problem's formulation from its resolution): none of
/// these change the problem's optimum, only how Ipopt gets there.
struct SolverOptions {
  // "lbfgs": limited-memory BFGS only (the paper's); "exact": the Lagrangian Hessian
  // (MotionProblem::lagrangian_hessian), from a cold start with μ0 = 1e-2; "lbfgs-then-exact":
  // L-BFGS for at most lbfgs_iterations, then the exact Hessian warm-started from there.
  std::string hessian = "exact";
  int lbfgs_iterations = 100;
  int lbfgs_history = 70;
  int max_iter = 1000;
  double tol = 1e-6;
  double constr_viol_tol = 1e-6;
  double acceptable_tol = 1e-4;
  double max_cpu_time = 600.0;
  int threads = 1;                   // OpenMP threads for the per-instant dynamics (changes no result: not hashed)
  double dense_check_rate = 1000.0;  // Hz
  // The exact Hessian's diagonal carries the last iteration's total perturbation δ (ours plus Ipopt's
  // inertia correction), times this factor after an iteration that needed no correction; 0: Ipopt's
  // inertia correction alone (solver/ipopt_adapter.cpp).
  double inertia_carry = 0.7;
  // A path family left out of a first solve; its rows are added (and the case solved again from
  // that optimum) only when the optimum violates them (at the constraint instants, where they are).
  std::string deferred_family = "actuator";
  // The friction's curvature in the exact Hessian: "convex_early" keeps only its nonnegative part
  // while μ ≥ 1e-4 (outside restoration), "exact" never does (solver/ipopt_adapter.cpp).
  std::string friction_curvature = "convex_early";
  // The first step of a cold start with the exact Hessian: "reflected" takes it on the Hessian at
  // the initial point with its negative eigenvalues replaced by their magnitudes, "exact" on the
  // Hessian as it is, with Ipopt's inertia correction (solver/ipopt_adapter.cpp).
  std::string initial_curvature = "reflected";
  std::map<std::string, std::string> ipopt_options;  // extra raw Ipopt options
};

struct Case {
  std::string file;         // where it came from (for messages), may be "<inline>"
  std::string base_dir;     // what relative paths in `resolved` resolve against ("" = the working directory)

  // [robot]
  std::string urdf, actuators;   // resolved paths
  std::string support_link;
  double z_surf = 0.0;           // contact.z_surf: height of the support frame above the sole, m

  // [friction] eq. (12)
  double ud_scale = 1.0;
  double uv_scale = 1.0;
  std::optional<double> uv;      // overrides every joint's viscous coefficient (N·m·s/rad)
  double cr = 100.0;

  // [motion]
  int npj = 9;
  double tf = 1.5, tf_min = 0.5, tf_max = 4.0;
  bool tf_free = true;
  std::map<std::string, double> initial_deg;   // initial-guess posture, degrees

  // [discretization]
  int constraint_instants = 13;   // N + 1
  int integration_points = 61;    // M + 1

  /// The constraint families the case uses, each with its keys, in registry order (= row order).
  struct UsedFamily {
    int registry_index;  // into constraint_registry()
    std::shared_ptr<const ConstraintSpec> spec;
  };
  std::vector<UsedFamily> constraints;
  /// criterion.type and its keys.
  std::string criterion_type = "energy";
  std::shared_ptr<const CriterionSpec> criterion;

  SolverOptions solver;

  /// The case as a canonical TOML table with every default filled in (paths as given).
  toml::table resolved;

  /// The spec of family T, or null when the case does not use it.
  template <class T>
  const T* constraint() const {
    for (const auto& f : constraints)
      if (auto p = dynamic_cast<const T*>(f.spec.get())) return p;
    return nullptr;
  }
};

/// Parses a case from a TOML table. `file` names it in errors; relative robot paths resolve
/// against `base_dir`. Throws InputError.
Case parse_case(const toml::table& doc, const std::string& file, const std::string& base_dir);

/// Reads FILE, applies `key=value` overrides (TOML values; a bare word such as RLEG_LINK5 is a
/// string, a non-finite number is an error) and parses.
Case load_case(const std::string& path, const std::vector<std::string>& overrides = {});

/// Sets a dotted key (a.b.c, a.list[2].c) in a table to a TOML value given as text; throws
/// InputError naming the override when the key is malformed, the path does not exist or the
/// value is neither TOML nor a bare word, or holds a non-finite number.
void apply_override(toml::table& doc, const std::string& assignment, const std::string& origin);

/// Sets a dotted key to a node (used by the study expansion). Creates missing tables. A key is
/// bare TOML names ([A-Za-z0-9_-]+) joined by single dots, each optionally followed by one
/// decimal index [N] into an existing array; anything else is an InputError naming `origin`.
void set_path(toml::table& doc, const std::string& path, const toml::node& value, const std::string& origin);

}  // namespace motopt::problem
