#include "problem/motion_problem.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <omp.h>

#include "dynamics/rnea.hpp"
#include "model/clock.hpp"
#include "model/errors.hpp"

namespace motopt::problem {
namespace {

/// The Hessian's index map: entry e of the lower triangle (row ≥ col), row-major, at (r, c).
template <class F>
void for_each_hessian_entry(int n, F&& f) {
  int e = 0;
  for (int r = 0; r < n; ++r)
    for (int c = 0; c <= r; ++c) f(e++, r, c);
}

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kInf = std::numeric_limits<double>::infinity();
// Ipopt treats |bound| ≥ 1e19 as no bound.
constexpr double kIpoptInf = 1e19;
// Two instants closer than this (in s = t/tf) are the same instant.
constexpr double kSameInstant = 1e-12;

double finite_or(double v, double inf) { return std::isfinite(v) ? v : inf; }

class Stopwatch {
 public:
  explicit Stopwatch(double& acc) : acc_(acc), t0_(steady_seconds()) {}
  ~Stopwatch() { acc_ += steady_seconds() - t0_; }

 private:
  double& acc_;
  double t0_;
};

}  // namespace

const char* family_name(Family f) {
  switch (f) {
    case Family::kJointLimits: return "joint_limits";
    case Family::kActuator: return "actuator";
    case Family::kVelocity: return "velocity";
    case Family::kContact: return "contact";
    case Family::kPosition: return "position";
    case Family::kHalfSpace: return "half_space";
    case Family::kOrientation: return "orientation";
    default: return "?";
  }
}

InstantState::InstantState(const Model& model)
    : q(Eigen::VectorXd::Zero(model.nq)), qd(Eigen::VectorXd::Zero(model.nq)), qdd(Eigen::VectorXd::Zero(model.nq)),
      data(model) {}

MotionProblem::Scratch::Scratch(int nq)
    : cq(Eigen::VectorXd::Zero(nq)), cqd(Eigen::VectorXd::Zero(nq)), cqdd(Eigen::VectorXd::Zero(nq)),
      cq2(Eigen::VectorXd::Zero(nq)), cqd2(Eigen::VectorXd::Zero(nq)), cqdd2(Eigen::VectorXd::Zero(nq)),
      J_link(Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, nq)),
      J_com(Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, nq)),
      dphi_du(Eigen::VectorXd::Zero(nq)),
      g(Eigen::VectorXd::Zero(3 * nq)),
      g0(Eigen::VectorXd::Zero(3 * nq)),
      g1(Eigen::VectorXd::Zero(3 * nq)),
      J(Eigen::MatrixXd::Zero(nq + 6, 2 * nq)),
      JtD(Eigen::MatrixXd::Zero(2 * nq, nq + 6)),
      Hv(Eigen::MatrixXd::Zero(nq, nq)) {
  for (DynamicsWeights* w : {&dw, &dwf}) {
    w->y.setZero(nq), w->d2u.setZero(nq);
    w->z.setZero(), w->d2W.setZero();
  }
}

MotionProblem::MotionProblem(const Case& c, const Model& model)
    : c_(c), model_(model), spline_(c.npj),
      friction_(dynamics::JointFriction::from_model(model, c.cr, c.ud_scale, c.uv_scale)) {
  if (model.root_link != c.support_link)
    throw InputError(c.file + ": the model must be rooted at the support link '" + c.support_link + "'");
  const int nq = model.nq;
  if (c.uv) friction_.uv.setConstant(nq, *c.uv * c.uv_scale);

  auto joint = [&](const std::string& name, const std::string& key) {
    try {
      return model.joint_index(name);
    } catch (const InputError& e) {
      throw InputError(c.file + ": key '" + key + "': " + e.what());
    }
  };
  auto link = [&](const std::string& name, const std::string& key) {
    try {
      return model.link_index(name);
    } catch (const InputError& e) {
      throw InputError(c.file + ": key '" + key + "': " + e.what());
    }
  };

  q_lo_ = model.q_min;
  q_hi_ = model.q_max;
  for (const auto& [name, deg] : c.lower_deg) {
    const int k = joint(name, "constraints.joint_limits.lower_deg." + name);
    q_lo_[k] = std::max(q_lo_[k], deg * kDeg);
  }
  for (const auto& [name, deg] : c.upper_deg) {
    const int k = joint(name, "constraints.joint_limits.upper_deg." + name);
    q_hi_[k] = std::min(q_hi_[k], deg * kDeg);
  }
  if (c.joint_limits)
    for (int k = 0; k < nq; ++k)
      if (q_lo_[k] > q_hi_[k])
        throw InputError(c.file + ": key 'constraints.joint_limits': joint '" + model.joint_names[k] +
                         "' has an empty range after the overrides (lower " + std::to_string(q_lo_[k] / kDeg) +
                         "° > upper " + std::to_string(q_hi_[k] / kDeg) + "°)");
  for (const auto& [name, deg] : c.fixed_deg) joint(name, "constraints.fixed_joints.value_deg." + name);
  for (const auto& [name, deg] : c.initial_deg) joint(name, "motion.initial_deg." + name);
  for (size_t i = 0; i < c.positions.size(); ++i)
    position_link_.push_back(link(c.positions[i].link, "constraints.position[" + std::to_string(i) + "].link"));
  for (size_t i = 0; i < c.half_spaces.size(); ++i)
    half_space_link_.push_back(link(c.half_spaces[i].link, "constraints.half_space[" + std::to_string(i) + "].link"));
  for (size_t i = 0; i < c.orientations.size(); ++i)
    orientation_link_.push_back(link(c.orientations[i].link, "constraints.orientation[" + std::to_string(i) + "].link"));

  joule_coefficient_ = Eigen::VectorXd::Zero(nq);
  if ((c.criterion == Criterion::kEnergy || c.actuator_limits) && !model.has_actuators)
    throw InputError(c.file + ": the energy criterion and the actuator limits need actuator data (" +
                     default_actuators_path(model.urdf_path) + " not found; set robot.actuators)");
  if (model.has_actuators) {
    for (int k = 0; k < nq; ++k) {
      const Actuator& a = model.actuators[k];
      joule_coefficient_[k] = a.winding_resistance / (a.kem() * a.kem());  // eq. (20)
    }
  }
  weight_ = model.total_mass() * dynamics::kGravity;

  n_ = nq * spline_.num_params() + (c.tf_free ? 1 : 0);
  all_joints_.resize(nq);
  for (int k = 0; k < nq; ++k) all_joints_[k] = k;
  P_.resize(spline_.num_params(), nq);
  // Per-thread workspace, sized once here: lagrangian_hessian runs its instants on threads_ threads.
  threads_ = std::max(1, c.threads);
  scratch_.assign(threads_, Scratch(nq));
  hess_states_.assign(threads_, InstantState(model_));
  for (InstantState& st : hess_states_) st.data.keep_body_inertias = true;  // for rnea_derivatives_update
  hess_sA_.resize(3 * nq, nq * 4);
  build_instants();
  build_rows();
}

