// Faults of a running `thicken run`, end to end (docs/reliability.md): a solve that fails
// (forced with a crippled Krylov solver), a runaway contact overlap (forced with a tiny
// -overlap_max), an output directory that cannot be written, and output that cannot be
// written during the run (a file-size limit, a full tmpfs, ENOSPC from a preloaded library on
// the checkpoint only, or on the run file on two ranks), and a time step that collapses near
// jamming. Each stops the run with a clear
// message and a documented status; what the last good checkpoint holds continues the run to
// the same result as the uninterrupted one.
// Runs: N = 50, φ = 0.74, σ̃ = 10, μ_r = 0.3 to strain 0.04 (≈ 200 steps, contacts from
// strain ≈ 0.005, largest overlap ≈ 0.4 h_r).
#include "thicken/checkpoint.hpp"
#include <gtest/gtest.h>
#include <hdf5.h>

#include "cli_support.hpp"

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <regex>
#include <sched.h>
#include <string>
#include <sys/mount.h>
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
// bound given again (50 h_r, far above the ≈ 0.25 h_r of this run) continues to the reference.
TEST_F(Faults, RunawayOverlapStopsTheRunNamingThePair) {
  const double bound = 0.21;  // reached at strain ≈ 0.018, after the first checkpoint
  Result r = run("run " + kArgs + " -strain 0.04 -overlap_max 0.21 -output o");
  EXPECT_EQ(r.status, 3) << r.output;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.output, m, std::regex("runaway overlap of particles ([0-9]+) and ([0-9]+): "
                                                        "delta_n/h_r = ([0-9.eE+-]+) > -overlap_max 0.21")))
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
  // The bound is the run's (stored in the checkpoint) and may be raised on restart.
  r = run("run " + kArgs + " -strain 0.04 -restart o.chk.h5");
  EXPECT_EQ(r.status, 3) << r.output;
  r = run("run " + kArgs + " -strain 0.04 -overlap_max 50 -restart o.chk.h5");
  ASSERT_EQ(r.status, 0) << r.output;
  expect_identical(reference_, read_run(dir + "/o.h5"));
  double largest = 0;
  for (double v : reference_.series.at("overlap_max")) largest = std::max(largest, v);
  EXPECT_GT(largest, bound);
  EXPECT_LT(largest, 1.0) << "typical overlaps are a fraction of h_r, far below the default bound";
  std::printf("[measured] runaway overlap %s/h_r stopped the run at strain %.4f; largest overlap of the run "
              "%.3f h_r\n", overlap.c_str(), stopped.series.at("strain").back(), largest);
}

// 2b. A run that approaches jamming until its time step collapses: the stability bound holds
// dt near 1e-12 t0 while eta_r stays below -jam_viscosity, so the strain stops advancing. It
// stops as jammed, "arrested", naming the strain advanced, dt and eta_r, with status 0 (as a
// jammed run). This state (N = 256, phi = 0.80, sigma~ = 2, mu_r = 0.3, seed 1) arrests at
// strain 0.07878 (eta_r 6e4) when every rejected predictor shrinks the bound, and gets past it
// to strain 0.07892 (eta_r 7e5) when a halving that crossed no discontinuity is undone.
TEST_F(Faults, ACollapsedTimeStepStopsTheRunAsArrested) {
  const Result r = run("run -N 256 -mu_s 1 -mu_r 0.3 -phi 0.80 -stress 2 -seed 1 -strain 0.1 -timeseries_every 100 "
                       "-jam_stall_steps 2000 -output a");
  ASSERT_EQ(r.status, 0) << r.output;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.output, m, std::regex("JAMMED: arrested: strain advanced ([0-9.eE+-]+) \\(< 1e-06\\) "
                                                        "in the last 2000 steps \\(jam_stall_steps\\), at strain "
                                                        "([0-9.]+) with dt ([0-9.eE+-]+) and eta_r ([0-9.eE+-]+)")))
      << r.output;
  const double advanced = std::stod(m[1]), strain = std::stod(m[2]), dt = std::stod(m[3]), eta_r = std::stod(m[4]);
  EXPECT_LT(advanced, 1e-6);
  EXPECT_GT(strain, 0.0789);
  EXPECT_LT(strain, 0.1);
  EXPECT_LT(dt, 1e-9);
  EXPECT_GT(eta_r, 1e4);
  EXPECT_LT(eta_r, 1e6);  // below -jam_viscosity: the shear-rate criterion alone never stops it
  EXPECT_EQ(run_state(dir + "/a.h5"), "jammed");
  std::printf("[measured] arrested at strain %.5f, dt %.3g, eta_r %.3g\n", strain, dt, eta_r);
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

