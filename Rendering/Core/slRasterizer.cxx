#include "slRasterizer.h"

#include "slRasterClip.h"
#include "slRasterSetup.h"
#include "slRasterShade.h"
#include "slRasterTransform.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <thread>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace sortlast
{

namespace
{
using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b)
{
  return std::chrono::duration<double, std::milli>(b - a).count();
}

template <class F>
void RunThreads(int n, F&& f)
{
  if (n <= 1)
  {
    f(0);
    return;
  }
  std::vector<std::thread> pool;
  pool.reserve(n - 1);
  for (int t = 1; t < n; ++t)
  {
    pool.emplace_back([&f, t]() { f(t); });
  }
  f(0);
  for (auto& th : pool)
  {
    th.join();
  }
}

struct PhongRecord
{
  float N[3][3];
  float P[3][3];
  float U[3]; // colour-table coordinates (meshes with a ColorTable)
  std::uint32_t Mesh;
};

struct VertexChunk
{
  std::size_t Mesh, Begin, End;
};

constexpr int MaxThreads = 63;
constexpr int LocalBits = 26;
constexpr std::uint32_t LocalMask = (1u << LocalBits) - 1;
constexpr std::uint32_t PhongFlag = 1u << 30;
constexpr std::uint32_t BackFlag = 1u << 31;

inline void Unpack(std::uint32_t c, float out[4])
{
  out[0] = static_cast<float>(c & 0xff);
  out[1] = static_cast<float>((c >> 8) & 0xff);
  out[2] = static_cast<float>((c >> 16) & 0xff);
  out[3] = static_cast<float>(c >> 24);
}

inline void FaceNormal(const float* p0, const float* p1, const float* p2, float n[3])
{
  const float a[3] = { p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2] };
  const float b[3] = { p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2] };
  n[0] = a[1] * b[2] - a[2] * b[1];
  n[1] = a[2] * b[0] - a[0] * b[2];
  n[2] = a[0] * b[1] - a[1] * b[0];
  const float l2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
  const float il = l2 > 0 ? 1.0f / std::sqrt(l2) : 0.0f;
  n[0] *= il;
  n[1] *= il;
  n[2] *= il;
}
} // namespace

struct Rasterizer::Internals
{
  RasterVertices V;
  std::vector<RasterMeshFrame> Frames;
  std::vector<RasterShadeMaterial> Materials;
  std::vector<char> UseFlat; // per mesh: lit per triangle
  RasterLighting Lighting;
  RasterLighting Unlit; // Complexity 0, for meshes with Lighting off
  const RasterLighting& LightingOf(std::size_t mesh) const
  {
    return this->Scene->Meshes[mesh].Lighting ? this->Lighting : this->Unlit;
  }

  struct ThreadData
  {
    // Setup records are binned by value: each band reads its triangles
    // sequentially (an index list into one array made the raster pass wait
    // on cache misses).
    std::vector<std::vector<SetupTriangle>> Bins;
    std::vector<PhongRecord> Phong;
    std::size_t Count = 0;
    std::size_t Rejected = 0, Clipped = 0, Culled = 0, Empty = 0;
  };
  std::vector<ThreadData> Threads;
  std::vector<std::uint32_t> Visibility; // Phong: (thread+1) << 26 | local, 0 = none
  std::vector<float> Bary;               // Phong: 2 per pixel

  // frame state
  const RasterScene* Scene = nullptr;
  RasterShading Shading = RasterShading::Gouraud;
  int Width = 0, Height = 0, BandHeight = 32, NumBands = 0;
  std::uint32_t* Counter = nullptr;
  ImageRGBAZ* Image = nullptr;

  void SetupRange(int t, std::size_t gbegin, std::size_t gend);
  void EmitTriangle(int t, std::size_t mesh, const std::int32_t fx[3], const std::int32_t fy[3],
    const float z[3], const float iw[3], const std::uint32_t rgba[3], const float* const n[3],
    const float* const p[3], const float* u);
  void RasterBand(int band);
  void ShadeBand(int band);
  template <int Mode, bool Count>
  void RasterTriangle(int t, const SetupTriangle& tri, int y0, int y1);
};

Rasterizer::Rasterizer()
  : Impl(new Internals)
{
}

Rasterizer::~Rasterizer() = default;

