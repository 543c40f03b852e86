// End-to-end test of `thicken sweep` (docs/analysis.md §11–§16): synthetic run files with
// a known η_r(φ, σ̃) = C (1 − φ/φ_m(σ̃))^(−2) are written with the project's own run-file
// writer (RunFile), with noisy shear rates so that the analysis gives error bars; one is
// analysed beforehand (its /analysis is reused), the others are analysed on the fly. The
// binary must recover φ_m at both stresses in phi_m.csv from the flowing points only,
// classify the flow curves, skip what is not a stress-controlled run, and name bad input.
#include <gtest/gtest.h>

#include "cli_support.hpp"
#include "thicken/params.hpp"
#include "thicken/runfile.hpp"

#include <cmath>
#include <cstdlib>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace {

using thicken_test::drop_mpi_environment;
using thicken_test::exists;
using thicken_test::Result;
using thicken_test::slurp;
using thicken_test::thicken_exe;

const double kEta0 = 1.0 / (6.0 * M_PI);

double phi_m_of(double stress) { return stress < 10 ? 0.80 : 0.76; }

// A completed (or jammed) stress-controlled run: rows every Δγ = 0.01 to strain 3, the rate
// of each row γ̇0 (1 + 3 % noise), γ̇0 from η_r = 1.5 (1 − φ/φ_m)^−2 times a seed offset.
void write_run(const std::string& path, double phi, double stress, unsigned seed, bool jammed,
               thicken::Control control = thicken::Control::stress, thicken::Texture texture = thicken::Texture::none) {
  thicken::Params p;
  p.N = 100;
  p.phi = phi;
  p.stress = stress;
  p.seed = seed;
  p.mu_r = 0.3;
  p.mu_r_texture = texture;
  p.control = control;
  p.steady_from = 0.5;
  p.output = path;
  thicken::RunFile f(path, true);
  f.write_parameters(p, 1);
  std::mt19937_64 rng(seed * 1000 + static_cast<unsigned>(phi * 1000) + static_cast<unsigned>(stress));
  std::normal_distribution<double> z(0, 1);
  const double eta = 1.5 * std::pow(1 - phi / phi_m_of(stress), -2.0) * (seed == 1 ? 1.02 : 1 / 1.02);
  const double rate0 = jammed ? 1e-8 : stress / eta;
  double t = 0, strain = 0;
  for (int k = 0; k < 300; ++k) {
    const double rate = rate0 * (1 + 0.03 * z(rng));
    const double dt = jammed ? 0.01 : 0.01 / rate;
    f.append_row({{"step", double(k)}, {"time", t}, {"strain", strain}, {"dt", dt}, {"shear_rate", rate},
                  {"stress_xy", stress}, {"z_net", 2 + 3 * phi}});
    t += dt;
    strain += rate * dt;
  }
  f.set_state(jammed ? "jammed" : "completed", jammed ? "shear rate below jam_rate" : "");
}

std::vector<std::vector<std::string>> read_csv(const std::string& path) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(slurp(path));
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::string cell;
    std::istringstream l(line);
    while (std::getline(l, cell, ',')) cells.push_back(cell);
    rows.push_back(cells);
  }
  return rows;
}

class SweepCommand : public ::testing::Test {
 protected:
  static std::string dir, exe;
  static void SetUpTestSuite() {
    exe = thicken_exe();
    char tmpl[] = "/tmp/thicken_sweep_XXXXXX";
    if (!mkdtemp(tmpl)) return;
    dir = tmpl;
    drop_mpi_environment();
    if (std::system(("mkdir -p '" + dir + "/runs/sub'").c_str()) != 0) return;
    for (unsigned seed : {1u, 2u}) {
      for (double phi : {0.60, 0.64, 0.68, 0.72, 0.75}) {
        char name[128];
        std::snprintf(name, sizeof name, "%s/runs/%s/s1_phi%.2f_seed%u.h5", dir.c_str(), seed == 1 ? "." : "sub", phi, seed);
        write_run(name, phi, 1, seed, false);
        std::snprintf(name, sizeof name, "%s/runs/s100_phi%.2f_seed%u.h5", dir.c_str(), phi, seed);
        write_run(name, phi, 100, seed, phi > 0.74);  // φ = 0.75 jams at σ̃ = 100
      }
    }
    write_run(dir + "/runs/s1_phi0.78_seed1.h5", 0.78, 1, 1, true);
    // A second surface condition with two points: α fixed at 2.
    write_run(dir + "/runs/tex_phi0.60.h5", 0.60, 1, 1, false, thicken::Control::stress, thicken::Texture::sin4);
    write_run(dir + "/runs/tex_phi0.70.h5", 0.70, 1, 1, false, thicken::Control::stress, thicken::Texture::sin4);
    // Not part of the sweep: rate control.
    write_run(dir + "/runs/rate.h5", 0.6, 1, 1, false, thicken::Control::rate);
  }
  static void TearDownTestSuite() {
    if (!dir.empty() && !::testing::UnitTest::GetInstance()->Failed()) {
      if (std::system(("rm -rf '" + dir + "'").c_str()) != 0) std::printf("[sweep] could not remove %s\n", dir.c_str());
    } else if (!dir.empty()) {
      std::printf("[sweep] kept %s for inspection\n", dir.c_str());
    }
  }
  Result run(const std::string& args) {
    return thicken_test::run_thicken(dir, exe, args, dir + "/last_output.txt");
  }
};
std::string SweepCommand::dir, SweepCommand::exe;

}  // namespace

