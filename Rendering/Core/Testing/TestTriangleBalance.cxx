// Load balancing core (slTriangleBalance): against brute-force references.
// - PlanBalance: for random counts, every rank ends with floor/ceil(T/P), and
//   what r sends to q is what q expects from r.
// - BalanceTriangles at P = 1..8 (threads, rendezvous sends so a deadlocking
//   protocol deadlocks here too): the ranks' outputs, concatenated in rank
//   order, equal the inputs concatenated in rank order, byte for byte.
// - FlattenScene: world points = M p computed here directly, normals parallel
//   to the inverse transpose, bad indices dropped.
// - A balanced scene rasterizes like the original (same rasterizer).
#include "slCheck.h"
#include "slCommunicator.h"
#include "slRasterizer.h"
#include "slTriangleBalance.h"

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

using namespace sortlast;

namespace
{
TriangleSoup RandomSoup(std::mt19937& g, std::size_t n, int materials)
{
  TriangleSoup s;
  for (int m = 0; m < materials; ++m)
  {
    SoupMaterial mat;
    mat.Material.Diffuse = 0.1 * m;
    mat.Color[0] = static_cast<std::uint8_t>(m);
    mat.HasColors = m % 2;
    s.Materials.push_back(mat);
  }
  for (std::size_t t = 0; t < n; ++t)
  {
    for (int k = 0; k < 9; ++k)
    {
      s.Points.push_back(static_cast<double>(g()) / 7.0);
      s.Normals.push_back(static_cast<float>(g() % 100));
    }
    for (int k = 0; k < 12; ++k)
    {
      s.Colors.push_back(static_cast<std::uint8_t>(g()));
    }
    s.Material.push_back(materials ? g() % materials : 0);
  }
  return s;
}

// Per-triangle record with its material resolved, for order-exact comparison.
std::vector<double> Resolve(const TriangleSoup& s)
{
  std::vector<double> r;
  for (std::size_t t = 0; t < s.Size(); ++t)
  {
    r.insert(r.end(), s.Points.begin() + 9 * t, s.Points.begin() + 9 * t + 9);
    r.insert(r.end(), s.Normals.begin() + 9 * t, s.Normals.begin() + 9 * t + 9);
    r.insert(r.end(), s.Colors.begin() + 12 * t, s.Colors.begin() + 12 * t + 12);
    const SoupMaterial& m = s.Materials[s.Material[t]];
    r.push_back(m.Material.Diffuse);
    r.push_back(m.Color[0]);
    r.push_back(m.HasColors);
  }
  return r;
}
}

