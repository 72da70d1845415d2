find_package(GTest REQUIRED)
include(GoogleTest)
option(EFG_PACKAGING_TESTS "Run the install / find_package / add_subdirectory tests" ON)

# Every tests/<area>/*_test.cpp is one test program; its tests are registered with ctest.
add_library(efg_test_main STATIC support/test_main.cpp)
target_link_libraries(efg_test_main PUBLIC efg GTest::gtest GTest::gmock)
target_include_directories(efg_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
efg_strict(efg_test_main)

function(efg_add_test source)
  get_filename_component(name ${source} NAME_WE)
  get_filename_component(area ${source} DIRECTORY)
  get_filename_component(area ${area} NAME)
  set(target ${area}_${name})
  add_executable(${target} ${source} ${ARGN})
  target_link_libraries(${target} PRIVATE efg_test_main)
  efg_strict(${target})
  gtest_discover_tests(${target} TEST_PREFIX "${area}." DISCOVERY_TIMEOUT 120)
endfunction()

file(GLOB EFG_CORE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/approx/*_test.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/stability/*_test.cpp)
foreach(source IN LISTS EFG_CORE_TESTS)
  efg_add_test(${source})
endforeach()

add_subdirectory(packaging)
