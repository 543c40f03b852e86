// Inputs and outputs of `thicken sweep` (docs/analysis.md §16, docs/file-format.md).
#include "thicken/sweep_io.hpp"
#include "thicken/info.hpp"
#include "h5.hpp"
#include "text.hpp"
#include <hdf5.h>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <cstdio>
#include <set>

namespace thicken {

namespace fs = std::filesystem;
using text::csv_cell;
using text::json_num;
using text::json_str;
using text::num;

namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

bool run_file_name(const fs::path& p) {
  const std::string name = p.filename().string();
  return ends_with(name, ".h5") && !ends_with(name, ".chk.h5") && !ends_with(name, ".chk.prev.h5") &&
         name != "sweep.h5";
}

// ---- tables ----------------------------------------------------------------------------

struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  void write(const std::string& path) const {
    std::ofstream out(path);
    if (!out) throw SweepIOError("cannot write '" + path + "'");
    for (std::size_t c = 0; c < header.size(); ++c) out << (c ? "," : "") << header[c];
    out << "\n";
    for (const auto& row : rows) {
      for (std::size_t c = 0; c < row.size(); ++c) out << (c ? "," : "") << csv_cell(row[c]);
      out << "\n";
    }
    if (!out) throw SweepIOError("error writing '" + path + "'");
  }
};

// Columns of one HDF5 group: numbers and strings by name, in insertion order.
struct Columns {
  std::vector<std::pair<std::string, std::vector<double>>> numbers;
  std::vector<std::pair<std::string, std::vector<std::string>>> strings;
  std::vector<double>& num(const std::string& name) {
    for (auto& [n, v] : numbers)
      if (n == name) return v;
    numbers.emplace_back(name, std::vector<double>{});
    return numbers.back().second;
  }
  std::vector<std::string>& str(const std::string& name) {
    for (auto& [n, v] : strings)
      if (n == name) return v;
    strings.emplace_back(name, std::vector<std::string>{});
    return strings.back().second;
  }
};

const std::vector<std::string>& quantity_names() { return sweep_quantities(); }

std::string yes(bool b) { return b ? "1" : "0"; }

// σ̃, φ and seeds as set on the command line: 12 significant digits (0.6, not 0.59999999999999998).
std::string key(double v) {
  if (!std::isfinite(v)) return "nan";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.12g", v);
  return buf;
}

// ---- HDF5 ------------------------------------------------------------------------------

