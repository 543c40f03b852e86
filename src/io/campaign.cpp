// Campaign files (libyaml's document API) and the on-disk state of campaign runs.
#include "thicken/campaign.hpp"
#include "h5.hpp"
#include "thicken/checkpoint.hpp"
#include "thicken/options.hpp"
#include "thicken/params.hpp"
#include "thicken/run_lock.hpp"
#include <yaml.h>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <tuple>

namespace thicken {

namespace {

bool one_of(const std::string& s, std::initializer_list<const char*> words) {
  for (const char* w : words)
    if (s == w) return true;
  return false;
}

bool safe_name(const std::string& s) {
  if (s.empty() || s == "." || s == "..") return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-' || c == '+'))
      return false;
  return true;
}

double to_number(const std::string& s) { return std::strtod(s.c_str(), nullptr); }

// φ with 3 decimals, more when the value has more (phi0.760, phi0.7655).
std::string phi_text(double v) {
  int d = 3;
  while (d < 8 && std::fabs(std::round(v * std::pow(10.0, d)) / std::pow(10.0, d) - v) > 1e-12) ++d;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", d, v);
  return buf;
}

std::string short_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

// A run's name below its surface: phi<φ>_s<σ̃>_seed<seed>.
std::string grid_name(double phi, double stress, const std::string& seed) {
  return "phi" + phi_text(phi) + "_s" + short_number(stress) + "_seed" + seed;
}

// Sets name = value, replacing an earlier value in place.
void set_option(OptionList& list, const std::string& name, const std::string& value) {
  for (auto& [k, v] : list)
    if (k == name) {
      v = value;
      return;
    }
  list.emplace_back(name, value);
}

class YamlFile {
 public:
  YamlFile(const std::string& text, const std::string& file) : file_(file) {
    yaml_parser_t parser;
    yaml_parser_initialize(&parser);
    yaml_parser_set_input_string(&parser, reinterpret_cast<const unsigned char*>(text.data()), text.size());
    const bool ok = yaml_parser_load(&parser, &doc_);
    if (!ok) {
      std::ostringstream m;
      m << file << ":" << parser.problem_mark.line + 1 << ": malformed YAML: "
        << (parser.problem ? parser.problem : "parse error");
      if (parser.context) m << " " << parser.context << " (from line " << parser.context_mark.line + 1 << ")";
      yaml_parser_delete(&parser);
      throw CampaignError(m.str());
    }
    yaml_parser_delete(&parser);
  }
  ~YamlFile() { yaml_document_delete(&doc_); }
  YamlFile(const YamlFile&) = delete;
  YamlFile& operator=(const YamlFile&) = delete;

  yaml_node_t* root() { return yaml_document_get_root_node(&doc_); }
  yaml_node_t* node(int k) { return yaml_document_get_node(&doc_, k); }

  [[noreturn]] void fail(const yaml_node_t* at, const std::string& key, const std::string& what) const {
    std::ostringstream m;
    m << file_ << ":" << (at ? at->start_mark.line + 1 : 1) << ": ";
    if (!key.empty()) m << "key '" << key << "': ";
    m << what;
    throw CampaignError(m.str());
  }

  // The text of a scalar node; fails naming the key otherwise.
  std::string scalar(const yaml_node_t* n, const std::string& key) const {
    if (!n || n->type != YAML_SCALAR_NODE) fail(n, key, "expected a single value");
    return std::string(reinterpret_cast<const char*>(n->data.scalar.value), n->data.scalar.length);
  }

  // The (key, value) pairs of a mapping, with duplicate keys refused. An empty value ("mu_r0:")
  // reads as an empty mapping.
  std::vector<std::pair<std::string, yaml_node_t*>> pairs(yaml_node_t* n, const std::string& key,
                                                          std::vector<yaml_node_t*>* keys = nullptr) {
    std::vector<std::pair<std::string, yaml_node_t*>> out;
    if (n && n->type == YAML_SCALAR_NODE && n->data.scalar.length == 0) return out;
    if (!n || n->type != YAML_MAPPING_NODE) fail(n, key, "expected a mapping (name: value, ...)");
    for (yaml_node_pair_t* p = n->data.mapping.pairs.start; p < n->data.mapping.pairs.top; ++p) {
      yaml_node_t* k = node(p->key);
      const std::string name = scalar(k, key);
      for (const auto& [seen, v] : out)
        if (seen == name) fail(k, name, "given twice");
      out.emplace_back(name, node(p->value));
      if (keys) keys->push_back(k);
    }
    return out;
  }

