// Isosurface core: topology and bad input, against brute-force references.
// - all 256 cube configurations, embedded in a 4^3 grid (and inverted): the
//   surface is closed (every directed edge once, its reverse once), encloses
//   positive volume (winding faces decreasing scalar), one point per crossed
//   edge (brute-force count), no duplicate points, no zero-area triangle;
// - random fields: the same, and each point lies on its edge at the linearly
//   interpolated place (recomputed here from the samples);
// - NaN / +-Inf samples: no triangle whose cell holds one, no NaN point;
// - iso equal to sample values (integer fields): no zero-area triangle, no
//   duplicate point, still closed;
// - 2x2x2 grids, 1-voxel-thick grids, empty and invalid input;
// - every scalar type gives the double result; multi-component tuples;
// - threads: bit-identical output for 1, 2 and 3 threads; progress + abort.
#include "TestIsosurfaceCommon.h"
#include "slCheck.h"
#include "slMarchingCubesTable.h"

#include <cstdio>
#include <random>
#include <set>

using namespace isotest;
using sortlast::IsoGrid;
using sortlast::IsoOptions;
using sortlast::IsosurfaceMesh;

namespace
{

IsoOptions Opt(int threads = 1)
{
  IsoOptions o;
  o.NumberOfThreads = threads;
  o.ComputeNormals = true;
  o.RecordEdges = true;
  o.MinSlabSamples = 0; // slabs and threads even on these small grids
  return o;
}

// Every point on its edge at t = (iso - a)/(b - a) clamped to the margin.
bool PointsOnEdges(const IsoMesh& m, const std::vector<double>& s, const int dims[3], double iso)
{
  for (std::size_t p = 0; p < m.Edges.size(); ++p)
  {
    const auto& e = m.Edges[p];
    const double a = s[e.A], b = s[e.B];
    if (!std::isfinite(a) || !std::isfinite(b) || ((a >= iso) == (b >= iso)))
      return false;
    double t = (iso - a) / (b - a);
    t = std::min(std::max(t, sortlast::IsoEdgeMargin), 1 - sortlast::IsoEdgeMargin);
    const std::int64_t d = e.B - e.A;
    const int axis = d == 1 ? 0 : (d == dims[0] ? 1 : 2);
    double q[3] = { static_cast<double>(e.A % dims[0]), static_cast<double>((e.A / dims[0]) % dims[1]),
      static_cast<double>(e.A / (static_cast<std::int64_t>(dims[0]) * dims[1])) };
    q[axis] += t;
    for (int k = 0; k < 3; ++k)
      if (std::fabs(q[k] - m.Points[3 * p + k]) > 1e-12)
        return false;
  }
  return true;
}

struct Summary
{
  bool Closed, Finite, OnEdges, CountOk;
  std::int64_t Duplicates;
  double MinArea, Volume;
};

Summary Analyse(const IsoMesh& m, const std::vector<double>& s, const int dims[3], double iso)
{
  Summary r;
  const Topology t = CheckTopology(m);
  r.Closed = t.Closed && !t.Degenerate && t.BadIds == 0 && t.Unused == 0;
  r.Finite = AllFinite(m);
  r.OnEdges = PointsOnEdges(m, s, dims, iso);
  r.CountOk = CrossedEdges(s, dims, iso) == static_cast<std::int64_t>(m.Points.size() / 3);
  r.Duplicates = DuplicatePoints(m, 1e-9);
  r.MinArea = MinArea(m);
  const double c[3] = { 0, 0, 0 };
  r.Volume = SignedVolume(m, c);
  return r;
}

void TestAllCases()
{
  const auto* cases = sortlast::MarchingCubesCases();
  int closed = 0, counted = 0, positive = 0, clean = 0, onEdges = 0, negInv = 0, closedInv = 0;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.05, 0.95);
  for (int c = 0; c < 256; ++c)
  {
    // Case table self-consistency: one point per crossed edge.
    int crossed = 0;
    for (int e = 0; e < 12; ++e)
    {
      int a, b;
      sortlast::MarchingCubesEdgeCorners(e, a, b);
      crossed += ((c >> a) & 1) != ((c >> b) & 1);
    }
    SL_CHECK(cases[c].NumberOfEdges == crossed);
    const int dims[3] = { 4, 4, 4 };
    for (int invert = 0; invert < 2; ++invert)
    {
      // Outside value -1 (inside +1 when inverted), corner values around iso 0.
      std::vector<double> s(64, invert ? 1.0 : -1.0);
      for (int v = 0; v < 8; ++v)
      {
        const int x = 1 + (v & 1), y = 1 + ((v >> 1) & 1), z = 1 + ((v >> 2) & 1);
        const bool in = ((c >> v) & 1) != invert;
        s[(z * 4 + y) * 4 + x] = in ? u(rng) : -u(rng);
      }
      const IsoMesh m = IsosurfaceMesh(Grid(s, dims), { 0.0 }, Opt());
      const Summary r = Analyse(m, s, dims, 0.0);
      const bool cl = r.Closed && r.Finite;
      if (!invert)
      {
        closed += cl;
        counted += r.CountOk;
        positive += (c == 0) ? (m.Triangles.empty()) : (r.Volume > 0);
        clean += r.Duplicates == 0 && (m.Triangles.empty() || r.MinArea > 1e-9);
        onEdges += r.OnEdges;
      }
      else
      {
        closedInv += cl && r.CountOk && r.Duplicates == 0 && r.OnEdges;
        // The enclosed region is now outside: its boundary faces inward.
        negInv += (c == 0) ? m.Triangles.empty() : (r.Volume < 0);
      }
    }
  }
  std::printf("256 cases: closed %d, counts %d, positive volume %d, clean %d, on edges %d; "
              "inverted: ok %d, negative volume %d\n",
    closed, counted, positive, clean, onEdges, closedInv, negInv);
  SL_CHECK(closed == 256);
  SL_CHECK(counted == 256);
  SL_CHECK(positive == 256);
  SL_CHECK(clean == 256);
  SL_CHECK(onEdges == 256);
  SL_CHECK(closedInv == 256);
  SL_CHECK(negInv == 256);
}