void Rasterizer::Internals::EmitTriangle(int t, std::size_t mesh, const std::int32_t fx[3],
  const std::int32_t fy[3], const float z[3], const float iw[3], const std::uint32_t rgba[3],
  const float* const n[3], const float* const p[3], const float* u)
{
  ThreadData& td = this->Threads[t];
  const RasterMesh& m = this->Scene->Meshes[mesh];
  SetupTriangle tri;
  int order[3];
  bool back = false;
  const SetupResult r =
    SetupFixed(fx, fy, this->Width, this->Height, m.BackfaceCulling, m.FrontfaceCulling, tri, order, back);
  if (r != SetupResult::Ok)
  {
    if (r == SetupResult::Empty)
    {
      ++td.Empty;
    }
    else
    {
      ++td.Culled;
    }
    return;
  }
  const float zo[3] = { z[order[0]], z[order[1]], z[order[2]] };
  for (int k = 0; k < 3; ++k)
  {
    tri.InvW[k] = iw[order[k]];
  }
  SetupDepthPlane(tri, zo);
  const bool flat = this->UseFlat[mesh] != 0;
  if (flat)
  {
    float fn[3];
    FaceNormal(p[0], p[1], p[2], fn);
    if (fn[2] < 0) // towards the viewer, as VTK's derivative normals
    {
      fn[0] = -fn[0];
      fn[1] = -fn[1];
      fn[2] = -fn[2];
    }
    const float c[3] = { (p[0][0] + p[1][0] + p[2][0]) / 3, (p[0][1] + p[1][1] + p[2][1]) / 3,
      (p[0][2] + p[1][2] + p[2][2]) / 3 };
    float a[4] = { 0, 0, 0, 0 };
    for (int k = 0; k < 3; ++k)
    {
      float u[4];
      Unpack(rgba[k], u);
      for (int j = 0; j < 4; ++j)
      {
        a[j] += u[j];
      }
    }
    const std::uint32_t base = static_cast<std::uint32_t>(a[0] / 3 + 0.5f) |
      (static_cast<std::uint32_t>(a[1] / 3 + 0.5f) << 8) |
      (static_cast<std::uint32_t>(a[2] / 3 + 0.5f) << 16) |
      (static_cast<std::uint32_t>(a[3] / 3 + 0.5f) << 24);
    const std::uint32_t lit = ShadePoint(this->LightingOf(mesh), this->Materials[mesh], fn, c, base);
    tri.Rgba[0] = tri.Rgba[1] = tri.Rgba[2] = lit;
    tri.Extra = 0;
  }
  else
  {
    for (int k = 0; k < 3; ++k)
    {
      tri.Rgba[k] = rgba[order[k]];
    }
    tri.Extra = back ? BackFlag : 0u;
    if (this->Shading == RasterShading::Phong && td.Phong.size() < LocalMask)
    {
      PhongRecord rec;
      for (int k = 0; k < 3; ++k)
      {
        for (int j = 0; j < 3; ++j)
        {
          rec.N[k][j] = n[order[k]][j];
          rec.P[k][j] = p[order[k]][j];
        }
      }
      for (int k = 0; k < 3; ++k)
      {
        rec.U[k] = u ? u[order[k]] : 0.0f;
      }
      rec.Mesh = static_cast<std::uint32_t>(mesh) | (back ? BackFlag : 0u);
      tri.Extra |= PhongFlag | (static_cast<std::uint32_t>(td.Phong.size()) & LocalMask);
      td.Phong.push_back(rec);
    }
  }
  ++td.Count;
  const int b0 = tri.MinY / this->BandHeight;
  const int b1 = tri.MaxY / this->BandHeight;
  for (int b = b0; b <= b1; ++b)
  {
    td.Bins[b].push_back(tri);
  }
}

