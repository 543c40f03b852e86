// Run-file reading and result writing for `thicken analyze` (docs/analysis.md §8).
#include "thicken/analysis_io.hpp"
#include "thicken/info.hpp"
#include "h5.hpp"
#include "text.hpp"
#include <hdf5.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <sstream>
#include <type_traits>

namespace thicken {

static_assert(std::is_same_v<hid_t, std::int64_t>, "hid_t is stored as std::int64_t");

namespace {

hid_t check(hid_t id, const std::string& what) { return h5::ensure_id<AnalysisIOError>(id, what); }
void check(herr_t status, const char* what, const std::string& name) {
  h5::ensure<AnalysisIOError>(status, std::string(what) + " '" + name + "'");
}

bool has_link(hid_t loc, const std::string& name) { return H5Lexists(loc, name.c_str(), H5P_DEFAULT) > 0; }

// ---- reading ---------------------------------------------------------------------------

std::vector<double> read_doubles(hid_t loc, const std::string& name, hsize_t* cols = nullptr) {
  return h5::read_dataset<AnalysisIOError, double>(loc, name, cols);
}

std::vector<double> read_optional(hid_t loc, const std::string& name) {
  return has_link(loc, name) ? read_doubles(loc, name) : std::vector<double>{};
}

std::vector<Vec2> read_vec2(hid_t loc, const std::string& name) {
  hsize_t cols = 0;
  const std::vector<double> v = read_doubles(loc, name, &cols);
  if (cols != 2) throw AnalysisIOError("dataset '" + name + "' is not N x 2");
  return h5::unflat(v);
}

// A scalar attribute as a string (string types) or a number (numeric types).
bool read_attribute(hid_t obj, const char* name, double* num, std::string* str) {
  const h5::Id a(H5Aopen(obj, name, H5P_DEFAULT));
  if (!a.valid()) return false;
  const h5::Id t(H5Aget_type(a));
  const H5T_class_t cls = H5Tget_class(t);
  bool ok = false;
  if (cls == H5T_STRING && str) {
    if (H5Tis_variable_str(t) > 0) {
      char* buf = nullptr;
      const h5::Id mt(H5Tcopy(H5T_C_S1));
      H5Tset_size(mt, H5T_VARIABLE);
      H5Tset_cset(mt, H5Tget_cset(t));  // UTF-8 strings (h5py's default) do not convert to ASCII
      if (H5Aread(a, mt, &buf) >= 0 && buf) {
        *str = buf;
        ok = true;
      }
      if (buf) H5free_memory(buf);
    } else {
      std::vector<char> buf(H5Tget_size(t) + 1, '\0');
      if (H5Aread(a, t, buf.data()) >= 0) {
        *str = std::string(buf.data());
        ok = true;
      }
    }
  } else if ((cls == H5T_FLOAT || cls == H5T_INTEGER) && num) {
    ok = H5Aread(a, H5T_NATIVE_DOUBLE, num) >= 0;
  }
  return ok;
}

double number_attribute(hid_t obj, const char* name, const std::string& where) {
  double v = 0;
  if (!read_attribute(obj, name, &v, nullptr))
    throw AnalysisIOError("attribute '" + std::string(name) + "' of " + where + " missing");
  return v;
}

// The scalar attributes of a /snapshots/<k> group, into a SnapshotInfo or a Snapshot.
template <class S>
void read_snapshot_header(hid_t g, const std::string& where, S& s) {
  s.strain = number_attribute(g, "strain", where);
  s.time = number_attribute(g, "time", where);
  s.shear_rate = number_attribute(g, "shear_rate", where);
  s.Lx = number_attribute(g, "Lx", where);
  s.Ly = number_attribute(g, "Ly", where);
  s.le_offset = number_attribute(g, "le_offset", where);
}

herr_t collect_attribute(hid_t loc, const char* name, const H5A_info_t*, void* data) {
  auto* m = static_cast<RunMetadata*>(data);
  double v = 0;
  std::string s;
  if (read_attribute(loc, name, &v, &s)) {
    const h5::Id a(H5Aopen(loc, name, H5P_DEFAULT));
    const h5::Id t(H5Aget_type(a));
    if (H5Tget_class(t) == H5T_STRING) m->strings[name] = s;
    else m->numbers[name] = v;
  }
  return 0;
}

// ---- writing ---------------------------------------------------------------------------

// A group of /analysis: arrays are datasets with a `units` attribute; numbers are attributes,
// whose units are the attributes of the same names in the group's subgroup `units` (the
// convention of /parameters/units). "1" is dimensionless; ω' = ω/γ̇ and v' = v/(γ̇ a_s).
class ResultGroup {
 public:
  ResultGroup(hid_t parent, const std::string& name)
      : id_(check(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "create group " + name)) {}
  hid_t id() const { return id_; }
  void put(const std::string& name, double v, const char* unit) {
    h5::write_attr<AnalysisIOError>(id_, name.c_str(), v);
    if (!units_.valid())
      units_ = h5::Id(check(H5Gcreate2(id_, "units", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "create group units"));
    h5::write_attr<AnalysisIOError>(units_, name.c_str(), std::string(unit));
  }
  void put(const std::string& name, const std::string& v) { h5::write_attr<AnalysisIOError>(id_, name.c_str(), v); }
  void put(const std::string& name, const std::vector<double>& v, const char* unit) {
    h5::write_dataset<AnalysisIOError>(id_, name.c_str(), v, 1, unit);
  }

 private:
  h5::Id id_, units_;
};

// One column of a result table, under its name in /analysis (nullptr: CSV only) and in the
// CSV file (nullptr: /analysis only), with its unit.
struct Column {
  const char* h5;
  const char* csv;
  std::vector<double> values;
  const char* unit;
};
using Columns = std::vector<Column>;

void put_columns(ResultGroup& g, const Columns& columns) {
  for (const Column& c : columns)
    if (c.h5) g.put(c.h5, c.values, c.unit);
}

// The per-snapshot records (/analysis/snapshots and <stem>.snapshots.csv).
Columns snapshot_columns(const std::vector<SnapshotRecord>& records) {
  Columns c = {{"index", "snapshot", {}, "1"},       {"strain", "strain", {}, "1"},
               {"shear_rate", "shear_rate", {}, "1/t0"}, {"particles", "particles", {}, "1"},
               {"contacts", "contacts", {}, "1"},     {"T_g", "T_g", {}, "1"},
               {"T_rot", "T_rot", {}, "1"}};
  for (const SnapshotRecord& s : records) {
    const double row[] = {double(s.index), s.strain, s.shear_rate, s.particles, s.contacts, s.T_g, s.T_rot};
    for (std::size_t k = 0; k < c.size(); ++k) c[k].values.push_back(row[k]);
  }
  return c;
}

// A histogram's bins, counts and density; the CSV names the variable (ω' or μ).
Columns histogram_columns(const Histogram& h, bool omega) {
  std::vector<double> lo, hi, mid;
  for (int k = 0; k < h.bins(); ++k) {
    lo.push_back(h.edge(k));
    hi.push_back(h.edge(k + 1));
    mid.push_back(0.5 * (h.edge(k) + h.edge(k + 1)));
  }
  return {{"bin_lo", omega ? "omega_lo" : "mu_lo", lo, "1"},
          {"bin_hi", omega ? "omega_hi" : "mu_hi", hi, "1"},
          {nullptr, omega ? "omega_mid" : "mu_mid", mid, "1"},
          {"counts", "count", h.counts, "1"},
          {"density", "density", h.density(), "1"}};
}

Columns friction_columns(const FrictionStatistics& f) {
  Columns c = histogram_columns(f.hist, false);
  c.push_back({"predicted", "predicted_density", f.predicted, "1"});
  return c;
}

// C(h) and g(h) by surface gap h (a_s).
Columns correlation_columns(const Correlations& c) {
  return {{"bin_lo", "h_lo", c.lo, "a_s"},        {"bin_hi", "h_hi", c.hi, "a_s"},
          {"bin_mid", "h_mid", c.mid, "a_s"},     {"pairs", "pairs", c.pairs, "1"},
          {"C_vx", "C_vx", c.C_vx, "1"},          {"C_vy", "C_vy", c.C_vy, "1"},
          {"C_omega", "C_omega", c.C_w, "1"},     {"g", "g", c.g, "1"},
          {"g_ss", "g_ss", c.g_ss, "1"},          {"g_sl", "g_sl", c.g_sl, "1"},
          {"g_ll", "g_ll", c.g_ll, "1"}};
}

// The block averages: η_r and μ per block (/analysis/rheology), and the CSV's one row per
// η_r block with the μ of the block that starts at the same strain.
Columns rheology_columns(const Rheology& r) {
  const BlockEstimate& eb = r.eta_blocks;
  const BlockEstimate& mb = r.mu_blocks;
  std::vector<double> mu(eb.lo.size(), kNaN);
  for (std::size_t k = 0; k < eb.lo.size(); ++k)
    for (std::size_t m = 0; m < mb.lo.size(); ++m)
      if (mb.lo[m] == eb.lo[k]) mu[k] = mb.block_value[m];
  return {{"block_strain_lo", "strain_lo", eb.lo, "1"},
          {"block_strain_hi", "strain_hi", eb.hi, "1"},
          {"block_eta_r", "eta_r", eb.block_value, "1"},
          {nullptr, "mu_macro", mu, "1"},
          {"block_mu_macro_strain_lo", nullptr, mb.lo, "1"},
          {"block_mu_macro_strain_hi", nullptr, mb.hi, "1"},
          {"block_mu_macro", nullptr, mb.block_value, "1"}};
}

void put_friction(hid_t loc, const std::string& name, const FrictionStatistics& f) {
  ResultGroup g(loc, name);
  put_columns(g, friction_columns(f));
  g.put("contacts", f.contacts, "1");
  g.put("mean", f.mean, "1");
  g.put("predicted_mean", f.predicted_mean, "1");
  g.put("below", f.hist.below, "1");
  g.put("above", f.hist.above, "1");
  g.put("texture", std::string(to_string(f.texture)));
}

std::vector<double> edges_of(const GapBins& b) {
  std::vector<double> e = {b.lo(0)};
  for (int k = 0; k < b.size(); ++k) e.push_back(b.hi(k));
  return e;
}

// ---- text ----------------------------------------------------------------------------

using text::json_num;
using text::json_str;
using text::num;
using text::utc_now;

struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<double>> columns;
  void add(const std::string& name, const std::vector<double>& col) {
    header.push_back(name);
    columns.push_back(col);
  }
  void write(const std::string& path) const {
    std::ofstream out(path);
    if (!out) throw AnalysisIOError("cannot write '" + path + "'");
    for (std::size_t c = 0; c < header.size(); ++c) out << (c ? "," : "") << header[c];
    out << "\n";
    const std::size_t rows = columns.empty() ? 0 : columns.front().size();
    for (std::size_t r = 0; r < rows; ++r) {
      for (std::size_t c = 0; c < columns.size(); ++c) out << (c ? "," : "") << num(columns[c].at(r));
      out << "\n";
    }
    if (!out) throw AnalysisIOError("error writing '" + path + "'");
  }
};

}  // namespace

// ---- metadata --------------------------------------------------------------------------

double RunMetadata::number(const std::string& key, double fallback) const {
  auto it = numbers.find(key);
  return it == numbers.end() ? fallback : it->second;
}

std::string RunMetadata::text(const std::string& key, const std::string& fallback) const {
  auto it = strings.find(key);
  return it == strings.end() ? fallback : it->second;
}

RunInfo run_info(const RunMetadata& m) {
  RunInfo r;
  r.state = m.state;
  r.state_message = m.state_message;
  r.a_small = m.number("a_small", r.a_small);
  r.a_large = m.number("a_large", r.a_large);
  r.h_r = m.number("h_r", r.h_r);
  // A jammed run's γ̇̃ bound: σ̃/jam_viscosity, or the absolute jam_rate of older files.
  const double jam_viscosity = m.number("jam_viscosity", kNaN), stress = m.number("stress", kNaN);
  r.jam_rate = std::isfinite(jam_viscosity) && stress > 0 ? stress / jam_viscosity : m.number("jam_rate", r.jam_rate);
  r.mu_r = m.number("mu_r", r.mu_r);
  r.mu_s = m.number("mu_s", r.mu_s);
  r.texture_peak = m.number("texture_peak", r.texture_peak);
  try {
    r.mu_r_texture = parse_texture(m.text("mu_r_texture", "none"));
    r.mu_s_texture = parse_texture(m.text("mu_s_texture", "none"));
    r.friction_rule = parse_friction_rule(m.text("friction_rule", "min"));
  } catch (const std::invalid_argument& e) {
    throw AnalysisIOError(std::string("/parameters: ") + e.what());
  }
  return r;
}

// ---- reader ----------------------------------------------------------------------------

RunFileReader::RunFileReader(const std::string& path) : path_(path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  if (H5Fis_hdf5(path.c_str()) <= 0) throw AnalysisIOError("'" + path + "' does not exist or is not an HDF5 run file");
  h5::Id file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!file.valid()) throw AnalysisIOError("cannot open '" + path + "' (is a run still writing it?)");
  // A checkpoint is an HDF5 file too, but writing /analysis into it would break its checksum.
  std::string format;
  read_attribute(file, "format", nullptr, &format);
  if (format == "thicken checkpoint")
    throw AnalysisIOError("'" + path + "' is a checkpoint, not a run file: give the run's <output>.h5");
  file_ = file.release();
}

