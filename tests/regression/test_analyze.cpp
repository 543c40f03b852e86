// End-to-end tests of `thicken analyze` (docs/analysis.md): a short run made with the
// binary is analysed, and the outputs are checked against the run file itself (η_r from the
// time series, T_g from the snapshots' velocities, the contact bin against the contact
// lists), for normalisation (P(ω')), for independence of the MPI rank count, for
// replacement of /analysis on re-analysis, and for states that are not flows.
// The binary is found next to the tests directory: <build>/tests/test_analyze → <build>/thicken.
#include <gtest/gtest.h>
#include <hdf5.h>

#include "cli_support.hpp"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace {

using thicken_test::drop_mpi_environment;
using thicken_test::exists;
using thicken_test::Result;
using thicken_test::slurp;
using thicken_test::thicken_exe;

// The stress unit σ0 = F0/(6π a_s), in F0/a_s.
const double kSigma0 = 1.0 / (6.0 * M_PI);

// ---- HDF5 reading helpers --------------------------------------------------------------

struct H5 {
  hid_t f = -1;
  explicit H5(const std::string& path) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  }
  ~H5() {
    if (f >= 0) H5Fclose(f);
  }
  bool has(const std::string& path) const { return thicken_test::h5_has(f, path); }
  std::vector<double> read(const std::string& path) const { return thicken_test::h5_read(f, path); }
  double attr(const std::string& obj, const std::string& name) const {
    double v = NAN;
    const hid_t a = H5Aopen_by_name(f, obj.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
    if (a < 0) return v;
    H5Aread(a, H5T_NATIVE_DOUBLE, &v);
    H5Aclose(a);
    return v;
  }
  std::string text(const std::string& obj, const std::string& name) const {
    return thicken_test::h5_text(f, obj, name, "<missing>");
  }
  int snapshots() const {
    const hid_t g = H5Gopen2(f, "snapshots", H5P_DEFAULT);
    H5G_info_t info;
    H5Gget_info(g, &info);
    H5Gclose(g);
    return static_cast<int>(info.nlinks);
  }
};

// Every numeric attribute of /analysis and every dataset below it, by name.
herr_t collect_numeric_attr(hid_t loc, const char* name, const H5A_info_t*, void* data) {
  const hid_t a = H5Aopen(loc, name, H5P_DEFAULT);
  const hid_t t = H5Aget_type(a);
  if (H5Tget_class(t) == H5T_FLOAT) {
    double v;
    H5Aread(a, H5T_NATIVE_DOUBLE, &v);
    (*static_cast<std::map<std::string, std::vector<double>>*>(data))[std::string("@") + name] = {v};
  }
  H5Tclose(t);
  H5Aclose(a);
  return 0;
}

// Walks the groups below `path` by name (stable HDF5 calls only) and reads every dataset.
void collect_datasets(const H5& h, const std::string& path, std::map<std::string, std::vector<double>>& out) {
  const hid_t g = H5Gopen2(h.f, path.c_str(), H5P_DEFAULT);
  if (g < 0) return;
  H5G_info_t info;
  H5Gget_info(g, &info);
  std::vector<std::string> names;
  for (hsize_t k = 0; k < info.nlinks; ++k) {
    char name[256];
    if (H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, k, name, sizeof name, H5P_DEFAULT) >= 0)
      names.push_back(name);
  }
  H5Gclose(g);
  for (const std::string& n : names) {
    const std::string child = path + "/" + n;
    const hid_t d = H5Dopen2(h.f, child.c_str(), H5P_DEFAULT);
    if (d >= 0) {
      H5Dclose(d);
      out[child] = h.read(child);
    } else {
      collect_datasets(h, child, out);
    }
  }
}

std::map<std::string, std::vector<double>> analysis_contents(const H5& h) {
  std::map<std::string, std::vector<double>> values;
  const hid_t g = H5Gopen2(h.f, "analysis", H5P_DEFAULT);
  hsize_t idx = 0;
  H5Aiterate2(g, H5_INDEX_NAME, H5_ITER_INC, &idx, collect_numeric_attr, &values);
  H5Gclose(g);
  collect_datasets(h, "/analysis", values);
  return values;
}

