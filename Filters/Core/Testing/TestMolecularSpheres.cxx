// Instanced atoms and bonds, against independent references:
// - every output point of an atom is at distance R from its centre and its
//   normal is (p - c)/R; colours are the atom's; each atom's triangles use
//   only its own points and form a closed surface;
// - triangle counts are the sum over atoms of 20*4^L;
// - the tolerance modes meet their bound for every atom (world: R*err(L);
//   screen: the plan's max pixel error);
// - NaN / infinite / negative / zero radii and NaN positions are skipped and
//   counted, bonds to them too; empty input gives empty output;
// - coordinates offset by 1e7 keep their accuracy (automatic double points),
//   and the forced float output measurably does not (the check can fail);
// - 1 thread and 4 threads, 32- and 64-bit ids, populated (madvise) or not
//   give identical output;
// - the geodesic family: counts 20n^2, the same geometry checks, smallest
//   frequency meeting the tolerance, fewer triangles than icosphere levels;
// - the fewest-triangle family (hulls + geodesic): the same, and never more
//   triangles per atom than the geodesic frequencies.
#include "slCheck.h"
#include "slMolecularSpheres.h"

#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <limits>
#include <map>
#include <random>
#include <utility>
#include <vector>

namespace
{
struct Atoms
{
  std::vector<double> P, R;
  std::vector<unsigned char> C;
  std::vector<std::int64_t> B;
  sortlast::MolecularInput In() const
  {
    sortlast::MolecularInput in;
    in.NumberOfAtoms = R.size();
    in.Points = P.data();
    in.Radius = R.data();
    in.Colors = C.empty() ? nullptr : C.data();
    in.NumberOfBonds = B.size() / 2;
    in.Bonds = B.empty() ? nullptr : B.data();
    return in;
  }
};

// n unit atoms of one colour on the -z axis from z = -2, `spacing` apart:
// the camera at +z sees them at growing distance.
Atoms AtomsOnAxis(int n, double spacing, std::initializer_list<unsigned char> rgb)
{
  Atoms a;
  for (int i = 0; i < n; ++i)
  {
    a.P.insert(a.P.end(), { 0.0, 0.0, -2.0 - spacing * i });
    a.R.push_back(1.0);
    a.C.insert(a.C.end(), rgb);
  }
  return a;
}

Atoms RandomAtoms(int n, unsigned seed, double offset)
{
  std::mt19937 g(seed);
  std::uniform_real_distribution<double> u(0, 1);
  Atoms a;
  for (int i = 0; i < n; ++i)
  {
    for (int k = 0; k < 3; ++k)
      a.P.push_back(offset + 40 * u(g));
    a.R.push_back(0.5 + 1.5 * u(g));
    for (int k = 0; k < 3; ++k)
      a.C.push_back(static_cast<unsigned char>(g() & 255));
  }
  return a;
}

struct Result
{
  sortlast::MolecularPlan Plan;
  std::vector<float> PF, N;
  std::vector<double> PD;
  std::vector<unsigned char> C;
  std::vector<std::int64_t> Conn, Off;
  double Point(std::int64_t i, int k) const
  {
    return Plan.DoublePoints ? PD[3 * i + k] : double(PF[3 * i + k]);
  }
};

Result Run(const Atoms& a, const sortlast::MolecularOptions& opt, bool ids32 = false)
{
  Result r;
  const sortlast::MolecularInput in = a.In();
  r.Plan = sortlast::PlanMolecularSpheres(in, opt);
  const std::size_t np = std::size_t(r.Plan.NumberOfPoints), nt = std::size_t(r.Plan.NumberOfTriangles);
  sortlast::MolecularOutput out;
  if (r.Plan.DoublePoints)
  {
    r.PD.resize(3 * np);
    out.PointsD = r.PD.data();
  }
  else
  {
    r.PF.resize(3 * np);
    out.PointsF = r.PF.data();
  }
  if (opt.Normals)
  {
    r.N.resize(3 * np);
    out.Normals = r.N.data();
  }
  if (opt.Colors && in.Colors)
  {
    r.C.resize(3 * np);
    out.Colors = r.C.data();
  }
  std::vector<std::int32_t> c32, o32;
  if (ids32)
  {
    c32.resize(3 * nt);
    o32.resize(nt + 1);
    out.Connectivity32 = c32.data();
    out.Offsets32 = o32.data();
  }
  else
  {
    r.Conn.resize(3 * nt);
    r.Off.resize(nt + 1);
    out.Connectivity64 = r.Conn.data();
    out.Offsets64 = r.Off.data();
  }
  sortlast::GenerateMolecularSpheres(in, opt, r.Plan, out);
  if (ids32)
  {
    r.Conn.assign(c32.begin(), c32.end());
    r.Off.assign(o32.begin(), o32.end());
  }
  return r;
}

// Checks the geometry of every kept atom; returns the max | |p-c| - R |.
double CheckAtoms(const Atoms& a, const Result& r, bool normals, bool colors)
{
  double worst = 0;
  bool ownPoints = true, closed = true, normalOk = true, colorOk = true, offsetsOk = true;
  for (std::size_t i = 0; i < a.R.size(); ++i)
  {
    const int l = r.Plan.AtomLevel[i];
    if (l < 0)
      continue;
    const std::int64_t p0 = r.Plan.AtomPointOffset[i], p1 = r.Plan.AtomPointOffset[i + 1];
    const std::int64_t t0 = r.Plan.AtomTriangleOffset[i], t1 = r.Plan.AtomTriangleOffset[i + 1];
    for (std::int64_t p = p0; p < p1; ++p)
    {
      double d[3], len = 0;
      for (int k = 0; k < 3; ++k)
      {
        d[k] = r.Point(p, k) - a.P[3 * i + k];
        len += d[k] * d[k];
      }
      len = std::sqrt(len);
      // The reference d/len carries the float rounding of p (|p| < 64 here).
      const double normalTol = 1e-6 + (r.Plan.DoublePoints ? 0.0 : 64 * 6e-8 / a.R[i]);
      worst = std::max(worst, std::fabs(len - a.R[i]));
      if (normals)
        for (int k = 0; k < 3; ++k)
          normalOk = normalOk && std::fabs(r.N[3 * p + k] - d[k] / len) < normalTol;
      if (colors)
        for (int k = 0; k < 3; ++k)
          colorOk = colorOk && r.C[3 * p + k] == a.C[3 * i + k];
    }
    std::map<std::pair<std::int64_t, std::int64_t>, int> edges;
    for (std::int64_t t = t0; t < t1; ++t)
    {
      offsetsOk = offsetsOk && r.Off[t] == 3 * t;
      for (int e = 0; e < 3; ++e)
      {
        const std::int64_t v = r.Conn[3 * t + e], w = r.Conn[3 * t + (e + 1) % 3];
        ownPoints = ownPoints && v >= p0 && v < p1;
        edges[{ v, w }]++;
      }
    }
    if (t1 - t0 <= 1280) // icosphere levels <= 3, small geodesic and hull meshes
      for (const auto& kv : edges)
      {
        const auto rev = edges.find({ kv.first.second, kv.first.first });
        closed = closed && kv.second == 1 && rev != edges.end() && rev->second == 1;
      }
  }
  SL_CHECK(ownPoints);
  SL_CHECK(closed);
  SL_CHECK(normalOk);
  SL_CHECK(colorOk);
  SL_CHECK(offsetsOk);
  return worst;
}
}