void MotionProblem::build_instants() {
  // Constraint instants k/N, integration points m/M, and the instants of point constraints.
  const int N = c_.constraint_instants - 1, M = c_.integration_points - 1;
  std::vector<double> s;
  for (int k = 0; k <= N; ++k) s.push_back(static_cast<double>(k) / N);
  for (int m = 0; m <= M; ++m) s.push_back(static_cast<double>(m) / M);
  for (const auto& p : c_.positions) s.push_back(p.at);
  for (const auto& p : c_.com_positions) s.push_back(p.at);
  for (const auto& q : c_.com_equalities) s.push_back(q.at_a), s.push_back(q.at_b);
  for (const auto& o : c_.orientations) s.push_back(o.at);
  std::sort(s.begin(), s.end());
  std::vector<double> unique;
  for (double v : s)
    if (unique.empty() || v - unique.back() > kSameInstant) unique.push_back(v);
  auto find = [&](double v) {
    auto it = std::lower_bound(unique.begin(), unique.end(), v - kSameInstant);
    return static_cast<int>(it - unique.begin());
  };
  instants_.clear();
  for (double v : unique) {
    InstantState st(model_);
    st.s = v;
    st.w = spline_.weights(v);
    instants_.push_back(std::move(st));
  }
  quad_weight_.assign(instants_.size(), 0.0);
  for (int m = 0; m <= M; ++m)
    quad_weight_[find(static_cast<double>(m) / M)] += (m == 0 || m == M ? 0.5 : 1.0) / M;  // trapezoid
  constraint_instant_.clear();
  for (int k = 0; k <= N; ++k) constraint_instant_.push_back(find(static_cast<double>(k) / N));
}

void MotionProblem::add_path_rows(std::vector<Row>& rows, int instant) const {
  const int nq = model_.nq;
  const bool at_end = instants_[instant].s < kSameInstant || instants_[instant].s > 1.0 - kSameInstant;
  const std::vector<int>& all = all_joints_;
  auto related = [&](int j) {
    std::vector<int> r;
    for (int k = 0; k < nq; ++k)
      if (model_.related(j, k)) r.push_back(k);
    return r;
  };
  // eq. (13): at the ends q = q_init / q_final, which the variable bounds already hold.
  if (c_.joint_limits && !at_end)
    for (int j = 0; j < nq; ++j)
      if (std::isfinite(q_lo_[j]) || std::isfinite(q_hi_[j]))
        rows.push_back({Kind::kJointLimit, Family::kJointLimits, instant, j, 0, finite_or(q_lo_[j], -kIpoptInf),
                        finite_or(q_hi_[j], kIpoptInf), true, false, {j}, 0});
  if (c_.actuator_limits)
    for (int j = 0; j < nq; ++j)
      rows.push_back({Kind::kActuator, Family::kActuator, instant, j, 0, -1.0, 1.0, false, true, related(j), 0});
  // q̇ = 0 at both ends of a point-to-point motion.
  if (c_.velocity_limits && !at_end)
    for (int j = 0; j < nq; ++j)
      if (std::isfinite(model_.qd_max[j]))
        rows.push_back({Kind::kVelocity, Family::kVelocity, instant, j, 0, -1.0, 1.0, false, true, {j}, 0});
  if (c_.contact) {
    rows.push_back({Kind::kFrictionCone, Family::kContact, instant, 0, 0, -kIpoptInf, 0.0, false, true, all, 0});
    rows.push_back({Kind::kTakeOff, Family::kContact, instant, 0, 0, c_.fz_min / weight_, kIpoptInf, false, true, all, 0});
    for (Kind k : {Kind::kCopXMax, Kind::kCopXMin, Kind::kCopYMax, Kind::kCopYMin})
      rows.push_back({k, Family::kContact, instant, 0, 0, -kIpoptInf, 0.0, false, true, all, 0});
  }
  for (size_t h = 0; h < c_.half_spaces.size(); ++h) {
    const int body = model_.links[half_space_link_[h]].body;
    const std::vector<int> joints = body < 0 ? std::vector<int>{} : model_.support[body];
    rows.push_back({Kind::kHalfSpace, Family::kHalfSpace, instant, static_cast<int>(h), 0, -kIpoptInf,
                    c_.half_spaces[h].normal.dot(c_.half_spaces[h].point), false, false, joints, 0});
  }
}