// ---- Output faults: the run file or a checkpoint cannot be written (exit 74) ---------------

const std::string kDiskArgs = kArgs + " -strain 0.04 -checkpoint_every_strain 0.005 -snapshot_every 0.002";

// kDiskArgs uninterrupted, run once for the tests below.
const RunData& disk_reference() {
  static const RunData ref = [] {
    const std::string d = make_temp_dir("thicken_faults_ref");
    const Result r = thicken_test::run_thicken(d, thicken_exe(), "run " + kDiskArgs + " -output full", d + "/full.log");
    EXPECT_EQ(r.status, 0) << r.output;
    RunData data = read_run(d + "/full.h5");
    remove_temp_dir(d, false, "faults");
    return data;
  }();
  return ref;
}

// The environment words that preload the fault library (tests/support/enospc_shim.c) with the
// variables `settings` ("NAME='value'"), each with `before` in front ("-x " for mpiexec). An
// AddressSanitizer build of thicken would refuse a library preloaded before its runtime without
// verify_asan_link_order=0.
std::string shim_environment(const std::vector<std::string>& settings, const std::string& before) {
  std::string words;
  std::vector<std::string> all = {"LD_PRELOAD='" + std::string(THICKEN_ENOSPC_SHIM) + "'",
                                  std::string("ASAN_OPTIONS=\"$ASAN_OPTIONS:verify_asan_link_order=0\"")};
  all.insert(all.end(), settings.begin(), settings.end());
  for (const std::string& w : all) words += " " + before + w;
  return words;
}

// Starts `thicken run kDiskArgs -output name` in dir with the fault library preloaded (and
// `settings` for it), which stops the run (SIGSTOP) right after its first checkpoint is in
// place; calls fault(pid) and lets it go on. Returns its exit status, or -1 when it did not
// stop there. (Polling for the checkpoint instead raced the run: on a loaded machine the rest
// of this 55 ms run could finish before the poll saw the file.)
int fault_after_first_checkpoint(const std::string& dir, const std::string& name, const std::function<void(pid_t)>& fault,
                                 const std::vector<std::string>& settings = {}) {
  std::vector<std::string> all = {"THICKEN_STOP_AFTER_RENAME='*/" + name + ".chk.h5'"};
  all.insert(all.end(), settings.begin(), settings.end());
  const pid_t pid = thicken_test::start_thicken(dir, thicken_exe(), "run " + kDiskArgs + " -output " + name,
                                                name + ".log", "env" + shim_environment(all, ""));
  int raw = 0;
  if (waitpid(pid, &raw, WUNTRACED) != pid || !WIFSTOPPED(raw)) return -1;
  fault(pid);
  kill(pid, SIGCONT);
  return wait_for(pid);
}

