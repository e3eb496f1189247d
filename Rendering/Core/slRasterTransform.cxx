// The AVX-512 vertex loop must round exactly like the scalar one: no fused
// multiply-add (before every include, so inlining is not blocked).
#pragma GCC optimize("fp-contract=off")

#include "slRasterTransform.h"

#include "slRasterSetup.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#if defined(__GNUC__) && defined(__x86_64__)
#define SL_TRANSFORM_AVX512 1
#include <immintrin.h>
#endif

namespace sortlast
{

void RasterVertices::Resize(std::size_t n)
{
  this->Fixed.resize(2 * n);
  this->WindowZ.resize(n);
  this->InvW.resize(n);
  this->Outcode.resize(n + 1); // one spare: the 16-triangle classifier reads 4 bytes per outcode
  this->EyePosition.resize(3 * n);
  this->EyeNormal.resize(3 * n);
  this->Rgba.resize(n);
  this->Lit.resize(n);
}

namespace
{
void Multiply4(const double a[16], const double b[16], double c[16])
{
  for (int i = 0; i < 4; ++i)
  {
    for (int j = 0; j < 4; ++j)
    {
      double s = 0;
      for (int k = 0; k < 4; ++k)
      {
        s += a[4 * i + k] * b[4 * k + j];
      }
      c[4 * i + j] = s;
    }
  }
}

double Det4(const double m[16])
{
  // Laplace expansion in 2 x 2 minors of the top and bottom row pairs.
  const double s0 = m[0] * m[5] - m[1] * m[4], s1 = m[0] * m[6] - m[2] * m[4];
  const double s2 = m[0] * m[7] - m[3] * m[4], s3 = m[1] * m[6] - m[2] * m[5];
  const double s4 = m[1] * m[7] - m[3] * m[5], s5 = m[2] * m[7] - m[3] * m[6];
  const double c5 = m[10] * m[15] - m[11] * m[14], c4 = m[9] * m[15] - m[11] * m[13];
  const double c3 = m[9] * m[14] - m[10] * m[13], c2 = m[8] * m[15] - m[11] * m[12];
  const double c1 = m[8] * m[14] - m[10] * m[12], c0 = m[8] * m[13] - m[9] * m[12];
  return s0 * c5 - s1 * c4 + s2 * c3 + s3 * c2 - s4 * c1 + s5 * c0;
}

bool Invert3(const double m[9], double inv[9])
{
  const double c00 = m[4] * m[8] - m[5] * m[7];
  const double c01 = m[5] * m[6] - m[3] * m[8];
  const double c02 = m[3] * m[7] - m[4] * m[6];
  const double det = m[0] * c00 + m[1] * c01 + m[2] * c02;
  if (!(std::fabs(det) > 0) || !std::isfinite(det))
  {
    return false;
  }
  const double id = 1.0 / det;
  inv[0] = c00 * id;
  inv[1] = (m[2] * m[7] - m[1] * m[8]) * id;
  inv[2] = (m[1] * m[5] - m[2] * m[4]) * id;
  inv[3] = c01 * id;
  inv[4] = (m[0] * m[8] - m[2] * m[6]) * id;
  inv[5] = (m[2] * m[3] - m[0] * m[5]) * id;
  inv[6] = c02 * id;
  inv[7] = (m[1] * m[6] - m[0] * m[7]) * id;
  inv[8] = (m[0] * m[4] - m[1] * m[3]) * id;
  return true;
}

// What both vertex-transform loops (AVX-512 and scalar) derive once per mesh
// and frame: the actor colour packed as Rgba stores it, the guard band in
// units of clip w, and whether the model-view has no projective row.
struct TransformConstants
{
  std::uint32_t Constant;
  double Gx, Gy;
  bool AffineMV;
};

TransformConstants MakeTransformConstants(
  const RasterMesh& mesh, const double* MV, int width, int height)
{
  TransformConstants k;
  k.Constant = static_cast<std::uint32_t>(mesh.Color[0]) |
    (static_cast<std::uint32_t>(mesh.Color[1]) << 8) |
    (static_cast<std::uint32_t>(mesh.Color[2]) << 16) |
    (static_cast<std::uint32_t>(mesh.Color[3]) << 24);
  k.Gx = RasterGuardBandPixels / std::max(1, width);
  k.Gy = RasterGuardBandPixels / std::max(1, height);
  k.AffineMV = MV[12] == 0 && MV[13] == 0 && MV[14] == 0 && MV[15] == 1;
  return k;
}
} // namespace

std::uint16_t ComputeOutcode(double x, double y, double z, double w, int width, int height)
{
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z) || !std::isfinite(w))
  {
    return OutNaN;
  }
  const double gx = RasterGuardBandPixels / std::max(1, width);
  const double gy = RasterGuardBandPixels / std::max(1, height);
  std::uint16_t oc = 0;
  oc |= (x < -w) ? OutLeft : 0;
  oc |= (x > w) ? OutRight : 0;
  oc |= (y < -w) ? OutBottom : 0;
  oc |= (y > w) ? OutTop : 0;
  oc |= (z < -w) ? OutNear : 0;
  oc |= (z > w) ? OutFar : 0;
  oc |= (x < -gx * w) ? OutGuardLeft : 0;
  oc |= (x > gx * w) ? OutGuardRight : 0;
  oc |= (y < -gy * w) ? OutGuardBottom : 0;
  oc |= (y > gy * w) ? OutGuardTop : 0;
  oc |= (w < RasterMinW) ? OutW : 0;
  return oc;
}

void ClipToWindow(double x, double y, double z, double w, int width, int height, std::int32_t& fx,
  std::int32_t& fy, float& wz, float& invW)
{
  const double iw = 1.0 / w;
  const double xw = (x * iw * 0.5 + 0.5) * width;
  const double yw = (y * iw * 0.5 + 0.5) * height;
  fx = SnapToFixed(xw);
  fy = SnapToFixed(yw);
  double zw = z * iw * 0.5 + 0.5;
  zw = zw < 0 ? 0 : (zw > 1 ? 1 : zw);
  wz = static_cast<float>(zw);
  invW = static_cast<float>(iw);
}

void ComputeChunkBounds(const RasterMesh& mesh, std::vector<double>& out)
{
  const std::size_t nt = mesh.NumberOfTriangles, np = mesh.NumberOfPoints;
  const std::size_t nc = (nt + RasterChunkTriangles - 1) / RasterChunkTriangles;
  out.assign(6 * nc, 0.0);
  for (std::size_t c = 0; c < nc; ++c)
  {
    double lo[3] = { HUGE_VAL, HUGE_VAL, HUGE_VAL }, hi[3] = { -HUGE_VAL, -HUGE_VAL, -HUGE_VAL };
    const std::size_t t1 = std::min(nt, (c + 1) * RasterChunkTriangles);
    for (std::size_t t = c * RasterChunkTriangles; t < t1; ++t)
    {
      const std::uint32_t* ix = mesh.Triangles + 3 * t;
      if (ix[0] >= np || ix[1] >= np || ix[2] >= np)
      {
        continue;
      }
      for (int k = 0; k < 3; ++k)
      {
        double p[3];
        for (int j = 0; j < 3; ++j)
        {
          p[j] = mesh.PointsDouble ? mesh.PointsDouble[3 * ix[k] + j]
                                   : static_cast<double>(mesh.PointsFloat[3 * ix[k] + j]);
        }
        if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
        {
          continue; // its triangles are dropped (outcode NaN)
        }
        for (int j = 0; j < 3; ++j)
        {
          lo[j] = std::min(lo[j], p[j]);
          hi[j] = std::max(hi[j], p[j]);
        }
      }
    }
    for (int j = 0; j < 3; ++j)
    {
      out[6 * c + 2 * j] = lo[j];
      out[6 * c + 2 * j + 1] = hi[j];
    }
  }
}

