// Campaigns (docs/user-guide.md, "Campaigns"): parsing and expansion of campaign files
// (src/io/campaign.cpp), and `thicken campaign ... run|status|slurm` end to end on small
// campaigns in a temporary directory: all runs finish, a second `run` starts nothing, a
// stopped or extended run continues with -restart without duplicated rows, a failing run is
// reported with its exit status, and the SLURM table feeds jobscripts/sweep.slurm.
#include <gtest/gtest.h>
#include <hdf5.h>

#include "cli_support.hpp"
#include "thicken/campaign.hpp"

#include <cmath>
#include <csignal>
#include <fstream>
#include <string>
#include <vector>

namespace {

using thicken::Campaign;
using thicken::CampaignError;
using thicken::parse_campaign;
using thicken_test::exists;
using thicken_test::h5_read;
using thicken_test::Result;
using thicken_test::slurp;

std::string option(const thicken::CampaignRun& r, const std::string& name) {
  for (const auto& [k, v] : r.options)
    if (k == name) return v;
  return "<unset>";
}

const char* kGrid =
    "# a campaign\n"                                   // 1
    "surfaces:\n"                                      // 2
    "  mu_r0: {mu_r: 0}\n"                             // 3
    "  textured:\n"                                    // 4
    "    mu_r_texture: sin4\n"                         // 5
    "    friction_rule: min\n"                         // 6
    "    strain: 3\n"                                  // 7
    "phi: [0.70, 0.72, 0.77]\n"                        // 8
    "stress: [1, 10]\n"                                // 9
    "seeds: 2\n"                                       // 10
    "N: 100\n"                                         // 11
    "strain: 2\n"                                      // 12
    "mu_s: 1\n"                                        // 13
    "extra:\n"                                         // 14
    "  - {surface: mu_r0, phi: 0.76, stress: 10, N: 400}\n"
    "  - {surface: textured, phi: 0.76, stress: 10, seed: 7, name: big}\n";

TEST(CampaignFile, GridAndExtrasExpandWithDeterministicNamesAndOptions) {
  const Campaign c = parse_campaign(kGrid, "dir/grid.yaml");
  EXPECT_EQ(c.dir, "grid") << "the default directory is the file's stem";
  ASSERT_EQ(c.surfaces, (std::vector<std::string>{"mu_r0", "textured"}));
  ASSERT_EQ(c.runs.size(), 2u * 3 * 2 * 2 + 2);
  EXPECT_EQ(c.runs[0].name, "mu_r0/phi0.700_s1_seed1");
  EXPECT_EQ(c.runs[1].name, "mu_r0/phi0.700_s1_seed2");
  EXPECT_EQ(c.runs[2].name, "mu_r0/phi0.700_s10_seed1");
  EXPECT_EQ(c.runs[11].name, "mu_r0/phi0.770_s10_seed2");
  EXPECT_EQ(c.runs[12].name, "textured/phi0.700_s1_seed1");
  const auto& r0 = c.runs[0];
  EXPECT_EQ(option(r0, "mu_r"), "0");
  EXPECT_EQ(option(r0, "N"), "100");
  EXPECT_EQ(option(r0, "mu_s"), "1");
  EXPECT_EQ(option(r0, "phi"), "0.70");
  EXPECT_EQ(option(r0, "stress"), "1");
  EXPECT_EQ(option(r0, "seed"), "1");
  EXPECT_EQ(option(r0, "mu_r_texture"), "<unset>");
  EXPECT_DOUBLE_EQ(r0.strain, 2);
  const auto& t = c.runs[12];
  EXPECT_EQ(option(t, "mu_r_texture"), "sin4");
  EXPECT_EQ(option(t, "friction_rule"), "min");
  EXPECT_EQ(option(t, "strain"), "3") << "a surface's option overrides the common one";
  EXPECT_DOUBLE_EQ(t.strain, 3);
  const auto& e1 = c.runs[24];
  EXPECT_TRUE(e1.extra);
  EXPECT_EQ(e1.name, "mu_r0/phi0.760_s10_seed1_N400");
  EXPECT_EQ(option(e1, "N"), "400");
  EXPECT_EQ(c.runs[25].name, "textured/big");
  EXPECT_EQ(option(c.runs[25], "seed"), "7");
  // The arguments of `thicken run`, -output last.
  const std::vector<std::string> args = thicken::run_arguments(r0, "out/x");
  ASSERT_GE(args.size(), 3u);
  EXPECT_EQ(args[0], "run");
  EXPECT_EQ(args[args.size() - 2], "-output");
  EXPECT_EQ(args.back(), "out/x");
}

TEST(CampaignFile, SingleValuesSeedListsDirAndSolverOptions) {
  const Campaign c = parse_campaign(
      "dir: out/c1\nsurfaces: {a: {}, b: {mu_r: 0.5}}\nphi: 0.765\nstress: 0.5\nseeds: [3, 5]\n"
      "ksp_type: preonly\n", "c.yaml");
  EXPECT_EQ(c.dir, "out/c1");
  ASSERT_EQ(c.runs.size(), 4u);
  EXPECT_EQ(c.runs[0].name, "a/phi0.765_s0.5_seed3");
  EXPECT_EQ(c.runs[1].name, "a/phi0.765_s0.5_seed5");
  EXPECT_EQ(option(c.runs[0], "ksp_type"), "preonly");
  EXPECT_DOUBLE_EQ(c.runs[0].strain, 12) << "thicken run's default strain";
}

struct BadCampaign {
  const char* what;
  const char* text;
  int line;
  const char* key;  // named in the message ("" : no key)
};

TEST(CampaignFile, ErrorsNameTheFileLineAndKey) {
  const std::string ok_tail = "phi: [0.7]\nstress: [10]\n";
  const BadCampaign cases[] = {
      {"malformed YAML", "surfaces: {a: {}}\nphi: [0.7, 0.72\nstress: [1]\n", 3, ""},
      {"unknown common key", "surfaces: {a: {}}\nphi: [0.7]\nmu_rr: 0.3\nstress: [10]\n", 3, "mu_rr"},
      {"unknown key in a surface", "surfaces:\n  a: {mu_r: 0.3}\n  b:\n    textur: sin4\nphi: [0.7]\nstress: [10]\n",
       4, "textur"},
      {"non-number phi", "surfaces: {a: {}}\nphi:\n  - 0.70\n  - abc\nstress: [10]\n", 4, "phi"},
      {"phi out of range", "surfaces: {a: {}}\nphi: [0.7, 0.9]\nstress: [10]\n", 2, "phi"},
      {"non-integer N", "surfaces: {a: {}}\nN: 10.5\nphi: [0.7]\nstress: [10]\n", 2, "N"},
      {"negative mu_r", "surfaces:\n  a: {mu_r: -1}\nphi: [0.7]\nstress: [10]\n", 2, "mu_r"},
      {"no surfaces", "phi: [0.7]\nstress: [10]\n", 1, "surfaces"},
      {"output set", "surfaces: {a: {}}\noutput: x\nphi: [0.7]\nstress: [10]\n", 2, "output"},
      {"phi in a surface", "surfaces:\n  a: {phi: 0.7}\nphi: [0.7]\nstress: [10]\n", 2, "phi"},
      {"key twice", "surfaces: {a: {}}\nN: 10\nN: 20\nphi: [0.7]\nstress: [10]\n", 3, "N"},
      {"run twice", "surfaces: {a: {}}\nphi: [0.76, 0.760]\nstress: [10]\n", 2, ""},
      {"bad seed count", "surfaces: {a: {}}\nseeds: 0\nphi: [0.7]\nstress: [10]\n", 2, "seeds"},
      {"extra with an unknown surface", "surfaces: {a: {}}\nphi: [0.7]\nstress: [10]\nextra:\n  - {surface: b, phi: 0.7, stress: 1}\n",
       5, "surface"},
      {"extra without stress", "surfaces: {a: {}}\nphi: [0.7]\nstress: [10]\nextra:\n  - {surface: a, phi: 0.7}\n", 5,
       "stress"},
      {"surface name with a slash", "surfaces:\n  a/b: {}\nphi: [0.7]\nstress: [10]\n", 2, "a/b"},
      {"list for an option", "surfaces: {a: {}}\nN: [1, 2]\nphi: [0.7]\nstress: [10]\n", 2, "N"},
  };
  for (const BadCampaign& c : cases) {
    try {
      parse_campaign(c.text, "bad.yaml");
      ADD_FAILURE() << c.what << ": accepted";
    } catch (const CampaignError& e) {
      const std::string m = e.what();
      const std::string where = "bad.yaml:" + std::to_string(c.line) + ":";
      EXPECT_EQ(m.rfind(where, 0), 0u) << c.what << ": should start with '" << where << "': " << m;
      if (*c.key) {
        EXPECT_NE(m.find(std::string("'") + c.key + "'"), std::string::npos) << c.what << ": " << m;
      }
    }
  }
}

// refine: a φ step of 0.01 within 0.04 below the jamming point φ_J of each (surface, σ̃) and a
// second seed within 0.03 of it, once that group's grid runs have finished.
TEST(CampaignFile, RefinementAddsRunsNearEachJammingPointOnceItsGridHasFinished) {
  const Campaign c = parse_campaign(
      "surfaces: {a: {mu_r: 0}, b: {mu_r: 0.5}}\nphi: [0.70, 0.72, 0.74, 0.76, 0.78, 0.80, 0.82]\n"
      "stress: [1, 100]\nrefine: {below: 0.04, step: 0.01, seeds: [2], seeds_within: 0.03,\n"
      "         finite_size: {N: 1024, stress: 100, points: 2}}\n",
      "r.yaml");
  ASSERT_TRUE(c.refine.enabled);
  // a, σ̃ 1: nothing jams (φ_J above the grid, 0.84); a, σ̃ 100: jams from 0.78;
  // b, σ̃ 1: jams from 0.72 (not 0.76); b, σ̃ 100: one grid run still pending.
  auto state = [](const thicken::CampaignRun& r) {
    const double phi = std::stod(r.phi);
    if (r.surface == "b" && r.stress == "100" && phi > 0.81) return thicken::RunState::pending;
    const double jam = r.surface == "a" ? (r.stress == "1" ? 9.0 : 0.78) : (r.stress == "1" ? 0.72 : 0.70);
    return (phi >= jam - 1e-9 && !(r.surface == "b" && r.stress == "1" && std::fabs(phi - 0.76) < 1e-9))
               ? thicken::RunState::jammed
               : thicken::RunState::done;
  };
  std::vector<std::string> names;
  for (const thicken::CampaignRun& r : thicken::refinement_runs(c, state)) {
    names.push_back(r.name);
    EXPECT_TRUE(r.refined);
    EXPECT_EQ(option(r, "phi"), r.phi);
    EXPECT_EQ(option(r, "seed"), r.seed);
    EXPECT_EQ(option(r, "mu_r"), r.surface == "a" ? "0" : "0.5");
    EXPECT_EQ(option(r, "N"), r.name.find("_N1024") != std::string::npos ? "1024" : "<unset>");
  }
  const std::vector<std::string> expected = {
      // a, 1: φ_J = 0.84, odd φ 0.81, 0.83 (0.80, 0.82 are on the grid); seed 2 at 0.81–0.83
      "a/phi0.830_s1_seed1", "a/phi0.810_s1_seed1", "a/phi0.810_s1_seed2", "a/phi0.820_s1_seed2",
      "a/phi0.830_s1_seed2",
      // a, 100: φ_J = 0.78: 0.77, 0.75; seed 2 at 0.75–0.78
      "a/phi0.770_s100_seed1", "a/phi0.750_s100_seed1", "a/phi0.750_s100_seed2", "a/phi0.760_s100_seed2",
      "a/phi0.770_s100_seed2", "a/phi0.780_s100_seed2",
      // a, 100 at N = 1024: the two φ just below φ_J
      "a/phi0.770_s100_seed1_N1024", "a/phi0.760_s100_seed1_N1024",
      // b, 1: φ_J = 0.72 (the lowest jammed φ): 0.71, 0.69, 0.68 (below the grid); seed 2 at 0.69–0.72
      "b/phi0.710_s1_seed1", "b/phi0.690_s1_seed1", "b/phi0.680_s1_seed1", "b/phi0.690_s1_seed2", "b/phi0.700_s1_seed2",
      "b/phi0.710_s1_seed2", "b/phi0.720_s1_seed2"};
  EXPECT_EQ(names, expected);
  // Without refine: nothing is added.
  EXPECT_TRUE(thicken::refinement_runs(parse_campaign("surfaces: {a: {}}\nphi: [0.7]\nstress: [1]\n", "n.yaml"),
                                       state).empty());
  for (const char* bad : {"refine: {step: 0.05, below: 0.04}", "refine: {below: -1}", "refine: {step_size: 0.01}",
                          "refine: {finite_size: {N: 1024}}", "refine: {finite_size: {N: 10.5, stress: 1}}"}) {
    EXPECT_THROW(parse_campaign(std::string("surfaces: {a: {}}\nphi: [0.7]\nstress: [1]\n") + bad + "\n", "b.yaml"),
                 CampaignError) << bad;
  }
}

TEST(CampaignFile, ShippedCampaignsParse) {
  const std::string src = THICKEN_SOURCE_DIR;
  const Campaign smoke = thicken::read_campaign(src + "/share/campaigns/smoke.yaml");
  EXPECT_EQ(smoke.runs.size(), 4u);
  const Campaign v = thicken::read_campaign(src + "/share/campaigns/validation.yaml");
  EXPECT_EQ(v.surfaces.size(), 4u);
  int extras = 0;
  for (const auto& r : v.runs) extras += r.extra;
  EXPECT_GE(extras, 1) << "the finite-size check";
  std::printf("[measured] validation.yaml: %zu runs (%d extra)\n", v.runs.size(), extras);
  EXPECT_EQ(option(v.runs.front(), "stress_unit"), "F0/a_s") << "its stresses are sigma a_s/F0";
  // The study: 4 surfaces x 12 phi x 7 stresses on the grid, refined near jamming.
  const Campaign study = thicken::read_campaign(src + "/share/campaigns/study.yaml");
  EXPECT_EQ(study.runs.size(), 4u * 12u * 7u);
  EXPECT_TRUE(study.refine.enabled);
  EXPECT_EQ(study.refine.size_N, "1024");
  EXPECT_EQ(option(study.runs.front(), "N"), "256");
  // The time-step studies: 10 settings (7 explicit, 3 with implicit springs) x 4 seeds.
  for (const char* name : {"timestep.yaml", "timestep_mu_r0.5.yaml"}) {
    const Campaign timestep = thicken::read_campaign(src + "/share/campaigns/" + name);
    EXPECT_EQ(timestep.runs.size(), 40u) << name;
    int implicit = 0;
    for (const auto& r : timestep.runs) implicit += option(r, "contact_springs") == "implicit";
    EXPECT_EQ(implicit, 12) << name;
  }
}

// ---- end to end -----------------------------------------------------------------------------

class CampaignCli : public ::testing::Test {
 protected:
  std::string dir, exe, src = THICKEN_SOURCE_DIR;
  void SetUp() override {
    exe = thicken_test::thicken_exe();
    ASSERT_TRUE(exists(exe)) << "thicken binary not found at " << exe;
    char tmpl[] = "/tmp/thicken_campaign_XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    dir = tmpl;
    thicken_test::drop_mpi_environment();
  }
  void TearDown() override {
    if (!HasFailure()) {
      if (std::system(("rm -rf '" + dir + "'").c_str()) != 0) std::printf("[campaign] could not remove %s\n", dir.c_str());
    } else {
      std::printf("[campaign] kept %s for inspection\n", dir.c_str());
    }
  }
  Result campaign(const std::string& args) {
    return thicken_test::run_thicken(dir, exe, "campaign " + args, dir + "/campaign_output.txt");
  }
  void write(const std::string& name, const std::string& text) { std::ofstream(dir + "/" + name) << text; }
  // The /timeseries/step column of a run file of the campaign directory.
  std::vector<double> steps(const std::string& run) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    const hid_t f = H5Fopen((dir + "/" + run + ".h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (f < 0) return {};
    std::vector<double> s = h5_read(f, "/timeseries/step");
    H5Fclose(f);
    return s;
  }
  void expect_rows_once_each(const std::string& run) {
    const std::vector<double> s = steps(run);
    ASSERT_FALSE(s.empty()) << run;
    for (std::size_t k = 1; k < s.size(); ++k)
      ASSERT_EQ(s[k], s[k - 1] + 1) << run << ": row " << k << " (a step twice or missing)";
  }
  static int count(const std::string& text, const std::string& what) {
    int n = 0;
    for (auto k = text.find(what); k != std::string::npos; k = text.find(what, k + 1)) ++n;
    return n;
  }
};

const char* kSmokeRuns[] = {"smoke/mu_r0/phi0.700_s10_seed1", "smoke/mu_r0/phi0.740_s10_seed1",
                            "smoke/textured/phi0.700_s10_seed1", "smoke/textured/phi0.740_s10_seed1"};

// A run that shear-jams is finished, and `status` gives the reason its run file records.
TEST_F(CampaignCli, AJammedRunIsListedWithItsReason) {
  write("j.yaml", "dir: j\nsurfaces: {r0.5: {mu_r: 0.5}}\nphi: [0.82]\nstress: [100]\nN: 64\nstrain: 0.5\n");
  ASSERT_EQ(campaign("j.yaml run -campaign_jobs 1").status, 0) << slurp(dir + "/campaign_output.txt");
  const Result r = campaign("j.yaml status");
  EXPECT_NE(r.output.find("r0.5/phi0.820_s100_seed1"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("jammed"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("eta_r > 1e+06"), std::string::npos) << "the reason is listed: " << r.output;
}

TEST_F(CampaignCli, RunFinishesEveryRunAndASecondRunStartsNothing) {
  write("smoke.yaml", slurp(src + "/share/campaigns/smoke.yaml"));
  Result r = campaign("smoke.yaml status");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("4 pending"), std::string::npos) << r.output;
  r = campaign("smoke.yaml run -campaign_jobs 2");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(count(r.output, "] start "), 4) << r.output;
  std::vector<std::string> files, logs;
  for (const char* run : kSmokeRuns) {
    ASSERT_TRUE(exists(dir + "/" + run + ".h5")) << run << "\n" << r.output;
    files.push_back(slurp(dir + "/" + run + ".h5"));
    logs.push_back(slurp(dir + "/" + run + ".log"));
    EXPECT_NE(logs.back().find("-output " + std::string(run)), std::string::npos) << logs.back();
    EXPECT_NE(logs.back().find("-N 64"), std::string::npos) << logs.back();
  }
  EXPECT_NE(logs[2].find("-mu_r_texture sin4 -friction_rule min"), std::string::npos) << logs[2];
  r = campaign("smoke.yaml status");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("4 runs: 4 done, 0 jammed, 0 running, 0 partial, 0 failed, 0 pending"), std::string::npos)
      << r.output;
  // Again: everything is finished, nothing starts, no file changes.
  r = campaign("smoke.yaml run -campaign_jobs 2");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("4 finished, 0 to run"), std::string::npos) << r.output;
  EXPECT_EQ(count(r.output, "] start "), 0) << r.output;
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(slurp(dir + "/" + kSmokeRuns[k] + ".h5"), files[k]) << kSmokeRuns[k] << " was touched";
    EXPECT_EQ(slurp(dir + "/" + kSmokeRuns[k] + ".log"), logs[k]) << kSmokeRuns[k] << " was run again";
  }
}

