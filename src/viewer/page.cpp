#include "viewer/page.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <set>

#include <Eigen/Geometry>

#include "dynamics/rnea.hpp"
#include "model/errors.hpp"
#include "problem/constraints/contact.hpp"
#include "problem/constraints/position.hpp"
#include "study/stored_case.hpp"
#include "viewer/bundle.hpp"

namespace motopt::viewer {
namespace {

using Json = nlohmann::ordered_json;

/// A number of the view data, null when not finite (JSON has no NaN).
Json exact(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

/// A number of the per-frame tables (poses, series, paths): 7 significant digits (far below what a
/// page can show; the file stays small), null when not finite.
Json num(double v) {
  if (!std::isfinite(v)) return nullptr;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.7g", v);
  return std::strtod(buf, nullptr);
}

Json vec3(const Vector3& p) { return Json::array({num(p.x()), num(p.y()), num(p.z())}); }
Json exact3(const Vector3& p) { return Json::array({exact(p.x()), exact(p.y()), exact(p.z())}); }

/// [px, py, pz, qx, qy, qz, qw], the quaternion with qw ≥ 0; `round`: 7 significant digits.
void append_pose(Json& out, const Pose& X, bool round = true) {
  Eigen::Quaterniond q(X.R);
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  for (double v : {X.p.x(), X.p.y(), X.p.z(), q.x(), q.y(), q.z(), q.w()}) out.push_back(round ? num(v) : exact(v));
}

/// A constant pose (a visual's origin), every digit.
Json pose(const Pose& X) {
  Json j = Json::array();
  append_pose(j, X, false);
  return j;
}

Json visual_json(const Visual& v) {
  Json j = Json::object();
  j["origin"] = pose(v.X_link_visual);
  j["color"] = nullptr;
  if (const auto& c = v.rgba)
    j["color"] = Json::array({exact((*c)[0]), exact((*c)[1]), exact((*c)[2]), exact((*c)[3])});
  switch (v.shape) {
    case Visual::Shape::kBox:
      j["type"] = "box";
      j["size"] = exact3(v.size);
      break;
    case Visual::Shape::kCylinder:
      j["type"] = "cylinder";
      j["radius"] = exact(v.radius);
      j["length"] = exact(v.length);
      break;
    case Visual::Shape::kSphere:
      j["type"] = "sphere";
      j["radius"] = exact(v.radius);
      break;
    case Visual::Shape::kMesh:
      break;  // not drawable: the page cannot read files (links_json falls back to capsules)
  }
  return j;
}

}  // namespace

Json links_json(const Model& model) {
  dynamics::Data data(model);
  dynamics::forward_kinematics(model, data, Eigen::VectorXd::Zero(model.nq));
  std::map<std::string, std::vector<int>> children;
  for (int l = 0; l < static_cast<int>(model.links.size()); ++l)
    if (!model.links[l].urdf_parent.empty()) children[model.links[l].urdf_parent].push_back(l);
  Json links = Json::array();
  for (int l = 0; l < static_cast<int>(model.links.size()); ++l) {
    const LinkFrame& link = model.links[l];
    Json visuals = Json::array();
    for (const Visual& v : link.visuals)
      if (v.shape != Visual::Shape::kMesh) visuals.push_back(visual_json(v));
    if (visuals.empty()) {
      // A child's origin is its joint's, fixed in this link's frame whatever q: read it at q = 0.
      const Pose X_W_link = dynamics::link_pose(model, data, l);
      std::vector<Vector3> ends;
      double longest = 0.0;
      for (int c : children[link.name]) {
        ends.push_back(X_W_link.inverse().act(dynamics::link_pose(model, data, c).p));
        longest = std::max(longest, ends.back().norm());
      }
      if (ends.empty()) ends.push_back(Vector3::Zero());
      const double radius = std::clamp(kCapsuleRadiusFraction * longest, kCapsuleRadiusMin, kCapsuleRadiusMax);
      for (const Vector3& e : ends) {
        Json cap = Json::object();
        cap["origin"] = pose(Pose::identity());
        cap["color"] = nullptr;
        cap["type"] = "capsule";
        cap["radius"] = exact(radius);
        cap["from"] = exact3(Vector3::Zero());
        cap["to"] = exact3(e);
        visuals.push_back(std::move(cap));
      }
    }
    Json j = Json::object();
    j["name"] = link.name;
    j["parent"] = link.urdf_parent.empty() ? Json(nullptr) : Json(link.urdf_parent);
    j["visuals"] = std::move(visuals);
    links.push_back(std::move(j));
  }
  return links;
}

namespace {

Json optional_number(const std::optional<double>& v) { return v ? exact(*v) : Json(nullptr); }

/// "case 4 · 3fa2c19e0b7d · friction.cr = 20, …" (the swept fields the case was registered with).
std::string case_label(const store::StoredCase& sc) {
  std::string label = "case " + std::to_string(sc.id) + " · " + sc.hash.substr(0, 12);
  const Json fields = Json::parse(sc.fields.empty() ? "{}" : sc.fields, nullptr, /*allow_exceptions=*/false);
  std::string text;
  if (fields.is_object())
    for (const auto& [k, v] : fields.items())
      text += (text.empty() ? "" : ", ") + k + " = " + (v.is_string() ? v.get<std::string>() : v.dump());
  return text.empty() ? label : label + " · " + text;
}

std::string html_escape(const std::string& s) {
  std::string out;
  for (char ch : s) {
    switch (ch) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += ch;
    }
  }
  return out;
}

/// `text` with every "</tag" (any case) written "<\/tag": inside a script or style element only
/// "</script" or "</style" could end it, and "\/" reads as "/" in JS and CSS strings and comments.
std::string guard_end_tag(const std::string& text, const std::string& tag) {
  std::string out;
  out.reserve(text.size());
  for (size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '<' && i + 1 < text.size() && text[i + 1] == '/' && i + 2 + tag.size() <= text.size() &&
        std::equal(tag.begin(), tag.end(), text.begin() + i + 2,
                   [](char a, char b) { return a == std::tolower(static_cast<unsigned char>(b)); })) {
      out += "<\\/";
      ++i;
      continue;
    }
    out += text[i];
  }
  return out;
}

}  // namespace

