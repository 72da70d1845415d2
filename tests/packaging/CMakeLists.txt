# Packaging: two translation units, the README example, and the three ways to consume efg.
# The tsan build runs tests/threads alone, so it builds none of these.
if(EFG_SANITIZE MATCHES "thread")
  return()
endif()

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
# The tutorials run in the Release build; the sanitizer build leaves them out (130 s of its
# compile time), since every call they make is also made by tests under the sanitizers.
if(NOT EFG_SANITIZE)
  efg_doc_example(tutorial_elasticity docs/tutorials/elasticity.md hdf5 vision)
  efg_doc_example(tutorial_snake docs/tutorials/snake.md vision)
endif()

# Every public header compiles on its own (it includes what it uses): bench/include_cost.sh at
# -fsyntax-only over all of include/efg, where every optional component's dependency is present.
# Once per CI run: not in the sanitizer builds, whose flags it does not use (about 85 s).
find_program(EFG_BASH bash)
if(EFG_BASH AND NOT EFG_SANITIZE AND TARGET efg_vision AND TARGET efg_hdf5 AND TARGET efg_cholmod
   AND TARGET efg_spectra AND TARGET efg_hypre)
  add_test(NAME packaging.headers_self_contained
           COMMAND ${EFG_BASH} ${PROJECT_SOURCE_DIR}/bench/include_cost.sh ${CMAKE_CURRENT_BINARY_DIR}/headers)
  set_tests_properties(packaging.headers_self_contained PROPERTIES ENVIRONMENT "EFG_SYNTAX_ONLY=1" TIMEOUT 900)
endif()

# packaging.help_<program>: every example and bench program's --help shows --out and --threads
# with their defaults and writes nothing; --threads 0 and an impossible --out are rejected
# (program_help.cmake). The programs are defined after tests/ (examples/, bench/), so the tests
# are added once the whole project has been read.
function(efg_add_program_help_tests)
  foreach(program mls_fit snake elasticity annulus lv_tracking)
    if(TARGET ${program})
      add_test(NAME packaging.help_${program}
               COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:${program}>
                       -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/tests/packaging/help_${program}
                       -P ${PROJECT_SOURCE_DIR}/tests/packaging/program_help.cmake)
    endif()
  endforeach()
  foreach(bench mls snake convergence gvf dynamics lv annulus large_deformation)
    if(TARGET bench_${bench})
      set(benchmark_flags OFF)
      if(bench STREQUAL "mls" OR bench STREQUAL "gvf")  # Google Benchmark programs
        set(benchmark_flags ON)
      endif()
      add_test(NAME packaging.help_bench_${bench}
               COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:bench_${bench}> -DBENCHMARK_FLAGS=${benchmark_flags}
                       -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/tests/packaging/help_bench_${bench}
                       -P ${PROJECT_SOURCE_DIR}/tests/packaging/program_help.cmake)
    endif()
  endforeach()
endfunction()
if(CMAKE_VERSION VERSION_GREATER_EQUAL 3.19)
  cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL efg_add_program_help_tests)
endif()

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
# documented functions of every header say what each parameter and the return value are
# (WARN_NO_PARAMDOC; run_doxygen.cmake). Not defined without Doxygen
# (cmake/efgReference.cmake says so at configure time), nor in sanitizer builds (no code runs).
if(DOXYGEN_FOUND AND NOT EFG_SANITIZE)
  set(_ref ${CMAKE_CURRENT_BINARY_DIR}/reference)
  efg_configure_doxyfile(${_ref}/Doxyfile ${_ref}/all NO FAIL_ON_WARNINGS)
  # Every header's documented functions say what each parameter and the return value are.
  file(GLOB_RECURSE _headers CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR}/include
       ${PROJECT_SOURCE_DIR}/include/efg/*.hpp)
  list(SORT _headers)
  set(_complete "")
  foreach(header IN LISTS _headers)
    string(APPEND _complete " ${PROJECT_SOURCE_DIR}/include/${header}")
  endforeach()
  file(WRITE ${_ref}/Doxyfile.complete "@INCLUDE = ${_ref}/Doxyfile\nINPUT = ${_complete}\n"
             "OUTPUT_DIRECTORY = ${_ref}/complete\nWARN_IF_UNDOCUMENTED = YES\nWARN_NO_PARAMDOC = YES\nWARN_AS_ERROR = NO\n")
  add_test(NAME packaging.reference
           COMMAND ${CMAKE_COMMAND} -DDOXYGEN=${DOXYGEN_EXECUTABLE}
                   -DSTRICT=${_ref}/Doxyfile -DPARAMS=${_ref}/Doxyfile.complete -P ${CMAKE_CURRENT_SOURCE_DIR}/run_doxygen.cmake)
endif()
