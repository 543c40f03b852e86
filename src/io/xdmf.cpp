#include "thicken/xdmf.hpp"
#include <cstdio>
#include <fstream>
#include <stdexcept>

namespace thicken {

namespace {

void data_item(std::ofstream& out, const std::string& file, const std::string& path, long n,
               int columns, const char* type, int precision) {
  out << "        <DataItem Dimensions=\"" << n;
  if (columns > 1) out << ' ' << columns;
  out << "\" NumberType=\"" << type << "\" Precision=\"" << precision << "\" Format=\"HDF\">"
      << file << ':' << path << "</DataItem>\n";
}

}  // namespace

void write_xdmf(const std::string& xdmf_path, const std::string& h5_path,
                const std::vector<XdmfSnapshot>& snapshots) {
  const std::string file = h5_path.substr(h5_path.find_last_of('/') + 1);
  const std::string tmp = xdmf_path + ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw std::runtime_error("cannot write '" + tmp + "'");
    out.precision(17);
    out << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n"
        << "  <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (const XdmfSnapshot& s : snapshots) {
      const std::string at = "/snapshots/" + std::to_string(s.index) + "/";
      out << "   <Grid Name=\"snapshot " << s.index << "\" GridType=\"Uniform\">\n"
          << "    <Time Value=\"" << s.strain << "\"/>\n"
          << "    <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << s.n
          << "\" NodesPerElement=\"1\"/>\n"
          << "    <Geometry GeometryType=\"XY\">\n";
      data_item(out, file, at + "position", s.n, 2, "Float", 8);
      out << "    </Geometry>\n";
      struct Field {
        const char* name;
        const char* kind;
        int columns;
        const char* type;
      };
      // velocity and omega are lab-frame (docs/file-format.md); radius drives glyph scaling.
      const Field fields[] = {{"radius", "Scalar", 1, "Float"},
                              {"orientation", "Scalar", 1, "Float"},
                              {"velocity", "Vector", 2, "Float"},
                              {"omega", "Scalar", 1, "Float"},
                              {"contact_force", "Vector", 2, "Float"},
                              {"contact_count", "Scalar", 1, "Float"},
                              {"id", "Scalar", 1, "Int"}};
      for (const Field& f : fields) {
        out << "    <Attribute Name=\"" << f.name << "\" AttributeType=\"" << f.kind
            << "\" Center=\"Node\">\n";
        data_item(out, file, at + f.name, s.n, f.columns, f.type, 8);
        out << "    </Attribute>\n";
      }
      out << "   </Grid>\n";
    }
    out << "  </Grid>\n </Domain>\n</Xdmf>\n";
    if (!out) throw std::runtime_error("cannot write '" + tmp + "'");
  }
  if (std::rename(tmp.c_str(), xdmf_path.c_str()) != 0)
    throw std::runtime_error("cannot rename '" + tmp + "' to '" + xdmf_path + "'");
}

}  // namespace thicken
