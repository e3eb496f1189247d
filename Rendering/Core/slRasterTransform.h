// SortLast rasterizer core, stage 1: modeling + viewing + projection of the
// vertices, and the trivial frustum reject.
//
// Per mesh (PrepareMesh): the model-view matrix is composed in double
// *relative to the camera*: its translation is R (t - eye) (R the view
// rotation, t the model translation, eye the camera position), so scenes
// placed 1e7 from the origin lose nothing to cancellation; the projection is
// applied in double too. The mesh's bounding box (given, or computed here) is
// transformed to clip space: a mesh whose 8 corners all lie outside one
// frustum plane is rejected whole.
//
// Per vertex (TransformVertices): clip coordinates (double, not stored), an outcode
// (which frustum / near / far / guard-band planes it lies outside, NaN), and
// for vertices inside the guard band and between near and far: window x, y
// snapped to fixed point (slRasterSetup.h: 8 fractional bits), window depth
// z in [0, 1] (OpenGL's glDepthRange(0, 1)), 1/w. Also eye-space position and
// unit normal (for lighting) and the base RGBA8 colour.
//
// Does not: clip (slRasterClip), light (slRasterShade), cull or assemble
// triangles (slRasterSetup).
#ifndef slRasterTransform_h
#define slRasterTransform_h

