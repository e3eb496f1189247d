// Coverage of the rasterizer core against an exact integer reference:
//  - random triangles (vertices on the 1/256 grid, so snapping is exact)
//    vs rtest::ReferenceCovers, one triangle at a time and in batches;
//  - fill-rule quads: pixel centres exactly on the edges, both diagonals,
//    neighbours tiling without gaps or double hits;
//  - watertightness: a jittered grid covering the viewport (every pixel hit
//    exactly once), a fan around a point, and a closed icosphere in
//    perspective (every pixel hit 0 or 2 times);
//  - the same result with 1, 2 and 3 threads; 1x1 and 0x0 images; 1 to 4
//    threads in turn in one rasterizer (its kept threads);
//  - the same counts and bytes from the scalar, AVX2 and AVX-512 pixel and
//    vertex loops, and from the scalar and AVX-512 vertex shader.
#include "TestRasterCommon.h"
#include "slCheck.h"
#include "slRasterShade.h"
#include "slRasterTransform.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

using namespace sortlast;

namespace
{
struct Counted
{
  std::vector<std::uint32_t> Count;
  ImageRGBAZ Image;
  RasterStats Stats;
};

Counted RenderCounted(const RasterScene& scene, int threads = 2,
  RasterShading shading = RasterShading::Flat)
{
  Counted c;
  c.Count.assign(static_cast<std::size_t>(scene.Width) * scene.Height, 0);
  RasterOptions o;
  o.NumberOfThreads = threads;
  o.Shading = shading;
  o.BandHeight = 8;
  o.CoverageCounter = c.Count.data();
  o.DrawOrder = RasterOptions::Order::Forward;
  Rasterizer r;
  std::string err;
  const bool ok = r.Render(scene, o, c.Image, &c.Stats, &err);
  SL_CHECK(ok);
  // The widest vector loops the CPU has drew it; the narrower ones and the
  // portable scalar loops must give the same counts and bytes, and so must
  // every level drawing the triangles in reverse order (GL_LESS), with and
  // without the counter (the HiZ test on).
  for (RasterSimd level : { RasterSimd::Scalar, RasterSimd::AVX2, RasterSimd::Best })
  {
    for (RasterOptions::Order order : { RasterOptions::Order::Forward, RasterOptions::Order::Reverse })
    {
      if (level == RasterSimd::Best && order == RasterOptions::Order::Forward)
      {
        continue;
      }
      std::vector<std::uint32_t> count(c.Count.size(), 0);
      RasterOptions lo = o;
      lo.Simd = level;
      lo.CoverageCounter = count.data();
      lo.DrawOrder = order;
      ImageRGBAZ im;
      RasterStats st;
      SL_CHECK(r.Render(scene, lo, im, &st));
      SL_CHECK(count == c.Count && im.Color == c.Image.Color && im.Depth == c.Image.Depth);
      SL_CHECK(st.Reversed == (order == RasterOptions::Order::Reverse));
      SL_CHECK(st.TrianglesRasterized == c.Stats.TrianglesRasterized && st.TrianglesEmpty == c.Stats.TrianglesEmpty &&
        st.TrianglesCulled == c.Stats.TrianglesCulled && st.TrianglesRejected == c.Stats.TrianglesRejected &&
        st.TrianglesClipped == c.Stats.TrianglesClipped);
      lo.CoverageCounter = nullptr;
      ImageRGBAZ im2;
      SL_CHECK(r.Render(scene, lo, im2));
      SL_CHECK(im2.Color == c.Image.Color && im2.Depth == c.Image.Depth);
    }
  }
  return c;
}

// Whether pixel i has the same depth and colour bytes in both images.
bool SamePixel(const ImageRGBAZ& a, const ImageRGBAZ& b, std::size_t i)
{
  return a.Depth[i] == b.Depth[i] &&
    std::equal(a.Color.begin() + 4 * i, a.Color.begin() + 4 * i + 4, b.Color.begin() + 4 * i);
}

// Pixels whose depth or colour bytes differ between two images of one size.
std::size_t DifferingPixels(const ImageRGBAZ& a, const ImageRGBAZ& b)
{
  std::size_t n = 0;
  for (std::size_t i = 0; i < a.NumberOfPixels(); ++i)
  {
    n += SamePixel(a, b, i) ? 0 : 1;
  }
  return n;
}

// The rasterizer's bounds hint (ImageRGBAZ::Bounds): known, and every pixel
// outside it is the clear value (RGBA 0, depth 1); it holds the rectangle
// ComputeBounds finds.
bool BoundsHintHolds(const ImageRGBAZ& im)
{
  const ImageBounds& b = im.Bounds;
  if (!b.Known)
  {
    return false;
  }
  for (int y = 0; y < im.Height; ++y)
  {
    for (int x = 0; x < im.Width; ++x)
    {
      if (x >= b.X0 && x < b.X1 && y >= b.Y0 && y < b.Y1)
      {
        continue;
      }
      const std::size_t i = static_cast<std::size_t>(y) * im.Width + x;
      if (im.Depth[i] != 1.0f || im.Color[4 * i] || im.Color[4 * i + 1] || im.Color[4 * i + 2] ||
        im.Color[4 * i + 3])
      {
        return false;
      }
    }
  }
  ImageRGBAZ exact = im;
  const std::uint8_t clear[4] = { 0, 0, 0, 0 };
  exact.ComputeBounds(clear);
  const ImageBounds& e = exact.Bounds;
  // (ComputeBounds knows nothing when a depth-1 pixel was drawn: the far
  // plane; the outside check above still held)
  return !e.Known || e.X1 <= e.X0 || (e.X0 >= b.X0 && e.X1 <= b.X1 && e.Y0 >= b.Y0 && e.Y1 <= b.Y1);
}

using rtest::ScreenScene;

void TestRandomTriangles()
{
  const int W = 64, H = 64;
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> coord(-8 * 256, 72 * 256);
  std::uniform_int_distribution<int> small(-4 * 256, 4 * 256);
  int mismatches = 0, covered = 0;
  std::vector<std::uint32_t> batchRef(W * H, 0);
  std::vector<double> batchPts;
  std::vector<std::uint32_t> batchTri;
  for (int it = 0; it < 600; ++it)
  {
    std::int64_t x[3], y[3];
    const int kind = it % 3;
    for (int k = 0; k < 3; ++k)
    {
      if (kind == 0)
      {
        x[k] = coord(rng);
        y[k] = coord(rng);
      }
      else
      {
        // small triangles near a random point; kind 2 snaps to whole/half pixels
        // so that centres fall on edges and vertices often
        const int cx = coord(rng) / 2 + 16 * 256, cy = coord(rng) / 2 + 16 * 256;
        x[k] = cx + small(rng);
        y[k] = cy + small(rng);
        if (kind == 2)
        {
          x[k] = (x[k] / 128) * 128;
          y[k] = (y[k] / 128) * 128;
        }
      }
    }
    std::vector<double> pts;
    for (int k = 0; k < 3; ++k)
    {
      pts.insert(pts.end(), { x[k] / 256.0, y[k] / 256.0, 0.0 });
      batchPts.insert(batchPts.end(), { x[k] / 256.0, y[k] / 256.0, 0.0 });
    }
    const std::uint32_t b = static_cast<std::uint32_t>(batchTri.size());
    batchTri.insert(batchTri.end(), { b, b + 1, b + 2 });
    const std::vector<std::uint32_t> tri = { 0, 1, 2 };
    const Counted c = RenderCounted(ScreenScene(W, H, pts, tri), 1 + it % 2);
    for (int py = 0; py < H; ++py)
    {
      for (int px = 0; px < W; ++px)
      {
        const bool ref = rtest::ReferenceCovers(x, y, px, py);
        batchRef[py * W + px] += ref ? 1 : 0;
        covered += ref ? 1 : 0;
        if ((c.Count[py * W + px] != 0) != ref || c.Count[py * W + px] > 1)
        {
          ++mismatches;
        }
      }
    }
  }
  std::printf("random triangles: %d covered pixels in the reference, %d mismatches\n", covered, mismatches);
  SL_CHECK(covered > 10000);
  SL_CHECK(mismatches == 0);
  // All at once, two threads: same per-pixel counts.
  const Counted all = RenderCounted(ScreenScene(W, H, batchPts, batchTri), 2);
  SL_CHECK(all.Count == batchRef);
  SL_CHECK(all.Stats.TrianglesSubmitted == 600);
}

void TestFillRuleQuads()
{
  const int W = 32, H = 32;
  // Quads whose edges pass exactly through pixel centres (x.5) and through
  // pixel corners (integers); each split along one diagonal or the other.
  int bad = 0;
  for (int variant = 0; variant < 4; ++variant)
  {
    const double off = (variant & 1) ? 0.5 : 0.0;
    const bool otherDiagonal = (variant & 2) != 0;
    std::vector<double> pts;
    std::vector<std::uint32_t> tri;
    // a 4 x 4 grid of adjacent quads of 6 x 5 pixels starting at (2 + off, 3 + off)
    for (int j = 0; j < 4; ++j)
    {
      for (int i = 0; i < 4; ++i)
      {
        const double x0 = 2 + off + 6 * i, x1 = x0 + 6, y0 = 3 + off + 5 * j, y1 = y0 + 5;
        const std::uint32_t b = static_cast<std::uint32_t>(pts.size() / 3);
        pts.insert(pts.end(), { x0, y0, 0, x1, y0, 0, x1, y1, 0, x0, y1, 0 });
        if (otherDiagonal)
        {
          tri.insert(tri.end(), { b, b + 1, b + 3, b + 1, b + 2, b + 3 });
        }
        else
        {
          tri.insert(tri.end(), { b, b + 1, b + 2, b, b + 2, b + 3 });
        }
      }
    }
    const Counted c = RenderCounted(ScreenScene(W, H, pts, tri), 2);
    // Expected: centre (px + .5) in [x0, x1) (left included), (py + .5) in
    // (y0, y1] (top included, y up) of the union [2+off, 26+off) x (3+off, 23+off].
    for (int py = 0; py < H; ++py)
    {
      for (int px = 0; px < W; ++px)
      {
        const double cx = px + 0.5, cy = py + 0.5;
        const bool in = cx >= 2 + off && cx < 26 + off && cy > 3 + off && cy <= 23 + off;
        if (c.Count[py * W + px] != (in ? 1u : 0u))
        {
          ++bad;
        }
      }
    }
  }
  std::printf("fill-rule quads: %d bad pixels\n", bad);
  SL_CHECK(bad == 0);
}

void TestJitteredGrid()
{
  // A grid of (n+1)^2 vertices spanning beyond the viewport, interior vertices
  // jittered off the grid by < 0.25 cell (no fold-overs; off the 1/256 lattice),
  // random diagonals: every pixel must be hit exactly once.
  const int W = 97, H = 61, n = 23;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> jit(-0.2, 0.2);
  std::vector<double> pts;
  const double x0 = -3.3, x1 = W + 2.7, y0 = -2.1, y1 = H + 4.2;
  for (int j = 0; j <= n; ++j)
  {
    for (int i = 0; i <= n; ++i)
    {
      double x = x0 + (x1 - x0) * i / n, y = y0 + (y1 - y0) * j / n;
      if (i > 0 && i < n && j > 0 && j < n)
      {
        x += jit(rng) * (x1 - x0) / n;
        y += jit(rng) * (y1 - y0) / n;
      }
      pts.insert(pts.end(), { x, y, 0.25 * std::sin(x * 0.1) });
    }
  }
  std::vector<std::uint32_t> tri;
  for (int j = 0; j < n; ++j)
  {
    for (int i = 0; i < n; ++i)
    {
      const std::uint32_t a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      if (rng() & 1)
      {
        tri.insert(tri.end(), { a, b, d, a, d, c });
      }
      else
      {
        tri.insert(tri.end(), { a, b, c, b, d, c });
      }
    }
  }
  int zero = 0, twice = 0;
  for (int threads = 1; threads <= 3; ++threads)
  {
    const Counted c = RenderCounted(ScreenScene(W, H, pts, tri), threads, RasterShading::Gouraud);
    for (std::uint32_t v : c.Count)
    {
      zero += v == 0;
      twice += v > 1;
    }
  }
  std::printf("jittered grid: %d pixels missed, %d hit twice\n", zero, twice);
  SL_CHECK(zero == 0 && twice == 0);
}

void TestFan()
{
  // 200 thin triangles around one centre, all sharing edges: the union is a
  // polygon, every pixel inside hit once, outside never (vs the reference).
  const int W = 80, H = 80;
  std::vector<double> pts = { 40.3, 39.7, 0 };
  const int n = 200;
  for (int i = 0; i < n; ++i)
  {
    const double a = 2 * M_PI * i / n;
    pts.insert(pts.end(), { 40.3 + 35 * std::cos(a), 39.7 + 33 * std::sin(a), 0 });
  }
  std::vector<std::uint32_t> tri;
  for (int i = 0; i < n; ++i)
  {
    tri.insert(tri.end(), { 0u, static_cast<std::uint32_t>(1 + i), static_cast<std::uint32_t>(1 + (i + 1) % n) });
  }
  const Counted c = RenderCounted(ScreenScene(W, H, pts, tri), 2);
  int twice = 0, wrong = 0;
  for (int py = 0; py < H; ++py)
  {
    for (int px = 0; px < W; ++px)
    {
      int ref = 0;
      for (int i = 0; i < n; ++i)
      {
        std::int64_t x[3], y[3];
        for (int k = 0; k < 3; ++k)
        {
          const std::uint32_t v = tri[3 * i + k];
          x[k] = static_cast<std::int64_t>(std::floor(pts[3 * v] * 256 + 0.5));
          y[k] = static_cast<std::int64_t>(std::floor(pts[3 * v + 1] * 256 + 0.5));
        }
        ref += rtest::ReferenceCovers(x, y, px, py) ? 1 : 0;
      }
      twice += c.Count[py * W + px] > 1;
      wrong += static_cast<int>(c.Count[py * W + px]) != ref;
    }
  }
  std::printf("fan: %d hit twice, %d differ from the reference\n", twice, wrong);
  SL_CHECK(twice == 0 && wrong == 0);
}

void TestClosedSphere()
{
  // A closed icosphere in perspective: a ray through a pixel centre enters
  // and leaves once, so every pixel is hit 0 or 2 times; its centre twice.
  rtest::Mesh m = rtest::Icosphere(4);
  RasterScene s;
  s.Width = 151;
  s.Height = 127;
  const double eye[3] = { 0.3, 0.2, 3.5 }, at[3] = { 0, 0, 0 }, up[3] = { 0, 1, 0 };
  rtest::LookAt(eye, at, up, s.Camera.View);
  rtest::Perspective(40, 151.0 / 127.0, 0.5, 10, s.Camera.Projection);
  std::copy(eye, eye + 3, s.Camera.Position);
  s.Meshes.push_back(rtest::MakeMesh(m));
  int odd = 0, two = 0, more = 0;
  for (int threads = 1; threads <= 2; ++threads)
  {
    const Counted c = RenderCounted(s, threads, RasterShading::Gouraud);
    for (std::uint32_t v : c.Count)
    {
      odd += (v & 1);
      two += v == 2;
      more += v > 2;
    }
    SL_CHECK(c.Count[63 * 151 + 75] == 2);
  }
  std::printf("closed sphere: %d pixels hit twice, %d odd, %d more than twice\n", two, odd, more);
  SL_CHECK(odd == 0 && more == 0 && two > 2000);
}

void TestThreadsAndSizes()
{
  rtest::Mesh m = rtest::Icosphere(3);
  RasterScene s;
  s.Width = 200;
  s.Height = 150;
  const double eye[3] = { 0, 0, 3 }, at[3] = { 0, 0, 0 }, up[3] = { 0, 1, 0 };
  rtest::LookAt(eye, at, up, s.Camera.View);
  rtest::Perspective(30, 200.0 / 150.0, 0.5, 10, s.Camera.Projection);
  std::copy(eye, eye + 3, s.Camera.Position);
  s.Meshes.push_back(rtest::MakeMesh(m));
  s.Meshes.back().Material.Specular = 0.5;
  s.Meshes.back().Material.SpecularPower = 20;
  s.Lights.push_back(RasterLight());
  for (RasterShading sh : { RasterShading::Flat, RasterShading::Gouraud, RasterShading::Phong })
  {
    ImageRGBAZ ref;
    for (int threads = 1; threads <= 3; ++threads)
    {
      RasterOptions o;
      o.NumberOfThreads = threads;
      o.Shading = sh;
      o.BandHeight = threads == 3 ? 7 : 32;
      Rasterizer r;
      ImageRGBAZ im;
      SL_CHECK(r.Render(s, o, im));
      if (threads == 1)
      {
        ref = im;
        SL_CHECK(im.CountActivePixels() > 3000);
      }
      else
      {
        SL_CHECK(im.Color == ref.Color && im.Depth == ref.Depth);
      }
    }
  }
  // Phong with a mesh without normals (lit per triangle) drawn over a Phong
  // mesh: the front mesh's pixels must keep its own colour (same as Gouraud,
  // where both modes light it the same way).
  {
    RasterScene q;
    rtest::PixelCamera(q, 40, 30);
    q.Lights.push_back(RasterLight());
    const std::vector<double> pts = { 2, 2, -0.5, 38, 2, -0.5, 38, 28, -0.5, 2, 28, -0.5, // back
      10, 5, 0.5, 30, 5, 0.5, 30, 25, 0.5, 10, 25, 0.5 };                                 // front
    const std::vector<float> nrm(12, 0.0f);
    std::vector<float> n2(nrm);
    for (int v = 0; v < 4; ++v)
    {
      n2[3 * v + 2] = 1.0f;
    }
    const std::vector<std::uint32_t> tb = { 0, 1, 2, 0, 2, 3 }, tf = { 4, 5, 6, 4, 6, 7 };
    RasterMesh back, front;
    back.PointsDouble = pts.data();
    back.NumberOfPoints = 8;
    back.Triangles = tb.data();
    back.NumberOfTriangles = 2;
    back.Normals = nullptr;
    std::vector<float> nAll(24, 0.0f);
    for (int v = 0; v < 8; ++v)
    {
      nAll[3 * v + 2] = 1.0f;
    }
    back.Normals = nAll.data();
    back.Material.DiffuseColor[1] = 0.2;
    front = back;
    front.Normals = nullptr; // face normals: lit per triangle in every mode
    front.Triangles = tf.data();
    front.Material.DiffuseColor[0] = 0.3;
    q.Meshes.push_back(back);
    q.Meshes.push_back(front);
    ImageRGBAZ g, p;
    RasterOptions o;
    Rasterizer r;
    o.Shading = RasterShading::Gouraud;
    SL_CHECK(r.Render(q, o, g));
    o.Shading = RasterShading::Phong;
    SL_CHECK(r.Render(q, o, p));
    const std::size_t i = 15 * 40 + 20; // inside the front quad
    SL_CHECK(std::equal(g.Color.begin() + 4 * i, g.Color.begin() + 4 * i + 4, p.Color.begin() + 4 * i));
    SL_CHECK(g.Color[4 * i] != g.Color[4 * (3 * 40 + 3)]); // and differs from the back quad
  }
  // 1x1 and 0x0
  Rasterizer r;
  ImageRGBAZ im;
  RasterOptions o;
  s.Width = s.Height = 1;
  SL_CHECK(r.Render(s, o, im));
  SL_CHECK(im.Width == 1 && im.Height == 1 && im.Depth[0] < 1.0f && im.Color[3] == 255);
  s.Width = s.Height = 0;
  SL_CHECK(r.Render(s, o, im));
  SL_CHECK(im.NumberOfPixels() == 0);
  s.Width = 20000;
  s.Height = 10;
  std::string err;
  SL_CHECK(!r.Render(s, o, im, nullptr, &err) && !err.empty());
  // empty scene: background everywhere
  RasterScene e;
  e.Width = 5;
  e.Height = 3;
  SL_CHECK(r.Render(e, o, im));
  bool clear = true;
  for (std::size_t i = 0; i < im.NumberOfPixels(); ++i)
  {
    clear = clear && im.Depth[i] == 1.0f && im.Color[4 * i] == 0 && im.Color[4 * i + 3] == 0;
  }
  SL_CHECK(clear);
  SL_CHECK(im.Bounds.Known && im.Bounds.X1 <= im.Bounds.X0);
}

// Scalar, AVX2 and AVX-512 pixel and vertex loops (whichever the CPU has;
// the rest fall back) give identical bytes: triangles from sub-pixel to 90 pixels (the
// vector loops take those within 64 pixels), in perspective with a strong
// 1/w gradient (perspective-correct colours), per-vertex colours, at the
// image's edges (masked loads past the last row), every shading mode, 1 and
// 2 threads, odd band heights.
void TestSimdLevels()
{
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const int w = 173, h = 91;
  std::vector<double> pts;
  std::vector<float> nrm;
  std::vector<std::uint8_t> col;
  std::vector<std::uint32_t> tri;
  for (int t = 0; t < 3000; ++t)
  {
    const double size = t % 10 == 0 ? 90 : (t % 3 == 0 ? 12 : 3.5);
    const double cx = -5 + (w + 10) * U(rng), cy = -5 + (h + 10) * U(rng), cz = -0.9 + 1.8 * U(rng);
    for (int k = 0; k < 3; ++k)
    {
      // z within [-1, 1] (PixelCamera's range); the perspective view below
      // stretches it
      pts.insert(pts.end(), { cx + size * (U(rng) - 0.5), cy + size * (U(rng) - 0.5),
                              std::max(-0.99, std::min(0.99, cz + 0.6 * (U(rng) - 0.5))) });
      const double a = 6.28 * U(rng), b = 0.3 + 0.7 * U(rng);
      nrm.insert(nrm.end(), { float(b * std::cos(a)), float(b * std::sin(a)), float(std::sqrt(1 - b * b)) });
      col.insert(col.end(), { std::uint8_t(rng()), std::uint8_t(rng()), std::uint8_t(rng()), 255 });
      tri.push_back(static_cast<std::uint32_t>(tri.size()));
    }
  }
  // some to drop: an index out of range, a NaN vertex, a zero-area triangle
  // (each in the first 16-triangle block and again later)
  for (std::size_t base : { std::size_t(0), std::size_t(2000) })
  {
    tri[3 * (base + 5) + 1] = 999999;
    pts[3 * (3 * (base + 7))] = std::nan("");
    for (int k = 0; k < 3; ++k)
    {
      pts[3 * (3 * (base + 9) + 1) + k] = pts[3 * (3 * (base + 9)) + k];
    }
  }
  const std::vector<float> ptsF(pts.begin(), pts.end());
  for (int persp = 0; persp < 3; ++persp)
  {
    RasterScene s = ScreenScene(w, h, pts, tri);
    if (persp > 0)
    {
      // the same points seen in perspective from close by: large 1/w ratios
      const double eye[3] = { w / 2.0, h / 2.0, 60 }, at[3] = { w / 2.0, h / 2.0, 0 }, up[3] = { 0, 1, 0 };
      rtest::LookAt(eye, at, up, s.Camera.View);
      // model matrix: z scaled by 40 (points 20..100 from the eye); float
      // points (the vertex loops read both kinds)
      s.Meshes[0].Matrix[10] = 40;
      s.Meshes[0].PointsDouble = nullptr;
      s.Meshes[0].PointsFloat = ptsF.data();
      rtest::Perspective(110, double(w) / h, 1, 200, s.Camera.Projection);
      std::copy(eye, eye + 3, s.Camera.Position);
      s.Camera.Parallel = false;
    }
    s.Meshes[0].Normals = nrm.data();
    s.Meshes[0].Colors = col.data();
    s.Meshes[0].Material.Specular = 0.4;
    s.Meshes[0].Material.SpecularPower = 10;
    s.Lights.push_back(RasterLight());
    if (persp == 2)
    {
      // general lighting (two lights, one a scene light) and one mesh colour
      s.Lights[0].Intensity = 0.7;
      RasterLight l;
      l.Type = RasterLightType::SceneLight;
      l.Position[0] = 50;
      l.Position[1] = -30;
      l.Position[2] = 80;
      l.FocalPoint[0] = w / 2.0;
      l.FocalPoint[1] = h / 2.0;
      l.Color[1] = 0.6;
      s.Lights.push_back(l);
      s.Meshes[0].Colors = nullptr;
      s.Meshes[0].Color[0] = 200;
      s.Meshes[0].Color[1] = 120;
      s.Meshes[0].Color[3] = 230;
      s.Meshes[0].Material.Ambient = 0.2;
    }
    for (RasterShading sh : { RasterShading::Flat, RasterShading::Gouraud, RasterShading::Phong })
    {
      for (int threads = 1; threads <= 2; ++threads)
      {
        ImageRGBAZ ref;
        RasterStats refStats;
        std::size_t mismatches = 0;
        for (int run = 0; run < 6; ++run)
        {
          // each level first to last, then last to first (GL_LESS)
          const RasterSimd level = run % 3 == 0 ? RasterSimd::Scalar : (run % 3 == 1 ? RasterSimd::AVX2 : RasterSimd::AVX512);
          RasterOptions o;
          o.NumberOfThreads = threads;
          o.Shading = sh;
          o.BandHeight = 13;
          o.Simd = level;
          o.DrawOrder = run < 3 ? RasterOptions::Order::Forward : RasterOptions::Order::Reverse;
          Rasterizer r;
          ImageRGBAZ im;
          RasterStats st;
          SL_CHECK(r.Render(s, o, im, &st));
          if (run == 0)
          {
            refStats = st;
            ref = im;
            SL_CHECK(im.CountActivePixels() > static_cast<std::size_t>(w * h / 2));
            continue;
          }
          SL_CHECK(BoundsHintHolds(im));
          // the vector triangle classifier counts like the scalar path
          SL_CHECK(st.TrianglesRasterized == refStats.TrianglesRasterized &&
            st.TrianglesEmpty == refStats.TrianglesEmpty && st.TrianglesCulled == refStats.TrianglesCulled &&
            st.TrianglesRejected == refStats.TrianglesRejected && st.TrianglesClipped == refStats.TrianglesClipped);
          mismatches += DifferingPixels(im, ref);
        }
        std::printf("simd levels: perspective %d shading %d threads %d: %zu pixels differ from scalar (both orders)\n",
          persp, int(sh), threads, mismatches);
        SL_CHECK(mismatches == 0);
      }
    }
  }
}
} // namespace

