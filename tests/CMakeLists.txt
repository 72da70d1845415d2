find_package(GTest REQUIRED)
include(GoogleTest)
option(EFG_PACKAGING_TESTS "Run the install / find_package / add_subdirectory tests" ON)

# Every tests/<area>/ is one test program, <area>_tests, built as one translation unit from its
# *_test.cpp files (CMake unity build): the files of an area instantiate the same kernels (MLS,
# assembler, Eigen's sparse code), and compiling them once per area instead of once per file is
# what keeps CI's two builds of the suite within its time on 2 cores. Its tests are registered
# with ctest as <area>.<Suite>.<Test>. An area that needs an optional component is built only when
# that component exists, and links only that component. Files of one area therefore share one
# namespace scope: helpers go in a namespace named after the file, suites have distinct names.
add_library(efg_test_main STATIC support/test_main.cpp)
target_link_libraries(efg_test_main PUBLIC efg GTest::gtest GTest::gmock)
target_include_directories(efg_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
efg_strict(efg_test_main)

option(EFG_TEST_UNITY "Compile each test area as one translation unit" ON)
option(EFG_UNIT_TESTS "Build the test programs of tests/<area>/ (OFF: the packaging tests only)" ON)

function(efg_add_test_area area)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*_test.cpp)
  if(NOT sources)
    return()
  endif()
  set(target ${area}_tests)
  add_executable(${target} ${sources})
  if(EFG_TEST_UNITY)
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
  endif()
  target_link_libraries(${target} PRIVATE efg_test_main ${ARGN})
  efg_strict(${target})
  if(EFG_SANITIZE AND area IN_LIST EFG_SANITIZED_O0_AREAS)
    target_compile_options(${target} PRIVATE -O0)  # after the build type's -O1: the last -O wins
  endif()
  gtest_discover_tests(${target} TEST_PREFIX "${area}." DISCOVERY_TIMEOUT 120
                       PROPERTIES ENVIRONMENT "EFG_TEST_DATA=${CMAKE_CURRENT_SOURCE_DIR}/data")
endfunction()

# Areas whose sanitizer build is bound by compiling, not by running: built at -O0 there.
# approx instantiates its typed tests over every basis x weight x shape; measured under
# ASan+UBSan on 2 cores, its one translation unit compiles in 224 s at -O0 against 1142 s at -O1
# with GCC (the critical path of CI's build), and with Clang 16 in 74 s at -O0 against more than
# 330 s at -O1 (stopped there); its 219 tests then run in 38 s. The other areas run Eigen's
# sparse kernels long enough that -O0 costs more at run time than it saves (assembly's first 30
# tests: 773 s at -O0), so they keep -O1.
set(EFG_SANITIZED_O0_AREAS approx CACHE STRING "Test areas compiled at -O0 in sanitizer builds")

# area -> optional component it needs ("" for the core)
set(EFG_TEST_AREAS approx: geometry: integration: assembly: solve: post: fem: stability: vision:vision
                   apps:vision io:hdf5 cholmod:cholmod hypre:hypre
                   dynamics:spectra estimation: problem: lv:)
# tests/threads runs the threaded paths under ThreadSanitizer: a TSan build (preset tsan) builds
# it alone, and other builds leave it out (its checks of thread-count independence are also in
# the areas above).
if(EFG_SANITIZE MATCHES "thread")
  set(EFG_TEST_AREAS threads:)
endif()
if(NOT EFG_UNIT_TESTS)
  set(EFG_TEST_AREAS "")
endif()
foreach(entry IN LISTS EFG_TEST_AREAS)
  string(REPLACE ":" ";" parts "${entry}:")
  list(GET parts 0 area)
  list(GET parts 1 component)
  set(libs "")
  if(component)
    if(NOT TARGET efg_${component})
      message(STATUS "efg tests: skipping tests/${area} (component ${component} not built)")
      continue()
    endif()
    set(libs efg_${component})
  endif()
  efg_add_test_area(${area} ${libs})
endforeach()
# tests/lv also checks Spectra's modes against the dense ones when the spectra component exists.
if(TARGET lv_tests AND TARGET efg_spectra)
  target_link_libraries(lv_tests PRIVATE efg_spectra)
  target_compile_definitions(lv_tests PRIVATE EFG_TEST_HAVE_SPECTRA=1)
endif()

# What efg writes opens in the tools people use: meshio and h5py read back a node file and a time
# series (a small writer, then tests/io/meshio_round_trip.py in a venv made once in the build).
if(TARGET io_tests)
  add_executable(io_write_samples io/write_samples.cpp)
  target_link_libraries(io_write_samples PRIVATE efg_hdf5)
  efg_strict(io_write_samples)
  add_test(NAME io.meshio_round_trip
           COMMAND ${CMAKE_COMMAND} -DWRITER=$<TARGET_FILE:io_write_samples>
                   -DSCRIPT=${CMAKE_CURRENT_SOURCE_DIR}/io/meshio_round_trip.py
                   -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/meshio -P ${CMAKE_CURRENT_SOURCE_DIR}/io/meshio_round_trip.cmake)
  set_tests_properties(io.meshio_round_trip PROPERTIES TIMEOUT 600)
endif()

add_subdirectory(packaging)
