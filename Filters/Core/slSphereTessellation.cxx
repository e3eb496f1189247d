#include "slSphereTessellation.h"

#include <algorithm>
#include <array>
#include <atomic>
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

double Slerp1(const double a[3], const double b[3], double t, double out[3])
{
  const double c = std::max(-1.0, std::min(1.0, Dot(a, b)));
  const double w = std::acos(c), sw = std::sin(w);
  const double wa = std::sin((1 - t) * w) / sw, wb = std::sin(t * w) / sw;
  for (int k = 0; k < 3; ++k)
    out[k] = wa * a[k] + wb * b[k];
  return w;
}

// From corner X, a steps towards Y and b towards Z (a + b = m > 0): the point
// at b/m of the arc between the points m/n along XY and XZ.
void FromCorner(const double* x, const double* y, const double* z, int a, int b, int n, double out[3])
{
  const int m = a + b;
  if (m == 0)
  {
    for (int k = 0; k < 3; ++k)
      out[k] = x[k];
    return;
  }
  double p[3], q[3];
  Slerp1(x, y, double(m) / n, p);
  Slerp1(x, z, double(m) / n, q);
  if (b == 0)
    for (int k = 0; k < 3; ++k)
      out[k] = p[k];
  else if (a == 0)
    for (int k = 0; k < 3; ++k)
      out[k] = q[k];
  else
    Slerp1(p, q, double(b) / m, out);
}

std::unique_ptr<UnitSphere> Geodesic(const UnitSphere& ico, int n)
{
  auto s = std::make_unique<UnitSphere>();
  s->Level = -1;
  s->Frequency = n;
  const std::size_t np = std::size_t(10) * n * n + 2;
  s->Points.reserve(3 * np);
  s->Triangles.reserve(std::size_t(60) * n * n);
  s->Points.assign(ico.Points.begin(), ico.Points.begin() + 36); // the 12 corners
  auto corner = [&](std::uint32_t v) { return &ico.Points[3 * v]; };
  // Edge points, n-1 per edge, from the lower corner id to the higher.
  std::unordered_map<std::uint64_t, std::uint32_t> edgeBase;
  const std::size_t nf = ico.NumberOfTriangles();
  for (std::size_t f = 0; f < nf; ++f)
    for (int e = 0; e < 3; ++e)
    {
      std::uint32_t a = ico.Triangles[3 * f + e], b = ico.Triangles[3 * f + (e + 1) % 3];
      if (a > b)
        std::swap(a, b);
      const std::uint64_t key = (std::uint64_t(a) << 32) | b;
      if (edgeBase.count(key))
        continue;
      edgeBase.emplace(key, std::uint32_t(s->Points.size() / 3));
      for (int t = 1; t < n; ++t)
      {
        double p[3];
        Slerp1(corner(a), corner(b), double(t) / n, p);
        Normalize(p);
        s->Points.insert(s->Points.end(), p, p + 3);
      }
    }
  // The point t steps from x along the edge (x, y).
  auto edgePoint = [&](std::uint32_t x, std::uint32_t y, int t) {
    const std::uint32_t lo = std::min(x, y), hi = std::max(x, y);
    const std::uint32_t base = edgeBase.at((std::uint64_t(lo) << 32) | hi);
    return x < y ? base + std::uint32_t(t - 1) : base + std::uint32_t(n - t - 1);
  };
  std::vector<std::uint32_t> grid(std::size_t(n + 1) * (n + 1));
  for (std::size_t f = 0; f < nf; ++f)
  {
    const std::uint32_t A = ico.Triangles[3 * f], B = ico.Triangles[3 * f + 1],
                        C = ico.Triangles[3 * f + 2];
    // (i, j): i steps towards B, j towards C, k = n - i - j towards A.
    for (int i = 0; i <= n; ++i)
      for (int j = 0; i + j <= n; ++j)
      {
        const int k = n - i - j;
        std::uint32_t id;
        if (i == 0 && j == 0)
          id = A;
        else if (i == n)
          id = B;
        else if (j == n)
          id = C;
        else if (j == 0)
          id = edgePoint(A, B, i);
        else if (i == 0)
          id = edgePoint(A, C, j);
        else if (k == 0)
          id = edgePoint(B, C, j);
        else
        {
          double p[3], q[3], r[3];
          FromCorner(corner(A), corner(B), corner(C), i, j, n, p);
          FromCorner(corner(B), corner(C), corner(A), j, k, n, q);
          FromCorner(corner(C), corner(A), corner(B), k, i, n, r);
          double m[3] = { p[0] + q[0] + r[0], p[1] + q[1] + r[1], p[2] + q[2] + r[2] };
          Normalize(m);
          id = std::uint32_t(s->Points.size() / 3);
          s->Points.insert(s->Points.end(), m, m + 3);
        }
        grid[std::size_t(i) * (n + 1) + j] = id;
      }
    auto g = [&](int i, int j) { return grid[std::size_t(i) * (n + 1) + j]; };
    for (int i = 0; i < n; ++i)
      for (int j = 0; i + j < n; ++j)
      {
        const std::uint32_t t0[3] = { g(i, j), g(i + 1, j), g(i, j + 1) };
        s->Triangles.insert(s->Triangles.end(), t0, t0 + 3);
        if (i + j < n - 1)
        {
          const std::uint32_t t1[3] = { g(i + 1, j), g(i + 1, j + 1), g(i, j + 1) };
          s->Triangles.insert(s->Triangles.end(), t1, t1 + 3);
        }
      }
  }
  ComputeError(*s);
  return s;
}