void check_view_rate(double rate) {
  if (!(rate > 0.0 && rate <= kMaxRateHz)) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "--rate: %g Hz is not in (0, %g] Hz (the page holds every frame)", rate, kMaxRateHz);
    throw InputError(buf);
  }
}

Json case_view(const std::string& db_path, const store::StoredCase& sc, const std::string& key,
               const std::vector<solver::IterationLog>& log, double rate) {
  check_view_rate(rate);
  const study::RebuiltCase rc = study::rebuild_stored_case(db_path, sc);
  const problem::Case& c = *rc.c;
  const Model& model = *rc.model;
  const problem::MotionProblem& problem = *rc.problem;
  const double tf = rc.tf();
  const double frames = std::floor(tf * rate) + 1.0;
  if (frames > kMaxFrames) {
    char buf[160];
    std::snprintf(buf, sizeof buf, ": tf = %.4g s gives %.0f frames at --rate %g Hz; at most %d a case (lower --rate)",
                  tf, frames, rate, kMaxFrames);
    throw InputError(rc.name + buf);
  }
  const std::vector<problem::TrajectorySample> samples = problem.sample(rc.x.data(), rate);

  Json j = Json::object();
  j["key"] = key;
  j["label"] = case_label(sc);
  j["study"] = sc.study.empty() ? Json(nullptr) : Json(sc.study);
  j["status"] = sc.status;
  j["ipopt_status"] = sc.result ? Json(sc.result->ipopt_status) : Json(nullptr);
  j["energy"] = sc.result ? optional_number(sc.result->energy) : Json(nullptr);
  j["objective"] = sc.result ? optional_number(sc.result->objective) : Json(nullptr);
  j["iterations"] = sc.result ? Json(sc.result->iterations) : Json(nullptr);
  j["tf"] = exact(tf);
  Json joints = Json::array();
  for (int k : model.urdf_joint_order) joints.push_back(model.joint_names[k]);
  j["joints"] = joints;
  j["links"] = links_json(model);

  // Frames: every link's world pose at each sample, and the series in the URDF's joint order.
  const int nl = static_cast<int>(model.links.size());
  Json t = Json::array(), poses = Json::array();
  Json q = Json::array(), qd = Json::array(), u = Json::array(), wrench = Json::array(), cop = Json::array(),
       power = Json::array();
  std::vector<std::vector<Vector3>> origins(samples.size(), std::vector<Vector3>(nl));
  dynamics::Data data(model);
  for (size_t i = 0; i < samples.size(); ++i) {
    const problem::TrajectorySample& s = samples[i];
    dynamics::forward_kinematics(model, data, s.q);
    Json row = Json::array();
    for (int l = 0; l < nl; ++l) {
      const Pose X_W_link = dynamics::link_pose(model, data, l);
      origins[i][l] = X_W_link.p;
      append_pose(row, X_W_link);
    }
    poses.push_back(std::move(row));
    t.push_back(exact(s.t));
    Json qi = Json::array(), qdi = Json::array(), ui = Json::array();
    for (int k : model.urdf_joint_order) {
      qi.push_back(num(s.q[k]));
      qdi.push_back(num(s.qd[k]));
      ui.push_back(num(s.u[k]));
    }
    q.push_back(std::move(qi)), qd.push_back(std::move(qdi)), u.push_back(std::move(ui));
    Json w = Json::array();
    for (int k = 0; k < 6; ++k) w.push_back(num(s.base_wrench[k]));
    wrench.push_back(std::move(w));
    cop.push_back(Json::array({num(s.cop_x), num(s.cop_y)}));
    power.push_back(num(s.power));
  }
  j["frames"] = {{"rate", exact(rate)}, {"t", std::move(t)}, {"link_poses", std::move(poses)}};
  // Power is NaN at every sample without actuator data: the contract's null.
  if (std::all_of(power.begin(), power.end(), [](const Json& p) { return p.is_null(); })) power = nullptr;
  j["series"] = {{"q", std::move(q)},   {"qd", std::move(qd)},   {"u", std::move(u)},
                 {"base_wrench", std::move(wrench)}, {"cop", std::move(cop)}, {"power", std::move(power)}};

  if (const auto* contact = c.constraint<problem::ContactSpec>())
    j["sole"] = {{"link", c.support_link},
                 {"x", Json::array({exact(contact->sole_x_min), exact(contact->sole_x_max)})},
                 {"y", Json::array({exact(contact->sole_y_min), exact(contact->sole_y_max)})},
                 {"z", exact(-c.z_surf)}};
  else
    j["sole"] = nullptr;

  // The links the case places (constraints.position), their path and their targets.
  Json feet = Json::array(), targets = Json::array();
  if (const auto* positions = c.constraint<problem::PositionsSpec>()) {
    std::set<std::string> seen;
    for (const problem::PositionSpec& p : positions->positions) {
      if (p.link.empty()) continue;
      targets.push_back(
          {{"link", p.link}, {"t", exact(p.at * tf)}, {"position", exact3(p.position)}, {"axes", p.axes}});
      if (!seen.insert(p.link).second) continue;
      const int l = model.link_index(p.link);
      Json path = Json::array();
      for (const auto& o : origins) path.push_back(vec3(o[l]));
      feet.push_back({{"link", p.link}, {"path", std::move(path)}});
    }
  }
  j["feet"] = std::move(feet);
  j["targets"] = std::move(targets);

  Json instants = Json::array();
  for (int i : problem.constraint_instants()) instants.push_back(exact(problem.instants()[i].s * tf));
  j["instants"] = std::move(instants);

  Json iter = Json::array(), objective = Json::array(), inf_pr = Json::array(), inf_du = Json::array(),
       mu = Json::array(), alpha_pr = Json::array(), restoration = Json::array();
  for (const solver::IterationLog& it : log) {
    iter.push_back(it.iter), objective.push_back(exact(it.objective)), inf_pr.push_back(exact(it.inf_pr));
    inf_du.push_back(exact(it.inf_du)), mu.push_back(exact(it.mu)), alpha_pr.push_back(exact(it.alpha_pr));
    restoration.push_back(it.restoration);
  }
  j["convergence"] = {{"iter", std::move(iter)}, {"objective", std::move(objective)}, {"inf_pr", std::move(inf_pr)},
                      {"inf_du", std::move(inf_du)}, {"mu", std::move(mu)}, {"alpha_pr", std::move(alpha_pr)},
                      {"restoration", std::move(restoration)}};
  return j;
}

