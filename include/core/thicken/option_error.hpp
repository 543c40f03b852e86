// The error of a bad option, thrown wherever options are read (io's option parser, the
// solver's own PETSc options).
#pragma once
#include <stdexcept>

namespace thicken {

// A bad option: the message names the option, the value and what is allowed, on one line.
struct OptionError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

}  // namespace thicken