  // The items of a sequence; a single value is a sequence of one.
  std::vector<yaml_node_t*> items(yaml_node_t* n, const std::string& key) {
    std::vector<yaml_node_t*> out;
    if (n && n->type == YAML_SCALAR_NODE) {
      out.push_back(n);
      return out;
    }
    if (!n || n->type != YAML_SEQUENCE_NODE) fail(n, key, "expected a list [a, b, ...]");
    for (yaml_node_item_t* i = n->data.sequence.items.start; i < n->data.sequence.items.top; ++i)
      out.push_back(node(*i));
    if (out.empty()) fail(n, key, "the list is empty");
    return out;
  }

 private:
  std::string file_;
  yaml_document_t doc_;
};

class CampaignParser {
 public:
  CampaignParser(const std::string& text, const std::string& file) : y_(text, file) { c_.file = file; }

  Campaign parse() {
    yaml_node_t* root = y_.root();
    if (!root) y_.fail(nullptr, "", "empty campaign file (needs surfaces:, phi:, stress:)");
    std::vector<yaml_node_t*> keys;
    const auto top = y_.pairs(root, "", &keys);
    yaml_node_t *surfaces = nullptr, *phi = nullptr, *stress = nullptr, *seeds = nullptr, *extra = nullptr;
    for (std::size_t k = 0; k < top.size(); ++k) {
      const auto& [key, value] = top[k];
      if (key == "surfaces") surfaces = value;
      else if (key == "phi") phi = value;
      else if (key == "stress") stress = value;
      else if (key == "seeds") seeds = value;
      else if (key == "extra") extra = value;
      else if (key == "refine") read_refine(value);
      else if (key == "dir") c_.dir = path_value(value, key);
      else add_option(common_, keys[k], value, key);
    }
    for (const auto& [required, given] : {std::pair{"surfaces", surfaces}, {"phi", phi}, {"stress", stress}})
      if (!given) y_.fail(root, required, "missing (a campaign needs surfaces:, phi: and stress:)");
    read_surfaces(surfaces);
    const auto phis = numbers(phi, "phi");
    const auto stresses = numbers(stress, "stress");
    const auto seed_list = read_seeds(seeds);
    for (const std::string& s : c_.surfaces)
      for (const auto& [ph, ph_node] : phis)
        for (const auto& [st, st_node] : stresses)
          for (const auto& [sd, sd_node] : seed_list) {
            CampaignRun r = make_run(s, ph, st, sd);
            r.name = s + "/" + grid_name(to_number(ph), to_number(st), sd);
            add_run(std::move(r), ph_node);
          }
    if (extra)
      for (yaml_node_t* e : y_.items(extra, "extra")) read_extra(e, seed_list.front().first);
    if (c_.dir.empty()) {
      std::string stem = c_.file.substr(c_.file.find_last_of('/') + 1);
      const auto dot = stem.find_last_of('.');
      c_.dir = dot == std::string::npos || dot == 0 ? stem + ".d" : stem.substr(0, dot);
    }
    return c_;
  }

 private:
  using Values = std::vector<std::pair<std::string, yaml_node_t*>>;

  std::string path_value(yaml_node_t* n, const std::string& key) {
    const std::string v = y_.scalar(n, key);
    if (v.empty() || v.find_first_of(" \t\n,") != std::string::npos)
      y_.fail(n, key, "expected a directory name without spaces or commas");
    return v;
  }

