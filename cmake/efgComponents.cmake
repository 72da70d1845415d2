# Optional components of efg. Each is an INTERFACE target efg::<name> that adds one dependency
# to efg::efg; only the headers of that component include the dependency.
#   cholmod  SuiteSparse CHOLMOD (efg/solve/cholmod.hpp)
#   vision   OpenCV core, imgproc, imgcodecs (efg/vision/*.hpp)
#   hdf5     HDF5 C library (efg/io/hdf5.hpp)
#   spectra  Spectra, header-only sparse eigensolvers (efg/dynamics/sparse_modes.hpp)
#   hypre    hypre's BoomerAMG and PCG with MPI (efg/solve/hypre.hpp)
# EFG_WITH_<NAME> = AUTO (default: build it when its dependency is found), ON (required: a
# missing dependency stops the configure) or OFF. EFG_COMPONENTS lists the components defined.
# The probes (efgProbeComponents.cmake) are shared with the installed package config.

include(${CMAKE_CURRENT_LIST_DIR}/efgProbeComponents.cmake)

macro(efg_define_components)
  set(EFG_COMPONENTS "")
  set(_efg_links_cholmod EfgCHOLMOD::CHOLMOD)
  set(_efg_links_vision opencv_core opencv_imgproc opencv_imgcodecs)
  set(_efg_links_hdf5 EfgHDF5::HDF5)
  set(_efg_links_spectra Spectra::Spectra)
  set(_efg_links_hypre EfgHYPRE::HYPRE)
  foreach(_efg_c IN LISTS EFG_KNOWN_COMPONENTS)
    string(TOUPPER "${_efg_c}" _efg_C)
    set(EFG_WITH_${_efg_C} AUTO CACHE STRING "Build the efg::${_efg_c} component: AUTO (if found), ON (required) or OFF")
    set_property(CACHE EFG_WITH_${_efg_C} PROPERTY STRINGS AUTO ON OFF)
    string(TOUPPER "${EFG_WITH_${_efg_C}}" _efg_with)
    if(NOT _efg_with MATCHES "^(AUTO|ON|OFF|TRUE|FALSE|YES|NO|1|0)$")
      message(FATAL_ERROR "EFG_WITH_${_efg_C} = '${EFG_WITH_${_efg_C}}'; expected AUTO, ON or OFF")
    endif()
    if(NOT _efg_with MATCHES "^(OFF|FALSE|NO|0)$")
      efg_probe_component(${_efg_c} _efg_found _efg_missing)
      if(_efg_found)
        add_library(efg_${_efg_c} INTERFACE)
        target_link_libraries(efg_${_efg_c} INTERFACE efg ${_efg_links_${_efg_c}})
        set_target_properties(efg_${_efg_c} PROPERTIES EXPORT_NAME ${_efg_c})
        add_library(efg::${_efg_c} ALIAS efg_${_efg_c})
        list(APPEND EFG_COMPONENTS ${_efg_c})
      elseif(_efg_with STREQUAL "AUTO")
        message(STATUS "efg: component ${_efg_c} not built: ${_efg_missing} not found")
      else()
        message(FATAL_ERROR "efg: EFG_WITH_${_efg_C} = ${EFG_WITH_${_efg_C}} asks for the ${_efg_c} component, "
                            "but ${_efg_missing} was not found (set EFG_WITH_${_efg_C}=AUTO to build without it)")
      endif()
    endif()
  endforeach()
  message(STATUS "efg components: ${EFG_COMPONENTS}")
endmacro()

# efg_component_libraries(<out> <what> [component...]): <out> = the targets efg_<component> of
# the components a program of efg's needs, or "SKIP" (with a message naming <what> and the
# missing component) when one of them is not built.
function(efg_component_libraries out what)
  set(libs "")
  foreach(component IN LISTS ARGN)
    if(NOT TARGET efg_${component})
      message(STATUS "efg: skipping ${what} (component ${component} not built)")
      set(${out} SKIP PARENT_SCOPE)
      return()
    endif()
    list(APPEND libs efg_${component})
  endforeach()
  set(${out} "${libs}" PARENT_SCOPE)
endfunction()