std::vector<double> RandomField(const int dims[3], unsigned seed, bool closedBorder)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<double> s(static_cast<std::size_t>(dims[0]) * dims[1] * dims[2]);
  for (int k = 0; k < dims[2]; ++k)
    for (int j = 0; j < dims[1]; ++j)
      for (int i = 0; i < dims[0]; ++i)
      {
        const bool border = i == 0 || j == 0 || k == 0 || i == dims[0] - 1 || j == dims[1] - 1 || k == dims[2] - 1;
        s[(static_cast<std::size_t>(k) * dims[1] + j) * dims[0] + i] = (closedBorder && border) ? -1.0 : u(rng);
      }
  return s;
}

void TestRandomFields()
{
  int ok = 0, runs = 0;
  for (unsigned seed = 1; seed <= 12; ++seed)
  {
    const int dims[3] = { 7 + int(seed % 5), 6 + int(seed % 3), 5 + int(seed % 7) };
    const std::vector<double> s = RandomField(dims, seed, true);
    for (double iso : { -0.3, 0.0, 0.4 })
    {
      const IsoMesh m = IsosurfaceMesh(Grid(s, dims), { iso }, Opt());
      const Summary r = Analyse(m, s, dims, iso);
      const double c[3] = { 0, 0, 0 };
      ++runs;
      const bool good = m.Result.Ok && r.Closed && r.Finite && r.OnEdges && r.CountOk && r.Duplicates == 0 &&
        r.MinArea > 1e-9 && SignedVolume(m, c) > 0 && !m.Triangles.empty();
      ok += good;
      if (!good)
        std::printf("random seed %u iso %g: closed %d finite %d onEdges %d count %d dup %lld minArea %g\n", seed,
          iso, r.Closed, r.Finite, r.OnEdges, r.CountOk, static_cast<long long>(r.Duplicates), r.MinArea);
    }
  }
  std::printf("random fields: %d of %d closed and clean\n", ok, runs);
  SL_CHECK(ok == runs);
}

