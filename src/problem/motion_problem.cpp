#include "problem/motion_problem.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>

#include <omp.h>

#include "dynamics/rnea.hpp"
#include "dynamics/rnea_second_order.hpp"
#include "model/clock.hpp"
#include "model/errors.hpp"
#include "problem/criteria/energy.hpp"
#include "problem/criteria/integral.hpp"

namespace motopt::problem {
namespace {

/// The Hessian's index map: entry e of the lower triangle (row ≥ col), row-major, at (r, c).
template <class F>
void for_each_hessian_entry(int n, F&& f) {
  int e = 0;
  for (int r = 0; r < n; ++r)
    for (int c = 0; c <= r; ++c) f(e++, r, c);
}

constexpr double kInf = std::numeric_limits<double>::infinity();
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

MotionProblem::Scratch::Scratch(int nq)
    : cq(Eigen::VectorXd::Zero(nq)), cqd(Eigen::VectorXd::Zero(nq)), cqdd(Eigen::VectorXd::Zero(nq)),
      cq2(Eigen::VectorXd::Zero(nq)), cqd2(Eigen::VectorXd::Zero(nq)), cqdd2(Eigen::VectorXd::Zero(nq)),
      rows(nq),
      g(Eigen::VectorXd::Zero(3 * nq)),
      g0(Eigen::VectorXd::Zero(3 * nq)),
      g1(Eigen::VectorXd::Zero(3 * nq)),
      J(Eigen::MatrixXd::Zero(nq + 6, 3 * nq)),
      JtD(Eigen::MatrixXd::Zero(3 * nq, nq + 6)),
      Hv(Eigen::MatrixXd::Zero(nq, nq)),
      Hvjp(Eigen::MatrixXd::Zero(3 * nq, nq)),
      g_tf(Eigen::VectorXd::Zero(3 * nq)),
      v_qd(Eigen::VectorXd::Zero(nq)),
      v_qdd(Eigen::VectorXd::Zero(nq)),
      second_order(nq),
      moves(nq, 0) {
  dw.y.setZero(nq), dw.d2u.setZero(nq);
  dw.z.setZero(), dw.d2W.setZero();
  directions.reserve(nq);
}

namespace {
std::vector<int> iota(int n) {
  std::vector<int> v(n);
  std::iota(v.begin(), v.end(), 0);
  return v;
}
}  // namespace

MotionProblem::MotionProblem(const Case& c, const Model& model)
    : c_(c), model_(model), spline_(c.npj),
      friction_(dynamics::JointFriction::from_model(model, c.cr, c.ud_scale, c.uv_scale)),
      weight_(model.total_mass() * dynamics::kGravity), all_joints_(iota(model.nq)),
      ctx_{c_, model_, friction_, weight_, all_joints_} {
  if (model.root_link != c.support_link)
    throw InputError(c.file, 0, "", "the model must be rooted at the support link '" + c.support_link + "'");
  const int nq = model.nq;
  if (c.uv) friction_.uv.setConstant(nq, *c.uv * c.uv_scale);
  if (!c.criterion) throw std::logic_error("MotionProblem: a case without a criterion");

  ranges_.lo = Eigen::VectorXd::Constant(nq, -kInf);
  ranges_.hi = Eigen::VectorXd::Constant(nq, kInf);
  ranges_.fixed = Eigen::VectorXd::Constant(nq, std::numeric_limits<double>::quiet_NaN());
  ranges_.hull.assign(nq, 0);
  for (const Case::UsedFamily& f : c.constraints) {
    families_.push_back(f.spec->bind(ctx_));
    family_entry_.push_back(f.registry_index);
    families_.back()->restrict_joints(ranges_);
  }
  for (const auto& [name, deg] : c.initial_deg) joint_index(ctx_, name, "motion.initial_deg." + name);
  energy_ = EnergySpec::bind_if_available(ctx_);

  n_ = nq * spline_.num_params() + (c.tf_free ? 1 : 0);
  P_.resize(spline_.num_params(), nq);
  // Per-thread workspace, sized once here: lagrangian_hessian runs its instants on threads_ threads.
  threads_ = std::max(1, c.solver.threads);
  scratch_.assign(threads_, Scratch(nq));
  hess_states_.assign(threads_, InstantState(model_));
  hess_sA_.resize(3 * nq, nq * 4);
  integral_grad_.resize(n_);
  build_instants();
  criterion_ = c.criterion->bind(ctx_, [this](double s) { return instant_at(s); });
  build_rows();
}

int MotionProblem::instant_at(double s) const {
  for (size_t i = 0; i < instants_.size(); ++i)
    if (std::abs(instants_[i].s - s) <= kSameInstant) return static_cast<int>(i);
  throw std::logic_error("MotionProblem: no instant at s = " + std::to_string(s));
}

const char* MotionProblem::row_family(int row) const {
  return constraint_registry()[family_entry_[rows_[row].family]].name;
}

bool MotionProblem::at_end(int instant) const {
  return instants_[instant].s < kSameInstant || instants_[instant].s > 1.0 - kSameInstant;
}

void MotionProblem::build_instants() {
  // Constraint instants k/N, integration points m/M, and the instants of point rows and the criterion.
  const int N = c_.constraint_instants - 1, M = c_.integration_points - 1;
  std::vector<double> s;
  for (int k = 0; k <= N; ++k) s.push_back(static_cast<double>(k) / N);
  for (int m = 0; m <= M; ++m) s.push_back(static_cast<double>(m) / M);
  for (const auto& f : families_) f->point_instants(s);
  c_.criterion->point_instants(s);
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

void MotionProblem::build_rows() {
  // Family after family: its path rows at every constraint instant, then its point rows.
  rows_.clear();
  const InstantOf instant_of = [this](double s) { return instant_at(s); };
  for (size_t f = 0; f < families_.size(); ++f) {
    const size_t first = rows_.size();
    for (int inst : constraint_instant_) families_[f]->path_rows(inst, at_end(inst), rows_);
    families_[f]->point_rows(instant_of, rows_);
    families_[f]->integral_rows(rows_);
    families_[f]->parameter_rows(ParameterLayout{spline_, spline_.num_params(), c_.tf_free ? n_ - 1 : -1, c_.tf}, rows_);
    for (size_t r = first; r < rows_.size(); ++r) rows_[r].family = static_cast<int>(f);
  }
  for (Row& r : rows_) {
    if (r.instant2 < 0) continue;
    r.live2.clear();
    for (const int i : {r.instant, r.instant2})
      for (int l = 0; l < instants_[i].w.count; ++l) r.live2.push_back(instants_[i].w.index[l]);
    std::sort(r.live2.begin(), r.live2.end());
    r.live2.erase(std::unique(r.live2.begin(), r.live2.end()), r.live2.end());
  }
  rows_at_instant_.assign(instants_.size(), {});
  for (size_t r = 0; r < rows_.size(); ++r) {
    if (rows_[r].integral) {  // at every instant where its term has a share
      rows_[r].joints = all_joints_;
      const Criterion& term = *integral_term(rows_[r]);
      for (size_t i = 0; i < instants_.size(); ++i)
        if (term.has_share(info(static_cast<int>(i)))) rows_at_instant_[i].push_back(static_cast<int>(r));
      continue;
    }
    if (rows_[r].on_parameters()) continue;  // at no instant
    rows_at_instant_[rows_[r].instant].push_back(static_cast<int>(r));
    if (rows_[r].instant2 >= 0) rows_at_instant_[rows_[r].instant2].push_back(static_cast<int>(r));
  }
  nnz_ = 0;
  for (Row& r : rows_) {
    r.jac_begin = nnz_;
    if (r.on_parameters()) {
      nnz_ += static_cast<int>(r.x_terms.size());
      continue;
    }
    const int live = r.integral        ? spline_.num_params()
                     : r.instant2 < 0 ? instants_[r.instant].w.count
                                      : static_cast<int>(r.live2.size());
    nnz_ += static_cast<int>(r.joints.size()) * live + (r.tf_dependent && c_.tf_free ? 1 : 0);
  }
}

void MotionProblem::variable_bounds(double* x_l, double* x_u) const {
  const int np = spline_.num_params();
  for (int j = 0; j < model_.nq; ++j) {
    const double lo = finite_or(ranges_.lo[j], -kIpoptInf);
    const double hi = finite_or(ranges_.hi[j], kIpoptInf);
    // Interior coefficients are not joint values; a generous box keeps them sane.
    const double span = (std::isfinite(lo) && std::isfinite(hi) && lo > -kIpoptInf && hi < kIpoptInf) ? hi - lo : 0.0;
    for (int l = 0; l < np; ++l) {
      double& L = x_l[j * np + l];
      double& U = x_u[j * np + l];
      if (std::isfinite(ranges_.fixed[j])) {
        L = U = ranges_.fixed[j];  // eq. (19): all coefficients equal ⇒ q_j(t) ≡ q_j0
      } else if (l == 0 || l == np - 1 || span == 0.0 || ranges_.hull[j]) {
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
    if (std::isfinite(ranges_.fixed[j])) v = ranges_.fixed[j];
    else v = std::clamp(v, ranges_.lo[j], ranges_.hi[j]);
    for (int l = 0; l < np; ++l) x[j * np + l] = v;
  }
  if (c_.tf_free) x[n_ - 1] = c_.tf;
}

int MotionProblem::fit_to_joint_ranges(double* x) const {
  const int np = spline_.num_params();
  // Ipopt relaxes every bound by 1e-8 · max(1, |bound|) (its bound_relax_factor), so an optimum
  // at an active bound may lie that far outside it: such a joint is inside.
  const auto slack = [](double bound) { return 1e-8 * std::max(1.0, std::abs(bound)); };
  int moved = 0;
  for (int j = 0; j < model_.nq; ++j) {
    double* p = x + j * np;
    const double lo = ranges_.lo[j], hi = ranges_.hi[j], fixed = ranges_.fixed[j];
    const auto out = [&](double v) { return v < lo - slack(lo) || v > hi + slack(hi); };
    const bool outside = std::isfinite(fixed)
                             ? std::any_of(p, p + np, [&](double v) { return std::abs(v - fixed) > slack(fixed); })
                             : out(p[0]) || out(p[np - 1]);
    if (!outside) continue;
    ++moved;
    for (int l = 0; l < np; ++l) p[l] = std::isfinite(fixed) ? fixed : std::clamp(p[l], lo, hi);
  }
  if (c_.tf_free) x[n_ - 1] = std::clamp(x[n_ - 1], c_.tf_min, c_.tf_max);
  return moved;
}

void MotionProblem::jacobian_structure(int* rows, int* cols) const {
  const int np = spline_.num_params();
  for (size_t i = 0; i < rows_.size(); ++i) {
    const Row& r = rows_[i];
    int e = r.jac_begin;
    if (r.on_parameters()) {
      for (const auto& [col, coefficient] : r.x_terms) rows[e] = static_cast<int>(i), cols[e++] = col;
      continue;
    }
    if (r.integral) {  // every parameter
      for (int j : r.joints)
        for (int l = 0; l < np; ++l) rows[e] = static_cast<int>(i), cols[e++] = j * np + l;
      if (r.tf_dependent && c_.tf_free) rows[e] = static_cast<int>(i), cols[e++] = n_ - 1;
      continue;
    }
    const auto& w = instants_[r.instant].w;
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
#pragma omp parallel for num_threads(threads_) schedule(static) if (threads_ > 1)
  for (int i = 0; i < count; ++i) {
    set_state(instants_[i], P_, tf_now);
    compute(instants_[i], derivatives);
  }
  values_valid_ = true;
  derivatives_valid_ = derivatives;
}

double MotionProblem::energy(const double* x) {
  if (!energy_) return std::numeric_limits<double>::quiet_NaN();
  ensure(x, false);
  Stopwatch sw(eval_seconds_);
  return energy_->value(instants_, quad_weight_, tf(x));
}

double MotionProblem::objective(const double* x) {
  ensure(x, false);
  Stopwatch sw(eval_seconds_);
  const double tf_now = tf(x);
  double f = criterion_->value(instants_, quad_weight_, tf_now);
  if (const double t = criterion_->tf_term(tf_now); t != 0.0) f += t;
  return f;
}

void MotionProblem::objective_gradient(const double* x, double* grad) {
  ensure(x, true);
  Stopwatch sw(eval_seconds_);
  std::fill(grad, grad + n_, 0.0);
  const double tf_now = tf(x);
  for (size_t i = 0; i < instants_.size(); ++i)  // the criterion's share of each instant
    if (criterion_->has_share(info(static_cast<int>(i))))
      add_instant_lagrangian_gradient(static_cast<int>(i), instants_[i], tf_now, 1.0, nullptr, scratch_[0], grad);
  if (c_.tf_free)
    if (const double d = criterion_->tf_term_derivative(tf_now); d != 0.0) grad[n_ - 1] += d;
}

void MotionProblem::row_gradient(const Row& r, InstantState& st, Scratch& s, double* cq, double* cqd,
                                 double* cqdd) const {
  const int n = static_cast<int>(r.joints.size());
  std::fill(cq, cq + n, 0.0), std::fill(cqd, cqd + n, 0.0), std::fill(cqdd, cqdd + n, 0.0);
  families_[r.family]->gradient(r, st, s.rows, cq, cqd, cqdd);
}

void MotionProblem::constraints(const double* x, double* g) {
  ensure(x, false);
  Stopwatch sw(eval_seconds_);
  for (size_t i = 0; i < rows_.size(); ++i) {
    const Row& r = rows_[i];
    if (r.on_parameters()) {
      g[i] = 0.0;
      for (const auto& [col, coefficient] : r.x_terms) g[i] += coefficient * x[col];
      continue;
    }
    if (r.integral) {
      const Criterion& term = *integral_term(r);
      g[i] = term.value(instants_, quad_weight_, tf(x)) + term.tf_term(tf(x));
      continue;
    }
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
    if (r.on_parameters()) {
      int e = r.jac_begin;
      for (const auto& [col, coefficient] : r.x_terms) values[e++] = coefficient;
      continue;
    }
    if (r.integral) {
      integral_row_gradient(r, tf_now, s, values + r.jac_begin);
      continue;
    }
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

const Criterion* MotionProblem::integral_term(const Row& r) const { return families_[r.family]->integral_term(r); }

void MotionProblem::integral_row_gradient(const Row& r, double tf_now, Scratch& s, double* values) {
  const int np = spline_.num_params();
  const Criterion& term = *integral_term(r);
  Eigen::VectorXd& grad = integral_grad_;  // ∂row/∂x, n entries
  grad.setZero(n_);
  for (size_t i = 0; i < instants_.size(); ++i) {
    const InstantInfo at = info(static_cast<int>(i));
    if (!term.has_share(at)) continue;
    const InstantState& st = instants_[i];
    s.g.setZero();
    term.add_share_gradient(at, st, tf_now, 1.0, s.rows, s.g.data());
    add_state_gradient_to_x(st, tf_now, s.g, grad.data());
    if (c_.tf_free) grad[n_ - 1] += term.share_tf_partial(at, st, tf_now, 1.0);
  }
  if (c_.tf_free) grad[n_ - 1] += term.tf_term_derivative(tf_now);
  int e = 0;
  for (int j : r.joints)
    for (int l = 0; l < np; ++l) values[e++] = grad[j * np + l];
  if (r.tf_dependent && c_.tf_free) values[e++] = grad[n_ - 1];
}

void MotionProblem::instant_state_gradient(int i, InstantState& st, double tf_now, double sigma,
                                           const double* lambda, Scratch& s, double* out, double* tf_linear) const {
  const int nq = model_.nq;
  Eigen::Map<Eigen::VectorXd> g(out, 3 * nq);
  g.setZero();
  if (tf_linear) Eigen::Map<Eigen::VectorXd>(tf_linear, 3 * nq).setZero();
  if (sigma != 0.0 && criterion_->has_share(info(i))) {
    if (tf_linear && criterion_->shares_linear_in_tf()) {
      criterion_->add_share_gradient(info(i), st, tf_now, sigma, s.rows, tf_linear);
      g = Eigen::Map<const Eigen::VectorXd>(tf_linear, 3 * nq);
    } else {
      criterion_->add_share_gradient(info(i), st, tf_now, sigma, s.rows, out);
    }
  }
  if (!lambda) return;  // the objective alone
  for_each_row_at(i, lambda, [&](const Row& row, double l) {
    if (!row.integral) return add_row_state_gradient(row, st, l, s, out);
    const Criterion& term = *integral_term(row);
    term.add_share_gradient(info(i), st, tf_now, l, s.rows, out);
    if (tf_linear && term.shares_linear_in_tf()) term.add_share_gradient(info(i), st, tf_now, l, s.rows, tf_linear);
  });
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

void MotionProblem::add_state_gradient_to_x(const InstantState& st, double tf_now, const Eigen::VectorXd& g,
                                            double* out) const {
  const int np = spline_.num_params(), nq = model_.nq;
  // q = Σ w_l p_l, q̇ = Σ w'_l p_l / tf, q̈ = Σ w''_l p_l / tf² (eq. 10).
  for (int j = 0; j < nq; ++j)
    for (int l = 0; l < st.w.count; ++l)
      out[j * np + st.w.index[l]] +=
          g[j] * st.w.w[l] + g[nq + j] * st.w.dw[l] / tf_now + g[2 * nq + j] * st.w.ddw[l] / (tf_now * tf_now);
  // ∂q̇/∂tf = −q̇/tf, ∂q̈/∂tf = −2 q̈/tf.
  if (c_.tf_free) out[n_ - 1] -= (g.segment(nq, nq).dot(st.qd) + 2.0 * g.segment(2 * nq, nq).dot(st.qdd)) / tf_now;
}

void MotionProblem::add_instant_lagrangian_gradient(int i, InstantState& st, double tf_now, double sigma,
                                                    const double* lambda, Scratch& s, double* out) const {
  Eigen::VectorXd& g = s.g;  // ∂ℓ_i/∂(q, q̇, q̈)
  instant_state_gradient(i, st, tf_now, sigma, lambda, s, g.data());
  add_state_gradient_to_x(st, tf_now, g, out);
  if (c_.tf_free) {
    // The explicit ∂/∂tf of the shares (the criterion's factor tf).
    if (sigma != 0.0 && criterion_->has_share(info(i))) out[n_ - 1] += criterion_->share_tf_partial(info(i), st, tf_now, sigma);
    if (lambda)
      for_each_row_at(i, lambda, [&](const Row& row, double l) {
        if (row.integral) out[n_ - 1] += integral_term(row)->share_tf_partial(info(i), st, tf_now, l);
      });
  }
}

void MotionProblem::instant_dynamics_weights(int i, const InstantState& st, double tf_now, double sigma,
                                             const double* lambda, DynamicsWeights& out) const {
  const int nq = model_.nq;
  out.y.setZero(nq), out.d2u.setZero(nq);
  out.z.setZero(), out.d2W.setZero();
  out.u_qd = 0.0;
  if (sigma != 0.0 && criterion_->has_share(info(i)) && criterion_->curvature() == Curvature::kDynamics)
    criterion_->add_dynamics_weights(info(i), st, tf_now, sigma, out);
  if (!lambda) return;
  for_each_row_at(i, lambda, [&](const Row& row, double l) {
    if (row.integral) {
      const Criterion& term = *integral_term(row);
      if (term.curvature() == Curvature::kDynamics) term.add_dynamics_weights(info(i), st, tf_now, l, out);
      return;
    }
    const ConstraintFamily& f = *families_[row.family];
    if (f.curvature() == Curvature::kDynamics) f.add_dynamics_weights(row, st, l, out);
  });
}

void MotionProblem::kinematic_state_gradient(int i, InstantState& st, double tf_now, double sigma,
                                             const double* lambda, Scratch& s, double* out) const {
  Eigen::Map<Eigen::VectorXd>(out, 3 * model_.nq).setZero();
  if (sigma != 0.0 && criterion_->has_share(info(i)) && criterion_->curvature() == Curvature::kState)
    criterion_->add_share_gradient(info(i), st, tf_now, sigma, s.rows, out);
  if (!lambda) return;
  for_each_row_at(i, lambda, [&](const Row& row, double l) {
    if (row.integral) {
      const Criterion& term = *integral_term(row);
      if (term.curvature() == Curvature::kState) term.add_share_gradient(info(i), st, tf_now, l, s.rows, out);
      return;
    }
    const ConstraintFamily& f = *families_[row.family];
    if (f.curvature() == Curvature::kState && !f.has_q_hessian(row)) add_row_state_gradient(row, st, l, s, out);
  });
}

void MotionProblem::add_kinematic_q_hessian(int i, InstantState& st, const double* lambda, Scratch& s,
                                            Eigen::Ref<Eigen::MatrixXd> H_qq) const {
  if (!lambda) return;
  for_each_row_at(i, lambda, [&](const Row& row, double l) {
    if (row.integral) return;
    const ConstraintFamily& f = *families_[row.family];
    if (f.curvature() == Curvature::kState && f.has_q_hessian(row)) f.add_q_hessian(row, st, s.rows, l, H_qq);
  });
}

int MotionProblem::kinematic_directions(int i, double sigma, const double* lambda, Scratch& s) const {
  const int nq = model_.nq;
  bool all = sigma != 0.0 && criterion_->has_share(info(i)) && criterion_->curvature() == Curvature::kState;
  std::fill(s.moves.begin(), s.moves.end(), 0);
  if (lambda && !all)
    for_each_row_at(i, lambda, [&](const Row& row, double) {
      if (row.integral) {
        all = all || integral_term(row)->curvature() == Curvature::kState;
        return;
      }
      const ConstraintFamily& f = *families_[row.family];
      if (f.curvature() == Curvature::kState && !f.has_q_hessian(row))
        for (int j : row.joints) s.moves[j] = 1;  // a row moves only with the joints of its gradient
    });
  s.directions.clear();
  for (int j = 0; j < nq; ++j)
    if (all || s.moves[j]) s.directions.push_back(j);
  return static_cast<int>(s.directions.size());
}

void MotionProblem::lagrangian_hessian(const double* x, double sigma, const double* lambda, double* values,
                                       dynamics::FrictionCurvature friction_curvature) {
  const int count = static_cast<int>(instants_.size()), np = spline_.num_params(), nq = model_.nq;
  const int threads = threads_;  // hess_states_ and scratch_ hold one element per thread
  ensure(x, true);
  Stopwatch sw(eval_seconds_), sw_hessian(hess_seconds_);
  ++hess_count_;
  const double tf0 = tf(x);
  const bool tf_free = c_.tf_free;
  // h = √ε·max(1, |v|): forward-difference error O(h·|∇³L|).
  constexpr double kRelStep = 1.4901161193847656e-08;

  // Spline parameters (eq. 10): instant i's state is linear in its live parameters, so
  //   ∂²L/∂p² = Σ_i A_iᵀ (∂²ℓ_i/∂s²) A_i,   s = (q, q̇, q̈) at instant i,
  // with A_i the 3nq × (live parameters) weights. Every row and the criterion depend on the state
  // through u, the base wrench W and q̇ itself, at most quadratically with diagonal curvature
  // (kDynamics: instant_dynamics_weights), or are kinematic (kState), or linear. So with
  // J = ∂(u, W)/∂s and y = ∂ℓ/∂u, z = ∂ℓ/∂W:
  //   ∂²ℓ/∂s² = Jᵀ diag(∂²ℓ/∂u², ∂²ℓ/∂W²) J (symmetric: its lower triangle, one product)
  //             + ∂²(yᵀu + zᵀW)/∂s∂q in the q columns (y, z fixed: rnea_vjp_q_jacobian)
  //             + the u·q̇ of eq. 20's cross terms + ∂²(yᵀu + zᵀW)/∂q̇² (velocity_hessian)
  //             + the kState rows' q–q curvature: in closed form for points, the centre of mass
  //               and orientations (ConstraintFamily::add_q_hessian), otherwise (and for a kState
  //               criterion) by forward differences of their gradient along the joints they depend
  //               on (kinematics only);
  // the q columns' (q̇, q̈) rows give the q̇ and q̈ columns' q rows by symmetry (u and W are linear in q̈).
  // Each instant's ∂²ℓ_i/∂s² is computed by one thread into its own matrix, and the sum over the
  // instants is taken in instant order afterwards: the Hessian is bitwise the same whatever the
  // number of threads (the study runner relies on this).
  // The tf column in closed form: with ∂s/∂tf = v = (0, −q̇/tf, −2q̈/tf) and the shares that are tf
  // times a function of the state (gradient g¹_i),
  //   ∂²L/∂p∂tf = Σ_i A_iᵀ (Hs_i v + g¹_i/tf) + (∂A_i/∂tf)ᵀ g_i,
  //   ∂²L/∂tf²  = Σ_i v·(Hs_i v + 2 g¹_i/tf) + g_i·∂v/∂tf,   ∂v/∂tf = (0, 2q̇/tf², 6q̈/tf²),
  // plus the criterion's and integral rows' C_tf curvature.
  hess_state_.resize(count);
  if (tf_free) {
    hess_tf_ds_.resize(3 * nq, count), hess_tf_g_.resize(3 * nq, count);
    hess_tf_tt_.resize(count);
  }
#pragma omp parallel for num_threads(threads) schedule(dynamic) if (threads > 1)
  for (int i = 0; i < count; ++i) {
    const int t = threads > 1 ? omp_get_thread_num() : 0;
    InstantState& st = hess_states_[t];
    Scratch& s = scratch_[t];
    Eigen::VectorXd &g0 = s.g0, &g1 = s.g1;
    Eigen::MatrixXd &J = s.J, &JtD = s.JtD, &Hv = s.Hv;
    DynamicsWeights& dw = s.dw;
    Eigen::MatrixXd& Hs = hess_state_[i];
    Hs.resize(3 * nq, 3 * nq);
    InstantState& base = instants_[i];
    const dynamics::Data& dd = base.data;
    instant_dynamics_weights(i, base, tf0, sigma, lambda, dw);
    J.topLeftCorner(nq, nq) = dd.dtau_dq, J.block(0, nq, nq, nq) = dd.dtau_dqd, J.topRightCorner(nq, nq) = dd.dtau_dqdd;
    J.bottomLeftCorner(6, nq) = dd.dwrench_dq, J.block(nq, nq, 6, nq) = dd.dwrench_dqd;
    J.bottomRightCorner(6, nq) = dd.dwrench_dqdd;
    // The rows of J with curvature: u always, W only when some ∂²ℓ/∂W² is nonzero.
    const int curved = (dw.d2W.array() != 0.0).any() ? nq + 6 : nq;
    JtD.leftCols(nq).noalias() = J.topRows(nq).transpose() * dw.d2u.asDiagonal();
    if (curved > nq) JtD.rightCols(6).noalias() = J.bottomRows(6).transpose() * dw.d2W.asDiagonal();
    Hs.triangularView<Eigen::Lower>() = JtD.leftCols(curved) * J.topRows(curved);
    for (int c = 1; c < 3 * nq; ++c) Hs.col(c).head(c) = Hs.row(c).head(c).transpose();

    // The q columns: through u and W in closed form.
    auto Hq = Hs.leftCols(nq);
    dynamics::rnea_vjp_q_jacobian(model_, dd, dw.y, dw.z, s.second_order, s.Hvjp);
    Hq += s.Hvjp;
    if (dw.u_qd != 0.0) Hq.middleRows(nq, nq) += dw.u_qd * dd.dtau_dq;  // ∂²(u_qd u·q̇)/∂q̇∂q
    // The kState rows with a closed-form curvature (points, the centre of mass, orientations).
    add_kinematic_q_hessian(i, base, lambda, s, Hs.topLeftCorner(nq, nq));
    // The kState terms: forward differences of their gradient along each joint they depend on, each
    // moved state from the previous one by forward_kinematics_update (q_prev back, q_d moved).
    if (kinematic_directions(i, sigma, lambda, s) > 0) {
      kinematic_state_gradient(i, base, tf0, sigma, lambda, s, g0.data());
      st.s = base.s;
      st.w = base.w;
      st.q = base.q, st.qd = base.qd, st.qdd = base.qdd;
      int prev = -1;
      for (int d : s.directions) {
        const double h = kRelStep * std::max(1.0, std::abs(base.q[d]));
        st.q[d] = base.q[d] + h;
        if (prev < 0) {
          dynamics::forward_kinematics(model_, st.data, st.q, st.qd);
        } else {
          st.q[prev] = base.q[prev];
          const int changed[2] = {prev, d};
          dynamics::forward_kinematics_update(model_, st.data, st.q, st.qd, changed);
        }
        kinematic_state_gradient(i, st, tf0, sigma, lambda, s, g1.data());
        Hq.col(d) += (g1 - g0) / h;
        prev = d;
      }
    }
    Hs.block(0, nq, nq, 2 * nq) = Hs.block(nq, 0, 2 * nq, nq).transpose();
    // The (q̇, q̈) block beyond Jᵀ D J.
    auto V = Hs.bottomRightCorner(2 * nq, 2 * nq);
    if (dw.u_qd != 0.0) {  // ∂²ℓ/∂u_j∂q̇_j = u_qd (the mechanical power u·q̇ of eq. 20)
      V.topLeftCorner(nq, nq) += dw.u_qd * (dd.dtau_dqd + dd.dtau_dqd.transpose());
      V.bottomLeftCorner(nq, nq) += dw.u_qd * dd.dtau_dqdd;  // symmetric
      V.topRightCorner(nq, nq) += dw.u_qd * dd.dtau_dqdd;
    }
    dynamics::velocity_hessian(model_, base.data, friction_, base.qd, dw.y, dw.z, Hv, friction_curvature);
    V.topLeftCorner(nq, nq) += Hv;
    for (int r = 0; r < nq; ++r)  // symmetrize the q–q block (its differenced part)
      for (int c = 0; c < r; ++c) Hs(r, c) = Hs(c, r) = 0.5 * (Hs(r, c) + Hs(c, r));

    if (tf_free) {
      auto g = hess_tf_g_.col(i);
      auto ds = hess_tf_ds_.col(i);
      instant_state_gradient(i, base, tf0, sigma, lambda, s, g.data(), s.g_tf.data());
      // v = ∂s/∂tf: its q̇ and q̈ parts (its q part is 0).
      s.v_qd = -base.qd / tf0, s.v_qdd = -2.0 * base.qdd / tf0;
      // Hs v + g¹/tf.
      ds.noalias() = Hs.middleCols(nq, nq) * s.v_qd + Hs.rightCols(nq) * s.v_qdd;
      ds += s.g_tf / tf0;
      const double v_ds = ds.segment(nq, nq).dot(s.v_qd) + ds.tail(nq).dot(s.v_qdd);
      const double v_g1 = s.g_tf.segment(nq, nq).dot(s.v_qd) + s.g_tf.tail(nq).dot(s.v_qdd);
      const double g_dv = g.segment(nq, nq).dot(2.0 * base.qd) / (tf0 * tf0) +
                          g.tail(nq).dot(6.0 * base.qdd) / (tf0 * tf0);
      hess_tf_tt_[i] = v_ds + v_g1 / tf0 + g_dv;
    }
  }
  Eigen::MatrixXd& H = hess_;
  H.setZero(n_, n_);
  Eigen::MatrixXd& HsA = hess_sA_;
  Eigen::VectorXd& col_tf = hess_tf_col_;
  if (tf_free) col_tf.setZero(n_);
  for (int i = 0; i < count; ++i) {
    const InstantState& base = instants_[i];
    const Eigen::MatrixXd& Hs = hess_state_[i];
    // H_p += Aᵀ Hs A over the live parameters (column (j, l) of A: w_l at q_j, w'_l/tf at q̇_j,
    // w''_l/tf² at q̈_j), in the lower block triangle only (rows of joints k ≥ j): H is symmetric.
    const int live = base.w.count;
    double a[3][4];
    for (int l = 0; l < live; ++l)
      a[0][l] = base.w.w[l], a[1][l] = base.w.dw[l] / tf0, a[2][l] = base.w.ddw[l] / (tf0 * tf0);
    for (int j = 0; j < nq; ++j)
      for (int l = 0; l < live; ++l)
        for (int c = 0; c < 3; ++c)
          HsA.col(j * live + l).segment(c * nq + j, nq - j) =
              a[0][l] * Hs.col(j).segment(c * nq + j, nq - j) + a[1][l] * Hs.col(nq + j).segment(c * nq + j, nq - j) +
              a[2][l] * Hs.col(2 * nq + j).segment(c * nq + j, nq - j);
    for (int j = 0; j < nq; ++j)
      for (int l = 0; l < live; ++l) {
        const int col = j * np + base.w.index[l];
        for (int k = j; k < nq; ++k)
          for (int m = 0; m < live; ++m)
            H(k * np + base.w.index[m], col) += a[0][m] * HsA(k, j * live + l) + a[1][m] * HsA(nq + k, j * live + l) +
                                                a[2][m] * HsA(2 * nq + k, j * live + l);
      }
    if (tf_free) {
      const auto ds = hess_tf_ds_.col(i), g = hess_tf_g_.col(i);
      // A_iᵀ ds + (∂A_i/∂tf)ᵀ g, ∂A/∂tf: −w'_l/tf² at q̇_j, −2 w''_l/tf³ at q̈_j.
      for (int j = 0; j < nq; ++j)
        for (int l = 0; l < live; ++l)
          col_tf[j * np + base.w.index[l]] += a[0][l] * ds[j] + a[1][l] * (ds[nq + j] - g[nq + j] / tf0) +
                                              a[2][l] * (ds[2 * nq + j] - 2.0 * g[2 * nq + j] / tf0);
      col_tf[n_ - 1] += hess_tf_tt_[i];
    }
  }
  if (tf_free) {
    col_tf[n_ - 1] += sigma * criterion_->tf_term_curvature(tf0);
    for (size_t r = 0; r < rows_.size(); ++r)
      if (rows_[r].integral && lambda[r] != 0.0) col_tf[n_ - 1] += lambda[r] * integral_term(rows_[r])->tf_term_curvature(tf0);
  }
  // The lower triangle: blocks of joints k > j as accumulated, the diagonal blocks (k = j)
  // symmetrized, the tf row from its column.
  for_each_hessian_entry(n_, [&](int e, int r, int c) {
    if (tf_free && r == n_ - 1) values[e] = col_tf[c];
    else if (r / np == c / np) values[e] = 0.5 * (H(r, c) + H(c, r));
    else values[e] = H(r, c);
  });
}

void MotionProblem::hessian_structure(int* rows, int* cols) const {
  for_each_hessian_entry(n_, [&](int e, int r, int c) { rows[e] = r, cols[e] = c; });
}

Violations MotionProblem::violations(const double* x, double rate) {
  const size_t count = families_.size();
  std::vector<double> at_instants(count, 0.0), dense(count, 0.0);
  std::vector<char> present(count, 0);
  auto violation = [](double value, double lo, double hi) { return std::max({0.0, value - hi, lo - value}); };
  std::vector<double> g(rows_.size());
  constraints(x, g.data());
  for (size_t i = 0; i < rows_.size(); ++i) {
    const int f = rows_[i].family;
    present[f] = 1;
    const double v = violation(g[i], rows_[i].lo, rows_[i].hi);
    at_instants[f] = std::max(at_instants[f], rows_[i].per_tf ? v / tf(x) : v);
    dense[f] = std::max(dense[f], at_instants[f]);  // point rows: the instant value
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
  const int template_instant = std::min<int>(1, static_cast<int>(instants_.size()) - 1);
  for (size_t f = 0; f < count; ++f) {
    const size_t first = rows.size();
    families_[f]->check_rows(template_instant, at_end(template_instant), rows);
    for (size_t r = first; r < rows.size(); ++r) rows[r].family = static_cast<int>(f);
  }
  for (int i = 0; i < samples; ++i) {
    st.s = static_cast<double>(i) / (samples - 1);
    st.w = spline_.weights(st.s);
    set_state(st, P, tf_now);
    compute(st, false);
    for (const Row& r : rows) {
      present[r.family] = 1;
      dense[r.family] = std::max(dense[r.family], violation(row_value(r, st), r.lo, r.hi));
    }
  }
  Violations v;
  for (size_t f = 0; f < count; ++f)
    if (present[f]) v.push_back({constraint_registry()[family_entry_[f]].name, at_instants[f], dense[f]});
  return v;
}

std::vector<TrajectorySample> MotionProblem::sample(const double* x, double rate) const {
  const auto* energy = dynamic_cast<const IntegralCriterion*>(energy_.get());
  const auto power_of = [energy](const InstantState& st) {
    return energy ? energy->integrand(st) : std::numeric_limits<double>::quiet_NaN();
  };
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
    TrajectorySample s{static_cast<double>(i) / rate, st.q, st.qd, st.qdd, st.data.tau, W, 0.0, 0.0, power_of(st)};
    s.cop_x = fz != 0.0 ? -(W[1] + c_.z_surf * W[3]) / fz : std::numeric_limits<double>::quiet_NaN();
    s.cop_y = fz != 0.0 ? (W[0] - c_.z_surf * W[4]) / fz : std::numeric_limits<double>::quiet_NaN();
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace motopt::problem
