#include "slSphereTessellation.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <unordered_map>

namespace sortlast
{
namespace
{
void Normalize(double p[3])
{
  const double n = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
  p[0] /= n;
  p[1] /= n;
  p[2] /= n;
}

double Dot(const double a[3], const double b[3])
{
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

void Cross(const double a[3], const double b[3], double c[3])
{
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}

void ComputeError(UnitSphere& s)
{
  double worst = 0;
  const std::size_t nt = s.NumberOfTriangles();
  for (std::size_t t = 0; t < nt; ++t)
  {
    const double* a = &s.Points[3 * s.Triangles[3 * t + 0]];
    const double* b = &s.Points[3 * s.Triangles[3 * t + 1]];
    const double* c = &s.Points[3 * s.Triangles[3 * t + 2]];
    worst = std::max(worst, TriangleSphereGap(a, b, c));
  }
  s.MaxError = worst;
  s.Normals.assign(s.Points.begin(), s.Points.end());
}

// The icosahedron: the 12 points (0, +-1, +-g), cyclic, g the golden ratio;
// its faces are the triples of mutually nearest points (edge length 2),
// oriented outward.
std::unique_ptr<UnitSphere> Icosahedron()
{
  auto s = std::make_unique<UnitSphere>();
  const double g = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<std::array<double, 3>> raw;
  for (int i = -1; i <= 1; i += 2)
    for (int j = -1; j <= 1; j += 2)
    {
      raw.push_back({ 0.0, double(i), j * g });
      raw.push_back({ double(i), j * g, 0.0 });
      raw.push_back({ j * g, 0.0, double(i) });
    }
  auto d2 = [&](int a, int b) {
    double r = 0;
    for (int k = 0; k < 3; ++k)
      r += (raw[a][k] - raw[b][k]) * (raw[a][k] - raw[b][k]);
    return r;
  };
  auto edge = [&](int a, int b) { return std::fabs(d2(a, b) - 4.0) < 1e-9; };
  for (int a = 0; a < 12; ++a)
    for (int b = a + 1; b < 12; ++b)
      for (int c = b + 1; c < 12; ++c)
        if (edge(a, b) && edge(b, c) && edge(a, c))
        {
          double ab[3], ac[3], n[3], m[3];
          for (int k = 0; k < 3; ++k)
          {
            ab[k] = raw[b][k] - raw[a][k];
            ac[k] = raw[c][k] - raw[a][k];
            m[k] = raw[a][k] + raw[b][k] + raw[c][k];
          }
          Cross(ab, ac, n);
          const bool outward = Dot(n, m) > 0;
          s->Triangles.push_back(std::uint32_t(a));
          s->Triangles.push_back(std::uint32_t(outward ? b : c));
          s->Triangles.push_back(std::uint32_t(outward ? c : b));
        }
  for (auto& p : raw)
  {
    double q[3] = { p[0], p[1], p[2] };
    Normalize(q);
    s->Points.insert(s->Points.end(), q, q + 3);
  }
  s->Level = 0;
  ComputeError(*s);
  return s;
}

// Splits every triangle of `in` into four by its edge midpoints pushed out
// to the sphere; shared edges share their midpoint, so the result is closed.
std::unique_ptr<UnitSphere> Subdivide(const UnitSphere& in)
{
  auto s = std::make_unique<UnitSphere>();
  s->Level = in.Level + 1;
  s->Points = in.Points;
  const std::size_t nt = in.NumberOfTriangles();
  s->Points.reserve(IcospherePoints(s->Level) * 3);
  s->Triangles.reserve(nt * 12);
  std::unordered_map<std::uint64_t, std::uint32_t> mid;
  mid.reserve(nt * 2);
  auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
    const std::uint64_t key = (std::uint64_t(std::min(a, b)) << 32) | std::max(a, b);
    auto it = mid.find(key);
    if (it != mid.end())
      return it->second;
    double p[3];
    for (int k = 0; k < 3; ++k)
      p[k] = in.Points[3 * a + k] + in.Points[3 * b + k];
    Normalize(p);
    const std::uint32_t id = std::uint32_t(s->Points.size() / 3);
    s->Points.insert(s->Points.end(), p, p + 3);
    mid.emplace(key, id);
    return id;
  };
  for (std::size_t t = 0; t < nt; ++t)
  {
    const std::uint32_t a = in.Triangles[3 * t], b = in.Triangles[3 * t + 1],
                        c = in.Triangles[3 * t + 2];
    const std::uint32_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
    const std::uint32_t tri[12] = { a, ab, ca, ab, b, bc, ca, bc, c, ab, bc, ca };
    s->Triangles.insert(s->Triangles.end(), tri, tri + 12);
  }
  ComputeError(*s);
  return s;
}

std::mutex CacheMutex;
std::array<std::unique_ptr<UnitSphere>, MaxSphereLevel + 1> Cache;

double Focal(const SphereCamera& c)
{
  const double pi = 3.14159265358979323846;
  return c.ViewportHeight / (2.0 * std::tan(c.ViewAngle * pi / 360.0));
}
}

double TriangleSphereGap(const double a[3], const double b[3], const double c[3])
{
  double e0[3], e1[3], e2[3];
  for (int k = 0; k < 3; ++k)
  {
    e0[k] = b[k] - c[k]; // opposite a
    e1[k] = c[k] - a[k]; // opposite b
    e2[k] = a[k] - b[k]; // opposite c
  }
  const double l0 = Dot(e0, e0), l1 = Dot(e1, e1), l2 = Dot(e2, e2);
  const double longest = std::max({ l0, l1, l2 });
  // Obtuse (or degenerate) iff the longest squared side exceeds the sum of the
  // other two: then the closest point to the centre is the longest edge's
  // midpoint, |m|^2 = 1 - (chord/2)^2.
  if (longest >= (l0 + l1 + l2 - longest))
    return 1.0 - std::sqrt(std::max(0.0, 1.0 - longest / 4.0));
  // Otherwise the plane's distance from the centre: h = |n.a|/|n|.
  double n[3];
  Cross(e2, e1, n); // (a-b) x (c-a)
  const double nn = std::sqrt(Dot(n, n));
  const double h = std::fabs(Dot(n, a)) / nn;
  return 1.0 - h;
}

const UnitSphere& GetUnitIcosphere(int level)
{
  level = std::max(0, std::min(MaxSphereLevel, level));
  std::lock_guard<std::mutex> lock(CacheMutex);
  if (!Cache[0])
    Cache[0] = Icosahedron();
  for (int l = 1; l <= level; ++l)
    if (!Cache[l])
      Cache[l] = Subdivide(*Cache[l - 1]);
  return *Cache[level];
}

double IcosphereError(int level)
{
  return GetUnitIcosphere(level).MaxError;
}

double SphereError(int level, SpherePlacement placement)
{
  const double e = IcosphereError(level);
  return placement == SpherePlacement::Balanced ? e / (2.0 - e) : e;
}

double SphereVertexScale(int level, SpherePlacement placement)
{
  return placement == SpherePlacement::Balanced ? 2.0 / (2.0 - IcosphereError(level)) : 1.0;
}

int LevelForWorldTolerance(
  double radius, double tolerance, int maxLevel, bool* met, SpherePlacement placement)
{
  maxLevel = std::max(0, std::min(MaxSphereLevel, maxLevel));
  if (met)
    *met = true;
  if (!(radius > 0))
    return 0;
  if (!(tolerance > 0) || !std::isfinite(tolerance))
  {
    if (met)
      *met = false;
    return maxLevel;
  }
  for (int l = 0; l <= maxLevel; ++l)
    if (radius * SphereError(l, placement) <= tolerance)
      return l;
  if (met)
    *met = false;
  return maxLevel;
}

double ProjectedRadiusPixels(const SphereCamera& camera, const double center[3], double radius)
{
  if (camera.Parallel)
    return radius * camera.ViewportHeight / (2.0 * camera.ParallelScale);
  double v[3] = { center[0] - camera.Position[0], center[1] - camera.Position[1],
    center[2] - camera.Position[2] };
  const double d = std::sqrt(Dot(v, v));
  if (!(d > 0))
    return std::numeric_limits<double>::infinity();
  return radius * Focal(camera) / d;
}

double PixelsPerWorldUnitBound(const SphereCamera& camera, const double center[3], double radius)
{
  if (camera.Parallel)
    return camera.ViewportHeight / (2.0 * camera.ParallelScale);
  double v[3], dir[3];
  for (int k = 0; k < 3; ++k)
  {
    v[k] = center[k] - camera.Position[k];
    dir[k] = camera.FocalPoint[k] - camera.Position[k];
  }
  const double dl = std::sqrt(Dot(dir, dir));
  const double d = std::sqrt(Dot(v, v));
  // Without a view direction, fall back on the distance (on-axis) estimate.
  const double z = dl > 0 ? Dot(v, dir) / dl : d;
  if (z + radius <= 0)
    return 0;
  if (z - radius <= 0)
    return std::numeric_limits<double>::infinity();
  const double zn = z - radius;
  return Focal(camera) * (d + radius) / (zn * zn);
}

double PixelErrorBound(const SphereCamera& camera, const double center[3], double radius, int level,
  SpherePlacement placement)
{
  const double k =
    PixelsPerWorldUnitBound(camera, center, radius * SphereVertexScale(level, placement));
  return k == 0 ? 0.0 : radius * SphereError(level, placement) * k;
}

int LevelForPixelTolerance(const SphereCamera& camera, const double center[3], double radius,
  double pixelTolerance, int maxLevel, bool* met, SpherePlacement placement)
{
  maxLevel = std::max(0, std::min(MaxSphereLevel, maxLevel));
  if (met)
    *met = true;
  if (!(radius > 0))
    return 0;
  if (PixelsPerWorldUnitBound(camera, center, radius * SphereVertexScale(0, placement)) == 0)
    return 0; // wholly behind the eye
  if (pixelTolerance > 0)
    for (int l = 0; l <= maxLevel; ++l)
      if (PixelErrorBound(camera, center, radius, l, placement) <= pixelTolerance)
        return l;
  if (met)
    *met = false;
  return maxLevel;
}

} // namespace sortlast
