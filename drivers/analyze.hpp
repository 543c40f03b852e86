// The analysis of one run file shared by `thicken analyze` and `thicken sweep` (which
// analyses on the fly the runs that have no /analysis yet).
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

// Options from the PETSc database: true when given (value checked: finite, >= lo).
bool option_real(const char* name, double& v);
bool option_int(const char* name, int& v, int lo);
bool option_string(const char* name, std::string& v);
// The arguments that are neither options nor an option's value (argv[0] excluded).
std::vector<std::string> bare_arguments(int argc, char** argv);
// The path without a trailing ".h5".
std::string stem_of(const std::string& path);

}  // namespace thicken
