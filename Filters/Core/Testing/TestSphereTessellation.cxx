// The icosphere and its error bound, against independent references:
// - counts 20*4^L / 10*4^L+2, points on the sphere, closed and outward
//   (every directed edge once, its reverse once; Euler characteristic 2);
// - the closed-form triangle gap against dense barycentric sampling of
//   random inscribed triangles (acute and obtuse) and of every triangle of
//   levels 0..5 (the measured max distance to the sphere);
// - tolerance -> level: the level meets the bound and the level below does not;
// - screen tolerance: projecting sampled mesh points and their true sphere
//   points through an independent pinhole / parallel camera, the measured
//   pixel error never exceeds the tolerance;
// - the same for the geodesic frequencies (finer steps), whose errors also fall
//   monotonically with the frequency;
// - the hulls of spread points: closed, outward, 2-manifold, convex, measured
//   max distance (inscribed and balanced) <= the cached error; the hull
//   construction against brute force on random points, bad input refused;
// - the fewest-triangle front: error strictly falling with the index, and the
//   chosen mesh the fewest-triangle one among all meshes meeting a world
//   tolerance (brute force), the screen bound measured per atom.
#include "slCheck.h"
#include "slSphereTessellation.h"

#include <algorithm>
#include <array>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <utility>
#include <vector>

namespace
{
using sortlast::UnitSphere;

double Norm(const double p[3])
{
  return std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
}

// Max of 1 - |p| over a barycentric grid of n steps per edge (corners included).
double SampledGap(const double* a, const double* b, const double* c, int n)
{
  double worst = 0;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n - i; ++j)
    {
      const double u = double(i) / n, v = double(j) / n, w = 1 - u - v;
      const double p[3] = { u * a[0] + v * b[0] + w * c[0], u * a[1] + v * b[1] + w * c[1],
        u * a[2] + v * b[2] + w * c[2] };
      worst = std::max(worst, 1 - Norm(p));
    }
  return worst;
}

double Dist2(const double* a, const double* b)
{
  return (a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]);
}

// Max of | sc |p| - 1 | over every triangle of `s` (its points scaled by sc),
// sampled on a barycentric grid of n steps per edge (corners included); the
// longest squared edge goes to *lmax2 (it bounds the sampling's miss).
double SampledTwoSidedError(const UnitSphere& s, double sc, int n, double* lmax2)
{
  double measured = 0, lmax = 0;
  for (std::size_t t = 0; t < s.NumberOfTriangles(); ++t)
  {
    const double* a = &s.Points[3 * s.Triangles[3 * t]];
    const double* b = &s.Points[3 * s.Triangles[3 * t + 1]];
    const double* c = &s.Points[3 * s.Triangles[3 * t + 2]];
    lmax = std::max({ lmax, Dist2(a, b), Dist2(b, c), Dist2(a, c) });
    for (int i = 0; i <= n; ++i)
      for (int j = 0; j <= n - i; ++j)
      {
        const double u = double(i) / n, v = double(j) / n, w = 1 - u - v;
        const double p[3] = { sc * (u * a[0] + v * b[0] + w * c[0]),
          sc * (u * a[1] + v * b[1] + w * c[1]), sc * (u * a[2] + v * b[2] + w * c[2]) };
        measured = std::max(measured, std::fabs(Norm(p) - 1));
      }
  }
  *lmax2 = lmax;
  return measured;
}

void RandomUnit(std::mt19937& g, double p[3])
{
  std::normal_distribution<double> n(0, 1);
  do
  {
    p[0] = n(g);
    p[1] = n(g);
    p[2] = n(g);
  } while (Norm(p) < 1e-3);
  const double l = Norm(p);
  for (int k = 0; k < 3; ++k)
    p[k] /= l;
}

// Independent camera: eye, orthonormal right/up/back from the view direction.
struct Projector
{
  sortlast::SphereCamera C;
  double R[3], U[3], W[3];
  explicit Projector(const sortlast::SphereCamera& c)
    : C(c)
  {
    for (int k = 0; k < 3; ++k)
      W[k] = c.FocalPoint[k] - c.Position[k];
    double l = Norm(W);
    for (double& x : W)
      x /= l;
    double up[3] = { 0, 1, 0 };
    if (std::fabs(W[1]) > 0.9)
    {
      up[1] = 0;
      up[2] = 1;
    }
    R[0] = W[1] * up[2] - W[2] * up[1];
    R[1] = W[2] * up[0] - W[0] * up[2];
    R[2] = W[0] * up[1] - W[1] * up[0];
    l = Norm(R);
    for (double& x : R)
      x /= l;
    U[0] = R[1] * W[2] - R[2] * W[1];
    U[1] = R[2] * W[0] - R[0] * W[2];
    U[2] = R[0] * W[1] - R[1] * W[0];
  }
  void Project(const double q[3], double s[2]) const
  {
    const double v[3] = { q[0] - C.Position[0], q[1] - C.Position[1], q[2] - C.Position[2] };
    const double x = v[0] * R[0] + v[1] * R[1] + v[2] * R[2];
    const double y = v[0] * U[0] + v[1] * U[1] + v[2] * U[2];
    const double z = v[0] * W[0] + v[1] * W[1] + v[2] * W[2];
    if (C.Parallel)
    {
      const double k = C.ViewportHeight / (2 * C.ParallelScale);
      s[0] = k * x;
      s[1] = k * y;
      return;
    }
    const double f = C.ViewportHeight / (2 * std::tan(C.ViewAngle * M_PI / 360));
    s[0] = f * x / z;
    s[1] = f * y / z;
  }
};

