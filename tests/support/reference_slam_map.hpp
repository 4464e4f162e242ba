#pragma once
// SlamMap::integrate written out plainly, for tests that compare the optimised update with it.
#include <algorithm>
#include <cmath>
#include <cstddef>

#include "core/map/beam_model.hpp"
#include "core/slam/slam_map.hpp"

namespace test_support {

// The generic beam traversal, one cell write at a time through the patch map (a refused write
// counted per cell). It keeps no full-cell bits; the tests compute them from the cells.
struct ReferenceSlamMap {
  core::SlamPatchMap map;
  std::size_t integrate(const hal::LaserScan& scan, const core::Pose2& pose) {
    std::size_t refused = 0;
    const auto visit = [&](core::CellIndex c) -> core::SlamCell* {
      core::SlamCell* s = map.mutable_cell(c);
      if (s == nullptr) {
        ++refused;
        return nullptr;
      }
      if (s->visits == 255) {
        s->visits = 127;
        s->hits = static_cast<std::uint8_t>(s->hits / 2);
      }
      ++s->visits;
      return s;
    };
    const core::GridGeometry& g = map.geometry();
    core::for_each_beam_cell(
        scan, pose, g, {}, [&](core::CellIndex c) { (void)visit(c); },
        [&](core::CellIndex c, double x, double y) {
          core::SlamCell* s = visit(c);
          if (s == nullptr) return;
          ++s->hits;
          const double ox = std::clamp((x - g.cell_center_x(c.x)) * 256.0 / g.resolution, -127.0, 127.0);
          const double oy = std::clamp((y - g.cell_center_y(c.y)) * 256.0 / g.resolution, -127.0, 127.0);
          s->mean_x = static_cast<std::int8_t>(std::lround(s->mean_x + (ox - s->mean_x) / s->hits));
          s->mean_y = static_cast<std::int8_t>(std::lround(s->mean_y + (oy - s->mean_y) / s->hits));
        });
    return refused;
  }
};

}  // namespace test_support
