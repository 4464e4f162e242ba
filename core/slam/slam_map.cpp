#include "core/slam/slam_map.hpp"

#include <algorithm>
#include <cmath>

namespace core {
namespace {
void halve_if_full(SlamCell& s) {
  if (s.visits == UINT8_MAX) {
    s.visits = static_cast<std::uint8_t>(s.visits / 2);
    s.hits = static_cast<std::uint8_t>(s.hits / 2);
  }
}
}  // namespace

void SlamMap::record_hit(SlamCell& cell, CellIndex c, double x, double y) const {
  SlamCell* s = &cell;
  halve_if_full(*s);
  ++s->visits;
  ++s->hits;
  // Running mean of the endpoints, relative to the cell centre (clamped to the cell).
  const GridGeometry& g = map_.geometry();
  const double scale = 256.0 / g.resolution;
  const double ox = std::clamp((x - g.cell_center_x(c.x)) * scale, -127.0, 127.0);
  const double oy = std::clamp((y - g.cell_center_y(c.y)) * scale, -127.0, 127.0);
  const double n = s->hits;
  s->mean_x = static_cast<std::int8_t>(std::lround(s->mean_x + (ox - s->mean_x) / n));
  s->mean_y = static_cast<std::int8_t>(std::lround(s->mean_y + (oy - s->mean_y) / n));
}

std::size_t SlamMap::integrate(const hal::LaserScan& scan, const Pose2& robot_pose, const BeamModelParams& beams) {
  // The cells of for_each_beam_cell(), written through one patch pointer while consecutive cells
  // stay in a patch instead of resolving every cell through the table and the copy-on-write
  // check: this is every particle's per-update cost, about 15000 cells. A writable patch stays
  // this map's for the rest of the scan (nothing else writes it), so its pointer stays valid; a
  // refused patch is asked again at the next cell.
  std::size_t refused = 0;
  constexpr int kMask = config::kPatchSide - 1;
  int patch_x = -1, patch_y = -1;
  SlamPatchMap::WritablePatch patch{};  // the writable patch of (patch_x, patch_y)
  // The cell c in the writable patch, or nullptr when refused. (Forced inline: GCC kept it a call
  // per cell, 5 % of a replay.)
  const auto writable = [&](CellIndex c) __attribute__((always_inline)) -> SlamCell* {
    if ((c.x >> config::kPatchSideLog2) != patch_x || (c.y >> config::kPatchSideLog2) != patch_y) {
      patch = map_.mutable_patch(c);
      if (patch.cells == nullptr) {
        ++refused;
        patch_x = patch_y = -1;
        return nullptr;
      }
      patch_x = c.x >> config::kPatchSideLog2;
      patch_y = c.y >> config::kPatchSideLog2;
    }
    return &patch.cells[(c.y & kMask) * config::kPatchSide + (c.x & kMask)];
  };
  const FullCellRule& rule = *rule_;
  const auto update_bit = [&](CellIndex c, const SlamCell& s) {
    std::uint32_t& row = patch.summary->rows[static_cast<std::size_t>(c.y & kMask)];
    const int x = c.x & kMask;
    row = (row & ~(std::uint32_t{1} << x)) | (static_cast<std::uint32_t>(rule.full(s)) << x);
  };
  for_each_beam_cell(
      scan, robot_pose, map_.geometry(), beams,
      [&](CellIndex c) {
        if (SlamCell* s = writable(c)) {
          halve_if_full(*s);
          ++s->visits;
          update_bit(c, *s);
        }
      },
      [&](CellIndex c, double x, double y) {
        if (SlamCell* s = writable(c)) {
          record_hit(*s, c, x, y);
          update_bit(c, *s);
        }
      });
  return refused;
}

}  // namespace core
