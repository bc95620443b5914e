// URDF loader (src/model/urdf_loader.cpp): joints, tree structure, fixed-joint merging, actuator
// sidecar, and the InputError of every kind of bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include <unistd.h>

#include <filesystem>

#include "cli_util.hpp"
#include "model/errors.hpp"
#include "model/limits.hpp"
#include "model/model.hpp"
#include "test_util.hpp"

namespace motopt {
namespace {

std::string data_path(const std::string& file) { return std::string(MOTOPT_SOURCE_DIR) + "/tests/data/" + file; }

// Sums of a few masses written with ≤ 6 significant digits: exact to ~1e-14.
constexpr double kMassTol = 1e-9;
// Poses composed from one or two URDF origins: ~1e-16.
constexpr double kPoseTol = 1e-12;
// A limit converted from degrees to 6 significant digits, read back from the URDF text: exact.
constexpr double kParsedValueTol = 1e-12;
// A normalized axis: |a| = 1 to a few ulps.
constexpr double kUnitTol = 1e-15;

/// Names of the URDF's movable joints, read from the file text (independently of urdfdom).
std::set<std::string> movable_joints_in_file(const std::string& urdf) {
  std::ifstream in(urdf);
  std::stringstream text;
  text << in.rdbuf();
  const std::string s = text.str();
  const std::regex joint_re(R"re(<joint\s+name="([^"]+)"\s+type="(revolute|continuous)")re");
  std::set<std::string> names;
  for (auto it = std::sregex_iterator(s.begin(), s.end(), joint_re); it != std::sregex_iterator(); ++it)
    names.insert((*it)[1].str());
  return names;
}

TEST(ModelLoader, Hrp2HasThirtyJointsNamedAsInTheUrdf) {
  const std::string urdf = test::robot_path("hrp2.urdf");
  const std::set<std::string> in_file = movable_joints_in_file(urdf);
  ASSERT_EQ(in_file.size(), 30u);
  for (const std::optional<std::string>& root : {std::optional<std::string>{}, std::optional<std::string>("RLEG_LINK5")}) {
    const Model model = load_model(urdf, root);
    EXPECT_EQ(model.nq, 30);
    EXPECT_EQ(model.name, "HRP2");
    EXPECT_EQ(model.root_link, root.value_or("BODY"));
    const std::set<std::string> loaded(model.joint_names.begin(), model.joint_names.end());
    EXPECT_EQ(loaded, in_file);
    EXPECT_EQ(model.joint_names.size(), loaded.size()) << "a joint appears twice";
    for (int k = 0; k < model.nq; ++k) EXPECT_EQ(model.joint_index(model.joint_names[k]), k);
    EXPECT_THROW(model.joint_index("NO_SUCH_JOINT"), InputError);
  }
}

struct LoadCase {
  std::string urdf;  // absolute path
  std::string root;  // empty = URDF root
};

std::vector<LoadCase> structure_cases() {
  return {{test::robot_path("hrp2.urdf"), ""},       {test::robot_path("hrp2.urdf"), "RLEG_LINK5"},
          {test::robot_path("hrp2.urdf"), "LARM_LINK6"}, {test::robot_path("tree.urdf"), ""},
          {test::robot_path("tree.urdf"), "l3"},      {test::robot_path("tree.urdf"), "tool"},
          {data_path("chain3.urdf"), "l3"}};
}

Model load_case(const LoadCase& c) {
  return load_model(c.urdf, c.root.empty() ? std::nullopt : std::optional<std::string>(c.root));
}

TEST(ModelLoader, JointsAreOrderedParentsBeforeChildren) {
  for (const auto& c : structure_cases()) {
    const Model model = load_case(c);
    SCOPED_TRACE(c.urdf + " rooted at " + model.root_link);
    ASSERT_EQ(static_cast<int>(model.parent.size()), model.nq);
    int root_children = 0;
    for (int k = 0; k < model.nq; ++k) {
      EXPECT_LT(model.parent[k], k) << model.joint_names[k];
      EXPECT_GE(model.parent[k], -1) << model.joint_names[k];
      root_children += model.parent[k] == -1;
    }
    EXPECT_GE(root_children, 1);
    for (int k = 0; k < model.nq; ++k) EXPECT_NEAR(model.axis[k].norm(), 1.0, kUnitTol) << model.joint_names[k];
  }
}

TEST(ModelLoader, RelatedIsSymmetricAndConsistentWithSupportAndSubtree) {
  for (const auto& c : structure_cases()) {
    const Model model = load_case(c);
    SCOPED_TRACE(c.urdf + " rooted at " + model.root_link);
    const int n = model.nq;
    ASSERT_EQ(model.related.rows(), n);
    ASSERT_EQ(model.related.cols(), n);
    for (int k = 0; k < n; ++k) {
      // support[k]: the chain root → k, each entry the parent of the next.
      const auto& sup = model.support[k];
      ASSERT_FALSE(sup.empty());
      EXPECT_EQ(sup.back(), k);
      EXPECT_EQ(model.parent[sup.front()], -1);
      for (size_t i = 1; i < sup.size(); ++i) EXPECT_EQ(model.parent[sup[i]], sup[i - 1]);
      // subtree[k]: ascending, k first, exactly the joints whose support contains k.
      const auto& sub = model.subtree[k];
      EXPECT_TRUE(std::is_sorted(sub.begin(), sub.end()));
      ASSERT_FALSE(sub.empty());
      EXPECT_EQ(sub.front(), k);
      for (int j = 0; j < n; ++j) {
        const bool k_supports_j = std::count(model.support[j].begin(), model.support[j].end(), k) > 0;
        EXPECT_EQ(std::count(sub.begin(), sub.end(), j) > 0, k_supports_j) << k << " " << j;
        const bool j_supports_k = std::count(sup.begin(), sup.end(), j) > 0;
        EXPECT_EQ(model.related(k, j), model.related(j, k)) << k << " " << j;
        EXPECT_EQ(model.related(k, j), k_supports_j || j_supports_k) << k << " " << j;
      }
    }
  }
}

TEST(ModelLoader, ReRootingReversesExactlyTheJointsOnThePathToTheNewRoot) {
  const Model model = load_model(test::robot_path("hrp2.urdf"), std::string("RLEG_LINK5"));
  const std::set<std::string> path = {"RLEG_JOINT0", "RLEG_JOINT1", "RLEG_JOINT2",
                                      "RLEG_JOINT3", "RLEG_JOINT4", "RLEG_JOINT5"};
  for (int k = 0; k < model.nq; ++k) EXPECT_EQ(model.reversed[k], path.count(model.joint_names[k]) > 0) << model.joint_names[k];
  // The foot body is the root; the chain from it is ankle roll first, hip yaw last.
  EXPECT_EQ(model.links[model.link_index("RLEG_LINK5")].body, -1);
  EXPECT_EQ(model.joint_names[model.links[model.link_index("RLEG_LINK4")].body], "RLEG_JOINT5");
  EXPECT_EQ(model.joint_names[model.links[model.link_index("BODY")].body], "RLEG_JOINT0");
  // Limits keep their URDF meaning on reversed joints.
  const int knee = model.joint_index("RLEG_JOINT3");
  EXPECT_NEAR(model.q_min[knee], -0.0349066, kParsedValueTol);
  EXPECT_NEAR(model.q_max[knee], 2.61799, kParsedValueTol);
  EXPECT_NEAR(model.root_inertia.mass, 1.5, kMassTol) << "the foot is the root body";
}

TEST(ModelLoader, TreeFixedJointChildIsMergedIntoItsParentBody) {
  const Model model = load_model(test::robot_path("tree.urdf"));
  EXPECT_EQ(model.nq, 8);
  EXPECT_EQ(std::count(model.joint_names.begin(), model.joint_names.end(), "tool_fixed"), 0);
  const LinkFrame& tool = model.links[model.link_index("tool")];
  const LinkFrame& l6 = model.links[model.link_index("l6")];
  EXPECT_EQ(tool.body, l6.body);
  EXPECT_EQ(tool.body, model.joint_index("j6"));
  // tool_fixed's <origin xyz="0.05 0.02 -0.15" rpy="0.4 -0.2 0.9"> in l6, whose frame is the body's.
  EXPECT_LT((l6.X_body_link.p).norm(), kPoseTol);
  EXPECT_LT((tool.X_body_link.p - Vector3(0.05, 0.02, -0.15)).cwiseAbs().maxCoeff(), kPoseTol);
  const Matrix3 R_l6_tool = (Eigen::AngleAxisd(0.9, Vector3::UnitZ()) * Eigen::AngleAxisd(-0.2, Vector3::UnitY()) *
                             Eigen::AngleAxisd(0.4, Vector3::UnitX())).toRotationMatrix();
  EXPECT_LT((tool.X_body_link.R - R_l6_tool).cwiseAbs().maxCoeff(), kPoseTol);
  // The body of j6 carries l6 (0.9 kg) and tool (0.3 kg).
  EXPECT_NEAR(model.inertia[model.joint_index("j6")].mass, 1.2, kMassTol);
  EXPECT_NEAR(model.total_mass(), 13.1, kMassTol);
  EXPECT_EQ(model.links.size(), 10u) << "every URDF link is a frame, tool included";
}

TEST(ModelLoader, TotalMassIsTheSumOfTheUrdfMassesForEveryRoot) {
  for (const std::string root : {"BODY", "RLEG_LINK5", "HEAD_LINK1"})
    EXPECT_NEAR(load_model(test::robot_path("hrp2.urdf"), root).total_mass(), 58.0, kMassTol) << root;
  for (const std::string root : {"base", "l3", "tool"})
    EXPECT_NEAR(load_model(test::robot_path("tree.urdf"), root).total_mass(), 13.1, kMassTol) << root;
}

TEST(ModelLoader, Hrp2SidecarKemIsTorqueConstantTimesGearRatio) {
  const Model model = load_model(test::robot_path("hrp2.urdf"));
  ASSERT_TRUE(model.has_actuators);
  EXPECT_EQ(model.actuators_path, default_actuators_path(test::robot_path("hrp2.urdf")));
  ASSERT_EQ(static_cast<int>(model.actuators.size()), model.nq);
  // Published gear ratios (robots/README.md).
  const std::map<std::string, double> gear = {
      {"LEG_JOINT0", 384}, {"LEG_JOINT1", 240}, {"LEG_JOINT2", 180}, {"LEG_JOINT3", 200}, {"LEG_JOINT4", 180},
      {"LEG_JOINT5", 100}, {"ARM_JOINT0", 219}, {"ARM_JOINT1", 231}, {"ARM_JOINT2", 267}, {"ARM_JOINT3", 250},
      {"ARM_JOINT4", 145}, {"ARM_JOINT5", 350}, {"ARM_JOINT6", 200}, {"CHEST_JOINT0", 208},
      {"CHEST_JOINT1", 382}, {"HEAD_JOINT0", 100}, {"HEAD_JOINT1", 100}};
  for (int k = 0; k < model.nq; ++k) {
    const std::string& name = model.joint_names[k];
    const std::string key = name.rfind("CHEST", 0) == 0 || name.rfind("HEAD", 0) == 0 ? name : name.substr(1);
    const Actuator& a = model.actuators[k];
    EXPECT_EQ(a.gear_ratio, gear.at(key)) << name;
    EXPECT_DOUBLE_EQ(a.kem(), a.torque_constant * a.gear_ratio) << name;
    EXPECT_GT(a.winding_resistance, 0.0) << name;
  }
  // robots/README.md: knee k_t 0.065 × 200 = 13 N·m/A; head 0.025 × 100 = 2.5 N·m/A.
  EXPECT_DOUBLE_EQ(model.actuators[model.joint_index("RLEG_JOINT3")].kem(), 13.0);
  EXPECT_DOUBLE_EQ(model.actuators[model.joint_index("HEAD_JOINT0")].kem(), 2.5);
}

TEST(ModelLoader, UrdfWithoutSidecarLoadsWithoutActuators) {
  const Model model = load_model(data_path("chain3.urdf"));
  EXPECT_FALSE(model.has_actuators);
  EXPECT_TRUE(model.actuators_path.empty());
}

// ---------------------------------------------------------------------------------------------
// Bad input: InputError whose message names the file and the offending element.

/// The message of the InputError that `load` throws; a test failure when it throws nothing.
template <class F>
std::string input_error_message(F&& load) {
  try {
    load();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected motopt::InputError";
  return {};
}

/// `text` contains `part`, with both in the failure message.
::testing::AssertionResult contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "\"" << text << "\" does not contain \"" << part << "\"";
}

TEST(ModelLoaderErrors, MissingUrdfFileNamesTheFile) {
  const std::string file = data_path("does_not_exist.urdf");
  const std::string msg = input_error_message([&] { load_model(file); });
  EXPECT_TRUE(contains(msg, file));
  EXPECT_TRUE(contains(msg, "cannot open"));
}

TEST(ModelLoaderErrors, MalformedXmlNamesTheFile) {
  const std::string file = data_path("malformed_xml.urdf");
  const std::string msg = input_error_message([&] { load_model(file); });
  EXPECT_TRUE(contains(msg, file));
  EXPECT_TRUE(contains(msg, "not well-formed XML"));
}

TEST(ModelLoaderErrors, PrismaticJointNamesTheFileAndTheJoint) {
  const std::string file = data_path("prismatic_joint.urdf");
  const std::string msg = input_error_message([&] { load_model(file); });
  EXPECT_TRUE(contains(msg, file));
  EXPECT_TRUE(contains(msg, "'slider'"));
}

TEST(ModelLoaderErrors, UnknownRootLinkNamesTheFileAndTheLink) {
  const std::string file = test::robot_path("hrp2.urdf");
  const std::string msg = input_error_message([&] { load_model(file, std::string("RLEG_SOLE")); });
  EXPECT_TRUE(contains(msg, file));
  EXPECT_TRUE(contains(msg, "'RLEG_SOLE'"));
}

TEST(ModelLoaderErrors, NanInJointOriginNamesTheFileAndTheValue) {
  const std::string file = data_path("nan_origin.urdf");
  const std::string msg = input_error_message([&] { load_model(file); });
  EXPECT_TRUE(contains(msg, file));
  EXPECT_TRUE(contains(msg, "nan"));
}

TEST(ModelLoaderErrors, NanInJointOriginNamesTheJoint) {
  const std::string msg = input_error_message([&] { load_model(data_path("nan_origin.urdf")); });
  EXPECT_TRUE(contains(msg, "shoulder"));
}

TEST(ModelLoaderErrors, NegativeMassNamesTheFileAndTheLink) {
  const std::string file = data_path("negative_mass.urdf");
  const std::string msg = input_error_message([&] { load_model(file); });
  EXPECT_TRUE(contains(msg, file));
  EXPECT_TRUE(contains(msg, "link 'arm' inertial/mass"));
  EXPECT_TRUE(contains(msg, "\"-1\""));
}

TEST(ModelLoaderErrors, SidecarUnknownKeyNamesTheSidecarAndTheKey) {
  const std::string sidecar = data_path("planar2_unknown_key.actuators.toml");
  const std::string msg =
      input_error_message([&] { load_model(test::robot_path("planar2.urdf"), std::nullopt, sidecar); });
  EXPECT_TRUE(contains(msg, sidecar));
  EXPECT_TRUE(contains(msg, "joints.joint2.gear_efficiency"));
  EXPECT_TRUE(contains(msg, "unknown key"));
}

TEST(ModelLoaderErrors, SidecarMissingAJointNamesTheSidecarAndTheJoint) {
  const std::string sidecar = data_path("planar2_missing_joint.actuators.toml");
  const std::string msg =
      input_error_message([&] { load_model(test::robot_path("planar2.urdf"), std::nullopt, sidecar); });
  EXPECT_TRUE(contains(msg, sidecar));
  EXPECT_TRUE(contains(msg, "'joint2'"));
}

TEST(ModelLoaderErrors, SidecarNamingAnUnknownJointNamesTheSidecarAndTheJoint) {
  const std::string sidecar = data_path("planar2_unknown_joint.actuators.toml");
  const std::string msg =
      input_error_message([&] { load_model(test::robot_path("planar2.urdf"), std::nullopt, sidecar); });
  EXPECT_TRUE(contains(msg, sidecar));
  EXPECT_TRUE(contains(msg, "joints.elbow"));
}

TEST(ModelLoaderErrors, MissingExplicitSidecarNamesTheSidecar) {
  const std::string sidecar = data_path("does_not_exist.actuators.toml");
  const std::string msg =
      input_error_message([&] { load_model(test::robot_path("planar2.urdf"), std::nullopt, sidecar); });
  EXPECT_TRUE(contains(msg, sidecar));
}


// ---------------------------------------------------------------------------------------------
// Strict URDF reading (urdf_check.cpp): every number, the tree, the file itself.

/// A fresh directory for the URDFs a test writes, removed at the end of the test.
class UrdfStrict : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("motopt_urdf_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) const {
    const std::string path = (dir_ / name).string();
    std::ofstream(path, std::ios::binary) << text;
    return path;
  }

  std::filesystem::path dir_;
};

// One revolute joint, every numeric element once; the cases below replace one piece of it.
const std::string kValidUrdf = R"(<?xml version="1.0"?>
<robot name="t">
  <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
  <link name="base"/>
  <joint name="hip" type="revolute">
    <parent link="base"/><child link="thigh"/>
    <origin xyz="0 0 0.5" rpy="0 0 0.1"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="5"/>
    <dynamics damping="0.1" friction="0.2"/>
  </joint>
  <link name="thigh">
    <inertial>
      <origin xyz="0 0 -0.1" rpy="0.2 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.015"/>
    </inertial>
    <visual><origin xyz="0 0 -0.1"/><geometry><box size="0.1 0.1 0.3"/></geometry></visual>
    <collision><geometry><cylinder radius="0.05" length="0.3"/></geometry></collision>
  </link>
</robot>
)";

struct Edit {
  std::string from, to;                 // the first `from` in kValidUrdf becomes `to`
  std::vector<std::string> expected;    // substrings of the error besides the file name
};

std::string edited(const Edit& e) {
  std::string s = kValidUrdf;
  const size_t at = s.find(e.from);
  EXPECT_NE(at, std::string::npos) << e.from;
  if (at != std::string::npos) s.replace(at, e.from.size(), e.to);
  return s;
}

TEST_F(UrdfStrict, ValidFixtureLoads) {
  const Model model = load_model(write("valid.urdf", kValidUrdf));
  EXPECT_EQ(model.nq, 1);
  EXPECT_NEAR(model.total_mass(), 1.0, kMassTol);
}

TEST_F(UrdfStrict, EveryBadNumberNamesTheFileTheElementAndTheAttribute) {
  const std::string inertia = "link 'thigh' inertial/inertia";
  const std::string origin = "joint 'hip' origin";
  const std::string limit = "joint 'hip' limit";
  const std::vector<Edit> edits = {
      {"iyy=\"0.02\"", "iyy=\"nan\"", {inertia, "'iyy'", "\"nan\"", "not a finite number"}},
      {"iyy=\"0.02\"", "iyy=\"inf\"", {inertia, "'iyy'", "not a finite number"}},
      {"iyy=\"0.02\"", "iyy=\"-infinity\"", {inertia, "'iyy'", "not a finite number"}},
      {"iyy=\"0.02\"", "iyy=\"\"", {inertia, "'iyy'", "empty"}},
      {"iyy=\"0.02\"", "iyy=\"0.02abc\"", {inertia, "'iyy'", "not a number"}},
      {"iyy=\"0.02\"", "iyy=\"abc\"", {inertia, "'iyy'", "not a number"}},
      {"iyy=\"0.02\"", "iyy=\"0.02 0.02\"", {inertia, "'iyy'", "expected 1 number"}},
      {"iyy=\"0.02\"", "iyy=\"0x1p-6\"", {inertia, "'iyy'", "not a number"}},
      {"iyy=\"0.02\" ", "", {inertia, "missing attribute 'iyy'"}},
      {"ixz=\"0\"", "ixz=\"1e400\"", {inertia, "'ixz'", "range of a double"}},
      {"<mass value=\"1\"/>", "<mass value=\"NaN\"/>", {"link 'thigh' inertial/mass", "'value'"}},
      {"<mass value=\"1\"/>", "<mass/>", {"link 'thigh' inertial/mass", "'value'"}},
      {"<mass value=\"1\"/>", "", {"link 'thigh' inertial", "<mass>"}},
      {"xyz=\"0 0 -0.1\" rpy", "xyz=\"0 0 nan\" rpy", {"link 'thigh' inertial/origin", "'xyz'"}},
      {"rpy=\"0.2 0 0\"", "rpy=\"0.2 0\"", {"link 'thigh' inertial/origin", "'rpy'", "expected 3 numbers, got 2"}},
      {"xyz=\"0 0 0.5\"", "xyz=\"0 nan 0\"", {origin, "'xyz'"}},
      {"xyz=\"0 0 0.5\"", "xyz=\"0 0\"", {origin, "'xyz'", "expected 3 numbers"}},
      {"xyz=\"0 0 0.5\"", "xyz=\"0 0 0.5 1\"", {origin, "'xyz'", "expected 3 numbers"}},
      {"xyz=\"0 0 0.5\"", "xyz=\"0,0,0.5\"", {origin, "'xyz'"}},
      {"rpy=\"0 0 0.1\"", "rpy=\"0 0 1.0abc\"", {origin, "'rpy'", "not a number"}},
      {"<axis xyz=\"0 1 0\"/>", "<axis xyz=\"0 inf 0\"/>", {"joint 'hip' axis", "'xyz'"}},
      {"<axis xyz=\"0 1 0\"/>", "<axis xyz=\"0 1\"/>", {"joint 'hip' axis", "'xyz'"}},
      {"lower=\"-1\"", "lower=\"nan\"", {limit, "'lower'"}},
      {"lower=\"-1\" ", "", {limit, "missing attribute 'lower'"}},
      {"upper=\"1\"", "upper=\"1x\"", {limit, "'upper'"}},
      {"effort=\"10\"", "effort=\"inf\"", {limit, "'effort'"}},
      {"effort=\"10\"", "effort=\"0\"", {limit, "'effort'", "not in (0, "}},
      {"velocity=\"5\"", "velocity=\"-5\"", {limit, "'velocity'"}},
      {"velocity=\"5\"", "velocity=\"\"", {limit, "'velocity'", "empty"}},
      {"damping=\"0.1\"", "damping=\"nan\"", {"joint 'hip' dynamics", "'damping'"}},
      {"friction=\"0.2\"", "friction=\"-0.2\"", {"joint 'hip' dynamics", "'friction'"}},
      {"<box size=\"0.1 0.1 0.3\"/>", "<box size=\"0.1 0.1\"/>", {"link 'thigh' visual/geometry/box", "'size'"}},
      {"xyz=\"0 0 -0.1\"/>", "xyz=\"0 0 inf\"/>", {"link 'thigh' visual/origin", "'xyz'"}},
      {"radius=\"0.05\"", "radius=\"nan\"", {"link 'thigh' collision/geometry/cylinder", "'radius'"}},
      {"rgba=\"0.5 0.5 0.5 1\"", "rgba=\"0.5 0.5 nan 1\"", {"material 'grey'/color", "'rgba'"}},
      // urdfdom reads only the first of repeated elements: a second one is an error.
      {"<axis xyz=\"0 1 0\"/>", "<axis xyz=\"0 1 0\"/><axis xyz=\"1 0 0\"/>", {"joint 'hip'", "second <axis>"}},
      {"<mass value=\"1\"/>", "<mass value=\"1\"/><mass value=\"2\"/>", {"link 'thigh' inertial", "second <mass>"}},
  };
  for (size_t i = 0; i < edits.size(); ++i) {
    const Edit& e = edits[i];
    SCOPED_TRACE(e.from + " -> " + e.to);
    const std::string file = write("bad_number_" + std::to_string(i) + ".urdf", edited(e));
    const std::string msg = input_error_message([&] { load_model(file); });
    EXPECT_TRUE(contains(msg, file + ":")) << "file and line";
    for (const auto& part : e.expected) EXPECT_TRUE(contains(msg, part));
  }
}

TEST_F(UrdfStrict, UnphysicalInertiaNamesTheLink) {
  const std::string inertia = R"(<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.015"/>)";
  const std::vector<Edit> edits = {
      // Eigenvalues −1, 3, 1: not positive semi-definite.
      {inertia, R"(<inertia ixx="1" ixy="2" ixz="0" iyy="1" iyz="0" izz="1"/>)", {"not positive semi-definite"}},
      // Principal moments 0.01, 0.01, 0.03: 0.01 + 0.01 < 0.03.
      {inertia, R"(<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.03"/>)", {"triangle inequality"}},
      // The same moments rotated 45° about z (not diagonal).
      {inertia, R"(<inertia ixx="0.02" ixy="0.01" ixz="0" iyy="0.02" iyz="0" izz="0.01"/>)", {"triangle inequality"}},
      {"<mass value=\"1\"/>", "<mass value=\"0\"/>", {"massless"}},
      {"<mass value=\"1\"/>", "<mass value=\"-1e-9\"/>", {"'value'"}},
  };
  for (size_t i = 0; i < edits.size(); ++i) {
    SCOPED_TRACE(edits[i].to);
    const std::string file = write("inertia_" + std::to_string(i) + ".urdf", edited(edits[i]));
    const std::string msg = input_error_message([&] { load_model(file); });
    EXPECT_TRUE(contains(msg, file));
    EXPECT_TRUE(contains(msg, "link 'thigh'"));
    for (const auto& part : edits[i].expected) EXPECT_TRUE(contains(msg, part));
  }
  // A massless link with zero inertia and a point mass (zero inertia, mass > 0) are valid, and so is
  // the equality case λ1 + λ2 = λ3 of a thin plate.
  for (const std::string& ok :
       {std::string(R"(<mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>)"),
        std::string(R"(<mass value="2"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>)"),
        std::string(R"(<mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.03"/>)")}) {
    std::string s = kValidUrdf;
    const size_t a = s.find("<mass"), b = s.find("/>", s.find("<inertia ")) + 2;
    s.replace(a, b - a, ok);
    EXPECT_NO_THROW(load_model(write("inertia_ok.urdf", s))) << ok;
  }
}

TEST_F(UrdfStrict, MagnitudesBeyondTheDocumentedLimitsAreRefused) {
  const std::vector<Edit> edits = {
      {"xyz=\"0 0 0.5\"", "xyz=\"1e200 0 0\"", {"joint 'hip' origin", "'xyz'", "1000 m"}},
      {"xyz=\"0 0 0.5\"", "xyz=\"0 0 1000.5\"", {"joint 'hip' origin", "'xyz'"}},
      {"xyz=\"0 0 -0.1\" rpy", "xyz=\"0 0 -2e3\" rpy", {"link 'thigh' inertial/origin", "'xyz'"}},
      {"rpy=\"0 0 0.1\"", "rpy=\"0 0 1e5\"", {"joint 'hip' origin", "'rpy'"}},
      {"<mass value=\"1\"/>", "<mass value=\"1e6\"/>", {"link 'thigh' inertial/mass", "kg"}},
      {"izz=\"0.015\"", "izz=\"1e9\"", {"link 'thigh' inertial/inertia", "'izz'"}},
      {"<axis xyz=\"0 1 0\"/>", "<axis xyz=\"0 1e200 0\"/>", {"joint 'hip' axis"}},
      {"lower=\"-1\"", "lower=\"-1e300\"", {"joint 'hip' limit", "'lower'"}},
      {"effort=\"10\"", "effort=\"1e300\"", {"joint 'hip' limit", "'effort'"}},
      {"velocity=\"5\"", "velocity=\"1e300\"", {"joint 'hip' limit", "'velocity'"}},
      {"friction=\"0.2\"", "friction=\"1e300\"", {"joint 'hip' dynamics", "'friction'"}},
  };
  for (size_t i = 0; i < edits.size(); ++i) {
    SCOPED_TRACE(edits[i].to);
    const std::string file = write("big_" + std::to_string(i) + ".urdf", edited(edits[i]));
    const std::string msg = input_error_message([&] { load_model(file); });
    EXPECT_TRUE(contains(msg, file));
    for (const auto& part : edits[i].expected) EXPECT_TRUE(contains(msg, part));
  }
  // At the bounds: loads.
  Edit at{"xyz=\"0 0 0.5\"", "xyz=\"0 0 1000\"", {}};
  EXPECT_NO_THROW(load_model(write("at_bound.urdf", edited(at))));
}

/// A robot of the given links (bare) and joints "name:type:parent:child".
std::string robot_text(const std::vector<std::string>& links, const std::vector<std::string>& joints) {
  std::string s = "<robot name=\"topo\">\n";
  for (const auto& l : links) s += "  <link name=\"" + l + "\"/>\n";
  for (const auto& j : joints) {
    std::vector<std::string> f;
    std::stringstream ss(j);
    for (std::string x; std::getline(ss, x, ':');) f.push_back(x);
    s += "  <joint name=\"" + f[0] + "\" type=\"" + f[1] + "\"><parent link=\"" + f[2] + "\"/><child link=\"" + f[3] +
         "\"/>" + (f[1] == "revolute" ? "<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/>" : "") +
         "</joint>\n";
  }
  return s + "</robot>\n";
}

TEST_F(UrdfStrict, NonTreeTopologyIsRefusedNamingTheLinkOrJoint) {
  struct Topo {
    std::string label;
    std::string text;
    std::vector<std::string> expected;
  };
  const std::vector<Topo> cases = {
      {"two parents", robot_text({"base", "a", "b"}, {"j1:revolute:base:a", "j2:revolute:base:b", "j3:revolute:b:a"}),
       {"joint 'j3'", "link 'a'", "'j1'"}},
      {"loop off the root", robot_text({"base", "a", "b"}, {"j1:continuous:a:b", "j2:continuous:b:a"}),
       {"kinematic loop", "link '"}},
      {"loop without root", robot_text({"a", "b", "c"}, {"j1:fixed:a:b", "j2:fixed:b:c", "j3:fixed:c:a"}),
       {"kinematic loop"}},
      {"self loop", robot_text({"base", "a"}, {"j1:fixed:base:a", "j2:fixed:a:a"}), {"joint 'j2'", "link 'a'"}},
      {"missing parent", robot_text({"base", "a"}, {"j1:fixed:nowhere:a"}), {"joint 'j1'", "parent link 'nowhere'"}},
      {"missing child", robot_text({"base"}, {"j1:fixed:base:ghost"}), {"joint 'j1'", "child link 'ghost'"}},
      {"duplicate link", robot_text({"base", "a", "a"}, {"j1:fixed:base:a"}), {"link 'a'", "duplicate"}},
      {"duplicate joint", robot_text({"base", "a", "b"}, {"j1:fixed:base:a", "j1:fixed:base:b"}),
       {"joint 'j1'", "duplicate"}},
      {"two roots", robot_text({"base", "a", "island"}, {"j1:fixed:base:a"}), {"link 'island'", "root", "'base'"}},
      {"no links", robot_text({}, {}), {"no <link>"}},
  };
  for (size_t i = 0; i < cases.size(); ++i) {
    SCOPED_TRACE(cases[i].label);
    const std::string file = write("topo_" + std::to_string(i) + ".urdf", cases[i].text);
    const std::string msg = input_error_message([&] { load_model(file); });
    EXPECT_TRUE(contains(msg, file));
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "one line";
    for (const auto& part : cases[i].expected) EXPECT_TRUE(contains(msg, part));
  }
}

/// A serial chain base → l1 → … → ln of revolute joints j1 … jn.
std::string chain_text(int n) {
  std::string s = "<robot name=\"chain\">\n<link name=\"l0\"/>\n";
  for (int k = 1; k <= n; ++k) {
    const std::string l = "l" + std::to_string(k);
    s += "<link name=\"" + l + "\"><inertial><mass value=\"0.1\"/><inertia ixx=\"1e-4\" ixy=\"0\" ixz=\"0\" "
         "iyy=\"1e-4\" iyz=\"0\" izz=\"1e-4\"/></inertial></link>\n<joint name=\"j" + std::to_string(k) +
         "\" type=\"continuous\"><parent link=\"l" + std::to_string(k - 1) + "\"/><child link=\"" + l +
         "\"/><origin xyz=\"0 0 0.01\"/><axis xyz=\"0 1 0\"/></joint>\n";
  }
  return s + "</robot>\n";
}

TEST_F(UrdfStrict, DeepChainIsRefusedBeforeAnythingRecursesAndTheLimitItselfLoads) {
  // 100,000 joints (27 MB): refused by its size; it died with SIGSEGV in the loader's recursion.
  const std::string deep = write("deep.urdf", chain_text(100000));
  EXPECT_TRUE(contains(input_error_message([&] { load_model(deep); }), deep));
  test::expect_one_line_error(
      test::run_motopt("dynamics --robot " + test::shell_quote(deep) + " --state tests/data/hrp2_half_sitting_state.json"),
      "larger than the limit of 8 MiB");
  // 5,000 joints, within the byte limit: refused by the link count.
  const std::string long_chain = write("long.urdf", chain_text(5000));
  ASSERT_LT(test::slurp(long_chain).size(), static_cast<size_t>(kMaxUrdfBytes));
  const std::string msg = input_error_message([&] { load_model(long_chain); });
  EXPECT_TRUE(contains(msg, long_chain));
  EXPECT_TRUE(contains(msg, "more than " + std::to_string(kMaxLinks) + " links"));
  const Model at_limit = load_model(write("at_limit.urdf", chain_text(kMaxLinks - 1)));
  EXPECT_EQ(at_limit.nq, kMaxLinks - 1);
  EXPECT_EQ(static_cast<int>(at_limit.support.back().size()), kMaxLinks - 1);
}

TEST_F(UrdfStrict, UnusableFilesGiveOneLineNamingTheFile) {
  struct Bad {
    std::string label, path, expected;
  };
  std::filesystem::create_directories(dir_ / "a_directory.urdf");
  std::string nested = "<robot name=\"x\">";  // past TinyXML2's element depth limit
  for (int i = 0; i < 20000; ++i) nested += "<a>";
  nested += "</robot>";
  const std::vector<Bad> cases = {
      {"missing", (dir_ / "missing.urdf").string(), "no such file"},
      {"directory", (dir_ / "a_directory.urdf").string(), "directory"},
      {"empty", write("empty.urdf", ""), "empty"},
      {"blank", write("blank.urdf", " \n\t\n"), "empty"},
      {"not xml", write("text.urdf", "this is not XML\n"), "not well-formed XML"},
      {"binary", write("binary.urdf", std::string("\x00\x01\xff\xfe<<", 6)), "NUL byte"},
      {"unclosed", write("unclosed.urdf", "<robot name=\"x\"><link name=\"a\">\n"), "not well-formed XML"},
      {"no robot", write("norobot.urdf", "<?xml version=\"1.0\"?>\n<model name=\"x\"/>\n"), "<robot>"},
      {"only a declaration", write("decl.urdf", "<?xml version=\"1.0\"?>\n"), "<robot>"},
      {"robot without name", write("noname.urdf", "<robot><link name=\"a\"/></robot>"), "'name'"},
      {"two top-level", write("two.urdf", "<robot name=\"x\"><link name=\"a\"/></robot><robot name=\"y\"/>"), "second"},
      {"deeply nested", write("nested.urdf", nested), "not well-formed XML"},
      {"too large", write("huge.urdf", std::string(kMaxUrdfBytes + 1, ' ')), "larger than the limit of 8 MiB"},
      {"character device", "/dev/zero", "not a regular file"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.label);
    const std::string msg = input_error_message([&] { load_model(c.path); });
    EXPECT_TRUE(contains(msg, c.path));
    EXPECT_TRUE(contains(msg, c.expected));
    // Only the one line reaches stderr: nothing from TinyXML or urdfdom's console_bridge.
    test::expect_one_line_error(test::run_motopt("dynamics --robot " + test::shell_quote(c.path) +
                                                 " --state tests/data/hrp2_half_sitting_state.json"),
                                c.path);
  }
  if (::geteuid() != 0) {  // root reads any file
    const std::string locked = write("locked.urdf", kValidUrdf);
    std::filesystem::permissions(locked, std::filesystem::perms::none);
    EXPECT_TRUE(contains(input_error_message([&] { load_model(locked); }), locked));
  }
}

TEST_F(UrdfStrict, ZeroDofRobotsLoad) {
  const std::string single = write("single.urdf", R"(<robot name="brick"><link name="brick"><inertial>
      <mass value="2"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link></robot>)");
  const Model one = load_model(single);
  EXPECT_EQ(one.nq, 0);
  EXPECT_EQ(one.links.size(), 1u);
  EXPECT_EQ(one.links[0].body, -1);
  EXPECT_NEAR(one.total_mass(), 2.0, kMassTol);
  EXPECT_EQ(one.related.size(), 0);

  std::string fixed_only = robot_text({"base", "a", "b"}, {"f1:fixed:base:a", "f2:fixed:a:b"});
  const Model welded = load_model(write("welded.urdf", fixed_only));
  EXPECT_EQ(welded.nq, 0);
  EXPECT_EQ(welded.links.size(), 3u);
  for (const auto& l : welded.links) EXPECT_EQ(l.body, -1) << l.name;
  // Rooted at a welded link too.
  EXPECT_EQ(load_model(write("welded2.urdf", fixed_only), std::string("b")).root_link, "b");
  // A sidecar for a robot without movable joints needs no [joints] table.
  const std::string sidecar = write("welded.actuators.toml", "[robot]\nurdf = \"welded.urdf\"\n");
  const Model with_sidecar = load_model(write("welded.urdf", fixed_only), std::nullopt, sidecar);
  EXPECT_TRUE(with_sidecar.has_actuators);
  EXPECT_TRUE(with_sidecar.actuators.empty());
}

TEST_F(UrdfStrict, SidecarValuesOutOfRangeNameTheFileLineAndKey) {
  const std::string planar2 = test::slurp(test::robot_path("planar2.actuators.toml"));
  struct SidecarEdit {
    std::string from, to, key;
  };
  const std::vector<SidecarEdit> edits = {
      {"gear_ratio = 160.0", "gear_ratio = 0.0", "joints.joint1.gear_ratio"},
      {"gear_ratio = 160.0", "gear_ratio = -160.0", "joints.joint1.gear_ratio"},
      {"gear_ratio = 160.0", "gear_ratio = 1e9", "joints.joint1.gear_ratio"},
      {"gear_ratio = 160.0", "gear_ratio = nan", "joints.joint1.gear_ratio"},
      {"torque_constant = 0.06", "torque_constant = 0", "joints.joint1.torque_constant"},
      {"torque_constant = 0.06", "torque_constant = 1e300", "joints.joint1.torque_constant"},
      {"winding_resistance = 2.0", "winding_resistance = -2.0", "joints.joint2.winding_resistance"},
      {"winding_resistance = 2.0", "winding_resistance = inf", "joints.joint2.winding_resistance"},
      {"stall_torque = 100.0", "stall_torque = 1e300", "joints.joint2.stall_torque"},
      {"no_load_speed = 18.0", "no_load_speed = 0.0", "joints.joint2.no_load_speed"},
      {"no_load_speed = 18.0", "no_load_speed = 1e12", "joints.joint2.no_load_speed"},
  };
  // The URDF must sit next to it for robot.urdf to name it; the sidecar is passed explicitly.
  for (size_t i = 0; i < edits.size(); ++i) {
    const auto& e = edits[i];
    SCOPED_TRACE(e.to);
    std::string text = planar2;
    const size_t at = text.find(e.from);
    ASSERT_NE(at, std::string::npos);
    text.replace(at, e.from.size(), e.to);
    const std::string sidecar = write("planar2_" + std::to_string(i) + ".actuators.toml", text);
    const std::string msg =
        input_error_message([&] { load_model(test::robot_path("planar2.urdf"), std::nullopt, sidecar); });
    ASSERT_EQ(msg.rfind(sidecar + ":", 0), 0u) << msg;
    EXPECT_TRUE(std::regex_search(msg.substr(sidecar.size()), std::regex("^:[0-9]+: key '" + e.key + "'"))) << msg;
  }
  EXPECT_NO_THROW(load_model(test::robot_path("planar2.urdf"), std::nullopt,
                             write("planar2_ok.actuators.toml", planar2)));
}

}  // namespace
}  // namespace motopt
