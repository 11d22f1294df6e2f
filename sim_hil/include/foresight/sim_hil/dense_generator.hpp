// Seeded dense packs, harder than the published scenes: 12-25 blocks of mixed shapes in flush
// contact, the blue target enclosed on all four sides, in one of three layouts (a grid of mixed
// cells, a brick bond of offset rows, an irregular pack slid together around the target). The
// suites dense-dev (development) and dense-report (report) are this generator's seeds
// (docs/benchmark-protocol.md).
#pragma once

#include "foresight/sim_hil/scenario.hpp"

#include <cstdint>
#include <string_view>

namespace foresight::sim_hil {

enum class DenseLayout : std::uint8_t { kGrid, kBrick, kIrregular };
std::string_view DenseLayoutName(DenseLayout layout);

struct DenseGeneratorConfig {
  int min_objects = 12;
  int max_objects = 25;
  // Gap between neighbours as placed, drawn per scene in [min, max].
  double min_gap_m = 0.0002;
  double max_gap_m = 0.0008;
  // A face of the target counts as enclosed when the target moved this far out of it would
  // overlap a neighbour.
  double enclosed_within_m = 0.002;
};

// The same seed always gives the same scene; the layout is seed % 3 (grid, brick, irregular).
// Scenario::source is "dense-<seed>" (six digits at least). Every object lies inside the
// published workspace, none overlaps another, and the target is enclosed on all four sides.
Scenario GenerateDensePack(std::uint64_t seed, const DenseGeneratorConfig& config = {});
DenseLayout DenseLayoutOf(std::uint64_t seed);

// The target's four sides (its own ±x and ±y) that have a neighbour within `within_m`, as a
// count 0-4, for the objects at their scene poses (true dimensions, upright blocks).
int EnclosedSides(const Scenario& scenario, double within_m);

}  // namespace foresight::sim_hil
