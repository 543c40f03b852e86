// Run parameters from the PETSc options database: YAML files (-options_file_yaml), the
// command line, -help. Validates every value and rejects options nobody asked for.
#pragma once
#include "thicken/params.hpp"
#include <stdexcept>

namespace thicken {

// A bad option: the message names the option and the allowed values or range.
struct OptionError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

// Reads every option of `Params` (printing them with defaults under -help) and validates.
// Options not given keep their value in `defaults` (a restart passes the checkpoint's).
Params read_params(const Params& defaults = Params());
// Checks values and their consistency; throws OptionError.
void validate(const Params& p);
// Throws OptionError naming every option in the database that no part of the program read.
void reject_unused_options();

}  // namespace thicken
