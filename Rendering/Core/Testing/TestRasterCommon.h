// Helpers shared by the rasterizer core tests: matrices (OpenGL conventions,
// row-major like vtkMatrix4x4), an icosphere, and an exact coverage reference.
#ifndef TestRasterCommon_h
#define TestRasterCommon_h

#include "slRasterScene.h"
#include "slRasterizer.h"

#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <utility>
#include <vector>

namespace rtest
{

inline void Identity(double m[16])
{
  for (int i = 0; i < 16; ++i)
  {
    m[i] = (i % 5 == 0) ? 1.0 : 0.0;
  }
}

/// glOrtho(l, r, b, t, n, f)
inline void Ortho(double l, double r, double b, double t, double n, double f, double m[16])
{
  Identity(m);
  m[0] = 2 / (r - l);
  m[3] = -(r + l) / (r - l);
  m[5] = 2 / (t - b);
  m[7] = -(t + b) / (t - b);
  m[10] = -2 / (f - n);
  m[11] = -(f + n) / (f - n);
}

/// gluPerspective(fovy degrees, aspect, n, f)
inline void Perspective(double fovy, double aspect, double n, double f, double m[16])
{
  const double c = 1.0 / std::tan(fovy * M_PI / 360.0);
  for (int i = 0; i < 16; ++i)
  {
    m[i] = 0;
  }
  m[0] = c / aspect;
  m[5] = c;
  m[10] = -(f + n) / (f - n);
  m[11] = -2 * f * n / (f - n);
  m[14] = -1;
}

/// gluLookAt, computed in double.
inline void LookAt(const double eye[3], const double at[3], const double up[3], double m[16])
{
  double f[3] = { at[0] - eye[0], at[1] - eye[1], at[2] - eye[2] };
  double fl = std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
  for (double& v : f)
  {
    v /= fl;
  }
  double s[3] = { f[1] * up[2] - f[2] * up[1], f[2] * up[0] - f[0] * up[2],
    f[0] * up[1] - f[1] * up[0] };
  double sl = std::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
  for (double& v : s)
  {
    v /= sl;
  }
  const double u[3] = { s[1] * f[2] - s[2] * f[1], s[2] * f[0] - s[0] * f[2],
    s[0] * f[1] - s[1] * f[0] };
  Identity(m);
  for (int j = 0; j < 3; ++j)
  {
    m[j] = s[j];
    m[4 + j] = u[j];
    m[8 + j] = -f[j];
  }
  m[3] = -(s[0] * eye[0] + s[1] * eye[1] + s[2] * eye[2]);
  m[7] = -(u[0] * eye[0] + u[1] * eye[1] + u[2] * eye[2]);
  m[11] = (f[0] * eye[0] + f[1] * eye[1] + f[2] * eye[2]);
}

/// Camera whose window coordinates are the input x, y (pixels) for a w x h
/// image: parallel projection, z in [-1, 1] maps to depth [0, 1] reversed.
inline void PixelCamera(sortlast::RasterScene& s, int w, int h)
{
  s.Width = w;
  s.Height = h;
  Identity(s.Camera.View);
  Ortho(0, w, 0, h, -1, 1, s.Camera.Projection);
  s.Camera.Position[0] = s.Camera.Position[1] = s.Camera.Position[2] = 0;
  s.Camera.Parallel = true;
}

/// One mesh of window-coordinate triangles (double points, 3 per triangle
/// index triple) under PixelCamera. The scene points into pts and tri.
/// A w x h scene without meshes or lights, seen from eye towards the origin
/// (+y up) through a perspective of fovy degrees from near n to far f.
inline sortlast::RasterScene LookAtOriginScene(int w, int h, const double eye[3], double fovy, double n, double f)
{
  sortlast::RasterScene s;
  s.Width = w;
  s.Height = h;
  const double at[3] = { 0, 0, 0 }, up[3] = { 0, 1, 0 };
  LookAt(eye, at, up, s.Camera.View);
  for (int k = 0; k < 3; ++k)
  {
    s.Camera.Position[k] = eye[k];
  }
  Perspective(fovy, double(w) / h, n, f, s.Camera.Projection);
  return s;
}

inline sortlast::RasterScene ScreenScene(
  int w, int h, const std::vector<double>& pts, const std::vector<std::uint32_t>& tri)
{
  sortlast::RasterScene s;
  PixelCamera(s, w, h);
  sortlast::RasterMesh m;
  m.PointsDouble = pts.data();
  m.NumberOfPoints = pts.size() / 3;
  m.Triangles = tri.data();
  m.NumberOfTriangles = tri.size() / 3;
  s.Meshes.push_back(m);
  return s;
}

struct Mesh
{
  std::vector<double> P;
  std::vector<float> N;
  std::vector<std::uint32_t> T;
};

/// Unit icosphere subdivided `level` times (shared vertices, outward CCW).
inline Mesh Icosphere(int level)
{
  Mesh m;
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  const double v[12][3] = { { -1, t, 0 }, { 1, t, 0 }, { -1, -t, 0 }, { 1, -t, 0 }, { 0, -1, t },
    { 0, 1, t }, { 0, -1, -t }, { 0, 1, -t }, { t, 0, -1 }, { t, 0, 1 }, { -t, 0, -1 },
    { -t, 0, 1 } };
  for (auto& p : v)
  {
    const double l = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    m.P.insert(m.P.end(), { p[0] / l, p[1] / l, p[2] / l });
  }
  m.T = { 0, 11, 5, 0, 5, 1, 0, 1, 7, 0, 7, 10, 0, 10, 11, 1, 5, 9, 5, 11, 4, 11, 10, 2, 10, 7, 6, 7,
    1, 8, 3, 9, 4, 3, 4, 2, 3, 2, 6, 3, 6, 8, 3, 8, 9, 4, 9, 5, 2, 4, 11, 6, 2, 10, 8, 6, 7, 9, 8,
    1 };
  for (int l = 0; l < level; ++l)
  {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
    auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
      auto key = std::make_pair(std::min(a, b), std::max(a, b));
      auto it = mid.find(key);
      if (it != mid.end())
      {
        return it->second;
      }
      double p[3];
      for (int k = 0; k < 3; ++k)
      {
        p[k] = 0.5 * (m.P[3 * a + k] + m.P[3 * b + k]);
      }
      const double len = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
      const std::uint32_t id = static_cast<std::uint32_t>(m.P.size() / 3);
      m.P.insert(m.P.end(), { p[0] / len, p[1] / len, p[2] / len });
      mid[key] = id;
      return id;
    };
    std::vector<std::uint32_t> nt;
    for (std::size_t i = 0; i < m.T.size(); i += 3)
    {
      const std::uint32_t a = m.T[i], b = m.T[i + 1], c = m.T[i + 2];
      const std::uint32_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
      nt.insert(nt.end(), { a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca });
    }
    m.T.swap(nt);
  }
  m.N.assign(m.P.begin(), m.P.end());
  return m;
}

