# FindEfgCHOLMOD: SuiteSparse CHOLMOD for efg (Debian's SuiteSparse 5 ships no CMake package).
# Named for efg so it never shadows a project's own FindCHOLMOD. Defines EfgCHOLMOD_FOUND,
# EfgCHOLMOD_INCLUDE_DIR, EfgCHOLMOD_LIBRARIES and the target EfgCHOLMOD::CHOLMOD.
find_path(EfgCHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse)
find_library(EfgCHOLMOD_LIBRARY cholmod)
find_library(EfgCHOLMOD_SUITESPARSECONFIG_LIBRARY suitesparseconfig)
include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(EfgCHOLMOD REQUIRED_VARS EfgCHOLMOD_LIBRARY EfgCHOLMOD_SUITESPARSECONFIG_LIBRARY
                                                           EfgCHOLMOD_INCLUDE_DIR)
if(EfgCHOLMOD_FOUND)
  set(EfgCHOLMOD_LIBRARIES ${EfgCHOLMOD_LIBRARY} ${EfgCHOLMOD_SUITESPARSECONFIG_LIBRARY})
  if(NOT TARGET EfgCHOLMOD::CHOLMOD)
    add_library(EfgCHOLMOD::CHOLMOD INTERFACE IMPORTED)
    set_target_properties(EfgCHOLMOD::CHOLMOD PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${EfgCHOLMOD_INCLUDE_DIR}"
                                                         INTERFACE_LINK_LIBRARIES "${EfgCHOLMOD_LIBRARIES}")
  endif()
endif()
mark_as_advanced(EfgCHOLMOD_INCLUDE_DIR EfgCHOLMOD_LIBRARY EfgCHOLMOD_SUITESPARSECONFIG_LIBRARY)
