#include "slClosedSurface.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <vector>

namespace sortlast
{

namespace
{
std::uint32_t FindRoot(std::vector<std::uint32_t>& parent, std::uint32_t i)
{
  while (parent[i] != i)
  {
    parent[i] = parent[parent[i]]; // path halving
    i = parent[i];
  }
  return i;
}

void Unite(std::vector<std::uint32_t>& parent, std::uint32_t a, std::uint32_t b)
{
  a = FindRoot(parent, a);
  b = FindRoot(parent, b);
  if (a != b)
  {
    parent[std::max(a, b)] = std::min(a, b);
  }
}

// The convexity test costs (triangles x points) per component; above this
// in total (~0.2 s) the mesh is refused rather than analysed.
constexpr double MaxConvexityWork = 2e8;
} // namespace

bool IsClosedConvexSurface(const RasterMesh& mesh, std::size_t maxComponentPoints)
{
  const std::size_t np = mesh.NumberOfPoints, nt = mesh.NumberOfTriangles;
  if (np == 0 || nt == 0 || !mesh.Triangles || (!mesh.PointsFloat && !mesh.PointsDouble) || np >= 0xffffffffu)
  {
    return false;
  }
  auto coord = [&mesh](std::uint32_t i, int k) {
    return mesh.PointsDouble ? mesh.PointsDouble[3 * i + k] : static_cast<double>(mesh.PointsFloat[3 * i + k]);
  };
  const std::uint32_t* T = mesh.Triangles;

  // Components of the triangles with three distinct indices (union-find).
  std::vector<std::uint32_t> parent(np);
  std::iota(parent.begin(), parent.end(), 0u);
  std::vector<std::size_t> live;
  live.reserve(nt);
  for (std::size_t t = 0; t < nt; ++t)
  {
    const std::uint32_t v[3] = { T[3 * t], T[3 * t + 1], T[3 * t + 2] };
    if (v[0] >= np || v[1] >= np || v[2] >= np)
    {
      return false;
    }
    if (v[0] == v[1] || v[1] == v[2] || v[0] == v[2])
    {
      continue;
    }
    live.push_back(t);
    Unite(parent, v[0], v[1]);
    Unite(parent, v[1], v[2]);
  }
  if (live.empty())
  {
    return false;
  }
  // Their points (finite, at most maxComponentPoints per component).
  constexpr std::uint32_t None = 0xffffffffu;
  std::vector<std::uint32_t> component(np, None); // of each point the triangles use
  std::vector<std::uint32_t> rootComponent(np, None); // of each root of the union-find
  std::vector<std::size_t> pointCount;
  std::vector<std::uint32_t> used; // the points the triangles use, each once
  for (const std::size_t t : live)
  {
    for (int k = 0; k < 3; ++k)
    {
      const std::uint32_t v = T[3 * t + k];
      if (component[v] != None)
      {
        continue;
      }
      for (int j = 0; j < 3; ++j)
      {
        if (!std::isfinite(coord(v, j)))
        {
          return false;
        }
      }
      const std::uint32_t root = FindRoot(parent, v);
      if (rootComponent[root] == None)
      {
        rootComponent[root] = static_cast<std::uint32_t>(pointCount.size());
        pointCount.push_back(0);
      }
      component[v] = rootComponent[root];
      used.push_back(v);
      if (++pointCount[component[v]] > maxComponentPoints)
      {
        return false;
      }
    }
  }
  // Closed: the directed edges of those triangles, each present once and
  // its reverse present too. (After the cheap component test: a large isosurface is
  // refused there without sorting its edges)
  std::vector<std::uint64_t> edges;
  edges.reserve(3 * live.size());
  for (const std::size_t t : live)
  {
    for (int k = 0; k < 3; ++k)
    {
      edges.push_back((static_cast<std::uint64_t>(T[3 * t + k]) << 32) | T[3 * t + (k + 1) % 3]);
    }
  }
  std::sort(edges.begin(), edges.end());
  if (std::adjacent_find(edges.begin(), edges.end()) != edges.end())
  {
    return false; // an edge run the same way twice: not one consistent surface
  }
  for (const std::uint64_t e : edges)
  {
    if (!std::binary_search(edges.begin(), edges.end(), (e << 32) | (e >> 32)))
    {
      return false; // an open edge
    }
  }

  const std::size_t nc = pointCount.size();
  std::vector<std::size_t> pointStart(nc + 1, 0), triStart(nc + 1, 0);
  for (std::size_t c = 0; c < nc; ++c)
  {
    pointStart[c + 1] = pointStart[c] + pointCount[c];
  }
  for (const std::size_t t : live)
  {
    ++triStart[component[T[3 * t]] + 1];
  }
  double work = 0;
  for (std::size_t c = 0; c < nc; ++c)
  {
    work += static_cast<double>(triStart[c + 1]) * static_cast<double>(pointCount[c]);
    triStart[c + 1] += triStart[c];
  }
  if (work > MaxConvexityWork)
  {
    return false;
  }
  std::vector<std::uint32_t> points(pointStart[nc]);
  std::vector<std::size_t> tris(triStart[nc]);
  {
    std::vector<std::size_t> pfill(pointStart.begin(), pointStart.end() - 1);
    std::vector<std::size_t> tfill(triStart.begin(), triStart.end() - 1);
    for (const std::size_t t : live)
    {
      tris[tfill[component[T[3 * t]]]++] = t;
    }
    for (const std::uint32_t v : used)
    {
      points[pfill[component[v]]++] = v;
    }
  }

  // Convex and outward: every point on the inner side of every face plane
  // (within tol), and some point strictly inside it.
  for (std::size_t c = 0; c < nc; ++c)
  {
    double lo[3], hi[3], magnitude = 0;
    for (int k = 0; k < 3; ++k)
    {
      lo[k] = hi[k] = coord(points[pointStart[c]], k);
    }
    for (std::size_t i = pointStart[c]; i < pointStart[c + 1]; ++i)
    {
      for (int k = 0; k < 3; ++k)
      {
        const double x = coord(points[i], k);
        lo[k] = std::min(lo[k], x);
        hi[k] = std::max(hi[k], x);
        magnitude = std::max(magnitude, std::fabs(x));
      }
    }
    const double diag = std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
      (hi[2] - lo[2]) * (hi[2] - lo[2]));
    // Coplanar neighbours (a quad split in two) lie on each other's plane up
    // to the rounding of the stored points: a few units in the last place of
    // the largest coordinate. Where that is no longer small against the
    // component's size, convexity cannot be decided: refused.
    const double unit = mesh.PointsDouble ? 2.2e-16 : 1.2e-7;
    const double tol = 1e-6 * diag + 8 * unit * magnitude;
    if (!(diag > 0) || !(tol <= 1e-3 * diag))
    {
      return false;
    }
    for (std::size_t j = triStart[c]; j < triStart[c + 1]; ++j)
    {
      const std::uint32_t* v = T + 3 * tris[j];
      double p0[3], a[3], b[3];
      for (int k = 0; k < 3; ++k)
      {
        p0[k] = coord(v[0], k);
        a[k] = coord(v[1], k) - p0[k];
        b[k] = coord(v[2], k) - p0[k];
      }
      double n[3] = { a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0] };
      const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      if (!(len > 0))
      {
        continue; // no area: never drawn, no plane to test against
      }
      for (double& x : n)
      {
        x /= len;
      }
      double deepest = 0;
      for (std::size_t i = pointStart[c]; i < pointStart[c + 1]; ++i)
      {
        const std::uint32_t q = points[i];
        const double d = n[0] * (coord(q, 0) - p0[0]) + n[1] * (coord(q, 1) - p0[1]) + n[2] * (coord(q, 2) - p0[2]);
        if (!(d <= tol))
        {
          return false; // a point outside this face: not convex, or wound inward
        }
        deepest = std::min(deepest, d);
      }
      if (!(deepest < -tol))
      {
        return false; // nothing behind the face: a flat sheet, not a solid
      }
    }
  }
  return true;
}

} // namespace sortlast
