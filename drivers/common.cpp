#include "commands.hpp"
#include "thicken/info.hpp"
#include "thicken/options.hpp"
#include "thicken/packing.hpp"
#include <petscsys.h>
#include <iostream>

namespace thicken {

namespace {
bool help = false, petsc_help = false;
}  // namespace

void request_help(bool h, bool petsc) {
  help = h;
  petsc_help = petsc;
}
bool help_requested() { return help; }
bool petsc_help_requested() { return petsc_help; }

int command_version() {
  reject_unused_options();
  if (is_root()) std::cout << version_info();
  return 0;
}

int command_info() {
  reject_unused_options();
  if (is_root()) std::cout << build_info();
  return 0;
}

Configuration initial_configuration(const Params& p) {
  if (!p.init.empty()) return read_configuration(p.init);
  const Packing pk = make_packing(packing_request(p));
  Configuration c;
  c.box = pk.box;
  c.particles = packed_particles(pk);
  return c;
}

int command_pack() {
  const Params p = read_params();
  reject_unused_options();
  if (!p.restart.empty()) throw OptionError("option -restart belongs to `thicken run`, not `thicken pack`");
  if (help_requested()) return 0;
  const Configuration c = initial_configuration(p);
  const std::string path = p.output + ".h5";
  if (is_root()) {
    check_output_directory(p.output);
    write_packing(path, p.force, p, c.box, c.particles);
    std::cout << "packed N = " << c.particles.size() << " at phi = " << area_fraction(c.box, c.particles.radius)
              << " in " << c.box.Lx << " x " << c.box.Ly << " (min gap "
              << min_surface_gap(c.box, c.particles.pos, c.particles.radius) << ") -> " << path << "\n";
  }
  return 0;
}

}  // namespace thicken
