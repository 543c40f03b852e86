// Checkpoints and restart, end to end through the `thicken` executable: a restarted run equals
// the uninterrupted one bit for bit (time series, final snapshot), SIGTERM/SIGUSR1 stop with a
// checkpoint and status 75, SIGKILL after a checkpoint loses nothing, a damaged newest
// checkpoint falls back to the previous one, contradicting options are refused, and the
// jobscripts are valid bash that resubmit on status 75.
// The binary is found as in test_cli.cpp: <build>/tests/test_checkpoint → <build>/thicken.
// Runs: N = 50, φ = 0.74, σ̃ = 10, μ_r = 0.3 to strain 0.2 (≈ 1100 steps, contacts form
// and the pair list is rebuilt about 15 times).
#include "thicken/checkpoint.hpp"
#include <gtest/gtest.h>
#include <hdf5.h>

#include "cli_support.hpp"

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

namespace {

using thicken_test::drop_mpi_environment;
using thicken_test::exists;
using thicken_test::make_temp_dir;
using thicken_test::remove_temp_dir;
using thicken_test::expect_identical;
using thicken_test::h5_read;
using thicken_test::h5_text;
using thicken_test::read_run;
using thicken_test::RunData;
using thicken_test::Result;
using thicken_test::slurp;
using thicken_test::thicken_exe;
using thicken_test::wait_for;
using thicken_test::wait_until;

using thicken::Checkpoint;
using thicken::CheckpointError;

const std::string kArgs = "-N 50 -phi 0.74 -stress 10 -mu_r 0.3 -progress_every 0.02";
constexpr double kStrain = 0.2;


// `cd dir && thicken args > log 2>&1`: the status (or -1 when killed by a signal) and output.
Result run_in(const std::string& dir, const std::string& args, const std::string& log_name = "last.log") {
  return thicken_test::run_thicken(dir, thicken_exe(), args, dir + "/" + log_name);
}

// Starts `thicken args` in dir in the background; its output goes to dir/log_name.
pid_t start_in(const std::string& dir, const std::string& args, const std::string& log_name) {
  return thicken_test::start_thicken(dir, thicken_exe(), args, log_name);
}

// The state is written on the run file only at the end; the checkpoint is read in-process.
int checkpoint_rows(const std::string& path) {
  return static_cast<int>(thicken::read_checkpoint_file(path).run.timeseries_rows);
}

class Checkpoints : public ::testing::Test {
 protected:
  // Shared by the tests: the uninterrupted reference to kStrain, and a run to kStrain/2 with
  // checkpoints every 0.03 (so that its .chk.prev.h5 exists too).
  static std::string shared_;
  static RunData reference_;
  std::string dir;

