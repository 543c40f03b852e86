// The XDMF sidecar <name>.xdmf of a run file, for ParaView: a temporal collection (time =
// strain) of the snapshots, each a spatial collection of three grids: the particles as points
// (radius, orientation, velocity, omega, contact force and count, id), the contact network
// as line segments from each particle to the nearest image of its partner (normal force, and
// whether the contact slides or rolls at its Coulomb cap), and the sheared periodic cell as
// a closed polyline with the Lees–Edwards offset. Plain text generation; the data stay in
// the .h5 file (the cell's four corners are written inline).
#pragma once
#include <string>
#include <vector>

namespace thicken {

struct XdmfSnapshot {
  int index;      // /snapshots/<index>
  long n;         // particles
  double strain;  // the time value of the collection (strain, not time: comparable runs align)
  long contacts = 0;      // rows of contacts/*
  bool segments = false;  // contacts/segment exists (files of earlier versions lack it)
  double Lx = 0, Ly = 0, le_offset = 0;
};

// Writes the XDMF text describing `snapshots` of the run file `h5_path` to `xdmf_path`
// (via a temporary file renamed into place). Data items refer to the .h5 by its file name,
// so the pair can be moved together.
void write_xdmf(const std::string& xdmf_path, const std::string& h5_path,
                const std::vector<XdmfSnapshot>& snapshots);

}  // namespace thicken
