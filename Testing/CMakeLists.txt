# Tests that cross modules: pvbatch scripts under mpirun, client-server runs,
# C++ VTK regression tests. Core unit tests live beside their cores.
set(py "${CMAKE_CURRENT_SOURCE_DIR}/Python")

foreach (np 1 2 3 4)
  sortlast_add_pvbatch_test(NAME DemoScene SCRIPT ${py}/TestDemoScene.py NP ${np} LABELS quick)
endforeach ()
sortlast_add_client_server_test(NAME DemoScene SCRIPT ${py}/TestDemoScene.py NP 2 LABELS quick)

# Module tests (Filters/Testing, Rendering/Testing, Views/Testing) live beside
# their modules, as in VTK; vtk_module_build adds those directories itself.
