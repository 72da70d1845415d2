#pragma once
/// @file
/// HDF5 storage of node clouds and their fields (the efg::hdf5 component; HDF5 C API).
///
/// Layout of a node file (entities are rows, components columns, as h5dump shows them):
/// ~~~
///   /nodes                 n x dim     node positions (dim 2 or 3)
///   /supports              n  or n x dim   support radii, or rectangular half-widths (optional)
///   /fields/<name>         n  or n x c     nodal fields, e.g. displacement (optional)
///   /points                m x dim     sample points, e.g. Gauss points (optional)
///   /point_fields/<name>   m  or m x c     fields at the sample points (optional)
///   /topology/nodes, /topology/points   n, m   Polyvertex connectivity 0.. (64-bit integers)
///   /point_raster          2           rows, columns when the points are a raster; then
///                                      /topology/points is (rows-1)(columns-1) x 4 quadrilaterals
/// ~~~
/// Attributes: the file carries efg_version, created_by and NodeData::attributes (the run's
/// parameters, say); datasets carry "units" where NodeData::units names them.
/// write_node_data(path, data) writes it and, beside it, one XDMF file per grid (one grid per
/// file is what meshio reads): `<name>.xmf` for the nodes, `<name>_points.xmf` for the points.
/// write_time_series(path, series) writes frames of one point set (moving, with fields per
/// frame) and a temporal XDMF collection, which ParaView plays as an animation:
/// ~~~
///   /times  steps;  /topology/points  n;  /steps/<k>/points  n x dim;  /steps/<k>/fields/<name>
/// ~~~
/// In memory every array is Eigen column-per-entity (components x count), like
/// NodeCloud::Points, which is exactly HDF5's row-major count x components layout.
///
/// Datasets are chunked with the Fletcher-32 checksum filter, so a flipped byte in the data is
/// detected on reading. A missing file, a file that is not HDF5 or is truncated or corrupt, a
/// missing dataset, a non-numeric dataset, and sizes that do not agree all raise efg::Error naming
/// the file and the dataset. Before reading, the declared datatype, extent, chunk shape, stored
/// size and object header sizes are checked against the file's size on disk: libhdf5 trusts
/// them and, when they are corrupt, reads past its buffers or the values cannot be allocated.
/// HDF5's own error printing is suspended while efg calls it (and restored afterwards), so
/// errors reach the caller only as efg::Error.
///
/// This and efg/io/xdmf.hpp are the only efg headers that include hdf5.h.

#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "efg/config.hpp"
#include "efg/error.hpp"
#include "efg/io/xdmf.hpp"