// What every output fault leaves: the lock released, the run file not marked completed, its
// rows those of the uninterrupted run so far (at least as many as the checkpoint counts), and
// a checkpoint that reads without falling back. Returns that checkpoint's strain.
double expect_consistent_after_output_fault(const std::string& dir, const std::string& name) {
  EXPECT_FALSE(exists(dir + "/" + name + ".lock")) << "the lock is released";
  EXPECT_FALSE(exists(dir + "/" + name + ".chk.h5.tmp")) << "no partial checkpoint is left";
  const thicken::CheckpointRead c = thicken::read_checkpoint(dir + "/" + name + ".chk.h5");
  EXPECT_TRUE(c.warning.empty()) << c.warning;
  EXPECT_LT(c.checkpoint.box.strain, 0.04);
  const RunData stopped = read_run(dir + "/" + name + ".h5");
  EXPECT_NE(stopped.state, "completed");
  if (!stopped.series.empty()) {  // empty: the cut-short write damaged the file (the restart rebuilds it)
    const std::size_t rows = stopped.series.at("step").size();
    EXPECT_GE(rows, static_cast<std::size_t>(c.checkpoint.run.timeseries_rows));
    for (const auto& [column, values] : stopped.series) {
      const std::vector<double>& ref = disk_reference().series.at(column);
      EXPECT_TRUE(values.size() <= ref.size() && std::equal(values.begin(), values.end(), ref.begin()))
          << column << ": the rows written differ from the uninterrupted run";
    }
  }
  return c.checkpoint.box.strain;
}

// The fault library's settings that fail the writes to files matching `match` with ENOSPC once
// `armed` exists (on MPI rank `rank` only, if given).
std::vector<std::string> enospc_settings(const std::string& match, const std::string& armed, const std::string& rank = "") {
  std::vector<std::string> settings = {"THICKEN_ENOSPC_MATCH='" + match + "'", "THICKEN_ENOSPC_ARMED='" + armed + "'"};
  if (!rank.empty()) settings.push_back("THICKEN_ENOSPC_RANK=" + rank);
  return settings;
}

// 3b. A file-size limit (RLIMIT_FSIZE, as `ulimit -f` sets; SIGXFSZ is ignored by thicken)
// reached while the run writes: status 74 with a message naming the file and the checkpoint to
// continue from, the lock released, the run file not marked completed, the checkpoint intact.
// Once the limit is gone the restart continues (rebuilding the run file if the cut-short
// write damaged it) to the uninterrupted result. The limit is set on the running process
// (prlimit): Open MPI's start-up needs larger files than the limit.
TEST_F(Faults, FileSizeLimitStopsTheRunAndTheCheckpointContinuesIt) {
  rlim_t limit = 0;
  const int status = fault_after_first_checkpoint(dir, "q", [&](pid_t pid) {
    struct stat st;
    ASSERT_EQ(stat((dir + "/q.h5").c_str(), &st), 0);
    limit = static_cast<rlim_t>(st.st_size);  // above the checkpoint's size
    const struct rlimit rl = {limit, limit};
    ASSERT_EQ(prlimit(pid, RLIMIT_FSIZE, &rl, nullptr), 0);
  });
  const std::string log = slurp(dir + "/q.log");
  ASSERT_EQ(status, 74) << log;
  EXPECT_NE(log.find("cannot write 'q.h5'"), std::string::npos) << log;
  EXPECT_NE(log.find("-restart q.chk.h5"), std::string::npos) << log;
  const double strain = expect_consistent_after_output_fault(dir, "q");
  const Result r = run("run " + kDiskArgs + " -restart q.chk.h5");
  ASSERT_EQ(r.status, 0) << r.output;
  expect_identical(disk_reference(), read_run(dir + "/q.h5"));
  std::printf("[measured] file-size limit %ld bytes: stopped with 74, restart from strain %.4f%s\n",
              static_cast<long>(limit), strain, r.output.find("rebuilt") != std::string::npos ? " (run file rebuilt)" : "");
}

// Mounts a tmpfs of `bytes` at `where` in a mount namespace of this test process (made once,
// private, so that nothing outside sees it). "" on success, otherwise why not.
std::string mount_tmpfs(const std::string& where, std::size_t bytes) {
  static const std::string unshared = [] {
    if (unshare(CLONE_NEWNS) != 0) return std::string("unshare(CLONE_NEWNS): ") + std::strerror(errno);
    if (mount(nullptr, "/", nullptr, MS_REC | MS_PRIVATE, nullptr) != 0)
      return std::string("making / private: ") + std::strerror(errno);
    return std::string();
  }();
  if (!unshared.empty()) return unshared;
  const std::string size = "size=" + std::to_string(bytes);
  if (mount("tmpfs", where.c_str(), "tmpfs", 0, size.c_str()) != 0) return std::string("mount: ") + std::strerror(errno);
  return "";
}

