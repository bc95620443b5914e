// motopt view (src/viewer): the MOTOPT_VIEW data of solved cases against independent routes (link
// poses against Orocos KDL, visuals against the URDF's XML, the CoP against the base wrench and
// the exported CSV, the free foot's path against its link pose, the iteration log against its
// rows), the page's escaping, and the command's errors.
#include <sqlite3.h>
#include <tinyxml2.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>
#include <nlohmann/json.hpp>

#include "cli_util.hpp"
#include "model/errors.hpp"
#include "problem/motion_problem.hpp"
#include "solver/solve.hpp"
#include "store/database.hpp"
#include "study/study.hpp"
#include "viewer/bundle.hpp"
#include "viewer/page.hpp"

namespace motopt {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;
using test::run_motopt;
using test::RunResult;
using test::slurp;

/// A database of two studies: the coarse kick (ci-small's discretization) at cr = 50 solved and at
/// cr = 20 failed, and the swing arm (tests/data/swing.toml, no visuals) solved. Built once.
struct ViewDb {
  fs::path dir;
  std::string db;
  solver::SolveResult kick, swing;
  int64_t kick_id = 0, failed_id = 0, swing_id = 0;
};

const ViewDb& view_db() {
  static const ViewDb v = [] {
    ViewDb v;
    v.dir = fs::temp_directory_path() / ("motopt_view_test_" + std::to_string(::getpid()));
    fs::remove_all(v.dir);
    fs::create_directories(v.dir);
    v.db = (v.dir / "kick.sqlite").string();
    const fs::path kick_file = v.dir / "kick2.toml";
    std::ofstream(kick_file) << "name = \"kick2\"\nbase = \"" MOTOPT_SOURCE_DIR "/studies/kick.toml\"\n"
                                "set = { \"motion.npj\" = 7, \"discretization.constraint_instants\" = 7, "
                                "\"discretization.integration_points\" = 31 }\n"
                                "[[grid]]\nname = \"cr\"\n[grid.axes]\n\"friction.cr\" = [50.0, 20.0]\n";
    store::Database db = store::Database::open(v.db, store::Access::kWrite);
    auto solve_into = [&](const study::Study& s, int k) {
      const problem::Case c = study::parse_case_text(s.cases.at(k).case_toml, "view_test");
      const Model model = solver::load_case_model(c);
      solver::SolveResult r = solver::solve(c, model);
      db.record_result(s.cases[k].hash, r, model.joint_names, c.npj, "", 1.0);
      return r;
    };
    const study::Study kick = study::load_study(kick_file.string());
    db.register_cases(db.begin_study(kick), kick);
    v.kick = solve_into(kick, 0);
    db.record_failure(kick.cases[1].hash, "timeout, after 900 s", 900.0);
    const study::Study swing = study::load_study(MOTOPT_SOURCE_DIR "/tests/data/swing.toml");
    db.register_cases(db.begin_study(swing), swing);
    v.swing = solve_into(swing, 0);
    v.kick_id = db.find_case(kick.cases[0].hash).id;
    v.failed_id = db.find_case(kick.cases[1].hash).id;
    v.swing_id = db.find_case(swing.cases[0].hash).id;
    return v;
  }();
  static const struct RemoveAtExit {
    fs::path dir;
    ~RemoveAtExit() { fs::remove_all(dir); }
  } cleanup{v.dir};
  return v;
}

Json view_of(const std::vector<std::string>& keys, double rate = 60.0) {
  store::Database db = store::Database::open(view_db().db, store::Access::kReadOnly);
  return viewer::view_data(db, keys, rate);
}

const Json& link_named(const Json& c, const std::string& name) {
  for (const Json& l : c["links"])
    if (l["name"] == name) return l;
  throw std::runtime_error("no link " + name);
}

int link_position(const Json& c, const std::string& name) {
  for (size_t l = 0; l < c["links"].size(); ++l)
    if (c["links"][l]["name"] == name) return static_cast<int>(l);
  throw std::runtime_error("no link " + name);
}

/// World pose of `link` (the support link's frame) by KDL: two chains from the URDF root.
KDL::Frame kdl_pose(const KDL::Tree& tree, const std::string& root, const std::string& support, const std::string& link,
                    const std::map<std::string, double>& q) {
  auto from_root = [&](const std::string& tip) {
    KDL::Chain chain;
    if (!tree.getChain(root, tip, chain)) throw std::runtime_error("KDL: no chain to " + tip);
    KDL::JntArray qa(chain.getNrOfJoints());
    for (unsigned s = 0, j = 0; s < chain.getNrOfSegments(); ++s)
      if (chain.getSegment(s).getJoint().getType() != KDL::Joint::None)
        qa(j++) = q.at(chain.getSegment(s).getJoint().getName());
    KDL::Frame F;
    KDL::ChainFkSolverPos_recursive(chain).JntToCart(qa, F);
    return F;
  };
  return from_root(support).Inverse() * from_root(link);
}

TEST(ViewTest, LinkPosesEqualForwardKinematicsByKdl) {
  const Json view = view_of({std::to_string(view_db().kick_id)});
  const Json& c = view["cases"][0];
  KDL::Tree tree;
  ASSERT_TRUE(kdl_parser::treeFromFile(MOTOPT_SOURCE_DIR "/robots/hrp2.urdf", tree));
  const size_t n = c["frames"]["t"].size();
  ASSERT_GT(n, 10u);
  for (size_t i : {size_t{0}, n / 3, (2 * n) / 3, n - 1}) {
    std::map<std::string, double> q;
    for (size_t k = 0; k < c["joints"].size(); ++k) q[c["joints"][k]] = c["series"]["q"][i][k].get<double>();
    for (const char* link : {"LLEG_LINK5", "BODY", "HEAD_LINK1", "LARM_LINK6", "RARM_LINK3", "RLEG_LINK5"}) {
      const KDL::Frame F = kdl_pose(tree, "BODY", "RLEG_LINK5", link, q);
      const Json& p = c["frames"]["link_poses"][i];
      const int l = link_position(c, link);
      for (int a = 0; a < 3; ++a) EXPECT_NEAR(p[7 * l + a].get<double>(), F.p(a), 2e-6) << link << " frame " << i;
      const Eigen::Quaterniond qv(p[7 * l + 6].get<double>(), p[7 * l + 3].get<double>(), p[7 * l + 4].get<double>(),
                                  p[7 * l + 5].get<double>());
      const Eigen::Matrix3d R = qv.normalized().toRotationMatrix();
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) EXPECT_NEAR(R(a, b), F.M(a, b), 2e-6) << link << " frame " << i;
    }
  }
  // t = i/rate, the last within 1/rate of tf.
  const double rate = c["frames"]["rate"].get<double>(), tf = c["tf"].get<double>();
  for (size_t i = 0; i < n; ++i) EXPECT_NEAR(c["frames"]["t"][i].get<double>(), i / rate, 1e-9);
  EXPECT_LE(c["frames"]["t"][n - 1].get<double>(), tf);
  EXPECT_GT(c["frames"]["t"][n - 1].get<double>(), tf - 1.0 / rate);
  EXPECT_EQ(c["frames"]["link_poses"].size(), n);
  EXPECT_EQ(c["frames"]["link_poses"][0].size(), 7 * c["links"].size());
}

