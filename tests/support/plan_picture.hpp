#pragma once
// Hand-made planning grids for the core/plan tests: a byte per cell (0..200 = probability * 200,
// core::kPlanUnknown = unknown), row y = index y.
#include <cstdint>
#include <string>
#include <vector>

#include "core/plan/plan_grid.hpp"

namespace test_support {

struct Picture {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> bytes;
  core::PlanGrid grid(double resolution = 0.05) const { return {width, height, resolution, bytes}; }
};

inline Picture filled(int w, int h, std::uint8_t v) {
  Picture p;
  p.width = w;
  p.height = h;
  p.bytes.assign(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), v);
  return p;
}

// Row i of the picture is y = i: '#' occupied, '.' free, '?' unknown, a digit d is p = d / 10.
// Rows of unequal length leave the picture empty (width 0), which every test then notices.
inline Picture picture(const std::vector<std::string>& rows) {
  Picture p;
  p.height = static_cast<int>(rows.size());
  p.width = static_cast<int>(rows.front().size());
  for (const std::string& r : rows) {
    if (static_cast<int>(r.size()) != p.width) return {};
    for (char c : r) {
      p.bytes.push_back(c == '#'                ? std::uint8_t{200}
                        : c == '?'              ? core::kPlanUnknown
                        : c >= '0' && c <= '9' ? static_cast<std::uint8_t>((c - '0') * 20)
                                                : std::uint8_t{0});
    }
  }
  return p;
}

}  // namespace test_support
