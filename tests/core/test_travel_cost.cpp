#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "core/plan/path_simplify.hpp"
#include "core/plan/travel_cost.hpp"
#include "tests/support/plan_picture.hpp"

namespace {

using test_support::filled;
using test_support::Picture;
using test_support::picture;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};

// ~15 % obstacles, ~5 % unknown, the rest random probabilities (random per-cell costs).
Picture random_picture(int w, int h, unsigned seed) {
  std::mt19937 rng(seed);
  Picture p = filled(w, h, 0);
  for (auto& b : p.bytes) {
    const auto r = static_cast<unsigned>(rng() % 100);
    b = r < 15 ? std::uint8_t{200} : r < 20 ? core::kPlanUnknown : static_cast<std::uint8_t>(rng() % 130);
  }
  return p;
}

// No inflation and no blur: the per-cell cost is free_cost + p, so random bytes are random costs.
core::CostParams raw_costs() {
  core::CostParams c;
  c.robot_radius = 0.0;
  c.safety_margin = 0.0;
  c.blur_sigma = 0.0;
  c.free_cost = 0.05;
  return c;
}

struct Fixture {
  std::vector<std::byte> buffer = std::vector<std::byte>(std::size_t{8} << 20);
  core::Arena arena{buffer};
  core::CostMap map;
  core::TravelCost travel;
  std::unique_ptr<core::PlanPath> path = std::make_unique<core::PlanPath>();
  explicit Fixture(std::size_t cells = 1u << 16) {
    REQUIRE(map.init(arena, cells) == core::Status::kOk);
    REQUIRE(travel.init(arena, cells) == core::Status::kOk);
  }
};

// The same graph written out independently: 8 neighbours, both cells passable, diagonals need
// both side cells passable, edge = mean cost * length. Bellman-Ford in double to a fixed point.
std::vector<double> bellman_ford(const core::CostMap& map, int start) {
  const int w = map.width(), h = map.height();
  const double res = map.resolution();
  std::vector<double> v(map.size(), kInf);
  v[static_cast<std::size_t>(start)] = 0.0;
  auto ok = [&](int x, int y) { return x >= 0 && y >= 0 && x < w && y < h && map.passable(y * w + x); };
  for (bool changed = true; changed;) {
    changed = false;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const double vu = v[static_cast<std::size_t>(y * w + x)];
        if (!std::isfinite(vu)) continue;
        for (int d = 0; d < 8; ++d) {
          const int nx = x + kDx[d], ny = y + kDy[d];
          if (!ok(nx, ny)) continue;
          if (d >= 4 && (!ok(nx, y) || !ok(x, ny))) continue;
          const double len = d >= 4 ? res * std::sqrt(2.0) : res;
          const double c = vu + 0.5 * (map.cost(y * w + x) + map.cost(ny * w + nx)) * len;
          double& vv = v[static_cast<std::size_t>(ny * w + nx)];
          if (c < vv - 1e-12) {
            vv = c;
            changed = true;
          }
        }
      }
  }
  return v;
}

int first_passable(const core::CostMap& map, unsigned seed) {
  std::mt19937 rng(seed);
  for (;;) {
    const int i = static_cast<int>(rng() % map.size());
    if (map.passable(i)) return i;
  }
}

bool adjacent(int a, int b, int w) { return std::abs(a % w - b % w) <= 1 && std::abs(a / w - b / w) <= 1 && a != b; }

// Checks a path from path_to(): start first, target last, each step a legal move, values strictly
// increasing; returns its summed step cost.
double check_path(const core::CostMap& map, const core::TravelCost& t, const core::PlanPath& path, int target) {
  const int w = map.width();
  REQUIRE(path.size() >= 1);
  REQUIRE(path[0] == t.start());
  REQUIRE(path.back() == target);
  double sum = 0.0;
  for (std::size_t k = 1; k < path.size(); ++k) {
    const int a = path[k - 1], b = path[k];
    REQUIRE(adjacent(a, b, w));
    REQUIRE(map.passable(b));
    REQUIRE(t.value(a) < t.value(b));
    const bool diagonal = a % w != b % w && a / w != b / w;
    if (diagonal) {
      REQUIRE(map.passable((a / w) * w + b % w));
      REQUIRE(map.passable((b / w) * w + a % w));
    }
    const double len = diagonal ? map.resolution() * std::sqrt(2.0) : map.resolution();
    sum += 0.5 * (map.cost(a) + map.cost(b)) * len;
  }
  return sum;
}

}  // namespace