bool ChunkRows(const RasterMeshFrame& frame, const double b[6], int height, int& row0, int& row1)
{
  // The box's y and w in clip space as intervals (centre +- |row| extent;
  // both are affine in the point). With w > 0 on the whole box, window y =
  // (y / w + 1) h / 2 lies between the quotients of the intervals' ends; the
  // drawn rows (pixel centres inside snapped triangles, clipped pieces
  // inside the box's image too) within a pixel of that (snapping is 1/512).
  const double* C = frame.ClipMatrix;
  const double c[3] = { 0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3]), 0.5 * (b[4] + b[5]) };
  const double e[3] = { 0.5 * (b[1] - b[0]), 0.5 * (b[3] - b[2]), 0.5 * (b[5] - b[4]) };
  if (!(e[0] >= 0 && e[1] >= 0 && e[2] >= 0))
  {
    return false;
  }
  const double yc = C[4] * c[0] + C[5] * c[1] + C[6] * c[2] + C[7];
  const double yr = std::fabs(C[4]) * e[0] + std::fabs(C[5]) * e[1] + std::fabs(C[6]) * e[2];
  const double wc = C[12] * c[0] + C[13] * c[1] + C[14] * c[2] + C[15];
  const double wr = std::fabs(C[12]) * e[0] + std::fabs(C[13]) * e[1] + std::fabs(C[14]) * e[2];
  // (a relative 2^-40 of slack on every term for the roundings)
  const double slack = 0x1p-40 * (std::fabs(yc) + yr + std::fabs(wc) + wr);
  const double wlo = wc - wr - slack, whi = wc + wr + slack;
  const double ylo = yc - yr - slack, yhi = yc + yr + slack;
  const double big = 1e300;
  if (!(wlo > 0) || !(whi < big) || !(ylo > -big) || !(yhi < big))
  {
    return false; // (NaN fails every comparison)
  }
  // the smallest y / w: ylo over the largest w if ylo >= 0, else over the
  // smallest; the largest likewise
  const double qlo = std::min(ylo / wlo, ylo / whi), qhi = std::max(yhi / wlo, yhi / whi);
  // rows, clamped to [-4, height + 4] before the integer conversion (which
  // truncates: the 2-row margins below also cover that rounding)
  const double lim = height + 4.0;
  const double y0 = std::max(-4.0, std::min(lim, (qlo * 0.5 + 0.5) * height));
  const double y1 = std::max(-4.0, std::min(lim, (qhi * 0.5 + 0.5) * height));
  if (!(y0 <= y1))
  {
    return false; // NaN
  }
  row0 = std::max(-1, std::min(height, static_cast<int>(y0) - 3));
  row1 = std::max(-1, std::min(height, static_cast<int>(y1) + 3));
  return true;
}

