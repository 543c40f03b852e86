// Faults of a running `thicken run`, end to end (docs/reliability.md): a solve that fails
// (forced with a crippled Krylov solver), a runaway contact overlap (forced with a tiny
// -overlap_max), an output directory that cannot be written, and a file-size limit reached
// during the run. Each stops the run with a clear message and a documented status; what
// the last good checkpoint holds continues the run to the same result as the uninterrupted one.
// Runs: N = 50, φ = 0.74, σ̃ = 10, μ_r = 0.3 to strain 0.04 (≈ 200 steps, contacts from
// strain ≈ 0.005, largest overlap ≈ 0.4 h_r).
#include "thicken/checkpoint.hpp"
#include <gtest/gtest.h>
#include <hdf5.h>

#include "cli_support.hpp"

#include <csignal>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <string>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

namespace {

using namespace thicken_test;  // cli_support.hpp: running thicken, reading run files

const std::string kArgs = "-N 50 -phi 0.74 -stress 10 -mu_r 0.3 -progress_every 0.5 -checkpoint_every_strain 0.01";
const std::string kCrippledSolver = "-ksp_type cg -pc_type jacobi -ksp_max_it 1";


// The run file's state attribute ("" when the file cannot be opened).
std::string run_state(const std::string& path, const char* attr = "state") {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return "";
  const std::string s = h5_text(f, ".", attr);
  H5Fclose(f);
  return s;
}

class Faults : public ::testing::Test {
 protected:
  static std::string shared_;
  static RunData reference_;  // kArgs to strain 0.04, uninterrupted
  std::string dir;

  static void SetUpTestSuite() {
    drop_mpi_environment();
    shared_ = make_temp_dir("thicken_faults");
    const Result r = thicken_test::run_thicken(shared_, thicken_exe(), "run " + kArgs + " -strain 0.04 -output ref",
                                               shared_ + "/ref.log");
    if (r.status == 0) reference_ = read_run(shared_ + "/ref.h5");
    else std::printf("reference run failed:\n%s\n", r.output.c_str());
  }
  static void TearDownTestSuite() { remove_temp_dir(shared_, false, "faults"); }
  void SetUp() override {
    ASSERT_TRUE(exists(thicken_exe())) << "thicken binary not found at " << thicken_exe();
    ASSERT_FALSE(reference_.series.empty()) << "the reference run failed";
    dir = make_temp_dir("thicken_faults");
    ASSERT_FALSE(dir.empty());
  }
  void TearDown() override { remove_temp_dir(dir, HasFailure(), "faults"); }
  Result run(const std::string& args) { return thicken_test::run_thicken(dir, thicken_exe(), args, dir + "/last.log"); }
};

std::string Faults::shared_;
RunData Faults::reference_;

// 1a. A Krylov solve that cannot converge (one CG iteration): status 3, the message names the
// system and PETSc's reason, state = failed; the checkpoint is untouched and, with the normal
// solver, continues the run to the uninterrupted result bit for bit.
TEST_F(Faults, FailedSolveStopsWithStatus3AndTheLastCheckpointContinues) {
  ASSERT_EQ(run("run " + kArgs + " -strain 0.02 -output k").status, 0);
  const std::string checkpoint = slurp(dir + "/k.chk.h5");
  Result r = run("run " + kArgs + " -strain 0.04 -restart k.chk.h5 " + kCrippledSolver);
  EXPECT_EQ(r.status, 3) << r.output;
  // e.g. "the strain-driven (R_FU V^E = R_FE:E) solve failed: KSP reason DIVERGED_ITS after 1 iterations"
  EXPECT_TRUE(std::regex_search(r.output, std::regex("the [-a-z]+ \\(R_FU [^)]+\\) solve failed: KSP reason DIVERGED_ITS")))
      << "the system and the reason are named: " << r.output;
  EXPECT_EQ(run_state(dir + "/k.h5"), "failed");
  EXPECT_NE(run_state(dir + "/k.h5", "state_message").find("KSP reason"), std::string::npos);
  EXPECT_EQ(slurp(dir + "/k.chk.h5"), checkpoint) << "the last good checkpoint must be kept as it was";
  r = run("run " + kArgs + " -strain 0.04 -restart k.chk.h5");
  ASSERT_EQ(r.status, 0) << r.output;
  expect_identical(reference_, read_run(dir + "/k.h5"));

  // The same on the first solve of a new run: recorded in the run file, no checkpoint.
  r = run("run " + kArgs + " -strain 0.01 -output f -ksp_type cg -pc_type none -ksp_max_it 1");
  EXPECT_EQ(r.status, 3) << r.output;
  EXPECT_NE(r.output.find("KSP reason"), std::string::npos) << r.output;
  EXPECT_EQ(run_state(dir + "/f.h5"), "failed");
  EXPECT_FALSE(exists(dir + "/f.chk.h5"));
}

// 1b. A contact overlap beyond -overlap_max h_r is a numerical fault naming the pair and
// δ_n/h_r; rows recorded before it stay below the bound, the checkpoint before it is kept, and the restart with the default
// bound (50 h_r, far above the ≈ 0.4 h_r of this run) continues to the reference.
TEST_F(Faults, RunawayOverlapStopsTheRunNamingThePair) {
  const double bound = 0.33;  // reached at strain ≈ 0.018, after the first checkpoint
  Result r = run("run " + kArgs + " -strain 0.04 -overlap_max 0.33 -output o");
  EXPECT_EQ(r.status, 3) << r.output;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.output, m, std::regex("runaway overlap of particles ([0-9]+) and ([0-9]+): "
                                                        "delta_n/h_r = ([0-9.eE+-]+) > -overlap_max 0.33")))
      << r.output;
  const std::string i = m[1], j = m[2], overlap = m[3];  // m points into r.output
  EXPECT_LT(std::stoi(i), 50);
  EXPECT_LT(std::stoi(j), 50);
  EXPECT_GT(std::stod(overlap), bound);
  EXPECT_EQ(run_state(dir + "/o.h5"), "failed");
  const RunData stopped = read_run(dir + "/o.h5");
  ASSERT_FALSE(stopped.series.at("overlap_max").empty());
  for (double v : stopped.series.at("overlap_max")) EXPECT_LE(v, bound);
  const thicken::Checkpoint c = thicken::read_checkpoint_file(dir + "/o.chk.h5");
  EXPECT_LT(c.box.strain, 0.04);
  r = run("run " + kArgs + " -strain 0.04 -restart o.chk.h5");
  ASSERT_EQ(r.status, 0) << r.output;
  expect_identical(reference_, read_run(dir + "/o.h5"));
  double largest = 0;
  for (double v : reference_.series.at("overlap_max")) largest = std::max(largest, v);
  EXPECT_GT(largest, bound);
  EXPECT_LT(largest, 1.0) << "typical overlaps are a fraction of h_r, far below the default bound";
  std::printf("[measured] runaway overlap %s/h_r stopped the run at strain %.4f; largest overlap of the run "
              "%.3f h_r\n", overlap.c_str(), stopped.series.at("strain").back(), largest);
}