TEST_CASE("travel cost equals Bellman-Ford over the same 8-connected graph on random grids", "[plan]") {
  int unreachable = 0, reachable = 0;
  for (unsigned seed = 1; seed <= 8; ++seed) {
    Fixture f;
    const Picture p = random_picture(12, 9, seed);
    core::CostParams params = raw_costs();
    if (seed % 2 == 0) params.robot_radius = 0.1;  // one-cell inflation at 10 cm on every other grid
    REQUIRE(f.map.build(p.grid(0.1), params) == core::Status::kOk);
    const int start = first_passable(f.map, seed);
    REQUIRE(f.travel.run(f.map, start));
    REQUIRE(f.travel.done());
    const std::vector<double> expected = bellman_ford(f.map, start);
    for (int i = 0; i < 12 * 9; ++i) {
      INFO("seed " << seed << " cell " << i);
      if (std::isinf(expected[static_cast<std::size_t>(i)])) {
        REQUIRE_FALSE(f.travel.reachable(i));
        REQUIRE(std::isinf(f.travel.value(i)));
        ++unreachable;
      } else {
        REQUIRE(f.travel.value(i) == Approx(expected[static_cast<std::size_t>(i)]).margin(1e-4));
        ++reachable;
      }
    }
  }
  CHECK(unreachable > 50);  // the grids are not trivially connected
  CHECK(reachable > 200);
}

TEST_CASE("travel cost: step(1) and step(all) give bit-identical values", "[plan]") {
  Fixture f;
  const Picture p = random_picture(40, 30, 11);
  REQUIRE(f.map.build(p.grid(0.05), raw_costs()) == core::Status::kOk);
  const int start = first_passable(f.map, 3);
  REQUIRE(f.travel.run(f.map, start));
  std::vector<float> whole(f.map.size());
  for (int i = 0; i < static_cast<int>(whole.size()); ++i) whole[static_cast<std::size_t>(i)] = f.travel.value(i);
  const std::size_t settled = f.travel.expanded();

  REQUIRE(f.travel.begin(f.map, start));
  std::size_t calls = 1;
  while (!f.travel.step(1)) ++calls;
  CHECK(calls == settled);
  for (int i = 0; i < static_cast<int>(whole.size()); ++i) {
    const float v = f.travel.value(i);
    REQUIRE(std::memcmp(&v, &whole[static_cast<std::size_t>(i)], sizeof v) == 0);
  }
  REQUIRE(f.travel.begin(f.map, start));
  while (!f.travel.step(37)) {
  }
  for (int i = 0; i < static_cast<int>(whole.size()); ++i) {
    const float v = f.travel.value(i);
    REQUIRE(std::memcmp(&v, &whole[static_cast<std::size_t>(i)], sizeof v) == 0);
  }
}

TEST_CASE("travel cost: on a uniform map the path cost is the octile distance and equals the value", "[plan]") {
  Fixture f;
  const Picture p = filled(30, 20, 0);
  core::CostParams params = raw_costs();
  REQUIRE(f.map.build(p.grid(0.05), params) == core::Status::kOk);
  const int start = 3 * 30 + 4;
  REQUIRE(f.travel.run(f.map, start));
  for (int target : {start, 3 * 30 + 25, 17 * 30 + 4, 19 * 30 + 29, 10 * 30 + 0, 0}) {
    INFO("target " << target);
    REQUIRE(f.travel.path_to(target, *f.path) == core::Status::kOk);
    const double sum = check_path(f.map, f.travel, *f.path, target);
    const int dx = std::abs(target % 30 - 4), dy = std::abs(target / 30 - 3);
    const double octile = std::max(dx, dy) + (std::sqrt(2.0) - 1.0) * std::min(dx, dy);
    CHECK(sum == Approx(f.travel.value(target)).margin(1e-4));
    CHECK(f.travel.value(target) == Approx(0.05 * 0.05 * octile).margin(1e-6));
    CHECK(f.path->size() == static_cast<std::size_t>(std::max(dx, dy) + 1));
  }
}

TEST_CASE("travel cost: every path on random maps is connected, downhill and costs value(target)", "[plan]") {
  for (unsigned seed = 20; seed < 26; ++seed) {
    Fixture f;
    const Picture p = random_picture(25, 18, seed);
    REQUIRE(f.map.build(p.grid(0.1), raw_costs()) == core::Status::kOk);
    const int start = first_passable(f.map, seed);
    REQUIRE(f.travel.run(f.map, start));
    for (int target = 0; target < 25 * 18; ++target) {
      INFO("seed " << seed << " target " << target);
      if (!f.travel.reachable(target)) {
        REQUIRE(f.travel.path_to(target, *f.path) == core::Status::kInvalidArgument);
        REQUIRE(f.path->empty());
        continue;
      }
      REQUIRE(f.travel.path_to(target, *f.path) == core::Status::kOk);
      const double sum = check_path(f.map, f.travel, *f.path, target);
      REQUIRE(sum == Approx(f.travel.value(target)).margin(1e-4));
    }
  }
}