void MotionProblem::build_rows() {
  rows_.clear();
  for (int inst : constraint_instant_) add_path_rows(rows_, inst);
  auto instant_of = [&](double at) {
    for (size_t i = 0; i < instants_.size(); ++i)
      if (std::abs(instants_[i].s - at) <= kSameInstant) return static_cast<int>(i);
    return -1;
  };
  for (size_t p = 0; p < c_.positions.size(); ++p) {
    const int body = model_.links[position_link_[p]].body;
    const std::vector<int> joints = body < 0 ? std::vector<int>{} : model_.support[body];
    for (int a = 0; a < 3; ++a) {
      if (c_.positions[p].axes.find("xyz"[a]) == std::string::npos) continue;
      const double target = c_.positions[p].position[a];
      rows_.push_back({Kind::kPosition, Family::kPosition, instant_of(c_.positions[p].at), static_cast<int>(p), a,
                       target, target, false, false, joints, 0});
    }
  }
  const std::vector<int>& all = all_joints_;
  for (size_t p = 0; p < c_.com_positions.size(); ++p)
    for (int a = 0; a < 3; ++a) {
      if (c_.com_positions[p].axes.find("xyz"[a]) == std::string::npos) continue;
      const double target = c_.com_positions[p].position[a];
      rows_.push_back({Kind::kCom, Family::kPosition, instant_of(c_.com_positions[p].at), static_cast<int>(p), a,
                       target, target, false, false, all, 0});
    }
  for (size_t q = 0; q < c_.com_equalities.size(); ++q) {
    const ComEqualSpec& spec = c_.com_equalities[q];
    const int a = instant_of(spec.at_a), b = instant_of(spec.at_b);
    std::vector<int> live2;
    for (const int i : {a, b})
      for (int l = 0; l < instants_[i].w.count; ++l) live2.push_back(instants_[i].w.index[l]);
    std::sort(live2.begin(), live2.end());
    live2.erase(std::unique(live2.begin(), live2.end()), live2.end());
    for (int axis = 0; axis < 3; ++axis) {
      if (spec.axes.find("xyz"[axis]) == std::string::npos) continue;
      Row r{Kind::kComEqual, Family::kPosition, a, static_cast<int>(q), axis, 0.0, 0.0, false, false, all, 0};
      r.instant2 = b;
      r.live2 = live2;
      rows_.push_back(std::move(r));
    }
  }
  for (size_t o = 0; o < c_.orientations.size(); ++o) {
    const int body = model_.links[orientation_link_[o]].body;
    const std::vector<int> joints = body < 0 ? std::vector<int>{} : model_.support[body];
    for (int a = 0; a < 3; ++a)
      rows_.push_back({Kind::kOrientation, Family::kOrientation, instant_of(c_.orientations[o].at),
                       static_cast<int>(o), a, 0.0, 0.0, false, false, joints, 0});
  }
  std::stable_sort(rows_.begin(), rows_.end(), [](const Row& a, const Row& b) { return a.family < b.family; });
  rows_at_instant_.assign(instants_.size(), {});
  for (size_t r = 0; r < rows_.size(); ++r) {
    rows_at_instant_[rows_[r].instant].push_back(static_cast<int>(r));
    if (rows_[r].instant2 >= 0) rows_at_instant_[rows_[r].instant2].push_back(static_cast<int>(r));
  }
  nnz_ = 0;
  for (Row& r : rows_) {
    r.jac_begin = nnz_;
    const int live = r.instant2 < 0 ? instants_[r.instant].w.count : static_cast<int>(r.live2.size());
    nnz_ += static_cast<int>(r.joints.size()) * live + (r.tf_dependent && c_.tf_free ? 1 : 0);
  }
}

void MotionProblem::variable_bounds(double* x_l, double* x_u) const {
  const int np = spline_.num_params();
  for (int j = 0; j < model_.nq; ++j) {
    const std::string& name = model_.joint_names[j];
    const double lo = c_.joint_limits ? finite_or(q_lo_[j], -kIpoptInf) : -kIpoptInf;
    const double hi = c_.joint_limits ? finite_or(q_hi_[j], kIpoptInf) : kIpoptInf;
    // Interior coefficients are not joint values; a generous box keeps them sane.
    const double span = (std::isfinite(lo) && std::isfinite(hi) && lo > -kIpoptInf && hi < kIpoptInf) ? hi - lo : 0.0;
    for (int l = 0; l < np; ++l) {
      double& L = x_l[j * np + l];
      double& U = x_u[j * np + l];
      if (auto it = c_.fixed_deg.find(name); it != c_.fixed_deg.end()) {
        L = U = it->second * kDeg;  // eq. (19): all coefficients equal ⇒ q_j(t) ≡ q_j0
      } else if (l == 0 || l == np - 1 || span == 0.0) {
        L = lo, U = hi;
      } else {
        L = lo - span, U = hi + span;
      }
    }
  }
  if (c_.tf_free) x_l[n_ - 1] = c_.tf_min, x_u[n_ - 1] = c_.tf_max;
}

void MotionProblem::constraint_bounds(double* g_l, double* g_u) const {
  for (size_t i = 0; i < rows_.size(); ++i) g_l[i] = rows_[i].lo, g_u[i] = rows_[i].hi;
}

void MotionProblem::initial_point(double* x) const {
  const int np = spline_.num_params();
  for (int j = 0; j < model_.nq; ++j) {
    double v = 0.0;
    if (auto it = c_.initial_deg.find(model_.joint_names[j]); it != c_.initial_deg.end()) v = it->second * kDeg;
    if (auto it = c_.fixed_deg.find(model_.joint_names[j]); it != c_.fixed_deg.end()) v = it->second * kDeg;
    else if (c_.joint_limits) v = std::clamp(v, q_lo_[j], q_hi_[j]);
    for (int l = 0; l < np; ++l) x[j * np + l] = v;
  }
  if (c_.tf_free) x[n_ - 1] = c_.tf;
}

void MotionProblem::jacobian_structure(int* rows, int* cols) const {
  const int np = spline_.num_params();
  for (size_t i = 0; i < rows_.size(); ++i) {
    const Row& r = rows_[i];
    const auto& w = instants_[r.instant].w;
    int e = r.jac_begin;
    for (int j : r.joints) {
      if (r.instant2 >= 0) {
        for (int l : r.live2) rows[e] = static_cast<int>(i), cols[e++] = j * np + l;
        continue;
      }
      for (int l = 0; l < w.count; ++l) rows[e] = static_cast<int>(i), cols[e++] = j * np + w.index[l];
    }
    if (r.tf_dependent && c_.tf_free) rows[e] = static_cast<int>(i), cols[e++] = n_ - 1;
  }
}

Eigen::Map<const Eigen::MatrixXd> MotionProblem::params(const double* x) const {
  // Column j holds joint j's parameters: x is laid out joint after joint.
  return Eigen::Map<const Eigen::MatrixXd>(x, spline_.num_params(), model_.nq);
}

double MotionProblem::weight_of(const InstantState& st, int param) const {
  for (int l = 0; l < st.w.count; ++l)
    if (st.w.index[l] == param) return st.w.w[l];
  return 0.0;
}

void MotionProblem::set_state(InstantState& st, const Eigen::MatrixXd& P, double tf) const {
  st.q.setZero(), st.qd.setZero(), st.qdd.setZero();
  for (int l = 0; l < st.w.count; ++l) {
    const auto row = P.row(st.w.index[l]).transpose();
    st.q += st.w.w[l] * row;
    st.qd += st.w.dw[l] * row;
    st.qdd += st.w.ddw[l] * row;
  }
  st.qd /= tf;
  st.qdd /= tf * tf;
}

