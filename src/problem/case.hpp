#pragma once
// One case = one fully specified motion-optimization problem, read from TOML (src/problem/README.md).
// Every key is validated; errors name the file, the line and the dotted key.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "model/spatial.hpp"

namespace motopt::problem {

enum class Criterion { kEnergy, kTorqueSquared };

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

struct PositionSpec {      // eq. (16): p_W_link(q(at·tf)) = position, on the chosen axes
  std::string link;
  double at = 0.0;         // s = t/tf ∈ [0, 1]
  Vector3 position = Vector3::Zero();
  std::string axes = "xyz";  // which world coordinates are imposed
};
struct ComEqualSpec {      // the centre of mass at s = at[0] equals the one at s = at[1], on the chosen axes
  double at_a = 0.0, at_b = 1.0;
  std::string axes = "z";
};
struct HalfSpaceSpec {     // eq. (17): normal · p_W_link(q(t_k)) ≤ normal · point, every instant
  std::string link;
  Vector3 normal = Vector3::UnitZ();
  Vector3 point = Vector3::Zero();
};
struct OrientationSpec {   // eq. (18): R_W_link(q(at·tf)) = R_target
  std::string link;
  double at = 0.0;
  Matrix3 R_target = Matrix3::Identity();
  Vector3 rpy_deg = Vector3::Zero();   // as written (URDF roll-pitch-yaw, degrees)
};

struct Case {
  std::string file;         // where it came from (for messages), may be "<inline>"

  // [robot]
  std::string urdf, actuators;   // resolved paths
  std::string support_link;

  // [contact] support sole, in the support link frame (eq. 15)
  bool contact = true;
  double mu = 0.7;
  double z_surf = 0.0;           // height of the support frame above the sole, m
  double sole_x_min = -0.1, sole_x_max = 0.1, sole_y_min = -0.05, sole_y_max = 0.05;
  double fz_min = 0.0;           // no take-off: f_z ≥ fz_min (N)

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

  // [constraints]
  bool joint_limits = true;
  std::map<std::string, double> lower_deg, upper_deg;  // tightened limits, degrees
  bool actuator_limits = true;
  bool velocity_limits = true;
  std::vector<PositionSpec> positions;
  std::vector<PositionSpec> com_positions;   // eq. (16) applied to the centre of mass (link empty)
  std::vector<ComEqualSpec> com_equalities;  // CoM at two instants equal (e.g. same height at both ends)
  std::vector<HalfSpaceSpec> half_spaces;
  std::vector<OrientationSpec> orientations;
  std::map<std::string, double> fixed_deg;     // eq. (19)

  // [criterion]
  Criterion criterion = Criterion::kEnergy;

  // [solver]
  // "lbfgs": limited-memory BFGS only (the paper's); "exact": the Lagrangian Hessian
  // (MotionProblem::lagrangian_hessian: differences of the exact gradients along q, the rest in
  // closed form), from a cold start with μ0 = 1e-2; "lbfgs-then-exact": L-BFGS for at most
  // lbfgs_iterations, then the exact Hessian warm-started from there to converge.
  std::string hessian = "exact";
  int lbfgs_iterations = 100;
  int lbfgs_history = 70;
  int max_iter = 1000;
  double tol = 1e-6;
  double constr_viol_tol = 1e-6;
  double acceptable_tol = 1e-4;
  double max_cpu_time = 600.0;
  int threads = 1;                 // OpenMP threads for the per-instant dynamics (changes no result: not hashed)
  double dense_check_rate = 1000.0;  // Hz
  std::map<std::string, std::string> ipopt_options;  // extra raw Ipopt options

  /// The case as a canonical TOML table with every default filled in (paths as given).
  toml::table resolved;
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