// The vertex shader's AVX-512 loop against its scalar loop, directly: random
// eye positions and unit normals, every lighting complexity (unlit, one
// headlight, two lights with a scene light), with and without vertex
// colours and specular, perspective and parallel views. (On a CPU without
// AVX-512 both calls run the scalar loop.)
void TestShadeVertices()
{
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> U(-1.0f, 1.0f);
  const std::size_t n = 1003; // not a multiple of 16: the scalar tail too
  std::vector<float> p(3 * n), nn(3 * n);
  std::vector<std::uint32_t> c(n), a(n), b(n);
  for (std::size_t i = 0; i < n; ++i)
  {
    float l2 = 0;
    for (int k = 0; k < 3; ++k)
    {
      p[3 * i + k] = 10 * U(rng);
      nn[3 * i + k] = U(rng);
      l2 += nn[3 * i + k] * nn[3 * i + k];
    }
    p[3 * i + 2] -= 30;
    for (int k = 0; k < 3; ++k)
    {
      nn[3 * i + k] /= std::sqrt(l2);
    }
    c[i] = static_cast<std::uint32_t>(rng());
  }
  std::size_t mismatches = 0, cases = 0;
  for (int lights = 0; lights < 3; ++lights)
  {
    RasterScene sc;
    if (lights >= 1)
    {
      sc.Lights.push_back(RasterLight());
    }
    if (lights == 2)
    {
      sc.Lights[0].Intensity = 0.8;
      RasterLight l;
      l.Type = RasterLightType::SceneLight;
      l.Position[0] = 5;
      l.Position[1] = -3;
      l.Position[2] = 8;
      l.Color[2] = 0.5;
      sc.Lights.push_back(l);
    }
    RasterLighting L;
    PrepareLighting(sc, L);
    SL_CHECK(L.Complexity == lights);
    for (int variant = 0; variant < 8; ++variant)
    {
      RasterMesh m;
      m.Colors = (variant & 1) ? reinterpret_cast<const std::uint8_t*>(c.data()) : nullptr;
      m.Material.Specular = (variant & 2) ? 0.6 : 0.0;
      m.Material.SpecularPower = 7;
      m.Material.Ambient = 0.15;
      m.Material.Diffuse = 0.75;
      RasterShadeMaterial mat;
      PrepareShadeMaterial(m, mat);
      const bool parallel = (variant & 4) != 0;
      ShadeVertices(L, mat, parallel, p.data(), nn.data(), c.data(), a.data(), n, false);
      ShadeVertices(L, mat, parallel, p.data(), nn.data(), c.data(), b.data(), n, true);
      for (std::size_t i = 0; i < n; ++i)
      {
        mismatches += a[i] != b[i] ? 1 : 0;
      }
      ++cases;
    }
  }
  std::printf("vertex shader: %zu of %zu vertices differ between the scalar and vector loops\n", mismatches,
    cases * n);
  SL_CHECK(mismatches == 0);
}

