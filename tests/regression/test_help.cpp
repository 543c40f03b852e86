// The first contact with the executable: the help (thicken's options grouped and sorted, with
// default, unit and range, and no PETSc banner), the version, suggestions for a misspelt
// command or option, one-line option errors, the output name, and SIGINT.
#include <gtest/gtest.h>
#include <hdf5.h>

#include "cli_support.hpp"
#include "thicken/help.hpp"
#include "thicken/parameter_table.hpp"

#include <set>

#include <csignal>
#include <string>
#include <vector>

namespace {

using thicken_test::exists;
using thicken_test::Result;
using thicken_test::slurp;

class Help : public ::testing::Test {
 protected:
  std::string dir, exe;
  void SetUp() override {
    exe = thicken_test::thicken_exe();
    ASSERT_TRUE(exists(exe)) << exe;
    dir = thicken_test::make_temp_dir("thicken_help");
    ASSERT_FALSE(dir.empty());
    thicken_test::drop_mpi_environment();
  }
  void TearDown() override { thicken_test::remove_temp_dir(dir, HasFailure(), "help"); }
  Result run(const std::string& args) { return thicken_test::run_thicken(dir, exe, args, dir + "/out.txt"); }
  void write(const std::string& name, const std::string& text) { std::ofstream(dir + "/" + name) << text; }
};

// The option names of a help text, group by group ("system:" ... "MPI:").
std::vector<std::pair<std::string, std::vector<std::string>>> groups_of(const std::string& help) {
  std::vector<std::pair<std::string, std::vector<std::string>>> out;
  std::istringstream in(help);
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line.back() == ':' && line.find(' ') == std::string::npos) out.push_back({line, {}});
    else if (line.rfind("  -", 0) == 0 && !out.empty())
      out.back().second.push_back(line.substr(3, line.find_first_of(" ", 3) - 3));
  }
  return out;
}

// Exactly one line that names the option and the value, without PETSc's error dump.
void expect_one_line_error(const Result& r, const std::string& option, const std::string& value) {
  EXPECT_NE(r.status, 0) << r.output;
  EXPECT_EQ(r.output.find("PETSC ERROR"), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_NE(r.output.find(option), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(value), std::string::npos) << r.output;
}

}  // namespace

TEST_F(Help, EveryFormPrintsTheGroupedSortedOptionsWithoutPetsc) {
  const Result ref = run("help run");
  ASSERT_EQ(ref.status, 0) << ref.output;
  for (const char* form : {"run -help", "run --help", "run -h"}) {
    const Result r = run(form);
    EXPECT_EQ(r.status, 0) << form;
    EXPECT_EQ(r.output, ref.output) << form;
  }
  EXPECT_EQ(ref.output.find("PETSc Option"), std::string::npos) << "no PETSc option list";
  EXPECT_EQ(ref.output.find("-----"), std::string::npos) << "no PETSc banner";
  const auto groups = groups_of(ref.output);
  std::vector<std::string> names;
  for (const auto& [g, options] : groups) {
    names.push_back(g);
    EXPECT_TRUE(std::is_sorted(options.begin(), options.end())) << g;
  }
  EXPECT_EQ(names, (std::vector<std::string>{"system:", "physics:", "control:", "numerics:", "output:", "MPI:"}));
  for (const char* o :
       {"-phi <0.76>", "-stress <10> sigma0", "-h_r <0.005> a_s", "0 < phi < 0.84", "2 <= N <= 100000000",
        "-pc_thicken_supernode_rows <300>", "-pc_thicken_single_precision_blocks", "-thicken_pc_lag <0>",
        "-thicken_pc_lag_factor_cost", "-partition <auto>  [auto | slabs | metis"})
    EXPECT_NE(ref.output.find(o), std::string::npos) << o;
  const Result petsc = run("run -help_petsc -N 20 -phi 0.5");
  EXPECT_NE(petsc.output.find("-ksp_type"), std::string::npos) << "PETSc's own options under -help_petsc";
}

TEST_F(Help, VersionNamesTheBuildAndLibraries) {
  for (const char* form : {"--version", "-version", "version"}) {
    const Result r = run(form);
    EXPECT_EQ(r.status, 0) << form << r.output;
    for (const char* part : {"thicken ", "build", "PETSc: ", "HDF5: ", "MPI"})
      EXPECT_NE(r.output.find(part), std::string::npos) << form << ": " << part << "\n" << r.output;
  }
}

