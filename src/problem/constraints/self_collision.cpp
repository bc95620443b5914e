#include "problem/constraints/self_collision.hpp"

#include <algorithm>
#include <filesystem>

#include "dynamics/kinematics.hpp"
#include "dynamics/segment_distance.hpp"
#include "model/toml_util.hpp"
#include "problem/case.hpp"

namespace motopt::problem {
namespace tu = toml_util;
namespace {

class SelfCollision final : public ConstraintFamily {
 public:
  SelfCollision(const ProblemContext& ctx, const SelfCollisionSpec& spec) : model_(ctx.model), spec_(spec) {
    for (const CapsuleSpec& c : spec.capsules) {
      try {
        link_.push_back(ctx.model.link_index(c.link));
      } catch (const InputError& e) {
        throw InputError(c.link_at.file, c.link_at.line, c.link_at.key, e.problem());
      }
    }
    for (const CapsulePairSpec& p : spec.pairs) {
      const int la = link_[p.a], lb = link_[p.b];
      // Links merged into one body (fixed joints, or both on the support body) never move apart.
      if (model_.links[la].body == model_.links[lb].body)
        throw InputError(p.at.file, p.at.line, p.at.key,
                         "capsules '" + spec.capsules[p.a].name + "' and '" + spec.capsules[p.b].name + "' are fixed in links " +
                             spec.capsules[p.a].link + " and " + spec.capsules[p.b].link +
                             " of one rigid body: their distance never changes");
      std::vector<int> joints = joints_moving(ctx, la);
      for (int j : joints_moving(ctx, lb)) joints.push_back(j);
      std::sort(joints.begin(), joints.end());
      joints.erase(std::unique(joints.begin(), joints.end()), joints.end());
      joints_.push_back(std::move(joints));
    }
  }
  Curvature curvature() const override { return Curvature::kState; }
  void path_rows(int instant, bool, std::vector<Row>& rows) const override {
    for (size_t p = 0; p < spec_.pairs.size(); ++p) {
      Row r;
      r.instant = instant, r.index = static_cast<int>(p);
      r.lo = spec_.margin, r.hi = kIpoptInf;
      r.joints = joints_[p];
      rows.push_back(std::move(r));
    }
  }
  double value(const Row& r, const InstantState& st) const override {
    const CapsulePairSpec& p = spec_.pairs[r.index];
    return closest(p, st).distance - spec_.capsules[p.a].radius - spec_.capsules[p.b].radius;
  }
  void gradient(const Row& r, InstantState& st, RowScratch& s, double* cq, double* cqd, double* cqdd) const override {
    const CapsulePairSpec& p = spec_.pairs[r.index];
    const CapsuleSpec &A = spec_.capsules[p.a], &B = spec_.capsules[p.b];
    const dynamics::SegmentDistance d = closest(p, st);
    // Envelope theorem: ∂d/∂q = n · (J_pA − J_pB), the closest points held fixed in their links
    // (p_A = a + s (b − a) in A's link frame, p_B likewise with t).
    dynamics::point_jacobian(model_, st.data, link_[p.a], A.a + d.s * (A.b - A.a), s.J_a);
    dynamics::point_jacobian(model_, st.data, link_[p.b], B.a + d.t * (B.b - B.a), s.J_b);
    for (size_t e = 0; e < r.joints.size(); ++e) {
      const int j = r.joints[e];
      cq[e] = d.n.dot(s.J_a.col(j) - s.J_b.col(j));
      cqd[e] = cqdd[e] = 0.0;
    }
  }

 private:
  /// The closest pair of the two capsules' segments, in W.
  dynamics::SegmentDistance closest(const CapsulePairSpec& p, const InstantState& st) const {
    const CapsuleSpec &A = spec_.capsules[p.a], &B = spec_.capsules[p.b];
    const int la = link_[p.a], lb = link_[p.b];
    return dynamics::segment_distance(dynamics::point_position(model_, st.data, la, A.a),
                                      dynamics::point_position(model_, st.data, la, A.b),
                                      dynamics::point_position(model_, st.data, lb, B.a),
                                      dynamics::point_position(model_, st.data, lb, B.b));
  }

