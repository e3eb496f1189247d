// The AVX-512 vertex shader must round exactly like ShadePoint: no fused
// multiply-add (before every include, so inlining is not blocked).
#pragma GCC optimize("fp-contract=off")

#include "slRasterShade.h"

#include <cmath>

#if defined(__GNUC__) && defined(__x86_64__)
#define SL_SHADE_AVX512 1
#include <immintrin.h>
#endif

namespace sortlast
{

void PrepareLighting(const RasterScene& scene, RasterLighting& lighting)
{
  lighting.Direction.clear();
  lighting.Color.clear();
  const double* V = scene.Camera.View;
  for (const RasterLight& l : scene.Lights)
  {
    double d[3] = { 0, 0, -1 };
    if (l.Type != RasterLightType::Headlight)
    {
      double w[3] = { l.FocalPoint[0] - l.Position[0], l.FocalPoint[1] - l.Position[1],
        l.FocalPoint[2] - l.Position[2] };
      if (l.Type == RasterLightType::SceneLight)
      {
        for (int i = 0; i < 3; ++i)
        {
          d[i] = V[4 * i] * w[0] + V[4 * i + 1] * w[1] + V[4 * i + 2] * w[2];
        }
      }
      else
      {
        d[0] = w[0];
        d[1] = w[1];
        d[2] = w[2];
      }
      const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      if (!(len > 0) || !std::isfinite(len))
      {
        continue; // a light without a direction lights nothing
      }
      for (double& c : d)
      {
        c /= len;
      }
    }
    for (int i = 0; i < 3; ++i)
    {
      lighting.Direction.push_back(static_cast<float>(d[i]));
      lighting.Color.push_back(static_cast<float>(l.Color[i] * l.Intensity));
    }
  }
  const int n = lighting.NumberOfLights();
  if (n == 0)
  {
    lighting.Complexity = 0;
  }
  else if (n == 1 && scene.Lights.size() == 1 && scene.Lights[0].Type == RasterLightType::Headlight &&
    scene.Lights[0].Intensity == 1.0)
  {
    lighting.Complexity = 1;
  }
  else
  {
    lighting.Complexity = 2;
  }
}

void PrepareShadeMaterial(const RasterMesh& mesh, RasterShadeMaterial& m)
{
  const RasterMaterial& p = mesh.Material;
  m.Ambient = static_cast<float>(p.Ambient);
  m.Diffuse = static_cast<float>(p.Diffuse);
  m.Specular = static_cast<float>(p.Specular);
  m.Power = static_cast<float>(p.SpecularPower);
  m.Opacity = static_cast<float>(p.Opacity);
  m.VertexColors = mesh.Colors != nullptr;
  const float s = 1.0f / 255.0f;
  for (int k = 0; k < 3; ++k)
  {
    // Without per-point colours the mesh's one colour (Color) is the
    // material's colour as the adapter filled it; AmbientColor/DiffuseColor
    // scale it (both default to white).
    m.AmbientColor[k] = static_cast<float>(p.Ambient * p.AmbientColor[k]) * (mesh.Color[k] * s);
    m.DiffuseColor[k] = static_cast<float>(p.Diffuse * p.DiffuseColor[k]) * (mesh.Color[k] * s);
    m.SpecularColor[k] = static_cast<float>(p.Specular * p.SpecularColor[k]);
  }
  if (!m.VertexColors)
  {
    m.Opacity *= mesh.Color[3] * s;
  }
}

namespace
{
inline void ShadeVerticesScalar(const RasterLighting& L, const RasterShadeMaterial& m, bool parallel,
  const float* eyePosition, const float* eyeNormal, const std::uint32_t* rgba, std::uint32_t* lit,
  std::size_t begin, std::size_t end)
{
  for (std::size_t i = begin; i < end; ++i)
  {
    const float* p = eyePosition + 3 * i;
    float n[3] = { eyeNormal[3 * i], eyeNormal[3 * i + 1], eyeNormal[3 * i + 2] };
    // Two-sided lighting per vertex: the normal is turned towards the viewer.
    const float facing = parallel ? n[2] : -(n[0] * p[0] + n[1] * p[1] + n[2] * p[2]);
    if (facing < 0)
    {
      n[0] = -n[0];
      n[1] = -n[1];
      n[2] = -n[2];
    }
    lit[i] = ShadePoint(L, m, n, p, rgba[i]);
  }
}

#if SL_SHADE_AVX512
#define SL_SHADE_TARGET __attribute__((target("avx2,avx512f,avx512vl,avx512dq,avx512bw")))

SL_SHADE_TARGET inline __m512 Select(__mmask16 k, __m512 a, __m512 b) // k ? a : b
{
  return _mm512_mask_mov_ps(b, k, a);
}

// RasterPow, lane by lane, the same operations in the same order.
SL_SHADE_TARGET __m512 Pow16(__m512 x, float p)
{
  const __m512 zero = _mm512_setzero_ps(), one = _mm512_set1_ps(1.0f);
  const __mmask16 pos = _mm512_cmp_ps_mask(x, zero, _CMP_GT_OQ);
  const __m512i bits = _mm512_castps_si512(x);
  const __m512i e = _mm512_sub_epi32(_mm512_and_si512(_mm512_srli_epi32(bits, 23), _mm512_set1_epi32(0xff)),
    _mm512_set1_epi32(127));
  const __m512 mm = _mm512_castsi512_ps(
    _mm512_or_si512(_mm512_and_si512(bits, _mm512_set1_epi32(0x007fffff)), _mm512_set1_epi32(0x3f800000)));
  const __m512 t = _mm512_div_ps(_mm512_sub_ps(mm, one), _mm512_add_ps(mm, one));
  const __m512 t2 = _mm512_mul_ps(t, t);
  __m512 poly = _mm512_add_ps(_mm512_set1_ps(0.4121985831111324f), _mm512_mul_ps(t2, _mm512_set1_ps(0.3205988979753252f)));
  poly = _mm512_add_ps(_mm512_set1_ps(0.5770780163555854f), _mm512_mul_ps(t2, poly));
  poly = _mm512_add_ps(_mm512_set1_ps(0.9617966939259756f), _mm512_mul_ps(t2, poly));
  poly = _mm512_add_ps(_mm512_set1_ps(2.8853900817779268f), _mm512_mul_ps(t2, poly));
  const __m512 lg = _mm512_add_ps(_mm512_cvtepi32_ps(e), _mm512_mul_ps(t, poly));
  __m512 y = _mm512_mul_ps(_mm512_set1_ps(p), lg);
  const __mmask16 under = _mm512_cmp_ps_mask(y, _mm512_set1_ps(-126.0f), _CMP_LT_OQ);
  y = Select(_mm512_cmp_ps_mask(y, zero, _CMP_GT_OQ), zero, y);
  __m512 fi = _mm512_cvtepi32_ps(_mm512_cvttps_epi32(y));
  fi = Select(_mm512_cmp_ps_mask(fi, y, _CMP_GT_OQ), _mm512_sub_ps(fi, one), fi);
  const __m512 f = _mm512_sub_ps(y, fi);
  __m512 ef = _mm512_add_ps(_mm512_set1_ps(0.0013333558146428f), _mm512_mul_ps(f, _mm512_set1_ps(0.0001540353039338f)));
  ef = _mm512_add_ps(_mm512_set1_ps(0.0096181291076285f), _mm512_mul_ps(f, ef));
  ef = _mm512_add_ps(_mm512_set1_ps(0.0555041086648216f), _mm512_mul_ps(f, ef));
  ef = _mm512_add_ps(_mm512_set1_ps(0.2402265069591007f), _mm512_mul_ps(f, ef));
  ef = _mm512_add_ps(_mm512_set1_ps(0.6931471805599453f), _mm512_mul_ps(f, ef));
  ef = _mm512_add_ps(one, _mm512_mul_ps(f, ef));
  const __m512 scale = _mm512_castsi512_ps(
    _mm512_slli_epi32(_mm512_add_epi32(_mm512_cvttps_epi32(fi), _mm512_set1_epi32(127)), 23));
  __m512 r = _mm512_mul_ps(ef, scale);
  r = Select(under, zero, r);
  return Select(pos, r, p == 0.0f ? one : zero);
}

SL_SHADE_TARGET inline __m512i Quantize(__m512 v) // PackColor's q()
{
  const __m512 zero = _mm512_setzero_ps(), one = _mm512_set1_ps(1.0f);
  v = Select(_mm512_cmp_ps_mask(v, zero, _CMP_LT_OQ), zero, Select(_mm512_cmp_ps_mask(v, one, _CMP_GT_OQ), one, v));
  return _mm512_cvttps_epi32(_mm512_add_ps(_mm512_mul_ps(v, _mm512_set1_ps(255.0f)), _mm512_set1_ps(0.5f)));
}

// Sixteen xyz triples (48 floats, AoS) into registers of x, y and z: three
// loads and two permutes per component instead of a 16-element gather
// (several times slower on this CPU). Same values, same memory read.
SL_SHADE_TARGET inline void LoadAos16(const float* p, __m512& x, __m512& y, __m512& z)
{
  const __m512 a = _mm512_loadu_ps(p), b = _mm512_loadu_ps(p + 16), c = _mm512_loadu_ps(p + 32);
  // lane j of component k <- element 3 j + k: first from (a, b) (elements
  // 0-31), then the lanes past 31 from c
  x = _mm512_permutex2var_ps(
    _mm512_permutex2var_ps(a, _mm512_setr_epi32(0, 3, 6, 9, 12, 15, 18, 21, 24, 27, 30, 0, 0, 0, 0, 0), b),
    _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 17, 20, 23, 26, 29), c);
  y = _mm512_permutex2var_ps(
    _mm512_permutex2var_ps(a, _mm512_setr_epi32(1, 4, 7, 10, 13, 16, 19, 22, 25, 28, 31, 0, 0, 0, 0, 0), b),
    _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 18, 21, 24, 27, 30), c);
  z = _mm512_permutex2var_ps(
    _mm512_permutex2var_ps(a, _mm512_setr_epi32(2, 5, 8, 11, 14, 17, 20, 23, 26, 29, 0, 0, 0, 0, 0, 0), b),
    _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 16, 19, 22, 25, 28, 31), c);
}