  // One `thicken run` option: a known name, a value of its type and range.
  void add_option(OptionList& list, yaml_node_t* key_node, yaml_node_t* value, const std::string& key) {
    if (one_of(key, {"output", "restart", "force"}))
      y_.fail(key_node, key, "set by the campaign itself; remove it");
    if (one_of(key, {"phi", "stress", "seed"}))
      y_.fail(key_node, key, "given by the phi:, stress: and seeds: lists (an extra: run has its own)");
    const std::string v = y_.scalar(value, key);
    if (v.empty()) y_.fail(value, key, "no value");
    if (v.find_first_of(" \t\n'\"\\$`") != std::string::npos)
      y_.fail(value, key, "a value without spaces, quotes or shell characters is needed");
    const bool solver = key.rfind("ksp_", 0) == 0 || key.rfind("pc_", 0) == 0 || key.rfind("mat_", 0) == 0;
    OptionKind kind = OptionKind::text;
    if (!solver) checked_value(value, key, key, &kind);
    if (kind == OptionKind::unknown)
      y_.fail(key_node, key, "not an option of thicken run (see 'thicken run -help'), and not a campaign "
                             "key (surfaces, phi, stress, seeds, extra, refine, dir)");
    set_option(list, key, v);
  }

  // The value of a scalar node checked as the value of `option`; errors name `key`.
  std::string checked_value(yaml_node_t* n, const std::string& key, const std::string& option,
                            OptionKind* kind = nullptr) {
    const std::string v = y_.scalar(n, key);
    try {
      const OptionKind k = check_option_value(option, v);
      if (kind) *kind = k;
    } catch (const OptionError& e) {
      y_.fail(n, key, e.what());
    }
    return v;
  }

  void read_surfaces(yaml_node_t* n) {
    std::vector<yaml_node_t*> keys;
    const auto list = y_.pairs(n, "surfaces", &keys);
    if (list.empty()) y_.fail(n, "surfaces", "no surface condition given");
    for (std::size_t k = 0; k < list.size(); ++k) {
      const auto& [name, body] = list[k];
      if (!safe_name(name))
        y_.fail(keys[k], name, "a surface name is a directory name: letters, digits and . _ - + only");
      std::vector<yaml_node_t*> option_keys;
      const auto options = y_.pairs(body, name, &option_keys);
      OptionList& o = surface_options_[name];
      for (std::size_t m = 0; m < options.size(); ++m)
        add_option(o, option_keys[m], options[m].second, options[m].first);
      c_.surfaces.push_back(name);
    }
  }

  Values numbers(yaml_node_t* n, const char* key) {
    Values out;
    for (yaml_node_t* item : y_.items(n, key)) {
      out.emplace_back(checked_value(item, key, key), item);
    }
    return out;
  }

  // seeds: [1, 2, 5] or a count (seeds: 3 means 1, 2, 3). Default: 1.
  Values read_seeds(yaml_node_t* n) {
    Values out;
    if (!n) return {{"1", nullptr}};
    if (n->type == YAML_SCALAR_NODE) {
      const std::string v = y_.scalar(n, "seeds");
      char* end = nullptr;
      const long count = std::strtol(v.c_str(), &end, 10);
      if (v.empty() || *end || count < 1 || count > 100000)
        y_.fail(n, "seeds", "'" + v + "': give a list of seeds [1, 2, ...] or a count >= 1");
      for (long s = 1; s <= count; ++s) out.emplace_back(std::to_string(s), n);
      return out;
    }
    for (yaml_node_t* item : y_.items(n, "seeds")) {
      const std::string v = checked_value(item, "seeds", "seed");
      out.emplace_back(std::to_string(std::strtol(v.c_str(), nullptr, 10)), item);
    }
    return out;
  }

  CampaignRun make_run(const std::string& surface, const std::string& phi, const std::string& stress,
                       const std::string& seed) {
    CampaignRun r{"", surface, phi, stress, seed, common_, 0, false};
    for (const auto& [k, v] : surface_options_[surface]) set_option(r.options, k, v);
    return r;
  }

  void add_run(CampaignRun r, yaml_node_t* at) {
    set_option(r.options, "phi", r.phi);
    set_option(r.options, "stress", r.stress);
    set_option(r.options, "seed", r.seed);
    r.strain = Params().strain;
    for (const auto& [k, v] : r.options)
      if (k == "strain") r.strain = to_number(v);
    // A set, not a scan of the runs so far: a large grid (seeds: 50000) expands in linear time.
    if (!names_.insert(r.name).second)
      y_.fail(at, "", "run '" + r.name + "' would be made twice (the same surface, phi, stress and seed)");
    if (c_.runs.size() >= kMaxRuns)
      y_.fail(at, "", "more than " + std::to_string(kMaxRuns) + " runs: split the campaign");
    c_.runs.push_back(std::move(r));
  }
  static constexpr std::size_t kMaxRuns = 100000;
  std::set<std::string> names_;

