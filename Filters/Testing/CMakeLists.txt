# Tests of SortLast::Filters through VTK / ParaView (pvbatch). Plain core tests
# are in Core/Testing. Helpers: cmake/SortLastTesting.cmake.
set(py "${CMAKE_CURRENT_SOURCE_DIR}/Python")
set(cxx "${CMAKE_CURRENT_SOURCE_DIR}/Cxx")
