#pragma once
// An Explorer over a crafted coverage map, for tests: its arena, the explorer, and fill() to paint
// a rectangle of cells observed six times at one coverage value (0: free, 1: wall).
#include <catch2/catch.hpp>

#include <cstddef>
#include <memory>
#include <vector>

#include "core/explore/explorer.hpp"

namespace test_support {

struct ExplorerGrid {
  std::vector<std::byte> buffer;
  core::Arena arena;
  std::unique_ptr<core::Explorer> explorer = std::make_unique<core::Explorer>();
  core::GridGeometry g;

  ExplorerGrid(const core::ExploreParams& p, const core::GridGeometry& geometry, std::size_t arena_bytes = std::size_t{40} << 20)
      : buffer(arena_bytes), arena{buffer}, g(geometry) {
    REQUIRE(explorer->init(arena, g, p, nullptr) == core::Status::kOk);
  }

  // Cells with centres in [x0, x1) x [y0, y1), m.
  void fill(double x0, double y0, double x1, double y1, double coverage) {
    core::CoverageMap& m = explorer->coverage_for_test();
    for (int y = g.cell_of(0, y0).y; y < g.cell_of(0, y1).y; ++y)
      for (int x = g.cell_of(x0, 0).x; x < g.cell_of(x1, 0).x; ++x)
        for (int k = 0; k < 6; ++k) m.observe({x, y}, coverage, 1.0);
  }
};

}  // namespace test_support
