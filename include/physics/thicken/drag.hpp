// One-body Stokes drag of an isolated sphere relative to the undisturbed flow (model.md §3),
// in code units (6πη0 = 1). Owns nothing but these closed forms.
#pragma once

namespace thicken {

// F = −drag_translation(a) Ũ        (6πη0 a)
double drag_translation(double a);
// T = −drag_rotation(a) (Ω − Ω∞)    (8πη0 a³ = (4/3) a³ in units of 6πη0)
double drag_rotation(double a);
// S_xy per unit γ̇ of an isolated sphere: S = (20/3)πη0 a³ E∞, E∞_xy = γ̇/2 → (5/9) a³.
double isolated_stresslet_xy(double a);

}  // namespace thicken
