// The run loop of `thicken run`: advances the dynamics step by step to the target strain (the
// last step shortened to end on it exactly) and asks the observers (observer.hpp) after each
// step; stops when the strain is reached, an observer asks to, or an evaluation fails.
#pragma once
#include "thicken/observer.hpp"
#include "thicken/dynamics.hpp"
#include "thicken/params.hpp"
#include <optional>
#include <vector>

namespace thicken {

// Names the first fault of an evaluation on this rank, or returns "": a non-finite quantity,
// or a runaway contact overlap (δ_n beyond overlap_max h_r, the largest one is named).
std::string non_finite(const State& s, const Evaluation& e, const Params& p);

class Runner {
 public:
  Runner(const Params& p, State& s, Dynamics& dyn, const Domain& domain);
  // Observed in the order added; the first one asking to stop gives the reason.
  void add(RunObserver& o) { observers_.push_back(&o); }
  // The first evaluation (begin_step). A fault there is raised by run(), once the run file
  // exists to record it.
  void evaluate_first();
  // Steps to the target strain or a stop and finishes the run (RunObserver::finish); a
  // failed evaluation ends it as failed (exit status kExitFault). A RunFileError goes on.
  RunEnd run();
  void report(const RunEnd& end) const;
  // Every observer's part, for a checkpoint.
  RunBookkeeping bookkeeping() const;

 private:
  void steps(RunEnd& end);
  void check_finite() const;

  const Params& p_;
  State& s_;
  Dynamics& dyn_;
  const Domain& domain_;
  std::vector<RunObserver*> observers_;
  const Evaluation* e_ = nullptr;
  std::optional<SolveError> first_fault_;
};

}  // namespace thicken