void Rasterizer::Internals::SetupRange(int t, std::size_t gbegin, std::size_t gend)
{
  ThreadData& td = this->Threads[t];
  const RasterVertices& V = this->V;
  const RasterScene& scene = *this->Scene;
  const bool gouraud = this->Shading == RasterShading::Gouraud;
  for (std::size_t mi = 0; mi < scene.Meshes.size(); ++mi)
  {
    const RasterMesh& mesh = scene.Meshes[mi];
    const RasterMeshFrame& fr = this->Frames[mi];
    const std::size_t mb = fr.TriangleBase;
    const std::size_t me = mb + mesh.NumberOfTriangles;
    const std::size_t b = std::max(gbegin, mb);
    const std::size_t e = std::min(gend, me);
    if (b >= e)
    {
      continue;
    }
    if (fr.Rejected)
    {
      td.Rejected += e - b;
      continue;
    }
    const bool flat = this->UseFlat[mi] != 0;
    const bool useLit = gouraud && !flat;
    const std::uint32_t np = static_cast<std::uint32_t>(
      std::min<std::size_t>(mesh.NumberOfPoints, 0xffffffffu));
    const std::size_t vb = fr.VertexBase;
    const float* cu = (this->Shading == RasterShading::Phong && mesh.ColorTable && mesh.ColorTableSize > 0)
      ? mesh.ColorCoordinates
      : nullptr;
    for (std::size_t ti = b - mb; ti < e - mb; ++ti)
    {
      const std::uint32_t* ix = mesh.Triangles + 3 * ti;
      if (ix[0] >= np || ix[1] >= np || ix[2] >= np)
      {
        ++td.Culled;
        continue;
      }
      const std::size_t v[3] = { vb + ix[0], vb + ix[1], vb + ix[2] };
      const std::uint16_t o0 = V.Outcode[v[0]], o1 = V.Outcode[v[1]], o2 = V.Outcode[v[2]];
      const std::uint16_t oor = o0 | o1 | o2;
      if (oor & OutNaN)
      {
        ++td.Culled;
        continue;
      }
      if (o0 & o1 & o2 & OutRejectMask)
      {
        ++td.Rejected;
        continue;
      }
      std::uint32_t rgba[3];
      const float* n[3];
      const float* p[3];
      for (int k = 0; k < 3; ++k)
      {
        rgba[k] = useLit ? V.Lit[v[k]] : V.Rgba[v[k]];
        n[k] = &V.EyeNormal[3 * v[k]];
        p[k] = &V.EyePosition[3 * v[k]];
      }
      if ((oor & OutClipMask) == 0)
      {
        const std::int32_t fx[3] = { V.Fixed[2 * v[0]], V.Fixed[2 * v[1]], V.Fixed[2 * v[2]] };
        const std::int32_t fy[3] = { V.Fixed[2 * v[0] + 1], V.Fixed[2 * v[1] + 1],
          V.Fixed[2 * v[2] + 1] };
        const float z[3] = { V.WindowZ[v[0]], V.WindowZ[v[1]], V.WindowZ[v[2]] };
        const float iw[3] = { V.InvW[v[0]], V.InvW[v[1]], V.InvW[v[2]] };
        float u[3] = { 0, 0, 0 };
        if (cu)
        {
          u[0] = cu[ix[0]];
          u[1] = cu[ix[1]];
          u[2] = cu[ix[2]];
        }
        this->EmitTriangle(t, mi, fx, fy, z, iw, rgba, n, p, cu ? u : nullptr);
        continue;
      }
      // Slow path: clip against near / far / w / guard band.
      ++td.Clipped;
      ClipVertex poly[RasterMaxClipVertices];
      double cc0[4], cc1[4], cc2[4];
      TransformPoint(mesh, fr, ix[0], cc0);
      TransformPoint(mesh, fr, ix[1], cc1);
      TransformPoint(mesh, fr, ix[2], cc2);
      const int cn = ClipTriangle(cc0, cc1, cc2, oor & OutClipMask, this->Width, this->Height, poly);
      if (cn < 3)
      {
        ++td.Rejected;
        continue;
      }
      std::int32_t px[RasterMaxClipVertices], py[RasterMaxClipVertices];
      float pz[RasterMaxClipVertices], piw[RasterMaxClipVertices];
      std::uint32_t pc[RasterMaxClipVertices];
      float pn[RasterMaxClipVertices][3], pe[RasterMaxClipVertices][3], pu[RasterMaxClipVertices];
      float cf[3][4];
      for (int k = 0; k < 3; ++k)
      {
        Unpack(rgba[k], cf[k]);
      }
      for (int i = 0; i < cn; ++i)
      {
        const ClipVertex& cv = poly[i];
        if (cv.Original >= 0 && (V.Outcode[v[cv.Original]] & OutClipMask) == 0)
        {
          const std::size_t o = v[cv.Original];
          px[i] = V.Fixed[2 * o];
          py[i] = V.Fixed[2 * o + 1];
          pz[i] = V.WindowZ[o];
          piw[i] = V.InvW[o];
        }
        else
        {
          ClipToWindow(cv.C[0], cv.C[1], cv.C[2], cv.C[3], this->Width, this->Height, px[i], py[i],
            pz[i], piw[i]);
        }
        float c[4];
        for (int j = 0; j < 4; ++j)
        {
          c[j] = static_cast<float>(cv.B[0] * cf[0][j] + cv.B[1] * cf[1][j] + cv.B[2] * cf[2][j]);
          c[j] = c[j] < 0 ? 0 : (c[j] > 255 ? 255 : c[j]);
        }
        pc[i] = static_cast<std::uint32_t>(c[0] + 0.5f) | (static_cast<std::uint32_t>(c[1] + 0.5f) << 8) |
          (static_cast<std::uint32_t>(c[2] + 0.5f) << 16) |
          (static_cast<std::uint32_t>(c[3] + 0.5f) << 24);
        for (int j = 0; j < 3; ++j)
        {
          pn[i][j] = static_cast<float>(cv.B[0] * n[0][j] + cv.B[1] * n[1][j] + cv.B[2] * n[2][j]);
          pe[i][j] = static_cast<float>(cv.B[0] * p[0][j] + cv.B[1] * p[1][j] + cv.B[2] * p[2][j]);
        }
        pu[i] = cu ? static_cast<float>(cv.B[0] * cu[ix[0]] + cv.B[1] * cu[ix[1]] + cv.B[2] * cu[ix[2]])
                   : 0.0f;
      }
      for (int i = 1; i + 1 < cn; ++i)
      {
        const int s[3] = { 0, i, i + 1 };
        std::int32_t fx[3], fy[3];
        float z[3], iw[3], uu[3];
        const float* nn[3];
        const float* pp[3];
        std::uint32_t cc[3];
        for (int k = 0; k < 3; ++k)
        {
          fx[k] = px[s[k]];
          fy[k] = py[s[k]];
          z[k] = pz[s[k]];
          iw[k] = piw[s[k]];
          cc[k] = pc[s[k]];
          nn[k] = pn[s[k]];
          uu[k] = pu[s[k]];
          // Flat shading uses the original face (centroid and normal).
          pp[k] = flat ? p[k] : pe[s[k]];
        }
        this->EmitTriangle(t, mi, fx, fy, z, iw, cc, nn, pp, cu ? uu : nullptr);
      }
    }
  }
}

