#pragma once
// Choosing the next viewpoint among evaluated candidates (thesis 3.4). Each strategy is a pure
// function of the candidates, so it is tested on crafted numbers and runs the same in the robot.
//
//   CL      closest target: the least travel cost (Yamauchi's frontier exploration).
//   IG      the largest expected information gain, whatever it costs to get there.
//   IG_WIN  IG among the targets inside a window around the robot; the whole map when the
//           window holds none.
//   IG_CL   eq. 3.20: alpha * gain / max gain - (1 - alpha) * cost / max cost, both normalised
//           over the candidates, so alpha trades information against travel.
//   COUNT   scan counting (the thesis' baseline): a cell counts as explored after it was seen n
//           times; the closest target of that map. The choice is CL's; the targets differ.
#include <cstddef>
#include <cstdint>
#include <span>

namespace core {

enum class Strategy : std::uint8_t { kClosest, kInfoGain, kInfoGainWindow, kInfoGainClosest, kScanCount };

constexpr const char* to_string(Strategy s) {
  switch (s) {
    case Strategy::kClosest: return "cl";
    case Strategy::kInfoGain: return "ig";
    case Strategy::kInfoGainWindow: return "ig_win";
    case Strategy::kInfoGainClosest: return "ig_cl";
    case Strategy::kScanCount: return "count";
  }
  return "unknown";
}

// The strategies that need the expected information gain of every candidate.
constexpr bool needs_gain(Strategy s) {
  return s == Strategy::kInfoGain || s == Strategy::kInfoGainWindow || s == Strategy::kInfoGainClosest;
}

struct Candidate {
  int cell = -1;             // index in the planning grid
  double x = 0.0;            // m, map frame
  double y = 0.0;
  double travel_cost = 0.0;  // value of the cell in the travel-cost function
  double distance = 0.0;     // m, straight line from the robot (IG_WIN's window)
  double gain = 0.0;         // expected information gain, nats (strategies that need it)
};

struct SelectionParams {
  Strategy strategy = Strategy::kInfoGainClosest;
  double alpha = 0.4;          // IG_CL weight of the information gain (thesis fig. 3.9)
  double window_radius = 4.0;  // m, IG_WIN
};

// Index of the chosen candidate, or -1 when there is none. Ties go to the lower index, so the
// choice is deterministic for a given candidate order.
inline int select_viewpoint(std::span<const Candidate> c, const SelectionParams& p) {
  if (c.empty()) return -1;
  int best = -1;
  double best_value = 0.0;
  const auto consider = [&](int i, double value) {
    if (best < 0 || value > best_value) {
      best = i;
      best_value = value;
    }
  };
  switch (p.strategy) {
    case Strategy::kClosest:
    case Strategy::kScanCount:
      for (std::size_t i = 0; i < c.size(); ++i) consider(static_cast<int>(i), -c[i].travel_cost);
      return best;
    case Strategy::kInfoGain:
      for (std::size_t i = 0; i < c.size(); ++i) consider(static_cast<int>(i), c[i].gain);
      return best;
    case Strategy::kInfoGainWindow:
      for (std::size_t i = 0; i < c.size(); ++i) {
        if (c[i].distance <= p.window_radius) consider(static_cast<int>(i), c[i].gain);
      }
      if (best >= 0) return best;
      for (std::size_t i = 0; i < c.size(); ++i) consider(static_cast<int>(i), c[i].gain);
      return best;
    case Strategy::kInfoGainClosest: {
      double max_gain = 0.0, max_cost = 0.0;
      for (const Candidate& k : c) {
        if (k.gain > max_gain) max_gain = k.gain;
        if (k.travel_cost > max_cost) max_cost = k.travel_cost;
      }
      for (std::size_t i = 0; i < c.size(); ++i) {
        const double gain = max_gain > 0.0 ? c[i].gain / max_gain : 0.0;
        const double cost = max_cost > 0.0 ? c[i].travel_cost / max_cost : 0.0;
        consider(static_cast<int>(i), p.alpha * gain - (1.0 - p.alpha) * cost);
      }
      return best;
    }
  }
  return -1;
}

}  // namespace core
