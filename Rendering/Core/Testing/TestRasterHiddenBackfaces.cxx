// Back faces of closed convex surfaces culled as hidden
// (RasterMesh::ClosedConvex, RasterOptions::CullHiddenBackfaces).
//
// 1. IsClosedConvexSurface against meshes whose answer is known by
//    construction: icospheres and a box (true; the box's faces are coplanar
//    pairs), two spheres in one mesh, a degenerate extra triangle (true);
//    reversed winding, a missing triangle, a dented sphere, a flat two-sided
//    sheet, a NaN point, an index out of range, a seam of duplicated points
//    (false).
// 2. The image: 60 overlapping icospheres in one mesh (float points, as VTK
//    data), seen from 4 directions, flat / Gouraud / Phong, 1 and 2 threads,
//    culling on against off (every triangle drawn). The depth buffers must
//    be identical. Colours may differ only where a back face had reached the
//    nearest depth exactly (a tie on a silhouette, which the drawing order
//    decided: GL_LEQUAL let a later back face win; culled, the front face
//    shows): such pixels are found independently by rendering the back faces
//    alone. On must have culled (else the comparison proves nothing).
// 3. Frames where the back faces can be seen are not culled: the eye inside
//    a sphere (the box crosses the near plane), and a mirroring model
//    matrix (the winding on screen flips): identical images, nothing culled.
#include "TestRasterCommon.h"
#include "slCheck.h"
#include "slClosedSurface.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>

using namespace sortlast;

namespace
{
RasterMesh MeshOf(const std::vector<double>& p, const std::vector<std::uint32_t>& t)
{
  RasterMesh m;
  m.PointsDouble = p.data();
  m.NumberOfPoints = p.size() / 3;
  m.Triangles = t.data();
  m.NumberOfTriangles = t.size() / 3;
  return m;
}

void TestClassification()
{
  const rtest::Mesh s = rtest::Icosphere(2);
  SL_CHECK(IsClosedConvexSurface(rtest::MakeMesh(s)));
  SL_CHECK(IsClosedConvexSurface(rtest::MakeMesh(rtest::Icosphere(0))));

  // a box: 8 corners, 12 triangles wound outward (coplanar pairs)
  const std::vector<double> box = { 0, 0, 0, 2, 0, 0, 2, 1, 0, 0, 1, 0, 0, 0, 3, 2, 0, 3, 2, 1, 3, 0, 1, 3 };
  const std::vector<std::uint32_t> boxT = { 0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4, 2, 3, 7,
    2, 7, 6, 1, 2, 6, 1, 6, 5, 0, 4, 7, 0, 7, 3 };
  SL_CHECK(IsClosedConvexSurface(MeshOf(box, boxT)));

  // reversed winding: closed, but wound inward
  std::vector<std::uint32_t> rev = s.T;
  for (std::size_t i = 0; i < rev.size(); i += 3)
  {
    std::swap(rev[i + 1], rev[i + 2]);
  }
  SL_CHECK(!IsClosedConvexSurface(MeshOf(s.P, rev)));
  // one triangle missing: open
  std::vector<std::uint32_t> open(s.T.begin() + 3, s.T.end());
  SL_CHECK(!IsClosedConvexSurface(MeshOf(s.P, open)));
  // two spheres in one mesh (the second moved and scaled), and a triangle
  // with a repeated index added (no area: ignored)
  std::vector<double> two = s.P;
  std::vector<std::uint32_t> twoT = s.T;
  const std::uint32_t base = static_cast<std::uint32_t>(s.P.size() / 3);
  for (std::size_t i = 0; i < s.P.size(); ++i)
  {
    two.push_back(0.5 * s.P[i] + (i % 3 == 0 ? 3.0 : 0.0));
  }
  for (std::uint32_t v : s.T)
  {
    twoT.push_back(v + base);
  }
  twoT.insert(twoT.end(), { 0, 0, 1 });
  SL_CHECK(IsClosedConvexSurface(MeshOf(two, twoT)));
  // the same two spheres, triangles last to first and points renumbered at
  // random (components met in another order than their lowest points)
  {
    std::mt19937 g(3);
    const std::size_t n = two.size() / 3;
    std::vector<std::uint32_t> perm(n);
    for (std::size_t i = 0; i < n; ++i)
    {
      perm[i] = static_cast<std::uint32_t>(i);
    }
    std::shuffle(perm.begin(), perm.end(), g);
    std::vector<double> pp(two.size());
    for (std::size_t i = 0; i < n; ++i)
    {
      for (int k = 0; k < 3; ++k)
      {
        pp[3 * perm[i] + k] = two[3 * i + k];
      }
    }
    std::vector<std::uint32_t> pt;
    for (std::size_t t = twoT.size() / 3; t-- > 0;)
    {
      pt.insert(pt.end(), { perm[twoT[3 * t]], perm[twoT[3 * t + 1]], perm[twoT[3 * t + 2]] });
    }
    SL_CHECK(IsClosedConvexSurface(MeshOf(pp, pt)));
  }
  // a dent: one vertex pulled towards the centre (closed, not convex)
  std::vector<double> dent = s.P;
  for (int k = 0; k < 3; ++k)
  {
    dent[3 * 5 + k] *= 0.7;
  }
  SL_CHECK(!IsClosedConvexSurface(MeshOf(dent, s.T)));
  // a flat two-sided sheet: closed, no volume
  const std::vector<double> sheet = { 0, 0, 0, 1, 0, 0, 0, 1, 0 };
  SL_CHECK(!IsClosedConvexSurface(MeshOf(sheet, { 0, 1, 2, 0, 2, 1 })));
  // a NaN point, an index out of range
  std::vector<double> nan = s.P;
  nan[7] = std::numeric_limits<double>::quiet_NaN();
  SL_CHECK(!IsClosedConvexSurface(MeshOf(nan, s.T)));
  std::vector<std::uint32_t> bad = s.T;
  bad[4] = base;
  SL_CHECK(!IsClosedConvexSurface(MeshOf(s.P, bad)));
  // a seam: vertex 0 duplicated for the triangles after the first 5 using it
  std::vector<double> seam = s.P;
  seam.insert(seam.end(), { s.P[0], s.P[1], s.P[2] });
  std::vector<std::uint32_t> seamT = s.T;
  int uses = 0;
  for (std::uint32_t& v : seamT)
  {
    if (v == 0 && ++uses > 3)
    {
      v = base;
    }
  }
  SL_CHECK(!IsClosedConvexSurface(MeshOf(seam, seamT)));
  // empty
  SL_CHECK(!IsClosedConvexSurface(RasterMesh()));
}

struct Spheres
{
  std::vector<float> P, N;
  std::vector<std::uint8_t> C;
  std::vector<std::uint32_t> T;
};

Spheres MakeSpheres(int count, std::mt19937& rng)
{
  Spheres out;
  const rtest::Mesh unit = rtest::Icosphere(2);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int i = 0; i < count; ++i)
  {
    const double c[3] = { 1.6 * U(rng), 1.6 * U(rng), 1.6 * U(rng) };
    const double r = 0.25 + 0.15 * U(rng); // they overlap
    const std::uint32_t base = static_cast<std::uint32_t>(out.P.size() / 3);
    const std::uint8_t rgb[3] = { static_cast<std::uint8_t>(rng() % 256), static_cast<std::uint8_t>(rng() % 256),
      static_cast<std::uint8_t>(rng() % 256) };
    for (std::size_t v = 0; v < unit.P.size() / 3; ++v)
    {
      for (int k = 0; k < 3; ++k)
      {
        out.P.push_back(static_cast<float>(c[k] + r * unit.P[3 * v + k]));
        out.N.push_back(static_cast<float>(unit.P[3 * v + k]));
      }
      out.C.insert(out.C.end(), { rgb[0], rgb[1], rgb[2], 255 });
    }
    for (std::uint32_t v : unit.T)
    {
      out.T.push_back(base + v);
    }
  }
  return out;
}

