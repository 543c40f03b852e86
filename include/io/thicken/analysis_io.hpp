// Reading a run file for `thicken analyze` and writing its results (docs/analysis.md):
// /analysis inside the run file (replaced on every analysis), <run>.analysis.json and the
// CSV tables <run>.<table>.csv. The only part of the analysis that talks to HDF5.
#pragma once
#include "thicken/analysis.hpp"
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace thicken {

struct AnalysisIOError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Root attributes and /parameters of a run file, as numbers or strings. The stress is in σ0:
// a file written before that unit (no /parameters `sigma0`, stresses in F0/a_s) is converted
// on reading (legacy_stress_unit, docs/file-format.md).
struct RunMetadata {
  std::string state, state_message;
  bool legacy_stress_unit = false;
  std::map<std::string, double> numbers;
  std::map<std::string, std::string> strings;
  double number(const std::string& key, double fallback) const;
  std::string text(const std::string& key, const std::string& fallback) const;
};
// The analysis' view of the run (defaults where a parameter is missing); throws
// AnalysisIOError for an unknown texture or friction rule.
RunInfo run_info(const RunMetadata& m);

// The attributes of one /snapshots/<k>.
struct SnapshotInfo {
  int index = 0;
  double strain = 0, time = 0, shear_rate = 0, Lx = 1, Ly = 1, le_offset = 0;
};

// The particles' ids and contact counts of one snapshot, and its contacts: the ids of both
// particles, the normal and sliding forces, and whether each slides or rolls at its Coulomb
// cap (read from contacts/sliding, rolling; in files without them, |F_t| >= μ_s F_n and
// |F_r| >= μ_r F_n to 1e-9).
struct SnapshotNetwork {
  std::vector<std::int64_t> id;
  std::vector<double> contact_count;
  std::vector<std::int64_t> i, j;
  std::vector<double> fn;
  std::vector<Vec2> ft;
  std::vector<int> sliding, rolling;
};

// Read-only access to a run file. Errors name the file and the missing object.
class RunFileReader {
 public:
  explicit RunFileReader(const std::string& path);
  ~RunFileReader();
  RunFileReader(const RunFileReader&) = delete;
  RunFileReader& operator=(const RunFileReader&) = delete;

  RunMetadata metadata() const;
  // /timeseries: time and strain are required (empty series if there is no row); every other
  // column is empty when missing. Stresses in σ0, converted from F0/a_s in a legacy file.
  TimeSeries timeseries() const;
  std::vector<SnapshotInfo> snapshots() const;  // in index order
  Snapshot snapshot(int index) const;
  SnapshotNetwork network(int index) const;
  // The attributes of /analysis (as written by write_analysis_h5); false when there is none.
  bool analysis_attributes(RunMetadata& out) const;

 private:
  std::string path_;
  std::int64_t file_ = -1;  // hid_t
  // The factor that takes the file's stresses to σ0: 1, or 6π for a file in F0/a_s.
  double to_stress_unit() const;
};

// The scalar results, in output order: numbers (NaN where undefined) with their units ("1":
// dimensionless), and strings.
struct SummaryNumber {
  std::string name;
  double value;
  const char* unit;
};
std::vector<SummaryNumber> summary_numbers(const AnalysisResults& r);
std::vector<std::pair<std::string, std::string>> summary_strings(const AnalysisResults& r);

// Replaces /analysis in the run file with the results.
void write_analysis_h5(const std::string& run_path, const AnalysisResults& r);
// <stem>.analysis.json: the summary and the run's parameters.
void write_analysis_json(const std::string& json_path, const std::string& run_path, const AnalysisResults& r,
                         const RunMetadata& meta);
// <stem>.<table>.csv for the tables rheology_blocks, snapshots, omega_pdf, correlation,
// mu_r, mu_s; returns the paths written.
std::vector<std::string> write_analysis_csv(const std::string& stem, const AnalysisResults& r);

}  // namespace thicken
