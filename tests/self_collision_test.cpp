// The self-collision family (M19a): its rows against a direct computation of the capsule distances,
// one clear error per malformed input, the robot sidecar resolved and copied into the resolved case
// (so the hash follows its content), and the HRP-2 defaults clear at half-sitting.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>

#include "dynamics/kinematics.hpp"
#include "dynamics/rnea.hpp"
#include "dynamics/segment_distance.hpp"
#include "model/errors.hpp"
#include "problem/case.hpp"
#include "problem/constraints/self_collision.hpp"
#include "problem/motion_problem.hpp"
#include "problem_checks.hpp"
#include "solver/solve.hpp"
#include "study/study.hpp"

namespace motopt::problem {
namespace {

const std::string kSource = MOTOPT_SOURCE_DIR;
const std::string kExample = kSource + "/tests/data/families/self_collision.toml";
const std::string kSidecar = kSource + "/robots/hrp2.collision.toml";

/// A fresh directory under the system's temporary one, removed at the end of the test.
class TempDir {
 public:
  TempDir() {
    std::string test = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::replace(test.begin(), test.end(), '/', '_');
    path_ = std::filesystem::temp_directory_path() / ("motopt_self_collision_" + std::to_string(::getpid()) + "_" + test);
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  std::string write(const std::string& name, const std::string& text) const {
    const std::filesystem::path p = path_ / name;
    std::filesystem::create_directories(p.parent_path());
    std::ofstream(p) << text;
    return p.string();
  }
  std::string path() const { return path_.string(); }

 private:
  std::filesystem::path path_;
};

/// A case on HRP-2 with every other family off, then `self_collision` (TOML under [constraints]).
std::string hrp2_case(const std::string& self_collision) {
  return "[robot]\nurdf = \"" + kSource + "/robots/hrp2.urdf\"\nsupport_link = \"RLEG_LINK5\"\n"
         "[motion]\nnpj = 7\n[discretization]\nconstraint_instants = 3\nintegration_points = 5\n"
         "[contact]\nenabled = false\n[constraints.joint_limits]\nenabled = false\n"
         "[constraints.actuator]\nenabled = false\nvelocity_limits = false\n" +
         self_collision;
}

/// The problem of the case at `path` (bind errors are found here).
void load_problem(const std::string& path) {
  const Case c = load_case(path);
  const Model m = solver::load_case_model(c);
  MotionProblem p(c, m);
}

TEST(SelfCollision, RowsAreTheCapsuleDistancesMinusTheRadii) {
  const Case c = load_case(kExample);
  const SelfCollisionSpec* spec = c.constraint<SelfCollisionSpec>();
  ASSERT_NE(spec, nullptr);
  ASSERT_EQ(spec->capsules.size(), 15u);  // the sidecar's 14 and the inline head
  ASSERT_EQ(spec->pairs.size(), 8u);
  const Model model = solver::load_case_model(c);
  MotionProblem p(c, model);
  std::mt19937 rng(7);
  dynamics::Data data(model);
  for (int trial = 0; trial < 5; ++trial) {
    const std::vector<double> x = random_point(p, rng);
    std::vector<double> g(p.num_constraints());
    p.constraints(x.data(), g.data());
    // The family's rows: constraint instant after constraint instant, each with one row per pair.
    std::vector<int> rows;
    for (int r = 0; r < p.num_constraints(); ++r)
      if (std::string(p.row_family(r)) == "self_collision") rows.push_back(r);
    const int N = c.constraint_instants - 1;
    ASSERT_EQ(rows.size(), static_cast<size_t>(N + 1) * spec->pairs.size());
    for (int k = 0; k <= N; ++k) {
      const InstantState* st = nullptr;
      for (const InstantState& i : p.instants())
        if (std::abs(i.s - static_cast<double>(k) / N) < 1e-12) st = &i;
      ASSERT_NE(st, nullptr);
      dynamics::forward_kinematics(model, data, st->q);
      for (size_t q = 0; q < spec->pairs.size(); ++q) {
        const CapsuleSpec &A = spec->capsules[spec->pairs[q].a], &B = spec->capsules[spec->pairs[q].b];
        const int la = model.link_index(A.link), lb = model.link_index(B.link);
        const dynamics::SegmentDistance d = dynamics::segment_distance(
            dynamics::point_position(model, data, la, A.a), dynamics::point_position(model, data, la, A.b),
            dynamics::point_position(model, data, lb, B.a), dynamics::point_position(model, data, lb, B.b));
        ASSERT_GT(d.distance, 0.0);
        EXPECT_NEAR(g[rows[k * spec->pairs.size() + q]], d.distance - A.radius - B.radius, 1e-12)
            << "instant " << k << ", pair " << A.name << "–" << B.name;
      }
    }
  }
}

TEST(SelfCollision, ExampleRowsAreNearContact) {
  // The fixture's example must give every pair curvature near its initial point: within 10 cm.
  const Case c = load_case(kExample);
  const Model model = solver::load_case_model(c);
  MotionProblem p(c, model);
  std::vector<double> x(p.num_variables()), g(p.num_constraints());
  p.initial_point(x.data());
  p.constraints(x.data(), g.data());
  const SelfCollisionSpec& spec = *c.constraint<SelfCollisionSpec>();
  int first = -1;
  for (int r = 0; r < p.num_constraints(); ++r)
    if (std::string(p.row_family(r)) == "self_collision") {
      if (first < 0) first = r;
      const CapsulePairSpec& pair = spec.pairs[(r - first) % spec.pairs.size()];
      const std::string what = spec.capsules[pair.a].name + "–" + spec.capsules[pair.b].name;
      EXPECT_GT(g[r], 0.0) << what;
      EXPECT_LT(g[r], 0.1) << what;
    }
}

TEST(SelfCollision, Hrp2DefaultPairsAreClearAtHalfSitting) {
  // The kick's initial posture (half-sitting, robots/README.md) keeps every default pair apart.
  TempDir dir;
  const std::string path = dir.write(
      "case.toml", hrp2_case("[constraints.self_collision]\ncapsules = \"" + kSidecar +
                             "\"\n[motion.initial_deg]\nRLEG_JOINT2 = -26.0\nRLEG_JOINT3 = 50.0\nRLEG_JOINT4 = -24.0\n"
                             "LLEG_JOINT2 = -26.0\nLLEG_JOINT3 = 50.0\nLLEG_JOINT4 = -24.0\nRARM_JOINT0 = 15.0\n"
                             "RARM_JOINT1 = -10.0\nRARM_JOINT3 = -30.0\nLARM_JOINT0 = 15.0\nLARM_JOINT1 = 10.0\n"
                             "LARM_JOINT3 = -30.0\n"));
  const Case c = load_case(path);
  ASSERT_EQ(c.constraint<SelfCollisionSpec>()->pairs.size(), 25u);
  const Model model = solver::load_case_model(c);
  MotionProblem p(c, model);
  std::vector<double> x(p.num_variables()), g(p.num_constraints());
  p.initial_point(x.data());
  p.constraints(x.data(), g.data());
  double least = 1e9;
  for (int r = 0; r < p.num_constraints(); ++r)
    if (std::string(p.row_family(r)) == "self_collision") least = std::min(least, g[r]);
  EXPECT_GT(least, 0.03);  // at least 3 cm between any two paired capsules
}

struct BadInput {
  const char* name;
  std::string self_collision;  // the case's [constraints.self_collision] and capsules
  std::string sidecar;         // written as robot.collision.toml beside the case when not empty
  std::string key;             // the key the error names
  bool in_sidecar;             // the error names the sidecar, not the case
  std::string problem;         // part of its text
};

const std::string kCapsule = "[[constraints.self_collision.capsule]]\n";
std::string capsule(const std::string& name, const std::string& link, const std::string& radius = "0.05") {
  return kCapsule + "name = \"" + name + "\"\nlink = \"" + link + "\"\na = [0.0, 0.0, 0.0]\nb = [0.0, 0.0, -0.2]\nradius = " +
         radius + "\n";
}
const std::string kTwo = capsule("hand", "LARM_LINK5") + capsule("thigh", "LLEG_LINK2");
const std::string kSidecarText =
    "pairs = [[\"hand\", \"thigh\"]]\n[[capsule]]\nname = \"hand\"\nlink = \"LARM_LINK5\"\na = [0.0, 0.0, 0.0]\n"
    "b = [0.0, 0.0, -0.1]\nradius = 0.03\n[[capsule]]\nname = \"thigh\"\nlink = \"LLEG_LINK2\"\na = [0.0, 0.0, 0.0]\n"
    "b = [0.0, 0.0, -0.3]\nradius = 0.05\n";
const std::string kWithSidecar = "[constraints.self_collision]\ncapsules = \"robot.collision.toml\"\n";

std::vector<BadInput> bad_inputs() {
  const std::string sc = "[constraints.self_collision]\n";
  return {
      {"unknown_capsule_in_pair", sc + "pairs = [[\"hand\", \"nose\"]]\n" + kTwo, "", "constraints.self_collision.pairs[0]",
       false, "unknown capsule 'nose'"},
      {"pair_with_itself", sc + "pairs = [[\"hand\", \"thigh\"], [\"hand\", \"hand\"]]\n" + kTwo, "",
       "constraints.self_collision.pairs[1]", false, "with itself"},
      {"pair_twice", sc + "pairs = [[\"hand\", \"thigh\"], [\"thigh\", \"hand\"]]\n" + kTwo, "",
       "constraints.self_collision.pairs[1]", false, "listed twice"},
      {"pair_on_one_link", sc + "pairs = [[\"hand\", \"palm\"]]\n" + kTwo + capsule("palm", "LARM_LINK5"), "",
       "constraints.self_collision.pairs[0]", false, "both fixed in link LARM_LINK5"},
      {"pair_not_two_names", sc + "pairs = [[\"hand\"]]\n" + kTwo, "", "constraints.self_collision.pairs[0]", false,
       "lists of 2 strings"},
      {"pairs_missing", sc + kTwo, "", "constraints.self_collision.pairs", false, "missing"},
      {"duplicate_name", sc + "pairs = [[\"hand\", \"thigh\"]]\n" + kTwo + capsule("hand", "RARM_LINK5"), "",
       "constraints.self_collision.capsule[2].name", false, "duplicate capsule name 'hand'"},
      {"duplicate_of_sidecar_name", kWithSidecar + capsule("thigh", "RLEG_LINK2"), kSidecarText,
       "constraints.self_collision.capsule[0].name", false, "duplicate capsule name 'thigh'"},
      {"zero_radius", sc + "pairs = [[\"hand\", \"thigh\"]]\n" + capsule("hand", "LARM_LINK5", "0.0") +
                          capsule("thigh", "LLEG_LINK2"),
       "", "constraints.self_collision.capsule[0].radius", false, "must be in (0, 1000] m"},
      {"negative_radius", sc + "pairs = [[\"hand\", \"thigh\"]]\n" + capsule("hand", "LARM_LINK5") +
                              capsule("thigh", "LLEG_LINK2", "-0.05"),
       "", "constraints.self_collision.capsule[1].radius", false, "must be in (0, 1000] m"},
      {"unknown_link", sc + "pairs = [[\"hand\", \"thigh\"]]\n" + capsule("hand", "LARM_LINK9") + capsule("thigh", "LLEG_LINK2"),
       "", "constraints.self_collision.capsule[0].link", false, "unknown link 'LARM_LINK9'"},
      {"unknown_key", sc + "pairs = [[\"hand\", \"thigh\"]]\n" + kTwo + "colour = \"red\"\n", "",
       "constraints.self_collision.capsule[1].colour", false, "unknown key"},
      {"negative_margin", sc + "margin = -0.01\npairs = [[\"hand\", \"thigh\"]]\n" + kTwo, "",
       "constraints.self_collision.margin", false, "must be in [0, 1000] m"},
      {"sidecar_missing", "[constraints.self_collision]\ncapsules = \"nowhere.collision.toml\"\n", "",
       "constraints.self_collision.capsules", false, "nowhere.collision.toml"},
      {"sidecar_not_a_string", "[constraints.self_collision]\ncapsules = 3\n", "", "constraints.self_collision.capsules",
       false, "expected a string"},
      {"sidecar_unknown_link", kWithSidecar, "pairs = [[\"a\", \"b\"]]\n[[capsule]]\nname = \"a\"\nlink = \"LARM_LINK5\"\n"
                                            "a = [0, 0, 0]\nb = [0, 0, 0]\nradius = 0.1\n[[capsule]]\nname = \"b\"\n"
                                            "link = \"NO_LINK\"\na = [0, 0, 0]\nb = [0, 0, 0]\nradius = 0.1\n",
       "capsule[1].link", true, "unknown link 'NO_LINK'"},
      {"sidecar_unknown_capsule", kWithSidecar, "pairs = [[\"hand\", \"foot\"]]\n" + kSidecarText.substr(kSidecarText.find('\n') + 1),
       "pairs[0]", true, "unknown capsule 'foot'"},
      {"sidecar_unknown_key", kWithSidecar, "pair = []\n" + kSidecarText, "pair", true, "unknown key"},
      {"sidecar_syntax_error", kWithSidecar, "pairs = [\n", "", true, "TOML syntax error"},
      {"sidecar_empty", kWithSidecar, "# no keys\n", "constraints.self_collision.capsules", false, "empty file"},
      {"sidecar_bad_radius", kWithSidecar, kSidecarText.substr(0, kSidecarText.rfind("0.05")) + "\"big\"\n", "capsule[1].radius",
       true, "expected a number"},
  };
}

class SelfCollisionInput : public ::testing::TestWithParam<BadInput> {};

TEST_P(SelfCollisionInput, GetsOneErrorNamingFileLineAndKey) {
  const BadInput& in = GetParam();
  TempDir dir;
  const std::string case_path = dir.write("case.toml", hrp2_case(in.self_collision));
  const std::string sidecar_path = in.sidecar.empty() ? "" : dir.write("robot.collision.toml", in.sidecar);
  try {
    load_problem(case_path);
    FAIL() << in.name << " was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), in.key) << e.what();
    EXPECT_EQ(e.file(), in.in_sidecar ? sidecar_path : case_path) << e.what();
    EXPECT_GT(e.line(), 0) << e.what();
    EXPECT_NE(e.problem().find(in.problem), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << "more than one line: " << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(Table, SelfCollisionInput, ::testing::ValuesIn(bad_inputs()),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(SelfCollision, CapsulesOnOneRigidBodyAreRefusedAtBind) {
  // tree.urdf's `tool` hangs from l6 by a fixed joint: one body, a constant distance.
  TempDir dir;
  const std::string path = dir.write(
      "case.toml", "[robot]\nurdf = \"" + kSource +
                       "/robots/tree.urdf\"\nsupport_link = \"base\"\n[contact]\nenabled = false\n"
                       "[constraints.self_collision]\npairs = [[\"arm\", \"tool\"]]\n" +
                       capsule("arm", "l6") + capsule("tool", "tool"));
  try {
    load_problem(path);
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "constraints.self_collision.pairs[0]") << e.what();
    EXPECT_EQ(e.file(), path);
    EXPECT_GT(e.line(), 0) << e.what();
    EXPECT_NE(e.problem().find("one rigid body"), std::string::npos) << e.what();
  }
}

std::string text_of(const toml::table& t) {
  std::ostringstream s;
  s << t;
  return s.str();
}

TEST(SelfCollision, SidecarResolvesAgainstTheCaseAndIsCopiedIntoTheResolvedCase) {
  TempDir dir;
  dir.write("robots/robot.collision.toml", kSidecarText);
  const std::string path = dir.write(
      "cases/case.toml", hrp2_case("[constraints.self_collision]\ncapsules = \"../robots/robot.collision.toml\"\n" +
                                   capsule("head", "HEAD_LINK1") + ""));
  const Case c = load_case(path);
  const SelfCollisionSpec* spec = c.constraint<SelfCollisionSpec>();
  ASSERT_NE(spec, nullptr);
  ASSERT_EQ(spec->capsules.size(), 3u);  // the sidecar's first, then the case's
  EXPECT_EQ(spec->capsules[0].name, "hand");
  EXPECT_EQ(spec->capsules[1].name, "thigh");
  EXPECT_EQ(spec->capsules[2].name, "head");
  ASSERT_EQ(spec->pairs.size(), 1u);  // the sidecar's pairs: the case lists none
  EXPECT_EQ(spec->capsules[0].link_at.file, dir.path() + "/robots/robot.collision.toml");

  // The resolved case holds every capsule and the pairs, not the sidecar's path: it reads alone.
  const toml::table& sc = *c.resolved["constraints"]["self_collision"].as_table();
  EXPECT_FALSE(sc.contains("capsules"));
  ASSERT_TRUE(sc["capsule"].as_array());
  EXPECT_EQ(sc["capsule"].as_array()->size(), 3u);
  EXPECT_EQ(sc["capsule"][1]["radius"].value<double>(), 0.05);
  EXPECT_EQ(sc["pairs"][0][1].value<std::string>(), "thigh");
  const Case again = parse_case(c.resolved, "<resolved>", "");
  EXPECT_EQ(text_of(again.resolved), text_of(c.resolved));
  EXPECT_EQ(again.constraint<SelfCollisionSpec>()->capsules.size(), 3u);

  // The hash follows the sidecar's content, not its place.
  const std::string hash = study::case_hash(c);
  dir.write("robots/robot.collision.toml", kSidecarText.substr(0, kSidecarText.rfind("0.05")) + "0.06\n");
  EXPECT_NE(study::case_hash(load_case(path)), hash);
  dir.write("robots/robot.collision.toml", kSidecarText);
  EXPECT_EQ(study::case_hash(load_case(path)), hash);
  dir.write("elsewhere/moved.collision.toml", kSidecarText);
  EXPECT_EQ(study::case_hash(load_case(path, {"constraints.self_collision.capsules=\"../elsewhere/moved.collision.toml\""})),
            hash);
  // The case's own pairs replace the sidecar's.
  const Case own = load_case(path, {"constraints.self_collision.pairs=[[\"head\", \"hand\"]]"});
  ASSERT_EQ(own.constraint<SelfCollisionSpec>()->pairs.size(), 1u);
  EXPECT_EQ(own.constraint<SelfCollisionSpec>()->pairs[0].a, 2);
  EXPECT_NE(study::case_hash(own), hash);
  // An empty list of pairs turns the family off.
  EXPECT_EQ(load_case(path, {"constraints.self_collision.pairs=[]"}).constraint<SelfCollisionSpec>(), nullptr);
}

TEST(SelfCollision, StudyResolvesTheSidecarAgainstTheBaseCase) {
  TempDir dir;
  dir.write("robots/robot.collision.toml", kSidecarText);
  dir.write("cases/case.toml", hrp2_case("[constraints.self_collision]\ncapsules = \"../robots/robot.collision.toml\"\n"));
  const std::string study_path = dir.write("studies/margin.toml",
                                           "base = \"../cases/case.toml\"\n[[grid]]\nname = \"m\"\n[grid.axes]\n"
                                           "\"constraints.self_collision.margin\" = [0.0, 0.02]\n");
  const study::Study s = study::load_study(study_path);
  ASSERT_EQ(s.cases.size(), 2u);
  EXPECT_NE(s.cases[0].hash, s.cases[1].hash);
  const Case stored = study::parse_case_text(s.cases[1].case_toml, "stored");
  ASSERT_NE(stored.constraint<SelfCollisionSpec>(), nullptr);
  EXPECT_EQ(stored.constraint<SelfCollisionSpec>()->capsules.size(), 2u);
  EXPECT_EQ(stored.constraint<SelfCollisionSpec>()->margin, 0.02);
}

TEST(SelfCollision, TheStudyIsTheKickWithCapsulesInsteadOfHalfSpaces) {
  // studies/self_collision.toml is a copy of studies/kick.toml but for that one section.
  Case kick = load_case(kSource + "/studies/kick.toml"), sc = load_case(kSource + "/studies/self_collision.toml");
  ASSERT_NE(sc.constraint<SelfCollisionSpec>(), nullptr);
  EXPECT_EQ(sc.constraint<SelfCollisionSpec>()->pairs.size(), 25u);
  EXPECT_EQ(sc.constraint<SelfCollisionSpec>()->capsules.size(), 14u);
  kick.resolved["constraints"].as_table()->erase("half_space");
  sc.resolved["constraints"].as_table()->erase("self_collision");
  EXPECT_EQ(text_of(sc.resolved), text_of(kick.resolved));
}

TEST(SelfCollision, KeysAreInTheKeyReference) {
  std::set<std::string> keys;
  for (const KeyDoc& k : case_keys()) keys.insert(k.key);
  for (const char* k : {"constraints.self_collision.capsules", "constraints.self_collision.capsule",
                        "constraints.self_collision.capsule[].name", "constraints.self_collision.capsule[].link",
                        "constraints.self_collision.capsule[].a", "constraints.self_collision.capsule[].b",
                        "constraints.self_collision.capsule[].radius", "constraints.self_collision.pairs",
                        "constraints.self_collision.margin"})
    EXPECT_TRUE(keys.count(k)) << k;
}

}  // namespace
}  // namespace motopt::problem