TEST_F(Help, MisspeltCommandsAndOptionsGetTheNearestName) {
  Result r = run("runn -N 10");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("unknown command 'runn'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("did you mean 'run'"), std::string::npos) << r.output;
  r = run("run -phii 0.5");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("-phii (did you mean -phi?)"), std::string::npos) << r.output;
  r = run("run -ksp_rtoll 1e-8 -N 20 -phi 0.5 -strain 0.001");
  EXPECT_NE(r.output.find("did you mean -ksp_rtol?"), std::string::npos) << r.output;
}

TEST_F(Help, BadValuesAreOneLineNamingOptionValueTypeAndRange) {
  expect_one_line_error(run("run -strain abc"), "-strain", "'abc'");
  expect_one_line_error(run("run -N 64.5"), "-N", "an integer");
  expect_one_line_error(run("run -N 1e12"), "2 <= N <= 100000000", "'1e12'");
  expect_one_line_error(run("run -options_file_yaml missing.yaml"), "missing.yaml", "cannot be read");
  const Result r = run("run -phi 1e-9");
  expect_one_line_error(r, "phi = 1e-09", "box");
  EXPECT_EQ(r.output.find("bad_alloc"), std::string::npos) << r.output;
  write("o.yaml", "phi: 0.7\nbogus_key: 3\n");
  expect_one_line_error(run("run -options_file_yaml o.yaml"), "bogus_key", "o.yaml:2");
  write("n.yaml", "# a comment\nN: 12.5\n");
  expect_one_line_error(run("run -options_file_yaml n.yaml"), "n.yaml:2", "'12.5'");
  expect_one_line_error(run("run -output nodir/x -N 20 -phi 0.5"), "'nodir'", "does not exist");
}

