// The configuration the dynamics advance: the box, the particles (owned, then ghosts) and their
// pair list with its contact springs, and the time and step count.
#pragma once
#include "thicken/box.hpp"
#include "thicken/pair_list.hpp"
#include "thicken/params.hpp"
#include "thicken/particles.hpp"
#include <cstdint>

namespace thicken {

struct State {
  Box box;
  Particles particles;
  PairList pairs;
  double time = 0;
  std::int64_t step = 0;
  State(const Params& prm) : pairs(prm.h_cut, prm.pair_skin) {}
};

}  // namespace thicken