// Cells (x, y, z) adjacent to the grid edge from tuple a to tuple b.
std::set<std::array<int, 3>> EdgeCells(std::int64_t a, std::int64_t b, const int dims[3])
{
  const int x = int(a % dims[0]), y = int((a / dims[0]) % dims[1]), z = int(a / (std::int64_t(dims[0]) * dims[1]));
  const std::int64_t d = b - a;
  const int axis = d == 1 ? 0 : (d == dims[0] ? 1 : 2);
  std::set<std::array<int, 3>> cells;
  for (int u = -1; u <= 0; ++u)
    for (int v = -1; v <= 0; ++v)
    {
      std::array<int, 3> c = { x, y, z };
      int o = 0;
      for (int k = 0; k < 3; ++k)
        if (k != axis)
          c[k] += (o++ == 0) ? u : v;
      bool in = true;
      for (int k = 0; k < 3; ++k)
        in = in && c[k] >= 0 && c[k] + 1 < dims[k];
      if (in)
        cells.insert(c);
    }
  return cells;
}

void TestNonFinite()
{
  const int dims[3] = { 12, 11, 10 };
  std::vector<double> s = RandomField(dims, 77, false);
  std::mt19937 rng(3);
  std::uniform_int_distribution<std::size_t> pick(0, s.size() - 1);
  const double specials[3] = { NAN, INFINITY, -INFINITY };
  for (int n = 0; n < 60; ++n)
    s[pick(rng)] = specials[n % 3];
  for (double iso : { 0.0, 0.5 })
  {
    const IsoMesh m = IsosurfaceMesh(Grid(s, dims), { iso }, Opt());
    SL_CHECK(m.Result.Ok);
    SL_CHECK(!m.Triangles.empty());
    SL_CHECK(AllFinite(m));
    SL_CHECK(PointsOnEdges(m, s, dims, iso));
    SL_CHECK(CrossedEdges(s, dims, iso) == static_cast<std::int64_t>(m.Points.size() / 3));
    // Every triangle must sit in a cell with 8 finite corners.
    int badTriangles = 0;
    for (std::size_t t = 0; t < m.Triangles.size() / 3; ++t)
    {
      std::set<std::array<int, 3>> common;
      for (int k = 0; k < 3; ++k)
      {
        const auto& e = m.Edges[m.Triangles[3 * t + k]];
        const auto cells = EdgeCells(e.A, e.B, dims);
        if (k == 0)
          common = cells;
        else
        {
          std::set<std::array<int, 3>> both;
          for (const auto& c : cells)
            if (common.count(c))
              both.insert(c);
          common = both;
        }
      }
      bool finiteCell = false;
      for (const auto& c : common)
      {
        bool f = true;
        for (int v = 0; v < 8; ++v)
          f = f &&
            std::isfinite(s[((c[2] + (v >> 2)) * std::size_t(dims[1]) + c[1] + ((v >> 1) & 1)) * dims[0] + c[0] + (v & 1)]);
        finiteCell = finiteCell || f;
      }
      badTriangles += !finiteCell;
    }
    std::printf("non-finite: %zu triangles, %d outside finite cells\n", m.Triangles.size() / 3, badTriangles);
    SL_CHECK(badTriangles == 0);
    const Topology top = CheckTopology(m);
    SL_CHECK(!top.Degenerate && top.BadIds == 0);
  }
  // All NaN: nothing, quietly.
  std::vector<double> nan(8 * 8 * 8, NAN);
  const int d8[3] = { 8, 8, 8 };
  const IsoMesh m = IsosurfaceMesh(Grid(nan, d8), { 0.0 }, Opt());
  SL_CHECK(m.Result.Ok && m.Points.empty() && m.Triangles.empty());
  // Non-finite iso values are skipped.
  const std::vector<double> r = RandomField(d8, 4, true);
  const IsoMesh mi = IsosurfaceMesh(Grid(r, d8), { NAN, INFINITY, 0.0 }, Opt());
  SL_CHECK(mi.Result.Ok && mi.Result.TrianglesPerValue[0] == 0 && mi.Result.TrianglesPerValue[1] == 0 &&
    mi.Result.TrianglesPerValue[2] > 0);
}

