// HDF5 node files: exact round trips, the XDMF beside them (well-formed, referencing the right
// datasets with the right sizes), and rejection of missing, foreign, empty, truncated and
// corrupted files, missing datasets and mismatched sizes, each with an efg::Error naming the
// file and the dataset. Randomly mutated files (and the mutants in fuzz/ that crashed libhdf5
// before the reader checked declared sizes) read back consistently or raise efg::Error.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <tuple>
#include <typeinfo>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "efg/io/hdf5.hpp"

// libhdf5 1.10.8 leaks a 64-byte message (H5D__layout_oh_read) when H5Dopen2 fails on a
// corrupt layout or fill-value message, which efg cannot check before opening; the mutation
// tests hit it (tests/io/fuzz/fill_value_libhdf5_leak.h5). Only that path is suppressed.
// libhdf5 has no frame pointers: the suppression matches only with the slow unwinder.
extern "C" const char* __lsan_default_suppressions() { return "leak:H5D__layout_oh_read\n"; }
extern "C" const char* __asan_default_options() { return "fast_unwind_on_malloc=0"; }

namespace {

namespace fs = std::filesystem;
using efg::io::Hdf5File;
using efg::io::NodeData;

class Hdf5Test : public ::testing::Test {
protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("efg_io_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path file(const std::string& name) const { return dir_ / name; }

  fs::path dir_;
};

Eigen::MatrixXd random_matrix(Eigen::Index rows, Eigen::Index cols, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-10, 10);
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index k = 0; k < m.size(); ++k) m(k) = u(rng);
  return m;
}

NodeData sample_data(Eigen::Index n, Eigen::Index m) {
  NodeData data;
  data.nodes = random_matrix(2, n, 1);
  data.supports = random_matrix(1, n, 2).cwiseAbs().array() + 0.5;
  data.fields["displacement"] = random_matrix(2, n, 3);
  data.fields["von_mises"] = random_matrix(1, n, 4);
  data.points = random_matrix(2, m, 5);
  data.point_fields["stress"] = random_matrix(3, m, 6);
  return data;
}

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// Adds a rank-1 dataset through the HDF5 C API, bypassing efg's writer and its checks.
bool add_raw_dataset(const fs::path& path, const std::string& name, const std::vector<double>& values, hid_t create) {
  const hid_t f = H5Fopen(path.string().c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  const hsize_t dims[1] = {values.size()};
  const hid_t space = H5Screate_simple(1, dims, nullptr);
  const hid_t links = H5Pcreate(H5P_LINK_CREATE);
  H5Pset_create_intermediate_group(links, 1);
  const hid_t set = H5Dcreate2(f, name.c_str(), H5T_IEEE_F64LE, space, links, create, H5P_DEFAULT);
  const bool written = set >= 0 && H5Dwrite(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) >= 0;
  if (set >= 0) H5Dclose(set);
  H5Pclose(links);
  H5Sclose(space);
  H5Fclose(f);
  return written;
}

template <class F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const efg::Error& e) {
    return e.what();
  }
  return "no error";
}

// Minimal XML well-formedness check: declaration, balanced and properly nested tags, quoted
// attributes, no stray '<' or unescaped '&' in text or attribute values.
bool well_formed_xml(const std::string& xml, std::string& why) {
  std::vector<std::string> open;
  std::size_t i = 0;
  if (xml.rfind("<?xml", 0) != 0) return why = "no XML declaration", false;
  i = xml.find("?>") + 2;
  auto check_text = [&](const std::string& text) {
    for (std::size_t k = 0; k < text.size(); ++k)
      if (text[k] == '&') {
        const std::size_t semi = text.find(';', k);
        const std::string entity = semi == std::string::npos ? "" : text.substr(k, semi - k + 1);
        if (entity != "&amp;" && entity != "&lt;" && entity != "&gt;" && entity != "&quot;" && entity != "&apos;")
          return false;
      }
    return text.find('<') == std::string::npos && text.find('>') == std::string::npos;
  };
  bool root_seen = false;
  while (true) {
    const std::size_t lt = xml.find('<', i);
    if (!check_text(xml.substr(i, lt == std::string::npos ? std::string::npos : lt - i)))
      return why = "bad text near offset " + std::to_string(i), false;
    if (lt == std::string::npos) break;
    if (open.empty() && root_seen) return why = "content after the root element", false;
    const std::size_t gt = xml.find('>', lt);
    if (gt == std::string::npos) return why = "unterminated tag", false;
    std::string tag = xml.substr(lt + 1, gt - lt - 1);
    i = gt + 1;
    if (tag[0] == '/') {
      if (open.empty() || open.back() != tag.substr(1)) return why = "mismatched </" + tag.substr(1) + ">", false;
      open.pop_back();
      continue;
    }
    const bool self_closing = tag.back() == '/';
    if (self_closing) tag.pop_back();
    const std::size_t space = tag.find(' ');
    const std::string name = tag.substr(0, space);
    // attributes: name="value" pairs
    std::size_t k = space == std::string::npos ? tag.size() : space;
    while (k < tag.size()) {
      while (k < tag.size() && tag[k] == ' ') ++k;
      if (k >= tag.size()) break;
      const std::size_t eq = tag.find('=', k);
      if (eq == std::string::npos || eq + 1 >= tag.size() || tag[eq + 1] != '"') return why = "unquoted attribute in <" + name, false;
      const std::size_t close = tag.find('"', eq + 2);
      if (close == std::string::npos || !check_text(tag.substr(eq + 2, close - eq - 2)))
        return why = "bad attribute value in <" + name, false;
      k = close + 1;
    }
    root_seen = true;
    if (!self_closing) open.push_back(name);
  }
  if (!open.empty()) return why = "unclosed <" + open.back() + ">", false;
  return root_seen || (why = "no root element", false);
}

