#include "thicken/observables.hpp"
#include <algorithm>

namespace thicken {

ContactCounts count_contacts(const State& s, const Evaluation& e, double h_r, const Domain& d) {
  // Every rank holds every contact of its owned particles and counts those of pairs it
  // counts (domain.hpp); particles with a contact are counted by their owner.
  const Particles& p = s.particles;
  std::vector<char> touched(p.size(), 0);
  double sums[4] = {0, 0, 0, 0};  // contacts, Σ δ/h_r, sliding capped, rolling capped
  double overlap_max = 0;
  for (const ContactRecord& r : e.forces.contacts) {
    const Pair& q = s.pairs.pairs()[r.pair];
    touched[q.i] = touched[q.j] = 1;
    if (!counted_here(p, q)) continue;
    sums[0] += 1;
    sums[1] += r.delta / h_r;
    sums[2] += r.sliding_capped;
    sums[3] += r.rolling_capped;
    overlap_max = std::max(overlap_max, r.delta / h_r);
  }
  double particles[2] = {double(p.owned()),
                         double(std::count(touched.begin(), touched.begin() + p.owned(), 1))};
  d.sum(sums, 4);
  d.sum(particles, 2);
  ContactCounts c;
  c.contacts = static_cast<int>(sums[0]);
  c.overlap_mean = c.contacts ? sums[1] / c.contacts : 0;
  c.overlap_max = d.max(overlap_max);
  c.sliding_capped = static_cast<int>(sums[2]);
  c.rolling_capped = static_cast<int>(sums[3]);
  c.z = particles[0] > 0 ? 2.0 * c.contacts / particles[0] : 0;
  c.z_net = particles[1] > 0 ? 2.0 * c.contacts / particles[1] : 0;
  return c;
}

double relative_viscosity(double stress_xy, double rate) { return stress_xy / rate; }

Row timeseries_row(const State& s, const Evaluation& e, double dt, double h_r, double wall,
                   const Domain& d) {
  const ContactCounts c = count_contacts(s, e, h_r, d);
  const StressParts& st = e.stress;
  const Stress3 sp = st.particle();
  return {{"step", double(s.step)},
          {"time", s.time},
          {"strain", s.box.strain},
          {"dt", dt},
          {"shear_rate", e.rate},
          {"stress_xy", st.total_xy()},
          {"stress_solvent", st.solvent_xy},
          {"stress_hydro", st.hydrodynamic.y()},
          {"stress_contact", st.contact.y()},
          {"stress_repulsion", st.repulsion.y()},
          {"sigma_xx", sp.x()},
          {"sigma_yy", sp.z()},
          {"pressure", st.pressure()},
          {"eta_r", relative_viscosity(st.total_xy(), e.rate)},
          {"contacts", double(c.contacts)},
          {"z", c.z},
          {"z_net", c.z_net},
          {"overlap_mean", c.overlap_mean},
          {"overlap_max", c.overlap_max},
          {"sliding_capped", double(c.sliding_capped)},
          {"rolling_capped", double(c.rolling_capped)},
          {"ksp_iterations_E", double(e.solve_E.iterations)},
          {"ksp_iterations_P", double(e.solve_P.iterations)},
          {"ksp_iterations", double(e.solve_E.iterations + e.solve_P.iterations)},
          {"ksp_residual_E", e.solve_E.residual},
          {"ksp_residual_P", e.solve_P.residual},
          {"power_residual", e.power_residual},
          {"lever_arm_power", e.lever_arm_power},
          {"step_rejections", 0.0},
          {"dt_rule", 0.0},
          {"wall_time", wall}};
}

const char* timeseries_unit(const std::string& c) {
  static const std::pair<const char*, const char*> units[] = {
      {"time", "t0"}, {"dt", "t0"}, {"shear_rate", "1/t0"}, {"stress_xy", "sigma0"},
      {"stress_solvent", "sigma0"}, {"stress_hydro", "sigma0"}, {"stress_contact", "sigma0"},
      {"stress_repulsion", "sigma0"}, {"sigma_xx", "sigma0"}, {"sigma_yy", "sigma0"}, {"pressure", "sigma0"},
      {"overlap_mean", "h_r"}, {"overlap_max", "h_r"}, {"lever_arm_power", "F0 a_s/t0"}, {"wall_time", "s"}};
  static const char* numbers[] = {"strain", "eta_r", "z", "z_net", "ksp_residual_E", "ksp_residual_P", "power_residual"};
  for (const auto& [name, unit] : units)
    if (c == name) return unit;
  for (const char* name : numbers)
    if (c == name) return "1";
  return timeseries_integer(c) ? "1" : "";
}

bool timeseries_integer(const std::string& c) {
  static const char* counts[] = {"step", "contacts", "sliding_capped", "rolling_capped", "ksp_iterations_E",
                                 "ksp_iterations_P", "ksp_iterations", "step_rejections", "dt_rule"};
  for (const char* name : counts)
    if (c == name) return true;
  return false;
}

}  // namespace thicken
