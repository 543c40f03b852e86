// Small shared types: 2-vectors and the code's unit system.
#pragma once
#include <Eigen/Dense>
#include <cstdint>

namespace thicken {

using Vec2 = Eigen::Vector2d;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

// Units (model.md §1): length a_s = 1, force F0 = 1, time t0 = 6π η0 a_s²/F0 = 1, hence
// 6π η0 = 1 in code units. The resistance coefficients of model.md §3, given "in units of
// 6π η0", are therefore used as they stand.
constexpr double kPi = 3.14159265358979323846;
constexpr double kSixPiEta0 = 1.0;
constexpr double kEta0 = kSixPiEta0 / (6.0 * kPi);
// The stress unit σ0 = η0 ℓ_z/t0 = F0/(6π a_s) (ℓ_z = a_s), in which η_r = σ̃/γ̇̃ exactly: the
// study's unit, and the one of every stress thicken reads or writes. In code units (F0/a_s)
// σ0 = 1/(6π); a force moment per area (F0/a_s) is a stress in σ0 once divided by it.
constexpr double kStressUnit = kEta0;
constexpr const char* kStressUnitName = "sigma0 = F0/(6 pi a_s)";
constexpr const char* kUnitSystem =
    "length a_s, force F0, time t0 = 6 pi eta0 a_s^2/F0, stress sigma0 = F0/(6 pi a_s) = eta0 l_z/t0 (l_z = a_s)";

// z-component of the cross product of two in-plane vectors.
inline double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }
// ẑ × v: the in-plane vector rotated by +90°; for the pair normal n this is the tangent t.
inline Vec2 perp(const Vec2& v) { return Vec2(-v.y(), v.x()); }

}  // namespace thicken
