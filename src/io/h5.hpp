// Small HDF5 helpers shared by the run file (runfile.cpp), the analysis I/O (analysis_io.cpp)
// and the checkpoints (checkpoint.cpp). Internal to src/io: only io/ talks to HDF5.
// The throwing helpers take the caller's exception type as their first template argument,
// so each file keeps reporting its own error type.
#pragma once

#include "thicken/types.hpp"
#include <hdf5.h>
#include <cstdint>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace thicken::h5 {

// An HDF5 identifier (file, group, dataset, attribute, dataspace, datatype or property list)
// that is closed when it goes out of scope. close() reports the status of closing a file,
// where a failed close is a failed write. Converts to hid_t for the C API; an invalid id
// (negative) is kept, so the caller can test it with valid().
class Id {
 public:
  Id() = default;
  explicit Id(hid_t id) : id_(id) {}
  Id(Id&& o) noexcept : id_(std::exchange(o.id_, -1)) {}
  Id& operator=(Id&& o) noexcept {
    if (this != &o) {
      close();
      id_ = std::exchange(o.id_, -1);
    }
    return *this;
  }
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  ~Id() { close(); }
  operator hid_t() const { return id_; }
  bool valid() const { return id_ >= 0; }
  herr_t close();
  // Gives up ownership: the caller closes the id.
  hid_t release() { return std::exchange(id_, -1); }

 private:
  hid_t id_ = -1;
};

// The native HDF5 type of double and of 64-bit integers.
template <class T>
hid_t native() {
  if constexpr (std::is_same_v<T, double>) return H5T_NATIVE_DOUBLE;
  else {
    static_assert(std::is_integral_v<T> && sizeof(T) == 8, "double or a 64-bit integer");
    if constexpr (std::is_signed_v<T>) return H5T_NATIVE_INT64;
    else return H5T_NATIVE_UINT64;
  }
}

// Vec2 arrays as N x 2 rows of doubles, and back.
std::vector<double> flat(const std::vector<Vec2>& v);
std::vector<Vec2> unflat(const std::vector<double>& v);

// Whether a file (or anything) exists at path.
bool exists(const std::string& path);

// The operating system's reason in HDF5's error stack of the last failed call (e.g. "No
// space left on device"), or "" when HDF5 recorded none. Call it before the next HDF5 call.
std::string os_error();

template <class Error>
void ensure(herr_t status, const std::string& what) {
  if (status < 0) throw Error("HDF5: cannot " + what);
}
template <class Error>
hid_t ensure_id(hid_t id, const std::string& what) {
  if (id < 0) throw Error("HDF5: cannot " + what);
  return id;
}

// A scalar attribute of the given memory/file type; an existing one of that name is replaced.
template <class Error>
void write_attr(hid_t obj, const char* name, hid_t type, const void* v) {
  if (H5Aexists(obj, name) > 0 && H5Adelete(obj, name) < 0)
    throw Error(std::string("HDF5: cannot replace attribute '") + name + "'");
  const Id sp(H5Screate(H5S_SCALAR));
  const Id a(H5Acreate2(obj, name, type, sp, H5P_DEFAULT, H5P_DEFAULT));
  if (!a.valid() || H5Awrite(a, type, v) < 0) throw Error(std::string("HDF5: cannot write attribute '") + name + "'");
}

template <class Error>
void write_attr(hid_t obj, const char* name, double v) {
  write_attr<Error>(obj, name, H5T_NATIVE_DOUBLE, &v);
}

template <class Error>
void write_attr(hid_t obj, const char* name, std::int64_t v) {
  write_attr<Error>(obj, name, H5T_NATIVE_INT64, &v);
}

// A variable-length UTF-8 string attribute: h5py reads it as str (a fixed-length one as bytes).
template <class Error>
void write_attr(hid_t obj, const char* name, const std::string& v) {
  const Id t(H5Tcopy(H5T_C_S1));
  H5Tset_size(t, H5T_VARIABLE);
  H5Tset_cset(t, H5T_CSET_UTF8);
  const char* text = v.c_str();
  write_attr<Error>(obj, name, t, &text);
}