// Threads split the triangles into contiguous ranges drawn into their own
// buffers, then merged: the merge must leave what one thread drawing all
// triangles in order leaves, also where fragments tie in depth (coplanar
// overlapping triangles, GL_LEQUAL: the later one wins) and on the far plane
// (depth 1, the background's value). 30000 triangles on 3 depths only.
void TestThreadMergeOrder()
{
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const int w = 97, h = 61;
  std::vector<double> pts;
  std::vector<std::uint8_t> col;
  std::vector<std::uint32_t> tri;
  const double zs[3] = { -1.0, 0.0, 0.5 };
  for (int t = 0; t < 30000; ++t)
  {
    const double cx = w * U(rng), cy = h * U(rng), z = zs[rng() % 3], size = 2 + 6 * U(rng);
    const std::uint8_t r = std::uint8_t(rng()), g = std::uint8_t(rng());
    for (int k = 0; k < 3; ++k)
    {
      pts.insert(pts.end(), { cx + size * (U(rng) - 0.5), cy + size * (U(rng) - 0.5), z });
      col.insert(col.end(), { r, g, std::uint8_t(t), 255 });
      tri.push_back(static_cast<std::uint32_t>(tri.size()));
    }
  }
  RasterScene s = ScreenScene(w, h, pts, tri);
  s.Meshes[0].Colors = col.data();
  ImageRGBAZ ref;
  RasterStats refStats;
  std::vector<std::uint32_t> refCount;
  // 1 thread, then 2 and 3 as triangle ranges (merged), then as bands;
  // first to last, then all of it again last to first (GL_LESS; the
  // triangles at 3 depths tie everywhere)
  for (int run = 0; run < 10; ++run)
  {
    const int k = run % 5;
    const int threads = k == 0 ? 1 : (k % 2 ? 2 : 3);
    const RasterOptions::Split split = k < 3 ? RasterOptions::Split::Ranges : RasterOptions::Split::Bands;
    const RasterOptions::Order order = run < 5 ? RasterOptions::Order::Forward : RasterOptions::Order::Reverse;
    std::vector<std::uint32_t> count(static_cast<std::size_t>(w) * h, 0);
    RasterOptions o;
    o.NumberOfThreads = threads;
    o.ThreadSplit = split;
    o.Shading = RasterShading::Gouraud;
    o.CoverageCounter = count.data();
    o.DrawOrder = order;
    Rasterizer r;
    ImageRGBAZ im;
    RasterStats st;
    SL_CHECK(r.Render(s, o, im, &st));
    SL_CHECK(st.Reversed == (order == RasterOptions::Order::Reverse));
    if (run == 0)
    {
      refStats = st;
      ref = im;
      refCount = count;
      std::size_t far = 0;
      for (float d : im.Depth)
      {
        far += d == 1.0f ? 1 : 0;
      }
      // something was drawn on the far plane or left as background, and ties
      // happened (more fragments than pixels)
      std::size_t frags = 0;
      for (auto c : count)
      {
        frags += c;
      }
      std::printf("merge order: %zu fragments on %d pixels, %zu at depth 1\n", frags, w * h, far);
      SL_CHECK(frags > 10 * static_cast<std::size_t>(w * h) && far > 0);
      continue;
    }
    const std::size_t diff = DifferingPixels(im, ref);
    SL_CHECK(BoundsHintHolds(im));
    // the statistics count each triangle once in either split
    SL_CHECK(st.TrianglesRasterized == refStats.TrianglesRasterized && st.TrianglesEmpty == refStats.TrianglesEmpty &&
      st.TrianglesCulled == refStats.TrianglesCulled && st.TrianglesRejected == refStats.TrianglesRejected &&
      st.TrianglesClipped == refStats.TrianglesClipped && st.Threads == threads);
    // and without the coverage counter (the HiZ test on)
    o.CoverageCounter = nullptr;
    ImageRGBAZ im2;
    SL_CHECK(r.Render(s, o, im2));
    const bool same2 = im2.Color == ref.Color && im2.Depth == ref.Depth;
    std::printf("merge order: %s, %d threads as %s: %zu pixels differ from 1 thread forward (%s without counter)\n",
      order == RasterOptions::Order::Reverse ? "reverse" : "forward", threads,
      split == RasterOptions::Split::Bands ? "bands" : "ranges", diff, same2 ? "none" : "SOME");
    SL_CHECK(diff == 0 && count == refCount && same2);
  }
}

