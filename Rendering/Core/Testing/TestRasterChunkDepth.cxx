// Sorted frames (RasterOptions::Order::Sorted) and their chunk depth test.
//
// The chunk depth test (RasterOptions::ChunkDepthTest): a Sorted frame
// skips a chunk of RasterChunkTriangles whole when its box, projected, lies
// behind every HiZ tile it touches. The image must not depend on it.
//
// Scene (perspective, one mesh): a wall of 512 triangles in front covering
// the left part of the view, blobs of random triangles behind it (hidden
// whole), straddling its edge (partly hidden) and right of it (visible), a
// copy of one wall cell in a later chunk (exact depth ties with the wall:
// GL_LEQUAL gives the copy those pixels), and a cell a hair behind the wall
// and one a hair in front of it (window depths within the test's margin of
// the wall's). Every image, with
// the test on and off, 1 and 2 threads (bands), flat and Gouraud, every SIMD
// level, is compared byte for byte with the reference: submission order
// (Forward), 1 thread, no chunk test. The test must have skipped chunks
// (else the comparison proves nothing) and must skip none when off, and
// none of the visible or tied chunks.
#include "TestRasterCommon.h"
#include "slCheck.h"
#include "slRasterSetup.h"
#include "slRasterTransform.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <random>

using namespace sortlast;

namespace
{
std::size_t DifferingPixels(const ImageRGBAZ& a, const ImageRGBAZ& b)
{
  std::size_t n = 0;
  for (std::size_t i = 0; i < a.NumberOfPixels(); ++i)
  {
    n += (std::memcmp(&a.Color[4 * i], &b.Color[4 * i], 4) != 0 || a.Depth[i] != b.Depth[i]) ? 1 : 0;
  }
  return n;
}

struct Builder
{
  std::vector<double> P;
  std::vector<float> N;
  std::vector<std::uint8_t> C;
  std::vector<std::uint32_t> T;
  std::uint32_t Point(double x, double y, double z, std::uint8_t r, std::uint8_t g, std::uint8_t b)
  {
    P.insert(P.end(), { x, y, z });
    N.insert(N.end(), { 0.0f, 0.0f, 1.0f });
    C.insert(C.end(), { r, g, b, 255 });
    return static_cast<std::uint32_t>(P.size() / 3 - 1);
  }
  void Tri(std::uint32_t a, std::uint32_t b, std::uint32_t c) { T.insert(T.end(), { a, b, c }); }
  // (zero area: culled) pads a chunk to RasterChunkTriangles with a point
  // on the eye ray through its last point, farther away: the chunk's box
  // then covers about the last triangles' pixels and its centre lies
  // behind them (sorted after the wall chunks)
  void PadChunk(const double eye[3])
  {
    const std::size_t q = P.size() - 3;
    const std::uint32_t p = this->Point(eye[0] + 1.4 * (P[q] - eye[0]), eye[1] + 1.4 * (P[q + 1] - eye[1]),
      eye[2] + 1.4 * (P[q + 2] - eye[2]), 0, 0, 0);
    while ((T.size() / 3) % RasterChunkTriangles)
    {
      this->Tri(p, p, p);
    }
  }
};

// Wall: x in [-1.6, 0.5], y in [-1.2, 1.2] at model z 1, 16 x 16 cells.
constexpr double WallX0 = -1.6, WallX1 = 0.5, WallY0 = -1.2, WallY1 = 1.2, WallZ = 1.0;
constexpr int Cells = 16;

void WallCell(Builder& m, int i, int j, double z, std::uint8_t r, std::uint8_t g, std::uint8_t b)
{
  const double dx = (WallX1 - WallX0) / Cells, dy = (WallY1 - WallY0) / Cells;
  const double x0 = WallX0 + i * dx, y0 = WallY0 + j * dy;
  const std::uint32_t a = m.Point(x0, y0, z, r, g, b), c = m.Point(x0 + dx, y0, z, r, g, b);
  const std::uint32_t d = m.Point(x0 + dx, y0 + dy, z, r, g, b), e = m.Point(x0, y0 + dy, z, r, g, b);
  m.Tri(a, c, d);
  m.Tri(a, d, e);
}

void Blob(Builder& m, std::mt19937& rng, double cx, double cy, double cz, double rad)
{
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int t = 0; t < 2 * static_cast<int>(RasterChunkTriangles); ++t)
  {
    const std::uint8_t r = std::uint8_t(rng()), g = std::uint8_t(rng());
    std::uint32_t v[3];
    for (int k = 0; k < 3; ++k)
    {
      v[k] = m.Point(cx + rad * U(rng), cy + rad * U(rng), cz + rad * U(rng), r, g, 200);
    }
    m.Tri(v[0], v[1], v[2]);
  }
}
} // namespace