TEST(ViewTest, VisualsAreTheUrdfsWithTheirDimensionsAndMaterials) {
  const Json view = view_of({std::to_string(view_db().kick_id)});
  const Json& c = view["cases"][0];
  tinyxml2::XMLDocument doc;
  ASSERT_EQ(doc.LoadFile(MOTOPT_SOURCE_DIR "/robots/hrp2.urdf"), tinyxml2::XML_SUCCESS);
  auto numbers = [](const char* text) {
    std::vector<double> v;
    std::istringstream in(text ? text : "");
    for (double x; in >> x;) v.push_back(x);
    return v;
  };
  const tinyxml2::XMLElement* robot = doc.FirstChildElement("robot");
  std::map<std::string, std::vector<double>> materials;
  for (auto* m = robot->FirstChildElement("material"); m; m = m->NextSiblingElement("material"))
    materials[m->Attribute("name")] = numbers(m->FirstChildElement("color")->Attribute("rgba"));
  int links = 0, checked = 0;
  for (auto* l = robot->FirstChildElement("link"); l; l = l->NextSiblingElement("link"), ++links) {
    const Json& vis = link_named(c, l->Attribute("name"))["visuals"];
    const auto* v = l->FirstChildElement("visual");
    ASSERT_TRUE(v) << l->Attribute("name") << ": every hrp2 link has a visual";
    ASSERT_EQ(vis.size(), 1u);
    const Json& j = vis[0];
    const std::vector<double> xyz = numbers(v->FirstChildElement("origin")->Attribute("xyz"));
    for (int a = 0; a < 3; ++a) EXPECT_DOUBLE_EQ(j["origin"][a].get<double>(), xyz[a]);
    EXPECT_DOUBLE_EQ(j["origin"][6].get<double>(), 1.0);  // rpy 0: the identity quaternion
    const auto* g = v->FirstChildElement("geometry")->FirstChildElement();
    const std::string shape = g->Name();
    EXPECT_EQ(j["type"], shape);
    if (shape == "box") {
      const std::vector<double> size = numbers(g->Attribute("size"));
      for (int a = 0; a < 3; ++a) EXPECT_DOUBLE_EQ(j["size"][a].get<double>(), size[a]);
    } else {
      ASSERT_EQ(shape, "cylinder");
      EXPECT_DOUBLE_EQ(j["radius"].get<double>(), g->DoubleAttribute("radius"));
      EXPECT_DOUBLE_EQ(j["length"].get<double>(), g->DoubleAttribute("length"));
    }
    const std::vector<double>& rgba = materials.at(v->FirstChildElement("material")->Attribute("name"));
    for (int a = 0; a < 4; ++a) EXPECT_NEAR(j["color"][a].get<double>(), rgba[a], 1e-7);
    ++checked;
  }
  EXPECT_EQ(checked, 31);  // BODY and the 30 links of the movable joints
  EXPECT_EQ(static_cast<size_t>(links), c["links"].size());
  // The support foot's box is the contact sole of studies/kick.toml, its bottom on the sole plane.
  const Json& foot = link_named(c, "RLEG_LINK5")["visuals"][0];
  const Json& sole = c["sole"];
  for (int a = 0; a < 2; ++a) {
    const Json& bounds = sole[a == 0 ? "x" : "y"];
    EXPECT_NEAR(foot["origin"][a].get<double>() - foot["size"][a].get<double>() / 2, bounds[0].get<double>(), 1e-12);
    EXPECT_NEAR(foot["origin"][a].get<double>() + foot["size"][a].get<double>() / 2, bounds[1].get<double>(), 1e-12);
  }
  EXPECT_NEAR(foot["origin"][2].get<double>() - foot["size"][2].get<double>() / 2, sole["z"].get<double>(), 1e-12);
}