  static void SetUpTestSuite() {
    drop_mpi_environment();
    shared_ = make_temp_dir("thicken_chk");
    const Result a = run_in(shared_, "run " + kArgs + " -strain 0.2 -output ref");
    const Result b = run_in(shared_, "run " + kArgs + " -strain 0.1 -checkpoint_every_strain 0.03 -output half");
    if (a.status != 0 || b.status != 0) {
      std::printf("reference runs failed:\n%s\n%s\n", a.output.c_str(), b.output.c_str());
      return;
    }
    reference_ = read_run(shared_ + "/ref.h5");
  }
  static void TearDownTestSuite() { remove_temp_dir(shared_, false, "checkpoint"); }
  void SetUp() override {
    ASSERT_TRUE(exists(thicken_exe())) << "thicken binary not found at " << thicken_exe();
    ASSERT_FALSE(reference_.series.empty()) << "the reference runs failed";
    dir = make_temp_dir("thicken_chk");
    ASSERT_FALSE(dir.empty());
  }
  void TearDown() override { remove_temp_dir(dir, HasFailure(), "checkpoint"); }
  // Copies the half run (run file and both checkpoints) into this test's directory as `name`.
  void copy_half(const std::string& name) {
    for (const char* suffix : {".h5", ".chk.h5", ".chk.prev.h5"}) {
      const std::string cmd = "cp '" + shared_ + "/half" + suffix + "' '" + dir + "/" + name + suffix + "'";
      ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    }
  }
  Result run(const std::string& args) { return run_in(dir, args); }
};

std::string Checkpoints::shared_;
RunData Checkpoints::reference_;

// (a) Run to S/2 with checkpoints, extend to S with -restart: equal to the run straight to S.
TEST_F(Checkpoints, ExtendedRunEqualsUninterruptedBitForBit) {
  copy_half("b");
  const int rows_at_checkpoint = checkpoint_rows(dir + "/b.chk.h5");
  const Result r = run("run " + kArgs + " -strain 0.2 -restart b.chk.h5");
  ASSERT_EQ(r.status, 0) << r.output;
  expect_identical(reference_, read_run(dir + "/b.h5"));
  std::printf("[measured] restart at row %d of %zu: all %zu columns bit-identical\n", rows_at_checkpoint,
              reference_.series.at("step").size(), reference_.series.size());
}

// With implicit springs the step depends on the last step's dt, which the checkpoint carries, and
// the saved factor's matrix is exact only if the spring blocks are symmetric to the last bit.
TEST_F(Checkpoints, RestartWithImplicitSpringsIsBitForBit) {
  const std::string args = "run -N 100 -phi 0.76 -stress 100 -mu_r 0.5 -contact_springs implicit";
  ASSERT_EQ(run(args + " -strain 0.02 -output refi").status, 0);
  ASSERT_EQ(run(args + " -strain 0.01 -output bi").status, 0);
  EXPECT_GT(thicken::read_checkpoint_file(dir + "/bi.chk.h5").dynamics.spring_dt, 0);
  const Result r = run(args + " -strain 0.02 -restart bi.chk.h5");
  ASSERT_EQ(r.status, 0) << r.output;
  expect_identical(read_run(dir + "/refi.h5"), read_run(dir + "/bi.h5"));
  // The scheme is part of the run: a restart cannot change it.
  const Result other =
      run("run -N 100 -phi 0.76 -stress 100 -mu_r 0.5 -contact_springs explicit -strain 0.03 -restart bi.chk.h5");
  EXPECT_NE(other.status, 0);
  EXPECT_NE(other.output.find("contact_springs"), std::string::npos) << other.output;
}

// The continuation also reproduces a step whose factor is reused from before the checkpoint:
// with -thicken_pc_lag 3 (two assemblies per step) the restart point reuses a lagged factor, whose
// matrix the checkpoint carries.
// The first split that lands on a lagged factor is used.
TEST_F(Checkpoints, RestartThroughALaggedFactorIsBitForBit) {
  const std::string args = "run " + kArgs + " -thicken_pc_lag 3";
  ASSERT_EQ(run(args + " -strain 0.1 -output ref3").status, 0);
  for (const char* split : {"0.05", "0.052", "0.054", "0.056", "0.058", "0.06"}) {
    ASSERT_EQ(run(args + " -strain " + split + " -output b3 -force").status, 0);
    const Checkpoint c = thicken::read_checkpoint_file(dir + "/b3.chk.h5");
    if (c.solver.counts.since_factor % 3 == 0) continue;
    EXPECT_FALSE(c.solver.values.empty());
    const Result r = run(args + " -strain 0.1 -restart b3.chk.h5");
    ASSERT_EQ(r.status, 0) << r.output;
    const RunData ref = read_run(dir + "/ref3.h5");
    expect_identical(ref, read_run(dir + "/b3.h5"));
    std::printf("[measured] pc_lag 3: restart at strain %s, %ld assemblies after the factorisation, %zu saved "
                "matrix entries\n", split, c.solver.counts.since_factor, c.solver.values.size());
    return;
  }
  FAIL() << "no split landed on a lagged factor";
}

// A checkpoint written before the solver's options left PETSc's -pc_ namespace (its
// /parameters, and so its hash, name -thicken_pc_lag `pc_lag`): tests/regression/data holds
// one, with its run file and the previous checkpoint (from which an extended run continues),
// from a thicken of that time (`run <kArgs> -pc_lag 3 -strain 0.052 -output old`; the final
// state reuses a lagged factor, whose matrix it carries). It still reads and restarts, and the
// continued run equals today's uninterrupted run bit for bit.
TEST_F(Checkpoints, ACheckpointFromBeforeTheOptionRenameRestartsBitForBit) {
  const std::string src = THICKEN_SOURCE_DIR, args = "run " + kArgs;
  for (const char* suffix : {".h5", ".chk.h5", ".chk.prev.h5"}) {
    const std::string cmd =
        "cp '" + src + "/tests/regression/data/pre_rename_lag3" + suffix + "' '" + dir + "/old" + suffix + "'";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  }
  const Checkpoint c = thicken::read_checkpoint_file(dir + "/old.chk.h5");
  EXPECT_EQ(c.params.pc_lag, 3);
  EXPECT_NE(c.solver.counts.since_factor % 3, 0);
  EXPECT_FALSE(c.solver.values.empty());
  ASSERT_EQ(run(args + " -thicken_pc_lag 3 -strain 0.1 -output ref").status, 0);
  const Result r = run(args + " -strain 0.1 -restart old.chk.h5");  // -thicken_pc_lag 3 from the checkpoint
  ASSERT_EQ(r.status, 0) << r.output;
  expect_identical(read_run(dir + "/ref.h5"), read_run(dir + "/old.h5"));
  // Another lag contradicts the checkpoint's, under its new name.
  const Result other = run(args + " -strain 0.2 -restart old.chk.h5 -thicken_pc_lag 2");
  EXPECT_NE(other.status, 0);
  EXPECT_NE(other.output.find("thicken_pc_lag"), std::string::npos) << other.output;
}

// The same with the adaptive lag (the default): a checkpoint taken in the middle of a reuse
// cycle carries the rule's counts and the factored matrix, and the restart makes the same
// refactorisation decisions, bit for bit. The first split that lands inside a cycle is used.
TEST_F(Checkpoints, RestartThroughTheAdaptiveLagIsBitForBit) {
  ASSERT_EQ(run("run " + kArgs + " -strain 0.1 -output refa").status, 0);
  const RunData ref = read_run(dir + "/refa.h5");
  for (const char* split : {"0.05", "0.052", "0.054", "0.056", "0.058", "0.06", "0.062", "0.064"}) {
    ASSERT_EQ(run("run " + kArgs + " -strain " + split + " -output ba -force").status, 0);
    const Checkpoint c = thicken::read_checkpoint_file(dir + "/ba.chk.h5");
    if (c.solver.values.empty() || c.solver.counts.since_factor < 2) continue;
    const Result r = run("run " + kArgs + " -strain 0.1 -restart ba.chk.h5");
    ASSERT_EQ(r.status, 0) << r.output;
    expect_identical(ref, read_run(dir + "/ba.h5"));
    std::printf("[measured] adaptive lag: restart at strain %s, %ld assemblies into the cycle, %ld extra CG "
                "iterations so far, %zu saved matrix entries\n",
                split, c.solver.counts.since_factor, c.solver.counts.lag_iterations, c.solver.values.size());
    return;
  }
  FAIL() << "no split landed inside a reuse cycle";
}

// A second SIGTERM soon after the first (a wrapper and SLURM, or scancel twice) is handled
// like the first: the run still checkpoints and exits 75. Before, METIS had left the handler
// one-shot after the first ordering, and the second SIGTERM killed the process (exit 143, no
// checkpoint, 3 runs of 3; held_signals.hpp).
TEST_F(Checkpoints, ASecondSigtermStillEndsWithTheCheckpoint) {
  const pid_t pid = start_in(dir, "run " + kArgs + " -strain 0.2 -output k2", "k2.log");
  ASSERT_TRUE(wait_until(pid, [&] { return slurp(dir + "/k2.log").find("strain  0.02") != std::string::npos; }))
      << slurp(dir + "/k2.log");
  kill(pid, SIGTERM);
  usleep(2000);
  kill(pid, SIGTERM);
  ASSERT_EQ(wait_for(pid), 75) << slurp(dir + "/k2.log");
  const Checkpoint c = thicken::read_checkpoint_file(dir + "/k2.chk.h5");  // complete and intact
  EXPECT_EQ(read_run(dir + "/k2.h5").state, "interrupted");
  EXPECT_LT(c.box.strain, kStrain);
}

// (b) SIGTERM: the step finishes, a checkpoint is written, status 75; the restart completes
// the run exactly as if it had not been interrupted.
TEST_F(Checkpoints, SigtermCheckpointsExits75AndRestartsExactly) {
  const pid_t pid = start_in(dir, "run " + kArgs + " -strain 0.2 -output k", "k.log");
  // The progress lines start after the first step; SIGTERM as soon as one more is printed.
  ASSERT_TRUE(wait_until(pid, [&] { return slurp(dir + "/k.log").find("strain  0.02") != std::string::npos; }))
      << slurp(dir + "/k.log");
  kill(pid, SIGTERM);
  ASSERT_EQ(wait_for(pid), 75) << slurp(dir + "/k.log");
  const std::string log = slurp(dir + "/k.log");
  EXPECT_NE(log.find("SIGTERM"), std::string::npos) << log;
  const Checkpoint c = thicken::read_checkpoint_file(dir + "/k.chk.h5");  // complete and intact
  const RunData stopped = read_run(dir + "/k.h5");
  EXPECT_EQ(stopped.state, "interrupted");
  EXPECT_EQ(static_cast<std::int64_t>(stopped.series.at("step").size()), c.run.timeseries_rows)
      << "an interrupted run leaves exactly the rows its checkpoint counts";
  EXPECT_LT(c.box.strain, kStrain);
  const Result r = run("run " + kArgs + " -strain 0.2 -restart k.chk.h5");
  ASSERT_EQ(r.status, 0) << r.output;
  expect_identical(reference_, read_run(dir + "/k.h5"));
  std::printf("[measured] SIGTERM at strain %.4f (row %lld): restart bit-identical\n", c.box.strain,
              static_cast<long long>(c.run.timeseries_rows));
}

// SIGUSR1 (what SLURM's --signal=B:USR1@300 forwards) stops the run the same way.
TEST_F(Checkpoints, Sigusr1AlsoStopsWithACheckpoint) {
  const pid_t pid = start_in(dir, "run " + kArgs + " -strain 0.2 -output u", "u.log");
  ASSERT_TRUE(wait_until(pid, [&] { return slurp(dir + "/u.log").find("strain  0.02") != std::string::npos; }));
  kill(pid, SIGUSR1);
  ASSERT_EQ(wait_for(pid), 75) << slurp(dir + "/u.log");
  EXPECT_NO_THROW(thicken::read_checkpoint_file(dir + "/u.chk.h5"));
  EXPECT_EQ(read_run(dir + "/u.h5").state, "interrupted");
  // A second start without -restart is refused and says how to continue.
  const Result again = run("run " + kArgs + " -strain 0.2 -output u");
  EXPECT_NE(again.status, 0);
  EXPECT_NE(again.output.find("-restart u.chk.h5"), std::string::npos) << again.output;
}

// (c) SIGKILL after at least one checkpoint: no chance to clean up. The restart truncates
// what was written after the checkpoint and the result equals the reference.
TEST_F(Checkpoints, SigkillAfterACheckpointLosesNothing) {
  const pid_t pid = start_in(dir, "run " + kArgs + " -strain 0.2 -checkpoint_every_strain 0.02 -output x", "x.log");
  // .chk.prev.h5 appears with the second checkpoint.
  ASSERT_TRUE(wait_until(pid, [&] { return exists(dir + "/x.chk.prev.h5"); })) << slurp(dir + "/x.log");
  kill(pid, SIGKILL);
  ASSERT_EQ(wait_for(pid), 128 + SIGKILL);
  const int kept = checkpoint_rows(dir + "/x.chk.h5");
  const std::size_t on_disk = read_run(dir + "/x.h5").series.at("step").size();
  const Result r = run("run " + kArgs + " -strain 0.2 -checkpoint_every_strain 0.02 -restart x.chk.h5");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output.find("warning"), std::string::npos) << r.output;
  expect_identical(reference_, read_run(dir + "/x.h5"));
  std::printf("[measured] SIGKILL: checkpoint at row %d, %zu rows readable in the killed run file\n", kept, on_disk);
}