// A number from the flat JSON summary: "key": value.
double json_number(const std::string& json, const std::string& key) {
  const std::string k = "\"" + key + "\": ";
  const auto p = json.find(k);
  if (p == std::string::npos) return NAN;
  if (json.compare(p + k.size(), 4, "null") == 0) return NAN;
  return std::strtod(json.c_str() + p + k.size(), nullptr);
}

std::size_t csv_rows(const std::string& path) {
  std::istringstream in(slurp(path));
  std::size_t n = 0;
  for (std::string line; std::getline(in, line);) n += !line.empty();
  return n;
}

// Turns a run file into one as written before the stress unit σ0: no /parameters sigma0 and
// stress_unit, and every stress (the parameter and the time-series columns) in F0/a_s.
void make_legacy_stress_unit(const std::string& path) {
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0) << path;
  const hid_t g = H5Gopen2(f, "parameters", H5P_DEFAULT);
  ASSERT_GE(H5Adelete(g, "sigma0"), 0);
  ASSERT_GE(H5Adelete(g, "stress_unit"), 0);
  double stress = 0;
  const hid_t a = H5Aopen(g, "stress", H5P_DEFAULT);
  H5Aread(a, H5T_NATIVE_DOUBLE, &stress);
  stress *= kSigma0;
  H5Awrite(a, H5T_NATIVE_DOUBLE, &stress);
  H5Aclose(a);
  H5Gclose(g);
  for (const char* c : {"stress_xy", "stress_solvent", "stress_hydro", "stress_contact", "stress_repulsion",
                        "sigma_xx", "sigma_yy", "pressure"}) {
    const hid_t d = H5Dopen2(f, (std::string("timeseries/") + c).c_str(), H5P_DEFAULT);
    ASSERT_GE(d, 0) << c;
    const hid_t sp = H5Dget_space(d);
    std::vector<double> v(H5Sget_simple_extent_npoints(sp));
    H5Sclose(sp);
    H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    for (double& x : v) x *= kSigma0;
    H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    H5Dclose(d);
  }
  H5Fclose(f);
}

// ---- fixture: one short sheared run shared by the tests -------------------------------

class Analyze : public ::testing::Test {
 protected:
  static std::string dir, exe;
  static bool made;
  static void SetUpTestSuite() {
    exe = thicken_exe();
    char tmpl[] = "/tmp/thicken_analyze_XXXXXX";
    if (!mkdtemp(tmpl)) return;
    dir = tmpl;
    drop_mpi_environment();
    // N = 100 at φ = 0.72, σ̃ = 10, μ_r = 0.3: strain 0.3, snapshots every 0.05.
    made = run_in(dir, "pack -N 100 -phi 0.72 -seed 3 -output pk").status == 0 &&
           run_in(dir, "run -init pk.h5 -mu_r 0.3 -strain 0.3 -snapshot_every 0.05 -output R").status == 0;
  }
  static void TearDownTestSuite() {
    if (!dir.empty() && !::testing::UnitTest::GetInstance()->Failed()) {
      if (std::system(("rm -rf '" + dir + "'").c_str()) != 0) std::printf("[analyze] could not remove %s\n", dir.c_str());
    } else if (!dir.empty()) {
      std::printf("[analyze] kept %s for inspection\n", dir.c_str());
    }
  }
  static Result run_in(const std::string& where, const std::string& args, const std::string& launcher = "") {
    return thicken_test::run_thicken(where, exe, args, where + "/last_output.txt", launcher);
  }
  Result run(const std::string& args, const std::string& launcher = "") { return run_in(dir, args, launcher); }
  void SetUp() override {
    ASSERT_TRUE(exists(exe)) << "thicken binary not found at " << exe;
    ASSERT_TRUE(made) << "the test run could not be made in " << dir << ": " << slurp(dir + "/last_output.txt");
  }
  void copy(const std::string& from, const std::string& to) {
    ASSERT_EQ(std::system(("cp '" + dir + "/" + from + "' '" + dir + "/" + to + "'").c_str()), 0);
  }
};
std::string Analyze::dir, Analyze::exe;
bool Analyze::made = false;

}  // namespace

