#include "problem/constraints/foot_speed.hpp"

#include <limits>

#include "dynamics/kinematics.hpp"
#include "problem/case.hpp"

namespace motopt::problem {

PointSpeed read_point_speed(CaseReader& e, const std::string& note) {
  PointSpeed p;
  p.link = e.string("link", "the link the point is fixed in" + note);
  p.point = e.vector3("point", Vector3::Zero(), Range::magnitude(kMaxLength), "m", "the point in the link's frame" + note);
  p.direction = e.vector3("direction", Range::magnitude(std::numeric_limits<double>::max()), "",
                          "the world direction d of the speed d · ṗ (normalized)" + note);
  // ṗ = 0 at s = 0 and 1 (point to point): only interior instants have a speed to ask for.
  p.at = e.number("at", Range{0.0, 1.0, true, true}, "", "the instant (s = t/tf, inside (0, 1))" + note);
  const double norm = p.direction.stableNorm();  // no overflow for huge components
  if (!e.is_documenting()) {
    if (!(norm > 1e-9)) throw e.error("direction", "must be non-zero");
    p.direction /= norm;
    e.set_resolved("direction", toml::array{p.direction.x(), p.direction.y(), p.direction.z()});
  }
  return p;
}

BoundPointSpeed bind_point_speed(const ProblemContext& ctx, const PointSpeed& spec, const std::string& key) {
  BoundPointSpeed b{spec, link_index(ctx, spec.link, key), {}};
  b.joints = joints_moving(ctx, b.link);
  if (b.joints.empty())
    throw InputError(ctx.c.file, 0, key, "link '" + spec.link + "' is on the support body, which never moves (speed 0)");
  return b;
}

double point_speed(const Model& model, const InstantState& st, const BoundPointSpeed& p) {
  return dynamics::point_velocity(model, st.data, p.link, p.spec.point, p.spec.direction);
}

void point_speed_gradient(const Model& model, const InstantState& st, const BoundPointSpeed& p, RowScratch& s) {
  dynamics::point_velocity_gradient(model, st.data, p.link, p.spec.point, p.spec.direction, s.a, s.b);
}

namespace {

class FootSpeeds final : public ConstraintFamily {
 public:
  FootSpeeds(const ProblemContext& ctx, const FootSpeedsSpec& spec) : model_(ctx.model), spec_(spec) {
    for (size_t i = 0; i < spec.bounds.size(); ++i)
      points_.push_back(
          bind_point_speed(ctx, spec.bounds[i].point, "constraints.foot_speed[" + std::to_string(i) + "].link"));
  }
  // d·ṗ = d·J_p(q) q̇: a function of q, linear in q̇, free of q̈.
  Curvature curvature() const override { return Curvature::kState; }
  void point_instants(std::vector<double>& s) const override {
    for (const auto& b : spec_.bounds) s.push_back(b.point.at);
  }
  void point_rows(const InstantOf& instant_of, std::vector<Row>& rows) const override {
    for (size_t k = 0; k < spec_.bounds.size(); ++k) {
      Row r;
      r.instant = instant_of(spec_.bounds[k].point.at), r.index = static_cast<int>(k);
      r.lo = spec_.bounds[k].min, r.hi = spec_.bounds[k].max.value_or(kIpoptInf);
      r.tf_dependent = true;  // through q̇ = q'(s)/tf
      r.joints = points_[k].joints;
      rows.push_back(std::move(r));
    }
  }
  double value(const Row& r, const InstantState& st) const override { return point_speed(model_, st, points_[r.index]); }
  void gradient(const Row& r, InstantState& st, RowScratch& s, double* cq, double* cqd, double* cqdd) const override {
    point_speed_gradient(model_, st, points_[r.index], s);
    for (size_t e = 0; e < r.joints.size(); ++e) cq[e] = s.a[r.joints[e]], cqd[e] = s.b[r.joints[e]], cqdd[e] = 0.0;
  }

 private:
  const Model& model_;
  FootSpeedsSpec spec_;
  std::vector<BoundPointSpeed> points_;
};

}  // namespace

std::shared_ptr<const ConstraintSpec> FootSpeedsSpec::read(CaseReader&, CaseReader& constraints) {
  auto spec = std::make_shared<FootSpeedsSpec>();
  constraints.each("foot_speed", "the speed of a point of a link along a world direction, bounded at an instant",
                   [&](CaseReader& e) {
                     FootSpeedBound b;
                     b.point = read_point_speed(e);
                     b.min = e.number("min", Range::magnitude(kMaxSpeed), "m/s", "lower bound of d · ṗ");
                     b.max = e.optional_number("max", Range::magnitude(kMaxSpeed), "m/s",
                                               "upper bound of d · ṗ (default: none)");
                     if (!e.is_documenting() && b.max && !(*b.max >= b.min))
                       throw e.error("max", "must be ≥ min");
                     spec->bounds.push_back(b);
                   });
  return spec->bounds.empty() ? nullptr : spec;
}

std::unique_ptr<ConstraintFamily> FootSpeedsSpec::bind(const ProblemContext& ctx) const {
  return std::make_unique<FootSpeeds>(ctx, *this);
}

}  // namespace motopt::problem
