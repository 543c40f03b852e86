// Per-step observables computed from an evaluation: the time-series row (docs/file-format.md).
#pragma once
#include "thicken/dynamics.hpp"
#include <utility>
#include <vector>

namespace thicken {

struct ContactCounts {
  int contacts = 0;
  double z = 0;          // 2 contacts / N
  double z_net = 0;      // 2 contacts / (particles with at least one contact)
  double overlap_mean = 0, overlap_max = 0;  // δ_n / h_r
  int sliding_capped = 0, rolling_capped = 0;
};
// Over the whole system (reduced over the ranks of the domain).
ContactCounts count_contacts(const State& s, const Evaluation& e, double h_r, const Domain& d);

// Relative viscosity η_r = σ_xy / (η0 ℓ_z γ̇), ℓ_z = a_s (model.md §1): σ̃/γ̇̃ with σ_xy in σ0.
double relative_viscosity(double stress_xy, double rate);

using Row = std::vector<std::pair<const char*, double>>;
Row timeseries_row(const State& s, const Evaluation& e, double dt, double h_r, double wall,
                   const Domain& d = Domain{});
// The unit of a time-series column (docs/file-format.md): "sigma0" for stresses, "t0", "1/t0",
// "h_r", "s", "F0 a_s/t0", or "1" for pure numbers and counts; "" for an unknown column.
const char* timeseries_unit(const std::string& column);
// Whether a column holds counts (step, contacts, iterations, rejections, dt_rule): stored as
// int64, the row's doubles converted on writing.
bool timeseries_integer(const std::string& column);

}  // namespace thicken