// ---- Hulls of spread points.
using Vec3 = std::array<double, 3>;

Vec3 Sub(const Vec3& a, const Vec3& b)
{
  return { a[0] - b[0], a[1] - b[1], a[2] - b[2] };
}

Vec3 Cross3(const Vec3& a, const Vec3& b)
{
  return { a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0] };
}

double Dot3(const Vec3& a, const Vec3& b)
{
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

Vec3 Unit3(Vec3 a)
{
  const double n = std::sqrt(Dot3(a, a));
  return { a[0] / n, a[1] / n, a[2] / n };
}

// > 0 if p is on the outer side of the triangle (a, b, c) (CCW from outside).
double Orient(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& p)
{
  return Dot3(Cross3(Sub(b, a), Sub(c, a)), Sub(p, a));
}

// Incremental hull of unit vectors: each point, strictly outside the hull so
// far, replaces the faces it sees by a fan from the horizon. O(n^2).
bool Hull(const std::vector<Vec3>& P, std::vector<std::uint32_t>& out, bool check = true)
{
  out.clear();
  const int n = int(P.size());
  if (n < 4)
    return false;
  // A first tetrahedron: 0, the point farthest from 0, the one farthest from
  // their line, the one farthest from their plane.
  int a = 0, b = -1, c = -1, d = -1;
  double best = 0;
  for (int i = 1; i < n; ++i)
  {
    const Vec3 v = Sub(P[i], P[a]);
    if (Dot3(v, v) > best)
      best = Dot3(v, v), b = i;
  }
  if (b < 0 || best < 1e-20)
    return false;
  best = 0;
  for (int i = 1; i < n; ++i)
  {
    const Vec3 x = Cross3(Sub(P[b], P[a]), Sub(P[i], P[a]));
    if (Dot3(x, x) > best)
      best = Dot3(x, x), c = i;
  }
  if (c < 0 || best < 1e-20)
    return false;
  best = 0;
  for (int i = 1; i < n; ++i)
  {
    const double o = std::fabs(Orient(P[a], P[b], P[c], P[i]));
    if (o > best)
      best = o, d = i;
  }
  if (d < 0 || best < 1e-12)
    return false;
  if (Orient(P[a], P[b], P[c], P[d]) > 0)
    std::swap(b, c); // d below (a, b, c): that face looks outward
  std::vector<std::array<int, 3>> faces = { { a, b, c }, { a, d, b }, { b, d, c }, { c, d, a } };
  std::vector<char> alive(4, 1), visible;
  std::vector<int> edgeFace(std::size_t(n) * n, -1); // directed edge (u, v) -> its face
  auto link = [&](int f) {
    const auto& t = faces[f];
    for (int e = 0; e < 3; ++e)
      edgeFace[std::size_t(t[e]) * n + t[(e + 1) % 3]] = f;
  };
  for (int f = 0; f < 4; ++f)
    link(f);
  constexpr double eps = 1e-13; // unit vectors: orient is a volume of order 1/n
  std::vector<std::array<int, 2>> horizon;
  for (int p = 0; p < n; ++p)
  {
    if (p == a || p == b || p == c || p == d)
      continue;
    visible.assign(faces.size(), 0);
    bool any = false;
    for (std::size_t f = 0; f < faces.size(); ++f)
      if (alive[f])
      {
        const auto& t = faces[f];
        const double o = Orient(P[t[0]], P[t[1]], P[t[2]], P[p]);
        if (std::fabs(o) <= eps)
          return false; // on a face's plane: degenerate (cospherical ties)
        if (o > 0)
          visible[f] = 1, any = true;
      }
    if (!any)
      return false; // inside: not a sphere point, or a duplicate
    horizon.clear();
    for (std::size_t f = 0; f < faces.size(); ++f)
      if (visible[f])
      {
        const auto t = faces[f];
        for (int e = 0; e < 3; ++e)
        {
          const int u = t[e], v = t[(e + 1) % 3];
          const int g = edgeFace[std::size_t(v) * n + u];
          if (g < 0 || !visible[g])
            horizon.push_back({ u, v });
        }
      }
    for (std::size_t f = 0; f < faces.size(); ++f)
      if (visible[f])
      {
        alive[f] = 0;
        const auto t = faces[f];
        for (int e = 0; e < 3; ++e)
        {
          int& slot = edgeFace[std::size_t(t[e]) * n + t[(e + 1) % 3]];
          if (slot == int(f))
            slot = -1;
        }
      }
    for (const auto& h : horizon)
    {
      faces.push_back({ h[0], h[1], p });
      alive.push_back(1);
      link(int(faces.size()) - 1);
    }
  }
  for (std::size_t f = 0; f < faces.size(); ++f)
    if (alive[f])
      for (int k = 0; k < 3; ++k)
        out.push_back(std::uint32_t(faces[f][k]));
  // Check: 2n-4 faces, every directed edge has its reverse (closed, each
  // edge in exactly two faces with opposite directions), every point used,
  // convex and outward (no point above any face's plane: every normal points
  // away from the hull).
  const std::size_t nt = out.size() / 3;
  bool ok = nt == std::size_t(2 * n - 4);
  if (!check || !ok)
  {
    if (!ok)
      out.clear();
    return ok;
  }
  std::vector<int> uses(n, 0);
  std::vector<char> edge(std::size_t(n) * n, 0);
  for (std::size_t t = 0; ok && t < nt; ++t)
    for (int e = 0; e < 3; ++e)
    {
      const std::uint32_t u = out[3 * t + e], v = out[3 * t + (e + 1) % 3];
      ok = ok && !edge[std::size_t(u) * n + v];
      edge[std::size_t(u) * n + v] = 1;
      uses[u]++;
    }
  for (std::size_t t = 0; ok && t < nt; ++t)
    for (int e = 0; e < 3; ++e)
      ok = ok && edge[std::size_t(out[3 * t + (e + 1) % 3]) * n + out[3 * t + e]];
  for (int i = 0; ok && i < n; ++i)
    ok = uses[i] > 0;
  for (std::size_t t = 0; ok && t < nt; ++t)
  {
    const Vec3 &x = P[out[3 * t]], &y = P[out[3 * t + 1]], &z = P[out[3 * t + 2]];
    for (int i = 0; ok && i < n; ++i)
      ok = Orient(x, y, z, P[i]) <= eps;
  }
  if (!ok)
    out.clear();
  return ok;
}

// Smallest cos of the angle between a hull triangle's corners and its
// circumcentre (the covering radius r: cos r), over the triangles.
double CoveringCos(const std::vector<Vec3>& P, const std::vector<std::uint32_t>& tris)
{
  double m = 1;
  for (std::size_t t = 0; t < tris.size(); t += 3)
  {
    const Vec3 &x = P[tris[t]], &y = P[tris[t + 1]], &z = P[tris[t + 2]];
    m = std::min(m, Dot3(Unit3(Cross3(Sub(y, x), Sub(z, x))), x));
  }
  return m;
}

// N points spread to a small covering radius (see the header), with their hull.
bool SpreadPoints(int n, std::vector<Vec3>& best, std::vector<std::uint32_t>& bestTris)
{
  const double pi = 3.14159265358979323846;
  std::vector<Vec3> P(n), Q(n);
  const double golden = pi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i)
  {
    const double z = 1.0 - (2.0 * i + 1.0) / n, r = std::sqrt(1.0 - z * z);
    P[i] = { r * std::cos(golden * i), r * std::sin(golden * i), z };
  }
  constexpr int repulsion = 40, minimax = 30;
  constexpr double step = 0.7; // of the way to the cap's centre
  for (int it = 0; it < repulsion; ++it)
  {
    const double step = 0.5 / std::sqrt(double(n)) * (1.0 - double(it) / repulsion);
    for (int i = 0; i < n; ++i)
    {
      Vec3 f = { 0, 0, 0 };
      for (int j = 0; j < n; ++j)
        if (j != i)
        {
          const Vec3 v = Sub(P[i], P[j]);
          const double d2 = Dot3(v, v), w = 1.0 / (d2 * d2 * d2);
          for (int k = 0; k < 3; ++k)
            f[k] += w * v[k];
        }
      const double radial = Dot3(f, P[i]);
      for (int k = 0; k < 3; ++k)
        f[k] -= radial * P[i][k];
      const double fl = std::sqrt(Dot3(f, f));
      Q[i] = P[i];
      if (fl > 0)
        Q[i] = Unit3({ P[i][0] + step * f[0] / fl, P[i][1] + step * f[1] / fl,
          P[i][2] + step * f[2] / fl });
    }
    P.swap(Q);
  }
  std::vector<std::uint32_t> tris;
  if (!Hull(P, tris))
    return false;
  best = P;
  bestTris = tris;
  double bestCos = CoveringCos(P, tris);
  std::vector<std::vector<Vec3>> cell(n);
  for (int it = 0; it < minimax; ++it)
  {
    for (auto& c : cell)
      c.clear();
    for (std::size_t t = 0; t < tris.size(); t += 3)
    {
      const Vec3 &x = P[tris[t]], &y = P[tris[t + 1]], &z = P[tris[t + 2]];
      const Vec3 cc = Unit3(Cross3(Sub(y, x), Sub(z, x)));
      for (int e = 0; e < 3; ++e)
        cell[tris[t + e]].push_back(cc);
    }
    for (int i = 0; i < n; ++i)
    {
      // Exact smallest cap holding the corners: over pairs (their midpoint
      // direction) and triples (their circumcentre), the candidate of largest
      // min cos that holds every corner.
      const auto& C = cell[i];
      const std::size_t k = C.size();
      Vec3 c = P[i];
      double bestCs = -2;
      auto tryCentre = [&](const Vec3& u, double cs) {
        if (!(cs > bestCs))
          return;
        for (std::size_t q = 0; q < k; ++q)
          if (Dot3(u, C[q]) < cs - 1e-15)
            return;
        bestCs = cs;
        c = u;
      };
      for (std::size_t x = 0; x < k; ++x)
        for (std::size_t y = x + 1; y < k; ++y)
        {
          const Vec3 u = Unit3({ C[x][0] + C[y][0], C[x][1] + C[y][1], C[x][2] + C[y][2] });
          tryCentre(u, Dot3(u, C[x]));
          for (std::size_t z = y + 1; z < k; ++z)
          {
            const Vec3 x3 = Cross3(Sub(C[y], C[x]), Sub(C[z], C[x]));
            if (!(Dot3(x3, x3) > 1e-24))
              continue; // on one great circle: no circumcentre
            Vec3 w = Unit3(x3);
            if (Dot3(w, P[i]) < 0)
              w = { -w[0], -w[1], -w[2] };
            tryCentre(w, Dot3(w, C[x]));
          }
        }
      Q[i] = Unit3({ P[i][0] + step * (c[0] - P[i][0]), P[i][1] + step * (c[1] - P[i][1]),
        P[i][2] + step * (c[2] - P[i][2]) });
    }
    std::vector<std::uint32_t> next;
    if (!Hull(Q, next, false)) // checked once at the end
      break;
    P.swap(Q);
    tris.swap(next);
    const double cs = CoveringCos(P, tris);
    if (cs > bestCos)
    {
      bestCos = cs;
      best = P;
      bestTris = tris;
    }
  }
  return Hull(best, bestTris);
}

