#pragma once
// Self-collision (M19a): capsules fixed in links, each the points within `radius` of a segment a–b
// given in its link's frame, and listed pairs of them; at every constraint instant one row per
// pair keeps the capsules apart: d(segment_A(q), segment_B(q)) − r_A − r_B ≥ margin. [m]
// The capsules come from a robot's collision sidecar (robots/<name>.collision.toml), from the case
// ([[constraints.self_collision.capsule]]), or both; the resolved case holds them all (not the
// sidecar's path), so the case hash follows the sidecar's content and a stored case reads alone.
#include <memory>
#include <string>
#include <vector>

#include "problem/constraint.hpp"

namespace motopt::problem {

/// Where a key was given, for the errors found when the family is bound to a robot.
struct KeyOrigin {
  std::string file;
  int line = 0;
  std::string key;  // dotted, as in the file that gave it
};

struct CapsuleSpec {
  std::string name;
  std::string link;
  Vector3 a = Vector3::Zero(), b = Vector3::Zero();  // the segment's ends in the link frame, m (a = b: a sphere)
  double radius = 0.0;                               // m, > 0
  KeyOrigin name_at, link_at;
};

struct CapsulePairSpec {
  int a = 0, b = 0;  // indices into SelfCollisionSpec::capsules, a ≠ b
  KeyOrigin at;
};

struct SelfCollisionSpec : ConstraintSpec {
  std::vector<CapsuleSpec> capsules;  // the sidecar's first, then the case's
  std::vector<CapsulePairSpec> pairs;
  double margin = 0.0;  // m
  static std::shared_ptr<const ConstraintSpec> read(CaseReader& root, CaseReader& constraints);
  std::unique_ptr<ConstraintFamily> bind(const ProblemContext& ctx) const override;
};

}  // namespace motopt::problem
