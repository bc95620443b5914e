#include "solver/sensitivity.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <memory>
#include <set>

#include "model/errors.hpp"
#include "problem/instant.hpp"
#include "problem/motion_problem.hpp"

namespace motopt::solver {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool infinite(double bound) { return !(std::abs(bound) < problem::kIpoptInf); }

std::string number_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

/// What L needs of the case at one value of θ, evaluated at x*: the criterion, the rows, the bounds.
struct Point {
  double f = 0.0;
  std::vector<double> g, g_l, g_u, x_l, x_u;
};

Point evaluate(problem::MotionProblem& p, const std::vector<double>& x) {
  const int n = p.num_variables(), m = p.num_constraints();
  Point e;
  e.g.resize(m), e.g_l.resize(m), e.g_u.resize(m), e.x_l.resize(n), e.x_u.resize(n);
  e.f = p.objective(x.data());
  p.constraints(x.data(), e.g.data());
  p.constraint_bounds(e.g_l.data(), e.g_u.data());
  p.variable_bounds(e.x_l.data(), e.x_u.data());
  return e;
}

/// The NLP's shape: the perturbed case must have the optimum's variables, rows and Jacobian entries,
/// and the same bounds finite and the same variables fixed, for L at x* to mean anything.
struct Shape {
  int n = 0, m = 0, nnz = 0;
  std::vector<int> rows, cols;
  std::vector<char> bound_kind;  // per row, then per variable: finite lower (1), finite upper (2), fixed (4)
};

Shape shape_of(const problem::MotionProblem& p, const Point& e) {
  Shape s;
  s.n = p.num_variables(), s.m = p.num_constraints(), s.nnz = p.num_jacobian_nonzeros();
  s.rows.resize(s.nnz), s.cols.resize(s.nnz);
  p.jacobian_structure(s.rows.data(), s.cols.data());
  const auto kind = [](double lo, double hi) {
    return static_cast<char>((infinite(lo) ? 0 : 1) | (infinite(hi) ? 0 : 2) | (lo == hi ? 4 : 0));
  };
  for (int i = 0; i < s.m; ++i) s.bound_kind.push_back(kind(e.g_l[i], e.g_u[i]));
  for (int j = 0; j < s.n; ++j) s.bound_kind.push_back(kind(e.x_l[j], e.x_u[j]));
  return s;
}

/// How two shapes differ, "" when they do not.
std::string shape_difference(const Shape& a, const Shape& b) {
  if (a.n != b.n) return std::to_string(a.n) + " variables instead of " + std::to_string(b.n);
  if (a.m != b.m) return std::to_string(a.m) + " rows instead of " + std::to_string(b.m);
  if (a.nnz != b.nnz || a.rows != b.rows || a.cols != b.cols) return "another Jacobian structure";
  if (a.bound_kind != b.bound_kind) return "a bound that appears, disappears or fixes a variable";
  return "";
}

/// The case with θ = value, evaluated at x*; or why not.
struct Evaluated {
  std::optional<Point> point;
  std::string refused;    // the case's validation refuses the value (one-sided on the other side)
  std::string unusable;   // the case accepts it, but its NLP has another shape (no value)
};

Evaluated evaluate_at(const problem::Case& c, const Model& model, const std::string& field, double value,
                      const std::vector<double>& x, const Shape& base) {
  Evaluated out;
  toml::table doc = c.resolved;
  problem::set_path(doc, field, toml::value<double>(value), field);
  try {
    problem::Case pc = problem::parse_case(doc, c.file, c.base_dir);
    pc.solver.threads = c.solver.threads;  // as solved (the worker's request, --threads)
    // Only the robot's three keys reach the model (load_case_model): any other field reuses it.
    std::optional<Model> own;
    if (pc.urdf != c.urdf || pc.actuators != c.actuators || pc.support_link != c.support_link)
      own = load_case_model(pc);
    problem::MotionProblem p(pc, own ? *own : model);
    Point e = evaluate(p, x);
    out.unusable = shape_difference(shape_of(p, e), base);
    if (out.unusable.empty()) out.point = std::move(e);
  } catch (const InputError& e) {
    out.refused = e.key().empty() ? e.problem() : "key '" + e.key() + "': " + e.problem();
  }
  return out;
}

/// The Lagrangian's θ-dependent part as weights on a Point's entries (f weight 1).
struct LagrangianWeights {
  std::vector<double> g;                 // λ_i on g_i
  std::vector<double> g_l, g_u;          // −λ_i on the row's bound on its multiplier's side, 0 on the other
  std::vector<double> x_l, x_u;          // z_L,j on x_L,j, −z_U,j on x_U,j; a fixed variable: its net multiplier on x_L
};

/// Σ_k a_k L(θ_k) over the points, entry by entry (each entry's stencil before its multiplier,
/// so the large equal parts of f and of the active rows' g and b cancel first).
double stencil(const std::vector<const Point*>& pts, const std::vector<double>& a, const LagrangianWeights& w) {
  const auto diff = [&](auto&& entry) {
    double d = 0.0;
    for (size_t k = 0; k < pts.size(); ++k) d += a[k] * entry(*pts[k]);
    return d;
  };
  double total = diff([](const Point& p) { return p.f; });
  const auto add = [&](const std::vector<double>& weights, auto member) {
    for (size_t i = 0; i < weights.size(); ++i)
      if (weights[i] != 0.0) total += weights[i] * diff([&](const Point& p) { return (p.*member)[i]; });
  };
  add(w.g, &Point::g);
  add(w.g_l, &Point::g_l);
  add(w.g_u, &Point::g_u);
  add(w.x_l, &Point::x_l);
  add(w.x_u, &Point::x_u);
  return total;
}

/// The optimum's weakly active bounds (→ not regular) and undecided ones (noted), by family.
struct Activity {
  std::string weak, undecided;  // "" when none
};

Activity activity(const problem::MotionProblem& p, const Point& e, const SolveResult& r) {
  const double multiplier_scale = kWeakMultiplier * std::max(1.0, std::abs(r.objective));
  std::map<std::string, int> weak, undecided;
  const auto classify = [&](double slack, double multiplier, const std::string& family) {
    const double s = std::max(slack, 0.0) / kWeakSlack, l = std::abs(multiplier) / multiplier_scale;
    if (s <= 1.0 && l <= 1.0) ++weak[family];
    else if (s > 1.0 && l > 1.0 && s <= kUndecidedFactor && l <= kUndecidedFactor) ++undecided[family];
  };
  for (int i = 0; i < p.num_constraints(); ++i) {
    if (e.g_l[i] == e.g_u[i]) continue;  // an equality is always active; its multiplier has either sign
    double slack = std::numeric_limits<double>::infinity();
    if (!infinite(e.g_l[i])) slack = std::min(slack, e.g[i] - e.g_l[i]);
    if (!infinite(e.g_u[i])) slack = std::min(slack, e.g_u[i] - e.g[i]);
    if (std::isfinite(slack)) classify(slack, r.lambda[i], p.row_family(i));
  }
  const int n = p.num_variables();
  for (int j = 0; j < n; ++j) {
    if (e.x_l[j] == e.x_u[j]) continue;
    const std::string family = p.tf_free() && j == n - 1 ? "tf bound" : "spline parameter bound";
    if (!infinite(e.x_l[j])) classify(r.x[j] - e.x_l[j], r.z_L[j], family);
    if (!infinite(e.x_u[j])) classify(e.x_u[j] - r.x[j], r.z_U[j], family);
  }
  const auto text = [](const std::map<std::string, int>& by_family, const std::string& what) {
    int count = 0;
    std::string which;
    for (const auto& [family, k] : by_family) which += (which.empty() ? "" : ", ") + family + " " + std::to_string(k), count += k;
    if (count == 0) return std::string();
    return std::to_string(count) + " " + what + (count == 1 ? "" : "s") + " (" + which + ")";
  };
  const std::string weak_text = text(weak, "weakly active bound");
  std::string undecided_text = text(undecided, "bound");
  if (!undecided_text.empty()) undecided_text += " undecided at this solver.tol";
  return {weak_text, undecided_text};
}

std::string join(const std::string& a, const std::string& b) { return a.empty() ? b : b.empty() ? a : a + "; " + b; }

}  // namespace

