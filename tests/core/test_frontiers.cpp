#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "core/plan/frontiers.hpp"
#include "tests/support/plan_picture.hpp"

namespace {

using test_support::Picture;
using test_support::picture;

// The cells marked 'F' in an expected picture, as grid indices.
std::set<int> marked(const std::vector<std::string>& rows) {
  std::set<int> out;
  for (std::size_t y = 0; y < rows.size(); ++y)
    for (std::size_t x = 0; x < rows[y].size(); ++x)
      if (rows[y][x] == 'F') out.insert(static_cast<int>(y * rows[y].size() + x));
  return out;
}

std::set<int> found(const core::FrontierFinder& f) {
  const auto c = f.cells();
  return {c.begin(), c.end()};
}

struct Fixture {
  std::vector<std::byte> buffer = std::vector<std::byte>(std::size_t{4} << 20);
  core::Arena arena{buffer};
  core::FrontierFinder finder;
  explicit Fixture(std::size_t cells = 1u << 18) { REQUIRE(finder.init(arena, cells) == core::Status::kOk); }
};

core::FrontierParams min_cells(int n) {
  core::FrontierParams p;
  p.min_region_cells = n;
  return p;
}

}  // namespace

TEST_CASE("frontiers: a free room in unknown space is one ring-shaped region", "[plan]") {
  Fixture f;
  const Picture p = picture({
      "???????",
      "?.....?",
      "?..#..?",
      "?.....?",
      "???????",
  });
  REQUIRE(f.finder.find(p.grid(), {}) == core::Status::kOk);
  CHECK(found(f.finder) == marked({
                               "???????",
                               "?FFFFF?",
                               "?F.#.F?",
                               "?FFFFF?",
                               "???????",
                           }));
  REQUIRE(f.finder.regions().size() == 1);
  const core::FrontierRegion& r = f.finder.regions()[0];
  CHECK(r.size == 12);
  CHECK(r.count == 12);
  CHECK(r.first == 0);
  CHECK(r.centroid_x == Approx(3.0));
  CHECK(r.centroid_y == Approx(2.0));
  // Every cell is 1 cell or more from (3, 2); (3, 1) is the lowest index at distance 1.
  CHECK(r.representative == 1 * 7 + 3);
  CHECK(f.finder.frontier_cells() == 12);
  CHECK(f.finder.dropped_cells() == 0);
}

TEST_CASE("frontiers: walls separate regions, small ones are ignored and counted", "[plan]") {
  Fixture f;
  const Picture p = picture({
      "???#?????#??",
      "...#.....#..",
      "...#.....#..",
      "############",
  });
  const std::vector<std::string> expected = {
      "???#?????#??",
      "FFF#FFFFF#FF",
      "...#.....#..",
      "############",
  };
  REQUIRE(f.finder.find(p.grid(), min_cells(1)) == core::Status::kOk);
  CHECK(found(f.finder) == marked(expected));
  REQUIRE(f.finder.regions().size() == 3);
  CHECK(f.finder.regions()[0].size == 3);
  CHECK(f.finder.regions()[1].size == 5);
  CHECK(f.finder.regions()[2].size == 2);
  CHECK(f.finder.regions()[1].representative == 1 * 12 + 6);
  CHECK(f.finder.small_regions() == 0);

  REQUIRE(f.finder.find(p.grid(), {}) == core::Status::kOk);  // default: at least 3 cells
  CHECK(f.finder.regions().size() == 2);
  CHECK(f.finder.small_regions() == 1);

  REQUIRE(f.finder.find(p.grid(), min_cells(4)) == core::Status::kOk);
  REQUIRE(f.finder.regions().size() == 1);
  CHECK(f.finder.small_regions() == 2);
  CHECK(f.finder.regions()[0].size == 5);
  CHECK(f.finder.regions()[0].first == 0);  // the ignored regions' cells left the list
  CHECK(f.finder.cells().size() == 5);
  CHECK(f.finder.frontier_cells() == 10);
  CHECK(f.finder.dropped_cells() == 0);  // ignoring is not dropping
  for (int c : f.finder.cells()) CHECK((c >= 12 + 4 && c <= 12 + 8));
}

TEST_CASE("frontiers: diagonal contact joins regions, uncertain and occupied cells are not free", "[plan]") {
  Fixture f;
  const Picture p = picture({
      "#?####",
      "#.?###",
      "##.?##",
      "####3?",
      "##?..#",
  });
  REQUIRE(f.finder.find(p.grid(), min_cells(1)) == core::Status::kOk);
  CHECK(found(f.finder) == marked({
                               "#?####",
                               "#F?###",
                               "##F?##",
                               "####3?",
                               "##?F.#",
                           }));
  // (1,1) and (2,2) touch at a corner: one region; (3,4) is a region of its own.
  REQUIRE(f.finder.regions().size() == 2);
  CHECK(f.finder.regions()[0].size == 2);
  CHECK(f.finder.regions()[1].size == 1);
  CHECK(f.finder.regions()[1].representative == 4 * 6 + 3);

  // With the free threshold above 0.3 the uncertain cell (4,3) is free, next to unknown (5,3): a
  // frontier, joined diagonally to (3,4).
  core::FrontierParams loose = min_cells(1);
  loose.free_probability = 0.35;
  REQUIRE(f.finder.find(p.grid(), loose) == core::Status::kOk);
  CHECK(f.finder.cells().size() == 4);
  CHECK(f.finder.regions().size() == 2);
  CHECK(f.finder.regions()[1].size == 2);
}

