# Test helpers. Every test that needs a display, ranks or a server goes through
# Testing/Scripts/sortlast_run.py, which starts its own Xvfb / mpirun / pvserver,
# kills them afterwards and turns a hang into a failure (--timeout).
#
# Labels: "quick" (seconds, no MPI), "mpi", "slow"; `ctest -L quick` for a fast loop.

find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(SORTLAST_RUN "${Python3_EXECUTABLE}" "${CMAKE_CURRENT_LIST_DIR}/../Testing/Scripts/sortlast_run.py")
set(SORTLAST_TESTING_DIR "${CMAKE_CURRENT_LIST_DIR}/../Testing")
get_filename_component(SORTLAST_TESTING_DIR "${SORTLAST_TESTING_DIR}" ABSOLUTE)
find_program(SORTLAST_PVBATCH pvbatch REQUIRED)
find_program(SORTLAST_PVPYTHON pvpython REQUIRED)

# Environment every Python test sees: where the plugin is, the shared test
# helpers (Testing/Python/sortlast_testing.py), baselines, data and a temp dir.
function(_sortlast_test_env out)
  set(env
    "SORTLAST_PLUGIN=$<TARGET_FILE:SortLast>"
    "SORTLAST_BASELINE_DIR=${SORTLAST_TESTING_DIR}/Data/Baseline"
    "SORTLAST_DATA_DIR=${SORTLAST_TESTING_DIR}/Data"
    "SORTLAST_TEMP_DIR=${CMAKE_BINARY_DIR}/Testing/Temporary"
    "SORTLAST_BINARY_DIR=${CMAKE_BINARY_DIR}"
    "PYTHONPATH=${SORTLAST_TESTING_DIR}/Python")
  set(${out} "${env}" PARENT_SCOPE)
endfunction()

function(_sortlast_finish_test name labels timeout)
  _sortlast_test_env(env)
  if (NOT timeout)
    set(timeout 300)
  endif ()
  math(EXPR ctest_timeout "${timeout} + 30")
  set_tests_properties(${name} PROPERTIES
    LABELS "${labels}"
    TIMEOUT ${ctest_timeout}
    ENVIRONMENT "${env}")
endfunction()

# sortlast_add_core_test(NAME n SOURCES a.cxx ... LIBRARIES l ... [LABELS ...] [ARGS ...])
# A plain C++ test of a core library: no display, no MPI. Testing/Core/slCheck.h
# is on its include path.
function(sortlast_add_core_test)
  cmake_parse_arguments(a "" "NAME;TIMEOUT" "SOURCES;LIBRARIES;LABELS;ARGS" ${ARGN})
  add_executable(${a_NAME} ${a_SOURCES})
  target_link_libraries(${a_NAME} PRIVATE ${a_LIBRARIES})
  target_include_directories(${a_NAME} PRIVATE "${SORTLAST_TESTING_DIR}/Core")
  if (NOT a_LABELS)
    set(a_LABELS quick)
  endif ()
  set(timeout_ 120)
  if (a_TIMEOUT)
    set(timeout_ ${a_TIMEOUT})
  endif ()
  add_test(NAME core.${a_NAME} COMMAND ${SORTLAST_RUN} --timeout ${timeout_} -- $<TARGET_FILE:${a_NAME}> ${a_ARGS})
  _sortlast_finish_test(core.${a_NAME} "${a_LABELS}" "${a_TIMEOUT}")
endfunction()

# sortlast_add_cxx_test(NAME n SOURCES a.cxx ... LIBRARIES l ... [NP p] [SUFFIX s] [LABELS ...] [ARGS ...])
# A C++ VTK test (e.g. vtkRegressionTestImage). Runs under Xvfb; under mpirun
# when NP is given. Gets -D <data> -T <temp> -V <baseline dir> like VTK's tests
# (the test picks its baseline file name itself). A second call with the same
# NAME reuses the executable; give it a SUFFIX to name the test apart.
function(sortlast_add_cxx_test)
  cmake_parse_arguments(a "" "NAME;NP;TIMEOUT;SUFFIX" "SOURCES;LIBRARIES;LABELS;ARGS" ${ARGN})
  if (NOT TARGET ${a_NAME})
    add_executable(${a_NAME} ${a_SOURCES})
    target_link_libraries(${a_NAME} PRIVATE ${a_LIBRARIES})
  endif ()
  set(mpi)
  set(tname cxx.${a_NAME})
  if (a_NP)
    set(mpi --mpi ${a_NP})
    set(tname cxx.${a_NAME}.np${a_NP})
  endif ()
  if (a_SUFFIX)
    set(tname ${tname}.${a_SUFFIX})
  endif ()
  if (NOT a_TIMEOUT)
    set(a_TIMEOUT 300)
  endif ()
  add_test(NAME ${tname} COMMAND ${SORTLAST_RUN} --xvfb ${mpi} --timeout ${a_TIMEOUT} --
    $<TARGET_FILE:${a_NAME}> -D ${SORTLAST_TESTING_DIR}/Data -T ${CMAKE_BINARY_DIR}/Testing/Temporary
    -V ${SORTLAST_TESTING_DIR}/Data/Baseline ${a_ARGS})
  _sortlast_finish_test(${tname} "${a_LABELS}" "${a_TIMEOUT}")
endfunction()

# sortlast_add_pvbatch_test(NAME n SCRIPT s.py NP p [LABELS ...] [ARGS ...])
# mpirun -np p pvbatch s.py under Xvfb. The script loads the plugin with
# sortlast_testing.load_plugin().
function(sortlast_add_pvbatch_test)
  cmake_parse_arguments(a "" "NAME;SCRIPT;NP;TIMEOUT" "LABELS;ARGS" ${ARGN})
  if (NOT a_NP)
    set(a_NP 1)
  endif ()
  if (NOT a_TIMEOUT)
    set(a_TIMEOUT 300)
  endif ()
  set(tname pvbatch.${a_NAME}.np${a_NP})
  add_test(NAME ${tname} COMMAND ${SORTLAST_RUN} --xvfb --mpi ${a_NP} --timeout ${a_TIMEOUT} --
    ${SORTLAST_PVBATCH} --force-offscreen-rendering ${a_SCRIPT} ${a_ARGS})
  _sortlast_finish_test(${tname} "${a_LABELS};mpi" "${a_TIMEOUT}")
endfunction()

# sortlast_add_client_server_test(NAME n SCRIPT s.py NP p [LABELS ...] [ARGS ...])
# mpirun -np p pvserver on a free loopback port, then `pvpython s.py`; the
# script connects to localhost:$SORTLAST_SERVER_PORT.
function(sortlast_add_client_server_test)
  cmake_parse_arguments(a "" "NAME;SCRIPT;NP;TIMEOUT" "LABELS;ARGS" ${ARGN})
  if (NOT a_TIMEOUT)
    set(a_TIMEOUT 300)
  endif ()
  set(tname cs.${a_NAME}.np${a_NP})
  add_test(NAME ${tname} COMMAND ${SORTLAST_RUN} --xvfb --pvserver ${a_NP} --timeout ${a_TIMEOUT} --
    ${SORTLAST_PVPYTHON} --force-offscreen-rendering ${a_SCRIPT} ${a_ARGS})
  _sortlast_finish_test(${tname} "${a_LABELS};mpi" "${a_TIMEOUT}")
endfunction()
