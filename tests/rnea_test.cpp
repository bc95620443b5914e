// RNEA against Orocos KDL, closed-form 2-link dynamics, base-wrench physics, re-rooting.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <kdl/treeidsolver_recursive_newton_euler.hpp>
#include <kdl_parser/kdl_parser.hpp>

#include "dynamics/rnea.hpp"
#include "test_util.hpp"

namespace motopt {
namespace {

using dynamics::Data;
using dynamics::JointFriction;

// Two independent double-precision implementations over ~30 bodies agree to ~1e-13 relative;
// 1e-9 is the bound.
constexpr double kKdlRelTol = 1e-9;

/// Torques of KDL's tree RNEA for a URDF rooted as written, in our model's joint order.
class KdlOracle {
 public:
  KdlOracle(const std::string& urdf, const Model& model) : model_(model) {
    if (!kdl_parser::treeFromFile(urdf, tree_)) throw std::runtime_error("kdl_parser failed on " + urdf);
    for (const auto& [name, el] : tree_.getSegments()) {
      const KDL::Joint& j = GetTreeElementSegment(el).getJoint();
      if (j.getType() != KDL::Joint::None) index_[j.getName()] = GetTreeElementQNr(el);
    }
    solver_ = std::make_unique<KDL::TreeIdSolver_RNE>(tree_, KDL::Vector(0, 0, -dynamics::kGravity));
  }
  Eigen::VectorXd torques(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, const Eigen::VectorXd& qdd) {
    const unsigned n = tree_.getNrOfJoints();
    KDL::JntArray kq(n), kqd(n), kqdd(n), ktau(n);
    for (int k = 0; k < model_.nq; ++k) {
      const int i = index_.at(model_.joint_names[k]);
      kq(i) = q[k], kqd(i) = qd[k], kqdd(i) = qdd[k];
    }
    if (solver_->CartToJnt(kq, kqd, kqdd, KDL::WrenchMap(), ktau) < 0) throw std::runtime_error("KDL RNE failed");
    Eigen::VectorXd tau(model_.nq);
    for (int k = 0; k < model_.nq; ++k) tau[k] = ktau(index_.at(model_.joint_names[k]));
    return tau;
  }

 private:
  const Model& model_;
  KDL::Tree tree_;
  std::map<std::string, int> index_;
  std::unique_ptr<KDL::TreeIdSolver_RNE> solver_;
};

void expect_matches_kdl(const std::string& urdf_for_kdl, const Model& model, int states) {
  KdlOracle kdl(urdf_for_kdl, model);
  Data data(model);
  const JointFriction no_friction = JointFriction::from_model(model, 0.0, 0.0, 0.0);
  std::mt19937 rng(42);
  for (int s = 0; s < states; ++s) {
    const auto st = test::random_state(model, rng);
    dynamics::rnea(model, data, no_friction, st.q, st.qd, st.qdd);
    const Eigen::VectorXd ref = kdl.torques(st.q, st.qd, st.qdd);
    const double scale = std::max(1.0, ref.cwiseAbs().maxCoeff());
    for (int k = 0; k < model.nq; ++k)
      ASSERT_NEAR(data.tau_rigid[k], ref[k], kKdlRelTol * scale) << model.joint_names[k] << " state " << s;
  }
}

TEST(Rnea, MatchesKdlOnRandomStatesChain) {
  const std::string urdf = std::string(MOTOPT_SOURCE_DIR) + "/tests/data/chain3.urdf";
  expect_matches_kdl(urdf, load_model(urdf), 100);
}

TEST(Rnea, ReRootedChainMatchesKdlOnHandReversedChain) {
  const std::string urdf = std::string(MOTOPT_SOURCE_DIR) + "/tests/data/chain3.urdf";
  const std::string reversed = std::string(MOTOPT_SOURCE_DIR) + "/tests/data/chain3_reversed.urdf";
  const Model rerooted = load_model(urdf, std::string("l3"));
  ASSERT_EQ(rerooted.nq, 3);
  EXPECT_EQ(rerooted.joint_names[0], "j3");
  EXPECT_TRUE(rerooted.reversed[0]);
  expect_matches_kdl(reversed, rerooted, 100);
}

}  // namespace
}  // namespace motopt