inline sortlast::RasterMesh MakeMesh(const Mesh& m)
{
  sortlast::RasterMesh r;
  r.PointsDouble = m.P.data();
  r.NumberOfPoints = m.P.size() / 3;
  r.Triangles = m.T.data();
  r.NumberOfTriangles = m.T.size() / 3;
  r.Normals = m.N.empty() ? nullptr : m.N.data();
  return r;
}

/// Exact coverage reference, written from the definition of the fill rule
/// (slRasterSetup.h) on integer 1/256-pixel coordinates, with no reordering
/// or incremental evaluation: pixel (px, py) is covered if its centre is
/// strictly inside every edge, or on an edge that is a top edge (horizontal,
/// the third vertex below it) or a left edge (moving +x from the edge goes
/// inside).
inline bool ReferenceCovers(const std::int64_t x[3], const std::int64_t y[3], int px, int py)
{
  auto orient = [](std::int64_t ax, std::int64_t ay, std::int64_t bx, std::int64_t by,
                  std::int64_t cx, std::int64_t cy) {
    return static_cast<__int128>(bx - ax) * (cy - ay) - static_cast<__int128>(by - ay) * (cx - ax);
  };
  const __int128 area = orient(x[0], y[0], x[1], y[1], x[2], y[2]);
  if (area == 0)
  {
    return false;
  }
  const int sign = area > 0 ? 1 : -1;
  const std::int64_t cx = 256LL * px + 128, cy = 256LL * py + 128;
  for (int k = 0; k < 3; ++k)
  {
    const int a = k, b = (k + 1) % 3, c = (k + 2) % 3;
    const __int128 e = sign * orient(x[a], y[a], x[b], y[b], cx, cy);
    if (e > 0)
    {
      continue;
    }
    if (e < 0)
    {
      return false;
    }
    bool top = false, left = false;
    if (y[a] == y[b])
    {
      top = y[c] < y[a];
    }
    else
    {
      left = sign * orient(x[a], y[a], x[b], y[b], cx + 1, cy) > 0;
    }
    if (!top && !left)
    {
      return false;
    }
  }
  return true;
}

} // namespace rtest

#endif