// What read_node_data promises for data it returns: consistent sizes and finite values.
void expect_consistent_node_data(const NodeData& data, const std::string& what) {
  const Eigen::Index n = data.nodes.cols(), dim = data.nodes.rows(), m = data.points.cols();
  EXPECT_TRUE(n > 0 && (dim == 2 || dim == 3) && data.nodes.allFinite()) << what;
  if (data.supports.size() > 0) {
    EXPECT_TRUE(data.supports.cols() == n && data.supports.allFinite() && (data.supports.array() > 0).all()) << what;
  }
  for (const auto& [name, values] : data.fields)
    EXPECT_TRUE(values.cols() == n && values.rows() >= 1 && values.allFinite()) << what << ", field " << name;
  if (m > 0) {
    EXPECT_TRUE(data.points.rows() == dim && data.points.allFinite()) << what;
  }
  for (const auto& [name, values] : data.point_fields)
    EXPECT_TRUE(m > 0 && values.cols() == m && values.allFinite()) << what << ", point field " << name;
}

enum class FuzzOutcome { read, error, other };

// Reads a damaged file: consistent data or an efg::Error naming the file; anything else (or a
// crash, which ends the test program) fails.
FuzzOutcome read_damaged(const fs::path& path, const std::string& what, const std::string& expected = "") {
  try {
    expect_consistent_node_data(efg::io::read_node_data(path), what);
    EXPECT_TRUE(expected.empty()) << what << " read without error; expected '" << expected << "'";
    return FuzzOutcome::read;
  } catch (const efg::Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(path.filename().string()), std::string::npos) << what << ": " << m;
    EXPECT_NE(m.find(expected), std::string::npos) << what << ": " << m;
    return FuzzOutcome::error;
  } catch (const std::exception& e) {
    ADD_FAILURE() << what << ": " << typeid(e).name() << ": " << e.what() << "; expected efg::Error";
    return FuzzOutcome::other;
  }
}

TEST_F(Hdf5Test, NodeDataRoundTripsExactly) {
  // Doubles are stored as IEEE binary64: the values read back are bit-identical.
  const NodeData data = sample_data(37, 11);
  const fs::path path = file("cloud.h5");
  efg::io::write_node_data(path, data);
  ASSERT_TRUE(fs::exists(path));
  ASSERT_TRUE(fs::exists(file("cloud.xmf")));
  const NodeData back = efg::io::read_node_data(path);
  EXPECT_EQ(back.nodes, data.nodes);
  EXPECT_EQ(back.supports, data.supports);
  EXPECT_EQ(back.points, data.points);
  ASSERT_EQ(back.fields.size(), 2u);
  EXPECT_EQ(back.fields.at("displacement"), data.fields.at("displacement"));
  EXPECT_EQ(back.fields.at("von_mises"), data.fields.at("von_mises"));
  ASSERT_EQ(back.point_fields.size(), 1u);
  EXPECT_EQ(back.point_fields.at("stress"), data.point_fields.at("stress"));
}

TEST_F(Hdf5Test, ThreeDimensionalNodesWithRectangularSupportsAndNothingElse) {
  NodeData data;
  data.nodes = random_matrix(3, 5, 9);
  data.supports = Eigen::MatrixXd::Constant(3, 5, 0.25);
  efg::io::write_node_data(file("box.h5"), data);
  const NodeData back = efg::io::read_node_data(file("box.h5"));
  EXPECT_EQ(back.nodes, data.nodes);
  EXPECT_EQ(back.supports, data.supports);
  EXPECT_TRUE(back.fields.empty());
  EXPECT_EQ(back.points.size(), 0);
  const std::string xml = slurp(file("box.xmf"));
  EXPECT_NE(xml.find("GeometryType=\"XYZ\""), std::string::npos);
  EXPECT_EQ(xml.find("Name=\"points\""), std::string::npos);  // no point grid without points
}

