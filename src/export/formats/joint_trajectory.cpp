// --format joint-trajectory: a YAML document shaped like ROS 2 trajectory_msgs/msg/JointTrajectory
// (src/export/README.md "joint-trajectory"), written with yaml-cpp.
#include <cmath>
#include <cstdint>
#include <yaml-cpp/yaml.h>

#include "export/formats/formats.hpp"

namespace motopt::exports {
namespace {

/// number_text with a '.' in the mantissa ("1.0", "1.0e-300"): a float to YAML 1.1 readers
/// (PyYAML, hence ROS 2's Python tools) as well as 1.2, which read "1" as an integer and "1e-300"
/// as a string; the value is the same.
std::string yaml_float(double x) {
  std::string s = number_text(x);
  if (s.find_first_of(".ni") != std::string::npos) return s;  // has a '.', or nan/inf (never written: finite samples)
  const size_t e = s.find('e');
  return e == std::string::npos ? s + ".0" : s.substr(0, e) + ".0" + s.substr(e);
}

/// builtin_interfaces/msg/Duration of t = i/rate: whole seconds and nanoseconds in [0, 1e9).
void emit_duration(YAML::Emitter& y, long i, double rate) {
  const auto ns = static_cast<std::int64_t>(std::llround(static_cast<double>(i) * 1e9 / rate));
  y << YAML::Flow << YAML::BeginMap << YAML::Key << "sec" << YAML::Value << ns / 1000000000 << YAML::Key << "nanosec"
    << YAML::Value << ns % 1000000000 << YAML::EndMap;
}

class JointTrajectoryExporter : public Exporter {
 public:
  const char* name() const override { return "joint-trajectory"; }
  const char* description() const override {
    return "one YAML file shaped like ROS 2 trajectory_msgs/msg/JointTrajectory (URDF joint order; rad, rad/s, "
           "rad/s^2, N.m)";
  }
  double default_rate() const override { return 100.0; }

  void write(const ExportInput& in, const std::vector<std::ostream*>& out) const override {
    const Model& model = in.model;
    const std::vector<int>& order = model.urdf_joint_order;
    YAML::Emitter y;
    y << YAML::Comment("motopt export, " + in.source +
                       ": trajectory_msgs/msg/JointTrajectory; positions rad, velocities rad/s, accelerations "
                       "rad/s^2, effort N.m, " + number_text(in.rate) + " Hz");
    y << YAML::BeginMap;
    y << YAML::Key << "header" << YAML::Value << YAML::BeginMap;
    y << YAML::Key << "stamp" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "sec" << YAML::Value << 0
      << YAML::Key << "nanosec" << YAML::Value << 0 << YAML::EndMap;
    y << YAML::Key << "frame_id" << YAML::Value << "" << YAML::EndMap;
    y << YAML::Key << "joint_names" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (int k : order) y << model.joint_names[k];
    y << YAML::EndSeq;
    y << YAML::Key << "points" << YAML::Value << YAML::BeginSeq;
    for (size_t i = 0; i < in.samples.size(); ++i) {
      const problem::TrajectorySample& s = in.samples[i];
      y << YAML::BeginMap;
      for (const auto& [key, v] : {std::pair<const char*, const Eigen::VectorXd*>{"positions", &s.q},
                                   {"velocities", &s.qd},
                                   {"accelerations", &s.qdd},
                                   {"effort", &s.u}}) {
        y << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq;
        for (int k : order) y << yaml_float((*v)[k]);
        y << YAML::EndSeq;
      }
      y << YAML::Key << "time_from_start" << YAML::Value;
      emit_duration(y, static_cast<long>(i), in.rate);
      y << YAML::EndMap;
    }
    y << YAML::EndSeq << YAML::EndMap;
    if (!y.good()) throw std::logic_error("joint-trajectory: yaml-cpp: " + y.GetLastError());
    *out.at(0) << y.c_str() << "\n";
  }
};

}  // namespace

std::unique_ptr<Exporter> make_joint_trajectory_exporter() { return std::make_unique<JointTrajectoryExporter>(); }

}  // namespace motopt::exports