// (d) A truncated newest checkpoint: the restart says so and continues from the previous one;
// the rows and the snapshot written after that one are dropped and computed again.
TEST_F(Checkpoints, DamagedNewestCheckpointFallsBackToThePrevious) {
  copy_half("d");
  const std::string newest = dir + "/d.chk.h5";
  struct stat st;
  ASSERT_EQ(stat(newest.c_str(), &st), 0);
  ASSERT_EQ(truncate(newest.c_str(), st.st_size / 2), 0);
  const int prev_rows = checkpoint_rows(dir + "/d.chk.prev.h5");
  EXPECT_LT(prev_rows, static_cast<int>(read_run(dir + "/d.h5").series.at("step").size()));
  const Result r = run("run " + kArgs + " -strain 0.2 -restart d.chk.h5");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("warning"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("d.chk.prev.h5"), std::string::npos) << r.output;
  expect_identical(reference_, read_run(dir + "/d.h5"));
}

// Damage that HDF5 does not notice is caught by the checksum; a file without the final
// marker counts as incomplete; with both files unusable the restart refuses. HDF5 drops the
// trailer of a file it rewrites: the changed files are sealed again to reach these checks.
TEST_F(Checkpoints, ChecksumAndCompletenessMarkerAreVerified) {
  copy_half("c");
  const std::string newest = dir + "/c.chk.h5", prev = dir + "/c.chk.prev.h5";
  {
    hid_t f = H5Fopen(newest.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    std::vector<double> pos = h5_read(f, "/particles/position");
    ASSERT_FALSE(pos.empty());
    pos[7] = std::nextafter(pos[7], 1e300);  // one bit
    hid_t d = H5Dopen2(f, "/particles/position", H5P_DEFAULT);
    H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, pos.data());
    H5Dclose(d);
    H5Fclose(f);
    thicken::append_checksum_trailer(newest);
  }
  try {
    thicken::read_checkpoint_file(newest);
    ADD_FAILURE() << "a changed bit was not noticed";
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("checksum mismatch: the contents"), std::string::npos) << e.what();
  }
  const thicken::CheckpointRead fallback = thicken::read_checkpoint(newest);
  EXPECT_EQ(fallback.path, prev);
  EXPECT_NE(fallback.warning.find("checksum"), std::string::npos) << fallback.warning;
  {
    hid_t f = H5Fopen(prev.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    H5Adelete(f, "complete");
    H5Fclose(f);
    thicken::append_checksum_trailer(prev);
  }
  try {
    thicken::read_checkpoint_file(prev);
    ADD_FAILURE() << "a file without the completeness marker was accepted";
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("incomplete"), std::string::npos) << e.what();
  }
  const Result r = run("run " + kArgs + " -strain 0.2 -restart c.chk.h5");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("no usable checkpoint"), std::string::npos) << r.output;
}