TEST_CASE("travel cost: walls, corners and the path capacity", "[plan]") {
  Fixture f(std::size_t{1} << 15);
  // Two cells touching only at a corner are not connected (no squeezing between obstacles).
  const Picture corner = picture({
      "..#..",
      "..#..",
      "...#.",
      "..#..",
  });
  REQUIRE(f.map.build(corner.grid(0.1), raw_costs()) == core::Status::kOk);
  REQUIRE(f.travel.run(f.map, 0));
  CHECK_FALSE(f.travel.reachable(4));
  CHECK_FALSE(f.travel.reachable(3 * 5 + 4));
  CHECK(f.travel.reachable(2 * 5 + 2));
  CHECK(f.travel.path_to(4, *f.path) == core::Status::kInvalidArgument);
  CHECK(f.travel.path_to(-1, *f.path) == core::Status::kInvalidArgument);
  CHECK(f.travel.path_to(999, *f.path) == core::Status::kInvalidArgument);

  // A corridor one cell wide and 9000 long: a path of 8192 cells fits, 8193 do not.
  const Picture corridor = filled(1, 9000, 0);
  REQUIRE(f.map.build(corridor.grid(0.05), raw_costs()) == core::Status::kOk);
  REQUIRE(f.travel.run(f.map, 0));
  CHECK(f.travel.path_to(8191, *f.path) == core::Status::kOk);
  CHECK(f.path->size() == 8192);
  CHECK(f.travel.path_to(8192, *f.path) == core::Status::kCapacityExceeded);
  CHECK(f.path->empty());
  // Values are floats: 8999 rounded additions stay within about 1e-3 relative.
  CHECK(f.travel.value(8999) == Approx(8999 * 0.05 * 0.05).epsilon(1e-3));

  // Asking before the search is done is refused.
  REQUIRE(f.travel.begin(f.map, 0));
  CHECK(f.travel.path_to(0, *f.path) == core::Status::kInvalidArgument);
}

TEST_CASE("travel cost: a start inside the inflated ring searches from the nearest passable cell", "[plan]") {
  Fixture f;
  Picture p = filled(40, 40, 0);
  for (int y = 0; y < 40; ++y) p.bytes[static_cast<std::size_t>(y * 40 + 20)] = 200;  // wall x = 20
  core::CostParams params = raw_costs();
  params.robot_radius = 0.25;  // 5 cells, + 1 cell margin: x = 15 .. 25 impassable
  params.safety_margin = 0.05;
  REQUIRE(f.map.build(p.grid(0.05), params) == core::Status::kOk);
  const int start = 10 * 40 + 17;
  REQUIRE_FALSE(f.map.passable(start));
  CHECK_FALSE(f.travel.run(f.map, start));
  CHECK(f.travel.start() == 10 * 40 + 14);  // 3 cells away, within 2 * radius = 10 cells
  CHECK(f.travel.value(f.travel.start()) == 0.0f);
  CHECK(f.travel.reachable(0));
  CHECK_FALSE(f.travel.reachable(10 * 40 + 30));  // across the wall

  // Deep inside a solid block nothing passable is within 2 * radius: nothing is reachable.
  Picture solid = filled(40, 40, 200);
  REQUIRE(f.map.build(solid.grid(0.05), params) == core::Status::kOk);
  CHECK_FALSE(f.travel.run(f.map, 20 * 40 + 20));
  CHECK(f.travel.start() == -1);
  CHECK(f.travel.done());
  CHECK_FALSE(f.travel.reachable(20 * 40 + 20));
  CHECK_FALSE(f.travel.run(f.map, -5));
  core::TravelCost never;
  CHECK_FALSE(never.run(f.map, 0));
}

TEST_CASE("line of sight: blocked by obstacles, never through a corner between two of them", "[plan]") {
  Fixture f;
  const Picture p = picture({
      ".......",
      "...#...",
      ".......",
      "....#..",
      "...#...",
      ".......",
  });
  REQUIRE(f.map.build(p.grid(0.1), raw_costs()) == core::Status::kOk);
  const int w = 7;
  auto c = [&](int x, int y) { return y * w + x; };
  CHECK(core::line_of_sight(f.map, c(0, 0), c(6, 0)));
  CHECK_FALSE(core::line_of_sight(f.map, c(0, 1), c(6, 1)));
  CHECK(core::line_of_sight(f.map, c(0, 2), c(6, 2)));
  CHECK(core::line_of_sight(f.map, c(0, 0), c(0, 5)));
  CHECK_FALSE(core::line_of_sight(f.map, c(3, 3), c(4, 4)));  // diagonal between (4,3) and (3,4)
  CHECK_FALSE(core::line_of_sight(f.map, c(2, 2), c(5, 5)));  // through the same corner, longer
  CHECK(core::line_of_sight(f.map, c(6, 5), c(5, 2)));        // through a corner of free cells
  CHECK_FALSE(core::line_of_sight(f.map, c(6, 5), c(0, 2)));  // clips (3, 4)
  CHECK(core::line_of_sight(f.map, c(2, 2), c(2, 2)));
  CHECK_FALSE(core::line_of_sight(f.map, c(3, 1), c(3, 1)));
}