TEST_F(Analyze, OutputsAreWrittenAndConsistentWithTheRunFile) {
  copy("R.h5", "A.h5");
  const double from = 0.1;
  const Result r = run("analyze A.h5 -from_strain 0.1");
  ASSERT_EQ(r.status, 0) << r.output;
  std::printf("%s", r.output.c_str());
  for (const char* f : {"A.analysis.json", "A.rheology_blocks.csv", "A.snapshots.csv", "A.omega_pdf.csv",
                        "A.correlation.csv", "A.mu_r.csv", "A.mu_s.csv"})
    EXPECT_TRUE(exists(dir + "/" + f)) << f;
  EXPECT_NE(r.output.find("eta_r"), std::string::npos) << r.output;

  const H5 h(dir + "/A.h5");
  ASSERT_GE(h.f, 0);
  for (const char* d : {"rheology/block_eta_r", "omega_pdf/density", "correlation/C_vx", "correlation/C_vy",
                        "correlation/C_omega", "correlation/g", "correlation/g_ss", "correlation/g_sl",
                        "correlation/g_ll", "correlation/bin_edges", "contacts/mu_r/density",
                        "contacts/mu_s/density", "snapshots/T_g"})
    EXPECT_TRUE(h.has(std::string("/analysis/") + d)) << d;
  EXPECT_EQ(h.text("/analysis", "state"), "flowing");
  // Units: of every summary number in /analysis/units, and on every dataset.
  EXPECT_EQ(h.text("/analysis/units", "stress_xy"), "sigma0");
  EXPECT_EQ(h.text("/analysis/units", "pressure"), "sigma0");
  EXPECT_EQ(h.text("/analysis/units", "mean_shear_rate"), "1/t0");
  EXPECT_EQ(h.text("/analysis/units", "eta_r"), "1");
  EXPECT_EQ(h.text("/analysis/correlation/units", "h_r"), "a_s");
  EXPECT_EQ(h.text("/analysis/correlation/bin_mid", "units"), "a_s");
  EXPECT_EQ(h.text("/analysis/snapshots/shear_rate", "units"), "1/t0");
  EXPECT_EQ(h.text("/analysis/omega_pdf/density", "units"), "1");
  EXPECT_EQ(h.text("/analysis/contacts/mu_r/units", "mean"), "1");

  // η_r and ⟨γ̇⟩ from the time series: intervals from the first row at strain ≥ 0.1.
  const auto strain = h.read("/timeseries/strain"), time = h.read("/timeseries/time"),
             stress = h.read("/timeseries/stress_xy");
  std::size_t k0 = 0;
  while (strain[k0] < from) ++k0;
  const std::size_t n = strain.size();
  double sw = 0;
  for (std::size_t k = k0; k + 1 < n; ++k) sw += stress[k] * (time[k + 1] - time[k]);
  const double dt = time[n - 1] - time[k0], rate = (strain[n - 1] - strain[k0]) / dt;
  const double eta = (sw / dt) / rate;  // stresses in σ0: η_r = σ̃/γ̇̃
  EXPECT_NEAR(h.attr("/analysis", "mean_shear_rate"), rate, 1e-12 * rate);
  EXPECT_NEAR(h.attr("/analysis", "eta_r"), eta, 1e-10 * eta);
  EXPECT_GT(h.attr("/analysis", "eta_r_err"), 0);
  EXPECT_NEAR(h.attr("/analysis", "stress_xy"), 10.0, 1e-8);  // stress control
  const double mu = h.attr("/analysis", "mu_macro");
  EXPECT_GT(mu, 0);
  EXPECT_LT(mu, 5);
  // JSON carries the same numbers.
  const std::string json = slurp(dir + "/A.analysis.json");
  EXPECT_DOUBLE_EQ(json_number(json, "eta_r"), h.attr("/analysis", "eta_r"));
  EXPECT_DOUBLE_EQ(json_number(json, "C_omega_contact"), h.read("/analysis/correlation/C_omega").at(0));
  EXPECT_NE(json.find("\"state\": \"flowing\""), std::string::npos);
  EXPECT_NE(json.find("\"stress_xy\": \"sigma0\""), std::string::npos) << "the JSON's units";

  // Steady snapshots: strain ≥ 0.1. T_g and the contact-bin pairs recomputed from them.
  double sum_v2 = 0, sum_w2 = 0, particles = 0, contacts = 0;
  int used = 0;
  for (int s = 0; s < h.snapshots(); ++s) {
    const std::string g = "/snapshots/" + std::to_string(s);
    const double gs = h.attr(g, "strain"), gd = h.attr(g, "shear_rate");
    if (gs < from || !(gd > 0)) continue;
    ++used;
    const auto pos = h.read(g + "/position"), vel = h.read(g + "/velocity"), om = h.read(g + "/omega");
    for (std::size_t i = 0; i < om.size(); ++i) {
      const double vx = (vel[2 * i] - gd * pos[2 * i + 1]) / gd, vy = vel[2 * i + 1] / gd;
      const double w = (om[i] + 0.5 * gd) / gd;
      sum_v2 += vx * vx + vy * vy;
      sum_w2 += w * w;
    }
    particles += om.size();
    contacts += h.read(g + "/contacts/delta").size();
  }
  ASSERT_GE(used, 4);
  EXPECT_EQ(h.attr("/analysis", "snapshots_used"), used);
  const double T_g = 0.5 * sum_v2 / particles, T_rot = sum_w2 / particles;
  EXPECT_NEAR(h.attr("/analysis", "T_g"), T_g, 1e-10 * T_g);
  EXPECT_NEAR(h.attr("/analysis", "T_rot"), T_rot, 1e-10 * T_rot);
  // The contact bin (h < h_r over all pairs) holds exactly the simulator's contacts.
  EXPECT_EQ(h.read("/analysis/correlation/pairs").at(0), contacts);

  // P(ω') is a density: ∫ + the fraction outside [−5, 5] = 1; it holds every particle sample.
  const auto dens = h.read("/analysis/omega_pdf/density"), lo = h.read("/analysis/omega_pdf/bin_lo"),
             hi = h.read("/analysis/omega_pdf/bin_hi");
  ASSERT_EQ(dens.size(), 100u);
  double integral = 0;
  for (std::size_t k = 0; k < dens.size(); ++k) integral += dens[k] * (hi[k] - lo[k]);
  const double outside = h.attr("/analysis/omega_pdf", "below") + h.attr("/analysis/omega_pdf", "above");
  const double total = h.attr("/analysis/omega_pdf", "total");
  EXPECT_EQ(total, particles);
  EXPECT_NEAR(integral + outside / total, 1.0, 1e-12);
  EXPECT_LT(outside / total, 0.2);

  // Gap bins: contact, then width 0.1 to 8; the CSV has one row per bin.
  const auto edges = h.read("/analysis/correlation/bin_edges");
  ASSERT_EQ(edges.size(), 82u);
  EXPECT_DOUBLE_EQ(edges[1], 0.005);
  EXPECT_DOUBLE_EQ(edges.back(), 8.0);
  EXPECT_EQ(csv_rows(dir + "/A.correlation.csv"), 82u);  // header + 81 bins
  // Friction without texture: every contact at μ_r = 0.3.
  EXPECT_NEAR(h.attr("/analysis", "mu_r_mean"), 0.3, 1e-12);
  EXPECT_EQ(h.attr("/analysis", "mu_r_contacts"), contacts);
  std::printf("[measured] N=100 phi=0.72 sigma=10 mu_r=0.3, strain 0.1-0.3: eta_r %.4g +- %.2g, <rate> %.4g, "
              "mu %.3g, T_g %.4g, T_rot %.4g, C_omega(contact) %.3g over %.0f contact pairs\n",
              eta, h.attr("/analysis", "eta_r_err"), rate, mu, T_g, T_rot,
              h.attr("/analysis", "C_omega_contact"), contacts);
}