RunFileReader::~RunFileReader() {
  if (file_ >= 0) H5Fclose(file_);
}

RunMetadata RunFileReader::metadata() const {
  RunMetadata m;
  read_attribute(file_, "state", nullptr, &m.state);
  read_attribute(file_, "state_message", nullptr, &m.state_message);
  if (!has_link(file_, "parameters")) throw AnalysisIOError(path_ + ": no /parameters group");
  const h5::Id g(H5Gopen2(file_, "parameters", H5P_DEFAULT));
  hsize_t idx = 0;
  H5Aiterate2(g, H5_INDEX_NAME, H5_ITER_INC, &idx, collect_attribute, &m);
  if (!m.numbers.count("sigma0")) {
    m.legacy_stress_unit = true;
    if (m.numbers.count("stress")) m.numbers["stress"] *= to_stress_unit();
    m.numbers["sigma0"] = kStressUnit;
    m.strings["stress_unit"] = std::string(kStressUnitName) + " (converted from F0/a_s)";
  }
  return m;
}

double RunFileReader::to_stress_unit() const {
  const bool in_sigma0 = H5Aexists_by_name(file_, "parameters", "sigma0", H5P_DEFAULT) > 0;
  return in_sigma0 ? 1.0 : 1.0 / kStressUnit;
}