// -campaign_only runs (and lists) only the runs whose names match; a later run without it
// finishes the rest; a pattern that matches nothing is an error.
TEST_F(CampaignCli, OnlyTheSelectedRunsRunFirst) {
  write("smoke.yaml", slurp(src + "/share/campaigns/smoke.yaml"));
  Result r = campaign("smoke.yaml run -campaign_jobs 2 -campaign_only 'textured/*'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(count(r.output, "] start "), 2) << r.output;
  EXPECT_TRUE(exists(dir + "/" + kSmokeRuns[2] + ".h5"));
  EXPECT_TRUE(exists(dir + "/" + kSmokeRuns[3] + ".h5"));
  EXPECT_FALSE(exists(dir + "/" + kSmokeRuns[0] + ".h5")) << "an unselected run started";
  r = campaign("smoke.yaml status -campaign_only '*_s10_*,nosuch'");
  EXPECT_NE(r.output.find("4 runs: 2 done, 0 jammed, 0 running, 0 partial, 0 failed, 2 pending"), std::string::npos)
      << r.output;
  r = campaign("smoke.yaml run -campaign_jobs 2");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(count(r.output, "] start "), 2) << r.output;
  r = campaign("smoke.yaml status -campaign_only 'nosuch/*'");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("-campaign_only: no run of smoke.yaml matches"), std::string::npos) << r.output;
}

