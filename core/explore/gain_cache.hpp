#pragma once
// The last evaluation of the expected information gain at each of the recent viewpoints
// (GainRecord, core/explore/information_gain.hpp), so that the next evaluation there takes again
// only the rays whose cells the coverage map changed since. Between two decisions the map
// changes only where the robot scanned (with --measure viewpoints, the two scans of one look
// around), while most rays of the next decision's candidates cross other parts of the map; and
// several frontier cells often share one viewpoint within a decision. Either way the result is
// the very double a full evaluation gives, so decisions do not change.
//
// Keyed by the viewpoint's planning cell, whose centre is the evaluated point; the gain
// parameters and the map are the owner's and fixed. Two-way set associative, with a fixed number
// of records carved at init: a miss only costs the full evaluation.
#include <cstddef>
#include <cstdint>
#include <span>

#include "core/explore/information_gain.hpp"
#include "core/memory/arena.hpp"
#include "core/status.hpp"

namespace core {

class GainCache {
 public:
  // Sixteen decisions' worth of candidates (config::kMaxExploreCandidates): on the 40 m
  // benchmark map a quarter of the viewpoints had been evaluated before but fell out of 1024.
  static constexpr std::size_t kRecords = 4096;

  // `rays`: GainParams::rays of every evaluation. With rays <= 0 (no ray, a gain of 0) nothing
  // is kept.
  Status init(Arena& arena, int rays);
  void clear();

  // The record of the viewpoint at `cell`: its last evaluation's, or an invalid one that took
  // the place of the set's older record (a record without rays before init or for cell < 0).
  // For expected_information_gain().
  GainRecord& record(int cell);

 private:
  static constexpr std::size_t kWays = 2;

  std::span<GainRecord> records_{};
  std::span<int> cells_{};  // the viewpoint of each record; -1: none
  std::span<std::uint32_t> used_{};  // the use count at each record's last use: the older way goes
  std::uint32_t uses_ = 0;
  GainRecord none_{};
};

}  // namespace core