void TestIsoEqualsSamples()
{
  // Integer field: iso = an integer taken by many samples.
  const int dims[3] = { 20, 18, 16 };
  std::vector<double> s(static_cast<std::size_t>(dims[0]) * dims[1] * dims[2]);
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> u(0, 3);
  for (int k = 0; k < dims[2]; ++k)
    for (int j = 0; j < dims[1]; ++j)
      for (int i = 0; i < dims[0]; ++i)
      {
        const double dx = i - 9.5, dy = j - 8.5, dz = k - 7.5;
        const bool border = i == 0 || j == 0 || k == 0 || i == dims[0] - 1 || j == dims[1] - 1 || k == dims[2] - 1;
        double v = std::round(8 - std::sqrt(dx * dx + dy * dy + dz * dz) * 0.8);
        if (k % 4 == 0)
          v = u(rng); // noisy integer slabs
        s[(static_cast<std::size_t>(k) * dims[1] + j) * dims[0] + i] = border ? -5 : v;
      }
  std::int64_t equal = 0;
  for (double iso : { 0.0, 1.0, 2.0, 3.0, 5.0 })
  {
    for (double v : s)
      equal += v == iso;
    const IsoMesh m = IsosurfaceMesh(Grid(s, dims), { iso }, Opt());
    const Summary r = Analyse(m, s, dims, iso);
    std::printf("iso %g = samples: %zu triangles, closed %d, duplicates %lld, min area %g\n", iso,
      m.Triangles.size() / 3, r.Closed, static_cast<long long>(r.Duplicates), r.MinArea);
    SL_CHECK(!m.Triangles.empty());
    SL_CHECK(r.Closed && r.Finite && r.OnEdges && r.CountOk);
    SL_CHECK(r.Duplicates == 0);
    // Smallest possible: legs of 1/1024 of an edge at a corner.
    SL_CHECK(r.MinArea > 0.4 * sortlast::IsoEdgeMargin * sortlast::IsoEdgeMargin);
  }
  SL_CHECK(equal > 500);
}

void TestSmallGrids()
{
  // 2x2x2: each configuration is one cell; counts vs the brute-force edges.
  const int d2[3] = { 2, 2, 2 };
  int ok = 0;
  for (int c = 0; c < 256; ++c)
  {
    std::vector<double> s(8);
    for (int v = 0; v < 8; ++v)
      s[v] = ((c >> v) & 1) ? 1.0 + v : -1.0 - v;
    const IsoMesh m = IsosurfaceMesh(Grid(s, d2), { 0.0 }, Opt());
    const Topology t = CheckTopology(m);
    ok += m.Result.Ok && CrossedEdges(s, d2, 0.0) == std::int64_t(m.Points.size() / 3) && !t.Degenerate &&
      t.Unused == 0 && PointsOnEdges(m, s, d2, 0.0) &&
      std::int64_t(m.Triangles.size() / 3) == sortlast::MarchingCubesCases()[c].NumberOfTriangles;
  }
  SL_CHECK(ok == 256);
  // One voxel thick (2 samples in z, and in x): an open band, edges counted.
  for (int axis = 0; axis < 3; ++axis)
  {
    int dims[3] = { 9, 8, 7 };
    dims[axis] = 2;
    const std::vector<double> s = RandomField(dims, 20 + axis, false);
    const IsoMesh m = IsosurfaceMesh(Grid(s, dims), { 0.1 }, Opt());
    const Summary r = Analyse(m, s, dims, 0.1);
    SL_CHECK(!m.Triangles.empty() && r.CountOk && r.OnEdges && r.Duplicates == 0 && r.MinArea > 1e-9);
    // One sample thick: no cells, nothing.
    dims[axis] = 1;
    const std::vector<double> f = RandomField(dims, 30 + axis, false);
    const IsoMesh e = IsosurfaceMesh(Grid(f, dims), { 0.1 }, Opt());
    SL_CHECK(e.Result.Ok && e.Points.empty() && e.Triangles.empty());
  }
  // Empty grid and no crossing: quietly empty. Invalid input: an error.
  IsoGrid g;
  SL_CHECK(IsosurfaceMesh(g, { 0.0 }, Opt()).Result.Ok);
  const int d5[3] = { 5, 5, 5 };
  std::vector<double> flat(125, 2.0);
  const IsoMesh none = IsosurfaceMesh(Grid(flat, d5), { 0.0, 2.5 }, Opt());
  SL_CHECK(none.Result.Ok && none.Triangles.empty() && none.Points.empty());
  IsoGrid n = Grid(flat, d5);
  n.Samples = nullptr;
  SL_CHECK(!IsosurfaceMesh(n, { 0.0 }, Opt()).Result.Ok);
  IsoGrid r = Grid(flat, d5);
  r.RegionMax[0] = 7;
  SL_CHECK(!IsosurfaceMesh(r, { 0.0 }, Opt()).Result.Ok);
  IsoGrid comp = Grid(flat, d5);
  comp.Component = 1;
  SL_CHECK(!IsosurfaceMesh(comp, { 0.0 }, Opt()).Result.Ok);
  SL_CHECK(!IsosurfaceMesh(comp, { 0.0 }, Opt()).Result.Error.empty());
}