// 3a. An output directory that cannot be written: a clear error naming the path, status 1,
// no run file. Root writes through chmod 555, so as root a directory of /proc stands in.
TEST_F(Faults, UnwritableOutputDirectoryIsAClearError) {
  std::string out = dir + "/ro/x";
  ASSERT_EQ(mkdir((dir + "/ro").c_str(), 0755), 0);
  ASSERT_EQ(chmod((dir + "/ro").c_str(), 0555), 0);
  std::ofstream probe(dir + "/ro/probe");
  if (probe.good()) out = "/proc/self/thicken_x";  // chmod does not stop this user (root)
  probe.close();
  std::remove((dir + "/ro/probe").c_str());
  const Result r = run("run " + kArgs + " -strain 0.01 -output " + out);
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("cannot create"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(out), std::string::npos) << "the path is named: " << r.output;
  EXPECT_FALSE(exists(out + ".h5"));
  EXPECT_FALSE(exists(out + ".lock"));
  ASSERT_EQ(chmod((dir + "/ro").c_str(), 0755), 0);
}

// 3b. A file-size limit (RLIMIT_FSIZE, as `ulimit -f` sets; SIGXFSZ is ignored by thicken)
// reached while the run writes: status 74 with a message naming the file and the checkpoint to
// continue from, the lock released, the run file not marked completed, the checkpoint intact.
// Once the limit is gone the restart continues (rebuilding the run file if the cut-short
// write damaged it) to the uninterrupted result. The limit is set on the running process
// (prlimit): Open MPI's start-up needs larger files than the limit.
TEST_F(Faults, FileSizeLimitStopsTheRunAndTheCheckpointContinuesIt) {
  const std::string args = kArgs + " -strain 0.04 -checkpoint_every_strain 0.005 -snapshot_every 0.002";
  ASSERT_EQ(run("run " + args + " -output full").status, 0);
  const pid_t pid = thicken_test::start_thicken(dir, thicken_exe(), "run " + args + " -output q", "q.log");
  ASSERT_TRUE(wait_until(pid, [&] { return exists(dir + "/q.chk.h5"); })) << slurp(dir + "/q.log");
  kill(pid, SIGSTOP);
  struct stat st;
  ASSERT_EQ(stat((dir + "/q.h5").c_str(), &st), 0);
  const rlim_t limit = static_cast<rlim_t>(st.st_size);  // above the checkpoint's size
  const struct rlimit rl = {limit, limit};
  ASSERT_EQ(prlimit(pid, RLIMIT_FSIZE, &rl, nullptr), 0);
  kill(pid, SIGCONT);
  const int status = wait_for(pid);
  const std::string log = slurp(dir + "/q.log");
  ASSERT_EQ(status, 74) << log;
  EXPECT_NE(log.find("cannot write 'q.h5'"), std::string::npos) << log;
  EXPECT_NE(log.find("-restart q.chk.h5"), std::string::npos) << log;
  EXPECT_FALSE(exists(dir + "/q.lock")) << "the lock is released";
  EXPECT_NE(run_state(dir + "/q.h5"), "completed");
  const thicken::CheckpointRead c = thicken::read_checkpoint(dir + "/q.chk.h5");
  EXPECT_TRUE(c.warning.empty()) << c.warning;
  EXPECT_LT(c.checkpoint.box.strain, 0.04);
  const Result r = run("run " + args + " -restart q.chk.h5");
  ASSERT_EQ(r.status, 0) << r.output;
  expect_identical(read_run(dir + "/full.h5"), read_run(dir + "/q.h5"));
  std::printf("[measured] file-size limit %ld bytes: stopped with 74, restart from strain %.4f%s\n",
              static_cast<long>(limit), c.checkpoint.box.strain,
              r.output.find("rebuilt") != std::string::npos ? " (run file rebuilt)" : "");
}

}  // namespace