#include "slLargeBuffer.h"
#include "slRasterScene.h"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace sortlast
{

// Outcode bits of a clip-space vertex.
enum RasterOutcode : std::uint16_t
{
  OutLeft = 1 << 0, // x < -w   (view frustum, for the trivial reject only)
  OutRight = 1 << 1,
  OutBottom = 1 << 2,
  OutTop = 1 << 3,
  OutNear = 1 << 4, // z < -w   (clipped)
  OutFar = 1 << 5,  // z > w    (clipped)
  OutGuardLeft = 1 << 6, // x < -gx w (guard band, clipped)
  OutGuardRight = 1 << 7,
  OutGuardBottom = 1 << 8,
  OutGuardTop = 1 << 9,
  OutW = 1 << 10,   // w < tiny positive (clipped: never divide by w <= 0)
  OutNaN = 1 << 11, // a coordinate is NaN or infinite (triangle dropped)
  OutRejectMask = 0x3f | OutW,
  OutClipMask = OutNear | OutFar | OutGuardLeft | OutGuardRight | OutGuardBottom | OutGuardTop | OutW
};

/// Smallest w a vertex may keep (clip plane w >= RasterMinW).
constexpr float RasterMinW = 1e-20f;

/// Half-extent of the guard band in pixels: window x, y of any vertex that
/// reaches the rasterizer lie in [-2^20, 2^20] (see slRasterSetup.h).
constexpr double RasterGuardBandPixels = 1048576.0;

/// Per-frame constants of one mesh.
struct RasterMeshFrame
{
  double ModelView[16];  // row-major, relative to the camera
  double Projection[16]; // the camera's
  double ClipMatrix[16]; // Projection * ModelView (composed in double)
  float NormalMatrix[9]; // inverse transpose of ModelView's 3x3
  std::size_t VertexBase = 0;
  std::size_t TriangleBase = 0;
  bool Rejected = false; // whole mesh outside the frustum
  // RasterMesh::ClosedConvex and, this frame, the mesh's bounding box wholly
  // in front of the near plane (w > 0) under a transform that keeps the
  // winding (det(ClipMatrix) < 0, as every VTK camera): no back face of it can
  // be seen, so culling them leaves the image as it is.
  bool BackfacesHidden = false;
  // The facing culls the setup applies (the mesh's own, plus back faces when
  // the rasterizer uses BackfacesHidden); set by the rasterizer.
  bool CullBack = false, CullFront = false;
};

/// Per-frame vertex arrays of all meshes (mesh m's vertex i is VertexBase+i).
/// LargeVector (slLargeBuffer.h): 2 MiB aligned, huge-page-advised storage
/// from 2 MiB on, kept across frames (the setup gathers them by index).
struct RasterVertices
{
  LargeVector<std::int32_t> Fixed;      // 2 per vertex (window x, y, 8 fraction bits)
  LargeVector<float> WindowZ;           // window depth
  LargeVector<float> InvW;              // 1 / w
  LargeVector<std::uint16_t> Outcode;   // RasterOutcode bits
  LargeVector<float> EyePosition;       // 3 per vertex
  LargeVector<float> EyeNormal;         // 3 per vertex (unit; 0 if the mesh has none)
  LargeVector<std::uint32_t> Rgba;      // base colour, RGBA8 packed little-endian
  LargeVector<std::uint32_t> Lit;       // lit colour (Gouraud), written by slRasterShade
  void Resize(std::size_t n);
};

/// Where TransformVertices may put a block's eye positions (3 floats), eye
/// normals (3) and base colours instead of RasterVertices (vertex i of
/// [begin, end) at i - begin): a small buffer the caller lights at once
/// (ShadeVertices) while it is in cache, when nothing else reads them.
struct RasterVertexScratch
{
  float* EyePosition;
  float* EyeNormal;
  std::uint32_t* Rgba;
};

/// Composes the matrices and does the whole-mesh trivial reject.
void PrepareMesh(const RasterMesh& mesh, const RasterCamera& camera, RasterMeshFrame& frame);

/// Transforms vertices [begin, end) of one mesh (indices local to the mesh)
/// for a width x height viewport. avx512: 8 vertices at a time in AVX-512
/// (the caller checks the CPU); every output bit is the same either way.
void TransformVertices(const RasterMesh& mesh, const RasterMeshFrame& frame, int width, int height,
  std::size_t begin, std::size_t end, RasterVertices& out, bool avx512 = false,
  const RasterVertexScratch* scratch = nullptr);

/// Clip coordinates of mesh point i in double (the clipper recomputes them
/// rather than storing them per vertex).
void TransformPoint(const RasterMesh& mesh, const RasterMeshFrame& frame, std::size_t i, double clip[4]);

/// Window mapping and snapping shared by the transform and the clipper, so a
/// vertex snaps to the same fixed-point position on every path.
void ClipToWindow(double x, double y, double z, double w, int width, int height,
  std::int32_t& fx, std::int32_t& fy, float& wz, float& invW);

/// RasterMesh::ChunkBounds of mesh (its points and triangles): 6 doubles per
/// chunk of RasterChunkTriangles triangles, over the finite points of its
/// triangles with all three indices in range (the others are never drawn);
/// a chunk with none gets xmin > xmax. Reads every triangle once.
void ComputeChunkBounds(const RasterMesh& mesh, std::vector<double>& out);

/// Conservative pixel rows [row0, row1] of everything mesh chunk c (bounds
/// b, 6 doubles) can draw in a viewport of the given height: false when not
/// known (a corner of the box at or behind w = 0, or not finite).
bool ChunkRows(const RasterMeshFrame& frame, const double b[6], int height, int& row0, int& row1);

/// Conservative window footprint of everything mesh chunk c (bounds b, 6
/// doubles) can draw in a width x height viewport: the pixels [x0, x1] x
/// [y0, y1] (clamped to [-1, width] x [-1, height]; every pixel centre a
/// snapped or clipped triangle of the chunk covers lies inside) and zNear, at
/// most the window depth of every vertex of the chunk's triangles and of
/// their clipped pieces (before the fragments' own rounding). False when not
/// known (a corner of the box at or behind w = 0, or not finite). avx512:
/// the 8 corners in AVX-512 lanes (the caller checks the CPU); the same
/// kind of bound either way.
bool ChunkWindowBox(const RasterMeshFrame& frame, const double b[6], int width, int height, int& x0,
  int& y0, int& x1, int& y1, double& zNear, bool avx512 = false);

/// ChunkWindowBox of 8 chunks at once (b: their 48 doubles), one per AVX-512
/// lane, with the same operations in the same order (the same results;
/// the caller checks the CPU): bit k of the result tells whether chunk k's
/// footprint is known (x0[k] .. zNear[k] set).
unsigned ChunkWindowBoxes8(const RasterMeshFrame& frame, const double* b, int width, int height, int x0[8],
  int y0[8], int x1[8], int y1[8], double zNear[8]);

/// ChunkRows of count chunks (bounds: 6 doubles each, in a row): for chunk
/// i, rows[2 i] and rows[2 i + 1] are row0 and row1, or both INT32_MIN when
/// not known. The same values as ChunkRows (with avx512, 8 chunks a step in
/// AVX-512: the same operations in the same order).
void ChunkRowsMany(const RasterMeshFrame& frame, const double* bounds, std::size_t count, int height,
  std::int32_t* rows, bool avx512 = false);

/// Outcode of a clip-space point for a width x height viewport.
std::uint16_t ComputeOutcode(double x, double y, double z, double w, int width, int height);

} // namespace sortlast

#endif
