// What the run loop (runner.hpp) tells the observers of a run, and the interface they share.
// An observer is one job of `thicken run` that looks at the steps: the time series, the
// snapshots, the progress lines, the steady-state averages, the jam detector, the stop signals
// and the checkpoints. A new output or stop criterion is one more observer.
#pragma once
#include "thicken/checkpoint.hpp"
#include "thicken/dynamics.hpp"
#include "thicken/observables.hpp"
#include <cstdint>
#include <string>

namespace thicken {

// Why a run ends: its /state in the run file (completed, jammed, interrupted, failed), the
// message that goes with it, and the exit status of `thicken run`.
struct StopRequest {
  std::string state;
  std::string message;
  int status = 0;
};

// One step, seen after Dynamics::finish_step and before the next begin_step.
struct StepContext {
  const State& state;        // after the step
  const Row& row;            // the time-series row of the start state, with the step's dt,
                             // wall_time, step_rejections and dt_rule
  double strain_before = 0;  // strain at the start of the step
  double dt = 0;
  double rate = 0;           // the rate strain advanced at: (strain − strain_before)/dt
  double start_rate = 0;     // γ̇ of the start state
  double start_viscosity = 0;  // η_r of the start state
  std::int64_t steps = 0;    // steps taken by this invocation, this one included
  bool landed = false;       // the step ended on the target strain
};

// How the run ended, for the observers' finish and report.
struct RunEnd {
  StopRequest stop{"completed", "", 0};
  std::int64_t steps = 0;  // steps taken by this invocation
  bool landed = false;     // the last step ended on the target strain and its end state was evaluated
  Row row;                 // with landed: the time-series row of the end state
  const State* state = nullptr;
  // The latest evaluation: of the end state, or after a stop the one the last step started
  // from; null when an evaluation failed.
  const Evaluation* evaluation = nullptr;
};

// The value of a column of a row (0 if the row has none).
inline double row_value(const Row& row, const char* name) {
  for (const auto& [k, v] : row)
    if (std::string(k) == name) return v;
  return 0;
}

class RunObserver {
 public:
  virtual ~RunObserver() = default;
  // Before each step, at its start state and evaluation.
  virtual void before_step(const State&, const Evaluation&) {}
  // After each step.
  virtual void after_step(const StepContext&) {}
  // The stop this observer asks for after the steps it has seen, or null.
  virtual const StopRequest* wants_stop() const { return nullptr; }
  // Once every observer has seen the step and the runner knows whether the run stops here
  // (`stop`, null if not): the state is still the one between the step and the next
  // evaluation, which a checkpoint captures.
  virtual void between_steps(const StepContext&, const StopRequest* /*stop*/) {}
  // The next step's evaluation succeeded (not called after the last step).
  virtual void next_evaluated() {}
  // The run's end on disk (final records, the final checkpoint), in the order the observers
  // were added; then report, in the same order, on the terminal.
  virtual void finish(const RunEnd&) {}
  virtual void report(const RunEnd&) const {}
  // Its part of the bookkeeping a checkpoint keeps.
  virtual void save(RunBookkeeping&) const {}
};

}  // namespace thicken