TEST_F(Analyze, TwoAndFourRanksGiveTheSameResultsAsOne) {
  if (std::system("command -v mpiexec > /dev/null 2>&1") != 0) GTEST_SKIP() << "no mpiexec on PATH";
  copy("R.h5", "M1.h5");
  Result r = run("analyze M1.h5 -from_strain 0.05");
  ASSERT_EQ(r.status, 0) << r.output;
  const H5 a(dir + "/M1.h5");
  const auto va = analysis_contents(a);
  for (int ranks : {2, 4}) {
    const std::string name = "M" + std::to_string(ranks) + ".h5";
    copy("R.h5", name);
    r = run("analyze " + name + " -from_strain 0.05",
            "mpiexec --oversubscribe --allow-run-as-root -n " + std::to_string(ranks));
    ASSERT_EQ(r.status, 0) << r.output;
    const H5 b(dir + "/" + name);
    const auto vb = analysis_contents(b);
    ASSERT_EQ(va.size(), vb.size());
    int compared = 0;
    double worst = 0;
    for (const auto& [key, x] : va) {
      ASSERT_TRUE(vb.count(key)) << key;
      const auto& y = vb.at(key);
      ASSERT_EQ(x.size(), y.size()) << key;
      for (std::size_t k = 0; k < x.size(); ++k) {
        if (std::isnan(x[k])) {
          EXPECT_TRUE(std::isnan(y[k])) << key << "[" << k << "]";
          continue;
        }
        const double rel = std::abs(x[k] - y[k]) / std::max(1e-300, std::abs(x[k]));
        worst = std::max(worst, x[k] == y[k] ? 0.0 : rel);
        // Per-snapshot sums are merged in snapshot order: only round-off may differ.
        EXPECT_LE(std::abs(x[k] - y[k]), 1e-12 * std::abs(x[k])) << key << "[" << k << "]";
        ++compared;
      }
    }
    EXPECT_GT(compared, 500);
    EXPECT_EQ(a.text("/analysis", "state"), b.text("/analysis", "state"));
    std::printf("[measured] mpiexec -n %d vs -n 1: %d values compared, largest relative difference %.3g\n",
                ranks, compared, worst);
  }
}

