# Packaging: two translation units, the README example, and the three ways to consume efg.

# Two translation units that include the same headers link into one program (no ODR clash).
add_executable(packaging_two_tu two_tu_main.cpp two_tu_other.cpp)
target_link_libraries(packaging_two_tu PRIVATE efg)
efg_strict(packaging_two_tu)
add_test(NAME packaging.two_translation_units COMMAND packaging_two_tu)

# The first ```cpp block of README.md is compiled and run as it stands.
file(READ "${PROJECT_SOURCE_DIR}/README.md" EFG_README)
string(REGEX MATCH "```cpp\n(.*)" _readme_tail "${EFG_README}")
string(FIND "${CMAKE_MATCH_1}" "```" _end)
if(_end LESS 0)
  message(FATAL_ERROR "README.md: no ```cpp block found for the README example test")
endif()
string(SUBSTRING "${CMAKE_MATCH_1}" 0 ${_end} EFG_README_EXAMPLE)
file(GENERATE OUTPUT "${CMAKE_CURRENT_BINARY_DIR}/readme_example.cpp" CONTENT "${EFG_README_EXAMPLE}")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/README.md")
add_executable(packaging_readme_example "${CMAKE_CURRENT_BINARY_DIR}/readme_example.cpp")
target_link_libraries(packaging_readme_example PRIVATE efg)
efg_strict(packaging_readme_example)
add_test(NAME packaging.readme_example COMMAND packaging_readme_example)

if(EFG_PACKAGING_TESTS)
  set(_consumer_args -DEFG_SOURCE_DIR=${PROJECT_SOURCE_DIR} -DEFG_BUILD_DIR=${PROJECT_BINARY_DIR}
                     -DCONSUMER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer -DCMAKE_GENERATOR=${CMAKE_GENERATOR}
                     "-DCOMPONENTS=${EFG_COMPONENTS}")
  set(_packaging_tests "")
  foreach(mode find_package add_subdirectory unknown_component optional_missing required_missing with_missing pkg_config)
    add_test(NAME packaging.${mode}
             COMMAND ${CMAKE_COMMAND} ${_consumer_args} -DMODE=${mode} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/${mode}
                     -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
    list(APPEND _packaging_tests packaging.${mode})
  endforeach()
  set_tests_properties(${_packaging_tests} PROPERTIES TIMEOUT 600 RESOURCE_LOCK efg_install)
endif()
