#pragma once
// How far the robot still has to drive along its path: the exploration's "no progress" rule
// compares this, not the straight-line distance to the target. A path that leaves a room through
// a door first leads away from its target; measured in a straight line the robot made no
// progress, and good targets were given up and blacklisted (docs/exploration.md).
#include <cmath>
#include <cstddef>
#include <span>

#include "core/control/waypoint_follower.hpp"

namespace core {

// The path is the polyline start -> path[0] -> ... -> path.back(). The robot's place on it is
// a segment index that only moves forward, to the nearest of the next few segments: taking the
// nearest of all segments would let a later leg that passes close by (a path that loops around
// a corner) count as progress the robot did not make.
class PathProgress {
 public:
  static constexpr std::size_t kLookAhead = 3;  // segments searched beyond the current one

  void reset(std::span<const Waypoint> path, double start_x, double start_y) {
    path_ = path;
    start_ = {start_x, start_y};
    segment_ = 0;
  }

  // Distance from (x, y) to its projection on the current segment, plus the rest of the path.
  double remaining(double x, double y) {
    if (path_.empty()) return std::hypot(start_.x - x, start_.y - y);
    const std::size_t segments = path_.size();  // segment k ends at path_[k]
    std::size_t best = segment_;
    double best_d = 0.0, best_t = 0.0;
    for (std::size_t k = segment_; k < segments && k <= segment_ + kLookAhead; ++k) {
      double t = 0.0;
      const double d = distance_to_segment(k, x, y, t);
      if (k == segment_ || d < best_d) {
        best = k;
        best_d = d;
        best_t = t;
      }
    }
    segment_ = best;
    double rest = (1.0 - best_t) * length(best);
    for (std::size_t k = best + 1; k < segments; ++k) rest += length(k);
    return best_d + rest;
  }

 private:
  Waypoint from(std::size_t k) const { return k == 0 ? start_ : path_[k - 1]; }
  double length(std::size_t k) const {
    const Waypoint a = from(k), b = path_[k];
    return std::hypot(b.x - a.x, b.y - a.y);
  }
  double distance_to_segment(std::size_t k, double x, double y, double& t) const {
    const Waypoint a = from(k), b = path_[k];
    const double sx = b.x - a.x, sy = b.y - a.y;
    const double len2 = sx * sx + sy * sy;
    t = len2 > 0.0 ? ((x - a.x) * sx + (y - a.y) * sy) / len2 : 0.0;
    t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
    return std::hypot(a.x + t * sx - x, a.y + t * sy - y);
  }

  std::span<const Waypoint> path_{};
  Waypoint start_{};
  std::size_t segment_ = 0;
};

}  // namespace core