void MotionProblem::compute(InstantState& st, bool derivatives) const {
  if (derivatives) dynamics::rnea_derivatives(model_, st.data, friction_, st.q, st.qd, st.qdd);
  else dynamics::rnea(model_, st.data, friction_, st.q, st.qd, st.qdd);
}

void MotionProblem::ensure(const double* x, bool derivatives) {
  const Eigen::Map<const Eigen::VectorXd> xv(x, n_);
  if (x_cache_.size() != n_ || x_cache_ != xv) {
    x_cache_ = xv;
    values_valid_ = derivatives_valid_ = false;
  }
  if (derivatives ? derivatives_valid_ : values_valid_) return;
  Stopwatch sw(eval_seconds_);
  ++eval_count_;
  P_ = params(x);  // no allocation: P_ is sized
  const double tf_now = tf(x);
  const int count = static_cast<int>(instants_.size());
#pragma omp parallel for num_threads(c_.threads) schedule(static) if (c_.threads > 1)
  for (int i = 0; i < count; ++i) {
    set_state(instants_[i], P_, tf_now);
    compute(instants_[i], derivatives);
  }
  values_valid_ = true;
  derivatives_valid_ = derivatives;
}

double MotionProblem::integrand(const InstantState& st, Criterion criterion) const {
  const auto& u = st.data.tau;
  if (criterion == Criterion::kEnergy)  // eq. (20)
    return (joule_coefficient_.array() * u.array().square()).sum() + u.dot(st.qd);
  return u.squaredNorm();
}

double MotionProblem::integral(const double* x, Criterion criterion) {
  ensure(x, false);
  Stopwatch sw(eval_seconds_);
  double sum = 0.0;  // trapezoidal rule over the integration points
  for (size_t i = 0; i < instants_.size(); ++i)
    if (quad_weight_[i] != 0.0) sum += quad_weight_[i] * integrand(instants_[i], criterion);
  return tf(x) * sum;
}

double MotionProblem::energy(const double* x) {
  if (!model_.has_actuators) return std::numeric_limits<double>::quiet_NaN();
  return integral(x, Criterion::kEnergy);
}

double MotionProblem::objective(const double* x) { return integral(x, c_.criterion); }

void MotionProblem::objective_gradient(const double* x, double* grad) {
  ensure(x, true);
  Stopwatch sw(eval_seconds_);
  std::fill(grad, grad + n_, 0.0);
  const double tf_now = tf(x);
  for (size_t i = 0; i < instants_.size(); ++i)  // C = tf · Σ w_i g_i: the objective share of each instant
    if (quad_weight_[i] != 0.0)
      add_instant_lagrangian_gradient(static_cast<int>(i), instants_[i], tf_now, 1.0, nullptr, scratch_[0], grad);
}

Vector6 MotionProblem::contact_coefficients(Kind k) const {
  // Rows linear in the base wrench W = (n, f) at the support frame origin, z_surf above the sole
  // (eq. 15, CoP derived from the wrench; src/problem/README.md M15), divided by the robot's weight.
  const double z = c_.z_surf;
  Vector6 a = Vector6::Zero();
  switch (k) {
    case Kind::kTakeOff: a[5] = 1; break;
    case Kind::kCopXMax: a[1] = -1, a[3] = -z, a[5] = -c_.sole_x_max; break;  // −(n_y + z f_x) − x_max f_z ≤ 0
    case Kind::kCopXMin: a[1] = 1, a[3] = z, a[5] = c_.sole_x_min; break;     // (n_y + z f_x) + x_min f_z ≤ 0
    case Kind::kCopYMax: a[0] = 1, a[4] = -z, a[5] = -c_.sole_y_max; break;   // (n_x − z f_y) − y_max f_z ≤ 0
    case Kind::kCopYMin: a[0] = -1, a[4] = z, a[5] = c_.sole_y_min; break;    // −(n_x − z f_y) + y_min f_z ≤ 0
    default: break;
  }
  return a / weight_;
}

double MotionProblem::row_value(const Row& r, const InstantState& st) const {
  const auto& d = st.data;
  switch (r.kind) {
    case Kind::kJointLimit: return st.q[r.index];
    case Kind::kActuator: {
      const Actuator& a = model_.actuators[r.index];
      return d.tau[r.index] / a.stall_torque + st.qd[r.index] / a.no_load_speed;  // eq. (14)
    }
    case Kind::kVelocity: return st.qd[r.index] / model_.qd_max[r.index];
    case Kind::kFrictionCone: {
      const Vector3 f = d.base_wrench.tail<3>() / weight_;
      return f.x() * f.x() + f.y() * f.y() - c_.mu * c_.mu * f.z() * f.z();
    }
    case Kind::kTakeOff:
    case Kind::kCopXMax:
    case Kind::kCopXMin:
    case Kind::kCopYMax:
    case Kind::kCopYMin: return contact_coefficients(r.kind).dot(d.base_wrench);
    case Kind::kPosition: return dynamics::link_pose(model_, d, position_link_[r.index]).p[r.component];
    case Kind::kCom:
    case Kind::kComEqual: return dynamics::center_of_mass(model_, d)[r.component];
    case Kind::kHalfSpace:
      return c_.half_spaces[r.index].normal.dot(dynamics::link_pose(model_, d, half_space_link_[r.index]).p);
    case Kind::kOrientation: {
      // e = ½ vee(Aᵀ... ): A = R_targetᵀ R, e = ½ (A − Aᵀ)^∨ = sin θ · axis, zero at the target.
      const Matrix3 A = c_.orientations[r.index].R_target.transpose() *
                        dynamics::link_pose(model_, d, orientation_link_[r.index]).R;
      const int i = (r.component + 2) % 3, j = (r.component + 1) % 3;  // (2,1), (0,2), (1,0)
      return 0.5 * (A(i, j) - A(j, i));
    }
  }
  return 0.0;
}

