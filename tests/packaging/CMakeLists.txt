# Packaging: two translation units, the README example, and the three ways to consume efg.

# Two translation units that include the same headers link into one program (no ODR clash).
add_executable(packaging_two_tu two_tu_main.cpp two_tu_other.cpp)
target_link_libraries(packaging_two_tu PRIVATE efg)
efg_strict(packaging_two_tu)
add_test(NAME packaging.two_translation_units COMMAND packaging_two_tu)

# efg_doc_example(<test> <markdown> [component...]): the first ```cpp block of a document is
# compiled and run as it stands (in its own working folder), linking the components it names;
# skipped when one of them is not built.
function(efg_doc_example test markdown)
  efg_component_libraries(libs "${test}" ${ARGN})
  if(libs STREQUAL "SKIP")
    return()
  endif()
  file(READ "${PROJECT_SOURCE_DIR}/${markdown}" text)
  string(REGEX MATCH "```cpp\n(.*)" tail "${text}")
  string(FIND "${CMAKE_MATCH_1}" "```" end)
  if(end LESS 0)
    message(FATAL_ERROR "${markdown}: no ```cpp block found for the test ${test}")
  endif()
  string(SUBSTRING "${CMAKE_MATCH_1}" 0 ${end} code)
  file(GENERATE OUTPUT "${CMAKE_CURRENT_BINARY_DIR}/${test}.cpp" CONTENT "${code}")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/${markdown}")
  add_executable(packaging_${test} "${CMAKE_CURRENT_BINARY_DIR}/${test}.cpp")
  target_link_libraries(packaging_${test} PRIVATE efg ${libs})
  efg_strict(packaging_${test})
  file(MAKE_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}/${test}_run")
  add_test(NAME packaging.${test} COMMAND packaging_${test} WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}/${test}_run")
endfunction()

efg_doc_example(readme_example README.md)
efg_doc_example(tutorial_elasticity docs/tutorials/elasticity.md hdf5 vision)
efg_doc_example(tutorial_snake docs/tutorials/snake.md vision)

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

# The API reference builds without a warning (a @param naming no parameter, an unknown command,
# broken markup: Doxygen's WARN_IF_DOC_ERROR and WARN_IF_INCOMPLETE_DOC, on by default), and the
# documented functions of the headers listed below say what every parameter and the return value
# are (WARN_NO_PARAMDOC; run_doxygen.cmake). Not defined without Doxygen (cmake/efgReference.cmake).
if(DOXYGEN_FOUND)
  set(_ref ${CMAKE_CURRENT_BINARY_DIR}/reference)
  efg_configure_doxyfile(${_ref}/Doxyfile ${_ref}/all NO FAIL_ON_WARNINGS)
  # Headers whose documented functions say what every parameter and the return value are.
  set(_complete_headers efg/approx/basis.hpp efg/approx/mls.hpp efg/approx/node_cloud.hpp efg/approx/periodic.hpp
                        efg/approx/shape_functions.hpp efg/approx/support.hpp efg/approx/weight.hpp
                        efg/apps/annulus.hpp efg/apps/lv_tracking.hpp efg/apps/ring_compression.hpp efg/apps/snake.hpp
                        efg/io/hdf5.hpp efg/io/xdmf.hpp efg/vision/gvf.hpp efg/vision/image.hpp efg/vision/metrics.hpp
                        efg/vision/phantoms.hpp efg/vision/ring_phantoms.hpp efg/vision/tag_detection.hpp
                        efg/vision/tagged_mri.hpp efg/fem/elasticity.hpp efg/fem/locate.hpp efg/fem/mesh.hpp
                        efg/fem/p1.hpp efg/fem/p2.hpp efg/fem/problems.hpp efg/fem/q4.hpp efg/fem/quadrature.hpp
                        efg/geometry/domain.hpp efg/geometry/node_generators.hpp efg/integration/boundary.hpp
                        efg/integration/gauss.hpp efg/integration/quadtree.hpp efg/post/exact_solutions.hpp
                        efg/post/fields.hpp efg/assembly/elasticity.hpp efg/assembly/lagrange.hpp
                        efg/assembly/material.hpp efg/assembly/nitsche.hpp efg/assembly/parallel.hpp
                        efg/assembly/penalty.hpp efg/assembly/sparsity.hpp efg/estimation/h_infinity.hpp
                        efg/estimation/kalman.hpp efg/estimation/smoother.hpp efg/dynamics/second_order.hpp
                        efg/problem/elasticity.hpp efg/solve/cholmod.hpp efg/solve/near_symmetric.hpp)
  set(_complete "")
  foreach(header IN LISTS _complete_headers)
    string(APPEND _complete " ${PROJECT_SOURCE_DIR}/include/${header}")
  endforeach()
  file(WRITE ${_ref}/Doxyfile.complete "@INCLUDE = ${_ref}/Doxyfile\nINPUT = ${_complete}\n"
             "OUTPUT_DIRECTORY = ${_ref}/complete\nWARN_IF_UNDOCUMENTED = YES\nWARN_NO_PARAMDOC = YES\nWARN_AS_ERROR = NO\n")
  add_test(NAME packaging.reference
           COMMAND ${CMAKE_COMMAND} -DDOXYGEN=${DOXYGEN_EXECUTABLE}
                   -DSTRICT=${_ref}/Doxyfile -DPARAMS=${_ref}/Doxyfile.complete -P ${CMAKE_CURRENT_SOURCE_DIR}/run_doxygen.cmake)
endif()
