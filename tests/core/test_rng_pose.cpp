#include <catch2/catch.hpp>

#include <cmath>

#include "core/containers/ring_buffer.hpp"
#include "core/math/pose2.hpp"
#include "core/math/rng.hpp"

TEST_CASE("rng: same seed gives the same sequence, gaussian has unit moments", "[rng]") {
  core::Rng a(7), b(7), c(8);
  int differ = 0;
  for (int i = 0; i < 100; ++i) {
    const std::uint64_t x = a.next_u64();
    CHECK(x == b.next_u64());
    differ += x != c.next_u64() ? 1 : 0;
  }
  CHECK(differ == 100);
  core::Rng g(3);
  double sum = 0.0, sq = 0.0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double v = g.gaussian();
    sum += v;
    sq += v * v;
  }
  CHECK(std::abs(sum / n) < 0.01);
  CHECK(std::abs(sq / n - 1.0) < 0.02);
}

TEST_CASE("pose compounding: inverse and relative are consistent", "[pose]") {
  const core::Pose2 a{1.0, 2.0, 0.5};
  const core::Pose2 b{-0.3, 0.7, -2.9};
  const core::Pose2 ab = core::compose(a, b);
  const core::Pose2 back = core::relative(a, ab);
  CHECK(back.x == Approx(b.x));
  CHECK(back.y == Approx(b.y));
  CHECK(back.theta == Approx(b.theta));
  CHECK(core::normalize_angle(3.0 * std::numbers::pi) == Approx(std::numbers::pi));
  CHECK(std::isfinite(core::normalize_angle(1e300)));
}

TEST_CASE("ring buffer overwrites the oldest and counts it", "[containers]") {
  int storage[3];
  core::RingBuffer<int> ring(storage);
  for (int i = 0; i < 5; ++i) ring.push(i);
  CHECK(ring.size() == 3);
  CHECK(ring[0] == 2);
  CHECK(ring[2] == 4);
  CHECK(ring.overwritten() == 2);
}
