// `thicken analyze <run.h5>`: the steady-state statistics of one run (docs/analysis.md),
// computed on every rank by analyse_run_file (src/io/run_analysis.cpp). Rank 0 writes
// /analysis into the run file, <run>.analysis.json and <run>.<table>.csv.
#include "commands.hpp"
#include "thicken/run_analysis.hpp"
#include "thicken/analysis.hpp"
#include "thicken/analysis_io.hpp"
#include "thicken/options.hpp"
#include <petscsys.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace thicken {

namespace {

struct AnalyzeOptions {
  AnalysisOptions a;
  std::string file;
};

AnalyzeOptions read_analyze_options() {
  AnalyzeOptions o;
  option_real("-from_strain", o.a.from_strain);
  option_real("-corr_range", o.a.corr_range);
  option_int("-corr_bins", o.a.corr_bins, 0);
  option_int("-omega_bins", o.a.omega_bins, 1);
  option_real("-omega_max", o.a.omega_max);
  option_int("-mu_bins", o.a.mu_bins, 1);
  option_int("-blocks", o.a.blocks, 1);
  option_string("-file", o.file);
  if (!(o.a.corr_range > 0)) throw OptionError("option -corr_range must be > 0");
  if (!(o.a.omega_max > 0)) throw OptionError("option -omega_max must be > 0");
  return o;
}

void print_help(const AnalysisOptions& d) {
  std::printf(
      "thicken analyze <run.h5> [options]   (or -file <run.h5>): steady-state statistics of a run\n"
      "  -from_strain <%g>: steady state = rows and snapshots with strain >= this\n"
      "  -corr_range <%g>: largest surface gap h of C(h) and g(h) (a_s)\n"
      "  -corr_bins <0>: uniform gap bins up to the range (0: width 0.1 a_s); bin 0 is contact h < h_r\n"
      "  -omega_bins <%d>: bins of P(omega')\n"
      "  -omega_max <%g>: P(omega') on [-omega_max, omega_max]\n"
      "  -mu_bins <%d>: bins of the contact friction PDFs\n"
      "  -blocks <%d>: blocks of equal strain for the error bars\n"
      "writes /analysis into the run file, <run>.analysis.json and <run>.<table>.csv (docs/analysis.md)\n",
      d.from_strain, d.corr_range, d.omega_bins, d.omega_max, d.mu_bins, d.blocks);
}

// The run file: -file, or the one bare argument that is not an option's value.
std::string run_path(int argc, char** argv, const std::string& from_option) {
  std::vector<std::string> bare = bare_arguments(argc, argv);
  if (!from_option.empty()) bare.insert(bare.begin(), from_option);
  if (bare.empty())
    throw OptionError("thicken analyze: no run file given (thicken analyze <run.h5> [options], or -file <run.h5>)");
  if (bare.size() > 1)
    throw OptionError("thicken analyze: one run file at a time (got '" + bare[0] + "' and '" + bare[1] + "')");
  return bare.front();
}

}  // namespace

namespace {

std::string pm(double v, double e) {
  char buf[96];
  if (std::isfinite(e)) std::snprintf(buf, sizeof buf, "%.5g ± %.2g", v, e);
  else std::snprintf(buf, sizeof buf, "%.5g", v);
  return buf;
}

void print_summary(const std::string& path, const AnalysisResults& r, const std::vector<std::string>& written) {
  const Rheology& h = r.rheology;
  std::printf("thicken analyze: %s  state %s%s\n", path.c_str(), r.flow.state.c_str(),
              r.flow.jammed ? (" (" + r.flow.reason + ")").c_str() : "");
  if (h.intervals > 0) {
    std::printf("  steady window strain %.4g .. %.4g (%d intervals, time %.4g)\n", h.strain_start, h.strain_end,
                h.intervals, h.time_span);
    std::printf("  <shear_rate> = %s  (std over time %.3g)\n", pm(h.mean_rate, h.mean_rate_err).c_str(), h.std_rate);
    std::printf("  eta_r = %s   <sigma_xy> = %.5g\n", pm(h.eta_r, h.eta_r_err).c_str(), h.stress_xy);
    std::printf("  mu = Sigma_xy/P = %s   P = %.5g\n", pm(h.mu, h.mu_err).c_str(), h.pressure);
    std::printf("  Z = %.4g   Z_net = %.4g   delta_n/h_r mean %.3g max %.3g\n", h.z, h.z_net, h.overlap_mean,
                h.overlap_max);
  } else {
    std::printf("  no time-series rows at strain >= %g: no rheology\n", r.setup.options.from_strain);
  }
  std::printf("  snapshots: %zu of %d steady (phi = %.4g)\n", r.snapshots.size(), r.snapshots_total, r.phi);
  if (!r.snapshots.empty()) {
    std::printf("  T_g = %s   T_rot = %s   T_g/T_rot = %.4g\n", pm(r.T_g, r.T_g_err).c_str(),
                pm(r.T_rot, r.T_rot_err).c_str(), r.T_ratio);
    std::printf("  C_omega(contact) = %.4g   C_vx(contact) = %.4g   C_vy(contact) = %.4g   (%g contact pairs)\n",
                r.C_w_contact, r.C_vx_contact, r.C_vy_contact, r.corr.pairs.front());
    const double out = r.omega_pdf.below + r.omega_pdf.above;
    std::printf("  P(omega') on [%g, %g]: %g samples, %g outside\n", r.omega_pdf.lo, r.omega_pdf.hi,
                r.omega_pdf.total(), out);
    for (const auto* f : {&r.mu_r, &r.mu_s})
      if (f->contacts > 0)
        std::printf("  %s over %g contacts: mean %.4g (%s %.4g)\n", f == &r.mu_r ? "mu_r" : "mu_s", f->contacts,
                    f->mean, f->texture == Texture::sin4 ? "random pairing" : "uniform", f->predicted_mean);
  }
  std::printf("  -> %s:/analysis", path.c_str());
  for (const std::string& w : written) std::printf(", %s", w.c_str());
  std::printf("\n");
}

}  // namespace

int command_analyze(int argc, char** argv) {
  const AnalyzeOptions o = read_analyze_options();
  if (help_requested()) {
    if (is_root()) print_help(AnalysisOptions{});
    reject_unused_options();
    return 0;
  }
  reject_unused_options();
  const std::string path = run_path(argc, argv, o.file);
  const AnalysedRun run = analyse_run_file(path, o.a, PETSC_COMM_WORLD);
  if (is_root()) print_summary(path, run.results, write_analysis_outputs(path, run));
  return 0;
}

}  // namespace thicken
