#pragma once
/// @file
/// XDMF 3 descriptions of node clouds stored in HDF5, so ParaView (Xdmf3 reader) and meshio
/// (meshio.read, meshio.xdmf.TimeSeriesReader) open them.
///
/// A PointGrid is an unconnected set of points (Polyvertex topology with its connectivity as an
/// explicit integer dataset, which meshio needs) with XY or XYZ geometry and attributes centred
/// on the points. Every array lives in the HDF5 file named in the XDMF file; references are
/// relative ("file.h5:/dataset") so the files move together. The attribute type follows the
/// component count c as meshio writes it for ParaView: 1 Scalar, 2 or 3 Vector, 6 Tensor6,
/// 9 Tensor, any other c Matrix (n x c); a 2D Voigt stress is better written as three named
/// scalars (efg::io::add_components), which every reader shows by name.
/// ~~~
///   xdmf_document          one grid per document (meshio reads exactly one)
///   xdmf_time_series       a temporal collection: one grid per time, each with its own
///                          geometry (e.g. the moved points), readable as an animation
/// ~~~
///
/// Part of the efg::hdf5 component, but free of HDF5 itself: it only writes text.

#include <cmath>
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
  Index rows = 0;       ///< entities (points)
  Index columns = 1;    ///< components per entity
  bool integer = false;  ///< 64-bit integers (connectivity) instead of doubles
};

/// A named field of a grid, typed by its columns: Scalar (1), Vector (2, 3), Tensor6 (6),
/// Tensor (9), else Matrix.
struct XdmfAttribute {
  std::string name;  ///< as readers show it, e.g. sigma_xx
  XdmfArray data;    ///< one row per point
};

/// How a grid's points are connected: each point a vertex of its own, or quadrilaterals
/// between them (a raster of samples, shown as a surface).
enum class XdmfTopology { polyvertex, quadrilateral };

/// A point set with explicit connectivity (what meshio and ParaView both read): Polyvertex, or
/// Quadrilateral cells over the points.
struct XdmfPointGrid {
  std::string name;        ///< the grid's name
  XdmfArray geometry;      ///< rows points, 2 or 3 columns
  XdmfArray connectivity;  ///< polyvertex: rows integers 0 .. rows - 1; quadrilateral: cells x 4
  std::vector<XdmfAttribute> attributes;  ///< fields on the points
  XdmfTopology topology = XdmfTopology::polyvertex;
};

/// One grid of a time series and its time.
struct XdmfTimeStep {
  double time = 0;     ///< strictly increasing along a series
  XdmfPointGrid grid;  ///< complete in itself (topology, geometry, attributes)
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
  out << "\" NumberType=\"" << (a.integer ? "Int" : "Float") << "\" Precision=\"8\" Format=\"HDF\">"
      << xml_escape(h5_name) << ':' << xml_escape(a.dataset) << "</DataItem>\n";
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

// One <Grid> element (with `time` when a time step) at `indent`.
inline void write_grid(std::ostream& out, const std::string& h5_name, const XdmfPointGrid& grid, const double* time,
                       const std::string& indent) {
  EFG_REQUIRE(grid.geometry.columns == 2 || grid.geometry.columns == 3, "xdmf: grid '", grid.name, "' has ",
              grid.geometry.columns, "-component geometry; expected 2 (XY) or 3 (XYZ)");
  EFG_REQUIRE(grid.geometry.rows > 0, "xdmf: grid '", grid.name, "' has no points");
  const Index n = grid.geometry.rows;
  const bool quads = grid.topology == XdmfTopology::quadrilateral;
  const XdmfArray& c = grid.connectivity;
  EFG_REQUIRE(!c.dataset.empty() && c.integer && (quads ? c.rows >= 1 && c.columns == 4 : c.rows == n && c.columns == 1),
              "xdmf: grid '", grid.name, "' has connectivity '", c.dataset, "' of ", c.rows, " x ", c.columns,
              (c.integer ? "" : " doubles"), "; expected ",
              quads ? std::string("cells x 4 integers (quadrilaterals)")
                    : std::to_string(n) + " integers (one vertex per point)");
  const std::string in1 = indent + "  ", in2 = indent + "    ";
  out << indent << "<Grid Name=\"" << xml_escape(grid.name) << "\" GridType=\"Uniform\">\n";
  if (time) out << in1 << "<Time Value=\"" << *time << "\"/>\n";
  out << in1 << "<Topology TopologyType=\"" << (quads ? "Quadrilateral" : "Polyvertex") << "\" NumberOfElements=\""
      << c.rows << "\" NodesPerElement=\"" << c.columns << "\">\n";
  write_data_item(out, h5_name, grid.connectivity, in2.c_str());
  out << in1 << "</Topology>\n" << in1 << "<Geometry GeometryType=\"" << (grid.geometry.columns == 2 ? "XY" : "XYZ")
      << "\">\n";
  write_data_item(out, h5_name, grid.geometry, in2.c_str());
  out << in1 << "</Geometry>\n";
  for (const XdmfAttribute& attribute : grid.attributes) {
    EFG_REQUIRE(attribute.data.rows == n, "xdmf: attribute '", attribute.name, "' of grid '", grid.name, "' has ",
                attribute.data.rows, " rows; expected ", n, " (one per point)");
    EFG_REQUIRE(attribute.data.columns >= 1, "xdmf: attribute '", attribute.name, "' has no components");
    out << in1 << "<Attribute Name=\"" << xml_escape(attribute.name) << "\" AttributeType=\""
        << attribute_type(attribute.data.columns) << "\" Center=\"Node\">\n";
    write_data_item(out, h5_name, attribute.data, in2.c_str());
    out << in1 << "</Attribute>\n";
  }
  out << indent << "</Grid>\n";
}

inline void check_h5_name(const std::string& h5_name) { EFG_REQUIRE(!h5_name.empty(), "xdmf: empty HDF5 file name"); }

constexpr const char* xdmf_head = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<Xdmf Version=\"3.0\">\n  <Domain>\n";
constexpr const char* xdmf_tail = "  </Domain>\n</Xdmf>\n";

}  // namespace detail