// Closed and outward: every directed edge once and its reverse once, no
// degenerate or inward triangle, Euler characteristic 2.
void CheckClosedOutward(const UnitSphere& s)
{
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;
  int inward = 0, degenerate = 0;
  for (std::size_t t = 0; t < s.NumberOfTriangles(); ++t)
  {
    const std::uint32_t* v = &s.Triangles[3 * t];
    SL_CHECK(v[0] < s.NumberOfPoints() && v[1] < s.NumberOfPoints() && v[2] < s.NumberOfPoints());
    degenerate += (v[0] == v[1] || v[1] == v[2] || v[0] == v[2]);
    for (int e = 0; e < 3; ++e)
      directed[{ v[e], v[(e + 1) % 3] }]++;
    const double* a = &s.Points[3 * v[0]];
    const double* b = &s.Points[3 * v[1]];
    const double* c = &s.Points[3 * v[2]];
    const double ab[3] = { b[0] - a[0], b[1] - a[1], b[2] - a[2] };
    const double ac[3] = { c[0] - a[0], c[1] - a[1], c[2] - a[2] };
    const double n[3] = { ab[1] * ac[2] - ab[2] * ac[1], ab[2] * ac[0] - ab[0] * ac[2],
      ab[0] * ac[1] - ab[1] * ac[0] };
    inward += (n[0] * (a[0] + b[0] + c[0]) + n[1] * (a[1] + b[1] + c[1]) + n[2] * (a[2] + b[2] + c[2])) <= 0;
  }
  bool manifold = true;
  for (const auto& kv : directed)
  {
    const auto rev = directed.find({ kv.first.second, kv.first.first });
    manifold = manifold && kv.second == 1 && rev != directed.end() && rev->second == 1;
  }
  SL_CHECK(manifold);
  SL_CHECK(inward == 0);
  SL_CHECK(degenerate == 0);
  const long long edges = (long long)directed.size() / 2;
  SL_CHECK((long long)s.NumberOfPoints() - edges + (long long)s.NumberOfTriangles() == 2);
}

// Max screen distance between sampled mesh points of the sphere (center, r) at
// `level` and the true sphere points in the same directions.
double MeasuredPixelError(const Projector& pr, const double c[3], double r, int level, int n,
  double vertexScale, sortlast::SphereFamily family = sortlast::SphereFamily::Icosphere)
{
  const UnitSphere& s = sortlast::GetSphereMesh(family, level);
  double worst = 0;
  for (std::size_t t = 0; t < s.NumberOfTriangles(); ++t)
  {
    const double* a = &s.Points[3 * s.Triangles[3 * t]];
    const double* b = &s.Points[3 * s.Triangles[3 * t + 1]];
    const double* d = &s.Points[3 * s.Triangles[3 * t + 2]];
    for (int i = 0; i <= n; ++i)
      for (int j = 0; j <= n - i; ++j)
      {
        const double u = double(i) / n, v = double(j) / n, w = 1 - u - v;
        double p[3], q[3];
        for (int k = 0; k < 3; ++k)
          p[k] = u * a[k] + v * b[k] + w * d[k];
        const double l = Norm(p);
        for (int k = 0; k < 3; ++k)
        {
          q[k] = c[k] + r * p[k] / l;
          p[k] = c[k] + r * vertexScale * p[k];
        }
        double sp[2], sq[2];
        pr.Project(p, sp);
        pr.Project(q, sq);
        worst = std::max(worst, std::hypot(sp[0] - sq[0], sp[1] - sq[1]));
      }
  }
  return worst;
}

// A random screen-tolerance case: a camera anywhere (parallel every fourth
// trial) and an atom in front of it, also off axis and near the eye, with a
// random radius and pixel tolerance; placement alternates per trial.
struct ScreenCase
{
  sortlast::SphereCamera Cam;
  double C[3];
  double R, Tol;
  sortlast::SpherePlacement Placement;
};

ScreenCase RandomScreenCase(std::mt19937& g, int trial)
{
  std::uniform_real_distribution<double> u(-1, 1), lr(-1, 0.5), lp(-1, 0.3);
  ScreenCase sc;
  sortlast::SphereCamera& cam = sc.Cam;
  for (int k = 0; k < 3; ++k)
  {
    cam.Position[k] = 30 * u(g);
    cam.FocalPoint[k] = 30 * u(g);
  }
  cam.ViewAngle = 20 + 40 * (u(g) + 1);
  cam.ViewportHeight = 300 + 500 * (u(g) + 1);
  cam.Parallel = trial % 4 == 3;
  cam.ParallelScale = 5 + 20 * (u(g) + 1);
  const Projector pr(cam);
  const double depth = 3 + 60 * (u(g) + 1);
  for (int k = 0; k < 3; ++k)
    sc.C[k] = cam.Position[k] + depth * pr.W[k] + 0.4 * depth * (u(g) * pr.R[k] + u(g) * pr.U[k]);
  sc.R = std::pow(10.0, lr(g));
  sc.Tol = std::pow(10.0, lp(g));
  sc.Placement = trial % 2 ? sortlast::SpherePlacement::Balanced : sortlast::SpherePlacement::Inscribed;
  return sc;
}
}

