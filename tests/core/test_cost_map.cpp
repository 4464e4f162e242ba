#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "core/plan/cost_map.hpp"
#include "tests/support/plan_picture.hpp"

namespace {

using test_support::filled;
using test_support::Picture;

// Random bytes: ~10 % unknown, ~8 % obstacles, the rest random probabilities below 0.65.
Picture random_picture(int w, int h, unsigned seed) {
  std::mt19937 rng(seed);
  Picture p = filled(w, h, 0);
  for (auto& b : p.bytes) {
    const auto r = static_cast<unsigned>(rng() % 100);
    b = r < 10 ? core::kPlanUnknown : r < 18 ? std::uint8_t{200} : static_cast<std::uint8_t>(rng() % 130);
  }
  return p;
}

struct Fixture {
  std::vector<std::byte> buffer = std::vector<std::byte>(std::size_t{8} << 20);
  core::Arena arena{buffer};
  core::CostMap map;
  explicit Fixture(std::size_t cells = 1u << 16) { REQUIRE(map.init(arena, cells) == core::Status::kOk); }
};

int at(const Picture& p, int x, int y) { return y * p.width + x; }

}  // namespace

TEST_CASE("cost map: the impassable ring is the exact disc of radius + margin around an obstacle", "[plan]") {
  Fixture f;
  Picture p = filled(41, 41, 0);
  p.bytes[static_cast<std::size_t>(at(p, 20, 20))] = 200;
  core::CostParams params;  // 0.25 m + 0.05 m = 6 cells at 5 cm
  REQUIRE(f.map.build(p.grid(), params) == core::Status::kOk);
  REQUIRE(f.map.done());
  for (int y = 0; y < 41; ++y) {
    for (int x = 0; x < 41; ++x) {
      const int d2 = (x - 20) * (x - 20) + (y - 20) * (y - 20);
      INFO("cell " << x << "," << y);
      CHECK(f.map.obstacle_distance(at(p, x, y)) == Approx(std::sqrt(d2) * 0.05).margin(1e-6));
      CHECK(f.map.passable(at(p, x, y)) == (d2 >= 36));
    }
  }
  // Where a 3-4 chamfer would decide differently: (25, 23) is sqrt(34) = 5.83 cells away, but
  // 6.00 by chamfer (max + min / 3), so only the exact transform blocks it.
  CHECK_FALSE(f.map.passable(at(p, 25, 23)));
  CHECK(f.map.passable(at(p, 26, 22)));
  CHECK(f.map.obstacle_distance(at(p, 25, 24)) == Approx(std::sqrt(41.0) * 0.05).margin(1e-6));
}

TEST_CASE("cost map: unknown cells are impassable unless unknown_passable", "[plan]") {
  Fixture f;
  Picture p = filled(60, 60, 0);
  for (int y = 20; y < 40; ++y)
    for (int x = 20; x < 40; ++x) p.bytes[static_cast<std::size_t>(at(p, x, y))] = core::kPlanUnknown;
  core::CostParams params;
  REQUIRE(f.map.build(p.grid(), params) == core::Status::kOk);
  CHECK_FALSE(f.map.passable(at(p, 30, 30)));
  CHECK_FALSE(f.map.passable(at(p, 20, 20)));
  CHECK(std::isinf(f.map.cost(at(p, 20, 39))));
  CHECK(f.map.passable(at(p, 19, 20)));  // known free next to unknown: no inflation from unknown
  CHECK(f.map.passable(at(p, 5, 5)));

  params.unknown_passable = true;
  REQUIRE(f.map.build(p.grid(), params) == core::Status::kOk);
  CHECK(f.map.passable(at(p, 30, 30)));
  // Deep inside the unknown square the blur sees only p = 0.5.
  CHECK(f.map.cost(at(p, 30, 30)) == Approx(params.free_cost + 0.5).margin(1e-5));
  // At its edge the blur mixes free and unknown: between the two.
  const float edge = f.map.cost(at(p, 20, 30));
  CHECK(edge > params.free_cost + 0.1);
  CHECK(edge < params.free_cost + 0.4);
}