template <int Mode, bool Count>
void Rasterizer::Internals::RasterTriangle(int t, const SetupTriangle& tri, int y0, int y1)
{
  // Mode 0: flat colour, 1: interpolated colour, 2: Phong visibility buffer
  // (+ interpolated base colour).
  const int x0 = tri.MinX, x1 = tri.MaxX;
  const std::int64_t cx = static_cast<std::int64_t>(x0) * RasterSubpixelScale + RasterSubpixelScale / 2;
  const std::int64_t cy = static_cast<std::int64_t>(y0) * RasterSubpixelScale + RasterSubpixelScale / 2;
  std::int64_t e[3], sx[3], sy[3], bias[3];
  for (int k = 0; k < 3; ++k)
  {
    const int a = k == 2 ? 0 : k + 1;
    const int b = k == 0 ? 2 : k - 1;
    const std::int64_t dx = static_cast<std::int64_t>(tri.X[b]) - tri.X[a];
    const std::int64_t dy = static_cast<std::int64_t>(tri.Y[b]) - tri.Y[a];
    // top-left edges (dy < 0, or dy == 0 and dx < 0) keep their centres: bias 0,
    // others -1; branch-free (the winding makes this unpredictable)
    bias[k] = -static_cast<std::int64_t>(static_cast<int>(dy > 0) | (static_cast<int>(dy == 0) & static_cast<int>(dx > 0)));
    e[k] = dx * (cy - tri.Y[a]) - dy * (cx - tri.X[a]) + bias[k];
    sx[k] = -dy * RasterSubpixelScale;
    sy[k] = dx * RasterSubpixelScale;
  }
  const float invA = tri.InvArea;
  const float dzdx = tri.DzDx;
#if defined(__SSE2__)
  auto unpack = [](std::uint32_t c) {
    const __m128i z = _mm_setzero_si128();
    const __m128i b = _mm_cvtsi32_si128(static_cast<int>(c));
    return _mm_cvtepi32_ps(_mm_unpacklo_epi16(_mm_unpacklo_epi8(b, z), z));
  };
  const __m128 u0 = unpack(tri.Rgba[0]);
  const __m128 vd1 = _mm_sub_ps(unpack(tri.Rgba[1]), u0), vd2 = _mm_sub_ps(unpack(tri.Rgba[2]), u0);
  const __m128 vc0 = _mm_add_ps(u0, _mm_set1_ps(0.5f));
  const __m128 v255 = _mm_set1_ps(255.0f);
#else
  float c0[4] = { 0, 0, 0, 0 }, d1[4] = { 0, 0, 0, 0 }, d2[4] = { 0, 0, 0, 0 };
  if (Mode != 0)
  {
    float c1[4], c2[4];
    Unpack(tri.Rgba[0], c0);
    Unpack(tri.Rgba[1], c1);
    Unpack(tri.Rgba[2], c2);
    for (int j = 0; j < 4; ++j)
    {
      d1[j] = c1[j] - c0[j];
      d2[j] = c2[j] - c0[j];
      c0[j] += 0.5f;
    }
  }
#endif
  const float iw0 = tri.InvW[0], iw1 = tri.InvW[1], iw2 = tri.InvW[2];
  const std::uint32_t vis = ((static_cast<std::uint32_t>(t) + 1) << LocalBits) | (tri.Extra & LocalMask);
  const int W = this->Width;
  const bool phongFrame = this->Shading == RasterShading::Phong;
  std::uint8_t* color = this->Image->Color.data();
  float* depth = this->Image->Depth.data();
  // Screen-linear colours when 1/w varies by under 0.5 % over the triangle
  // (small or screen-parallel triangles): no per-pixel division.
  const float wmin = std::min(iw0, std::min(iw1, iw2)), wmax = std::max(iw0, std::max(iw1, iw2));
  const bool linear = wmax <= wmin * 1.005f;
  // One covered fragment at (x, y) with edge values f1, f2 (biased).
  auto fragment = [&](int x, int y, std::int64_t f1, std::int64_t f2) {
    const std::size_t i = static_cast<std::size_t>(y) * W + x;
    if (Count)
    {
      ++this->Counter[i];
    }
    const float z = std::min(1.0f,
      std::max(0.0f,
        tri.ZOrigin + tri.DzDy * static_cast<float>(y - tri.MinY) + dzdx * static_cast<float>(x - x0)));
    if (!(z <= depth[i]))
    {
      return;
    }
    depth[i] = z;
    if (Mode != 2 && phongFrame)
    {
      this->Visibility[i] = 0; // a lit-already triangle now owns the pixel
    }
    if (Mode == 0)
    {
      std::memcpy(color + 4 * i, &tri.Rgba[0], 4);
      return;
    }
    const float w1 = static_cast<float>(f1 - bias[1]) * invA;
    const float w2 = static_cast<float>(f2 - bias[2]) * invA;
    float b1 = w1, b2 = w2;
    if (!linear)
    {
      const float w0 = 1.0f - w1 - w2;
      const float q0 = w0 * iw0, q1 = w1 * iw1, q2 = w2 * iw2;
      const float sc = 1.0f / (q0 + q1 + q2);
      b1 = q1 * sc;
      b2 = q2 * sc;
    }
#if defined(__SSE2__)
    const __m128 v = _mm_add_ps(
      vc0, _mm_add_ps(_mm_mul_ps(_mm_set1_ps(b1), vd1), _mm_mul_ps(_mm_set1_ps(b2), vd2)));
    const __m128i q = _mm_cvttps_epi32(_mm_min_ps(_mm_max_ps(v, _mm_setzero_ps()), v255));
    const __m128i p16 = _mm_packs_epi32(q, q);
    const int packed = _mm_cvtsi128_si32(_mm_packus_epi16(p16, p16));
    std::memcpy(color + 4 * i, &packed, 4);
#else
    std::uint8_t* px = color + 4 * i;
    for (int k = 0; k < 4; ++k)
    {
      float v = c0[k] + b1 * d1[k] + b2 * d2[k];
      v = v < 0 ? 0 : (v > 255.0f ? 255.0f : v);
      px[k] = static_cast<std::uint8_t>(v);
    }
#endif
    if (Mode == 2)
    {
      this->Visibility[i] = vis;
      this->Bary[2 * i] = b1;
      this->Bary[2 * i + 1] = b2;
    }
  };

  if (x0 == x1 && y0 == y1)
  {
    // One pixel centre in the box (most sub-pixel triangles)
    if ((e[0] | e[1] | e[2]) >= 0)
    {
      fragment(x0, y0, e[1], e[2]);
    }
    return;
  }
  if (x1 - x0 < 8 && y1 - y0 < 8)
  {
    // Small triangle: one 64-bit coverage mask for the whole box (8 bits a
    // row), then one iteration per covered pixel.
    std::uint64_t mask = 0;
#if defined(__SSE2__)
    const std::int32_t ex0 = std::min(tri.X[0], std::min(tri.X[1], tri.X[2]));
    const std::int32_t ex1 = std::max(tri.X[0], std::max(tri.X[1], tri.X[2]));
    const std::int32_t ey0 = std::min(tri.Y[0], std::min(tri.Y[1], tri.Y[2]));
    const std::int32_t ey1 = std::max(tri.Y[0], std::max(tri.Y[1], tri.Y[2]));
    if (ex1 - ex0 < 16 * RasterSubpixelScale && ey1 - ey0 < 16 * RasterSubpixelScale)
    {
      // Vertices within 16 pixels: every edge value in the box fits 26 bits,
      // so 4 pixels at a time in 32-bit lanes (sign bit = outside).
      __m128i vs[3], vstep4[3];
      for (int k = 0; k < 3; ++k)
      {
        const std::int32_t sxk = static_cast<std::int32_t>(sx[k]);
        vs[k] = _mm_set_epi32(3 * sxk, 2 * sxk, sxk, 0);
        vstep4[k] = _mm_set1_epi32(4 * sxk);
      }
      const std::uint32_t wmask = (1u << (x1 - x0 + 1)) - 1u;
      for (int y = y0; y <= y1; ++y)
      {
        const std::int64_t r = y - y0;
        __m128i l[3], h[3];
        for (int k = 0; k < 3; ++k)
        {
          l[k] = _mm_add_epi32(_mm_set1_epi32(static_cast<std::int32_t>(e[k] + r * sy[k])), vs[k]);
          h[k] = _mm_add_epi32(l[k], vstep4[k]);
        }
        const __m128i lo = _mm_or_si128(_mm_or_si128(l[0], l[1]), l[2]);
        const __m128i hi = _mm_or_si128(_mm_or_si128(h[0], h[1]), h[2]);
        const std::uint32_t out = static_cast<std::uint32_t>(_mm_movemask_ps(_mm_castsi128_ps(lo))) |
          (static_cast<std::uint32_t>(_mm_movemask_ps(_mm_castsi128_ps(hi))) << 4);
        mask |= static_cast<std::uint64_t>(~out & wmask) << (8 * r);
      }
    }
    else
#endif
    {
      std::int64_t r0 = e[0], r1 = e[1], r2 = e[2];
      for (int y = y0; y <= y1; ++y)
      {
        std::int64_t a0 = r0, a1 = r1, a2 = r2;
        const int sh = 8 * (y - y0);
        for (int x = x0; x <= x1; ++x)
        {
          mask |= (static_cast<std::uint64_t>(~(a0 | a1 | a2)) >> 63) << (sh + x - x0);
          a0 += sx[0];
          a1 += sx[1];
          a2 += sx[2];
        }
        r0 += sy[0];
        r1 += sy[1];
        r2 += sy[2];
      }
    }
    while (mask)
    {
      const int j = __builtin_ctzll(mask);
      mask &= mask - 1;
      const int dxp = j & 7, dyp = j >> 3;
      fragment(x0 + dxp, y0 + dyp, e[1] + dxp * sx[1] + dyp * sy[1], e[2] + dxp * sx[2] + dyp * sy[2]);
    }
    return;
  }
  for (int y = y0; y <= y1; ++y)
  {
    // Coverage of up to 64 pixels at a time as a bit mask (no branch per
    // pixel), then one iteration per covered pixel.
    for (int xs = x0; xs <= x1; xs += 64)
    {
      const int n = std::min(64, x1 - xs + 1);
      const std::int64_t off = static_cast<std::int64_t>(xs - x0);
      const std::int64_t s0 = e[0] + off * sx[0], s1 = e[1] + off * sx[1], s2 = e[2] + off * sx[2];
      std::uint64_t mask = 0;
      {
        std::int64_t a0 = s0, a1 = s1, a2 = s2;
        for (int j = 0; j < n; ++j)
        {
          mask |= (static_cast<std::uint64_t>(~(a0 | a1 | a2)) >> 63) << j;
          a0 += sx[0];
          a1 += sx[1];
          a2 += sx[2];
        }
      }
      while (mask)
      {
        const int j = __builtin_ctzll(mask);
        mask &= mask - 1;
        fragment(xs + j, y, s1 + j * sx[1], s2 + j * sx[2]);
      }
    }
    e[0] += sy[0];
    e[1] += sy[1];
    e[2] += sy[2];
  }
}