// The HiZ test (AVX-512 Gouraud path: triangles behind the farthest depth of
// every 8 x 8 tile they touch are skipped) must not change a byte: five
// layers of 3-pixel triangles drawn front to back (the later layers are
// hidden), then the first layer once more with other colours: equal
// depths, so under GL_LEQUAL the copy must win every pixel it covers (same
// colour and depth as the copy drawn alone). Every SIMD level gives the
// same bytes and statistics; with AVX-512 some triangles were hidden. Two
// threads give the same bytes too.
void TestHiZ()
{
  std::mt19937 rng(11);
  const int w = 96, h = 88;
  std::vector<double> pts;
  std::vector<float> nrm;
  std::vector<std::uint8_t> col;
  std::vector<std::uint32_t> tri;
  auto layer = [&](double z0, bool jitter, double slope) {
    std::uniform_real_distribution<double> U(-0.4, 0.4);
    for (double y = 4; y < h - 4; y += 3)
    {
      for (double x = 4; x < w - 4; x += 3)
      {
        const double c[4][2] = { { x, y }, { x + 3, y }, { x + 3, y + 3 }, { x, y + 3 } };
        double q[4][2];
        for (int k = 0; k < 4; ++k)
        {
          q[k][0] = c[k][0] + (jitter ? U(rng) : 0.0);
          q[k][1] = c[k][1] + (jitter ? U(rng) : 0.0);
        }
        for (const int* t : { (const int[3]){ 0, 1, 2 }, (const int[3]){ 0, 2, 3 } })
        {
          for (int k = 0; k < 3; ++k)
          {
            const double px = q[t[k]][0], py = q[t[k]][1];
            pts.insert(pts.end(), { px, py, z0 + slope * (0.004 * px - 0.003 * py) });
            nrm.insert(nrm.end(), { 0.0f, 0.0f, 1.0f });
            col.insert(col.end(), { std::uint8_t(rng()), std::uint8_t(rng()), std::uint8_t(rng()), 255 });
            tri.push_back(static_cast<std::uint32_t>(tri.size()));
          }
        }
      }
    }
  };
  // nearer = larger z (PixelCamera); the first layer jittered and flat (a
  // tile's farthest depth is then the copy's depth: a bound off by 1 ulp
  // hides it), the others sloped
  for (int l = 0; l < 5; ++l)
  {
    layer(0.5 - 0.25 * l, l == 0, l == 0 ? 0.0 : 0.1);
  }
  const std::size_t first = pts.size() / 5; // points of layer 0
  const std::size_t copyBegin = pts.size();
  for (std::size_t i = 0; i < first; ++i)
  {
    pts.push_back(pts[i]);
  }
  for (std::size_t i = 0; i < first / 3; ++i)
  {
    nrm.insert(nrm.end(), { 0.0f, 0.0f, 1.0f });
    col.insert(col.end(), { std::uint8_t(rng()), std::uint8_t(rng()), std::uint8_t(rng()), 255 });
    tri.push_back(static_cast<std::uint32_t>(tri.size()));
  }
  RasterScene s = ScreenScene(w, h, pts, tri);
  s.Meshes[0].Normals = nrm.data();
  s.Meshes[0].Colors = col.data();
  s.Lights.push_back(RasterLight());
  // the copy alone
  const std::vector<double> copyPts(pts.begin() + copyBegin, pts.end());
  std::vector<std::uint32_t> copyTri(first / 3);
  for (std::size_t i = 0; i < copyTri.size(); ++i)
  {
    copyTri[i] = static_cast<std::uint32_t>(i);
  }
  const std::vector<float> copyNrm(nrm.begin() + copyBegin, nrm.end());
  const std::vector<std::uint8_t> copyCol(col.begin() + 4 * (copyBegin / 3), col.end());
  RasterScene sc = ScreenScene(w, h, copyPts, copyTri);
  sc.Meshes[0].Normals = copyNrm.data();
  sc.Meshes[0].Colors = copyCol.data();
  sc.Lights.push_back(RasterLight());
  RasterOptions o;
  o.NumberOfThreads = 1;
  o.Shading = RasterShading::Gouraud;
  Rasterizer r;
  ImageRGBAZ alone;
  SL_CHECK(r.Render(sc, o, alone));
  ImageRGBAZ ref;
  RasterStats refStats;
  for (RasterSimd level : { RasterSimd::Scalar, RasterSimd::AVX2, RasterSimd::AVX512 })
  {
    o.Simd = level;
    ImageRGBAZ im;
    RasterStats st;
    SL_CHECK(r.Render(s, o, im, &st));
    std::size_t copyPx = 0, wrong = 0;
    for (std::size_t i = 0; i < im.NumberOfPixels(); ++i)
    {
      if (alone.Depth[i] < 1.0f)
      {
        ++copyPx;
        wrong += SamePixel(im, alone, i) ? 0 : 1;
      }
    }
    std::printf("hiz: level %d: %zu of %zu triangles hidden; the tied copy wrong in %zu of %zu pixels\n",
      int(level), st.TrianglesHidden, st.TrianglesRasterized, wrong, copyPx);
    SL_CHECK(wrong == 0 && copyPx > static_cast<std::size_t>(w * h / 2));
    if (level == RasterSimd::Scalar)
    {
      ref = im;
      refStats = st;
      SL_CHECK(st.TrianglesHidden == 0);
      continue;
    }
    SL_CHECK(im.Color == ref.Color && im.Depth == ref.Depth);
    SL_CHECK(st.TrianglesRasterized == refStats.TrianglesRasterized && st.TrianglesEmpty == refStats.TrianglesEmpty &&
      st.TrianglesCulled == refStats.TrianglesCulled);
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
    if (level == RasterSimd::AVX512 && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
      __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("bmi2"))
    {
      // most of layers 1-4 lie behind layer 0 (drawn first)
      SL_CHECK(st.TrianglesHidden > st.TrianglesRasterized / 3);
    }
    else
#endif
    {
      SL_CHECK(st.TrianglesHidden == 0);
    }
  }
  // two threads (two triangle ranges, each with its own tiles; the second
  // one's buffer starts at depth 2), merged: the same bytes
  o.Simd = RasterSimd::Best;
  o.NumberOfThreads = 2;
  // (and 1 or 2 threads drawing last to first: the copy first, GL_LESS)
  for (int run = 0; run < 4; ++run)
  {
    const RasterOptions::Split split = run % 2 ? RasterOptions::Split::Bands : RasterOptions::Split::Ranges;
    o.ThreadSplit = split;
    o.NumberOfThreads = run == 2 ? 1 : 2;
    o.DrawOrder = run < 2 ? RasterOptions::Order::Forward : RasterOptions::Order::Reverse;
    ImageRGBAZ im2;
    RasterStats st2;
    SL_CHECK(r.Render(s, o, im2, &st2));
    std::printf("hiz: %s, %d threads as %s: %zu hidden, %zu rasterized, %s\n", run < 2 ? "forward" : "reverse",
      o.NumberOfThreads, split == RasterOptions::Split::Bands ? "bands" : "ranges", st2.TrianglesHidden,
      st2.TrianglesRasterized, im2.Color == ref.Color && im2.Depth == ref.Depth ? "same bytes" : "DIFFERENT bytes");
    SL_CHECK(st2.Threads == o.NumberOfThreads && im2.Color == ref.Color && im2.Depth == ref.Depth &&
      st2.TrianglesRasterized == refStats.TrianglesRasterized);
  }
}

