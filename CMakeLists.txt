cmake_minimum_required(VERSION 3.13)
# C is needed: the HDF5 finder pulled in by ParaView's config try-compiles C.
project(SortLast VERSION 0.1.0 LANGUAGES C CXX)

if (NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  # Debian's ParaView is built -O0; our own code must not be.
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif ()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
# A loadable plugin is a shared library; the cores stay static (linked in).
option(BUILD_SHARED_LIBS "Build shared libraries" ON)

find_package(ParaView 5.11 REQUIRED)
find_package(MPI REQUIRED COMPONENTS C)

include(CTest)
include(GNUInstallDirs)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_BINDIR}")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}")
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}")

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(SortLastTesting)

# Plain C++ cores: no VTK, no ParaView; unit-tested on their own.
add_subdirectory(Filters/Core)
add_subdirectory(Rendering/Core)

paraview_plugin_scan(
  PLUGIN_FILES      "${CMAKE_CURRENT_SOURCE_DIR}/Plugin/paraview.plugin"
  PROVIDES_PLUGINS  plugins
  ENABLE_BY_DEFAULT ON)
paraview_plugin_build(
  RUNTIME_DESTINATION "${CMAKE_INSTALL_BINDIR}"
  LIBRARY_DESTINATION "${CMAKE_INSTALL_LIBDIR}"
  LIBRARY_SUBDIRECTORY "paraview-${ParaView_VERSION_MAJOR}.${ParaView_VERSION_MINOR}/plugins"
  PLUGINS_FILE_NAME "sortlast.plugins.xml"
  TARGET SortLast::plugins
  PLUGINS ${plugins})

if (BUILD_TESTING)
  add_subdirectory(Testing)
endif ()
