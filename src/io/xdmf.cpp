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

struct Field {
  const char* name;
  const char* kind;
  int columns;
  const char* type;
};

void attributes(std::ofstream& out, const std::string& file, const std::string& at, long n, const char* center,
                std::initializer_list<Field> fields) {
  for (const Field& f : fields) {
    out << "     <Attribute Name=\"" << f.name << "\" AttributeType=\"" << f.kind << "\" Center=\"" << center << "\">\n";
    data_item(out, file, at + f.name, n, f.columns, f.type, 8);
    out << "     </Attribute>\n";
  }
}

// One value as grid-centred data (ParaView: field data of the block).
void grid_value(std::ofstream& out, const char* name, double v) {
  out << "     <Attribute Name=\"" << name << "\" AttributeType=\"Scalar\" Center=\"Grid\">\n"
      << "        <DataItem Dimensions=\"1\" NumberType=\"Float\" Precision=\"8\" Format=\"XML\">" << v
      << "</DataItem>\n     </Attribute>\n";
}

void particles_grid(std::ofstream& out, const std::string& file, const XdmfSnapshot& s) {
  const std::string at = "/snapshots/" + std::to_string(s.index) + "/";
  out << "    <Grid Name=\"particles\" GridType=\"Uniform\">\n"
      << "     <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << s.n << "\" NodesPerElement=\"1\"/>\n"
      << "     <Geometry GeometryType=\"XY\">\n";
  data_item(out, file, at + "position", s.n, 2, "Float", 8);
  out << "     </Geometry>\n";
  // velocity and omega are lab-frame (docs/file-format.md); radius drives glyph scaling.
  attributes(out, file, at, s.n, "Node",
             {{"radius", "Scalar", 1, "Float"}, {"orientation", "Scalar", 1, "Float"}, {"velocity", "Vector", 2, "Float"},
              {"omega", "Scalar", 1, "Float"}, {"contact_force", "Vector", 2, "Float"},
              {"contact_count", "Scalar", 1, "Float"}, {"id", "Scalar", 1, "Int"}});
  out << "    </Grid>\n";
}

// The force network: contact k is the line from node 2k to node 2k + 1 of contacts/segment.
void contacts_grid(std::ofstream& out, const std::string& file, const XdmfSnapshot& s) {
  const std::string at = "/snapshots/" + std::to_string(s.index) + "/contacts/";
  out << "    <Grid Name=\"contacts\" GridType=\"Uniform\">\n"
      << "     <Topology TopologyType=\"Polyline\" NumberOfElements=\"" << s.contacts << "\" NodesPerElement=\"2\">\n";
  data_item(out, file, at + "segment_nodes", s.contacts, 2, "Int", 8);
  out << "     </Topology>\n     <Geometry GeometryType=\"XY\">\n";
  data_item(out, file, at + "segment", 2 * s.contacts, 2, "Float", 8);
  out << "     </Geometry>\n";
  attributes(out, file, at, s.contacts, "Cell",
             {{"fn", "Scalar", 1, "Float"}, {"ft", "Vector", 2, "Float"}, {"sliding", "Scalar", 1, "Int"},
              {"rolling", "Scalar", 1, "Int"}});
  out << "    </Grid>\n";
}

// The periodic cell sheared by the Lees–Edwards offset: (0,0), (Lx,0), (Lx+d,Ly), (d,Ly).
void cell_grid(std::ofstream& out, const XdmfSnapshot& s) {
  const double d = s.le_offset;
  out << "    <Grid Name=\"cell\" GridType=\"Uniform\">\n"
      << "     <Topology TopologyType=\"Polyline\" NumberOfElements=\"1\" NodesPerElement=\"5\">\n"
      << "        <DataItem Dimensions=\"1 5\" NumberType=\"Int\" Format=\"XML\">0 1 2 3 0</DataItem>\n"
      << "     </Topology>\n     <Geometry GeometryType=\"XY\">\n"
      << "        <DataItem Dimensions=\"4 2\" NumberType=\"Float\" Precision=\"8\" Format=\"XML\">0 0 " << s.Lx
      << " 0 " << s.Lx + d << ' ' << s.Ly << ' ' << d << ' ' << s.Ly << "</DataItem>\n     </Geometry>\n";
  grid_value(out, "Lx", s.Lx);
  grid_value(out, "Ly", s.Ly);
  grid_value(out, "le_offset", d);
  grid_value(out, "strain", s.strain);
  out << "    </Grid>\n";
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
        << "  <Grid Name=\"run\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (const XdmfSnapshot& s : snapshots) {
      out << "   <Grid Name=\"snapshot " << s.index << "\" GridType=\"Collection\" CollectionType=\"Spatial\">\n"
          << "    <Time Value=\"" << s.strain << "\"/>\n";
      particles_grid(out, file, s);
      if (s.segments && s.contacts > 0) contacts_grid(out, file, s);
      if (s.Lx > 0) cell_grid(out, s);
      out << "   </Grid>\n";
    }
    out << "  </Grid>\n </Domain>\n</Xdmf>\n";
    if (!out) throw std::runtime_error("cannot write '" + tmp + "'");
  }
  if (std::rename(tmp.c_str(), xdmf_path.c_str()) != 0)
    throw std::runtime_error("cannot rename '" + tmp + "' to '" + xdmf_path + "'");
}

}  // namespace thicken
