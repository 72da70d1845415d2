# Checks a program's command line (issue 12), in an empty working folder WORK_DIR:
#   PROGRAM --help             exits 0, names --out and --threads with their defaults (and, with
#                              BENCHMARK_FLAGS=ON, says the --benchmark_* flags are passed on),
#                              and creates nothing;
#   PROGRAM --threads 0        exits non-zero naming --threads and the value 0, creating nothing;
#   PROGRAM --out <file>/sub   exits non-zero saying the folder cannot be created.
cmake_minimum_required(VERSION 3.16)
file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}")

function(run)
  execute_process(COMMAND "${PROGRAM}" ${ARGN} WORKING_DIRECTORY "${WORK_DIR}" RESULT_VARIABLE rc OUTPUT_VARIABLE out
                  ERROR_VARIABLE err TIMEOUT 60)
  set(run_rc "${rc}" PARENT_SCOPE)
  set(run_log "${out}\n${err}" PARENT_SCOPE)
endfunction()

function(expect_nothing_written what)
  file(GLOB_RECURSE written LIST_DIRECTORIES true RELATIVE "${WORK_DIR}" "${WORK_DIR}/*")
  if(written)
    message(FATAL_ERROR "${what} wrote into the working folder: ${written}")
  endif()
endfunction()

run(--help)
if(NOT run_rc EQUAL 0)
  message(FATAL_ERROR "--help exited with ${run_rc}:\n${run_log}")
endif()
# CLI11 shows a default as "=<value>" after the option's type.
foreach(pattern "--out TEXT[^\n]*=\\." "--threads INT[^\n]*=1")
  if(NOT run_log MATCHES "${pattern}")
    message(FATAL_ERROR "--help does not show '${pattern}':\n${run_log}")
  endif()
endforeach()
if(BENCHMARK_FLAGS AND NOT run_log MATCHES "--benchmark_[^\n]*passed on")
  message(FATAL_ERROR "--help does not say that the --benchmark_* flags are passed on:\n${run_log}")
endif()
expect_nothing_written("--help")

run(--threads 0)
if(run_rc EQUAL 0 OR NOT run_log MATCHES "--threads[^\n]*0")
  message(FATAL_ERROR "--threads 0 was not rejected with a message naming it (exit ${run_rc}):\n${run_log}")
endif()
expect_nothing_written("--threads 0")

file(WRITE "${WORK_DIR}/a_file" "")
run(--out a_file/folder)
if(run_rc EQUAL 0 OR NOT run_log MATCHES "cannot create the folder 'a_file/folder'")
  message(FATAL_ERROR "--out under a file did not fail with a message naming the folder (exit ${run_rc}):\n${run_log}")
endif()
message(STATUS "${PROGRAM}: --help, --threads 0 and an impossible --out behave")