void Rasterizer::Internals::RasterBand(int band)
{
  const int y0 = band * this->BandHeight;
  const int y1 = std::min(this->Height, y0 + this->BandHeight) - 1;
  const std::size_t p0 = static_cast<std::size_t>(y0) * this->Width;
  const std::size_t p1 = static_cast<std::size_t>(y1 + 1) * this->Width;
  std::memset(this->Image->Color.data() + 4 * p0, 0, 4 * (p1 - p0));
  std::fill(this->Image->Depth.begin() + p0, this->Image->Depth.begin() + p1, 1.0f);
  const bool phong = this->Shading == RasterShading::Phong;
  if (phong)
  {
    std::fill(this->Visibility.begin() + p0, this->Visibility.begin() + p1, 0u);
  }
  for (std::size_t t = 0; t < this->Threads.size(); ++t)
  {
    const ThreadData& td = this->Threads[t];
    for (const SetupTriangle& tri : td.Bins[band])
    {
      const int ya = std::max(y0, static_cast<int>(tri.MinY));
      const int yb = std::min(y1, static_cast<int>(tri.MaxY));
      const bool flatTri = tri.Rgba[0] == tri.Rgba[1] && tri.Rgba[1] == tri.Rgba[2];
      const int mode = (phong && (tri.Extra & PhongFlag)) ? 2 : (flatTri ? 0 : 1);
      if (this->Counter)
      {
        if (mode == 0)
          this->RasterTriangle<0, true>(static_cast<int>(t), tri, ya, yb);
        else if (mode == 1)
          this->RasterTriangle<1, true>(static_cast<int>(t), tri, ya, yb);
        else
          this->RasterTriangle<2, true>(static_cast<int>(t), tri, ya, yb);
      }
      else
      {
        if (mode == 0)
          this->RasterTriangle<0, false>(static_cast<int>(t), tri, ya, yb);
        else if (mode == 1)
          this->RasterTriangle<1, false>(static_cast<int>(t), tri, ya, yb);
        else
          this->RasterTriangle<2, false>(static_cast<int>(t), tri, ya, yb);
      }
    }
  }
}