TEST_F(Analyze, ReanalysisReplacesTheAnalysisGroup) {
  copy("R.h5", "B.h5");
  Result r = run("analyze B.h5 -from_strain 0.1 -corr_range 4 -corr_bins 20 -omega_bins 40");
  ASSERT_EQ(r.status, 0) << r.output;
  {
    const H5 h(dir + "/B.h5");
    EXPECT_EQ(h.read("/analysis/correlation/C_vx").size(), 21u);
    EXPECT_EQ(h.read("/analysis/omega_pdf/density").size(), 40u);
  }
  r = run("-file B.h5 analyze -from_strain 0.2");
  ASSERT_EQ(r.status, 0) << r.output;
  const H5 h(dir + "/B.h5");
  EXPECT_EQ(h.read("/analysis/correlation/C_vx").size(), 81u);
  EXPECT_EQ(h.read("/analysis/omega_pdf/density").size(), 100u);
  EXPECT_EQ(h.attr("/analysis", "from_strain"), 0.2);
  // The run's own data are untouched.
  EXPECT_EQ(h.read("/timeseries/strain").size(), H5(dir + "/R.h5").read("/timeseries/strain").size());
}

TEST_F(Analyze, TexturedFrictionComesWithTheRandomPairingPrediction) {
  Result r = run("run -init pk.h5 -mu_r_texture sin4 -strain 0.1 -snapshot_every 0.05 -output T");
  ASSERT_EQ(r.status, 0) << r.output;
  r = run("analyze T.h5 -from_strain 0 -mu_bins 20");
  ASSERT_EQ(r.status, 0) << r.output;
  const H5 h(dir + "/T.h5");
  const auto pred = h.read("/analysis/contacts/mu_r/predicted"), dens = h.read("/analysis/contacts/mu_r/density"),
             lo = h.read("/analysis/contacts/mu_r/bin_lo"), hi = h.read("/analysis/contacts/mu_r/bin_hi");
  ASSERT_EQ(pred.size(), 20u);
  double ip = 0, id = 0;
  for (std::size_t k = 0; k < pred.size(); ++k) {
    ip += pred[k] * (hi[k] - lo[k]);
    id += dens[k] * (hi[k] - lo[k]);
  }
  EXPECT_NEAR(ip, 1.0, 1e-9);
  EXPECT_NEAR(id, 1.0, 1e-12);  // the texture keeps μ_r in [0, 1]
  EXPECT_DOUBLE_EQ(hi.back(), 1.0);
  EXPECT_NEAR(h.attr("/analysis", "mu_r_predicted_mean"), 0.5 - 2 / (M_PI * M_PI), 1e-12);
  const double m = h.attr("/analysis", "mu_r_mean");
  EXPECT_GT(m, 0);
  EXPECT_LT(m, 1);
  EXPECT_EQ(h.text("/analysis", "mu_r_texture"), "sin4");
  std::printf("[measured] sin4 texture, strain 0-0.1: mean mu_r over %.0f contacts %.4f (random pairing %.4f)\n",
              h.attr("/analysis", "mu_r_contacts"), m, 0.5 - 2 / (M_PI * M_PI));
}

