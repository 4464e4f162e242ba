#pragma once
// Hand-made laser scans for the tests: a fan of beams, every one valid and at one range; tests
// then change the beams they are about.
#include <cstddef>
#include <cstdint>

#include "hal/laser.hpp"

namespace test_support {

inline hal::LaserScan uniform_scan(float angle_min, float angle_increment, float range_min, float range_max,
                                   std::size_t beams, float range) {
  hal::LaserScan s;
  s.angle_min = angle_min;
  s.angle_increment = angle_increment;
  s.range_min = range_min;
  s.range_max = range_max;
  s.beam_count = static_cast<std::uint16_t>(beams);
  for (std::size_t i = 0; i < beams; ++i) {
    s.ranges[i] = range;
    s.valid[i] = 1;
  }
  return s;
}

}  // namespace test_support
