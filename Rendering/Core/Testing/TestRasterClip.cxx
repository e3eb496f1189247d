// Geometry and precision of the rasterizer core against analytic references:
//  - a ground plane crossing the near plane (vertices behind the eye, w < 0):
//    coverage and depth per pixel vs ray casting of the plane;
//  - the guard band: triangles reaching 1e7 pixels off screen vs the exact
//    half-plane their visible edge defines;
//  - depth ordering of nested quads at near/far = 1e-6, both submission orders;
//  - degenerate, zero-area, sliver, NaN / Inf vertex and bad-index triangles
//    dropped (counted) without touching pixels;
//  - a scene 1e7 from the origin (double points; float points + a modeling
//    matrix translation) within a pixel of the same scene at the origin;
//  - Phong lighting of a sphere vs the analytic sphere (normal at the ray hit);
//  - the specular power approximation vs std::pow.
#include "TestRasterCommon.h"
#include "slCheck.h"
#include "slRasterShade.h"

#include <cstdio>
#include <limits>
#include <random>

using namespace sortlast;

namespace
{
bool Render(const RasterScene& s, ImageRGBAZ& im, RasterStats* st = nullptr,
  RasterShading sh = RasterShading::Gouraud, int threads = 2)
{
  RasterOptions o;
  o.NumberOfThreads = threads;
  o.Shading = sh;
  Rasterizer r;
  return r.Render(s, o, im, st);
}

// Window depth of eye-space z (negative in front) for glFrustum-like n, f.
double WindowDepth(double ze, double n, double f)
{
  const double zc = (-(f + n) / (f - n)) * ze - 2 * f * n / (f - n);
  const double wc = -ze;
  return 0.5 * zc / wc + 0.5;
}

void TestNearPlane()
{
  const int W = 160, H = 120;
  const double n = 0.1, f = 1000, fovy = 60;
  RasterScene s;
  s.Width = W;
  s.Height = H;
  const double eye[3] = { 0, 0, 0 }, at[3] = { 0, 0, -1 }, up[3] = { 0, 1, 0 };
  rtest::LookAt(eye, at, up, s.Camera.View);
  rtest::Perspective(fovy, double(W) / H, n, f, s.Camera.Projection);
  // plane y = -1, from z = +50 (behind the eye) to z = -200, x in [-300, 300]
  const std::vector<double> pts = { -300, -1, 50, 300, -1, 50, 300, -1, -200, -300, -1, -200 };
  const std::vector<std::uint32_t> tri = { 0, 1, 2, 0, 2, 3 };
  RasterMesh m;
  m.PointsDouble = pts.data();
  m.NumberOfPoints = 4;
  m.Triangles = tri.data();
  m.NumberOfTriangles = 2;
  s.Meshes.push_back(m);
  ImageRGBAZ im;
  RasterStats st;
  SL_CHECK(Render(s, im, &st));
  SL_CHECK(st.TrianglesClipped == 2);
  const double c = std::tan(fovy * M_PI / 360.0);
  int coverageBad = 0, depthBad = 0, covered = 0, checked = 0;
  double maxDepthErr = 0;
  for (int py = 0; py < H; ++py)
  {
    for (int px = 0; px < W; ++px)
    {
      // ray through the pixel centre
      const double dx = (2 * (px + 0.5) / W - 1) * c * W / H;
      const double dy = (2 * (py + 0.5) / H - 1) * c;
      const double dz = -1;
      bool hit = false;
      double ze = 0;
      double margin = 1e9; // distance (pixels) to a coverage boundary, roughly
      if (dy < 0)
      {
        const double t = -1 / dy;
        ze = t * dz;
        const double x = t * dx;
        hit = ze >= -200 && std::fabs(x) <= 300 && -ze <= f;
        // boundary at z = -200: its pixel row; the side edges x = +-300
        const double yFar = (-1 / 200.0) / c; // ndc y of the far edge
        margin = std::fabs((2 * (py + 0.5) / H - 1) - yFar) * H / 2;
        const double xs = (300 / -ze) / (c * W / H); // ndc x of the side edge at this depth
        margin = std::min(margin, std::fabs(std::fabs(2 * (px + 0.5) / W - 1) - xs) * W / 2);
      }
      else
      {
        margin = std::fabs(dy) / c * H / 2;
      }
      const std::size_t i = static_cast<std::size_t>(py) * W + px;
      const bool got = im.Depth[i] < 1.0f;
      if (margin < 1.0)
      {
        continue;
      }
      ++checked;
      covered += hit;
      if (got != hit)
      {
        ++coverageBad;
      }
      else if (hit)
      {
        const double ref = WindowDepth(ze, n, f);
        const double err = std::fabs(ref - im.Depth[i]);
        maxDepthErr = std::max(maxDepthErr, err);
        depthBad += err > 2e-6;
      }
    }
  }
  std::printf("near plane: %d pixels checked, %d covered, %d coverage errors, %d depth errors, max depth "
              "error %.3g\n",
    checked, covered, coverageBad, depthBad, maxDepthErr);
  SL_CHECK(covered > 5000 && coverageBad == 0 && depthBad == 0);
}

void TestGuardBand()
{
  // Pixel camera: window coordinates are the input coordinates.
  const int W = 128, H = 96;
  int bad = 0, clipped = 0;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> far(-1e7, 1e7);
  for (int it = 0; it < 40; ++it)
  {
    // One visible edge (a, b) crossing the viewport; c very far away on one side.
    const double ax = -1e7 + it * 1000.0, ay = 20.25 + it, bx = 1e7, by = 70.75 - it;
    const double cx = far(rng), cy = (it & 1) ? 3e6 : -3e6;
    const std::vector<double> pts = { ax, ay, 0, bx, by, 0, cx, cy, 0 };
    const std::vector<std::uint32_t> tri = { 0, 1, 2 };
    RasterScene s;
    rtest::PixelCamera(s, W, H);
    RasterMesh m;
    m.PointsDouble = pts.data();
    m.NumberOfPoints = 3;
    m.Triangles = tri.data();
    m.NumberOfTriangles = 1;
    s.Meshes.push_back(m);
    ImageRGBAZ im;
    RasterStats st;
    SL_CHECK(Render(s, im, &st));
    clipped += static_cast<int>(st.TrianglesClipped);
    for (int py = 0; py < H; ++py)
    {
      for (int px = 0; px < W; ++px)
      {
        const double X = px + 0.5, Y = py + 0.5;
        // which side of line ab is c, and the pixel
        const double sc = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
        const double sp = (bx - ax) * (Y - ay) - (by - ay) * (X - ax);
        const double dist = std::fabs(sp) / std::hypot(bx - ax, by - ay);
        if (dist < 0.05)
        {
          continue; // the clipped edge may move by a fraction of a subpixel
        }
        const bool in = (sp > 0) == (sc > 0);
        if (in != (im.Depth[static_cast<std::size_t>(py) * W + px] < 1.0f))
        {
          ++bad;
        }
      }
    }
  }
  std::printf("guard band: %d triangles clipped, %d wrong pixels\n", clipped, bad);
  SL_CHECK(clipped == 40 && bad == 0);
}

void TestDepthOrdering()
{
  // Quads facing the camera at distances d_k = 2 * 1.25^k up to ~8e5 (near 1,
  // far 1e6), each covering a square of half-size 0.1 + 0.0135 k in ndc: the
  // farther the larger, so quad k shows as a ring in front of every farther
  // quad (neighbours 1.25x apart in depth, down to ~2.5e-7 in window depth at
  // the far end); every pixel's nearest covering quad must win, in both
  // submission orders.
  const int W = 200, H = 200;
  const double n = 1, f = 1e6;
  std::vector<double> pts;
  std::vector<std::uint32_t> tri;
  std::vector<std::uint8_t> col;
  std::vector<double> half;
  int K = 0;
  for (double d = 2; d < 0.95 * f; d *= 1.25, ++K)
  {
    const double h = 0.1 + 0.0135 * K; // ndc half size, growing with distance
    half.push_back(h);
    const double e = h * d;           // 90 degree fov: ndc = x / d
    const std::uint32_t b = static_cast<std::uint32_t>(pts.size() / 3);
    pts.insert(pts.end(), { -e, -e, -d, e, -e, -d, e, e, -d, -e, e, -d });
    tri.insert(tri.end(), { b, b + 1, b + 2, b, b + 2, b + 3 });
  }
  std::printf("depth ordering: %d quads from 2 to %.3g\n", K, 2 * std::pow(1.25, K - 1));
  int bad = 0;
  for (int order = 0; order < 2; ++order)
  {
    RasterScene s;
    s.Width = W;
    s.Height = H;
    const double eye[3] = { 0, 0, 0 }, at[3] = { 0, 0, -1 }, up[3] = { 0, 1, 0 };
    rtest::LookAt(eye, at, up, s.Camera.View);
    rtest::Perspective(90, 1, n, f, s.Camera.Projection);
    std::vector<std::uint32_t> t2 = tri;
    if (order == 1)
    {
      // nearest first
      t2.clear();
      for (int k = K - 1; k >= 0; --k)
      {
        t2.insert(t2.end(), tri.begin() + 6 * k, tri.begin() + 6 * k + 6);
      }
    }
    RasterMesh m;
    m.PointsDouble = pts.data();
    m.NumberOfPoints = pts.size() / 3;
    m.Triangles = t2.data();
    m.NumberOfTriangles = t2.size() / 3;
    // colour encodes the quad: per-point colours
    col.assign(4 * m.NumberOfPoints, 255);
    for (std::size_t v = 0; v < m.NumberOfPoints; ++v)
    {
      col[4 * v] = static_cast<std::uint8_t>(v / 4);
    }
    m.Colors = col.data();
    s.Meshes.push_back(m);
    ImageRGBAZ im;
    SL_CHECK(Render(s, im, nullptr, RasterShading::Gouraud));
    for (int py = 0; py < H; ++py)
    {
      for (int px = 0; px < W; ++px)
      {
        const double nx = std::fabs(2 * (px + 0.5) / W - 1), ny = std::fabs(2 * (py + 0.5) / H - 1);
        const double r = std::max(nx, ny);
        // the nearest quad (smallest d, i.e. smallest k) covering the pixel wins
        int expect = -1;
        for (int k = 0; k < K; ++k)
        {
          if (r < half[k])
          {
            expect = k;
            break;
          }
        }
        bool skip = false;
        for (int k = 0; k < K; ++k)
        {
          skip = skip || std::fabs(r - half[k]) * W / 2 < 0.6;
        }
        if (skip)
        {
          continue;
        }
        const std::size_t i = static_cast<std::size_t>(py) * W + px;
        const int got = im.Depth[i] < 1.0f ? im.Color[4 * i] : -1;
        if (got != expect)
        {
          ++bad;
        }
      }
    }
  }
  std::printf("depth ordering: %d wrong pixels\n", bad);
  SL_CHECK(bad == 0);
}

void TestDegenerate()
{
  const int W = 64, H = 64;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<double> pts = {
    10, 10, 0, 20, 20, 0, 30, 30, 0, // 0-2 collinear
    40, 40, 0,                       // 3: repeated
    5, 5, 0, 50, 5.001, 0, 5, 5.002, 0, // 4-6 sliver thinner than 1/256 pixel: zero area after snapping
    nan, 10, 0, 20, 10, 0, 20, 30, 0,   // 7 NaN
    10, inf, 0,                          // 10 Inf
    1e300, 1e300, 0, 1e300, -1e300, 0,   // 11, 12 huge, right of everything
  };
  const std::vector<std::uint32_t> tri = { 0, 1, 2, 3, 3, 3, 4, 5, 6, 7, 8, 9, 10, 8, 9, 0, 1, 99,
    11, 11, 12 };
  const RasterScene s = rtest::ScreenScene(W, H, pts, tri);
  for (RasterShading sh : { RasterShading::Flat, RasterShading::Gouraud, RasterShading::Phong })
  {
    ImageRGBAZ im;
    RasterStats st;
    SL_CHECK(Render(s, im, &st, sh));
    std::printf("degenerate: culled %zu rejected %zu clipped %zu empty %zu rasterized %zu active %zu\n",
      st.TrianglesCulled, st.TrianglesRejected, st.TrianglesClipped, st.TrianglesEmpty,
      st.TrianglesRasterized, im.CountActivePixels());
    SL_CHECK(im.CountActivePixels() == 0);
    SL_CHECK(st.TrianglesCulled + st.TrianglesRejected + st.TrianglesEmpty == 7);
    SL_CHECK(st.TrianglesRasterized == 0);
  }
  // A sliver a few subpixels wide covers exactly what the reference says.
  const std::vector<double> sl = { 2.0, 3.0, 0, 60.0, 40.0 + 3 / 256.0, 0, 2.0 + 1 / 256.0, 3.0, 0 };
  const std::vector<std::uint32_t> t1 = { 0, 1, 2 };
  RasterScene s2;
  rtest::PixelCamera(s2, W, H);
  RasterMesh m2;
  m2.PointsDouble = sl.data();
  m2.NumberOfPoints = 3;
  m2.Triangles = t1.data();
  m2.NumberOfTriangles = 1;
  s2.Meshes.push_back(m2);
  ImageRGBAZ im;
  SL_CHECK(Render(s2, im));
  std::int64_t x[3], y[3];
  for (int k = 0; k < 3; ++k)
  {
    x[k] = static_cast<std::int64_t>(std::floor(sl[3 * k] * 256 + 0.5));
    y[k] = static_cast<std::int64_t>(std::floor(sl[3 * k + 1] * 256 + 0.5));
  }
  int bad = 0;
  for (int py = 0; py < H; ++py)
  {
    for (int px = 0; px < W; ++px)
    {
      bad += rtest::ReferenceCovers(x, y, px, py) != (im.Depth[py * W + px] < 1.0f);
    }
  }
  SL_CHECK(bad == 0);
}

struct OffsetResult
{
  ImageRGBAZ Image;
};

ImageRGBAZ RenderSphereAt(const double offset[3], int mode)
{
  // mode 0: double points moved by offset; 1: float points at the origin +
  // a modeling-matrix translation by offset. Camera moved by offset too.
  static rtest::Mesh sphere = rtest::Icosphere(4);
  std::vector<double> pd(sphere.P);
  std::vector<float> pf(sphere.P.begin(), sphere.P.end());
  RasterScene s;
  s.Width = 160;
  s.Height = 160;
  RasterMesh m = rtest::MakeMesh(sphere);
  if (mode == 0)
  {
    for (std::size_t i = 0; i < pd.size(); ++i)
    {
      pd[i] += offset[i % 3];
    }
    m.PointsDouble = pd.data();
  }
  else
  {
    m.PointsDouble = nullptr;
    m.PointsFloat = pf.data();
    m.Matrix[3] = offset[0];
    m.Matrix[7] = offset[1];
    m.Matrix[11] = offset[2];
  }
  const double eye[3] = { offset[0] + 0.4, offset[1] + 0.3, offset[2] + 3 };
  const double at[3] = { offset[0], offset[1], offset[2] }, up[3] = { 0, 1, 0 };
  rtest::LookAt(eye, at, up, s.Camera.View);
  rtest::Perspective(45, 1, 1, 10, s.Camera.Projection);
  std::copy(eye, eye + 3, s.Camera.Position);
  s.Meshes.push_back(m);
  s.Lights.push_back(RasterLight());
  ImageRGBAZ im;
  SL_CHECK(Render(s, im));
  return im;
}

void TestLargeOffset()
{
  const double zero[3] = { 0, 0, 0 };
  const double off[3] = { 1e7, -1e7, 1e7 };
  const ImageRGBAZ ref = RenderSphereAt(zero, 0);
  for (int mode = 0; mode < 2; ++mode)
  {
    const ImageRGBAZ im = RenderSphereAt(off, mode);
    // every pixel whose coverage differs must have a pixel within one of the
    // other kind in the reference (silhouette moved by less than a pixel)
    int differ = 0, far = 0, colourBad = 0;
    const int W = ref.Width, H = ref.Height;
    for (int y = 0; y < H; ++y)
    {
      for (int x = 0; x < W; ++x)
      {
        const std::size_t i = static_cast<std::size_t>(y) * W + x;
        const bool a = ref.Depth[i] < 1, b = im.Depth[i] < 1;
        if (a != b)
        {
          ++differ;
          bool near = false;
          for (int dy = -1; dy <= 1; ++dy)
          {
            for (int dx = -1; dx <= 1; ++dx)
            {
              const int xx = x + dx, yy = y + dy;
              if (xx >= 0 && yy >= 0 && xx < W && yy < H)
              {
                near = near || ((ref.Depth[static_cast<std::size_t>(yy) * W + xx] < 1) == b);
              }
            }
          }
          far += !near;
        }
        else if (a)
        {
          for (int k = 0; k < 3; ++k)
          {
            colourBad += std::abs(int(ref.Color[4 * i + k]) - int(im.Color[4 * i + k])) > 2;
          }
        }
      }
    }
    std::printf("offset 1e7 (%s): %d pixels differ in coverage, %d farther than a pixel, %d colours off "
                "by > 2\n",
      mode == 0 ? "double points" : "float points + matrix", differ, far, colourBad);
    SL_CHECK(far == 0 && differ < 40 && colourBad < 20);
  }
}

void TestPhongSphere()
{
  // Analytic reference: the unit sphere seen from (0, 0, d), headlight, Phong
  // with specular. At each pixel well inside the silhouette: ray-sphere hit,
  // exact normal, VTK's headlight formula; the tessellated (level 5) sphere
  // must agree within a few 8-bit levels.
  const int W = 200, H = 200;
  const double d = 4, fovy = 35;
  rtest::Mesh sphere = rtest::Icosphere(5);
  RasterScene s;
  s.Width = W;
  s.Height = H;
  const double eye[3] = { 0, 0, d }, at[3] = { 0, 0, 0 }, up[3] = { 0, 1, 0 };
  rtest::LookAt(eye, at, up, s.Camera.View);
  rtest::Perspective(fovy, 1, 1, 10, s.Camera.Projection);
  std::copy(eye, eye + 3, s.Camera.Position);
  RasterMesh m = rtest::MakeMesh(sphere);
  m.Material.Ambient = 0.1;
  m.Material.Diffuse = 0.7;
  m.Material.Specular = 0.4;
  m.Material.SpecularPower = 30;
  m.Material.DiffuseColor[0] = 0.9;
  m.Material.DiffuseColor[1] = 0.5;
  m.Material.DiffuseColor[2] = 0.2;
  s.Meshes.push_back(m);
  s.Lights.push_back(RasterLight());
  const double c = std::tan(fovy * M_PI / 360.0);
  for (RasterShading sh : { RasterShading::Phong, RasterShading::Gouraud })
  {
    ImageRGBAZ im;
    SL_CHECK(Render(s, im, nullptr, sh));
    double sum = 0;
    int count = 0, maxd = 0;
    for (int py = 0; py < H; ++py)
    {
      for (int px = 0; px < W; ++px)
      {
        double r[3] = { (2 * (px + 0.5) / W - 1) * c, (2 * (py + 0.5) / H - 1) * c, -1 };
        const double rl = std::sqrt(r[0] * r[0] + r[1] * r[1] + 1);
        for (double& v : r)
        {
          v /= rl;
        }
        // |e + t r| = 1 with e = (0,0,d)
        const double b = d * r[2];
        const double disc = b * b - (d * d - 1);
        if (disc < 0.05)
        {
          continue; // near the silhouette
        }
        const double t = -b - std::sqrt(disc);
        const double nz = d + t * r[2]; // normal = hit point; eye-space n.z = world z
        const double df = std::max(1e-6, nz);
        const double sf = std::pow(df, 30.0);
        const double ref[3] = { 0.1 * 1 + 0.7 * 0.9 * df + 0.4 * sf, 0.1 + 0.7 * 0.5 * df + 0.4 * sf,
          0.1 + 0.7 * 0.2 * df + 0.4 * sf };
        const std::size_t i = static_cast<std::size_t>(py) * W + px;
        for (int k = 0; k < 3; ++k)
        {
          const int e = static_cast<int>(std::lround(std::min(1.0, ref[k]) * 255));
          const int diff = std::abs(e - im.Color[4 * i + k]);
          sum += diff;
          ++count;
          maxd = std::max(maxd, diff);
        }
      }
    }
    std::printf("%s sphere vs analytic: mean |diff| %.3f, max %d (8-bit levels), %d samples\n",
      sh == RasterShading::Phong ? "Phong" : "Gouraud", sum / count, maxd, count);
    if (sh == RasterShading::Phong)
    {
      SL_CHECK(sum / count < 0.6 && maxd <= 4);
    }
    else
    {
      SL_CHECK(sum / count < 3 && maxd <= 40);
    }
  }
}
void TestPow()
{
  // The specular power approximation vs std::pow (double).
  double maxAbs = 0;
  for (int i = 0; i <= 20000; ++i)
  {
    const float x = i / 20000.0f;
    for (float p : { 0.0f, 0.5f, 1.0f, 7.0f, 30.0f, 128.0f })
    {
      const double ref = (x == 0 && p == 0) ? 1.0 : std::pow(double(x), double(p));
      maxAbs = std::max(maxAbs, std::fabs(ref - RasterPow(x, p)));
    }
  }
  std::printf("RasterPow: max |error| %.3g\n", maxAbs);
  SL_CHECK(maxAbs < 2e-4);
}
} // namespace

int main()
{
  TestPow();
  TestNearPlane();
  TestGuardBand();
  TestDepthOrdering();
  TestDegenerate();
  TestLargeOffset();
  TestPhongSphere();
  return sortlast::test::Result();
}
