#include "thicken/help.hpp"
#include "thicken/parameter_table.hpp"
#include <algorithm>
#include <cstdio>
#include <sstream>

namespace thicken {

namespace {

std::string default_text(const ParamSpec& s) {
  if (std::holds_alternative<std::monostate>(s.member))
    return !s.fixed_default.empty() ? s.fixed_default : type_of(s) == ParamType::choice
                                                            ? std::string(s.choices).substr(0, std::string(s.choices).find('|'))
                                                            : "";
  const Params defaults;
  if (type_of(s) == ParamType::real) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", value_number(s, defaults));
    return buf;
  }
  const std::string v = value_text(s, defaults);
  return v.empty() ? "none" : v;
}

// "  -name <default> unit  [type, range]" and the help on the next line.
void describe(std::ostringstream& out, const ParamSpec& s) {
  out << "  -" << s.name;
  if (type_of(s) != ParamType::flag) out << " <" << default_text(s) << ">";
  if (*s.unit) out << " " << s.unit;
  const std::string allowed = allowed_text(s);
  std::string type = type_name(s);
  if (type_of(s) == ParamType::choice) type = "";
  out << "  [" << type << (type.empty() || allowed.empty() ? "" : ", ") << allowed;
  if (s.stored && s.may_change_on_restart) out << (type.empty() && allowed.empty() ? "" : "; ") << "may change on restart";
  out << "]\n      " << s.help << "\n";
}

// PETSc's solver options of common use: candidates for a misspelt -ksp_/-pc_/-mat_ option.
const std::vector<std::string>& petsc_solver_options() {
  static const std::vector<std::string> names = {
      "ksp_type", "ksp_rtol", "ksp_atol", "ksp_divtol", "ksp_max_it", "ksp_monitor", "ksp_monitor_true_residual",
      "ksp_converged_reason", "ksp_norm_type", "ksp_view", "ksp_initial_guess_nonzero", "ksp_error_if_not_converged",
      "pc_type", "pc_factor_mat_solver_type", "pc_factor_mat_ordering_type", "pc_factor_levels",
      "pc_factor_shift_type", "pc_gamg_threshold", "pc_hypre_type", "mat_type", "mat_view", "mat_mumps_icntl_7",
      "mat_mumps_icntl_14", "mat_mumps_icntl_4", "mat_mumps_cntl_1"};
  return names;
}

}  // namespace

std::string options_help() {
  std::ostringstream out;
  out << "options (units: lengths a_s, forces F0, time t0 = 6π η0 a_s²/F0; stresses in σ0 = F0/(6π a_s)):\n";
  for (ParamGroup g : {ParamGroup::system, ParamGroup::physics, ParamGroup::control, ParamGroup::numerics,
                       ParamGroup::output, ParamGroup::mpi}) {
    std::vector<const ParamSpec*> group;
    for (const ParamSpec& s : parameter_table())
      if (s.group == g && s.option) group.push_back(&s);
    std::sort(group.begin(), group.end(),
              [](const ParamSpec* a, const ParamSpec* b) { return std::string(a->name) < b->name; });
    out << "\n" << to_string(g) << ":\n";
    for (const ParamSpec* s : group) describe(out, *s);
  }
  out << "\nAlso: -options_file_yaml <file> (options as 'name: value' lines), PETSc's -ksp_*, -pc_*, -mat_type "
         "options of the solver (listed with -help_petsc), -log_view.\n";
  return out.str();
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

std::string nearest(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_distance = std::max<std::size_t>(2, word.size() / 3) + 1;
  for (const std::string& c : candidates) {
    const std::size_t d = edit_distance(word, c);
    if (d < best_distance) best = c, best_distance = d;
  }
  return best;
}

std::string nearest_option(const std::string& name) {
  std::vector<std::string> names;
  for (const ParamSpec& s : parameter_table())
    if (s.option) names.push_back(s.name);
  for (const char* prefix : {"ksp_", "pc_", "mat_"})
    if (name.rfind(prefix, 0) == 0)
      names.insert(names.end(), petsc_solver_options().begin(), petsc_solver_options().end());
  return nearest(name, names);
}

}  // namespace thicken
