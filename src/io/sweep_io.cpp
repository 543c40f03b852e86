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

Products tabulate(const SweepResults& r) {
  Products t;
  const auto& Q = quantity_names();

  t.points.header = {"surface", "stress", "phi", "runs", "flowing", "jammed", "state", "in_fit", "flow_class",
                     "dphi", "dphi_err", "shear_rate_std"};
  for (const std::string& q : Q)
    for (const char* suffix : {"", "_err", "_seed_std", "_n"}) t.points.header.push_back(q + suffix);
  for (const SweepPoint& p : r.points) {
    std::vector<std::string> row = {p.surface, key(p.stress), key(p.phi), std::to_string(p.runs),
                                    std::to_string(p.flowing), std::to_string(p.jammed), p.state, yes(p.in_fit),
                                    p.flow_class, num(p.dphi), num(p.dphi_err), num(p.rate_std)};
    Columns& h = t.h_points;
    h.str("surface").push_back(p.surface);
    h.num("stress").push_back(p.stress);
    h.num("phi").push_back(p.phi);
    h.num("runs").push_back(p.runs);
    h.num("flowing").push_back(p.flowing);
    h.num("jammed").push_back(p.jammed);
    h.str("state").push_back(p.state);
    h.num("in_fit").push_back(p.in_fit);
    h.str("flow_class").push_back(p.flow_class);
    h.num("dphi").push_back(p.dphi);
    h.num("dphi_err").push_back(p.dphi_err);
    h.num("shear_rate_std").push_back(p.rate_std);
    for (const std::string& q : Q) {
      const SeedAverage& a = p.q.at(q);
      for (auto [suffix, v] : {std::pair<const char*, double>{"", a.mean}, {"_err", a.err}, {"_seed_std", a.std},
                               {"_n", double(a.n)}}) {
        row.push_back(num(v));
        h.num(q + suffix).push_back(v);
      }
    }
    t.points.rows.push_back(row);
  }

  t.phi_m.header = {"surface", "stress", "phi_m", "phi_m_err", "n_points", "alpha", "alpha_err", "C", "C_err",
                    "chi2", "dof", "cov_scale", "phi_m_err_boot", "form", "ok", "phi_used", "phi_jammed", "message"};
  for (const SweepFit& f : r.fits) {
    const MaronPierceFit& m = f.fit;
    t.phi_m.rows.push_back({f.surface, key(f.stress), num(m.phi_m), num(m.phi_m_err), std::to_string(m.n),
                            num(m.alpha), num(m.alpha_err), num(m.C), num(m.C_err), num(m.chi2),
                            std::to_string(m.dof), num(m.scale), num(m.phi_m_err_boot), m.form, yes(m.ok),
                            joined(m.phi_used), key(f.phi_jammed), m.message});
    Columns& h = t.h_fits;
    h.str("surface").push_back(f.surface);
    h.num("stress").push_back(f.stress);
    for (auto [n, v] : std::vector<std::pair<const char*, double>>{
             {"phi_m", m.phi_m}, {"phi_m_err", m.phi_m_err}, {"n_points", double(m.n)}, {"alpha", m.alpha},
             {"alpha_err", m.alpha_err}, {"C", m.C}, {"C_err", m.C_err}, {"chi2", m.chi2}, {"dof", double(m.dof)},
             {"cov_scale", m.scale}, {"phi_m_err_boot", m.phi_m_err_boot}, {"ok", double(m.ok)},
             {"phi_jammed", f.phi_jammed}})
      h.num(n).push_back(v);
    h.str("form").push_back(m.form);
    h.str("phi_used").push_back(joined(m.phi_used));
    h.str("message").push_back(m.message);
  }

  t.flow_class.header = {"surface", "phi", "class", "flowing", "jammed", "max_slope", "min_slope", "jam_stress",
                         "reason"};
  t.flow_slopes.header = {"surface", "phi", "stress_lo", "stress_hi", "slope", "slope_err", "dlnrate_dlnstress"};
  for (const SweepCurve& c : r.curves) {
    const FlowClass& k = c.cls;
    t.flow_class.rows.push_back({c.surface, key(c.phi), k.cls, std::to_string(k.flowing), std::to_string(k.jammed),
                                 num(k.max_slope), num(k.min_slope), num(k.jam_stress), k.reason});
    Columns& h = t.h_curves;
    h.str("surface").push_back(c.surface);
    h.num("phi").push_back(c.phi);
    h.str("class").push_back(k.cls);
    h.num("flowing").push_back(k.flowing);
    h.num("jammed").push_back(k.jammed);
    h.num("max_slope").push_back(k.max_slope);
    h.num("min_slope").push_back(k.min_slope);
    h.num("jam_stress").push_back(k.jam_stress);
    h.str("reason").push_back(k.reason);
    for (std::size_t s = 0; s < k.slope.size(); ++s) {
      t.flow_slopes.rows.push_back({c.surface, key(c.phi), key(k.stress_lo[s]), key(k.stress_hi[s]), num(k.slope[s]),
                                    num(k.slope_err[s]), num(1 - k.slope[s])});
      Columns& g = t.h_slopes;
      g.str("surface").push_back(c.surface);
      g.num("phi").push_back(c.phi);
      g.num("stress_lo").push_back(k.stress_lo[s]);
      g.num("stress_hi").push_back(k.stress_hi[s]);
      g.num("slope").push_back(k.slope[s]);
      g.num("slope_err").push_back(k.slope_err[s]);
      g.num("dlnrate_dlnstress").push_back(1 - k.slope[s]);
    }
  }

  t.matched.header = {"surface", "stress", "dphi", "phi"};
  for (const std::string& q : Q) {
    t.matched.header.push_back(q);
    t.matched.header.push_back(q + "_err");
  }
  for (const MatchedRow& m : r.matched) {
    std::vector<std::string> row = {m.surface, key(m.stress), key(m.dphi), num(m.phi)};
    Columns& h = t.h_matched;
    h.str("surface").push_back(m.surface);
    h.num("stress").push_back(m.stress);
    h.num("dphi").push_back(m.dphi);
    h.num("phi").push_back(m.phi);
    for (const std::string& q : Q) {
      const Measured& v = m.q.at(q);
      row.push_back(num(v.value));
      row.push_back(num(v.err));
      h.num(q).push_back(v.value);
      h.num(q + "_err").push_back(v.err);
    }
    t.matched.rows.push_back(row);
  }

  t.state.header = {"surface", "stress", "phi", "seed", "state", "jammed", "group_state", "flow_class", "dphi",
                    "eta_r", "eta_r_err", "shear_rate", "shear_rate_err", "shear_rate_std", "file"};
  for (const SweepRun& run : r.runs) {
    const SweepPoint* p = point_of(r, run);
    auto val = [&](const char* q) { auto it = run.q.find(q); return it == run.q.end() ? Measured{} : it->second; };
    const Measured eta = val("eta_r"), rate = val("shear_rate");
    t.state.rows.push_back({run.surface, key(run.stress), key(run.phi), key(run.seed), run.state, yes(run.jammed),
                            p ? p->state : "", p ? p->flow_class : "", num(p ? p->dphi : kNaN), num(eta.value),
                            num(eta.err), num(rate.value), num(rate.err), num(run.rate_std), run.file});
    Columns& h = t.h_runs;
    h.str("surface").push_back(run.surface);
    h.num("stress").push_back(run.stress);
    h.num("phi").push_back(run.phi);
    h.num("seed").push_back(run.seed);
    h.str("state").push_back(run.state);
    h.num("jammed").push_back(run.jammed);
    h.str("group_state").push_back(p ? p->state : "");
    h.str("flow_class").push_back(p ? p->flow_class : "");
    h.num("dphi").push_back(p ? p->dphi : kNaN);
    for (const std::string& q : Q) {
      const Measured v = val(q.c_str());
      h.num(q).push_back(v.value);
      h.num(q + "_err").push_back(v.err);
    }
    h.num("shear_rate_std").push_back(run.rate_std);
    h.str("file").push_back(run.file);
  }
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