// 3c. A really full file system: the run writes on a tmpfs of 4 MiB that is filled up (a file
// written until ENOSPC) after the first checkpoint. Status 74 naming the OS's reason, the
// previous checkpoint intact; once the filler is removed, the restart continues to the
// uninterrupted result. Needs CAP_SYS_ADMIN (root in CI's container); skipped elsewhere.
TEST_F(Faults, FullFileSystemStopsTheRunAndTheCheckpointContinuesIt) {
  const std::string disk = dir + "/disk";
  ASSERT_EQ(mkdir(disk.c_str(), 0755), 0);
  if (const std::string why = mount_tmpfs(disk, 4 << 20); !why.empty()) GTEST_SKIP() << "cannot mount a tmpfs: " << why;
  std::size_t filled = 0;
  const int status = fault_after_first_checkpoint(disk, "d", [&](pid_t) {
    std::FILE* f = std::fopen((disk + "/filler").c_str(), "wb");
    ASSERT_NE(f, nullptr);
    static const char block[4096] = {};
    while (std::fwrite(block, 1, sizeof block, f) == sizeof block) filled += sizeof block;
    std::fclose(f);
  });
  const std::string log = slurp(disk + "/d.log");
  ASSERT_EQ(status, 74) << log;
  EXPECT_NE(log.find("No space left on device"), std::string::npos) << "the OS's reason is named: " << log;
  EXPECT_NE(log.find("-restart d.chk.h5"), std::string::npos) << log;
  const double strain = expect_consistent_after_output_fault(disk, "d");
  ASSERT_EQ(std::remove((disk + "/filler").c_str()), 0);
  const Result r = thicken_test::run_thicken(disk, thicken_exe(), "run " + kDiskArgs + " -restart d.chk.h5",
                                             disk + "/restart.log");
  ASSERT_EQ(r.status, 0) << r.output;
  expect_identical(disk_reference(), read_run(disk + "/d.h5"));
  EXPECT_EQ(umount2(disk.c_str(), MNT_DETACH), 0) << std::strerror(errno);
  std::printf("[measured] tmpfs filled with %zu bytes after the first checkpoint: stopped with 74 (%s), restart "
              "from strain %.4f%s\n", filled,
              log.find("the checkpoint") != std::string::npos ? "a checkpoint write" : "a run-file write", strain,
              r.output.find("rebuilt") != std::string::npos ? ", run file rebuilt" : "");
}

// 3d. A checkpoint that cannot be written while the run file can (the ENOSPC library fails
// only <output>.chk.h5.tmp, from the second checkpoint on): status 74, the message names the
// temporary file and the reason, nothing partial is left, the previous checkpoint is byte for
// byte as it was, the run file holds the uninterrupted run's rows up to the failed checkpoint,
// and the restart continues to the uninterrupted result.
TEST_F(Faults, CheckpointThatCannotBeWrittenStopsTheRunAndThePreviousContinuesIt) {
  std::string first;
  const int status = fault_after_first_checkpoint(dir, "c", [&](pid_t) {
    first = slurp(dir + "/c.chk.h5");
    std::ofstream(dir + "/armed").put('1');
  }, enospc_settings("*/c.chk.h5.tmp", dir + "/armed"));
  const std::string log = slurp(dir + "/c.log");
  ASSERT_EQ(status, 74) << log;
  EXPECT_NE(log.find("cannot write the checkpoint 'c.chk.h5.tmp'"), std::string::npos) << log;
  EXPECT_NE(log.find("No space left on device"), std::string::npos) << log;
  EXPECT_NE(log.find("continue with -restart c.chk.h5"), std::string::npos) << log;
  EXPECT_EQ(slurp(dir + "/c.chk.h5"), first) << "the previous checkpoint is kept as it was";
  const double strain = expect_consistent_after_output_fault(dir, "c");
  const std::size_t rows = read_run(dir + "/c.h5").series.at("step").size();
  EXPECT_GT(rows, static_cast<std::size_t>(thicken::read_checkpoint_file(dir + "/c.chk.h5").run.timeseries_rows))
      << "the run file was flushed before the failed checkpoint";
  const Result r = run("run " + kDiskArgs + " -restart c.chk.h5");
  ASSERT_EQ(r.status, 0) << r.output;
  expect_identical(disk_reference(), read_run(dir + "/c.h5"));
  std::printf("[measured] checkpoint write failed (ENOSPC) after %zu rows: stopped with 74, restart from strain %.4f\n",
              rows, strain);
}