bool RunFileReader::analysis_attributes(RunMetadata& out) const {
  if (!has_link(file_, "analysis")) return false;
  const h5::Id g(H5Gopen2(file_, "analysis", H5P_DEFAULT));
  if (!g.valid()) return false;
  hsize_t idx = 0;
  H5Aiterate2(g, H5_INDEX_NAME, H5_ITER_INC, &idx, collect_attribute, &out);
  return true;
}

TimeSeries RunFileReader::timeseries() const {
  TimeSeries ts;
  if (!has_link(file_, "timeseries")) return ts;
  const h5::Id g(H5Gopen2(file_, "timeseries", H5P_DEFAULT));
  try {
    if (!has_link(g, "strain") || !has_link(g, "time")) return ts;
    ts.time = read_doubles(g, "time");
    ts.strain = read_doubles(g, "strain");
    ts.dt = read_optional(g, "dt");
    ts.shear_rate = read_optional(g, "shear_rate");
    ts.stress_xy = read_optional(g, "stress_xy");
    const auto hydro = read_optional(g, "stress_hydro"), contact = read_optional(g, "stress_contact"),
               rep = read_optional(g, "stress_repulsion");
    if (!hydro.empty() && hydro.size() == contact.size() && hydro.size() == rep.size()) {
      ts.particle_xy.resize(hydro.size());
      for (std::size_t k = 0; k < hydro.size(); ++k) ts.particle_xy[k] = hydro[k] + contact[k] + rep[k];
    }
    ts.sigma_xx = read_optional(g, "sigma_xx");
    ts.sigma_yy = read_optional(g, "sigma_yy");
    ts.contacts = read_optional(g, "contacts");
    ts.z = read_optional(g, "z");
    ts.z_net = read_optional(g, "z_net");
    ts.overlap_mean = read_optional(g, "overlap_mean");
    ts.overlap_max = read_optional(g, "overlap_max");
    ts.sliding_capped = read_optional(g, "sliding_capped");
    ts.rolling_capped = read_optional(g, "rolling_capped");
  } catch (const AnalysisIOError& e) {
    throw AnalysisIOError(path_ + ": /timeseries: " + e.what());
  }
  const double to_sigma0 = to_stress_unit();
  for (auto* c : {&ts.stress_xy, &ts.particle_xy, &ts.sigma_xx, &ts.sigma_yy})
    for (double& v : *c) v *= to_sigma0;
  const std::size_t n = ts.rows();
  for (const auto* c : {&ts.time, &ts.dt, &ts.shear_rate, &ts.stress_xy, &ts.particle_xy, &ts.sigma_xx,
                        &ts.sigma_yy, &ts.contacts, &ts.z, &ts.z_net, &ts.overlap_mean, &ts.overlap_max,
                        &ts.sliding_capped, &ts.rolling_capped})
    if (!c->empty() && c->size() != n)
      throw AnalysisIOError(path_ + ": /timeseries columns have different lengths");
  return ts;
}

