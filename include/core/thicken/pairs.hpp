// Neighbour search in the sheared periodic box: a cell list aware of the Lees–Edwards shift,
// and the brute-force reference it is tested against.
#pragma once
#include "thicken/box.hpp"
#include <utility>
#include <vector>

namespace thicken {

using PairIndex = std::pair<int, int>;  // (i, j) with i < j

// All pairs i < j whose nearest-image surface gap r − a_i − a_j is below `range`,
// sorted by (i, j).
std::vector<PairIndex> find_pairs(const Box& box, const std::vector<Vec2>& pos,
                                  const std::vector<double>& radius, double range);
std::vector<PairIndex> find_pairs_brute_force(const Box& box, const std::vector<Vec2>& pos,
                                              const std::vector<double>& radius, double range);

}  // namespace thicken
