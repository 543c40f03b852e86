// End-to-end tests of the `thicken` executable: option errors, refusal to overwrite, the
// pack → run chain and the layout of the run file, and validation of text configurations.
// The binary is found next to the tests directory: <build>/tests/test_cli → <build>/thicken.
// Every test works in a fresh temporary directory.
#include "solver/thicken_pc.hpp"
#include <gtest/gtest.h>
#include <hdf5.h>

#include "cli_support.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>
#include <ctime>
#include <sys/wait.h>
#include <unistd.h>
#include <utime.h>

namespace {

using thicken_test::drop_mpi_environment;
using thicken_test::exists;
using thicken_test::h5_has;
using thicken_test::h5_read;
using thicken_test::Result;
using thicken_test::slurp;
using thicken_test::thicken_exe;

class Cli : public ::testing::Test {
 protected:
  std::string dir, exe;
  void SetUp() override {
    exe = thicken_exe();
    ASSERT_TRUE(exists(exe)) << "thicken binary not found at " << exe;
    char tmpl[] = "/tmp/thicken_cli_XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    dir = tmpl;
    drop_mpi_environment();
  }
  void TearDown() override {
    if (!HasFailure() && !dir.empty()) {
      if (std::system(("rm -rf '" + dir + "'").c_str()) != 0) std::printf("[cli] could not remove %s\n", dir.c_str());
    }
    else if (!dir.empty()) std::printf("[cli] kept %s for inspection\n", dir.c_str());
  }
  Result run(const std::string& args) { return thicken_test::run_thicken(dir, exe, args, dir + "/last_output.txt"); }
  void write(const std::string& name, const std::string& text) {
    std::ofstream(dir + "/" + name) << text;
  }
  std::vector<std::string> h5_files() {
    std::vector<std::string> out;
    const std::string list = dir + "/h5_list.txt";
    // ls fails (status 2) when there is no .h5 file: that is the empty answer.
    if (std::system(("cd '" + dir + "' && ls *.h5 > '" + list + "' 2>/dev/null").c_str()) != 0) return out;
    std::istringstream in(slurp(list));
    for (std::string line; std::getline(in, line);)
      if (!line.empty()) out.push_back(line);
    return out;
  }
};

// The number printed right after `label` in `text`; NaN (which fails any comparison) where the
// label is missing.
double number_after(const std::string& text, const std::string& label) {
  const std::size_t at = text.find(label);
  double value = std::nan("");
  if (at != std::string::npos) std::istringstream(text.substr(at + label.size())) >> value;
  return value;
}

}  // namespace

TEST_F(Cli, UnknownOptionIsNamed) {
  const Result r = run("-nosuchoption 1 info");
  EXPECT_NE(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("-nosuchoption"), std::string::npos) << r.output;
}

TEST_F(Cli, InfoNamesTheBuild) {
  const Result r = run("info");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find(std::string("(") + THICKEN_BUILD + " build)"), std::string::npos) << r.output;
}

// A binary built with -march=native run on a CPU without one of its instruction sets stops at
// start-up with a message naming it (exit 1) instead of dying of SIGILL. The CPU's lack is
// pretended (THICKEN_TEST_CPU_LACKS), for the first set the build uses.
TEST_F(Cli, ABinaryBuiltForAnotherCpuStopsWithAClearMessage) {
  const Result info = run("info");
  ASSERT_EQ(info.status, 0) << info.output;
  const std::string key = "Instruction sets: ";
  const std::size_t at = info.output.find(key);
  ASSERT_NE(at, std::string::npos) << info.output;
  std::istringstream sets(info.output.substr(at + key.size()));
  std::string first;
  sets >> first;
  if (first == "generic") GTEST_SKIP() << "a build for generic x86-64 has nothing to check";
  const Result r = thicken_test::run_thicken(dir, exe, "run -N 20 -strain 0.01 -output X", dir + "/cpu.txt",
                                             "env THICKEN_TEST_CPU_LACKS=" + first);
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("built for a CPU with " + first + ","), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("-DTHICKEN_NATIVE=OFF"), std::string::npos) << r.output;
  EXPECT_TRUE(h5_files().empty()) << "nothing is written";
  // The real CPU has what the build uses (the suite runs where it was built).
  EXPECT_EQ(run("info").status, 0);
}