template <typename T>
bool SameAsDouble(const std::vector<double>& s, const int dims[3], sortlast::IsoScalarType type, double iso)
{
  std::vector<T> typed(s.size());
  for (std::size_t i = 0; i < s.size(); ++i)
    typed[i] = static_cast<T>(s[i]);
  IsoGrid g = Grid(s, dims);
  const IsoMesh ref = IsosurfaceMesh(g, { iso }, Opt());
  g.Samples = typed.data();
  g.Type = type;
  const IsoMesh m = IsosurfaceMesh(g, { iso }, Opt());
  return m.Result.Ok && !ref.Triangles.empty() && m.Points == ref.Points && m.Triangles == ref.Triangles &&
    m.Normals == ref.Normals;
}

void TestTypes()
{
  const int dims[3] = { 14, 13, 12 };
  std::vector<double> s(static_cast<std::size_t>(dims[0]) * dims[1] * dims[2]);
  for (int k = 0; k < dims[2]; ++k)
    for (int j = 0; j < dims[1]; ++j)
      for (int i = 0; i < dims[0]; ++i)
        s[(static_cast<std::size_t>(k) * dims[1] + j) * dims[0] + i] =
          std::round(60 + 50 * std::sin(0.5 * i) * std::cos(0.4 * j) + 10 * std::sin(0.7 * k));
  using T = sortlast::IsoScalarType;
  int ok = 0;
  for (double iso : { 60.5, 60.0 })
  {
    ok += SameAsDouble<char>(s, dims, T::Char, iso);
    ok += SameAsDouble<signed char>(s, dims, T::SignedChar, iso);
    ok += SameAsDouble<unsigned char>(s, dims, T::UnsignedChar, iso);
    ok += SameAsDouble<short>(s, dims, T::Short, iso);
    ok += SameAsDouble<unsigned short>(s, dims, T::UnsignedShort, iso);
    ok += SameAsDouble<int>(s, dims, T::Int, iso);
    ok += SameAsDouble<unsigned int>(s, dims, T::UnsignedInt, iso);
    ok += SameAsDouble<long>(s, dims, T::Long, iso);
    ok += SameAsDouble<unsigned long>(s, dims, T::UnsignedLong, iso);
    ok += SameAsDouble<long long>(s, dims, T::LongLong, iso);
    ok += SameAsDouble<unsigned long long>(s, dims, T::UnsignedLongLong, iso);
    ok += SameAsDouble<float>(s, dims, T::Float, iso);
  }
  std::printf("scalar types equal to double: %d of 24\n", ok);
  SL_CHECK(ok == 24);
  // Extreme iso values for integer types: nothing, quietly.
  std::vector<unsigned char> uc(s.size(), 7);
  IsoGrid g = Grid(s, dims);
  g.Samples = uc.data();
  g.Type = T::UnsignedChar;
  const IsoMesh big = IsosurfaceMesh(g, { 1e30, -1e30, 300.0 }, Opt());
  SL_CHECK(big.Result.Ok && big.Triangles.empty());
  // Float threshold rounding: s >= iso exactly as in double.
  std::vector<float> f(s.size());
  std::vector<double> fd(s.size());
  for (std::size_t i = 0; i < s.size(); ++i)
  {
    f[i] = static_cast<float>(s[i] * 0.1 + 1e-3);
    fd[i] = f[i];
  }
  const double iso = static_cast<double>(f[100]) + 1e-12; // between two floats
  IsoGrid gf = Grid(fd, dims);
  const IsoMesh rd = IsosurfaceMesh(gf, { iso }, Opt());
  gf.Samples = f.data();
  gf.Type = T::Float;
  const IsoMesh rf = IsosurfaceMesh(gf, { iso }, Opt());
  SL_CHECK(rf.Triangles == rd.Triangles && rf.Points == rd.Points && !rd.Triangles.empty());

  // Multi-component: contour component 1 of 3.
  std::vector<double> three(3 * s.size(), NAN);
  for (std::size_t i = 0; i < s.size(); ++i)
    three[3 * i + 1] = s[i];
  IsoGrid g3 = Grid(three, dims);
  g3.NumberOfComponents = 3;
  g3.Component = 1;
  const IsoMesh m3 = IsosurfaceMesh(g3, { 60.5 }, Opt());
  const IsoMesh m1 = IsosurfaceMesh(Grid(s, dims), { 60.5 }, Opt());
  SL_CHECK(m3.Points == m1.Points && m3.Triangles == m1.Triangles && !m1.Triangles.empty());
  bool edgesTuples = m3.Edges.size() == m1.Edges.size();
  for (std::size_t i = 0; edgesTuples && i < m1.Edges.size(); ++i)
    edgesTuples = m3.Edges[i].A == m1.Edges[i].A && m3.Edges[i].B == m1.Edges[i].B;
  SL_CHECK(edgesTuples);
}

