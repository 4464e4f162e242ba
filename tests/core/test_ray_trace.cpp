#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "core/grid/ray_trace.hpp"

namespace {
core::GridGeometry grid10() { return {0.0, 0.0, 1.0, 10, 10}; }

std::vector<core::CellIndex> cells_of(double x0, double y0, double x1, double y1) {
  std::vector<core::CellIndex> out;
  core::trace_ray(grid10(), x0, y0, x1, y1, [&](core::CellIndex c, double) {
    out.push_back(c);
    return true;
  });
  return out;
}
}  // namespace

TEST_CASE("ray along a row visits each cell once, start and end included", "[ray]") {
  const auto cells = cells_of(0.5, 2.5, 5.5, 2.5);
  REQUIRE(cells.size() == 6);
  for (int i = 0; i < 6; ++i) CHECK(cells[static_cast<std::size_t>(i)] == core::CellIndex{i, 2});
}

TEST_CASE("diagonal ray steps are 4-connected and end in the end cell", "[ray]") {
  const auto cells = cells_of(0.2, 0.3, 7.7, 5.9);
  REQUIRE(!cells.empty());
  CHECK(cells.front() == core::CellIndex{0, 0});
  CHECK(cells.back() == core::CellIndex{7, 5});
  for (std::size_t i = 1; i < cells.size(); ++i) {
    CHECK(std::abs(cells[i].x - cells[i - 1].x) + std::abs(cells[i].y - cells[i - 1].y) == 1);
  }
  CHECK(cells.size() == 7 + 5 + 1);
}

TEST_CASE("entry distance equals the geometric distance to the cell boundary", "[ray]") {
  // From (0.5, 0.5) straight up; the wall row y = 4 is entered at y = 4.0, 3.5 m along 9 m.
  double t_wall = -1.0;
  core::trace_ray(grid10(), 0.5, 0.5, 0.5, 9.5, [&](core::CellIndex c, double t) {
    if (c.y == 4) {
      t_wall = t;
      return false;
    }
    return true;
  });
  CHECK(t_wall * 9.0 == Approx(3.5));
}

TEST_CASE("rays leaving the grid stop at the edge, non-finite input visits nothing", "[ray]") {
  const auto cells = cells_of(8.5, 8.5, 20.0, 8.5);
  CHECK(cells.size() == 2);
  CHECK(cells_of(NAN, 1.0, 2.0, 2.0).empty());
  CHECK(cells_of(1.0, 1.0, INFINITY, 2.0).empty());
  CHECK(cells_of(-5.0, 1.0, 2.0, 1.0).empty());  // starts outside
}