RasterScene SceneOf(const Spheres& sp, const double eye[3], int w, int h)
{
  RasterScene s = rtest::LookAtOriginScene(w, h, eye, 45, 0.05, 20);
  RasterMesh m;
  m.PointsFloat = sp.P.data();
  m.NumberOfPoints = sp.P.size() / 3;
  m.Triangles = sp.T.data();
  m.NumberOfTriangles = sp.T.size() / 3;
  m.Normals = sp.N.data();
  m.Colors = sp.C.data();
  m.Material.Specular = 0.4;
  m.Material.SpecularPower = 20;
  m.ClosedConvex = IsClosedConvexSurface(m);
  s.Meshes.push_back(m);
  s.Lights.push_back(RasterLight());
  return s;
}

struct Compared
{
  std::size_t Covered = 0, DepthDiffer = 0, ColourDiffer = 0, ColourDifferNoTie = 0, Ties = 0;
};

// on against off, with the back faces alone as the tie reference
Compared Compare(const ImageRGBAZ& on, const ImageRGBAZ& off, const ImageRGBAZ& backOnly)
{
  Compared c;
  for (std::size_t i = 0; i < off.NumberOfPixels(); ++i)
  {
    c.Covered += off.Depth[i] < 1.0f ? 1 : 0;
    c.DepthDiffer += on.Depth[i] != off.Depth[i] ? 1 : 0;
    const bool tie = off.Depth[i] < 1.0f && backOnly.Depth[i] == off.Depth[i];
    c.Ties += tie ? 1 : 0;
    const bool differ = std::memcmp(&on.Color[4 * i], &off.Color[4 * i], 4) != 0;
    c.ColourDiffer += differ ? 1 : 0;
    c.ColourDifferNoTie += (differ && !tie) ? 1 : 0;
  }
  return c;
}