// The fragments' depth floor (SetupTriangle::ZLow, which the chunk test's
// bound relies on): slivers 60 pixels long and 1/200 pixel thick whose
// depth plane has a huge slope, covering the pixel centres of their
// diagonal, (the float plane's rounding at the covered
// centres, up to 2^-11, is larger than RasterDepthFloorMargin). No
// fragment lies below its triangle's nearest vertex depth minus the margin,
// and every SIMD level stores the same depths. (With 1/256-pixel snapping
// these slivers' centres stay above the floor unclamped: how far below the
// nearest vertex depth the lowest came is printed.)
void TestDepthFloor()
{
  const int w = 256, h = 512;
  std::vector<double> pts;
  std::vector<std::uint32_t> tri;
  std::vector<float> lowest; // per sliver: max(0, nearest vertex depth - margin), as the setup rounds it
  std::vector<float> nearest; // per sliver: nearest vertex depth
  for (int i = 0; i < 32; ++i)
  {
    const double ox = 64.0 * (i % 4), oy = 64.0 * (i / 4);
    const double z0 = 0.6 - 0.01 * i, z1 = -0.8; // depths (1 - z) / 2: 0.2 + 0.005 i, 0.9
    // (on the fixed-point grid: the diagonal's pixel centres lie inside)
    const double t = (1 + i % 3) / 256.0;
    const double v[3][3] = { { ox + 0.5, oy + 0.5, z0 }, { ox + 60.5, oy + 60.5 + t, z1 },
      { ox + 60.5 + t, oy + 60.5, z0 } };
    float zmin = 1.0f;
    for (int k = 0; k < 3; ++k)
    {
      pts.insert(pts.end(), { v[k][0], v[k][1], v[k][2] });
      tri.push_back(static_cast<std::uint32_t>(tri.size()));
      zmin = std::min(zmin, static_cast<float>(-v[k][2] * 0.5 + 0.5));
    }
    lowest.push_back(std::max(0.0f, zmin - RasterDepthFloorMargin));
    nearest.push_back(zmin);
  }
  RasterScene s = rtest::ScreenScene(w, h, pts, tri);
  ImageRGBAZ ref;
  int below = 0, atFloor = 0, covered = 0, differ = 0;
  double deficit = -1.0; // largest (nearest vertex depth - fragment depth)
  for (RasterSimd level : { RasterSimd::Scalar, RasterSimd::AVX2, RasterSimd::Best })
  {
    for (RasterShading shading : { RasterShading::Flat, RasterShading::Gouraud })
    {
      RasterOptions o;
      o.NumberOfThreads = 1;
      o.Simd = level;
      o.Shading = shading;
      ImageRGBAZ im;
      SL_CHECK(Rasterizer().Render(s, o, im));
      if (level == RasterSimd::Scalar && shading == RasterShading::Flat)
      {
        ref = im;
        for (int y = 0; y < h; ++y)
        {
          for (int x = 0; x < w; ++x)
          {
            const float d = im.Depth[static_cast<std::size_t>(y) * w + x];
            if (d < 1.0f)
            {
              const std::size_t k = static_cast<std::size_t>((y / 64) * 4 + x / 64);
              const float floorz = lowest[k];
              deficit = std::max(deficit, static_cast<double>(nearest[k]) - d);
              ++covered;
              below += d < floorz ? 1 : 0;
              atFloor += d == floorz ? 1 : 0;
            }
          }
        }
      }
      else
      {
        for (std::size_t i = 0; i < im.NumberOfPixels(); ++i)
        {
          differ += im.Depth[i] != ref.Depth[i] ? 1 : 0;
        }
      }
    }
  }
  std::printf("depth floor: %d covered pixels, %d at the floor, %d below it (the lowest %.3g below its "
              "nearest vertex); %d depths differ between SIMD levels\n",
    covered, atFloor, below, deficit, differ);
  SL_CHECK(covered > 1000);
  SL_CHECK(below == 0);
  SL_CHECK(differ == 0);
}

