// The stop signals of a run: SIGTERM and SIGUSR1 (what SLURM sends before the time limit) and
// SIGINT (Ctrl-C) ask the run to stop after the current step with a checkpoint, state
// interrupted; a second SIGINT stops it at once. The signal of any rank stops every rank.
#pragma once
#include "thicken/observer.hpp"
#include <optional>

namespace thicken {

// Installs the handlers (after PetscInitialize: they replace PETSc's). `lock`: the run lock a
// second SIGINT removes ("" if none), so that the restart is not refused.
void install_stop_handlers(const std::string& output, const std::string& lock);

class StopSignalWatcher : public RunObserver {
 public:
  // `checkpoint`: the file a restart continues from, named in the message.
  explicit StopSignalWatcher(std::string checkpoint) : checkpoint_(std::move(checkpoint)) {}
  void after_step(const StepContext& c) override;
  const StopRequest* wants_stop() const override { return stop_ ? &*stop_ : nullptr; }

 private:
  std::string checkpoint_;
  std::optional<StopRequest> stop_;
};

}  // namespace thicken