namespace efg::io {

namespace detail {

/// Suspends HDF5's automatic error printing for a scope and restores the previous handler.
class QuietHdf5 {
public:
  QuietHdf5() {
    H5Eget_auto2(H5E_DEFAULT, &function_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietHdf5() { H5Eset_auto2(H5E_DEFAULT, function_, data_); }
  QuietHdf5(const QuietHdf5&) = delete;
  QuietHdf5& operator=(const QuietHdf5&) = delete;

private:
  H5E_auto2_t function_ = nullptr;
  void* data_ = nullptr;
};

/// The innermost message on HDF5's error stack (why the last call failed), or "".
inline std::string hdf5_reason() {
  std::string reason;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_DOWNWARD,
      [](unsigned, const H5E_error2_t* e, void* out) -> herr_t {
        auto& text = *static_cast<std::string*>(out);
        if (e->desc && *e->desc) text = e->desc;  // the last one walked is the innermost
        return 0;
      },
      &reason);
  H5Eclear2(H5E_DEFAULT);
  return reason.empty() ? std::string() : " (HDF5: " + reason + ")";
}

/// An owned HDF5 identifier closed with its matching H5?close.
class Handle {
public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer close) : id_(id), close_(close) {}
  Handle(Handle&& other) noexcept : id_(std::exchange(other.id_, -1)), close_(other.close_) {}
  Handle& operator=(Handle&& other) noexcept {
    if (this != &other) {
      reset();
      id_ = std::exchange(other.id_, -1);
      close_ = other.close_;
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() { reset(); }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void reset() {
    if (id_ >= 0 && close_) close_(id_);
    id_ = -1;
  }

private:
  hid_t id_ = -1;
  Closer close_ = nullptr;
};

inline bool valid_name(const std::string& name) {
  if (name.empty() || name == "." || name == "..") return false;
  return std::none_of(name.begin(), name.end(), [](char c) { return c == '/' || static_cast<unsigned char>(c) < 32; });
}

}  // namespace detail

/// An HDF5 file of double datasets. Read-only when opened, truncated when created.
class Hdf5File {
public:
  /// Creates (or truncates) `path` for writing.
  /// @param path the file; its folder must exist.
  /// @return the open, writable file.
  /// @throws efg::Error when the file cannot be created, with HDF5's reason.
  static Hdf5File create(const std::filesystem::path& path) {
    detail::QuietHdf5 quiet;
    Hdf5File file(path);
    file.file_ = detail::Handle(H5Fcreate(path.string().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
    EFG_REQUIRE(file.file_.valid(), "hdf5: cannot create '", path.string(), "'", detail::hdf5_reason());
    file.writable_ = true;
    return file;
  }

  /// Opens an existing file read-only. Sizes declared in the file are checked against its bytes
  /// on disk, so a truncated or corrupt file is an efg::Error here or at read(), never a crash.
  /// @param path an existing HDF5 file.
  /// @return the open, read-only file.
  /// @throws efg::Error for a missing, empty, non-HDF5, truncated or corrupt file.
  static Hdf5File open(const std::filesystem::path& path) {
    detail::QuietHdf5 quiet;
    std::error_code ec;
    EFG_REQUIRE(std::filesystem::is_regular_file(path, ec), "hdf5: file '", path.string(), "' does not exist");
    const htri_t is_hdf5 = H5Fis_hdf5(path.string().c_str());
    EFG_REQUIRE(is_hdf5 > 0, "hdf5: file '", path.string(), "' is not an HDF5 file (no valid superblock",
                std::filesystem::file_size(path, ec) == 0 ? "; it is empty" : "", ")", detail::hdf5_reason());
    Hdf5File file(path);
    // Every declared size is checked against the bytes really on disk before anything is read.
    file.file_size_ = static_cast<hsize_t>(std::filesystem::file_size(path, ec));
    EFG_REQUIRE(!ec, "hdf5: cannot get the size of '", path.string(), "': ", ec.message());
    file.require_root_header_in_file();
    file.file_ = detail::Handle(H5Fopen(path.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
    EFG_REQUIRE(file.file_.valid(), "hdf5: cannot open '", path.string(), "': corrupt or truncated file",
                detail::hdf5_reason());
    // H5Fget_filesize is the larger of the real size and the superblock's end-of-file address.
    hsize_t declared = 0;
    EFG_REQUIRE(H5Fget_filesize(file.file_.get(), &declared) >= 0 && declared <= file.file_size_, "hdf5: file '",
                path.string(), "' declares an end of file at byte ", declared, " but has ", file.file_size_,
                " bytes; expected a complete file (truncated or corrupt superblock)", detail::hdf5_reason());
    return file;
  }

  /// @return the path given to create() or open().
  const std::filesystem::path& path() const { return path_; }

  /// @param dataset an absolute path such as "/fields/u".
  /// @return whether an object (dataset or group) exists there.
  bool contains(const std::string& dataset) const {
    detail::QuietHdf5 quiet;
    check_path(dataset);
    // Check each link on the way, as H5Lexists requires the parents to exist.
    std::string prefix;
    std::size_t start = 1;
    while (start <= dataset.size()) {
      const std::size_t end = std::min(dataset.find('/', start), dataset.size());
      prefix = dataset.substr(0, end);
      if (H5Lexists(file_.get(), prefix.c_str(), H5P_DEFAULT) <= 0) {
        H5Eclear2(H5E_DEFAULT);
        return false;
      }
      if (!writable_) require_header_in_file(prefix);
      start = end + 1;
    }
    return true;
  }

  /// @param group an absolute group path such as "/fields".
  /// @return the names of its members; none when the group does not exist.
  /// @throws efg::Error when `group` is not a group, or its member names are corrupt.
  std::vector<std::string> members(const std::string& group) const {
    detail::QuietHdf5 quiet;
    std::vector<std::string> names;
    if (!contains(group)) return names;
    const detail::Handle g(H5Gopen2(file_.get(), group.c_str(), H5P_DEFAULT), H5Gclose);
    EFG_REQUIRE(g.valid(), "hdf5: file '", path_.string(), "': '", group, "' is not a group", detail::hdf5_reason());
    H5G_info_t info;
    EFG_REQUIRE(H5Gget_info(g.get(), &info) >= 0, "hdf5: file '", path_.string(), "': cannot list group '", group,
                "'", detail::hdf5_reason());
    const hsize_t file_size = size_on_disk();  // once: on a writable file it flushes
    for (hsize_t k = 0; k < info.nlinks; ++k) {
      const ssize_t size = H5Lget_name_by_idx(g.get(), ".", H5_INDEX_NAME, H5_ITER_INC, k, nullptr, 0, H5P_DEFAULT);
      EFG_REQUIRE(size >= 0, "hdf5: file '", path_.string(), "': cannot read member ", k, " of '", group, "'",
                  detail::hdf5_reason());
      EFG_REQUIRE(static_cast<hsize_t>(size) < file_size, "hdf5: file '", path_.string(), "': member ", k,
                  " of '", group, "' has a name of ", size, " bytes in a file of ", file_size,
                  " bytes; expected a shorter name (corrupt link)");
      std::string name(static_cast<std::size_t>(size), '\0');
      H5Lget_name_by_idx(g.get(), ".", H5_INDEX_NAME, H5_ITER_INC, k, name.data(), name.size() + 1, H5P_DEFAULT);
      names.push_back(name);
    }
    return names;
  }

  /// Writes `values` (components x count) as the dataset `dataset` (count, or count x
  /// components), creating the parent groups.
  /// @param dataset an absolute path, e.g. "/fields/u"; not yet in the file.
  /// @param values finite (else efg::Error: NaN is never written).
  void write(const std::string& dataset, const Eigen::MatrixXd& values) {
    EFG_REQUIRE(values.allFinite(), "hdf5: file '", path_.string(), "', dataset '", dataset,
                "': values must be finite");
    create_dataset(dataset, values.cols(), values.rows(), H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, values.data());
  }

  /// Writes `values` as a rank-1 dataset of 64-bit integers (e.g. the Polyvertex connectivity
  /// that XDMF readers such as meshio need).
  /// @param dataset an absolute path.
  /// @param values the integers.
  /// @param columns integers per row (values.size() a multiple of it): rank 2 when > 1.
  void write_integers(const std::string& dataset, const std::vector<std::int64_t>& values, Index columns = 1) {
    EFG_REQUIRE(columns >= 1 && static_cast<Index>(values.size()) % columns == 0, "hdf5: file '", path_.string(),
                "', dataset '", dataset, "': ", values.size(), " integers in rows of ", columns,
                "; expected a whole number of rows");
    create_dataset(dataset, static_cast<Index>(values.size()) / columns, columns, H5T_STD_I64LE, H5T_NATIVE_INT64,
                   values.data());
  }

  /// Attaches the string attribute `name` = `value` to `object` ("/" for the file, or a
  /// dataset path), replacing one of the same name.
  /// @param object "/" or an existing dataset.
  /// @param name attribute name.
  /// @param value attribute text.
  void set_attribute(const std::string& object, const std::string& name, const std::string& value) {
    const detail::Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
    const bool ok = type.valid() && H5Tset_size(type.get(), std::max<std::size_t>(1, value.size())) >= 0 &&
                    H5Tset_strpad(type.get(), H5T_STR_NULLPAD) >= 0;
    EFG_REQUIRE(ok, "hdf5: file '", path_.string(), "': cannot make the string type of attribute '", name, "'",
                detail::hdf5_reason());
    const std::string padded = value.empty() ? std::string(1, '\0') : value;
    write_attribute(object, name, type.get(), type.get(), padded.data());
  }

  /// Attaches the number attribute `name` = `value` to `object`.
  /// @param object "/" or an existing dataset.
  /// @param name attribute name.
  /// @param value finite (else efg::Error).
  void set_attribute(const std::string& object, const std::string& name, double value) {
    EFG_REQUIRE(std::isfinite(value), "hdf5: file '", path_.string(), "': attribute '", name, "' of '", object,
                "' = ", value, "; expected a finite value");
    write_attribute(object, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value);
  }

  /// Reads a rank-1 (count) or rank-2 (count x components) numeric dataset as components x count.
  /// @param dataset an absolute path to a float or integer dataset, not empty.
  /// @return components x count doubles (1 x count for rank 1).
  /// @throws efg::Error for a missing, non-numeric, filtered-but-unavailable, wrong-rank, empty
  ///         or corrupt dataset.
  Eigen::MatrixXd read(const std::string& dataset) const {
    detail::QuietHdf5 quiet;
    EFG_REQUIRE(contains(dataset), "hdf5: file '", path_.string(), "' has no dataset '", dataset, "'");
    const detail::Handle set(H5Dopen2(file_.get(), dataset.c_str(), H5P_DEFAULT), H5Dclose);
    EFG_REQUIRE(set.valid(), "hdf5: file '", path_.string(), "': '", dataset, "' is not a readable dataset",
                detail::hdf5_reason());
    const detail::Handle type(H5Dget_type(set.get()), H5Tclose);
    const H5T_class_t type_class = type.valid() ? H5Tget_class(type.get()) : H5T_NO_CLASS;
    EFG_REQUIRE(type_class == H5T_FLOAT || type_class == H5T_INTEGER, "hdf5: file '", path_.string(), "', dataset '",
                dataset, "': expected a numeric (float or integer) dataset");
    require_standard_type(type, type_class, dataset);
    const detail::Handle space(H5Dget_space(set.get()), H5Sclose);
    const int rank = space.valid() && H5Sget_simple_extent_type(space.get()) == H5S_SIMPLE
                         ? H5Sget_simple_extent_ndims(space.get())
                         : -1;
    EFG_REQUIRE(rank == 1 || rank == 2, "hdf5: file '", path_.string(), "', dataset '", dataset, "' has rank ", rank,
                "; expected 1 (count) or 2 (count x components)");
    hsize_t dims[2] = {0, 1};
    H5Sget_simple_extent_dims(space.get(), dims, nullptr);
    EFG_REQUIRE(dims[0] > 0 && dims[1] > 0, "hdf5: file '", path_.string(), "', dataset '", dataset, "' is ", dims[0],
                " x ", dims[1], "; expected a non-empty array");
    require_filters_available(set, dataset);
    require_storage_covers(set, H5Tget_size(type.get()), rank, dims, dataset);
    Eigen::MatrixXd values(static_cast<Index>(dims[1]), static_cast<Index>(dims[0]));
    EFG_REQUIRE(H5Dread(set.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) >= 0,
                "hdf5: file '", path_.string(), "': reading dataset '", dataset,
                "' failed: corrupt data (checksum mismatch) or truncated file", detail::hdf5_reason());
    return values;
  }

  /// Flushes and closes; errors (e.g. a full disk) raise efg::Error. The destructor closes too.
  void close() {
    detail::QuietHdf5 quiet;
    if (!file_.valid()) return;
    const hid_t id = file_.get();
    const herr_t flushed = writable_ ? H5Fflush(id, H5F_SCOPE_LOCAL) : 0;
    const std::string reason = flushed < 0 ? detail::hdf5_reason() : std::string();
    file_.reset();
    EFG_REQUIRE(flushed >= 0, "hdf5: writing '", path_.string(), "' failed on close", reason);
  }

private:
  explicit Hdf5File(std::filesystem::path path) : path_(std::move(path)) {}

  // A chunked, checksummed dataset of count x components elements of `file_type`, written from
  // `data` (count-major, `memory_type`), its parent groups created.
  void create_dataset(const std::string& dataset, Index count_, Index components_, hid_t file_type, hid_t memory_type,
                      const void* data) {
    detail::QuietHdf5 quiet;
    check_path(dataset);
    EFG_REQUIRE(writable_, "hdf5: file '", path_.string(), "' is open read-only; cannot write '", dataset, "'");
    EFG_REQUIRE(!contains(dataset), "hdf5: file '", path_.string(), "' already has '", dataset, "'");
    EFG_REQUIRE(count_ > 0 && components_ > 0, "hdf5: file '", path_.string(), "', dataset '", dataset,
                "' would be ", count_, " x ", components_, "; expected a non-empty array");
    const hsize_t count = static_cast<hsize_t>(count_), components = static_cast<hsize_t>(components_);
    const int rank = components == 1 ? 1 : 2;
    const hsize_t dims[2] = {count, components};
    // Chunks of at most ~1 MiB; the checksum filter needs chunked storage.
    const hsize_t chunk_rows = std::max<hsize_t>(1, std::min<hsize_t>(count, (1u << 17) / components));
    const hsize_t chunk[2] = {chunk_rows, components};
    const detail::Handle space(H5Screate_simple(rank, dims, nullptr), H5Sclose);
    const detail::Handle create(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    const detail::Handle links(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
    const bool ok = space.valid() && create.valid() && links.valid() && H5Pset_chunk(create.get(), rank, chunk) >= 0 &&
                    H5Pset_fletcher32(create.get()) >= 0 && H5Pset_create_intermediate_group(links.get(), 1) >= 0;
    EFG_REQUIRE(ok, "hdf5: file '", path_.string(), "', dataset '", dataset, "': cannot set up the dataset",
                detail::hdf5_reason());
    const detail::Handle set(
        H5Dcreate2(file_.get(), dataset.c_str(), file_type, space.get(), links.get(), create.get(), H5P_DEFAULT),
        H5Dclose);
    EFG_REQUIRE(set.valid(), "hdf5: file '", path_.string(), "': cannot create dataset '", dataset, "'",
                detail::hdf5_reason());
    EFG_REQUIRE(H5Dwrite(set.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) >= 0, "hdf5: file '",
                path_.string(), "': writing dataset '", dataset, "' failed", detail::hdf5_reason());
  }

  void write_attribute(const std::string& object, const std::string& name, hid_t file_type, hid_t memory_type,
                       const void* value) {
    detail::QuietHdf5 quiet;
    EFG_REQUIRE(writable_, "hdf5: file '", path_.string(), "' is open read-only; cannot set attribute '", name, "'");
    EFG_REQUIRE(detail::valid_name(name), "hdf5: file '", path_.string(), "': attribute name '", name,
                "'; expected a non-empty name without '/'");
    EFG_REQUIRE(object == "/" || contains(object), "hdf5: file '", path_.string(), "': no object '", object,
                "' to attach attribute '", name, "' to");
    if (H5Aexists_by_name(file_.get(), object.c_str(), name.c_str(), H5P_DEFAULT) > 0)
      H5Adelete_by_name(file_.get(), object.c_str(), name.c_str(), H5P_DEFAULT);
    const detail::Handle space(H5Screate(H5S_SCALAR), H5Sclose);
    const detail::Handle attribute(
        H5Acreate_by_name(file_.get(), object.c_str(), name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT,
                          H5P_DEFAULT),
        H5Aclose);
    EFG_REQUIRE(attribute.valid() && H5Awrite(attribute.get(), memory_type, value) >= 0, "hdf5: file '",
                path_.string(), "': cannot write attribute '", name, "' of '", object, "'", detail::hdf5_reason());
  }

  // A dataset compressed by a filter this library lacks (a plugin such as LZF) fails to read
  // as corrupt data would; name the filter instead.
  void require_filters_available(const detail::Handle& set, const std::string& dataset) const {
    const detail::Handle create(H5Dget_create_plist(set.get()), H5Pclose);
    const int filters = create.valid() ? H5Pget_nfilters(create.get()) : 0;
    for (int k = 0; k < filters; ++k) {
      unsigned flags = 0, config = 0;
      std::size_t values = 0;
      char name[80] = {};
      const H5Z_filter_t id =
          H5Pget_filter2(create.get(), static_cast<unsigned>(k), &flags, &values, nullptr, sizeof name, name, &config);
      const bool available = id >= 0 && H5Zfilter_avail(id) > 0;
      H5Eclear2(H5E_DEFAULT);
      EFG_REQUIRE(available, "hdf5: file '", path_.string(), "', dataset '", dataset, "' is stored with HDF5 filter ",
                  id, name[0] ? " (" + std::string(name) + ")" : std::string(),
                  ", which this HDF5 library cannot decode; expected a file without it or the filter's plugin "
                  "installed (HDF5_PLUGIN_PATH)");
      // libhdf5's own filters read their parameters unchecked: nbit and scale-offset with too few
      // of them dereference a null pointer (a corrupted filter id turned fletcher32 into nbit),
      // so those two, which pack integers and are not written for doubles, are refused, and
      // deflate and szip need their parameters.
      const bool parameters_ok = id == H5Z_FILTER_NBIT || id == H5Z_FILTER_SCALEOFFSET ? false
                                 : id == H5Z_FILTER_DEFLATE                            ? values >= 1
                                 : id == H5Z_FILTER_SZIP                               ? values >= 4
                                                                                       : true;
      EFG_REQUIRE(parameters_ok, "hdf5: file '", path_.string(), "', dataset '", dataset, "' is stored with HDF5 filter ",
                  id, name[0] ? " (" + std::string(name) + ")" : std::string(), " and ", values,
                  " parameters; expected fletcher32, shuffle, deflate (1 parameter) or szip (4), as floating-point "
                  "datasets are written (corrupt filter pipeline?)");
    }
  }

  // libhdf5 sizes its conversion buffers by the declared element size and bit layout, and a
  // corrupted one makes it read past them: accept only IEEE binary32/64 and plain integers.
  void require_standard_type(const detail::Handle& type, H5T_class_t type_class, const std::string& dataset) const {
    const std::size_t size = H5Tget_size(type.get());
    bool standard = false;
    if (type_class == H5T_FLOAT) {
      for (const hid_t ieee : {H5T_IEEE_F32LE, H5T_IEEE_F32BE, H5T_IEEE_F64LE, H5T_IEEE_F64BE})
        standard = standard || H5Tequal(type.get(), ieee) > 0;
    } else {
      const H5T_order_t order = H5Tget_order(type.get());
      standard = (size == 1 || size == 2 || size == 4 || size == 8) && H5Tget_precision(type.get()) == 8 * size &&
                 H5Tget_offset(type.get()) == 0 && (order == H5T_ORDER_LE || order == H5T_ORDER_BE || size == 1) &&
                 H5Tget_sign(type.get()) != H5T_SGN_ERROR;
    }
    H5Eclear2(H5E_DEFAULT);
    EFG_REQUIRE(standard, "hdf5: file '", path_.string(), "', dataset '", dataset, "' has a ",
                type_class == H5T_FLOAT ? "float" : "integer", " datatype of ", size, " bytes (precision ",
                H5Tget_precision(type.get()), ", offset ", H5Tget_offset(type.get()),
                "); expected IEEE binary32 or binary64, or a 1-, 2-, 4- or 8-byte integer (corrupt datatype)");
  }

  // A corrupted extent, chunk shape or storage size makes libhdf5 read past its buffers or
  // makes the values allocation fail, so they are checked against the size of the file.
  // Fletcher-32 and shuffle keep the size; other filters compress, by at most deflate's 1032:1.
  void require_storage_covers(const detail::Handle& set, std::size_t element, int rank, const hsize_t dims[2],
                              const std::string& dataset) const {
    const hsize_t file_size = size_on_disk();
    const std::string where =
        "hdf5: file '" + path_.string() + "' (" + std::to_string(file_size) + " bytes), dataset '" + dataset + "'";
    const detail::Handle create(H5Dget_create_plist(set.get()), H5Pclose);
    EFG_REQUIRE(create.valid(), where, ": cannot read its creation properties", detail::hdf5_reason());
    const H5D_layout_t layout = H5Pget_layout(create.get());
    EFG_REQUIRE(layout == H5D_CHUNKED || layout == H5D_CONTIGUOUS || layout == H5D_COMPACT, where, " has layout ",
                static_cast<int>(layout), "; expected chunked, contiguous or compact storage", detail::hdf5_reason());
    bool compressed = false;
    const int filters = H5Pget_nfilters(create.get());
    for (int k = 0; k < filters; ++k) {
      unsigned flags = 0, config = 0;
      std::size_t values = 0;
      const H5Z_filter_t id = H5Pget_filter2(create.get(), static_cast<unsigned>(k), &flags, &values, nullptr, 0,
                                             nullptr, &config);
      compressed = compressed || (id != H5Z_FILTER_FLETCHER32 && id != H5Z_FILTER_SHUFFLE);
    }
    H5Eclear2(H5E_DEFAULT);
    const hsize_t stored = H5Dget_storage_size(set.get());
    H5Eclear2(H5E_DEFAULT);
    EFG_REQUIRE(stored <= file_size, where, " declares ", stored, " bytes of stored data; expected at most the ",
                file_size, " bytes of the file (corrupt storage size)");
    constexpr hsize_t kMaxRatio = 1032;
    const hsize_t limit = compressed ? std::max<hsize_t>(stored, 1) * kMaxRatio : stored;
    // count * element <= limit, without overflow: dims[0] <= limit / element / dims[1].
    const auto fits = [&](const hsize_t shape[2]) { return shape[0] <= limit / element / shape[1]; };
    EFG_REQUIRE(element > 0 && fits(dims), where, " declares ", dims[0], " x ", dims[1], " elements of ", element,
                " bytes but stores ", stored, " bytes", compressed ? " compressed" : "",
                "; expected stored data covering the declared size (corrupt extent, or data never written)");
    if (layout != H5D_CHUNKED) return;
    hsize_t chunk[H5S_MAX_RANK] = {};
    const int chunk_rank = H5Pget_chunk(create.get(), H5S_MAX_RANK, chunk);
    if (chunk_rank == 1) chunk[1] = 1;
    const hsize_t shape[2] = {chunk[0], chunk[1]};
    // A chunk is read whole into one buffer, so it must fit in the file as well.
    EFG_REQUIRE(chunk_rank == rank && shape[0] > 0 && shape[1] > 0 && fits(shape), where, " has chunks of rank ",
                chunk_rank, ", ", shape[0], " x ", shape[1], " elements of ", element, " bytes, with ", stored,
                " bytes stored; expected chunks of rank ", rank, " that the stored data can hold (corrupt chunk shape)",
                detail::hdf5_reason());
  }

  // When an object header's declared size runs past the end of the file, libhdf5 1.10 fails
  // to open the object, leaks it and can no longer close the file; so the size is read first.
  void require_header_in_file(const std::string& object) const {
    haddr_t at = HADDR_UNDEF;
#if H5_VERSION_GE(1, 12, 0)
    H5L_info2_t info;
    const bool hard = H5Lget_info2(file_.get(), object.c_str(), &info, H5P_DEFAULT) >= 0 && info.type == H5L_TYPE_HARD;
    if (hard) std::memcpy(&at, &info.u.token, sizeof at);  // the native token starts with the address
#else
    H5L_info_t info;
    const bool hard = H5Lget_info(file_.get(), object.c_str(), &info, H5P_DEFAULT) >= 0 && info.type == H5L_TYPE_HARD;
    if (hard) at = info.u.address;
#endif
    H5Eclear2(H5E_DEFAULT);
    if (hard) require_header_at(at, "'" + object + "'");  // otherwise opening it reports the error
  }

  // The root group's header, whose address is in the superblock, is read by H5Fopen.
  void require_root_header_in_file() {
    unsigned char block[96] = {};
    const std::size_t got = read_bytes(0, block, sizeof block);
    if (got < 16 || std::memcmp(block, "\x89HDF\r\n\x1a\n", 8) != 0) return;  // H5Fopen reports it
    const unsigned version = block[8], offsets = version < 2 ? block[13] : block[9];
    // Versions 0 and 1: base, free-space, end-of-file and driver addresses, then the root's
    // symbol table entry (name offset, header address). Versions 2 and 3: base, extension and
    // end-of-file addresses, then the root's header address.
    const std::size_t base_at = version == 0 ? 24 : version == 1 ? 28 : 12;
    const std::size_t root_at = base_at + (version < 2 ? 5 : 3) * std::size_t(offsets);
    if (version > 3 || offsets != 8 || got < root_at + 8) return;  // unusual; libhdf5 checks it
    const auto address = [&](std::size_t k) { return little_endian(block + k, 8); };
    if (address(base_at) != 0) return;
    plain_sizes_ = block[version < 2 ? 14 : 10] == 8;
    require_header_at(address(root_at), "the root group");
  }

  static std::uint64_t little_endian(const unsigned char* bytes, std::size_t count) {
    std::uint64_t value = 0;
    for (std::size_t k = 0; k < count; ++k) value |= std::uint64_t(bytes[k]) << (8 * k);
    return value;
  }

  // Version-1 header messages (type 2, size 2, flags 1, reserved 3, body) in `bytes` from
  // `first`: a symbol table's name heap and every continuation block must lie inside the file;
  // continuation blocks are scanned in turn, `depth` deep (libhdf5 allocates a continuation's
  // declared length before reading it, and a group's heap size).
  void require_messages_in_file(const unsigned char* bytes, std::size_t size, std::size_t first,
                                const std::string& where, int depth) const {
    for (std::size_t k = first; k + 8 <= size;) {
      const std::size_t type = little_endian(bytes + k, 2), length = little_endian(bytes + k + 2, 2);
      if (length > size - k - 8) return;  // libhdf5 reports it
      const unsigned char* body = bytes + k + 8;
      if (type == 0x11 && length >= 16) {
        const std::uint64_t heap = little_endian(body + 8, 8);
        unsigned char block[32] = {};
        const bool read = heap < file_size_ && read_bytes(heap, block, sizeof block) == sizeof block &&
                          std::memcmp(block, "HEAP", 4) == 0;
        if (read) {
          const std::uint64_t heap_bytes = little_endian(block + 8, 8), data = little_endian(block + 24, 8);
          EFG_REQUIRE(heap_bytes <= file_size_ && data <= file_size_ - heap_bytes, where, ": its name heap at byte ", heap,
                      " declares ", heap_bytes, " bytes at byte ", data, "; expected them inside the file (corrupt heap)");
        }
      } else if (type == 0x03 && length >= 8 && (body[0] & 0x0f) <= 1) {
        // An integer or floating-point datatype: libhdf5 sizes the dataset's chunks by the
        // element size when opening it, and on a corrupt one fails there but leaks the
        // half-opened dataset; refuse it first.
        const std::uint64_t element = little_endian(body + 4, 4);
        EFG_REQUIRE(element >= 1 && element <= 16, where, ": its ", (body[0] & 0x0f) == 0 ? "integer" : "float",
                    " datatype declares elements of ", element, " bytes; expected 1 to 16 (corrupt datatype)");
      } else if (type == 0x08 && length >= 11 && body[0] == 3 && body[1] == 2) {
        // A chunked layout (version 3): rank + 1, the B-tree address, then the chunk's extent
        // and element size in 4 bytes each. libhdf5 refuses a chunk of 4 GiB or more or an
        // empty one but leaks its half-opened dataset doing so; refuse it first.
        const std::size_t dims = body[2];
        bool ok = dims >= 2 && dims <= 33 && length >= 11 + 4 * dims;
        std::uint64_t bytes_per_chunk = 1;
        for (std::size_t d = 0; ok && d < dims; ++d) {
          const std::uint64_t extent = little_endian(body + 11 + 4 * d, 4);
          ok = extent >= 1 && extent < (std::uint64_t(1) << 32) / bytes_per_chunk;
          bytes_per_chunk *= extent;
        }
        EFG_REQUIRE(ok, where, ": its chunked layout declares ", dims, " chunk dimensions",
                    dims >= 2 && length >= 11 + 4 * dims ? " of " + chunk_dimensions(body + 11, dims) : std::string(),
                    "; expected a non-empty chunk under 4 GiB (corrupt layout)");
      } else if (type == 0x10 && length >= 16) {
        const std::uint64_t at = little_endian(body, 8), chunk_bytes = little_endian(body + 8, 8);
        EFG_REQUIRE(at < file_size_ && chunk_bytes <= file_size_ - at, where,
                    ": a continuation of its object header at byte ", at, " declares ", chunk_bytes,
                    " bytes; expected them inside the file (corrupt object header)");
        if (depth > 0) {
          std::vector<unsigned char> chunk(static_cast<std::size_t>(std::min<std::uint64_t>(chunk_bytes, 1 << 20)));
          require_messages_in_file(chunk.data(), read_bytes(at, chunk.data(), chunk.size()), 0, where, depth - 1);
        }
      }
      k += 8 + length;
    }
  }

  static std::string chunk_dimensions(const unsigned char* at, std::size_t dims) {
    std::string text;
    for (std::size_t d = 0; d < dims; ++d) text += (d ? " x " : "") + std::to_string(little_endian(at + 4 * d, 4));
    return text;
  }

  std::size_t read_bytes(std::uint64_t at, unsigned char* out, std::size_t count) const {
    std::ifstream in(path_, std::ios::binary);
    in.seekg(static_cast<std::streamoff>(at));
    in.read(reinterpret_cast<char*>(out), static_cast<std::streamsize>(count));
    return static_cast<std::size_t>(std::max<std::streamsize>(in.gcount(), 0));
  }

  void require_header_at(std::uint64_t at, const std::string& object) const {
    const std::string where = "hdf5: file '" + path_.string() + "' (" + std::to_string(file_size_) + " bytes), " +
                              object;
    EFG_REQUIRE(at < file_size_, where, " has its object header at byte ", at, "; expected one inside the file");
    unsigned char prefix[32] = {};
    const std::size_t got = read_bytes(at, prefix, sizeof prefix);
    // Version 1: the size in 4 bytes at 8, messages from 16. Version 2: "OHDR", 2, flags,
    // optional times and attribute limits, the size in 1 << (flags & 3) bytes, messages.
    std::size_t size_at = 0, width = 0, start = 0;
    if (got >= 16 && prefix[0] == 1) {
      size_at = 8;
      width = 4;
      start = 16;
    } else if (got >= 6 && std::memcmp(prefix, "OHDR", 4) == 0 && prefix[4] == 2) {
      const unsigned flags = prefix[5];
      size_at = 6 + ((flags & 0x20) ? 16 : 0) + ((flags & 0x10) ? 4 : 0);
      width = std::size_t(1) << (flags & 3);
      start = size_at + width;
    }
    EFG_REQUIRE(width > 0 && got >= size_at + width, where, ": the object header at byte ", at, " has version ",
                static_cast<unsigned>(prefix[0]), "; expected 1 or 2 (corrupt object header)");
    const std::uint64_t size = little_endian(prefix + size_at, width);
    EFG_REQUIRE(size <= file_size_ - at && start <= file_size_ - at - size, where, ": the object header at byte ", at,
                " declares ", size, " bytes; expected at most the ", file_size_ - at,
                " bytes left in the file (corrupt object header)");
    if (prefix[0] != 1 || !plain_sizes_) return;
    std::vector<unsigned char> header(static_cast<std::size_t>(std::min<std::uint64_t>(start + size, 1 << 20)));
    require_messages_in_file(header.data(), read_bytes(at, header.data(), header.size()), 16, where, 8);
  }

  // The size a file being written has once flushed; that of a read-only file when opened.
  hsize_t size_on_disk() const {
    if (!writable_) return file_size_;
    hsize_t size = 0;
    const bool known = H5Fflush(file_.get(), H5F_SCOPE_LOCAL) >= 0 && H5Fget_filesize(file_.get(), &size) >= 0;
    EFG_REQUIRE(known, "hdf5: cannot get the size of '", path_.string(), "'", detail::hdf5_reason());
    return size;
  }

  void check_path(const std::string& dataset) const {
    EFG_REQUIRE(file_.valid(), "hdf5: file '", path_.string(), "' is closed");
    EFG_REQUIRE(dataset.size() > 1 && dataset[0] == '/' && dataset.back() != '/' &&
                    dataset.find("//") == std::string::npos,
                "hdf5: file '", path_.string(), "': dataset path '", dataset, "'; expected an absolute path like /a/b");
  }

  std::filesystem::path path_;
  detail::Handle file_;
  hsize_t file_size_ = 0;  ///< bytes on disk when opened for reading
  bool plain_sizes_ = false;  ///< superblock with 8-byte addresses and lengths, base address 0
  bool writable_ = false;
};

/// Nodes, supports and fields of one node file; see the layout at the top.
struct NodeData {
  Eigen::MatrixXd nodes;                               ///< dim x n
  Eigen::MatrixXd supports;                            ///< 1 x n or dim x n; 0 x 0 when absent
  std::map<std::string, Eigen::MatrixXd> fields;       ///< components x n each
  Eigen::MatrixXd points;                              ///< dim x m; 0 x 0 when absent
  std::map<std::string, Eigen::MatrixXd> point_fields; ///< components x m each
  /// When both are > 0, the points are a raster of raster_rows x raster_columns samples stored
  /// row by row (m = rows x columns, each at least 2): the points' XDMF file describes them as
  /// quadrilaterals between neighbouring samples, so ParaView and meshio show a surface
  /// coloured by the point fields. 0, 0: unconnected points.
  Index raster_rows = 0, raster_columns = 0;
  /// String attributes of the file (written, not read back: h5py and h5dump show them).
  std::map<std::string, std::string> attributes;
  /// "units" of the datasets: keys "nodes", "points", or a field name (nodal and point field).
  std::map<std::string, std::string> units;
};

/// Adds one scalar field per row of `values` (components x n) to `fields`, named by `names`
/// (e.g. sigma_xx, sigma_yy, sigma_xy for a 2D Voigt stress), so every reader shows each by name.
/// @param[in,out] fields gains one 1 x n field per row, replacing fields of the same names.
/// @param values components x n.
/// @param names one per row of values (else efg::Error).
inline void add_components(std::map<std::string, Eigen::MatrixXd>& fields, const Eigen::MatrixXd& values,
                           const std::vector<std::string>& names) {
  EFG_REQUIRE(static_cast<Index>(names.size()) == values.rows(), "add_components: ", names.size(), " names for ",
              values.rows(), " components; expected one name per component");
  for (std::size_t c = 0; c < names.size(); ++c) fields[names[c]] = values.row(static_cast<Index>(c));
}

/// NodeData with the positions and support radii of a node cloud (anything with size(),
/// position(i) and support_radius(i), such as efg::NodeCloud<Dim>).
/// @param cloud not empty.
/// @return nodes (dim x n) and supports (1 x n, the support_radius of each node); no fields.
template <class Cloud>
NodeData node_data_of(const Cloud& cloud) {
  NodeData data;
  const Index n = cloud.size();
  EFG_REQUIRE(n > 0, "node_data_of: the node cloud is empty");
  data.nodes.resize(cloud.position(0).size(), n);
  data.supports.resize(1, n);
  for (Index i = 0; i < n; ++i) {
    data.nodes.col(i) = cloud.position(i);
    data.supports(0, i) = cloud.support_radius(i);
  }
  return data;
}

/// The XDMF file of the nodes written beside an HDF5 file: same name, extension .xmf.
/// @param h5_path the HDF5 file.
/// @return h5_path with the extension .xmf.
inline std::filesystem::path xdmf_path_for(const std::filesystem::path& h5_path) {
  std::filesystem::path p = h5_path;
  p.replace_extension(".xmf");
  return p;
}

/// The XDMF file of the sample points: `<name>_points.xmf`.
/// @param h5_path the HDF5 file, `<name>.h5` say.
/// @return `<name>_points.xmf` in the same folder.
inline std::filesystem::path xdmf_points_path_for(const std::filesystem::path& h5_path) {
  std::filesystem::path p = h5_path;
  p.replace_filename(h5_path.stem().string() + "_points.xmf");
  return p;
}

namespace detail {

/// Checks the sizes of `data`; `where` starts the message (the file, and whether reading or
/// writing), the dataset is named after it.
inline void check_node_data(const NodeData& data, const std::string& where) {
  const Index n = data.nodes.cols(), dim = data.nodes.rows();
  EFG_REQUIRE(n > 0 && (dim == 2 || dim == 3), where, ", dataset '/nodes': ", n, " nodes of dimension ", dim,
              "; expected at least one node of dimension 2 or 3");
  EFG_REQUIRE(data.nodes.allFinite(), where, ", dataset '/nodes': coordinates must be finite");
  if (data.supports.size() > 0) {
    EFG_REQUIRE(data.supports.cols() == n, where, ", dataset '/supports' has ", data.supports.cols(),
                " entries; expected ", n, " (the number of nodes in /nodes)");
    EFG_REQUIRE(data.supports.rows() == 1 || data.supports.rows() == dim, where, ", dataset '/supports' has ",
                data.supports.rows(), " components; expected 1 (radius) or ", dim, " (half-widths)");
    EFG_REQUIRE(data.supports.allFinite() && (data.supports.array() > 0).all(), where,
                ", dataset '/supports': support sizes must be finite and positive");
  }
  for (const auto& [name, values] : data.fields) {
    EFG_REQUIRE(valid_name(name), where, ": field name '", name, "' must be non-empty without '/'");
    EFG_REQUIRE(values.cols() == n && values.rows() >= 1, where, ", dataset '/fields/", name, "' has ",
                values.cols(), " entries; expected ", n, " (the number of nodes in /nodes)");
    EFG_REQUIRE(values.allFinite(), where, ", dataset '/fields/", name, "': values must be finite");
  }
  const Index m = data.points.cols();
  if (data.points.size() > 0)
    EFG_REQUIRE(data.points.rows() == dim && data.points.allFinite(), where, ", dataset '/points' has dimension ",
                data.points.rows(), "; expected ", dim, " (that of /nodes) and finite coordinates");
  for (const auto& [name, values] : data.point_fields) {
    EFG_REQUIRE(valid_name(name), where, ": point field name '", name, "' must be non-empty without '/'");
    EFG_REQUIRE(m > 0 && values.cols() == m && values.rows() >= 1, where, ", dataset '/point_fields/", name,
                "' has ", values.cols(), " entries; expected ", m, " (the number of points in /points)");
    EFG_REQUIRE(values.allFinite(), where, ", dataset '/point_fields/", name, "': values must be finite");
  }
  if (data.raster_rows != 0 || data.raster_columns != 0)
    EFG_REQUIRE(data.raster_rows >= 2 && data.raster_columns >= 2 && data.raster_rows * data.raster_columns == m,
                where, ", dataset '/point_raster': a raster of ", data.raster_rows, " x ", data.raster_columns,
                " samples for ", m, " points; expected rows, columns >= 2 with rows x columns = ", m,
                " (or 0 x 0 for unconnected points)");
}

}  // namespace detail

namespace detail {

inline std::vector<std::int64_t> vertex_ids(Index n) {
  std::vector<std::int64_t> ids(static_cast<std::size_t>(n));
  for (Index i = 0; i < n; ++i) ids[static_cast<std::size_t>(i)] = i;
  return ids;
}

// The quadrilaterals between neighbouring samples of a row-by-row raster, each as the vertex
// ids of (r, c), (r, c + 1), (r + 1, c + 1), (r + 1, c).
inline std::vector<std::int64_t> raster_quads(Index rows, Index columns) {
  std::vector<std::int64_t> quads;
  quads.reserve(static_cast<std::size_t>(4 * (rows - 1) * (columns - 1)));
  for (Index r = 0; r + 1 < rows; ++r)
    for (Index c = 0; c + 1 < columns; ++c) {
      const std::int64_t v = r * columns + c;
      for (std::int64_t id : {v, v + 1, v + 1 + columns, v + columns}) quads.push_back(id);
    }
  return quads;
}

// The file's own attributes (efg_version, created_by) and the caller's.
inline void write_file_attributes(Hdf5File& file, const std::map<std::string, std::string>& attributes) {
  file.set_attribute("/", "efg_version", EFG_VERSION_STRING);
  file.set_attribute("/", "created_by", "efg " EFG_VERSION_STRING ", the element-free Galerkin library");
  for (const auto& [name, value] : attributes) file.set_attribute("/", name, value);
}

inline void refuse_xdmf_name(const std::filesystem::path& h5_path, const char* who) {
  EFG_REQUIRE(xdmf_path_for(h5_path) != h5_path, who, ": '", h5_path.string(),
              "' is also the name of its XDMF description (extension .xmf), which would overwrite the data; "
              "expected an HDF5 file name such as '", std::filesystem::path(h5_path).replace_extension(".h5").string(),
              "'");
}

}  // namespace detail

/// Writes `data` to `h5_path` and its XDMF descriptions (xdmf_path_for, xdmf_points_path_for);
/// refuses an `h5_path` ending in .xmf, whose description would overwrite the data.
/// @param h5_path the HDF5 file, created or truncated.
/// @param data nodes and fields with consistent sizes (else efg::Error, nothing written).
inline void write_node_data(const std::filesystem::path& h5_path, const NodeData& data) {
  detail::refuse_xdmf_name(h5_path, "write_node_data");
  detail::check_node_data(data, "write_node_data for '" + h5_path.string() + "'");
  Hdf5File file = Hdf5File::create(h5_path);
  detail::write_file_attributes(file, data.attributes);
  auto units = [&](const std::string& key, const std::string& dataset) {
    const auto it = data.units.find(key);
    if (it != data.units.end()) file.set_attribute(dataset, "units", it->second);
  };
  file.write("/nodes", data.nodes);
  units("nodes", "/nodes");
  const Index n = data.nodes.cols(), m = data.points.cols(), dim = data.nodes.rows();
  file.write_integers("/topology/nodes", detail::vertex_ids(n));
  XdmfPointGrid node_grid{"nodes", {"/nodes", n, dim}, {"/topology/nodes", n, 1, true}, {}};
  if (data.supports.size() > 0) {
    file.write("/supports", data.supports);
    units("nodes", "/supports");
    node_grid.attributes.push_back({"support", {"/supports", n, data.supports.rows()}});
  }
  for (const auto& [name, values] : data.fields) {
    file.write("/fields/" + name, values);
    units(name, "/fields/" + name);
    node_grid.attributes.push_back({name, {"/fields/" + name, n, values.rows()}});
  }
  XdmfPointGrid point_grid{"points", {"/points", m, dim}, {"/topology/points", m, 1, true}, {}};
  if (m > 0) {
    file.write("/points", data.points);
    units("points", "/points");
    if (data.raster_rows > 0) {
      file.write_integers("/point_raster", {data.raster_rows, data.raster_columns});
      file.write_integers("/topology/points", detail::raster_quads(data.raster_rows, data.raster_columns), 4);
      point_grid.connectivity.rows = (data.raster_rows - 1) * (data.raster_columns - 1);
      point_grid.connectivity.columns = 4;
      point_grid.topology = XdmfTopology::quadrilateral;
    } else {
      file.write_integers("/topology/points", detail::vertex_ids(m));
    }
    for (const auto& [name, values] : data.point_fields) {
      file.write("/point_fields/" + name, values);
      units(name, "/point_fields/" + name);
      point_grid.attributes.push_back({name, {"/point_fields/" + name, m, values.rows()}});
    }
  }
  file.close();
  const std::string h5_name = h5_path.filename().string();
  write_xdmf(xdmf_path_for(h5_path), xdmf_document(h5_name, node_grid));
  if (m > 0) write_xdmf(xdmf_points_path_for(h5_path), xdmf_document(h5_name, point_grid));
}

/// Frames of one point set: its positions and fields at increasing times (see the layout at
/// the top). A single entry in `points` serves every frame (fixed points).
struct TimeSeries {
  std::string name = "frames";  ///< the collection's name in the XDMF file
  std::vector<double> times;    ///< one per frame, increasing
  std::vector<Eigen::MatrixXd> points;                          ///< dim x n per frame, or one for all
  std::vector<std::map<std::string, Eigen::MatrixXd>> fields;   ///< per frame: components x n each
  std::map<std::string, std::string> attributes;                ///< of the file
  std::map<std::string, std::string> units;                     ///< "points" or a field name
};

/// Writes `series` to `h5_path` and its temporal XDMF collection to xdmf_path_for(h5_path).
/// @param h5_path the HDF5 file, created or truncated; not ending in .xmf.
/// @param series at least one frame, with consistent sizes (else efg::Error).
inline void write_time_series(const std::filesystem::path& h5_path, const TimeSeries& series) {
  detail::refuse_xdmf_name(h5_path, "write_time_series");
  const std::string where = "write_time_series for '" + h5_path.string() + "'";
  const std::size_t steps = series.times.size();
  EFG_REQUIRE(steps > 0, where, ": no frames");
  EFG_REQUIRE(series.points.size() == 1 || series.points.size() == steps, where, ": ", series.points.size(),
              " point sets for ", steps, " frames; expected 1 or ", steps);
  EFG_REQUIRE(series.fields.empty() || series.fields.size() == steps, where, ": fields for ", series.fields.size(),
              " frames; expected none or ", steps);
  const Index n = series.points.front().cols(), dim = series.points.front().rows();
  for (std::size_t k = 0; k < series.points.size(); ++k)
    EFG_REQUIRE(series.points[k].cols() == n && series.points[k].rows() == dim && n > 0 && (dim == 2 || dim == 3),
                where, ": frame ", k, " has ", series.points[k].cols(), " points of dimension ", series.points[k].rows(),
                "; expected ", n, " of dimension ", dim, " (2 or 3), as frame 0");
  for (std::size_t k = 0; k < series.fields.size(); ++k)
    for (const auto& [name, values] : series.fields[k]) {
      EFG_REQUIRE(detail::valid_name(name), where, ": field name '", name, "' must be non-empty without '/'");
      EFG_REQUIRE(values.cols() == n && values.rows() >= 1, where, ": frame ", k, ", field '", name, "' has ",
                  values.cols(), " entries; expected ", n, " (one per point)");
    }
  Hdf5File file = Hdf5File::create(h5_path);
  detail::write_file_attributes(file, series.attributes);
  auto units = [&](const std::string& key, const std::string& dataset) {
    const auto it = series.units.find(key);
    if (it != series.units.end()) file.set_attribute(dataset, "units", it->second);
  };
  file.write("/times", Eigen::Map<const Eigen::RowVectorXd>(series.times.data(), static_cast<Index>(steps)));
  file.write_integers("/topology/points", detail::vertex_ids(n));
  std::vector<XdmfTimeStep> xdmf_steps;
  for (std::size_t k = 0; k < steps; ++k) {
    const std::string step = "/steps/" + std::to_string(k);
    const std::string points = series.points.size() == 1 ? "/steps/0/points" : step + "/points";
    if (k == 0 || series.points.size() > 1) {
      file.write(points, series.points[series.points.size() == 1 ? 0 : k]);
      units("points", points);
    }
    XdmfTimeStep s{series.times[k], {series.name + "_" + std::to_string(k), {points, n, dim}, {"/topology/points", n, 1, true}, {}}};
    if (!series.fields.empty())
      for (const auto& [name, values] : series.fields[k]) {
        file.write(step + "/fields/" + name, values);
        units(name, step + "/fields/" + name);
        s.grid.attributes.push_back({name, {step + "/fields/" + name, n, values.rows()}});
      }
    xdmf_steps.push_back(std::move(s));
  }
  file.close();
  write_xdmf(xdmf_path_for(h5_path), xdmf_time_series(h5_path.filename().string(), series.name, xdmf_steps));
}

/// Reads a node file written by write_node_data (or any file with the same layout).
/// @param h5_path the file.
/// @return nodes, supports, fields, points and point fields; attributes and units are not read.
/// @throws efg::Error for a missing or corrupt file or inconsistent sizes.
inline NodeData read_node_data(const std::filesystem::path& h5_path) {
  const Hdf5File file = Hdf5File::open(h5_path);
  NodeData data;
  data.nodes = file.read("/nodes");
  if (file.contains("/supports")) data.supports = file.read("/supports");
  for (const std::string& name : file.members("/fields")) data.fields[name] = file.read("/fields/" + name);
  if (file.contains("/points")) data.points = file.read("/points");
  for (const std::string& name : file.members("/point_fields"))
    data.point_fields[name] = file.read("/point_fields/" + name);
  if (file.contains("/point_raster")) {
    const Eigen::MatrixXd shape = file.read("/point_raster");
    EFG_REQUIRE(shape.size() == 2 && (shape.array() >= 0).all() && (shape.array() < 1e15).all(), "hdf5: file '",
                h5_path.string(), "', dataset '/point_raster' has ", shape.size(),
                " entries; expected 2 (rows, columns)");
    data.raster_rows = static_cast<Index>(shape(0));
    data.raster_columns = static_cast<Index>(shape(1));
  }
  detail::check_node_data(data, "hdf5: file '" + h5_path.string() + "'");
  return data;
}

}  // namespace efg::io