void MotionProblem::row_gradient(const Row& r, InstantState& st, Scratch& s, double* cq, double* cqd,
                                 double* cqdd) const {
  const auto& d = st.data;
  const int n = static_cast<int>(r.joints.size());
  std::fill(cq, cq + n, 0.0), std::fill(cqd, cqd + n, 0.0), std::fill(cqdd, cqdd + n, 0.0);
  switch (r.kind) {
    case Kind::kJointLimit: cq[0] = 1.0; return;
    case Kind::kActuator: {
      const Actuator& a = model_.actuators[r.index];
      for (int e = 0; e < n; ++e) {
        const int j = r.joints[e];
        cq[e] = d.dtau_dq(r.index, j) / a.stall_torque;
        cqd[e] = d.dtau_dqd(r.index, j) / a.stall_torque + (j == r.index ? 1.0 / a.no_load_speed : 0.0);
        cqdd[e] = d.dtau_dqdd(r.index, j) / a.stall_torque;
      }
      return;
    }
    case Kind::kVelocity: cqd[0] = 1.0 / model_.qd_max[r.index]; return;
    case Kind::kFrictionCone:
    case Kind::kTakeOff:
    case Kind::kCopXMax:
    case Kind::kCopXMin:
    case Kind::kCopYMax:
    case Kind::kCopYMin: {
      Vector6 a;
      if (r.kind == Kind::kFrictionCone) {
        const Vector3 f = d.base_wrench.tail<3>() / weight_;
        a << 0, 0, 0, 2 * f.x(), 2 * f.y(), -2 * c_.mu * c_.mu * f.z();
        a /= weight_;
      } else {
        a = contact_coefficients(r.kind);
      }
      for (int e = 0; e < n; ++e) {
        const int j = r.joints[e];
        cq[e] = a.dot(d.dwrench_dq.col(j));
        cqd[e] = a.dot(d.dwrench_dqd.col(j));
        cqdd[e] = a.dot(d.dwrench_dqdd.col(j));
      }
      return;
    }
    case Kind::kPosition:
    case Kind::kHalfSpace: {
      const int link = r.kind == Kind::kPosition ? position_link_[r.index] : half_space_link_[r.index];
      Eigen::Matrix<double, 6, Eigen::Dynamic>& J_link = s.J_link;
      dynamics::link_jacobian(model_, d, link, J_link);
      for (int e = 0; e < n; ++e) {
        const Vector3 v = J_link.col(r.joints[e]).tail<3>();
        cq[e] = r.kind == Kind::kPosition ? v[r.component] : c_.half_spaces[r.index].normal.dot(v);
      }
      return;
    }
    case Kind::kCom:
    case Kind::kComEqual: {
      Eigen::Matrix<double, 3, Eigen::Dynamic>& J_com = s.J_com;
      dynamics::center_of_mass_jacobian(model_, st.data, J_com);  // uses st.data's scratch
      for (int e = 0; e < n; ++e) cq[e] = J_com(r.component, r.joints[e]);
      return;
    }
    case Kind::kOrientation: {
      const Matrix3 R = dynamics::link_pose(model_, d, orientation_link_[r.index]).R;
      const Matrix3& R0 = c_.orientations[r.index].R_target;
      const int i = (r.component + 2) % 3, j = (r.component + 1) % 3;
      for (int e = 0; e < n; ++e) {
        const Matrix3 dA = R0.transpose() * skew(d.S[r.joints[e]].head<3>()) * R;  // ∂R/∂q = [ω]× R
        cq[e] = 0.5 * (dA(i, j) - dA(j, i));
      }
      return;
    }
  }
}

void MotionProblem::constraints(const double* x, double* g) {
  ensure(x, false);
  Stopwatch sw(eval_seconds_);
  for (size_t i = 0; i < rows_.size(); ++i) {
    const Row& r = rows_[i];
    g[i] = row_value(r, instants_[r.instant]);
    if (r.instant2 >= 0) g[i] -= row_value(r, instants_[r.instant2]);
  }
}

void MotionProblem::jacobian(const double* x, double* values) {
  ensure(x, true);
  Stopwatch sw(eval_seconds_);
  const double tf_now = tf(x);
  Scratch& s = scratch_[0];
  const Eigen::VectorXd &cq = s.cq, &cqd = s.cqd, &cqdd = s.cqdd;
  for (const Row& r : rows_) {
    InstantState& st = instants_[r.instant];
    row_gradient(r, st, s, s.cq.data(), s.cqd.data(), s.cqdd.data());
    int e = r.jac_begin;
    const int n = static_cast<int>(r.joints.size());
    if (r.instant2 >= 0) {  // q-only rows (kComEqual): ∂/∂p = cq_a w_a(p) − cq_b w_b(p)
      InstantState& st2 = instants_[r.instant2];
      const Eigen::VectorXd& cq2 = s.cq2;
      row_gradient(r, st2, s, s.cq2.data(), s.cqd2.data(), s.cqdd2.data());
      for (int k = 0; k < n; ++k)
        for (int l : r.live2) values[e++] = cq[k] * weight_of(st, l) - cq2[k] * weight_of(st2, l);
      continue;
    }
    for (int k = 0; k < n; ++k)
      for (int l = 0; l < st.w.count; ++l)
        values[e++] = cq[k] * st.w.w[l] + cqd[k] * st.w.dw[l] / tf_now + cqdd[k] * st.w.ddw[l] / (tf_now * tf_now);
    if (r.tf_dependent && c_.tf_free) {
      double d = 0.0;  // ∂q̇/∂tf = −q̇/tf, ∂q̈/∂tf = −2 q̈/tf
      for (int k = 0; k < n; ++k) d -= (cqd[k] * st.qd[r.joints[k]] + 2.0 * cqdd[k] * st.qdd[r.joints[k]]) / tf_now;
      values[e++] = d;
    }
  }
}

void MotionProblem::instant_state_gradient(int i, InstantState& st, double tf_now, double sigma,
                                           const double* lambda, Scratch& s, double* out) const {
  const int nq = model_.nq;
  Eigen::Map<Eigen::VectorXd> g(out, 3 * nq);
  g.setZero();
  if (const double wq = quad_weight_[i]; wq != 0.0 && sigma != 0.0) {
    // Objective share: tf · w_i · φ(u, q̇), u = u(q, q̇, q̈).
    const auto& u = st.data.tau;
    Eigen::VectorXd& dphi_du = s.dphi_du;
    if (c_.criterion == Criterion::kEnergy) dphi_du = 2.0 * joule_coefficient_.cwiseProduct(u) + st.qd;
    else dphi_du = 2.0 * u;
    const double scale = sigma * tf_now * wq;
    g.segment(0, nq).noalias() += scale * (st.data.dtau_dq.transpose() * dphi_du);
    g.segment(nq, nq).noalias() += scale * (st.data.dtau_dqd.transpose() * dphi_du);
    if (c_.criterion == Criterion::kEnergy) g.segment(nq, nq) += scale * u;
    g.segment(2 * nq, nq).noalias() += scale * (st.data.dtau_dqdd.transpose() * dphi_du);
  }
  if (!lambda) return;  // the objective alone
  for_each_row_at(i, lambda, [&](const Row& row, double l) { add_row_state_gradient(row, st, l, s, out); });
}