int main()
{
  {
    // First use builds every hull (the fewest-triangle front needs them all).
    const std::clock_t t0 = std::clock();
    sortlast::GetHullSphere(sortlast::MinHullPoints);
    const double ms = 1000.0 * double(std::clock() - t0) / CLOCKS_PER_SEC;
    std::printf("hulls %d..%d built in %.1f ms CPU (once per process)\n", sortlast::MinHullPoints,
      sortlast::MaxHullPoints, ms);
  }
  // Counts, points on the sphere, closed and outward, for levels 0..7.
  for (int l = 0; l <= 7; ++l)
  {
    const UnitSphere& s = sortlast::GetUnitIcosphere(l);
    SL_CHECK(s.Level == l);
    SL_CHECK(s.NumberOfTriangles() == sortlast::IcosphereTriangles(l));
    SL_CHECK(s.NumberOfTriangles() == (std::size_t(20) << (2 * l)));
    SL_CHECK(s.NumberOfPoints() == sortlast::IcospherePoints(l));
    SL_CHECK(s.Normals.size() == s.Points.size());
    double worstLen = 0, worstNormal = 0;
    for (std::size_t i = 0; i < s.NumberOfPoints(); ++i)
    {
      worstLen = std::max(worstLen, std::fabs(Norm(&s.Points[3 * i]) - 1));
      for (int k = 0; k < 3; ++k)
        worstNormal = std::max(worstNormal, std::fabs(s.Normals[3 * i + k] - s.Points[3 * i + k]));
    }
    SL_CHECK(worstLen < 1e-15);
    SL_CHECK(worstNormal < 1e-7);
    if (l <= 5) // the edge map is slow for the biggest levels
      CheckClosedOutward(s);
  }

  // Closed form vs dense sampling on random inscribed triangles. Sampling can
  // only find a smaller gap, by at most the quadratic term near the minimum:
  // |p| ~ h + rho^2/(2h) with rho <= (longest edge)/n.
  {
    std::mt19937 g(11);
    int obtuse = 0;
    for (int trial = 0; trial < 3000; ++trial)
    {
      double a[3], b[3], c[3];
      RandomUnit(g, a);
      // Small and large, acute and obtuse triangles near a.
      const double spread = std::pow(10.0, -2.5 * (trial % 5) / 4.0);
      for (double* p : { b, c })
      {
        RandomUnit(g, p);
        for (int k = 0; k < 3; ++k)
          p[k] = a[k] + spread * p[k];
        const double l = Norm(p);
        for (int k = 0; k < 3; ++k)
          p[k] /= l;
      }
      const double la = Dist2(b, c), lb = Dist2(a, c), lc = Dist2(a, b);
      const double lmax = std::max({ la, lb, lc });
      if (lmax < 1e-12)
        continue;
      obtuse += lmax > la + lb + lc - lmax;
      const double formula = sortlast::TriangleSphereGap(a, b, c);
      const int n = 200;
      const double sampled = SampledGap(a, b, c, n);
      const double slack = 0.5 * lmax / (double(n) * n) + 1e-13;
      SL_CHECK(sampled <= formula + 1e-13);
      SL_CHECK(formula - sampled <= slack);
      if (!(sampled <= formula + 1e-13 && formula - sampled <= slack))
        std::printf("trial %d: formula %.17g sampled %.17g\n", trial, formula, sampled);
    }
    SL_CHECK(obtuse > 100); // both branches of the formula were exercised
  }

  // Per level: the cached error equals the measured max over every triangle.
  std::printf("level  triangles  error (R=1)  measured  error*triangles\n");
  for (int l = 0; l <= 5; ++l)
  {
    const UnitSphere& s = sortlast::GetUnitIcosphere(l);
    const int n = l <= 2 ? 64 : (l <= 4 ? 16 : 8);
    double measured = 0, lmax = 0;
    for (std::size_t t = 0; t < s.NumberOfTriangles(); ++t)
    {
      const double* a = &s.Points[3 * s.Triangles[3 * t]];
      const double* b = &s.Points[3 * s.Triangles[3 * t + 1]];
      const double* c = &s.Points[3 * s.Triangles[3 * t + 2]];
      measured = std::max(measured, SampledGap(a, b, c, n));
      lmax = std::max({ lmax, Dist2(a, b), Dist2(b, c), Dist2(a, c) });
    }
    std::printf("%5d  %9zu  %.6g  %.6g  %.4g\n", l, s.NumberOfTriangles(), s.MaxError, measured,
      s.MaxError * s.NumberOfTriangles());
    SL_CHECK(measured <= s.MaxError + 1e-13);
    SL_CHECK(s.MaxError - measured <= 0.5 * lmax / (double(n) * n) + 1e-13);
    SL_CHECK(sortlast::IcosphereError(l) == s.MaxError);
    if (l > 0)
      SL_CHECK(s.MaxError < 0.35 * sortlast::IcosphereError(l - 1));
  }
  // Level 0 is the icosahedron: 1 - inradius/circumradius, analytically.
  {
    const double g = (1 + std::sqrt(5.0)) / 2;
    const double ratio = g * g / std::sqrt(3.0) / std::sqrt(1 + g * g); // r_in / r_circ
    SL_CHECK_NEAR(sortlast::IcosphereError(0), 1 - ratio, 1e-14);
  }
  // Published icosphere errors (reference notes): 0.0658, 0.0178, 0.00453, 0.00114, 0.00028.
  SL_CHECK_NEAR(sortlast::IcosphereError(1), 0.0658, 0.0005);
  SL_CHECK_NEAR(sortlast::IcosphereError(2), 0.0178, 0.0002);
  SL_CHECK_NEAR(sortlast::IcosphereError(3), 0.00453, 0.00005);

  // Balanced placement: points at s = 2/(2-e); the measured two-sided max
  // distance | |p| - 1 | (sampled points, corners included) is e/(2-e).
  for (int l = 0; l <= 4; ++l)
  {
    const UnitSphere& s = sortlast::GetUnitIcosphere(l);
    const double sc = sortlast::SphereVertexScale(l, sortlast::SpherePlacement::Balanced);
    const int n = l <= 2 ? 48 : 12;
    double lmax = 0;
    const double measured = SampledTwoSidedError(s, sc, n, &lmax);
    const double e = sortlast::SphereError(l, sortlast::SpherePlacement::Balanced);
    SL_CHECK(measured <= e + 1e-13);
    SL_CHECK(e - measured <= sc * 0.5 * lmax / (double(n) * n) + 1e-13);
    SL_CHECK(e < 0.56 * sortlast::SphereError(l, sortlast::SpherePlacement::Inscribed));
    SL_CHECK(sortlast::SphereError(l, sortlast::SpherePlacement::Inscribed) == s.MaxError);
    std::printf("balanced level %d: error %.6g (inscribed %.6g), measured %.6g\n", l, e, s.MaxError, measured);
  }

  // World tolerance: the chosen level meets it, the one below does not.
  {
    std::mt19937 g(5);
    std::uniform_real_distribution<double> lr(-3, 1), lt(-5, 0);
    int notMet = 0;
    for (int trial = 0; trial < 2000; ++trial)
    {
      const double r = std::pow(10.0, lr(g)), tol = std::pow(10.0, lt(g));
      const auto pl = trial % 2 ? sortlast::SpherePlacement::Balanced : sortlast::SpherePlacement::Inscribed;
      bool met = false;
      const int l = sortlast::LevelForWorldTolerance(r, tol, 6, &met, pl);
      SL_CHECK(l >= 0 && l <= 6);
      if (met)
      {
        SL_CHECK(r * sortlast::SphereError(l, pl) <= tol);
        if (l > 0)
          SL_CHECK(r * sortlast::SphereError(l - 1, pl) > tol);
      }
      else
      {
        ++notMet;
        SL_CHECK(l == 6 && r * sortlast::SphereError(6, pl) > tol);
      }
    }
    SL_CHECK(notMet > 0);
    bool met = true;
    SL_CHECK(sortlast::LevelForWorldTolerance(1.0, 0.0, 4, &met) == 4 && !met);
    SL_CHECK(sortlast::LevelForWorldTolerance(1.0, std::nan(""), 4, &met) == 4 && !met);
    SL_CHECK(sortlast::LevelForWorldTolerance(1.0, 1.0, 4, &met) == 0 && met);
    SL_CHECK(sortlast::LevelForWorldTolerance(1.0, 1.0, 99) == 0);
  }

  // Projected radius: the brief's formulas.
  {
    sortlast::SphereCamera cam;
    cam.Position[2] = 50;
    cam.ViewAngle = 30;
    cam.ViewportHeight = 1000;
    const double c[3] = { 0, 0, 0 };
    SL_CHECK_NEAR(sortlast::ProjectedRadiusPixels(cam, c, 2.0),
      2.0 * 1000 / (2 * 50 * std::tan(15 * M_PI / 180)), 1e-9);
    // On the axis, far away, the bound is the estimate's f/d within 1%.
    const double f = 1000 / (2 * std::tan(15 * M_PI / 180));
    const double far[3] = { 0, 0, -950 };
    const double bound = sortlast::PixelsPerWorldUnitBound(cam, far, 1.0);
    SL_CHECK(bound >= f / 1000 && bound < 1.01 * f / 1000);
    cam.Parallel = true;
    cam.ParallelScale = 20;
    SL_CHECK_NEAR(sortlast::ProjectedRadiusPixels(cam, c, 2.0), 2.0 * 1000 / 40, 1e-12);
    // Behind the eye: not seen, level 0; touching the eye plane: unbounded.
    cam.Parallel = false;
    const double behind[3] = { 0, 0, 100 };
    const double touching[3] = { 0, 0, 49.5 };
    bool met = false;
    SL_CHECK(sortlast::LevelForPixelTolerance(cam, behind, 1.0, 0.5, 6, &met) == 0 && met);
    SL_CHECK(sortlast::LevelForPixelTolerance(cam, touching, 1.0, 0.5, 6, &met) == 6 && !met);
  }

  // Screen tolerance: measured pixel error of the chosen level <= tolerance,
  // for random atoms anywhere in front of random cameras (also off axis and
  // near the eye), perspective and parallel.
  {
    std::mt19937 g(9);
    int checked = 0, levelsSeen[7] = {};
    double tightest = 0;
    for (int trial = 0; trial < 400; ++trial)
    {
      const ScreenCase sc = RandomScreenCase(g, trial);
      const sortlast::SphereCamera& cam = sc.Cam;
      const Projector pr(cam);
      const double* c = sc.C;
      const double r = sc.R, tol = sc.Tol;
      const auto placement = sc.Placement;
      bool met = false;
      const int l = sortlast::LevelForPixelTolerance(cam, c, r, tol, 6, &met, placement);
      if (!met)
        continue;
      levelsSeen[l]++;
      const double measured = MeasuredPixelError(
        pr, c, r, l, l <= 3 ? 6 : 2, sortlast::SphereVertexScale(l, placement));
      SL_CHECK(measured <= tol * (1 + 1e-9));
      tightest = std::max(tightest, measured / tol);
      ++checked;
    }
    std::printf("screen tolerance: %d atoms checked, worst measured/tolerance %.3f\n", checked, tightest);
    SL_CHECK(checked > 300);
    SL_CHECK(tightest > 0.2); // the bound is not uselessly loose
    int distinct = 0;
    for (int c : levelsSeen)
      distinct += c > 0;
    SL_CHECK(distinct >= 4);
  }
  // Geodesic frequencies: counts, on the sphere, closed and outward; the
  // cached error against the measured max (dense sampling of every triangle);
  // errors fall with the frequency (the tolerance search relies on it); error
  // x triangles between the equilateral limit 8 pi / (3 sqrt 3) ~ 4.84 and the
  // icosphere's, and below the icosphere at the same triangles (n = 2^L).
  {
    const double equilateral = 8 * M_PI / (3 * std::sqrt(3.0));
    std::printf("frequency  triangles  error  measured  error*triangles\n");
    double previous = 1;
    for (int n = 1; n <= 64; ++n)
    {
      const UnitSphere& s = sortlast::GetGeodesicSphere(n);
      SL_CHECK(s.Frequency == n);
      SL_CHECK(s.NumberOfTriangles() == std::size_t(20) * n * n);
      SL_CHECK(s.NumberOfPoints() == std::size_t(10) * n * n + 2);
      SL_CHECK(s.MaxError < previous);
      previous = s.MaxError;
      const double et = s.MaxError * s.NumberOfTriangles();
      if (n >= 2)
        SL_CHECK(et > equilateral && et < 5.3);
      if ((n & (n - 1)) == 0 && n >= 4)
        SL_CHECK(s.MaxError < 0.92 * sortlast::IcosphereError(int(std::log2(n))));
      if (n > 12 && n != 16 && n != 32 && n != 64)
        continue;
      double worstLen = 0;
      for (std::size_t i = 0; i < s.NumberOfPoints(); ++i)
        worstLen = std::max(worstLen, std::fabs(Norm(&s.Points[3 * i]) - 1));
      SL_CHECK(worstLen < 1e-15);
      if (n <= 32)
        CheckClosedOutward(s);
      const int m = n <= 4 ? 48 : (n <= 16 ? 12 : 4);
      double measured = 0, lmax = 0;
      for (std::size_t t = 0; t < s.NumberOfTriangles(); ++t)
      {
        const double* a = &s.Points[3 * s.Triangles[3 * t]];
        const double* b = &s.Points[3 * s.Triangles[3 * t + 1]];
        const double* c = &s.Points[3 * s.Triangles[3 * t + 2]];
        measured = std::max(measured, SampledGap(a, b, c, m));
        lmax = std::max({ lmax, Dist2(a, b), Dist2(b, c), Dist2(a, c) });
      }
      std::printf("%9d  %9zu  %.6g  %.6g  %.4f\n", n, s.NumberOfTriangles(), s.MaxError, measured, et);
      SL_CHECK(measured <= s.MaxError + 1e-13);
      SL_CHECK(s.MaxError - measured <= 0.5 * lmax / (double(m) * m) + 1e-13);
    }
    // Frequency 1 is the icosahedron.
    SL_CHECK_NEAR(sortlast::GetGeodesicSphere(1).MaxError, sortlast::IcosphereError(0), 1e-15);
    SL_CHECK(sortlast::MinMeshIndex(sortlast::SphereFamily::Geodesic) == 1);
    SL_CHECK(sortlast::MaxMeshIndex(sortlast::SphereFamily::Geodesic, 6) == 64);
    SL_CHECK(sortlast::MaxMeshIndex(sortlast::SphereFamily::Icosphere, 6) == 6);
  }

  // Geodesic, balanced: the measured two-sided distance is e/(2-e).
  for (int n : { 3, 5, 7 })
  {
    const auto geo = sortlast::SphereFamily::Geodesic;
    const auto bal = sortlast::SpherePlacement::Balanced;
    const UnitSphere& s = sortlast::GetGeodesicSphere(n);
    const double sc = sortlast::SphereVertexScale(geo, n, bal);
    const int m = 32;
    double lmax = 0;
    const double measured = SampledTwoSidedError(s, sc, m, &lmax);
    const double e = sortlast::SphereError(geo, n, bal);
    SL_CHECK_NEAR(e, s.MaxError / (2 - s.MaxError), 1e-15);
    SL_CHECK(measured <= e + 1e-13);
    SL_CHECK(e - measured <= sc * 0.5 * lmax / (double(m) * m) + 1e-13);
  }

  // Geodesic world tolerance: the chosen frequency meets it, the one below not.
  {
    const auto geo = sortlast::SphereFamily::Geodesic;
    std::mt19937 g(6);
    std::uniform_real_distribution<double> lr(-2, 1), lt(-4, 0);
    int notMet = 0, coarser = 0;
    for (int trial = 0; trial < 1000; ++trial)
    {
      const double r = std::pow(10.0, lr(g)), tol = std::pow(10.0, lt(g));
      const auto pl = trial % 2 ? sortlast::SpherePlacement::Balanced : sortlast::SpherePlacement::Inscribed;
      bool met = false;
      const int f = sortlast::LevelForWorldTolerance(r, tol, 5, &met, pl, geo);
      SL_CHECK(f >= 1 && f <= 32);
      if (met)
      {
        SL_CHECK(r * sortlast::SphereError(geo, f, pl) <= tol);
        if (f > 1)
          SL_CHECK(r * sortlast::SphereError(geo, f - 1, pl) > tol);
        // Never more triangles than the icosphere level meeting the same tolerance.
        bool lm = false;
        const int l = sortlast::LevelForWorldTolerance(r, tol, 5, &lm, pl);
        if (lm)
        {
          SL_CHECK(f * f <= (1 << (2 * l)));
          coarser += f * f < (1 << (2 * l));
        }
      }
      else
      {
        ++notMet;
        SL_CHECK(f == 32 && r * sortlast::SphereError(geo, 32, pl) > tol);
      }
    }
    SL_CHECK(notMet > 0);
    std::printf("geodesic world tolerance: %d of 1000 atoms get fewer triangles than with icosphere levels\n", coarser);
    SL_CHECK(coarser > 300);
  }

  // Geodesic and fewest-triangle screen tolerance: measured pixel error <= tolerance.
  for (const auto geo : { sortlast::SphereFamily::Geodesic, sortlast::SphereFamily::Fewest })
  {
    const int lo = sortlast::MinMeshIndex(geo);
    std::mt19937 g(19);
    int checked = 0;
    double tightest = 0;
    for (int trial = 0; trial < 200; ++trial)
    {
      const ScreenCase sc = RandomScreenCase(g, trial);
      const sortlast::SphereCamera& cam = sc.Cam;
      const Projector pr(cam);
      const double* c = sc.C;
      const double r = sc.R, tol = sc.Tol;
      const auto placement = sc.Placement;
      bool met = false;
      const int f = sortlast::LevelForPixelTolerance(cam, c, r, tol, 5, &met, placement, geo);
      if (!met)
        continue;
      SL_CHECK(sortlast::PixelErrorBound(cam, c, r, f, placement, geo) <= tol);
      if (f > lo)
        SL_CHECK(sortlast::PixelErrorBound(cam, c, r, f - 1, placement, geo) > tol);
      const double measured = MeasuredPixelError(pr, c, r, f,
        sortlast::MeshTriangles(geo, f) <= 1280 ? 6 : 2, sortlast::SphereVertexScale(geo, f, placement), geo);
      SL_CHECK(measured <= tol * (1 + 1e-9));
      tightest = std::max(tightest, measured / tol);
      ++checked;
    }
    std::printf("%s screen tolerance: %d atoms checked, worst measured/tolerance %.3f\n",
      geo == sortlast::SphereFamily::Fewest ? "fewest-triangle" : "geodesic", checked, tightest);
    SL_CHECK(checked > 150);
    SL_CHECK(tightest > 0.2);
  }

  // Hulls of spread points (the coarse family): built, closed, outward,
  // 2-manifold (CheckClosedOutward), 2N-4 triangles, unit points, convex (no
  // point above any face's plane); the cached error against the measured max
  // distance (dense sampling) and against the convex-polytope form 1 - min
  // face-plane distance; balanced two-sided distance measured <= e/(2-e).
  {
    std::printf("points  triangles  error  measured  balanced  measured  covering deg  error*triangles\n");
    const auto bal = sortlast::SpherePlacement::Balanced;
    for (int n = sortlast::MinHullPoints; n <= sortlast::MaxHullPoints; ++n)
    {
      const UnitSphere* h = sortlast::GetHullSphere(n);
      SL_CHECK(h != nullptr);
      if (!h)
        continue;
      const UnitSphere& s = *h;
      SL_CHECK(s.HullPoints == n && s.Level == -1 && s.Frequency == 0);
      SL_CHECK(s.NumberOfPoints() == std::size_t(n));
      SL_CHECK(s.NumberOfTriangles() == std::size_t(2 * n - 4));
      double worstLen = 0;
      for (std::size_t i = 0; i < s.NumberOfPoints(); ++i)
      {
        worstLen = std::max(worstLen, std::fabs(Norm(&s.Points[3 * i]) - 1));
        SL_CHECK(std::fabs(double(s.Normals[3 * i + 2]) - s.Points[3 * i + 2]) < 1e-7);
      }
      SL_CHECK(worstLen < 1e-15);
      CheckClosedOutward(s);
      double minPlane = 1, maxRc = 0, measured = 0, measuredBal = 0, lmax = 0;
      int above = 0;
      const double sc = sortlast::SphereVertexScale(sortlast::SphereFamily::Fewest, 0, bal) * 0 +
        2.0 / (2.0 - s.MaxError);
      const int m = 24;
      for (std::size_t t = 0; t < s.NumberOfTriangles(); ++t)
      {
        const double* a = &s.Points[3 * s.Triangles[3 * t]];
        const double* b = &s.Points[3 * s.Triangles[3 * t + 1]];
        const double* c = &s.Points[3 * s.Triangles[3 * t + 2]];
        const double ab[3] = { b[0] - a[0], b[1] - a[1], b[2] - a[2] };
        const double ac[3] = { c[0] - a[0], c[1] - a[1], c[2] - a[2] };
        double nrm[3] = { ab[1] * ac[2] - ab[2] * ac[1], ab[2] * ac[0] - ab[0] * ac[2],
          ab[0] * ac[1] - ab[1] * ac[0] };
        const double nl = Norm(nrm);
        for (double& x : nrm)
          x /= nl;
        const double h0 = nrm[0] * a[0] + nrm[1] * a[1] + nrm[2] * a[2];
        minPlane = std::min(minPlane, h0);
        maxRc = std::max(maxRc, std::acos(std::min(1.0, h0)));
        for (std::size_t i = 0; i < s.NumberOfPoints(); ++i)
        {
          const double* p = &s.Points[3 * i];
          above += nrm[0] * p[0] + nrm[1] * p[1] + nrm[2] * p[2] > h0 + 1e-12;
        }
        lmax = std::max({ lmax, Dist2(a, b), Dist2(b, c), Dist2(a, c) });
        measured = std::max(measured, SampledGap(a, b, c, m));
        for (int i = 0; i <= m; ++i)
          for (int j = 0; j <= m - i; ++j)
          {
            const double u = double(i) / m, v = double(j) / m, w = 1 - u - v;
            const double p[3] = { sc * (u * a[0] + v * b[0] + w * c[0]),
              sc * (u * a[1] + v * b[1] + w * c[1]), sc * (u * a[2] + v * b[2] + w * c[2]) };
            measuredBal = std::max(measuredBal, std::fabs(Norm(p) - 1));
          }
      }
      SL_CHECK(above == 0);
      SL_CHECK_NEAR(s.MaxError, 1 - minPlane, 1e-14);
      SL_CHECK(measured <= s.MaxError + 1e-13);
      SL_CHECK(s.MaxError - measured <= 0.5 * lmax / (double(m) * m) + 1e-13);
      const double eb = s.MaxError / (2 - s.MaxError);
      SL_CHECK(measuredBal <= eb + 1e-13);
      SL_CHECK(eb - measuredBal <= sc * 0.5 * lmax / (double(m) * m) + 1e-13);
      std::printf("%6d  %9zu  %.5f  %.5f  %.5f  %.5f  %6.2f  %.3f\n", n, s.NumberOfTriangles(),
        s.MaxError, measured, eb, measuredBal, maxRc * 180 / M_PI, s.MaxError * s.NumberOfTriangles());
    }
  }

  // The hull construction on its own, against brute force: random points on
  // the sphere (general position), the faces are exactly the triples with
  // every other point strictly below their plane, oriented outward; bad
  // input (fewer than 4, coplanar, a duplicate, an inner point, cospherical
  // ties such as the cube's square faces) is refused.
  {
    std::mt19937 g(41);
    int compared = 0;
    for (int trial = 0; trial < 60; ++trial)
    {
      const int n = 4 + trial % 30;
      std::vector<double> pts(3 * n);
      for (int i = 0; i < n; ++i)
        RandomUnit(g, &pts[3 * i]);
      std::vector<std::uint32_t> tris;
      SL_CHECK(sortlast::SphereConvexHull(pts.data(), n, tris));
      std::map<std::array<std::uint32_t, 3>, int> got, want;
      for (std::size_t t = 0; t < tris.size(); t += 3)
      {
        // Canonical rotation (smallest id first) keeps the orientation.
        std::array<std::uint32_t, 3> v = { tris[t], tris[t + 1], tris[t + 2] };
        std::rotate(v.begin(), std::min_element(v.begin(), v.end()), v.end());
        got[v]++;
      }
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
          for (int k = 0; k < n; ++k)
          {
            if (!(i < j && i < k && j != k))
              continue;
            const double *a = &pts[3 * i], *b = &pts[3 * j], *c = &pts[3 * k];
            const double ab[3] = { b[0] - a[0], b[1] - a[1], b[2] - a[2] };
            const double ac[3] = { c[0] - a[0], c[1] - a[1], c[2] - a[2] };
            const double nr[3] = { ab[1] * ac[2] - ab[2] * ac[1], ab[2] * ac[0] - ab[0] * ac[2],
              ab[0] * ac[1] - ab[1] * ac[0] };
            bool face = true;
            for (int q = 0; q < n && face; ++q)
              if (q != i && q != j && q != k)
                face = nr[0] * (pts[3 * q] - a[0]) + nr[1] * (pts[3 * q + 1] - a[1]) +
                    nr[2] * (pts[3 * q + 2] - a[2]) < 0;
            if (face)
              want[{ std::uint32_t(i), std::uint32_t(j), std::uint32_t(k) }]++;
          }
      SL_CHECK(got == want);
      SL_CHECK(tris.size() == std::size_t(3 * (2 * n - 4)));
      ++compared;
    }
    SL_CHECK(compared == 60);
    std::vector<std::uint32_t> tris;
    const double three[9] = { 1, 0, 0, 0, 1, 0, 0, 0, 1 };
    SL_CHECK(!sortlast::SphereConvexHull(three, 3, tris) && tris.empty());
    const double s2 = std::sqrt(0.5);
    const double ring[15] = { 1, 0, 0, 0, 1, 0, -1, 0, 0, 0, -1, 0, s2, s2, 0 };
    SL_CHECK(!sortlast::SphereConvexHull(ring, 5, tris) && tris.empty());
    const double dup[15] = { 1, 0, 0, 0, 1, 0, 0, 0, 1, -1, 0, 0, 0, 1, 0 };
    SL_CHECK(!sortlast::SphereConvexHull(dup, 5, tris) && tris.empty());
    const double inner[15] = { 1, 0, 0, 0, 1, 0, 0, 0, 1, -0.6, -0.6, -0.6, 0.1, 0.1, 0.1 };
    SL_CHECK(!sortlast::SphereConvexHull(inner, 5, tris) && tris.empty());
    const double k = 1 / std::sqrt(3.0);
    std::vector<double> cube;
    for (int i = 0; i < 8; ++i)
      cube.insert(cube.end(), { i & 1 ? k : -k, i & 2 ? k : -k, i & 4 ? k : -k });
    SL_CHECK(!sortlast::SphereConvexHull(cube.data(), 8, tris) && tris.empty());
  }

  // The fewest-triangle front: strictly fewer triangles -> strictly more
  // error along the index (the binary search relies on it), its head made of
  // hulls and geodesic frequencies 1..3, the tail geodesic frequencies 4..;
  // MeshPoints / MeshTriangles agree with the meshes; the level cap.
  {
    const auto few = sortlast::SphereFamily::Fewest;
    SL_CHECK(sortlast::MinMeshIndex(few) == 0);
    const int top = sortlast::MaxMeshIndex(few, 6);
    int hulls = 0, geodesic = 0;
    for (int i = 0; i <= top; ++i)
    {
      const UnitSphere& m = sortlast::GetSphereMesh(few, i);
      SL_CHECK(m.NumberOfPoints() == sortlast::MeshPoints(few, i));
      SL_CHECK(m.NumberOfTriangles() == sortlast::MeshTriangles(few, i));
      hulls += m.HullPoints > 0;
      geodesic += m.Frequency > 0;
      SL_CHECK((m.HullPoints > 0) != (m.Frequency > 0));
      if (i > 0)
      {
        const UnitSphere& p = sortlast::GetSphereMesh(few, i - 1);
        SL_CHECK(m.NumberOfTriangles() > p.NumberOfTriangles());
        SL_CHECK(m.MaxError < p.MaxError);
      }
    }
    SL_CHECK(sortlast::GetSphereMesh(few, top).Frequency == 64);
    SL_CHECK(sortlast::GetSphereMesh(few, 0).NumberOfTriangles() == 4);
    SL_CHECK(hulls > 30);
    SL_CHECK(geodesic >= 61); // 4..64 at least
    for (int L = 0; L <= 3; ++L)
    {
      const int t = sortlast::MaxMeshIndex(few, L);
      SL_CHECK(sortlast::MeshTriangles(few, t) <= sortlast::IcosphereTriangles(L));
      SL_CHECK(sortlast::MeshTriangles(few, t + 1) > sortlast::IcosphereTriangles(L));
    }
    std::printf("fewest-triangle front: %d hulls, geodesic from frequency %d, %d meshes up to level 6\n",
      hulls, sortlast::GetSphereMesh(few, top - 60).Frequency, top + 1);
  }

  // Fewest world tolerance against brute force: the chosen mesh meets the
  // tolerance and has the fewest triangles among EVERY mesh (all hulls,
  // geodesic frequencies 1..2^maxLevel, icosphere levels 0..maxLevel) within
  // the level cap that meets it.
  {
    const auto few = sortlast::SphereFamily::Fewest;
    struct Candidate
    {
      std::size_t Triangles;
      double Error;
    };
    std::vector<Candidate> all[6];
    for (int cap = 0; cap <= 5; ++cap)
    {
      const std::size_t most = sortlast::IcosphereTriangles(cap);
      for (int n = sortlast::MinHullPoints; n <= sortlast::MaxHullPoints; ++n)
        if (std::size_t(2 * n - 4) <= most)
          all[cap].push_back({ std::size_t(2 * n - 4), sortlast::GetHullSphere(n)->MaxError });
      for (int f = 1; f <= (1 << cap); ++f)
        all[cap].push_back({ std::size_t(20) * f * f, sortlast::GetGeodesicSphere(f).MaxError });
      for (int l = 0; l <= cap; ++l)
        all[cap].push_back({ sortlast::IcosphereTriangles(l), sortlast::IcosphereError(l) });
    }
    std::mt19937 g(8);
    std::uniform_real_distribution<double> lr(-2, 1), lt(-4, 0);
    int met = 0, hullChosen = 0;
    for (int trial = 0; trial < 3000; ++trial)
    {
      const int cap = trial % 6;
      const double r = std::pow(10.0, lr(g)), tol = std::pow(10.0, lt(g));
      const auto pl = trial % 2 ? sortlast::SpherePlacement::Balanced : sortlast::SpherePlacement::Inscribed;
      auto placed = [&](double e) { return pl == sortlast::SpherePlacement::Balanced ? e / (2 - e) : e; };
      std::size_t best = 0;
      for (const Candidate& c : all[cap])
        if (r * placed(c.Error) <= tol && (best == 0 || c.Triangles < best))
          best = c.Triangles;
      bool ok = false;
      const int i = sortlast::LevelForWorldTolerance(r, tol, cap, &ok, pl, few);
      SL_CHECK(i >= 0 && i <= sortlast::MaxMeshIndex(few, cap));
      SL_CHECK(ok == (best != 0));
      if (ok)
      {
        SL_CHECK(sortlast::MeshTriangles(few, i) == best);
        SL_CHECK(r * sortlast::SphereError(few, i, pl) <= tol);
        ++met;
        hullChosen += sortlast::GetSphereMesh(few, i).HullPoints > 0;
      }
      else
        SL_CHECK(i == sortlast::MaxMeshIndex(few, cap));
    }
    std::printf("fewest world tolerance: %d of 3000 met, %d by a hull\n", met, hullChosen);
    SL_CHECK(met > 1500 && hullChosen > 300);
    // The benchmark's coarse end (Benchmarks/results/spheres.md): at 0.1 and
    // 0.0708 VTK's fewest UV sphere has 78 and 110 triangles; half is 39, 55.
    const auto bal = sortlast::SpherePlacement::Balanced;
    bool ok1 = false, ok2 = false;
    const int i1 = sortlast::LevelForWorldTolerance(1, 0.1, 6, &ok1, bal, few);
    const int i2 = sortlast::LevelForWorldTolerance(1, 0.0708, 6, &ok2, bal, few);
    std::printf("fewest, balanced: tol 0.1 -> %zu triangles, tol 0.0708 -> %zu\n",
      sortlast::MeshTriangles(few, i1), sortlast::MeshTriangles(few, i2));
    SL_CHECK(ok1 && sortlast::MeshTriangles(few, i1) <= 39);
    SL_CHECK(ok2 && sortlast::MeshTriangles(few, i2) <= 55);
  }

  return sortlast::test::Result();
}
