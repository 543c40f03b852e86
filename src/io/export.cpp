#include "thicken/export.hpp"
#include <algorithm>
#include <cmath>

namespace thicken {

namespace {

double largest_radius(const Snapshot& s) {
  return s.radius.empty() ? 1.0 : *std::max_element(s.radius.begin(), s.radius.end());
}

// The Lees–Edwards offset as a tilt in (-L_x/2, L_x/2]: the same lattice of images.
double tilt(const Snapshot& s) {
  double d = std::fmod(s.le_offset, s.Lx);
  if (d > 0.5 * s.Lx) d -= s.Lx;
  if (d <= -0.5 * s.Lx) d += s.Lx;
  return d;
}

int contacts_of(const SnapshotNetwork& n, std::size_t k) {
  return k < n.contact_count.size() ? static_cast<int>(std::lround(n.contact_count[k])) : 0;
}

long id_of(const SnapshotNetwork& n, std::size_t k) { return k < n.id.size() ? static_cast<long>(n.id[k]) : long(k); }

// The bounds lines of a triclinic LAMMPS box with tilt xy (LAMMPS's dump convention: the
// x bounds are those of the tilted cell's bounding box).
void lammps_box(std::ostream& out, const Snapshot& s) {
  const double xy = tilt(s), lz = 2 * largest_radius(s);
  out << "ITEM: BOX BOUNDS xy xz yz pp pp ff\n"
      << std::min(0.0, xy) << ' ' << s.Lx + std::max(0.0, xy) << ' ' << xy << '\n'
      << 0.0 << ' ' << s.Ly << ' ' << 0.0 << '\n'
      << -0.5 * lz << ' ' << 0.5 * lz << ' ' << 0.0 << '\n';
}

}  // namespace

void write_extended_xyz(std::ostream& out, const Snapshot& s, const SnapshotNetwork& n) {
  const double a_small = s.radius.empty() ? 1.0 : *std::min_element(s.radius.begin(), s.radius.end());
  const double lz = 2 * largest_radius(s);
  out.precision(10);
  out << s.radius.size() << '\n'
      << "Lattice=\"" << s.Lx << " 0 0 " << s.le_offset << ' ' << s.Ly << " 0 0 0 " << lz << "\" Origin=\"0 0 "
      << -0.5 * lz << "\" Properties=species:S:1:pos:R:3:radius:R:1:velo:R:3:omega:R:3:contacts:I:1:id:I:1"
      << " pbc=\"T T F\" strain=" << s.strain << " time=" << s.time << " shear_rate=" << s.shear_rate
      << " units=\"length a_s, time t0\"\n";
  for (std::size_t k = 0; k < s.radius.size(); ++k)
    out << (s.radius[k] > a_small ? 'L' : 'S') << ' ' << s.pos[k].x() << ' ' << s.pos[k].y() << " 0 " << s.radius[k]
        << ' ' << s.vel[k].x() << ' ' << s.vel[k].y() << " 0 0 0 " << s.omega[k] << ' ' << contacts_of(n, k) << ' '
        << id_of(n, k) << '\n';
}

void write_lammps_dump(std::ostream& out, const Snapshot& s, const SnapshotNetwork& n, long step) {
  const double a_small = s.radius.empty() ? 1.0 : *std::min_element(s.radius.begin(), s.radius.end());
  out.precision(10);
  out << "ITEM: TIMESTEP\n" << step << "\nITEM: NUMBER OF ATOMS\n" << s.radius.size() << '\n';
  lammps_box(out, s);
  out << "ITEM: ATOMS id type x y z radius vx vy vz omegax omegay omegaz contacts\n";
  for (std::size_t k = 0; k < s.radius.size(); ++k)
    out << id_of(n, k) + 1 << ' ' << (s.radius[k] > a_small ? 2 : 1) << ' ' << s.pos[k].x() << ' ' << s.pos[k].y()
        << " 0 " << s.radius[k] << ' ' << s.vel[k].x() << ' ' << s.vel[k].y() << " 0 0 0 " << s.omega[k] << ' '
        << contacts_of(n, k) << '\n';
}

void write_lammps_bonds(std::ostream& out, const Snapshot& s, const SnapshotNetwork& n, long step) {
  out.precision(10);
  out << "ITEM: TIMESTEP\n" << step << "\nITEM: NUMBER OF ENTRIES\n" << n.fn.size() << '\n';
  lammps_box(out, s);
  out << "ITEM: ENTRIES index batom1 batom2 fn ft sliding rolling\n";
  for (std::size_t k = 0; k < n.fn.size(); ++k)
    out << k + 1 << ' ' << n.i[k] + 1 << ' ' << n.j[k] + 1 << ' ' << n.fn[k] << ' ' << n.ft[k].norm() << ' '
        << n.sliding[k] << ' ' << n.rolling[k] << '\n';
}

}  // namespace thicken
