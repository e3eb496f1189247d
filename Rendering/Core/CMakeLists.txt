# Plain C++17 cores (namespace sortlast): the rasterizer and the compositor.
# No VTK, ParaView or MPI includes here; a communicator interface lets the
# compositor run over MPI (adapter in Rendering/) or threads (tests).
set(sortlast_rendering_core_sources
  slImage.cxx
  slLargeBuffer.cxx
  slCommunicator.cxx
  slCompositor.cxx
  slCompositePairwiseTree.cxx
  slCompositeBinarySwap.cxx
  slCompositeDynamicPairing.cxx
  slCompositeDirectSend.cxx
  slSparseImage.cxx
  slZMerge.cxx
  slRasterTransform.cxx
  slRasterClip.cxx
  slRasterShade.cxx
  slRasterizer.cxx
  slClosedSurface.cxx
  slTriangleBalance.cxx)

add_library(SortLastRenderingCore STATIC ${sortlast_rendering_core_sources})
target_include_directories(SortLastRenderingCore PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(SortLastRenderingCore PRIVATE $<$<CONFIG:Release>:-O3>)
find_package(Threads REQUIRED)
target_link_libraries(SortLastRenderingCore PUBLIC Threads::Threads)

if (BUILD_TESTING)
  add_subdirectory(Testing)
endif ()
