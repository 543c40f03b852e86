#include "thicken/checkpoint.hpp"
#include "thicken/info.hpp"
#include "h5.hpp"
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <sstream>
#include <fcntl.h>
#include <hdf5.h>
#include <sys/stat.h>
#include <unistd.h>
#include <unordered_map>

namespace thicken {

namespace {

constexpr const char* kFormat = "thicken checkpoint";
// 2: owner ranks and slab cuts (MPI decomposition); 3: stresses in σ0 = F0/(6π a_s)
constexpr std::int64_t kFormatVersion = 3;
constexpr std::int64_t kLastVersionInF0 = 2;  // stresses (and -stress) in F0/a_s up to this version

// 64-bit FNV-1a over everything the checkpoint stores, in the order it is stored.
struct Fnv1a {
  std::uint64_t h = 14695981039346656037ull;
  void add(const void* data, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(data);
    for (std::size_t k = 0; k < n; ++k) {
      h ^= b[k];
      h *= 1099511628211ull;
    }
  }
  void add(const std::string& s) { add(s.data(), s.size() + 1); }
  // A named entry: its name, then its bytes.
  void add(const char* name, const void* data, std::size_t n) {
    add(name, std::strlen(name));
    add(data, n);
  }
};

using h5::exists;
using h5::flat;
using h5::native;
using h5::unflat;

void write_attr(hid_t obj, const char* name, hid_t type, const void* v) {
  h5::write_attr<CheckpointError>(obj, name, type, v);
}
void write_text_attr(hid_t obj, const char* name, const std::string& v) {
  h5::write_attr<CheckpointError>(obj, name, v);
}

void read_attr(hid_t obj, const char* name, hid_t type, void* v) {
  const h5::Id a(H5Aopen(obj, name, H5P_DEFAULT));
  if (!a.valid() || H5Aread(a, type, v) < 0) throw CheckpointError(std::string("attribute ") + name + " missing or unreadable");
}

std::string read_text_attr(hid_t obj, const char* name) { return h5::read_text_attr<CheckpointError>(obj, name); }

// Writer and Reader walk the same layout (visit below); both hash what passes through.
class Writer {
 public:
  explicit Writer(hid_t file) : file_(file) {}
  void group(const char* name) {
    g_ = h5::Id(H5Gcreate2(file_, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
    if (!g_.valid()) throw CheckpointError(std::string("cannot create group ") + name);
  }
  void number(const char* name, const double& v) {
    hash.add(name, &v, sizeof v);
    write_attr(g_, name, H5T_NATIVE_DOUBLE, &v);
  }
  template <class Int>
  void integer(const char* name, const Int& v) {
    const std::int64_t w = v;
    hash.add(name, &w, sizeof w);
    write_attr(g_, name, H5T_NATIVE_INT64, &w);
  }
  template <class Int>
  void optional_integer(const char* name, const Int& v) { integer(name, v); }
  void optional_number(const char* name, const double& v) { number(name, v); }
  void text(const char* name, const std::string& v) {
    hash.add(name, std::strlen(name));
    hash.add(v);
    write_text_attr(g_, name, v);
  }
  template <class T>
  void array(const char* name, const std::vector<T>& v, hsize_t cols = 1) {
    hash.add(name, v.data(), v.size() * sizeof(T));
    h5::write_dataset<CheckpointError>(g_, name, v, cols);
  }
  void vec2s(const char* name, const std::vector<Vec2>& v) { array(name, flat(v), 2); }
  Fnv1a hash;

 private:
  hid_t file_;
  h5::Id g_;
};

class Reader {
 public:
  Reader(hid_t file, std::uint64_t file_bytes) : file_(file), file_bytes_(file_bytes) {}
  void group(const char* name) {
    g_ = h5::Id(H5Gopen2(file_, name, H5P_DEFAULT));
    group_ = name;
    if (!g_.valid()) throw CheckpointError(std::string("group /") + name + " missing");
  }
  void number(const char* name, double& v) {
    read_attr(g_, name, H5T_NATIVE_DOUBLE, &v);
    hash.add(name, &v, sizeof v);
  }
  template <class Int>
  void integer(const char* name, Int& v) {
    std::int64_t w = 0;
    read_attr(g_, name, H5T_NATIVE_INT64, &w);
    hash.add(name, &w, sizeof w);
    v = static_cast<Int>(w);
  }
  // An attribute added within a format version: 0 where an older writer left it out.
  template <class Int>
  void optional_integer(const char* name, Int& v) {
    v = 0;
    if (H5Aexists(g_, name) > 0) integer(name, v);
  }
  void optional_number(const char* name, double& v) {
    v = 0;
    if (H5Aexists(g_, name) > 0) number(name, v);
  }
  void text(const char* name, std::string& v) {
    v = read_text_attr(g_, name);
    hash.add(name, std::strlen(name));
    hash.add(v);
  }
  template <class T>
  void array(const char* name, std::vector<T>& v, hsize_t cols = 1) {
    const std::string where = "/" + group_ + "/" + name;
    const h5::Id d(H5Dopen2(g_, name, H5P_DEFAULT));
    if (!d.valid()) throw CheckpointError("dataset " + where + " missing");
    hsize_t dims[2] = {0, 1};
    // The rank first: dims holds two. A damaged dataspace may claim any size; the data of a
    // checkpoint's dataset (contiguous, uncompressed) cannot be larger than the file.
    const h5::Id sp(H5Dget_space(d));
    const int rank = H5Sget_simple_extent_ndims(sp);
    if (rank >= 1 && rank <= 2) H5Sget_simple_extent_dims(sp, dims, nullptr);
    if (rank < 1 || rank > 2 || (rank == 2) != (cols > 1) || (rank == 2 && dims[1] != cols) ||
        dims[0] > file_bytes_ / sizeof(T) / cols)
      throw CheckpointError("dataset " + where + " has the wrong shape");
    v.resize(dims[0] * cols);
    if (!v.empty() && H5Dread(d, native<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0) throw CheckpointError("dataset " + where + " unreadable");
    hash.add(name, v.data(), v.size() * sizeof(T));
  }
  void vec2s(const char* name, std::vector<Vec2>& v) {
    std::vector<double> f;
    array(name, f, 2);
    v = unflat(f);
  }
  Fnv1a hash;

 private:
  hid_t file_;
  h5::Id g_;
  std::uint64_t file_bytes_;
  std::string group_;
};

// The layout of the checkpoint (docs/file-format.md): one walk for writing and reading.
// C is Checkpoint (reading) or const Checkpoint (writing).
template <class Io, class C>
void visit(Io& io, C& c) {
  io.group("state");
  io.number("Lx", c.box.Lx);
  io.number("Ly", c.box.Ly);
  io.number("strain", c.box.strain);
  io.number("time", c.time);
  io.integer("step", c.step);
  io.integer("ranks", c.ranks);
  io.text("run_id", c.run_id);

  io.group("particles");
  io.array("id", c.particles.id);
  io.vec2s("position", c.particles.pos);
  io.array("radius", c.particles.radius);
  io.array("psi", c.particles.psi);
  io.vec2s("velocity", c.particles.U);
  io.array("omega", c.particles.W);
  io.array("owner", c.owner);

  io.group("decomposition");
  io.array("partition", c.partition);

  io.group("pairs");
  io.array("id_i", c.pairs.id_i);
  io.array("id_j", c.pairs.id_j);
  io.array("contact", c.pairs.contact);
  io.vec2s("xi_t", c.pairs.xi_t);
  io.vec2s("xi_r", c.pairs.xi_r);

  io.group("pair_list");
  io.vec2s("moved", c.moved);
  io.number("strain_at_build", c.strain_at_build);
  io.integer("rebuilds", c.rebuilds);

  // The sections of the modules that own them.
  DynamicsMemory::checkpoint_section(io, c.dynamics);
  SolverLag::checkpoint_section(io, c.solver);
  RunBookkeeping::checkpoint_section(io, c.run);
}

// A checkpoint whose stresses are in F0/a_s: it cannot continue under σ0, whose σ̃ for the same
// physical stress is 6π times larger (and whose default k_n, dt_max and jam test follow it).
CheckpointError legacy_stress_unit(hid_t f) {
  double stress = NAN;
  if (H5Aexists_by_name(f, "parameters/", "stress", H5P_DEFAULT) > 0) {
    const h5::Id a(H5Aopen_by_name(f, "parameters/", "stress", H5P_DEFAULT, H5P_DEFAULT));
    if (!a.valid() || H5Aread(a, H5T_NATIVE_DOUBLE, &stress) < 0) stress = NAN;
  }
  std::ostringstream m;
  m << "written by a thicken whose stress unit was F0/a_s; stresses are now in sigma0 = F0/(6 pi a_s), "
       "sigma~ = 6 pi x the old value";
  if (std::isfinite(stress))
    m << " (its -stress " << stress << " is -stress " << stress / kStressUnit << " now)";
  m << ", and it cannot be continued: start a new run (the old run file can still be analysed)";
  return CheckpointError(m.str());
}

// `names`: the names the file stores them under (parameter_values's order), when not the
// current ones: a checkpoint written before an entry's rename hashed its former name.
void hash_parameters(Fnv1a& h, const Params& p, const std::vector<std::string>* names = nullptr) {
  std::size_t k = 0;
  for (const auto& [name, value] : parameter_values(p)) {
    const std::string stored = names && k < names->size() ? (*names)[k] : name;
    ++k;
    if (stored.empty()) continue;  // a parameter the file predates
    h.add(stored);
    h.add(value);
  }
}

// Sizes that must agree for the state to be usable.
void check_consistent(const Checkpoint& c) {
  const std::size_t n = c.particles.id.size(), m = c.pairs.id_i.size();
  auto bad = [](const std::string& what) { throw CheckpointError("inconsistent checkpoint: " + what); };
  const Particles& p = c.particles;
  if (p.pos.size() != n || p.radius.size() != n || p.psi.size() != n || p.U.size() != n || p.W.size() != n)
    bad("particle arrays of different lengths");
  if (c.pairs.id_j.size() != m || c.pairs.contact.size() != m || c.pairs.xi_t.size() != m ||
      c.pairs.xi_r.size() != m)
    bad("pair arrays of different lengths");
  if (!c.moved.empty() && c.moved.size() != n) bad("pair-list displacements not one per particle");
  if (c.owner.size() != n) bad("owner ranks not one per particle");
  if (c.partition.empty()) bad("no partition of the ranks");
  for (const auto* v : {&c.dynamics.start_VE, &c.dynamics.start_VP, &c.dynamics.start_V,
                        &c.dynamics.predictor_VE, &c.dynamics.predictor_VP, &c.dynamics.predictor_V})
    if (!v->empty() && v->size() != 3 * n) bad("warm-start vector not 3 per particle");
  const SolverLag& s = c.solver;
  if (!s.row_start.empty() && (s.row_start.size() != 3 * n + 1 || s.row_start.back() != std::int64_t(s.columns.size()) ||
                               s.values.size() != s.columns.size()))
    bad("preconditioner matrix arrays");
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

void fsync_path(const std::string& path, int flags) {
  const int fd = open(path.c_str(), flags);
  if (fd < 0) throw CheckpointError("cannot open '" + path + "' to sync it: " + std::strerror(errno));
  const int rc = fsync(fd);
  close(fd);
  if (rc != 0) throw CheckpointError("fsync of '" + path + "' failed: " + std::strerror(errno));
}

// A trailer after the HDF5 bytes: 8 bytes of magic, then the FNV-1a hash of everything
// before it. A reader checks it before HDF5 parses the file: HDF5 1.10 reads past its
// buffers on some damaged files (found by fuzz/fuzz_checkpoint), so a file without a valid
// trailer never reaches HDF5. HDF5 ignores bytes beyond its end of allocation.
constexpr char kTrailerMagic[8] = {'t', 'h', 'k', 'c', 'h', 'k', '0', '1'};
constexpr std::size_t kTrailerSize = sizeof kTrailerMagic + sizeof(std::uint64_t);

std::string file_bytes(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw CheckpointError("cannot read '" + path + "': " + std::strerror(errno));
  std::string bytes;
  char buf[1 << 16];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) bytes.append(buf, n);
  const bool failed = std::ferror(f);
  std::fclose(f);
  if (failed) throw CheckpointError("cannot read '" + path + "'");
  return bytes;
}

// Throws unless the file ends in a trailer that matches its bytes.
void check_trailer(const std::string& path) {
  const std::string bytes = file_bytes(path);
  const std::size_t body = bytes.size() < kTrailerSize ? 0 : bytes.size() - kTrailerSize;
  if (bytes.size() < kTrailerSize || bytes.compare(body, sizeof kTrailerMagic, kTrailerMagic, sizeof kTrailerMagic) != 0)
    throw CheckpointError("no checksum trailer at its end: written by an older thicken (before the trailer; "
                          "not readable), or damaged (cut short?)");
  std::uint64_t stored = 0;
  std::memcpy(&stored, bytes.data() + body + sizeof kTrailerMagic, sizeof stored);
  Fnv1a h;
  h.add(bytes.data(), body);
  if (h.h != stored) throw CheckpointError("checksum mismatch of the file's bytes: the file is damaged");
}

std::string directory_of(const std::string& path) {
  const auto k = path.find_last_of('/');
  return k == std::string::npos ? "." : k == 0 ? "/" : path.substr(0, k);
}

}  // namespace

namespace {

// The preconditioner rows of every rank on rank 0, in rank (= global row) order.
SolverLag gather_lag(const SolverLag& mine, MPI_Comm comm) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  SolverLag all;
  all.counts = mine.counts;
  int saved = mine.row_start.empty() ? 0 : 1;
  MPI_Allreduce(MPI_IN_PLACE, &saved, 1, MPI_INT, MPI_MIN, comm);
  if (!saved) return all;
  std::vector<double> lengths, columns(mine.columns.begin(), mine.columns.end());
  for (std::size_t r = 0; r + 1 < mine.row_start.size(); ++r)
    lengths.push_back(double(mine.row_start[r + 1] - mine.row_start[r]));
  const std::vector<double> all_lengths = gather_to_root(comm, lengths),
                            all_columns = gather_to_root(comm, columns),
                            all_values = gather_to_root(comm, mine.values);
  if (rank != 0) return all;
  all.first_row = 0;
  all.row_start.push_back(0);
  for (double l : all_lengths) all.row_start.push_back(all.row_start.back() + static_cast<std::int64_t>(l));
  all.columns.assign(all_columns.begin(), all_columns.end());
  all.values = all_values;
  return all;
}

}  // namespace

Checkpoint capture_checkpoint(const Params& p, const std::string& run_id, const State& s,
                              const Dynamics& dyn, const PetscResistanceSolver& solver,
                              const SpatialDomain& domain, const RunBookkeeping& run) {
  const DynamicsMemory m = dyn.memory();
  GatheredState g(p);
  domain.gather(s, nullptr, 0.0, {&m.start_VE, &m.start_VP, &m.start_V, &m.predictor_VE, &m.predictor_VP, &m.predictor_V},
                g);
  SolverLag lag = gather_lag(solver.lag_state(), domain.comm());
  Checkpoint c;
  if (domain.rank() != 0) return c;
  c.params = p;
  c.ranks = domain.ranks();
  c.run_id = run_id;
  c.box = g.state.box;
  c.time = g.state.time;
  c.step = g.state.step;
  c.particles = g.state.particles;
  c.owner.assign(g.owner.begin(), g.owner.end());
  c.partition = domain.partition();
  const auto& ids = c.particles.id;
  for (const Pair& q : g.state.pairs.pairs()) {
    c.pairs.id_i.push_back(ids[q.i]);
    c.pairs.id_j.push_back(ids[q.j]);
    c.pairs.contact.push_back(q.contact ? 1 : 0);
    c.pairs.xi_t.push_back(q.springs.xi_t);
    c.pairs.xi_r.push_back(q.springs.xi_r);
  }
  c.moved = g.state.pairs.moved();
  c.strain_at_build = g.state.pairs.strain_at_build();
  c.rebuilds = g.state.pairs.rebuilds();
  c.dynamics.dt_limit = m.dt_limit;
  c.dynamics.dt_failed = m.dt_failed;
  c.dynamics.spring_dt = m.spring_dt;
  // Vectors that did not exist yet (before the first solve) stay empty.
  std::vector<double>* fields[] = {&c.dynamics.start_VE, &c.dynamics.start_VP, &c.dynamics.start_V,
                                   &c.dynamics.predictor_VE, &c.dynamics.predictor_VP, &c.dynamics.predictor_V};
  const std::vector<double>* local[] = {&m.start_VE, &m.start_VP, &m.start_V, &m.predictor_VE, &m.predictor_VP, &m.predictor_V};
  for (int k = 0; k < 6; ++k)
    if (!local[k]->empty()) *fields[k] = g.fields[k];
  c.solver = lag;
  c.run = run;
  return c;
}

void restore_checkpoint(const Checkpoint& c, State& s, Dynamics& dyn, PetscResistanceSolver& solver,
                        SpatialDomain& domain) {
  State whole(c.params);
  whole.box = c.box;
  whole.time = c.time;
  whole.step = c.step;
  whole.particles = c.particles;
  std::unordered_map<std::int64_t, int> index_of;
  for (int k = 0; k < whole.particles.size(); ++k) {
    if (!index_of.emplace(whole.particles.id[k], k).second)
      throw CheckpointError("particle id " + std::to_string(whole.particles.id[k]) + " appears twice");
    if (k > 0 && whole.particles.id[k] < whole.particles.id[k - 1])
      throw CheckpointError("particles not in id order");
  }
  auto index = [&](std::int64_t id) {
    const auto it = index_of.find(id);
    if (it == index_of.end()) throw CheckpointError("pair names unknown particle id " + std::to_string(id));
    return it->second;
  };
  std::vector<Pair> pairs(c.pairs.id_i.size());
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    pairs[k].i = index(c.pairs.id_i[k]);
    pairs[k].j = index(c.pairs.id_j[k]);
    pairs[k].contact = c.pairs.contact[k] != 0;
    pairs[k].springs.xi_t = c.pairs.xi_t[k];
    pairs[k].springs.xi_r = c.pairs.xi_r[k];
  }
  const auto& r = whole.particles.radius;
  whole.pairs.restore(std::move(pairs), c.moved, c.strain_at_build, c.rebuilds,
                      r.empty() ? 0.0 : *std::max_element(r.begin(), r.end()));
  DynamicsMemory m = c.dynamics;
  const bool same_ranks = c.ranks == domain.ranks();
  std::vector<int> owner;
  if (same_ranks) owner.assign(c.owner.begin(), c.owner.end());
  std::vector<std::vector<double>*> fields;
  for (auto* f : {&m.start_VE, &m.start_VP, &m.start_V, &m.predictor_VE, &m.predictor_VP, &m.predictor_V})
    if (!f->empty()) fields.push_back(f);
  domain.distribute(whole, s, owner, same_ranks ? c.partition : std::vector<double>{}, fields);
  dyn.restore(m);
  // The saved factor's rows follow the saved ownership; elsewhere the first assembly refactorises.
  if (same_ranks) solver.restore_lag(c.solver);
}

void append_checksum_trailer(const std::string& path) {
  Fnv1a h;
  const std::string bytes = file_bytes(path);
  h.add(bytes.data(), bytes.size());
  std::FILE* f = std::fopen(path.c_str(), "ab");
  const bool ok = f && std::fwrite(kTrailerMagic, 1, sizeof kTrailerMagic, f) == sizeof kTrailerMagic &&
                  std::fwrite(&h.h, 1, sizeof h.h, f) == sizeof h.h && std::fflush(f) == 0;
  const int err = errno;
  if ((f && std::fclose(f) != 0) || !ok)
    throw CheckpointError("cannot write the checksum trailer of '" + path + "': " + std::strerror(err));
}

std::string checkpoint_path(const std::string& output) { return output + ".chk.h5"; }
std::string previous_checkpoint_path(const std::string& output) { return output + ".chk.prev.h5"; }

std::string output_of_checkpoint(const std::string& path) {
  for (const char* suffix : {".chk.prev.h5", ".chk.h5"})
    if (ends_with(path, suffix) && path.size() > std::strlen(suffix))
      return path.substr(0, path.size() - std::strlen(suffix));
  throw CheckpointError("'" + path + "' is not a checkpoint name: expected <output>.chk.h5");
}

void write_checkpoint(const std::string& output, const Checkpoint& c) {
  const std::string path = checkpoint_path(output), tmp = path + ".tmp",
                    prev = previous_checkpoint_path(output);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  // The error of a failed HDF5 call, with the operating system's reason where HDF5 recorded one.
  auto failure = [&](const std::string& what) {
    const std::string os = h5::os_error();
    return CheckpointError("cannot write the checkpoint '" + tmp + "': " + what + ": " +
                           (os.empty() ? "disk full, or over a file-size limit?" : os));
  };
  std::remove(tmp.c_str());
  h5::Id f(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT));
  if (!f.valid()) {
    const CheckpointError error = failure("cannot create it");
    std::remove(tmp.c_str());
    throw error;
  }
  try {
    write_text_attr(f, "format", kFormat);
    write_attr(f, "format_version", H5T_NATIVE_INT64, &kFormatVersion);
    write_text_attr(f, "code_version", code_version());
    std::time_t now = std::time(nullptr);
    char buf[64];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
    write_text_attr(f, "written_at", buf);
    Writer w(f);
    visit(w, c);
    // Lees–Edwards offset, for readers; it follows from strain, L_x and L_y.
    const double le = c.box.offset();
    write_attr(h5::Id(H5Gopen2(f, "state", H5P_DEFAULT)), "le_offset", H5T_NATIVE_DOUBLE, &le);
    {
      const h5::Id g(H5Gcreate2(f, "parameters", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
      if (!g.valid()) throw CheckpointError("cannot create /parameters");
      try {
        write_parameter_attributes(g, c.params, c.ranks);
      } catch (const RunFileError& e) {
        throw CheckpointError(e.what());
      }
    }
    hash_parameters(w.hash, c.params);
    const std::uint64_t sum = w.hash.h;
    write_attr(f, "checksum", H5T_NATIVE_UINT64, &sum);
    // Written last: a file without it was cut short.
    const std::int64_t complete = 1;
    write_attr(f, "complete", H5T_NATIVE_INT64, &complete);
  } catch (const CheckpointError& e) {
    const CheckpointError error = failure(e.what());
    f.close();
    std::remove(tmp.c_str());
    throw error;
  } catch (...) {
    f.close();
    std::remove(tmp.c_str());
    throw;
  }
  try {
    if (f.close() < 0) throw failure("cannot close it");
    append_checksum_trailer(tmp);
    fsync_path(tmp, O_RDONLY);
  } catch (const CheckpointError&) {
    std::remove(tmp.c_str());  // a full disk leaves no partial file behind
    throw;
  }
  // Keep the current checkpoint as the previous one. A hard link keeps <output>.chk.h5 in
  // place until the rename below replaces it atomically; where links are not supported,
  // rename (leaving a moment with only .prev and .tmp, which read_checkpoint handles).
  if (exists(path)) {
    std::remove(prev.c_str());
    if (link(path.c_str(), prev.c_str()) != 0 && std::rename(path.c_str(), prev.c_str()) != 0)
      throw CheckpointError("cannot keep '" + path + "' as '" + prev + "': " + std::strerror(errno));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw CheckpointError("cannot rename '" + tmp + "' to '" + path + "': " + std::strerror(errno));
  fsync_path(directory_of(path), O_RDONLY | O_DIRECTORY);
}

Checkpoint read_checkpoint_file(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  if (!exists(path)) throw CheckpointError("'" + path + "' does not exist");
  try {
    check_trailer(path);
  } catch (const CheckpointError& e) {
    throw CheckpointError("'" + path + "': " + e.what());
  }
  if (H5Fis_hdf5(path.c_str()) <= 0) throw CheckpointError("'" + path + "' is not a readable HDF5 file (truncated?)");
  const h5::Id f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!f.valid()) throw CheckpointError("cannot open '" + path + "' (truncated or damaged?)");
  Checkpoint c;
  try {
    std::int64_t complete = 0, version = 0;
    try {
      read_attr(f, "complete", H5T_NATIVE_INT64, &complete);
    } catch (const CheckpointError&) {
    }
    if (complete != 1) throw CheckpointError("incomplete (no completeness marker): the write was cut short");
    if (read_text_attr(f, "format") != kFormat) throw CheckpointError("not a thicken checkpoint");
    read_attr(f, "format_version", H5T_NATIVE_INT64, &version);
    const bool legacy = version <= kLastVersionInF0 && version >= 2;  // the same layout, stresses in F0/a_s
    if (version != kFormatVersion && !legacy)
      throw CheckpointError("format version " + std::to_string(version) + ", this thicken reads " +
                            std::to_string(kFormatVersion));
    struct stat st;
    Reader r(f, stat(path.c_str(), &st) == 0 ? static_cast<std::uint64_t>(st.st_size) : 0);
    visit(r, c);
    if (legacy) throw legacy_stress_unit(f);
    std::vector<std::string> stored_names;
    {
      const h5::Id g(H5Gopen2(f, "parameters", H5P_DEFAULT));
      if (!g.valid()) throw CheckpointError("group /parameters missing");
      try {
        c.params = read_parameter_attributes(g, &stored_names);
      } catch (const RunFileError& e) {
        throw CheckpointError(std::string("/parameters: ") + e.what());
      }
    }
    hash_parameters(r.hash, c.params, &stored_names);
    std::uint64_t sum = 0;
    read_attr(f, "checksum", H5T_NATIVE_UINT64, &sum);
    if (sum != r.hash.h) throw CheckpointError("checksum mismatch: the contents are damaged");
    check_consistent(c);
  } catch (const CheckpointError& e) {
    throw CheckpointError("'" + path + "': " + e.what());
  }
  return c;
}

CheckpointRead read_checkpoint(const std::string& path) {
  const std::string output = output_of_checkpoint(path);
  const std::string prev = previous_checkpoint_path(output);
  CheckpointRead out;
  try {
    out.checkpoint = read_checkpoint_file(path);
    out.path = path;
    return out;
  } catch (const CheckpointError& newest) {
    if (path == prev) throw;
    try {
      out.checkpoint = read_checkpoint_file(prev);
    } catch (const CheckpointError& older) {
      throw CheckpointError(std::string("no usable checkpoint: ") + newest.what() + "; " + older.what());
    }
    out.path = prev;
    out.warning = std::string(newest.what()) + "; continuing from the previous checkpoint '" + prev +
                  "' (strain " + std::to_string(out.checkpoint.box.strain) + ")";
    return out;
  }
}

}  // namespace thicken
