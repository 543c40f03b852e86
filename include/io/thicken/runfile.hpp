// The run file <name>.h5 (docs/file-format.md): /parameters, extendible /timeseries, and
// /snapshots/<k>. Rank 0 writes parameters, time series and state; on several ranks the
// snapshots are written collectively with parallel HDF5 (write_snapshot_collective). The
// packing file written by `thicken pack` has the same layout with one snapshot.
#pragma once
#include "thicken/dynamics.hpp"
#include "thicken/xdmf.hpp"
#include <hdf5.h>
#include <mpi.h>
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

// How much of an existing run file a restart keeps (the counts its checkpoint recorded).
struct RunFileAppend {
  std::int64_t rows = 0;   // /timeseries rows
  int snapshots = 0;       // /snapshots/<k>, k < snapshots
  std::string run_id;      // must match the file's run_id attribute
};

class RunFile {
 public:
  // Creates <path>; refuses to replace an existing file unless overwrite.
  RunFile(const std::string& path, bool overwrite);
  // Reopens <path> to continue a run: truncates /timeseries to keep.rows and removes the
  // snapshots from keep.snapshots on, so that what a killed run wrote after its checkpoint
  // is neither duplicated nor missing. Throws RunFileError if the file holds less than that
  // or belongs to another run. A file damaged after the checkpoint (a write cut short by a
  // full disk) is rebuilt from what the checkpoint counts; the damaged one is kept as
  // <path>.damaged.
  RunFile(const std::string& path, const RunFileAppend& keep);
  ~RunFile();
  RunFile(const RunFile&) = delete;
  RunFile& operator=(const RunFile&) = delete;

  // /parameters; on a reopened file it updates the values and adds restart_time.
  void write_parameters(const Params& p, int ranks);
  // Appends one row; the first call fixes the columns. Rows are written in batches of
  // kRowsPerWrite, and by flush() (which a checkpoint precedes), suspend() and closing.
  void append_row(const std::vector<std::pair<const char*, double>>& row);
  // Writes /snapshots/<k> for the state and (if given) its evaluation, and rewrites the
  // XDMF sidecar <name>.xdmf (ParaView) to list it.
  void write_snapshot(const State& s, const Evaluation* e);
  // For a snapshot written collectively by every rank (write_snapshot_collective): close the
  // file before, reopen it and list the snapshot after.
  void suspend();
  void resume();
  void record_snapshot(XdmfSnapshot entry);  // its index is set here
  // /state attribute: running | completed | jammed | failed, with a message.
  void set_state(const std::string& state, const std::string& message = "");
  void flush();
  int snapshots() const { return snapshots_; }
  std::int64_t rows() const { return static_cast<std::int64_t>(rows_); }
  // Random identifier written at creation: ties checkpoints to their run file.
  const std::string& run_id() const { return run_id_; }

 private:
  // Closes the time-series datasets and the file (the status of closing the file).
  herr_t close_file();
  void reopen(const std::string& path, const RunFileAppend& keep);
  hid_t file_ = -1;
  std::string path_;
  std::vector<XdmfSnapshot> xdmf_;  // what <name>.xdmf lists, rewritten with every snapshot
  std::string run_id_;
  std::map<std::string, hid_t> series_;
  std::vector<std::string> columns_;
  hsize_t rows_ = 0;     // rows appended
  hsize_t written_ = 0;  // rows in the file; the rest wait in pending_
  // One H5Dwrite per column and batch instead of per row, which dominated small runs
  // (docs/performance.md, "Measurements behind the code").
  static constexpr hsize_t kRowsPerWrite = 512;
  std::vector<std::vector<double>> pending_;  // by column, in columns_ order
  std::vector<const char*> row_names_;        // the last row's names, by position
  std::vector<std::size_t> row_column_;       // the column of each position
  void write_pending();
  int snapshots_ = 0;
};

// The parameters as attributes of `group` (docs/file-format.md, /parameters): the run file
// and the checkpoint share them, and a restart reads them back.
void write_parameter_attributes(hid_t group, const Params& p, int ranks);
// Throws RunFileError naming what is missing. `names`: the attribute read for each stored entry
// of the parameter table, in its order (a former name in a file written before a rename).
Params read_parameter_attributes(hid_t group, std::vector<std::string>* names = nullptr);
// Every stored parameter as (name as the option without '-', value as text; reals with 17
// digits, so equal text means equal value).
std::vector<std::pair<std::string, std::string>> parameter_values(const Params& p);
struct ParameterDifference {
  std::string name, a, b;  // the name and both values as text
};
std::vector<ParameterDifference> differing_parameters(const Params& a, const Params& b);

// What the XDMF sidecar lists for a snapshot of s with `contacts` contacts in all.
XdmfSnapshot xdmf_entry(const State& s, long contacts);

// /snapshots/<k> of the run file at path, written collectively with parallel HDF5 (MPI-IO)
// by every rank of comm: each its owned particles, at the rows of their global ids (ids must
// be 0 … N−1), and the contacts it counts. Collective; a failed close on any rank is raised
// on all. A failed write is raised at once on the rank that saw it, with no further
// collective call: the caller must end the job (MPI_Abort), the other ranks being possibly
// inside one of HDF5's collectives.
// Returns the number of contacts written.
long write_snapshot_collective(const std::string& path, int k, MPI_Comm comm, const State& s,
                               const Evaluation* e);

// Throws RunFileError when the directory that -output names (x of x/run; "." for a bare
// name) does not exist or is not a directory.
void check_output_directory(const std::string& output);

// Reads the last snapshot of a run/pack file, or the text format
//   L_x L_y            (first non-comment line)
//   x y radius         (one line per particle; '#' starts a comment)
// Throws RunFileError naming the file and line for malformed input, overlaps (h < 0),
// non-positive radii or particles outside the box.
Configuration read_configuration(const std::string& path);
void write_packing(const std::string& path, bool overwrite, const Params& p, const Box& box,
                   const Particles& particles);

}  // namespace thicken
