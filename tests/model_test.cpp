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

#include "model/errors.hpp"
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
  // Published gear ratios, PROBLEM.md §9.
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
  EXPECT_TRUE(contains(msg, "invalid URDF"));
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

// Fails today: urdfdom logs "Unable to parse component [nan] ..." and then "Malformed parent origin
// element for joint [shoulder]", and the loader keeps only the first console_bridge error
// (src/model/urdf_loader.cpp, CaptureHandler::log), so the joint's name is lost. Enable once the
// loader reports the joint.
TEST(ModelLoaderErrors, NanInJointOriginNamesTheJoint) {
  const std::string msg = input_error_message([&] { load_model(data_path("nan_origin.urdf")); });
  EXPECT_TRUE(contains(msg, "shoulder"));
}

TEST(ModelLoaderErrors, NegativeMassNamesTheFileAndTheLink) {
  const std::string file = data_path("negative_mass.urdf");
  const std::string msg = input_error_message([&] { load_model(file); });
  EXPECT_TRUE(contains(msg, file));
  EXPECT_TRUE(contains(msg, "'arm'"));
  EXPECT_TRUE(contains(msg, "negative mass"));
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

}  // namespace
}  // namespace motopt
