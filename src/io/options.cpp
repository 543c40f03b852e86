#include "thicken/options.hpp"
#include "thicken/help.hpp"
#include "thicken/invocation.hpp"
#include <petscsys.h>
#include <cmath>
#include <cstdlib>
#include <optional>
#include <string>
#include <vector>

namespace thicken {

namespace {

// The text of -name in the options database (which marks it as used), or nothing. A flag
// given without a value reads as "".
std::optional<std::string> option_text(const std::string& name) {
  char buf[PETSC_MAX_PATH_LEN] = "";
  PetscBool set = PETSC_FALSE;
  PetscOptionsGetString(nullptr, nullptr, ("-" + name).c_str(), buf, sizeof buf, &set);
  if (!set) return std::nullopt;
  return std::string(buf);
}

// " (file.yaml:3)" when an options file, not the command line, gave -name.
std::string source_of(const std::string& name) {
  if (on_command_line(name)) return "";
  const std::string at = options_file_location(name);
  return at.empty() ? "" : " (" + at + ")";
}

void set_from_option(const ParamSpec& s, Params& p, const std::string& text) {
  try {
    set_value(s, p, text);
  } catch (const OptionError& e) {
    throw OptionError(e.what() + source_of(s.name));
  }
}

// -stress_unit F0/a_s reads -stress as σ a_s/F0: σ̃ = that / σ0.
void apply_stress_unit(Params& p, bool stress_set) {
  const std::optional<std::string> unit = option_text("stress_unit");
  if (!unit) return;
  Params ignored;
  set_from_option(*find_parameter("stress_unit"), ignored, *unit);
  if (*unit != "F0/a_s") return;
  if (!stress_set) throw OptionError("option -stress_unit F0/a_s converts -stress, which is not given");
  p.stress /= kStressUnit;
}

// A former option name in the database (the command line or an options file): one line naming
// the new one.
void reject_renamed_options() {
  for (const ParamSpec& s : parameter_table()) {
    if (!s.former_name) continue;
    PetscBool given = PETSC_FALSE;
    PetscOptionsHasName(nullptr, nullptr, ("-" + std::string(s.former_name)).c_str(), &given);
    if (given) throw OptionError(renamed_option_message(s.former_name) + source_of(s.former_name));
  }
}

}  // namespace

OptionKind check_option_value(const std::string& name, const std::string& value) {
  if (const std::string renamed = renamed_option_message(name); !renamed.empty()) throw OptionError(renamed);
  const ParamSpec* s = find_parameter(name);
  if (!s || !s->option) return OptionKind::unknown;
  if (std::holds_alternative<std::monostate>(s->member)) {  // read on its own (-stress_unit): its words
    Params p;
    set_value(*s, p, value);
    return OptionKind::text;
  }
  const ParamType t = type_of(*s);
  if (t == ParamType::real || t == ParamType::integer) {
    Params p;
    set_value(*s, p, value);
    return t == ParamType::real ? OptionKind::real : OptionKind::integer;
  }
  return t == ParamType::flag ? OptionKind::flag : OptionKind::text;
}

Params read_params(const Params& defaults) {
  reject_renamed_options();
  Params p = defaults;
  bool stress_set = false, rate_set = false;
  for (const ParamSpec& s : parameter_table()) {
    if (!s.option || std::holds_alternative<std::monostate>(s.member)) continue;
    const std::optional<std::string> text = option_text(s.name);
    if (!text) continue;
    set_from_option(s, p, *text);
    stress_set = stress_set || s.name == std::string("stress");
    rate_set = rate_set || s.name == std::string("shear_rate");
  }
  // -output run.h5 names the run `run`: <name>.h5 is the run file.
  if (p.output.size() > 3 && p.output.compare(p.output.size() - 3, 3, ".h5") == 0) p.output.resize(p.output.size() - 3);
  if (rate_set && stress_set) throw OptionError("options -stress and -shear_rate exclude each other: give one");
  apply_stress_unit(p, stress_set);
  if (rate_set) {
    p.control = Control::rate;
    if (p.shear_rate <= 0) throw OptionError("option -shear_rate = " + std::to_string(p.shear_rate) + ": expected > 0");
  }
  validate(p);
  if (p.kn == 0) p.kn = default_kn(defaults_stress(p));
  p.dt_max = largest_step(p);
  return p;
}

void validate(const Params& p) {
  for (const ParamSpec& s : parameter_table()) check_range(s, p);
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
    static const char* petsc_own[] = {"log_view", "options_left", "options_file_yaml", "options_file", "help",
                                      "malloc_debug", "malloc_dump", "on_error_abort", "info",
                                      "log_view_memory", "memory_view", "check_pointer_intensity"};
    bool own = false;
    for (const char* o : petsc_own) own = own || name == o;
    if (own) continue;
    unused += (unused.empty() ? " -" : ", -") + name;
    if (const ParamSpec* s = find_renamed_parameter(name))
      unused += std::string(" (renamed -") + s->name + ")";
    else if (name.rfind("pc_thicken_", 0) == 0 && find_parameter(name))
      unused += " (an option of the thicken preconditioner, which the other options replace)";
    else if (const std::string near = nearest_option(name); !near.empty())
      unused += " (did you mean -" + near + "?)";
    if (const std::string at = on_command_line(name) ? "" : options_file_location(name); !at.empty())
      unused += " (key '" + name + "' at " + at + ")";
  }
  PetscOptionsLeftRestore(nullptr, &n, &names, &values);
  if (!unused.empty())
    throw OptionError("unknown or unused option(s):" + unused +
                      " (see 'thicken <command> -help' for the options of a command)");
}

namespace {

// The number given for `name`, read as text so that a bad value is one line (PETSc's own
// reading would stop with its error dump); false when the option is not given.
bool option_number(const char* name, double& v, bool integer) {
  char buf[PETSC_MAX_PATH_LEN] = "";
  PetscBool set = PETSC_FALSE;
  PetscOptionsGetString(nullptr, nullptr, name, buf, sizeof buf, &set);
  if (!set) return false;
  char* end = nullptr;
  const double x = std::strtod(buf, &end);
  if (!*buf || *end || !std::isfinite(x) || (integer && x != std::floor(x)))
    throw OptionError(std::string("option ") + name + " = '" + buf + "': expected " +
                      (integer ? "an integer" : "a finite real number"));
  v = x;
  return true;
}

}  // namespace

bool option_real(const char* name, double& v) { return option_number(name, v, false); }

bool option_int(const char* name, int& v, int lo) {
  double x = v;
  if (!option_number(name, x, true)) return false;
  if (x < lo || x > 2147483647.0)
    throw OptionError(std::string("option ") + name + " = " + std::to_string(static_cast<long long>(x)) + " must be >= " + std::to_string(lo));
  v = static_cast<int>(x);
  return true;
}

bool option_string(const char* name, std::string& v) {
  char buf[PETSC_MAX_PATH_LEN] = "";
  PetscBool set = PETSC_FALSE;
  PetscOptionsGetString(nullptr, nullptr, name, buf, sizeof buf, &set);
  if (set) v = buf;
  return set;
}

std::vector<std::string> bare_arguments(int argc, char** argv) {
  std::vector<std::string> bare;
  for (int k = 1; k < argc; ++k)
    if (argv[k][0] != '-' && (k == 1 || argv[k - 1][0] != '-')) bare.push_back(argv[k]);
  return bare;
}

}  // namespace thicken