h5::Id make_group(hid_t loc, const std::string& name) {
  return h5::Id(h5::ensure_id<SweepIOError>(H5Gcreate2(loc, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                                            "create group " + name));
}

// A 1-D dataset of fixed-length strings (the longest plus a NUL).
void write_strings(hid_t loc, const std::string& name, const std::vector<std::string>& v) {
  std::size_t width = 1;
  for (const std::string& s : v) width = std::max(width, s.size() + 1);
  std::vector<char> buf(width * v.size(), '\0');
  for (std::size_t k = 0; k < v.size(); ++k) std::copy(v[k].begin(), v[k].end(), buf.begin() + k * width);
  const h5::Id t(H5Tcopy(H5T_C_S1));
  H5Tset_size(t, width);
  const hsize_t dims[1] = {v.size()};
  const h5::Id sp(H5Screate_simple(1, dims, nullptr));
  const h5::Id d(H5Dcreate2(loc, name.c_str(), t, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  const bool ok = d.valid() && (v.empty() || H5Dwrite(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) >= 0);
  if (!ok) throw SweepIOError("HDF5: cannot write dataset '" + name + "'");
}

void write_columns(hid_t loc, const std::string& name, const Columns& c) {
  const h5::Id g = make_group(loc, name);
  for (const auto& [n, v] : c.numbers) h5::write_dataset<SweepIOError>(g, n.c_str(), v);
  for (const auto& [n, v] : c.strings) write_strings(g, n, v);
}

// ---- the tables of a sweep --------------------------------------------------------------

struct Products {
  CsvTable points, phi_m, flow_class, flow_slopes, matched, state;
  Columns h_points, h_fits, h_curves, h_slopes, h_matched, h_runs;
};

const SweepPoint* point_of(const SweepResults& r, const SweepRun& run) {
  for (const SweepPoint& p : r.points)
    if (p.surface == run.surface && std::abs(p.stress - run.stress) <= 1e-6 * std::abs(p.stress) &&
        std::abs(p.phi - run.phi) <= 1e-6 * std::abs(p.phi))
      return &p;
  return nullptr;
}

std::string joined(const std::vector<double>& v) {
  std::string s;
  for (double x : v) s += (s.empty() ? "" : ";") + key(x);
  return s;
}

// One row of a product, cell by cell into its CSV table and its HDF5 columns. A number's CSV
// text is `key` (as given on the command line), `real`, `count` or `flag`; `h5_only` cells are
// in the HDF5 group but not in the CSV table (which lists fewer quantities).
class Row {
 public:
  enum Text { key_text, real, count, flag, h5_only };
  Row(CsvTable& csv, Columns& h5) : csv_(csv), h5_(h5) {}
  Row& text(const std::string& name, const std::string& v) {
    cells_.push_back(v);
    h5_.str(name).push_back(v);
    return *this;
  }
  Row& number(const std::string& name, double v, Text as = real) {
    if (as != h5_only)
      cells_.push_back(as == key_text ? key(v) : as == count ? std::to_string(std::lround(v)) : as == flag ? yes(v != 0) : num(v));
    h5_.num(name).push_back(v);
    return *this;
  }
  void end() { csv_.rows.push_back(std::move(cells_)); }

 private:
  CsvTable& csv_;
  Columns& h5_;
  std::vector<std::string> cells_;
};

void tabulate_points(const SweepResults& r, Products& t) {
  t.points.header = {"surface", "stress", "phi", "runs", "flowing", "jammed", "state", "in_fit", "flow_class",
                     "dphi", "dphi_err", "shear_rate_std"};
  for (const std::string& q : quantity_names())
    for (const char* suffix : {"", "_err", "_seed_std", "_n"}) t.points.header.push_back(q + suffix);
  for (const SweepPoint& p : r.points) {
    Row row(t.points, t.h_points);
    row.text("surface", p.surface).number("stress", p.stress, Row::key_text).number("phi", p.phi, Row::key_text);
    row.number("runs", p.runs, Row::count).number("flowing", p.flowing, Row::count);
    row.number("jammed", p.jammed, Row::count).text("state", p.state).number("in_fit", p.in_fit, Row::flag);
    row.text("flow_class", p.flow_class).number("dphi", p.dphi).number("dphi_err", p.dphi_err);
    row.number("shear_rate_std", p.rate_std);
    for (const std::string& q : quantity_names()) {
      const SeedAverage& a = p.q.at(q);
      row.number(q, a.mean).number(q + "_err", a.err).number(q + "_seed_std", a.std).number(q + "_n", a.n);
    }
    row.end();
  }
}

void tabulate_fits(const SweepResults& r, Products& t) {
  t.phi_m.header = {"surface", "stress", "phi_m", "phi_m_err", "n_points", "alpha", "alpha_err", "C", "C_err",
                    "chi2", "dof", "cov_scale", "phi_m_err_boot", "form", "ok", "phi_used", "phi_jammed", "message"};
  for (const SweepFit& f : r.fits) {
    const MaronPierceFit& m = f.fit;
    Row row(t.phi_m, t.h_fits);
    row.text("surface", f.surface).number("stress", f.stress, Row::key_text);
    row.number("phi_m", m.phi_m).number("phi_m_err", m.phi_m_err).number("n_points", m.n, Row::count);
    row.number("alpha", m.alpha).number("alpha_err", m.alpha_err).number("C", m.C).number("C_err", m.C_err);
    row.number("chi2", m.chi2).number("dof", m.dof, Row::count).number("cov_scale", m.scale);
    row.number("phi_m_err_boot", m.phi_m_err_boot).text("form", m.form).number("ok", m.ok, Row::flag);
    row.text("phi_used", joined(m.phi_used)).number("phi_jammed", f.phi_jammed, Row::key_text);
    row.text("message", m.message).end();
  }
}

void tabulate_curves(const SweepResults& r, Products& t) {
  t.flow_class.header = {"surface", "phi", "class", "flowing", "jammed", "max_slope", "min_slope", "jam_stress",
                         "reason"};
  t.flow_slopes.header = {"surface", "phi", "stress_lo", "stress_hi", "slope", "slope_err", "dlnrate_dlnstress"};
  for (const SweepCurve& c : r.curves) {
    const FlowClass& k = c.cls;
    Row row(t.flow_class, t.h_curves);
    row.text("surface", c.surface).number("phi", c.phi, Row::key_text).text("class", k.cls);
    row.number("flowing", k.flowing, Row::count).number("jammed", k.jammed, Row::count);
    row.number("max_slope", k.max_slope).number("min_slope", k.min_slope).number("jam_stress", k.jam_stress);
    row.text("reason", k.reason).end();
    for (std::size_t s = 0; s < k.slope.size(); ++s) {
      Row slope(t.flow_slopes, t.h_slopes);
      slope.text("surface", c.surface).number("phi", c.phi, Row::key_text);
      slope.number("stress_lo", k.stress_lo[s], Row::key_text).number("stress_hi", k.stress_hi[s], Row::key_text);
      slope.number("slope", k.slope[s]).number("slope_err", k.slope_err[s]);
      slope.number("dlnrate_dlnstress", 1 - k.slope[s]).end();
    }
  }
}

void tabulate_matched(const SweepResults& r, Products& t) {
  t.matched.header = {"surface", "stress", "dphi", "phi"};
  for (const std::string& q : quantity_names()) {
    t.matched.header.push_back(q);
    t.matched.header.push_back(q + "_err");
  }
  for (const MatchedRow& m : r.matched) {
    Row row(t.matched, t.h_matched);
    row.text("surface", m.surface).number("stress", m.stress, Row::key_text);
    row.number("dphi", m.dphi, Row::key_text).number("phi", m.phi);
    for (const std::string& q : quantity_names()) {
      const Measured& v = m.q.at(q);
      row.number(q, v.value).number(q + "_err", v.err);
    }
    row.end();
  }
}

// The state diagram (CSV: η_r and γ̇ only) and /runs (every quantity).
void tabulate_runs(const SweepResults& r, Products& t) {
  t.state.header = {"surface", "stress", "phi", "seed", "state", "jammed", "group_state", "flow_class", "dphi",
                    "eta_r", "eta_r_err", "shear_rate", "shear_rate_err", "shear_rate_std", "file"};
  for (const SweepRun& run : r.runs) {
    const SweepPoint* p = point_of(r, run);
    Row row(t.state, t.h_runs);
    row.text("surface", run.surface).number("stress", run.stress, Row::key_text);
    row.number("phi", run.phi, Row::key_text).number("seed", run.seed, Row::key_text).text("state", run.state);
    row.number("jammed", run.jammed, Row::flag).text("group_state", p ? p->state : "");
    row.text("flow_class", p ? p->flow_class : "").number("dphi", p ? p->dphi : kNaN);
    for (const std::string& q : quantity_names()) {
      const auto it = run.q.find(q);
      const Measured v = it == run.q.end() ? Measured{} : it->second;
      const Row::Text as = q == "eta_r" || q == "shear_rate" ? Row::real : Row::h5_only;
      row.number(q, v.value, as).number(q + "_err", v.err, as);
    }
    row.number("shear_rate_std", run.rate_std).text("file", run.file).end();
  }
}

Products tabulate(const SweepResults& r) {
  Products t;
  tabulate_points(r, t);
  tabulate_fits(r, t);
  tabulate_curves(r, t);
  tabulate_matched(r, t);
  tabulate_runs(r, t);
  return t;
}

void write_h5(const std::string& path, const SweepResults& r, const Products& t,
              const std::vector<std::pair<std::string, std::string>>& settings) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  h5::Id f(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT));
  if (!f.valid()) throw SweepIOError("cannot create '" + path + "'");
  {
    h5::write_attr<SweepIOError>(f, "code_version", code_version());
    h5::write_attr<SweepIOError>(f, "created_at", text::utc_now());
    h5::write_attr<SweepIOError>(f, "model", std::string("eta_r = C (1 - phi/phi_m)^(-alpha)"));
    h5::write_attr<SweepIOError>(f, "stress_unit", std::string(kStressUnitName));
    for (const auto& [k, v] : settings) h5::write_attr<SweepIOError>(f, k.c_str(), v);
    write_strings(f, "surfaces", r.surfaces);
    write_columns(f, "points", t.h_points);
    write_columns(f, "fits", t.h_fits);
    write_columns(f, "flow_class", t.h_curves);
    write_columns(f, "flow_slopes", t.h_slopes);
    write_columns(f, "matched", t.h_matched);
    write_columns(f, "runs", t.h_runs);
  }
  if (f.close() < 0) throw SweepIOError("error closing '" + path + "'");
}

// sweep.json: settings, surfaces, fits, classes, points, skipped files.
void write_json(const std::string& path, const SweepResults& r, const std::vector<SkippedRun>& skipped,
                const std::vector<std::pair<std::string, std::string>>& settings) {
  std::ofstream out(path);
  if (!out) throw SweepIOError("cannot write '" + path + "'");
  out << "{\n  \"code_version\": " << json_str(code_version()) << ",\n  \"created_at\": "
      << json_str(text::utc_now()) << ",\n  \"model\": \"eta_r = C (1 - phi/phi_m)^(-alpha)\",\n  \"stress_unit\": "
      << json_str(kStressUnitName) << ",\n  \"settings\": {";
  for (std::size_t k = 0; k < settings.size(); ++k)
    out << (k ? ", " : "") << json_str(settings[k].first) << ": " << json_str(settings[k].second);
  out << "},\n  \"surfaces\": [";
  for (std::size_t k = 0; k < r.surfaces.size(); ++k) out << (k ? ", " : "") << json_str(r.surfaces[k]);
  out << "],\n  \"phi_m\": [";
  for (std::size_t k = 0; k < r.fits.size(); ++k) {
    const MaronPierceFit& m = r.fits[k].fit;
    out << (k ? "," : "") << "\n    {\"surface\": " << json_str(r.fits[k].surface) << ", \"stress\": "
        << json_num(r.fits[k].stress) << ", \"ok\": " << (m.ok ? "true" : "false") << ", \"phi_m\": "
        << json_num(m.phi_m) << ", \"phi_m_err\": " << json_num(m.phi_m_err) << ", \"phi_m_err_boot\": "
        << json_num(m.phi_m_err_boot) << ", \"alpha\": " << json_num(m.alpha) << ", \"alpha_err\": "
        << json_num(m.alpha_err) << ", \"C\": " << json_num(m.C) << ", \"C_err\": " << json_num(m.C_err)
        << ", \"chi2\": " << json_num(m.chi2) << ", \"dof\": " << m.dof << ", \"n_points\": " << m.n
        << ", \"form\": " << json_str(m.form) << ", \"phi_jammed\": " << json_num(r.fits[k].phi_jammed)
        << ", \"phi_used\": [";
    for (std::size_t i = 0; i < m.phi_used.size(); ++i) out << (i ? ", " : "") << key(m.phi_used[i]);
    out << "], \"message\": " << json_str(m.message) << "}";
  }
  out << "\n  ],\n  \"flow_class\": [";
  for (std::size_t k = 0; k < r.curves.size(); ++k) {
    const FlowClass& c = r.curves[k].cls;
    out << (k ? "," : "") << "\n    {\"surface\": " << json_str(r.curves[k].surface) << ", \"phi\": "
        << json_num(r.curves[k].phi) << ", \"class\": " << json_str(c.cls) << ", \"max_slope\": "
        << json_num(c.max_slope) << ", \"min_slope\": " << json_num(c.min_slope) << ", \"jam_stress\": "
        << json_num(c.jam_stress) << ", \"reason\": " << json_str(c.reason) << "}";
  }
  out << "\n  ],\n  \"points\": [";
  for (std::size_t k = 0; k < r.points.size(); ++k) {
    const SweepPoint& p = r.points[k];
    out << (k ? "," : "") << "\n    {\"surface\": " << json_str(p.surface) << ", \"stress\": " << json_num(p.stress)
        << ", \"phi\": " << json_num(p.phi) << ", \"runs\": " << p.runs << ", \"flowing\": " << p.flowing
        << ", \"jammed\": " << p.jammed << ", \"state\": " << json_str(p.state) << ", \"in_fit\": "
        << (p.in_fit ? "true" : "false") << ", \"flow_class\": " << json_str(p.flow_class) << ", \"dphi\": "
        << json_num(p.dphi);
    for (const std::string& q : quantity_names())
      out << ", " << json_str(q) << ": " << json_num(p.q.at(q).mean) << ", " << json_str(q + "_err") << ": "
          << json_num(p.q.at(q).err);
    out << "}";
  }
  out << "\n  ],\n  \"runs\": [";
  for (std::size_t k = 0; k < r.runs.size(); ++k)
    out << (k ? "," : "") << "\n    {\"file\": " << json_str(r.runs[k].file) << ", \"state\": "
        << json_str(r.runs[k].state) << "}";
  out << "\n  ],\n  \"skipped\": [";
  for (std::size_t k = 0; k < skipped.size(); ++k)
    out << (k ? "," : "") << "\n    {\"file\": " << json_str(skipped[k].file) << ", \"reason\": "
        << json_str(skipped[k].reason) << "}";
  out << "\n  ]\n}\n";
  if (!out) throw SweepIOError("error writing '" + path + "'");
}

}  // namespace