#if SL_TRANSFORM_AVX512
namespace
{
// ChunkWindowBox's corners, one per double lane: clip x, y, z, w of corner
// k = base + (k & 1) dx + (k & 2) dy + (k & 4) dz (the scalar loop's sums in
// its order), the extremes of x / w, y / w, z / w; false if a corner's w is
// not above wmin (or not finite).
__attribute__((target("avx2,avx512f,avx512vl,avx512dq"))) bool CornerQuotientsAvx512(const double base[4],
  const double dx[4], const double dy[4], const double dz[4], double wmin, double lo[3], double hi[3])
{
  __m512d v[4];
  for (int r = 0; r < 4; ++r)
  {
    __m512d a = _mm512_set1_pd(base[r]);
    a = _mm512_mask_add_pd(a, 0xaa, a, _mm512_set1_pd(dx[r]));
    a = _mm512_mask_add_pd(a, 0xcc, a, _mm512_set1_pd(dy[r]));
    v[r] = _mm512_mask_add_pd(a, 0xf0, a, _mm512_set1_pd(dz[r]));
  }
  const __mmask8 ok = _mm512_cmp_pd_mask(v[3], _mm512_set1_pd(wmin), _CMP_GT_OQ) &
    _mm512_cmp_pd_mask(v[3], _mm512_set1_pd(1e300), _CMP_LT_OQ);
  if (ok != 0xff)
  {
    return false;
  }
  const __m512d iw = _mm512_div_pd(_mm512_set1_pd(1.0), v[3]);
  for (int r = 0; r < 3; ++r)
  {
    const __m512d q = _mm512_mul_pd(v[r], iw);
    lo[r] = _mm512_reduce_min_pd(q);
    hi[r] = _mm512_reduce_max_pd(q);
  }
  return true;
}

// ChunkRows for 8 chunks: lane by lane its operations in its order
__attribute__((target("avx2,avx512f,avx512vl,avx512dq"))) void ChunkRows8(
  const double* C, const double* b, int height, std::int32_t* rows)
{
  const __m512i idx = _mm512_mullo_epi64(_mm512_setr_epi64(0, 1, 2, 3, 4, 5, 6, 7), _mm512_set1_epi64(6));
  __m512d lo[3], hi[3];
  for (int k = 0; k < 3; ++k)
  {
    lo[k] = _mm512_i64gather_pd(idx, b + 2 * k, 8);
    hi[k] = _mm512_i64gather_pd(idx, b + 2 * k + 1, 8);
  }
  const __m512d half = _mm512_set1_pd(0.5), zero = _mm512_setzero_pd();
  __m512d c[3], e[3];
  __mmask8 ok = 0xff;
  for (int k = 0; k < 3; ++k)
  {
    c[k] = _mm512_mul_pd(half, _mm512_add_pd(lo[k], hi[k]));
    e[k] = _mm512_mul_pd(half, _mm512_sub_pd(hi[k], lo[k]));
    ok &= _mm512_cmp_pd_mask(e[k], zero, _CMP_GE_OQ);
  }
#define bc(v) _mm512_set1_pd(v)
#define ab(v) _mm512_set1_pd(std::fabs(v))
  const __m512d yc = _mm512_add_pd(_mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(bc(C[4]), c[0]),
    _mm512_mul_pd(bc(C[5]), c[1])), _mm512_mul_pd(bc(C[6]), c[2])), bc(C[7]));
  const __m512d yr = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(ab(C[4]), e[0]), _mm512_mul_pd(ab(C[5]), e[1])),
    _mm512_mul_pd(ab(C[6]), e[2]));
  const __m512d wc = _mm512_add_pd(_mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(bc(C[12]), c[0]),
    _mm512_mul_pd(bc(C[13]), c[1])), _mm512_mul_pd(bc(C[14]), c[2])), bc(C[15]));
  const __m512d wr = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(ab(C[12]), e[0]), _mm512_mul_pd(ab(C[13]), e[1])),
    _mm512_mul_pd(ab(C[14]), e[2]));
  const __m512d slack = _mm512_mul_pd(bc(0x1p-40),
    _mm512_add_pd(_mm512_add_pd(_mm512_add_pd(_mm512_abs_pd(yc), yr), _mm512_abs_pd(wc)), wr));
  const __m512d wlo = _mm512_sub_pd(_mm512_sub_pd(wc, wr), slack), whi = _mm512_add_pd(_mm512_add_pd(wc, wr), slack);
  const __m512d ylo = _mm512_sub_pd(_mm512_sub_pd(yc, yr), slack), yhi = _mm512_add_pd(_mm512_add_pd(yc, yr), slack);
  const __m512d big = bc(1e300), nbig = bc(-1e300);
  ok &= _mm512_cmp_pd_mask(wlo, zero, _CMP_GT_OQ) & _mm512_cmp_pd_mask(whi, big, _CMP_LT_OQ) &
    _mm512_cmp_pd_mask(ylo, nbig, _CMP_GT_OQ) & _mm512_cmp_pd_mask(yhi, big, _CMP_LT_OQ);
  // std::min(a, b) is b < a ? b : a; std::max(a, b) is a < b ? b : a
  const __m512d a0 = _mm512_div_pd(ylo, wlo), a1 = _mm512_div_pd(ylo, whi);
  const __m512d qlo = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(a1, a0, _CMP_LT_OQ), a0, a1);
  const __m512d b0 = _mm512_div_pd(yhi, wlo), b1 = _mm512_div_pd(yhi, whi);
  const __m512d qhi = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(b0, b1, _CMP_LT_OQ), b0, b1);
  const __m512d lim = bc(height + 4.0), m4 = bc(-4.0), h = bc(static_cast<double>(height));
  auto clampRow = [&](__m512d q) __attribute__((target("avx512f"))) {
    const __m512d v = _mm512_mul_pd(_mm512_add_pd(_mm512_mul_pd(q, half), half), h);
    const __m512d mn = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(v, lim, _CMP_LT_OQ), lim, v); // std::min(lim, v)
    return _mm512_mask_blend_pd(_mm512_cmp_pd_mask(m4, mn, _CMP_LT_OQ), m4, mn);             // std::max(-4, mn)
  };
  const __m512d y0 = clampRow(qlo), y1 = clampRow(qhi);
  ok &= _mm512_cmp_pd_mask(y0, y1, _CMP_LE_OQ);
  const __m256i r0 = _mm256_max_epi32(_mm256_set1_epi32(-1),
    _mm256_min_epi32(_mm256_set1_epi32(height), _mm256_sub_epi32(_mm512_cvttpd_epi32(y0), _mm256_set1_epi32(3))));
  const __m256i r1 = _mm256_max_epi32(_mm256_set1_epi32(-1),
    _mm256_min_epi32(_mm256_set1_epi32(height), _mm256_add_epi32(_mm512_cvttpd_epi32(y1), _mm256_set1_epi32(3))));
  const __m256i none = _mm256_set1_epi32(std::numeric_limits<std::int32_t>::min());
  const __m256i o0 = _mm256_mask_blend_epi32(ok, none, r0), o1 = _mm256_mask_blend_epi32(ok, none, r1);
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(rows), _mm256_unpacklo_epi32(o0, o1));
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(rows + 8), _mm256_unpackhi_epi32(o0, o1));
#undef bc
#undef ab
}
} // namespace
#endif

bool ChunkWindowBox(const RasterMeshFrame& frame, const double b[6], int width, int height, int& x0,
  int& y0, int& x1, int& y1, double& zNear, bool avx512)
{
  // The box's 8 corners in clip space, w > 0 on all of them (so on the whole
  // box). x / w, y / w and z / w are linear-fractional in the point: over
  // the box their extremes lie at corners, so the corners' quotients bound
  // every point of a triangle of the chunk (vertices in the box, clipped
  // pieces inside the triangle: in the box too). Snapping moves a vertex by
  // 1/512 pixel; the pixel margins below cover it and the roundings.
  const double* C = frame.ClipMatrix;
  if (!(b[1] >= b[0] && b[3] >= b[2] && b[5] >= b[4]))
  {
    return false; // (no point, or NaN)
  }
  double base[4], dx[4], dy[4], dz[4];
  for (int r = 0; r < 4; ++r)
  {
    const double* R = C + 4 * r;
    base[r] = R[0] * b[0] + R[1] * b[2] + R[2] * b[4] + R[3];
    dx[r] = R[0] * (b[1] - b[0]);
    dy[r] = R[1] * (b[3] - b[2]);
    dz[r] = R[2] * (b[5] - b[4]);
  }
  double lo[3] = { HUGE_VAL, HUGE_VAL, HUGE_VAL }, hi[3] = { -HUGE_VAL, -HUGE_VAL, -HUGE_VAL };
  const double big = 1e300;
  // (a relative 2^-40 of w for the roundings of the corners' w)
  const double wmin = 0x1p-40 * (std::fabs(base[3]) + std::fabs(dx[3]) + std::fabs(dy[3]) + std::fabs(dz[3]));
#if SL_TRANSFORM_AVX512
  if (avx512)
  {
    if (!CornerQuotientsAvx512(base, dx, dy, dz, wmin, lo, hi))
    {
      return false;
    }
  }
  else
#endif
  {
    for (int k = 0; k < 8; ++k)
    {
      double v[4];
      for (int r = 0; r < 4; ++r)
      {
        v[r] = base[r] + ((k & 1) ? dx[r] : 0.0) + ((k & 2) ? dy[r] : 0.0) + ((k & 4) ? dz[r] : 0.0);
      }
      if (!(v[3] > wmin) || !(v[3] < big))
      {
        return false; // at or behind w = 0 (NaN fails every comparison)
      }
      const double iw = 1.0 / v[3];
      for (int r = 0; r < 3; ++r)
      {
        const double q = v[r] * iw;
        lo[r] = q < lo[r] ? q : lo[r];
        hi[r] = q > hi[r] ? q : hi[r];
      }
    }
  }
  for (int r = 0; r < 3; ++r)
  {
    // (a relative 2^-30 for the roundings of the corners and quotients)
    const double slack = 0x1p-30 * (std::fabs(lo[r]) + std::fabs(hi[r]));
    lo[r] -= slack;
    hi[r] += slack;
    if (!(lo[r] > -big) || !(hi[r] < big))
    {
      return false;
    }
  }
  // pixels, clamped to [-4, size + 4] before the integer conversion (which
  // truncates towards 0: the 2-pixel margins cover it)
  auto pixel = [](double q, int size) {
    return std::max(-4.0, std::min(size + 4.0, (q * 0.5 + 0.5) * size));
  };
  x0 = std::max(-1, std::min(width, static_cast<int>(pixel(lo[0], width)) - 2));
  x1 = std::max(-1, std::min(width, static_cast<int>(pixel(hi[0], width)) + 2));
  y0 = std::max(-1, std::min(height, static_cast<int>(pixel(lo[1], height)) - 2));
  y1 = std::max(-1, std::min(height, static_cast<int>(pixel(hi[1], height)) + 2));
  // window depth z / w * 0.5 + 0.5 (ClipToWindow), 2^-40 lower
  zNear = lo[2] * 0.5 + 0.5 - 0x1p-40;
  return true;
}