// A checkpoint without the checksum trailer (as thicken wrote them before the trailer, or
// one cut short by exactly its trailer) is refused before HDF5 parses it, naming the reason;
// -restart continues from the previous checkpoint to the uninterrupted result.
TEST_F(Checkpoints, CheckpointWithoutTrailerIsRefusedAndTheRestartFallsBack) {
  copy_half("t");
  const std::string newest = dir + "/t.chk.h5";
  struct stat st;
  ASSERT_EQ(stat(newest.c_str(), &st), 0);
  ASSERT_EQ(truncate(newest.c_str(), st.st_size - 16), 0);  // the trailer: magic and FNV-1a hash
  try {
    thicken::read_checkpoint_file(newest);
    ADD_FAILURE() << "a checkpoint without its trailer was accepted";
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("no checksum trailer"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("older thicken"), std::string::npos) << e.what();
  }
  const Result r = run("run " + kArgs + " -strain 0.2 -restart t.chk.h5");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("no checksum trailer"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("continuing from the previous checkpoint"), std::string::npos) << r.output;
  expect_identical(reference_, read_run(dir + "/t.h5"));
}

// A checkpoint of a thicken whose stresses were in F0/a_s (format version 2) is refused with
// the conversion to σ0 named, and no file changes.
TEST_F(Checkpoints, CheckpointInTheOldStressUnitIsRefusedWithTheConversion) {
  copy_half("o");
  const std::string path = dir + "/o.chk.h5";
  struct stat st;
  ASSERT_EQ(stat(path.c_str(), &st), 0);
  ASSERT_EQ(truncate(path.c_str(), st.st_size - 16), 0);  // drop the trailer, edit, write it again
  {
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    const std::int64_t version = 2;
    const hid_t a = H5Aopen(f, "format_version", H5P_DEFAULT);
    ASSERT_GE(H5Awrite(a, H5T_NATIVE_INT64, &version), 0);
    H5Aclose(a);
    const double old_stress = 10 / (6 * M_PI);  // -stress 10 written in F0/a_s
    const hid_t g = H5Gopen2(f, "parameters", H5P_DEFAULT);
    const hid_t s = H5Aopen(g, "stress", H5P_DEFAULT);
    ASSERT_GE(H5Awrite(s, H5T_NATIVE_DOUBLE, &old_stress), 0);
    H5Aclose(s);
    H5Gclose(g);
    H5Fclose(f);
  }
  thicken::append_checksum_trailer(path);
  std::remove((dir + "/o.chk.prev.h5").c_str());  // no fallback: this one must be refused
  const RunData before = read_run(dir + "/o.h5");
  const Result r = run("run " + kArgs + " -strain 0.2 -restart o.chk.h5");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("F0/a_s"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("6 pi"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("-stress 10 now"), std::string::npos) << r.output;  // 0.5305 F0/a_s = 10 σ0
  EXPECT_EQ(read_run(dir + "/o.h5").series.at("step").size(), before.series.at("step").size());
}

// (e) A restart continues the same run: options that contradict the checkpoint are refused by
// name and nothing is written; the same values (e.g. from the same YAML) are accepted.
TEST_F(Checkpoints, ContradictingOptionsAreRefusedByName) {
  copy_half("e");
  const RunData before = read_run(dir + "/e.h5");
  Result r = run("run " + kArgs + " -strain 0.2 -stress 20 -restart e.chk.h5");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("-stress 20"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("checkpoint: 10"), std::string::npos) << r.output;
  r = run("run -strain 0.2 -mu_r 0.5 -phi 0.7 -restart e.chk.h5");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("-mu_r"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("-phi"), std::string::npos) << r.output;
  r = run("run -strain 0.2 -shear_rate 1 -restart e.chk.h5");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("-shear_rate"), std::string::npos) << r.output;
  r = run("run -strain 0.2 -output other -restart e.chk.h5");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("-output"), std::string::npos) << r.output;
  // A completed run continues only with a larger -strain.
  r = run("run -restart e.chk.h5");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("-strain"), std::string::npos) << r.output;
  r = run("run -strain 0.2 -restart e.h5");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("chk.h5"), std::string::npos) << r.output;
  const RunData after = read_run(dir + "/e.h5");
  EXPECT_EQ(after.series.at("step").size(), before.series.at("step").size()) << "a refused restart wrote";
  EXPECT_EQ(after.state, "completed");
}

// A checkpoint continues only the run file it was written with.
TEST_F(Checkpoints, RestartRefusesAnotherRunsFile) {
  copy_half("f");
  ASSERT_EQ(run("run " + kArgs + " -strain 0.01 -output g").status, 0);
  ASSERT_EQ(std::system(("cp '" + dir + "/f.chk.h5' '" + dir + "/g.chk.h5'").c_str()), 0);
  const Result r = run("run " + kArgs + " -strain 0.2 -restart g.chk.h5");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("run_id"), std::string::npos) << r.output;
}

