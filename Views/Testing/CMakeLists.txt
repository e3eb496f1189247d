# SortLastRenderView in pvbatch at every rank count, in client-server mode,
# and in the Qt client (GUI smoke test).
set(py "${CMAKE_CURRENT_SOURCE_DIR}/Python")

# 7 ranks (oversubscribed): an odd count that is not a power of two.
foreach (np 1 2 3 4 7)
  sortlast_add_pvbatch_test(NAME SortLastRenderView SCRIPT ${py}/TestSortLastRenderView.py
    NP ${np} LABELS slow TIMEOUT 400)
endforeach ()
# pvserver on 2, 3 and 4 ranks (4 oversubscribed) with a pvpython client.
foreach (np 2 3 4)
  sortlast_add_client_server_test(NAME SortLastRenderView SCRIPT ${py}/TestSortLastRenderView.py
    NP ${np} LABELS slow TIMEOUT 400)
endforeach ()

# Hardware selection compared with the stock view's, on 1 to 4 ranks.
foreach (np 1 2 3 4)
  sortlast_add_pvbatch_test(NAME SortLastSelection SCRIPT ${py}/TestSortLastSelection.py
    NP ${np} LABELS slow)
endforeach ()
sortlast_add_client_server_test(NAME SortLastSelection SCRIPT ${py}/TestSortLastSelection.py
  NP 2 LABELS slow)

# IceT takes no part in the SortLast view's frames: its compositing entry
# points are replaced by a tripwire that exits the process. The stock view
# under the same wire must trip (WILL_FAIL), or the check proves nothing.
add_library(slIceTTripwire MODULE Cxx/slIceTTripwire.c)
foreach (mode sortlast stock)
  sortlast_add_pvbatch_test(NAME NoIceT.${mode} SCRIPT ${py}/TestSortLastNoIceT.py NP 2
    ARGS ${mode} LABELS quick)
  set_property(TEST pvbatch.NoIceT.${mode}.np2 APPEND PROPERTY
    ENVIRONMENT "LD_PRELOAD=$<TARGET_FILE:slIceTTripwire>")
endforeach ()
set_tests_properties(pvbatch.NoIceT.stock.np2 PROPERTIES WILL_FAIL TRUE)

# The Qt client loads the plugin, creates the view, saves a screenshot.
find_program(SORTLAST_PARAVIEW paraview)
if (SORTLAST_PARAVIEW)
  add_test(NAME gui.SortLastRenderView COMMAND ${SORTLAST_RUN} --xvfb --timeout 240 --
    ${Python3_EXECUTABLE} ${SORTLAST_TESTING_DIR}/Scripts/run_gui_test.py --
    ${SORTLAST_PARAVIEW} --dr --script=${py}/TestSortLastGUI.py --exit)
  _sortlast_finish_test(gui.SortLastRenderView "slow" 240)
  # The same script in the Qt client connected to a 2-rank pvserver.
  add_test(NAME gui.cs.SortLastRenderView.np2 COMMAND ${SORTLAST_RUN} --xvfb --pvserver 2
    --timeout 240 -- ${Python3_EXECUTABLE} ${SORTLAST_TESTING_DIR}/Scripts/run_gui_test.py --
    ${SORTLAST_PARAVIEW} --dr --server-url=cs://localhost:{port} --script=${py}/TestSortLastGUI.py
    --exit)
  _sortlast_finish_test(gui.cs.SortLastRenderView.np2 "slow;mpi" 240)
else ()
  message(STATUS "SortLast: no paraview client found; GUI smoke test not added")
endif ()
