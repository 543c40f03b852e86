// Wall-clock accounting of the stages of a step (pairs, assembly, solve, update, io, comm), the
// same stages PETSc's -log_view shows: the solver module installs a hook that mirrors them
// into PETSc's log. Nested stages pause the enclosing one, so the times add up.
#pragma once

namespace thicken {

// comm: ghost exchange, migration and reductions of the spatial decomposition.
enum class Stage { pairs, assembly, solve, update, io, comm };
constexpr int kStageCount = 6;
const char* stage_name(Stage s);

// begin = true on entry, false on exit.
using StageHook = void (*)(Stage, bool begin);
void set_stage_hook(StageHook hook);

void stage_begin(Stage s);
void stage_end();
// Seconds spent in each stage since the last reset (this process).
double stage_seconds(Stage s);
// Monotonic wall-clock seconds (the clock the stages use).
double wall_seconds();
void reset_stage_clock();

struct StageScope {
  explicit StageScope(Stage s) { stage_begin(s); }
  ~StageScope() { stage_end(); }
  StageScope(const StageScope&) = delete;
  StageScope& operator=(const StageScope&) = delete;
};

}  // namespace thicken