// (f) A run never overwrites a run file without -force; with -force the old checkpoints go
// too, so that a later -restart cannot pick up the replaced run's state.
TEST_F(Checkpoints, RunRefusesToOverwriteWithoutForce) {
  copy_half("h");
  const std::string before = slurp(dir + "/h.h5");
  Result r = run("run " + kArgs + " -strain 0.01 -output h");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("-force"), std::string::npos) << r.output;
  EXPECT_EQ(slurp(dir + "/h.h5"), before) << "the existing run file must be untouched";
  r = run("run " + kArgs + " -strain 0.01 -checkpoint_every_strain 0 -output h -force");
  ASSERT_EQ(r.status, 0) << r.output;
  const Checkpoint c = thicken::read_checkpoint_file(dir + "/h.chk.h5");  // the new run's final one
  EXPECT_EQ(c.box.strain, 0.01);
  // The previous checkpoint is the new run's too: the state before its last step.
  const Checkpoint last_step = thicken::read_checkpoint_file(dir + "/h.chk.prev.h5");
  EXPECT_EQ(last_step.run_id, c.run_id);
  EXPECT_EQ(last_step.step + 1, c.step);
}

// The jobscripts parse, and the shared logic forwards SIGUSR1, resubmits on 75 (only), and
// passes -restart when a checkpoint exists. sbatch and thicken are stand-ins.
TEST_F(Checkpoints, JobscriptsAreValidAndResubmitOnlyOnStatus75) {
  const std::string src = THICKEN_SOURCE_DIR;
  for (const char* f : {"run.slurm", "sweep.slurm", "strong-scaling.slurm", "weak-scaling.slurm", "thicken-job.sh"})
    EXPECT_EQ(std::system(("bash -n '" + src + "/jobscripts/" + f + "'").c_str()), 0) << f;
  std::ofstream(dir + "/sbatch") << "#!/bin/bash\necho \"$* RESUBMITS=$RESUBMITS\" >> sbatch.log\n";
  // Stand-in thicken: with WAIT_FOR_USR1 set it waits for SIGUSR1, then leaves a checkpoint
  // and exits 75 like the real one; otherwise it succeeds at once.
  std::ofstream(dir + "/thicken") << "#!/bin/bash\necho \"$*\" >> thicken.log\n"
                                     "[[ -z $WAIT_FOR_USR1 ]] && exit 0\n"
                                     "trap 'kill $!; touch r1.chk.h5; exit 75' USR1\n"
                                     "sleep 20 & touch started; wait; exit 0\n";
  std::ofstream(dir + "/table.txt") << "# phi stress surface\n0.76 10 mu_r0.3\n\n0.78 20 textured\n";
  ASSERT_EQ(std::system(("chmod +x '" + dir + "/sbatch' '" + dir + "/thicken'").c_str()), 0);
  const std::string env = "cd '" + dir + "' && PATH='" + dir + "':$PATH THICKEN_HOME='" + src + "' THICKEN='" +
                          dir + "/thicken' SLURM_SUBMIT_DIR='" + dir + "' ";
  // First job: interrupted by SIGUSR1 to the batch shell, as SLURM does: resubmits itself.
  const pid_t job = fork();
  if (job == 0) {
    const std::string cmd = env + "WAIT_FOR_USR1=1 NAME=r1 ARGS='-stress 50' exec bash '" + src + "/jobscripts/run.slurm' > job1.out 2>&1";
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  ASSERT_TRUE(wait_until(job, [&] { return exists(dir + "/started"); }));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the trap is set right after the start
  kill(job, SIGUSR1);
  EXPECT_EQ(wait_for(job), 0) << slurp(dir + "/job1.out");
  EXPECT_NE(slurp(dir + "/sbatch.log").find("run.slurm RESUBMITS=1"), std::string::npos) << slurp(dir + "/job1.out");
  // Second job: finds the checkpoint, restarts, succeeds: no resubmission.
  EXPECT_EQ(std::system((env + "NAME=r1 ARGS='-stress 50' bash '" + src + "/jobscripts/run.slurm' > job2.out 2>&1").c_str()), 0);
  const std::string calls = slurp(dir + "/thicken.log");
  EXPECT_NE(calls.find("run -stress 50 -output r1 -restart r1.chk.h5"), std::string::npos) << calls;
  // Sweep task 2 runs the second table line with its surface's YAML.
  EXPECT_EQ(std::system((env + "TABLE=table.txt SLURM_ARRAY_TASK_ID=2 bash '" + src + "/jobscripts/sweep.slurm' > sweep.out 2>&1").c_str()), 0)
      << slurp(dir + "/sweep.out");
  EXPECT_NE(slurp(dir + "/thicken.log").find("share/examples/textured.yaml -phi 0.78 -stress 20 -output sweep_textured_phi0.78_s20"),
            std::string::npos) << slurp(dir + "/thicken.log");
  std::istringstream submitted(slurp(dir + "/sbatch.log"));
  int lines = 0;
  for (std::string l; std::getline(submitted, l);) ++lines;
  EXPECT_EQ(lines, 1) << "only the interrupted job resubmits";
  // Dry run: prints what it would run and submit, runs and submits nothing.
  EXPECT_EQ(std::system((env + "DRY_RUN=1 NAME=r9 ARGS='-stress 5' bash '" + src + "/jobscripts/run.slurm' > dry.out 2>&1").c_str()), 0)
      << slurp(dir + "/dry.out");
  const std::string dry = slurp(dir + "/dry.out");
  EXPECT_NE(dry.find("would run:"), std::string::npos) << dry;
  EXPECT_NE(dry.find("run -stress 5 -output r9"), std::string::npos) << dry;
  EXPECT_NE(dry.find("would submit: sbatch"), std::string::npos) << dry;
  EXPECT_EQ(slurp(dir + "/thicken.log").find("-output r9"), std::string::npos) << "dry run must not run thicken";
  std::istringstream after(slurp(dir + "/sbatch.log"));
  lines = 0;
  for (std::string l; std::getline(after, l);) ++lines;
  EXPECT_EQ(lines, 1) << "dry run must not submit";
}


// ---- Runs decomposed over MPI ranks --------------------------------------------------------

// The same short run under mpiexec -n P. N = 200 at φ = 0.72 leaves room for 4 slabs.
const std::string kParallelArgs = "-N 200 -phi 0.72 -stress 10 -mu_r 0.3 -steady_from 0.002 -progress_every 0.5";

Result run_ranks(const std::string& dir, int ranks, const std::string& args) {
  return thicken_test::run_thicken(dir, thicken_exe(), args, dir + "/last.log",
                                   "mpiexec --oversubscribe --allow-run-as-root -n " + std::to_string(ranks));
}

// Largest |a − b| / max|a| over every column (relative to the column's scale).
double worst_relative(const RunData& a, const RunData& b, std::string* where) {
  double worst = 0;
  for (const auto& [name, x] : a.series) {
    const std::vector<double>& y = b.series.at(name);
    if (x.size() != y.size() || name.rfind("ksp_", 0) == 0 || name == "power_residual" || name == "step_rejections")
      continue;  // solver internals differ between factorisations; rows are checked apart
    double scale = 0;
    for (double v : x) scale = std::max(scale, std::abs(v));
    for (std::size_t k = 0; k < x.size(); ++k) {
      const double rel = scale > 0 ? std::abs(x[k] - y[k]) / scale : 0;
      if (rel > worst) {
        worst = rel;
        *where = name + "[" + std::to_string(k) + "]";
      }
    }
  }
  return worst;
}

class ParallelRuns : public ::testing::Test {
 protected:
  std::string dir;
  void SetUp() override {
    if (std::system("command -v mpiexec > /dev/null 2>&1") != 0) GTEST_SKIP() << "no mpiexec on PATH";
    drop_mpi_environment();
    dir = make_temp_dir("thicken_par");
    ASSERT_FALSE(dir.empty());
  }
  void TearDown() override {
    if (HasFailure()) std::printf("[parallel] kept %s for inspection\n", dir.c_str());
    else if (!dir.empty() && std::system(("rm -rf '" + dir + "'").c_str()) != 0) std::printf("could not remove %s\n", dir.c_str());
  }
};

// Solved to 10⁻¹², the run on 2 and 4 ranks equals the run on 1 to round-off, row by row (~60
// steps with pair-list rebuilds), with the same contact counts; the final snapshot is in id
// order. (With the default 10⁻⁷ the factorisations differ, the block Cholesky on one rank and
// the subdomain Cholesky on several, and so do the lagged solves within that tolerance:
// DefaultSolverDiffersByItsTolerance.)
TEST_F(ParallelRuns, TwoAndFourRanksReproduceOneRank) {
  const std::string tight = " -ksp_rtol 1e-12";
  ASSERT_EQ(run_ranks(dir, 1, "run " + kParallelArgs + tight + " -strain 0.012 -output p1").status, 0);
  const RunData one = read_run(dir + "/p1.h5");
  ASSERT_GT(one.series.at("step").size(), 40u);
  const std::pair<int, std::string> cases[] = {{2, "slabs"}, {4, "slabs"}, {4, "metis"}};
  for (const auto& [ranks, partition] : cases) {
    const std::string name = "p" + std::to_string(ranks) + partition;
    const Result r = run_ranks(dir, ranks, "run " + kParallelArgs + tight + " -strain 0.012 -partition " + partition +
                                               " -output " + name);
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_NE(r.output.find(std::to_string(ranks) + " ranks: " + (partition == "slabs" ? "slabs along y" : "METIS")),
              std::string::npos) << r.output;
    const RunData many = read_run(dir + "/" + name + ".h5");
    ASSERT_EQ(many.series.at("step").size(), one.series.at("step").size());
    EXPECT_EQ(many.series.at("contacts"), one.series.at("contacts"));
    std::string where;
    const double worst = worst_relative(one, many, &where);
    EXPECT_LT(worst, 1e-9) << "at " << where;
    double dpos = 0;
    const auto &a = one.last.at("position"), &b = many.last.at("position");
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t k = 0; k < a.size(); ++k) dpos = std::max(dpos, std::abs(a[k] - b[k]));
    EXPECT_LT(dpos, 1e-9);
    // Snapshots written collectively (parallel HDF5) hold the same particles in id order and
    // the same contacts (in rank order: compared as sorted values).
    EXPECT_EQ(many.snapshots, one.snapshots);
    for (const char* k : {"velocity", "omega", "orientation"}) {
      const auto &x = one.last.at(k), &y = many.last.at(k);
      ASSERT_EQ(x.size(), y.size()) << k;
      double scale = 1e-300, d = 0;
      for (std::size_t m = 0; m < x.size(); ++m) scale = std::max(scale, std::abs(x[m])), d = std::max(d, std::abs(x[m] - y[m]));
      EXPECT_LT(d, 1e-8 * scale) << k;
    }
    std::vector<double> fn1 = one.last.at("contacts/fn"), fnp = many.last.at("contacts/fn");
    ASSERT_EQ(fn1.size(), fnp.size());
    ASSERT_GT(fn1.size(), 10u);
    std::sort(fn1.begin(), fn1.end());
    std::sort(fnp.begin(), fnp.end());
    for (std::size_t m = 0; m < fn1.size(); ++m) EXPECT_NEAR(fnp[m], fn1[m], 1e-7 * fn1.back()) << "contact " << m;
    std::printf("[measured] %d ranks (%s) vs 1: largest relative difference %.2g (%s), final positions %.2g\n",
                ranks, partition.c_str(), worst, where.c_str(), dpos);
  }
}