// A file from before the stress unit σ0 (stresses in F0/a_s) is analysed in σ0: the same η_r,
// ⟨σ_xy⟩ and imposed stress as the file it was made from, and the conversion is recorded.
TEST_F(Analyze, LegacyStressUnitIsConvertedToSigma0) {
  copy("R.h5", "N.h5");
  copy("R.h5", "L.h5");
  make_legacy_stress_unit(dir + "/L.h5");
  for (const char* f : {"N.h5", "L.h5"}) ASSERT_EQ(run(std::string("analyze ") + f + " -from_strain 0.1").status, 0);
  const H5 n(dir + "/N.h5"), l(dir + "/L.h5");
  const double eta = n.attr("/analysis", "eta_r"), sigma = n.attr("/analysis", "stress_xy");
  ASSERT_TRUE(std::isfinite(eta) && std::isfinite(sigma));
  EXPECT_NEAR(l.attr("/analysis", "eta_r"), eta, 1e-10 * eta);
  EXPECT_NEAR(l.attr("/analysis", "stress_xy"), sigma, 1e-10 * sigma);
  EXPECT_NEAR(sigma, 10.0, 0.01);  // the fixture's default -stress 10, in σ0
  const std::string json_n = slurp(dir + "/N.analysis.json"), json_l = slurp(dir + "/L.analysis.json");
  EXPECT_NEAR(json_number(json_l, "stress"), 10.0, 1e-12);
  EXPECT_NEAR(json_number(json_n, "stress"), 10.0, 1e-12);
  EXPECT_NE(json_l.find("converted from F0/a_s"), std::string::npos) << json_l;
  EXPECT_EQ(json_n.find("converted from F0/a_s"), std::string::npos);
}

TEST_F(Analyze, NonFlowingFilesAreRecordedAsStates) {
  // A packing: no time series rows, one snapshot without velocities.
  copy("pk.h5", "P.h5");
  Result r = run("analyze P.h5");
  ASSERT_EQ(r.status, 0) << r.output;
  {
    const H5 h(dir + "/P.h5");
    EXPECT_EQ(h.text("/analysis", "state"), "packing");
    EXPECT_EQ(h.attr("/analysis", "snapshots_used"), 0);
    EXPECT_TRUE(std::isnan(h.attr("/analysis", "eta_r")));
  }
  EXPECT_TRUE(std::isnan(json_number(slurp(dir + "/P.analysis.json"), "eta_r")));
  // A run stopped as jammed (threshold far above the actual rate).
  r = run("run -init pk.h5 -strain 0.1 -jam_viscosity 1.001 -jam_steps 5 -output J");
  ASSERT_EQ(r.status, 0) << r.output;
  r = run("analyze J.h5 -from_strain 0");
  ASSERT_EQ(r.status, 0) << r.output;
  const H5 h(dir + "/J.h5");
  EXPECT_EQ(h.text("/analysis", "state"), "jammed");
  EXPECT_EQ(h.attr("/analysis", "jammed"), 1);
  EXPECT_NE(h.text("/analysis", "jam_reason").find("shear rate"), std::string::npos)
      << h.text("/analysis", "jam_reason");
  EXPECT_NE(r.output.find("jammed"), std::string::npos) << r.output;
}

TEST_F(Analyze, BadInvocationsAreNamed) {
  Result r = run("analyze");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("no run file"), std::string::npos) << r.output;
  r = run("analyze nosuch.h5");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("nosuch.h5"), std::string::npos) << r.output;
  r = run("analyze R.h5 pk.h5");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("one run file"), std::string::npos) << r.output;
  r = run("analyze R.h5 -corr_rnage 4");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("-corr_rnage"), std::string::npos) << r.output;
  r = run("analyze R.h5 -corr_range 0.5 -corr_bins 200");  // width 0.0025 < h_r
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("h_r"), std::string::npos) << r.output;
  EXPECT_FALSE(exists(dir + "/nosuch.analysis.json"));
  // A checkpoint is refused untouched: /analysis written into it would break its checksum.
  copy("R.chk.h5", "C.chk.h5");
  const std::string before = slurp(dir + "/C.chk.h5");
  r = run("analyze C.chk.h5");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("is a checkpoint"), std::string::npos) << r.output;
  EXPECT_TRUE(slurp(dir + "/C.chk.h5") == before) << "the checkpoint was modified";
  EXPECT_FALSE(exists(dir + "/C.chk.analysis.json"));
}
