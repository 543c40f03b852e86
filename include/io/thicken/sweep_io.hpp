// Reading analysed run files for `thicken sweep` and writing the sweep's products
// (docs/analysis.md §16, docs/file-format.md "Sweep output"): CSV tables, sweep.json and
// sweep.h5 in one directory. The only part of the sweep that talks to HDF5.
#pragma once
#include "thicken/analysis_io.hpp"
#include "thicken/sweep.hpp"
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace thicken {

struct SweepIOError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The run files among `paths`: files as given, directories searched recursively for *.h5,
// leaving out checkpoints (*.chk.h5, *.chk.prev.h5) and a sweep's own sweep.h5. Sorted and
// without repeats. Throws SweepIOError for a path that does not exist.
std::vector<std::string> sweep_inputs(const std::vector<std::string>& paths);

// The /analysis attributes as numbers and strings, from results in memory (the same names
// and values write_analysis_h5 stores).
RunMetadata analysis_metadata(const AnalysisResults& r);

// What the sweep takes from one run: the surface label, σ̃, φ (nominal, /parameters), seed
// and N from `params`; state, jammed and the quantities from `analysis` (/analysis).
SweepRun sweep_run(const std::string& file, const RunMetadata& params, const RunMetadata& analysis);

// A run file left out of the sweep and why.
struct SkippedRun {
  std::string file, reason;
};

// Writes into `dir` (created if needed): points.csv, phi_m.csv, flow_class.csv,
// flow_slopes.csv, matched.csv, state_diagram.csv, sweep.json and sweep.h5. `settings`
// are recorded as they are (name, value as text). Returns the paths written.
std::vector<std::string> write_sweep_outputs(const std::string& dir, const SweepResults& r,
                                             const std::vector<SkippedRun>& skipped,
                                             const std::vector<std::pair<std::string, std::string>>& settings);

}  // namespace thicken
