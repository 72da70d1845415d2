# The dependency probes of efg's optional components, shared by the build (efgComponents.cmake)
# and the installed package config (efgConfig.cmake), so both look for the same things.

set(EFG_KNOWN_COMPONENTS cholmod vision hdf5 spectra)

# efg_probe_component(<name> <found-var> <missing-var>): finds the dependency of component
# <name> quietly; <found-var> TRUE/FALSE, <missing-var> what is missing when FALSE.
macro(efg_probe_component _name _found _missing)
  set(${_found} FALSE)
  if("${_name}" STREQUAL "cholmod")
    find_package(EfgCHOLMOD QUIET)
    set(${_found} ${EfgCHOLMOD_FOUND})
    set(${_missing} "SuiteSparse CHOLMOD (cholmod.h and libcholmod; Debian: libsuitesparse-dev)")
  elseif("${_name}" STREQUAL "vision")
    find_package(OpenCV QUIET COMPONENTS core imgproc imgcodecs)
    set(${_found} ${OpenCV_FOUND})
    set(${_missing} "OpenCV core, imgproc and imgcodecs (Debian: libopencv-dev)")
  elseif("${_name}" STREQUAL "hdf5")
    find_package(EfgHDF5 QUIET)
    set(${_found} ${EfgHDF5_FOUND})
    set(${_missing} "the HDF5 C library (hdf5.h and libhdf5; Debian: libhdf5-dev)")
  elseif("${_name}" STREQUAL "spectra")
    find_package(spectra CONFIG QUIET)
    set(${_found} ${spectra_FOUND})
    set(${_missing} "Spectra's CMake package (Debian: libspectra-dev)")
  endif()
endmacro()
