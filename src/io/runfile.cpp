#include "thicken/runfile.hpp"
#include "thicken/info.hpp"
#include "thicken/invocation.hpp"
#include "thicken/observables.hpp"
#include "thicken/packing.hpp"
#include "thicken/parameter_table.hpp"
#include "h5.hpp"
#include <algorithm>
#include <cmath>
#include <ctime>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <sys/stat.h>
#include <tuple>
#include <unistd.h>

namespace thicken {

namespace {

void ensure(herr_t status, const std::string& what) { h5::ensure<RunFileError>(status, what); }
hid_t ensure_id(hid_t id, const std::string& what) { return h5::ensure_id<RunFileError>(id, what); }
// A failed write of the run file: what failed, and the OS's reason where HDF5 recorded one.
RunFileError write_error(const std::string& path, const std::string& what = "") {
  const std::string os = h5::os_error();
  return RunFileError("cannot write '" + path + "'" + (what.empty() ? "" : ": " + what) + (os.empty() ? "" : ": " + os) +
                      " (disk full, or over a file-size limit?)");
}
template <class T>
void attr(hid_t obj, const char* name, const T& v) {
  h5::write_attr<RunFileError>(obj, name, v);
}
template <class T>
void dataset(hid_t loc, const char* name, const std::vector<T>& v, hsize_t cols = 1) {
  h5::write_dataset<RunFileError>(loc, name, v, cols);
}
template <class T>
std::vector<T> read_dataset(hid_t loc, const char* name, hsize_t* cols = nullptr) {
  return h5::read_dataset<RunFileError, T>(loc, name, cols);
}
double read_attr(hid_t obj, const char* name) { return h5::read_attr<RunFileError>(obj, name); }
std::string read_text_attr(hid_t obj, const char* name) { return h5::read_text_attr<RunFileError>(obj, name); }
using h5::exists;
using h5::flat;

// Whether `path` (relative, every prefix a group) exists below loc.
bool exists_in(hid_t loc, const std::string& path) {
  for (std::size_t k = path.find('/');; k = path.find('/', k + 1)) {
    if (H5Lexists(loc, path.substr(0, k).c_str(), H5P_DEFAULT) <= 0) return false;
    if (k == std::string::npos) return true;
  }
}

// An empty, extendible /timeseries column (chunks of 1024 rows).
h5::Id create_column(hid_t group, const char* name) {
  hsize_t dims = 0, maxdims = H5S_UNLIMITED, chunk = 1024;
  const h5::Id sp(H5Screate_simple(1, &dims, &maxdims));
  const h5::Id pl(H5Pcreate(H5P_DATASET_CREATE));
  H5Pset_chunk(pl, 1, &chunk);
  // Counts are int64 in the file; they are written (and read) through doubles, which HDF5 converts.
  const hid_t type = timeseries_integer(name) ? H5T_STD_I64LE : H5T_NATIVE_DOUBLE;
  h5::Id d(H5Dcreate2(group, name, type, sp, H5P_DEFAULT, pl, H5P_DEFAULT));
  const char* unit = timeseries_unit(name);
  if (d.valid() && *unit) attr(d, "units", std::string(unit));
  return d;
}

// Rebuilds a run file damaged after its checkpoint from the part the checkpoint counts: the
// root attributes, /parameters, the first keep.rows rows of every column and the snapshots
// below keep.snapshots, copied into a new file that replaces it (the damaged one becomes
// <path>.damaged). False, leaving everything as it was, when that part is not readable or
// the file belongs to another run.
bool salvage(const std::string& path, const RunFileAppend& keep) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const std::string tmp = path + ".salvage";
  h5::Id src(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!src.valid()) return false;
  h5::Id dst(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT));
  bool ok = dst.valid();
  try {
    ok = ok && read_text_attr(src, "run_id") == keep.run_id;
    if (ok) attr(dst, "run_id", keep.run_id);
    ok = ok && H5Ocopy(src, "parameters", dst, "parameters", H5P_DEFAULT, H5P_DEFAULT) >= 0;
    // The starts of the run so far; an unreadable history is left behind, not fatal.
    if (ok && H5Lexists(src, "provenance", H5P_DEFAULT) > 0)
      H5Ocopy(src, "provenance", dst, "provenance", H5P_DEFAULT, H5P_DEFAULT);
    const h5::Id ts(ok ? H5Gopen2(src, "timeseries", H5P_DEFAULT) : -1);
    const h5::Id to(ok ? H5Gcreate2(dst, "timeseries", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT) : -1);
    H5G_info_t info{};
    ok = ts.valid() && to.valid() && H5Gget_info(ts, &info) >= 0;
    const hsize_t rows = static_cast<hsize_t>(keep.rows), start = 0;
    std::vector<double> v(rows);
    for (hsize_t k = 0; ok && k < info.nlinks; ++k) {
      char name[256];
      ok = H5Lget_name_by_idx(ts, ".", H5_INDEX_NAME, H5_ITER_INC, k, name, sizeof name, H5P_DEFAULT) >= 0;
      const h5::Id in(ok ? H5Dopen2(ts, name, H5P_DEFAULT) : -1);
      const h5::Id out = in.valid() ? create_column(to, name) : h5::Id();
      const h5::Id fs(in.valid() ? H5Dget_space(in) : -1);
      hsize_t n = 0;
      ok = out.valid() && fs.valid() && H5Sget_simple_extent_dims(fs, &n, nullptr) == 1 && n >= rows;
      if (ok && rows > 0) {
        const h5::Id ms(H5Screate_simple(1, &rows, nullptr));
        ok = H5Sselect_hyperslab(fs, H5S_SELECT_SET, &start, nullptr, &rows, nullptr) >= 0 &&
             H5Dread(in, H5T_NATIVE_DOUBLE, ms, fs, H5P_DEFAULT, v.data()) >= 0 &&
             H5Dset_extent(out, &rows) >= 0 &&
             H5Dwrite(out, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) >= 0;
      }
    }
    const h5::Id snaps(ok ? H5Gopen2(src, "snapshots", H5P_DEFAULT) : -1);
    const h5::Id copy(snaps.valid() ? H5Gcreate2(dst, "snapshots", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT) : -1);
    ok = copy.valid();
    for (int k = 0; ok && k < keep.snapshots; ++k)
      ok = H5Ocopy(snaps, std::to_string(k).c_str(), copy, std::to_string(k).c_str(), H5P_DEFAULT, H5P_DEFAULT) >= 0;
  } catch (const RunFileError&) {
    ok = false;
  }
  src.close();
  ok = dst.valid() && dst.close() >= 0 && ok;
  ok = ok && std::rename(path.c_str(), (path + ".damaged").c_str()) == 0;
  ok = ok && std::rename(tmp.c_str(), path.c_str()) == 0;
  if (!ok) std::remove(tmp.c_str());
  return ok;
}