#if SL_TRANSFORM_AVX512
__attribute__((target("avx2,avx512f,avx512vl,avx512dq"))) unsigned ChunkWindowBoxes8(const RasterMeshFrame& frame,
  const double* b, int width, int height, int x0[8], int y0[8], int x1[8], int y1[8], double zNear[8])
{
  // ChunkWindowBox's operations, in its order, with chunk k in lane k
  const double* C = frame.ClipMatrix;
  const __m256i six = _mm256_mullo_epi32(_mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7), _mm256_set1_epi32(6));
  __m512d bv[6];
  for (int i = 0; i < 6; ++i)
  {
    bv[i] = _mm512_i32gather_pd(_mm256_add_epi32(six, _mm256_set1_epi32(i)), b, 8);
  }
  __mmask8 ok = _mm512_cmp_pd_mask(bv[1], bv[0], _CMP_GE_OQ) & _mm512_cmp_pd_mask(bv[3], bv[2], _CMP_GE_OQ) &
    _mm512_cmp_pd_mask(bv[5], bv[4], _CMP_GE_OQ);
  const __m512d ex = _mm512_sub_pd(bv[1], bv[0]), ey = _mm512_sub_pd(bv[3], bv[2]), ez = _mm512_sub_pd(bv[5], bv[4]);
  __m512d base[4], dx[4], dy[4], dz[4];
  for (int r = 0; r < 4; ++r)
  {
    const double* R = C + 4 * r;
    const __m512d r0 = _mm512_set1_pd(R[0]), r1 = _mm512_set1_pd(R[1]), r2 = _mm512_set1_pd(R[2]);
    base[r] = _mm512_add_pd(_mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(r0, bv[0]), _mm512_mul_pd(r1, bv[2])),
                              _mm512_mul_pd(r2, bv[4])),
      _mm512_set1_pd(R[3]));
    dx[r] = _mm512_mul_pd(r0, ex);
    dy[r] = _mm512_mul_pd(r1, ey);
    dz[r] = _mm512_mul_pd(r2, ez);
  }
  const __m512d absMask = _mm512_castsi512_pd(_mm512_set1_epi64(0x7fffffffffffffffll));
  auto fabsv = [absMask](__m512d v) __attribute__((target("avx2,avx512f,avx512vl,avx512dq"))) {
    return _mm512_and_pd(v, absMask);
  };
  const __m512d wmin = _mm512_mul_pd(_mm512_set1_pd(0x1p-40),
    _mm512_add_pd(_mm512_add_pd(_mm512_add_pd(fabsv(base[3]), fabsv(dx[3])), fabsv(dy[3])), fabsv(dz[3])));
  const __m512d big = _mm512_set1_pd(1e300), zero = _mm512_setzero_pd();
  __m512d lo[3], hi[3];
  for (int r = 0; r < 3; ++r)
  {
    lo[r] = _mm512_set1_pd(HUGE_VAL);
    hi[r] = _mm512_set1_pd(-HUGE_VAL);
  }
  for (int k = 0; k < 8; ++k)
  {
    __m512d v[4];
    for (int r = 0; r < 4; ++r)
    {
      v[r] = _mm512_add_pd(_mm512_add_pd(_mm512_add_pd(base[r], (k & 1) ? dx[r] : zero), (k & 2) ? dy[r] : zero),
        (k & 4) ? dz[r] : zero);
    }
    ok &= _mm512_cmp_pd_mask(v[3], wmin, _CMP_GT_OQ) & _mm512_cmp_pd_mask(v[3], big, _CMP_LT_OQ);
    const __m512d iw = _mm512_div_pd(_mm512_set1_pd(1.0), v[3]);
    for (int r = 0; r < 3; ++r)
    {
      const __m512d q = _mm512_mul_pd(v[r], iw);
      lo[r] = _mm512_min_pd(q, lo[r]);
      hi[r] = _mm512_max_pd(q, hi[r]);
    }
  }
  for (int r = 0; r < 3; ++r)
  {
    const __m512d slack = _mm512_mul_pd(_mm512_set1_pd(0x1p-30), _mm512_add_pd(fabsv(lo[r]), fabsv(hi[r])));
    lo[r] = _mm512_sub_pd(lo[r], slack);
    hi[r] = _mm512_add_pd(hi[r], slack);
    ok &= _mm512_cmp_pd_mask(lo[r], _mm512_sub_pd(zero, big), _CMP_GT_OQ) & _mm512_cmp_pd_mask(hi[r], big, _CMP_LT_OQ);
  }
  auto pixel = [](__m512d q, int size, int add) __attribute__((target("avx2,avx512f,avx512vl,avx512dq"))) {
    const __m512d p = _mm512_mul_pd(_mm512_add_pd(_mm512_mul_pd(q, _mm512_set1_pd(0.5)), _mm512_set1_pd(0.5)),
      _mm512_set1_pd(static_cast<double>(size)));
    const __m512d c = _mm512_max_pd(_mm512_min_pd(p, _mm512_set1_pd(size + 4.0)), _mm512_set1_pd(-4.0));
    const __m256i i = _mm256_add_epi32(_mm512_cvttpd_epi32(c), _mm256_set1_epi32(add));
    return _mm256_max_epi32(_mm256_set1_epi32(-1), _mm256_min_epi32(_mm256_set1_epi32(size), i));
  };
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(x0), pixel(lo[0], width, -2));
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(x1), pixel(hi[0], width, 2));
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(y0), pixel(lo[1], height, -2));
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(y1), pixel(hi[1], height, 2));
  _mm512_storeu_pd(zNear, _mm512_sub_pd(_mm512_add_pd(_mm512_mul_pd(lo[2], _mm512_set1_pd(0.5)), _mm512_set1_pd(0.5)),
                           _mm512_set1_pd(0x1p-40)));
  return ok;
}
#else
unsigned ChunkWindowBoxes8(const RasterMeshFrame&, const double*, int, int, int[8], int[8], int[8], int[8], double[8])
{
  return 0; // (not known: only called with AVX-512)
}
#endif

