// Strict URDF check with TinyXML2: numbers, repeated elements, the link/joint tree (urdf_check.hpp).
#include "model/urdf_check.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <string_view>
#include <vector>

#include <tinyxml2.h>

#include "model/errors.hpp"

namespace motopt::urdf_check {
namespace {

using tinyxml2::XMLElement;

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Allowed values of one number: lo < x (lo_open) or lo ≤ x, and x ≤ hi.
struct Range {
  double lo = -kInf;
  double hi = kInf;
  bool lo_open = false;
  const char* unit = "";
};
constexpr Range kAny{};
constexpr Range kLength{-kMaxLength, kMaxLength, false, " m"};
constexpr Range kAngle{-kMaxAngle, kMaxAngle, false, " rad"};
constexpr Range kSize{0.0, kMaxLength, false, " m"};

std::string fmt(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", x);
  return buf;
}

std::string quote(std::string_view s) {
  constexpr size_t kShown = 60;  // a long attribute is cut so the error stays one readable line
  std::string out = "\"";
  for (char c : s.substr(0, kShown)) out += (c == '\n' || c == '\r' || c == '\t') ? ' ' : c;
  return out + (s.size() > kShown ? "…\"" : "\"");
}

class Checker {
 public:
  explicit Checker(const std::string& file) : file_(file) {}

  [[noreturn]] void fail(const XMLElement* e, const std::string& what, const std::string& msg) const {
    throw InputError(file_, e && e->GetLineNum() > 0 ? e->GetLineNum() : 0, "", (what.empty() ? "" : what + ": ") + msg);
  }

  /// The only <name> child of `e` (nullptr if none); a second one is an error, since urdfdom
  /// would silently read the first.
  const XMLElement* single(const XMLElement* e, const char* name, const std::string& what, bool required = false) const {
    const XMLElement* c = e->FirstChildElement(name);
    if (!c) {
      if (required) fail(e, what, std::string("missing <") + name + "> element");
      return nullptr;
    }
    if (const XMLElement* again = c->NextSiblingElement(name))
      fail(again, what, std::string("second <") + name + "> element (the first is on line " +
                            std::to_string(c->GetLineNum()) + ")");
    return c;
  }

  /// A non-empty string attribute.
  std::string name_attr(const XMLElement* e, const char* attr, const std::string& what) const {
    const char* v = e->Attribute(attr);
    if (!v) fail(e, what, std::string("missing attribute '") + attr + "'");
    if (!*v) fail(e, what, std::string("attribute '") + attr + "' is empty");
    return v;
  }

  /// Attribute `attr` of `e` holding exactly `count` numbers separated by whitespace, each finite
  /// and in `range`. Returns false when the attribute is absent and not required.
  bool numbers(const XMLElement* e, const char* attr, int count, const Range& range, const std::string& what,
               bool required = false, std::vector<double>* out = nullptr) const {
    const char* raw = e->Attribute(attr);
    if (!raw) {
      if (required) fail(e, what, std::string("missing attribute '") + attr + "'");
      return false;
    }
    const std::string_view text(raw);
    const std::string head = std::string("attribute '") + attr + "' = " + quote(text);
    std::vector<std::string_view> parts;
    constexpr std::string_view kSpace = " \t\r\n";
    for (size_t i = text.find_first_not_of(kSpace); i != std::string_view::npos;) {
      const size_t j = text.find_first_of(kSpace, i);
      parts.push_back(text.substr(i, j == std::string_view::npos ? std::string_view::npos : j - i));
      i = j == std::string_view::npos ? j : text.find_first_not_of(kSpace, j);
    }
    if (parts.empty()) fail(e, what, head + " is empty");
    if (static_cast<int>(parts.size()) != count)
      fail(e, what, head + ": expected " + std::to_string(count) + (count == 1 ? " number" : " numbers") +
                        ", got " + std::to_string(parts.size()) + " fields");
    for (std::string_view p : parts) {
      const std::string_view digits = p.size() > 1 && p[0] == '+' ? p.substr(1) : p;  // istream's "+1"
      double x = 0.0;
      const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), x);
      if (ec == std::errc::result_out_of_range)
        fail(e, what, head + ": " + quote(p) + " is outside the range of a double");
      if (ec != std::errc() || end != digits.data() + digits.size() || (p[0] == '+' && digits[0] == '-'))
        fail(e, what, head + ": " + quote(p) + " is not a number");
      if (!std::isfinite(x)) fail(e, what, head + " is not a finite number");
      const bool below = range.lo_open ? !(x > range.lo) : x < range.lo;
      if (below || x > range.hi) {
        std::string allowed;
        if (range.lo == -range.hi) allowed = "within ±" + fmt(range.hi);
        else if (range.hi == kInf) allowed = std::string(range.lo_open ? "> " : "≥ ") + fmt(range.lo);
        else allowed = std::string("in ") + (range.lo_open ? "(" : "[") + fmt(range.lo) + ", " + fmt(range.hi) + "]";
        fail(e, what, head + ": " + fmt(x) + " is not " + allowed + range.unit + " (robots/README.md, limits)");
      }
      if (out) out->push_back(x);
    }
    return true;
  }

