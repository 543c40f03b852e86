#include "thicken/progress_reporter.hpp"
#include "thicken/run_log.hpp"
#include <algorithm>
#include <cstdio>

namespace thicken {

std::string Pace::eta_text(std::int64_t steps, double strain, double wall, double target) const {
  if (steps <= kWarmupSteps || !(strain > strain_)) return "after " + std::to_string(kWarmupSteps) + " steps";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.0f s", (wall - wall_) / (strain - strain_) * std::max(0.0, target - strain));
  return buf;
}

ProgressReporter::ProgressReporter(double target, double every, double next, bool root, Clock clock)
    : target_(target), every_(every), next_(next), root_(root), clock_(std::move(clock)), start_(clock_()) {}

void ProgressReporter::after_step(const StepContext& c) {
  const double strain = c.state.box.strain;
  pace_.record(c.steps, strain, clock_());
  if (!root_ || strain < next_ * target_) return;
  const int contacts = static_cast<int>(row_value(c.row, "contacts"));
  say(stdout, "  strain %7.4f  rate %10.4g  eta_r %10.4g  contacts %5d  %7.1f steps/s  ETA %s\n", strain,
      c.start_rate, c.start_viscosity, contacts, c.steps / (clock_() - start_),
      pace_.eta_text(c.steps, strain, clock_(), target_).c_str());
  std::fflush(stdout);
  next_ += every_;
}

void ProgressReporter::report(const RunEnd& end) const {
  if (!root_) return;
  const std::string& state = end.stop.state;
  if (state == "jammed") say(stdout, "JAMMED: %s\n", end.stop.message.c_str());
  if (state == "failed") say(stderr, "thicken: run stopped: %s\n", end.stop.message.c_str());
  if (state == "interrupted")
    say(stderr, "thicken: interrupted by %s (exit status %d)\n", end.stop.message.c_str(), end.stop.status);
  const double wall = clock_() - start_, strain = end.state->box.strain;
  say(stdout, "done: %lld steps, strain %.4f, wall %.1f s (%.3g ms/step, %.0f steps/strain)\n",
      static_cast<long long>(end.steps), strain, wall, 1e3 * wall / std::max<std::int64_t>(end.steps, 1),
      strain > 0 ? end.steps / strain : 0.0);
}

}  // namespace thicken