TEST_F(SweepCommand, RecoversPhiMFromSyntheticRunsEndToEnd) {
  ASSERT_TRUE(exists(exe)) << exe;
  // One run analysed beforehand with the run's own window: the sweep reuses it.
  Result r = run("analyze runs/s1_phi0.60_seed1.h5 -from_strain 0.5");
  ASSERT_EQ(r.status, 0) << r.output;
  r = run("sweep runs -sweep_output out -bootstrap 50");
  ASSERT_EQ(r.status, 0) << r.output;
  std::printf("%s", r.output.c_str());
  const int total = 2 * 10 + 1 + 2;  // stress-controlled runs
  EXPECT_NE(r.output.find(std::to_string(total) + " runs (" + std::to_string(total - 1) + " analysed now), 1 skipped"),
            std::string::npos) << r.output;
  EXPECT_NE(r.output.find("rate-controlled"), std::string::npos);
  for (const char* f : {"points.csv", "phi_m.csv", "flow_class.csv", "flow_slopes.csv", "matched.csv",
                        "state_diagram.csv", "sweep.json", "sweep.h5"})
    EXPECT_TRUE(exists(dir + "/out/" + f)) << f;
  // Runs analysed on the fly carry their /analysis and JSON now, as after thicken analyze.
  EXPECT_TRUE(exists(dir + "/runs/sub/s1_phi0.72_seed2.analysis.json"));

  const auto csv = read_csv(dir + "/out/phi_m.csv");
  ASSERT_GE(csv.size(), 4u);
  const std::vector<std::string> head = {"surface", "stress", "phi_m", "phi_m_err", "n_points"};
  ASSERT_GE(csv[0].size(), head.size());
  for (std::size_t c = 0; c < head.size(); ++c) EXPECT_EQ(csv[0][c], head[c]);
  std::map<std::string, std::vector<std::string>> by;
  for (std::size_t k = 1; k < csv.size(); ++k) by[csv[k][0] + "|" + csv[k][1]] = csv[k];
  for (const auto& [stress, n] : std::vector<std::pair<std::string, int>>{{"1", 5}, {"100", 4}}) {
    const auto it = by.find("mu_r=0.3|" + stress);
    ASSERT_NE(it, by.end()) << stress;
    const double phi_m = std::stod(it->second[2]), err = std::stod(it->second[3]);
    const double truth = phi_m_of(std::stod(stress));
    EXPECT_EQ(std::stoi(it->second[4]), n) << "jammed points must not enter the fit";
    EXPECT_GT(err, 0);
    // Seed offsets of ±2 % and 3 % rate noise: φ_m within a few error bars and 0.01.
    EXPECT_NEAR(phi_m, truth, std::max(4 * err, 1e-3)) << stress;
    EXPECT_NEAR(phi_m, truth, 0.01) << stress;
    std::printf("[measured] synthetic sweep stress %s: phi_m %.5f +- %.5f (true %.2f), %d points\n", stress.c_str(),
                phi_m, err, truth, n);
  }
  const auto tex = by.find("textured|1");
  ASSERT_NE(tex, by.end());
  EXPECT_EQ(tex->second[4], "2");
  EXPECT_NE(slurp(dir + "/out/phi_m.csv").find("alpha=2"), std::string::npos);

  // Classification: η_r rises from σ̃ = 1 to 100 by less than σ̃ → CST at φ = 0.72;
  // φ = 0.75 flows at 1 and jams at 100 → DST; φ = 0.78 only jammed.
  std::map<std::string, std::string> cls;
  for (const auto& row : read_csv(dir + "/out/flow_class.csv"))
    if (row.size() > 2 && row[0] == "mu_r=0.3") cls[row[1]] = row[2];
  EXPECT_EQ(cls["0.72"], "CST");
  EXPECT_EQ(cls["0.75"], "DST");
  EXPECT_EQ(cls["0.78"], "jammed");
  // The state diagram lists every run; matched Δφ rows exist.
  EXPECT_EQ(read_csv(dir + "/out/state_diagram.csv").size(), 1u + total);
  EXPECT_GT(read_csv(dir + "/out/matched.csv").size(), 5u);
  EXPECT_NE(slurp(dir + "/out/sweep.json").find("\"phi_used\": [0.6, 0.64, 0.68, 0.72, 0.75]"), std::string::npos);
  EXPECT_NE(slurp(dir + "/out/sweep.json").find("\"stress_unit\": \"sigma0 = F0/(6 pi a_s)\""), std::string::npos);
}

TEST_F(SweepCommand, BadInvocationsAreNamed) {
  // Each refused with a non-zero status and a message naming the problem.
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"sweep", "no run files"},
      {"sweep nowhere -sweep_output x", "nowhere"},
      {"sweep runs/rate.h5 -sweep_output x", "none of the 1 files"},
      {"sweep runs -newtonian_tol 2", "-newtonian_tol"},
      {"plot nowhere", "nowhere"},
  };
  for (const auto& [args, text] : cases) {
    const Result r = run(args);
    EXPECT_NE(r.status, 0) << args;
    EXPECT_NE(r.output.find(text), std::string::npos) << args << ": " << r.output;
  }
}
