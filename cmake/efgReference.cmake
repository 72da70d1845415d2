# efg's API reference: Doxygen over include/efg with docs/reference.md as the main page.
#   efg_reference   target writing <build>/reference/html (when Doxygen is found and efg is the
#                   top-level project)
#   efg_configure_doxyfile(<file> <output dir> <warn no paramdoc> <warn as error>)
#                   configures docs/Doxyfile.in; tests/packaging uses it for packaging.reference.
# Doxygen is optional: without it there is no target and no test, and the configure says so.
find_package(Doxygen QUIET)

function(efg_configure_doxyfile file output warn_no_paramdoc warn_as_error)
  set(EFG_REFERENCE_OUTPUT "${output}")
  set(EFG_REFERENCE_WARN_NO_PARAMDOC ${warn_no_paramdoc})
  set(EFG_REFERENCE_WARN_AS_ERROR ${warn_as_error})
  configure_file("${PROJECT_SOURCE_DIR}/docs/Doxyfile.in" "${file}" @ONLY)
endfunction()

if(NOT EFG_TOP_LEVEL)
  return()  # under add_subdirectory the parent project's documentation is its own business
endif()
if(DOXYGEN_FOUND)
  efg_configure_doxyfile("${PROJECT_BINARY_DIR}/reference/Doxyfile" "${PROJECT_BINARY_DIR}/reference" NO NO)
  add_custom_target(efg_reference
                    COMMAND "${DOXYGEN_EXECUTABLE}" "${PROJECT_BINARY_DIR}/reference/Doxyfile"
                    WORKING_DIRECTORY "${PROJECT_BINARY_DIR}/reference"
                    COMMENT "efg API reference: ${PROJECT_BINARY_DIR}/reference/html/index.html"
                    VERBATIM)
  message(STATUS "efg: API reference by Doxygen ${DOXYGEN_VERSION} (target efg_reference)")
else()
  message(STATUS "efg: Doxygen not found: no efg_reference target and no packaging.reference test")
endif()
