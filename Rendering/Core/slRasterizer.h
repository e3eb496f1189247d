// SortLast rasterizer core: the frame driver and the pixel loop.
//
// Rasterizer::Render turns a RasterScene (slRasterScene.h) into an
// ImageRGBAZ (slImage.h: RGBA8 + float32 window depth, rows bottom first,
// depth 1 and RGBA 0 where nothing was drawn), running the stages in order:
//   transform  slRasterTransform: vertices to clip space, outcodes, snapping,
//              whole-mesh trivial reject                       (parallel over vertex chunks)
//   shade      slRasterShade: per-vertex lighting (Gouraud)     (parallel over vertex chunks)
//   setup      slRasterClip + slRasterSetup: per-triangle reject, clip, cull,
//              setup (winding, bounding box, depth plane), binning by value into horizontal
//              bands of BandHeight rows                        (parallel: contiguous triangle ranges)
//   raster     edge functions in int64 on the 8-bit fixed-point grid (boxes
//              up to 8 x 8 px with vertices within 16 px: 32-bit SSE2 lanes),
//              coverage as 64-bit masks then one step per covered pixel,
//              top-left fill rule, z-buffer (GL_LEQUAL, like VTK), colour
//              interpolation perspective-correct (screen-linear when 1/w
//              varies by < 0.5 % over the triangle)       (parallel over bands)
//   shade      Phong only: a deferred pass lights each covered pixel from the
//              visibility buffer (triangle id + barycentrics) (parallel over bands)
// Threads are std::thread, NumberOfThreads (0 = all cores). The output does
// not depend on the thread count: bands are disjoint and each band draws its
// triangles in submission order (thread ranges are contiguous in order), so
// depth ties resolve the same way every time.
//
// Flat shading lights each triangle once at its centroid with its face
// normal; a mesh without normals is drawn that way in every mode (VTK's
// OpenGL mapper likewise uses face normals when it has none).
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
  int BandHeight = 32;     // rows per raster bin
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
  int Threads = 0;
};

class Rasterizer
{
public:
  Rasterizer();
  ~Rasterizer();
  Rasterizer(const Rasterizer&) = delete;
  Rasterizer& operator=(const Rasterizer&) = delete;

  /// Renders the scene into image (resized to scene.Width x scene.Height).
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
