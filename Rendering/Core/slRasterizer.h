// SortLast rasterizer core: the frame driver and the pixel loop.
//
// Rasterizer::Render turns a RasterScene (slRasterScene.h) into an
// ImageRGBAZ (slImage.h: RGBA8 + float32 window depth, rows bottom first,
// depth 1 and RGBA 0 where nothing was drawn), running the stages in order:
//   transform  slRasterTransform: vertices to clip space, outcodes, snapping,
//              whole-mesh trivial reject; 8 vertices per step in AVX-512
//              when the CPU has it                          (parallel over vertex chunks)
//   shade      slRasterShade: per-vertex lighting (Gouraud), 16 vertices per
//              step in AVX-512                              (parallel over vertex chunks)
//   setup +    fused, no setup record is stored: per triangle, early reject
//   raster     (NaN, outside, zero area, facing, no pixel centre in the box)
//              before reading anything else, clip (slRasterClip), setup
//              (slRasterSetup: winding, box, depth plane), then at once the
//              pixels: edge functions in int64 on the 8-bit fixed-point grid
//              (int32 for triangles within 64 pixels: 8-lane AVX2 rows or
//              16-lane AVX-512 blocks of 4x4 / 8x2 / 16x1 pixels, else 64-bit
//              coverage masks), top-left fill rule, z-buffer (GL_LEQUAL, like
//              VTK), colour interpolation perspective-correct (screen-linear
//              when 1/w varies by < 0.5 % over the triangle)
//              With AVX-512, Gouraud frames set up 16 triangles at a time
//              (those needing no clipping, within 64 pixels: the same
//              operations in the same order as the scalar setup, double
//              lanes for the depth plane) and skip, without a branch each,
//              the ones behind the farthest depth of every 8 x 8 tile they
//              touch (HiZ: a per-tile maximum, exact after each batch, else
//              higher; a lower bound of the triangle's fragment depths with
//              its rounding margin; never with a CoverageCounter)
//              Sorted frames also skip whole chunks of triangles behind
//              every HiZ tile under their boxes' window footprint, before
//              reading them (RasterOptions::ChunkDepthTest; fragment depths
//              are floored at their triangle's nearest vertex depth minus
//              2^-12, RasterDepthFloorMargin, so the box bounds them)
//              Triangles are drawn first to last, or last to first with
//              GL_LESS (same image; RasterOptions::DrawOrder)
//              (parallel, RasterOptions::ThreadSplit: thread t draws the
//              t-th contiguous range of triangles into its own buffers, a
//              per-pixel merge in thread order with GL_LEQUAL then equals
//              one thread drawing all; or, with AVX-512, every thread walks
//              every triangle and draws the rows of its band, 8-row aligned)
//   shade      Phong only: a deferred pass lights each covered pixel from the
//              visibility buffer (triangle id + barycentrics) (parallel over bands)
// Threads are std::thread, NumberOfThreads (0 = all cores; at most one per
// 4096 triangles), kept by the Rasterizer between frames: each stage's
// parts (vertex chunks, bands or ranges) are taken by whichever thread is
// free first, so a thread the system schedules late holds no stage up.
// The output does not depend on the thread count nor on the SIMD level
// (RasterOptions::Simd): every vector loop does the scalar loop's
// arithmetic in its order, without fused multiply-add (tested).
//
// Flat shading lights each triangle once at its centroid with its face
// normal; a mesh without normals is drawn that way in every mode (VTK's
// OpenGL mapper likewise uses face normals when it has none). With AVX-512
// (not in Phong frames) every triangle of such meshes is lit before the
// setup, 16 at a time, so they take the 16-triangle setup too (same bits).
//
// Phong keeps one attribute record per triangle and thread, at most 2^26 per
// thread (67M); triangles beyond that keep their unlit base colour.
//
// Does not: translucency or blending (alpha is written, not blended), lines,
// points, textures, anti-aliasing, the background (uncovered pixels stay
// RGBA 0, depth 1), viewports larger than 16384 pixels (refused).
#ifndef slRasterizer_h
#define slRasterizer_h