TEST_F(Help, OutputNamedWithItsExtensionIsTheRunName) {
  const Result r = run("run -N 20 -phi 0.5 -strain 0.002 -output x.h5");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(exists(dir + "/x.h5"));
  EXPECT_FALSE(exists(dir + "/x.h5.h5"));
  EXPECT_NE(r.output.find("no steady state sampled"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("-steady_from 2"), std::string::npos) << r.output;
}

// <name>.log beside the run file holds what the run printed, and the error that ended it.
TEST_F(Help, TheRunLogHoldsTheOutputAndTheErrorThatEndedTheRun) {
  Result r = run("run -N 20 -phi 0.5 -strain 0.002 -output g");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string log = slurp(dir + "/g.log");
  EXPECT_NE(log.find("thicken run -N 20"), std::string::npos) << log;  // the command line
  EXPECT_NE(log.find("done:"), std::string::npos) << log;
  r = run("run -init nosuch.h5 -output e");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(slurp(dir + "/e.log").find("thicken: error: configuration file 'nosuch.h5' does not exist"),
            std::string::npos) << slurp(dir + "/e.log");
}

// /parameters holds integers as integers and a unit for every numeric parameter.
TEST_F(Help, ParametersCarryIntegerTypesAndUnits) {
  ASSERT_EQ(run("run -N 20 -phi 0.5 -strain 0.002 -output u").status, 0);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen((dir + "/u.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  for (const char* name : {"N", "seed", "jam_steps", "ranks"}) {
    const hid_t a = H5Aopen_by_name(f, "/parameters", name, H5P_DEFAULT, H5P_DEFAULT);
    ASSERT_GE(a, 0) << name;
    const hid_t t = H5Aget_type(a);
    EXPECT_EQ(H5Tget_class(t), H5T_INTEGER) << name;
    EXPECT_EQ(H5Tget_size(t), 8u) << name;
    H5Tclose(t);
    H5Aclose(a);
  }
  EXPECT_EQ(thicken_test::h5_text(f, "/parameters/units", "stress"), "sigma0");
  EXPECT_EQ(thicken_test::h5_text(f, "/parameters/units", "h_r"), "a_s");
  EXPECT_EQ(thicken_test::h5_text(f, "/parameters/units", "N"), "1");
  H5Fclose(f);
}

// SIGINT (Ctrl-C) finishes the step and checkpoints like SIGTERM, with status 130 and the
// restart command; a second SIGINT stops at once, leaving the last checkpoint and no lock.
TEST_F(Help, SigintCheckpointsAndASecondStopsAtOnce) {
  const std::string args = "run -N 50 -phi 0.74 -strain 0.5 -progress_every 0.01 -checkpoint_every_strain 0.005 ";
  pid_t pid = thicken_test::start_thicken(dir, exe, args + "-output c", "c.log");
  ASSERT_TRUE(thicken_test::wait_until(pid, [&] { return slurp(dir + "/c.log").find("strain  0.01") != std::string::npos; }));
  kill(pid, SIGINT);
  EXPECT_EQ(thicken_test::wait_for(pid), 130) << slurp(dir + "/c.log");
  EXPECT_NE(slurp(dir + "/c.log").find("thicken run -restart c.chk.h5"), std::string::npos) << slurp(dir + "/c.log");
  EXPECT_EQ(thicken_test::read_run(dir + "/c.h5").state, "interrupted");
  EXPECT_FALSE(exists(dir + "/c.lock"));

  pid = thicken_test::start_thicken(dir, exe, args + "-output d", "d.log");
  ASSERT_TRUE(thicken_test::wait_until(pid, [&] { return exists(dir + "/d.chk.h5") &&
                                                         slurp(dir + "/d.log").find("strain  0.02") != std::string::npos; }));
  kill(pid, SIGINT);
  usleep(200);
  kill(pid, SIGINT);
  EXPECT_EQ(thicken_test::wait_for(pid), 130) << slurp(dir + "/d.log");
  EXPECT_FALSE(exists(dir + "/d.lock")) << "no stale lock";
  const Result r = run("run -restart d.chk.h5 -strain 0.03");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(thicken_test::read_run(dir + "/d.h5").state, "completed");
}

// The table: one entry per name, each with help; every stored entry is an attribute of
// /parameters and has a unit there; the nearest-name search finds a one-letter slip.
TEST_F(Help, TheParameterTableIsConsistentWithTheRunFile) {
  std::set<std::string> names;
  for (const thicken::ParamSpec& p : thicken::parameter_table()) {
    EXPECT_TRUE(names.insert(p.name).second) << "duplicate " << p.name;
    EXPECT_GT(std::string(p.help).size(), 5u) << p.name;
  }
  EXPECT_EQ(thicken::nearest_option("stres"), "stress");
  EXPECT_EQ(thicken::nearest_option("ksp_rtoll"), "ksp_rtol");
  EXPECT_EQ(thicken::nearest_option("completely_unrelated"), "");
  EXPECT_EQ(thicken::edit_distance("kitten", "sitting"), 3u);
  ASSERT_EQ(run("run -N 20 -phi 0.5 -strain 0.002 -output t").status, 0);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen((dir + "/t.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  for (const thicken::ParamSpec& p : thicken::parameter_table()) {
    // stress_unit is not stored as an option, but /parameters names the unit of `stress` so.
    if (p.name != std::string("stress_unit")) {
      EXPECT_EQ(H5Aexists_by_name(f, "/parameters", p.name, H5P_DEFAULT) > 0, p.stored) << p.name;
    }
    if (p.stored && thicken::is_number(p)) {
      EXPECT_FALSE(thicken_test::h5_text(f, "/parameters/units", p.name).empty()) << p.name;
    }
  }
  H5Fclose(f);
}

// The first ETA waits for the pace after 200 steps; later lines give one in seconds.
TEST_F(Help, TheEtaComesFromThePaceAfterTheFirstSteps) {
  const Result r = run("run -N 20 -phi 0.5 -stress 10 -strain 0.4 -progress_every 0.1 -output eta");
  ASSERT_EQ(r.status, 0) << r.output;
  std::istringstream in(r.output);
  std::vector<std::string> progress;
  for (std::string line; std::getline(in, line);)
    if (line.rfind("  strain", 0) == 0) progress.push_back(line);
  ASSERT_GE(progress.size(), 3u) << r.output;
  EXPECT_NE(progress.front().find("ETA after 200 steps"), std::string::npos) << progress.front();
  EXPECT_NE(progress.back().find(" s"), std::string::npos) << progress.back();
  EXPECT_EQ(progress.back().find("after 200"), std::string::npos) << r.output;
}