std::vector<SnapshotInfo> RunFileReader::snapshots() const {
  std::vector<SnapshotInfo> out;
  if (!has_link(file_, "snapshots")) return out;
  const h5::Id g(H5Gopen2(file_, "snapshots", H5P_DEFAULT));
  H5G_info_t info;
  H5Gget_info(g, &info);
  std::vector<int> indices;
  for (hsize_t k = 0; k < info.nlinks; ++k) {
    char name[64];
    if (H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, k, name, sizeof name, H5P_DEFAULT) < 0) continue;
    char* end = nullptr;
    const long v = std::strtol(name, &end, 10);
    if (end && *end == '\0' && end != name) indices.push_back(static_cast<int>(v));
  }
  std::sort(indices.begin(), indices.end());
  for (int k : indices) {
    const std::string name = std::to_string(k);
    const h5::Id s(H5Gopen2(g, name.c_str(), H5P_DEFAULT));
    SnapshotInfo si;
    si.index = k;
    read_snapshot_header(s, path_ + ":/snapshots/" + name, si);
    out.push_back(si);
  }
  return out;
}

Snapshot RunFileReader::snapshot(int index) const {
  const std::string name = "snapshots/" + std::to_string(index);
  const std::string where = path_ + ":/" + name;
  if (!has_link(file_, "snapshots") || !has_link(file_, name)) throw AnalysisIOError(where + " missing");
  const h5::Id g(H5Gopen2(file_, name.c_str(), H5P_DEFAULT));
  Snapshot s;
  s.index = index;
  try {
    read_snapshot_header(g, where, s);
    s.pos = read_vec2(g, "position");
    s.vel = read_vec2(g, "velocity");
    s.radius = read_doubles(g, "radius");
    s.omega = read_doubles(g, "omega");
    if (has_link(g, "contacts")) {
      s.contact_mu_r = read_optional(g, "contacts/mu_r");
      s.contact_mu_s = read_optional(g, "contacts/mu_s");
    }
  } catch (const AnalysisIOError& e) {
    throw AnalysisIOError(where + ": " + e.what());
  }
  const std::size_t n = s.pos.size();
  if (s.vel.size() != n || s.radius.size() != n || s.omega.size() != n)
    throw AnalysisIOError(where + ": position, velocity, radius and omega differ in length");
  return s;
}

