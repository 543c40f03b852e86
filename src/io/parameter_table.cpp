#include "thicken/parameter_table.hpp"
#include "thicken/petsc_solver.hpp"
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace thicken {

namespace {

constexpr double kInf = HUGE_VAL;
using G = ParamGroup;

// Ranges: (lo, hi, lo excluded, hi excluded).
constexpr ParamRange kPositive{0, kInf, true, true}, kNonNegative{0, kInf, false, true};
constexpr ParamRange kNone{0, 0, false, false};
constexpr ParamRange ints(double lo, double hi) { return {lo, hi, false, false}; }

ParamSpec number(const char* name, ParamMember m, G g, const char* unit, ParamRange r, const char* help,
                 bool may_change = false) {
  return {name, m, g, unit, r, "", help, may_change, true, true, "", nullptr};
}
ParamSpec words(const char* name, ParamMember m, G g, const char* choices, const char* help,
                bool may_change = false) {
  return {name, m, g, "", kNone, choices, help, may_change, true, true, "", nullptr};
}
// Options that are not stored: what to read or write, not what the run is.
ParamSpec unstored(ParamSpec s) {
  s.stored = false;
  s.may_change_on_restart = true;
  return s;
}
// The options of the thicken PC (thicken_pc.cpp reads them with PCSetFromOptions); listed for
// the help and suggestions.
ParamSpec solver_option(const char* name, G g, long fallback, ParamRange r, const char* help) {
  ParamSpec s = unstored(number(name, std::monostate{}, g, "", r, help));
  s.fixed_default = std::to_string(fallback);
  return s;
}

// An entry that had another name before: that name is refused with one naming this one, and a
// file written before the rename is read under it (its /parameters attribute, the checkpoint's
// hash).
ParamSpec renamed(ParamSpec s, const char* former) {
  s.former_name = former;
  return s;
}
ParamSpec added_later(ParamSpec s) {
  s.absent_means_default = true;
  return s;
}

// The stored entries keep the order of the earlier /parameters list: the checkpoint's hash
// runs over them in this order, so that older checkpoints still verify.
std::vector<ParamSpec> make_table() {
  using P = Params;
  return {
      number("N", &P::N, G::system, "", ints(2, 1e8), "number of particles"),
      number("phi", &P::phi, G::system, "", {0, 0.84, true, true}, "area fraction Σπa²/(Lx Ly)"),
      number("a_small", &P::a_small, G::system, "a_s", kPositive, "radius of the small species (a_s = 1 is the length unit)"),
      number("a_large", &P::a_large, G::system, "a_s", kPositive, "radius of the large species"),
      number("large_fraction", &P::large_fraction, G::system, "", {0, 1, false, false}, "fraction of large particles (by number or area, -mixture)"),
      number("aspect", &P::aspect, G::system, "", kPositive, "box aspect ratio Ly/Lx"),
      number("seed", &P::seed, G::system, "", ints(0, 4294967295.0), "random seed of the packing"),
      number("stress", &P::stress, G::control, "sigma0", kPositive, "imposed shear stress σ̃ = σ/σ0, σ0 = F0/(6π a_s), so that η_r = σ̃/γ̇̃ (stress control)"),
      number("shear_rate", &P::shear_rate, G::control, "1/t0", kNonNegative, "imposed shear rate γ̇ t0 (rate control; replaces -stress)"),
      number("h_r", &P::h_r, G::physics, "a_s", kPositive, "roughness length: contact when the gap h < h_r"),
      number("h_cut", &P::h_cut, G::physics, "a_s", kPositive, "lubrication and repulsion cut-off gap"),
      number("h_min", &P::h_min, G::physics, "a_s", kPositive, "gap floor of the resistance and force laws"),
      number("lambda_D", &P::lambda_D, G::physics, "a_s", kPositive, "repulsion decay length λ_D"),
      number("kn", &P::kn, G::physics, "F0/a_s^1.5", kNonNegative, "Hertz stiffness k_n; 0: 2e5·max(σ̃/(6π), 1)"),
      number("mu_s", &P::mu_s, G::physics, "", kNonNegative, "sliding friction coefficient μ_s"),
      number("mu_r", &P::mu_r, G::physics, "", kNonNegative, "rolling friction coefficient μ_r"),
      number("texture_peak", &P::texture_peak, G::physics, "", kNonNegative, "peak coefficient of the sin4 texture: μ(θ) = peak·½[sin4θ+1]"),
      number("strain", &P::strain, G::control, "", kPositive, "total strain of the run (a restart may raise it)", true),
      number("disp_max", &P::disp_max, G::numerics, "a_s", kPositive, "largest non-affine displacement or gap change per step (<= h_r)"),
      number("dstrain_max", &P::dstrain_max, G::numerics, "", kPositive, "largest strain increment per step"),
      number("dt_max", &P::dt_max, G::numerics, "t0", kNonNegative, "largest time step; 0: 1/max(σ̃/(6π), 1)"),
      number("pair_skin", &P::pair_skin, G::numerics, "a_s", kPositive, "pair-list skin beyond h_cut"),
      number("jam_viscosity", &P::jam_viscosity, G::control, "", {1, kInf, true, true}, "shear jamming: σ̃/|γ̇̃| (the step's η_r) above this ..."),
      number("jam_steps", &P::jam_steps, G::control, "", ints(1, 1e9), "... for this many consecutive steps: shear jammed"),
      renamed(number("thicken_pc_lag", &P::pc_lag, G::numerics, "", ints(0, 1e6),
                     "refactorise the preconditioner every thicken_pc_lag assemblies (0: adaptive, see "
                     "-thicken_pc_lag_factor_cost)"),
              "pc_lag"),
      renamed(number("thicken_pc_lag_factor_cost", &P::pc_lag_factor_cost, G::numerics, "CG iterations", kNonNegative,
                     "adaptive -thicken_pc_lag 0: the price of one factorisation (0: 5 for MUMPS, for thicken's "
                     "Cholesky max(14, 0.28 w), or max(20, 0.4 w) with single-precision lagged passes; w the work per "
                     "block of L)"),
              "pc_lag_factor_cost"),
      number("predictor_rtol", &P::predictor_rtol, G::numerics, "", {0, 1, false, true}, "relative tolerance of the Heun predictor's CG solves (0: 10 × -ksp_rtol)"),
      number("overlap_max", &P::overlap_max, G::numerics, "h_r", kPositive, "fault: stop the run when a contact overlap exceeds this", true),
      number("balance_tolerance", &P::balance_tolerance, G::mpi, "", kNonNegative, "recut the slabs when the largest rank holds more than (1 + this) × the mean", true),
      words("partition", &P::partition, G::mpi, "auto|slabs|metis", "decomposition: slabs along y, METIS over cells, or auto (slabs unless thinner than the pair reach)", true),
      number("snapshot_every", &P::snapshot_every, G::output, "", kPositive, "strain between snapshots", true),
      number("timeseries_every", &P::timeseries_every, G::output, "", ints(1, 1e9), "record every k-th step in /timeseries"),
      number("steady_from", &P::steady_from, G::control, "", kNonNegative, "strain where steady-state statistics start"),
      number("progress_every", &P::progress_every, G::output, "", {0, 1, true, false}, "fraction of the run between progress lines", true),
      number("checkpoint_every_strain", &P::checkpoint_every_strain, G::output, "", kNonNegative, "strain between checkpoints <output>.chk.h5 (0: none by strain)", true),
      number("checkpoint_every_minutes", &P::checkpoint_every_minutes, G::output, "min", kNonNegative, "wall-clock minutes between checkpoints (0: none by time)", true),
      [] {  // derived from which of -stress and -shear_rate is given
        ParamSpec s = words("control", &P::control, G::control, "stress|rate", "stress or rate control");
        s.option = false;
        return s;
      }(),
      words("mixture", &P::mixture, G::system, "number|area", "what -large_fraction is a fraction of"),
      words("mu_r_texture", &P::mu_r_texture, G::physics, "none|sin4", "rolling friction texture"),
      words("mu_s_texture", &P::mu_s_texture, G::physics, "none|sin4", "sliding friction texture"),
      words("friction_rule", &P::friction_rule, G::physics, "min|geometric|arithmetic", "rule combining two textured surfaces"),
      words("integrator", &P::integrator, G::numerics, "heun|euler", "time integrator"),
      words("init", &P::init, G::system, "", "initial configuration: a run/pack .h5 file or a text file (empty: pack)"),
      words("output", &P::output, G::output, "", "run name: writes <name>.h5 (a trailing .h5 is dropped)", true),
      unstored(words("stress_unit", std::monostate{}, G::control, "sigma0|F0/a_s",
                     "unit of -stress: σ0 = F0/(6π a_s), or F0/a_s (then σ̃ = 6π × the value)")),
      unstored(words("restart", &P::restart, G::output, "", "continue from the checkpoint <name>.chk.h5 (appends to <name>.h5)")),
      unstored(words("force", &P::force, G::output, "", "overwrite an existing run file")),
      renamed(solver_option("pc_thicken_supernode_rows", G::numerics, PetscResistanceSolver::kSupernodeRows,
                            ints(0, 1e18), "block Cholesky: supernodes from a top separator of this many block rows (0: never)"),
              "pc_supernode_rows"),
      renamed(solver_option("pc_thicken_single_precision_blocks", G::numerics,
                            PetscResistanceSolver::kSinglePrecisionBlocks, ints(-1, 1e18),
                            "lagged CG passes read factors of at least this many blocks in single precision (-1: never)"),
              "pc_single_precision_blocks"),
      renamed(solver_option("pc_thicken_max_separator", G::mpi, PetscResistanceSolver::kMaxSeparator, ints(0, 1e18),
                            "subdomain Cholesky while the separator tree's largest front has at most this many "
                            "unknowns, else MUMPS (0: always MUMPS)"),
              "pc_subdomain_max_separator"),
      added_later(number("jam_stall_steps", &P::jam_stall_steps, G::control, "", ints(0, 1e9),
                         "or a strain advance below 1e-6 in this many steps: shear jammed, arrested (0: never)")),
      added_later(words("contact_springs", &P::contact_springs, G::numerics, "explicit|implicit",
                        "sliding and rolling springs in the step: explicit, or linearly implicit (dt k_t in R_FU, "
                        "which lifts their stability bound on dt)")),
  };
}

// Whole numbers in full (N <= 100000000), others as %g.
std::string format(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, v == std::floor(v) && std::abs(v) < 1e15 ? "%.0f" : "%g", v);
  return buf;
}

// Reads a whole number or integer: false when text is not one.
bool parse_number(const std::string& text, bool integer, double& v) {
  char* end = nullptr;
  v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || std::isnan(v)) return false;
  return !integer || (std::isfinite(v) && v == std::floor(v));
}