Json view_data(store::Database& db, const std::vector<std::string>& keys, double rate, std::vector<int64_t>* ids_out) {
  if (keys.empty()) throw InputError("view: give at least one case");
  Json cases = Json::array();
  std::map<int64_t, std::string> given;  // case id → the key that named it
  std::string ids;
  for (const std::string& key : keys) {
    const store::StoredCase sc = db.find_case(key);
    if (const auto it = given.find(sc.id); it != given.end())
      throw InputError(db.path() + ": case " + std::to_string(sc.id) + " is given twice ('" + it->second + "' and '" +
                       key + "')");
    given[sc.id] = key;
    if (ids_out) ids_out->push_back(sc.id);
    ids += (ids.empty() ? "" : ", ") + std::to_string(sc.id);
    cases.push_back(case_view(db.path(), sc, key, db.iteration_log(sc.id), rate));
  }
  Json view = Json::object();
  view["format"] = "motopt-view";
  view["version"] = 1;
  view["title"] = db.path() + ": case" + (keys.size() == 1 ? " " : "s ") + ids;
  view["cases"] = std::move(cases);
  return view;
}

void require_bundle() {
  if (!have_bundle())
    throw InputError(
        "motopt was built without the viewer's page (run ./setup.sh deps, which runs npm ci in src/viewer/web, "
        "then rebuild)");
}

std::string page_html(const Json& view) {
  require_bundle();
  return page_html(view, bundle_js(), bundle_css());
}

std::string page_html(const Json& view, const std::string& js, const std::string& css) {
  // '<' only occurs inside JSON strings, where \u003c is the same character.
  std::string data;
  for (char ch : view.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace)) {
    if (ch == '<')
      data += "\\u003c";
    else
      data += ch;
  }
  const std::string title = view.contains("title") && view["title"].is_string() ? view["title"].get<std::string>()
                                                                                 : "motopt view";
  std::string html;
  html += "<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  html += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  html += "<title>" + html_escape(title) + "</title>\n";
  html += "<style>\n" + guard_end_tag(css, "style") + "\n</style>\n</head>\n<body>\n";
  html += "<script>window.MOTOPT_VIEW = " + data + ";</script>\n";
  html += "<script>\n" + guard_end_tag(js, "script") + "\n</script>\n</body>\n</html>\n";
  return html;
}

}  // namespace motopt::viewer
