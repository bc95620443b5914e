// src/export: every format written from the HRP-2 kick's problem (a moving motion: the initial
// point plus seeded random offsets) and read back by an independent route — the CSV and the
// seqplay files split as text, the YAML by yaml-cpp — against MotionProblem::sample; the joint
// order against the URDF file's text; the waist pose against Orocos KDL's forward kinematics; the
// ZMP against the centre of pressure solved again from the base wrench.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <fstream>
#include <map>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <kdl/frames.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/treefksolverpos_recursive.hpp>
#include <kdl_parser/kdl_parser.hpp>
#include <yaml-cpp/yaml.h>

#include "cli_util.hpp"
#include "export/exporter.hpp"
#include "model/errors.hpp"
#include "model/toml_util.hpp"
#include "problem/case.hpp"
#include "problem/motion_problem.hpp"
#include "solver/solve.hpp"

namespace motopt {
namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The movable joints' names in the URDF file's order, read from its text (not from the model).
std::vector<std::string> urdf_file_joint_order(const std::string& urdf) {
  const std::string text = slurp(urdf);
  const std::regex joint_re(R"re(<joint\s+name="([^"]+)"\s+type="([a-z]+)")re");
  std::vector<std::string> names;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), joint_re); it != std::sregex_iterator(); ++it)
    if ((*it)[2] != "fixed") names.push_back((*it)[1]);
  return names;
}

using test::lines_of;
using test::split;

/// The rows of a seqplay file: whitespace-separated numbers, as hrpsys's interpolator::load reads them.
std::vector<std::vector<double>> seqplay_rows(const std::string& text) {
  std::vector<std::vector<double>> rows;
  for (const std::string& l : lines_of(text)) {
    std::istringstream in(l);
    std::vector<double> row;
    for (double v; in >> v;) row.push_back(v);
    EXPECT_TRUE(in.eof()) << "not a number in: " << l;
    rows.push_back(row);
  }
  return rows;
}

/// hrpsys's (OpenHRP's calcRotFromRpy) rotation of (roll, pitch, yaw): Rz(yaw) Ry(pitch) Rx(roll).
Matrix3 rotation_from_rpy(double r, double p, double y) {
  return (Eigen::AngleAxisd(y, Vector3::UnitZ()) * Eigen::AngleAxisd(p, Vector3::UnitY()) *
          Eigen::AngleAxisd(r, Vector3::UnitX()))
      .toRotationMatrix();
}

/// The kick case, its model (rooted at RLEG_LINK5), and a moving motion: the initial point plus
/// uniform offsets of ±0.15 rad on every spline parameter (seeded), tf as the initial point's.
struct KickMotion {
  problem::Case c = problem::load_case(std::string(MOTOPT_SOURCE_DIR) + "/studies/kick.toml");
  Model model = solver::load_case_model(c);
  problem::MotionProblem problem{c, model};
  std::vector<double> x;
  KickMotion() {
    x.resize(problem.num_variables());
    problem.initial_point(x.data());
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-0.15, 0.15);
    for (size_t i = 0; i + (problem.tf_free() ? 1 : 0) < x.size(); ++i) x[i] += u(rng);
  }
  std::vector<problem::TrajectorySample> sample(double rate) const { return problem.sample(x.data(), rate); }
};

KickMotion& kick() {
  static KickMotion k;
  return k;
}

/// Writes `format` for the kick's samples at `rate` into strings, one per file.
std::vector<std::string> write(const std::string& format, double rate, const std::vector<problem::TrajectorySample>& s) {
  const exports::Exporter* e = exports::find_exporter(format);
  if (!e) throw std::logic_error("no format " + format);
  const exports::ExportInput in{kick().model, kick().c, s, rate, "test"};
  std::vector<std::ostringstream> streams(e->files("P").size());
  std::vector<std::ostream*> out;
  for (auto& os : streams) out.push_back(&os);
  e->write(in, out);
  std::vector<std::string> text;
  for (auto& os : streams) text.push_back(os.str());
  return text;
}

TEST(Export, RegistryHasEveryFormatWithItsDefaultRateAndFiles) {
  std::vector<std::string> names;
  for (const auto& e : exports::exporter_registry()) names.push_back(e->name());
  EXPECT_EQ(names, (std::vector<std::string>{"csv", "links", "seqplay", "joint-trajectory"}));
  EXPECT_EQ(exports::find_exporter("csv")->default_rate(), 100.0);
  EXPECT_EQ(exports::find_exporter("seqplay")->default_rate(), 200.0);
  EXPECT_EQ(exports::find_exporter("joint-trajectory")->default_rate(), 100.0);
  EXPECT_EQ(exports::find_exporter("seqplay")->files("out/kick"),
            (std::vector<std::string>{"out/kick.pos", "out/kick.zmp", "out/kick.waist", "out/kick.hip"}));
  EXPECT_FALSE(exports::find_exporter("seqplay")->allows_stdout());
  EXPECT_TRUE(exports::find_exporter("joint-trajectory")->allows_stdout());
  EXPECT_EQ(exports::find_exporter("xml"), nullptr);
}