bool in_range(const ParamRange& r, double v) {
  return std::isfinite(v) && (r.lo_open ? v > r.lo : v >= r.lo) && (r.hi_open ? v < r.hi : v <= r.hi);
}

[[noreturn]] void bad_value(const ParamSpec& s, const std::string& text) {
  std::string allowed = allowed_text(s);
  const bool choice = type_of(s) == ParamType::choice;  // "one of a | b", else "a real, 0 < x < 1"
  throw OptionError("option -" + std::string(s.name) + " = '" + text + "': expected " + type_name(s) +
                    (allowed.empty() ? "" : (choice ? " " : ", ") + allowed) +
                    (*s.unit ? std::string(" (in ") + s.unit + ")" : ""));
}

bool is_word(const ParamSpec& s, const std::string& w) {
  std::istringstream in(s.choices);
  for (std::string c; std::getline(in, c, '|');)
    if (c == w) return true;
  return false;
}

// Sets a text-valued member from its (already checked) word.
struct AssignText {
  const std::string& v;
  Params& p;
  void operator()(std::string Params::*m) const { p.*m = v; }
  void operator()(Control Params::*m) const { p.*m = v == "rate" ? Control::rate : Control::stress; }
  void operator()(Texture Params::*m) const { p.*m = parse_texture(v); }
  void operator()(FrictionRule Params::*m) const { p.*m = parse_friction_rule(v); }
  void operator()(Integrator Params::*m) const { p.*m = v == "euler" ? Integrator::euler : Integrator::heun; }
  template <class M>
  void operator()(M) const {}  // numbers and flags are set by set_value itself
};

}  // namespace