// /parameters/units: a text attribute per numeric parameter, its unit ("1": dimensionless).
// HDF5 attributes cannot carry attributes of their own, hence the group.
void write_parameter_units(hid_t parameters) {
  const bool have = H5Lexists(parameters, "units", H5P_DEFAULT) > 0;
  const h5::Id u(ensure_id(have ? H5Gopen2(parameters, "units", H5P_DEFAULT)
                                  : H5Gcreate2(parameters, "units", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                             "create group parameters/units"));
  for (const ParamSpec& s : parameter_table())
    if (s.stored && is_number(s)) attr(u, s.name, std::string(*s.unit ? s.unit : "1"));
  const std::pair<const char*, const char*> constants[] = {{"sigma0", "F0/a_s"}, {"eta0", "F0 t0/a_s^2"}, {"l_z", "a_s"}};
  for (const auto& [name, unit] : constants) attr(u, name, std::string(unit));
}

// /provenance/<k>: how the k-th start of the run was made (0: its creation, then each restart):
// the command line, the options files with their contents, host, directory, rank count, build.
void write_provenance(hid_t file, int ranks, const std::string& time) {
  const h5::Id top(ensure_id(H5Lexists(file, "provenance", H5P_DEFAULT) > 0
                                 ? H5Gopen2(file, "provenance", H5P_DEFAULT)
                                 : H5Gcreate2(file, "provenance", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                             "create group provenance"));
  H5G_info_t info{};
  H5Gget_info(top, &info);
  const std::string name = std::to_string(info.nlinks);
  const h5::Id g(ensure_id(H5Gcreate2(top, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                           "create group provenance/" + name));
  char host[256] = "", dir[4096] = "";
  gethostname(host, sizeof host - 1);
  if (!getcwd(dir, sizeof dir)) dir[0] = '\0';
  attr(g, "command_line", invocation_text());
  attr(g, "time", time);
  attr(g, "host", std::string(host));
  attr(g, "working_directory", std::string(dir));
  attr(g, "ranks", static_cast<std::int64_t>(ranks));
  attr(g, "code_version", code_version());
  attr(g, "code_build", code_build());
  const std::vector<std::string> files = options_files();
  for (std::size_t k = 0; k < files.size(); ++k) {
    std::ifstream in(files[k]);
    std::stringstream text;
    text << in.rdbuf();
    const std::string key = "options_file_" + std::to_string(k + 1);
    attr(g, key.c_str(), files[k]);
    attr(g, (key + "_contents").c_str(), text.str());
  }
}

// /snapshot_index attributes `order` (the /snapshots group names in snapshot order,
// variable-length strings: "10" sorts before "2" as text) and `strains` (float64, the same
// order), rewritten with every snapshot. A group of its own, so that these frequent writes
// touch neither /snapshots nor the root group; `fresh` (a reopened file, which a write cut
// short may have left damaged there) replaces it.
void write_snapshot_index(hid_t file, const std::vector<XdmfSnapshot>& list, bool fresh) {
  const bool have = H5Lexists(file, "snapshot_index", H5P_DEFAULT) > 0;
  if (have && fresh && H5Ldelete(file, "snapshot_index", H5P_DEFAULT) < 0)
    throw RunFileError("HDF5: cannot replace /snapshot_index");
  const h5::Id g(ensure_id(have && !fresh ? H5Gopen2(file, "snapshot_index", H5P_DEFAULT)
                                          : H5Gcreate2(file, "snapshot_index", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                           "create group snapshot_index"));
  std::vector<std::string> names;
  std::vector<const char*> text;
  std::vector<double> strains;
  for (const XdmfSnapshot& x : list) names.push_back(std::to_string(x.index)), strains.push_back(x.strain);
  for (const std::string& n : names) text.push_back(n.c_str());
  const hsize_t n = list.size();
  const h5::Id sp(n ? H5Screate_simple(1, &n, nullptr) : H5Screate(H5S_NULL));
  const h5::Id t(H5Tcopy(H5T_C_S1));
  H5Tset_size(t, H5T_VARIABLE);
  H5Tset_cset(t, H5T_CSET_UTF8);
  bool ok = true;
  for (const auto& [name, type, data] : {std::tuple<const char*, hid_t, const void*>{"order", t, text.data()},
                                         {"strains", H5T_NATIVE_DOUBLE, strains.data()}}) {
    if (H5Aexists(g, name) > 0) H5Adelete(g, name);
    const h5::Id a(H5Acreate2(g, name, type, sp, H5P_DEFAULT, H5P_DEFAULT));
    ok = ok && a.valid() && (n == 0 || H5Awrite(a, type, data) >= 0);
  }
  if (!ok) throw RunFileError("HDF5: cannot write the attributes of /snapshot_index");
}

std::string new_run_id() {
  std::random_device rd;
  const std::uint64_t v = (static_cast<std::uint64_t>(rd()) << 32) ^ rd() ^
                          static_cast<std::uint64_t>(std::time(nullptr)) ^
                          (static_cast<std::uint64_t>(getpid()) << 16);
  char buf[20];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

}  // namespace

void write_parameter_attributes(hid_t g, const Params& p, int ranks) {
  for (const ParamSpec& s : parameter_table()) {
    if (!s.stored) continue;
    if (is_integer(s)) attr(g, s.name, static_cast<std::int64_t>(value_number(s, p)));
    else if (is_number(s)) attr(g, s.name, value_number(s, p));
    else attr(g, s.name, value_text(s, p));
  }
  attr(g, "ranks", static_cast<std::int64_t>(ranks));
  attr(g, "eta0", kEta0);
  attr(g, "l_z", 1.0);
  // The unit of `stress` and of every stress in the file; files without it are in F0/a_s.
  attr(g, "sigma0", kStressUnit);
  attr(g, "stress_unit", std::string(kStressUnitName));
  attr(g, "code_version", code_version());
  attr(g, "code_build", code_build());
}

Params read_parameter_attributes(hid_t g, std::vector<std::string>* names) {
  Params p;
  if (names) names->clear();
  for (const ParamSpec& s : parameter_table()) {
    if (!s.stored) continue;
    // A file written before the entry's rename stores it under its former name.
    const char* name =
        s.former_name && H5Aexists(g, s.name) <= 0 && H5Aexists(g, s.former_name) > 0 ? s.former_name : s.name;
    if (s.absent_means_default && H5Aexists(g, name) <= 0) {
      if (names) names->push_back("");  // not in the file, nor in its checkpoint's hash
      continue;
    }
    if (names) names->push_back(name);
    if (is_number(s)) {
      set_number(s, p, read_attr(g, name));
      continue;
    }
    try {
      set_value(s, p, read_text_attr(g, name));
    } catch (const std::invalid_argument& e) {
      throw RunFileError(std::string("parameter '") + s.name + "': " + e.what());
    }
  }
  return p;
}

std::vector<std::pair<std::string, std::string>> parameter_values(const Params& p) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const ParamSpec& s : parameter_table())
    if (s.stored) out.emplace_back(s.name, value_text(s, p));
  return out;
}

std::vector<ParameterDifference> differing_parameters(const Params& a, const Params& b) {
  const auto va = parameter_values(a), vb = parameter_values(b);
  std::vector<ParameterDifference> out;
  for (std::size_t k = 0; k < va.size(); ++k)
    if (va[k].second != vb[k].second) out.push_back({va[k].first, va[k].second, vb[k].second});
  return out;
}

RunFile::RunFile(const std::string& path, bool overwrite) {
  if (!overwrite && exists(path))
    throw RunFileError("'" + path + "' exists; refusing to overwrite it (give -force to replace it, "
                       "or another -output)");
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  file_ = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file_ < 0) {
    const std::string os = h5::os_error();
    throw RunFileError("cannot create '" + path + "' (" + (os.empty() ? "directory missing or not writable?" : os) + ")");
  }
  {
    const h5::Id ts(ensure_id(H5Gcreate2(file_, "timeseries", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                              "create group timeseries"));
    attr(ts, "stress_unit", std::string(kStressUnitName));
    const h5::Id snaps(ensure_id(H5Gcreate2(file_, "snapshots", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                                 "create group snapshots"));
  }
  run_id_ = new_run_id();
  attr(file_, "run_id", run_id_);
  attr(file_, "unit_system", std::string(kUnitSystem));
  path_ = path;
  set_state("running");
}

RunFile::RunFile(const std::string& path, const RunFileAppend& keep) {
  try {
    reopen(path, keep);
  } catch (const RunFileError& err) {
    if (!salvage(path, keep)) throw;
    std::fprintf(stderr, "thicken: warning: %s; rebuilt it from the %lld rows and %d snapshots of the "
                 "checkpoint (the damaged file is kept as %s.damaged)\n",
                 err.what(), static_cast<long long>(keep.rows), keep.snapshots, path.c_str());
    reopen(path, keep);
  }
}

void RunFile::reopen(const std::string& path, const RunFileAppend& keep) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  if (!exists(path)) throw RunFileError("run file '" + path + "' does not exist: cannot continue the run");
  file_ = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  if (file_ < 0) throw RunFileError("cannot open '" + path + "' for appending (damaged or not writable?)");
  auto fail = [&](const std::string& why) {
    close_file();
    throw RunFileError(path + ": " + why);
  };
  try {
    run_id_ = read_text_attr(file_, "run_id");
  } catch (const RunFileError&) {
    fail("no run_id attribute: not a run file of this version");
  }
  if (run_id_ != keep.run_id)
    fail("run_id " + run_id_ + " differs from the checkpoint's " + keep.run_id +
         ": the file belongs to another run (overwritten with -force?)");
  // An analysis describes the rows it was computed on, which the continued run changes.
  if (H5Lexists(file_, "analysis", H5P_DEFAULT) > 0 && H5Ldelete(file_, "analysis", H5P_DEFAULT) < 0)
    fail("cannot remove /analysis, which the continued run makes stale");
  H5G_info_t info;
  const hsize_t rows = static_cast<hsize_t>(keep.rows);
  {
    const h5::Id g(H5Gopen2(file_, "timeseries", H5P_DEFAULT));
    if (!g.valid()) fail("no /timeseries group");
    for (auto& [name, d] : series_) H5Dclose(d);  // of an attempt on a damaged file
    series_.clear();
    columns_.clear();
    H5Gget_info(g, &info);
    for (hsize_t k = 0; k < info.nlinks; ++k) {
      char name[256];
      H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, k, name, sizeof name, H5P_DEFAULT);
      const hid_t d = H5Dopen2(g, name, H5P_DEFAULT);
      if (d < 0) fail(std::string("/timeseries/") + name + " unreadable");
      series_[name] = d;
      columns_.push_back(name);
      hsize_t n = 0;
      H5Sget_simple_extent_dims(h5::Id(H5Dget_space(d)), &n, nullptr);
      if (n < rows)
        fail("/timeseries/" + std::string(name) + " has " + std::to_string(n) + " rows, the checkpoint " +
             std::to_string(rows) + ": the file lost rows and cannot be continued without a gap");
      if (H5Dset_extent(d, &rows) < 0) fail(std::string("cannot truncate /timeseries/") + name);
    }
  }
  if (rows > 0 && columns_.empty()) fail("/timeseries is empty, the checkpoint recorded rows");
  rows_ = written_ = rows;
  {
    const h5::Id snaps(H5Gopen2(file_, "snapshots", H5P_DEFAULT));
    if (!snaps.valid()) fail("no /snapshots group");
    H5Gget_info(snaps, &info);
    if (info.nlinks < static_cast<hsize_t>(keep.snapshots))
      fail("has " + std::to_string(info.nlinks) + " snapshots, the checkpoint " + std::to_string(keep.snapshots));
    for (hsize_t k = keep.snapshots; k < info.nlinks; ++k)
      if (H5Ldelete(snaps, std::to_string(k).c_str(), H5P_DEFAULT) < 0)
        fail("cannot remove snapshot " + std::to_string(k) + " written after the checkpoint");
    for (int k = 0; k < keep.snapshots; ++k) {  // what the XDMF sidecar lists
      const h5::Id g(H5Gopen2(snaps, std::to_string(k).c_str(), H5P_DEFAULT));
      if (!g.valid()) fail("snapshot " + std::to_string(k) + " unreadable");
      XdmfSnapshot x{k, static_cast<long>(read_dataset<std::int64_t>(g, "id").size()), read_attr(g, "strain")};
      x.Lx = read_attr(g, "Lx"), x.Ly = read_attr(g, "Ly"), x.le_offset = read_attr(g, "le_offset");
      x.segments = exists_in(g, "contacts/segment");
      x.contacts = x.segments ? static_cast<long>(read_dataset<double>(g, "contacts/fn").size()) : 0;
      xdmf_.push_back(x);
    }
  }
  write_snapshot_index(file_, xdmf_, true);
  snapshots_ = keep.snapshots;
  path_ = path;
  set_state("running");
}

RunFile::~RunFile() { close_file(); }

herr_t RunFile::close_file() {
  try {
    write_pending();  // rows a normal end has flushed already; on an error path, what can be
  } catch (const RunFileError&) {
  }
  for (auto& [name, d] : series_) H5Dclose(d);
  series_.clear();
  const herr_t status = file_ >= 0 ? H5Fclose(file_) : 0;
  file_ = -1;
  return status;
}

void RunFile::write_parameters(const Params& p, int ranks) {
  const bool reopened = H5Lexists(file_, "parameters", H5P_DEFAULT) > 0;
  const h5::Id g(ensure_id(reopened ? H5Gopen2(file_, "parameters", H5P_DEFAULT)
                                    : H5Gcreate2(file_, "parameters", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                           "open or create group parameters"));
  write_parameter_attributes(g, p, ranks);
  write_parameter_units(g);
  std::time_t now = std::time(nullptr);
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  attr(g, reopened ? "restart_time" : "start_time", std::string(buf));
  write_provenance(file_, ranks, buf);
}

void RunFile::append_row(const std::vector<std::pair<const char*, double>>& row) {
  if (columns_.empty()) {
    const h5::Id g(H5Gopen2(file_, "timeseries", H5P_DEFAULT));
    for (const auto& [name, v] : row) {
      series_[name] = ensure_id(create_column(g, name).release(), std::string("create dataset timeseries/") + name);
      columns_.push_back(name);
    }
  }
  if (row.size() != columns_.size())
    throw RunFileError(path_ + ": a time-series row of " + std::to_string(row.size()) + " columns, the file has " +
                       std::to_string(columns_.size()));
  // Which column each entry of the row fills: found by name once, then checked by pointer
  // (the names are the same literals from row to row), and found again if one differs.
  bool same = row_names_.size() == row.size();
  for (std::size_t k = 0; same && k < row.size(); ++k) same = row[k].first == row_names_[k];
  if (!same) {
    row_names_.clear();
    row_column_.clear();
    for (const auto& [name, v] : row) {
      const auto it = std::find(columns_.begin(), columns_.end(), name);
      if (it == columns_.end()) throw RunFileError(path_ + ": no time-series column " + name);
      row_names_.push_back(name);
      row_column_.push_back(static_cast<std::size_t>(it - columns_.begin()));
    }
  }
  pending_.resize(columns_.size());
  for (std::size_t k = 0; k < row.size(); ++k) pending_[row_column_[k]].push_back(row[k].second);
  ++rows_;
  if (rows_ - written_ >= kRowsPerWrite) write_pending();
}

void RunFile::write_pending() {
  const hsize_t n = rows_ - written_;
  if (n == 0 || file_ < 0) return;
  const h5::Id ms(H5Screate_simple(1, &n, nullptr));
  for (std::size_t k = 0; k < columns_.size(); ++k) {
    const hid_t d = series_.at(columns_[k]);
    ensure(H5Dset_extent(d, &rows_), "extend dataset timeseries/" + columns_[k]);
    const h5::Id fs(H5Dget_space(d));
    H5Sselect_hyperslab(fs, H5S_SELECT_SET, &written_, nullptr, &n, nullptr);
    ensure(H5Dwrite(d, H5T_NATIVE_DOUBLE, ms, fs, H5P_DEFAULT, pending_[k].data()),
           "append to dataset timeseries/" + columns_[k]);
    pending_[k].clear();
  }
  written_ = rows_;
}

namespace {

// Which rows of a snapshot's datasets this process writes: its particles at `particle_rows`
// of `particles` (empty: rows 0, 1, ... in order) and its contacts from `contact_first` of
// `contacts`. One process writing everything is the serial case.
struct SnapshotRows {
  hsize_t particles = 0, contacts = 0, contact_first = 0;
  std::vector<hsize_t> particle_rows;
  hid_t transfer = H5P_DEFAULT;  // collective MPI-IO transfer in the parallel case
};

// Creates `name` as total × cols (1-D for cols = 1) with its `units` attribute (collectively:
// each process writes the same one) and writes this process's rows of it.
template <class T>
void write_rows(hid_t loc, const char* name, const char* unit, const std::vector<T>& v, hsize_t cols, hsize_t total,
                const std::vector<hsize_t>* rows, hsize_t first, hid_t transfer) {
  const hsize_t dims[2] = {total, cols};
  const h5::Id fs(H5Screate_simple(cols == 1 ? 1 : 2, dims, nullptr));
  const h5::Id d(H5Dcreate2(loc, name, h5::native<T>(), fs, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  const hsize_t n = v.size() / cols, count = v.size();
  const h5::Id ms(H5Screate_simple(1, &count, nullptr));
  if (n == 0) {
    H5Sselect_none(fs);
    H5Sselect_none(ms);
  } else if (rows) {
    std::vector<hsize_t> at;  // (row, column) of each value, in the order of v
    for (hsize_t r = 0; r < n; ++r)
      for (hsize_t c = 0; c < cols; ++c) {
        at.push_back((*rows)[r]);
        if (cols > 1) at.push_back(c);
      }
    H5Sselect_elements(fs, H5S_SELECT_SET, count, at.data());
  } else {
    const hsize_t start[2] = {first, 0}, size[2] = {n, cols};
    H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, nullptr, size, nullptr);
  }
  // An empty dataset has no storage to write to (every rank knows `total`, so all skip alike).
  const bool ok =
      d.valid() && (total == 0 || H5Dwrite(d, h5::native<T>(), ms, fs, transfer, v.empty() ? nullptr : v.data()) >= 0);
  if (!ok) throw RunFileError(std::string("HDF5: cannot write dataset '") + name + "'");
  attr(d, "units", std::string(unit));
}

// A snapshot's contact datasets: the contacts this process counts (domain.hpp), each also as
// a line from i to the nearest image of j (ParaView's force network, nodes numbered from
// 2 · first_row), and per owned particle the net contact force (normal + sliding) and the
// number of contacts. F on i = −|F^n| n + F^t with n from i to the nearest image of j.
struct SnapshotContacts {
  std::vector<std::int64_t> i, j, sliding, rolling, segment_nodes;
  std::vector<double> delta, fn, mu_r, mu_s, contact_count;
  std::vector<Vec2> ft, fr, xi_t, xi_r, segment, contact_force;
};

SnapshotContacts snapshot_contacts(const State& s, const Evaluation* e, hsize_t first_row) {
  const Particles& p = s.particles;
  const int n = p.owned();
  SnapshotContacts c;
  c.contact_force.assign(n, Vec2::Zero());
  c.contact_count.assign(n, 0.0);
  if (!e) return c;
  for (const ContactRecord& r : e->forces.contacts) {
    const Pair& q = s.pairs.pairs()[r.pair];
    const Vec2 d = s.box.separation(p.pos[q.i], p.pos[q.j]).d;
    const Vec2 F = -r.fn * d.normalized() + r.Ft;
    if (q.i < n) c.contact_force[q.i] += F, c.contact_count[q.i] += 1;
    if (q.j < n) c.contact_force[q.j] -= F, c.contact_count[q.j] += 1;
    if (!counted_here(p, q)) continue;
    c.i.push_back(p.id[q.i]);
    c.j.push_back(p.id[q.j]);
    c.delta.push_back(r.delta);
    c.fn.push_back(r.fn);
    c.ft.push_back(r.Ft);
    c.fr.push_back(r.Fr);
    c.xi_t.push_back(r.xi_t);
    c.xi_r.push_back(r.xi_r);
    c.mu_r.push_back(r.mu_r);
    c.mu_s.push_back(r.mu_s);
    c.sliding.push_back(r.sliding_capped);
    c.rolling.push_back(r.rolling_capped);
    c.segment.push_back(p.pos[q.i]);
    c.segment.push_back(p.pos[q.i] + d);
    const auto node = static_cast<std::int64_t>(2 * (first_row + c.i.size() - 1));
    c.segment_nodes.push_back(node);
    c.segment_nodes.push_back(node + 1);
  }
  return c;
}

// /snapshots/<k> for the owned particles of s and the contacts it counts (domain.hpp): the
// whole system when s is one rank's or a gathered state. Velocities are lab-frame: U = Ũ + γ̇ y x̂,
// Ω = W̃ − γ̇/2 (ẑ out of the plane, flow along x).
void write_snapshot_group(hid_t file, int k, const State& s, const Evaluation* e, const SnapshotRows& rows) {
  const std::string name = "snapshots/" + std::to_string(k);
  const h5::Id g(ensure_id(H5Gcreate2(file, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "create group " + name));
  const Particles& p = s.particles;
  const int n = p.owned();
  const double rate = e ? e->rate : 0.0;
  attr(g, "strain", s.box.strain);
  attr(g, "time", s.time);
  attr(g, "step", static_cast<std::int64_t>(s.step));
  attr(g, "shear_rate", rate);
  attr(g, "Lx", s.box.Lx);
  attr(g, "Ly", s.box.Ly);
  attr(g, "le_offset", s.box.offset());
  std::vector<Vec2> U(n);
  std::vector<double> omega(n);
  for (int i = 0; i < n; ++i) {
    U[i] = p.U[i] + Box::affine_velocity(p.pos[i], rate);
    omega[i] = p.W[i] + affine_omega(rate);
  }
  const SnapshotContacts c = snapshot_contacts(s, e, rows.contact_first);
  const std::vector<hsize_t>* at = rows.particle_rows.empty() ? nullptr : &rows.particle_rows;
  auto particles = [&](const char* what, const auto& v, hsize_t cols, const char* unit) {
    write_rows(g, what, unit, v, cols, rows.particles, at, 0, rows.transfer);
  };
  particles("id", std::vector<std::int64_t>(p.id.begin(), p.id.begin() + n), 1, "1");
  particles("position", flat(std::vector<Vec2>(p.pos.begin(), p.pos.begin() + n)), 2, "a_s");
  particles("radius", std::vector<double>(p.radius.begin(), p.radius.begin() + n), 1, "a_s");
  particles("orientation", std::vector<double>(p.psi.begin(), p.psi.begin() + n), 1, "rad");
  particles("velocity", flat(U), 2, "a_s/t0");
  particles("omega", omega, 1, "1/t0");
  particles("contact_force", flat(c.contact_force), 2, "F0");
  particles("contact_count", c.contact_count, 1, "1");
  const h5::Id cg(ensure_id(H5Gcreate2(g, "contacts", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                            "create group " + name + "/contacts"));
  auto contacts = [&](const char* what, const auto& v, hsize_t cols, const char* unit) {
    write_rows(cg, what, unit, v, cols, rows.contacts, nullptr, rows.contact_first, rows.transfer);
  };
  contacts("i", c.i, 1, "1");
  contacts("j", c.j, 1, "1");
  contacts("delta", c.delta, 1, "a_s");
  contacts("fn", c.fn, 1, "F0");
  contacts("ft", flat(c.ft), 2, "F0");
  contacts("fr", flat(c.fr), 2, "F0");
  contacts("xi_t", flat(c.xi_t), 2, "a_s");
  contacts("xi_r", flat(c.xi_r), 2, "a_s");
  contacts("mu_r", c.mu_r, 1, "1");
  contacts("mu_s", c.mu_s, 1, "1");
  contacts("sliding", c.sliding, 1, "1");
  contacts("rolling", c.rolling, 1, "1");
  contacts("segment_nodes", c.segment_nodes, 2, "1");
  write_rows(cg, "segment", "a_s", flat(c.segment), 2, 2 * rows.contacts, nullptr, 2 * rows.contact_first,
             rows.transfer);
}

}  // namespace

void RunFile::write_snapshot(const State& s, const Evaluation* e) {
  SnapshotRows rows;
  rows.particles = static_cast<hsize_t>(s.particles.owned());
  rows.contacts = e ? e->forces.contacts.size() : 0;
  write_snapshot_group(file_, snapshots_, s, e, rows);
  record_snapshot(xdmf_entry(s, static_cast<long>(rows.contacts)));
}

void RunFile::suspend() {
  write_pending();
  if (close_file() < 0) throw write_error(path_, "closing it failed");
}

void RunFile::resume() {
  file_ = ensure_id(H5Fopen(path_.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), "reopen " + path_);
  const h5::Id g(ensure_id(H5Gopen2(file_, "timeseries", H5P_DEFAULT), "open group timeseries"));
  for (const std::string& c : columns_) series_[c] = ensure_id(H5Dopen2(g, c.c_str(), H5P_DEFAULT), "open timeseries/" + c);
}

long write_snapshot_collective(const std::string& path, int k, MPI_Comm comm, const State& s, const Evaluation* e) {
  const Particles& p = s.particles;
  SnapshotRows rows;
  long long mine[2] = {p.owned(), 0}, first = 0;
  if (e)
    for (const ContactRecord& r : e->forces.contacts) mine[1] += counted_here(p, s.pairs.pairs()[r.pair]);
  long long total[2];
  MPI_Allreduce(mine, total, 2, MPI_LONG_LONG, MPI_SUM, comm);
  MPI_Exscan(&mine[1], &first, 1, MPI_LONG_LONG, MPI_SUM, comm);
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  rows.particles = static_cast<hsize_t>(total[0]);
  rows.contacts = static_cast<hsize_t>(total[1]);
  rows.contact_first = rank == 0 ? 0 : static_cast<hsize_t>(first);
  for (int i = 0; i < p.owned(); ++i) rows.particle_rows.push_back(static_cast<hsize_t>(p.id[i]));  // ids are rows
  const h5::Id access(H5Pcreate(H5P_FILE_ACCESS));
  H5Pset_fapl_mpio(access, comm, MPI_INFO_NULL);
  // Not an h5::Id: after a failed write it must stay open (below).
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, access);
  const h5::Id transfer(H5Pcreate(H5P_DATASET_XFER));
  H5Pset_dxpl_mpio(transfer, H5FD_MPIO_COLLECTIVE);
  rows.transfer = transfer;
  try {
    if (file < 0) throw RunFileError("cannot open it with MPI-IO");
    write_snapshot_group(file, k, s, e, rows);
  } catch (const RunFileError& err) {
    // This rank has left the sequence of collective calls that the others may still be in:
    // any further collective (closing the file, agreeing on the outcome) could pair with one
    // of theirs and hang. The caller ends the job (MPI_Abort), the other ranks with it.
    throw write_error(path, err.what());
  }
  std::string error;
  if (H5Fclose(file) < 0) error = write_error(path, "closing it failed").what();
  int failed = error.empty() ? 0 : 1;
  MPI_Allreduce(MPI_IN_PLACE, &failed, 1, MPI_INT, MPI_MAX, comm);
  if (failed) throw RunFileError(error.empty() ? "cannot write '" + path + "': not closed on another rank" : error);
  return static_cast<long>(total[1]);
}

XdmfSnapshot xdmf_entry(const State& s, long contacts) {
  const long n = s.particles.owned();
  return {-1, n, s.box.strain, contacts, true, s.box.Lx, s.box.Ly, s.box.offset()};
}

void RunFile::record_snapshot(XdmfSnapshot entry) {
  entry.index = snapshots_;
  xdmf_.push_back(entry);
  ++snapshots_;
  write_snapshot_index(file_, xdmf_, false);
  // The sidecar is a convenience: failing to write it must not stop a run.
  const std::string stem = path_.size() > 3 && path_.compare(path_.size() - 3, 3, ".h5") == 0
                               ? path_.substr(0, path_.size() - 3) : path_;
  try {
    write_xdmf(stem + ".xdmf", path_, xdmf_);
  } catch (const std::exception& err) {
    std::fprintf(stderr, "thicken: warning: XDMF sidecar not written: %s\n", err.what());
  }
}

void RunFile::set_state(const std::string& state, const std::string& message) {
  attr(file_, "state", state);
  attr(file_, "state_message", message);
}

void RunFile::flush() {
  write_pending();
  if (H5Fflush(file_, H5F_SCOPE_GLOBAL) < 0) throw write_error(path_);
}

namespace {

Configuration read_text_configuration(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw RunFileError("cannot open '" + path + "'");
  Configuration c;
  std::string line;
  int lineno = 0;
  bool have_box = false;
  auto where = [&] { return path + ":" + std::to_string(lineno) + ": "; };
  while (std::getline(in, line)) {
    ++lineno;
    if (auto h = line.find('#'); h != std::string::npos) line.erase(h);
    std::istringstream ls(line);
    std::vector<double> v;
    std::string tok;
    while (ls >> tok) {
      try {
        std::size_t used = 0;
        v.push_back(std::stod(tok, &used));
        if (used != tok.size()) throw std::invalid_argument(tok);
      } catch (const std::exception&) {
        throw RunFileError(where() + "'" + tok + "' is not a number");
      }
      if (!std::isfinite(v.back())) throw RunFileError(where() + "non-finite value '" + tok + "'");
    }
    if (v.empty()) continue;
    if (!have_box) {
      if (v.size() != 2 || v[0] <= 0 || v[1] <= 0)
        throw RunFileError(where() + "expected the box size 'L_x L_y' (two positive numbers)");
      c.box.Lx = v[0];
      c.box.Ly = v[1];
      have_box = true;
      continue;
    }
    if (v.size() != 3) throw RunFileError(where() + "expected 'x y radius' (3 columns), got " + std::to_string(v.size()));
    if (v[2] <= 0) throw RunFileError(where() + "radius must be positive");
    if (v[0] < 0 || v[0] >= c.box.Lx || v[1] < 0 || v[1] >= c.box.Ly)
      throw RunFileError(where() + "particle outside the box [0, L_x) x [0, L_y)");
    const int k = c.particles.size();
    c.particles.resize(k + 1);
    c.particles.id[k] = k;
    c.particles.pos[k] = Vec2(v[0], v[1]);
    c.particles.radius[k] = v[2];
    c.source_line.push_back(lineno);
  }
  if (!have_box) throw RunFileError(path + ": no box line 'L_x L_y' found");
  if (c.particles.size() < 2) throw RunFileError(path + ": fewer than 2 particles");
  return c;
}

Configuration read_h5_configuration(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const h5::Id f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!f.valid()) throw RunFileError("cannot open '" + path + "' as HDF5");
  Configuration c;
  try {
    const h5::Id snaps(H5Gopen2(f, "snapshots", H5P_DEFAULT));
    if (!snaps.valid()) throw RunFileError("no /snapshots group");
    H5G_info_t info;
    H5Gget_info(snaps, &info);
    if (info.nlinks == 0) throw RunFileError("no snapshot");
    const std::string last = std::to_string(info.nlinks - 1);
    const h5::Id g(H5Gopen2(snaps, last.c_str(), H5P_DEFAULT));
    if (!g.valid()) throw RunFileError("snapshot " + last + " missing");
    c.box.Lx = read_attr(g, "Lx");
    c.box.Ly = read_attr(g, "Ly");
    c.box.strain = 0;  // a new run starts unsheared; restart is a separate path
    auto id = read_dataset<long long>(g, "id");
    hsize_t cols = 0;
    auto pos = read_dataset<double>(g, "position", &cols);
    auto radius = read_dataset<double>(g, "radius");
    auto psi = read_dataset<double>(g, "orientation");
    if (cols != 2 || pos.size() != 2 * id.size() || radius.size() != id.size() || psi.size() != id.size())
      throw RunFileError("inconsistent particle datasets");
    c.particles.resize(static_cast<int>(id.size()));
    for (std::size_t k = 0; k < id.size(); ++k) {
      c.particles.id[k] = id[k];
      c.particles.pos[k] = Vec2(pos[2 * k], pos[2 * k + 1]);
      c.particles.radius[k] = radius[k];
      c.particles.psi[k] = psi[k];
    }
  } catch (const RunFileError& e) {
    throw RunFileError(path + ": " + e.what());
  }
  return c;
}

bool is_hdf5(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  return H5Fis_hdf5(path.c_str()) > 0;
}

}  // namespace

Configuration read_configuration(const std::string& path) {
  if (!exists(path)) throw RunFileError("configuration file '" + path + "' does not exist");
  Configuration c = is_hdf5(path) ? read_h5_configuration(path) : read_text_configuration(path);
  const auto& p = c.particles;
  for (int i = 0; i < p.size(); ++i)
    if (!(p.radius[i] > 0) || !p.pos[i].allFinite())
      throw RunFileError(path + ": particle " + std::to_string(i) + " has a bad radius or position");
  const double a_max = *std::max_element(p.radius.begin(), p.radius.end());
  if (c.box.Lx <= 2 * (2 * a_max + 0.3) || c.box.Ly <= 2 * (2 * a_max + 0.3))
    throw RunFileError(path + ": box too small for the interaction range (needs L > 4 a_max + 0.6)");
  if (const std::string big = oversized_box(c.box, a_max, p.size()); !big.empty()) {
    std::ostringstream s;
    s << path << ": box " << c.box.Lx << " x " << c.box.Ly << " too large for " << p.size()
      << " particles (area fraction " << area_fraction(c.box, p.radius) << "): " << big;
    throw RunFileError(s.str());
  }
  for (const auto& [i, j] : find_pairs(c.box, p.pos, p.radius, 0.0)) {
    std::ostringstream s;
    if (c.source_line.empty())
      s << path << ": particles " << p.id[i] << " and " << p.id[j];
    else
      s << path << ":" << c.source_line[j] << ": particle overlaps the one of line " << c.source_line[i];
    s << " (gap " << pair_geometry(c.box, p, i, j).h << " < 0)";
    throw RunFileError(s.str());
  }
  return c;
}

void check_output_directory(const std::string& output) {
  const auto slash = output.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : slash == 0 ? "/" : output.substr(0, slash);
  struct stat st;
  if (stat(dir.c_str(), &st) != 0)
    throw RunFileError("the output directory '" + dir + "' (of -output " + output + ") does not exist: create it first");
  if (!S_ISDIR(st.st_mode))
    throw RunFileError("'" + dir + "' (of -output " + output + ") is not a directory");
}

void write_packing(const std::string& path, bool overwrite, const Params& prm, const Box& box,
                   const Particles& particles) {
  RunFile f(path, overwrite);
  f.write_parameters(prm, 1);
  State s(prm);
  s.box = box;
  s.particles = particles;
  f.write_snapshot(s, nullptr);
  f.set_state("packing");
}

}  // namespace thicken