// Benchmark results name what produced them: the solver (with its supernodes, if any) and
// how the binary was built.
TEST_F(Cli, BenchReportsTheSolverTheBuildAndItsBenchLine) {
  const Result r = run("bench -N 30 -bench_steps 2 -bench_warmup_strain 0");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find(std::string("  solver             cg + ") + thicken::kBlockCholeskyName + ", adaptive lag"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find(std::string("  build              ") + THICKEN_BUILD + " ("), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("BENCH N=30 ranks=1 ms_per_step="), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("  supernodes "), std::string::npos) << r.output;  // too small for them
  // The adaptive lag's price of a factorisation: the floor at this size; no lag under preonly.
  EXPECT_NE(r.output.find("  lag                adaptive, a factorisation priced at 14.0 CG iterations"), std::string::npos)
      << r.output;
  EXPECT_EQ(run("bench -N 30 -bench_steps 1 -bench_warmup_strain 0 -ksp_type preonly").output.find("  lag "),
            std::string::npos);
  // The iterations per solve are the mean of V^E's and V^P's (two solves per step under stress control).
  const std::size_t its_at = r.output.find("  KSP its per solve ");
  ASSERT_NE(its_at, std::string::npos) << r.output;
  double its = 0, its_E = 0, its_P = 0;
  ASSERT_EQ(std::sscanf(r.output.c_str() + its_at, " KSP its per solve %lf (V^E %lf, V^P %lf)", &its, &its_E, &its_P), 3)
      << r.output.substr(its_at, 80);
  EXPECT_GE(its_E, 1);
  EXPECT_GE(its_P, 1);
  EXPECT_NEAR(its, 0.5 * (its_E + its_P), 0.01) << r.output.substr(its_at, 80);
  // With supernodes from a top separator of one row, bench says how many rows they hold.
  const Result s = run("bench -N 3000 -bench_steps 1 -bench_warmup_strain 0 -pc_thicken_supernode_rows 1");
  ASSERT_EQ(s.status, 0) << s.output;
  const double rows = number_after(s.output, "  supernodes ");
  EXPECT_GT(rows, 32) << s.output;  // at least one chain of 32
  EXPECT_LT(rows, 3000) << s.output;
  EXPECT_NE(s.output.find("block rows of the factor in dense panels (-pc_thicken_supernode_rows 1)"), std::string::npos)
      << s.output;
}

// bench -log_view covers the timed steps only, not the warm-up: with a factorisation at every
// assembly (-thicken_pc_lag 1), 3 timed steps make 6 (more if a predictor is redone at half the step),
// where the warm-up to strain 0.01 makes over a hundred.
TEST_F(Cli, BenchLogViewCountsTheTimedStepsOnly) {
  const Result r = run("bench -N 30 -bench_steps 3 -bench_warmup_strain 0.01 -thicken_pc_lag 1 -log_view");
  ASSERT_EQ(r.status, 0) << r.output;
  const double factorisations = number_after(r.output, "\nBlockCholFactor ");
  EXPECT_GE(factorisations, 6) << r.output;
  EXPECT_LE(factorisations, 12) << r.output;
}