TEST(Export, NumberTextReadsBackExactly) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-300, 300);
  for (int i = 0; i < 1000; ++i) {
    const double v = std::ldexp(mantissa(rng), exponent(rng));
    EXPECT_EQ(std::strtod(toml_util::number_text(v).c_str(), nullptr), v) << toml_util::number_text(v);
  }
  EXPECT_EQ(toml_util::number_text(0.1), "0.1");
  EXPECT_EQ(toml_util::number_text(-std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(toml_util::number_text(-std::numeric_limits<double>::infinity()), "-inf");
}

TEST(Export, CsvRoundTripsTheSamplesAtExactlyTheRateInTheUrdfJointOrder) {
  const double rate = 100.0;
  const auto s = kick().sample(rate);
  const Model& model = kick().model;
  const auto rows = lines_of(write("csv", rate, s).at(0));
  const double tf = kick().problem.tf(kick().x.data());
  const size_t count = static_cast<size_t>(std::floor(tf * rate)) + 1;
  ASSERT_EQ(rows.size(), count + 1);
  ASSERT_EQ(s.size(), count);

  // Columns: t, then q, qd, qdd, u in the URDF file's order, the wrench, the CoP, the power.
  const std::vector<std::string> order = urdf_file_joint_order(kick().c.urdf);
  ASSERT_EQ(static_cast<int>(order.size()), model.nq);
  EXPECT_NE(order.front(), model.joint_names.front());  // the model's order starts at the support foot
  std::vector<std::string> header = {"t [s]"};
  for (const auto& [prefix, unit] : {std::pair{"q_", "rad"}, {"qd_", "rad/s"}, {"qdd_", "rad/s^2"}, {"u_", "N.m"}})
    for (const auto& j : order) header.push_back(prefix + j + " [" + unit + "]");
  for (const char* h : {"f_x [N]", "f_y [N]", "f_z [N]", "m_x [N.m]", "m_y [N.m]", "m_z [N.m]", "cop_x [m]", "cop_y [m]",
                        "power [W]"})
    header.push_back(h);
  EXPECT_EQ(split(rows[0], ','), header);

  for (size_t i = 0; i < count; ++i) {
    const auto cells = split(rows[1 + i], ',');
    ASSERT_EQ(cells.size(), header.size()) << rows[1 + i];
    EXPECT_EQ(std::stod(cells[0]), static_cast<double>(i) / rate);
    for (int k = 0; k < model.nq; ++k) {
      const int j = model.joint_index(order[k]);
      EXPECT_EQ(std::stod(cells[1 + k]), s[i].q[j]);
      EXPECT_EQ(std::stod(cells[1 + model.nq + k]), s[i].qd[j]);
      EXPECT_EQ(std::stod(cells[1 + 2 * model.nq + k]), s[i].qdd[j]);
      EXPECT_EQ(std::stod(cells[1 + 3 * model.nq + k]), s[i].u[j]);
    }
    const size_t w = 1 + 4 * model.nq;
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(std::stod(cells[w + c]), s[i].base_wrench[3 + c]);  // force
      EXPECT_EQ(std::stod(cells[w + 3 + c]), s[i].base_wrench[c]);  // moment
    }
    EXPECT_EQ(std::stod(cells[w + 6]), s[i].cop_x);
    EXPECT_EQ(std::stod(cells[w + 7]), s[i].cop_y);
    ASSERT_TRUE(std::isfinite(s[i].power));  // HRP-2 has actuator data
    EXPECT_EQ(std::stod(cells[w + 8]), s[i].power);
  }
}

TEST(Export, CsvLeavesUndefinedCopAndPowerEmpty) {
  auto s = kick().sample(10.0);
  s[1].cop_x = s[1].cop_y = s[1].power = std::numeric_limits<double>::quiet_NaN();
  const auto rows = lines_of(write("csv", 10.0, s).at(0));
  const auto cells = split(rows[2], ',');
  ASSERT_GE(cells.size(), 3u);
  EXPECT_EQ(cells[cells.size() - 1], "");
  EXPECT_EQ(cells[cells.size() - 2], "");
  EXPECT_EQ(cells[cells.size() - 3], "");
  EXPECT_EQ(rows[2].find("nan"), std::string::npos);
}