void MotionProblem::add_row_state_gradient(const Row& row, InstantState& st, double scale, Scratch& s,
                                           double* out) const {
  const int nq = model_.nq;
  const double *cq = s.cq.data(), *cqd = s.cqd.data(), *cqdd = s.cqdd.data();
  row_gradient(row, st, s, s.cq.data(), s.cqd.data(), s.cqdd.data());
  const int n = static_cast<int>(row.joints.size());
  for (int k = 0; k < n; ++k) {
    const int j = row.joints[k];
    out[j] += scale * cq[k], out[nq + j] += scale * cqd[k], out[2 * nq + j] += scale * cqdd[k];
  }
}

void MotionProblem::add_instant_lagrangian_gradient(int i, InstantState& st, double tf_now, double sigma,
                                                    const double* lambda, Scratch& s, double* out) const {
  const int np = spline_.num_params(), nq = model_.nq;
  Eigen::VectorXd& g = s.g;  // ∂ℓ_i/∂(q, q̇, q̈)
  instant_state_gradient(i, st, tf_now, sigma, lambda, s, g.data());
  // q = Σ w_l p_l, q̇ = Σ w'_l p_l / tf, q̈ = Σ w''_l p_l / tf² (eq. 10).
  for (int j = 0; j < nq; ++j)
    for (int l = 0; l < st.w.count; ++l)
      out[j * np + st.w.index[l]] +=
          g[j] * st.w.w[l] + g[nq + j] * st.w.dw[l] / tf_now + g[2 * nq + j] * st.w.ddw[l] / (tf_now * tf_now);
  if (c_.tf_free) {
    // ∂q̇/∂tf = −q̇/tf, ∂q̈/∂tf = −2 q̈/tf, and the objective's factor tf.
    out[n_ - 1] -= (g.segment(nq, nq).dot(st.qd) + 2.0 * g.segment(2 * nq, nq).dot(st.qdd)) / tf_now;
    if (const double wq = quad_weight_[i]; wq != 0.0 && sigma != 0.0) out[n_ - 1] += sigma * wq * integrand(st, c_.criterion);
  }
}

void MotionProblem::instant_dynamics_weights(int i, const InstantState& st, double tf_now, double sigma,
                                             const double* lambda, DynamicsWeights& out) const {
  const int nq = model_.nq;
  out.y.setZero(nq), out.d2u.setZero(nq);
  out.z.setZero(), out.d2W.setZero();
  out.u_qd = 0.0;
  const auto& u = st.data.tau;
  if (const double wq = quad_weight_[i]; wq != 0.0 && sigma != 0.0) {
    const double scale = sigma * tf_now * wq;
    if (c_.criterion == Criterion::kEnergy) {  // eq. (20): Σ c u² + u·q̇
      out.y = scale * (2.0 * joule_coefficient_.cwiseProduct(u) + st.qd);
      out.d2u = 2.0 * scale * joule_coefficient_;
      out.u_qd = scale;
    } else {
      out.y = 2.0 * scale * u;
      out.d2u.setConstant(2.0 * scale);
    }
  }
  if (!lambda) return;
  for_each_row_at(i, lambda, [&](const Row& row, double l) {
    switch (row.kind) {
      case Kind::kActuator: out.y[row.index] += l / model_.actuators[row.index].stall_torque; break;
      case Kind::kFrictionCone: {  // (f_x² + f_y² − μ² f_z²) with f = W_f / weight
        const Vector3 f = st.data.base_wrench.tail<3>() / weight_;
        const Vector3 curvature(1.0, 1.0, -c_.mu * c_.mu);
        out.z.tail<3>() += l * (2.0 / weight_) * curvature.cwiseProduct(f);
        out.d2W.tail<3>() += l * (2.0 / (weight_ * weight_)) * curvature;
        break;
      }
      case Kind::kTakeOff:
      case Kind::kCopXMax:
      case Kind::kCopXMin:
      case Kind::kCopYMax:
      case Kind::kCopYMin: out.z += l * contact_coefficients(row.kind); break;
      default: break;  // functions of q, or linear in q̇ alone
    }
  });
}

void MotionProblem::hessian_state_gradient(int i, InstantState& st, double tf_now, double sigma,
                                           const double* lambda, DynamicsWeights& dw, Scratch& s, double* out) const {
  const int nq = model_.nq;
  // The rows through u and W, and the criterion: y·∂u/∂s + z·∂W/∂s (rnea_vjp), plus the explicit
  // q̇ term of u·q̇ (eq. 20).
  instant_dynamics_weights(i, st, tf_now, sigma, lambda, dw);
  dynamics::rnea_vjp(model_, st.data, friction_, st.qd, dw.y, dw.z, out, out + nq, out + 2 * nq);
  if (dw.u_qd != 0.0)
    for (int j = 0; j < nq; ++j) out[nq + j] += dw.u_qd * st.data.tau[j];
  if (!lambda) return;
  for_each_row_at(i, lambda, [&](const Row& row, double l) {
    switch (row.kind) {
      case Kind::kActuator:  // through u (in y); its explicit q̇/ω0 term is constant
      case Kind::kFrictionCone:
      case Kind::kTakeOff:
      case Kind::kCopXMax:
      case Kind::kCopXMin:
      case Kind::kCopYMax:
      case Kind::kCopYMin:     // through W alone: in z
      case Kind::kJointLimit:
      case Kind::kVelocity: return;  // linear in q or q̇: constant gradients
      default: add_row_state_gradient(row, st, l, s, out);  // functions of q: position, half-space, CoM, orientation
    }
  });
}

