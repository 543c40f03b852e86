#include "thicken/jam_watch.hpp"
#include <sstream>

namespace thicken {

JamWatch::JamWatch(const Params& p, int slow_steps)
    : p_(p), rate_(jam_rate(p)), jam_(rate_, p.jam_steps) {
  jam_.restore(slow_steps);
}

void JamWatch::after_step(const StepContext& c) {
  if (p_.control != Control::stress || !jam_.update(c.rate)) return;
  std::ostringstream m;
  m << "|shear rate| < stress/jam_viscosity = " << rate_ << " (eta_r > " << p_.jam_viscosity << ") for "
    << p_.jam_steps << " steps at strain " << c.state.box.strain;
  stop_ = StopRequest{"jammed", m.str(), 0};
}

}  // namespace thicken