TEST_CASE("cost map: the cost rises towards walls and is the floor in open space", "[plan]") {
  Fixture f;
  Picture p = filled(60, 60, 0);
  for (int y = 0; y < 60; ++y) p.bytes[static_cast<std::size_t>(at(p, 10, y))] = 200;  // a wall x = 10
  core::CostParams params;  // sigma 0.15 m = 3 cells, kernel radius 9
  REQUIRE(f.map.build(p.grid(), params) == core::Status::kOk);
  REQUIRE(f.map.blur_radius_cells() == 9);
  for (int x = 11; x <= 15; ++x) CHECK_FALSE(f.map.passable(at(p, x, 30)));
  for (int x = 16; x < 19; ++x) {
    INFO("x = " << x);
    CHECK(f.map.cost(at(p, x, 30)) > f.map.cost(at(p, x + 1, 30)));
  }
  CHECK(f.map.cost(at(p, 19, 30)) > static_cast<float>(params.free_cost));
  // Beyond the kernel radius the blur of free cells is exactly 0: the cost is the floor.
  for (int x = 20; x < 45; ++x) CHECK(f.map.cost(at(p, x, 30)) == static_cast<float>(params.free_cost));
}

TEST_CASE("cost map: blur weights are normalised (uniform probability passes through)", "[plan]") {
  Fixture f;
  const Picture p = filled(50, 50, 60);  // p = 0.3 everywhere
  core::CostParams params;
  params.blur_weight = 2.0;
  REQUIRE(f.map.build(p.grid(), params) == core::Status::kOk);
  double sum = 0.0;
  for (float w : f.map.blur_kernel()) sum += w;
  CHECK(sum == Approx(1.0).margin(1e-6));
  CHECK(f.map.blur_kernel().size() == 19);
  const int r = f.map.blur_radius_cells();
  for (int y = r; y < 50 - r; ++y)
    for (int x = r; x < 50 - r; ++x) REQUIRE(f.map.cost(at(p, x, y)) == Approx(0.05 + 2.0 * 0.3).margin(1e-5));
  // Near the border the outside counts as unknown (0.5): a little dearer.
  CHECK(f.map.cost(at(p, 0, 25)) > f.map.cost(at(p, 25, 25)));

  params.blur_sigma = 0.0;  // no blur: the cell's own probability
  REQUIRE(f.map.build(p.grid(), params) == core::Status::kOk);
  CHECK(f.map.blur_radius_cells() == 0);
  CHECK(f.map.cost(at(p, 0, 0)) == Approx(0.05 + 2.0 * 0.3).margin(1e-6));
}

