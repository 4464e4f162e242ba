#include <catch2/catch.hpp>

#include <cstddef>
#include <vector>

#include "core/map/patch_map.hpp"

namespace {
struct Fixture {
  std::vector<std::byte> buffer = std::vector<std::byte>(std::size_t{4} << 20);
  core::Arena arena{buffer};
  core::PatchPool<std::int16_t> pool;
  core::GridGeometry geometry{0.0, 0.0, 0.05, 4 * core::config::kPatchSide, 2 * core::config::kPatchSide};
};
}  // namespace

TEST_CASE("copy-on-write: a write to a shared patch does not leak into the other map", "[patch]") {
  Fixture f;
  REQUIRE(f.pool.init(f.arena, 16, std::int16_t{-1}, "test") == core::Status::kOk);
  core::PatchMap<std::int16_t> a, b;
  REQUIRE(a.init(f.arena, f.pool, f.geometry, "a") == core::Status::kOk);
  REQUIRE(b.init(f.arena, f.pool, f.geometry, "b") == core::Status::kOk);

  *a.mutable_cell({3, 3}) = 42;
  CHECK(f.pool.in_use() == 1);
  b.share_from(a);
  CHECK(f.pool.in_use() == 1);  // shared, not copied
  CHECK(b.get({3, 3}) == 42);

  *b.mutable_cell({4, 3}) = 7;  // clones the shared patch
  CHECK(f.pool.in_use() == 2);
  CHECK(a.get({4, 3}) == -1);
  CHECK(b.get({4, 3}) == 7);
  CHECK(b.get({3, 3}) == 42);

  *a.mutable_cell({3, 3}) = 1;  // a's patch is private again: no clone
  CHECK(f.pool.in_use() == 2);
  CHECK(b.get({3, 3}) == 42);

  a.clear();
  b.clear();
  CHECK(f.pool.in_use() == 0);
  CHECK(f.pool.high_water() == 2);
}

TEST_CASE("pool exhaustion is reported and leaves the maps consistent", "[patch]") {
  Fixture f;
  REQUIRE(f.pool.init(f.arena, 2, std::int16_t{0}, "test") == core::Status::kOk);
  core::PatchMap<std::int16_t> a;
  REQUIRE(a.init(f.arena, f.pool, f.geometry, "a") == core::Status::kOk);
  REQUIRE(a.mutable_cell({0, 0}) != nullptr);
  REQUIRE(a.mutable_cell({core::config::kPatchSide, 0}) != nullptr);
  CHECK(a.mutable_cell({2 * core::config::kPatchSide, 0}) == nullptr);
  CHECK(f.pool.exhausted() == 1);
  CHECK(a.get({2 * core::config::kPatchSide, 0}) == 0);  // still reads as the fill value
  CHECK(a.mutable_cell({-1, 0}) == nullptr);            // outside is refused, not UB
}

TEST_CASE("a map whose extent is not whole patches or exceeds the capacity is refused", "[patch]") {
  Fixture f;
  REQUIRE(f.pool.init(f.arena, 2, std::int16_t{0}, "test") == core::Status::kOk);
  core::PatchMap<std::int16_t> a;
  core::GridGeometry odd = f.geometry;
  odd.width += 1;
  CHECK(a.init(f.arena, f.pool, odd, "a") == core::Status::kInvalidArgument);
  core::GridGeometry huge = f.geometry;
  huge.width = core::config::kMaxMapCellsPerAxis + core::config::kPatchSide;
  CHECK(a.init(f.arena, f.pool, huge, "a") == core::Status::kInvalidArgument);
}

TEST_CASE("arena accounts per module and refuses after seal or when full", "[arena]") {
  std::vector<std::byte> buffer(1024);
  core::Arena arena(buffer);
  CHECK(arena.carve<std::uint32_t>(10, "x").size() == 10);
  CHECK(arena.carve<std::uint64_t>(10, "y").size() == 10);
  CHECK(arena.carve<std::uint8_t>(4096, "z").empty());
  volatile std::size_t absurd = SIZE_MAX / 4;  // runtime value: size * count overflows
  CHECK(arena.carve<std::uint64_t>(absurd, "overflow").empty());
  CHECK(arena.refusals() == 2);
  REQUIRE(arena.modules().size() == 2);
  CHECK(arena.modules()[0].bytes == 40);
  arena.seal();
  CHECK(arena.carve<std::uint8_t>(1, "x").empty());
  CHECK(arena.refusals() == 3);
}

TEST_CASE("a patch's summary starts empty, is copied when the patch is cloned, and stays private", "[patch]") {
  struct Tag {
    int value = 0;
  };
  Fixture f;
  core::PatchPool<std::int16_t, Tag> pool;
  REQUIRE(pool.init(f.arena, 4, std::int16_t{0}, "test") == core::Status::kOk);
  CHECK(pool.bytes_per_patch() == sizeof(std::int16_t) * core::config::kPatchCells + 8 + sizeof(Tag));
  core::PatchMap<std::int16_t, Tag> a, b;
  REQUIRE(a.init(f.arena, pool, f.geometry, "a") == core::Status::kOk);
  REQUIRE(b.init(f.arena, pool, f.geometry, "b") == core::Status::kOk);
  CHECK(a.patch_summary_of({3, 3}) == nullptr);  // never written
  core::PatchMap<std::int16_t, Tag>::WritablePatch pa = a.mutable_patch({3, 3});
  REQUIRE(pa.cells != nullptr);
  CHECK(pa.summary->value == 0);
  pa.summary->value = 5;
  b.share_from(a);
  CHECK(b.patch_summary_of({0, 0})->value == 5);
  core::PatchMap<std::int16_t, Tag>::WritablePatch pb = b.mutable_patch({0, 0});  // clones
  CHECK(pool.in_use() == 2);
  CHECK(pb.summary->value == 5);
  pb.summary->value = 9;
  CHECK(a.patch_summary_of({3, 3})->value == 5);
  a.clear();
  b.clear();
  // A recycled patch starts empty again.
  CHECK(a.mutable_patch({0, 0}).summary->value == 0);
  CHECK(a.mutable_patch({-1, 0}).cells == nullptr);
}
