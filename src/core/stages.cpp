#include "thicken/stages.hpp"
#include <chrono>
#include <vector>

namespace thicken {

namespace {

struct Clock {
  double total[kStageCount] = {0};
  std::vector<Stage> stack;
  double since = 0;  // when the innermost stage last started or resumed
  StageHook hook = nullptr;
};

Clock& clock() {
  static Clock c;
  return c;
}

}  // namespace

double wall_seconds() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

const char* stage_name(Stage s) {
  static const char* names[kStageCount] = {"Pairs", "Assembly", "Solve", "Update", "IO", "Comm"};
  return names[static_cast<int>(s)];
}

void set_stage_hook(StageHook hook) { clock().hook = hook; }

void stage_begin(Stage s) {
  Clock& c = clock();
  const double t = wall_seconds();
  if (!c.stack.empty()) c.total[static_cast<int>(c.stack.back())] += t - c.since;
  c.stack.push_back(s);
  c.since = t;
  if (c.hook) c.hook(s, true);
}

void stage_end() {
  Clock& c = clock();
  if (c.stack.empty()) return;
  const double t = wall_seconds();
  const Stage s = c.stack.back();
  c.total[static_cast<int>(s)] += t - c.since;
  c.stack.pop_back();
  c.since = t;
  if (c.hook) c.hook(s, false);
}

double stage_seconds(Stage s) { return clock().total[static_cast<int>(s)]; }

void reset_stage_clock() {
  for (double& t : clock().total) t = 0;
}

}  // namespace thicken
