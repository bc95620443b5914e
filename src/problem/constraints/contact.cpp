#include "problem/constraints/contact.hpp"

#include "problem/case.hpp"

namespace motopt::problem {
namespace {

enum Kind { kFrictionCone, kTakeOff, kCopXMax, kCopXMin, kCopYMax, kCopYMin };

class Contact final : public ConstraintFamily {
 public:
  Contact(const ProblemContext& ctx, const ContactSpec& spec)
      : spec_(spec), z_surf_(ctx.c.z_surf), weight_(ctx.weight), all_(ctx.all_joints) {}
  Curvature curvature() const override { return Curvature::kDynamics; }
  void path_rows(int instant, bool, std::vector<Row>& rows) const override {
    for (int k = kFrictionCone; k <= kCopYMin; ++k) {
      Row r;
      r.kind = k, r.instant = instant, r.tf_dependent = true;
      r.lo = k == kTakeOff ? spec_.fz_min / weight_ : -kIpoptInf;
      r.hi = k == kTakeOff ? kIpoptInf : 0.0;
      r.joints = all_;
      rows.push_back(std::move(r));
    }
  }
  double value(const Row& r, const InstantState& st) const override {
    const Vector6& W = st.data.base_wrench;
    if (r.kind == kFrictionCone) {
      const Vector3 f = W.tail<3>() / weight_;
      return f.x() * f.x() + f.y() * f.y() - spec_.mu * spec_.mu * f.z() * f.z();
    }
    return coefficients(r.kind).dot(W);
  }
  void gradient(const Row& r, InstantState& st, RowScratch&, double* cq, double* cqd, double* cqdd) const override {
    const auto& d = st.data;
    Vector6 a;
    if (r.kind == kFrictionCone) {
      const Vector3 f = d.base_wrench.tail<3>() / weight_;
      a << 0, 0, 0, 2 * f.x(), 2 * f.y(), -2 * spec_.mu * spec_.mu * f.z();
      a /= weight_;
    } else {
      a = coefficients(r.kind);
    }
    for (size_t e = 0; e < r.joints.size(); ++e) {
      const int j = r.joints[e];
      cq[e] = a.dot(d.dwrench_dq.col(j));
      cqd[e] = a.dot(d.dwrench_dqd.col(j));
      cqdd[e] = a.dot(d.dwrench_dqdd.col(j));
    }
  }
  void add_dynamics_weights(const Row& r, const InstantState& st, double l, DynamicsWeights& w) const override {
    if (r.kind == kFrictionCone) {  // (f_x² + f_y² − μ² f_z²) with f = W_f / weight
      const Vector3 f = st.data.base_wrench.tail<3>() / weight_;
      const Vector3 curvature(1.0, 1.0, -spec_.mu * spec_.mu);
      w.z.tail<3>() += l * (2.0 / weight_) * curvature.cwiseProduct(f);
      w.d2W.tail<3>() += l * (2.0 / (weight_ * weight_)) * curvature;
      return;
    }
    w.z += l * coefficients(r.kind);
  }

 private:
  // Rows linear in W (src/problem/README.md M15): the CoP (x, y) = (−(n_y + z f_x), n_x − z f_y) / f_z.
  Vector6 coefficients(int k) const {
    const double z = z_surf_;
    Vector6 a = Vector6::Zero();
    switch (k) {
      case kTakeOff: a[5] = 1; break;
      case kCopXMax: a[1] = -1, a[3] = -z, a[5] = -spec_.sole_x_max; break;  // −(n_y + z f_x) − x_max f_z ≤ 0
      case kCopXMin: a[1] = 1, a[3] = z, a[5] = spec_.sole_x_min; break;     // (n_y + z f_x) + x_min f_z ≤ 0
      case kCopYMax: a[0] = 1, a[4] = -z, a[5] = -spec_.sole_y_max; break;   // (n_x − z f_y) − y_max f_z ≤ 0
      case kCopYMin: a[0] = -1, a[4] = z, a[5] = spec_.sole_y_min; break;    // −(n_x − z f_y) + y_min f_z ≤ 0
      default: break;
    }
    return a / weight_;
  }
  ContactSpec spec_;
  double z_surf_, weight_;
  const std::vector<int>& all_;
};

}  // namespace

std::shared_ptr<const ConstraintSpec> ContactSpec::read(CaseReader& root, CaseReader&) {
  CaseReader t = root.section("contact", "the support sole and its contact with the floor (eq. 15)");
  auto spec = std::make_shared<ContactSpec>();
  const bool enabled = t.boolean("enabled", true, "the contact rows: friction cone, no take-off, CoP in the sole");
  spec->mu = t.number("mu", spec->mu, Range::open_closed(0, kMaxMu), "", "foot–floor Coulomb friction coefficient");
  spec->fz_min = t.number("fz_min", spec->fz_min, Range::closed(0, kMaxForce), "N", "no take-off: f_z ≥ fz_min");
  for (const char* key : {"sole_x", "sole_y"}) {
    const bool x = std::string(key) == "sole_x";
    const std::vector<double> v =
        t.numbers(key, x ? std::vector<double>{spec->sole_x_min, spec->sole_x_max}
                         : std::vector<double>{spec->sole_y_min, spec->sole_y_max},
                  2, Range::magnitude(kMaxLength), "m",
                  std::string("the sole's extent along the support frame's ") + (x ? "x" : "y") + ", [min, max] around its origin");
    if (!t.is_documenting() && !(v[0] < 0.0 && v[1] > 0.0))
      throw t.error(key, "expected [min, max] with min < 0 < max (the sole around the support frame's origin)");
    (x ? spec->sole_x_min : spec->sole_y_min) = v[0];
    (x ? spec->sole_x_max : spec->sole_y_max) = v[1];
  }
  return enabled ? spec : nullptr;
}

std::unique_ptr<ConstraintFamily> ContactSpec::bind(const ProblemContext& ctx) const {
  return std::make_unique<Contact>(ctx, *this);
}

}  // namespace motopt::problem
