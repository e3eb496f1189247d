sortlast_add_core_test(NAME TestDemoScene
  SOURCES TestDemoScene.cxx
  LIBRARIES SortLastFiltersCore)
sortlast_add_core_test(NAME TestSphereTessellation
  SOURCES TestSphereTessellation.cxx
  LIBRARIES SortLastFiltersCore)
sortlast_add_core_test(NAME TestMolecularSpheres
  SOURCES TestMolecularSpheres.cxx
  LIBRARIES SortLastFiltersCore)
sortlast_add_core_test(NAME TestIsosurface
  SOURCES TestIsosurface.cxx
  LIBRARIES SortLastFiltersCore)
# Benchmark driver for Benchmarks/isosurface_benchmark.sh (not a test).
add_executable(isosurface_core_bench ${CMAKE_SOURCE_DIR}/Benchmarks/isosurface_core_bench.cxx)
target_link_libraries(isosurface_core_bench PRIVATE SortLastFiltersCore)
sortlast_add_core_test(NAME TestIsosurfaceAccuracy
  SOURCES TestIsosurfaceAccuracy.cxx
  LIBRARIES SortLastFiltersCore)
