# Tests of SortLast::Rendering through VTK (C++ regression tests, under mpirun
# where parallel) and pvbatch. Plain core tests are in Core/Testing.
set(py "${CMAKE_CURRENT_SOURCE_DIR}/Python")
set(cxx "${CMAKE_CURRENT_SOURCE_DIR}/Cxx")
