// Isosurface core: accuracy against analytic surfaces, precision far from the
// origin, direction matrices, and pieces with ghost layers vs the serial run.
// - sphere (off-grid centre) and torus, distance fields, N = 33, 65, 129:
//   max vertex distance to the true surface / spacing (small and shrinking
//   with the spacing), area within 1% of 4 pi R^2 / 4 pi^2 R r, normals
//   within a few degrees of the analytic ones;
// - origin 1e7, spacing 1e-2: the same relative error as at the origin;
// - rotated + scaled direction matrix: same error, normals rotated;
// - 2x2x2 / 3x1x2 pieces, each given one ghost layer: the union of the
//   pieces' triangles (as coordinate triples) is exactly the serial set, and
//   the normals at each point are bitwise those of the serial run.
#include "TestIsosurfaceCommon.h"
#include "slCheck.h"

#include <cstdio>
#include <map>
#include <set>

using namespace isotest;
using sortlast::IsoGrid;
using sortlast::IsoOptions;
using sortlast::IsosurfaceMesh;

namespace
{

struct Shape
{
  int Kind; // 0 sphere, 1 torus
  double C[3];
  double R, r;
  double F(const double p[3]) const
  {
    const double x = p[0] - C[0], y = p[1] - C[1], z = p[2] - C[2];
    if (Kind == 0)
      return std::sqrt(x * x + y * y + z * z);
    const double rho = std::sqrt(x * x + y * y) - R;
    return std::sqrt(rho * rho + z * z);
  }
  double Iso() const { return Kind == 0 ? R : r; }
  double Area() const { return Kind == 0 ? 4 * M_PI * R * R : 4 * M_PI * M_PI * R * r; }
  // Outward unit normal (away from the centre / the tube's core).
  void Normal(const double p[3], double n[3]) const
  {
    double x = p[0] - C[0], y = p[1] - C[1], z = p[2] - C[2];
    if (Kind == 1)
    {
      const double rho = std::sqrt(x * x + y * y);
      x -= R * x / rho;
      y -= R * y / rho;
    }
    const double l = std::sqrt(x * x + y * y + z * z);
    n[0] = x / l;
    n[1] = y / l;
    n[2] = z / l;
  }
};

// Samples world = A * index + b at every vertex of an n^3 grid.
std::vector<double> Sample(const Shape& s, int n, const double A[12])
{
  std::vector<double> v(static_cast<std::size_t>(n) * n * n);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
      {
        const double q[3] = { A[0] * i + A[1] * j + A[2] * k + A[3], A[4] * i + A[5] * j + A[6] * k + A[7],
          A[8] * i + A[9] * j + A[10] * k + A[11] };
        v[(static_cast<std::size_t>(k) * n + j) * n + i] = s.F(q);
      }
  return v;
}

struct Accuracy
{
  double MaxError; // in units of the spacing
  double AreaRatio;
  double MinNormalDot;
  bool Closed;
};

Accuracy Measure(const Shape& s, int n, const double A[12], double h)
{
  const std::vector<double> v = Sample(s, n, A);
  const int dims[3] = { n, n, n };
  IsoGrid g = Grid(v, dims);
  std::copy(A, A + 12, g.IndexToWorld);
  IsoOptions o;
  o.ComputeNormals = true;
  o.NumberOfThreads = 2;
  const IsoMesh m = IsosurfaceMesh(g, { s.Iso() }, o);
  Accuracy a;
  a.MaxError = 0;
  a.MinNormalDot = 1;
  for (std::size_t p = 0; p < m.Points.size() / 3; ++p)
  {
    const double* q = &m.Points[3 * p];
    a.MaxError = std::max(a.MaxError, std::fabs(s.F(q) - s.Iso()) / h);
    double nn[3];
    s.Normal(q, nn);
    // -grad of a distance field points inward.
    const double d = -(nn[0] * m.Normals[3 * p] + nn[1] * m.Normals[3 * p + 1] + nn[2] * m.Normals[3 * p + 2]);
    a.MinNormalDot = std::min(a.MinNormalDot, d);
  }
  a.AreaRatio = TotalArea(m) / s.Area();
  const Topology t = CheckTopology(m);
  a.Closed = t.Closed && !t.Degenerate && !m.Triangles.empty();
  return a;
}

void Translation(double A[12], double h, double o0, double o1, double o2)
{
  const double a[12] = { h, 0, 0, o0, 0, h, 0, o1, 0, 0, h, o2 };
  std::copy(a, a + 12, A);
}

void TestAnalytic()
{
  const Shape shapes[2] = { { 0, { 0.013, -0.021, 0.007 }, 0.7, 0 }, { 1, { 0.011, 0.017, -0.013 }, 0.6, 0.25 } };
  for (const Shape& s : shapes)
  {
    double prevErr = 1e9, prevArea = 1e9;
    for (int n : { 33, 65, 129 })
    {
      const double h = 2.0 / (n - 1);
      double A[12];
      Translation(A, h, -1, -1, -1);
      const Accuracy a = Measure(s, n, A, h);
      std::printf("%s n=%d h=%.4f: max error %.4f h, area ratio %.5f, min normal dot %.5f, closed %d\n",
        s.Kind ? "torus" : "sphere", n, h, a.MaxError, a.AreaRatio, a.MinNormalDot, a.Closed);
      SL_CHECK(a.Closed);
      // Second order: the error in spacings halves with the spacing.
      SL_CHECK(a.MaxError < 0.05);
      SL_CHECK(a.MaxError < 0.6 * prevErr);
      SL_CHECK(std::fabs(a.AreaRatio - 1) < 0.01);
      SL_CHECK(std::fabs(a.AreaRatio - 1) < prevArea + 1e-4);
      SL_CHECK(a.MinNormalDot > (n >= 65 ? 0.995 : 0.98));
      prevErr = a.MaxError;
      prevArea = std::fabs(a.AreaRatio - 1);
    }
  }
}

void TestFarAndRotated()
{
  const Shape near = { 0, { 0.253, 0.247, 0.251 }, 0.2, 0 };
  double A[12];
  Translation(A, 0.01, 0, 0, 0);
  const Accuracy a0 = Measure(near, 51, A, 0.01);
  Shape far = near;
  for (double& c : far.C)
    c += 1e7;
  Translation(A, 0.01, 1e7, 1e7, 1e7);
  const Accuracy a1 = Measure(far, 51, A, 0.01);
  std::printf("origin 0: error %.5f h, area %.5f; origin 1e7: error %.5f h, area %.5f\n", a0.MaxError, a0.AreaRatio,
    a1.MaxError, a1.AreaRatio);
  SL_CHECK(a1.Closed && a0.Closed);
  SL_CHECK(std::fabs(a1.MaxError - a0.MaxError) < 1e-5);
  SL_CHECK(std::fabs(a1.AreaRatio - a0.AreaRatio) < 1e-6);
  SL_CHECK(a1.MinNormalDot > 0.99);

  // Direction: rotation by 30 degrees about z then the y and z axes swapped
  // (a reflection), anisotropic spacing.
  const double c = std::cos(M_PI / 6), s = std::sin(M_PI / 6);
  const double R[9] = { c, -s, 0, 0, 0, 1, s, c, 0 };
  const double sp[3] = { 0.031, 0.029, 0.033 };
  double B[12];
  for (int r = 0; r < 3; ++r)
  {
    for (int k = 0; k < 3; ++k)
      B[4 * r + k] = R[3 * r + k] * sp[k];
    B[4 * r + 3] = -0.9 * (R[3 * r] + R[3 * r + 1] + R[3 * r + 2]);
  }
  const Shape ball = { 0, { 0.02, -0.03, 0.01 }, 0.6, 0 };
  const Accuracy ar = Measure(ball, 61, B, 0.029);
  std::printf("rotated/reflected grid: error %.5f h, area %.5f, normal dot %.5f\n", ar.MaxError, ar.AreaRatio,
    ar.MinNormalDot);
  SL_CHECK(ar.Closed && ar.MaxError < 0.03 && std::fabs(ar.AreaRatio - 1) < 0.01 && ar.MinNormalDot > 0.99);
}

using Tri = std::array<std::array<double, 3>, 3>;

Tri Canonical(const IsoMesh& m, std::size_t t)
{
  Tri r;
  for (int k = 0; k < 3; ++k)
    for (int d = 0; d < 3; ++d)
      r[k][d] = m.Points[3 * m.Triangles[3 * t + k] + d];
  // Rotate so the smallest vertex comes first (keeps the winding).
  int f = 0;
  for (int k = 1; k < 3; ++k)
    if (r[k] < r[f])
      f = k;
  return { r[f], r[(f + 1) % 3], r[(f + 2) % 3] };
}

void TestPieces()
{
  const Shape s = { 1, { 0.011, 0.017, -0.013 }, 0.55, 0.3 };
  const int n = 40;
  const double h = 2.0 / (n - 1);
  double A[12];
  Translation(A, h, -1, -1, -1);
  const std::vector<double> v = Sample(s, n, A);
  const int dims[3] = { n, n, n };
  IsoGrid g = Grid(v, dims);
  std::copy(A, A + 12, g.IndexToWorld);
  IsoOptions o;
  o.ComputeNormals = true;
  o.NumberOfThreads = 1;
  const IsoMesh serial = IsosurfaceMesh(g, { s.Iso(), s.Iso() * 0.5 }, o);
  std::multiset<Tri> ref;
  std::map<std::array<double, 3>, std::array<float, 3>> refNormals;
  for (std::size_t t = 0; t < serial.Triangles.size() / 3; ++t)
    ref.insert(Canonical(serial, t));
  for (std::size_t p = 0; p < serial.Points.size() / 3; ++p)
    refNormals[{ serial.Points[3 * p], serial.Points[3 * p + 1], serial.Points[3 * p + 2] }] = {
      serial.Normals[3 * p], serial.Normals[3 * p + 1], serial.Normals[3 * p + 2] };

  const int splits[2][3] = { { 2, 2, 2 }, { 3, 1, 2 } };
  for (const auto& sp : splits)
  {
    std::multiset<Tri> got;
    int normalMismatch = 0, missingPoint = 0;
    for (int a = 0; a < sp[0]; ++a)
      for (int b = 0; b < sp[1]; ++b)
        for (int c = 0; c < sp[2]; ++c)
        {
          // Piece vertex box (cells split, shared planes), grown by one ghost layer.
          const int id[3] = { a, b, c };
          int lo[3], hi[3], glo[3], ghi[3];
          for (int d = 0; d < 3; ++d)
          {
            lo[d] = (n - 1) * id[d] / sp[d];
            hi[d] = (n - 1) * (id[d] + 1) / sp[d];
            glo[d] = std::max(0, lo[d] - 1);
            ghi[d] = std::min(n - 1, hi[d] + 1);
          }
          const int bd[3] = { ghi[0] - glo[0] + 1, ghi[1] - glo[1] + 1, ghi[2] - glo[2] + 1 };
          std::vector<double> block(static_cast<std::size_t>(bd[0]) * bd[1] * bd[2]);
          for (int k = 0; k < bd[2]; ++k)
            for (int j = 0; j < bd[1]; ++j)
              for (int i = 0; i < bd[0]; ++i)
                block[(static_cast<std::size_t>(k) * bd[1] + j) * bd[0] + i] =
                  v[(static_cast<std::size_t>(k + glo[2]) * n + j + glo[1]) * n + i + glo[0]];
          IsoGrid pg = Grid(block, bd);
          std::copy(A, A + 12, pg.IndexToWorld);
          for (int d = 0; d < 3; ++d)
          {
            pg.RegionMin[d] = lo[d] - glo[d];
            pg.RegionMax[d] = hi[d] - glo[d];
            pg.IndexOffset[d] = glo[d];
          }
          const IsoMesh m = IsosurfaceMesh(pg, { s.Iso(), s.Iso() * 0.5 }, o);
          for (std::size_t t = 0; t < m.Triangles.size() / 3; ++t)
            got.insert(Canonical(m, t));
          for (std::size_t p = 0; p < m.Points.size() / 3; ++p)
          {
            auto it = refNormals.find({ m.Points[3 * p], m.Points[3 * p + 1], m.Points[3 * p + 2] });
            if (it == refNormals.end())
              ++missingPoint;
            else if (it->second[0] != m.Normals[3 * p] || it->second[1] != m.Normals[3 * p + 1] ||
              it->second[2] != m.Normals[3 * p + 2])
              ++normalMismatch;
          }
        }
    std::printf("pieces %dx%dx%d: %zu triangles (serial %zu), equal %d, points not in serial %d, normals differing %d\n",
      sp[0], sp[1], sp[2], got.size(), ref.size(), got == ref, missingPoint, normalMismatch);
    SL_CHECK(got == ref);
    SL_CHECK(missingPoint == 0);
    SL_CHECK(normalMismatch == 0);
  }
}

} // namespace

int main()
{
  TestAnalytic();
  TestFarAndRotated();
  TestPieces();
  return sortlast::test::Result();
}