TEST(ViewTest, ALinkWithoutVisualsIsDrawnAsCapsulesToItsChildren) {
  const Json view = view_of({std::to_string(view_db().swing_id)});
  const Json& c = view["cases"][0];
  // swing.urdf: link1 joins joint2 at (0, 0, −1); link2 ends at the fixed `tip` (0, 0, −0.8), a leaf.
  const Json& link1 = link_named(c, "link1")["visuals"];
  ASSERT_EQ(link1.size(), 1u);
  EXPECT_EQ(link1[0]["type"], "capsule");
  EXPECT_EQ(link1[0]["to"], Json::array({0.0, 0.0, -1.0}));
  EXPECT_EQ(link1[0]["from"], Json::array({0.0, 0.0, 0.0}));
  EXPECT_DOUBLE_EQ(link1[0]["radius"].get<double>(), viewer::kCapsuleRadiusMax);  // 0.08 × 1 m, clamped
  const Json& link2 = link_named(c, "link2")["visuals"];
  ASSERT_EQ(link2.size(), 1u);
  EXPECT_EQ(link2[0]["to"], Json::array({0.0, 0.0, -0.8}));
  const Json& tip = link_named(c, "tip");
  EXPECT_EQ(tip["parent"], "link2");
  EXPECT_EQ(tip["visuals"][0]["to"], Json::array({0.0, 0.0, 0.0}));  // a leaf: a sphere
  EXPECT_DOUBLE_EQ(tip["visuals"][0]["radius"].get<double>(), viewer::kCapsuleRadiusMin);
  EXPECT_TRUE(link_named(c, "base")["parent"].is_null());
  EXPECT_TRUE(c["sole"].is_null());  // the swing has no contact
  // Its targets are on x and z only; the tip starts at its target.
  ASSERT_EQ(c["targets"].size(), 2u);
  EXPECT_EQ(c["targets"][0]["axes"], "xz");
  EXPECT_NEAR(c["feet"][0]["path"][0][0].get<double>(), c["targets"][0]["position"][0].get<double>(), 1e-6);
  EXPECT_NEAR(c["feet"][0]["path"][0][2].get<double>(), c["targets"][0]["position"][2].get<double>(), 1e-6);
}

