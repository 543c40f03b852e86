// The help text of thicken's options (from parameter_table.hpp) and the suggestions for a
// misspelt command or option.
#pragma once
#include <string>
#include <vector>

namespace thicken {

// Every option of the parameter table, grouped (system, physics, control, numerics, output,
// MPI) and sorted by name within a group, each with its default, unit, allowed values and help.
std::string options_help();

// Levenshtein distance (insertions, deletions, substitutions each cost 1).
std::size_t edit_distance(const std::string& a, const std::string& b);
// The candidate nearest to `word` by edit distance, or "" when none is within
// max(2, |word|/3) edits.
std::string nearest(const std::string& word, const std::vector<std::string>& candidates);
// The name (without '-') nearest to a misspelt option: among thicken's options and, for a
// -ksp_, -pc_ or -mat_ option, PETSc's common solver options too.
std::string nearest_option(const std::string& name);

}  // namespace thicken