  // refine: {below: 0.04, step: 0.01, seeds: [2], seeds_within: 0.03,
  //          finite_size: {N: 1024, stress: 100, points: 3}}   (all optional)
  void read_refine(yaml_node_t* n) {
    Refinement& r = c_.refine;
    r.enabled = true;
    for (const auto& [key, value] : y_.pairs(n, "refine")) {
      if (key == "finite_size") {
        for (const auto& [k, v] : y_.pairs(value, "finite_size")) {
          if (k == "N") r.size_N = checked_value(v, "finite_size: N", "N");
          else if (k == "stress") r.size_stress = checked_value(v, "finite_size: stress", "stress");
          else if (k == "points") r.size_points = std::atoi(checked_value(v, "finite_size: points", "N").c_str());
          else y_.fail(v, k, "not a key of finite_size: (N, stress, points)");
        }
        if (r.size_N.empty() || r.size_stress.empty()) y_.fail(value, "finite_size", "needs N: and stress:");
        continue;
      }
      if (key == "seeds") {
        r.seeds.clear();
        for (yaml_node_t* item : y_.items(value, "refine: seeds"))
          r.seeds.push_back(std::to_string(std::strtol(checked_value(item, "refine: seeds", "seed").c_str(), nullptr, 10)));
        continue;
      }
      double* target = key == "below" ? &r.below : key == "step" ? &r.step : key == "seeds_within" ? &r.seeds_within : nullptr;
      if (!target) y_.fail(value, key, "not a key of refine: (below, step, seeds, seeds_within, finite_size)");
      const std::string v = y_.scalar(value, key);
      char* end = nullptr;
      *target = std::strtod(v.c_str(), &end);
      if (v.empty() || *end || !(*target > 0) || *target > 1) y_.fail(value, key, "'" + v + "': expected a number in (0, 1]");
    }
    if (r.step > r.below) y_.fail(n, "refine", "step is larger than below: no φ would be added");
  }

  // - {surface: mu_r0.3, phi: 0.76, stress: 10, N: 1600}   (seed, name optional)
  void read_extra(yaml_node_t* e, const std::string& default_seed) {
    std::vector<yaml_node_t*> keys;
    const auto fields = y_.pairs(e, "extra", &keys);
    std::string surface, phi, stress, seed = default_seed, name;
    OptionList overrides;
    for (std::size_t k = 0; k < fields.size(); ++k) {
      const auto& [key, value] = fields[k];
      if (key == "surface") {
        surface = y_.scalar(value, key);
        if (!surface_options_.count(surface)) y_.fail(value, key, "no surface condition '" + surface + "' in surfaces:");
      } else if (key == "phi" || key == "stress" || key == "seed") {
        (key == "phi" ? phi : key == "stress" ? stress : seed) = checked_value(value, key, key);
      } else if (key == "name") {
        name = y_.scalar(value, key);
        if (!safe_name(name)) y_.fail(value, key, "a run name: letters, digits and . _ - + only");
      } else {
        add_option(overrides, keys[k], value, key);
      }
    }
    for (const auto& [k, v] : std::map<std::string, std::string>{{"surface", surface}, {"phi", phi}, {"stress", stress}})
      if (v.empty()) y_.fail(e, k, "missing in this extra run (it needs surface, phi and stress)");
    CampaignRun r = make_run(surface, phi, stress, seed);
    r.extra = true;
    for (const auto& [k, v] : overrides) set_option(r.options, k, v);
    if (name.empty()) {
      name = grid_name(to_number(phi), to_number(stress), seed);
      for (const auto& [k, v] : overrides) name += "_" + k + v;
    }
    r.name = surface + "/" + name;
    add_run(std::move(r), e);
  }

