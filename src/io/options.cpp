#include "thicken/options.hpp"
#include <petscsys.h>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

namespace thicken {

namespace {

struct RealOption {
  const char* name;
  const char* help;
  double* value;
  double lo, hi;
  bool lo_open, hi_open;
};
struct IntOption {
  const char* name;
  const char* help;
  int* value;
  int lo, hi;
};

std::string range_text(const RealOption& o) {
  std::ostringstream s;
  s << o.lo << (o.lo_open ? " < " : " <= ") << (o.name + 1) << (o.hi_open ? " < " : " <= ") << o.hi;
  return s.str();
}

void check_range(const RealOption& o) {
  const double v = *o.value;
  const bool ok = std::isfinite(v) && (o.lo_open ? v > o.lo : v >= o.lo) &&
                  (o.hi_open ? v < o.hi : v <= o.hi);
  if (!ok) {
    std::ostringstream s;
    s << "option " << o.name << " = " << v << " is out of range: allowed " << range_text(o);
    throw OptionError(s.str());
  }
}

void check_range(const IntOption& o) {
  if (*o.value < o.lo || *o.value > o.hi) {
    std::ostringstream s;
    s << "option " << o.name << " = " << *o.value << " is out of range: allowed " << o.lo
      << " <= " << (o.name + 1) << " <= " << o.hi;
    throw OptionError(s.str());
  }
}

constexpr double kInf = HUGE_VAL;

// The tables below are the single list of numeric options: help text, storage and range.
std::vector<RealOption> real_options(Params& p) {
  return {
      {"-phi", "area fraction Σπa²/(LxLy)", &p.phi, 0, 0.84, true, true},
      {"-a_small", "radius of the small species (a_s = 1 is the length unit)", &p.a_small, 0, kInf, true, true},
      {"-a_large", "radius of the large species", &p.a_large, 0, kInf, true, true},
      {"-large_fraction", "fraction of large particles (by number or area, -mixture)", &p.large_fraction, 0, 1, false, false},
      {"-aspect", "box aspect ratio Ly/Lx", &p.aspect, 0, kInf, true, true},
      {"-stress", "imposed shear stress σ̃ = σ/σ0, σ0 = F0/(6π a_s), so that η_r = σ̃/γ̇̃ (stress control; -stress_unit F0/a_s reads it as σ a_s/F0)", &p.stress, 0, kInf, true, true},
      {"-shear_rate", "imposed shear rate γ̇ t0 (rate control; replaces -stress)", &p.shear_rate, 0, kInf, false, true},
      {"-h_r", "roughness length: contact when the gap h < h_r (a_s)", &p.h_r, 0, kInf, true, true},
      {"-h_cut", "lubrication and repulsion cut-off gap (a_s)", &p.h_cut, 0, kInf, true, true},
      {"-h_min", "gap floor of the resistance and force laws (a_s)", &p.h_min, 0, kInf, true, true},
      {"-lambda_D", "repulsion decay length λ_D (a_s)", &p.lambda_D, 0, kInf, true, true},
      {"-kn", "Hertz stiffness k_n (F0/a_s^1.5); 0 = default 2e5·max(σ̃/(6π), 1)", &p.kn, 0, kInf, false, true},
      {"-mu_s", "sliding friction coefficient μ_s", &p.mu_s, 0, kInf, false, true},
      {"-mu_r", "rolling friction coefficient μ_r", &p.mu_r, 0, kInf, false, true},
      {"-texture_peak", "peak coefficient of the sin4 texture: μ(θ) = peak·½[sin4θ+1]", &p.texture_peak, 0, kInf, false, true},
      {"-strain", "total strain of the run", &p.strain, 0, kInf, true, true},
      {"-disp_max", "largest non-affine displacement or gap change per step (a_s)", &p.disp_max, 0, kInf, true, true},
      {"-dstrain_max", "largest strain increment per step", &p.dstrain_max, 0, kInf, true, true},
      {"-dt_max", "largest time step (t0); 0 = default 1/max(σ̃/(6π), 1)", &p.dt_max, 0, kInf, false, true},
      {"-pair_skin", "pair-list skin beyond h_cut (a_s)", &p.pair_skin, 0, kInf, true, true},
      {"-predictor_rtol", "relative tolerance of the CG solves of the Heun predictor if looser than -ksp_rtol (0: 10 x -ksp_rtol; the solves at the start of a step keep -ksp_rtol)",
       &p.predictor_rtol, 0, 1, false, true},
      {"-pc_lag_factor_cost", "adaptive -pc_lag 0: the cost of one factorisation in CG iterations, 0: 5 for MUMPS, for thicken's Cholesky max(14, 0.28 w), or max(20, 0.4 w) where the lagged passes read the factor in single precision, w the factorisation's work per block of L (a lagged factor is kept while it saves more than it costs)",
       &p.pc_lag_factor_cost, 0, kInf, false, true},
      {"-balance_tolerance", "MPI: recut the slabs when the largest rank holds more than (1 + this) x the mean",
       &p.balance_tolerance, 0, kInf, false, true},
      {"-jam_viscosity", "shear jamming: σ̃/|γ̇̃| (the step's η_r) above this ...", &p.jam_viscosity, 1, kInf, true, true},
      {"-overlap_max", "fault: stop the run when a contact overlap exceeds this many h_r", &p.overlap_max, 0, kInf, true, true},
      {"-snapshot_every", "strain between snapshots", &p.snapshot_every, 0, kInf, true, true},
      {"-steady_from", "strain where steady-state statistics start", &p.steady_from, 0, kInf, false, true},
      {"-progress_every", "fraction of the run between progress lines", &p.progress_every, 0, 1, true, false},
      {"-checkpoint_every_strain", "strain between checkpoints <output>.chk.h5 (0: none by strain)", &p.checkpoint_every_strain, 0, kInf, false, true},
      {"-checkpoint_every_minutes", "wall-clock minutes between checkpoints (0: none by time)", &p.checkpoint_every_minutes, 0, kInf, false, true},
  };
}

std::vector<IntOption> int_options(Params& p) {
  return {
      {"-N", "number of particles", &p.N, 2, 100000000},
      {"-jam_steps", "... for this many consecutive steps: shear jammed", &p.jam_steps, 1, 1000000000},
      {"-pc_lag", "refactorise the preconditioner every pc_lag assemblies (0: adaptive, see -pc_lag_factor_cost)", &p.pc_lag, 0, 1000000},
      {"-timeseries_every", "record every k-th step in /timeseries", &p.timeseries_every, 1, 1000000000},
  };
}

template <class Parse>
auto parse_choice(const char* option, const std::string& value, Parse parse) {
  try {
    return parse(value);
  } catch (const std::invalid_argument& e) {
    throw OptionError(std::string("option ") + option + ": " + e.what());
  }
}

Integrator parse_integrator(const std::string& s) {
  if (s == "heun") return Integrator::heun;
  if (s == "euler") return Integrator::euler;
  throw std::invalid_argument("'" + s + "' is not an integrator; allowed: heun, euler");
}

PetscErrorCode read_into(Params& p, std::string& mix, std::string& tex_r, std::string& tex_s,
                         std::string& rule, std::string& integ, std::string& stress_unit,
                         PetscBool& rate_set, PetscBool& stress_set) {
  auto reals = real_options(p);
  auto ints = int_options(p);
  char buf[PETSC_MAX_PATH_LEN];
  auto str = [&](const char* name, const char* help, std::string& v,
                 PetscOptionItems* PetscOptionsObject) -> PetscErrorCode {
    PetscFunctionBeginUser;
    PetscBool set = PETSC_FALSE;
    PetscCall(PetscOptionsString(name, help, "", v.c_str(), buf, sizeof buf, &set));
    if (set) v = buf;
    PetscFunctionReturn(0);
  };
  PetscFunctionBeginUser;
  PetscOptionsBegin(PETSC_COMM_WORLD, nullptr,
                    "thicken options (units: a_s, F0, t0 = 6π η0 a_s²/F0; stresses in σ0 = F0/(6π a_s))", nullptr);
  for (auto& o : ints) PetscCall(PetscOptionsInt(o.name, o.help, "", *o.value, o.value, nullptr));
  for (auto& o : reals) {
    PetscBool set = PETSC_FALSE;
    PetscCall(PetscOptionsReal(o.name, o.help, "", *o.value, o.value, &set));
    if (o.value == &p.shear_rate) rate_set = set;
    if (o.value == &p.stress) stress_set = set;
  }
  PetscInt seed = static_cast<PetscInt>(p.seed);
  PetscCall(PetscOptionsInt("-seed", "random seed of the packing", "", seed, &seed, nullptr));
  p.seed = static_cast<unsigned>(seed);
  PetscCall(str("-mixture", "bidisperse mixture by: number | area", mix, PetscOptionsObject));
  PetscCall(str("-mu_r_texture", "rolling friction texture: none | sin4", tex_r, PetscOptionsObject));
  PetscCall(str("-mu_s_texture", "sliding friction texture: none | sin4", tex_s, PetscOptionsObject));
  PetscCall(str("-friction_rule", "two-surface rule: min | geometric | arithmetic", rule, PetscOptionsObject));
  PetscCall(str("-integrator", "time integrator: heun | euler", integ, PetscOptionsObject));
  PetscCall(str("-stress_unit", "unit of -stress: sigma0 (σ0 = F0/(6π a_s), default) | F0/a_s (then σ̃ = 6π × the value)",
                stress_unit, PetscOptionsObject));
  PetscCall(str("-init", "initial configuration: a run/pack .h5 file or a text file", p.init, PetscOptionsObject));
  PetscCall(str("-output", "run name: writes <name>.h5", p.output, PetscOptionsObject));
  PetscCall(str("-partition", "MPI decomposition: auto | slabs | metis (cells; auto: slabs unless thinner than the pair reach)",
                p.partition, PetscOptionsObject));
  PetscCall(str("-restart", "continue from the checkpoint <name>.chk.h5 (appends to <name>.h5)", p.restart, PetscOptionsObject));
  PetscBool force = p.force ? PETSC_TRUE : PETSC_FALSE;
  PetscCall(PetscOptionsBool("-force", "overwrite an existing run file", "", force, &force, nullptr));
  p.force = force;
  PetscOptionsEnd();
  PetscFunctionReturn(0);
}

}  // namespace

OptionKind check_option_value(const std::string& name, const std::string& value) {
  Params p;
  const std::string option = "-" + name;
  auto number = [&](bool integer) {
    char* end = nullptr;
    const double v = std::strtod(value.c_str(), &end);
    if (value.empty() || *end != '\0' || (integer && v != std::floor(v)))
      throw OptionError("option " + option + " = '" + value + "' is not " + (integer ? "an integer" : "a number"));
    return v;
  };
  for (auto& o : real_options(p))
    if (option == o.name) {
      *o.value = number(false);
      check_range(o);
      return OptionKind::real;
    }
  for (auto& o : int_options(p))
    if (option == o.name) {
      const double v = number(true);
      *o.value = static_cast<int>(std::clamp(v, -2147483648.0, 2147483647.0));
      check_range(o);
      return OptionKind::integer;
    }
  if (name == "seed") {
    if (number(true) < 0) throw OptionError("option -seed = " + value + " must be >= 0");
    return OptionKind::integer;
  }
  for (const char* t : {"mixture", "mu_r_texture", "mu_s_texture", "friction_rule", "integrator", "init",
                        "output", "restart", "partition", "stress_unit"})
    if (name == t) return OptionKind::text;
  if (name == "force") return OptionKind::flag;
  return OptionKind::unknown;
}

Params read_params(const Params& defaults) {
  Params p = defaults;
  std::string mix = p.mixture, tex_r = to_string(p.mu_r_texture), tex_s = to_string(p.mu_s_texture),
              rule = to_string(p.friction_rule),
              integ = p.integrator == Integrator::heun ? "heun" : "euler", stress_unit = "sigma0";
  PetscBool rate_set = PETSC_FALSE, stress_set = PETSC_FALSE;
  if (read_into(p, mix, tex_r, tex_s, rule, integ, stress_unit, rate_set, stress_set))
    throw OptionError("could not read the options (see PETSc's message above)");
  if (mix != "number" && mix != "area")
    throw OptionError("option -mixture: '" + mix + "' is not a mixture; allowed: number, area");
  p.mixture = mix;
  if (p.partition != "auto" && p.partition != "slabs" && p.partition != "metis")
    throw OptionError("option -partition: '" + p.partition + "' is not a partition; allowed: auto, slabs, metis");
  p.mu_r_texture = parse_choice("-mu_r_texture", tex_r, parse_texture);
  p.mu_s_texture = parse_choice("-mu_s_texture", tex_s, parse_texture);
  p.friction_rule = parse_choice("-friction_rule", rule, parse_friction_rule);
  p.integrator = parse_choice("-integrator", integ, parse_integrator);
  if (rate_set && stress_set)
    throw OptionError("options -stress and -shear_rate exclude each other: give one");
  if (stress_unit == "F0/a_s") {
    if (!stress_set) throw OptionError("option -stress_unit F0/a_s converts -stress, which is not given");
    p.stress /= kStressUnit;
  } else if (stress_unit != "sigma0") {
    throw OptionError("option -stress_unit: '" + stress_unit + "' is not a stress unit; allowed: sigma0 "
                      "(σ0 = F0/(6π a_s), the default), F0/a_s (σ̃ = 6π × -stress)");
  }
  if (rate_set) {
    p.control = Control::rate;
    if (p.shear_rate <= 0) throw OptionError("option -shear_rate must be > 0");
  }
  validate(p);
  if (p.kn == 0) p.kn = default_kn(defaults_stress(p));
  p.dt_max = largest_step(p);
  return p;
}

void validate(const Params& p_in) {
  Params p = p_in;
  for (const auto& o : real_options(p)) check_range(o);
  for (const auto& o : int_options(p)) check_range(o);
  auto fail = [](const std::string& m) { throw OptionError(m); };
  if (p.a_large < p.a_small) fail("option -a_large must be >= -a_small (the large species)");
  if (p.h_min >= p.h_r) fail("option -h_min must be smaller than -h_r");
  if (p.h_cut <= p.h_r) fail("option -h_cut must be larger than -h_r");
  if (p.disp_max > p.h_r)
    fail("option -disp_max = " + std::to_string(p.disp_max) +
         " exceeds -h_r: contacts would be stepped over; allowed 0 < disp_max <= h_r");
}

void reject_unused_options() {
  PetscInt n = 0;
  char **names = nullptr, **values = nullptr;
  PetscOptionsLeftGet(nullptr, &n, &names, &values);
  std::string unused;
  for (PetscInt k = 0; k < n; ++k) {
    const std::string name = names[k];
    // PETSc's own run-time options are read at start-up or finalisation, not by us.
    static const char* petsc_own[] = {"log_view", "options_left", "options_file_yaml", "help",
                                      "malloc_debug", "malloc_dump", "on_error_abort", "info",
                                      "log_view_memory", "memory_view", "check_pointer_intensity"};
    bool own = false;
    for (const char* o : petsc_own) own = own || name == o;
    if (!own) unused += " -" + name;
  }
  PetscOptionsLeftRestore(nullptr, &n, &names, &values);
  if (!unused.empty())
    throw OptionError("unknown or unused option(s):" + unused +
                      " (see 'thicken <command> -help' for the options of a command)");
}

}  // namespace thicken