// ---------------------------------------------------------------------------------------

std::vector<std::string> sweep_inputs(const std::vector<std::string>& paths) {
  std::set<std::string> found;
  for (const std::string& p : paths) {
    std::error_code ec;
    if (fs::is_directory(p, ec)) {
      for (auto it = fs::recursive_directory_iterator(p, ec); !ec && it != fs::recursive_directory_iterator();
           it.increment(ec))
        if (it->is_regular_file(ec) && run_file_name(it->path())) found.insert(it->path().lexically_normal().string());
    } else if (fs::is_regular_file(p, ec)) {
      found.insert(fs::path(p).lexically_normal().string());
    } else {
      throw SweepIOError("'" + p + "': no such file or directory");
    }
  }
  return {found.begin(), found.end()};
}

RunMetadata analysis_metadata(const AnalysisResults& r) {
  RunMetadata m;
  for (const SummaryNumber& n : summary_numbers(r)) m.numbers[n.name] = n.value;
  for (const auto& [k, v] : summary_strings(r)) m.strings[k] = v;
  return m;
}

SweepRun sweep_run(const std::string& file, const RunMetadata& params, const RunMetadata& a) {
  SweepRun r;
  r.file = file;
  r.surface = surface_label(params.number("mu_s", 1), params.text("mu_s_texture", "none"), params.number("mu_r", 0),
                            params.text("mu_r_texture", "none"), params.text("friction_rule", "min"),
                            params.number("texture_peak", 1));
  r.stress = params.number("stress", kNaN);
  r.phi = params.number("phi", kNaN);
  r.seed = params.number("seed", kNaN);
  r.N = params.number("N", kNaN);
  r.state = a.text("state", "");
  r.jammed = a.number("jammed", 0) != 0;
  r.rate_std = a.number("std_shear_rate", kNaN);
  auto get = [&](const char* value, const char* err) {
    return Measured{a.number(value, kNaN), err ? a.number(err, kNaN) : kNaN};
  };
  r.q["eta_r"] = get("eta_r", "eta_r_err");
  r.q["shear_rate"] = get("mean_shear_rate", "mean_shear_rate_err");
  r.q["z_net"] = get("z_net", "z_net_err");
  r.q["C_omega_contact"] = get("C_omega_contact", nullptr);
  r.q["T_g"] = get("T_g", "T_g_err");
  r.q["T_rot"] = get("T_rot", "T_rot_err");
  // T_g/T_rot: relative errors in quadrature (ignoring their correlation).
  const Measured tg = r.q["T_g"], tr = r.q["T_rot"];
  r.q["T_ratio"] = {a.number("T_ratio", kNaN), a.number("T_ratio", kNaN) * std::hypot(tg.err / tg.value, tr.err / tr.value)};
  r.q["mu_macro"] = get("mu_macro", "mu_macro_err");
  r.q["phi_measured"] = get("phi", nullptr);
  return r;
}

std::vector<std::string> write_sweep_outputs(const std::string& dir, const SweepResults& r,
                                             const std::vector<SkippedRun>& skipped,
                                             const std::vector<std::pair<std::string, std::string>>& settings) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) throw SweepIOError("cannot create the directory '" + dir + "'");
  const Products t = tabulate(r);
  std::vector<std::string> written;
  auto emit = [&](const std::string& name, const CsvTable& table) {
    const std::string p = (fs::path(dir) / name).string();
    table.write(p);
    written.push_back(p);
  };
  emit("points.csv", t.points);
  emit("phi_m.csv", t.phi_m);
  emit("flow_class.csv", t.flow_class);
  emit("flow_slopes.csv", t.flow_slopes);
  emit("matched.csv", t.matched);
  emit("state_diagram.csv", t.state);
  const std::string json = (fs::path(dir) / "sweep.json").string();
  write_json(json, r, skipped, settings);
  written.push_back(json);
  const std::string h5 = (fs::path(dir) / "sweep.h5").string();
  write_h5(h5, r, t, settings);
  written.push_back(h5);
  return written;
}

}  // namespace thicken
