// The analysis of one run file on every rank, shared by `thicken analyze` and `thicken sweep`
// (which analyses on the fly the runs that have no /analysis yet).
#pragma once
#include "thicken/analysis.hpp"
#include "thicken/analysis_io.hpp"
#include <mpi.h>
#include <string>
#include <vector>

namespace thicken {

struct AnalysedRun {
  RunMetadata meta;
  AnalysisResults results;
};

// Reads the run file on every rank of comm, shares its steady snapshots among the ranks and
// returns the same results on every rank (collective; an error on any rank throws on all).
// `quiet` silences the warning about a reduced correlation range.
AnalysedRun analyse_run_file(const std::string& path, const AnalysisOptions& options, MPI_Comm comm,
                             bool quiet = false);

// Rank 0's part: /analysis into the run file, <stem>.analysis.json, <stem>.<table>.csv.
// Returns the JSON and CSV paths.
std::vector<std::string> write_analysis_outputs(const std::string& path, const AnalysedRun& run);

// The path without a trailing ".h5".
std::string stem_of(const std::string& path);

}  // namespace thicken
