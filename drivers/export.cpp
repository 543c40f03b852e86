// `thicken export run.h5 -format xyz|lammps [-snapshot k | -strain g] [-output file]`: one
// snapshot of a run file for OVITO (thicken/export.hpp): extended XYZ, or a LAMMPS dump with
// a dump-local file of the contacts as bonds.
#include "thicken/run_analysis.hpp"
#include "commands.hpp"
#include "thicken/export.hpp"
#include "thicken/options.hpp"
#include <cmath>
#include <cstdio>
#include <fstream>

namespace thicken {

namespace {

const char* kExportHelp =
    "usage: thicken export <run.h5> [-format xyz|lammps] [-snapshot k | -strain g] [-output file]\n\n"
    "  -format <xyz>  [xyz | lammps]\n"
    "      xyz: extended XYZ (<run>.<k>.xyz) with the sheared cell as Lattice and per-particle species, radius,\n"
    "      velocity, omega, contact count, id; lammps: a dump with a triclinic box (<run>.<k>.lammpstrj) and the\n"
    "      contacts as a dump-local file (<run>.<k>.bonds) with normal and sliding force and cap state\n"
    "  -snapshot <last>  [an integer, an index of /snapshots]\n"
    "      the snapshot to export\n"
    "  -strain <none>  [a real number]\n"
    "      export the snapshot nearest this strain instead\n"
    "  -output <auto>  [text]\n"
    "      the file to write (lammps: the bonds go to the same name with .bonds)\n";

// The snapshot that -snapshot or -strain picks (default: the last).
SnapshotInfo pick(const std::vector<SnapshotInfo>& all, const std::string& path) {
  if (all.empty()) throw OptionError("thicken export: '" + path + "' has no snapshot");
  int index = all.back().index;
  double strain = NAN;
  const bool by_index = option_int("-snapshot", index, 0), by_strain = option_real("-strain", strain);
  if (by_index && by_strain) throw OptionError("thicken export: give -snapshot or -strain, not both");
  const SnapshotInfo* best = &all.back();
  for (const SnapshotInfo& s : all) {
    if (by_index && s.index == index) return s;
    if (by_strain && std::abs(s.strain - strain) < std::abs(best->strain - strain)) best = &s;
  }
  if (by_index)
    throw OptionError("thicken export: option -snapshot = " + std::to_string(index) + ": '" + path + "' has snapshots 0 to " +
                      std::to_string(all.back().index));
  return *best;
}

void write_file(const std::string& path, const std::function<void(std::ostream&)>& fill) {
  std::ofstream out(path);
  fill(out);
  if (!out) throw std::runtime_error("cannot write '" + path + "'");
}

}  // namespace

int command_export(int argc, char** argv) {
  std::string format = "xyz", output;
  option_string("-format", format);
  option_string("-output", output);
  if (help_requested()) {
    if (is_root()) std::fputs(kExportHelp, stdout);
    return 0;
  }
  if (format != "xyz" && format != "lammps")
    throw OptionError("thicken export: option -format = '" + format + "': expected one of xyz | lammps");
  const std::vector<std::string> bare = bare_arguments(argc, argv);
  if (bare.size() != 1) throw OptionError("thicken export: give one run file (thicken export <run.h5> -format xyz)");
  const std::string path = bare.front();
  const RunFileReader reader(path);
  const SnapshotInfo info = pick(reader.snapshots(), path);
  reject_unused_options();
  if (!is_root()) return 0;
  const Snapshot s = reader.snapshot(info.index);
  const SnapshotNetwork n = reader.network(info.index);
  const std::string stem = stem_of(path) + "." + std::to_string(info.index);
  if (format == "xyz") {
    if (output.empty()) output = stem + ".xyz";
    write_file(output, [&](std::ostream& out) { write_extended_xyz(out, s, n); });
    std::printf("snapshot %d (strain %g, %zu particles) -> %s\n", info.index, s.strain, s.radius.size(), output.c_str());
    return 0;
  }
  if (output.empty()) output = stem + ".lammpstrj";
  const std::string bonds = stem_of(output.substr(0, output.rfind(".lammpstrj"))) + ".bonds";
  write_file(output, [&](std::ostream& out) { write_lammps_dump(out, s, n, info.index); });
  write_file(bonds, [&](std::ostream& out) { write_lammps_bonds(out, s, n, info.index); });
  std::printf("snapshot %d (strain %g, %zu particles, %zu contacts) -> %s, %s\n", info.index, s.strain,
              s.radius.size(), n.fn.size(), output.c_str(), bonds.c_str());
  return 0;
}

}  // namespace thicken
