# FindHDF5C: the HDF5 C library, without FindHDF5's need for an enabled C language.
# Uses pkg-config (Debian: hdf5-serial.pc) and falls back to a plain search.
# Defines HDF5C_FOUND and the target HDF5C::HDF5C.
find_package(PkgConfig QUIET)
if(PKG_CONFIG_FOUND)
  pkg_search_module(PC_HDF5C QUIET hdf5-serial hdf5)
endif()
find_path(HDF5C_INCLUDE_DIR hdf5.h HINTS ${PC_HDF5C_INCLUDE_DIRS} PATH_SUFFIXES hdf5/serial)
find_library(HDF5C_LIBRARY NAMES hdf5_serial hdf5 HINTS ${PC_HDF5C_LIBRARY_DIRS})
include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(HDF5C REQUIRED_VARS HDF5C_LIBRARY HDF5C_INCLUDE_DIR)
if(HDF5C_FOUND AND NOT TARGET HDF5C::HDF5C)
  add_library(HDF5C::HDF5C INTERFACE IMPORTED)
  set_target_properties(HDF5C::HDF5C PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${HDF5C_INCLUDE_DIR}"
                                                INTERFACE_LINK_LIBRARIES "${HDF5C_LIBRARY}")
endif()
mark_as_advanced(HDF5C_INCLUDE_DIR HDF5C_LIBRARY)
