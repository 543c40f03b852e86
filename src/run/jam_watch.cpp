#include "thicken/jam_watch.hpp"
#include <sstream>

namespace thicken {

JamWatch::JamWatch(const Params& p, int slow_steps)
    : p_(p), rate_(jam_rate(p)), jam_(rate_, p.jam_steps) {
  jam_.restore(slow_steps);
}

void JamWatch::after_step(const StepContext& c) {
  if (p_.control != Control::stress) return;
  watch_progress(c);
  if (stop_ || !jam_.update(c.rate)) return;
  std::ostringstream m;
  m << "|shear rate| < stress/jam_viscosity = " << rate_ << " (eta_r > " << p_.jam_viscosity << ") for "
    << p_.jam_steps << " steps at strain " << c.state.box.strain;
  stop_ = StopRequest{"jammed", m.str(), 0};
}

void JamWatch::watch_progress(const StepContext& c) {
  if (p_.jam_stall_steps <= 0) return;
  const std::int64_t step = c.state.step;
  if (window_step_ < 0) window_step_ = step - 1, window_strain_ = c.strain_before;
  if (step - window_step_ < p_.jam_stall_steps) return;
  const double advance = c.state.box.strain - window_strain_;
  if (advance < kStallStrain) {
    std::ostringstream m;
    m << "arrested: strain advanced " << advance << " (< " << kStallStrain << ") in the last " << p_.jam_stall_steps
      << " steps (jam_stall_steps), at strain " << c.state.box.strain << " with dt " << c.dt << " and eta_r "
      << c.start_viscosity;
    stop_ = StopRequest{"jammed", m.str(), 0};
  }
  window_step_ = step, window_strain_ = c.state.box.strain;
}

}  // namespace thicken