#include "slImage.h"
#include "slRasterScene.h"

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace sortlast
{

enum class RasterSimd : int
{
  Scalar = 0, // portable loops (SSE2 at most)
  AVX2 = 1,   // 8 lanes: one row of 8 pixels
  AVX512 = 2, // 16 lanes: 4 x 4, 8 x 2 or 16 x 1 pixel blocks
  Best = 3    // the widest the CPU has
};

struct RasterOptions
{
  RasterShading Shading = RasterShading::Gouraud;
  int NumberOfThreads = 0; // 0: std::thread::hardware_concurrency()
  int BandHeight = 32;     // rows per band of the deferred Phong pass
  // Tests: if set (Width * Height entries, bottom row first), every fragment
  // that passes the coverage test (before the depth test) increments its pixel.
  std::uint32_t* CoverageCounter = nullptr;
  // Widest vector pixel loops allowed; the CPU's support is checked at run
  // time. The output is identical for every level (tests compare them).
  RasterSimd Simd = RasterSimd::Best;
  // Benchmarks: run the setup once more without drawing, to report its time
  // alone (RasterStats::SetupMs; RasterMs is then the rest of the fused
  // setup + raster pass). Off: SetupMs is 0 and RasterMs holds both.
  bool MeasureSetup = false;
  // How several threads share the setup + raster (the image is the same):
  // Ranges, each thread a contiguous range of triangles into its own
  // buffers, merged per pixel; Bands (AVX-512 only, else Ranges), each
  // thread every triangle, drawing the rows of its band; Auto: Bands when
  // there are at most as many triangles as pixels (the duplicated setup
  // then costs less than the buffer clear and merge; measured at 677k
  // triangles, 1024^2: bands ~10% faster, at 2.15M: about equal), or when
  // at least half the triangles lie in chunks (RasterMesh::ChunkBounds)
  // whose rows one band holds (only that band's thread walks those), else
  // Ranges.
  enum class Split : int
  {
    Auto = 0,
    Ranges = 1,
    Bands = 2
  };
  Split ThreadSplit = Split::Auto;
  // The order the triangles are drawn in (the image is the same): Forward,
  // first to last with GL_LEQUAL; Reverse, last to first (meshes too) with
  // GL_LESS, which leaves the same winner and depth in every pixel (the
  // last triangle of the smallest depth); Auto: Reverse when the second
  // half of the sequence lies nearer the camera than the first (a sample of
  // 256 triangles' vertex depths), so the HiZ test hides more (isosurfaces
  // swept away from the camera).
  // Sorted: each mesh's chunks of RasterChunkTriangles (with
  // RasterMesh::ChunkBounds) nearest first, so the HiZ test and the depth
  // test reject more; the same image as Forward: where a fragment tied a
  // stored depth (its winner depends on the order) the chunks covering the
  // pixel are drawn again in submission order (RasterStats::TiePixels; with
  // more than 256 such pixels per thread the whole frame, SortFallback).
  // Every mesh needs chunk bounds; not with triangle ranges (ThreadSplit),
  // a CoverageCounter or Phong. Auto: Sorted when that holds, the chunks'
  // boxes can be put in depth order (their mean depth extent at most the
  // standard deviation of their centre depths: atoms ~0.5; not isosurface
  // rows seen along them, ~30, which sorting would not hide more of) and
  // the submission order is far from depth order (rank correlation of chunk
  // index and depth order at most 0.5: atoms in chain order, not isosurface
  // slabs; for meshes of 4096 chunks or more first estimated from 1024 evenly
  // spaced chunks, the sort skipped when that estimate is above 0.75), else
  // Forward or Reverse as above.
  enum class Order : int
  {
    Auto = 0,
    Forward = 1,
    Reverse = 2,
    Sorted = 3
  };
  Order DrawOrder = Order::Auto;
  // Sorted frames with AVX-512 (not with a CoverageCounter): before a chunk
  // of RasterChunkTriangles is read, its box (RasterMesh::ChunkBounds) is
  // projected to a window rectangle and a lower bound of its depths; when
  // that bound lies behind the farthest depth of every HiZ tile under the
  // rectangle the chunk is skipped whole (RasterStats::ChunksSkipped). The
  // image is the same either way; off: every chunk is read.
  bool ChunkDepthTest = true;
  // Cull the back faces of meshes that promise closed convex surfaces
  // (RasterMesh::ClosedConvex) in frames where they lie wholly in front of
  // the near plane: none of those faces can be seen then (slClosedSurface.h),
  // so the image is the same with less work (a sphere's back half is never
  // set up nor drawn). Not with a CoverageCounter (it counts every fragment)
  // nor for a mesh that culls its front faces. Their triangles count as
  // culled; off: they are drawn and lose the depth test.
  bool CullHiddenBackfaces = true;
};

struct RasterStats
{
  double TransformMs = 0, SetupMs = 0, RasterMs = 0, ShadeMs = 0, TotalMs = 0;
  std::size_t TrianglesSubmitted = 0; // triangles of all meshes
  std::size_t TrianglesRejected = 0;  // outside the frustum (whole meshes or per triangle)
  std::size_t TrianglesClipped = 0;   // went through the clipper
  std::size_t TrianglesCulled = 0;    // NaN, bad index, zero area after snapping, facing
  std::size_t TrianglesEmpty = 0;     // cover no pixel centre (bounding box test)
  std::size_t TrianglesRasterized = 0; // set up and binned (after clipping: pieces)
  // of those, skipped whole by the HiZ test: behind the farthest depth of
  // every 8 x 8 tile they touch (AVX-512 path, not with a CoverageCounter);
  // the image is the same with or without it
  std::size_t TrianglesHidden = 0;
  // chunks skipped whole by the chunk depth test (RasterOptions::
  // ChunkDepthTest) and their triangles: not read, so counted in none of
  // the counters above (Submitted excepted)
  std::size_t ChunksSkipped = 0;
  std::size_t ChunkTrianglesSkipped = 0;
  // meshes whose back faces were culled as hidden (CullHiddenBackfaces)
  std::size_t MeshesBackfacesHidden = 0;
  int Threads = 0;
  bool Reversed = false; // drawn last to first (RasterOptions::DrawOrder)
  bool Sorted = false;   // drawn chunk by chunk nearest first (Order::Sorted)
  bool SortFallback = false; // sorted, then all drawn again (too many ties to fix)
  std::size_t TiePixels = 0;  // sorted: pixels with a tie, drawn again in submission order
};

class Rasterizer
{
public:
  Rasterizer();
  ~Rasterizer();
  Rasterizer(const Rasterizer&) = delete;
  Rasterizer& operator=(const Rasterizer&) = delete;

  /// Renders the scene into image (resized to scene.Width x scene.Height)
  /// and sets image.Bounds (the compositor's hint): the union of the drawn
  /// triangles' pixel boxes, outside which every pixel is RGBA 0, depth 1,
  /// and Bounds.InsideCanonical when every pixel of depth >= 1 inside it is
  /// RGBA 0, depth 1 too (false only when a fragment landed at exactly depth
  /// 1, e.g. on the far plane: found by an upper bound of each triangle's
  /// fragment depths, then a scan of the rectangle).
  /// Returns false with a message in error for a bad scene (viewport too
  /// large, a mesh without points); 0 x 0 gives an empty image and true.
  bool Render(const RasterScene& scene, const RasterOptions& options, ImageRGBAZ& image,
    RasterStats* stats = nullptr, std::string* error = nullptr);

private:
  struct Internals;
  std::unique_ptr<Internals> Impl;
};

} // namespace sortlast

#endif