std::unique_ptr<UnitSphere> HullSphere(int n)
{
  std::vector<Vec3> P;
  std::vector<std::uint32_t> tris;
  if (!SpreadPoints(n, P, tris))
    return nullptr;
  auto s = std::make_unique<UnitSphere>();
  s->Level = -1;
  s->HullPoints = n;
  for (const Vec3& p : P)
    s->Points.insert(s->Points.end(), p.begin(), p.end());
  s->Triangles = tris;
  ComputeError(*s);
  return s;
}

// Built once, read without the lock afterwards.
std::mutex CacheMutex;
std::array<std::unique_ptr<UnitSphere>, MaxSphereLevel + 1> Cache;
std::array<std::atomic<const UnitSphere*>, MaxSphereLevel + 1> Ready{};
std::array<std::unique_ptr<UnitSphere>, MaxGeodesicFrequency + 1> GeoCache;
std::array<std::atomic<const UnitSphere*>, MaxGeodesicFrequency + 1> GeoReady{};

std::array<std::unique_ptr<UnitSphere>, MaxHullPoints + 1> HullCache;
std::array<std::atomic<const UnitSphere*>, MaxHullPoints + 1> HullReady{};
std::atomic<bool> HullBuilt{ false };

// The fewest-triangle front: its meshes up to geodesic frequency 3, then
// frequencies FrontTailFrequency.. at FrontTail + (f - FrontTailFrequency).
constexpr int FrontTailFrequency = 4;
std::vector<const UnitSphere*> FrontHead;
std::atomic<bool> FrontReady{ false };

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
  if (const UnitSphere* s = Ready[level].load(std::memory_order_acquire))
    return *s;
  std::lock_guard<std::mutex> lock(CacheMutex);
  if (!Cache[0])
    Cache[0] = Icosahedron();
  Ready[0].store(Cache[0].get(), std::memory_order_release);
  for (int l = 1; l <= level; ++l)
    if (!Cache[l])
    {
      Cache[l] = Subdivide(*Cache[l - 1]);
      Ready[l].store(Cache[l].get(), std::memory_order_release);
    }
  return *Cache[level];
}