TEST_CASE("clear view: only obstacles block it, not the inflated ring or unknown cells", "[plan][explore]") {
  Fixture f;
  // A wall at x = 4 with unknown space beyond it, and an unknown pocket in the free room.
  const Picture p = picture({
      "....#???",
      "....#???",
      "..?.#???",
      "....#???",
      "........",
  });
  core::CostParams params = raw_costs();
  params.robot_radius = 0.15;  // cells within 1.5 cells of the wall are impassable: x = 3
  REQUIRE(f.map.build(p.grid(0.1), params) == core::Status::kOk);
  const int w = 8;
  auto c = [&](int x, int y) { return y * w + x; };
  CHECK_FALSE(f.map.passable(c(3, 1)));
  CHECK(core::clear_view(f.map, c(0, 1), c(3, 1)));   // into the inflated ring
  CHECK(core::clear_view(f.map, c(0, 2), c(3, 2)));   // across the unknown pocket
  CHECK_FALSE(core::clear_view(f.map, c(0, 1), c(5, 1)));  // through the wall
  CHECK_FALSE(core::clear_view(f.map, c(0, 0), c(4, 0)));  // onto the wall
  CHECK(core::clear_view(f.map, c(0, 4), c(7, 4)));   // past the wall's end
  CHECK_FALSE(core::clear_view(f.map, c(4, 3), c(4, 3)));
  CHECK_FALSE(core::line_of_sight(f.map, c(0, 1), c(3, 1)));  // the robot could not drive it
}

TEST_CASE("simplify_path keeps the ends and line of sight between consecutive kept cells", "[plan]") {
  Fixture f;
  // An L-shaped corridor: the simplified path needs the corner and little else.
  const Picture l = picture({
      "#########",
      "#.......#",
      "#######.#",
      "#######.#",
      "#######.#",
      "#########",
  });
  REQUIRE(f.map.build(l.grid(0.1), raw_costs()) == core::Status::kOk);
  const int w = 9;
  REQUIRE(f.travel.run(f.map, 1 * w + 1));
  REQUIRE(f.travel.path_to(4 * w + 7, *f.path) == core::Status::kOk);
  std::vector<int> out(64);
  const std::size_t n = core::simplify_path(*f.path, f.map, out);
  REQUIRE(n == 3);
  CHECK(out[0] == 1 * w + 1);
  CHECK(out[1] == 1 * w + 7);
  CHECK(out[2] == 4 * w + 7);
  // Truncation is reported snprintf-style: the full count, more than the room given.
  std::vector<int> small(2);
  CHECK(core::simplify_path(*f.path, f.map, small) == 3);
  CHECK(small[0] == 1 * w + 1);
  CHECK(core::simplify_path(std::span<const int>{}, f.map, out) == 0);

  for (unsigned seed = 40; seed < 44; ++seed) {
    Fixture g;
    const Picture p = random_picture(30, 30, seed);
    REQUIRE(g.map.build(p.grid(0.1), raw_costs()) == core::Status::kOk);
    const int start = first_passable(g.map, seed);
    REQUIRE(g.travel.run(g.map, start));
    for (int target = 0; target < 900; target += 7) {
      if (!g.travel.reachable(target)) continue;
      REQUIRE(g.travel.path_to(target, *g.path) == core::Status::kOk);
      const std::size_t k = core::simplify_path(*g.path, g.map, out);
      REQUIRE(k <= out.size());
      REQUIRE(k >= 1);
      INFO("seed " << seed << " target " << target);
      CHECK(out[0] == start);
      CHECK(out[k - 1] == target);
      std::size_t pos = 0;  // kept cells are a subsequence of the path
      for (std::size_t i = 0; i < k; ++i) {
        while (pos < g.path->size() && (*g.path)[pos] != out[i]) ++pos;
        REQUIRE(pos < g.path->size());
      }
      for (std::size_t i = 1; i < k; ++i) REQUIRE(core::line_of_sight(g.map, out[i - 1], out[i]));
      CHECK(k <= g.path->size());
    }
  }
}