  YamlFile y_;
  Campaign c_;
  OptionList common_;
  std::map<std::string, OptionList> surface_options_;
};

// The strain of a checkpoint file, or -1 when it is missing, incomplete or unreadable.
double checkpoint_file_strain(const std::string& path) {
  if (!h5::exists(path)) return -1;
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const h5::Id f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!f.valid()) return -1;
  double strain = -1;
  const h5::Id g(H5Gopen2(f, "state", H5P_DEFAULT));
  try {
    if (g.valid() && h5::read_attr<CampaignError>(f, "complete") == 1)
      strain = h5::read_attr<CampaignError>(g, "strain");
  } catch (const CampaignError&) {
    strain = -1;
  }
  return strain;
}

// The state and state_message attributes of a run file, "" where they cannot be read (or the
// file is open elsewhere).
std::pair<std::string, std::string> run_file_state(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const h5::Id f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!f.valid()) return {};
  std::pair<std::string, std::string> out;
  for (auto [name, value] : {std::pair{"state", &out.first}, std::pair{"state_message", &out.second}}) {
    try {
      *value = h5::read_text_attr<CampaignError>(f, name);
    } catch (const CampaignError&) {
    }
  }
  return out;
}

}  // namespace

std::vector<CampaignRun> refinement_runs(const Campaign& c, const std::function<RunState(const CampaignRun&)>& state) {
  std::vector<CampaignRun> out;
  if (!c.refine.enabled) return out;
  const auto grid_run = [](const CampaignRun& r) { return !r.extra && !r.refined; };
  const auto first = std::find_if(c.runs.begin(), c.runs.end(), grid_run);
  if (first == c.runs.end()) return out;
  const std::string seed = first->seed;
  std::set<std::string> names;
  for (const CampaignRun& r : c.runs) names.insert(r.name);
  // The grid runs of the first seed by (surface, σ̃), in file order.
  std::map<std::pair<std::string, std::string>, std::vector<const CampaignRun*>> groups;
  std::vector<std::pair<std::string, std::string>> order;
  for (const CampaignRun& r : c.runs)
    if (grid_run(r) && r.seed == seed) {
      auto& g = groups[{r.surface, r.stress}];
      if (g.empty()) order.emplace_back(r.surface, r.stress);
      g.push_back(&r);
    }
  constexpr double kTol = 1e-9;
  for (const auto& key : order) {
    const auto& runs = groups[key];
    std::vector<double> grid_phi;
    double phi_jam = HUGE_VAL;
    bool finished = true;
    for (const CampaignRun* r : runs) {
      const RunState s = state(*r);
      finished = finished && (s == RunState::done || s == RunState::jammed || s == RunState::failed);
      grid_phi.push_back(to_number(r->phi));
      if (s == RunState::jammed) phi_jam = std::min(phi_jam, grid_phi.back());
    }
    if (!finished) continue;
    std::sort(grid_phi.begin(), grid_phi.end());
    if (phi_jam == HUGE_VAL)  // none jammed: the jamming point lies above the grid
      phi_jam = grid_phi.back() + (grid_phi.size() > 1 ? grid_phi.back() - grid_phi[grid_phi.size() - 2] : c.refine.step);
    const auto on_grid = [&](double phi) {
      return std::any_of(grid_phi.begin(), grid_phi.end(), [&](double g) { return std::fabs(g - phi) < kTol; });
    };
    const auto add = [&](double phi, const std::string& sd, const std::string& N = "") {
      const std::string text = phi_text(std::round(phi * 1e6) / 1e6);
      try {
        check_option_value("phi", text);
      } catch (const OptionError&) {
        return;  // beyond the allowed φ
      }
      CampaignRun r = *runs.front();
      r.phi = text;
      r.seed = sd;
      r.refined = true;
      set_option(r.options, "phi", r.phi);
      set_option(r.options, "seed", r.seed);
      r.name = r.surface + "/" + grid_name(to_number(text), to_number(r.stress), sd);
      if (!N.empty()) {
        set_option(r.options, "N", N);
        r.name += "_N" + N;
      }
      if (names.insert(r.name).second) out.push_back(std::move(r));
    };
    std::vector<double> phis = grid_phi;
    for (int k = 1; phi_jam - k * c.refine.step >= phi_jam - c.refine.below - kTol; ++k) {
      const double phi = phi_jam - k * c.refine.step;
      if (!on_grid(phi)) {
        add(phi, seed);
        phis.push_back(phi);
      }
    }
    std::sort(phis.begin(), phis.end());
    for (const std::string& sd : c.refine.seeds)
      for (double phi : phis)
        if (phi >= phi_jam - c.refine.seeds_within - kTol && phi <= phi_jam + kTol) add(phi, sd);
    if (!c.refine.size_N.empty() && std::fabs(to_number(key.second) - to_number(c.refine.size_stress)) < kTol)
      for (int k = 1; k <= c.refine.size_points; ++k) add(phi_jam - k * c.refine.step, seed, c.refine.size_N);
  }
  return out;
}