void Rasterizer::Internals::ShadeBand(int band)
{
  const int y0 = band * this->BandHeight;
  const int y1 = std::min(this->Height, y0 + this->BandHeight);
  const std::size_t p0 = static_cast<std::size_t>(y0) * this->Width;
  const std::size_t p1 = static_cast<std::size_t>(y1) * this->Width;
  std::uint8_t* color = this->Image->Color.data();
  for (std::size_t i = p0; i < p1; ++i)
  {
    const std::uint32_t vis = this->Visibility[i];
    if (vis == 0)
    {
      continue;
    }
    const ThreadData& td = this->Threads[(vis >> LocalBits) - 1];
    const std::uint32_t local = vis & LocalMask;
    const PhongRecord& rec = td.Phong[local];
    const float b1 = this->Bary[2 * i], b2 = this->Bary[2 * i + 1];
    const float b0 = 1.0f - b1 - b2;
    float n[3], p[3];
    for (int j = 0; j < 3; ++j)
    {
      n[j] = b0 * rec.N[0][j] + b1 * rec.N[1][j] + b2 * rec.N[2][j];
      p[j] = b0 * rec.P[0][j] + b1 * rec.P[1][j] + b2 * rec.P[2][j];
    }
    const float l2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
    float il = l2 > 0 ? 1.0f / std::sqrt(l2) : 0.0f;
    // The raster pass left the interpolated base colour in the pixel; with a
    // colour table the interpolated coordinate picks the colour instead.
    std::uint32_t base;
    std::memcpy(&base, color + 4 * i, 4);
    const RasterMesh& mesh = this->Scene->Meshes[rec.Mesh & ~BackFlag];
    if (mesh.ColorTable && mesh.ColorTableSize > 0 && mesh.ColorCoordinates)
    {
      const float u = b0 * rec.U[0] + b1 * rec.U[1] + b2 * rec.U[2];
      const int n = mesh.ColorTableSize;
      int k = static_cast<int>(u * n);
      k = u < 0 ? 0 : (k >= n ? n - 1 : k);
      std::memcpy(&base, mesh.ColorTable + 4 * k, 4);
    }
    // Two-sided lighting: a back face (clockwise in the window) gets -n.
    if (rec.Mesh & BackFlag)
    {
      il = -il;
    }
    n[0] *= il;
    n[1] *= il;
    n[2] *= il;
    const std::uint32_t c =
      ShadePoint(this->LightingOf(rec.Mesh & ~BackFlag), this->Materials[rec.Mesh & ~BackFlag], n, p, base);
    std::memcpy(color + 4 * i, &c, 4);
  }
}

