#include "thicken/params.hpp"
#include <algorithm>

namespace thicken {

double default_kn(double stress) { return 2e5 * std::max(stress, 1.0); }

}  // namespace thicken