/// KDL's forward kinematics of the URDF as written (rooted at BODY): each link's frame in BODY's.
class KdlKinematics {
 public:
  explicit KdlKinematics(const std::string& urdf) {
    if (!kdl_parser::treeFromFile(urdf, tree_)) throw std::runtime_error("kdl_parser failed on " + urdf);
    for (const auto& [name, el] : tree_.getSegments()) {
      const KDL::Joint& j = GetTreeElementSegment(el).getJoint();
      if (j.getType() != KDL::Joint::None) index_[j.getName()] = GetTreeElementQNr(el);
    }
    solver_ = std::make_unique<KDL::TreeFkSolverPos_recursive>(tree_);
  }
  /// Pose (R, p) of `link` in the tree root's frame at the joint values q_by_name.
  Pose frame(const std::map<std::string, double>& q_by_name, const std::string& link) {
    KDL::JntArray q(tree_.getNrOfJoints());
    for (const auto& [name, i] : index_) q(i) = q_by_name.at(name);
    KDL::Frame f;
    if (solver_->JntToCart(q, f, link) < 0) throw std::runtime_error("KDL FK failed for " + link);
    Pose X;
    for (int r = 0; r < 3; ++r) {
      X.p[r] = f.p[r];
      for (int c = 0; c < 3; ++c) X.R(r, c) = f.M(r, c);
    }
    return X;
  }
  std::string root() const { return tree_.getRootSegment()->first; }

 private:
  KDL::Tree tree_;
  std::map<std::string, int> index_;
  std::unique_ptr<KDL::TreeFkSolverPos_recursive> solver_;
};

TEST(Export, SeqplayFilesHoldTheJointsTheWaistPoseFromKdlAndTheZmpFromTheBaseWrench) {
  const double rate = 200.0;
  const auto s = kick().sample(rate);
  const problem::Case& c = kick().c;
  const auto files = write("seqplay", rate, s);
  ASSERT_EQ(files.size(), 4u);
  const auto pos = seqplay_rows(files[0]), zmp = seqplay_rows(files[1]), waist = seqplay_rows(files[2]),
             hip = seqplay_rows(files[3]);
  const std::vector<std::string> order = urdf_file_joint_order(c.urdf);
  const double tf = kick().problem.tf(kick().x.data());
  const size_t count = static_cast<size_t>(std::floor(tf * rate)) + 1;
  for (const auto* f : {&pos, &zmp, &waist, &hip}) ASSERT_EQ(f->size(), count);

  KdlKinematics kdl(c.urdf);
  EXPECT_EQ(kdl.root(), "BODY");
  const Model& model = kick().model;
  double worst_zmp = 0.0, worst_p = 0.0, worst_R = 0.0;
  for (size_t i = 0; i < count; ++i) {
    // Each line: the time, then the values (hrpsys's interpolator::load).
    for (const auto* f : {&pos, &zmp, &waist, &hip}) EXPECT_EQ((*f)[i].at(0), static_cast<double>(i) / rate);
    ASSERT_EQ(pos[i].size(), order.size() + 1);
    ASSERT_EQ(zmp[i].size(), 4u);
    ASSERT_EQ(waist[i].size(), 7u);
    ASSERT_EQ(hip[i].size(), 4u);
    std::map<std::string, double> q_by_name;
    for (size_t k = 0; k < order.size(); ++k) {
      const double q = s[i].q[model.joint_index(order[k])];
      EXPECT_EQ(pos[i][1 + k], q) << order[k];
      q_by_name[order[k]] = pos[i][1 + k];
    }
    // .hip is .waist's roll, pitch, yaw.
    for (int k = 0; k < 3; ++k) EXPECT_EQ(hip[i][1 + k], waist[i][4 + k]);

    // The waist (BODY) in the floor frame: the support foot's frame moved down by z_surf.
    const Pose X_body_foot = kdl.frame(q_by_name, c.support_link);
    const Pose X_foot_body = X_body_foot.inverse();
    const Vector3 p_floor_body = X_foot_body.p + Vector3(0.0, 0.0, c.z_surf);
    const Matrix3 R_waist = rotation_from_rpy(waist[i][4], waist[i][5], waist[i][6]);
    worst_p = std::max(worst_p, (Vector3(waist[i][1], waist[i][2], waist[i][3]) - p_floor_body).norm());
    worst_R = std::max(worst_R, (R_waist - X_foot_body.R).norm());

    // The ZMP: the point p of the sole plane (z = −z_surf in the support frame) about which the
    // wrench's moment has no horizontal part, n − p × f = (0, 0, ·): two linear equations in p_x, p_y.
    const Vector3 n = s[i].base_wrench.head<3>(), f = s[i].base_wrench.tail<3>();
    const double h = c.z_surf;
    // (p × f)_x = p_y f_z + h f_y, (p × f)_y = −h f_x − p_x f_z, with p_z = −h.
    Eigen::Matrix2d A;
    A << 0.0, f.z(), -f.z(), 0.0;
    const Eigen::Vector2d b(n.x() - h * f.y(), n.y() + h * f.x());
    const Eigen::Vector2d pxy = A.partialPivLu().solve(b);
    const Vector3 p_cop(pxy.x(), pxy.y(), -h);
    ASSERT_NEAR((n - p_cop.cross(f)).head<2>().norm(), 0.0, 1e-9 * n.norm());
    // In the waist frame, from the .waist pose (floor frame: the CoP is at z = 0 there).
    const Vector3 p_cop_floor = p_cop + Vector3(0.0, 0.0, h);
    const Vector3 p_waist_floor(waist[i][1], waist[i][2], waist[i][3]);
    const Vector3 expected = R_waist.transpose() * (p_cop_floor - p_waist_floor);
    worst_zmp = std::max(worst_zmp, (Vector3(zmp[i][1], zmp[i][2], zmp[i][3]) - expected).norm());
    EXPECT_NEAR(p_cop_floor.z(), 0.0, 1e-15);
  }
  // Two double-precision routes over a 7-link chain agree to ~1e-15 m; the written numbers are exact.
  EXPECT_LT(worst_p, 1e-9);
  EXPECT_LT(worst_R, 1e-9);
  EXPECT_LT(worst_zmp, 1e-9);
  // The motion moves the waist, so the checks above check something.
  EXPECT_GT(std::abs(waist.front()[1] - waist.back()[1]) + std::abs(waist.front()[6] - waist.back()[6]), 1e-3);
}