const char* kOneRun =
    "dir: c\nsurfaces: {mu_r0.3: {mu_r: 0.3}}\nphi: [0.70]\nstress: [10]\nN: 64\n"
    "checkpoint_every_strain: 0.01\nprogress_every: 0.02\n";

TEST_F(CampaignCli, ALargerStrainContinuesTheRunWithRestartAndNoRowTwice) {
  write("c.yaml", std::string(kOneRun) + "strain: 0.02\n");
  Result r = campaign("c.yaml run");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string run = "c/mu_r0.3/phi0.700_s10_seed1";
  const std::size_t rows_before = steps(run).size();
  write("c.yaml", std::string(kOneRun) + "strain: 0.04\n");
  r = campaign("c.yaml status");
  EXPECT_NE(r.output.find("partial"), std::string::npos) << "done at 0.02, the target is now 0.04: " << r.output;
  r = campaign("c.yaml run");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("restart from strain 0.02"), std::string::npos) << r.output;
  const std::string log = slurp(dir + "/" + run + ".log");
  EXPECT_NE(log.find("-restart " + run + ".chk.h5"), std::string::npos) << log;
  EXPECT_NE(log.find("attempt 2"), std::string::npos) << log;
  expect_rows_once_each(run);
  EXPECT_GT(steps(run).size(), rows_before + 5);
  r = campaign("c.yaml status");
  EXPECT_NE(r.output.find("1 done"), std::string::npos) << r.output;
}