int main()
{
  // Fixed level: counts, geometry, colours, normals.
  for (int level : { 0, 1, 3 })
  {
    const Atoms a = RandomAtoms(300, 1 + level, 0);
    sortlast::MolecularOptions opt;
    opt.Level = level;
    const Result r = Run(a, opt);
    SL_CHECK(r.Plan.NumberOfTriangles == std::int64_t(300 * 20) << (2 * level));
    SL_CHECK(r.Plan.NumberOfPoints == 300 * std::int64_t((10 << (2 * level)) + 2));
    SL_CHECK(!r.Plan.DoublePoints);
    SL_CHECK(r.Plan.KeptAtoms() == 300 && r.Plan.SkippedRadius == 0 && r.Plan.SkippedPosition == 0);
    const double worst = CheckAtoms(a, r, true, true);
    SL_CHECK(worst < 4e-6); // float rounding of coordinates below 42
  }

  // Balanced placement: points at R * 2/(2-e), the plan's error e/(2-e).
  {
    const Atoms a = RandomAtoms(200, 12, 0);
    sortlast::MolecularOptions opt;
    opt.Mode = sortlast::TessellationMode::WorldTolerance;
    opt.WorldTolerance = 0.01;
    opt.Placement = sortlast::SpherePlacement::Balanced;
    const Result r = Run(a, opt);
    double worst = 0;
    bool meets = true;
    for (std::size_t i = 0; i < a.R.size(); ++i)
    {
      const int l = r.Plan.AtomLevel[i];
      const double s = 2.0 / (2.0 - sortlast::IcosphereError(l));
      meets = meets && a.R[i] * (s - 1) <= opt.WorldTolerance;
      for (std::int64_t p = r.Plan.AtomPointOffset[i]; p < r.Plan.AtomPointOffset[i + 1]; ++p)
      {
        double len = 0;
        for (int k = 0; k < 3; ++k)
          len += (r.Point(p, k) - a.P[3 * i + k]) * (r.Point(p, k) - a.P[3 * i + k]);
        worst = std::max(worst, std::fabs(std::sqrt(len) - a.R[i] * s));
      }
    }
    SL_CHECK(meets);
    SL_CHECK(worst < 4e-6);
    SL_CHECK(r.Plan.MaxWorldError <= opt.WorldTolerance);
    // Fewer triangles than inscribed for the same tolerance.
    opt.Placement = sortlast::SpherePlacement::Inscribed;
    const sortlast::MolecularPlan q = sortlast::PlanMolecularSpheres(a.In(), opt);
    SL_CHECK(r.Plan.NumberOfTriangles < q.NumberOfTriangles);
  }

  // Only what is asked: no normals, no colours.
  {
    const Atoms a = RandomAtoms(50, 3, 0);
    sortlast::MolecularOptions opt;
    opt.Normals = false;
    opt.Colors = false;
    const Result r = Run(a, opt);
    SL_CHECK(r.N.empty() && r.C.empty());
    CheckAtoms(a, r, false, false);
  }

  // World tolerance: every atom meets it; sizes differ so levels differ.
  {
    Atoms a = RandomAtoms(500, 4, 0);
    for (std::size_t i = 0; i < a.R.size(); ++i)
      a.R[i] = std::pow(10.0, -1.5 + 2.5 * double(i) / a.R.size());
    sortlast::MolecularOptions opt;
    opt.Mode = sortlast::TessellationMode::WorldTolerance;
    opt.WorldTolerance = 0.003;
    const Result r = Run(a, opt);
    bool meets = true;
    std::int64_t tris = 0;
    int levels = 0;
    for (std::size_t i = 0; i < a.R.size(); ++i)
    {
      const int l = r.Plan.AtomLevel[i];
      meets = meets && a.R[i] * sortlast::IcosphereError(l) <= opt.WorldTolerance;
      tris += std::int64_t(20) << (2 * l);
    }
    for (std::size_t c : r.Plan.LevelCount)
      levels += c > 0;
    SL_CHECK(meets);
    SL_CHECK(r.Plan.AtomsOverBound == 0);
    SL_CHECK(levels >= 3);
    SL_CHECK(tris == r.Plan.NumberOfTriangles);
    SL_CHECK(r.Plan.MaxWorldError <= opt.WorldTolerance);
    CheckAtoms(a, r, true, true);
    // An impossible tolerance is counted, capped at MaxLevel.
    opt.WorldTolerance = 1e-9;
    opt.MaxLevel = 2;
    const sortlast::MolecularPlan p = sortlast::PlanMolecularSpheres(a.In(), opt);
    SL_CHECK(p.AtomsOverBound == a.R.size() && p.LevelCount[2] == a.R.size());
  }

  // Screen tolerance: near atoms get more triangles than far ones; bound met.
  {
    Atoms a = AtomsOnAxis(200, 2.0, { 10, 20, 30 });
    sortlast::MolecularOptions opt;
    opt.Mode = sortlast::TessellationMode::ScreenTolerance;
    opt.PixelTolerance = 0.5;
    opt.Camera.Position[2] = 10;
    opt.Camera.ViewportHeight = 1000;
    opt.MaxLevel = 7;
    const Result r = Run(a, opt);
    SL_CHECK(r.Plan.AtomsOverBound == 0);
    SL_CHECK(r.Plan.MaxPixelError <= 0.5);
    SL_CHECK(r.Plan.AtomLevel.front() > r.Plan.AtomLevel.back());
    bool monotone = true;
    for (std::size_t i = 1; i < a.R.size(); ++i)
      monotone = monotone && r.Plan.AtomLevel[i] <= r.Plan.AtomLevel[i - 1];
    SL_CHECK(monotone);
    bool each = true;
    for (std::size_t i = 0; i < a.R.size(); ++i)
    {
      const int l = r.Plan.AtomLevel[i];
      each = each && sortlast::IcosphereError(l) * a.R[i] *
          sortlast::PixelsPerWorldUnitBound(opt.Camera, &a.P[3 * i], a.R[i]) <= 0.5;
    }
    SL_CHECK(each);
    opt.Placement = sortlast::SpherePlacement::Balanced;
    const sortlast::MolecularPlan b = sortlast::PlanMolecularSpheres(a.In(), opt);
    SL_CHECK(b.AtomsOverBound == 0 && b.MaxPixelError <= 0.5);
    SL_CHECK(b.NumberOfTriangles < r.Plan.NumberOfTriangles);
  }

  // Geodesic family (tolerance modes): counts 20n^2 per atom, geometry,
  // normals, colours and closed surfaces like the icospheres; every atom
  // meets the tolerance with the smallest frequency that does; fewer
  // triangles than the icosphere levels for the same tolerance; the screen
  // tolerance bound holds; balanced geodesic still fewer.
  {
    Atoms a = RandomAtoms(400, 21, 0);
    for (std::size_t i = 0; i < a.R.size(); ++i)
      a.R[i] = std::pow(10.0, -1.0 + 1.5 * double(i) / a.R.size());
    sortlast::MolecularOptions opt;
    opt.Mode = sortlast::TessellationMode::WorldTolerance;
    opt.WorldTolerance = 0.004;
    opt.Family = sortlast::SphereFamily::Geodesic;
    const Result r = Run(a, opt);
    SL_CHECK(r.Plan.Family == sortlast::SphereFamily::Geodesic);
    bool meets = true, smallest = true;
    std::int64_t tris = 0, pts = 0;
    int distinct = 0;
    for (std::size_t i = 0; i < a.R.size(); ++i)
    {
      const int f = r.Plan.AtomLevel[i];
      const auto geo = sortlast::SphereFamily::Geodesic;
      const auto ins = sortlast::SpherePlacement::Inscribed;
      meets = meets && f >= 1 && a.R[i] * sortlast::SphereError(geo, f, ins) <= opt.WorldTolerance;
      smallest = smallest && (f == 1 || a.R[i] * sortlast::SphereError(geo, f - 1, ins) > opt.WorldTolerance);
      tris += 20 * std::int64_t(f) * f;
      pts += 10 * std::int64_t(f) * f + 2;
    }
    for (std::size_t c : r.Plan.LevelCount)
      distinct += c > 0;
    SL_CHECK(meets && smallest);
    SL_CHECK(distinct >= 8);
    SL_CHECK(tris == r.Plan.NumberOfTriangles && pts == r.Plan.NumberOfPoints);
    SL_CHECK(r.Plan.MaxWorldError <= opt.WorldTolerance);
    const double worst = CheckAtoms(a, r, true, true);
    SL_CHECK(worst < 4e-6);
    opt.Family = sortlast::SphereFamily::Icosphere;
    const sortlast::MolecularPlan ico = sortlast::PlanMolecularSpheres(a.In(), opt);
    std::printf("world tolerance %.3g on %zu atoms: geodesic %lld triangles, icosphere levels %lld\n",
      opt.WorldTolerance, a.R.size(), (long long)r.Plan.NumberOfTriangles, (long long)ico.NumberOfTriangles);
    SL_CHECK(r.Plan.NumberOfTriangles < 0.75 * ico.NumberOfTriangles);
    opt.Family = sortlast::SphereFamily::Geodesic;
    opt.Placement = sortlast::SpherePlacement::Balanced;
    const Result b = Run(a, opt);
    SL_CHECK(b.Plan.MaxWorldError <= opt.WorldTolerance);
    SL_CHECK(b.Plan.NumberOfTriangles < 0.6 * r.Plan.NumberOfTriangles);
    // Balanced points at R * 2/(2-e) of their frequency.
    double worstB = 0;
    for (std::size_t i = 0; i < a.R.size(); ++i)
    {
      const double sc = sortlast::SphereVertexScale(
        sortlast::SphereFamily::Geodesic, b.Plan.AtomLevel[i], sortlast::SpherePlacement::Balanced);
      for (std::int64_t p = b.Plan.AtomPointOffset[i]; p < b.Plan.AtomPointOffset[i + 1]; ++p)
      {
        double len = 0;
        for (int k = 0; k < 3; ++k)
          len += (b.Point(p, k) - a.P[3 * i + k]) * (b.Point(p, k) - a.P[3 * i + k]);
        worstB = std::max(worstB, std::fabs(std::sqrt(len) - a.R[i] * sc));
      }
    }
    SL_CHECK(worstB < 4e-6);

    // Screen tolerance with geodesic frequencies: the bound per atom.
    Atoms line = AtomsOnAxis(100, 0.5, { 1, 2, 3 }); // |p| < 64: see CheckAtoms
    sortlast::MolecularOptions so;
    so.Mode = sortlast::TessellationMode::ScreenTolerance;
    so.Family = sortlast::SphereFamily::Geodesic;
    so.PixelTolerance = 0.5;
    so.Camera.Position[2] = 10;
    so.Camera.ViewportHeight = 1000;
    so.MaxLevel = 7;
    const Result sr = Run(line, so);
    SL_CHECK(sr.Plan.AtomsOverBound == 0 && sr.Plan.MaxPixelError <= 0.5);
    bool each = true, monotone = true;
    for (std::size_t i = 0; i < line.R.size(); ++i)
    {
      const int f = sr.Plan.AtomLevel[i];
      each = each && sortlast::PixelErrorBound(so.Camera, &line.P[3 * i], 1.0, f,
                       sortlast::SpherePlacement::Inscribed, sortlast::SphereFamily::Geodesic) <= 0.5;
      monotone = monotone && (i == 0 || f <= sr.Plan.AtomLevel[i - 1]);
    }
    SL_CHECK(each && monotone);
    CheckAtoms(line, sr, true, true);
  }

  // Fewest-triangle family (the filter's default for the tolerance modes):
  // per atom the front index meeting the tolerance with the one before it not
  // meeting it, counts from the meshes, geometry / normals / colours / closed
  // surfaces, coarse atoms on hulls, never more triangles per atom than the
  // geodesic frequency chosen for the same tolerance; balanced points at
  // R*2/(2-e); the screen tolerance bound per atom.
  {
    const auto few = sortlast::SphereFamily::Fewest;
    const auto geo = sortlast::SphereFamily::Geodesic;
    Atoms a = RandomAtoms(400, 23, 0);
    for (std::size_t i = 0; i < a.R.size(); ++i)
      a.R[i] = std::pow(10.0, -1.5 + 2.0 * double(i) / a.R.size());
    for (const auto pl : { sortlast::SpherePlacement::Inscribed, sortlast::SpherePlacement::Balanced })
    {
      sortlast::MolecularOptions opt;
      opt.Mode = sortlast::TessellationMode::WorldTolerance;
      opt.WorldTolerance = 0.01;
      opt.Family = few;
      opt.Placement = pl;
      const Result r = Run(a, opt, true);
      SL_CHECK(r.Plan.Family == few);
      opt.Family = geo;
      const sortlast::MolecularPlan g = sortlast::PlanMolecularSpheres(a.In(), opt);
      bool meets = true, smallest = true, fewer = true;
      std::int64_t tris = 0, pts = 0;
      int onHull = 0;
      double worstScale = 0;
      for (std::size_t i = 0; i < a.R.size(); ++i)
      {
        const int f = r.Plan.AtomLevel[i];
        meets = meets && a.R[i] * sortlast::SphereError(few, f, pl) <= opt.WorldTolerance;
        smallest = smallest && (f == 0 || a.R[i] * sortlast::SphereError(few, f - 1, pl) > opt.WorldTolerance);
        fewer = fewer && sortlast::MeshTriangles(few, f) <= sortlast::MeshTriangles(geo, g.AtomLevel[i]);
        tris += std::int64_t(sortlast::GetSphereMesh(few, f).NumberOfTriangles());
        pts += std::int64_t(sortlast::GetSphereMesh(few, f).NumberOfPoints());
        onHull += sortlast::GetSphereMesh(few, f).HullPoints > 0;
        const double sc = sortlast::SphereVertexScale(few, f, pl);
        for (std::int64_t p = r.Plan.AtomPointOffset[i]; p < r.Plan.AtomPointOffset[i + 1]; ++p)
        {
          double len = 0;
          for (int k = 0; k < 3; ++k)
            len += (r.Point(p, k) - a.P[3 * i + k]) * (r.Point(p, k) - a.P[3 * i + k]);
          worstScale = std::max(worstScale, std::fabs(std::sqrt(len) - a.R[i] * sc));
        }
      }
      SL_CHECK(meets && smallest && fewer);
      SL_CHECK(tris == r.Plan.NumberOfTriangles && pts == r.Plan.NumberOfPoints);
      SL_CHECK(onHull > 100);
      SL_CHECK(r.Plan.NumberOfTriangles < g.NumberOfTriangles);
      SL_CHECK(r.Plan.MaxWorldError <= opt.WorldTolerance);
      SL_CHECK(worstScale < 4e-6);
      if (pl == sortlast::SpherePlacement::Inscribed)
        SL_CHECK(CheckAtoms(a, r, true, true) < 4e-6);
      std::printf("world tolerance %.3g, %s, %zu atoms: fewest %lld triangles (%d atoms on hulls), "
                  "geodesic %lld\n", opt.WorldTolerance,
        pl == sortlast::SpherePlacement::Balanced ? "balanced" : "inscribed", a.R.size(),
        (long long)r.Plan.NumberOfTriangles, onHull, (long long)g.NumberOfTriangles);
    }

    Atoms line = AtomsOnAxis(100, 0.5, { 1, 2, 3 });
    sortlast::MolecularOptions so;
    so.Mode = sortlast::TessellationMode::ScreenTolerance;
    so.Family = few;
    so.Placement = sortlast::SpherePlacement::Balanced;
    so.PixelTolerance = 3;
    so.Camera.Position[2] = 10;
    so.Camera.ViewportHeight = 400;
    const Result sr = Run(line, so);
    SL_CHECK(sr.Plan.AtomsOverBound == 0 && sr.Plan.MaxPixelError <= so.PixelTolerance);
    bool each = true, monotone = true;
    int onHull = 0;
    for (std::size_t i = 0; i < line.R.size(); ++i)
    {
      const int f = sr.Plan.AtomLevel[i];
      each = each && sortlast::PixelErrorBound(so.Camera, &line.P[3 * i], 1.0, f, so.Placement, few) <=
          so.PixelTolerance;
      monotone = monotone && (i == 0 || f <= sr.Plan.AtomLevel[i - 1]);
      onHull += sortlast::GetSphereMesh(few, f).HullPoints > 0;
    }
    SL_CHECK(each && monotone && onHull > 10);
    std::printf("screen tolerance %.3g px, fewest, balanced: %d of 100 atoms on hulls\n",
      so.PixelTolerance, onHull);
  }

  // MADV_POPULATE_WRITE on or off (and 1 or 2 threads): identical output, on
  // a system big enough for the populated ranges to hold whole pages.
  {
    const Atoms a = RandomAtoms(3000, 22, 0);
    sortlast::MolecularOptions opt;
    opt.Level = 2;
    opt.NumberOfThreads = 2;
    const Result on = Run(a, opt, true);
    opt.PopulateOutput = false;
    opt.NumberOfThreads = 1;
    const Result off = Run(a, opt, true);
    SL_CHECK(on.PF == off.PF && on.N == off.N && on.C == off.C);
    SL_CHECK(on.Conn == off.Conn && on.Off == off.Off);
    SL_CHECK(on.PF.size() * sizeof(float) > 16 * 4096);
  }

  // Bad atoms: skipped and counted, bonds to them too.
  {
    Atoms a = RandomAtoms(10, 6, 0);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();
    a.R[1] = nan;
    a.R[2] = -1;
    a.R[3] = 0;
    a.R[4] = inf;
    a.P[3 * 5 + 1] = nan;
    a.P[3 * 6 + 2] = -inf;
    a.B = { 0, 7, 0, 1, 5, 8, 7, 8, 8, 99, 9, 9, -1, 0 };
    sortlast::MolecularOptions opt;
    opt.Level = 1;
    opt.Bonds = true;
    opt.BondResolution = 6;
    const Result r = Run(a, opt);
    SL_CHECK(r.Plan.SkippedRadius == 4);
    SL_CHECK(r.Plan.SkippedPosition == 2);
    SL_CHECK(r.Plan.KeptAtoms() == 4);
    SL_CHECK(r.Plan.KeptBonds.size() == 2); // 0-7 and 7-8
    SL_CHECK(r.Plan.SkippedBonds == 5);
    SL_CHECK(r.Plan.NumberOfTriangles == 4 * 80 + 2 * 4 * 6);
    bool finite = true;
    for (std::int64_t p = 0; p < r.Plan.NumberOfPoints; ++p)
      for (int k = 0; k < 3; ++k)
        finite = finite && std::isfinite(r.Point(p, k));
    SL_CHECK(finite);
    CheckAtoms(a, r, true, true);
    // No radius array at all: every atom skipped, nothing produced.
    sortlast::MolecularInput in = a.In();
    in.Radius = nullptr;
    const sortlast::MolecularPlan p = sortlast::PlanMolecularSpheres(in, opt);
    SL_CHECK(p.SkippedRadius == 10 && p.NumberOfTriangles == 0);
  }

  // Bonds: each half a cylinder of the bond radius around its half axis,
  // coloured like its atom, outward triangles.
  {
    Atoms a;
    a.P = { 1, 2, 3, 4, 6, 3 }; // length 5
    a.R = { 1, 1 };
    a.C = { 255, 0, 0, 0, 0, 255 };
    a.B = { 0, 1 };
    sortlast::MolecularOptions opt;
    opt.Level = 0;
    opt.Bonds = true;
    opt.BondRadius = 0.25;
    opt.BondResolution = 12;
    const Result r = Run(a, opt);
    SL_CHECK(r.Plan.NumberOfTriangles == 40 + 48);
    const std::int64_t b0 = r.Plan.SpherePoints;
    const double axis[3] = { 0.6, 0.8, 0 };
    bool onCylinder = true, halves = true, colours = true, normals = true, outward = true;
    for (std::int64_t p = b0; p < r.Plan.NumberOfPoints; ++p)
    {
      const int half = (p - b0) < 24 ? 0 : 1;
      double d[3], t = 0;
      for (int k = 0; k < 3; ++k)
      {
        d[k] = r.Point(p, k) - a.P[k];
        t += d[k] * axis[k];
      }
      double rad2 = 0, nd = 0;
      for (int k = 0; k < 3; ++k)
      {
        const double radial = d[k] - t * axis[k];
        rad2 += radial * radial;
        nd += r.N[3 * p + k] * radial;
      }
      onCylinder = onCylinder && std::fabs(std::sqrt(rad2) - 0.25) < 1e-6;
      halves = halves && (half == 0 ? (t > -1e-6 && t < 2.5 + 1e-6) : (t > 2.5 - 1e-6 && t < 5 + 1e-6));
      normals = normals && std::fabs(nd / 0.25 - 1) < 1e-5;
      colours = colours && r.C[3 * p] == (half == 0 ? 255 : 0) && r.C[3 * p + 2] == (half == 0 ? 0 : 255);
    }
    for (std::int64_t t = r.Plan.SphereTriangles; t < r.Plan.NumberOfTriangles; ++t)
    {
      double v[3][3];
      for (int e = 0; e < 3; ++e)
        for (int k = 0; k < 3; ++k)
          v[e][k] = r.Point(r.Conn[3 * t + e], k);
      double ab[3], ac[3], n[3], m[3];
      for (int k = 0; k < 3; ++k)
      {
        ab[k] = v[1][k] - v[0][k];
        ac[k] = v[2][k] - v[0][k];
      }
      n[0] = ab[1] * ac[2] - ab[2] * ac[1];
      n[1] = ab[2] * ac[0] - ab[0] * ac[2];
      n[2] = ab[0] * ac[1] - ab[1] * ac[0];
      double tc = 0;
      for (int k = 0; k < 3; ++k)
        tc += ((v[0][k] + v[1][k] + v[2][k]) / 3 - a.P[k]) * axis[k];
      for (int k = 0; k < 3; ++k)
        m[k] = (v[0][k] + v[1][k] + v[2][k]) / 3 - a.P[k] - tc * axis[k];
      outward = outward && (n[0] * m[0] + n[1] * m[1] + n[2] * m[2]) > 0;
    }
    SL_CHECK(onCylinder);
    SL_CHECK(halves);
    SL_CHECK(colours);
    SL_CHECK(normals);
    SL_CHECK(outward);
  }

  // 1e7 offset: automatic double points keep the geometry to ~1e-9; forced
  // float loses it (shows the check above can fail).
  {
    const Atoms a = RandomAtoms(100, 7, 1e7);
    sortlast::MolecularOptions opt;
    opt.Level = 3;
    const Result r = Run(a, opt);
    SL_CHECK(r.Plan.DoublePoints);
    const double worst = CheckAtoms(a, r, true, true);
    std::printf("offset 1e7: double points, max | |p-c| - R | = %.3g\n", worst);
    SL_CHECK(worst < 1e-8);
    opt.Precision = sortlast::PointPrecision::Float;
    const Result f = Run(a, opt);
    SL_CHECK(!f.Plan.DoublePoints);
    double worstF = 0;
    for (std::size_t i = 0; i < a.R.size(); ++i)
      for (std::int64_t p = f.Plan.AtomPointOffset[i]; p < f.Plan.AtomPointOffset[i + 1]; ++p)
      {
        double len = 0;
        for (int k = 0; k < 3; ++k)
          len += (f.Point(p, k) - a.P[3 * i + k]) * (f.Point(p, k) - a.P[3 * i + k]);
        worstF = std::max(worstF, std::fabs(std::sqrt(len) - a.R[i]));
      }
    std::printf("offset 1e7: float points, max | |p-c| - R | = %.3g\n", worstF);
    SL_CHECK(worstF > 0.1);
  }

  // Threads and id width do not change the output.
  {
    const Atoms a = RandomAtoms(3000, 8, 0);
    sortlast::MolecularOptions opt;
    opt.Level = 2;
    opt.NumberOfThreads = 1;
    const Result one = Run(a, opt);
    opt.NumberOfThreads = 4;
    const Result four = Run(a, opt);
    const Result four32 = Run(a, opt, true);
    SL_CHECK(one.PF == four.PF && one.N == four.N && one.C == four.C && one.Conn == four.Conn &&
      one.Off == four.Off);
    SL_CHECK(four.Conn == four32.Conn && four.Off == four32.Off && four.PF == four32.PF);
    SL_CHECK(sortlast::Fits32BitIds(four.Plan));
  }

  // Empty input.
  {
    const Atoms a;
    sortlast::MolecularOptions opt;
    opt.Bonds = true;
    const Result r = Run(a, opt);
    SL_CHECK(r.Plan.NumberOfPoints == 0 && r.Plan.NumberOfTriangles == 0);
    SL_CHECK(r.Off.size() == 1 && r.Off[0] == 0);
  }
  return sortlast::test::Result();
}