/// The XDMF document of `grid`, whose arrays are in the HDF5 file `h5_name` (a path relative
/// to the XDMF file, normally just the file name).
/// @param h5_name not empty (else efg::Error).
/// @param grid the point set and its fields.
/// @return the XML text.
inline std::string xdmf_document(const std::string& h5_name, const XdmfPointGrid& grid) {
  detail::check_h5_name(h5_name);
  std::ostringstream out;
  out << detail::xdmf_head;
  detail::write_grid(out, h5_name, grid, nullptr, "    ");
  out << detail::xdmf_tail;
  return out.str();
}

/// The XDMF document of a time series named `name`: a temporal collection of `steps` (times
/// strictly increasing), each grid complete (its own topology, geometry and attributes).
/// @param h5_name not empty.
/// @param name the collection's name.
/// @param steps at least one frame, finite times strictly increasing (else efg::Error).
/// @return the XML text.
inline std::string xdmf_time_series(const std::string& h5_name, const std::string& name,
                                    const std::vector<XdmfTimeStep>& steps) {
  detail::check_h5_name(h5_name);
  EFG_REQUIRE(!steps.empty(), "xdmf: time series '", name, "' has no steps");
  for (std::size_t k = 0; k < steps.size(); ++k) {
    EFG_REQUIRE(std::isfinite(steps[k].time), "xdmf: time series '", name, "', step ", k, ": time ", steps[k].time,
                " is not finite");
    EFG_REQUIRE(k == 0 || steps[k].time > steps[k - 1].time, "xdmf: time series '", name, "', step ", k, ": time ",
                steps[k].time, " after ", steps[k - 1].time, "; expected increasing times");
  }
  std::ostringstream out;
  out.precision(17);
  out << detail::xdmf_head << "    <Grid Name=\"" << detail::xml_escape(name)
      << "\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const XdmfTimeStep& step : steps) detail::write_grid(out, h5_name, step.grid, &step.time, "      ");
  out << "    </Grid>\n" << detail::xdmf_tail;
  return out.str();
}

/// Writes an XDMF `text` (xdmf_document, xdmf_time_series) to `path`; a file that cannot be
/// written raises efg::Error.
/// @param path the .xmf file, created or truncated.
/// @param text the document.
inline void write_xdmf(const std::filesystem::path& path, const std::string& text) {
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  EFG_REQUIRE(file.good(), "xdmf: cannot open '", path.string(), "' for writing");
  file << text;
  file.close();
  EFG_REQUIRE(!file.fail(), "xdmf: writing '", path.string(), "' failed");
}

}  // namespace efg::io