  /// The <origin> of `parent` (`what` names the parent, `ow` the origin in messages).
  void pose(const XMLElement* parent, const std::string& what, const std::string& ow) const {
    if (const XMLElement* o = single(parent, "origin", what)) {
      numbers(o, "xyz", 3, kLength, ow);
      numbers(o, "rpy", 3, kAngle, ow);
    }
  }

  void geometry(const XMLElement* parent, const std::string& what) const {
    const XMLElement* g = single(parent, "geometry", what, /*required=*/true);
    const std::string gw = what + "/geometry";
    const XMLElement* shape = g->FirstChildElement();
    if (!shape) fail(g, gw, "no shape element (sphere, box, cylinder or mesh)");
    if (const XMLElement* extra = shape->NextSiblingElement())
      fail(extra, gw, std::string("second shape <") + extra->Name() + "> (urdfdom reads only the first)");
    const std::string name = shape->Name();
    const std::string sw = gw + "/" + name;
    if (name == "sphere") {
      numbers(shape, "radius", 1, kSize, sw, true);
    } else if (name == "box") {
      numbers(shape, "size", 3, kSize, sw, true);
    } else if (name == "cylinder") {
      numbers(shape, "radius", 1, kSize, sw, true);
      numbers(shape, "length", 1, kSize, sw, true);
    } else if (name == "mesh") {
      name_attr(shape, "filename", sw);
      numbers(shape, "scale", 3, kLength, sw);
    } else {
      fail(shape, gw, "unknown shape <" + name + "> (expected sphere, box, cylinder or mesh)");
    }
  }

  void material(const XMLElement* m, const std::string& what) const {
    if (const XMLElement* c = single(m, "color", what)) numbers(c, "rgba", 4, Range{0.0, 1.0}, what + "/color");
    single(m, "texture", what);
  }

  void link(const XMLElement* l, const std::string& name) const {
    const std::string what = "link '" + name + "'";
    if (const XMLElement* in = single(l, "inertial", what)) {
      const std::string iw = what + " inertial";
      pose(in, iw, what + " inertial/origin");
      const XMLElement* mass = single(in, "mass", iw, true);
      numbers(mass, "value", 1, Range{0.0, kMaxMass, false, " kg"}, what + " inertial/mass", true);
      const XMLElement* inertia = single(in, "inertia", iw, true);
      for (const char* a : {"ixx", "ixy", "ixz", "iyy", "iyz", "izz"})
        numbers(inertia, a, 1, Range{-kMaxInertia, kMaxInertia, false, " kg·m²"}, what + " inertial/inertia", true);
    }
    for (const char* kind : {"visual", "collision"}) {
      for (const XMLElement* v = l->FirstChildElement(kind); v; v = v->NextSiblingElement(kind)) {
        const std::string vw = what + " " + kind;
        pose(v, vw, what + " " + kind + "/origin");
        geometry(v, vw);
        if (const XMLElement* m = single(v, "material", vw)) material(m, vw + "/material");
      }
    }
  }

