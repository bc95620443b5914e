// --format seqplay: hrpsys-base SequencePlayer pattern files PREFIX.pos, .zmp, .waist, .hip
// (src/export/README.md "seqplay", which cites the hrpsys-base functions that read them).
#include <cmath>
#include <cstdio>
#include <string>

#include "dynamics/data.hpp"
#include "dynamics/rnea.hpp"
#include "export/formats/formats.hpp"
#include "model/errors.hpp"

namespace motopt::exports {
namespace {

/// (roll, pitch, yaw) with R = Rz(yaw) Ry(pitch) Rx(roll), hrpsys's (OpenHRP's) rpyFromRot
/// convention; pitch in [−π/2, π/2].
Vector3 rpy_from_rotation(const Matrix3& R) {
  return {std::atan2(R(2, 1), R(2, 2)), std::atan2(-R(2, 0), std::hypot(R(2, 1), R(2, 2))), std::atan2(R(1, 0), R(0, 0))};
}

/// The link hrpsys calls the waist: the URDF root (its root link, the one without a parent).
int waist_link(const Model& model) {
  for (int l = 0; l < static_cast<int>(model.links.size()); ++l)
    if (model.links[l].urdf_parent.empty()) return l;
  throw std::logic_error("seqplay: the model has no URDF root link");
}

void line(std::ostream& os, double t, const double* v, int n) {
  os << number_text(t);
  for (int i = 0; i < n; ++i) os << " " << number_text(v[i]);
  os << "\n";
}

class SeqplayExporter : public Exporter {
 public:
  const char* name() const override { return "seqplay"; }
  const char* description() const override {
    return "hrpsys-base SequencePlayer pattern PREFIX.pos (joint angles), .zmp (in the waist frame), .waist (x y z "
           "roll pitch yaw), .hip (roll pitch yaw)";
  }
  double default_rate() const override { return 200.0; }
  std::vector<std::string> files(const std::string& out) const override {
    return {out + ".pos", out + ".zmp", out + ".waist", out + ".hip"};
  }
  bool allows_stdout() const override { return false; }

  void write(const ExportInput& in, const std::vector<std::ostream*>& out) const override {
    const Model& model = in.model;
    std::ostream &pos = *out.at(0), &zmp = *out.at(1), &waist = *out.at(2), &hip = *out.at(3);
    const int waist_index = waist_link(model);
    // hrpsys's world: the support frame moved down by z_surf onto the sole plane (the floor, z = 0).
    const Vector3 p_FloorW(0.0, 0.0, in.c.z_surf);
    dynamics::Data data(model);
    Eigen::VectorXd q_urdf(model.nq);
    for (const auto& s : in.samples) {
      if (!std::isfinite(s.cop_x) || !std::isfinite(s.cop_y)) {
        char when[64];
        std::snprintf(when, sizeof when, "%g", s.t);
        throw InputError(in.source + ": --format seqplay: no ZMP at t = " + when +
                         " s (the vertical force on the support link is 0)");
      }
      for (int k = 0; k < model.nq; ++k) q_urdf[k] = s.q[model.urdf_joint_order[k]];
      dynamics::forward_kinematics(model, data, s.q);
      const Pose X_W_waist = dynamics::link_pose(model, data, waist_index);
      const Vector3 p_waist = X_W_waist.p + p_FloorW;  // in the floor frame
      const Vector3 rpy = rpy_from_rotation(X_W_waist.R);
      // The CoP on the sole plane (z = −z_surf in the support frame), in the waist frame.
      const Vector3 p_cop_W(s.cop_x, s.cop_y, -in.c.z_surf);
      const Vector3 p_zmp_waist = X_W_waist.R.transpose() * (p_cop_W - X_W_waist.p);
      const double waist_pose[6] = {p_waist.x(), p_waist.y(), p_waist.z(), rpy.x(), rpy.y(), rpy.z()};
      line(pos, s.t, q_urdf.data(), model.nq);
      line(zmp, s.t, p_zmp_waist.data(), 3);
      line(waist, s.t, waist_pose, 6);
      line(hip, s.t, rpy.data(), 3);
    }
  }
};

}  // namespace

std::unique_ptr<Exporter> make_seqplay_exporter() { return std::make_unique<SeqplayExporter>(); }

}  // namespace motopt::exports
