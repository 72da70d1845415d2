# Runs Doxygen on the Doxyfile STRICT, where any warning fails, and on PARAMS, where only the
# warnings about parameters and return values fail: Doxygen reports those only together with
# undocumented members (WARN_NO_PARAMDOC needs WARN_IF_UNDOCUMENTED), which are not errors here.
execute_process(COMMAND "${DOXYGEN}" "${STRICT}" RESULT_VARIABLE rc ERROR_VARIABLE warnings)
if(NOT rc EQUAL 0 OR warnings)
  message(FATAL_ERROR "doxygen ${STRICT} (exit ${rc}):\n${warnings}")
endif()
execute_process(COMMAND "${DOXYGEN}" "${PARAMS}" RESULT_VARIABLE rc ERROR_VARIABLE warnings)
string(REGEX MATCHALL "[^\n]*(parameters of member|return type of member|parameter '|error:)[^\n]*" missing "${warnings}")
if(NOT rc EQUAL 0 OR missing)
  string(REPLACE ";" "\n" missing "${missing}")
  message(FATAL_ERROR "doxygen ${PARAMS} (exit ${rc}): undocumented parameters or return values\n${missing}")
endif()
message(STATUS "doxygen: no documentation errors; every parameter and return value documented in ${PARAMS}")