// Float input: the one-thread path counts pass 1 on bit masks (64 samples a
// word, SSE2 16 floats at a time), the threaded path on bytes, the double
// path on neither. All must agree, with non-finite samples, at row lengths
// around the word and vector sizes, and with a region inside the block.
void TestFloatPaths()
{
  const int sizes[][3] = { { 2, 3, 4 }, { 17, 5, 6 }, { 63, 4, 5 }, { 64, 3, 7 }, { 65, 4, 4 },
    { 130, 3, 5 }, { 200, 2, 3 } };
  int agree = 0, total = 0;
  for (const auto& d : sizes)
    for (int special = 0; special < 2; ++special)
    {
      const int dims[3] = { d[0], d[1], d[2] };
      std::vector<double> s = RandomField(dims, 11 + d[0], false);
      if (special)
      {
        std::mt19937 rng(d[0]);
        std::uniform_int_distribution<std::size_t> pick(0, s.size() - 1);
        const double specials[3] = { NAN, INFINITY, -INFINITY };
        for (int n = 0; n < 1 + static_cast<int>(s.size() / 20); ++n)
          s[pick(rng)] = specials[n % 3];
      }
      std::vector<float> f(s.size());
      for (std::size_t i = 0; i < s.size(); ++i)
      {
        f[i] = static_cast<float>(s[i]);
        s[i] = static_cast<double>(f[i]); // the reference sees the float values
      }
      for (int region = 0; region < 2; ++region)
      {
        IsoGrid gd = Grid(s, dims);
        if (region && dims[0] > 3)
        {
          gd.RegionMin[0] = 1;
          gd.RegionMax[0] = dims[0] - 2;
        }
        IsoGrid gf = gd;
        gf.Samples = f.data();
        gf.Type = sortlast::IsoScalarType::Float;
        IsoOptions seq = Opt(1);
        seq.MinSlabSamples = IsoOptions().MinSlabSamples;
        const IsoMesh ref = IsosurfaceMesh(gd, { 0.1 }, Opt(3));
        const IsoMesh one = IsosurfaceMesh(gf, { 0.1 }, seq);
        const IsoMesh par = IsosurfaceMesh(gf, { 0.1 }, Opt(3));
        ++total;
        agree += ref.Result.Ok && one.Result.Ok && par.Result.Ok && !ref.Triangles.empty() &&
          one.Points == ref.Points && one.Triangles == ref.Triangles && one.Normals == ref.Normals &&
          par.Points == ref.Points && par.Triangles == ref.Triangles &&
          (region || CrossedEdges(s, dims, 0.1) == std::int64_t(one.Points.size() / 3));
      }
    }
  std::printf("float paths: %d of %d agree\n", agree, total);
  SL_CHECK(agree == total);
}

