#include "commands.hpp"
#include "thicken/info.hpp"
#include "thicken/options.hpp"
#include "thicken/packing.hpp"
#include <petscsys.h>
#include <iostream>

namespace thicken {

bool is_root() {
  int rank = 0;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  return rank == 0;
}

int world_rank_count() {
  int size = 1;
  MPI_Comm_size(PETSC_COMM_WORLD, &size);
  return size;
}

void on_root(const std::function<void()>& fn) {
  // The message travels with its kind: 'o' for a run-file (output) error, 'e' otherwise.
  std::string error;
  if (is_root()) {
    try {
      fn();
    } catch (const RunFileError& e) {
      error = std::string("o") + e.what();
    } catch (const std::exception& e) {
      error = std::string("e") + (*e.what() ? e.what() : "unknown error");
    }
  }
  error = broadcast_text(error, 0);
  if (error.empty()) return;
  if (error[0] == 'o') throw RunFileError(error.substr(1));
  throw std::runtime_error(error.substr(1));
}

std::string broadcast_text(std::string text, int from) {
  int length = static_cast<int>(text.size());
  MPI_Bcast(&length, 1, MPI_INT, from, PETSC_COMM_WORLD);
  text.resize(length);
  if (length > 0) MPI_Bcast(text.data(), length, MPI_CHAR, from, PETSC_COMM_WORLD);
  return text;
}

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
