// --format csv: the trajectory CSV (src/export/README.md "csv").
#include <cmath>

#include "export/formats/formats.hpp"

namespace motopt::exports {

void write_trajectory_csv(std::ostream& out, const Model& model, const std::vector<problem::TrajectorySample>& s) {
  const std::vector<int>& order = model.urdf_joint_order;
  out << "t [s]";
  for (const auto& [prefix, unit] : {std::pair{"q_", "rad"}, {"qd_", "rad/s"}, {"qdd_", "rad/s^2"}, {"u_", "N.m"}})
    for (int k : order) out << "," << prefix << model.joint_names[k] << " [" << unit << "]";
  out << ",f_x [N],f_y [N],f_z [N],m_x [N.m],m_y [N.m],m_z [N.m],cop_x [m],cop_y [m],power [W]\n";
  // Undefined values (the CoP where f_z = 0, the power without actuator data) are empty cells.
  auto cell = [&out](double v) {
    out << ",";
    if (std::isfinite(v)) out << number_text(v);
  };
  for (const auto& r : s) {
    out << number_text(r.t);
    for (const Eigen::VectorXd* v : {&r.q, &r.qd, &r.qdd, &r.u})
      for (int k : order) out << "," << number_text((*v)[k]);
    // base_wrench is (moment, force); the columns are force first.
    for (int i : {3, 4, 5, 0, 1, 2}) out << "," << number_text(r.base_wrench[i]);
    cell(r.cop_x);
    cell(r.cop_y);
    cell(r.power);
    out << "\n";
  }
}

namespace {

class CsvExporter : public Exporter {
 public:
  const char* name() const override { return "csv"; }
  const char* description() const override {
    return "one file: t, q, qd, qdd, u per joint (URDF order), base wrench, CoP, power; units in the header";
  }
  double default_rate() const override { return 100.0; }
  void write(const ExportInput& in, const std::vector<std::ostream*>& out) const override {
    write_trajectory_csv(*out.at(0), in.model, in.samples);
  }
};

}  // namespace

std::unique_ptr<Exporter> make_csv_exporter() { return std::make_unique<CsvExporter>(); }

}  // namespace motopt::exports
