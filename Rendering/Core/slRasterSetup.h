// SortLast rasterizer core, stage 3: triangle setup.
//
// Fixed point: window x and y are snapped to 8 fractional bits (1/256 pixel,
// round to nearest, ties up: SnapToFixed), as llvmpipe and most GPUs do.
// Every vertex that reaches setup lies inside the guard band, |x|, |y| <=
// 2^20 pixels (slRasterTransform.h), so snapped coordinates fit 29 bits, edge
// deltas 30 bits and edge functions / doubled areas 61 bits: all edge
// arithmetic is exact in int64. Viewports up to 16384 x 16384 pixels are
// covered (the guard band must be larger than the viewport); larger sizes
// are refused by the rasterizer.
//
// Fill rule: a pixel is covered when its centre (x + 1/2, y + 1/2) lies
// strictly inside all three edges, or exactly on an edge that is a "top" or
// "left" edge. With window y pointing up (OpenGL) and the triangle made
// counter-clockwise, an edge a->b is top-left when (yb - ya) < 0, or
// yb == ya and (xb - xa) < 0: the edge bounds the triangle from the left, or
// from above. Two triangles sharing an edge then own each centre on it once.
//
// Culling, decided after snapping: NaN vertices are dropped before setup
// (transform outcode); a doubled area of 0 (degenerate, zero-area, all
// vertices snapped to one line) is dropped; a triangle whose bounding box
// contains no pixel centre is dropped (slivers between centres); back / front
// faces are dropped when the mesh asks for it (front = counter-clockwise in
// window coordinates, OpenGL's default).
//
// Does not: clip (slRasterClip), compute colours (slRasterShade), touch pixels.
#ifndef slRasterSetup_h
#define slRasterSetup_h

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace sortlast
{

constexpr int RasterSubpixelBits = 8;
constexpr int RasterSubpixelScale = 1 << RasterSubpixelBits;
constexpr int RasterMaxViewport = 16384;
// A fragment's depth is never below its triangle's nearest vertex depth
// minus this (SetupTriangle::ZLow): the float depth plane of a sliver with
// a huge slope may otherwise come out far below it. For every other
// triangle the plane's rounding is far smaller (ZNear's margin in
// slRasterizer.cxx: 2^-20 (M + 4), M ~ 1) and the floor changes nothing.
// It bounds every fragment of a group of triangles by their vertex depths
// alone (the rasterizer's chunk depth test).
constexpr float RasterDepthFloorMargin = 0x1p-12f;

/// Window coordinate (pixels) to fixed point, rounding to nearest with ties
/// up: floor(v * 256 + 1/2). Caller guarantees |v| <= 2^20 (so the biased
/// value is positive and truncation is floor; no libm call).
inline std::int32_t SnapToFixed(double v)
{
  const double bias = 1073741824.0; // 2^30
  return static_cast<std::int32_t>(
    static_cast<std::int64_t>(v * RasterSubpixelScale + 0.5 + bias) - static_cast<std::int64_t>(bias));
}

/// A triangle ready to rasterize: counter-clockwise, snapped, with its pixel
/// bounding box clamped to the viewport.
struct SetupTriangle
{
  std::int32_t X[3], Y[3];
  std::int32_t MinX, MinY, MaxX, MaxY; // pixels, inclusive
  // Window depth as a plane over pixel centres: z(px, py) = ZOrigin +
  // DzDx (px - MinX) + DzDy (py - MinY), computed in double from the snapped
  // vertices (SetupDepthPlane), so huge clipped triangles keep their precision
  // inside the viewport.
  float ZOrigin, DzDx, DzDy;
  // fragment depths are clamped to [ZLow, 1]: ZLow = max(0, nearest vertex
  // depth - RasterDepthFloorMargin) (SetupDepthPlane)
  float ZLow;
  float InvArea; // 1 / doubled area in fixed-point units
  float InvW[3];
  std::uint32_t Rgba[3]; // colours (RGBA8): lit (Gouraud / flat) or base (Phong)
  std::uint32_t Extra;   // Phong: index of its attribute record; bit 31: back facing
};

enum class SetupResult : int
{
  Ok = 0,
  Degenerate = 1, // zero doubled area after snapping
  Empty = 2,      // covers no pixel centre
  Facing = 3      // culled as back / front face
};

/// Fills t.X, Y, MinX..MaxY from snapped vertex positions, reordering to
/// counter-clockwise: order[] receives which input vertex went to slot k.
/// Returns Ok, or why the triangle is dropped. backFacing tells the winding.
inline SetupResult SetupFixed(const std::int32_t x[3], const std::int32_t y[3], int width,
  int height, bool cullBack, bool cullFront, SetupTriangle& t, int order[3], bool& backFacing)
{
  const std::int64_t a = static_cast<std::int64_t>(x[1] - x[0]) * (y[2] - y[0]) -
    static_cast<std::int64_t>(x[2] - x[0]) * (y[1] - y[0]);
  if (a == 0)
  {
    return SetupResult::Degenerate;
  }
  backFacing = a < 0;
  if ((backFacing && cullBack) || (!backFacing && cullFront))
  {
    return SetupResult::Facing;
  }
  order[0] = 0;
  order[1] = backFacing ? 2 : 1;
  order[2] = backFacing ? 1 : 2;
  for (int k = 0; k < 3; ++k)
  {
    t.X[k] = x[order[k]];
    t.Y[k] = y[order[k]];
  }
  std::int32_t minx = x[0], maxx = x[0], miny = y[0], maxy = y[0];
  for (int k = 1; k < 3; ++k)
  {
    minx = x[k] < minx ? x[k] : minx;
    maxx = x[k] > maxx ? x[k] : maxx;
    miny = y[k] < miny ? y[k] : miny;
    maxy = y[k] > maxy ? y[k] : maxy;
  }
  // Pixel px's centre is px*256 + 128: first centre >= min, last <= max.
  const int h = RasterSubpixelScale / 2;
  std::int32_t px0 = (minx - h + RasterSubpixelScale - 1) >> RasterSubpixelBits;
  std::int32_t px1 = (maxx - h) >> RasterSubpixelBits;
  std::int32_t py0 = (miny - h + RasterSubpixelScale - 1) >> RasterSubpixelBits;
  std::int32_t py1 = (maxy - h) >> RasterSubpixelBits;
  px0 = px0 < 0 ? 0 : px0;
  py0 = py0 < 0 ? 0 : py0;
  px1 = px1 > width - 1 ? width - 1 : px1;
  py1 = py1 > height - 1 ? height - 1 : py1;
  if (px0 > px1 || py0 > py1)
  {
    return SetupResult::Empty;
  }
  t.MinX = px0;
  t.MaxX = px1;
  t.MinY = py0;
  t.MaxY = py1;
  return SetupResult::Ok;
}

/// Fills the depth plane and InvArea of t (X, Y, MinX, MinY set) from the
/// window depths of its (reordered) vertices.
inline void SetupDepthPlane(SetupTriangle& t, const float z[3])
{
  const double x1 = static_cast<double>(t.X[1]) - t.X[0], y1 = static_cast<double>(t.Y[1]) - t.Y[0];
  const double x2 = static_cast<double>(t.X[2]) - t.X[0], y2 = static_cast<double>(t.Y[2]) - t.Y[0];
  const double a = x1 * y2 - x2 * y1;
  const double ia = 1.0 / a;
  const double z1 = static_cast<double>(z[1]) - z[0], z2 = static_cast<double>(z[2]) - z[0];
  // per fixed-point unit
  const double dzdx = (z1 * y2 - z2 * y1) * ia;
  const double dzdy = (z2 * x1 - z1 * x2) * ia;
  const double cx = static_cast<double>(t.MinX) * RasterSubpixelScale + RasterSubpixelScale / 2 - t.X[0];
  const double cy = static_cast<double>(t.MinY) * RasterSubpixelScale + RasterSubpixelScale / 2 - t.Y[0];
  t.ZOrigin = static_cast<float>(z[0] + dzdx * cx + dzdy * cy);
  t.DzDx = static_cast<float>(dzdx * RasterSubpixelScale);
  t.DzDy = static_cast<float>(dzdy * RasterSubpixelScale);
  t.InvArea = static_cast<float>(ia);
  t.ZLow = std::max(0.0f, std::min(z[0], std::min(z[1], z[2])) - RasterDepthFloorMargin);
}

} // namespace sortlast

#endif
