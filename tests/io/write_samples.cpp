// Writes the files tests/io/meshio_round_trip.py reads back with meshio and h5py: a node file
// with sample points, attributes, units and a stress split into named components, and a time
// series of a moving point set. Values are simple closed forms the script recomputes.
#include <cstdio>
#include <filesystem>
#include <string>

#include "efg/io/hdf5.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR\n", argv[0]);
    return 2;
  }
  try {
    const std::filesystem::path out = argv[1];
    std::filesystem::create_directories(out);
    const Eigen::Index n = 12, m = 5;
    efg::io::NodeData data;
    data.nodes.resize(2, n);
    for (Eigen::Index i = 0; i < n; ++i) data.nodes.col(i) << 0.5 * static_cast<double>(i), 1.0 - 0.25 * static_cast<double>(i);
    data.supports = Eigen::MatrixXd::Constant(1, n, 1.5);
    data.fields["displacement"] = 0.01 * data.nodes;  // u = 0.01 x
    Eigen::MatrixXd stress(3, n);
    for (Eigen::Index i = 0; i < n; ++i) stress.col(i) << static_cast<double>(i), 2.0 * static_cast<double>(i), -1.0;
    efg::io::add_components(data.fields, stress, {"sigma_xx", "sigma_yy", "sigma_xy"});
    data.points = data.nodes.leftCols(m).array() + 0.125;
    data.point_fields["von_mises"] = data.points.row(0);
    data.attributes["problem"] = "round trip";
    data.units["nodes"] = "mm";
    data.units["displacement"] = "mm";
    data.units["sigma_xx"] = "MPa";
    efg::io::write_node_data(out / "nodes.h5", data);

    // A 3 x 4 raster of samples at (c, -r), c the column and r the row, with f = c + 10 r.
    efg::io::NodeData raster;
    raster.nodes = data.nodes;
    raster.points.resize(2, 12);
    raster.point_fields["f"].resize(1, 12);
    for (Eigen::Index r = 0; r < 3; ++r)
      for (Eigen::Index c = 0; c < 4; ++c) {
        raster.points.col(4 * r + c) << static_cast<double>(c), -static_cast<double>(r);
        raster.point_fields["f"](0, 4 * r + c) = static_cast<double>(c + 10 * r);
      }
    raster.raster_rows = 3;
    raster.raster_columns = 4;
    efg::io::write_node_data(out / "raster.h5", raster);

    efg::io::TimeSeries series;
    series.name = "motion";
    series.units["points"] = "px";
    for (int k = 0; k < 4; ++k) {
      series.times.push_back(static_cast<double>(k));
      series.points.push_back(data.nodes.array() + 0.1 * k);  // frame k: moved by 0.1 k
      series.fields.push_back({{"displacement", Eigen::MatrixXd::Constant(2, n, 0.1 * k)},
                               {"e_rr", Eigen::MatrixXd::Constant(1, n, 0.01 * k)}});
    }
    efg::io::write_time_series(out / "series.h5", series);
    std::printf("wrote %s/nodes.{h5,xmf}, nodes_points.xmf, raster.{h5,xmf}, raster_points.xmf, series.{h5,xmf}\n",
                out.string().c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "io_write_samples: %s\n", e.what());
    return 1;
  }
  return 0;
}