// Drawing order (RasterOptions::DrawOrder): last to first with GL_LESS must
// leave the bytes first to last with GL_LEQUAL leaves, on a scene made of
// exact ties. Four meshes share one jittered grid of ~2-pixel triangles on a
// sloped plane (shared edges, identical vertices: equal depths), each with
// its own colours: mesh 2 holds two interleaved coplanar copies, mesh 3 a
// flat-coloured copy without normals plus large (> 64 px) triangles, ones
// crossing the near and far planes (clipped) and ones on the far plane
// (depth exactly 1); mesh 4, below the grid, two interleaved copies of
// one-pixel triangles (half of them on the far plane). Every shading mode,
// SIMD level and thread split.
// Ties decide the image: drawing the sequence reversed (forward, GL_LEQUAL),
// i.e. what reverse with GL_LEQUAL would give, must differ. Then Auto: a
// sequence drawn back to front is reversed (and, with AVX-512, more is
// hidden), one drawn front to back is not; both give the forward bytes.
void TestDrawOrder()
{
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> J(-0.45, 0.45);
  const int w = 122, h = 92, gx = 61, gy = 31;
  std::vector<double> pts;
  for (int j = 0; j < gy; ++j)
  {
    for (int i = 0; i < gx; ++i)
    {
      const double x = 1 + 2 * i + (i > 0 && i + 1 < gx ? J(rng) : 0.0);
      const double y = 1 + 2 * j + (j > 0 && j + 1 < gy ? J(rng) : 0.0);
      pts.insert(pts.end(), { x, y, 0.2 + 0.004 * x - 0.003 * y });
    }
  }
  const std::uint32_t ng = static_cast<std::uint32_t>(pts.size() / 3);
  std::vector<std::uint32_t> grid;
  for (int j = 0; j + 1 < gy; ++j)
  {
    for (int i = 0; i + 1 < gx; ++i)
    {
      const std::uint32_t a = j * gx + i, b = a + 1, c = a + gx, d = c + 1;
      grid.insert(grid.end(), { a, b, d, a, d, c });
    }
  }
  // mesh 2's points: the grid twice (identical coordinates)
  std::vector<double> pts2(pts);
  pts2.insert(pts2.end(), pts.begin(), pts.end());
  std::vector<std::uint32_t> tri2;
  for (std::size_t t = 0; t < grid.size() / 3; ++t)
  {
    for (std::uint32_t copy : { 0u, 1u })
    {
      // the copies interleaved (ties inside 16-triangle batches)
      for (int k = 0; k < 3; ++k)
      {
        tri2.push_back(grid[3 * t + k] + copy * ng);
      }
    }
  }
  // mesh 3: the grid, then large, clipped and far-plane triangles
  std::vector<double> pts3(pts);
  std::vector<std::uint32_t> tri3(grid);
  auto add3 = [&](double x0, double y0, double z0, double x1, double y1, double z1, double x2, double y2, double z2) {
    const std::uint32_t b = static_cast<std::uint32_t>(pts3.size() / 3);
    pts3.insert(pts3.end(), { x0, y0, z0, x1, y1, z1, x2, y2, z2 });
    tri3.insert(tri3.end(), { b, b + 1, b + 2 });
  };
  add3(5, 5, 0.1, 110, 10, 0.5, 40, 85, 0.3);     // large
  add3(3, 80, 1.6, 118, 60, -0.2, 60, 2, 0.4);    // crosses the near plane
  add3(10, 20, -1.5, 100, 30, 0.9, 30, 90, 0.35); // crosses the far plane
  add3(0, 0, -1, 122, 0, -1, 0, 92, -1);          // on the far plane
  add3(0, 0, -1, 122, 0, -1, 0, 92, -1);          // twice
  add3(122, 92, -1, 0, 92, -1, 122, 0, -1);
  // mesh 4: one-pixel triangles, each twice (own points, same coordinates)
  std::vector<double> pts4;
  std::vector<std::uint32_t> tri4;
  for (int y = 64; y < 90; ++y)
  {
    for (int x = 2; x < 120; ++x)
    {
      for (int copy = 0; copy < 2; ++copy)
      {
        const double z = x < 60 ? -1.0 : 0.1 + 0.002 * x;
        const std::uint32_t b = static_cast<std::uint32_t>(pts4.size() / 3);
        pts4.insert(pts4.end(), { x + 0.1, y + 0.1, z, x + 0.9, y + 0.3, z, x + 0.4, y + 0.9, z });
        tri4.insert(tri4.end(), { b, b + 1, b + 2 });
      }
    }
  }
  auto colours = [&](std::size_t n) {
    std::vector<std::uint8_t> c;
    for (std::size_t i = 0; i < n; ++i)
    {
      c.insert(c.end(), { std::uint8_t(rng()), std::uint8_t(rng()), std::uint8_t(rng()), 255 });
    }
    return c;
  };
  const std::vector<std::uint8_t> c0 = colours(ng), c1 = colours(ng), c2 = colours(2 * ng);
  const std::vector<std::uint8_t> c4 = colours(pts4.size() / 3);
  const std::size_t nn = std::max<std::size_t>(2 * ng, pts4.size() / 3);
  std::vector<float> n0(3 * nn);
  for (std::size_t i = 0; i < nn; ++i)
  {
    const double a = 6.28 * (rng() % 1000) / 1000.0;
    n0[3 * i] = float(0.3 * std::cos(a));
    n0[3 * i + 1] = float(0.3 * std::sin(a));
    n0[3 * i + 2] = 0.9f;
  }
  RasterScene s;
  rtest::PixelCamera(s, w, h);
  auto mesh = [](const std::vector<double>& p, const std::vector<std::uint32_t>& t, const std::uint8_t* c,
                const float* n) {
    RasterMesh m;
    m.PointsDouble = p.data();
    m.NumberOfPoints = p.size() / 3;
    m.Triangles = t.data();
    m.NumberOfTriangles = t.size() / 3;
    m.Colors = c;
    m.Normals = n;
    m.Material.Specular = 0.3;
    m.Material.SpecularPower = 8;
    return m;
  };
  s.Meshes.push_back(mesh(pts, grid, c0.data(), n0.data()));
  s.Meshes.push_back(mesh(pts, grid, c1.data(), n0.data()));
  s.Meshes.push_back(mesh(pts2, tri2, c2.data(), n0.data()));
  s.Meshes.push_back(mesh(pts3, tri3, nullptr, nullptr));
  s.Meshes.push_back(mesh(pts4, tri4, c4.data(), n0.data()));
  s.Meshes[3].Color[0] = 40;
  s.Meshes[3].Color[1] = 220;
  s.Lights.push_back(RasterLight());
  // the whole sequence reversed, as one would draw it with GL_LEQUAL
  std::vector<std::vector<std::uint32_t>> rev;
  RasterScene sr = s;
  sr.Meshes.clear();
  const int nm = static_cast<int>(s.Meshes.size());
  for (int m = nm - 1; m >= 0; --m)
  {
    const RasterMesh& src = s.Meshes[m];
    std::vector<std::uint32_t> t(src.Triangles, src.Triangles + 3 * src.NumberOfTriangles);
    std::vector<std::uint32_t> r(t.size());
    for (std::size_t i = 0; i < src.NumberOfTriangles; ++i)
    {
      std::copy(t.begin() + 3 * i, t.begin() + 3 * i + 3, r.end() - 3 * (i + 1));
    }
    rev.push_back(std::move(r));
  }
  for (int m = nm - 1; m >= 0; --m)
  {
    RasterMesh rm = s.Meshes[m];
    rm.Triangles = rev[nm - 1 - m].data();
    sr.Meshes.push_back(rm);
  }
  for (RasterShading sh : { RasterShading::Flat, RasterShading::Gouraud, RasterShading::Phong })
  {
    RasterOptions o;
    o.Shading = sh;
    o.NumberOfThreads = 1;
    o.Simd = RasterSimd::Scalar;
    o.DrawOrder = RasterOptions::Order::Forward;
    Rasterizer r;
    ImageRGBAZ ref, flipped;
    RasterStats refStats;
    SL_CHECK(r.Render(s, o, ref, &refStats));
    SL_CHECK(r.Render(sr, o, flipped));
    const std::size_t flippedDiff = DifferingPixels(ref, flipped);
    std::size_t far = 0;
    for (float d : ref.Depth)
    {
      far += d == 1.0f ? 1 : 0;
    }
    std::size_t worst = 0;
    int runs = 0;
    for (RasterSimd level : { RasterSimd::Scalar, RasterSimd::AVX2, RasterSimd::AVX512 })
    {
      for (int split = 0; split < 4; ++split)
      {
        for (RasterOptions::Order order : { RasterOptions::Order::Forward, RasterOptions::Order::Reverse })
        {
          RasterOptions lo = o;
          lo.Simd = level;
          lo.NumberOfThreads = split == 0 ? 1 : (split == 3 ? 3 : 2);
          lo.ThreadSplit = split == 1 ? RasterOptions::Split::Ranges : RasterOptions::Split::Bands;
          lo.DrawOrder = order;
          lo.BandHeight = 11;
          ImageRGBAZ im;
          RasterStats st;
          SL_CHECK(r.Render(s, lo, im, &st));
          const std::size_t d = DifferingPixels(ref, im);
          worst = std::max(worst, d);
          ++runs;
          SL_CHECK(d == 0 && BoundsHintHolds(im) && st.Reversed == (order == RasterOptions::Order::Reverse));
          SL_CHECK(st.TrianglesRasterized == refStats.TrianglesRasterized &&
            st.TrianglesClipped == refStats.TrianglesClipped && st.TrianglesEmpty == refStats.TrianglesEmpty &&
            st.TrianglesCulled == refStats.TrianglesCulled && st.TrianglesRejected == refStats.TrianglesRejected);
        }
      }
    }
    std::printf("draw order: shading %d: %zu triangles (%zu clipped), %zu px at depth 1; %d runs both orders: at most "
                "%zu px differ; the sequence reversed under GL_LEQUAL: %zu px differ\n",
      int(sh), refStats.TrianglesRasterized, refStats.TrianglesClipped, far, runs, worst, flippedDiff);
    SL_CHECK(refStats.TrianglesClipped >= 2 && far > 0 && flippedDiff > static_cast<std::size_t>(w * h / 2));
  }
  // Auto: five layers of the grid, back to front (reversed) or front to back
  for (int dir = 0; dir < 2; ++dir)
  {
    std::vector<double> lp;
    std::vector<std::uint32_t> lt;
    for (int l = 0; l < 5; ++l)
    {
      const double dz = dir == 0 ? -0.3 + 0.15 * l : 0.3 - 0.15 * l;
      const std::uint32_t b = static_cast<std::uint32_t>(lp.size() / 3);
      for (std::uint32_t i = 0; i < ng; ++i)
      {
        lp.insert(lp.end(), { pts[3 * i], pts[3 * i + 1], pts[3 * i + 2] + dz });
      }
      for (std::uint32_t v : grid)
      {
        lt.push_back(v + b);
      }
    }
    std::vector<std::uint8_t> lc = colours(lp.size() / 3);
    const std::vector<float> ln(lp.size(), 0.5f);
    RasterScene ls = ScreenScene(w, h, lp, lt);
    ls.Meshes[0].Colors = lc.data();
    ls.Meshes[0].Normals = ln.data();
    ls.Lights.push_back(RasterLight());
    RasterOptions o;
    o.Shading = RasterShading::Gouraud;
    o.NumberOfThreads = 1;
    o.DrawOrder = RasterOptions::Order::Forward;
    Rasterizer r;
    ImageRGBAZ fwd, au;
    RasterStats sf, sa;
    SL_CHECK(r.Render(ls, o, fwd, &sf));
    o.DrawOrder = RasterOptions::Order::Auto;
    SL_CHECK(r.Render(ls, o, au, &sa));
    std::printf("draw order: auto, layers %s: reversed %d, hidden %zu (forward %zu) of %zu, %zu px differ\n",
      dir == 0 ? "back to front" : "front to back", int(sa.Reversed), sa.TrianglesHidden, sf.TrianglesHidden,
      sa.TrianglesRasterized, DifferingPixels(fwd, au));
    SL_CHECK(sa.Reversed == (dir == 0) && DifferingPixels(fwd, au) == 0);
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
    if (dir == 0 && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
      __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("bmi2"))
    {
      SL_CHECK(sa.TrianglesHidden > sa.TrianglesRasterized / 2 && sf.TrianglesHidden < sa.TrianglesHidden / 4);
    }
#endif
  }
}

