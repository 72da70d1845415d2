# ctest io.meshio_round_trip: writes sample files with WRITER, then reads them with meshio and h5py
# (SCRIPT). Python: Debian's python3 with python3-h5py, and meshio (pinned) from PyPI in a venv that
# sees the system packages, made once under WORK_DIR.
cmake_minimum_required(VERSION 3.16)
function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}\n${err}")
  endif()
  message(STATUS "${what}: ${out}")
endfunction()
set(meshio_version 5.3.5)
set(venv "${WORK_DIR}/venv")
if(NOT EXISTS "${venv}/bin/python")
  run("python3 -m venv" /usr/bin/python3 -m venv --system-site-packages "${venv}")
endif()
execute_process(COMMAND "${venv}/bin/python" -c "import h5py, meshio; assert meshio.__version__ == '${meshio_version}'"
                RESULT_VARIABLE have OUTPUT_QUIET ERROR_QUIET)
if(NOT have EQUAL 0)
  run("pip install meshio==${meshio_version}" "${venv}/bin/python" -m pip install --quiet --disable-pip-version-check
      "meshio==${meshio_version}")
endif()
file(REMOVE_RECURSE "${WORK_DIR}/out")
run("writing the samples" "${WRITER}" "${WORK_DIR}/out")
run("reading them with meshio and h5py" "${venv}/bin/python" "${SCRIPT}" "${WORK_DIR}/out")
