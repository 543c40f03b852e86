// `thicken run`: the time loop with output, progress, jamming and fault handling.
#include "commands.hpp"
#include "thicken/jamming.hpp"
#include "thicken/observables.hpp"
#include "thicken/options.hpp"
#include "thicken/packing.hpp"
#include "thicken/petsc_solver.hpp"
#include "thicken/stages.hpp"
#include <petscsys.h>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace thicken {

namespace {

double now() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

// Names the first non-finite quantity of an evaluation, or returns "".
std::string non_finite(const State& s, const Evaluation& e) {
  if (!std::isfinite(e.rate)) return "shear rate";
  for (int i = 0; i < s.particles.size(); ++i) {
    if (!s.particles.U[i].allFinite() || !std::isfinite(s.particles.W[i])) {
      std::ostringstream m;
      m << "velocity of particle " << s.particles.id[i];
      return m.str();
    }
  }
  return "";
}

double row_value(const Row& row, const char* name) {
  for (const auto& [k, v] : row)
    if (std::string(k) == name) return v;
  return 0;
}

std::string format_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

int command_run() {
  const Params p = read_params();
  PetscResistanceSolver solver(PETSC_COMM_WORLD, p.pc_lag);  // reads -ksp_*/-pc_*
  if (help_requested()) return 0;
  const int size = require_one_rank("run");

  const bool root = is_root();
  const Configuration c = initial_configuration(p);
  State s(p);
  s.box = c.box;
  s.particles = c.particles;
  const int N = s.particles.size();

  Dynamics dyn(p, solver);
  // The first solve reads the remaining solver options (-mat_type, -mat_mumps_*): only then
  // can unknown options be told apart, and only then is the run file created.
  const Evaluation* e = &dyn.begin_step(s);
  reject_unused_options();
  RunFile out(p.output + ".h5", p.force);
  out.write_parameters(p, size);
  if (root)
    std::printf("thicken run: N = %d, phi = %.4f, %s = %g, mu_s = %g%s, mu_r = %s, strain %g -> %s.h5\n",
                N, area_fraction(s.box, s.particles.radius),
                p.control == Control::stress ? "stress" : "shear_rate",
                p.control == Control::stress ? p.stress : p.shear_rate, p.mu_s,
                p.mu_s_texture == Texture::sin4 ? " (sin4 texture)" : "",
                p.mu_r_texture == Texture::sin4
                    ? ("sin4 texture, " + std::string(to_string(p.friction_rule)) + " rule").c_str()
                    : format_number(p.mu_r).c_str(),
                p.strain, p.output.c_str());

  JamDetector jam(p.jam_rate, p.jam_steps);
  double next_snapshot = 0, next_progress = 0;
  const double t_start = now();
  double last_flush = t_start;
  double strain_sum_rate = 0, time_steady = 0, stress_sum = 0;  // ∫γ̇ dt, ∫dt, ∫σ_xy dt
  std::string state = "completed", message;
  int status = 0;
  std::int64_t steps = 0;
  try {
    while (s.box.strain < p.strain) {
      const double t0 = now();
      if (const std::string bad = non_finite(s, *e); !bad.empty())
        throw SolveError("non-finite " + bad + " at step " + std::to_string(s.step));
      if (s.box.strain >= next_snapshot) {
        StageScope io(Stage::io);
        out.write_snapshot(s, e);
        next_snapshot += p.snapshot_every;
      }
      Row row = timeseries_row(s, *e, 0.0, p.h_r, 0.0);
      const double rate = e->rate, eta = relative_viscosity(e->stress.total_xy(), e->rate);
      const int contacts = static_cast<int>(e->forces.contacts.size());
      const double strain_before = s.box.strain;
      const double dt = dyn.finish_step(s);
      const double step_rate = (s.box.strain - strain_before) / dt;  // the rate strain advanced at
      ++steps;
      for (auto& [k, v] : row) {
        if (std::string(k) == "dt") v = dt;
        if (std::string(k) == "wall_time") v = now() - t0;
        if (std::string(k) == "step_rejections") v = dyn.rejections();
      }
      if (s.step % p.timeseries_every == 0) {
        StageScope io(Stage::io);
        out.append_row(row);
        // Flush now and then so that a killed job leaves a readable file.
        if (now() - last_flush > 30) {
          out.flush();
          last_flush = now();
        }
      }
      if (s.box.strain >= p.steady_from) {
        time_steady += dt;
        strain_sum_rate += step_rate * dt;
        stress_sum += row_value(row, "stress_xy") * dt;
      }
      if (p.control == Control::stress && jam.update(step_rate)) {
        state = "jammed";
        std::ostringstream m;
        m << "|shear rate| < " << p.jam_rate << " for " << p.jam_steps << " steps at strain "
          << s.box.strain;
        message = m.str();
        break;
      }
      if (root && s.box.strain >= next_progress * p.strain) {
        const double elapsed = now() - t_start;
        const double frac = std::min(1.0, s.box.strain / p.strain);
        std::printf("  strain %7.4f  rate %10.4g  eta_r %10.4g  contacts %5d  %7.1f steps/s  ETA %6.0f s\n",
                    s.box.strain, rate, eta, contacts,
                    steps / elapsed, frac > 0 ? elapsed * (1 - frac) / frac : 0.0);
        std::fflush(stdout);
        next_progress += p.progress_every;
      }
      e = &dyn.begin_step(s);
    }
    out.write_snapshot(s, e);  // the final state with its velocities
  } catch (const SolveError& err) {
    state = "failed";
    message = err.what();
    status = kExitFault;
    out.write_snapshot(s, nullptr);  // the last configuration reached
  }
  out.set_state(state, message);
  out.flush();

  const double wall = now() - t_start;
  if (root) {
    if (state == "jammed") std::printf("JAMMED: %s\n", message.c_str());
    if (state == "failed") std::fprintf(stderr, "thicken: run stopped: %s\n", message.c_str());
    std::printf("done: %lld steps, strain %.4f, wall %.1f s (%.3g ms/step, %.0f steps/strain)\n",
                static_cast<long long>(steps), s.box.strain, wall, 1e3 * wall / std::max<std::int64_t>(steps, 1),
                s.box.strain > 0 ? steps / s.box.strain : 0.0);
    if (time_steady > 0)
      // ⟨γ̇⟩ = strain/time over the window; η_r = ⟨σ_xy⟩/(η0 ℓ_z ⟨γ̇⟩) (observables.md).
      std::printf("steady state (strain >= %g): <shear_rate> = %.5g, eta_r = %.5g\n", p.steady_from,
                  strain_sum_rate / time_steady,
                  relative_viscosity(stress_sum / time_steady, strain_sum_rate / time_steady));
  }
  return status;
}

}  // namespace thicken