const char* to_string(ParamGroup g) {
  static const char* names[] = {"system", "physics", "control", "numerics", "output", "MPI"};
  return names[static_cast<int>(g)];
}

const std::vector<ParamSpec>& parameter_table() {
  static const std::vector<ParamSpec> table = make_table();
  return table;
}

const ParamSpec* find_parameter(const std::string& name) {
  for (const ParamSpec& s : parameter_table())
    if (name == s.name) return &s;
  return nullptr;
}

const ParamSpec* find_renamed_parameter(const std::string& name) {
  for (const ParamSpec& s : parameter_table())
    if (s.former_name && name == s.former_name) return &s;
  return nullptr;
}

std::string renamed_option_message(const std::string& name) {
  const ParamSpec* s = find_renamed_parameter(name);
  return s ? "option -" + name + " was renamed -" + s->name : "";
}

ParamType type_of(const ParamSpec& s) {
  const ParamMember& m = s.member;
  if (std::holds_alternative<double Params::*>(m)) return ParamType::real;
  if (std::holds_alternative<int Params::*>(m) || std::holds_alternative<unsigned Params::*>(m)) return ParamType::integer;
  if (std::holds_alternative<bool Params::*>(m)) return ParamType::flag;
  if (std::holds_alternative<std::monostate>(m))
    return !s.fixed_default.empty() ? ParamType::integer : *s.choices ? ParamType::choice : ParamType::other;
  return *s.choices ? ParamType::choice : ParamType::text;
}