TEST(ViewTest, MeshVisualsAndMaterialsByNameOrInline) {
  const fs::path urdf = view_db().dir / "mesh.urdf";
  std::ofstream(urdf) << R"(<?xml version="1.0"?>
<robot name="mesh">
  <material name="red"><color rgba="1 0 0 1"/></material>
  <link name="base">
    <visual><origin xyz="0 0 0.1" rpy="0 0 1.5707963267948966"/><geometry><sphere radius="0.05"/></geometry><material name="red"/></visual>
    <visual><geometry><box size="0.1 0.2 0.3"/></geometry><material name="own"><color rgba="0 0.5 1 0.5"/></material></visual>
    <visual><geometry><cylinder radius="0.01" length="0.2"/></geometry></visual>
  </link>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/><origin xyz="0.3 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
  <link name="arm">
    <inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <visual><geometry><mesh filename="package://arm.stl" scale="2 2 2"/></geometry></visual>
  </link>
  <joint name="k" type="revolute"><parent link="arm"/><child link="hand"/><origin xyz="0 0.5 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
  <link name="hand"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
</robot>
)";
  const Model model = load_model(urdf.string());
  const LinkFrame& base = model.links[model.link_index("base")];
  ASSERT_EQ(base.visuals.size(), 3u);
  EXPECT_EQ(base.visuals[0].shape, Visual::Shape::kSphere);
  EXPECT_EQ(base.visuals[0].rgba, Eigen::Vector4d(1, 0, 0, 1));
  EXPECT_EQ(base.visuals[1].rgba, Eigen::Vector4d(0, 0.5, 1, 0.5));
  EXPECT_FALSE(base.visuals[2].rgba);
  const LinkFrame& arm = model.links[model.link_index("arm")];
  ASSERT_EQ(arm.visuals.size(), 1u);
  EXPECT_EQ(arm.visuals[0].shape, Visual::Shape::kMesh);
  EXPECT_EQ(arm.visuals[0].mesh, "package://arm.stl");
  EXPECT_EQ(arm.visuals[0].scale, Vector3(2, 2, 2));

  const Json links = viewer::links_json(model);
  auto named = [&](const std::string& n) -> const Json& {
    for (const Json& l : links)
      if (l["name"] == n) return l;
    throw std::runtime_error(n);
  };
  const Json& b = named("base")["visuals"];
  ASSERT_EQ(b.size(), 3u);
  EXPECT_EQ(b[0]["type"], "sphere");
  EXPECT_DOUBLE_EQ(b[0]["origin"][2].get<double>(), 0.1);
  EXPECT_NEAR(b[0]["origin"][5].get<double>(), std::sqrt(0.5), 1e-7);  // yaw π/2 about z
  EXPECT_NEAR(b[0]["origin"][6].get<double>(), std::sqrt(0.5), 1e-7);
  EXPECT_EQ(b[1]["size"], Json::array({0.1, 0.2, 0.3}));
  EXPECT_EQ(b[2]["type"], "cylinder");
  EXPECT_TRUE(b[2]["color"].is_null());
  // The mesh is replaced by a capsule to the child's origin (0, 0.5, 0), radius 0.08 × 0.5 m.
  const Json& a = named("arm")["visuals"];
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0]["type"], "capsule");
  EXPECT_EQ(a[0]["to"], Json::array({0.0, 0.5, 0.0}));
  EXPECT_DOUBLE_EQ(a[0]["radius"].get<double>(), 0.04);
}