void ChunkRowsMany(const RasterMeshFrame& frame, const double* bounds, std::size_t count, int height,
  std::int32_t* rows, bool avx512)
{
  std::size_t i = 0;
#if SL_TRANSFORM_AVX512
  if (avx512)
  {
    alignas(32) std::int32_t r[16];
    for (; i + 8 <= count; i += 8)
    {
      ChunkRows8(frame.ClipMatrix, bounds + 6 * i, height, r);
      // (unpacklo / unpackhi work within 128-bit halves: lanes 0 1 4 5, 2 3 6 7)
      static const int order[8] = { 0, 1, 4, 5, 2, 3, 6, 7 };
      for (int k = 0; k < 8; ++k)
      {
        rows[2 * (i + order[k])] = r[2 * k];
        rows[2 * (i + order[k]) + 1] = r[2 * k + 1];
      }
    }
  }
#else
  (void)avx512;
#endif
  for (; i < count; ++i)
  {
    int r0 = 0, r1 = 0;
    const bool known = ChunkRows(frame, bounds + 6 * i, height, r0, r1);
    rows[2 * i] = known ? r0 : std::numeric_limits<std::int32_t>::min();
    rows[2 * i + 1] = known ? r1 : std::numeric_limits<std::int32_t>::min();
  }
}

void PrepareMesh(const RasterMesh& mesh, const RasterCamera& camera, RasterMeshFrame& frame)
{
  // ModelView = View * Model, with the translation formed relative to the eye:
  // View = [R | tv], tv = -R eye (+ residual r = tv + R eye, ~0 for a proper view).
  const double* V = camera.View;
  const double* M = mesh.Matrix;
  const double* e = camera.Position;
  double R[9] = { V[0], V[1], V[2], V[4], V[5], V[6], V[8], V[9], V[10] };
  double residual[3];
  for (int i = 0; i < 3; ++i)
  {
    residual[i] = V[4 * i + 3] + (R[3 * i] * e[0] + R[3 * i + 1] * e[1] + R[3 * i + 2] * e[2]);
  }
  // Model columns: A (3x3), t; bottom row of M assumed (0 0 0 1) unless not.
  double* MV = frame.ModelView;
  const bool affine = M[12] == 0 && M[13] == 0 && M[14] == 0 && M[15] == 1;
  if (affine)
  {
    const double d[3] = { M[3] - e[0], M[7] - e[1], M[11] - e[2] };
    for (int i = 0; i < 3; ++i)
    {
      for (int j = 0; j < 3; ++j)
      {
        MV[4 * i + j] = R[3 * i] * M[j] + R[3 * i + 1] * M[4 + j] + R[3 * i + 2] * M[8 + j];
      }
      MV[4 * i + 3] = R[3 * i] * d[0] + R[3 * i + 1] * d[1] + R[3 * i + 2] * d[2] + residual[i];
    }
    MV[12] = V[12];
    MV[13] = V[13];
    MV[14] = V[14];
    MV[15] = V[15];
    if (!(V[12] == 0 && V[13] == 0 && V[14] == 0 && V[15] == 1))
    {
      Multiply4(V, M, MV);
    }
  }
  else
  {
    Multiply4(V, M, MV);
  }
  std::copy(camera.Projection, camera.Projection + 16, frame.Projection);
  Multiply4(frame.Projection, frame.ModelView, frame.ClipMatrix);

  const double A[9] = { MV[0], MV[1], MV[2], MV[4], MV[5], MV[6], MV[8], MV[9], MV[10] };
  double inv[9];
  if (!Invert3(A, inv))
  {
    std::fill(inv, inv + 9, 0.0);
  }
  // normal matrix = inverse transpose
  for (int i = 0; i < 3; ++i)
  {
    for (int j = 0; j < 3; ++j)
    {
      frame.NormalMatrix[3 * i + j] = static_cast<float>(inv[3 * j + i]);
    }
  }

  // Trivial reject of the whole mesh from its bounding box.
  frame.Rejected = false;
  frame.BackfacesHidden = false;
  double b[6] = { 0, 0, 0, 0, 0, 0 };
  bool haveBounds = mesh.HasBounds;
  if (haveBounds)
  {
    std::copy(mesh.Bounds, mesh.Bounds + 6, b);
  }
  else if (mesh.NumberOfPoints > 0 && (mesh.PointsFloat || mesh.PointsDouble))
  {
    b[0] = b[2] = b[4] = std::numeric_limits<double>::infinity();
    b[1] = b[3] = b[5] = -std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < mesh.NumberOfPoints; ++i)
    {
      for (int k = 0; k < 3; ++k)
      {
        const double v = mesh.PointsDouble ? mesh.PointsDouble[3 * i + k]
                                           : static_cast<double>(mesh.PointsFloat[3 * i + k]);
        // NaN compares false and is skipped: such vertices are dropped later.
        if (v < b[2 * k])
        {
          b[2 * k] = v;
        }
        if (v > b[2 * k + 1])
        {
          b[2 * k + 1] = v;
        }
      }
    }
    haveBounds = b[0] <= b[1] && b[2] <= b[3] && b[4] <= b[5];
  }
  if (!haveBounds)
  {
    return;
  }
  const double* P = frame.Projection;
  std::uint16_t all = 0xffff;
  bool allInFront = true; // every corner at w > 0 and not beyond the near plane
  for (int c = 0; c < 8; ++c)
  {
    const double p[3] = { b[(c & 1) ? 1 : 0], b[(c & 2) ? 3 : 2], b[(c & 4) ? 5 : 4] };
    double q[4];
    for (int i = 0; i < 4; ++i)
    {
      q[i] = MV[4 * i] * p[0] + MV[4 * i + 1] * p[1] + MV[4 * i + 2] * p[2] + MV[4 * i + 3];
    }
    double r[4];
    for (int i = 0; i < 4; ++i)
    {
      r[i] = P[4 * i] * q[0] + P[4 * i + 1] * q[1] + P[4 * i + 2] * q[2] + P[4 * i + 3] * q[3];
    }
    std::uint16_t oc = 0;
    oc |= (r[0] < -r[3]) ? OutLeft : 0;
    oc |= (r[0] > r[3]) ? OutRight : 0;
    oc |= (r[1] < -r[3]) ? OutBottom : 0;
    oc |= (r[1] > r[3]) ? OutTop : 0;
    oc |= (r[2] < -r[3]) ? OutNear : 0;
    oc |= (r[2] > r[3]) ? OutFar : 0;
    all &= oc;
    allInFront = allInFront && r[3] > 0 && r[2] >= -r[3];
  }
  // Only a plane all 8 corners lie beyond proves the mesh invisible (a box
  // behind the eye has w < 0 and flips the x/y tests, but never near/far:
  // a corner behind the eye is beyond the near plane in every projection
  // VTK builds, so the test stays conservative).
  frame.Rejected = (all & 0x3f) != 0;
  // A closed convex surface wholly in front of the near plane has the eye
  // outside it: every view ray meets a front face of it before any back face
  // (slClosedSurface.h). The winding seen on screen is the model's when
  // det(Projection * ModelView) < 0, as with every VTK camera (a perspective
  // or parallel projection has det < 0, a rigid view det > 0); a mirroring
  // model matrix flips it, and then nothing is culled.
  frame.BackfacesHidden = mesh.ClosedConvex && allInFront && Det4(frame.ClipMatrix) < 0;
}