const char* type_name(const ParamSpec& s) {
  switch (type_of(s)) {
    case ParamType::real: return "a real number";
    case ParamType::integer: return "an integer";
    case ParamType::flag: return "true or false (or no value)";
    case ParamType::choice: return "one of";
    default: return "text";
  }
}

bool is_number(const ParamSpec& s) {
  const ParamType t = type_of(s);
  return (t == ParamType::real || t == ParamType::integer) && !std::holds_alternative<std::monostate>(s.member);
}

bool is_integer(const ParamSpec& s) { return type_of(s) == ParamType::integer; }

std::string allowed_text(const ParamSpec& s) {
  const ParamType t = type_of(s);
  if (t == ParamType::choice) {
    std::string c = s.choices;
    for (std::size_t k = 0; (k = c.find('|', k)) != std::string::npos; k += 3) c.replace(k, 1, " | ");
    return c;
  }
  if (t != ParamType::real && t != ParamType::integer) return "";
  const ParamRange& r = s.range;
  const std::string lo = format(r.lo) + (r.lo_open ? " < " : " <= ");
  if (r.hi == kInf || (t == ParamType::integer && r.hi >= 1e18)) return std::string(s.name) + (r.lo_open ? " > " : " >= ") + format(r.lo);
  return lo + s.name + (r.hi_open ? " < " : " <= ") + format(r.hi);
}

std::string value_text(const ParamSpec& s, const Params& p) {
  struct {
    const Params& p;
    std::string operator()(std::monostate) const { return ""; }
    std::string operator()(double Params::*m) const {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.17g", p.*m);
      return buf;
    }
    std::string operator()(int Params::*m) const { return std::to_string(p.*m); }
    std::string operator()(unsigned Params::*m) const { return std::to_string(p.*m); }
    std::string operator()(bool Params::*m) const { return p.*m ? "true" : "false"; }
    std::string operator()(std::string Params::*m) const { return p.*m; }
    std::string operator()(Control Params::*m) const { return p.*m == Control::stress ? "stress" : "rate"; }
    std::string operator()(Texture Params::*m) const { return to_string(p.*m); }
    std::string operator()(FrictionRule Params::*m) const { return to_string(p.*m); }
    std::string operator()(Integrator Params::*m) const { return p.*m == Integrator::heun ? "heun" : "euler"; }
  } text{p};
  return std::visit(text, s.member);
}

double value_number(const ParamSpec& s, const Params& p) {
  if (auto d = std::get_if<double Params::*>(&s.member)) return p.**d;
  if (auto i = std::get_if<int Params::*>(&s.member)) return p.**i;
  if (auto u = std::get_if<unsigned Params::*>(&s.member)) return p.**u;
  return 0;
}

void set_number(const ParamSpec& s, Params& p, double v) {
  if (auto d = std::get_if<double Params::*>(&s.member)) p.**d = v;
  else if (auto i = std::get_if<int Params::*>(&s.member)) p.**i = static_cast<int>(v);
  else if (auto u = std::get_if<unsigned Params::*>(&s.member)) p.**u = static_cast<unsigned>(v);
}

void set_value(const ParamSpec& s, Params& p, const std::string& text) {
  const ParamType t = type_of(s);
  if (t == ParamType::real || t == ParamType::integer) {
    double v = 0;
    if (!parse_number(text, t == ParamType::integer, v) || !in_range(s.range, v)) bad_value(s, text);
    return set_number(s, p, v);
  }
  if (auto f = std::get_if<bool Params::*>(&s.member)) {
    if (text.empty() || text == "true" || text == "1" || text == "yes") p.**f = true;
    else if (text == "false" || text == "0" || text == "no") p.**f = false;
    else bad_value(s, text);
    return;
  }
  if (t == ParamType::choice && !is_word(s, text)) bad_value(s, text);
  std::visit(AssignText{text, p}, s.member);
}

void check_range(const ParamSpec& s, const Params& p) {
  if (is_number(s) && !in_range(s.range, value_number(s, p))) bad_value(s, format(value_number(s, p)));
}

}  // namespace thicken