TEST(ViewTest, CopIsTheBaseWrenchsInsideTheSoleAndTheExportedCsvs) {
  const ViewDb& v = view_db();
  const Json view = view_of({std::to_string(v.kick_id)});
  const Json& c = view["cases"][0];
  const double h = -c["sole"]["z"].get<double>();
  EXPECT_DOUBLE_EQ(h, 0.105);
  EXPECT_EQ(c["sole"]["link"], "RLEG_LINK5");
  EXPECT_EQ(c["sole"]["x"], Json::array({-0.08, 0.11}));
  EXPECT_EQ(c["sole"]["y"], Json::array({-0.07, 0.045}));
  // The floor's wrench at the support origin, n = p × f + τ_z e_z with p = (p_x, p_y, −h) on the sole:
  // n_x = p_y f_z + h f_y, n_y = −h f_x − p_x f_z.
  const size_t n = c["frames"]["t"].size();
  for (size_t i = 0; i < n; ++i) {
    const Json& w = c["series"]["base_wrench"][i];
    const double nx = w[0].get<double>(), ny = w[1].get<double>(), fx = w[3].get<double>(), fy = w[4].get<double>(),
                 fz = w[5].get<double>();
    ASSERT_GT(fz, 0.0);
    const double px = -(ny + h * fx) / fz, py = (nx - h * fy) / fz;
    const Json& cop = c["series"]["cop"][i];
    EXPECT_NEAR(cop[0].get<double>(), px, 1e-5);
    EXPECT_NEAR(cop[1].get<double>(), py, 1e-5);
    // Inside the sole (held at the constraint instants; between them it stays in by a margin here).
    EXPECT_GE(px, -0.08 - 1e-4);
    EXPECT_LE(px, 0.11 + 1e-4);
    EXPECT_GE(py, -0.07 - 1e-4);
    EXPECT_LE(py, 0.045 + 1e-4);
  }
  // The same CoP and power as `motopt export --csv` at the same rate (columns found by their header).
  const std::string csv = (v.dir / "kick.csv").string();
  const RunResult r = run_motopt("export " + v.db + " " + std::to_string(v.kick_id) + " --csv " + csv + " --rate 60");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto split = [](const std::string& line) {
    std::vector<std::string> cells;
    std::istringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
    return cells;
  };
  std::istringstream in(slurp(csv));
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = split(line);
  const auto column = [&header](const std::string& name) {
    const auto it = std::find(header.begin(), header.end(), name);
    EXPECT_NE(it, header.end()) << name;
    return static_cast<size_t>(it - header.begin());
  };
  const size_t t_col = column("t [s]"), cop_x = column("cop_x [m]"), cop_y = column("cop_y [m]"),
               power = column("power [W]");
  size_t i = 0;
  for (; std::getline(in, line); ++i) {
    const std::vector<std::string> cells = split(line);
    ASSERT_LT(i, n);
    ASSERT_EQ(cells.size(), header.size());
    EXPECT_NEAR(std::stod(cells[cop_x]), c["series"]["cop"][i][0].get<double>(), 1e-7);
    EXPECT_NEAR(std::stod(cells[cop_y]), c["series"]["cop"][i][1].get<double>(), 1e-7);
    EXPECT_NEAR(std::stod(cells[power]), c["series"]["power"][i].get<double>(), 1e-6 * (1.0 + std::abs(std::stod(cells[power]))));
    EXPECT_NEAR(std::stod(cells[t_col]), c["frames"]["t"][i].get<double>(), 1e-9);
  }
  EXPECT_EQ(i, n);
}