void TransformPoint(const RasterMesh& mesh, const RasterMeshFrame& frame, std::size_t i, double clip[4])
{
  const double* C = frame.ClipMatrix;
  double p[3];
  for (int k = 0; k < 3; ++k)
  {
    p[k] = mesh.PointsDouble ? mesh.PointsDouble[3 * i + k] : static_cast<double>(mesh.PointsFloat[3 * i + k]);
  }
  // Same expression as TransformVertices, so both paths agree bit for bit.
  for (int r = 0; r < 4; ++r)
  {
    clip[r] = C[4 * r] * p[0] + C[4 * r + 1] * p[1] + C[4 * r + 2] * p[2] + C[4 * r + 3];
  }
}

#if SL_TRANSFORM_AVX512
namespace
{
// Eight xyz triples (24 floats, AoS) to and from three registers of x, y
// and z: two loads or stores and in-register permutes. A gather or scatter
// of the same 8 elements costs several times as much on this CPU, and the
// transform did three of each per array (points, normals, eye positions,
// eye normals). Same values, same memory touched.
__attribute__((target("avx2,avx512f,avx512vl,avx512dq"))) inline void LoadAos8(
  const float* p, __m256& x, __m256& y, __m256& z)
{
  const __m512 a = _mm512_loadu_ps(p);                               // elements 0-15
  const __m512 b = _mm512_castps256_ps512(_mm256_loadu_ps(p + 16)); // 16-23
  // lane j of component k <- element 3 j + k (16 and up: from b)
  x = _mm512_castps512_ps256(_mm512_permutex2var_ps(
    a, _mm512_setr_epi32(0, 3, 6, 9, 12, 15, 18, 21, 0, 0, 0, 0, 0, 0, 0, 0), b));
  y = _mm512_castps512_ps256(_mm512_permutex2var_ps(
    a, _mm512_setr_epi32(1, 4, 7, 10, 13, 16, 19, 22, 0, 0, 0, 0, 0, 0, 0, 0), b));
  z = _mm512_castps512_ps256(_mm512_permutex2var_ps(
    a, _mm512_setr_epi32(2, 5, 8, 11, 14, 17, 20, 23, 0, 0, 0, 0, 0, 0, 0, 0), b));
}

__attribute__((target("avx2,avx512f,avx512vl,avx512dq"))) inline void StoreAos8(
  float* p, __m256 x, __m256 y, __m256 z)
{
  const __m512 xy = _mm512_insertf32x8(_mm512_castps256_ps512(x), y, 1); // x0-7, y0-7
  const __m512 zz = _mm512_castps256_ps512(z);                           // z0-7 (16 and up)
  // element 3 j + k <- x_j (j), y_j (8 + j) or z_j (16 + j)
  _mm512_storeu_ps(p, _mm512_permutex2var_ps(xy,
    _mm512_setr_epi32(0, 8, 16, 1, 9, 17, 2, 10, 18, 3, 11, 19, 4, 12, 20, 5), zz));
  _mm256_storeu_ps(p + 16, _mm512_castps512_ps256(_mm512_permutex2var_ps(xy,
    _mm512_setr_epi32(13, 21, 6, 14, 22, 7, 15, 23, 0, 0, 0, 0, 0, 0, 0, 0), zz)));
}

// m0 p0 + m1 p1 + m2 p2 + m3, left to right (the scalar expression)
__attribute__((target("avx512f"))) inline __m512d Mad4(const __m512d* m, __m512d p0, __m512d p1, __m512d p2)
{
  return _mm512_add_pd(
    _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(m[0], p0), _mm512_mul_pd(m[1], p1)), _mm512_mul_pd(m[2], p2)),
    m[3]);
}

