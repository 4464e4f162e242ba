// The SLAM map's run-time extent (--map-size, --map-centre): rounding to whole patches, the
// geometry around the start, the default left as it was, and the patch pool kept inside the arena.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/config.hpp"
#include "firmware/run/map_extent.hpp"
#include "firmware/run/slam_setup.hpp"

namespace {

bool inside(const core::GridGeometry& g, double x, double y) { return g.contains(g.cell_of(x, y)); }

// Bytes the SLAM carves for its pool and its particles' two patch-handle tables.
std::size_t pool_and_tables(const core::RbpfParams& p) {
  // Cells, full-cell bits, reference count, free-list entry, Rbpf's clone-count byte.
  const std::size_t per_patch =
      sizeof(core::SlamCell) * core::config::kPatchCells + sizeof(core::SlamPatchBits) + 2 * sizeof(std::uint32_t) + 1;
  const std::size_t map_patches = static_cast<std::size_t>(p.map_geometry.width / core::config::kPatchSide) *
                                  static_cast<std::size_t>(p.map_geometry.height / core::config::kPatchSide);
  return p.patch_pool_size * per_patch + 2 * p.particles * map_patches * sizeof(core::PatchHandle);
}

}  // namespace

TEST_CASE("map sizes round up to whole patches, absurd ones are refused", "[map_extent]") {
  CHECK(firmware::map_patches_for(102.4) == 64);  // exact multiples stay exact
  CHECK(firmware::map_patches_for(409.6) == core::config::kMaxMapPatchesPerAxis);
  CHECK(firmware::map_patches_for(300.0) == 188);  // 187.5 patches -> 188 (300.8 m)
  CHECK(firmware::map_patches_for(100.0) == 63);
  CHECK(firmware::map_patches_for(1.6) == 1);
  CHECK(firmware::map_patches_for(0.01) == 1);
  CHECK_FALSE(firmware::map_patches_for(409.7));
  CHECK_FALSE(firmware::map_patches_for(0.0));
  CHECK_FALSE(firmware::map_patches_for(-5.0));
  CHECK_FALSE(firmware::map_patches_for(std::numeric_limits<double>::quiet_NaN()));
  CHECK_FALSE(firmware::map_patches_for(std::numeric_limits<double>::infinity()));
}

TEST_CASE("the default SLAM map is unchanged: 2048 cells around the start, the default pool", "[map_extent]") {
  firmware::Options o;
  const core::Pose2 start{3.0, -2.0, 0.5};
  const core::RbpfParams p = firmware::slam_params(o, start, 30.0);
  CHECK(p.map_geometry.width == 2048);
  CHECK(p.map_geometry.height == 2048);
  CHECK(p.map_geometry.resolution == 0.05);
  // The expression the geometry was built with before the extent became an option.
  CHECK(p.map_geometry.origin_x == start.x - 2048 * 0.05 / 2.0);
  CHECK(p.map_geometry.origin_y == start.y - 2048 * 0.05 / 2.0);
  CHECK(p.patch_pool_size == core::RbpfParams{}.patch_pool_size);
  CHECK_FALSE(inside(p.map_geometry, start.x - 60.0, start.y));
  o.particles = 80;
  CHECK(firmware::slam_params(o, start, 30.0).patch_pool_size == 480 * 80);
  o.particles = static_cast<int>(core::config::kMaxParticles);
  CHECK(firmware::slam_params(o, start, 30.0).patch_pool_size == std::min<std::size_t>(480 * core::config::kMaxParticles, core::config::kMaxSlamPatches));
}

TEST_CASE("a larger map (--map-size) is centred on the start, a pose 60 m away lands inside", "[map_extent]") {
  firmware::Options o;
  o.map_size_m = 300.0;
  const core::Pose2 start{3.0, -2.0, 0.5};
  const core::RbpfParams p = firmware::slam_params(o, start, 30.0);
  CHECK(p.map_geometry.width == 188 * core::config::kPatchSide);
  CHECK(p.map_geometry.height == p.map_geometry.width);
  CHECK(p.map_geometry.origin_x + p.map_geometry.extent_x() / 2.0 == Approx(start.x));
  CHECK(p.map_geometry.origin_y + p.map_geometry.extent_y() / 2.0 == Approx(start.y));
  for (const auto& [dx, dy] : {std::pair{60.0, 0.0}, {-60.0, 0.0}, {0.0, 60.0}, {0.0, -60.0}, {-140.0, 140.0}}) {
    INFO(dx << ", " << dy);
    CHECK(inside(p.map_geometry, start.x + dx, start.y + dy));
  }
  CHECK_FALSE(inside(p.map_geometry, start.x + 151.0, start.y));
  // 480 per particle plus three quarters of the patches beyond the default extent's 4096 (at 30
  // particles: (30 / 40) x (30 / 30)).
  CHECK(p.patch_pool_size == 480 * 30 + (188 * 188 - 4096) * 3 / 4);

  o.map_centre = std::make_pair(-96.0, 38.0);
  const core::RbpfParams q = firmware::slam_params(o, start, 30.0);
  CHECK(q.map_geometry.origin_x + q.map_geometry.extent_x() / 2.0 == Approx(-96.0));
  CHECK(q.map_geometry.origin_y + q.map_geometry.extent_y() / 2.0 == Approx(38.0));
  CHECK(inside(q.map_geometry, -213.7, 141.1));  // MIT Killian's far corners, start frame
  CHECK(inside(q.map_geometry, 20.5, -65.0));
}