TEST(ViewTest, FreeFootPathTargetsInstantsAndConvergence) {
  const ViewDb& v = view_db();
  const Json view = view_of({std::to_string(v.kick_id)});
  const Json& c = view["cases"][0];
  ASSERT_EQ(c["feet"].size(), 1u);
  EXPECT_EQ(c["feet"][0]["link"], "LLEG_LINK5");
  const int l = link_position(c, "LLEG_LINK5");
  const size_t n = c["frames"]["t"].size();
  ASSERT_EQ(c["feet"][0]["path"].size(), n);
  for (size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a)
      EXPECT_EQ(c["feet"][0]["path"][i][a], c["frames"]["link_poses"][i][7 * l + a]) << "frame " << i;
  // Targets: studies/kick.toml's two positions, at t = 0 and t = tf; the motion starts on the first.
  const double tf = c["tf"].get<double>();
  EXPECT_DOUBLE_EQ(tf, v.kick.tf);
  ASSERT_EQ(c["targets"].size(), 2u);
  EXPECT_EQ(c["targets"][0]["position"], Json::array({-0.15, 0.19, 0.12}));
  EXPECT_EQ(c["targets"][1]["position"], Json::array({0.25, 0.19, 0.22}));
  EXPECT_DOUBLE_EQ(c["targets"][0]["t"].get<double>(), 0.0);
  EXPECT_NEAR(c["targets"][1]["t"].get<double>(), tf, 1e-6);
  for (int a = 0; a < 3; ++a)
    EXPECT_NEAR(c["feet"][0]["path"][0][a].get<double>(), c["targets"][0]["position"][a].get<double>(), 1e-5);
  // The 7 constraint instants k/6 · tf.
  ASSERT_EQ(c["instants"].size(), 7u);
  for (int k = 0; k <= 6; ++k) EXPECT_NEAR(c["instants"][k].get<double>(), k / 6.0 * tf, 1e-6);
  // The convergence log: every stored iteration row, as the solve logged it.
  store::Database db = store::Database::open(v.db, store::Access::kReadOnly);
  const store::QueryTable rows =
      db.query("SELECT count(*) FROM iterations WHERE case_id = " + std::to_string(v.kick_id));
  const size_t stored = std::stoul(*rows.rows[0][0]);
  EXPECT_EQ(stored, v.kick.log.size());
  ASSERT_GT(stored, 5u);
  for (const char* k : {"iter", "objective", "inf_pr", "inf_du", "mu", "alpha_pr", "restoration"})
    EXPECT_EQ(c["convergence"][k].size(), stored) << k;
  for (size_t i = 0; i < stored; ++i) {
    EXPECT_EQ(c["convergence"]["iter"][i].get<int>(), v.kick.log[i].iter);
    EXPECT_NEAR(c["convergence"]["objective"][i].get<double>(), v.kick.log[i].objective,
                1e-6 * std::abs(v.kick.log[i].objective));
  }
  // The summary.
  EXPECT_EQ(c["study"], "kick2");
  EXPECT_EQ(c["status"], "done");
  EXPECT_EQ(c["ipopt_status"], v.kick.status);
  EXPECT_EQ(c["iterations"].get<int>(), v.kick.iterations);
  EXPECT_DOUBLE_EQ(c["energy"].get<double>(), v.kick.energy);
  EXPECT_NE(c["label"].get<std::string>().find("friction.cr = 50"), std::string::npos) << c["label"];
  EXPECT_EQ(c["joints"].size(), 30u);
  EXPECT_EQ(c["joints"][0], "RLEG_JOINT0");  // the URDF's order, not the model's (rooted at the foot)
  for (const char* s : {"q", "qd", "u", "base_wrench", "cop", "power"}) EXPECT_EQ(c["series"][s].size(), n) << s;
  for (const Json& p : c["series"]["power"]) EXPECT_TRUE(p.is_number()) << "hrp2 has actuator data";
}

TEST(ViewTest, TwoCasesShareOneObjectAndEachCaseIsGivenOnce) {
  const ViewDb& v = view_db();
  const std::string hash = [&] {
    store::Database db = store::Database::open(v.db, store::Access::kReadOnly);
    return db.find_case(std::to_string(v.swing_id)).hash;
  }();
  const Json view = view_of({std::to_string(v.kick_id), hash.substr(0, 8)}, 100.0);
  EXPECT_EQ(view["format"], "motopt-view");
  EXPECT_EQ(view["version"], 1);
  EXPECT_EQ(view["title"], v.db + ": cases " + std::to_string(v.kick_id) + ", " + std::to_string(v.swing_id));
  ASSERT_EQ(view["cases"].size(), 2u);
  EXPECT_EQ(view["cases"][1]["key"], hash.substr(0, 8));
  EXPECT_EQ(view["cases"][1]["frames"]["rate"], 100.0);
  EXPECT_EQ(view["cases"][1]["joints"], Json::array({"joint1", "joint2"}));
  EXPECT_THROW(view_of({std::to_string(v.kick_id), hash.substr(0, 8), std::to_string(v.kick_id)}), InputError);
  try {
    view_of({std::to_string(v.swing_id), hash.substr(0, 10)});
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("given twice"), std::string::npos) << e.what();
  }
  try {
    view_of({std::to_string(v.failed_id)});
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("is failed: it has no stored trajectory"), std::string::npos) << e.what();
  }
  EXPECT_THROW(view_of({std::to_string(v.kick_id)}, 0.0), InputError);
  EXPECT_THROW(view_of({std::to_string(v.kick_id)}, 501.0), InputError);
  EXPECT_THROW(view_of({std::to_string(v.kick_id)}, std::nan("")), InputError);
}

