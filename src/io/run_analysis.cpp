// The analysis of one run file on every rank of a communicator (docs/analysis.md): every rank
// reads the run file; the steady snapshots are dealt out round-robin, each rank's
// per-snapshot statistics are summed into a table with MPI_Allreduce and merged in snapshot
// order, so the results do not depend on the number of ranks.
#include "thicken/run_analysis.hpp"
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace thicken {

std::string stem_of(const std::string& path) {
  const std::string ext = ".h5";
  if (path.size() > ext.size() && path.compare(path.size() - ext.size(), ext.size(), ext) == 0)
    return path.substr(0, path.size() - ext.size());
  return path;
}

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

}  // namespace thicken