// The factorisation is PETSc's registered PC type "thicken": -ksp_view describes it (kernel,
// ordering, size of L, supernodes, precision of the passes, factorisations and lag), -pc_type
// thicken names it, -help_petsc lists its options, and the PETSc preconditioners stay available.
TEST_F(Cli, KspViewDescribesTheThickenFactorisation) {
  const Result r = run("run -N 30 -strain 0.0006 -output v -ksp_view");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const std::string& text :
       {std::string("type: thicken"), std::string("factorisation: ") + thicken::kBlockCholeskyName,
        std::string("ordering: METIS nested dissection"), std::string("strictly lower blocks"),
        std::string("-pc_thicken_supernode_rows 300"), std::string("lagged passes in double"),
        std::string("-pc_thicken_single_precision_blocks 70000"), std::string("factorisations: "),
        std::string("adaptive lag")})
    EXPECT_NE(r.output.find(text), std::string::npos) << text << "\n" << r.output;
  const Result lag = run("run -N 30 -strain 0.0006 -output w -ksp_view -thicken_pc_lag 2 -pc_type thicken");
  ASSERT_EQ(lag.status, 0) << lag.output;
  EXPECT_NE(lag.output.find("lag 2"), std::string::npos) << lag.output;
  EXPECT_NE(lag.output.find(std::string("factorisation: ") + thicken::kBlockCholeskyName), std::string::npos);
  const Result help = run("bench -help_petsc");
  for (const char* option :
       {"-pc_thicken_supernode_rows", "-pc_thicken_single_precision_blocks", "-pc_thicken_max_separator"})
    EXPECT_NE(help.output.find(option), std::string::npos) << option << "\n" << help.output;
  const Result cholesky = run("run -N 30 -strain 0.0006 -output c -ksp_view -pc_type cholesky");
  ASSERT_EQ(cholesky.status, 0) << cholesky.output;
  EXPECT_EQ(cholesky.output.find("type: thicken"), std::string::npos) << cholesky.output;
  EXPECT_NE(cholesky.output.find("solver: cg + cholesky (petsc, nested-dissection order)"), std::string::npos)
      << cholesky.output;
  // The thicken PC's options do not apply to another preconditioner: refused as unused, saying why.
  const Result unused = run("run -N 30 -strain 0.0006 -output u -pc_type cholesky -pc_thicken_supernode_rows 5");
  EXPECT_EQ(unused.status, 1) << unused.output;
  EXPECT_NE(unused.output.find("-pc_thicken_supernode_rows (an option of the thicken preconditioner, which the "
                               "other options replace)"),
            std::string::npos)
      << unused.output;
}

// The solver's options left PETSc's -pc_ namespace: an old name, on the command line or in an
// options file, fails with one line naming the new one.
TEST_F(Cli, AnOldSolverOptionNameFailsNamingTheNewOne) {
  const std::pair<const char*, const char*> renamed[] = {
      {"pc_lag", "thicken_pc_lag"},
      {"pc_lag_factor_cost", "thicken_pc_lag_factor_cost"},
      {"pc_supernode_rows", "pc_thicken_supernode_rows"},
      {"pc_single_precision_blocks", "pc_thicken_single_precision_blocks"},
      {"pc_subdomain_max_separator", "pc_thicken_max_separator"}};
  for (const auto& [old_name, new_name] : renamed) {
    const Result r = run(std::string("run -N 30 -strain 0.001 -output o -") + old_name + " 2");
    EXPECT_EQ(r.status, 1) << r.output;
    const std::string line = std::string("thicken: error: option -") + old_name + " was renamed -" + new_name + "\n";
    EXPECT_NE(r.output.find(line), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("PETSC ERROR"), std::string::npos) << r.output;
    EXPECT_TRUE(h5_files().empty()) << "nothing is written";
  }
  write("old.yaml", "pc_lag: 3\n");
  const Result file = run("run -N 30 -strain 0.001 -output o -options_file_yaml old.yaml");
  EXPECT_EQ(file.status, 1) << file.output;
  EXPECT_NE(file.output.find("option -pc_lag was renamed -thicken_pc_lag (old.yaml"), std::string::npos) << file.output;
  // bench reads the same table.
  const Result bench = run("bench -N 30 -bench_steps 1 -bench_warmup_strain 0 -pc_supernode_rows 1");
  EXPECT_EQ(bench.status, 1) << bench.output;
  EXPECT_NE(bench.output.find("option -pc_supernode_rows was renamed -pc_thicken_supernode_rows"), std::string::npos)
      << bench.output;
}