void TestThreadsAndValues()
{
  const int dims[3] = { 40, 37, 83 };
  const std::vector<double> s = RandomField(dims, 9, true);
  const std::vector<double> values = { -0.5, 0.1, 0.6 };
  const IsoMesh one = IsosurfaceMesh(Grid(s, dims), values, Opt(1));
  for (int threads : { 2, 3, 8 })
  {
    const IsoMesh m = IsosurfaceMesh(Grid(s, dims), values, Opt(threads));
    SL_CHECK(m.Points == one.Points && m.Triangles == one.Triangles && m.Normals == one.Normals);
  }
  // Many values at once = one value at a time, concatenated.
  std::size_t pOff = 0, tOff = 0;
  bool same = true;
  for (std::size_t v = 0; v < values.size(); ++v)
  {
    const IsoMesh m = IsosurfaceMesh(Grid(s, dims), { values[v] }, Opt(2));
    same = same && one.Result.PointsPerValue[v] == std::int64_t(m.Points.size() / 3) &&
      one.Result.TrianglesPerValue[v] == std::int64_t(m.Triangles.size() / 3);
    for (std::size_t i = 0; same && i < m.Points.size(); ++i)
      same = m.Points[i] == one.Points[3 * pOff + i];
    for (std::size_t i = 0; same && i < m.Triangles.size(); ++i)
      same = m.Triangles[i] + std::int64_t(pOff) == one.Triangles[3 * tOff + i];
    pOff += m.Points.size() / 3;
    tOff += m.Triangles.size() / 3;
  }
  SL_CHECK(same);
  SL_CHECK(CheckTopology(one).Closed);

  // Progress: increasing, ends at 1, called on this thread; abort stops.
  std::vector<double> seen;
  IsoOptions o = Opt(2);
  o.Progress = [&](double f) {
    seen.push_back(f);
    return true;
  };
  IsosurfaceMesh(Grid(s, dims), values, o);
  bool increasing = seen.size() >= 4;
  for (std::size_t i = 1; i < seen.size(); ++i)
    increasing = increasing && seen[i] >= seen[i - 1];
  SL_CHECK(increasing && std::fabs(seen.back() - 1.0) < 1e-12);
  int calls = 0;
  o.Progress = [&](double) { return ++calls < 2; };
  const IsoMesh aborted = IsosurfaceMesh(Grid(s, dims), values, o);
  SL_CHECK(aborted.Result.Aborted && calls == 2);

  // A custom ParallelFor is used.
  int forCalls = 0;
  o.Progress = nullptr;
  o.ParallelFor = [&](std::size_t n, const std::function<void(std::size_t, std::size_t)>& body) {
    ++forCalls;
    body(0, n);
  };
  const IsoMesh custom = IsosurfaceMesh(Grid(s, dims), values, o);
  SL_CHECK(forCalls > 0 && custom.Triangles == one.Triangles);

  // 32-bit triangle ids: the same ids as the 64-bit ones, at 1 and 3 threads.
  for (int threads : { 1, 3 })
  {
    std::vector<double> pts;
    std::vector<float> nrm;
    std::vector<std::int32_t> tri32;
    std::vector<sortlast::IsoEdge> edges;
    const sortlast::IsoResult r32 = sortlast::Isosurface(Grid(s, dims), values, Opt(threads),
      [&](std::int64_t np, std::int64_t nt) {
        pts.resize(3 * np);
        nrm.resize(3 * np);
        edges.resize(np);
        tri32.assign(3 * nt, -1);
        sortlast::IsoBuffers b;
        b.PointsD = pts.data();
        b.Normals = nrm.data();
        b.Edges = edges.data();
        b.Triangles32 = tri32.data();
        return b;
      });
    tri32.resize(3 * r32.NumberOfTriangles); // the allocator got a capacity
    bool same32 = r32.Ok && tri32.size() == one.Triangles.size() && pts == one.Points && nrm == one.Normals;
    for (std::size_t i = 0; same32 && i < tri32.size(); ++i)
      same32 = std::int64_t(tri32[i]) == one.Triangles[i];
    SL_CHECK(same32);
  }

  // The default slab policy (this grid is one slab, run on the calling
  // thread: ParallelFor unused) gives the same surface.
  forCalls = 0;
  o.MinSlabSamples = IsoOptions().MinSlabSamples;
  const IsoMesh oneSlab = IsosurfaceMesh(Grid(s, dims), values, o);
  SL_CHECK(forCalls == 0 && oneSlab.Points == one.Points && oneSlab.Triangles == one.Triangles &&
    oneSlab.Normals == one.Normals);
}

} // namespace

int main()
{
  TestAllCases();
  TestRandomFields();
  TestNonFinite();
  TestIsoEqualsSamples();
  TestSmallGrids();
  TestTypes();
  TestThreadsAndValues();
  TestFloatPaths();
  return sortlast::test::Result();
}