// 8 vertices per step in double (AVX-512), the scalar loop's expressions in
// the same order, so every output bit agrees with it (tested through the
// rasterizer's Simd levels). Returns how many vertices it did (a multiple
// of 8); the caller finishes the rest.
__attribute__((target("avx2,avx512f,avx512vl,avx512dq,avx512bw,bmi2"))) std::size_t TransformAvx512(
  const RasterMesh& mesh, const RasterMeshFrame& frame, int width, int height, std::size_t begin,
  std::size_t end, RasterVertices& out, const RasterVertexScratch* scratch)
{
  if (end - begin < 8 || 3 * end > 0x7fffffffu)
  {
    return 0;
  }
  const double* MV = frame.ModelView;
  const double* C = frame.ClipMatrix;
  const float* NM = frame.NormalMatrix;
  const auto [constant, gx, gy, affineMV] = MakeTransformConstants(mesh, MV, width, height);
  __m512d mv[16], c[16];
  for (int k = 0; k < 16; ++k)
  {
    mv[k] = _mm512_set1_pd(MV[k]);
    c[k] = _mm512_set1_pd(C[k]);
  }
  __m512 nm[9];
  for (int k = 0; k < 9; ++k)
  {
    nm[k] = _mm512_set1_ps(NM[k]);
  }
  const __m256i idx3 = _mm256_setr_epi32(0, 3, 6, 9, 12, 15, 18, 21);
  const __m512d zero = _mm512_setzero_pd(), one = _mm512_set1_pd(1.0), half = _mm512_set1_pd(0.5);
  const __m512d inf = _mm512_set1_pd(std::numeric_limits<double>::infinity());
  const __m512d vgx = _mm512_set1_pd(-gx), vgxp = _mm512_set1_pd(gx);
  const __m512d vgy = _mm512_set1_pd(-gy), vgyp = _mm512_set1_pd(gy);
  const __m512d minW = _mm512_set1_pd(RasterMinW);
  const __m512d vw = _mm512_set1_pd(static_cast<double>(width)), vh = _mm512_set1_pd(static_cast<double>(height));
  const __m512d scale = _mm512_set1_pd(RasterSubpixelScale), bias = _mm512_set1_pd(1073741824.0);
  const __m512i ibias = _mm512_set1_epi64(1073741824LL);
  const __m512i pairIdx = _mm512_setr_epi32(0, 16, 1, 17, 2, 18, 3, 19, 4, 20, 5, 21, 6, 22, 7, 23);
  const __m512d absMask = _mm512_castsi512_pd(_mm512_set1_epi64(0x7fffffffffffffffLL));
  // (the output arrays' data pointers read once: the vector stores below
  // may alias anything, so out's vectors would be re-read every step)
  std::uint16_t* const outOutcode = out.Outcode.data();
  std::int32_t* const outFixed = out.Fixed.data();
  float* const outWindowZ = out.WindowZ.data();
  float* const outInvW = out.InvW.data();
  // (eye positions, normals and base colours into scratch instead, vertex
  // i at i - begin, when given)
  const std::size_t localBase = scratch ? begin : 0;
  float* const outEyePosition = scratch ? scratch->EyePosition : out.EyePosition.data() + 3 * frame.VertexBase;
  float* const outEyeNormal = scratch ? scratch->EyeNormal : out.EyeNormal.data() + 3 * frame.VertexBase;
  std::uint32_t* const outRgba = scratch ? scratch->Rgba : out.Rgba.data() + frame.VertexBase;
  const double* const pointsD = mesh.PointsDouble;
  const float* const pointsF = mesh.PointsFloat;
  const float* const normals = mesh.Normals;
  const std::uint8_t* const colors = mesh.Colors;
  const std::size_t vertexBase = frame.VertexBase;
  std::size_t i = begin;
  for (; i + 8 <= end; i += 8)
  {
    const std::size_t o = vertexBase + i;
    __m512d p0, p1, p2;
    if (pointsD)
    {
      const double* b = pointsD + 3 * i;
      p0 = _mm512_i32gather_pd(idx3, b, 8);
      p1 = _mm512_i32gather_pd(idx3, b + 1, 8);
      p2 = _mm512_i32gather_pd(idx3, b + 2, 8);
    }
    else
    {
      __m256 f0, f1, f2;
      LoadAos8(pointsF + 3 * i, f0, f1, f2);
      p0 = _mm512_cvtps_pd(f0);
      p1 = _mm512_cvtps_pd(f1);
      p2 = _mm512_cvtps_pd(f2);
    }
    const __m512d ex = Mad4(mv + 0, p0, p1, p2), ey = Mad4(mv + 4, p0, p1, p2), ez = Mad4(mv + 8, p0, p1, p2);
    const __m512d cx = Mad4(c + 0, p0, p1, p2), cy = Mad4(c + 4, p0, p1, p2), cz = Mad4(c + 8, p0, p1, p2),
                  cw = Mad4(c + 12, p0, p1, p2);
    const __m512d asum = _mm512_add_pd(_mm512_add_pd(_mm512_add_pd(_mm512_and_pd(cx, absMask),
      _mm512_and_pd(cy, absMask)), _mm512_and_pd(cz, absMask)), _mm512_and_pd(cw, absMask));
    const __mmask8 finite = _mm512_cmp_pd_mask(asum, inf, _CMP_LT_OQ);
    const __m512d ncw = _mm512_sub_pd(zero, cw);
    __m256i oc = _mm256_setzero_si256();
    auto bit = [&oc](__mmask8 m, int b) __attribute__((target("avx2,avx512f,avx512vl"))) {
      oc = _mm256_mask_or_epi32(oc, m, oc, _mm256_set1_epi32(b));
    };
    bit(_mm512_cmp_pd_mask(cx, ncw, _CMP_LT_OQ), OutLeft);
    bit(_mm512_cmp_pd_mask(cx, cw, _CMP_GT_OQ), OutRight);
    bit(_mm512_cmp_pd_mask(cy, ncw, _CMP_LT_OQ), OutBottom);
    bit(_mm512_cmp_pd_mask(cy, cw, _CMP_GT_OQ), OutTop);
    bit(_mm512_cmp_pd_mask(cz, ncw, _CMP_LT_OQ), OutNear);
    bit(_mm512_cmp_pd_mask(cz, cw, _CMP_GT_OQ), OutFar);
    bit(_mm512_cmp_pd_mask(cx, _mm512_mul_pd(vgx, cw), _CMP_LT_OQ), OutGuardLeft);
    bit(_mm512_cmp_pd_mask(cx, _mm512_mul_pd(vgxp, cw), _CMP_GT_OQ), OutGuardRight);
    bit(_mm512_cmp_pd_mask(cy, _mm512_mul_pd(vgy, cw), _CMP_LT_OQ), OutGuardBottom);
    bit(_mm512_cmp_pd_mask(cy, _mm512_mul_pd(vgyp, cw), _CMP_GT_OQ), OutGuardTop);
    bit(_mm512_cmp_pd_mask(cw, minW, _CMP_LT_OQ), OutW);
    oc = _mm256_mask_mov_epi32(_mm256_set1_epi32(OutNaN), finite, oc);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(outOutcode + o), _mm256_cvtepi32_epi16(oc));
    const __mmask8 drawable = _mm256_testn_epi32_mask(oc, _mm256_set1_epi32(OutClipMask | OutNaN));
    if (drawable)
    {
      // ClipToWindow
      const __m512d iw = _mm512_div_pd(one, cw);
      const __m512d xw = _mm512_mul_pd(_mm512_add_pd(_mm512_mul_pd(_mm512_mul_pd(cx, iw), half), half), vw);
      const __m512d yw = _mm512_mul_pd(_mm512_add_pd(_mm512_mul_pd(_mm512_mul_pd(cy, iw), half), half), vh);
      auto snap = [&](__m512d v) __attribute__((target("avx2,avx512f,avx512vl,avx512dq"))) {
        const __m512i q = _mm512_cvttpd_epi64(_mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(v, scale), half), bias));
        return _mm512_cvtepi64_epi32(_mm512_sub_epi64(q, ibias));
      };
      const __m256i fx = snap(xw), fy = snap(yw);
      const __m512i fxy = _mm512_permutex2var_epi32(_mm512_castsi256_si512(fx), pairIdx, _mm512_castsi256_si512(fy));
      const __mmask16 m2 = static_cast<__mmask16>(_pdep_u32(drawable, 0x5555u) | _pdep_u32(drawable, 0xaaaau));
      _mm512_mask_storeu_epi32(outFixed + 2 * o, m2, fxy);
      __m512d zw = _mm512_add_pd(_mm512_mul_pd(_mm512_mul_pd(cz, iw), half), half);
      zw = _mm512_mask_mov_pd(zw, _mm512_cmp_pd_mask(zw, zero, _CMP_LT_OQ), zero);
      zw = _mm512_mask_mov_pd(zw, _mm512_cmp_pd_mask(zw, one, _CMP_GT_OQ), one);
      _mm256_mask_storeu_ps(outWindowZ + o, drawable, _mm512_cvtpd_ps(zw));
      _mm256_mask_storeu_ps(outInvW + o, drawable, _mm512_cvtpd_ps(iw));
    }
    __m256 epx, epy, epz;
    if (affineMV)
    {
      epx = _mm512_cvtpd_ps(ex);
      epy = _mm512_cvtpd_ps(ey);
      epz = _mm512_cvtpd_ps(ez);
    }
    else
    {
      const __m512d ew = Mad4(mv + 12, p0, p1, p2);
      const __m512d iew =
        _mm512_mask_div_pd(zero, _mm512_cmp_pd_mask(ew, zero, _CMP_NEQ_UQ), one, ew);
      epx = _mm512_cvtpd_ps(_mm512_mul_pd(ex, iew));
      epy = _mm512_cvtpd_ps(_mm512_mul_pd(ey, iew));
      epz = _mm512_cvtpd_ps(_mm512_mul_pd(ez, iew));
    }
    const std::size_t lo = i - localBase;
    float* ep = outEyePosition + 3 * lo;
    StoreAos8(ep, epx, epy, epz);
    float* en = outEyeNormal + 3 * lo;
    if (normals)
    {
      const float* nb = normals + 3 * i;
      __m256 n0, n1, n2;
      LoadAos8(nb, n0, n1, n2);
      auto row = [&](int r) __attribute__((target("avx2,avx512f,avx512vl"))) {
        return _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(_mm512_castps512_ps256(nm[3 * r]), n0),
                               _mm256_mul_ps(_mm512_castps512_ps256(nm[3 * r + 1]), n1)),
          _mm256_mul_ps(_mm512_castps512_ps256(nm[3 * r + 2]), n2));
      };
      const __m256 nx = row(0), ny = row(1), nz = row(2);
      const __m256 l2 =
        _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(nx, nx), _mm256_mul_ps(ny, ny)), _mm256_mul_ps(nz, nz));
      const __m256 il = _mm256_mask_div_ps(_mm256_setzero_ps(),
        _mm256_cmp_ps_mask(l2, _mm256_setzero_ps(), _CMP_GT_OQ), _mm256_set1_ps(1.0f), _mm256_sqrt_ps(l2));
      StoreAos8(en, _mm256_mul_ps(nx, il), _mm256_mul_ps(ny, il), _mm256_mul_ps(nz, il));
    }
    else
    {
      std::memset(en, 0, 24 * sizeof(float));
    }
    if (colors)
    {
      std::memcpy(outRgba + lo, colors + 4 * i, 32); // RGBA8 little-endian = the packed word
    }
    else
    {
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(outRgba + lo), _mm256_set1_epi32(static_cast<int>(constant)));
    }
  }
  return i - begin;
}
} // namespace
#endif