  const Model& model_;
  SelfCollisionSpec spec_;
  std::vector<int> link_;                 // per capsule
  std::vector<std::vector<int>> joints_;  // per pair: the joints moving either link, sorted
};

KeyOrigin origin(const CaseReader& r, const std::string& key) {
  const toml::node* n = r.table() ? r.table()->get(key) : nullptr;
  const int line = n && n->source().begin.line > 0 ? static_cast<int>(n->source().begin.line) : 0;
  return {r.file(), line, r.prefix() + key};
}

std::string at_text(const KeyOrigin& o) {
  return o.file + (o.line > 0 ? ":" + std::to_string(o.line) : "") + " key '" + o.key + "'";
}

/// The [[capsule]] elements of `r` appended to `out`; a name already in `out` is an error.
void read_capsules(CaseReader& r, std::vector<CapsuleSpec>& out, const std::string& doc) {
  r.each("capsule", doc, [&](CaseReader& e) {
    CapsuleSpec c;
    c.name = e.string("name", "the capsule's name, as `pairs` cite it");
    c.link = e.string("link", "the link it is fixed in");
    c.a = e.vector3("a", Range::magnitude(kMaxLength), "m", "one end of its segment, in the link's frame");
    c.b = e.vector3("b", Range::magnitude(kMaxLength), "m", "the other end (b = a: a sphere)");
    c.radius = e.number("radius", Range::open_closed(0.0, kMaxLength), "m",
                        "the capsule is every point within radius of the segment");
    if (e.is_documenting()) return;
    if (c.name.empty()) throw e.error("name", "must not be empty");
    for (const CapsuleSpec& o : out)
      if (o.name == c.name) throw e.error("name", "duplicate capsule name '" + c.name + "' (also at " + at_text(o.name_at) + ")");
    c.name_at = origin(e, "name"), c.link_at = origin(e, "link");
    out.push_back(std::move(c));
  });
}

/// The pairs `given` under `key` of `r` as indices into `capsules`: each name known, two different
/// capsules on two different links, each pair once.
std::vector<CapsulePairSpec> resolve_pairs(const CaseReader& r, const std::string& key,
                                           const std::vector<std::vector<std::string>>& given,
                                           const std::vector<CapsuleSpec>& capsules) {
  const toml::array* nodes = r.table() ? r.table()->get_as<toml::array>(key) : nullptr;
  std::vector<CapsulePairSpec> out;
  for (size_t i = 0; i < given.size(); ++i) {
    const toml::node* n = nodes && i < nodes->size() ? &(*nodes)[i] : nullptr;
    const std::string element = r.prefix() + key + "[" + std::to_string(i) + "]";
    auto fail = [&](const std::string& problem) { return tu::key_error(r.file(), n, element, problem); };
    int index[2];
    for (int k = 0; k < 2; ++k) {
      const auto it = std::find_if(capsules.begin(), capsules.end(), [&](const CapsuleSpec& c) { return c.name == given[i][k]; });
      if (it == capsules.end()) {
        std::string names;
        for (const CapsuleSpec& c : capsules) names += (names.empty() ? "" : ", ") + c.name;
        throw fail("unknown capsule '" + given[i][k] + "' (capsules: " + (names.empty() ? "none" : names) + ")");
      }
      index[k] = static_cast<int>(it - capsules.begin());
    }
    if (index[0] == index[1]) throw fail("pairs capsule '" + given[i][0] + "' with itself");
    if (capsules[index[0]].link == capsules[index[1]].link)
      throw fail("capsules '" + given[i][0] + "' and '" + given[i][1] + "' are both fixed in link " +
                 capsules[index[0]].link + ": their distance never changes");
    for (size_t j = 0; j < out.size(); ++j)
      if (std::minmax(out[j].a, out[j].b) == std::minmax(index[0], index[1]))
        throw fail("the pair is listed twice (also " + r.prefix() + key + "[" + std::to_string(j) + "])");
    const int line = n && n->source().begin.line > 0 ? static_cast<int>(n->source().begin.line) : 0;
    out.push_back({index[0], index[1], {r.file(), line, element}});
  }
  return out;
}

const char* const kPairsDoc = "pairs of capsule names [[\"A\", \"B\"], …], one row per pair at every constraint instant";

}  // namespace

std::shared_ptr<const ConstraintSpec> SelfCollisionSpec::read(CaseReader&, CaseReader& constraints) {
  // Without the table the family is off and writes nothing: the resolved table, hence the hash,
  // of every case that does not use it stays what it was before the family existed.
  if (!constraints.is_documenting() && !constraints.contains("self_collision")) return nullptr;
  CaseReader sc = constraints.section(
      "self_collision", "capsules fixed in links kept apart, pair by pair, at every constraint instant (M19a)");
  // The sidecar's path is not written to the resolved case: its capsules and pairs are (below).
  sc.informative_string("capsules",
                        "collision sidecar (robots/<name>.collision.toml), relative to the case file; its "
                        "[[capsule]] tables and its `pairs` are copied into the resolved case");
  auto spec = std::make_shared<SelfCollisionSpec>();
  std::optional<std::vector<CapsulePairSpec>> sidecar_pairs;
  const toml::node* sidecar = sc.table() ? sc.table()->get("capsules") : nullptr;
  if (sidecar && !sc.is_documenting() && !sidecar->as_string()->get().empty()) {
    std::filesystem::path path(sidecar->as_string()->get());
    if (path.is_relative() && !sc.base_dir().empty()) path = std::filesystem::path(sc.base_dir()) / path;
    const std::string file = path.lexically_normal().string();
    // The project's one input reader.
    const toml::table doc = [&] {
      try {
        return tu::parse_file(file);
      } catch (const TomlSyntaxError&) {
        throw;  // its own FILE:LINE:COL first
      } catch (const InputError& e) {
        throw sc.error("capsules", e.what());  // missing, a folder, empty: the case's key names it
      }
    }();
    CaseReader side(doc, file, path.parent_path().string());
    read_capsules(side, spec->capsules, "a capsule");
    if (auto given = side.optional_string_lists("pairs", 2, kPairsDoc))
      sidecar_pairs = resolve_pairs(side, "pairs", *given, spec->capsules);
    side.check_unknown_keys();
  }
  read_capsules(sc, spec->capsules, "a capsule fixed in a link, added to the sidecar's");
  const auto pairs = sc.optional_string_lists("pairs", 2, std::string(kPairsDoc) + " (default: the sidecar's)");
  spec->margin = sc.number("margin", 0.0, Range::closed(0.0, kMaxLength), "m",
                           "least clearance between the capsules of a pair");
  if (sc.is_documenting() || (spec->capsules.empty() && !pairs)) return nullptr;
  if (pairs) spec->pairs = resolve_pairs(sc, "pairs", *pairs, spec->capsules);
  else if (sidecar_pairs) spec->pairs = *sidecar_pairs;
  else throw sc.error("pairs", "missing: neither the case nor its capsules sidecar lists pairs");

  // The resolved case: every capsule and pair as they are used, so that it reads alone.
  toml::array capsules, pair_names;
  for (const CapsuleSpec& c : spec->capsules)
    capsules.push_back(toml::table{{"name", c.name},
                                   {"link", c.link},
                                   {"a", toml::array{c.a.x(), c.a.y(), c.a.z()}},
                                   {"b", toml::array{c.b.x(), c.b.y(), c.b.z()}},
                                   {"radius", c.radius}});
  for (const CapsulePairSpec& p : spec->pairs)
    pair_names.push_back(toml::array{spec->capsules[p.a].name, spec->capsules[p.b].name});
  if (!capsules.empty()) sc.set_resolved("capsule", capsules);
  sc.set_resolved("pairs", pair_names);
  return spec->pairs.empty() ? nullptr : spec;
}

std::unique_ptr<ConstraintFamily> SelfCollisionSpec::bind(const ProblemContext& ctx) const {
  return std::make_unique<SelfCollision>(ctx, *this);
}

}  // namespace motopt::problem
