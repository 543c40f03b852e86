// The run loop of `thicken run` (src/run): the Runner on a small system, and each observer
// fed steps of known strain, time and rate.
#include "thicken/checkpoint_policy.hpp"
#include "thicken/exit_status.hpp"
#include "thicken/jam_watch.hpp"
#include "thicken/progress_reporter.hpp"
#include "thicken/run_output.hpp"
#include "thicken/runner.hpp"
#include "thicken/snapshot_writer.hpp"
#include "thicken/steady_state.hpp"
#include "thicken/stop_signals.hpp"
#include "thicken/timeseries_recorder.hpp"
#include "thicken/held_signals.hpp"
#include "thicken/packing.hpp"
#include "thicken/resistance_solver.hpp"
#include <gtest/gtest.h>
#include <cmath>
#include <csignal>
#include <string>
#include <vector>

namespace thicken {
namespace {

// A RunOutput that records what the observers write.
struct RecordingOutput : RunOutput {
  std::vector<Row> rows_written;
  std::vector<const Evaluation*> snapshots_written;
  std::vector<std::string> ends;
  int flushes = 0, periodic_flushes = 0;
  void append_row(const Row& row) override { rows_written.push_back(row); }
  void flush() override { ++flushes; }
  void flush_now_and_then() override { ++periodic_flushes; }
  void write_snapshot(const Evaluation* e) override { snapshots_written.push_back(e); }
  void record_end(const StopRequest& end) override { ends.push_back(end.state + ": " + end.message); }
  std::int64_t rows() const override { return static_cast<std::int64_t>(rows_written.size()); }
  int snapshots() const override { return static_cast<int>(snapshots_written.size()); }
};

// Steps of an observer's test: the state after each, with the row and numbers that go with it.
struct Steps {
  Params p;
  State s{p};
  Row row{{"step", 0}, {"contacts", 7}, {"stress_xy", 2}};
  std::int64_t steps = 0;