const UnitSphere& GetGeodesicSphere(int frequency)
{
  frequency = std::max(1, std::min(MaxGeodesicFrequency, frequency));
  if (const UnitSphere* s = GeoReady[frequency].load(std::memory_order_acquire))
    return *s;
  const UnitSphere& ico = GetUnitIcosphere(0);
  std::lock_guard<std::mutex> lock(CacheMutex);
  if (!GeoCache[frequency])
  {
    GeoCache[frequency] = Geodesic(ico, frequency);
    GeoReady[frequency].store(GeoCache[frequency].get(), std::memory_order_release);
  }
  return *GeoCache[frequency];
}

bool SphereConvexHull(const double* points, int n, std::vector<std::uint32_t>& triangles)
{
  std::vector<Vec3> P(std::size_t(std::max(0, n)));
  for (int i = 0; i < n; ++i)
    P[i] = { points[3 * i], points[3 * i + 1], points[3 * i + 2] };
  return Hull(P, triangles);
}

namespace
{
// All hulls, built together (the front needs every one of their errors).
void BuildHulls()
{
  if (HullBuilt.load(std::memory_order_acquire))
    return;
  std::lock_guard<std::mutex> lock(CacheMutex);
  if (HullBuilt.load(std::memory_order_relaxed))
    return;
  for (int n = MinHullPoints; n <= MaxHullPoints; ++n)
  {
    HullCache[n] = HullSphere(n);
    HullReady[n].store(HullCache[n].get(), std::memory_order_release);
  }
  HullBuilt.store(true, std::memory_order_release);
}

const std::vector<const UnitSphere*>& Front()
{
  if (FrontReady.load(std::memory_order_acquire))
    return FrontHead;
  BuildHulls();
  std::vector<const UnitSphere*> all;
  for (int f = 1; f < FrontTailFrequency; ++f)
    all.push_back(&GetGeodesicSphere(f));
  for (int n = MinHullPoints; n <= MaxHullPoints; ++n)
    if (const UnitSphere* h = HullReady[n].load(std::memory_order_acquire))
      all.push_back(h);
  // By triangles, geodesic first at equal counts (stable: they come first).
  std::stable_sort(all.begin(), all.end(), [](const UnitSphere* x, const UnitSphere* y) {
    return x->NumberOfTriangles() < y->NumberOfTriangles();
  });
  std::vector<const UnitSphere*> front;
  for (const UnitSphere* m : all)
    if (front.empty() || m->MaxError < front.back()->MaxError)
    {
      if (!front.empty() && front.back()->NumberOfTriangles() == m->NumberOfTriangles())
        front.back() = m; // same triangles, less error
      else
        front.push_back(m);
    }
  std::lock_guard<std::mutex> lock(CacheMutex);
  if (!FrontReady.load(std::memory_order_relaxed))
  {
    FrontHead = front;
    FrontReady.store(true, std::memory_order_release);
  }
  return FrontHead;
}
}