// A scalar numeric attribute read as double.
template <class Error>
double read_attr(hid_t obj, const char* name) {
  const Id a(H5Aopen(obj, name, H5P_DEFAULT));
  if (!a.valid()) throw Error(std::string("attribute '") + name + "' missing");
  double v = 0;
  if (H5Aread(a, H5T_NATIVE_DOUBLE, &v) < 0) throw Error(std::string("attribute '") + name + "' unreadable");
  return v;
}

// A string attribute, variable-length (this version) or fixed-length (earlier files; up to
// its first NUL).
template <class Error>
std::string read_text_attr(hid_t obj, const char* name) {
  const Id a(H5Aopen(obj, name, H5P_DEFAULT));
  if (!a.valid()) throw Error(std::string("attribute '") + name + "' missing");
  const Id t(H5Aget_type(a));
  std::string v;
  bool ok = H5Tget_class(t) == H5T_STRING;
  if (ok) {
    const bool variable = H5Tis_variable_str(t) > 0;
    const Id mt(H5Tcopy(H5T_C_S1));
    H5Tset_size(mt, variable ? H5T_VARIABLE : H5Tget_size(t));
    H5Tset_cset(mt, H5Tget_cset(t));
    if (variable) {
      char* text = nullptr;
      ok = H5Aread(a, mt, &text) >= 0 && text;
      if (ok) v = text;
      if (text) H5free_memory(text);
    } else {
      v.assign(H5Tget_size(t), '\0');
      ok = H5Aread(a, mt, v.data()) >= 0;
      v = v.substr(0, v.find('\0'));
    }
  }
  if (!ok) throw Error(std::string("attribute '") + name + "' unreadable");
  return v;
}

// A 1-D dataset (cols == 1) or an N x cols dataset of v.size() / cols rows, with a `units`
// attribute when a unit is given ("1": dimensionless).
template <class Error, class T>
void write_dataset(hid_t loc, const char* name, const std::vector<T>& v, hsize_t cols = 1,
                   const char* unit = nullptr) {
  const hsize_t dims[2] = {v.size() / cols, cols};
  const Id sp(H5Screate_simple(cols == 1 ? 1 : 2, dims, nullptr));
  const Id d(H5Dcreate2(loc, name, native<T>(), sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  const bool made = d.valid();
  const bool ok = made && (v.empty() || H5Dwrite(d, native<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) >= 0);
  if (!ok) throw Error(std::string("HDF5: cannot ") + (made ? "write" : "create") + " dataset '" + name + "'");
  if (unit) write_attr<Error>(d, "units", std::string(unit));
}

// A dataset of rank 0, 1 or 2, flattened; *cols receives its columns (1 unless rank 2).
template <class Error, class T>
std::vector<T> read_dataset(hid_t loc, const std::string& name, hsize_t* cols = nullptr) {
  const Id d(H5Dopen2(loc, name.c_str(), H5P_DEFAULT));
  if (!d.valid()) throw Error("dataset '" + name + "' missing");
  const Id sp(H5Dget_space(d));
  hsize_t dims[2] = {0, 1};
  const int rank = H5Sget_simple_extent_ndims(sp);
  if (rank < 0 || rank > 2) throw Error("dataset '" + name + "' has rank " + std::to_string(rank));
  H5Sget_simple_extent_dims(sp, dims, nullptr);
  if (cols) *cols = rank == 2 ? dims[1] : 1;
  std::vector<T> v(rank == 0 ? 1 : dims[0] * (rank == 2 ? dims[1] : 1));
  if (!v.empty() && H5Dread(d, native<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
    throw Error("HDF5: cannot read dataset '" + name + "'");
  return v;
}

}  // namespace thicken::h5