  // A step from the current strain to `strain` in `dt` (the target strain counts as landed).
  StepContext step(double strain, double dt = 0.1) {
    const double before = s.box.strain;
    s.box.strain = strain;
    ++s.step;
    row[0].second = double(s.step);
    return StepContext{s, row, before, dt, (strain - before) / dt, 3.0, 4.0, ++steps, strain >= p.strain};
  }
  RunEnd end(const std::string& state, const Evaluation* e = nullptr) {
    RunEnd r;
    r.stop.state = state;
    r.steps = steps;
    r.state = &s;
    r.evaluation = e;
    return r;
  }
};

TEST(TimeSeriesRecorder, AppendsEveryKthStepAndTheLandedEndRow) {
  Steps t;
  RecordingOutput out;
  TimeSeriesRecorder series(out, 3, true);
  for (int k = 1; k <= 10; ++k) series.after_step(t.step(0.01 * k));
  ASSERT_EQ(out.rows_written.size(), 3u);
  EXPECT_EQ(row_value(out.rows_written[0], "step"), 3);
  EXPECT_EQ(row_value(out.rows_written[2], "step"), 9);
  EXPECT_EQ(out.periodic_flushes, 3);  // the flush clock is asked after each row written

  RunEnd jammed = t.end("jammed");
  series.finish(jammed);
  EXPECT_EQ(out.rows_written.size(), 3u);  // only a run that landed has an end row
  RunEnd landed = t.end("completed");
  landed.landed = true;
  landed.row = {{"step", 10}, {"dt", 0}};
  series.finish(landed);
  ASSERT_EQ(out.rows_written.size(), 4u);
  EXPECT_EQ(row_value(out.rows_written[3], "step"), 10);
  RunBookkeeping b;
  series.save(b);
  EXPECT_EQ(b.timeseries_rows, 4);
}

TEST(TimeSeriesRecorder, OtherRanksWriteNothing) {
  Steps t;
  RecordingOutput out;
  TimeSeriesRecorder series(out, 1, false);
  series.after_step(t.step(0.1));
  EXPECT_TRUE(out.rows_written.empty());
}

TEST(SnapshotWriter, WritesAtEachMultipleAndTheRunFilesLastRecord) {
  Steps t;
  RecordingOutput out;
  SnapshotWriter snapshots(out, 0.5, 0.0);
  const Evaluation e;
  for (double strain : {0.0, 0.2, 0.4, 0.5, 0.7, 1.2, 1.3}) {
    t.s.box.strain = strain;
    snapshots.before_step(t.s, e);
  }
  // At 0, at 0.5 and at 1.2 (the first step beyond 1.0); the next one is due at 1.5.
  EXPECT_EQ(out.snapshots_written.size(), 3u);
  RunBookkeeping b;
  snapshots.save(b);
  EXPECT_EQ(b.next_snapshot, 1.5);
  EXPECT_EQ(b.snapshots, 3);

  snapshots.finish(t.end("interrupted"));  // a checkpoint, not a snapshot, ends it
  EXPECT_EQ(out.snapshots_written.size(), 3u);
  EXPECT_TRUE(out.ends.empty());
  snapshots.finish(t.end("failed"));  // the configuration reached, without velocities
  ASSERT_EQ(out.snapshots_written.size(), 4u);
  EXPECT_EQ(out.snapshots_written.back(), nullptr);
  EXPECT_TRUE(out.ends.empty());
  RunEnd done = t.end("completed", &e);
  done.stop.message = "";
  snapshots.finish(done);  // the final state with its velocities, then the state
  ASSERT_EQ(out.snapshots_written.size(), 5u);
  EXPECT_EQ(out.snapshots_written.back(), &e);
  ASSERT_EQ(out.ends.size(), 1u);
  EXPECT_EQ(out.ends[0], "completed: ");
}

TEST(Pace, EtaIsMeasuredAfterTheWarmupSteps) {
  Pace pace;
  const double target = 1.0;
  // The warm-up steps are slow (1 s each), the later ones fast (0.1 s), 0.001 strain each.
  double wall = 0;
  for (std::int64_t k = 1; k <= 300; ++k) {
    wall += k <= Pace::kWarmupSteps ? 1.0 : 0.1;
    pace.record(k, 0.001 * k, wall);
    if (k <= Pace::kWarmupSteps) {
      EXPECT_EQ(pace.eta_text(k, 0.001 * k, wall, target), "after 200 steps");
    }
  }
  // 100 steps of 0.1 s over 0.1 strain since step 200: 100 s per strain, 0.7 strain to go.
  EXPECT_EQ(pace.eta_text(300, 0.3, wall, target), "70 s");
}

TEST(ProgressReporter, PrintsAtEachFractionOfTheStrainAndTheEnd) {
  Steps t;
  t.p.strain = 1.0;
  double now = 0;
  ProgressReporter progress(1.0, 0.25, 0.25, true, [&] { return now; });
  testing::internal::CaptureStdout();
  for (int k = 1; k <= 10; ++k) {
    now += 2;
    progress.after_step(t.step(0.1 * k));
  }
  progress.report(t.end("completed"));
  const std::string text = testing::internal::GetCapturedStdout();
  // Lines at strain 0.3, 0.5, 0.8 and 1.0 (the first steps at or beyond 0.25, 0.5, 0.75, 1).
  std::vector<std::string> lines;
  for (std::size_t a = 0, b; (b = text.find('\n', a)) != std::string::npos; a = b + 1) lines.push_back(text.substr(a, b - a));
  ASSERT_EQ(lines.size(), 5u) << text;
  EXPECT_NE(lines[0].find("strain  0.3000"), std::string::npos) << lines[0];
  EXPECT_NE(lines[0].find("rate          3  eta_r          4  contacts     7"), std::string::npos) << lines[0];
  EXPECT_NE(lines[0].find("0.5 steps/s  ETA after 200 steps"), std::string::npos) << lines[0];
  EXPECT_NE(lines[3].find("strain  1.0000"), std::string::npos) << lines[3];
  EXPECT_EQ(lines[4], "done: 10 steps, strain 1.0000, wall 20.0 s (2e+03 ms/step, 10 steps/strain)");
  RunBookkeeping b;
  progress.save(b);
  EXPECT_EQ(b.next_progress, 1.25);
}

TEST(ProgressReporter, NamesHowTheRunEnded) {
  Steps t;
  ProgressReporter progress(1.0, 0.25, 0.25, true, [] { return 0.0; });
  RunEnd jammed = t.end("jammed");
  jammed.stop.message = "slow";
  testing::internal::CaptureStdout();
  progress.report(jammed);
  EXPECT_EQ(testing::internal::GetCapturedStdout().rfind("JAMMED: slow\ndone: 0 steps", 0), 0u);
  RunEnd interrupted = t.end("interrupted");
  interrupted.stop.message = "SIGTERM at strain 0";
  interrupted.stop.status = kExitInterrupted;
  testing::internal::CaptureStderr();
  progress.report(interrupted);
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "thicken: interrupted by SIGTERM at strain 0 (exit status 75)\n");
}

TEST(SteadyState, AveragesFromSteadyFromAndReports) {
  Steps t;
  SteadyState steady(1.0, RunBookkeeping{}, true);
  steady.after_step(t.step(0.5, 0.5));  // before the window
  steady.after_step(t.step(1.0, 0.5));  // rate 1
  steady.after_step(t.step(2.0, 0.25));  // rate 4
  RunBookkeeping b;
  steady.save(b);
  EXPECT_DOUBLE_EQ(b.time_steady, 0.75);
  EXPECT_DOUBLE_EQ(b.strain_sum_rate, 1.5);
  EXPECT_DOUBLE_EQ(b.stress_sum, 1.5);
  EXPECT_DOUBLE_EQ(steady.mean_rate(), 2.0);
  EXPECT_DOUBLE_EQ(steady.relative_viscosity(), thicken::relative_viscosity(2.0, 2.0));
  testing::internal::CaptureStdout();
  steady.report(t.end("completed"));
  steady.report(t.end("interrupted"));  // an interrupted run reports no average
  EXPECT_EQ(testing::internal::GetCapturedStdout(),
            "steady state (strain >= 1): <shear_rate> = 2, eta_r = " +
                [] { char b[32]; std::snprintf(b, sizeof b, "%.5g", thicken::relative_viscosity(2.0, 2.0)); return std::string(b); }() + "\n");

  SteadyState unsampled(3.0, RunBookkeeping{}, true);
  testing::internal::CaptureStdout();
  unsampled.report(t.end("completed"));
  EXPECT_EQ(testing::internal::GetCapturedStdout().rfind("no steady state sampled: the run ended at strain 2,", 0), 0u);
}

TEST(JamWatch, StopsAtTheThresholdWithTheReason) {
  Steps t;
  t.p.control = Control::stress;
  t.p.stress = 10;
  t.p.jam_viscosity = 1e3;  // jam_rate 0.01
  t.p.jam_steps = 3;
  JamWatch jam(t.p, 0);
  jam.after_step(t.step(0.001, 0.2));  // rate 0.005: slow
  jam.after_step(t.step(0.002, 0.2));
  jam.after_step(t.step(0.102, 1.0));  // rate 0.1: the count starts again
  jam.after_step(t.step(0.103, 0.2));
  jam.after_step(t.step(0.104, 0.2));
  EXPECT_EQ(jam.wants_stop(), nullptr);
  RunBookkeeping b;
  jam.save(b);
  EXPECT_EQ(b.jam_slow_steps, 2);
  jam.after_step(t.step(0.105, 0.2));
  ASSERT_NE(jam.wants_stop(), nullptr);
  EXPECT_EQ(jam.wants_stop()->state, "jammed");
  EXPECT_EQ(jam.wants_stop()->status, 0);
  EXPECT_EQ(jam.wants_stop()->message,
            "|shear rate| < stress/jam_viscosity = 0.01 (eta_r > 1000) for 3 steps at strain 0.105");

  JamWatch restored(t.p, 2);  // two slow steps counted before the checkpoint
  restored.after_step(t.step(0.106, 0.2));
  EXPECT_NE(restored.wants_stop(), nullptr);
}

// A run whose strain stops advancing (a collapsed dt) is arrested: jammed after a whole window
// of jam_stall_steps steps below 1e-6, not before, and not while the strain advances faster.
TEST(JamWatch, StopsARunWhoseStrainNoLongerAdvances) {
  Steps t;
  t.p.control = Control::stress;
  t.p.stress = 10;
  t.p.jam_stall_steps = 4;
  JamWatch jam(t.p, 0);
  double strain = 0.5;
  for (int k = 0; k < 8; ++k) jam.after_step(t.step(strain += 3e-7, 1e-12));  // 1.2e-6 per window: flowing
  EXPECT_EQ(jam.wants_stop(), nullptr);
  for (int k = 0; k < 3; ++k) jam.after_step(t.step(strain += 2e-7, 1e-12));  // 8e-7 per window
  EXPECT_EQ(jam.wants_stop(), nullptr);
  jam.after_step(t.step(strain += 2e-7, 1e-12));
  ASSERT_NE(jam.wants_stop(), nullptr);
  EXPECT_EQ(jam.wants_stop()->state, "jammed");
  EXPECT_EQ(jam.wants_stop()->message.rfind("arrested: strain advanced 8e-07 (< 1e-06) in the last 4 steps", 0), 0u)
      << jam.wants_stop()->message;
  EXPECT_NE(jam.wants_stop()->message.find("dt 1e-12 and eta_r 4"), std::string::npos) << jam.wants_stop()->message;

  t.p.jam_stall_steps = 0;  // never
  JamWatch off(t.p, 0);
  for (int k = 0; k < 20; ++k) off.after_step(t.step(strain, 1e-12));
  EXPECT_EQ(off.wants_stop(), nullptr);
}

TEST(JamWatch, RateControlNeverJams) {
  Steps t;
  t.p.control = Control::rate;
  t.p.jam_steps = 1;
  JamWatch jam(t.p, 0);
  jam.after_step(t.step(0.0, 1.0));
  EXPECT_EQ(jam.wants_stop(), nullptr);
}

// One test: the handlers stay installed, and the last signal received counts.
TEST(StopSignalWatcher, AHeldSignalBecomesAStopWhenItArrives) {
  Steps t;
  install_stop_handlers("run_observers_test", "");
  StopSignalWatcher signals("run_observers_test.chk.h5");
  signals.after_step(t.step(0.25));
  EXPECT_EQ(signals.wants_stop(), nullptr);
  {
    HeldSignals held{SIGTERM};
    std::raise(SIGTERM);  // pending while held
    signals.after_step(t.step(0.5));
    EXPECT_EQ(signals.wants_stop(), nullptr);
  }
  signals.after_step(t.step(0.75));
  ASSERT_NE(signals.wants_stop(), nullptr);
  EXPECT_EQ(signals.wants_stop()->state, "interrupted");
  EXPECT_EQ(signals.wants_stop()->status, kExitInterrupted);
  EXPECT_EQ(signals.wants_stop()->message,
            "SIGTERM at strain 0.75: continue with: thicken run -restart run_observers_test.chk.h5");

  testing::internal::CaptureStderr();
  std::raise(SIGINT);
  const std::string said = testing::internal::GetCapturedStderr();
  EXPECT_NE(said.find("SIGINT: finishing the step and writing a checkpoint"), std::string::npos);
  signals.after_step(t.step(1.0));
  ASSERT_NE(signals.wants_stop(), nullptr);
  EXPECT_EQ(signals.wants_stop()->status, kExitUserInterrupt);
  EXPECT_EQ(signals.wants_stop()->message.rfind("SIGINT at strain 1:", 0), 0u);
}

// The checkpoint policy with a capture that marks each checkpoint by its step and a commit
// that lists them.
struct Policy {
  Steps t;
  double now = 0;
  std::vector<std::int64_t> written;
  std::unique_ptr<CheckpointPolicy> policy;