void MotionProblem::lagrangian_hessian(const double* x, double sigma, const double* lambda, double* values) {
  const int count = static_cast<int>(instants_.size()), np = spline_.num_params(), nq = model_.nq;
  const int threads = threads_;  // hess_states_ and scratch_ hold one element per thread
  ensure(x, true);
  Stopwatch sw(eval_seconds_);
  const double tf0 = tf(x);
  // h = √ε·max(1, |v|): forward-difference error O(h·|∇³L|).
  constexpr double kRelStep = 1.4901161193847656e-08;

  // Spline parameters (eq. 10): instant i's state is linear in its live parameters, so
  //   ∂²L/∂p² = Σ_i A_iᵀ (∂²ℓ_i/∂s²) A_i,   s = (q, q̇, q̈) at instant i,
  // with A_i the 3nq × (live parameters) weights. The q columns of ∂²ℓ_i/∂s² by forward differences
  // of the analytic state gradient along q (nq dynamics evaluations per instant instead of one per
  // live parameter, 4nq; each an rnea_derivatives_update of what q_d moves, contracted by
  // hessian_state_gradient without the derivative matrices); the (q̇, q̈) rows of the q columns give the q̇ and q̈ columns' q rows by
  // symmetry; the (q̇, q̈)–(q̇, q̈) block in closed form. Every row and the criterion depend on
  // (q̇, q̈) only through u, the base wrench W and q̇ itself, at most quadratically with diagonal
  // curvature (instant_dynamics_weights), u and W are linear in q̈ and quadratic in q̇
  // (velocity_hessian), so with J = ∂(u, W)/∂(q̇, q̈) and y = ∂ℓ/∂u, z = ∂ℓ/∂W:
  //   ∂²ℓ/∂(q̇, q̈)² = Jᵀ diag(∂²ℓ/∂u², ∂²ℓ/∂W²) J + (∂²ℓ/∂u∂q̇ terms) + [∂²(yᵀu + zᵀW)/∂q̇², 0; 0, 0].
  // Each instant's ∂²ℓ_i/∂s² is computed by one thread into its own matrix, and the sum over the
  // instants is taken in instant order afterwards: the Hessian is bitwise the same whatever the
  // number of threads (the study runner relies on this).
  hess_state_.resize(count);
#pragma omp parallel for num_threads(threads) schedule(dynamic) if (threads > 1)
  for (int i = 0; i < count; ++i) {
    const int t = threads > 1 ? omp_get_thread_num() : 0;
    InstantState& st = hess_states_[t];
    Scratch& s = scratch_[t];
    Eigen::VectorXd &g0 = s.g0, &g1 = s.g1;
    Eigen::MatrixXd &J = s.J, &JtD = s.JtD, &Hv = s.Hv;
    DynamicsWeights &dw = s.dw, &dwf = s.dwf;
    Eigen::MatrixXd& Hs = hess_state_[i];
    Hs.resize(3 * nq, 3 * nq);
    InstantState& base = instants_[i];
    // dw: the weights at the instant's state, kept for the (q̇, q̈) block below; dwf: at the differenced states.
    hessian_state_gradient(i, base, tf0, sigma, lambda, dw, s, g0.data());
    st.s = base.s;
    st.w = base.w;
    st.q = base.q, st.qd = base.qd, st.qdd = base.qdd;
    for (int d = 0; d < nq; ++d) {
      const double h = kRelStep * std::max(1.0, std::abs(base.q[d]));
      st.q[d] = base.q[d] + h;
      if (d == 0) {
        compute(st, true);
      } else {  // from the previous column's state: q_{d−1} back, q_d moved (bitwise a full compute)
        st.q[d - 1] = base.q[d - 1];
        const int changed[2] = {d - 1, d};
        dynamics::rnea_derivatives_update(model_, st.data, friction_, st.q, st.qd, st.qdd, changed, false);
      }
      hessian_state_gradient(i, st, tf0, sigma, lambda, dwf, s, g1.data());
      Hs.col(d) = (g1 - g0) / h;
    }
    Hs.block(0, nq, nq, 2 * nq) = Hs.block(nq, 0, 2 * nq, nq).transpose();
    // The (q̇, q̈) block.
    auto& dd = base.data;
    J.topLeftCorner(nq, nq) = dd.dtau_dqd, J.topRightCorner(nq, nq) = dd.dtau_dqdd;
    J.bottomLeftCorner(6, nq) = dd.dwrench_dqd, J.bottomRightCorner(6, nq) = dd.dwrench_dqdd;
    auto V = Hs.bottomRightCorner(2 * nq, 2 * nq);
    JtD.leftCols(nq).noalias() = J.topRows(nq).transpose() * dw.d2u.asDiagonal();
    JtD.rightCols(6).noalias() = J.bottomRows(6).transpose() * dw.d2W.asDiagonal();
    V.noalias() = JtD.leftCols(nq) * J.topRows(nq);
    V.noalias() += JtD.rightCols(6) * J.bottomRows(6);
    if (dw.u_qd != 0.0) {  // ∂²ℓ/∂u_j∂q̇_j = u_qd (the mechanical power u·q̇ of eq. 20)
      V.topLeftCorner(nq, nq) += dw.u_qd * (dd.dtau_dqd + dd.dtau_dqd.transpose());
      V.bottomLeftCorner(nq, nq) += dw.u_qd * dd.dtau_dqdd;  // symmetric
      V.topRightCorner(nq, nq) += dw.u_qd * dd.dtau_dqdd;
    }
    dynamics::velocity_hessian(model_, dd, friction_, base.qd, dw.y, dw.z, Hv);
    V.topLeftCorner(nq, nq) += Hv;
    for (int r = 0; r < nq; ++r)  // symmetrize the differenced q–q block
      for (int c = 0; c < r; ++c) Hs(r, c) = Hs(c, r) = 0.5 * (Hs(r, c) + Hs(c, r));
  }
  Eigen::MatrixXd& H = hess_;
  H.setZero(n_, n_);
  Eigen::MatrixXd& HsA = hess_sA_;
  for (int i = 0; i < count; ++i) {
    const InstantState& base = instants_[i];
    const Eigen::MatrixXd& Hs = hess_state_[i];
    // H_p += Aᵀ Hs A over the live parameters (column (j, l) of A: w_l at q_j, w'_l/tf at q̇_j,
    // w''_l/tf² at q̈_j).
    const int live = base.w.count;
    double a[3][4];
    for (int l = 0; l < live; ++l)
      a[0][l] = base.w.w[l], a[1][l] = base.w.dw[l] / tf0, a[2][l] = base.w.ddw[l] / (tf0 * tf0);
    for (int j = 0; j < nq; ++j)
      for (int l = 0; l < live; ++l)
        HsA.col(j * live + l) = a[0][l] * Hs.col(j) + a[1][l] * Hs.col(nq + j) + a[2][l] * Hs.col(2 * nq + j);
    for (int j = 0; j < nq; ++j)
      for (int l = 0; l < live; ++l) {
        const int col = j * np + base.w.index[l];
        for (int k = 0; k < nq; ++k)
          for (int m = 0; m < live; ++m)
            H(k * np + base.w.index[m], col) += a[0][m] * HsA(k, j * live + l) + a[1][m] * HsA(nq + k, j * live + l) +
                                                a[2][m] * HsA(2 * nq + k, j * live + l);
      }
  }

  if (c_.tf_free) {
    // The tf column: forward difference of every instant's share of ∇L (tf enters every instant).
    Scratch& s = scratch_[0];
    InstantState& st = hess_states_[0];
    const double h = kRelStep * std::max(1.0, std::abs(tf0));
    Eigen::VectorXd& col = hess_tf_col_;  // P_ holds x's parameters (ensure above)
    Eigen::VectorXd& share = hess_tf_share_;
    col.setZero(n_);
    for (int i = 0; i < count; ++i) {
      share.setZero(n_);
      add_instant_lagrangian_gradient(i, instants_[i], tf0, sigma, lambda, s, share.data());
      st.s = instants_[i].s;
      st.w = instants_[i].w;
      set_state(st, P_, tf0 + h);
      compute(st, true);
      add_instant_lagrangian_gradient(i, st, tf0 + h, sigma, lambda, s, col.data());
      col -= share;
    }
    col /= h;
    H.row(n_ - 1) = col.transpose();
    H.col(n_ - 1) = col;
  }
  for_each_hessian_entry(n_, [&](int e, int r, int c) { values[e] = 0.5 * (H(r, c) + H(c, r)); });
}

