// `thicken analyze <run.h5>`: the steady-state statistics of one run (docs/analysis.md).
// Every rank reads the run file; the steady snapshots are dealt out round-robin, each
// rank's per-snapshot statistics are summed into a table with MPI_Allreduce and merged in
// snapshot order, so the results do not depend on the number of ranks. Rank 0 writes
// /analysis into the run file, <run>.analysis.json and <run>.<table>.csv.
#include "analyze.hpp"
#include "commands.hpp"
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

// The number given for `name`, read as text so that a bad value is one line (PETSc's own
// reading would stop with its error dump); false when the option is not given.
bool option_number(const char* name, double& v, bool integer) {
  char buf[PETSC_MAX_PATH_LEN] = "";
  PetscBool set = PETSC_FALSE;
  PetscOptionsGetString(nullptr, nullptr, name, buf, sizeof buf, &set);
  if (!set) return false;
  char* end = nullptr;
  const double x = std::strtod(buf, &end);
  if (!*buf || *end || !std::isfinite(x) || (integer && x != std::floor(x)))
    throw OptionError(std::string("option ") + name + " = '" + buf + "': expected " +
                      (integer ? "an integer" : "a finite real number"));
  v = x;
  return true;
}

}  // namespace

bool option_real(const char* name, double& v) { return option_number(name, v, false); }

bool option_int(const char* name, int& v, int lo) {
  double x = v;
  if (!option_number(name, x, true)) return false;
  if (x < lo || x > 2147483647.0)
    throw OptionError(std::string("option ") + name + " = " + std::to_string(static_cast<long long>(x)) + " must be >= " + std::to_string(lo));
  v = static_cast<int>(x);
  return true;
}

bool option_string(const char* name, std::string& v) {
  char buf[PETSC_MAX_PATH_LEN] = "";
  PetscBool set = PETSC_FALSE;
  PetscOptionsGetString(nullptr, nullptr, name, buf, sizeof buf, &set);
  if (set) v = buf;
  return set;
}

std::vector<std::string> bare_arguments(int argc, char** argv) {
  std::vector<std::string> bare;
  for (int k = 1; k < argc; ++k)
    if (argv[k][0] != '-' && (k == 1 || argv[k - 1][0] != '-')) bare.push_back(argv[k]);
  return bare;
}

std::string stem_of(const std::string& path) {
  const std::string ext = ".h5";
  if (path.size() > ext.size() && path.compare(path.size() - ext.size(), ext.size(), ext) == 0)
    return path.substr(0, path.size() - ext.size());
  return path;
}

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

AnalysedRun analyse_run_file(const std::string& path, const AnalysisOptions& options, MPI_Comm comm, bool quiet) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);

  AnalysedRun out;
  TimeSeries ts;
  std::vector<SnapshotInfo> infos;
  AnalysisSetup setup;
  std::vector<int> steady;  // positions in `infos`
  std::vector<double> table;
  std::size_t width = 0;
  std::string error;
  try {
    RunFileReader reader(path);
    out.meta = reader.metadata();
    ts = reader.timeseries();
    infos = reader.snapshots();
    const RunInfo run = run_info(out.meta);
    AnalysisOptions a = options;
    for (std::size_t k = 0; k < infos.size(); ++k)
      if (steady_snapshot(infos[k].strain, infos[k].shear_rate, a.from_strain)) steady.push_back(static_cast<int>(k));
    // Nearest-image pair counts are complete only while 2 a_max + range <= L/2.
    if (!steady.empty()) {
      const SnapshotInfo& s0 = infos[steady.front()];
      const double a_max = std::max(run.a_small, run.a_large);
      const double limit = 0.5 * std::min(s0.Lx, s0.Ly) - 2 * a_max;
      if (a.corr_range > limit) {
        const int bins = a.corr_bins > 0 ? a.corr_bins : static_cast<int>(std::lround(a.corr_range / 0.1));
        const double w = a.corr_range / bins;
        const int keep = static_cast<int>(std::floor(limit / w));
        if (keep < 1) throw AnalysisIOError("the box is too small for gap correlations");
        if (rank == 0 && !quiet)
          std::fprintf(stderr, "thicken analyze: warning: -corr_range %g reduced to %g (box %g x %g: nearest "
                       "images only reach L/2 - 2 a_max)\n", a.corr_range, keep * w, s0.Lx, s0.Ly);
        a.corr_range = keep * w;
        a.corr_bins = keep;
      }
    }
    setup = make_setup(a, run);
    width = empty_statistics(setup).packed_size();
    table.assign(steady.size() * width, 0.0);
    for (std::size_t p = rank; p < steady.size(); p += size) {
      const Snapshot snap = reader.snapshot(infos[steady[p]].index);
      const std::vector<double> row = analyse_snapshot(snap, setup).pack();
      std::copy(row.begin(), row.end(), table.begin() + p * width);
    }
  } catch (const std::exception& e) {
    error = e.what();
  }
  // Every rank learns whether any failed before the collective sum.
  int bad = error.empty() ? 0 : 1, any = 0;
  MPI_Allreduce(&bad, &any, 1, MPI_INT, MPI_MAX, comm);
  if (any) {
    if (bad && rank != 0) std::fprintf(stderr, "thicken analyze: rank %d: %s\n", rank, error.c_str());
    throw AnalysisIOError(bad ? error : "another rank failed (see its message)");
  }
  // Zeros everywhere except each rank's rows: the sum is exact.
  if (!table.empty())
    MPI_Allreduce(MPI_IN_PLACE, table.data(), static_cast<int>(table.size()), MPI_DOUBLE, MPI_SUM, comm);
  std::vector<SnapshotStatistics> per(steady.size(), empty_statistics(setup));
  for (std::size_t p = 0; p < steady.size(); ++p) per[p].unpack(table, p * width);
  out.results = finish_analysis(setup, ts, static_cast<int>(infos.size()), per);
  MPI_Barrier(comm);  // every reader has closed the file
  return out;
}

std::vector<std::string> write_analysis_outputs(const std::string& path, const AnalysedRun& run) {
  write_analysis_h5(path, run.results);
  const std::string stem = stem_of(path);
  std::vector<std::string> written = {stem + ".analysis.json"};
  write_analysis_json(written.front(), path, run.results, run.meta);
  for (const std::string& p : write_analysis_csv(stem, run.results)) written.push_back(p);
  return written;
}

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