  struct JointInfo {
    std::string name, parent, child;
    const XMLElement* xml = nullptr;
  };

  JointInfo joint(const XMLElement* j, const std::string& name) const {
    const std::string what = "joint '" + name + "'";
    JointInfo info{name, "", "", j};
    const std::string type = name_attr(j, "type", what);
    info.parent = name_attr(single(j, "parent", what, true), "link", what + " parent");
    info.child = name_attr(single(j, "child", what, true), "link", what + " child");
    pose(j, what, what + " origin");
    if (const XMLElement* a = single(j, "axis", what))
      numbers(a, "xyz", 3, Range{-kMaxAxisComponent, kMaxAxisComponent}, what + " axis");
    if (const XMLElement* lim = single(j, "limit", what)) {
      const std::string lw = what + " limit";
      // urdfdom takes a missing lower/upper as 0, which would lock a revolute joint at 0.
      const bool bounded = type == "revolute" || type == "prismatic";
      numbers(lim, "lower", 1, kAngle, lw, bounded);
      numbers(lim, "upper", 1, kAngle, lw, bounded);
      numbers(lim, "effort", 1, Range{0.0, kMaxEffort, true, " N·m"}, lw, true);
      numbers(lim, "velocity", 1, Range{0.0, kMaxVelocity, true, " rad/s"}, lw, true);
    }
    if (const XMLElement* d = single(j, "dynamics", what)) {
      numbers(d, "damping", 1, Range{0.0, kMaxFriction, false, " N·m·s/rad"}, what + " dynamics");
      numbers(d, "friction", 1, Range{0.0, kMaxFriction, false, " N·m"}, what + " dynamics");
    }
    if (const XMLElement* s = single(j, "safety_controller", what))
      for (const char* a : {"soft_lower_limit", "soft_upper_limit", "k_position", "k_velocity"})
        numbers(s, a, 1, kAny, what + " safety_controller");
    if (const XMLElement* c = single(j, "calibration", what))
      for (const char* a : {"rising", "falling"}) numbers(c, a, 1, kAny, what + " calibration");
    if (const XMLElement* m = single(j, "mimic", what))
      for (const char* a : {"multiplier", "offset"}) numbers(m, a, 1, kAny, what + " mimic");
    return info;
  }

 private:
  const std::string& file_;
};

}  // namespace

