// `thicken sweep <run files and/or directories>`: the cross-run products of a sweep
// (docs/analysis.md §11–§16). Every run file is read; one without /analysis (or, with
// -from_strain or -reanalyze, with another window) is analysed first, collectively over the
// ranks, and its /analysis, JSON and CSV written as `thicken analyze` would. Rank 0 groups
// the runs, fits and classifies (src/analysis/sweep.cpp) and writes the products.
#include "thicken/run_analysis.hpp"
#include "commands.hpp"
#include "thicken/options.hpp"
#include "thicken/sweep.hpp"
#include "thicken/sweep_io.hpp"
#include <petscsys.h>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace thicken {

namespace {

struct SweepCommandOptions {
  std::string output = "sweep";
  double from_strain = kNaN;  // NaN: the run's steady_from (2 if absent)
  bool reanalyze = false;
  AnalysisOptions analysis;
  SweepOptions sweep;
};

SweepCommandOptions read_sweep_options() {
  SweepCommandOptions o;
  option_string("-sweep_output", o.output);
  double from = 0;
  if (option_real("-from_strain", from)) o.from_strain = from;
  PetscBool flag = PETSC_FALSE, set = PETSC_FALSE;
  PetscOptionsGetBool(nullptr, nullptr, "-reanalyze", &flag, &set);
  o.reanalyze = set && flag;
  double alpha = kNaN;
  if (option_real("-mp_alpha", alpha)) {
    if (!(alpha > 0)) throw OptionError("option -mp_alpha must be > 0");
    o.sweep.fit.free_alpha = false;
    o.sweep.fit.alpha = alpha;
  }
  option_int("-mp_min_free", o.sweep.fit.min_free, 3);
  option_int("-bootstrap", o.sweep.fit.bootstrap, 0);
  option_real("-newtonian_tol", o.sweep.newtonian_tol);
  option_real("-dphi_step", o.sweep.dphi_step);
  option_int("-blocks", o.analysis.blocks, 1);
  if (!(o.sweep.newtonian_tol > 0 && o.sweep.newtonian_tol < 1))
    throw OptionError("option -newtonian_tol must be in (0, 1)");
  if (!(o.sweep.dphi_step > 0)) throw OptionError("option -dphi_step must be > 0");
  if (o.output.empty()) throw OptionError("option -sweep_output needs a directory");
  return o;
}

void print_help(const SweepCommandOptions& d) {
  std::printf(
      "thicken sweep <run files and/or directories> [options]: cross-run products of a sweep\n"
      "  -sweep_output <%s>: directory for points.csv, phi_m.csv, flow_class.csv, flow_slopes.csv,\n"
      "                      matched.csv, state_diagram.csv, sweep.json, sweep.h5\n"
      "  -from_strain <run's steady_from>: steady window of runs analysed here; with it, runs whose\n"
      "                      /analysis used another window are analysed again\n"
      "  -reanalyze: analyse every run again (otherwise an existing /analysis is reused)\n"
      "  -mp_alpha <free>: fix the Maron-Pierce exponent (eta_r = C (1 - phi/phi_m)^-alpha); default: fit it\n"
      "  -mp_min_free <%d>: fewest points for a free exponent (else alpha = 2)\n"
      "  -bootstrap <%d>: parametric bootstrap resamples for phi_m_err_boot (0: none)\n"
      "  -newtonian_tol <%g>: |d ln eta_r / d ln stress| below this is Newtonian\n"
      "  -dphi_step <%g>: spacing of the common dphi = phi - phi_m grid\n"
      "  -blocks <%d>: blocks of the error bars of runs analysed here\n"
      "directories are searched recursively for run files *.h5 (checkpoints left out); docs/analysis.md\n",
      d.output.c_str(), d.sweep.fit.min_free, d.sweep.fit.bootstrap, d.sweep.newtonian_tol, d.sweep.dphi_step,
      d.analysis.blocks);
}

std::string g(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// Whether the run enters the sweep; the reason when it does not.
std::string exclusion(const RunMetadata& params, const RunMetadata& analysis) {
  if (params.text("control", "stress") != "stress") return "rate-controlled run (the sweep groups by imposed stress)";
  if (!std::isfinite(params.number("stress", kNaN)) || !std::isfinite(params.number("phi", kNaN)))
    return "no stress or phi in /parameters";
  const std::string state = analysis.text("state", "");
  if (state != "flowing" && state != "jammed") return "state '" + state + "' (only flowing and jammed runs enter)";
  return "";
}

void print_summary(const SweepResults& r, const std::vector<SkippedRun>& skipped, int analysed,
                   const std::vector<std::string>& written) {
  std::printf("thicken sweep: %zu runs (%d analysed now), %zu skipped, %zu surface condition(s), %zu (surface, "
              "stress, phi) points\n",
              r.runs.size(), analysed, skipped.size(), r.surfaces.size(), r.points.size());
  for (const SkippedRun& s : skipped) std::printf("  skipped %s: %s\n", s.file.c_str(), s.reason.c_str());
  for (const SweepFit& f : r.fits) {
    const MaronPierceFit& m = f.fit;
    if (m.ok)
      std::printf("  [%s] stress %g: phi_m = %.4f +- %.4f, alpha = %.3g +- %.2g (%s, %d points, chi2 %.3g)%s%s\n",
                  f.surface.c_str(), f.stress, m.phi_m, m.phi_m_err, m.alpha, m.alpha_err, m.form.c_str(), m.n,
                  m.chi2, m.message.empty() ? "" : "; ", m.message.c_str());
    else
      std::printf("  [%s] stress %g: no phi_m (%s)\n", f.surface.c_str(), f.stress, m.message.c_str());
  }
  for (const SweepCurve& c : r.curves)
    std::printf("  [%s] phi %g: %s (%s)\n", c.surface.c_str(), c.phi, c.cls.cls.c_str(), c.cls.reason.c_str());
  std::printf("  ->");
  for (const std::string& w : written) std::printf(" %s", w.c_str());
  std::printf("\n");
}

// The analysed runs, as the sweep reads them from their /analysis (after analysing, with its
// outputs written, a run without one or with another window), and the files left out with why.
struct SweepInputs {
  std::vector<SweepRun> runs;
  std::vector<SkippedRun> skipped;
  int analysed = 0;
};

// One run file into `in`: collective over the ranks when it is analysed here.
void read_sweep_input(const std::string& file, const SweepCommandOptions& o, SweepInputs& in) {
  RunMetadata params, analysis;
  bool has_analysis = false;
  std::string error;
  try {
    RunFileReader reader(file);
    params = reader.metadata();
    has_analysis = reader.analysis_attributes(analysis);
  } catch (const std::exception& e) {
    error = e.what();
  }
  if (!error.empty()) {
    in.skipped.push_back({file, error});
    return;
  }
  const double from = std::isfinite(o.from_strain) ? o.from_strain : params.number("steady_from", 2.0);
  const bool stale = std::isfinite(o.from_strain) && analysis.number("from_strain", kNaN) != o.from_strain;
  if (!has_analysis || stale || o.reanalyze) {
    if (params.text("control", "stress") != "stress" || params.state == "packing") {
      in.skipped.push_back({file, exclusion(params, RunMetadata{})});
      return;
    }
    AnalysisOptions a = o.analysis;
    a.from_strain = from;
    try {
      const AnalysedRun run = analyse_run_file(file, a, PETSC_COMM_WORLD, true);
      analysis = analysis_metadata(run.results);
      ++in.analysed;
      if (is_root()) {
        try {
          write_analysis_outputs(file, run);
        } catch (const std::exception& e) {
          std::fprintf(stderr, "thicken sweep: warning: %s analysed but not written (%s)\n", file.c_str(), e.what());
        }
      }
    } catch (const std::exception& e) {
      in.skipped.push_back({file, std::string("analysis failed: ") + e.what()});
      return;
    }
  }
  const std::string why = exclusion(params, analysis);
  if (!why.empty()) {
    in.skipped.push_back({file, why});
    return;
  }
  in.runs.push_back(sweep_run(file, params, analysis));
}

// The settings the products record (sweep.json).
std::vector<std::pair<std::string, std::string>> sweep_settings(const SweepCommandOptions& o) {
  return {{"from_strain", std::isfinite(o.from_strain) ? g(o.from_strain) : "run's steady_from"},
          {"mp_form", o.sweep.fit.free_alpha ? "free alpha" : "alpha=" + g(o.sweep.fit.alpha)},
          {"mp_min_free", std::to_string(o.sweep.fit.min_free)},
          {"bootstrap", std::to_string(o.sweep.fit.bootstrap)},
          {"newtonian_tol", g(o.sweep.newtonian_tol)},
          {"dphi_step", g(o.sweep.dphi_step)}};
}

}  // namespace

int command_sweep(int argc, char** argv) {
  const SweepCommandOptions o = read_sweep_options();
  if (help_requested()) {
    if (is_root()) print_help(SweepCommandOptions{});
    reject_unused_options();
    return 0;
  }
  reject_unused_options();
  const std::vector<std::string> args = bare_arguments(argc, argv);
  if (args.empty())
    throw OptionError("thicken sweep: no run files or directories given (thicken sweep <runs...> -sweep_output DIR)");
  const std::vector<std::string> files = sweep_inputs(args);
  if (files.empty()) throw SweepIOError("thicken sweep: no run files (*.h5) found in the paths given");

  SweepInputs in;
  for (const std::string& file : files) read_sweep_input(file, o, in);
  if (in.runs.empty()) throw SweepIOError("thicken sweep: none of the " + std::to_string(files.size()) +
                                          " files is an analysable stress-controlled run (see docs/analysis.md)");
  if (!is_root()) return 0;
  const SweepResults r = analyse_sweep(in.runs, o.sweep);
  const std::vector<std::string> written = write_sweep_outputs(o.output, r, in.skipped, sweep_settings(o));
  print_summary(r, in.skipped, in.analysed, written);
  return 0;
}

}  // namespace thicken