// Sorted frames clear depth to 1, like Forward: fragments at exactly depth 1
// (triangles on the far plane) tie the clear value and are listed as ties.
// A few such pixels (fixed by drawing their chunks again) and many (the
// whole frame drawn again) give Forward's image and bounds hint.
void TestSortedFarPlane()
{
  const int w = 96, h = 80;
  for (int variant : { 0, 1 })
  {
    std::vector<double> pts;
    std::vector<std::uint32_t> tri;
    auto quad = [&](double x0, double y0, double x1, double y1, double z) {
      const std::uint32_t b = static_cast<std::uint32_t>(pts.size() / 3);
      pts.insert(pts.end(), { x0, y0, z, x1, y0, z, x1, y1, z, x0, y1, z });
      tri.insert(tri.end(), { b, b + 1, b + 2, b, b + 2, b + 3 });
    };
    // 64 triangles in front (depth 0.25), then 64 on the far plane (z -1:
    // depth exactly 1), small (variant 0: 32 quads of 2 x 2 pixels) or
    // large (variant 1: 32 quads of 8 x 8 pixels, over 256 pixels)
    for (int q = 0; q < 32; ++q)
    {
      const double x = 3.0 * (q % 8) + 50.0, y = 3.0 * (q / 8) + 40.0;
      quad(x, y, x + 2.5, y + 2.5, 0.5);
    }
    for (int q = 0; q < 32; ++q)
    {
      const double s = variant == 0 ? 2.0 : 8.0, x = (s + 1) * (q % 8) + 1.0, y = (s + 1) * (q / 8) + 1.0;
      quad(x, y, x + s, y + s, -1.0);
    }
    RasterScene sc = rtest::ScreenScene(w, h, pts, tri);
    std::vector<double> cb;
    ComputeChunkBounds(sc.Meshes[0], cb);
    sc.Meshes[0].ChunkBounds = cb.data();
    RasterOptions o;
    o.NumberOfThreads = 1;
    o.DrawOrder = RasterOptions::Order::Forward;
    ImageRGBAZ ref, im;
    SL_CHECK(Rasterizer().Render(sc, o, ref));
    std::size_t far = 0;
    for (std::size_t i = 0; i < ref.NumberOfPixels(); ++i)
    {
      far += ref.Depth[i] == 1.0f && ref.Color[4 * i + 3] != 0 ? 1 : 0;
    }
    o.DrawOrder = RasterOptions::Order::Sorted;
    RasterStats st;
    SL_CHECK(Rasterizer().Render(sc, o, im, &st));
    std::printf("far plane, %s: %zu pixels drawn at depth 1; sorted %d, %zu tied pixels, drawn again whole %d\n",
      variant == 0 ? "a few" : "many", far, st.Sorted ? 1 : 0, st.TiePixels, st.SortFallback ? 1 : 0);
    SL_CHECK(far > (variant == 0 ? 50u : 300u));
    SL_CHECK(DifferingPixels(im, ref) == 0);
    SL_CHECK(im.Bounds.InsideCanonical == ref.Bounds.InsideCanonical);
    SL_CHECK(variant == 0 ? (st.Sorted && st.TiePixels >= far) : st.SortFallback);
  }
}