  explicit Policy(double every_strain, double every_minutes, double target = 10) {
    t.p.checkpoint_every_strain = every_strain;
    t.p.checkpoint_every_minutes = every_minutes;
    t.p.strain = target;
    t.p.dstrain_max = 0.01;  // the last steps: within 0.04 of the target
    policy = std::make_unique<CheckpointPolicy>(
        t.p, 0.0, true,
        [this] {
          Checkpoint c;
          c.step = t.s.step;
          return c;
        },
        [this](const Checkpoint& c) { written.push_back(c.step); }, [this] { return now; });
  }
  // A step to `strain` taking `seconds`, its next evaluation successful unless it stops.
  void step(double strain, double seconds = 1, const StopRequest* stop = nullptr) {
    now += seconds;
    const StepContext c = t.step(strain);
    policy->after_step(c);
    policy->between_steps(c, stop);
    if (!stop && !c.landed) policy->next_evaluated();
  }
};

TEST(CheckpointPolicy, FiresAtEachMultipleOfTheStrain) {
  Policy run(0.5, 0);
  for (int k = 1; k <= 12; ++k) run.step(0.15 * k);
  // Strain 0.6 (step 4), 1.05 (7), 1.5 (10): the first states at or beyond 0.5, 1.0, 1.5.
  EXPECT_EQ(run.written, (std::vector<std::int64_t>{4, 7, 10}));
}

TEST(CheckpointPolicy, FiresAfterTheWallTimeSinceTheLast) {
  Policy run(0, 1);  // every minute
  for (int k = 1; k <= 10; ++k) run.step(0.001 * k, 25);
  // 75 s at step 3, then 75 s after that write at step 6, and at step 9.
  EXPECT_EQ(run.written, (std::vector<std::int64_t>{3, 6, 9}));
}

TEST(CheckpointPolicy, AStopIsCheckpointedAFailureIsNot) {
  Policy run(0.5, 0);
  const StopRequest stop{"interrupted", "SIGTERM", kExitInterrupted};
  run.step(0.1);
  run.step(0.2, 1, &stop);
  EXPECT_TRUE(run.written.empty());  // written when the run finishes
  run.policy->finish(run.t.end("interrupted"));
  EXPECT_EQ(run.written, (std::vector<std::int64_t>{2}));

  Policy failed(0.5, 0);
  failed.now += 1;
  const StepContext c = failed.t.step(0.6);
  failed.policy->between_steps(c, nullptr);  // due, but its next evaluation fails
  failed.policy->finish(failed.t.end("failed"));
  EXPECT_TRUE(failed.written.empty());
}

TEST(CheckpointPolicy, TheStateBeforeTheLastStepBecomesThePreviousCheckpoint) {
  Policy run(0, 0, 1.0);
  for (double strain : {0.9, 0.95, 0.97, 0.99}) run.step(strain);
  run.step(1.0);  // lands
  run.policy->finish(run.t.end("completed"));
  // The state before the last step (step 4, strain 0.99), then the final one (step 5).
  EXPECT_EQ(run.written, (std::vector<std::int64_t>{4, 5}));
}

// A small rate-controlled system on one rank.
struct SmallRun {
  Params p;
  DenseResistanceSolver solver;
  Domain domain;
  State s{p};
  std::unique_ptr<Dynamics> dyn;
  SmallRun() {
    p.N = 16;
    p.phi = 0.5;
    p.control = Control::rate;
    p.shear_rate = 1;
    p.kn = default_kn(50);
    p.strain = 0.0105;
    p.dstrain_max = 1e-3;
    const Packing pk = make_packing(packing_request(p));
    s = State(p);
    s.box = pk.box;
    s.particles = packed_particles(pk);
    dyn = std::make_unique<Dynamics>(p, solver, domain);
  }
};

// Counts what the runner tells it; asks to stop after `stop_after` steps (0: never).
struct CountingObserver : RunObserver {
  int before = 0, after = 0, between = 0, evaluated = 0, finished = 0;
  mutable int reported = 0;
  std::int64_t stop_after = 0, last_steps = 0;
  double last_strain_before = -1;
  StopRequest stop{"stopped", "enough", 42};
  void before_step(const State&, const Evaluation&) override { ++before; }
  void after_step(const StepContext& c) override {
    ++after;
    last_steps = c.steps;
    EXPECT_GT(c.state.box.strain, c.strain_before);
    last_strain_before = c.strain_before;
  }
  const StopRequest* wants_stop() const override { return stop_after && last_steps >= stop_after ? &stop : nullptr; }
  void between_steps(const StepContext&, const StopRequest*) override { ++between; }
  void next_evaluated() override { ++evaluated; }
  void finish(const RunEnd&) override { ++finished; }
  void report(const RunEnd&) const override { ++reported; }
};

TEST(Runner, LandsOnTheTargetStrainExactly) {
  SmallRun r;
  Runner runner(r.p, r.s, *r.dyn, r.domain);
  CountingObserver o;
  runner.add(o);
  runner.evaluate_first();
  const RunEnd end = runner.run();
  EXPECT_EQ(r.s.box.strain, r.p.strain);
  EXPECT_EQ(end.stop.state, "completed");
  EXPECT_EQ(end.stop.status, 0);
  EXPECT_TRUE(end.landed);
  EXPECT_GE(end.steps, 11);
  EXPECT_EQ(o.after, end.steps);
  EXPECT_EQ(o.before, end.steps);
  EXPECT_EQ(o.between, end.steps);
  EXPECT_EQ(o.evaluated, end.steps - 1);  // the last step's evaluation is the run's end
  EXPECT_EQ(o.finished, 1);
  EXPECT_EQ(row_value(end.row, "dt"), 0);
  EXPECT_EQ(row_value(end.row, "step"), double(r.s.step));
  runner.report(end);
  EXPECT_EQ(o.reported, 1);
}

TEST(Runner, StopsWhenAnObserverAsksWithItsReason) {
  SmallRun r;
  Runner runner(r.p, r.s, *r.dyn, r.domain);
  CountingObserver quiet, stopping;
  stopping.stop_after = 3;
  runner.add(quiet);
  runner.add(stopping);
  runner.evaluate_first();
  const RunEnd end = runner.run();
  EXPECT_EQ(end.steps, 3);
  EXPECT_EQ(end.stop.state, "stopped");
  EXPECT_EQ(end.stop.message, "enough");
  EXPECT_EQ(end.stop.status, 42);
  EXPECT_FALSE(end.landed);
  EXPECT_LT(r.s.box.strain, r.p.strain);
  EXPECT_EQ(quiet.between, 3);    // every observer hears of the step that stops
  EXPECT_EQ(quiet.evaluated, 2);  // no evaluation after the stop
  EXPECT_EQ(quiet.finished, 1);
  EXPECT_NE(end.evaluation, nullptr);
}

TEST(Runner, AFailedEvaluationEndsTheRunAsFailed) {
  SmallRun r;
  r.p.shear_rate = std::nan("");  // the first solve fails
  Runner runner(r.p, r.s, *r.dyn, r.domain);
  CountingObserver o;
  runner.add(o);
  runner.evaluate_first();
  const RunEnd end = runner.run();
  EXPECT_EQ(end.stop.state, "failed");
  EXPECT_NE(end.stop.message.find("system failed"), std::string::npos) << end.stop.message;
  EXPECT_EQ(end.stop.status, kExitFault);
  EXPECT_EQ(end.evaluation, nullptr);
  EXPECT_EQ(end.steps, 0);
  EXPECT_EQ(o.finished, 1);
}

}  // namespace
}  // namespace thicken