// With the default solver (CG to 10⁻⁷ around lagged factors) one and two ranks may differ by
// the solver's tolerance, not only by round-off: bounded here at 10⁻⁵ of each column's scale.
// (With the subdomain Cholesky, whose lag rule counts a factorisation as the block Cholesky's
// does, the two took the same lag decisions here and differed by 2·10⁻¹¹; a decision taken
// differently, when an iteration count falls the other side of the tolerance, would leave the
// solver's tolerance.)
TEST_F(ParallelRuns, DefaultSolverDiffersByItsTolerance) {
  ASSERT_EQ(run_ranks(dir, 1, "run " + kParallelArgs + " -strain 0.012 -output d1").status, 0);
  ASSERT_EQ(run_ranks(dir, 2, "run " + kParallelArgs + " -strain 0.012 -output d2").status, 0);
  const RunData one = read_run(dir + "/d1.h5"), two = read_run(dir + "/d2.h5");
  ASSERT_EQ(two.series.at("step").size(), one.series.at("step").size());
  std::string where;
  const double worst = worst_relative(one, two, &where);
  EXPECT_LT(worst, 1e-5) << "at " << where;
  std::printf("[measured] default solver, 2 ranks vs 1: largest relative difference %.2g (%s)\n", worst, where.c_str());
}

