#include "thicken/domain.hpp"
#include "thicken/state.hpp"
#include <algorithm>

namespace thicken {

void Domain::rebuild(State& s, const std::vector<std::vector<double>*>&) {
  const auto& r = s.particles.radius;
  s.pairs.build(s.box, s.particles, *std::max_element(r.begin(), r.end()), s.pairs.history(s.particles));
}

}  // namespace thicken
