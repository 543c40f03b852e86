// The run file <name>.h5 (docs/file-format.md): /parameters, extendible /timeseries, and
// /snapshots/<k>. Written by rank 0 (parallel HDF5 run files are a later step); the
// packing file written by `thicken pack` has the same layout with one snapshot.
#pragma once
#include "thicken/dynamics.hpp"
#include <hdf5.h>
#include <map>
#include <string>
#include <vector>

namespace thicken {

struct RunFileError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A configuration as read from a file: box, particles (ids, positions, radii, orientations).
struct Configuration {
  Box box;
  Particles particles;
  std::vector<int> source_line;  // text input: the line each particle came from
};

class RunFile {
 public:
  // Creates <path>; refuses to replace an existing file unless overwrite.
  RunFile(const std::string& path, bool overwrite);
  ~RunFile();
  RunFile(const RunFile&) = delete;
  RunFile& operator=(const RunFile&) = delete;

  void write_parameters(const Params& p, int ranks);
  // Appends one row; the first call fixes the columns.
  void append_row(const std::vector<std::pair<const char*, double>>& row);
  // Writes /snapshots/<k> for the state and (if given) its evaluation.
  void write_snapshot(const State& s, const Evaluation* e);
  // /state attribute: running | completed | jammed | failed, with a message.
  void set_state(const std::string& state, const std::string& message = "");
  void flush();
  int snapshots() const { return snapshots_; }

 private:
  hid_t file_ = -1;
  std::map<std::string, hid_t> series_;
  std::vector<std::string> columns_;
  hsize_t rows_ = 0;
  int snapshots_ = 0;
};

// Reads the last snapshot of a run/pack file, or the text format
//   L_x L_y            (first non-comment line)
//   x y radius         (one line per particle; '#' starts a comment)
// Throws RunFileError naming the file and line for malformed input, overlaps (h < 0),
// non-positive radii or particles outside the box.
Configuration read_configuration(const std::string& path);
void write_packing(const std::string& path, bool overwrite, const Params& p, const Box& box,
                   const Particles& particles);

}  // namespace thicken
