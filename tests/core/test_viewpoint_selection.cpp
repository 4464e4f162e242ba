// Each viewpoint-selection strategy (thesis 3.4) on crafted candidates whose right answer is
// known by construction.
#include <catch2/catch.hpp>

#include <vector>

#include "core/explore/viewpoint_selection.hpp"

namespace {
core::Candidate make(double cost, double distance, double gain) {
  core::Candidate c;
  c.travel_cost = cost;
  c.distance = distance;
  c.gain = gain;
  return c;
}
int choose(const std::vector<core::Candidate>& c, core::Strategy s, double alpha = 0.4, double window = 4.0) {
  core::SelectionParams p;
  p.strategy = s;
  p.alpha = alpha;
  p.window_radius = window;
  return core::select_viewpoint(c, p);
}
}  // namespace

TEST_CASE("CL and scan counting take the cheapest target, IG the most informative", "[explore][selection]") {
  // 0: near, little gain; 1: far, much gain; 2: middle, middling gain.
  const std::vector<core::Candidate> c = {make(2.0, 1.5, 10.0), make(20.0, 15.0, 100.0), make(8.0, 6.0, 40.0)};
  CHECK(choose(c, core::Strategy::kClosest) == 0);
  CHECK(choose(c, core::Strategy::kScanCount) == 0);
  CHECK(choose(c, core::Strategy::kInfoGain) == 1);
}

TEST_CASE("IG_WIN maximises gain inside the window and falls back to the whole map", "[explore][selection]") {
  const std::vector<core::Candidate> c = {make(2.0, 1.5, 10.0), make(20.0, 15.0, 100.0), make(5.0, 3.5, 40.0)};
  CHECK(choose(c, core::Strategy::kInfoGainWindow, 0.4, 4.0) == 2);  // 1 has more gain but lies outside
  CHECK(choose(c, core::Strategy::kInfoGainWindow, 0.4, 1.0) == 1);  // nothing inside: global IG
}

TEST_CASE("IG_CL trades normalised gain against normalised cost with alpha (eq. 3.20)", "[explore][selection]") {
  // Utilities with max gain 100, max cost 20:
  //   0: a*0.1 - (1-a)*0.1     1: a*1.0 - (1-a)*1.0     2: a*0.6 - (1-a)*0.25
  const std::vector<core::Candidate> c = {make(2.0, 1.5, 10.0), make(20.0, 15.0, 100.0), make(5.0, 3.5, 60.0)};
  CHECK(choose(c, core::Strategy::kInfoGainClosest, 0.4) == 2);  // 0.24-0.15 = 0.09 beats 0.04-0.06 and 0.4-0.6
  CHECK(choose(c, core::Strategy::kInfoGainClosest, 0.0) == 0);  // alpha 0: pure cost, CL's choice
  CHECK(choose(c, core::Strategy::kInfoGainClosest, 1.0) == 1);  // alpha 1: pure gain, IG's choice
}

TEST_CASE("no candidate means no choice, and ties go to the first candidate", "[explore][selection]") {
  CHECK(choose({}, core::Strategy::kClosest) == -1);
  const std::vector<core::Candidate> tie = {make(3.0, 1.0, 5.0), make(3.0, 1.0, 5.0)};
  for (core::Strategy s : {core::Strategy::kClosest, core::Strategy::kInfoGain, core::Strategy::kInfoGainWindow,
                           core::Strategy::kInfoGainClosest, core::Strategy::kScanCount}) {
    CHECK(choose(tie, s) == 0);
  }
}