int main()
{
  TestDepthFloor();
  TestSortedFarPlane();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const int w = 200, h = 152;
  Builder m;
  const double eye[3] = { 0.1, 0.2, 4.5 };
  // blobs first (half of them), then the wall, the rest, the tie, the hair
  for (int bl = 0; bl < 60; ++bl)
  {
    double cx, cy = 0.9 * U(rng);
    if (bl % 3 == 0)
    {
      cx = -1.3 + 0.6 * (U(rng) + 1); // behind the wall: hidden
    }
    else if (bl % 3 == 1)
    {
      cx = 0.45 + 0.08 * U(rng); // across its right edge (x 0.5): partly
    }
    else
    {
      cx = 0.75 + 0.4 * (U(rng) + 1); // right of it: visible
    }
    Blob(m, rng, cx, cy, -0.8 + 0.6 * (U(rng) + 1) * 0.5, 0.1 + 0.05 * U(rng));
    if (bl == 29)
    {
      for (int j = 0; j < Cells; ++j)
      {
        for (int i = 0; i < Cells; ++i)
        {
          WallCell(m, i, j, WallZ, 90, 160, 90);
        }
      }
    }
  }
  WallCell(m, 5, 7, WallZ, 250, 40, 40); // the same points: the same fragments, tied
  m.PadChunk(eye);
  WallCell(m, 9, 3, WallZ - 1e-6, 40, 40, 250); // a hair behind the wall
  m.PadChunk(eye);
  WallCell(m, 11, 12, WallZ + 1e-6, 250, 250, 40); // a hair in front of it: visible
  m.PadChunk(eye);

  RasterScene s = rtest::LookAtOriginScene(w, h, eye, 40, 0.5, 10);
  RasterMesh mesh;
  mesh.PointsDouble = m.P.data();
  mesh.NumberOfPoints = m.P.size() / 3;
  mesh.Triangles = m.T.data();
  mesh.NumberOfTriangles = m.T.size() / 3;
  mesh.Normals = m.N.data();
  mesh.Colors = m.C.data();
  s.Meshes.push_back(mesh);
  s.Lights.push_back(RasterLight());
  std::vector<double> cb;
  ComputeChunkBounds(s.Meshes[0], cb);
  s.Meshes[0].ChunkBounds = cb.data();

  // ChunkWindowBox against brute force: each chunk drawn alone; every
  // pixel it covers lies in its footprint, at a depth >= its zNear (less
  // the fragments' floor margin, RasterDepthFloorMargin)
  {
    RasterMeshFrame fr;
    PrepareMesh(s.Meshes[0], s.Camera, fr);
    int outside = 0, nearer = 0, known = 0;
    const std::size_t nc = cb.size() / 6;
    const bool avx512 = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
      __builtin_cpu_supports("avx512dq");
    for (std::size_t c = 0; c < nc; ++c)
    {
      int x0, y0, x1, y1, v0 = 0, v1 = 0, v2 = 0, v3 = 0;
      double zn, vz = 0;
      if (!ChunkWindowBox(fr, cb.data() + 6 * c, w, h, x0, y0, x1, y1, zn))
      {
        continue;
      }
      // (the AVX-512 corners: the same bound, to the slack's roundings)
      if (avx512)
      {
        SL_CHECK(ChunkWindowBox(fr, cb.data() + 6 * c, w, h, v0, v1, v2, v3, vz, true));
        SL_CHECK(v0 == x0 && v1 == y0 && v2 == x1 && v3 == y1);
        SL_CHECK_NEAR(vz, zn, 1e-12);
      }
      ++known;
      RasterScene one = s;
      one.Meshes[0].Triangles = m.T.data() + 3 * RasterChunkTriangles * c;
      one.Meshes[0].NumberOfTriangles =
        std::min<std::size_t>(RasterChunkTriangles, m.T.size() / 3 - RasterChunkTriangles * c);
      one.Meshes[0].ChunkBounds = nullptr;
      RasterOptions o;
      o.NumberOfThreads = 1;
      ImageRGBAZ im;
      SL_CHECK(Rasterizer().Render(one, o, im));
      for (int y = 0; y < h; ++y)
      {
        for (int x = 0; x < w; ++x)
        {
          const float d = im.Depth[static_cast<std::size_t>(y) * w + x];
          if (d < 1.0f)
          {
            outside += (x < x0 || x > x1 || y < y0 || y > y1) ? 1 : 0;
            nearer += d < zn - RasterDepthFloorMargin - 0x1p-22 ? 1 : 0;
          }
        }
      }
    }
    // 8 at a time (AVX-512 lanes): the same results as one at a time
    int same8 = 0, groups = 0;
    for (std::size_t g = 0; avx512 && g + 8 <= nc; g += 8, ++groups)
    {
      int x0[8], y0[8], x1[8], y1[8];
      double zn[8];
      const unsigned ok = ChunkWindowBoxes8(fr, cb.data() + 6 * g, w, h, x0, y0, x1, y1, zn);
      bool same = true;
      for (int l = 0; l < 8; ++l)
      {
        int a0, b0, a1, b1;
        double z;
        const bool k = ChunkWindowBox(fr, cb.data() + 6 * (g + l), w, h, a0, b0, a1, b1, z);
        same = same && k == (((ok >> l) & 1u) != 0) &&
          (!k || (a0 == x0[l] && b0 == y0[l] && a1 == x1[l] && b1 == y1[l] && z == zn[l]));
      }
      same8 += same ? 1 : 0;
    }
    SL_CHECK(same8 == groups);
    std::printf("chunk footprints: %d of %zu known, %d covered pixels outside, %d nearer; %d of %d groups of 8 "
                "the same 8 at a time\n",
      known, nc, outside, nearer, same8, groups);
    SL_CHECK(known == static_cast<int>(nc));
    SL_CHECK(outside == 0);
    SL_CHECK(nearer == 0);
  }

  // (the chunk test needs AVX-512, as the rasterizer checks it: without, no
  // chunk is skipped and only the images are compared)
  const bool chunkTestRuns = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("avx512f") &&
    __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512bw") &&
    __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("bmi2");
  if (!chunkTestRuns)
  {
    std::printf("no AVX-512 on this CPU: the chunk test does not run, its skip counts are not checked\n");
  }
  std::size_t skippedTotal = 0;
  int renders = 0, differ = 0;
  for (RasterShading shading : { RasterShading::Flat, RasterShading::Gouraud })
  {
    RasterOptions ro;
    ro.Shading = shading;
    ro.NumberOfThreads = 1;
    ro.DrawOrder = RasterOptions::Order::Forward;
    ro.ChunkDepthTest = false;
    ro.Simd = RasterSimd::Scalar;
    Rasterizer r;
    ImageRGBAZ ref;
    SL_CHECK(r.Render(s, ro, ref));
    std::size_t active = ref.CountActivePixels();
    SL_CHECK(active > 1000);
    for (RasterSimd level : { RasterSimd::Scalar, RasterSimd::AVX2, RasterSimd::Best })
    {
      for (int threads : { 1, 2 })
      {
        for (bool on : { true, false })
        {
          RasterOptions o = ro;
          o.Simd = level;
          o.NumberOfThreads = threads;
          o.ThreadSplit = RasterOptions::Split::Bands;
          o.DrawOrder = RasterOptions::Order::Sorted;
          o.ChunkDepthTest = on;
          ImageRGBAZ im;
          RasterStats st;
          SL_CHECK(r.Render(s, o, im, &st));
          const std::size_t d = DifferingPixels(im, ref);
          ++renders;
          differ += d ? 1 : 0;
          SL_CHECK(d == 0);
          SL_CHECK(st.Sorted);
          SL_CHECK(st.TiePixels > 0); // the copied cell
          SL_CHECK(on || st.ChunksSkipped == 0);
          SL_CHECK(st.ChunkTrianglesSkipped <= RasterChunkTriangles * st.ChunksSkipped);
          // every triangle counted once: skipped whole or in the others
          SL_CHECK(st.ChunkTrianglesSkipped + st.TrianglesRasterized + st.TrianglesEmpty + st.TrianglesCulled +
              st.TrianglesRejected ==
            st.TrianglesSubmitted);
          // (1 thread at the AVX-512 level: the test must have skipped the
          // blobs behind the wall, 20 blobs of 2 chunks, most of them)
          SL_CHECK(chunkTestRuns || st.ChunksSkipped == 0);
          if (on && level == RasterSimd::Best && threads == 1 && chunkTestRuns)
          {
            std::printf("%s: %zu of %zu chunks skipped (%zu triangles), %zu tied pixels\n",
              shading == RasterShading::Flat ? "flat" : "Gouraud", st.ChunksSkipped, cb.size() / 6,
              st.ChunkTrianglesSkipped, st.TiePixels);
            SL_CHECK(st.ChunksSkipped >= 10);
            skippedTotal += st.ChunksSkipped;
          }
        }
      }
    }
  }
  std::printf("%d renders, %d differ from submission order without the chunk test\n", renders, differ);
  SL_CHECK(!chunkTestRuns || skippedTotal > 0);
  return sortlast::test::Result();
}