SL_SHADE_TARGET std::size_t ShadeVerticesAvx512(const RasterLighting& L, const RasterShadeMaterial& m,
  bool parallel, const float* eyePosition, const float* eyeNormal, const std::uint32_t* rgba,
  std::uint32_t* lit, std::size_t n)
{
  if (n < 16 || 3 * n > 0x7fffffffu)
  {
    return 0;
  }
  const __m512 zero = _mm512_setzero_ps();
  const __m512 s255 = _mm512_set1_ps(1.0f / 255.0f);
  const int nl = L.NumberOfLights();
  std::size_t i = 0;
  for (; i + 16 <= n; i += 16)
  {
    const float* pb = eyePosition + 3 * i;
    const float* nb = eyeNormal + 3 * i;
    __m512 p0, p1, p2, n0, n1, n2;
    LoadAos16(pb, p0, p1, p2);
    LoadAos16(nb, n0, n1, n2);
    const __m512 facing = parallel
      ? n2
      : _mm512_sub_ps(zero,
          _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(n0, p0), _mm512_mul_ps(n1, p1)), _mm512_mul_ps(n2, p2)));
    const __mmask16 flip = _mm512_cmp_ps_mask(facing, zero, _CMP_LT_OQ);
    n0 = Select(flip, _mm512_sub_ps(zero, n0), n0); // -x: exact, as the scalar negation
    n1 = Select(flip, _mm512_sub_ps(zero, n1), n1);
    n2 = Select(flip, _mm512_sub_ps(zero, n2), n2);
    __m512 amb[3], dif[3], alpha = _mm512_set1_ps(m.Opacity);
    if (m.VertexColors)
    {
      const __m512i c = _mm512_loadu_si512(rgba + i);
      for (int k = 0; k < 3; ++k)
      {
        const __m512 ck = _mm512_mul_ps(
          _mm512_cvtepi32_ps(_mm512_and_si512(_mm512_srli_epi32(c, 8 * k), _mm512_set1_epi32(0xff))), s255);
        amb[k] = _mm512_mul_ps(_mm512_set1_ps(m.Ambient), ck);
        dif[k] = _mm512_mul_ps(_mm512_set1_ps(m.Diffuse), ck);
      }
      alpha = _mm512_mul_ps(alpha, _mm512_mul_ps(_mm512_cvtepi32_ps(_mm512_srli_epi32(c, 24)), s255));
    }
    else
    {
      for (int k = 0; k < 3; ++k)
      {
        amb[k] = _mm512_set1_ps(m.AmbientColor[k]);
        dif[k] = _mm512_set1_ps(m.DiffuseColor[k]);
      }
    }
    __m512 out[3];
    if (L.Complexity == 0)
    {
      for (int k = 0; k < 3; ++k)
      {
        out[k] = _mm512_add_ps(amb[k], dif[k]);
      }
    }
    else if (L.Complexity == 1)
    {
      const __m512 eps = _mm512_set1_ps(1e-6f);
      const __m512 df = Select(_mm512_cmp_ps_mask(n2, eps, _CMP_GT_OQ), n2, eps);
      const float* lc = L.Color.data();
      for (int k = 0; k < 3; ++k)
      {
        out[k] = _mm512_add_ps(amb[k], _mm512_mul_ps(_mm512_mul_ps(df, dif[k]), _mm512_set1_ps(lc[k])));
      }
      if (m.Specular > 0)
      {
        const __m512 sf = Pow16(df, m.Power);
        for (int k = 0; k < 3; ++k)
        {
          out[k] = _mm512_add_ps(
            out[k], _mm512_mul_ps(_mm512_mul_ps(sf, _mm512_set1_ps(m.SpecularColor[k])), _mm512_set1_ps(lc[k])));
        }
      }
    }
    else
    {
      __m512 dsum[3] = { zero, zero, zero }, ssum[3] = { zero, zero, zero };
      __m512 v0 = zero, v1 = zero, v2 = _mm512_set1_ps(1.0f);
      if (m.Specular > 0)
      {
        const __m512 l2 =
          _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(p0, p0), _mm512_mul_ps(p1, p1)), _mm512_mul_ps(p2, p2));
        const __mmask16 ok = _mm512_cmp_ps_mask(l2, zero, _CMP_GT_OQ);
        const __m512 il = _mm512_div_ps(_mm512_set1_ps(-1.0f), _mm512_sqrt_ps(l2));
        v0 = Select(ok, _mm512_mul_ps(p0, il), v0);
        v1 = Select(ok, _mm512_mul_ps(p1, il), v1);
        v2 = Select(ok, _mm512_mul_ps(p2, il), v2);
      }
      for (int li = 0; li < nl; ++li)
      {
        const float* d = &L.Direction[3 * li];
        const float* lc = &L.Color[3 * li];
        const __m512 d0 = _mm512_set1_ps(d[0]), d1 = _mm512_set1_ps(d[1]), d2 = _mm512_set1_ps(d[2]);
        const __m512 nd =
          _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(n0, d0), _mm512_mul_ps(n1, d1)), _mm512_mul_ps(n2, d2));
        const __m512 mnd = _mm512_sub_ps(zero, nd);
        const __mmask16 lit16 = _mm512_cmp_ps_mask(mnd, zero, _CMP_GT_OQ); // df > 0
        const __m512 df = mnd;
        for (int k = 0; k < 3; ++k)
        {
          dsum[k] = _mm512_mask_add_ps(dsum[k], lit16, dsum[k], _mm512_mul_ps(df, _mm512_set1_ps(lc[k])));
        }
        if (m.Specular > 0)
        {
          const __m512 two = _mm512_set1_ps(2.0f);
          const __m512 r0 = _mm512_sub_ps(d0, _mm512_mul_ps(_mm512_mul_ps(two, nd), n0));
          const __m512 r1 = _mm512_sub_ps(d1, _mm512_mul_ps(_mm512_mul_ps(two, nd), n1));
          const __m512 r2 = _mm512_sub_ps(d2, _mm512_mul_ps(_mm512_mul_ps(two, nd), n2));
          __m512 rv =
            _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(r0, v0), _mm512_mul_ps(r1, v1)), _mm512_mul_ps(r2, v2));
          const __m512 e5 = _mm512_set1_ps(1e-5f);
          rv = Select(_mm512_cmp_ps_mask(rv, e5, _CMP_GT_OQ), rv, e5);
          const __m512 sf = Pow16(rv, m.Power);
          for (int k = 0; k < 3; ++k)
          {
            ssum[k] = _mm512_mask_add_ps(ssum[k], lit16, ssum[k], _mm512_mul_ps(sf, _mm512_set1_ps(lc[k])));
          }
        }
      }
      for (int k = 0; k < 3; ++k)
      {
        out[k] = _mm512_add_ps(_mm512_add_ps(amb[k], _mm512_mul_ps(dif[k], dsum[k])),
          _mm512_mul_ps(_mm512_set1_ps(m.SpecularColor[k]), ssum[k]));
      }
    }
    const __m512i packed = _mm512_or_si512(_mm512_or_si512(Quantize(out[0]), _mm512_slli_epi32(Quantize(out[1]), 8)),
      _mm512_or_si512(_mm512_slli_epi32(Quantize(out[2]), 16), _mm512_slli_epi32(Quantize(alpha), 24)));
    _mm512_storeu_si512(lit + i, packed);
  }
  return i;
}
#endif
} // namespace

void ShadeVertices(const RasterLighting& L, const RasterShadeMaterial& m, bool parallel,
  const float* eyePosition, const float* eyeNormal, const std::uint32_t* rgba, std::uint32_t* lit,
  std::size_t n, bool avx512)
{
  std::size_t done = 0;
#if SL_SHADE_AVX512
  if (avx512)
  {
    done = ShadeVerticesAvx512(L, m, parallel, eyePosition, eyeNormal, rgba, lit, n);
  }
#else
  (void)avx512;
#endif
  ShadeVerticesScalar(L, m, parallel, eyePosition, eyeNormal, rgba, lit, done, n);
}

} // namespace sortlast