Summary check_urdf_text(const std::string& file, const std::string& text) {
  Checker ck(file);
  tinyxml2::XMLDocument doc;
  // TinyXML2 parses without recursion past its element depth limit (an error, not a crash).
  if (doc.Parse(text.data(), text.size()) != tinyxml2::XML_SUCCESS)
    throw InputError(file, doc.ErrorLineNum(), "", std::string("not well-formed XML (") +
                     doc.ErrorName() + ")");
  const XMLElement* robot = doc.RootElement();
  if (!robot) throw InputError(file, 0, "", "no <robot> element");
  if (std::string_view(robot->Name()) != "robot")
    ck.fail(robot, "", std::string("top-level element is <") + robot->Name() + ">, expected <robot>");
  if (const XMLElement* second = robot->NextSiblingElement())
    ck.fail(second, "", std::string("second top-level element <") + second->Name() + "> after <robot>");
  ck.name_attr(robot, "name", "robot");

  for (const XMLElement* m = robot->FirstChildElement("material"); m; m = m->NextSiblingElement("material"))
    ck.material(m, "material '" + ck.name_attr(m, "name", "material") + "'");

  Summary sum;
  std::map<std::string, const XMLElement*> links;  // name → element
  std::vector<std::string> link_order;
  for (const XMLElement* l = robot->FirstChildElement("link"); l; l = l->NextSiblingElement("link")) {
    if (++sum.links > kMaxLinks)
      ck.fail(l, "", "more than " + std::to_string(kMaxLinks) + " links (robots/README.md, limits)");
    const std::string name = ck.name_attr(l, "name", "link");
    if (const auto [it, fresh] = links.emplace(name, l); !fresh)
      ck.fail(l, "link '" + name + "'", "duplicate link name (first on line " + std::to_string(it->second->GetLineNum()) + ")");
    link_order.push_back(name);
    ck.link(l, name);
  }
  if (links.empty()) ck.fail(robot, "", "no <link> elements");

  std::vector<Checker::JointInfo> joints;
  std::map<std::string, int> joint_of_name;
  std::map<std::string, int> parent_joint;  // child link → joint index
  for (const XMLElement* j = robot->FirstChildElement("joint"); j; j = j->NextSiblingElement("joint")) {
    if (++sum.joints > kMaxLinks)
      ck.fail(j, "", "more than " + std::to_string(kMaxLinks) + " joints (robots/README.md, limits)");
    const std::string name = ck.name_attr(j, "name", "joint");
    const std::string what = "joint '" + name + "'";
    if (joint_of_name.count(name))
      ck.fail(j, what, "duplicate joint name (first on line " +
                           std::to_string(joints[joint_of_name[name]].xml->GetLineNum()) + ")");
    Checker::JointInfo info = ck.joint(j, name);
    for (const std::string* l : {&info.parent, &info.child})
      if (!links.count(*l))
        ck.fail(j, what, (l == &info.parent ? "parent" : "child") + std::string(" link '") + *l + "' does not exist");
    if (info.parent == info.child)
      ck.fail(j, what, "parent and child are the same link '" + info.child + "' (a kinematic loop)");
    if (const auto it = parent_joint.find(info.child); it != parent_joint.end())
      ck.fail(j, what, "link '" + info.child + "' already has the parent joint '" + joints[it->second].name +
                           "' (a link has one parent; closed chains are not supported)");
    parent_joint[info.child] = static_cast<int>(joints.size());
    joint_of_name[name] = static_cast<int>(joints.size());
    joints.push_back(std::move(info));
    sum.joint_order.push_back(name);
  }

  // With one parent per link, the links form a tree iff exactly one has no parent and every link
  // is reachable from it; an unreachable link hangs from a loop of joints.
  std::vector<std::string> roots;
  for (const auto& l : link_order)
    if (!parent_joint.count(l)) roots.push_back(l);
  // A loop among links that all have a parent: follow parents from `start` until a link repeats.
  auto loop_error = [&](const std::string& start) {
    std::map<std::string, bool> seen;
    std::string l = start;
    while (!seen[l]) {
      seen[l] = true;
      l = joints[parent_joint.at(l)].parent;
    }
    const Checker::JointInfo& j = joints[parent_joint.at(l)];
    ck.fail(j.xml, "joint '" + j.name + "'", "closes a kinematic loop through link '" + l + "' (a URDF must be a tree)");
  };
  if (roots.empty()) loop_error(link_order.front());
  if (roots.size() > 1)
    ck.fail(links.at(roots[1]), "link '" + roots[1] + "'",
            "a second root link (no parent joint) besides '" + roots[0] + "': every link but the root needs a parent joint");
  std::multimap<std::string, std::string> children;
  for (const auto& j : joints) children.emplace(j.parent, j.child);
  std::map<std::string, bool> reached{{roots[0], true}};
  std::vector<std::string> stack{roots[0]};
  while (!stack.empty()) {
    const std::string l = stack.back();
    stack.pop_back();
    for (auto [it, end] = children.equal_range(l); it != end; ++it)
      if (!reached[it->second]) reached[it->second] = true, stack.push_back(it->second);
  }
  for (const auto& l : link_order)
    if (!reached[l]) loop_error(l);
  return sum;
}

}  // namespace motopt::urdf_check
