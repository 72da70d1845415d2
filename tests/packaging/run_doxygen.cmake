# Runs Doxygen on each of CONFIGS (a list of Doxyfiles); fails, showing the warnings, when one fails.
foreach(config IN LISTS CONFIGS)
  execute_process(COMMAND "${DOXYGEN}" "${config}" RESULT_VARIABLE rc ERROR_VARIABLE warnings)
  if(NOT rc EQUAL 0 OR warnings)
    message(FATAL_ERROR "doxygen ${config} (exit ${rc}):\n${warnings}")
  endif()
  message(STATUS "doxygen ${config}: no warnings")
endforeach()
