#include "thicken/observables.hpp"
#include <algorithm>

namespace thicken {

ContactCounts count_contacts(const State& s, const Evaluation& e, double h_r) {
  ContactCounts c;
  const int n = s.particles.size();
  std::vector<char> touched(n, 0);
  for (const ContactRecord& r : e.forces.contacts) {
    const Pair& q = s.pairs.pairs()[r.pair];
    touched[q.i] = touched[q.j] = 1;
    c.overlap_mean += r.delta / h_r;
    c.overlap_max = std::max(c.overlap_max, r.delta / h_r);
    c.sliding_capped += r.sliding_capped;
    c.rolling_capped += r.rolling_capped;
  }
  c.contacts = static_cast<int>(e.forces.contacts.size());
  if (c.contacts) c.overlap_mean /= c.contacts;
  const int with = static_cast<int>(std::count(touched.begin(), touched.end(), 1));
  c.z = n ? 2.0 * c.contacts / n : 0;
  c.z_net = with ? 2.0 * c.contacts / with : 0;
  return c;
}

double relative_viscosity(double stress_xy, double rate) { return stress_xy / (kEta0 * rate); }

Row timeseries_row(const State& s, const Evaluation& e, double dt, double h_r, double wall) {
  const ContactCounts c = count_contacts(s, e, h_r);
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
          {"wall_time", wall}};
}

}  // namespace thicken