TEST_F(CampaignCli, SigtermStopsTheRunsWithCheckpointsAndTheNextRunResumesThem) {
  // Strain 1.2: each run must still be going when the other has started (at 0.12 the first
  // run took 0.1 s with the native build and was done before the second printed a line).
  write("s.yaml",
        "dir: s\nsurfaces: {a: {mu_r: 0}, b: {mu_r: 0.5}}\nphi: [0.70]\nstress: [10]\nN: 64\nstrain: 1.2\n"
        "checkpoint_every_strain: 0.01\nprogress_every: 0.02\n");
  const std::string runs[] = {"s/a/phi0.700_s10_seed1", "s/b/phi0.700_s10_seed1"};
  const pid_t pid = thicken_test::start_thicken(dir, exe, "campaign s.yaml run -campaign_jobs 2", "bg.txt");
  // Both runs are past their start (their first progress lines are out): stop the campaign.
  ASSERT_TRUE(thicken_test::wait_until(pid, [&] {
    return slurp(dir + "/" + runs[0] + ".log").find("strain  0.00") != std::string::npos &&
           slurp(dir + "/" + runs[1] + ".log").find("strain  0.00") != std::string::npos;
  })) << slurp(dir + "/bg.txt");
  kill(pid, SIGTERM);
  ASSERT_EQ(thicken_test::wait_for(pid), 75) << slurp(dir + "/bg.txt");
  const std::string out = slurp(dir + "/bg.txt");
  EXPECT_NE(out.find("stop requested"), std::string::npos) << out;
  for (const std::string& run : runs) {
    const std::string log = slurp(dir + "/" + run + ".log");
    EXPECT_NE(log.find("SIGTERM"), std::string::npos) << log;
    EXPECT_FALSE(exists(dir + "/" + run + ".lock"));
  }
  Result r = campaign("s.yaml status");
  EXPECT_NE(r.output.find("2 partial"), std::string::npos) << r.output;
  r = campaign("s.yaml run");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(count(r.output, "(restart from strain"), 2) << r.output;
  for (const std::string& run : runs) expect_rows_once_each(run);
  r = campaign("s.yaml status");
  // (b may shear-jam at N = 64: either way the run is finished.)
  EXPECT_NE(r.output.find("0 running, 0 partial, 0 failed, 0 pending"), std::string::npos) << r.output;
}

