# Tests of SortLast::Rendering through VTK (C++ regression tests, under mpirun
# where parallel) and pvbatch. Plain core tests are in Core/Testing. This
# directory is added by vtk_module_build only when the module is built.
set(py "${CMAKE_CURRENT_SOURCE_DIR}/Python")
set(cxx "${CMAKE_CURRENT_SOURCE_DIR}/Cxx")

# vtkSortLastRenderPass in plain VTK over MPI: one baseline for every rank count.
foreach (np 1 2 3 4 7)
  sortlast_add_cxx_test(NAME TestSortLastRenderPass SOURCES ${cxx}/TestSortLastRenderPass.cxx
    LIBRARIES SortLast::Rendering VTK::ParallelMPI VTK::TestingRendering VTK::FiltersSources
      VTK::RenderingOpenGL2 VTK::mpi
    NP ${np} LABELS mpi)
endforeach ()
sortlast_add_cxx_test(NAME TestSortLastRenderPass NP 4 SUFFIX emptyroot
  ARGS --empty-root --algorithm 1 --sparse 0 LABELS mpi)
# The composite into OpenGL: UPLOAD against SHADER, gradient background.
sortlast_add_cxx_test(NAME TestSortLastRenderPass NP 2 SUFFIX drawmethods
  ARGS --draw-methods LABELS mpi)
sortlast_add_cxx_test(NAME TestSortLastRenderPass NP 2 SUFFIX drawmethods.stencil
  ARGS --draw-methods --stencil LABELS mpi)

# vtkSortLastCompositor over MPI against the serial reference (no display needed).
foreach (np 1 2 3 4 7)
  sortlast_add_cxx_test(NAME TestSortLastCompositor SOURCES ${cxx}/TestSortLastCompositor.cxx
    LIBRARIES SortLast::Rendering VTK::ParallelMPI VTK::mpi
    NP ${np} TIMEOUT 120 LABELS mpi)
endforeach ()
target_include_directories(TestSortLastCompositor PRIVATE
  "${CMAKE_CURRENT_SOURCE_DIR}/../Core/Testing")

# vtkSortLastRasterizer vs VTK's OpenGL (llvmpipe) render, a baseline image, adapter edge cases.
set(_sl_raster_libs SortLast::Rendering VTK::RenderingOpenGL2 VTK::FiltersSources VTK::FiltersCore
  VTK::FiltersGeneral VTK::IOImage VTK::RenderingCore)
sortlast_add_cxx_test(NAME TestSortLastRasterizer SOURCES ${cxx}/TestSortLastRasterizer.cxx
  LIBRARIES ${_sl_raster_libs} SUFFIX compare ARGS compare TIMEOUT 120 LABELS quick)
sortlast_add_cxx_test(NAME TestSortLastRasterizer SUFFIX baseline ARGS baseline TIMEOUT 120 LABELS quick)
sortlast_add_cxx_test(NAME TestSortLastRasterizer SUFFIX api ARGS api TIMEOUT 120 LABELS quick)
# Benchmark driver for Benchmarks/rasterizer_benchmark.sh (not a test).
add_executable(rasterizer_benchmark ${CMAKE_SOURCE_DIR}/Benchmarks/rasterizer_benchmark.cxx)
target_link_libraries(rasterizer_benchmark PRIVATE ${_sl_raster_libs} SortLastFiltersCore)

# Driver of Benchmarks/compositor_benchmark.sh (not a test): ours vs IceT vs the MPI limit.
if (TARGET ParaView::icet)
  add_executable(compositor_bench ${CMAKE_SOURCE_DIR}/Benchmarks/compositor_bench.cxx)
  target_link_libraries(compositor_bench PRIVATE SortLast::Rendering SortLastFiltersCore
    VTK::ParallelMPI VTK::mpi ParaView::icet)
  set_target_properties(compositor_bench PROPERTIES ENABLE_EXPORTS ON
    RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
endif ()