Campaign parse_campaign(const std::string& text, const std::string& file) {
  return CampaignParser(text, file).parse();
}

Campaign read_campaign(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw CampaignError("cannot read the campaign file '" + path + "'");
  std::stringstream s;
  s << in.rdbuf();
  return parse_campaign(s.str(), path);
}

std::vector<std::string> run_arguments(const CampaignRun& run, const std::string& output) {
  std::vector<std::string> args{"run"};
  for (const auto& [k, v] : run.options) {
    args.push_back("-" + k);
    args.push_back(v);
  }
  args.push_back("-output");
  args.push_back(output);
  return args;
}

const char* to_string(RunState s) {
  switch (s) {
    case RunState::pending: return "pending";
    case RunState::running: return "running";
    case RunState::partial: return "partial";
    case RunState::done: return "done";
    case RunState::jammed: return "jammed";
    case RunState::failed: return "failed";
  }
  return "?";
}

std::string record_path(const std::string& output) { return output + ".campaign"; }

RunRecord read_record(const std::string& output) {
  RunRecord r;
  std::ifstream in(record_path(output));
  std::string key;
  while (in >> key) {
    if (key == "state") in >> r.state;
    else if (key == "exit_status") in >> r.exit_status;
    else if (key == "wall") in >> r.wall;
    else if (key == "attempts") in >> r.attempts;
    else if (key == "log_tail:") {
      in.get();  // the newline
      std::stringstream rest;
      rest << in.rdbuf();
      r.log_tail = rest.str();
      break;
    } else {
      std::string ignored;
      std::getline(in, ignored);
    }
  }
  if (!in.eof() && in.fail()) r = RunRecord();
  return r;
}

void write_record(const std::string& output, const RunRecord& r) {
  const std::string path = record_path(output), tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    out << "state " << r.state << "\nexit_status " << r.exit_status << "\nwall " << r.wall << "\nattempts "
        << r.attempts << "\n";
    if (!r.log_tail.empty()) out << "log_tail:\n" << r.log_tail;
    if (!out) throw CampaignError("cannot write '" + tmp + "'");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw CampaignError("cannot rename '" + tmp + "' to '" + path + "'");
}

RunStatus run_status(const std::string& output, double target) {
  RunStatus st;
  st.record = read_record(output);
  st.run_file = h5::exists(output + ".h5");
  st.checkpoint = h5::exists(checkpoint_path(output)) || h5::exists(previous_checkpoint_path(output));
  st.strain = checkpoint_file_strain(checkpoint_path(output));
  if (st.strain < 0) st.strain = checkpoint_file_strain(previous_checkpoint_path(output));
  if (RunLock::held(output)) {
    st.state = RunState::running;
    return st;
  }
  std::string file_state;
  if (st.run_file) std::tie(file_state, st.message) = run_file_state(output + ".h5");
  if (file_state == "jammed") st.state = RunState::jammed;
  else if (file_state == "completed" && st.strain >= target) st.state = RunState::done;
  else if (st.record.state == "failed") st.state = RunState::failed;
  else if (file_state == "failed") {
    st.state = RunState::failed;
    if (st.record.attempts == 0) st.record.exit_status = 3;  // a fault (docs/reliability.md)
  } else if (st.checkpoint) st.state = RunState::partial;
  else st.state = RunState::pending;
  return st;
}

std::string file_tail(const std::string& path, int lines) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  const std::string text = s.str();
  std::size_t k = text.size();
  if (k > 0 && text[k - 1] == '\n') --k;
  for (int n = 0; n < lines && k != std::string::npos && k > 0; ++n) k = text.rfind('\n', k - 1);
  return k == std::string::npos || k == 0 ? text : text.substr(k + 1);
}

}  // namespace thicken
