# Plain C++17 cores (namespace sortlast): no VTK or ParaView includes here, so
# they can be unit-tested and benchmarked on their own.
set(sortlast_filters_core_sources
  slDemoScene.cxx
  slSphereTessellation.cxx
  slMolecularSpheres.cxx
  slIsosurface.cxx
  slMarchingCubesTable.cxx)

add_library(SortLastFiltersCore STATIC ${sortlast_filters_core_sources})
target_include_directories(SortLastFiltersCore PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(SortLastFiltersCore PRIVATE $<$<CONFIG:Release>:-O3>)
find_package(Threads REQUIRED)
target_link_libraries(SortLastFiltersCore PUBLIC Threads::Threads)

if (BUILD_TESTING)
  add_subdirectory(Testing)
endif ()