TEST_F(Hdf5Test, XdmfIsWellFormedAndReferencesTheDatasets) {
  NodeData data = sample_data(37, 11);
  data.fields["a<b&c"] = random_matrix(1, 37, 7);  // a name that must be escaped in XML
  data.fields["five"] = random_matrix(5, 37, 8);    // no XDMF shape of its own: Matrix
  efg::io::write_node_data(file("cloud.h5"), data);
  const std::string xml = slurp(file("cloud.xmf")), points_xml = slurp(file("cloud_points.xmf"));
  std::string why;
  EXPECT_TRUE(well_formed_xml(xml, why)) << why << "\n" << xml;
  EXPECT_TRUE(well_formed_xml(points_xml, why)) << why << "\n" << points_xml;
  // The checker itself rejects broken XML.
  EXPECT_FALSE(well_formed_xml("<?xml version=\"1.0\"?>\n<a><b></a></b>", why));
  EXPECT_FALSE(well_formed_xml("<?xml version=\"1.0\"?>\n<a x=1/>", why));
  EXPECT_FALSE(well_formed_xml("<?xml version=\"1.0\"?>\n<a>x & y</a>", why));

  const auto has = [&](const std::string& s) { return xml.find(s) != std::string::npos; };
  const auto points_has = [&](const std::string& s) { return points_xml.find(s) != std::string::npos; };
  EXPECT_TRUE(has("<Xdmf Version=\"3.0\">"));
  // One grid per file (meshio reads exactly one), with explicit integer connectivity.
  EXPECT_TRUE(has("<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"37\" NodesPerElement=\"1\">"));
  EXPECT_TRUE(points_has("<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"11\" NodesPerElement=\"1\">"));
  EXPECT_FALSE(has("Name=\"points\""));
  EXPECT_TRUE(has("Dimensions=\"37\" NumberType=\"Int\" Precision=\"8\" Format=\"HDF\">cloud.h5:/topology/nodes<"));
  EXPECT_TRUE(points_has("Dimensions=\"11\" NumberType=\"Int\" Precision=\"8\" Format=\"HDF\">cloud.h5:/topology/points<"));
  EXPECT_TRUE(has("<Geometry GeometryType=\"XY\">"));
  const std::string item = "NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">cloud.h5:";
  EXPECT_TRUE(has("Dimensions=\"37 2\" " + item + "/nodes<"));
  EXPECT_TRUE(has("Dimensions=\"37\" " + item + "/supports<"));
  EXPECT_TRUE(has("Dimensions=\"37 2\" " + item + "/fields/displacement<"));
  EXPECT_TRUE(has("Dimensions=\"37\" " + item + "/fields/von_mises<"));
  EXPECT_TRUE(has("Dimensions=\"37\" " + item + "/fields/a&lt;b&amp;c<"));
  EXPECT_TRUE(has("Dimensions=\"37 5\" " + item + "/fields/five<"));
  EXPECT_TRUE(points_has("Dimensions=\"11 2\" " + item + "/points<"));
  EXPECT_TRUE(points_has("Dimensions=\"11 3\" " + item + "/point_fields/stress<"));
  EXPECT_TRUE(has("<Attribute Name=\"displacement\" AttributeType=\"Vector\" Center=\"Node\">"));
  EXPECT_TRUE(points_has("<Attribute Name=\"stress\" AttributeType=\"Vector\" Center=\"Node\">"));
  EXPECT_TRUE(has("<Attribute Name=\"five\" AttributeType=\"Matrix\" Center=\"Node\">"));
  EXPECT_TRUE(has("<Attribute Name=\"von_mises\" AttributeType=\"Scalar\" Center=\"Node\">"));
  EXPECT_TRUE(has("<Attribute Name=\"a&lt;b&amp;c\" AttributeType=\"Scalar\" Center=\"Node\">"));
  // Every dataset the XDMF names exists in the HDF5 file with the stated size.
  const Hdf5File h5 = Hdf5File::open(file("cloud.h5"));
  for (const auto& [dataset, rows, cols] : std::vector<std::tuple<std::string, long, long>>{
           {"/nodes", 37, 2}, {"/supports", 37, 1}, {"/fields/displacement", 37, 2}, {"/fields/a<b&c", 37, 1},
           {"/points", 11, 2}, {"/point_fields/stress", 11, 3}, {"/topology/nodes", 37, 1}, {"/topology/points", 11, 1}}) {
    const Eigen::MatrixXd values = h5.read(dataset);
    EXPECT_EQ(values.cols(), rows) << dataset;
    EXPECT_EQ(values.rows(), cols) << dataset;
  }
}

