#include "dynamics/segment_distance.hpp"

#include <algorithm>
#include <limits>

namespace motopt::dynamics {

namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();
// A cross product or a squared length below the rounding of its own terms is zero: parallel
// when |d_a × d_b|² ≤ (8 eps)² |d_a|² |d_b|² (sin θ ≤ 8 eps), a point when
// |d|² ≤ (8 eps)² (|d_a|² + |d_b|² + |a0 − b0|²). Either rule then changes the distance by at
// most ~8 eps times the segments' extent, the rounding of the inputs themselves.
constexpr double kRoundingSq = 64.0 * kEps * kEps;

double clamp01(double x) { return std::clamp(x, 0.0, 1.0); }

}  // namespace

SegmentDistance segment_distance(const Vector3& a0, const Vector3& a1, const Vector3& b0, const Vector3& b1) {
  const Vector3 d_a = a1 - a0, d_b = b1 - b0, r = a0 - b0;
  const double aa = d_a.squaredNorm(), bb = d_b.squaredNorm(), ab = d_a.dot(d_b);
  const double ar = d_a.dot(r), br = d_b.dot(r);
  const double extent_sq = aa + bb + r.squaredNorm();
  const bool a_is_point = aa <= kRoundingSq * extent_sq, b_is_point = bb <= kRoundingSq * extent_sq;

  // |a(s) − b(t)|² = |r + s d_a − t d_b|². For fixed s the best t is (br + s ab)/bb, for fixed t
  // the best s is (t ab − ar)/aa (each then clamped to [0, 1]: the square is convex).
  double s = 0.5, t = 0.5;
  if (a_is_point && b_is_point) {
    // s = t = ½
  } else if (a_is_point) {
    t = clamp01((br + s * ab) / bb);
  } else if (b_is_point) {
    s = clamp01((t * ab - ar) / aa);
  } else {
    // Lines' closest pair from the Lagrange identity: with m = d_a × d_b,
    // s = m·(d_b × r)/|m|². Forming |m|² from the cross product (not aa bb − ab²) keeps s
    // accurate down to sin θ ~ eps: the dot form loses 1/sin²θ to cancellation.
    const Vector3 m = d_a.cross(d_b);
    const double mm = m.squaredNorm();
    if (mm <= kRoundingSq * aa * bb) {
      // Parallel: the middle of the range of s facing B (B's endpoints projected on A's line,
      // intersected with [0, 1]); clamped, it is A's nearer end when they do not overlap.
      const double s_b0 = -ar / aa, s_b1 = (ab - ar) / aa;
      const double lo = std::max(0.0, std::min(s_b0, s_b1)), hi = std::min(1.0, std::max(s_b0, s_b1));
      s = clamp01(0.5 * (lo + hi));
      t = clamp01((br + s * ab) / bb);
    } else {
      s = clamp01(m.dot(d_b.cross(r)) / mm);
      t = (br + s * ab) / bb;
      // Outside [0, 1] the optimum lies on that edge of the square: clamp t, re-minimise s.
      if (t < 0.0) {
        t = 0.0;
        s = clamp01(-ar / aa);
      } else if (t > 1.0) {
        t = 1.0;
        s = clamp01((ab - ar) / aa);
      }
    }
  }

  SegmentDistance out;
  out.s = s;
  out.t = t;
  out.point_a = a0 + s * d_a;
  out.point_b = b0 + t * d_b;
  const Vector3 diff = out.point_a - out.point_b;
  out.distance = diff.norm();
  if (out.distance > 0.0) out.n = diff / out.distance;
  return out;
}

}  // namespace motopt::dynamics