TEST_F(CampaignCli, AFailingRunIsReportedWithItsExitStatusAndRetriedOnlyOnRequest) {
  // h_min >= h_r: a valid number, refused by `thicken run` itself (exit status 1).
  write("f.yaml", "dir: f\nsurfaces: {good: {mu_r: 0}, bad: {h_min: 0.01}}\nphi: [0.70]\nstress: [10]\nN: 64\n"
                  "strain: 0.01\n");
  Result r = campaign("f.yaml run -campaign_jobs 2");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("FAILED bad/phi0.700_s10_seed1: exit status 1"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("-h_min must be smaller than -h_r"), std::string::npos) << "the log's tail: " << r.output;
  r = campaign("f.yaml status");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("1 done, 0 jammed, 0 running, 0 partial, 1 failed"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("exit 1"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("-h_min must be smaller than -h_r"), std::string::npos) << r.output;
  const std::string log = "f/bad/phi0.700_s10_seed1.log";
  r = campaign("f.yaml run");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("1 failed (-campaign_retry_failed"), std::string::npos) << r.output;
  EXPECT_EQ(count(slurp(dir + "/" + log), "==== thicken campaign"), 1) << "not retried without the option";
  r = campaign("f.yaml run -campaign_retry_failed");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_EQ(count(slurp(dir + "/" + log), "==== thicken campaign"), 2) << "retried with the option";
  // A malformed campaign file: exit 1, naming file and line; nothing is started.
  write("m.yaml", "surfaces: {a: {}}\nphi: [0.7]\nstress: [10]\nmu_r: lots\n");
  r = campaign("m.yaml run");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("m.yaml:4: key 'mu_r'"), std::string::npos) << r.output;
  EXPECT_FALSE(exists(dir + "/m"));
}

