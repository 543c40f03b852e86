// The XDMF sidecar <name>.xdmf of a run file: a temporal collection of the snapshots as point
// clouds (positions as XY geometry; radius, orientation, velocity, omega, id as point data)
// that ParaView's XDMF reader opens. Plain text generation; the data stay in the .h5 file.
#pragma once
#include <string>
#include <vector>

namespace thicken {

struct XdmfSnapshot {
  int index;      // /snapshots/<index>
  long n;         // particles
  double strain;  // the time value of the collection (strain, not time: comparable runs align)
};

// Writes the XDMF text describing `snapshots` of the run file `h5_path` to `xdmf_path`
// (via a temporary file renamed into place). Data items refer to the .h5 by its file name,
// so the pair can be moved together.
void write_xdmf(const std::string& xdmf_path, const std::string& h5_path,
                const std::vector<XdmfSnapshot>& snapshots);

}  // namespace thicken
