#include "problem/constraints/half_space.hpp"

#include <limits>

#include "dynamics/kinematics.hpp"
#include "dynamics/rnea.hpp"
#include "problem/case.hpp"

namespace motopt::problem {
namespace {

class HalfSpaces final : public ConstraintFamily {
 public:
  HalfSpaces(const ProblemContext& ctx, const HalfSpacesSpec& spec) : model_(ctx.model), spec_(spec) {
    BoundLinks b = bind_links(ctx, spec.half_spaces, "constraints.half_space");
    link_ = std::move(b.link), joints_ = std::move(b.joints);
  }
  Curvature curvature() const override { return Curvature::kState; }
  void path_rows(int instant, bool, std::vector<Row>& rows) const override {
    for (size_t h = 0; h < spec_.half_spaces.size(); ++h) {
      Row r;
      r.instant = instant, r.index = static_cast<int>(h);
      r.lo = -kIpoptInf, r.hi = spec_.half_spaces[h].normal.dot(spec_.half_spaces[h].point);
      r.joints = joints_[h];
      rows.push_back(std::move(r));
    }
  }
  double value(const Row& r, const InstantState& st) const override {
    return spec_.half_spaces[r.index].normal.dot(dynamics::link_pose(model_, st.data, link_[r.index]).p);
  }
  void gradient(const Row& r, InstantState& st, RowScratch& s, double* cq, double* cqd, double* cqdd) const override {
    dynamics::link_jacobian(model_, st.data, link_[r.index], s.J_link);
    for (size_t e = 0; e < r.joints.size(); ++e) {
      cq[e] = spec_.half_spaces[r.index].normal.dot(s.J_link.col(r.joints[e]).tail<3>());
      cqd[e] = cqdd[e] = 0.0;
    }
  }
  bool has_q_hessian(const Row&) const override { return true; }
  void add_q_hessian(const Row& r, InstantState& st, RowScratch&, double l, Eigen::Ref<Eigen::MatrixXd> H_qq) const override {
    dynamics::add_point_hessian(model_, st.data, link_[r.index], Vector3::Zero(), spec_.half_spaces[r.index].normal, l, H_qq);
  }

 private:
  const Model& model_;
  HalfSpacesSpec spec_;
  std::vector<int> link_;
  std::vector<std::vector<int>> joints_;
};

}  // namespace

std::shared_ptr<const ConstraintSpec> HalfSpacesSpec::read(CaseReader&, CaseReader& constraints) {
  auto spec = std::make_shared<HalfSpacesSpec>();
  constraints.each("half_space", "a link frame's origin on one side of a plane at every constraint instant, eq. (17)",
                   [&](CaseReader& e) {
                     HalfSpaceSpec h;
                     h.link = e.string("link", "the link");
                     h.normal = e.vector3("normal", Range{}, "",
                                          "the plane's outward normal (normalized): normal · p ≤ normal · point");
                     h.point = e.vector3("point", Range::magnitude(kMaxLength), "m", "a point of the plane, world frame");
                     const double norm = h.normal.stableNorm();  // no overflow for huge components
                     if (!e.is_documenting()) {
                       if (!(norm > 1e-9)) throw e.error("normal", "must be non-zero");
                       h.normal /= norm;
                       e.set_resolved("normal", toml::array{h.normal.x(), h.normal.y(), h.normal.z()});
                     }
                     spec->half_spaces.push_back(h);
                   });
  return spec->half_spaces.empty() ? nullptr : spec;
}

std::unique_ptr<ConstraintFamily> HalfSpacesSpec::bind(const ProblemContext& ctx) const {
  return std::make_unique<HalfSpaces>(ctx, *this);
}

}  // namespace motopt::problem
