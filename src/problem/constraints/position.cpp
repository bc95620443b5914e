#include "problem/constraints/position.hpp"

#include <algorithm>

#include "dynamics/kinematics.hpp"
#include "dynamics/rnea.hpp"
#include "problem/case.hpp"

namespace motopt::problem {
namespace {

enum Kind { kLink, kCom, kComEqual };

class Positions final : public ConstraintFamily {
 public:
  Positions(const ProblemContext& ctx, const PositionsSpec& spec) : model_(ctx.model), spec_(spec), all_(ctx.all_joints) {
    BoundLinks b = bind_links(ctx, spec.positions, "constraints.position");
    link_ = std::move(b.link), joints_ = std::move(b.joints);
  }
  Curvature curvature() const override { return Curvature::kState; }
  void point_instants(std::vector<double>& s) const override {
    for (const auto& p : spec_.positions) s.push_back(p.at);
    for (const auto& p : spec_.com_positions) s.push_back(p.at);
    for (const auto& q : spec_.com_equalities) s.push_back(q.at_a), s.push_back(q.at_b);
  }
  void point_rows(const InstantOf& instant_of, std::vector<Row>& rows) const override {
    auto add = [&](int kind, size_t index, int axis, double target, int instant, const std::vector<int>& joints) {
      Row r;
      r.kind = kind, r.instant = instant, r.index = static_cast<int>(index), r.component = axis;
      r.lo = r.hi = target;
      r.joints = joints;
      rows.push_back(std::move(r));
      return &rows.back();
    };
    for (size_t p = 0; p < spec_.positions.size(); ++p)
      for (int a = 0; a < 3; ++a)
        if (spec_.positions[p].axes.find("xyz"[a]) != std::string::npos)
          add(kLink, p, a, spec_.positions[p].position[a], instant_of(spec_.positions[p].at), joints_[p]);
    for (size_t p = 0; p < spec_.com_positions.size(); ++p)
      for (int a = 0; a < 3; ++a)
        if (spec_.com_positions[p].axes.find("xyz"[a]) != std::string::npos)
          add(kCom, p, a, spec_.com_positions[p].position[a], instant_of(spec_.com_positions[p].at), all_);
    for (size_t q = 0; q < spec_.com_equalities.size(); ++q)
      for (int a = 0; a < 3; ++a)
        if (spec_.com_equalities[q].axes.find("xyz"[a]) != std::string::npos)
          add(kComEqual, q, a, 0.0, instant_of(spec_.com_equalities[q].at_a), all_)->instant2 =
              instant_of(spec_.com_equalities[q].at_b);
  }
  double value(const Row& r, const InstantState& st) const override {
    if (r.kind == kLink) return dynamics::link_pose(model_, st.data, link_[r.index]).p[r.component];
    return dynamics::center_of_mass(model_, st.data)[r.component];
  }
  void gradient(const Row& r, InstantState& st, RowScratch& s, double* cq, double* cqd, double* cqdd) const override {
    const int n = static_cast<int>(r.joints.size());
    std::fill(cqd, cqd + n, 0.0), std::fill(cqdd, cqdd + n, 0.0);
    if (r.kind == kLink) {
      dynamics::link_jacobian(model_, st.data, link_[r.index], s.J_link);
      for (int e = 0; e < n; ++e) cq[e] = s.J_link.col(r.joints[e]).tail<3>()[r.component];
      return;
    }
    dynamics::center_of_mass_jacobian(model_, st.data, s.J_com);  // uses st.data's scratch
    for (int e = 0; e < n; ++e) cq[e] = s.J_com(r.component, r.joints[e]);
  }
  bool has_q_hessian(const Row&) const override { return true; }
  void add_q_hessian(const Row& r, InstantState& st, RowScratch& s, double l, Eigen::Ref<Eigen::MatrixXd> H_qq) const override {
    const Vector3 axis = Vector3::Unit(r.component);
    if (r.kind == kLink) return dynamics::add_point_hessian(model_, st.data, link_[r.index], Vector3::Zero(), axis, l, H_qq);
    dynamics::center_of_mass_jacobian(model_, st.data, s.J_com);
    dynamics::add_com_hessian(model_, st.data, s.J_com, axis, l, H_qq);
  }

 private:
  const Model& model_;
  PositionsSpec spec_;
  const std::vector<int>& all_;
  std::vector<int> link_;
  std::vector<std::vector<int>> joints_;
};

}  // namespace

double read_instant(CaseReader& e, const std::string& key, const std::string& doc) {
  return e.number(key, Range::closed(0.0, 1.0), "", doc + " (s = t/tf in [0, 1])");
}

std::string read_axes(CaseReader& e, const std::string& fallback, const std::string& doc) {
  const std::string axes = e.string("axes", fallback, doc);
  const bool ok = !axes.empty() && axes.size() <= 3 && std::all_of(axes.begin(), axes.end(), [&](char a) {
    return (a == 'x' || a == 'y' || a == 'z') && std::count(axes.begin(), axes.end(), a) == 1;
  });
  if (!ok && !e.is_documenting()) throw e.error("axes", "expected a subset of \"xyz\" such as \"z\" or \"xy\"");
  return axes;
}

std::shared_ptr<const ConstraintSpec> PositionsSpec::read(CaseReader&, CaseReader& constraints) {
  auto spec = std::make_shared<PositionsSpec>();
  constraints.each("position", "a link frame's origin at an instant, eq. (16)", [&](CaseReader& e) {
    PositionSpec p;
    p.link = e.string("link", "the link");
    p.at = read_instant(e, "at", "the instant");
    p.position = e.vector3("position", Range::magnitude(kMaxLength), "m", "the origin's position in the world frame");
    p.axes = read_axes(e, "xyz", "the world axes imposed");
    spec->positions.push_back(p);
  });
  constraints.each("com", "the centre of mass at an instant, eq. (16)", [&](CaseReader& e) {
    PositionSpec p;
    p.at = read_instant(e, "at", "the instant");
    p.position = e.vector3("position", Range::magnitude(kMaxLength), "m", "the centre of mass in the world frame");
    p.axes = read_axes(e, "xyz", "the world axes imposed");
    spec->com_positions.push_back(p);
  });
  constraints.each("com_equal", "the centre of mass equal at two instants", [&](CaseReader& e) {
    const std::vector<double> at = e.numbers("at", 2, Range::closed(0.0, 1.0), "", "the two instants [s_a, s_b] (s = t/tf)");
    if (!e.is_documenting() && !(std::abs(at[0] - at[1]) > 1e-6))
      throw e.error("at", "expected two different fractions of tf in [0, 1], such as [0.0, 1.0]");
    spec->com_equalities.push_back({at[0], at[1], read_axes(e, "z", "the world axes compared")});
  });
  if (spec->positions.empty() && spec->com_positions.empty() && spec->com_equalities.empty()) return nullptr;
  return spec;
}

std::unique_ptr<ConstraintFamily> PositionsSpec::bind(const ProblemContext& ctx) const {
  return std::make_unique<Positions>(ctx, *this);
}

}  // namespace motopt::problem