// ImageBounds::InsideCanonical (the compositor's strong hint): set exactly
// when every pixel of depth >= 1 is (RGBA 0, 1.0), by a brute-force scan
// (ComputeBounds knows the bounds only then). A fragment stored at exactly
// depth 1 (the far plane, GL_LEQUAL over the clear) breaks it; one a hair
// nearer does not. Every SIMD level, order, thread split and shading; small
// (16-triangle batches), large, clipped and sliver triangles.
void TestInsideCanonical()
{
  const int w = 160, h = 120;
  // z in PixelCamera: -1 is the far plane (depth 1), +1 the near plane
  auto makeScene = [&](double farZ, double bigZ, bool clipped, std::vector<double>& pts, std::vector<std::uint32_t>& tri,
                     std::vector<float>& nrm, std::vector<double>& pts2, std::vector<std::uint32_t>& tri2) {
    pts.clear();
    tri.clear();
    const int gx = 100, gy = 50; // 120 x 60 pixels of 1.2-pixel quads
    for (int j = 0; j <= gy; ++j)
    {
      for (int i = 0; i <= gx; ++i)
      {
        pts.insert(pts.end(), { 1.2 * i, 1.2 * j, farZ });
      }
    }
    for (int j = 0; j < gy; ++j)
    {
      for (int i = 0; i < gx; ++i)
      {
        const std::uint32_t a = j * (gx + 1) + i, b = a + 1, c = a + gx + 1, d = c + 1;
        tri.insert(tri.end(), { a, b, d, a, d, c });
      }
    }
    auto add = [&](std::vector<double>& p, std::vector<std::uint32_t>& t, std::initializer_list<double> v) {
      const std::uint32_t b = static_cast<std::uint32_t>(p.size() / 3);
      p.insert(p.end(), v);
      t.insert(t.end(), { b, b + 1, b + 2 });
    };
    add(pts, tri, { 3, 4, bigZ, 150, 20, bigZ, 40, 110, bigZ });           // large
    add(pts, tri, { 10.3, 7.1, bigZ, 150.7, 7.9, bigZ, 80.2, 7.6, bigZ }); // sliver
    nrm.assign(pts.size(), 0.0f);
    for (std::size_t k = 2; k < nrm.size(); k += 3)
    {
      nrm[k] = 1.0f;
    }
    // a nearer mesh over part of it, and one crossing the far plane (clipped)
    pts2.clear();
    tri2.clear();
    add(pts2, tri2, { 20, 20, 0.2, 90, 30, 0.1, 50, 80, 0.3 });
    if (clipped)
    {
      add(pts2, tri2, { 100, 10, -1.6, 155, 60, 0.4, 110, 115, -0.5 });
    }
  };
  int cases = 0, notCanonical = 0;
  for (int variant = 0; variant < 6; ++variant)
  {
    // 0: on the far plane (not canonical); 1: 2^-12 nearer (canonical, no
    // scan needed); 2: on the far plane, coloured RGBA 0 (canonical);
    // 3: random depths within 2^-22 of the far plane; 4: only the small
    // triangles on it (16-triangle batches), 5: only the large and the sliver
    // (the general path), the rest 2^-12 nearer (not canonical); a triangle
    // crossing the far plane (clipped) in 0 and 3 only
    const double nearer = -1.0 + 0x1p-11;
    std::vector<double> pts, pts2;
    std::vector<std::uint32_t> tri, tri2;
    std::vector<float> nrm;
    makeScene(variant == 1 || variant == 5 ? nearer : -1.0, variant == 1 || variant == 4 ? nearer : -1.0, variant == 0 || variant == 3, pts, tri, nrm, pts2, tri2);
    if (variant == 3)
    {
      std::mt19937 rng(7);
      std::uniform_real_distribution<double> U(0.0, 0x1p-21);
      for (std::size_t k = 2; k < pts.size(); k += 3)
      {
        pts[k] = -1.0 + U(rng);
      }
    }
    RasterScene scene = ScreenScene(w, h, pts, tri);
    scene.Meshes[0].Normals = nrm.data();
    if (variant == 2)
    {
      for (int c = 0; c < 4; ++c)
      {
        scene.Meshes[0].Color[c] = 0;
      }
    }
    RasterMesh m2;
    m2.PointsDouble = pts2.data();
    m2.NumberOfPoints = pts2.size() / 3;
    m2.Triangles = tri2.data();
    m2.NumberOfTriangles = tri2.size() / 3;
    m2.Color[0] = 200;
    m2.Color[1] = 50;
    scene.Meshes.push_back(m2);
    for (RasterShading shading : { RasterShading::Flat, RasterShading::Gouraud, RasterShading::Phong })
    {
      for (RasterSimd level : { RasterSimd::Scalar, RasterSimd::AVX2, RasterSimd::Best })
      {
        for (RasterOptions::Order order : { RasterOptions::Order::Forward, RasterOptions::Order::Reverse })
        {
          for (int split = 0; split < 3; ++split)
          {
            RasterOptions o;
            o.Shading = shading;
            o.Simd = level;
            o.DrawOrder = order;
            o.NumberOfThreads = split == 0 ? 1 : 2;
            o.ThreadSplit = split == 2 ? RasterOptions::Split::Bands : RasterOptions::Split::Ranges;
            Rasterizer r;
            ImageRGBAZ im;
            SL_CHECK(r.Render(scene, o, im));
            SL_CHECK(BoundsHintHolds(im));
            ImageRGBAZ exact = im;
            const std::uint8_t clear[4] = { 0, 0, 0, 0 };
            exact.ComputeBounds(clear);
            const bool canonical = exact.Bounds.Known; // checked every pixel
            SL_CHECK(im.Bounds.InsideCanonical == canonical);
            SL_CHECK(variant == 3 || canonical == (variant == 1 || variant == 2));
            ++cases;
            notCanonical += canonical ? 0 : 1;
          }
        }
      }
    }
  }
  std::printf("InsideCanonical: %d renders, %d not canonical\n", cases, notCanonical);
}

// RasterMesh::ChunkBounds: with bands, a chunk (RasterChunkTriangles) whose
// rows all lie in one band is walked only by that band's thread. Blobs of
// 256 small triangles (several chunks each, some straddling band borders, some off
// screen, across the near plane, with bad indices or NaN points, repeated
// at equal depths for ties) under a perspective camera and a model matrix:
// 2, 3 and 4 threads as bands with chunk bounds give the bytes, coverage
// counts and statistics of 1 thread without them, both orders, every shading.
// One mesh of double points (with normals and colours) looked at from eye
// towards the origin, 40 degrees, near 0.5, far 10: the blob tests' scene.
RasterScene BlobScene(int w, int h, const double eye[3], const std::vector<double>& pts,
  const std::vector<std::uint32_t>& tri, const std::vector<float>& nrm, const std::vector<std::uint8_t>& col)
{
  RasterScene s = rtest::LookAtOriginScene(w, h, eye, 40, 0.5, 10);
  RasterMesh m;
  m.PointsDouble = pts.data();
  m.NumberOfPoints = pts.size() / 3;
  m.Triangles = tri.data();
  m.NumberOfTriangles = tri.size() / 3;
  m.Normals = nrm.data();
  m.Colors = col.data();
  s.Meshes.push_back(m);
  s.Lights.push_back(RasterLight());
  return s;
}

void TestChunkBands()
{
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const int w = 160, h = 128, blobs = 90;
  std::vector<double> pts;
  std::vector<float> nrm;
  std::vector<std::uint8_t> col;
  std::vector<std::uint32_t> tri;
  for (int bl = 0; bl < blobs; ++bl)
  {
    // blob centre in [-1.3, 1.3] x [-1, 1] x [-1, 1] (model), radius 0.04-0.25
    double c[3] = { 1.3 * U(rng), U(rng), U(rng) };
    const double r = 0.145 + 0.105 * U(rng);
    if (bl % 11 == 5)
    {
      c[2] = 3.2; // crosses the near plane (the camera at z 4, near 0.5)
    }
    if (bl % 13 == 7)
    {
      c[1] = 9.0; // above the view
    }
    // long along the view direction (its rows depend on w: near points
    // spread wider) in one blob of 3, near the heights of band borders
    const double rz = bl % 3 == 2 ? 1.6 : r;
    if (bl % 3 == 2)
    {
      c[1] = 0.6 * U(rng);
      c[2] = 1.0;
    }
    const bool repeat = bl % 9 == 8; // the previous blob's points again (ties)
    const std::size_t base = pts.size() / 3;
    for (int t = 0; t < 256; ++t)
    {
      const std::uint8_t cr = std::uint8_t(rng()), cg = std::uint8_t(rng());
      for (int k = 0; k < 3; ++k)
      {
        if (repeat)
        {
          const std::size_t q = base - 768 + 3 * t + k;
          pts.insert(pts.end(), { pts[3 * q], pts[3 * q + 1], pts[3 * q + 2] });
        }
        else
        {
          pts.insert(pts.end(), { c[0] + r * U(rng), c[1] + r * U(rng), c[2] + rz * U(rng) });
        }
        const double nx = U(rng), ny = U(rng), nz = 1.5;
        const double nl = std::sqrt(nx * nx + ny * ny + nz * nz);
        nrm.insert(nrm.end(), { float(nx / nl), float(ny / nl), float(nz / nl) });
        col.insert(col.end(), { cr, cg, std::uint8_t(bl), 255 });
        tri.push_back(static_cast<std::uint32_t>(tri.size()));
      }
    }
    if (bl % 17 == 3)
    {
      tri[tri.size() - 5] = 0xffffffffu; // a bad index
    }
    if (bl % 19 == 4)
    {
      pts[pts.size() - 7] = std::nan(""); // a NaN point
    }
  }
  tri.resize(tri.size() - 3 * 40); // a short last chunk
  const double eye[3] = { 0.2, -0.3, 4.0 };
  RasterScene s = BlobScene(w, h, eye, pts, tri, nrm, col);
  RasterMesh& m = s.Meshes[0];
  // a model matrix: a rotation about z and a shift
  const double a = 0.3;
  const double mm[16] = { std::cos(a), -std::sin(a), 0, 0.1, std::sin(a), std::cos(a), 0, -0.05, 0, 0, 1, 0.2, 0, 0, 0, 1 };
  std::copy(mm, mm + 16, m.Matrix);
  std::vector<double> cb;
  ComputeChunkBounds(s.Meshes[0], cb);
  SL_CHECK(cb.size() == 6 * ((m.NumberOfTriangles + RasterChunkTriangles - 1) / RasterChunkTriangles));
  int differ = 0, renders = 0;
  for (RasterShading shading : { RasterShading::Flat, RasterShading::Gouraud, RasterShading::Phong })
  {
    for (RasterOptions::Order order : { RasterOptions::Order::Forward, RasterOptions::Order::Reverse })
    {
      for (bool counter : { true, false })
      {
        RasterScene s1 = s;
        RasterOptions o;
        o.Shading = shading;
        o.DrawOrder = order;
        o.NumberOfThreads = 1;
        std::vector<std::uint32_t> refCount(static_cast<std::size_t>(w) * h, 0);
        o.CoverageCounter = counter ? refCount.data() : nullptr;
        Rasterizer r;
        ImageRGBAZ ref;
        RasterStats refStats;
        SL_CHECK(r.Render(s1, o, ref, &refStats));
        for (int threads : { 2, 3, 4 })
        {
          RasterScene sc = s;
          sc.Meshes[0].ChunkBounds = cb.data();
          RasterOptions oc = o;
          oc.NumberOfThreads = threads;
          oc.ThreadSplit = RasterOptions::Split::Bands;
          std::vector<std::uint32_t> count(refCount.size(), 0);
          oc.CoverageCounter = counter ? count.data() : nullptr;
          ImageRGBAZ im;
          RasterStats st;
          SL_CHECK(r.Render(sc, oc, im, &st));
          const std::size_t d = DifferingPixels(im, ref);
          differ += d ? 1 : 0;
          ++renders;
          SL_CHECK(d == 0 && count == refCount);
          SL_CHECK(im.Bounds.Known && im.Bounds.X0 == ref.Bounds.X0 && im.Bounds.X1 == ref.Bounds.X1 &&
            im.Bounds.Y0 == ref.Bounds.Y0 && im.Bounds.Y1 == ref.Bounds.Y1 &&
            im.Bounds.InsideCanonical == ref.Bounds.InsideCanonical);
          SL_CHECK(st.TrianglesRasterized == refStats.TrianglesRasterized &&
            st.TrianglesEmpty == refStats.TrianglesEmpty && st.TrianglesCulled == refStats.TrianglesCulled &&
            st.TrianglesRejected == refStats.TrianglesRejected && st.TrianglesClipped == refStats.TrianglesClipped);
          SL_CHECK(st.Threads == threads);
        }
      }
    }
  }
  std::size_t active = 0;
  {
    RasterOptions o;
    Rasterizer r;
    ImageRGBAZ im;
    SL_CHECK(r.Render(s, o, im));
    active = im.CountActivePixels();
  }
  std::printf("chunk bands: %d renders, %d differ from 1 thread; %zu of %d pixels drawn\n", renders, differ, active, w * h);
  SL_CHECK(active > static_cast<std::size_t>(w * h) / 4);
}