TEST_F(Cli, OutOfRangePhiIsNamedWithItsRangeAndWritesNothing) {
  const Result r = run("run -phi 0.9");
  EXPECT_NE(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("-phi"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("0.84"), std::string::npos) << "the allowed range is stated: " << r.output;
  EXPECT_TRUE(h5_files().empty()) << "a rejected run must not create a run file";
}

TEST_F(Cli, PackThenRunWritesTheDocumentedLayout) {
  Result r = run("pack -N 50 -phi 0.8 -output X");
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_TRUE(exists(dir + "/X.h5")) << r.output;
  r = run("run -init X.h5 -strain 0.01 -output Y");
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_TRUE(exists(dir + "/Y.h5")) << r.output;

  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen((dir + "/Y.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  for (const char* c : {"step", "time", "strain", "dt", "shear_rate", "stress_xy", "eta_r", "contacts",
                        "z_net", "overlap_max", "ksp_iterations"})
    EXPECT_TRUE(h5_has(f, std::string("/timeseries/") + c)) << c;
  for (const char* c : {"id", "position", "radius", "orientation", "velocity", "omega", "contacts/i"})
    EXPECT_TRUE(h5_has(f, std::string("/snapshots/0/") + c)) << c;
  EXPECT_EQ(thicken_test::h5_text(f, "/parameters", "code_build"), THICKEN_BUILD) << "how the binary was compiled";
  const std::vector<double> strain = h5_read(f, "/timeseries/strain");
  const std::vector<double> stress = h5_read(f, "/timeseries/stress_xy");
  const std::vector<double> rate = h5_read(f, "/timeseries/shear_rate");
  const std::vector<double> eta = h5_read(f, "/timeseries/eta_r");
  const std::vector<double> radius = h5_read(f, "/snapshots/0/radius");
  const std::vector<double> dt = h5_read(f, "/timeseries/dt");
  double last_snapshot_strain = NAN;
  const hid_t a = H5Aopen_by_name(f, "/snapshots/1", "strain", H5P_DEFAULT, H5P_DEFAULT);
  if (a >= 0) H5Aread(a, H5T_NATIVE_DOUBLE, &last_snapshot_strain), H5Aclose(a);
  EXPECT_EQ(last_snapshot_strain, 0.01) << "the final snapshot is the final state";
  H5Fclose(f);
  ASSERT_FALSE(strain.empty());
  EXPECT_EQ(radius.size(), 50u);
  EXPECT_EQ(stress.size(), strain.size());
  // The last step is shortened to end on the target strain exactly, and the final state is
  // the last row (dt 0: no step starts from it) and the last snapshot.
  EXPECT_EQ(strain.back(), 0.01);
  EXPECT_LT(strain[strain.size() - 2], 0.01);
  ASSERT_EQ(dt.size(), strain.size());
  EXPECT_EQ(dt.back(), 0.0);
  for (std::size_t k = 0; k < stress.size(); ++k) {
    // Default stress control at σ̃ = 10: the total stress equals it to solver precision.
    EXPECT_NEAR(stress[k], 10.0, 1e-8) << "row " << k;
    // η_r = σ_xy/(η0 ℓ_z γ̇) = σ̃/γ̇̃ in σ0 = η0 ℓ_z/t0.
    EXPECT_NEAR(eta[k], stress[k] / rate[k], 1e-9 * std::abs(eta[k])) << "row " << k;
  }
  std::printf("[measured] pack+run N=50 phi=0.8: %zu rows, final strain %.5f, eta_r %.4g\n", strain.size(),
              strain.back(), eta.back());
}

// -stress is σ̃ in σ0 = F0/(6π a_s); -stress_unit F0/a_s reads it as σ a_s/F0 (σ̃ = 6π × it).
// The run file stores σ̃ and its unit, and its time series holds the imposed stress in σ0.
TEST_F(Cli, StressUnitIsStoredAndTheF0UnitIsConverted) {
  ASSERT_EQ(run("pack -N 40 -phi 0.5 -output P").status, 0);
  Result r = run("run -init P.h5 -strain 0.002 -stress 1 -output S");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("stress = 1 sigma0 (sigma0 = F0/(6 pi a_s))"), std::string::npos) << r.output;
  r = run("run -init P.h5 -strain 0.002 -stress_unit F0/a_s -stress 1 -output F");
  ASSERT_EQ(r.status, 0) << r.output;
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  for (const auto& [name, stress] : {std::pair{"S", 1.0}, std::pair{"F", 6 * M_PI}}) {
    const hid_t f = H5Fopen((dir + "/" + name + ".h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    ASSERT_GE(f, 0) << name;
    double stored = NAN, sigma0 = NAN;
    for (auto [attr, v] : {std::pair{"stress", &stored}, std::pair{"sigma0", &sigma0}}) {
      const hid_t a = H5Aopen_by_name(f, "/parameters", attr, H5P_DEFAULT, H5P_DEFAULT);
      ASSERT_GE(a, 0) << attr;
      H5Aread(a, H5T_NATIVE_DOUBLE, v);
      H5Aclose(a);
    }
    EXPECT_NEAR(stored, stress, 1e-12 * stress) << name;
    EXPECT_NEAR(sigma0, 1 / (6 * M_PI), 1e-15);  // in F0/a_s
    EXPECT_EQ(thicken_test::h5_text(f, "/parameters", "stress_unit"), "sigma0 = F0/(6 pi a_s)");
    // Every dataset names its unit.
    for (const auto& [dataset, unit] : {std::pair{"/timeseries/stress_xy", "sigma0"}, std::pair{"/timeseries/time", "t0"},
                                         std::pair{"/snapshots/0/position", "a_s"}, std::pair{"/snapshots/0/velocity", "a_s/t0"},
                                         std::pair{"/snapshots/0/contacts/fn", "F0"}})
      EXPECT_EQ(thicken_test::h5_text(f, dataset, "units"), unit) << dataset;
    // Counts are integers in the file, the rest reals.
    for (const auto& [dataset, integer] : {std::pair{"/timeseries/step", true}, std::pair{"/timeseries/contacts", true},
                                            std::pair{"/timeseries/dt_rule", true}, std::pair{"/timeseries/strain", false}}) {
      const hid_t d = H5Dopen2(f, dataset, H5P_DEFAULT);
      const hid_t t = H5Dget_type(d);
      EXPECT_EQ(H5Tget_class(t), integer ? H5T_INTEGER : H5T_FLOAT) << dataset;
      H5Tclose(t);
      H5Dclose(d);
    }
    for (double v : h5_read(f, "/timeseries/stress_xy")) EXPECT_NEAR(v, stress, 1e-8 * stress) << name;
    H5Fclose(f);
  }
  r = run("run -init P.h5 -strain 0.002 -stress_unit kPa -output K");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("-stress_unit"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("F0/a_s"), std::string::npos) << r.output;
  EXPECT_FALSE(exists(dir + "/K.h5"));
}

TEST_F(Cli, RunRefusesToOverwriteWithoutForce) {
  Result r = run("pack -N 50 -phi 0.7 -output X");
  ASSERT_EQ(r.status, 0) << r.output;
  write("Y.h5", "precious");
  r = run("run -init X.h5 -strain 0.002 -output Y");
  EXPECT_NE(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("Y.h5"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("-force"), std::string::npos) << "the message says how to override: " << r.output;
  EXPECT_EQ(slurp(dir + "/Y.h5"), "precious") << "the existing file must be untouched";
  r = run("run -init X.h5 -strain 0.002 -output Y -force");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(slurp(dir + "/Y.h5"), "precious");
  // pack refuses too.
  r = run("pack -N 50 -phi 0.7 -output X");
  EXPECT_NE(r.status, 0) << r.output;
}

namespace {
std::string host_name() {
  char buf[256] = {0};
  gethostname(buf, sizeof buf - 1);
  return buf;
}
}  // namespace

TEST_F(Cli, SecondRunOnTheSameOutputIsRefusedAndStaleLocksAreTakenOver) {
  // A live holder (this test process) on this host: refused, naming the holder, nothing written.
  write("Z.lock", host_name() + " " + std::to_string(getpid()) + "\n");
  Result r = run("run -N 40 -phi 0.7 -strain 0.002 -output Z");
  EXPECT_NE(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("in use by process " + std::to_string(getpid())), std::string::npos) << r.output;
  EXPECT_FALSE(exists(dir + "/Z.h5"));
  EXPECT_TRUE(exists(dir + "/Z.lock")) << "another run's lock must stay";
  // A holder that no longer exists (a child that has exited): the lock is taken over, and
  // removed when the run ends.
  const pid_t child = fork();
  if (child == 0) _exit(0);
  waitpid(child, nullptr, 0);
  write("Z.lock", host_name() + " " + std::to_string(child) + "\n");
  r = run("run -N 40 -phi 0.7 -strain 0.002 -output Z");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(exists(dir + "/Z.h5"));
  EXPECT_FALSE(exists(dir + "/Z.lock"));
  // A lock from another host that nobody has touched for longer than the stale time.
  write("W.lock", "some-other-node 12345\n");
  const std::string lock = dir + "/W.lock";
  struct utimbuf old_time{std::time(nullptr) - 3600, std::time(nullptr) - 3600};
  ASSERT_EQ(utime(lock.c_str(), &old_time), 0);
  r = run("run -N 40 -phi 0.7 -strain 0.002 -output W");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_FALSE(exists(lock));
  // ... but a fresh one from another host is respected.
  write("V.lock", "some-other-node 12345\n");
  r = run("run -N 40 -phi 0.7 -strain 0.002 -output V");
  EXPECT_NE(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("some-other-node"), std::string::npos) << r.output;
}

TEST_F(Cli, TextConfigurationAcceptedWhenValid) {
  write("ok.txt", "# box\n10 10\n2 2 1   # small\n6 6 1.4\n");
  const Result r = run("run -init ok.txt -strain 0.002 -output ok");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(exists(dir + "/ok.h5"));
}

namespace {
struct BadFile {
  const char* name;
  const char* text;
  int line;  // the line the message must name
};
}  // namespace

TEST_F(Cli, TextConfigurationErrorsNameTheLine) {
  const BadFile cases[] = {
      {"nan.txt", "10 10\n2 2 1\n6 nan 1\n", 3},
      {"columns.txt", "10 10\n2 2 1\n6 6\n", 3},
      {"columns4.txt", "10 10\n2 2 1 0\n", 2},
      {"radius0.txt", "10 10\n2 2 1\n6 6 0\n", 3},
      {"radiusneg.txt", "# comment\n10 10\n2 2 -1\n6 6 1\n", 3},
      {"outside.txt", "10 10\n2 2 1\n10.5 6 1\n", 3},
      {"outside_neg.txt", "10 10\n2 2 1\n6 -0.1 1\n", 3},
      {"word.txt", "10 10\n2 2 1\n6 six 1\n", 3},
  };
  for (const BadFile& c : cases) {
    write(c.name, c.text);
    const std::string out = std::string(c.name) + "_run";
    const Result r = run(std::string("run -init ") + c.name + " -strain 0.001 -output " + out);
    EXPECT_NE(r.status, 0) << c.name << ": " << r.output;
    const std::string where = std::string(c.name) + ":" + std::to_string(c.line);
    EXPECT_NE(r.output.find(where), std::string::npos)
        << c.name << ": the message should name '" << where << "': " << r.output;
    EXPECT_FALSE(exists(dir + "/" + out + ".h5")) << c.name;
  }
}

// Overlaps are rejected (also through the periodic boundary) naming both particles.
// KNOWN FAILURE of the line-number part (src/io/runfile.cpp, read_configuration): the
// overlap message names 0-based particle indices ("particles 1 and 2 overlap"), not the
// file line, although include/io/thicken/runfile.hpp promises "naming the file and line for
// ... overlaps".
TEST_F(Cli, TextConfigurationOverlapIsRejected) {
  const BadFile cases[] = {
      // Particles on lines 3 and 4 overlap (gap −0.5).
      {"overlap.txt", "10 10\n8 8 1\n2 2 1\n3.5 2 1\n", 4},
      // Lines 2 and 3 overlap through the periodic x boundary (distance 0.7 < 2).
      {"overlap_image.txt", "10 10\n0.5 5 1\n9.8 5 1\n", 3},
  };
  for (const BadFile& c : cases) {
    write(c.name, c.text);
    const std::string out = std::string(c.name) + "_run";
    const Result r = run(std::string("run -init ") + c.name + " -strain 0.001 -output " + out);
    EXPECT_NE(r.status, 0) << c.name << ": " << r.output;
    EXPECT_NE(r.output.find("overlap"), std::string::npos) << c.name << ": " << r.output;
    EXPECT_FALSE(exists(dir + "/" + out + ".h5")) << c.name;
    const std::string where = std::string(c.name) + ":" + std::to_string(c.line);
    EXPECT_NE(r.output.find(where), std::string::npos)
        << c.name << ": the message should name '" << where << "': " << r.output;
  }
}