std::optional<std::string> sensitivity_field_problem(const problem::Case& c, const std::string& field) {
  toml::table probe = c.resolved;
  try {
    problem::set_path(probe, field, toml::value<double>(0.0), "");  // checks the key's syntax
  } catch (const InputError& e) {
    const std::string what = e.what();
    return what.rfind(": ", 0) == 0 ? what.substr(2) : what;  // without the empty origin's ": "
  }
  const toml::node_view<const toml::node> n = c.resolved.at_path(field);
  if (!n) return "'" + field + "' is not a key of the resolved case";
  if (!n.is_floating_point()) return "'" + field + "' is not a floating-point number in the resolved case";
  return std::nullopt;
}

std::vector<Sensitivity> sensitivities(const problem::Case& c, const Model& model, const SolveResult& r,
                                       const std::vector<std::string>& fields) {
  std::vector<Sensitivity> out;
  std::set<std::string> seen;
  for (const std::string& f : fields)
    if (seen.insert(f).second) out.push_back(Sensitivity{f, kNaN, "", false, ""});
  if (out.empty()) return out;

  problem::MotionProblem base(c, model);
  const int n = base.num_variables(), m = base.num_constraints();
  if (static_cast<int>(r.x.size()) != n || static_cast<int>(r.z_L.size()) != n ||
      static_cast<int>(r.z_U.size()) != n || static_cast<int>(r.lambda.size()) != m) {
    for (Sensitivity& s : out) s.note = "the result has no optimum with multipliers of this case's size";
    return out;
  }
  const Point at_base = evaluate(base, r.x);
  const Shape shape = shape_of(base, at_base);

  // Regularity, the same for every field: Ipopt's own success, and no weakly active bound.
  const std::string status_note = r.status == "Solve_Succeeded" ? "" : "Ipopt ended with " + r.status;
  const Activity act = activity(base, at_base, r);
  const std::string regularity_note = join(status_note, act.weak);

  LagrangianWeights w;
  w.g = r.lambda;
  w.g_l.assign(m, 0.0), w.g_u.assign(m, 0.0), w.x_l.assign(n, 0.0), w.x_u.assign(n, 0.0);
  for (int i = 0; i < m; ++i) {
    // b_i: g_U when λ_i > 0 (the upper bound holds), g_L when λ_i < 0; an infinite bound adds nothing.
    if (r.lambda[i] > 0.0 && !infinite(at_base.g_u[i])) w.g_u[i] = -r.lambda[i];
    if (r.lambda[i] < 0.0 && !infinite(at_base.g_l[i])) w.g_l[i] = -r.lambda[i];
  }
  std::vector<double> net;  // ∇f + Jᵀλ = z_L − z_U, the multiplier of a fixed variable (x_L = x_U)
  for (int j = 0; j < n; ++j) {
    if (at_base.x_l[j] == at_base.x_u[j]) {
      // Ipopt removes fixed variables from its problem (fixed_variable_treatment make_parameter)
      // and returns no multiplier for them: the stationarity condition gives it.
      if (net.empty()) {
        net.assign(n, 0.0);
        std::vector<double> jac(base.num_jacobian_nonzeros());
        base.objective_gradient(r.x.data(), net.data());
        base.jacobian(r.x.data(), jac.data());
        for (size_t e = 0; e < jac.size(); ++e) net[shape.cols[e]] += jac[e] * r.lambda[shape.rows[e]];
      }
      w.x_l[j] = net[j];
      continue;
    }
    if (!infinite(at_base.x_l[j])) w.x_l[j] = r.z_L[j];
    if (!infinite(at_base.x_u[j])) w.x_u[j] = -r.z_U[j];
  }

  for (Sensitivity& s : out) {
    if (auto why = sensitivity_field_problem(c, s.field)) {
      s.note = *why;
      continue;
    }
    try {
      const double theta = *c.resolved.at_path(s.field).value<double>();
      // h = ε^(1/3) max(|θ|, 1): the step that balances the O(h²) truncation of a central
      // difference against its O(ε/h) rounding.
      const double h0 = std::cbrt(std::numeric_limits<double>::epsilon()) * std::max(std::abs(theta), 1.0);
      const double up = theta + h0, down = theta - h0;
      const Evaluated plus = evaluate_at(c, model, s.field, up, r.x, shape);
      const Evaluated minus = evaluate_at(c, model, s.field, down, r.x, shape);
      std::string side_note;
      if (plus.point && minus.point) {
        const double d = up - down;
        s.value = stencil({&*minus.point, &*plus.point}, {-1.0 / d, 1.0 / d}, w);
        s.method = kCentralDifference;
      } else if (!plus.unusable.empty() || !minus.unusable.empty()) {
        s.note = join("at " + s.field + " = " + number_text(plus.unusable.empty() ? down : up) + " the problem has " +
                          (plus.unusable.empty() ? minus.unusable : plus.unusable),
                      regularity_note);
        continue;
      } else if (!plus.refused.empty() && !minus.refused.empty()) {
        s.note = join("the case refuses both " + number_text(down) + " and " + number_text(up) + ": " + plus.refused,
                      regularity_note);
        continue;
      } else {
        // (−3 L(θ) + 4 L(θ + s) − L(θ + 2s)) / (2s), s = ±h on the side the case accepts.
        const bool forward = static_cast<bool>(plus.point);
        const double t1 = forward ? up : down, step = t1 - theta, t2 = theta + 2.0 * step;
        const Evaluated second = evaluate_at(c, model, s.field, t2, r.x, shape);
        // L(θ) rebuilt the same way as the others (a normalized vector read again may differ in
        // its last bit from the case as solved).
        const Evaluated zero = evaluate_at(c, model, s.field, theta, r.x, shape);
        if (!second.point || !zero.point) {
          const Evaluated& bad = second.point ? zero : second;
          s.note = join(s.field + " = " + number_text(second.point ? theta : t2) + ": " +
                            (bad.refused.empty() ? "the problem has " + bad.unusable : bad.refused),
                        regularity_note);
          continue;
        }
        const Point& p1 = forward ? *plus.point : *minus.point;
        s.value = stencil({&*zero.point, &p1, &*second.point}, {-3.0 / (2 * step), 4.0 / (2 * step), -1.0 / (2 * step)}, w);
        s.method = kOneSidedDifference;
        side_note = s.field + " = " + number_text(forward ? down : up) + " is refused (" +
                    (forward ? minus.refused : plus.refused) + ")";
      }
      s.regular = regularity_note.empty();
      s.note = join(join(regularity_note, act.undecided), side_note);
    } catch (const std::exception& e) {
      s.value = kNaN, s.method.clear(), s.regular = false;
      s.note = std::string("could not be evaluated: ") + e.what();
    }
  }
  return out;
}

}  // namespace motopt::solver