// Order::Sorted (chunks nearest first) against Forward, submission order:
// the same bytes and coverage counts at every shading, SIMD level and band
// count. Without ties the frame is drawn sorted and nothing is fixed; with
// a tie across chunks (a blob drawn twice in other colours, far apart in
// the sequence, its copy sorted first) the tied pixels are drawn again in
// submission order (TiePixels), so the later copy still wins them as with
// GL_LEQUAL; with more ties than the list holds (every blob twice) the whole
// frame is drawn again (SortFallback).
void TestSortedOrder()
{
  std::mt19937 rng(41);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const int w = 150, h = 118, blobs = 70;
  for (int variant : { 0, 1, 2 })
  {
    const bool ties = variant > 0;
    std::vector<double> pts;
    std::vector<float> nrm;
    std::vector<std::uint8_t> col;
    std::vector<std::uint32_t> tri;
    for (int bl = 0; bl < blobs; ++bl)
    {
      const double c[3] = { 1.2 * U(rng), U(rng), 1.5 * U(rng) }, r = 0.12 + 0.08 * U(rng);
      // variant 1: blob 3's triangles again, 66 blobs later (all but the
      // last, see below); variant 2: every odd blob repeats the one before
      const bool repeat = (variant == 1 && bl == blobs - 1) || (variant == 2 && bl % 2 == 1);
      const std::size_t from = variant == 1 ? 3 : static_cast<std::size_t>(bl - 1);
      for (int t = 0; t < 64; ++t)
      {
        const std::uint8_t cr = std::uint8_t(rng()), cg = std::uint8_t(rng());
        for (int k = 0; k < 3; ++k)
        {
          if (repeat && variant == 1 && t == 63)
          {
            // one small triangle near the camera, off to the side: the
            // copy's chunk box (and its sort key) comes nearer than the
            // original's, so Sorted draws the copy first
            pts.insert(pts.end(), { 1.4 + 0.02 * k, 1.0 + 0.03 * (k == 2), 3.0 });
          }
          else if (repeat)
          {
            const std::size_t q = from * 64 * 3 + 3 * t + k;
            pts.insert(pts.end(), { pts[3 * q], pts[3 * q + 1], pts[3 * q + 2] });
          }
          else
          {
            pts.insert(pts.end(), { c[0] + r * U(rng), c[1] + r * U(rng), c[2] + r * U(rng) });
          }
          const double nx = U(rng), ny = U(rng), nz = 1.5, nl = std::sqrt(nx * nx + ny * ny + nz * nz);
          nrm.insert(nrm.end(), { float(nx / nl), float(ny / nl), float(nz / nl) });
          col.insert(col.end(), { cr, cg, std::uint8_t(bl), 255 });
          tri.push_back(static_cast<std::uint32_t>(tri.size()));
        }
      }
    }
    const double eye[3] = { 0.3, 0.2, 4.5 };
    RasterScene s = BlobScene(w, h, eye, pts, tri, nrm, col);
    std::vector<double> cb;
    ComputeChunkBounds(s.Meshes[0], cb);
    s.Meshes[0].ChunkBounds = cb.data();
    int renders = 0, differ = 0, sorted = 0, fallbacks = 0;
    std::size_t fixedPixels = 0;
    for (RasterShading shading : { RasterShading::Flat, RasterShading::Gouraud, RasterShading::Phong })
    {
      for (RasterSimd level : { RasterSimd::Scalar, RasterSimd::AVX2, RasterSimd::Best })
      {
        RasterOptions o;
        o.Shading = shading;
        o.Simd = level;
        o.NumberOfThreads = 1;
        o.DrawOrder = RasterOptions::Order::Forward;
        std::vector<std::uint32_t> refCount(static_cast<std::size_t>(w) * h, 0);
        o.CoverageCounter = refCount.data();
        Rasterizer r;
        ImageRGBAZ ref, plain;
        SL_CHECK(r.Render(s, o, ref));
        o.CoverageCounter = nullptr;
        SL_CHECK(r.Render(s, o, plain)); // the same without the counter (HiZ on)
        for (int threads : { 1, 2, 3 })
        {
          for (bool counter : { false, true })
          {
            RasterOptions os = o;
            os.DrawOrder = threads == 3 ? RasterOptions::Order::Auto : RasterOptions::Order::Sorted;
            os.NumberOfThreads = threads;
            os.ThreadSplit = RasterOptions::Split::Bands;
            std::vector<std::uint32_t> count(refCount.size(), 0);
            os.CoverageCounter = counter ? count.data() : nullptr;
            ImageRGBAZ im;
            RasterStats st;
            SL_CHECK(r.Render(s, os, im, &st));
            const std::size_t d = DifferingPixels(im, ref) + DifferingPixels(im, plain);
            ++renders;
            differ += d ? 1 : 0;
            SL_CHECK(d == 0);
            SL_CHECK(!counter || count == refCount);
            // bands need AVX-512; one thread always may sort; never with a
            // coverage counter (a second draw would count twice) nor Phong
            const bool canSort = (threads == 1 || level == RasterSimd::Best) && !counter &&
              shading != RasterShading::Phong;
            SL_CHECK(!canSort || st.Sorted || st.SortFallback);
            SL_CHECK(st.Sorted != st.SortFallback || !canSort);
            SL_CHECK(!st.Sorted || !st.Reversed); // (Auto's fallback may draw in reverse)
            sorted += st.Sorted;
            fallbacks += st.SortFallback;
            fixedPixels += st.TiePixels;
            // variant 0: no tie, drawn sorted, nothing fixed; 1: a few tied
            // pixels fixed, still sorted; 2: too many, drawn again
            SL_CHECK(!canSort || st.Sorted == (variant < 2));
            SL_CHECK(!canSort || (st.TiePixels > 0) == (variant == 1));
          }
        }
      }
    }
    std::printf("sorted order, %s: %d renders, %d differ from forward; %d drawn sorted (%zu tied pixels "
                "drawn again), %d drawn again whole\n",
      variant == 0 ? "no ties" : variant == 1 ? "a blob drawn twice" : "every other blob twice", renders,
      differ, sorted, fixedPixels, fallbacks);
    SL_CHECK(variant == 2 ? fallbacks > 0 : sorted > 0);
    SL_CHECK((fixedPixels > 0) == (variant == 1));
  }
}

// Order::Auto sorts chunks only when their boxes can be put in depth order:
// the same shuffled scene (chunk index unrelated to depth: rank correlation
// near 0) as compact blobs is drawn sorted, as needles along the view
// direction (each chunk's depth extent several times the spread of the
// chunks' depths: ChunkDepthSpread) in submission order; Sorted forced
// still sorts them; every image equals Forward's. (The blobs are 700
// chunks: SortChunks' radix sort, from 512 chunks on, must lose none.)
void TestSortedAutoSpread()
{
  std::mt19937 rng(43);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const int w = 140, h = 110;
  for (bool needles : { false, true })
  {
    const int chunks = needles ? 60 : 700;
    std::vector<double> pts;
    std::vector<float> nrm;
    std::vector<std::uint8_t> col;
    std::vector<std::uint32_t> tri;
    for (int c = 0; c < chunks; ++c)
    {
      // centre depths spread +-1 (blobs) or +-0.1 (needles) about the origin
      const double cx = 1.1 * U(rng), cy = 0.8 * U(rng), cz = (needles ? 0.1 : 1.0) * U(rng);
      const int n = static_cast<int>(RasterChunkTriangles); // one rasterizer chunk each
      for (int t = 0; t < n; ++t)
      {
        // needles: the chunk's triangles along z, 3 long in depth; blobs:
        // within 0.1 of the centre
        const double tz = needles ? cz - 1.5 + 3.0 * t / (n - 1) : cz;
        const std::uint8_t cr = std::uint8_t(rng()), cg = std::uint8_t(rng());
        for (int k = 0; k < 3; ++k)
        {
          const double r = needles ? 0.1 : 0.04;
          pts.insert(pts.end(), { cx + r * U(rng), cy + r * U(rng), tz + (needles ? 0.05 : r) * U(rng) });
          nrm.insert(nrm.end(), { 0.0f, 0.0f, 1.0f });
          col.insert(col.end(), { cr, cg, std::uint8_t(c), 255 });
          tri.push_back(static_cast<std::uint32_t>(tri.size()));
        }
      }
    }
    const double eye[3] = { 0.0, 0.0, 4.5 }; // looking down -z, along the needles
    RasterScene s = BlobScene(w, h, eye, pts, tri, nrm, col);
    std::vector<double> cb;
    ComputeChunkBounds(s.Meshes[0], cb);
    s.Meshes[0].ChunkBounds = cb.data();
    Rasterizer r;
    RasterOptions o;
    o.NumberOfThreads = 1;
    o.DrawOrder = RasterOptions::Order::Forward;
    ImageRGBAZ ref;
    SL_CHECK(r.Render(s, o, ref));
    int sortedAuto = 0, sortedForced = 0, renders = 0;
    for (RasterSimd level : { RasterSimd::Scalar, RasterSimd::Best })
    {
      for (RasterOptions::Order order : { RasterOptions::Order::Auto, RasterOptions::Order::Sorted })
      {
        RasterOptions os = o;
        os.Simd = level;
        os.DrawOrder = order;
        ImageRGBAZ im;
        RasterStats st;
        SL_CHECK(r.Render(s, os, im, &st));
        SL_CHECK(DifferingPixels(im, ref) == 0);
        ++renders;
        (order == RasterOptions::Order::Auto ? sortedAuto : sortedForced) += st.Sorted || st.SortFallback;
      }
    }
    std::printf("sorted order, auto, %s: %d renders; drawn sorted: %d of 2 auto, %d of 2 forced\n",
      needles ? "needles along the view (chunks long in depth)" : "blobs", renders, sortedAuto, sortedForced);
    SL_CHECK(sortedForced == 2);
    SL_CHECK(sortedAuto == (needles ? 0 : 2));
  }
}

