find_package(GTest REQUIRED)
include(GoogleTest)
option(EFG_PACKAGING_TESTS "Run the install / find_package / add_subdirectory tests" ON)

# Every tests/<area>/*_test.cpp is one test program; its tests are registered with ctest as
# <area>.<Suite>.<Test>. An area that needs an optional component is built only when that
# component exists, and links only that component.
add_library(efg_test_main STATIC support/test_main.cpp)
target_link_libraries(efg_test_main PUBLIC efg GTest::gtest GTest::gmock)
target_include_directories(efg_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
efg_strict(efg_test_main)

function(efg_add_test source)
  get_filename_component(name ${source} NAME_WE)
  get_filename_component(area ${source} DIRECTORY)
  get_filename_component(area ${area} NAME)
  set(target ${area}_${name})
  add_executable(${target} ${source})
  target_link_libraries(${target} PRIVATE efg_test_main ${ARGN})
  efg_strict(${target})
  gtest_discover_tests(${target} TEST_PREFIX "${area}." DISCOVERY_TIMEOUT 120
                       PROPERTIES ENVIRONMENT "EFG_TEST_DATA=${CMAKE_CURRENT_SOURCE_DIR}/data")
endfunction()

# area -> optional component it needs ("" for the core)
set(EFG_TEST_AREAS approx: geometry: integration: assembly: problem: solve: post: fem: stability: vision:vision
                   apps:vision io:hdf5 cholmod:cholmod
                   dynamics:spectra estimation:)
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
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*_test.cpp)
  foreach(source IN LISTS sources)
    efg_add_test(${source} ${libs})
  endforeach()
endforeach()

add_subdirectory(packaging)
