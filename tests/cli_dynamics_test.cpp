// `motopt dynamics` (src/cli/cmd_dynamics.cpp) run as a process: its JSON equals the library's
// inverse dynamics, and bad input gives exit code 2 and one line on stderr.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_util.hpp"
#include "dynamics/rnea.hpp"
#include "model/model.hpp"

namespace motopt {
namespace {

namespace fs = std::filesystem;

// The CLI prints doubles with nlohmann's round-trip precision and runs the same code: the only
// difference is decimal printing and parsing of the state, ~1e-16 relative.
constexpr double kPrintRelTol = 1e-12;
// Default --cr of the dynamics command, s/rad.
constexpr double kDefaultCr = 100.0;

using test::expect_one_line_error;
using test::run_motopt;
using test::RunResult;
using test::slurp;

/// The state file's (q, qd, qdd) in the model's joint order; joints left out are 0.
void read_state(const std::string& file, const Model& model, Eigen::VectorXd& q, Eigen::VectorXd& qd,
                Eigen::VectorXd& qdd) {
  const nlohmann::json doc = nlohmann::json::parse(slurp(std::string(MOTOPT_SOURCE_DIR) + "/" + file));
  q.setZero(model.nq), qd.setZero(model.nq), qdd.setZero(model.nq);
  for (auto [key, target] : {std::pair{"q", &q}, std::pair{"qd", &qd}, std::pair{"qdd", &qdd}})
    if (doc.contains(key))
      for (const auto& [joint, x] : doc[key].items()) (*target)[model.joint_index(joint)] = x.get<double>();
}

/// Runs the command on a state and checks the JSON against dynamics::rnea on the same state.
nlohmann::json expect_matches_library(const std::string& state_file) {
  const RunResult r = run_motopt("dynamics --robot robots/hrp2.urdf --root RLEG_LINK5 --state " + state_file);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  nlohmann::json out;
  try {
    out = nlohmann::json::parse(r.out);
  } catch (const nlohmann::json::parse_error& e) {
    ADD_FAILURE() << "stdout is not JSON: " << e.what() << "\n" << r.out;
    return out;
  }
  for (const char* key : {"robot", "tau_rigid", "tau", "base_wrench"}) EXPECT_TRUE(out.contains(key)) << key;
  for (const char* key : {"link", "force", "moment"}) EXPECT_TRUE(out["base_wrench"].contains(key)) << key;
  EXPECT_EQ(out["robot"], "HRP2");
  EXPECT_EQ(out["base_wrench"]["link"], "RLEG_LINK5");

  const Model model = load_model(std::string(MOTOPT_SOURCE_DIR) + "/robots/hrp2.urdf", std::string("RLEG_LINK5"));
  Eigen::VectorXd q, qd, qdd;
  read_state(state_file, model, q, qd, qdd);
  dynamics::Data data(model);
  dynamics::rnea(model, data, dynamics::JointFriction::from_model(model, kDefaultCr), q, qd, qdd);
  EXPECT_EQ(out["tau_rigid"].size(), 30u);
  EXPECT_EQ(out["tau"].size(), 30u);
  const double scale = std::max(1.0, data.tau.cwiseAbs().maxCoeff());
  for (int k = 0; k < model.nq; ++k) {
    const std::string& j = model.joint_names[k];
    EXPECT_NEAR(out["tau_rigid"][j].get<double>(), data.tau_rigid[k], kPrintRelTol * scale) << j;
    EXPECT_NEAR(out["tau"][j].get<double>(), data.tau[k], kPrintRelTol * scale) << j;
  }
  EXPECT_EQ(out["base_wrench"]["force"].size(), 3u);
  EXPECT_EQ(out["base_wrench"]["moment"].size(), 3u);
  const double wscale = std::max(1.0, data.base_wrench.cwiseAbs().maxCoeff());
  for (int r3 = 0; r3 < 3; ++r3) {
    EXPECT_NEAR(out["base_wrench"]["moment"][r3].get<double>(), data.base_wrench[r3], kPrintRelTol * wscale);
    EXPECT_NEAR(out["base_wrench"]["force"][r3].get<double>(), data.base_wrench[3 + r3], kPrintRelTol * wscale);
  }
  return out;
}

TEST(CliDynamics, PrintsTorquesAndBaseWrenchAndTheForceAtRestIsTheWeight) {
  const nlohmann::json out = expect_matches_library("tests/data/hrp2_half_sitting_state.json");
  if (HasFailure()) return;
  const double weight = 58.0 * dynamics::kGravity;  // robots/README.md: 58.0 kg
  // At rest the environment carries the weight exactly, up to rounding over 31 bodies.
  constexpr double kWeightRelTol = 1e-9;
  EXPECT_NEAR(out["base_wrench"]["force"][0].get<double>(), 0.0, kWeightRelTol * weight);
  EXPECT_NEAR(out["base_wrench"]["force"][1].get<double>(), 0.0, kWeightRelTol * weight);
  EXPECT_NEAR(out["base_wrench"]["force"][2].get<double>(), weight, kWeightRelTol * weight);
  for (const auto& [j, tau] : out["tau"].items()) EXPECT_EQ(tau, out["tau_rigid"][j]) << j << ": no friction at rest";
}

TEST(CliDynamics, MovingStateAddsFrictionOfEq12WithTheDefaultCr) {
  const nlohmann::json out = expect_matches_library("tests/data/hrp2_moving_state.json");
  if (HasFailure()) return;
  const Model model = load_model(std::string(MOTOPT_SOURCE_DIR) + "/robots/hrp2.urdf", std::string("RLEG_LINK5"));
  // RLEG_JOINT3 (knee) moves at 0.8 rad/s; ud = 1.4 N·m, uv = 0 (robots/README.md).
  const double ud = model.ud[model.joint_index("RLEG_JOINT3")];
  EXPECT_DOUBLE_EQ(ud, 1.4);
  EXPECT_NEAR(out["tau"]["RLEG_JOINT3"].get<double>() - out["tau_rigid"]["RLEG_JOINT3"].get<double>(),
              (2.0 * ud / std::numbers::pi) * std::atan(kDefaultCr * 0.8), kPrintRelTol * 100.0);  // |tau| < 100 N·m
}

TEST(CliDynamicsErrors, UnknownJointInTheStateFile) {
  expect_one_line_error(
      run_motopt("dynamics --robot robots/hrp2.urdf --root RLEG_LINK5 --state tests/data/state_unknown_joint.json"),
      "RLEG_KNEE");
}

TEST(CliDynamicsErrors, StringWhereANumberIsExpected) {
  const RunResult r =
      run_motopt("dynamics --robot robots/hrp2.urdf --root RLEG_LINK5 --state tests/data/state_non_finite.json");
  expect_one_line_error(r, "expected a finite number");
  EXPECT_NE(r.err.find("q.RLEG_JOINT3"), std::string::npos) << r.err;
}

TEST(CliDynamicsErrors, NullWhereANumberIsExpected) {
  const RunResult r = run_motopt("dynamics --robot robots/hrp2.urdf --state tests/data/state_null_value.json");
  expect_one_line_error(r, "expected a finite number");
  EXPECT_NE(r.err.find("qd.RLEG_JOINT3"), std::string::npos) << r.err;
}

TEST(CliDynamicsErrors, MissingStateFile) {
  expect_one_line_error(run_motopt("dynamics --robot robots/hrp2.urdf --state tests/data/no_such_state.json"),
                        "tests/data/no_such_state.json");
}

TEST(CliDynamicsErrors, MissingUrdfFile) {
  expect_one_line_error(
      run_motopt("dynamics --robot robots/no_such_robot.urdf --state tests/data/hrp2_half_sitting_state.json"),
      "robots/no_such_robot.urdf");
}

TEST(CliDynamicsErrors, MalformedUrdf) {
  expect_one_line_error(
      run_motopt("dynamics --robot tests/data/malformed_xml.urdf --state tests/data/hrp2_half_sitting_state.json"),
      "tests/data/malformed_xml.urdf");
}

TEST(CliDynamicsErrors, UnknownRootLink) {
  expect_one_line_error(run_motopt("dynamics --robot robots/hrp2.urdf --root RLEG_SOLE --state "
                                   "tests/data/hrp2_half_sitting_state.json"),
                        "RLEG_SOLE");
}

}  // namespace
}  // namespace motopt
