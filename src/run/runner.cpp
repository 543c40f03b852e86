#include "thicken/runner.hpp"
#include "thicken/exit_status.hpp"
#include "thicken/ranks.hpp"
#include "thicken/domain.hpp"
#include "thicken/stages.hpp"
#include <cmath>
#include <sstream>

namespace thicken {

// Contacts are looked at on the rank that counts their pair (domain.hpp).
std::string non_finite(const State& s, const Evaluation& e, const Params& p) {
  if (!std::isfinite(e.rate)) return "non-finite shear rate";
  for (int i = 0; i < s.particles.owned(); ++i) {
    if (!s.particles.U[i].allFinite() || !std::isfinite(s.particles.W[i])) {
      std::ostringstream m;
      m << "non-finite velocity of particle " << s.particles.id[i];
      return m.str();
    }
  }
  double largest = p.overlap_max * p.h_r;
  const ContactRecord* worst = nullptr;
  for (const ContactRecord& r : e.forces.contacts) {
    const double delta = std::isnan(r.delta) ? HUGE_VAL : r.delta;
    if (delta > largest && counted_here(s.particles, s.pairs.pairs()[r.pair])) {
      largest = delta;
      worst = &r;
    }
  }
  if (!worst) return "";
  const Pair& q = s.pairs.pairs()[worst->pair];
  std::ostringstream m;
  m << "runaway overlap of particles " << s.particles.id[q.i] << " and " << s.particles.id[q.j]
    << ": delta_n/h_r = " << worst->delta / p.h_r << " > -overlap_max " << p.overlap_max;
  return m.str();
}

namespace {

// Sets a column of a row.
void set_value(Row& row, const char* name, double value) {
  for (auto& [k, v] : row)
    if (std::string(k) == name) v = value;
}

}  // namespace

Runner::Runner(const Params& p, State& s, Dynamics& dyn, const Domain& domain)
    : p_(p), s_(s), dyn_(dyn), domain_(domain) {}

void Runner::evaluate_first() {
  try {
    e_ = &dyn_.begin_step(s_);
  } catch (const SolveError& err) {
    first_fault_ = err;
  }
}

void Runner::check_finite() const {
  if (const std::string bad = first_message(non_finite(s_, *e_, p_)); !bad.empty())
    throw SolveError(bad + " at step " + std::to_string(s_.step));
}

RunEnd Runner::run() {
  RunEnd end;
  end.state = &s_;
  try {
    if (first_fault_) throw *first_fault_;
    check_finite();
    steps(end);
  } catch (const SolveError& err) {
    end.stop = {"failed", err.what(), kExitFault};
    end.evaluation = nullptr;
  }
  for (RunObserver* o : observers_) o->finish(end);
  return end;
}

// The steps, until the target strain is reached (the end state evaluated) or a stop.
void Runner::steps(RunEnd& end) {
  end.evaluation = e_;
  // A step's wall time runs from the end of the previous one's: the output and checkpoint
  // between them and the evaluation of its start state count with it, so the rows add up to
  // the run's time.
  double t0 = wall_seconds();
  while (s_.box.strain < p_.strain) {
    for (RunObserver* o : observers_) o->before_step(s_, *e_);
    Row row = timeseries_row(s_, *e_, 0.0, p_.h_r, 0.0, domain_);
    const double start_rate = e_->rate, start_viscosity = relative_viscosity(e_->stress.total_xy(), e_->rate);
    const double strain_before = s_.box.strain;
    const double dt = dyn_.finish_step(s_, p_.strain);  // the last step ends on -strain
    set_value(row, "dt", dt);
    const double t1 = wall_seconds();
    set_value(row, "wall_time", t1 - t0);
    t0 = t1;
    set_value(row, "step_rejections", dyn_.rejections());
    set_value(row, "dt_rule", static_cast<double>(dyn_.step_rule()));
    const StepContext c{s_, row, strain_before, dt, (s_.box.strain - strain_before) / dt,
                        start_rate, start_viscosity, ++end.steps, s_.box.strain >= p_.strain};
    for (RunObserver* o : observers_) o->after_step(c);
    const StopRequest* stop = nullptr;
    for (const RunObserver* o : observers_)
      if (!stop) stop = o->wants_stop();
    for (RunObserver* o : observers_) o->between_steps(c, stop);
    if (stop) {
      end.stop = *stop;
      return;
    }
    e_ = &dyn_.begin_step(s_);
    end.evaluation = e_;
    check_finite();
    if (c.landed) {
      // The final state is a row of the time series too (no step starts from it: dt 0).
      end.landed = true;
      end.row = timeseries_row(s_, *e_, 0.0, p_.h_r, 0.0, domain_);
      for (const char* name : {"dt", "wall_time", "step_rejections"}) set_value(end.row, name, 0);
      return;
    }
    for (RunObserver* o : observers_) o->next_evaluated();
  }
}

void Runner::report(const RunEnd& end) const {
  for (const RunObserver* o : observers_) o->report(end);
}

RunBookkeeping Runner::bookkeeping() const {
  RunBookkeeping b;
  for (const RunObserver* o : observers_) o->save(b);
  return b;
}

}  // namespace thicken
