// Shared checks for the isosurface core tests: brute-force references that do
// not use the contourer's own bookkeeping.
#ifndef TestIsosurfaceCommon_h
#define TestIsosurfaceCommon_h

#include "slIsosurface.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <utility>
#include <vector>

namespace isotest
{

using sortlast::IsoMesh;

struct Topology
{
  bool Closed = true;       // every directed edge once, its reverse once
  bool Degenerate = false;  // a triangle repeats a point id
  std::int64_t BadIds = 0;  // ids out of range
  std::int64_t Unused = 0;  // points no triangle uses
};

inline Topology CheckTopology(const IsoMesh& m)
{
  Topology t;
  const std::int64_t np = static_cast<std::int64_t>(m.Points.size() / 3);
  std::map<std::pair<std::int64_t, std::int64_t>, int> directed;
  std::vector<char> used(np, 0);
  for (std::size_t i = 0; i + 2 < m.Triangles.size(); i += 3)
  {
    const std::int64_t v[3] = { m.Triangles[i], m.Triangles[i + 1], m.Triangles[i + 2] };
    for (int k = 0; k < 3; ++k)
    {
      if (v[k] < 0 || v[k] >= np)
      {
        ++t.BadIds;
        return t;
      }
      used[v[k]] = 1;
    }
    if (v[0] == v[1] || v[1] == v[2] || v[0] == v[2])
      t.Degenerate = true;
    for (int k = 0; k < 3; ++k)
      directed[{ v[k], v[(k + 1) % 3] }]++;
  }
  for (const auto& e : directed)
  {
    if (e.second != 1)
      t.Closed = false;
    auto r = directed.find({ e.first.second, e.first.first });
    if (r == directed.end() || r->second != 1)
      t.Closed = false;
  }
  for (char u : used)
    t.Unused += !u;
  return t;
}

inline double TriangleArea(const IsoMesh& m, std::size_t t)
{
  const double* a = &m.Points[3 * m.Triangles[3 * t]];
  const double* b = &m.Points[3 * m.Triangles[3 * t + 1]];
  const double* c = &m.Points[3 * m.Triangles[3 * t + 2]];
  const double u[3] = { b[0] - a[0], b[1] - a[1], b[2] - a[2] };
  const double v[3] = { c[0] - a[0], c[1] - a[1], c[2] - a[2] };
  const double n[3] = { u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0] };
  return 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
}

inline double MinArea(const IsoMesh& m)
{
  double a = INFINITY;
  for (std::size_t t = 0; t < m.Triangles.size() / 3; ++t)
    a = std::min(a, TriangleArea(m, t));
  return a;
}

inline double TotalArea(const IsoMesh& m)
{
  double a = 0;
  for (std::size_t t = 0; t < m.Triangles.size() / 3; ++t)
    a += TriangleArea(m, t);
  return a;
}

/// Signed volume enclosed (divergence theorem, about point `c`).
inline double SignedVolume(const IsoMesh& m, const double c[3])
{
  double v = 0;
  for (std::size_t t = 0; t < m.Triangles.size() / 3; ++t)
  {
    double p[3][3];
    for (int k = 0; k < 3; ++k)
      for (int d = 0; d < 3; ++d)
        p[k][d] = m.Points[3 * m.Triangles[3 * t + k] + d] - c[d];
    v += p[0][0] * (p[1][1] * p[2][2] - p[1][2] * p[2][1]) - p[0][1] * (p[1][0] * p[2][2] - p[1][2] * p[2][0]) +
      p[0][2] * (p[1][0] * p[2][1] - p[1][1] * p[2][0]);
  }
  return v / 6;
}

/// Points that coincide with another point exactly, or within `tol`.
inline std::int64_t DuplicatePoints(const IsoMesh& m, double tol)
{
  std::vector<std::array<double, 3>> p(m.Points.size() / 3);
  for (std::size_t i = 0; i < p.size(); ++i)
    p[i] = { m.Points[3 * i], m.Points[3 * i + 1], m.Points[3 * i + 2] };
  std::sort(p.begin(), p.end());
  std::int64_t d = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size() && p[j][0] - p[i][0] <= tol; ++j)
      if (std::fabs(p[j][1] - p[i][1]) <= tol && std::fabs(p[j][2] - p[i][2]) <= tol)
      {
        ++d;
        break;
      }
  return d;
}

inline bool AllFinite(const IsoMesh& m)
{
  for (double v : m.Points)
    if (!std::isfinite(v))
      return false;
  for (float v : m.Normals)
    if (!std::isfinite(v))
      return false;
  return true;
}

/// Brute force: grid edges of the region whose ends are finite and on
/// opposite sides of iso (inside: s >= iso). Samples as doubles.
inline std::int64_t CrossedEdges(const std::vector<double>& s, const int dims[3], double iso)
{
  auto at = [&](int i, int j, int k) { return s[(static_cast<std::size_t>(k) * dims[1] + j) * dims[0] + i]; };
  std::int64_t n = 0;
  for (int k = 0; k < dims[2]; ++k)
    for (int j = 0; j < dims[1]; ++j)
      for (int i = 0; i < dims[0]; ++i)
      {
        const double a = at(i, j, k);
        const int o[3][3] = { { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 } };
        for (const auto& d : o)
        {
          const int x = i + d[0], y = j + d[1], z = k + d[2];
          if (x >= dims[0] || y >= dims[1] || z >= dims[2])
            continue;
          const double b = at(x, y, z);
          if (std::isfinite(a) && std::isfinite(b) && ((a >= iso) != (b >= iso)))
            ++n;
        }
      }
  return n;
}

inline sortlast::IsoGrid Grid(const std::vector<double>& s, const int dims[3])
{
  sortlast::IsoGrid g;
  g.Samples = s.data();
  g.Type = sortlast::IsoScalarType::Double;
  for (int d = 0; d < 3; ++d)
    g.Dims[d] = dims[d];
  return g;
}

} // namespace isotest

#endif