// Implicit contact springs across ranks: a pair's spring block joins its lubrication block on
// the rank that assembles it, and its force moment is counted once, so 2 and 4 ranks equal one
// to round-off (solved to 10⁻¹²), with the same contacts at every step.
TEST_F(ParallelRuns, ImplicitSpringsOnTwoAndFourRanksReproduceOneRank) {
  const std::string args = "run " + kParallelArgs + " -ksp_rtol 1e-12 -contact_springs implicit -strain 0.012 -output i";
  ASSERT_EQ(run_ranks(dir, 1, args + "1").status, 0);
  const RunData one = read_run(dir + "/i1.h5");
  double contacts = 0;
  for (double c : one.series.at("contacts")) contacts += c;
  ASSERT_GT(contacts, 0) << "no contact: the springs would not be tested";
  for (int ranks : {2, 4}) {
    const Result r = run_ranks(dir, ranks, args + std::to_string(ranks));
    ASSERT_EQ(r.status, 0) << r.output;
    const RunData many = read_run(dir + "/i" + std::to_string(ranks) + ".h5");
    ASSERT_EQ(many.series.at("step").size(), one.series.at("step").size());
    EXPECT_EQ(many.series.at("contacts"), one.series.at("contacts"));
    std::string where;
    const double worst = worst_relative(one, many, &where);
    EXPECT_LT(worst, 1e-9) << "at " << where;
    std::printf("[measured] implicit springs, %d ranks vs 1: largest relative difference %.2g (%s)\n", ranks, worst,
                where.c_str());
  }
}

// Restart on the rank count of the checkpoint: bit for bit with the default solver (the
// subdomain Cholesky is deterministic: its sums over ranks are taken in a fixed order; the
// lagged factor is recomputed from the saved matrix) and with block Jacobi + Cholesky (MUMPS
// itself differs from run to run at the 1e-13 level).
TEST_F(ParallelRuns, RestartOnTwoRanksIsBitForBitWithADeterministicSolver) {
  for (const std::string solver : {"", " -pc_type bjacobi -sub_pc_type cholesky -mat_type aij"}) {
    ASSERT_EQ(run_ranks(dir, 2, "run " + kParallelArgs + solver + " -strain 0.012 -force -output u").status, 0);
    ASSERT_EQ(run_ranks(dir, 2, "run " + kParallelArgs + solver + " -strain 0.006 -force -output h").status, 0);
    const Result r = run_ranks(dir, 2, "run -restart h.chk.h5 -strain 0.012" + solver);
    ASSERT_EQ(r.status, 0) << r.output;
    if (solver.empty()) {
      EXPECT_NE(r.output.find("separator tree"), std::string::npos) << r.output;
    }
    expect_identical(read_run(dir + "/u.h5"), read_run(dir + "/h.h5"));
  }
}

// A checkpoint written on 2 ranks continues on 1 and on 4 (redistributed, refactorised),
// matching the uninterrupted 2-rank run to round-off; no row is lost or repeated.
TEST_F(ParallelRuns, RestartOnAnotherRankCountMatchesToRoundOff) {
  const std::string tight = " -ksp_rtol 1e-12";  // round-off, not the solver tolerance (above)
  ASSERT_EQ(run_ranks(dir, 2, "run " + kParallelArgs + tight + " -strain 0.012 -output u").status, 0);
  ASSERT_EQ(run_ranks(dir, 2, "run " + kParallelArgs + tight + " -strain 0.006 -output h").status, 0);
  const RunData ref = read_run(dir + "/u.h5");
  for (int ranks : {1, 4}) {
    const std::string name = "h" + std::to_string(ranks);
    // Both checkpoints: the extension continues from the state before the last step.
    for (const char* suffix : {".h5", ".chk.h5", ".chk.prev.h5"})
      ASSERT_EQ(std::system(("cp '" + dir + "/h" + suffix + "' '" + dir + "/" + name + suffix + "'").c_str()), 0);
    const Result r = run_ranks(dir, ranks, "run -restart " + name + ".chk.h5 -strain 0.012" + tight);
    ASSERT_EQ(r.status, 0) << r.output;
    const RunData got = read_run(dir + "/" + name + ".h5");
    const std::vector<double>& step = got.series.at("step");
    ASSERT_EQ(step.size(), ref.series.at("step").size());
    for (std::size_t k = 0; k < step.size(); ++k) ASSERT_EQ(step[k], double(k)) << "row " << k;
    std::string where;
    const double worst = worst_relative(ref, got, &where);
    EXPECT_LT(worst, 1e-9) << "at " << where;
    std::printf("[measured] 2-rank checkpoint continued on %d: largest relative difference %.2g (%s)\n", ranks,
                worst, where.c_str());
  }
}