void TestImages()
{
  std::mt19937 rng(11);
  const Spheres sp = MakeSpheres(60, rng);
  const int w = 320, h = 240;
  const double eyes[4][3] = { { 0.3, 0.5, 7.0 }, { 6.0, 1.0, 2.0 }, { -2.0, -5.5, 3.0 }, { 0.1, 6.5, -2.5 } };
  int cases = 0;
  std::size_t ties = 0, differ = 0;
  for (const auto& eye : eyes)
  {
    const RasterScene s = SceneOf(sp, eye, w, h);
    SL_CHECK(s.Meshes[0].ClosedConvex);
    RasterScene back = s;
    back.Meshes[0].FrontfaceCulling = true; // the back faces alone (never auto-culled)
    for (RasterShading sh : { RasterShading::Flat, RasterShading::Gouraud, RasterShading::Phong })
    {
      for (int threads : { 1, 2 })
      {
        RasterOptions o;
        o.Shading = sh;
        o.NumberOfThreads = threads;
        ImageRGBAZ on, off, bo;
        RasterStats son, soff;
        SL_CHECK(Rasterizer().Render(s, o, on, &son));
        RasterOptions oo = o;
        oo.CullHiddenBackfaces = false;
        SL_CHECK(Rasterizer().Render(s, oo, off, &soff));
        SL_CHECK(Rasterizer().Render(back, oo, bo));
        const Compared c = Compare(on, off, bo);
        SL_CHECK(son.MeshesBackfacesHidden == 1 && soff.MeshesBackfacesHidden == 0);
        // about half the triangles face away; off culls none of them
        SL_CHECK(son.TrianglesCulled > 2 * s.Meshes[0].NumberOfTriangles / 5);
        SL_CHECK(soff.TrianglesCulled < s.Meshes[0].NumberOfTriangles / 50);
        SL_CHECK(c.Covered > static_cast<std::size_t>(w * h / 10));
        SL_CHECK(c.DepthDiffer == 0);
        SL_CHECK(c.ColourDifferNoTie == 0);
        SL_CHECK(c.ColourDiffer * 1000 <= c.Covered); // a few silhouette pixels at most
        if (c.DepthDiffer || c.ColourDifferNoTie)
        {
          std::printf("  eye (%g %g %g) shading %d threads %d: depth differs %zu, colour differs %zu (%zu not at a "
                      "tie)\n",
            eye[0], eye[1], eye[2], static_cast<int>(sh), threads, c.DepthDiffer, c.ColourDiffer,
            c.ColourDifferNoTie);
        }
        ties += c.Ties;
        differ += c.ColourDiffer;
        ++cases;
      }
    }
  }
  std::printf("TestImages: %d frames, %zu tied silhouette pixels, %zu of them differ\n", cases, ties, differ);
}

void TestNotHidden()
{
  std::mt19937 rng(5);
  const Spheres sp = MakeSpheres(30, rng);
  const int w = 160, h = 120;
  // the eye at a sphere's centre: its box crosses the near plane, its back
  // faces are what the eye sees
  const std::size_t nv = rtest::Icosphere(2).P.size() / 3; // the first sphere's points
  double inside[3] = { 0, 0, 0 };
  for (std::size_t v = 0; v < nv; ++v)
  {
    for (int k = 0; k < 3; ++k)
    {
      inside[k] += sp.P[3 * v + k] / static_cast<double>(nv);
    }
  }
  RasterScene a = SceneOf(sp, inside, w, h);
  // a mirroring model matrix, from far away
  const double far[3] = { 0.5, 0.5, 8.0 };
  RasterScene b = SceneOf(sp, far, w, h);
  b.Meshes[0].Matrix[0] = -1;
  for (RasterScene* s : { &a, &b })
  {
    SL_CHECK(s->Meshes[0].ClosedConvex);
    for (RasterShading sh : { RasterShading::Flat, RasterShading::Gouraud })
    {
      RasterOptions o;
      o.Shading = sh;
      o.NumberOfThreads = 2;
      ImageRGBAZ on, off;
      RasterStats son;
      SL_CHECK(Rasterizer().Render(*s, o, on, &son));
      o.CullHiddenBackfaces = false;
      SL_CHECK(Rasterizer().Render(*s, o, off));
      SL_CHECK(son.MeshesBackfacesHidden == 0);
      SL_CHECK(on.Color == off.Color && on.Depth == off.Depth);
      std::size_t covered = 0;
      for (float d : off.Depth)
      {
        covered += d < 1.0f ? 1 : 0;
      }
      SL_CHECK(covered > static_cast<std::size_t>(w * h / 20));
    }
  }
}
} // namespace

int main()
{
  TestClassification();
  TestImages();
  TestNotHidden();
  return sortlast::test::Result();
}