// A string attribute read with the HDF5 C API (efg writes attributes; reading them is h5py's job).
std::string string_attribute(const fs::path& path, const std::string& object, const std::string& name) {
  const hid_t f = H5Fopen(path.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return "<no file>";
  std::string value = "<missing>";
  if (H5Aexists_by_name(f, object.c_str(), name.c_str(), H5P_DEFAULT) > 0) {
    const hid_t a = H5Aopen_by_name(f, object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
    const hid_t t = H5Aget_type(a);
    std::string buffer(H5Tget_size(t), '\0');
    H5Aread(a, t, buffer.data());
    value = buffer.substr(0, buffer.find('\0'));
    H5Tclose(t);
    H5Aclose(a);
  }
  H5Fclose(f);
  return value;
}

TEST_F(Hdf5Test, AttributesNameTheVersionTheRunAndTheUnits) {
  NodeData data = sample_data(6, 2);
  data.attributes["problem"] = "cantilever, L = 48";
  data.units["nodes"] = "mm";
  data.units["displacement"] = "mm";
  efg::io::write_node_data(file("attributes.h5"), data);
  EXPECT_EQ(string_attribute(file("attributes.h5"), "/", "efg_version"), EFG_VERSION_STRING);
  EXPECT_EQ(string_attribute(file("attributes.h5"), "/", "problem"), "cantilever, L = 48");
  EXPECT_EQ(string_attribute(file("attributes.h5"), "/nodes", "units"), "mm");
  EXPECT_EQ(string_attribute(file("attributes.h5"), "/fields/displacement", "units"), "mm");
  EXPECT_EQ(string_attribute(file("attributes.h5"), "/fields/von_mises", "units"), "<missing>");
  EXPECT_EQ(efg::io::read_node_data(file("attributes.h5")).nodes, data.nodes);  // attributes do not disturb reading
  Hdf5File h5 = Hdf5File::create(file("attr_bad.h5"));
  EXPECT_NE(message_of([&] { h5.set_attribute("/nothing", "units", "mm"); }).find("no object '/nothing'"),
            std::string::npos);
  EXPECT_NE(message_of([&] { h5.set_attribute("/", "a/b", "x"); }).find("attribute name 'a/b'"), std::string::npos);
  EXPECT_NE(message_of([&] { h5.set_attribute("/", "x", std::nan("")); }).find("expected a finite value"),
            std::string::npos);
}

TEST_F(Hdf5Test, ComponentsOfATensorBecomeNamedScalars) {
  std::map<std::string, Eigen::MatrixXd> fields;
  const Eigen::MatrixXd stress = random_matrix(3, 5, 3);
  efg::io::add_components(fields, stress, {"sigma_xx", "sigma_yy", "sigma_xy"});
  ASSERT_EQ(fields.size(), 3u);
  EXPECT_EQ(fields.at("sigma_yy"), stress.row(1));
  EXPECT_NE(message_of([&] { efg::io::add_components(fields, stress, {"a", "b"}); }).find("2 names for 3 components"),
            std::string::npos);
}

// Raster samples (3 rows x 4 columns) are written as 6 quadrilaterals between neighbours, so
// readers show a surface; the shape reads back; a shape that does not fit the points is refused.
TEST_F(Hdf5Test, RasterSamplesAreAQuadrilateralSurface) {
  NodeData data = sample_data(9, 12);
  data.raster_rows = 3;
  data.raster_columns = 4;
  efg::io::write_node_data(file("raster.h5"), data);
  const std::string xml = slurp(file("raster_points.xmf"));
  std::string why;
  EXPECT_TRUE(well_formed_xml(xml, why)) << why << "\n" << xml;
  EXPECT_NE(xml.find("<Topology TopologyType=\"Quadrilateral\" NumberOfElements=\"6\" NodesPerElement=\"4\">"),
            std::string::npos)
      << xml;
  EXPECT_NE(xml.find("Dimensions=\"6 4\" NumberType=\"Int\" Precision=\"8\" Format=\"HDF\">raster.h5:/topology/points<"),
            std::string::npos)
      << xml;
  const Hdf5File f = Hdf5File::open(file("raster.h5"));
  const Eigen::MatrixXd quads = f.read("/topology/points");  // 4 x 6 in memory: a column per cell
  ASSERT_EQ(quads.rows(), 4);
  ASSERT_EQ(quads.cols(), 6);
  EXPECT_EQ(quads.col(0), Eigen::Vector4d(0, 1, 5, 4));   // (r, c) = (0, 0): 0, 1, then row 1: 5, 4
  EXPECT_EQ(quads.col(5), Eigen::Vector4d(6, 7, 11, 10));  // the last cell, (1, 2)
  const NodeData back = efg::io::read_node_data(file("raster.h5"));
  EXPECT_EQ(back.raster_rows, 3);
  EXPECT_EQ(back.raster_columns, 4);
  EXPECT_EQ(back.points, data.points);

  data.raster_columns = 5;  // 15 samples for 12 points
  EXPECT_NE(message_of([&] { efg::io::write_node_data(file("bad.h5"), data); })
                .find("a raster of 3 x 5 samples for 12 points"),
            std::string::npos);
  data.raster_rows = 12;
  data.raster_columns = 1;  // a line of samples has no cells
  EXPECT_NE(message_of([&] { efg::io::write_node_data(file("bad.h5"), data); }).find("rows, columns >= 2"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(file("bad.h5")));
}

TEST_F(Hdf5Test, TimeSeriesIsATemporalCollection) {
  efg::io::TimeSeries series;
  series.name = "lv";
  series.units["points"] = "px";
  for (int k = 0; k < 3; ++k) {
    series.times.push_back(0.5 * k);
    series.points.push_back(random_matrix(2, 7, 10 + k));
    series.fields.push_back({{"displacement", random_matrix(2, 7, 20 + k)}, {"e_rr", random_matrix(1, 7, 30 + k)}});
  }
  efg::io::write_time_series(file("series.h5"), series);
  const std::string xml = slurp(file("series.xmf"));
  std::string why;
  EXPECT_TRUE(well_formed_xml(xml, why)) << why << "\n" << xml;
  const auto count = [&](const std::string& s) {
    std::size_t n = 0;
    for (std::size_t at = xml.find(s); at != std::string::npos; at = xml.find(s, at + 1)) ++n;
    return n;
  };
  EXPECT_EQ(count("<Grid Name=\"lv\" GridType=\"Collection\" CollectionType=\"Temporal\">"), 1u);
  EXPECT_EQ(count("GridType=\"Uniform\""), 3u);
  EXPECT_EQ(count("<Time Value=\"0.5\"/>"), 1u);
  EXPECT_EQ(count("series.h5:/steps/2/points<"), 1u);  // each frame has its own (moved) points
  EXPECT_EQ(count("series.h5:/steps/1/fields/e_rr<"), 1u);
  EXPECT_EQ(count("series.h5:/topology/points<"), 3u);
  const Hdf5File h5 = Hdf5File::open(file("series.h5"));
  EXPECT_EQ(h5.read("/times"), Eigen::MatrixXd(Eigen::RowVector3d(0, 0.5, 1)));
  EXPECT_EQ(h5.read("/steps/1/points"), series.points[1]);
  EXPECT_EQ(h5.read("/steps/2/fields/displacement"), series.fields[2].at("displacement"));
  EXPECT_EQ(string_attribute(file("series.h5"), "/steps/0/points", "units"), "px");

  // Fixed points: one set serves every frame.
  efg::io::TimeSeries fixed = series;
  fixed.points.resize(1);
  efg::io::write_time_series(file("fixed.h5"), fixed);
  EXPECT_EQ(slurp(file("fixed.xmf")).find("/steps/1/points"), std::string::npos);

  auto error = [&](efg::io::TimeSeries s) { return message_of([&] { efg::io::write_time_series(file("bad.h5"), s); }); };
  efg::io::TimeSeries bad = series;
  bad.times[2] = 0.25;
  EXPECT_NE(error(bad).find("time 0.25 after 0.5; expected increasing times"), std::string::npos) << error(bad);
  bad = series;
  bad.points[1] = random_matrix(2, 6, 1);
  EXPECT_NE(error(bad).find("frame 1 has 6 points of dimension 2; expected 7"), std::string::npos) << error(bad);
  bad = series;
  bad.points.push_back(bad.points[0]);
  EXPECT_NE(error(bad).find("4 point sets for 3 frames"), std::string::npos);
  bad = series;
  bad.fields[0]["e_rr"] = random_matrix(1, 5, 1);
  EXPECT_NE(error(bad).find("frame 0, field 'e_rr' has 5 entries; expected 7"), std::string::npos);
  EXPECT_NE(error(efg::io::TimeSeries{}).find("no frames"), std::string::npos);
  EXPECT_NE(message_of([&] { efg::io::write_time_series(file("x.xmf"), series); }).find("is also the name of its XDMF"),
            std::string::npos);
}

TEST_F(Hdf5Test, LowLevelFileApi) {
  {
    Hdf5File h5 = Hdf5File::create(file("raw.h5"));
    h5.write("/a/b/c", random_matrix(4, 3, 1));
    h5.write("/a/d", random_matrix(1, 2, 2));
    EXPECT_TRUE(h5.contains("/a/b/c"));
    EXPECT_TRUE(h5.contains("/a/b"));
    EXPECT_FALSE(h5.contains("/a/x/c"));
    const std::string m = message_of([&] { h5.write("/a/d", random_matrix(1, 2, 2)); });
    EXPECT_NE(m.find("already has '/a/d'"), std::string::npos) << m;
    EXPECT_NE(message_of([&] { h5.write("relative", random_matrix(1, 2, 2)); }).find("absolute path"),
              std::string::npos);
    h5.close();
    EXPECT_NE(message_of([&] { h5.read("/a/d"); }).find("is closed"), std::string::npos);
  }
  Hdf5File h5 = Hdf5File::open(file("raw.h5"));
  EXPECT_EQ(h5.read("/a/b/c"), random_matrix(4, 3, 1));
  EXPECT_EQ(h5.members("/a"), (std::vector<std::string>{"b", "d"}));
  EXPECT_TRUE(h5.members("/nothing").empty());
  std::string m = message_of([&] { h5.write("/e", random_matrix(1, 2, 2)); });
  EXPECT_NE(m.find("read-only"), std::string::npos) << m;
  m = message_of([&] { h5.read("/a/b"); });
  EXPECT_NE(m.find("'/a/b' is not a readable dataset"), std::string::npos) << m;
}

TEST_F(Hdf5Test, MissingForeignAndEmptyFilesAreRejected) {
  std::string m = message_of([&] { efg::io::read_node_data(file("absent.h5")); });
  EXPECT_NE(m.find("absent.h5' does not exist"), std::string::npos) << m;
  std::ofstream(file("text.h5")) << "this is not an HDF5 file, just text of some length to look like data\n";
  m = message_of([&] { efg::io::read_node_data(file("text.h5")); });
  EXPECT_NE(m.find("text.h5' is not an HDF5 file"), std::string::npos) << m;
  std::ofstream(file("empty.h5")).close();
  m = message_of([&] { efg::io::read_node_data(file("empty.h5")); });
  EXPECT_NE(m.find("empty.h5' is not an HDF5 file"), std::string::npos) << m;
  EXPECT_NE(m.find("empty"), std::string::npos) << m;
}

TEST_F(Hdf5Test, TruncatedFileIsRejected) {
  NodeData data;
  data.nodes = random_matrix(2, 20000, 3);  // 320 kB of coordinates
  const fs::path path = file("big.h5");
  efg::io::write_node_data(path, data);
  const auto size = fs::file_size(path);
  fs::resize_file(path, size * 6 / 10);
  const std::string m = message_of([&] { efg::io::read_node_data(path); });
  EXPECT_NE(m.find("big.h5"), std::string::npos) << m;
  EXPECT_NE(m.find("truncated"), std::string::npos) << m;
}

TEST_F(Hdf5Test, CorruptDataIsDetectedByTheChecksum) {
  // A field of one repeated value: find its bytes in the file and flip one; Fletcher-32
  // makes the read fail instead of returning a wrong number.
  NodeData data;
  data.nodes = random_matrix(2, 500, 3);
  data.fields["marker"] = Eigen::MatrixXd::Constant(1, 500, 0.1234567);
  const fs::path path = file("marked.h5");
  efg::io::write_node_data(path, data);
  std::string bytes = slurp(path);
  const double marker = 0.1234567;
  const std::string pattern(reinterpret_cast<const char*>(&marker), sizeof marker);
  const std::size_t at = bytes.find(pattern + pattern + pattern);
  ASSERT_NE(at, std::string::npos);
  bytes[at + 8 * 100 + 3] ^= 0x10;
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
  const std::string m = message_of([&] { efg::io::read_node_data(path); });
  EXPECT_NE(m.find("marked.h5"), std::string::npos) << m;
  EXPECT_NE(m.find("'/fields/marker'"), std::string::npos) << m;
  EXPECT_NE(m.find("checksum"), std::string::npos) << m;
}

TEST_F(Hdf5Test, MissingDatasetIsNamed) {
  {
    Hdf5File h5 = Hdf5File::create(file("nonodes.h5"));
    h5.write("/supports", Eigen::MatrixXd::Ones(1, 4));
    h5.close();
  }
  const std::string m = message_of([&] { efg::io::read_node_data(file("nonodes.h5")); });
  EXPECT_NE(m.find("nonodes.h5' has no dataset '/nodes'"), std::string::npos) << m;
}

TEST_F(Hdf5Test, MismatchedSizesAreRejectedOnReadAndWrite) {
  {
    Hdf5File h5 = Hdf5File::create(file("mismatch.h5"));
    h5.write("/nodes", random_matrix(2, 10, 1));
    h5.write("/fields/u", random_matrix(2, 9, 2));
    h5.close();
  }
  std::string m = message_of([&] { efg::io::read_node_data(file("mismatch.h5")); });
  EXPECT_NE(m.find("mismatch.h5"), std::string::npos) << m;
  EXPECT_NE(m.find("'/fields/u' has 9 entries; expected 10"), std::string::npos) << m;

  NodeData data = sample_data(8, 3);
  data.supports = Eigen::MatrixXd::Ones(1, 7);
  m = message_of([&] { efg::io::write_node_data(file("w.h5"), data); });
  EXPECT_NE(m.find("'/supports' has 7 entries; expected 8"), std::string::npos) << m;
  EXPECT_FALSE(fs::exists(file("w.h5")));  // checked before anything is written

  data = sample_data(8, 3);
  data.point_fields["stress"] = random_matrix(3, 4, 1);
  m = message_of([&] { efg::io::write_node_data(file("w.h5"), data); });
  EXPECT_NE(m.find("'/point_fields/stress' has 4 entries; expected 3"), std::string::npos) << m;

  data = sample_data(8, 3);
  data.points = random_matrix(3, 3, 1);  // 3D points with 2D nodes
  m = message_of([&] { efg::io::write_node_data(file("w.h5"), data); });
  EXPECT_NE(m.find("'/points' has dimension 3; expected 2"), std::string::npos) << m;

  data = sample_data(8, 3);
  data.fields["bad/name"] = random_matrix(1, 8, 1);
  m = message_of([&] { efg::io::write_node_data(file("w.h5"), data); });
  EXPECT_NE(m.find("field name 'bad/name'"), std::string::npos) << m;

  data = sample_data(8, 3);
  data.supports(0, 2) = -1;
  m = message_of([&] { efg::io::write_node_data(file("w.h5"), data); });
  EXPECT_NE(m.find("finite and positive"), std::string::npos) << m;
}

// "x.xmf" used to be written as HDF5 and then overwritten by its own XDMF text: the write
// returned normally and the data were gone. Refused before anything is written.
TEST_F(Hdf5Test, NameOfTheXdmfFileIsRefusedForTheData) {
  const std::string m = message_of([&] { efg::io::write_node_data(file("x.xmf"), sample_data(4, 2)); });
  EXPECT_NE(m.find("x.xmf' is also the name of its XDMF description"), std::string::npos) << m;
  EXPECT_NE(m.find("such as '" + file("x.h5").string() + "'"), std::string::npos) << m;
  EXPECT_FALSE(fs::exists(file("x.xmf")));
  efg::io::write_node_data(file("x.xmf.h5"), sample_data(4, 2));  // a different name is fine
  EXPECT_TRUE(fs::exists(file("x.xmf.xmf")));
  EXPECT_EQ(efg::io::read_node_data(file("x.xmf.h5")).nodes, sample_data(4, 2).nodes);
}

// The writer refuses non-finite field values; a file holding one (written by another program)
// used to be read without complaint.
TEST_F(Hdf5Test, NonFiniteStoredFieldIsRejectedOnRead) {
  {
    Hdf5File h5 = Hdf5File::create(file("nan.h5"));
    h5.write("/nodes", random_matrix(2, 3, 1));
    h5.close();
  }
  const hid_t create = H5Pcreate(H5P_DATASET_CREATE);
  ASSERT_TRUE(add_raw_dataset(file("nan.h5"), "/fields/t", {1.0, std::nan(""), 2.0}, create));
  H5Pclose(create);
  const std::string m = message_of([&] { efg::io::read_node_data(file("nan.h5")); });
  EXPECT_NE(m.find("nan.h5', dataset '/fields/t': values must be finite"), std::string::npos) << m;
  NodeData data = sample_data(4, 2);
  data.point_fields["stress"](1, 1) = std::numeric_limits<double>::infinity();
  EXPECT_NE(message_of([&] { efg::io::write_node_data(file("inf.h5"), data); })
                .find("dataset '/point_fields/stress': values must be finite"),
            std::string::npos);
}

// A dataset written through a filter the reading library lacks (here a pass-through filter
// registered under LZF's id 32000 for the write, then unregistered) was reported as a checksum
// mismatch; the message now names the filter.
TEST_F(Hdf5Test, UnavailableFilterIsNamed) {
  constexpr H5Z_filter_t kLzf = 32000;
  const H5Z_class2_t pass_through{H5Z_CLASS_T_VERS, kLzf, 1, 1, "test pass-through", nullptr, nullptr,
                                  [](unsigned, std::size_t, const unsigned[], std::size_t bytes, std::size_t*,
                                     void**) -> std::size_t { return bytes; }};
  ASSERT_GE(H5Zregister(&pass_through), 0);
  {
    Hdf5File h5 = Hdf5File::create(file("lzf.h5"));
    h5.write("/nodes", random_matrix(2, 3, 1));
    h5.close();
  }
  const hid_t create = H5Pcreate(H5P_DATASET_CREATE);
  const hsize_t chunk[1] = {3};
  ASSERT_GE(H5Pset_chunk(create, 1, chunk), 0);
  ASSERT_GE(H5Pset_filter(create, kLzf, H5Z_FLAG_MANDATORY, 0, nullptr), 0);
  ASSERT_TRUE(add_raw_dataset(file("lzf.h5"), "/supports", {1.0, 2.0, 3.0}, create));
  H5Pclose(create);
  ASSERT_GE(H5Zunregister(kLzf), 0);
  const std::string m = message_of([&] { efg::io::read_node_data(file("lzf.h5")); });
  EXPECT_NE(m.find("dataset '/supports' is stored with HDF5 filter 32000 (test pass-through), which this HDF5 "
                   "library cannot decode"),
            std::string::npos)
      << m;
}

TEST_F(Hdf5Test, UnwritableLocationIsNamed) {
  const std::string m = message_of([&] { efg::io::write_node_data(file("no/such/dir/x.h5"), sample_data(4, 2)); });
  EXPECT_NE(m.find("cannot create"), std::string::npos) << m;
  EXPECT_NE(m.find("x.h5"), std::string::npos) << m;
}

// A reviewer's mutants of a node file made libhdf5 read past its buffers or segfault (a
// corrupted datatype size or chunk shape) and a declared extent beyond the file made the reader
// throw std::bad_alloc. Every mutant (1 to 4 bytes overwritten, fixed seed) must now read back
// consistently or raise efg::Error. Mutants get distinct names, so a file libhdf5 failed to
// release cannot be mistaken for the next one.
TEST_F(Hdf5Test, MutatedFilesReadBackOrRaiseErrors) {
  const fs::path original = file("original.h5");
  efg::io::write_node_data(original, sample_data(8, 3));
  const std::string bytes = slurp(original);
  constexpr int kMutants = 600;  // 5 of them crashed the reader before its checks
  std::mt19937 rng(20261219);  // rng() % n, unlike std::uniform_int_distribution, is the same everywhere
  int read = 0, errors = 0;
  for (int i = 0; i < kMutants; ++i) {
    std::string mutant = bytes;
    std::string what = "mutant " + std::to_string(i) + " (byte=value:";
    for (unsigned k = 0, changed = 1 + rng() % 4; k < changed; ++k) {
      const std::size_t at = rng() % mutant.size();
      const unsigned value = rng() % 256;
      mutant[at] = static_cast<char>(value);
      what += " " + std::to_string(at) + "=" + std::to_string(value);
    }
    what += ")";
    const fs::path path = file("mutant" + std::to_string(i) + ".h5");
    std::ofstream(path, std::ios::binary) << mutant;
    const FuzzOutcome outcome = read_damaged(path, what);
    read += outcome == FuzzOutcome::read;
    errors += outcome == FuzzOutcome::error;
    fs::remove(path);
  }
  std::cout << "[ fuzz     ] " << kMutants << " mutants of a " << bytes.size() << "-byte file: " << read
            << " read back, " << errors << " efg::Error\n";
  EXPECT_GT(errors, kMutants / 20);  // the mutations reach the metadata, not only padding
  EXPECT_GT(read, 0);
}

// The mutants saved in tests/io/fuzz/ (see README.md there), each with what its message names.
TEST_F(Hdf5Test, RecordedFuzzCrashesRaiseErrors) {
  const fs::path dir = fs::path(__FILE__).parent_path() / "fuzz";
  const std::map<std::string, std::string> expected{
      {"datatype_size_heap_overflow.h5", "'/supports': its float datatype declares elements of 38152 bytes"},
      {"extent_out_of_memory.h5", "dataset '/nodes' declares 8 x 1174405122 elements of 8 bytes but stores 132 bytes"},
      {"chunk_shape_segv.h5", "dataset '/points' has chunks of rank 2, 5 x 56066 elements of 8 bytes"},
      {"chunk_shape_heap_overflow.h5", "dataset '/nodes' has chunks of rank 2, 20 x 4 elements of 8 bytes"},
      {"extent_2p38_bad_alloc.h5", "(1400 bytes), dataset '/nodes' declares 274877906944 x 2 elements"},
      {"object_header_size_leak.h5", "'/supports': the object header at byte 6064 declares 5374208 bytes"},
      {"fill_value_libhdf5_leak.h5", "'/points' is not a readable dataset"},  // HDF5: fill size exceeds buffer
      {"group_heap_size_alloc.h5", "'/fields': its name heap at byte 9016 declares 22236523160141912 bytes"},
      {"root_continuation_size_alloc.h5", "the root group: a continuation of its object header at byte 800 declares"},
      {"root_heap_in_continuation_alloc.h5", "the root group: its name heap at byte 680 declares 45317471250415792 bytes"},
      {"filter_id_nbit_segv.h5", "dataset '/nodes' is stored with HDF5 filter 5 (fletcher32) and 0 parameters"}};
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec))
    if (entry.path().extension() == ".h5") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  ASSERT_GE(files.size(), expected.size()) << dir;
  for (const fs::path& path : files) {
    const auto known = expected.find(path.filename().string());
    EXPECT_NE(read_damaged(path, path.string(), known == expected.end() ? "" : known->second), FuzzOutcome::other);
  }
}

// The checks refuse corrupt datatypes, not the other standard ones a file may hold.
TEST_F(Hdf5Test, IntegerAndSinglePrecisionDatasetsRead) {
  const fs::path path = file("types.h5");
  const hid_t f = H5Fcreate(path.string().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  const hsize_t dims[2] = {3, 2};
  const hid_t space = H5Screate_simple(2, dims, nullptr);
  const float nodes[6] = {0, 0, 1, 0, 0, 1};
  const hid_t set = H5Dcreate2(f, "/nodes", H5T_IEEE_F32BE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  EXPECT_GE(H5Dwrite(set, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, nodes), 0);
  H5Dclose(set);
  H5Sclose(space);
  const hsize_t count[1] = {3};
  const hid_t line = H5Screate_simple(1, count, nullptr);
  const std::int16_t labels[3] = {-7, 0, 300};
  const hid_t links = H5Pcreate(H5P_LINK_CREATE);
  H5Pset_create_intermediate_group(links, 1);
  const hid_t ints = H5Dcreate2(f, "/fields/label", H5T_STD_I16BE, line, links, H5P_DEFAULT, H5P_DEFAULT);
  const herr_t written = H5Dwrite(ints, H5T_NATIVE_INT16, H5S_ALL, H5S_ALL, H5P_DEFAULT, labels);
  H5Dclose(ints);
  H5Pclose(links);
  H5Sclose(line);
  H5Fclose(f);
  ASSERT_GE(written, 0);
  const NodeData back = efg::io::read_node_data(path);
  EXPECT_EQ(back.nodes, (Eigen::MatrixXd(2, 3) << 0, 1, 0, 0, 0, 1).finished());
  EXPECT_EQ(back.fields.at("label"), (Eigen::MatrixXd(1, 3) << -7, 0, 300).finished());
}

// A 1.4 kB file declaring 2^38 x 2 doubles (chunked, never written) made the reader throw
// std::bad_alloc; the declared size is now compared with the file's.
TEST_F(Hdf5Test, DeclaredSizeBeyondTheFileIsRefused) {
  const fs::path path = file("huge.h5");
  const hid_t f = H5Fcreate(path.string().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  const hsize_t dims[2] = {hsize_t(1) << 38, 2}, chunk[2] = {1024, 2};
  const hid_t space = H5Screate_simple(2, dims, nullptr), create = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(create, 2, chunk);
  H5Pset_fletcher32(create);
  const hid_t set = H5Dcreate2(f, "/nodes", H5T_IEEE_F64LE, space, H5P_DEFAULT, create, H5P_DEFAULT);
  H5Dclose(set);
  H5Pclose(create);
  H5Sclose(space);
  H5Fclose(f);
  ASSERT_GE(set, 0);
  const std::string m = message_of([&] { efg::io::read_node_data(path); });
  EXPECT_NE(m.find("huge.h5' (" + std::to_string(fs::file_size(path)) + " bytes), dataset '/nodes' declares " +
                   "274877906944 x 2 elements of 8 bytes but stores 0 bytes; expected stored data covering"),
            std::string::npos)
      << m;
}

// A root group header declaring more bytes than the file has made H5Fopen fail, leak it and
// leave the file unclosable; the size is read from the superblock's root entry first.
TEST_F(Hdf5Test, CorruptRootGroupHeaderIsRefused) {
  const fs::path path = file("root.h5");
  efg::io::write_node_data(path, sample_data(4, 2));
  std::string bytes = slurp(path);
  // Superblock version 0 with 8-byte addresses: the root's object header address is at 64.
  ASSERT_EQ(bytes.substr(0, 8), "\x89HDF\r\n\x1a\n");
  ASSERT_EQ(bytes[8], 0);
  std::size_t root = 0;
  for (int k = 7; k >= 0; --k) root = root * 256 + static_cast<unsigned char>(bytes[64 + k]);
  ASSERT_LT(root + 16, bytes.size());
  bytes[root + 10] = 0x52;  // header size (4 bytes at 8) + 5.4 MB
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
  const std::string m = message_of([&] { efg::io::read_node_data(path); });
  EXPECT_NE(m.find("root.h5' (" + std::to_string(bytes.size()) + " bytes), the root group: the object header at byte " +
                   std::to_string(root) + " declares"),
            std::string::npos)
      << m;
}

}  // namespace