void MotionProblem::hessian_structure(int* rows, int* cols) const {
  for_each_hessian_entry(n_, [&](int e, int r, int c) { rows[e] = r, cols[e] = c; });
}

MotionProblem::Violations MotionProblem::violations(const double* x, double rate) {
  Violations v;
  auto violation = [](double value, double lo, double hi) { return std::max({0.0, value - hi, lo - value}); };
  std::vector<double> g(rows_.size());
  constraints(x, g.data());
  for (size_t i = 0; i < rows_.size(); ++i) {
    const int f = static_cast<int>(rows_[i].family);
    v.present[f] = true;
    v.at_instants[f] = std::max(v.at_instants[f], violation(g[i], rows_[i].lo, rows_[i].hi));
    v.dense[f] = std::max(v.dense[f], v.at_instants[f]);  // point families: the instant value
  }
  // Path families on a dense grid: the same rows at a scratch instant.
  const double tf_now = tf(x);
  const Eigen::MatrixXd P = params(x);
  // The case parser bounds rate · tf_max (kMaxDenseCheckSamples); Ipopt may end a bound relaxation
  // (1e-8) past tf_max. Anything beyond is a bug, never a silently coarser check.
  const double wanted = std::ceil(tf_now * rate) + 1.0;
  if (!(rate > 0.0) || !(wanted <= kMaxDenseCheckSamples * (1.0 + 1e-6) + 2.0))
    throw std::logic_error("dense check at " + std::to_string(rate) + " Hz over " + std::to_string(tf_now) +
                           " s exceeds its bound of " + std::to_string(kMaxDenseCheckSamples) + " samples");
  const int samples = std::max(2, static_cast<int>(wanted));
  std::vector<InstantState> scratch(1, InstantState(model_));
  InstantState& st = scratch[0];
  std::vector<Row> rows;
  // Row templates built on instant 1 (an interior instant: every path row is present there).
  // Endpoint rows that interior instants skip (joint limits and velocity at s = 0, 1) hold by the
  // variable bounds and the point-to-point rest conditions.
  add_path_rows(rows, std::min<int>(1, static_cast<int>(instants_.size()) - 1));
  for (int i = 0; i < samples; ++i) {
    st.s = static_cast<double>(i) / (samples - 1);
    st.w = spline_.weights(st.s);
    set_state(st, P, tf_now);
    compute(st, false);
    for (const Row& r : rows) {
      const int f = static_cast<int>(r.family);
      v.present[f] = true;
      v.dense[f] = std::max(v.dense[f], violation(row_value(r, st), r.lo, r.hi));
    }
  }
  return v;
}

std::vector<TrajectorySample> MotionProblem::sample(const double* x, double rate) const {
  const double tf_now = tf(x);
  const Eigen::MatrixXd P = params(x);
  if (!(rate > 0.0 && rate <= kMaxSampleRateHz))
    throw std::invalid_argument("MotionProblem::sample: rate outside (0, kMaxSampleRateHz]");
  // t_i = i / rate exactly, i = 0 … ⌊tf·rate⌋ (the tolerance keeps t = tf when tf·rate is whole).
  const int samples = static_cast<int>(std::floor(tf_now * rate * (1.0 + 1e-12))) + 1;
  InstantState st(model_);
  std::vector<TrajectorySample> out;
  out.reserve(samples);
  for (int i = 0; i < samples; ++i) {
    st.s = std::min(1.0, static_cast<double>(i) / rate / tf_now);
    st.w = spline_.weights(st.s);
    set_state(st, P, tf_now);
    compute(st, false);
    const Vector6& W = st.data.base_wrench;
    const double fz = W[5];
    TrajectorySample s{static_cast<double>(i) / rate, st.q, st.qd, st.qdd, st.data.tau, W, 0.0, 0.0};
    s.cop_x = fz != 0.0 ? -(W[1] + c_.z_surf * W[3]) / fz : std::numeric_limits<double>::quiet_NaN();
    s.cop_y = fz != 0.0 ? (W[0] - c_.z_surf * W[4]) / fz : std::numeric_limits<double>::quiet_NaN();
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace motopt::problem
