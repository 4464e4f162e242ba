#include "core/explore/gain_cache.hpp"

#include <algorithm>

namespace core {
namespace {
constexpr int kSetBits = 11;
constexpr const char* kModule = "explore_gains";
}  // namespace

static_assert(GainCache::kRecords == (std::size_t{1} << kSetBits) * 2, "the hash keeps kSetBits bits, two ways each");

Status GainCache::init(Arena& arena, int rays) {
  records_ = {};
  if (rays <= 0) return Status::kOk;
  std::span<GainRecord> records = arena.carve<GainRecord>(kRecords, kModule);
  const auto n = static_cast<std::size_t>(rays);
  std::span<double> gains = arena.carve<double>(kRecords * n, kModule);
  std::span<std::uint16_t> cells = arena.carve<std::uint16_t>(kRecords * n, kModule);
  cells_ = arena.carve<int>(kRecords, kModule);
  used_ = arena.carve<std::uint32_t>(kRecords, kModule);
  if (records.empty() || gains.empty() || cells.empty() || cells_.empty() || used_.empty()) {
    return Status::kCapacityExceeded;
  }
  for (std::size_t i = 0; i < kRecords; ++i) {
    records[i] = {};
    records[i].ray_gain = gains.subspan(i * n, n);
    records[i].ray_cells = cells.subspan(i * n, n);
  }
  records_ = records;
  clear();
  return Status::kOk;
}

void GainCache::clear() {
  for (GainRecord& r : records_) r.valid = false;
  std::fill(cells_.begin(), cells_.end(), -1);
  std::fill(used_.begin(), used_.end(), 0u);
  uses_ = 0;
}

GainRecord& GainCache::record(int cell) {
  if (records_.empty() || cell < 0) {
    none_ = {};
    return none_;
  }
  // Neighbouring viewpoints of one frontier fall into different sets.
  const std::size_t set = ((static_cast<std::uint32_t>(cell) * 0x9E3779B1u) >> (32 - kSetBits)) * kWays;
  // Wrapping only makes a recent record look old: a miss, never a wrong value.
  ++uses_;
  std::size_t way = set;
  for (std::size_t w = set; w < set + kWays; ++w) {
    if (cells_[w] == cell) {
      used_[w] = uses_;
      return records_[w];
    }
    if (used_[w] < used_[way]) way = w;
  }
  cells_[way] = cell;
  used_[way] = uses_;
  records_[way].valid = false;
  return records_[way];
}

}  // namespace core