const UnitSphere* GetHullSphere(int points)
{
  points = std::max(MinHullPoints, std::min(MaxHullPoints, points));
  BuildHulls();
  return HullReady[points].load(std::memory_order_acquire);
}

const UnitSphere& GetSphereMesh(SphereFamily family, int index)
{
  if (family == SphereFamily::Fewest)
  {
    const auto& head = Front();
    if (index < 0)
      index = 0;
    if (std::size_t(index) < head.size())
      return *head[index];
    return GetGeodesicSphere(FrontTailFrequency + (index - int(head.size())));
  }
  return family == SphereFamily::Geodesic ? GetGeodesicSphere(index) : GetUnitIcosphere(index);
}

std::size_t MeshPoints(SphereFamily family, int index)
{
  if (family == SphereFamily::Fewest)
  {
    const auto& head = Front();
    if (index >= 0 && std::size_t(index) < head.size())
      return head[index]->NumberOfPoints();
    const std::size_t f = std::size_t(std::max(
      1, std::min(MaxGeodesicFrequency, FrontTailFrequency + (index - int(head.size())))));
    return 10 * f * f + 2;
  }
  if (family == SphereFamily::Geodesic)
  {
    const std::size_t f = std::size_t(std::max(1, std::min(MaxGeodesicFrequency, index)));
    return 10 * f * f + 2;
  }
  return IcospherePoints(std::max(0, std::min(MaxSphereLevel, index)));
}

