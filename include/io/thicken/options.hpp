// Run parameters from the PETSc options database: YAML files (-options_file_yaml), the
// command line. Every value is read as text and parsed against the parameter table
// (parameter_table.hpp), so that a bad value is one line naming the option, the value, the
// expected type and range, and where a YAML file gave it. Rejects options nobody asked for.
#pragma once
#include "thicken/parameter_table.hpp"
#include "thicken/params.hpp"
#include <string>
#include <vector>

namespace thicken {

// Reads every option of the parameter table and validates. Options not given keep their
// value in `defaults` (a restart passes the checkpoint's).
Params read_params(const Params& defaults = Params());
// Checks values and their consistency; throws OptionError.
void validate(const Params& p);
// Throws OptionError naming every option in the database that no part of the program read,
// with the nearest known option and the options file and line it came from.
void reject_unused_options();

// What an option of `thicken run` takes; `unknown`: no such option of Params.
enum class OptionKind { unknown, real, integer, text, flag };
// Checks the text value of one `thicken run` option (name without '-') outside the options
// database (campaign files): a number for numeric options, within its range. Consistency
// between options and the allowed words of text options are left to `thicken run`.
// Returns the kind; throws OptionError with the message of read_params for a bad value.
OptionKind check_option_value(const std::string& name, const std::string& value);

// Options of the commands other than `thicken run`, from the PETSc database: true when given
// (value checked: finite, >= lo).
bool option_real(const char* name, double& v);
bool option_int(const char* name, int& v, int lo);
bool option_string(const char* name, std::string& v);
// The arguments that are neither options nor an option's value (argv[0] excluded).
std::vector<std::string> bare_arguments(int argc, char** argv);

}  // namespace thicken
