#pragma once
// Expected information gain of a 360-degree scan taken at a viewpoint (thesis eq. 3.16-3.18),
// estimated by casting rays through the current coverage map.
//
// Each ray is treated on its own. Walking its cells j = 0, 1, ... from the viewpoint's cell, the
// beam ends in cell k with probability P(k) = prod_{j<k} (1 - m_j) * m_k, m_j = the cell's
// coverage in the maximum-likelihood map (the issue's "ray casting the current maximum-likelihood
// map"; an unobserved cell's uniform histogram has its mode at coverage 0, so a simulated beam
// crosses unknown space, as a real one mostly does in a building); what is left when the walk ends (max_range reached, or the grid
// left) is a max-range reading. An outcome's gain is the entropy it removes:
//   ending in k:  sum_{j<k} [H_j - H_j(passed at d_j)] + [H_k - H_k(endpoint at d_k)]
//   max range:    sum over every walked cell of [H_j - H_j(passed at d_j)]
// with d_j the distance from the viewpoint to the cell centre and the sensor model of
// CoverageMap. The ray's value is the expectation over these outcomes, found in one pass with a
// running sum of the 'passed' gains; the viewpoint's value is the sum over its rays.
//
// A ray stops early once the probability that the beam gets any further, prod (1 - m_j), is
// below 1e-4: the mass left is counted as a max-range reading at that point, which moves the
// ray's value by at most 1e-4 times what the rest of the ray could add.
//
// A single outcome can raise a cell's entropy (an endpoint in a cell believed free), and m_j is
// only an approximation of the sensor model's predictive distribution (measured with the mean
// coverage instead, unknown space looked opaque after two cells and a small pocket next to the
// robot outweighed a large unexplored hall), so a ray's expectation
// can come out slightly negative; it is clamped at 0, since a scan cannot be expected to cost
// information.
//
// No allocation: the cost is O(cells walked) per ray, one CoverageMap::beam_outlook() (one or
// two trial updates of the cell's histogram) per walked cell; a ray through well-known free
// space walks the whole max_range.
//
// A ray's value depends only on the contents of the cells it read (the walk stops where those
// contents say), so an evaluation can leave a GainRecord for the next one at the same viewpoint:
// a ray none of whose cells changed since (CoverageMap::unchanged_since) keeps its value, and
// the sum over the rays is taken again in the same order, so the result is the same double as
// a full evaluation's. Checking a ray walks its cells without taking their outlooks.
#include <cstdint>
#include <span>

#include "core/explore/coverage_map.hpp"

namespace core {

struct GainParams {
  int rays = 72;          // evenly spaced over 360 degrees, the first along +x
  double max_range = 8.0; // m
};

// Cells x in lo.x .. hi.x, y in lo.y .. hi.y; empty when lo > hi.
struct CellBox {
  CellIndex lo{1, 1};
  CellIndex hi{0, 0};
};

// What an evaluation at one viewpoint read, for the next evaluation there with the same
// parameters. The storage is the owner's (GainCache): one entry per ray in each span.
struct GainRecord {
  static constexpr std::uint16_t kUnknownCells = 0xFFFF;  // a ray that read more cells than fit
  bool valid = false;          // false: no evaluation recorded (or for other parameters)
  std::uint32_t revision = 0;  // CoverageMap::revision() at the evaluation
  double total = 0.0;          // the gain it returned
  CellBox read{};              // every cell its rays read lies in this box
  std::span<double> ray_gain{};
  std::span<std::uint16_t> ray_cells{};  // cells each ray read, the viewpoint's first
};

// Nats. 0 for a viewpoint outside the map, non-finite coordinates, or rays <= 0 / max_range <= 0.
// `record` (optional): a previous evaluation at this viewpoint with these parameters, or one
// with valid = false; replaced by this evaluation's (left invalid when it has fewer entries than
// rays).
double expected_information_gain(const CoverageMap& map, double x, double y, const GainParams& params,
                                 GainRecord* record = nullptr);

}  // namespace core