bool Rasterizer::Render(const RasterScene& scene, const RasterOptions& options, ImageRGBAZ& image,
  RasterStats* stats, std::string* error)
{
  const auto tStart = Clock::now();
  RasterStats st;
  Internals& I = *this->Impl;
  auto fail = [&](const char* msg) {
    if (error)
    {
      *error = msg;
    }
    return false;
  };
  if (scene.Width < 0 || scene.Height < 0)
  {
    return fail("negative image size");
  }
  if (scene.Width > RasterMaxViewport || scene.Height > RasterMaxViewport)
  {
    return fail("image larger than 16384 pixels on a side (fixed-point range)");
  }
  for (const RasterMesh& m : scene.Meshes)
  {
    if (m.NumberOfTriangles > 0 && (!m.Triangles || (!m.PointsFloat && !m.PointsDouble)))
    {
      return fail("a mesh has triangles but no points or indices");
    }
    st.TrianglesSubmitted += m.NumberOfTriangles;
  }
  image.Resize(scene.Width, scene.Height);
  if (scene.Width == 0 || scene.Height == 0)
  {
    st.TotalMs = Ms(tStart, Clock::now());
    if (stats)
    {
      *stats = st;
    }
    return true;
  }
  int nt = options.NumberOfThreads > 0 ? options.NumberOfThreads
                                       : static_cast<int>(std::thread::hardware_concurrency());
  nt = std::max(1, std::min(nt, MaxThreads));
  st.Threads = nt;
  I.Scene = &scene;
  I.Shading = options.Shading;
  I.Width = scene.Width;
  I.Height = scene.Height;
  I.BandHeight = std::max(1, options.BandHeight);
  I.NumBands = (scene.Height + I.BandHeight - 1) / I.BandHeight;
  I.Counter = options.CoverageCounter;
  I.Image = &image;

  // ---- transform
  const auto t0 = Clock::now();
  const std::size_t nm = scene.Meshes.size();
  I.Frames.resize(nm);
  I.Materials.resize(nm);
  I.UseFlat.resize(nm);
  std::size_t nv = 0, ntri = 0;
  std::vector<VertexChunk> chunks;
  const std::size_t chunk = 16384;
  for (std::size_t m = 0; m < nm; ++m)
  {
    const RasterMesh& mesh = scene.Meshes[m];
    RasterMeshFrame& fr = I.Frames[m];
    PrepareMesh(mesh, scene.Camera, fr);
    fr.VertexBase = nv;
    fr.TriangleBase = ntri;
    nv += mesh.NumberOfPoints;
    ntri += mesh.NumberOfTriangles;
    PrepareShadeMaterial(mesh, I.Materials[m]);
    I.UseFlat[m] = (options.Shading == RasterShading::Flat || !mesh.Normals) ? 1 : 0;
    if (fr.Rejected || mesh.NumberOfTriangles == 0)
    {
      continue;
    }
    for (std::size_t b = 0; b < mesh.NumberOfPoints; b += chunk)
    {
      chunks.push_back({ m, b, std::min(mesh.NumberOfPoints, b + chunk) });
    }
  }
  PrepareLighting(scene, I.Lighting);
  I.V.Resize(nv);
  {
    std::atomic<std::size_t> next(0);
    RunThreads(std::min<int>(nt, static_cast<int>(std::max<std::size_t>(1, chunks.size()))), [&](int) {
      for (std::size_t c; (c = next.fetch_add(1)) < chunks.size();)
      {
        const VertexChunk& k = chunks[c];
        TransformVertices(scene.Meshes[k.Mesh], I.Frames[k.Mesh], scene.Width, scene.Height, k.Begin,
          k.End, I.V);
      }
    });
  }
  const auto t1 = Clock::now();
  st.TransformMs = Ms(t0, t1);

  // ---- per-vertex lighting (Gouraud)
  if (options.Shading == RasterShading::Gouraud)
  {
    std::atomic<std::size_t> next(0);
    const bool parallel = scene.Camera.Parallel;
    RunThreads(std::min<int>(nt, static_cast<int>(std::max<std::size_t>(1, chunks.size()))), [&](int) {
      for (std::size_t c; (c = next.fetch_add(1)) < chunks.size();)
      {
        const VertexChunk& k = chunks[c];
        if (I.UseFlat[k.Mesh])
        {
          continue;
        }
        const RasterShadeMaterial& mat = I.Materials[k.Mesh];
        const RasterLighting& lighting = I.LightingOf(k.Mesh);
        const std::size_t base = I.Frames[k.Mesh].VertexBase;
        for (std::size_t i = base + k.Begin; i < base + k.End; ++i)
        {
          const float* p = &I.V.EyePosition[3 * i];
          float n[3] = { I.V.EyeNormal[3 * i], I.V.EyeNormal[3 * i + 1], I.V.EyeNormal[3 * i + 2] };
          // Two-sided lighting per vertex: the normal is turned towards the viewer.
          const float facing = parallel ? n[2] : -(n[0] * p[0] + n[1] * p[1] + n[2] * p[2]);
          if (facing < 0)
          {
            n[0] = -n[0];
            n[1] = -n[1];
            n[2] = -n[2];
          }
          I.V.Lit[i] = ShadePoint(lighting, mat, n, p, I.V.Rgba[i]);
        }
      }
    });
  }
  const auto t2 = Clock::now();
  st.ShadeMs = Ms(t1, t2);

  // ---- setup + binning: contiguous triangle ranges keep submission order
  I.Threads.resize(nt);
  for (auto& td : I.Threads)
  {
    td.Count = 0;
    td.Phong.clear();
    td.Bins.resize(I.NumBands);
    for (auto& b : td.Bins)
    {
      b.clear();
    }
    td.Rejected = td.Clipped = td.Culled = td.Empty = 0;
  }
  RunThreads(nt, [&](int t) {
    const std::size_t b = ntri * t / nt, e = ntri * (t + 1) / nt;
    I.SetupRange(t, b, e);
  });
  const auto t3 = Clock::now();
  st.SetupMs = Ms(t2, t3);
  for (const auto& td : I.Threads)
  {
    st.TrianglesRejected += td.Rejected;
    st.TrianglesClipped += td.Clipped;
    st.TrianglesCulled += td.Culled;
    st.TrianglesEmpty += td.Empty;
    st.TrianglesRasterized += td.Count;
  }

  // ---- raster
  if (options.Shading == RasterShading::Phong)
  {
    I.Visibility.resize(image.NumberOfPixels());
    I.Bary.resize(2 * image.NumberOfPixels());
  }
  {
    std::atomic<int> next(0);
    RunThreads(std::min(nt, I.NumBands), [&](int) {
      for (int b; (b = next.fetch_add(1)) < I.NumBands;)
      {
        I.RasterBand(b);
      }
    });
  }
  const auto t4 = Clock::now();
  st.RasterMs = Ms(t3, t4);

  // ---- deferred per-pixel lighting (Phong)
  if (options.Shading == RasterShading::Phong)
  {
    std::atomic<int> next(0);
    RunThreads(std::min(nt, I.NumBands), [&](int) {
      for (int b; (b = next.fetch_add(1)) < I.NumBands;)
      {
        I.ShadeBand(b);
      }
    });
    st.ShadeMs += Ms(t4, Clock::now());
  }
  st.TotalMs = Ms(tStart, Clock::now());
  I.Scene = nullptr;
  I.Image = nullptr;
  if (stats)
  {
    *stats = st;
  }
  return true;
}

} // namespace sortlast