// 3e. The output fault on two ranks, the ENOSPC library failing writes to the run file once
// the first checkpoint exists: on every rank (rank 0's own writes fail first, or the collective
// snapshots), and on rank 1 alone (only the collective snapshots, which rank 1 leaves in the
// middle). Every rank stops, mpiexec's status is 74, nothing hangs (a timeout would give 124;
// before, rank 1's failure left rank 0 in an HDF5 collective and rank 1 in another one), the
// lock is removed, and the restart on two ranks continues to the uninterrupted two-rank run
// bit for bit (deterministic solver).
TEST_F(Faults, OutputFaultOnTwoRanksStopsEveryRankWith74) {
  if (std::system("command -v mpiexec > /dev/null 2>&1") != 0) GTEST_SKIP() << "no mpiexec on PATH";
  const std::string args = "run -N 200 -phi 0.72 -stress 10 -mu_r 0.3 -progress_every 0.5 -strain 0.012 "
                           "-checkpoint_every_strain 0.002 -snapshot_every 0.002 "
                           "-pc_type bjacobi -sub_pc_type cholesky -mat_type aij";
  const std::string mpiexec = "timeout -k 10 120 mpiexec --oversubscribe --allow-run-as-root -n 2";
  ASSERT_EQ(thicken_test::run_thicken(dir, thicken_exe(), args + " -output u", dir + "/u.log", mpiexec).status, 0)
      << slurp(dir + "/u.log");
  const RunData reference = read_run(dir + "/u.h5");
  for (const std::string rank : {"", "1"}) {
    SCOPED_TRACE(rank.empty() ? "ENOSPC on every rank" : "ENOSPC on rank 1 only");
    const std::string name = "m" + rank, armed = dir + "/armed" + rank;
    // Armed by rank 0 itself once its first checkpoint is in place.
    std::vector<std::string> settings = enospc_settings("*/" + name + ".h5", armed, rank);
    settings.push_back("THICKEN_ARM_AFTER_RENAME='*/" + name + ".chk.h5'");
    const int status = thicken_test::run_thicken(dir, thicken_exe(), args + " -output " + name, dir + "/" + name + ".log",
                                                 mpiexec + shim_environment(settings, "-x ")).status;
    const std::string log = slurp(dir + "/" + name + ".log");
    ASSERT_EQ(status, 74) << log;
    EXPECT_NE(log.find("cannot write '" + name + ".h5'"), std::string::npos) << log;
    EXPECT_NE(log.find("continue with -restart " + name + ".chk.h5"), std::string::npos) << log;
    EXPECT_FALSE(exists(dir + "/" + name + ".lock")) << "the lock is removed";
    const thicken::CheckpointRead c = thicken::read_checkpoint(dir + "/" + name + ".chk.h5");
    EXPECT_TRUE(c.warning.empty()) << c.warning;
    const Result r = thicken_test::run_thicken(dir, thicken_exe(), args + " -restart " + name + ".chk.h5",
                                               dir + "/r.log", mpiexec);
    ASSERT_EQ(r.status, 0) << r.output;
    expect_identical(reference, read_run(dir + "/" + name + ".h5"));
    std::printf("[measured] 2 ranks, %s: output fault after strain %.4f, mpiexec status 74, 2-rank restart bit for "
                "bit%s\n", rank.empty() ? "every rank" : "rank 1 only", c.checkpoint.box.strain,
                r.output.find("rebuilt") != std::string::npos ? " (run file rebuilt)" : "");
  }
}

}  // namespace
