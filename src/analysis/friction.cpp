// Random-pairing prediction of the contact friction coefficient (model.md §5;
// docs/analysis.md §7).
#include "thicken/analysis.hpp"
#include <cmath>

namespace thicken {

std::vector<double> random_pairing_density(FrictionRule rule, double peak, const Histogram& layout) {
  const int nb = layout.bins();
  std::vector<double> d(nb, 0.0);
  if (!(peak > 0)) return std::vector<double>(nb, kNaN);
  if (rule == FrictionRule::min) {
    // P(min(m1, m2) <= m) = 1 − [1 − F(m)]² for independent surfaces with CDF F.
    auto G = [&](double mu) {
      const double f = texture_cdf(mu / peak);
      return 1.0 - (1.0 - f) * (1.0 - f);
    };
    for (int k = 0; k < nb; ++k) d[k] = (G(layout.edge(k + 1)) - G(layout.edge(k))) / layout.width();
    return d;
  }
  // Midpoint quadrature over both surface angles (4θ uniform on the circle): K² pairs.
  const int K = 1024;
  std::vector<double> m(K);
  for (int a = 0; a < K; ++a) m[a] = peak * 0.5 * (std::sin(2 * kPi * (a + 0.5) / K) + 1.0);
  Histogram h(layout.lo, layout.hi, nb);
  for (int a = 0; a < K; ++a)
    for (int b = 0; b < K; ++b) h.add(combine_friction(m[a], m[b], rule));
  return h.density();
}

}  // namespace thicken