std::size_t MeshTriangles(SphereFamily family, int index)
{
  return 2 * MeshPoints(family, index) - 4; // closed genus-0 triangle meshes
}

int MinMeshIndex(SphereFamily family)
{
  return family == SphereFamily::Geodesic ? 1 : 0;
}

int MaxMeshIndex(SphereFamily family, int maxLevel)
{
  maxLevel = std::max(0, std::min(MaxSphereLevel, maxLevel));
  if (family == SphereFamily::Fewest)
  {
    const auto& head = Front();
    const int top = 1 << maxLevel;
    if (top >= FrontTailFrequency)
      return int(head.size()) + (top - FrontTailFrequency);
    const std::size_t cap = IcosphereTriangles(maxLevel);
    int last = 0;
    for (std::size_t i = 0; i < head.size(); ++i)
      if (head[i]->NumberOfTriangles() <= cap)
        last = int(i);
    return last;
  }
  return family == SphereFamily::Geodesic ? (1 << maxLevel) : maxLevel;
}

double SphereError(SphereFamily family, int index, SpherePlacement placement)
{
  const double e = GetSphereMesh(family, index).MaxError;
  return placement == SpherePlacement::Balanced ? e / (2.0 - e) : e;
}

double SphereVertexScale(SphereFamily family, int index, SpherePlacement placement)
{
  return placement == SpherePlacement::Balanced
    ? 2.0 / (2.0 - GetSphereMesh(family, index).MaxError)
    : 1.0;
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

namespace
{
// Smallest index in [lo, hi] with ok(index), assuming ok is monotone (the
// errors fall with the index: tested for both families); hi + 1 if none.
template <typename F>
int FirstMeeting(int lo, int hi, F&& ok)
{
  if (!ok(hi))
    return hi + 1;
  while (lo < hi)
  {
    const int mid = lo + (hi - lo) / 2;
    if (ok(mid))
      hi = mid;
    else
      lo = mid + 1;
  }
  return lo;
}
}

int LevelForWorldTolerance(double radius, double tolerance, int maxLevel, bool* met,
  SpherePlacement placement, SphereFamily family)
{
  const int lo = MinMeshIndex(family), hi = MaxMeshIndex(family, maxLevel);
  if (met)
    *met = true;
  if (!(radius > 0))
    return lo;
  if (!(tolerance > 0) || !std::isfinite(tolerance))
  {
    if (met)
      *met = false;
    return hi;
  }
  const int l = FirstMeeting(
    lo, hi, [&](int i) { return radius * SphereError(family, i, placement) <= tolerance; });
  if (l <= hi)
    return l;
  if (met)
    *met = false;
  return hi;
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
  SpherePlacement placement, SphereFamily family)
{
  const double k = PixelsPerWorldUnitBound(
    camera, center, radius * SphereVertexScale(family, level, placement));
  return k == 0 ? 0.0 : radius * SphereError(family, level, placement) * k;
}

int LevelForPixelTolerance(const SphereCamera& camera, const double center[3], double radius,
  double pixelTolerance, int maxLevel, bool* met, SpherePlacement placement, SphereFamily family)
{
  const int lo = MinMeshIndex(family), hi = MaxMeshIndex(family, maxLevel);
  if (met)
    *met = true;
  if (!(radius > 0))
    return lo;
  if (PixelsPerWorldUnitBound(camera, center, radius * SphereVertexScale(family, lo, placement)) == 0)
    return lo; // wholly behind the eye
  if (pixelTolerance > 0)
  {
    // Finer meshes: smaller error and (balanced) a smaller ball, so the bound falls.
    const int l = FirstMeeting(lo, hi, [&](int i) {
      return PixelErrorBound(camera, center, radius, i, placement, family) <= pixelTolerance;
    });
    if (l <= hi)
      return l;
  }
  if (met)
    *met = false;
  return hi;
}

} // namespace sortlast
