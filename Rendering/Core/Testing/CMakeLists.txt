sortlast_add_core_test(NAME TestImage
  SOURCES TestImage.cxx
  LIBRARIES SortLastRenderingCore)

sortlast_add_core_test(NAME TestCompositor
  SOURCES TestCompositor.cxx
  LIBRARIES SortLastRenderingCore
  TIMEOUT 240)
# The same binary with 8192 x 8192 images at P = 2 (about 5 GB of memory).
add_test(NAME core.TestCompositorLarge
  COMMAND ${SORTLAST_RUN} --timeout 240 -- $<TARGET_FILE:TestCompositor> large)
_sortlast_finish_test(core.TestCompositorLarge "slow" 240)

# Rasterizer core: coverage vs an exact integer reference, watertightness,
# clipping / guard band / depth / 1e7 offset / lighting vs analytic references.
sortlast_add_core_test(NAME TestRasterCoverage
  SOURCES TestRasterCoverage.cxx
  LIBRARIES SortLastRenderingCore)
sortlast_add_core_test(NAME TestRasterClip
  SOURCES TestRasterClip.cxx
  LIBRARIES SortLastRenderingCore)
# The chunk depth test (whole chunks skipped behind the HiZ tiles): same
# images with it on and off, footprints against brute force.
sortlast_add_core_test(NAME TestRasterChunkDepth
  SOURCES TestRasterChunkDepth.cxx
  LIBRARIES SortLastRenderingCore)

# Back faces of closed convex meshes culled as hidden: the classification
# against known meshes, the same depth (and colour but at exact ties) with
# it on and off, nothing culled where back faces can be seen.
sortlast_add_core_test(NAME TestRasterHiddenBackfaces
  SOURCES TestRasterHiddenBackfaces.cxx
  LIBRARIES SortLastRenderingCore)

# The rasterizer's large-array storage (slLargeBuffer): alignment, reuse,
# huge-page advice, and that the rasterizer's vertex arrays use it.
sortlast_add_core_test(NAME TestRasterLargeBuffer
  SOURCES TestRasterLargeBuffer.cxx
  LIBRARIES SortLastRenderingCore)

# Load balancing: plan, exchange over threads, flattening, against brute force.
sortlast_add_core_test(NAME TestTriangleBalance
  SOURCES TestTriangleBalance.cxx
  LIBRARIES SortLastRenderingCore)