TEST_CASE("frontiers: no unknown, all unknown, and the map border is not unknown", "[plan]") {
  Fixture f;
  const Picture known = picture({"....", "..#.", "...."});
  REQUIRE(f.finder.find(known.grid(), min_cells(1)) == core::Status::kOk);
  CHECK(f.finder.cells().empty());
  CHECK(f.finder.regions().empty());
  const Picture unknown = picture({"????", "????"});
  REQUIRE(f.finder.find(unknown.grid(), min_cells(1)) == core::Status::kOk);
  CHECK(f.finder.cells().empty());
}

TEST_CASE("frontiers: overflowing the cell list is counted, and regions stay whole", "[plan]") {
  // 65 free rows of 1024 cells, each between unknown rows: 66560 frontier cells in 65 regions.
  const int w = 1024, h = 129;
  Picture p;
  p.width = w;
  p.height = h;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) p.bytes.push_back(y % 2 == 0 ? 0 : core::kPlanUnknown);
  Fixture f;
  REQUIRE(f.finder.find(p.grid(), {}) == core::Status::kOk);
  CHECK(f.finder.frontier_cells() == 66560);
  CHECK(f.finder.cells().size() == core::config::kMaxFrontierCells);
  CHECK(f.finder.dropped_cells() == 66560 - core::config::kMaxFrontierCells);
  REQUIRE(f.finder.regions().size() == 64);  // the last row (y = 128) is beyond the capacity
  for (const auto& r : f.finder.regions()) CHECK(r.size == w);
  CHECK(f.finder.regions().back().centroid_y == Approx(126.0));
  CHECK(f.finder.dropped_regions() == 0);
}

TEST_CASE("frontiers: overflowing the region list is counted", "[plan]") {
  // 8 free rows of 256 three-cell segments ("...?"), between unknown rows: 2048 regions.
  const int w = 1024, h = 15;
  Picture p;
  p.width = w;
  p.height = h;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) p.bytes.push_back(y % 2 == 0 && x % 4 != 3 ? 0 : core::kPlanUnknown);
  Fixture f;
  REQUIRE(f.finder.find(p.grid(), {}) == core::Status::kOk);
  CHECK(f.finder.frontier_cells() == 2048 * 3);
  REQUIRE(f.finder.regions().size() == core::config::kMaxFrontierRegions);
  CHECK(f.finder.dropped_regions() == 2048 - core::config::kMaxFrontierRegions);
  CHECK(f.finder.dropped_cells() == 3 * (2048 - core::config::kMaxFrontierRegions));
  CHECK(f.finder.cells().size() == 3 * core::config::kMaxFrontierRegions);
  CHECK(f.finder.regions().back().centroid_y == Approx(6.0));  // rows 0, 2, 4, 6 are kept
  const auto& r = f.finder.regions()[5];
  CHECK(r.centroid_x == Approx(21.0));
  CHECK(r.representative == 21);
  CHECK(f.finder.cells()[static_cast<std::size_t>(r.first)] == 20);

  // A second find replaces every result and counter.
  const Picture small = picture({"?..", "..."});
  REQUIRE(f.finder.find(small.grid(), min_cells(1)) == core::Status::kOk);
  CHECK(f.finder.dropped_regions() == 0);
  CHECK(f.finder.dropped_cells() == 0);
  CHECK(f.finder.regions().size() == 1);
}

TEST_CASE("frontiers: bad input is refused with an empty result", "[plan]") {
  Fixture f(100);
  const Picture ok = picture({"?..", "..."});
  Picture bad = ok;
  bad.height = 3;
  CHECK(f.finder.find(bad.grid(), {}) == core::Status::kInvalidArgument);
  CHECK(f.finder.cells().empty());
  Picture big;
  big.width = 20;
  big.height = 10;
  big.bytes.assign(200, 0);
  CHECK(f.finder.find(big.grid(), {}) == core::Status::kCapacityExceeded);
  core::FrontierFinder never;
  CHECK(never.find(ok.grid(), {}) == core::Status::kNotInitialized);
  core::FrontierParams nan;
  nan.free_probability = std::numeric_limits<double>::quiet_NaN();
  CHECK(f.finder.find(ok.grid(), nan) == core::Status::kInvalidArgument);
}