namespace {

// Coulomb-cap flags as stored, or from the forces where the file predates them.
std::vector<int> cap_flags(hid_t c, const char* flag, const std::vector<Vec2>& force, const std::vector<double>& fn,
                           const std::vector<double>& mu) {
  std::vector<int> out(fn.size(), 0);
  if (has_link(c, flag)) {
    const std::vector<double> v = read_doubles(c, flag);
    for (std::size_t k = 0; k < out.size() && k < v.size(); ++k) out[k] = v[k] != 0;
  } else if (force.size() == fn.size() && mu.size() == fn.size()) {
    for (std::size_t k = 0; k < out.size(); ++k) out[k] = fn[k] > 0 && force[k].norm() >= (1 - 1e-9) * mu[k] * fn[k];
  }
  return out;
}

std::vector<std::int64_t> read_ids(hid_t loc, const std::string& name) {
  return h5::read_dataset<AnalysisIOError, std::int64_t>(loc, name);
}

}  // namespace

SnapshotNetwork RunFileReader::network(int index) const {
  const std::string name = "snapshots/" + std::to_string(index);
  if (!has_link(file_, "snapshots") || !has_link(file_, name)) throw AnalysisIOError(path_ + ":/" + name + " missing");
  const h5::Id g(H5Gopen2(file_, name.c_str(), H5P_DEFAULT));
  SnapshotNetwork n;
  try {
    n.id = read_ids(g, "id");
    n.contact_count = read_optional(g, "contact_count");
    if (has_link(g, "contacts")) {
      const h5::Id c(H5Gopen2(g, "contacts", H5P_DEFAULT));
      n.i = read_ids(c, "i");
      n.j = read_ids(c, "j");
      n.fn = read_doubles(c, "fn");
      n.ft = read_vec2(c, "ft");
      const std::vector<Vec2> fr = read_vec2(c, "fr");
      n.sliding = cap_flags(c, "sliding", n.ft, n.fn, read_optional(c, "mu_s"));
      n.rolling = cap_flags(c, "rolling", fr, n.fn, read_optional(c, "mu_r"));
    }
  } catch (const AnalysisIOError& e) {
    throw AnalysisIOError(path_ + ":/" + name + ": " + e.what());
  }
  return n;
}

