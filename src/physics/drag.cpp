// Isolated-sphere Stokes drag (model.md §3) in code units, 6πη0 = 1.
#include "thicken/drag.hpp"

namespace thicken {

double drag_translation(double a) { return a; }                       // 6πη0 a
double drag_rotation(double a) { return (4.0 / 3.0) * a * a * a; }    // 8πη0 a³ / (6πη0)
// (20/3)πη0 a³ · E∞_xy with E∞_xy = 1/2 per unit γ̇, divided by 6πη0: (5/9) a³.
double isolated_stresslet_xy(double a) { return (5.0 / 9.0) * a * a * a; }

}  // namespace thicken