// The Auto order's estimate (RasterOptions::DrawOrder; meshes of at least
// 4096 chunks): the rank correlation of chunk index and depth order is
// first taken from 1024 evenly spaced chunks, the full sort skipped when it
// is high. Chunks as small blobs with depths increasing along the index
// (slabs: in depth order already, not sorted) or shuffled (sorted), the
// centre depths spread much wider than a blob (sortable); the same image as
// Forward in every order, forced Sorted sorts both.
void TestSortedEstimate()
{
  std::mt19937 rng(47);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const int w = 96, h = 80, chunks = 4200;
  for (bool shuffled : { false, true })
  {
    std::vector<double> pts;
    std::vector<float> nrm;
    std::vector<std::uint8_t> col;
    std::vector<std::uint32_t> tri;
    std::vector<int> slot(chunks);
    for (int c = 0; c < chunks; ++c)
    {
      slot[c] = c;
    }
    if (shuffled)
    {
      std::shuffle(slot.begin(), slot.end(), rng);
    }
    for (int c = 0; c < chunks; ++c)
    {
      // depth from 1.5 (near) to -1.5 along slot: first chunks nearest
      const double cx = 1.1 * U(rng), cy = 0.8 * U(rng), cz = 1.5 - 3.0 * slot[c] / (chunks - 1);
      for (int t = 0; t < static_cast<int>(RasterChunkTriangles); ++t)
      {
        const std::uint8_t cr = std::uint8_t(rng()), cg = std::uint8_t(rng());
        for (int k = 0; k < 3; ++k)
        {
          pts.insert(pts.end(), { cx + 0.03 * U(rng), cy + 0.03 * U(rng), cz + 0.03 * U(rng) });
          nrm.insert(nrm.end(), { 0.0f, 0.0f, 1.0f });
          col.insert(col.end(), { cr, cg, std::uint8_t(c), 255 });
          tri.push_back(static_cast<std::uint32_t>(tri.size()));
        }
      }
    }
    const double eye[3] = { 0.0, 0.0, 4.5 };
    RasterScene s = BlobScene(w, h, eye, pts, tri, nrm, col);
    std::vector<double> cb;
    ComputeChunkBounds(s.Meshes[0], cb);
    s.Meshes[0].ChunkBounds = cb.data();
    Rasterizer r;
    RasterOptions o;
    o.NumberOfThreads = 1;
    o.DrawOrder = RasterOptions::Order::Forward;
    ImageRGBAZ ref;
    SL_CHECK(r.Render(s, o, ref));
    for (int threads : { 1, 2 })
    {
      for (RasterOptions::Order order : { RasterOptions::Order::Auto, RasterOptions::Order::Sorted })
      {
        RasterOptions os = o;
        os.NumberOfThreads = threads;
        os.DrawOrder = order;
        ImageRGBAZ im;
        RasterStats st;
        SL_CHECK(r.Render(s, os, im, &st));
        const bool sorted = st.Sorted || st.SortFallback;
        std::printf("sorted order estimate, %s chunks, %d threads, %s: drawn %s, %zu differing pixels\n",
          shuffled ? "shuffled" : "in depth order", threads, order == RasterOptions::Order::Auto ? "auto" : "forced",
          sorted ? "sorted" : "in memory order", DifferingPixels(im, ref));
        SL_CHECK(DifferingPixels(im, ref) == 0);
        SL_CHECK(sorted == (order == RasterOptions::Order::Sorted || shuffled));
      }
    }
  }
}

// One Rasterizer's threads are kept between frames (its WorkerTeam): frames
// with 1 to 4 threads (more than the cores, too), bands and ranges, in a
// changing sequence, and a second Rasterizer rendering in between, all give
// the one-thread image and statistics.
void TestThreadTeam()
{
  std::mt19937 rng(53);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::vector<double> pts;
  std::vector<float> nrm;
  std::vector<std::uint8_t> col;
  std::vector<std::uint32_t> tri;
  for (int t = 0; t < 24000; ++t)
  {
    // small triangles all over the view, random depths (many overlaps)
    const double c[3] = { 1.4 * U(rng), U(rng), U(rng) };
    const std::uint8_t cr = std::uint8_t(rng()), cg = std::uint8_t(rng());
    for (int k = 0; k < 3; ++k)
    {
      pts.insert(pts.end(), { c[0] + 0.06 * U(rng), c[1] + 0.06 * U(rng), c[2] + 0.06 * U(rng) });
      nrm.insert(nrm.end(), { 0.0f, 0.0f, 1.0f });
      col.insert(col.end(), { cr, cg, 128, 255 });
      tri.push_back(static_cast<std::uint32_t>(tri.size()));
    }
  }
  const double eye[3] = { 0.0, 0.0, 4.0 };
  RasterScene s = BlobScene(150, 120, eye, pts, tri, nrm, col);
  std::vector<double> cb;
  ComputeChunkBounds(s.Meshes[0], cb);
  s.Meshes[0].ChunkBounds = cb.data();
  RasterOptions o;
  o.NumberOfThreads = 1;
  o.Shading = RasterShading::Gouraud;
  ImageRGBAZ ref;
  RasterStats refStats;
  {
    Rasterizer one;
    SL_CHECK(one.Render(s, o, ref, &refStats));
  }
  Rasterizer r, other;
  const int seq[] = { 2, 4, 1, 3, 2, 2, 4, 1, 1, 3, 4, 2 };
  std::size_t bad = 0, frames = 0;
  for (int round = 0; round < 3; ++round)
  {
    for (int threads : seq)
    {
      RasterOptions ot = o;
      ot.NumberOfThreads = threads;
      ot.ThreadSplit = static_cast<RasterOptions::Split>((frames + round) % 3);
      ot.Shading = frames % 5 == 4 ? RasterShading::Phong : RasterShading::Gouraud;
      ImageRGBAZ im, im2;
      RasterStats st;
      SL_CHECK(r.Render(s, ot, im, &st));
      ++frames;
      if (ot.Shading == RasterShading::Gouraud)
      {
        bad += DifferingPixels(im, ref) != 0 || st.Threads != threads ||
          st.TrianglesRasterized != refStats.TrianglesRasterized || st.TrianglesEmpty != refStats.TrianglesEmpty ||
          st.TrianglesCulled != refStats.TrianglesCulled;
      }
      if (threads == 3)
      {
        RasterOptions o2 = o;
        o2.NumberOfThreads = 2;
        SL_CHECK(other.Render(s, o2, im2));
        bad += DifferingPixels(im2, ref) != 0;
      }
    }
  }
  std::printf("thread team: %zu frames with 1-4 threads in one rasterizer, %zu differing from one thread\n", frames, bad);
  SL_CHECK(bad == 0);
}

// ChunkRowsMany (the rows each chunk box can draw, 8 boxes a step with
// AVX-512) against ChunkRows box by box, and ChunkRows against points of
// the box: random boxes in front of, around and behind the camera, inverted
// and NaN ones, random sizes and heights.
void TestChunkRowsMany()
{
  std::mt19937 rng(59);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::size_t boxes = 0, mismatches = 0, outside = 0, known = 0;
  for (int cam = 0; cam < 12; ++cam)
  {
    const double eye[3] = { 3 * U(rng), 3 * U(rng), 4 + 2 * U(rng) };
    const int h = cam % 3 == 0 ? 1 : 37 + static_cast<int>(500 * (1 + U(rng)));
    std::vector<double> pts = { 0, 0, 0 };
    std::vector<std::uint32_t> tri = { 0, 0, 0 };
    std::vector<float> nrm = { 0, 0, 1 };
    std::vector<std::uint8_t> col = { 255, 255, 255, 255 };
    RasterScene s = BlobScene(h + 13, h, eye, pts, tri, nrm, col);
    RasterMeshFrame fr;
    PrepareMesh(s.Meshes[0], s.Camera, fr);
    const std::size_t n = 203; // (not a multiple of 8)
    std::vector<double> b(6 * n);
    for (std::size_t i = 0; i < n; ++i)
    {
      const double size = std::pow(10.0, 2 * U(rng) - 1.5);
      for (int k = 0; k < 3; ++k)
      {
        const double c = 2.5 * U(rng), e = size * (1 + U(rng));
        b[6 * i + 2 * k] = c - e;
        b[6 * i + 2 * k + 1] = c + e;
      }
      if (i % 17 == 3)
      {
        std::swap(b[6 * i + 2], b[6 * i + 3]); // inverted (no point)
      }
      if (i % 23 == 5)
      {
        b[6 * i + 4] = std::nan("");
      }
    }
    std::vector<std::int32_t> many(2 * n), one(2 * n);
    ChunkRowsMany(fr, b.data(), n, h, many.data(), true);
    ChunkRowsMany(fr, b.data(), n, h, one.data(), false);
    for (std::size_t i = 0; i < n; ++i)
    {
      int r0 = 0, r1 = 0;
      const bool k = ChunkRows(fr, &b[6 * i], h, r0, r1);
      const std::int32_t none = std::numeric_limits<std::int32_t>::min();
      ++boxes;
      mismatches += many[2 * i] != one[2 * i] || many[2 * i + 1] != one[2 * i + 1] ||
        one[2 * i] != (k ? r0 : none) || one[2 * i + 1] != (k ? r1 : none);
      if (!k)
      {
        continue;
      }
      ++known;
      // points of the box: their window rows lie within [r0, r1] (or beyond
      // the image, where r0 / r1 are clamped)
      for (int q = 0; q < 40; ++q)
      {
        double p[3];
        for (int j = 0; j < 3; ++j)
        {
          const double t = q < 8 ? ((q >> j) & 1) : 0.5 * (1 + U(rng));
          p[j] = b[6 * i + 2 * j] + t * (b[6 * i + 2 * j + 1] - b[6 * i + 2 * j]);
        }
        const double* C = fr.ClipMatrix;
        const double y = C[4] * p[0] + C[5] * p[1] + C[6] * p[2] + C[7];
        const double w = C[12] * p[0] + C[13] * p[1] + C[14] * p[2] + C[15];
        const double row = (y / w * 0.5 + 0.5) * h;
        outside += (row < r0 && r0 > -1) || (row > r1 + 1 && r1 < h);
      }
    }
  }
  std::printf("chunk rows: %zu boxes (%zu known), %zu AVX-512 / scalar / ChunkRows mismatches, %zu box points "
              "outside their rows\n", boxes, known, mismatches, outside);
  SL_CHECK(mismatches == 0 && outside == 0 && known > boxes / 4 && known < boxes);
}

int main()
{
  TestRandomTriangles();
  TestFillRuleQuads();
  TestJitteredGrid();
  TestFan();
  TestClosedSphere();
  TestThreadsAndSizes();
  TestSimdLevels();
  TestShadeVertices();
  TestThreadMergeOrder();
  TestHiZ();
  TestDrawOrder();
  TestInsideCanonical();
  TestChunkBands();
  TestSortedOrder();
  TestSortedAutoSpread();
  TestSortedEstimate();
  TestThreadTeam();
  TestChunkRowsMany();
  return sortlast::test::Result();
}