TEST_CASE("cost map: equals a brute-force distance and 2-D convolution on random grids", "[plan]") {
  for (unsigned seed = 1; seed <= 4; ++seed) {
    Fixture f;
    const int w = 37, h = 23;
    const Picture p = random_picture(w, h, seed);
    core::CostParams params;
    params.robot_radius = 0.1;
    params.safety_margin = 0.05;  // 3 cells
    params.blur_sigma = 0.1;      // 2 cells, kernel radius 6
    params.free_cost = 0.1;
    params.blur_weight = 1.5;
    REQUIRE(f.map.build(p.grid(), params) == core::Status::kOk);
    const auto kernel = f.map.blur_kernel();
    const int r = f.map.blur_radius_cells();
    REQUIRE(r == 6);
    auto prob = [&](int x, int y) {
      if (x < 0 || y < 0 || x >= w || y >= h) return 0.5;
      const std::uint8_t b = p.bytes[static_cast<std::size_t>(at(p, x, y))];
      return b == core::kPlanUnknown ? 0.5 : b / 200.0;
    };
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        double d2 = std::numeric_limits<double>::infinity();
        for (int oy = 0; oy < h; ++oy)
          for (int ox = 0; ox < w; ++ox)
            if (p.bytes[static_cast<std::size_t>(at(p, ox, oy))] == 200)
              d2 = std::min(d2, double((ox - x) * (ox - x) + (oy - y) * (oy - y)));
        double blur = 0.0;
        for (int j = -r; j <= r; ++j)
          for (int i = -r; i <= r; ++i)
            blur += double(kernel[static_cast<std::size_t>(i + r)]) * kernel[static_cast<std::size_t>(j + r)] *
                    prob(x + i, y + j);
        const std::uint8_t b = p.bytes[static_cast<std::size_t>(at(p, x, y))];
        const bool passable = b != core::kPlanUnknown && b != 200 && d2 >= 9.0;
        INFO("seed " << seed << " cell " << x << "," << y);
        REQUIRE(f.map.obstacle_distance(at(p, x, y)) == Approx(std::sqrt(d2) * 0.05).margin(1e-6));
        REQUIRE(f.map.passable(at(p, x, y)) == passable);
        if (passable) REQUIRE(f.map.cost(at(p, x, y)) == Approx(0.1 + 1.5 * blur).margin(1e-5));
      }
    }
  }
}

TEST_CASE("cost map: building in chunks of rows is bit-identical to build()", "[plan]") {
  const Picture p = random_picture(64, 48, 7);
  core::CostParams params;
  Fixture whole, chunked;
  REQUIRE(whole.map.build(p.grid(), params) == core::Status::kOk);
  for (int chunk : {1, 3, 7, 200}) {
    INFO("chunk " << chunk);
    REQUIRE(chunked.map.begin(p.grid(), params) == core::Status::kOk);
    int calls = 1;
    while (!chunked.map.step(chunk)) ++calls;
    CHECK(calls == (2 * 48 + chunk - 1) / chunk);
    for (int i = 0; i < 64 * 48; ++i) {
      const float a = whole.map.cost(i), b = chunked.map.cost(i);
      const float da = whole.map.obstacle_distance(i), db = chunked.map.obstacle_distance(i);
      REQUIRE(std::memcmp(&a, &b, sizeof a) == 0);
      REQUIRE(std::memcmp(&da, &db, sizeof da) == 0);
    }
  }
}

TEST_CASE("cost map: grids without obstacles, tiny grids and bad input", "[plan]") {
  Fixture f(1000);
  const Picture empty = filled(5, 3, 0);
  core::CostParams params;
  REQUIRE(f.map.build(empty.grid(), params) == core::Status::kOk);
  CHECK(std::isinf(f.map.obstacle_distance(7)));
  CHECK(f.map.passable(7));
  const Picture one = filled(1, 1, 0);
  REQUIRE(f.map.build(one.grid(), params) == core::Status::kOk);
  CHECK(f.map.passable(0));

  CHECK(f.map.build(filled(40, 40, 0).grid(), params) == core::Status::kCapacityExceeded);
  CHECK_FALSE(f.map.passable(0));
  CHECK(f.map.size() == 0);
  Picture bad = filled(5, 3, 0);
  bad.width = 4;
  CHECK(f.map.build(bad.grid(), params) == core::Status::kInvalidArgument);
  CHECK(f.map.build(empty.grid(0.0), params) == core::Status::kInvalidArgument);
  core::CostParams zero_floor;
  zero_floor.free_cost = 0.0;  // values would stop increasing along paths
  CHECK(f.map.build(empty.grid(), zero_floor) == core::Status::kInvalidArgument);
  CHECK(f.map.done());
  CHECK(f.map.cost(-1) == core::CostMap::kImpassable);

  Fixture wide(std::size_t{1} << 14);
  CHECK(wide.map.build(filled(core::kCostMapMaxWidth + 1, 2, 0).grid(), params) == core::Status::kCapacityExceeded);
  core::CostMap never;
  CHECK(never.build(empty.grid(), params) == core::Status::kNotInitialized);
}
