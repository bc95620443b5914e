#include "problem/constraints/orientation.hpp"

#include <Eigen/Geometry>

#include "dynamics/kinematics.hpp"
#include "dynamics/rnea.hpp"
#include "problem/case.hpp"
#include "problem/constraints/position.hpp"

namespace motopt::problem {
namespace {

class Orientations final : public ConstraintFamily {
 public:
  Orientations(const ProblemContext& ctx, const OrientationsSpec& spec) : model_(ctx.model), spec_(spec) {
    BoundLinks b = bind_links(ctx, spec.orientations, "constraints.orientation");
    link_ = std::move(b.link), joints_ = std::move(b.joints);
  }
  Curvature curvature() const override { return Curvature::kState; }
  void point_instants(std::vector<double>& s) const override {
    for (const auto& o : spec_.orientations) s.push_back(o.at);
  }
  void point_rows(const InstantOf& instant_of, std::vector<Row>& rows) const override {
    for (size_t o = 0; o < spec_.orientations.size(); ++o)
      for (int a = 0; a < 3; ++a) {
        Row r;
        r.instant = instant_of(spec_.orientations[o].at), r.index = static_cast<int>(o), r.component = a;
        r.joints = joints_[o];
        rows.push_back(std::move(r));
      }
  }
  double value(const Row& r, const InstantState& st) const override {
    const Matrix3 A = spec_.orientations[r.index].R_target.transpose() * dynamics::link_pose(model_, st.data, link_[r.index]).R;
    const int i = (r.component + 2) % 3, j = (r.component + 1) % 3;  // (2,1), (0,2), (1,0)
    return 0.5 * (A(i, j) - A(j, i));
  }
  void gradient(const Row& r, InstantState& st, RowScratch&, double* cq, double* cqd, double* cqdd) const override {
    const Matrix3 R = dynamics::link_pose(model_, st.data, link_[r.index]).R;
    const Matrix3& R0 = spec_.orientations[r.index].R_target;
    const int i = (r.component + 2) % 3, j = (r.component + 1) % 3;
    for (size_t e = 0; e < r.joints.size(); ++e) {
      const Matrix3 dA = R0.transpose() * skew(st.data.S[r.joints[e]].head<3>()) * R;  // ∂R/∂q = [ω]× R
      cq[e] = 0.5 * (dA(i, j) - dA(j, i));
      cqd[e] = cqdd[e] = 0.0;
    }
  }
  bool has_q_hessian(const Row&) const override { return true; }
  void add_q_hessian(const Row& r, InstantState& st, RowScratch&, double l, Eigen::Ref<Eigen::MatrixXd> H_qq) const override {
    // 0.5 (A_ij − A_ji) with A = R0ᵀ R is tr(Mᵀ R) for M = 0.5 R0 (e_i e_jᵀ − e_j e_iᵀ).
    const int i = (r.component + 2) % 3, j = (r.component + 1) % 3;
    Matrix3 E = Matrix3::Zero();
    E(i, j) = 0.5, E(j, i) = -0.5;
    dynamics::add_rotation_hessian(model_, st.data, link_[r.index], spec_.orientations[r.index].R_target * E, l, H_qq);
  }

 private:
  const Model& model_;
  OrientationsSpec spec_;
  std::vector<int> link_;
  std::vector<std::vector<int>> joints_;
};

}  // namespace

std::shared_ptr<const ConstraintSpec> OrientationsSpec::read(CaseReader&, CaseReader& constraints) {
  auto spec = std::make_shared<OrientationsSpec>();
  constraints.each("orientation", "a link frame's rotation at an instant, eq. (18)", [&](CaseReader& e) {
    OrientationSpec o;
    o.link = e.string("link", "the link");
    o.at = read_instant(e, "at", "the instant");
    o.rpy_deg = e.vector3("rpy_deg", Vector3::Zero(), Range::magnitude(kMaxAngleDeg), "deg",
                          "target roll, pitch, yaw in the world frame (URDF convention)");
    const Vector3 rpy = o.rpy_deg * kDeg;
    // URDF convention: R = Rz(yaw) Ry(pitch) Rx(roll).
    o.R_target = (Eigen::AngleAxisd(rpy.z(), Vector3::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Vector3::UnitY()) *
                  Eigen::AngleAxisd(rpy.x(), Vector3::UnitX()))
                     .toRotationMatrix();
    spec->orientations.push_back(o);
  });
  return spec->orientations.empty() ? nullptr : spec;
}

std::unique_ptr<ConstraintFamily> OrientationsSpec::bind(const ProblemContext& ctx) const {
  return std::make_unique<Orientations>(ctx, *this);
}

}  // namespace motopt::problem
