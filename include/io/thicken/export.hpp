// A snapshot of a run file in formats OVITO opens directly (`thicken export`): extended XYZ
// with the sheared periodic cell as its Lattice, and a LAMMPS text dump with a triclinic box,
// with the contacts as a LAMMPS "dump local" file of bonds. The plane is z = 0; the cell's
// third vector is 2 a_max long along z, not periodic.
#pragma once
#include "thicken/analysis.hpp"
#include "thicken/analysis_io.hpp"
#include <ostream>

namespace thicken {

// Extended XYZ (OVITO's reader; the ASE/extxyz convention): the count, then one comment line
// of key=value pairs — Lattice="ax ay az bx by bz cx cy cz" with a = (L_x, 0, 0) and
// b = (Lees–Edwards offset, L_y, 0), Properties=name:type:columns:... , pbc, strain, time —
// then one line per particle: species (S small, L large), pos:R:3, radius:R:1, velo:R:3,
// omega:R:3 (0, 0, ω), contacts:I:1, id:I:1.
void write_extended_xyz(std::ostream& out, const Snapshot& s, const SnapshotNetwork& n);

// LAMMPS text dump (ITEM: TIMESTEP, NUMBER OF ATOMS, BOX BOUNDS xy xz yz pp pp ff with the
// bounding box of the tilted cell, ATOMS id type x y z radius vx vy vz omegax omegay omegaz
// contacts). The tilt xy is the offset brought into (-L_x/2, L_x/2] (the same lattice).
// `step` is the TIMESTEP value. Ids are 1-based.
void write_lammps_dump(std::ostream& out, const Snapshot& s, const SnapshotNetwork& n, long step);
// The contacts as a LAMMPS "dump local" file (ITEM: NUMBER OF ENTRIES, ITEM: ENTRIES index
// batom1 batom2 fn ft sliding rolling), for OVITO's Load trajectory modifier as bonds.
void write_lammps_bonds(std::ostream& out, const Snapshot& s, const SnapshotNetwork& n, long step);

}  // namespace thicken