void TransformVertices(const RasterMesh& mesh, const RasterMeshFrame& frame, int width, int height,
  std::size_t begin, std::size_t end, RasterVertices& out, bool avx512, const RasterVertexScratch* scratch)
{
  const std::size_t localBase = begin;
#if SL_TRANSFORM_AVX512
  if (avx512)
  {
    begin += TransformAvx512(mesh, frame, width, height, begin, end, out, scratch);
  }
#else
  (void)avx512;
#endif
  const double* MV = frame.ModelView;
  const double* C = frame.ClipMatrix;
  const float* NM = frame.NormalMatrix;
  const auto [constant, gx, gy, affineMV] = MakeTransformConstants(mesh, MV, width, height);
  for (std::size_t i = begin; i < end; ++i)
  {
    const std::size_t o = frame.VertexBase + i;
    double p0, p1, p2;
    if (mesh.PointsDouble)
    {
      p0 = mesh.PointsDouble[3 * i];
      p1 = mesh.PointsDouble[3 * i + 1];
      p2 = mesh.PointsDouble[3 * i + 2];
    }
    else
    {
      p0 = mesh.PointsFloat[3 * i];
      p1 = mesh.PointsFloat[3 * i + 1];
      p2 = mesh.PointsFloat[3 * i + 2];
    }
    const double ex = MV[0] * p0 + MV[1] * p1 + MV[2] * p2 + MV[3];
    const double ey = MV[4] * p0 + MV[5] * p1 + MV[6] * p2 + MV[7];
    const double ez = MV[8] * p0 + MV[9] * p1 + MV[10] * p2 + MV[11];
    const double ew = affineMV ? 1.0 : MV[12] * p0 + MV[13] * p1 + MV[14] * p2 + MV[15];
    const double cx = C[0] * p0 + C[1] * p1 + C[2] * p2 + C[3];
    const double cy = C[4] * p0 + C[5] * p1 + C[6] * p2 + C[7];
    const double cz = C[8] * p0 + C[9] * p1 + C[10] * p2 + C[11];
    const double cw = C[12] * p0 + C[13] * p1 + C[14] * p2 + C[15];
    std::uint16_t oc;
    if (!(std::fabs(cx) + std::fabs(cy) + std::fabs(cz) + std::fabs(cw) <
          std::numeric_limits<double>::infinity()))
    {
      oc = OutNaN;
    }
    else
    {
      oc = 0;
      oc |= (cx < -cw) ? OutLeft : 0;
      oc |= (cx > cw) ? OutRight : 0;
      oc |= (cy < -cw) ? OutBottom : 0;
      oc |= (cy > cw) ? OutTop : 0;
      oc |= (cz < -cw) ? OutNear : 0;
      oc |= (cz > cw) ? OutFar : 0;
      oc |= (cx < -gx * cw) ? OutGuardLeft : 0;
      oc |= (cx > gx * cw) ? OutGuardRight : 0;
      oc |= (cy < -gy * cw) ? OutGuardBottom : 0;
      oc |= (cy > gy * cw) ? OutGuardTop : 0;
      oc |= (cw < RasterMinW) ? OutW : 0;
    }
    out.Outcode[o] = oc;
    if ((oc & (OutClipMask | OutNaN)) == 0)
    {
      ClipToWindow(cx, cy, cz, cw, width, height, out.Fixed[2 * o], out.Fixed[2 * o + 1],
        out.WindowZ[o], out.InvW[o]);
    }
    const double iew = affineMV ? 1.0 : ((ew != 0) ? 1.0 / ew : 0.0);
    float* ep = scratch ? scratch->EyePosition + 3 * (i - localBase) : &out.EyePosition[3 * o];
    ep[0] = static_cast<float>(ex * iew);
    ep[1] = static_cast<float>(ey * iew);
    ep[2] = static_cast<float>(ez * iew);
    float* en = scratch ? scratch->EyeNormal + 3 * (i - localBase) : &out.EyeNormal[3 * o];
    std::uint32_t& rgbaOut = scratch ? scratch->Rgba[i - localBase] : out.Rgba[o];
    if (mesh.Normals)
    {
      const float* n = mesh.Normals + 3 * i;
      float nx = NM[0] * n[0] + NM[1] * n[1] + NM[2] * n[2];
      float ny = NM[3] * n[0] + NM[4] * n[1] + NM[5] * n[2];
      float nz = NM[6] * n[0] + NM[7] * n[1] + NM[8] * n[2];
      const float l2 = nx * nx + ny * ny + nz * nz;
      const float il = l2 > 0 ? 1.0f / std::sqrt(l2) : 0.0f;
      en[0] = nx * il;
      en[1] = ny * il;
      en[2] = nz * il;
    }
    else
    {
      en[0] = en[1] = en[2] = 0.0f;
    }
    if (mesh.Colors)
    {
      const std::uint8_t* c = mesh.Colors + 4 * i;
      rgbaOut = static_cast<std::uint32_t>(c[0]) | (static_cast<std::uint32_t>(c[1]) << 8) |
        (static_cast<std::uint32_t>(c[2]) << 16) | (static_cast<std::uint32_t>(c[3]) << 24);
    }
    else
    {
      rgbaOut = constant;
    }
  }
}

} // namespace sortlast