TEST(Export, SeqplayRefusesASampleWithoutZmp) {
  auto s = kick().sample(20.0);
  s[3].cop_x = std::numeric_limits<double>::quiet_NaN();
  try {
    write("seqplay", 20.0, s);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no ZMP at t = 0.15 s"), std::string::npos) << e.what();
  }
}

TEST(Export, JointTrajectoryYamlRoundTripsThroughYamlCpp) {
  const double rate = 30.0;  // 1/30 s is no whole number of nanoseconds
  const auto s = kick().sample(rate);
  const Model& model = kick().model;
  const std::string text = write("joint-trajectory", rate, s).at(0);
  const YAML::Node y = YAML::Load(text);
  EXPECT_EQ(y["header"]["stamp"]["sec"].as<int>(), 0);
  EXPECT_EQ(y["header"]["stamp"]["nanosec"].as<int>(), 0);
  EXPECT_EQ(y["header"]["frame_id"].as<std::string>(), "");
  const std::vector<std::string> order = urdf_file_joint_order(kick().c.urdf);
  EXPECT_EQ(y["joint_names"].as<std::vector<std::string>>(), order);
  const YAML::Node points = y["points"];
  ASSERT_EQ(points.size(), s.size());
  for (size_t i = 0; i < s.size(); ++i) {
    const YAML::Node p = points[i];
    for (const auto& [key, v] : {std::pair<const char*, const Eigen::VectorXd*>{"positions", &s[i].q},
                                 {"velocities", &s[i].qd},
                                 {"accelerations", &s[i].qdd},
                                 {"effort", &s[i].u}}) {
      const auto values = p[key].as<std::vector<double>>();
      ASSERT_EQ(values.size(), order.size()) << key;
      for (size_t k = 0; k < order.size(); ++k) EXPECT_EQ(values[k], (*v)[model.joint_index(order[k])]) << key;
    }
    const long sec = p["time_from_start"]["sec"].as<long>(), nanosec = p["time_from_start"]["nanosec"].as<long>();
    EXPECT_GE(nanosec, 0);
    EXPECT_LT(nanosec, 1000000000);
    EXPECT_NEAR(static_cast<double>(sec) + 1e-9 * static_cast<double>(nanosec), static_cast<double>(i) / rate, 0.5e-9);
  }
  // Every number is a float to a YAML 1.1 reader too: a '.' in each (no bare "0" or "1e-05").
  const std::regex bare_number(R"re([\[ ,](-?[0-9]+(e[-+][0-9]+)?)[,\]])re");
  const std::string after = text.substr(text.find("- positions:"));
  const std::string first_point = after.substr(0, after.find("time_from_start"));
  std::smatch m;
  EXPECT_FALSE(std::regex_search(first_point, m, bare_number)) << m.str();
  EXPECT_NE(first_point.find("[0.0, "), std::string::npos) << first_point;  // at rest at t = 0
}

}  // namespace
}  // namespace motopt
