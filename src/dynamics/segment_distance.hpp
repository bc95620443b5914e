#pragma once
// Distance between two line segments in one frame, with its gradient in the four endpoints.
#include <Eigen/Core>

#include "model/spatial.hpp"

namespace motopt::dynamics {

/// Closest pair of the segments A = [a0, a1] and B = [b0, b1]: point_a = a0 + s (a1 − a0),
/// point_b = b0 + t (b1 − b0), distance = |point_a − point_b|, n = (point_a − point_b) / distance.
struct SegmentDistance {
  double distance = 0.0;
  double s = 0.0, t = 0.0;                // in [0, 1]
  Vector3 point_a = Vector3::Zero();
  Vector3 point_b = Vector3::Zero();
  Vector3 n = Vector3::Zero();            // unit, from B to A; zero when distance = 0

  /// Columns ∂distance/∂a0, ∂/∂a1, ∂/∂b0, ∂/∂b1 = (1 − s) n, s n, −(1 − t) n, −t n. By the
  /// envelope theorem (distance = min over (s, t) of |a(s) − b(t)|, the minimiser's own change
  /// does not count) this is the gradient wherever the closest pair is unique and distance > 0.
  Eigen::Matrix<double, 3, 4> gradient() const {
    Eigen::Matrix<double, 3, 4> g;
    g << (1.0 - s) * n, s * n, -(1.0 - t) * n, -t * n;
    return g;
  }
};

/// Minimises |a(s) − b(t)| over the unit square: the unconstrained minimiser of the two lines,
/// then clamping s, t to [0, 1] and re-minimising the other parameter (Ericson, Real-Time
/// Collision Detection §5.1.9). Where the minimiser is not unique, the choices are:
///  - a segment of zero length (to rounding): its parameter is ½, so its two endpoints share the
///    gradient equally (the mean of the one-sided derivatives when they separate);
///  - parallel segments: s is the middle of the range of s over which A faces B (B's endpoints
///    projected on A's line, intersected with [0, 1]; clamped to the nearer end when they do not
///    overlap), t the projection of point_a on B. The distance is continuous everywhere, but no
///    choice of (s, t) is continuous across parallel configurations (a slight tilt either way puts
///    the closest pair at either end of the overlap); this one is continuous among parallel
///    configurations, symmetric in A and B, and meets the unique pair as the overlap shrinks to a
///    point.
///  - distance = 0: n = 0, hence a zero gradient. The distance has a kink there (|x| at 0), so no
///    unit n is continuous; 0 is the least-norm element of its generalized gradient (a minimum).
/// All in one frame; allocates nothing.
SegmentDistance segment_distance(const Vector3& a0, const Vector3& a1, const Vector3& b0, const Vector3& b1);

}  // namespace motopt::dynamics
