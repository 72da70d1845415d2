# FindEfgHYPRE: hypre (BoomerAMG, ParCSR Krylov solvers) and the MPI it was built with, for efg.
# Debian's hypre ships neither a CMake package nor a pkg-config file. Named for efg so it never
# shadows a project's own module. Defines EfgHYPRE_FOUND and the target EfgHYPRE::HYPRE (hypre
# plus MPI::MPI_CXX; efg calls only MPI's C API).
find_path(EfgHYPRE_INCLUDE_DIR HYPRE.h PATH_SUFFIXES hypre)
find_library(EfgHYPRE_LIBRARY NAMES HYPRE)
# MPI through its C++ component (FindMPI's C component needs the C language enabled, and efg's
# consumers may enable only C++), without the deprecated MPI-2 C++ bindings.
if(NOT DEFINED MPI_CXX_SKIP_MPICXX)
  set(MPI_CXX_SKIP_MPICXX TRUE)
endif()
find_package(MPI QUIET COMPONENTS CXX)
include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(EfgHYPRE REQUIRED_VARS EfgHYPRE_LIBRARY EfgHYPRE_INCLUDE_DIR MPI_CXX_FOUND)
if(EfgHYPRE_FOUND AND NOT TARGET EfgHYPRE::HYPRE)
  add_library(EfgHYPRE::HYPRE INTERFACE IMPORTED)
  set_target_properties(EfgHYPRE::HYPRE PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${EfgHYPRE_INCLUDE_DIR}"
                                                   INTERFACE_LINK_LIBRARIES "${EfgHYPRE_LIBRARY};MPI::MPI_CXX")
endif()
mark_as_advanced(EfgHYPRE_INCLUDE_DIR EfgHYPRE_LIBRARY)
