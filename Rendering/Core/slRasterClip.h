// SortLast rasterizer core, stage 2: homogeneous clipping.
//
// Only triangles with a vertex beyond the near plane (z < -w), the far plane
// (z > w), the guard band (|x| > gx w or |y| > gy w, gx = 2^20 / width, so
// x/y clipping happens only for vertices more than ~2^19 pixels outside the
// viewport: the rasterizer's bounding box does the rest) or at w < tiny come
// here; the rest never pays for it. Sutherland-Hodgman in clip space, planes
// in a fixed order, each intersection computed from the inside vertex
// towards the outside one so the two triangles sharing an edge produce
// bit-identical new vertices (watertight after clipping). Output vertices
// carry barycentric weights of the input triangle, so any attribute can be
// interpolated (linear in clip space = perspective-correct); vertices that
// survive unchanged say which input vertex they are, so they snap exactly as
// on the unclipped path.
//
// Does not: snap, cull, or handle NaN (NaN triangles never get here).
#ifndef slRasterClip_h
#define slRasterClip_h

#include <cstdint>

namespace sortlast
{

struct ClipVertex
{
  double C[4]; // clip coordinates
  double B[3];  // barycentric weights of the input triangle's vertices
  int Original; // 0..2 if this is an input vertex unchanged, else -1
};

/// Enough for a triangle clipped by the 7 planes (3 + 7 vertices).
constexpr int RasterMaxClipVertices = 10;

/// Clips triangle (c0, c1, c2) (4 clip coordinates each) against the planes
/// named by `planes` (RasterOutcode bits: near, far, guard band, w).
/// Writes the convex polygon to out and returns its vertex count (0 if
/// nothing is left).
int ClipTriangle(const double* c0, const double* c1, const double* c2, std::uint16_t planes, int width,
  int height, ClipVertex out[RasterMaxClipVertices]);

} // namespace sortlast

#endif