TEST_CASE("a large map gets more patches the more particles, the largest at the most particles shrinks the pool to what the arena holds", "[map_extent]") {
  firmware::Options o;
  o.map_size_m = 272.0;  // MIT Killian (bench_perturb.py): 170 x 170 patches
  // 30 particles: room for the 24119 patches measured on Killian; 80: the cap, room for the
  // 103044 measured, and the arena holds it beside the tables.
  o.particles = 30;
  const core::RbpfParams k = firmware::slam_params(o, {}, 30.0);
  CHECK(k.patch_pool_size == 480 * 30 + (170 * 170 - 4096) * 30 * 30 / 1200);
  CHECK(k.patch_pool_size > 24119);
  o.particles = 80;
  const core::RbpfParams p = firmware::slam_params(o, {}, 30.0);
  CHECK(p.patch_pool_size == core::config::kMaxSlamPatches);
  CHECK(pool_and_tables(p) + firmware::kSlamArenaReserveBytes <= core::config::kArenaBytes);
  // The largest map at the most particles: 64 MiB of tables, the pool gets the rest.
  o.map_size_m = firmware::kMaxMapSizeM;
  o.particles = static_cast<int>(core::config::kMaxParticles);
  const core::RbpfParams q = firmware::slam_params(o, {}, 30.0);
  CHECK(q.patch_pool_size > 20000);
  CHECK(pool_and_tables(q) + firmware::kSlamArenaReserveBytes <= core::config::kArenaBytes);
  // An invalid size (the command line refuses it first) gives an empty map, never a wrong one.
  o.map_size_m = -1.0;
  o.particles = 30;
  CHECK(firmware::slam_params(o, {}, 30.0).map_geometry.width == 0);
}

TEST_CASE("the command line's SLAM defaults are the core's", "[map_extent]") {
  // firmware::Options keeps its own literals (it does not include the SLAM headers); the run
  // must still get what core/ documents as the default.
  const core::RbpfParams p = firmware::slam_params(firmware::Options{}, {}, 30.0);
  const core::RbpfParams core_default;
  CHECK(p.matcher.min_endpoint_spacing == core_default.matcher.min_endpoint_spacing);
  CHECK(p.observation_gain == core_default.observation_gain);
  CHECK(p.plausible_sigmas == core_default.plausible_sigmas);
  CHECK(p.heading_guide == core_default.heading_guide);
  CHECK(p.follower_match == core_default.follower_match);
  CHECK(p.follower_heading_search == core_default.follower_heading_search);
  // --heading-guide's words reach the core as its modes.
  using Guide = core::RbpfParams::HeadingGuide;
  for (const auto& [word, guide] : {std::pair{"none", Guide::kNone}, std::pair{"lineage", Guide::kLineage}, std::pair{"best", Guide::kBest}}) {
    firmware::Options o;
    o.heading_guide = word;
    CHECK(firmware::slam_params(o, {}, 30.0).heading_guide == guide);
  }
  firmware::Options align;
  align.follower_match = "align";
  CHECK(firmware::slam_params(align, {}, 30.0).follower_match == core::RbpfParams::FollowerMatch::kAlign);
  CHECK(p.proposal_samples == core_default.proposal_samples);
  for (const auto& [word, samples] : {std::pair{"grid", core::RbpfParams::ProposalSamples::kGrid},
                                      std::pair{"split", core::RbpfParams::ProposalSamples::kSplit}}) {
    firmware::Options o;
    o.proposal_samples = word;
    CHECK(firmware::slam_params(o, {}, 30.0).proposal_samples == samples);
  }
  CHECK(p.matcher.climb_start_heading == core_default.matcher.climb_start_heading);
  firmware::Options climb;
  climb.start_heading = "climb";
  CHECK(firmware::slam_params(climb, {}, 30.0).matcher.climb_start_heading);
  CHECK(firmware::slam_params(climb, {}, 30.0).matcher.min_matched_fraction == 0.05);
  CHECK(p.matcher.min_matched_fraction == core_default.matcher.min_matched_fraction);
}