int main()
{
  std::mt19937 g(42);

  // PlanBalance against the definition.
  for (int trial = 0; trial < 300; ++trial)
  {
    const int P = 1 + g() % 9;
    std::vector<std::uint64_t> counts(P);
    std::uint64_t T = 0;
    for (auto& c : counts)
    {
      c = (g() % 3 == 0) ? 0 : g() % 50;
      T += c;
    }
    std::vector<std::vector<std::uint64_t>> sent(P, std::vector<std::uint64_t>(P, 0));
    bool ok = true;
    for (int r = 0; r < P; ++r)
    {
      const BalancePlan plan = PlanBalance(counts, r);
      std::uint64_t after = plan.KeepCount, out = plan.KeepCount;
      for (const auto& s : plan.Sends)
      {
        sent[r][s.Peer] += s.Count;
        out += s.Count;
        ok = ok && s.First + s.Count <= counts[r];
      }
      for (const auto& s : plan.Receives)
      {
        after += s.Count;
      }
      ok = ok && out == counts[r] && (after == T / P || after == T / P + 1) && plan.Total == T;
    }
    for (int r = 0; r < P; ++r)
    {
      for (const auto& s : PlanBalance(counts, r).Receives)
      {
        ok = ok && sent[s.Peer][r] == s.Count;
      }
    }
    SL_CHECK(ok);
  }

  // BalanceTriangles over threads, exact against the concatenation.
  for (int P = 1; P <= 8; ++P)
  {
    for (int trial = 0; trial < 3; ++trial)
    {
      std::vector<TriangleSoup> in(P), out(P);
      std::vector<double> expected;
      for (int r = 0; r < P; ++r)
      {
        const std::size_t n = (trial == 2 && r != P - 1) ? 0 : g() % 200; // trial 2: one rank holds all
        in[r] = RandomSoup(g, n, 1 + r % 3);
        const std::vector<double> part = Resolve(in[r]);
        expected.insert(expected.end(), part.begin(), part.end());
      }
      ThreadCommunicatorGroup group(P, true);
      std::vector<int> okRank(P, 0);
      std::vector<BalanceStats> st(P);
      group.Run([&](Communicator& c) {
        okRank[c.Rank()] = BalanceTriangles(c, in[c.Rank()], out[c.Rank()], &st[c.Rank()]);
      });
      std::vector<double> got;
      std::size_t total = 0, lo = ~std::size_t(0), hi = 0;
      bool allOk = true;
      for (int r = 0; r < P; ++r)
      {
        const std::vector<double> part = Resolve(out[r]);
        got.insert(got.end(), part.begin(), part.end());
        total += out[r].Size();
        lo = std::min(lo, out[r].Size());
        hi = std::max(hi, out[r].Size());
        allOk = allOk && okRank[r] && st[r].TrianglesAfter == out[r].Size();
      }
      SL_CHECK(allOk);
      SL_CHECK(got == expected);
      SL_CHECK(hi - lo <= 1);
      SL_CHECK(group.PendingMessages() == 0);
    }
  }

  // FlattenScene: transform, normals, dropped triangles.
  {
    const float pts[9] = { 0, 0, 0, 1, 0, 0, 0, 1, 0 };
    const float nrm[9] = { 1, 1, 0, 1, 1, 0, 1, 1, 0 };
    const std::uint32_t tris[6] = { 0, 1, 2, 0, 1, 7 };
    RasterScene scene;
    RasterMesh mesh;
    mesh.PointsFloat = pts;
    mesh.NumberOfPoints = 3;
    mesh.Triangles = tris;
    mesh.NumberOfTriangles = 2;
    mesh.Normals = nrm;
    const double M[16] = { 2, 0, 0, 1e7, 0, 3, 0, -5, 0, 0, 1, 0.5, 0, 0, 0, 1 };
    std::memcpy(mesh.Matrix, M, sizeof(M));
    scene.Meshes.push_back(mesh);
    const TriangleSoup s = FlattenScene(scene);
    SL_CHECK(s.Size() == 1); // index 7 is out of range
    bool exact = true;
    for (int v = 0; v < 3; ++v)
    {
      for (int r = 0; r < 3; ++r)
      {
        double x = M[4 * r + 3];
        for (int k = 0; k < 3; ++k)
        {
          x += M[4 * r + k] * pts[3 * v + k];
        }
        exact = exact && s.Points[3 * v + r] == x;
      }
    }
    SL_CHECK(exact);
    // Inverse transpose of diag(2,3,1) applied to (1,1,0) is (1/2, 1/3, 0).
    const double nx = s.Normals[0], ny = s.Normals[1];
    SL_CHECK_NEAR(ny / nx, (1.0 / 3.0) / (1.0 / 2.0), 1e-6);
    SL_CHECK(s.Materials.size() == 1 && s.Materials[0].HasNormals == 1);
  }

  // Rasterizing the balanced scene (P = 1) gives the original's image.
  {
    std::vector<float> pts;
    std::vector<std::uint32_t> tris;
    for (int i = 0; i < 40; ++i)
    {
      for (int k = 0; k < 3; ++k)
      {
        pts.push_back(static_cast<float>(std::sin(i * 1.3 + k) * 0.8));
        pts.push_back(static_cast<float>(std::cos(i * 0.7 + 2 * k) * 0.8));
        pts.push_back(static_cast<float>(-0.1 * k - 0.01 * i));
        tris.push_back(3 * i + k);
      }
    }
    RasterScene scene;
    scene.Width = 97;
    scene.Height = 61;
    RasterMesh mesh;
    mesh.PointsFloat = pts.data();
    mesh.NumberOfPoints = pts.size() / 3;
    mesh.Triangles = tris.data();
    mesh.NumberOfTriangles = tris.size() / 3;
    mesh.Color[0] = 200;
    const double M[16] = { 1, 0, 0, 0.05, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1 };
    std::memcpy(mesh.Matrix, M, sizeof(M));
    scene.Meshes.push_back(mesh);
    // Camera at z = 3 looking down -z; OpenGL-style perspective.
    double* V = scene.Camera.View;
    const double view[16] = { 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, -3, 0, 0, 0, 1 };
    std::memcpy(V, view, sizeof(view));
    const double n = 1, f = 5, t = 0.6, r = t * 97.0 / 61.0;
    const double proj[16] = { n / r, 0, 0, 0, 0, n / t, 0, 0, 0, 0, -(f + n) / (f - n),
      -2 * f * n / (f - n), 0, 0, -1, 0 };
    std::memcpy(scene.Camera.Projection, proj, sizeof(proj));
    scene.Camera.Position[2] = 3;

    BalancedSceneStorage storage;
    const TriangleSoup soup = FlattenScene(scene);
    const RasterScene balanced = BuildBalancedScene(soup, scene, storage);
    Rasterizer raster;
    RasterOptions options;
    ImageRGBAZ a, b;
    SL_CHECK(raster.Render(scene, options, a));
    SL_CHECK(raster.Render(balanced, options, b));
    std::size_t differ = 0;
    for (std::size_t i = 0; i < a.NumberOfPixels(); ++i)
    {
      differ += a.Depth[i] != b.Depth[i] && std::fabs(a.Depth[i] - b.Depth[i]) > 1e-6f;
    }
    SL_CHECK(a.CountActivePixels() > 300); // about 8% of the image is covered

    SL_CHECK(differ <= a.NumberOfPixels() / 200); // edge pixels may flip under rounding
  }
  return sortlast::test::Result();
}
