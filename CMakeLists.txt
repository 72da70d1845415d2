cmake_minimum_required(VERSION 3.16)
project(efg VERSION 0.1.0 DESCRIPTION "Element-free Galerkin meshfree method for mechanics and vision" LANGUAGES CXX)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")

if(CMAKE_CURRENT_SOURCE_DIR STREQUAL CMAKE_SOURCE_DIR)
  set(EFG_TOP_LEVEL ON)
else()
  set(EFG_TOP_LEVEL OFF)
endif()
option(EFG_BUILD_TESTS "Build the efg tests" ${EFG_TOP_LEVEL})
option(EFG_BUILD_EXAMPLES "Build the efg examples" ${EFG_TOP_LEVEL})
option(EFG_BUILD_BENCH "Build the efg benchmarks" ${EFG_TOP_LEVEL})
# CI only checks that the examples and benchmarks compile; at -O0 that costs a fraction of -O3.
option(EFG_OPTIMIZE_PROGRAMS "Compile examples and benchmarks with the build type's optimisation (OFF: -O0)" ON)
option(EFG_WERROR "Treat warnings as errors in efg's own targets" ${EFG_TOP_LEVEL})
option(EFG_INSTALL "Generate efg's install rules (default: on only as the top-level project)" ${EFG_TOP_LEVEL})
set(EFG_SANITIZE "" CACHE STRING "Sanitizers for efg's own targets, e.g. address,undefined")

# ---- core: header-only, Eigen + nanoflann ------------------------------------------------
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nanoflann REQUIRED)
find_package(Threads REQUIRED)

add_library(efg INTERFACE)
add_library(efg::efg ALIAS efg)
target_include_directories(efg INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(efg INTERFACE cxx_std_17)
target_link_libraries(efg INTERFACE Eigen3::Eigen nanoflann::nanoflann Threads::Threads)

# ---- optional components: each is built when its dependency is found -----------------------
include(efgComponents)
efg_define_components()

# ---- project's own targets ----------------------------------------------------------------
include(efgWarnings)
include(efgReference)
if(EFG_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(EFG_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(EFG_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# ---- install and package ------------------------------------------------------------------
if(EFG_INSTALL)
  set(EFG_CMAKE_DIR "${CMAKE_INSTALL_DATADIR}/cmake/efg")
  install(DIRECTORY include/ DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}")
  install(TARGETS efg EXPORT efgTargets)
  install(EXPORT efgTargets NAMESPACE efg:: DESTINATION "${EFG_CMAKE_DIR}")
  foreach(component IN LISTS EFG_COMPONENTS)
    install(TARGETS efg_${component} EXPORT efg-${component}-targets)
    install(EXPORT efg-${component}-targets NAMESPACE efg:: DESTINATION "${EFG_CMAKE_DIR}")
  endforeach()
  configure_package_config_file(cmake/efgConfig.cmake.in "${CMAKE_CURRENT_BINARY_DIR}/efgConfig.cmake"
                                INSTALL_DESTINATION "${EFG_CMAKE_DIR}")
  write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/efgConfigVersion.cmake"
                                   COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
  install(FILES "${CMAKE_CURRENT_BINARY_DIR}/efgConfig.cmake" "${CMAKE_CURRENT_BINARY_DIR}/efgConfigVersion.cmake"
                cmake/FindEfgCHOLMOD.cmake cmake/FindEfgHDF5.cmake cmake/FindEfgHYPRE.cmake
                cmake/efgProbeComponents.cmake
          DESTINATION "${EFG_CMAKE_DIR}")
  # pkg-config for the core (header-only: include paths and Eigen; the components need CMake).
  configure_file(cmake/efg.pc.in "${CMAKE_CURRENT_BINARY_DIR}/efg.pc" @ONLY)
  install(FILES "${CMAKE_CURRENT_BINARY_DIR}/efg.pc" DESTINATION "${CMAKE_INSTALL_DATADIR}/pkgconfig")
  install(FILES LICENSE DESTINATION "${CMAKE_INSTALL_DATADIR}/doc/efg")
endif()
