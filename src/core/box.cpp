#include "thicken/box.hpp"
#include <cmath>

namespace thicken {

double Box::offset() const {
  double dx = std::fmod(strain * Ly, Lx);
  return dx < 0 ? dx + Lx : dx;
}

Box::Separation Box::separation(const Vec2& ri, const Vec2& rj) const {
  double dy = rj.y() - ri.y();
  const int ky = -static_cast<int>(std::lround(dy / Ly));
  dy += ky * Ly;
  double dx = rj.x() - ri.x() + ky * offset();
  dx -= Lx * std::round(dx / Lx);
  return {Vec2(dx, dy), ky};
}

int Box::wrap(Vec2& r) const {
  const int up = static_cast<int>(std::floor(r.y() / Ly));
  r.y() -= up * Ly;
  r.x() -= up * offset();
  r.x() -= Lx * std::floor(r.x() / Lx);
  // Round-off can leave exactly L at the upper edge.
  if (r.x() >= Lx) r.x() -= Lx;
  if (r.y() >= Ly) r.y() -= Ly;
  return up;
}

void Box::wrap(Vec2& r, Vec2& U, double shear_rate) const {
  const int up = wrap(r);
  U.x() -= up * shear_rate * Ly;
}

}  // namespace thicken