// ---- results ---------------------------------------------------------------------------

std::vector<SummaryNumber> summary_numbers(const AnalysisResults& r) {
  const Rheology& h = r.rheology;
  const AnalysisOptions& o = r.setup.options;
  const double outside = r.omega_pdf.below + r.omega_pdf.above;
  return {
      {"from_strain", o.from_strain, "1"},
      {"jammed", r.flow.jammed ? 1.0 : 0.0, "1"},
      {"strain_start", h.strain_start, "1"},
      {"strain_end", h.strain_end, "1"},
      {"time_span", h.time_span, "t0"},
      {"intervals", double(h.intervals), "1"},
      {"mean_shear_rate", h.mean_rate, "1/t0"},
      {"mean_shear_rate_err", h.mean_rate_err, "1/t0"},
      {"std_shear_rate", h.std_rate, "1/t0"},
      {"stress_xy", h.stress_xy, "sigma0"},
      {"eta_r", h.eta_r, "1"},
      {"eta_r_err", h.eta_r_err, "1"},
      {"particle_shear_stress", h.particle_xy, "sigma0"},
      {"pressure", h.pressure, "sigma0"},
      {"mu_macro", h.mu, "1"},
      {"mu_macro_err", h.mu_err, "1"},
      {"contacts", h.contacts, "1"},
      {"z", h.z, "1"},
      {"z_net", h.z_net, "1"},
      {"z_net_err", h.z_net_err, "1"},
      {"overlap_mean", h.overlap_mean, "h_r"},
      {"overlap_max", h.overlap_max, "h_r"},
      {"sliding_capped_fraction", h.sliding_capped, "1"},
      {"rolling_capped_fraction", h.rolling_capped, "1"},
      {"snapshots_total", double(r.snapshots_total), "1"},
      {"snapshots_used", double(r.snapshots.size()), "1"},
      {"phi", r.phi, "1"},
      {"T_g", r.T_g, "1"},
      {"T_g_err", r.T_g_err, "1"},
      {"T_rot", r.T_rot, "1"},
      {"T_rot_err", r.T_rot_err, "1"},
      {"T_ratio", r.T_ratio, "1"},
      {"C_omega_contact", r.C_w_contact, "1"},
      {"C_vx_contact", r.C_vx_contact, "1"},
      {"C_vy_contact", r.C_vy_contact, "1"},
      {"contact_pairs", r.corr.pairs.empty() ? kNaN : r.corr.pairs.front(), "1"},
      {"g_contact", r.corr.g.empty() ? kNaN : r.corr.g.front(), "1"},
      {"omega_samples", r.omega_pdf.total(), "1"},
      {"omega_outside_fraction", r.omega_pdf.total() > 0 ? outside / r.omega_pdf.total() : kNaN, "1"},
      {"mu_r_contacts", r.mu_r.contacts, "1"},
      {"mu_r_mean", r.mu_r.mean, "1"},
      {"mu_r_predicted_mean", r.mu_r.predicted_mean, "1"},
      {"mu_s_contacts", r.mu_s.contacts, "1"},
      {"mu_s_mean", r.mu_s.mean, "1"},
      {"mu_s_predicted_mean", r.mu_s.predicted_mean, "1"},
      {"corr_range", o.corr_range, "a_s"},
      {"corr_bins", double(o.corr_bins), "1"},
      {"omega_max", o.omega_max, "1"},
      {"omega_bins", double(o.omega_bins), "1"},
      {"mu_bins", double(o.mu_bins), "1"},
      {"blocks", double(o.blocks), "1"},
  };
}

