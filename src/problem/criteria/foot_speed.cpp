#include "problem/criteria/foot_speed.hpp"

namespace motopt::problem {
namespace {

class FootSpeed final : public Criterion {
 public:
  FootSpeed(const Model& model, BoundPointSpeed point, int instant)
      : model_(model), point_(std::move(point)), instant_(instant) {}
  // c = −d·J_p(q) q̇: a function of q, linear in q̇, free of q̈ (its q̇–q̇ block is zero).
  Curvature curvature() const override { return Curvature::kState; }
  bool has_share(const InstantInfo& i) const override { return i.index == instant_; }
  double value(const std::vector<InstantState>& instants, const std::vector<double>&, double) const override {
    return -point_speed(model_, instants[instant_], point_);
  }
  void add_share_gradient(const InstantInfo&, const InstantState& st, double, double scale, RowScratch& s,
                          double* out) const override {
    const int nq = model_.nq;
    point_speed_gradient(model_, st, point_, s);  // s.a = ∂(d·ṗ)/∂q, s.b = ∂(d·ṗ)/∂q̇
    for (int j : point_.joints) out[j] -= scale * s.a[j], out[nq + j] -= scale * s.b[j];
  }
  // tf enters only through q̇ = q'(s)/tf, which the assembly differentiates.
  double share_tf_partial(const InstantInfo&, const InstantState&, double, double) const override { return 0.0; }

 private:
  const Model& model_;
  BoundPointSpeed point_;
  int instant_;
};

}  // namespace

std::shared_ptr<const CriterionSpec> FootSpeedSpec::read(CaseReader& criterion) {
  auto spec = std::make_shared<FootSpeedSpec>();
  spec->point = read_point_speed(criterion, "; type = \"foot_speed\" only: its speed is maximized");
  return spec;
}

std::unique_ptr<Criterion> FootSpeedSpec::bind(const ProblemContext& ctx, const InstantOf& instant_of) const {
  return std::make_unique<FootSpeed>(ctx.model, bind_point_speed(ctx, point, "criterion.link"), instant_of(point.at));
}

}  // namespace motopt::problem
