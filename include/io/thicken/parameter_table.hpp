// The one table of thicken's parameters: for each its option name, the Params member it
// fills, group, unit, allowed range or words, help text, whether a restart may change it and
// whether the run file stores it. The option parser (options.cpp), the help text, /parameters
// (runfile.cpp), the restart check (drivers/run.cpp) and the checkpoint's hash all read it.
#pragma once
#include "thicken/option_error.hpp"
#include "thicken/params.hpp"
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

namespace thicken {

// The groups of the help text, in this order.
enum class ParamGroup { system, physics, control, numerics, output, mpi };
const char* to_string(ParamGroup g);

// The member a parameter fills; monostate for options read elsewhere (the solver's -pc_*
// options, src/solver/petsc_solver.cpp) or converted on reading (-stress_unit).
using ParamMember = std::variant<std::monostate, double Params::*, int Params::*, unsigned Params::*,
                                 bool Params::*, std::string Params::*, Control Params::*, Texture Params::*,
                                 FrictionRule Params::*, Integrator Params::*>;

struct ParamRange {
  double lo, hi;
  bool lo_open, hi_open;
};

struct ParamSpec {
  const char* name;      // option without '-', and the /parameters attribute
  ParamMember member;
  ParamGroup group;
  const char* unit;      // "" when dimensionless or text
  ParamRange range;      // numbers only
  const char* choices;   // allowed words, "a|b|c"; "" for free text
  const char* help;
  bool may_change_on_restart;
  bool stored;           // an attribute of /parameters, and part of the checkpoint's hash
  bool option;           // read from the options database (false: derived, e.g. control)
  std::string fixed_default;  // the default the help shows for a monostate member
  const char* former_name = nullptr;  // its name before a rename (files written then store that)
  // Stored since after files exist: one without it holds the default (and its checkpoint's hash
  // does not cover it).
  bool absent_means_default = false;
};

const std::vector<ParamSpec>& parameter_table();
// The entry of that name (without '-'), or nullptr.
const ParamSpec* find_parameter(const std::string& name);
// The entry that was called `name` before a rename, or nullptr.
const ParamSpec* find_renamed_parameter(const std::string& name);
// "option -old was renamed -new" when `name` (without '-') is a former name, else "".
std::string renamed_option_message(const std::string& name);

enum class ParamType { real, integer, flag, text, choice, other };
ParamType type_of(const ParamSpec& s);
const char* type_name(const ParamSpec& s);  // "a real number", "an integer", ...
bool is_number(const ParamSpec& s);         // real or integer (stored as a number)
bool is_integer(const ParamSpec& s);
// "0 < phi < 0.84", "N >= 2", "number | area", "" for free text.
std::string allowed_text(const ParamSpec& s);

// The value as text (reals with 17 digits: equal text means equal value), and as a number.
std::string value_text(const ParamSpec& s, const Params& p);
double value_number(const ParamSpec& s, const Params& p);
// Sets the value from text, checking type and range; throws OptionError naming the option,
// the value, the expected type and range.
void set_value(const ParamSpec& s, Params& p, const std::string& text);
// Sets a number read back from a file (no range check: files are checked by validate()).
void set_number(const ParamSpec& s, Params& p, double v);
// Throws OptionError when a numeric value is outside its range.
void check_range(const ParamSpec& s, const Params& p);

}  // namespace thicken