std::vector<std::pair<std::string, std::string>> summary_strings(const AnalysisResults& r) {
  return {{"state", r.flow.state},
          {"file_state", r.setup.run.state},
          {"jam_reason", r.flow.jammed ? r.flow.reason : std::string()},
          {"mu_r_texture", to_string(r.setup.run.mu_r_texture)},
          {"mu_s_texture", to_string(r.setup.run.mu_s_texture)},
          {"friction_rule", to_string(r.setup.run.friction_rule)},
          {"stress_unit", kStressUnitName}};
}

void write_analysis_h5(const std::string& run_path, const AnalysisResults& r) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  h5::Id f(H5Fopen(run_path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT));
  if (!f.valid()) throw AnalysisIOError("cannot open '" + run_path + "' for writing /analysis");
  {
    if (has_link(f, "analysis")) check(H5Ldelete(f, "analysis", H5P_DEFAULT), "replace", "/analysis");
    ResultGroup a(f, "analysis");
    for (const SummaryNumber& n : summary_numbers(r)) a.put(n.name, n.value, n.unit);
    for (const auto& [k, v] : summary_strings(r)) a.put(k, v);
    a.put("code_version", code_version());
    a.put("analysed_at", utc_now());

    ResultGroup rheology(a.id(), "rheology");
    put_columns(rheology, rheology_columns(r.rheology));
    ResultGroup snapshots(a.id(), "snapshots");
    put_columns(snapshots, snapshot_columns(r.snapshots));
    ResultGroup omega(a.id(), "omega_pdf");  // P(ω'), ω' = ω/γ̇
    put_columns(omega, histogram_columns(r.omega_pdf, true));
    omega.put("below", r.omega_pdf.below, "1");
    omega.put("above", r.omega_pdf.above, "1");
    omega.put("total", r.omega_pdf.total(), "1");
    ResultGroup corr(a.id(), "correlation");
    put_columns(corr, correlation_columns(r.corr));
    corr.put("bin_edges", edges_of(r.setup.gaps), "a_s");
    corr.put("mean_vx2", r.corr.mean_vx2, "1");
    corr.put("mean_vy2", r.corr.mean_vy2, "1");
    corr.put("mean_omega2", r.corr.mean_w2, "1");
    corr.put("h_r", r.setup.gaps.h_r, "a_s");
    ResultGroup contacts(a.id(), "contacts");
    put_friction(contacts.id(), "mu_r", r.mu_r);
    put_friction(contacts.id(), "mu_s", r.mu_s);
  }
  if (f.close() < 0) throw AnalysisIOError("error closing '" + run_path + "'");
}