// bench on 2 and 4 ranks reports the separator of the subdomain Cholesky and its tree (and none
// on one rank). On 2 slabs of the periodic box both boundaries belong to the root's front; on 4
// the root eliminates two of the four boundaries, each front below it one, with its two
// neighbours: the largest front is below the whole separator.
TEST_F(ParallelRuns, BenchReportsTheSeparatorAcrossRanks) {
  const std::string args = "bench -N 300 -phi 0.74 -stress 10 -bench_steps 3 -bench_warmup_strain 0.001";
  for (int ranks : {2, 4}) {
    const Result r = run_ranks(dir, ranks, args);
    ASSERT_EQ(r.status, 0) << r.output;
    const std::size_t at = r.output.find("  separator ");
    ASSERT_NE(at, std::string::npos) << r.output;
    long unknowns = 0, front = 0;
    std::string word;
    std::istringstream line(r.output.substr(at + 12));
    line >> unknowns >> word >> word >> word >> front;  // "<n> unknowns, largest front <f>"
    EXPECT_GT(unknowns, 0) << r.output;
    EXPECT_EQ(unknowns % 3, 0) << r.output;  // whole particles
    if (ranks == 2) EXPECT_EQ(front, unknowns) << r.output;
    else EXPECT_LT(front, unknowns) << r.output;
    EXPECT_NE(r.output.find("(the tree; -pc_thicken_max_separator 3000)"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("separator tree     depth " + std::to_string(ranks == 2 ? 1 : 2)), std::string::npos)
        << r.output;
  }
  const Result one = run_ranks(dir, 1, args);
  ASSERT_EQ(one.status, 0) << one.output;
  EXPECT_EQ(one.output.find("  separator "), std::string::npos) << one.output;
}

// The strong-scaling jobscript runs bench over 1..P ranks and tabulates the BENCH lines.
TEST_F(ParallelRuns, StrongScalingJobscriptWritesItsTable) {
  const std::string src = THICKEN_SOURCE_DIR;
  const std::string cmd = "cd '" + dir + "' && THICKEN='" + thicken_exe() + "' THICKEN_HOME='" + src +
                          "' RANKS=2 LAUNCH='mpiexec --oversubscribe --allow-run-as-root -n 2' "
                          "ARGS='-N 300 -phi 0.74 -stress 10' STEPS=3 WARMUP=0 NAME=ss bash '" + src +
                          "/jobscripts/strong-scaling.slurm' > job.out 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(dir + "/job.out");
  std::istringstream table(slurp(dir + "/ss.tsv"));
  std::string header, line, word;
  std::getline(table, header);
  EXPECT_EQ(header.rfind("ranks\tN\tms_per_step", 0), 0u) << header;
  EXPECT_NE(header.find("\tkB_per_particle\t"), std::string::npos) << header;
  EXPECT_NE(header.find("\tseparator\tlargest_front\tseparator_gflop\t"), std::string::npos) << header;
  EXPECT_EQ(header.substr(header.rfind('\t') + 1), "efficiency") << header;
  std::vector<std::string> names;
  for (std::istringstream h(header); std::getline(h, line, '\t');) names.push_back(line);
  const auto front_column = std::find(names.begin(), names.end(), "largest_front") - names.begin();
  int rows = 0;
  while (std::getline(table, line)) {
    std::istringstream row(line);
    int ranks = 0, N = 0;
    double ms = 0;
    row >> ranks >> N >> ms;
    EXPECT_EQ(ranks, rows == 0 ? 1 : 2) << line;
    EXPECT_EQ(N, 300) << line;
    EXPECT_GT(ms, 0) << line;
    // The last column is the efficiency T1/(k Tk): 1 on one rank, a ratio on two.
    const double efficiency = std::stod(line.substr(line.rfind('\t') + 1));
    if (rows == 0) EXPECT_EQ(efficiency, 1.0) << line;
    else EXPECT_TRUE(efficiency > 0 && efficiency < 4) << line;
    // The separator tree's largest front: none on one rank, some on two.
    std::vector<std::string> fields;
    for (std::istringstream f(line); std::getline(f, word, '\t');) fields.push_back(word);
    ASSERT_LT(static_cast<std::size_t>(front_column), fields.size()) << line;
    if (rows == 0) EXPECT_EQ(std::stol(fields[front_column]), 0) << line;
    else EXPECT_GT(std::stol(fields[front_column]), 0) << line;
    ++rows;
  }
  EXPECT_EQ(rows, 2) << slurp(dir + "/ss.tsv");
  EXPECT_NE(slurp(dir + "/ss.log").find("Summary of Stages"), std::string::npos) << "-log_view stages missing";
  // The weak-scaling jobscript runs the same with -bench_scaling weak and 10^4 per rank.
  const std::string dry = "cd '" + dir + "' && THICKEN='" + thicken_exe() + "' THICKEN_HOME='" + src +
                          "' RANKS=64 LAUNCH='srun -n 64' DRY_RUN=1 bash '" + src +
                          "/jobscripts/weak-scaling.slurm' > weak.out 2>&1";
  ASSERT_EQ(std::system(dry.c_str()), 0) << slurp(dir + "/weak.out");
  const std::string weak = slurp(dir + "/weak.out");
  EXPECT_NE(weak.find("srun -n 64 "), std::string::npos) << weak;
  EXPECT_NE(weak.find("-bench_scaling weak"), std::string::npos) << weak;
  EXPECT_NE(weak.find("-N 10000"), std::string::npos) << weak;
  EXPECT_NE(weak.find("weak-scaling.tsv"), std::string::npos) << weak;
}

TEST_F(ParallelRuns, TooManyRanksForTheBoxIsRefusedClearly) {
  const Result r = run_ranks(dir, 4, "run -N 20 -phi 0.74 -strain 0.01 -partition slabs -output small");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("too many MPI ranks for this box"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("at most 3 ranks"), std::string::npos) << r.output;
}

// Cells of one pair reach: 4 ranks on a box too small for 4 slabs (N = 24: 3 x 3 cells) run with METIS.
TEST_F(ParallelRuns, AutoPartitionUsesCellsWhereSlabsWouldBeTooThin) {
  const Result r = run_ranks(dir, 4, "run -N 24 -phi 0.74 -strain 0.004 -output cells");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("4 ranks: METIS"), std::string::npos) << r.output;
}

}  // namespace
