#pragma once
// XDMF 3 descriptions of node clouds stored in HDF5, so ParaView (Xdmf3 reader) opens them.
//
// A PointGrid is an unconnected set of points (Polyvertex topology, one vertex per point) with
// XY or XYZ geometry and attributes centred on the points. Every array lives in the HDF5 file
// named in the XDMF file; references are relative ("file.h5:/dataset") so the two files move
// together. The attribute type follows the component count c as meshio writes it for ParaView:
// 1 Scalar, 2 or 3 Vector (a 2D displacement; also a Voigt stress, read as 3 components),
// 6 Tensor6, 9 Tensor, any other c Matrix (n x c).
//
// Part of the efg::hdf5 component, but free of HDF5 itself: it only writes text.

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "efg/config.hpp"
#include "efg/error.hpp"

namespace efg::io {

/// A dataset of `rows` entities with `columns` components each (columns == 1: rank 1).
struct XdmfArray {
  std::string dataset;  ///< absolute HDF5 path, e.g. "/fields/displacement"
  Index rows = 0;
  Index columns = 1;
};

struct XdmfAttribute {
  std::string name;
  XdmfArray data;
};

struct XdmfPointGrid {
  std::string name;
  XdmfArray geometry;  ///< rows points, 2 or 3 columns
  std::vector<XdmfAttribute> attributes;
};

namespace detail {

inline std::string xml_escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

inline void write_data_item(std::ostream& out, const std::string& h5_name, const XdmfArray& a, const char* indent) {
  out << indent << "<DataItem Dimensions=\"" << a.rows;
  if (a.columns != 1) out << ' ' << a.columns;
  out << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << xml_escape(h5_name) << ':'
      << xml_escape(a.dataset) << "</DataItem>\n";
}

inline const char* attribute_type(Index components) {
  switch (components) {
    case 1: return "Scalar";
    case 2:
    case 3: return "Vector";
    case 6: return "Tensor6";
    case 9: return "Tensor";
    default: return "Matrix";
  }
}

}  // namespace detail

/// The XDMF document for `grids`, whose arrays are in the HDF5 file `h5_name` (a path relative
/// to the XDMF file, normally just the file name).
inline std::string xdmf_document(const std::string& h5_name, const std::vector<XdmfPointGrid>& grids) {
  EFG_REQUIRE(!h5_name.empty(), "xdmf: empty HDF5 file name");
  std::ostringstream out;
  out << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      << "<Xdmf Version=\"3.0\">\n"
      << "  <Domain>\n";
  for (const XdmfPointGrid& grid : grids) {
    EFG_REQUIRE(grid.geometry.columns == 2 || grid.geometry.columns == 3, "xdmf: grid '", grid.name, "' has ",
                grid.geometry.columns, "-component geometry; expected 2 (XY) or 3 (XYZ)");
    EFG_REQUIRE(grid.geometry.rows > 0, "xdmf: grid '", grid.name, "' has no points");
    const Index n = grid.geometry.rows;
    out << "    <Grid Name=\"" << detail::xml_escape(grid.name) << "\" GridType=\"Uniform\">\n"
        << "      <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n << "\" NodesPerElement=\"1\"/>\n"
        << "      <Geometry GeometryType=\"" << (grid.geometry.columns == 2 ? "XY" : "XYZ") << "\">\n";
    detail::write_data_item(out, h5_name, grid.geometry, "        ");
    out << "      </Geometry>\n";
    for (const XdmfAttribute& attribute : grid.attributes) {
      EFG_REQUIRE(attribute.data.rows == n, "xdmf: attribute '", attribute.name, "' of grid '", grid.name, "' has ",
                  attribute.data.rows, " rows; expected ", n, " (one per point)");
      EFG_REQUIRE(attribute.data.columns >= 1, "xdmf: attribute '", attribute.name, "' has no components");
      out << "      <Attribute Name=\"" << detail::xml_escape(attribute.name) << "\" AttributeType=\""
          << detail::attribute_type(attribute.data.columns) << "\" Center=\"Node\">\n";
      detail::write_data_item(out, h5_name, attribute.data, "        ");
      out << "      </Attribute>\n";
    }
    out << "    </Grid>\n";
  }
  out << "  </Domain>\n"
      << "</Xdmf>\n";
  return out.str();
}

/// Writes xdmf_document(h5_name, grids) to `path`; a file that cannot be written raises efg::Error.
inline void write_xdmf(const std::filesystem::path& path, const std::string& h5_name,
                       const std::vector<XdmfPointGrid>& grids) {
  const std::string text = xdmf_document(h5_name, grids);
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  EFG_REQUIRE(file.good(), "xdmf: cannot open '", path.string(), "' for writing");
  file << text;
  file.close();
  EFG_REQUIRE(!file.fail(), "xdmf: writing '", path.string(), "' failed");
}

}  // namespace efg::io