void write_analysis_json(const std::string& json_path, const std::string& run_path, const AnalysisResults& r,
                         const RunMetadata& meta) {
  std::ofstream out(json_path);
  if (!out) throw AnalysisIOError("cannot write '" + json_path + "'");
  out << "{\n  \"file\": " << json_str(run_path) << ",\n  \"code_version\": " << json_str(code_version())
      << ",\n  \"analysed_at\": " << json_str(utc_now());
  for (const auto& [k, v] : summary_strings(r)) out << ",\n  " << json_str(k) << ": " << json_str(v);
  for (const SummaryNumber& n : summary_numbers(r)) out << ",\n  " << json_str(n.name) << ": " << json_num(n.value);
  out << ",\n  \"units\": {";
  bool first_unit = true;
  for (const SummaryNumber& n : summary_numbers(r)) {
    out << (first_unit ? "\n" : ",\n") << "    " << json_str(n.name) << ": " << json_str(n.unit);
    first_unit = false;
  }
  out << "\n  }";
  out << ",\n  \"parameters\": {";
  bool first = true;
  for (const auto& [k, v] : meta.numbers) {
    out << (first ? "\n" : ",\n") << "    " << json_str(k) << ": " << json_num(v);
    first = false;
  }
  for (const auto& [k, v] : meta.strings) {
    out << (first ? "\n" : ",\n") << "    " << json_str(k) << ": " << json_str(v);
    first = false;
  }
  out << "\n  }\n}\n";
  if (!out) throw AnalysisIOError("error writing '" + json_path + "'");
}

std::vector<std::string> write_analysis_csv(const std::string& stem, const AnalysisResults& r) {
  std::vector<std::string> paths;
  const std::pair<const char*, Columns> tables[] = {{"rheology_blocks", rheology_columns(r.rheology)},
                                                    {"snapshots", snapshot_columns(r.snapshots)},
                                                    {"omega_pdf", histogram_columns(r.omega_pdf, true)},
                                                    {"correlation", correlation_columns(r.corr)},
                                                    {"mu_r", friction_columns(r.mu_r)},
                                                    {"mu_s", friction_columns(r.mu_s)}};
  for (const auto& [name, columns] : tables) {
    Table t;
    for (const Column& c : columns)
      if (c.csv) t.add(c.csv, c.values);
    paths.push_back(stem + "." + name + ".csv");
    t.write(paths.back());
  }
  return paths;
}

}  // namespace thicken
