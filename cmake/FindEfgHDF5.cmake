# FindEfgHDF5: the HDF5 C library for efg, without FindHDF5's need for an enabled C language.
# Named for efg so it never shadows a project's own module. Uses pkg-config (Debian:
# hdf5-serial.pc) and falls back to a plain search. Defines EfgHDF5_FOUND and the target
# EfgHDF5::HDF5.
find_package(PkgConfig QUIET)
if(PKG_CONFIG_FOUND)
  pkg_search_module(PC_EfgHDF5 QUIET hdf5-serial hdf5)
endif()
find_path(EfgHDF5_INCLUDE_DIR hdf5.h HINTS ${PC_EfgHDF5_INCLUDE_DIRS} PATH_SUFFIXES hdf5/serial)
find_library(EfgHDF5_LIBRARY NAMES hdf5_serial hdf5 HINTS ${PC_EfgHDF5_LIBRARY_DIRS})
include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(EfgHDF5 REQUIRED_VARS EfgHDF5_LIBRARY EfgHDF5_INCLUDE_DIR)
if(EfgHDF5_FOUND AND NOT TARGET EfgHDF5::HDF5)
  add_library(EfgHDF5::HDF5 INTERFACE IMPORTED)
  set_target_properties(EfgHDF5::HDF5 PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${EfgHDF5_INCLUDE_DIR}"
                                                 INTERFACE_LINK_LIBRARIES "${EfgHDF5_LIBRARY}")
endif()
mark_as_advanced(EfgHDF5_INCLUDE_DIR EfgHDF5_LIBRARY)