/// The data object back from a page: the text between "window.MOTOPT_VIEW = " and ";</script>".
Json data_of_page(const std::string& html) {
  const std::string open = "window.MOTOPT_VIEW = ";
  const size_t a = html.find(open);
  if (a == std::string::npos) throw std::runtime_error("no MOTOPT_VIEW in the page");
  const size_t b = html.find(";</script>", a);
  return Json::parse(html.substr(a + open.size(), b - a - open.size()));
}

size_t count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST(ViewTest, NoTextInTheDataOrTheBundleCanEndItsElement) {
  Json view = view_of({std::to_string(view_db().swing_id)});
  const std::string evil = "</script><script>alert(1)</script><!-- </STYLE>";
  view["title"] = evil;
  view["cases"][0]["label"] = evil;
  view["cases"][0]["series"]["power"][0] = std::nan("");  // not finite: null in the page
  const std::string html =
      viewer::page_html(view, "var s = '</script>', t = '</SCRIPT >';", "a::after{content:'</style>'}");
  // Only the page's own end tags remain: two scripts, one style sheet.
  EXPECT_EQ(count(html, "</script>"), 2u);
  EXPECT_EQ(count(html, "</style>"), 1u);
  std::string lower = html;
  for (char& ch : lower) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  EXPECT_EQ(count(lower, "</script"), 2u);
  EXPECT_EQ(count(lower, "</style"), 1u);
  EXPECT_NE(html.find("<title>&lt;/script&gt;&lt;script&gt;alert(1)"), std::string::npos);
  EXPECT_NE(html.find("var s = '<\\/script>', t = '<\\/SCRIPT >';"), std::string::npos);
  EXPECT_EQ(html.find("NaN"), std::string::npos);
  EXPECT_EQ(html.rfind("<!doctype html>", 0), 0u);
  const Json back = data_of_page(html);
  EXPECT_EQ(back["cases"][0]["label"], evil);
  EXPECT_TRUE(back["cases"][0]["series"]["power"][0].is_null());
  view["cases"][0]["series"]["power"][0] = nullptr;
  EXPECT_EQ(back, view);
}

TEST(ViewTest, TheCommandWritesThePageOrSaysWhyNot) {
  const ViewDb& v = view_db();
  const std::string out = (v.dir / "page.html").string();
  const std::string kick = std::to_string(v.kick_id);
  if (!viewer::have_bundle()) {
    test::expect_one_line_error(run_motopt("view " + v.db + " " + kick + " --out " + out),
                                "motopt was built without the viewer's page (run ./setup.sh deps");
    EXPECT_FALSE(fs::exists(out));
    return;
  }
  const RunResult r = run_motopt("view " + v.db + " " + kick + " " + std::to_string(v.swing_id) + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("wrote " + out + " (2 cases"), std::string::npos) << r.out;
  const std::string html = slurp(out);
  EXPECT_EQ(data_of_page(html), view_of({kick, std::to_string(v.swing_id)}));
  // The bundle is in the page whole (only "</script" guarded).
  std::string js = viewer::bundle_js();
  EXPECT_FALSE(js.empty());
  EXPECT_NE(html.find(js.substr(0, std::min<size_t>(js.size(), 200))), std::string::npos);
  // Default name: beside the database.
  const RunResult d = run_motopt("view " + v.db + " " + kick + " --rate 30");
  ASSERT_EQ(d.exit_code, 0) << d.err;
  EXPECT_TRUE(fs::exists(v.dir / ("kick_view_" + kick + ".html")));

  test::expect_one_line_error(run_motopt("view " + v.db + " 99 --out " + out), "no case with id or hash prefix '99'");
  test::expect_one_line_error(run_motopt("view " + v.db + " " + std::to_string(v.failed_id) + " --out " + out),
                              "is failed: it has no stored trajectory");
  test::expect_one_line_error(run_motopt("view " + v.db + " " + kick + " --rate 600 --out " + out), "--rate");
  test::expect_one_line_error(run_motopt("view " + v.db + " " + kick + " --out " + (v.dir / "no" / "x.html").string()),
                              "--out");
  test::expect_one_line_error(run_motopt("view " + v.db), "case");
  const std::string before = slurp(v.db);
  test::expect_one_line_error(run_motopt("view " + v.db + " " + kick + " --out " + v.db), "is the database itself");
  EXPECT_EQ(slurp(v.db), before);
}

}  // namespace
}  // namespace motopt