TEST_F(CampaignCli, SlurmWritesTheTableThatSweepSlurmRuns) {
  write("smoke.yaml", slurp(src + "/share/campaigns/smoke.yaml"));
  Result r = campaign("smoke.yaml slurm");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("sbatch --array=1-4 "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("jobscripts/sweep.slurm"), std::string::npos) << r.output;
  const std::string table = slurp(dir + "/smoke/slurm-table.txt");
  EXPECT_NE(table.find("smoke/textured/phi0.700_s10_seed1 -N 64"), std::string::npos) << table;
  // Task 3 of the array, dry: the thicken command it would run.
  const std::string cmd = "cd '" + dir + "' && DRY_RUN=1 SLURM_ARRAY_TASK_ID=3 TABLE=smoke/slurm-table.txt THICKEN_HOME='" +
                          src + "' THICKEN=/bin/false bash '" + src + "/jobscripts/sweep.slurm' > dry.txt 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << slurp(dir + "/dry.txt");
  const std::string dry = slurp(dir + "/dry.txt");
  EXPECT_NE(dry.find("would run:"), std::string::npos) << dry;
  EXPECT_NE(dry.find("-mu_r_texture sin4 -friction_rule min -phi 0.70 -stress 10 -seed 1 -output "
                     "smoke/textured/phi0.700_s10_seed1"),
            std::string::npos)
      << dry;
  EXPECT_FALSE(exists(dir + "/smoke/textured/phi0.700_s10_seed1.h5")) << "a dry run runs nothing";
}

}  // namespace
