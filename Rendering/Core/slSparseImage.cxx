#include "slSparseImage.h"

#include <algorithm>
#include <cstring>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#define SL_SPARSE_AVX2 1
#include <immintrin.h>
#define SL_TARGET_AVX2 __attribute__((target("avx2")))
#define SL_TARGET_AVX512 __attribute__((target("avx512f,avx512bw")))
#endif

namespace sortlast
{

namespace
{
// Whether the AVX2 / AVX-512 kernels run (the CPU has them and
// slZMerge.h SetKernelSimd allows them).
inline bool UseAvx2()
{
  return KernelSimdWidth() >= 1;
}
inline bool UseAvx512()
{
  return KernelSimdWidth() >= 2;
}

#if SL_SPARSE_AVX2
// Bit k set when depth k of the 64 at z is active (integer compare of the
// bits: DepthIsActive).
SL_TARGET_AVX512 inline std::uint64_t ActiveMask64Avx512(const float* z)
{
  const __m512i one = _mm512_set1_epi32(0x3f800000);
  return static_cast<std::uint64_t>(_mm512_cmplt_epi32_mask(_mm512_loadu_si512(z), one)) |
    static_cast<std::uint64_t>(_mm512_cmplt_epi32_mask(_mm512_loadu_si512(z + 16), one)) << 16 |
    static_cast<std::uint64_t>(_mm512_cmplt_epi32_mask(_mm512_loadu_si512(z + 32), one)) << 32 |
    static_cast<std::uint64_t>(_mm512_cmplt_epi32_mask(_mm512_loadu_si512(z + 48), one)) << 48;
}
// The same for cnt < 64 depths (masked loads: nothing past z + cnt is read).
SL_TARGET_AVX512 inline std::uint64_t ActiveMaskTailAvx512(const float* z, std::size_t cnt)
{
  const __m512i one = _mm512_set1_epi32(0x3f800000);
  std::uint64_t mask = 0;
  for (std::size_t k = 0; k < cnt; k += 16)
  {
    const std::size_t c = cnt - k < 16 ? cnt - k : 16;
    const __mmask16 valid = static_cast<__mmask16>(c == 16 ? 0xffffu : (1u << c) - 1u);
    const __m512i u = _mm512_maskz_loadu_epi32(valid, z + k);
    mask |= static_cast<std::uint64_t>(_mm512_mask_cmplt_epi32_mask(valid, u, one)) << k;
  }
  return mask;
}
// ActiveMask64Avx512 / ActiveMaskTailAvx512 of cnt <= 64 pixels that also
// makes every inactive one canonical (CanonicalizeBackground with the
// background word bg) in the same reads: EncodeSparseCanonicalize's scan.
SL_TARGET_AVX512 inline std::uint64_t CanonicalActiveMaskAvx512(
  std::uint8_t* c, float* z, std::size_t cnt, std::uint32_t bg)
{
  const __m512i one = _mm512_set1_epi32(0x3f800000);
  const __m512i bgv = _mm512_set1_epi32(static_cast<int>(bg));
  std::uint64_t mask = 0;
  for (std::size_t k = 0; k < cnt; k += 16)
  {
    const std::size_t n = cnt - k < 16 ? cnt - k : 16;
    const __mmask16 valid = static_cast<__mmask16>(n == 16 ? 0xffffu : (1u << n) - 1u);
    const __m512i u = _mm512_maskz_loadu_epi32(valid, z + k);
    const __m512i col = _mm512_maskz_loadu_epi32(valid, c + 4 * k);
    const __mmask16 act = _mm512_mask_cmplt_epi32_mask(valid, u, one);
    const __mmask16 ok = _mm512_mask_cmpeq_epi32_mask(_mm512_cmpeq_epi32_mask(u, one), col, bgv);
    const __mmask16 fix = static_cast<__mmask16>(valid & ~act & ~ok);
    if (fix)
    {
      _mm512_mask_storeu_epi32(z + k, fix, one);
      _mm512_mask_storeu_epi32(c + 4 * k, fix, bgv);
    }
    mask |= static_cast<std::uint64_t>(act) << k;
  }
  return mask;
}

// First index in [i, n) whose depth is active (n if none), 64 at a time.
SL_TARGET_AVX512 std::size_t SkipInactiveAvx512(const float* z, std::size_t i, std::size_t n)
{
  for (; i + 64 <= n; i += 64)
  {
    const std::uint64_t m = ActiveMask64Avx512(z + i);
    if (m)
    {
      return i + static_cast<std::size_t>(__builtin_ctzll(m));
    }
  }
  if (i < n)
  {
    const std::uint64_t m = ActiveMaskTailAvx512(z + i, n - i);
    return m ? i + static_cast<std::size_t>(__builtin_ctzll(m)) : n;
  }
  return n;
}
// Last active index in [0, n) plus one (0 if none), 64 at a time from the end.
SL_TARGET_AVX512 std::size_t LastActiveEndAvx512(const float* z, std::size_t n)
{
  for (; n >= 64; n -= 64)
  {
    const std::uint64_t m = ActiveMask64Avx512(z + n - 64);
    if (m)
    {
      return n - static_cast<std::size_t>(__builtin_clzll(m));
    }
  }
  if (n > 0)
  {
    const std::uint64_t m = ActiveMaskTailAvx512(z, n);
    return m ? 64 - static_cast<std::size_t>(__builtin_clzll(m)) : 0;
  }
  return 0;
}
#endif
// Bit k set when pixel k of the cnt (<= 64) depths at z is active.
inline std::uint64_t ActiveMask(const float* z, std::size_t cnt)
{
  std::uint64_t mask = 0;
  std::size_t k = 0;
#if defined(__SSE2__)
  if (cnt == 64)
  {
    const __m128i one = _mm_set1_epi32(0x3f800000);
    for (; k < 64; k += 8)
    {
      const __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(z + k));
      const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(z + k + 4));
      const int ma = _mm_movemask_ps(_mm_castsi128_ps(_mm_cmplt_epi32(a, one)));
      const int mb = _mm_movemask_ps(_mm_castsi128_ps(_mm_cmplt_epi32(b, one)));
      mask |= static_cast<std::uint64_t>(ma | (mb << 4)) << k;
    }
    return mask;
  }
#endif
  for (; k < cnt; ++k)
  {
    mask |= static_cast<std::uint64_t>(DepthIsActive(z[k])) << k;
  }
  return mask;
}

// Whether any of the 16 depths at z is active (below 1: compared as integer
// bits, which order the same for the depths >= 0 the images hold).
inline bool AnyActive16(const float* z)
{
#if defined(__SSE2__)
  const __m128i one = _mm_set1_epi32(0x3f800000);
  const __m128i* q = reinterpret_cast<const __m128i*>(z);
  const __m128i a = _mm_or_si128(
    _mm_cmplt_epi32(_mm_loadu_si128(q), one), _mm_cmplt_epi32(_mm_loadu_si128(q + 1), one));
  const __m128i b = _mm_or_si128(
    _mm_cmplt_epi32(_mm_loadu_si128(q + 2), one), _mm_cmplt_epi32(_mm_loadu_si128(q + 3), one));
  return _mm_movemask_epi8(_mm_or_si128(a, b)) != 0;
#else
  std::int32_t v[16];
  std::memcpy(v, z, sizeof(v));
  int any = 0;
  for (int k = 0; k < 16; ++k)
  {
    any |= v[k] < 0x3f800000;
  }
  return any != 0;
#endif
}

// First index in [i, n) whose depth is active (n if none): blocks of 16
// tested at once (a vectorizable OR-reduction), then one by one.
inline std::size_t SkipInactive(const float* z, std::size_t i, std::size_t n)
{
#if SL_SPARSE_AVX2
  if (i < n && n - i >= 16 && UseAvx512())
  {
    return SkipInactiveAvx512(z, i, n);
  }
#endif
  while (i + 16 <= n && !AnyActive16(z + i))
  {
    i += 16;
  }
  while (i < n && !DepthIsActive(z[i]))
  {
    ++i;
  }
  return i;
}

// First index in [i, n) whose depth is inactive (n if none).
inline std::size_t SkipActive(const float* z, std::size_t i, std::size_t n)
{
  while (i + 16 <= n)
  {
    std::int32_t v[16];
    std::memcpy(v, z + i, sizeof(v));
    int all = 1;
    for (int k = 0; k < 16; ++k)
    {
      all &= v[k] < 0x3f800000;
    }
    if (!all)
    {
      break;
    }
    i += 16;
  }
  while (i < n && DepthIsActive(z[i]))
  {
    ++i;
  }
  return i;
}

// Last active index in [0, n) plus one, scanning from the end (0 if none).
inline std::size_t LastActiveEnd(const float* z, std::size_t n)
{
#if SL_SPARSE_AVX2
  if (n >= 16 && UseAvx512())
  {
    return LastActiveEndAvx512(z, n);
  }
#endif
  while (n >= 16 && !AnyActive16(z + n - 16))
  {
    n -= 16;
  }
  while (n > 0 && !DepthIsActive(z[n - 1]))
  {
    --n;
  }
  return n;
}
} // namespace

std::vector<std::int32_t> InterlacedRowMap(int h, int p2)
{
  int bits = 0;
  while ((1 << bits) < p2)
  {
    ++bits;
  }
  auto reversed = [bits](int v) {
    int r = 0;
    for (int i = 0; i < bits; ++i)
    {
      r |= ((v >> i) & 1) << (bits - 1 - i);
    }
    return r;
  };
  std::vector<std::int32_t> map(static_cast<std::size_t>(std::max(h, 0)));
  std::size_t k = 0;
  for (int cls = 0; cls < (1 << bits); ++cls)
  {
    const int residue = [&] {
      for (int r = 0; r < (1 << bits); ++r)
      {
        if (reversed(r) == cls)
        {
          return r;
        }
      }
      return 0;
    }();
    for (int row = residue; row < h; row += (1 << bits))
    {
      map[k++] = row;
    }
  }
  return map;
}

PixelRect UnionRect(const PixelRect& a, const PixelRect& b)
{
  if (a.Empty())
  {
    return b;
  }
  if (b.Empty())
  {
    return a;
  }
  PixelRect r;
  r.X0 = std::min(a.X0, b.X0);
  r.Y0 = std::min(a.Y0, b.Y0);
  r.X1 = std::max(a.X1, b.X1);
  r.Y1 = std::max(a.Y1, b.Y1);
  return r;
}

PixelRect ActiveRect(const float* depth, int w, int h)
{
  PixelRect r;
  r.X0 = w;
  r.Y0 = h;
  for (int y = 0; y < h; ++y)
  {
    const float* row = depth + static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
    const int first = static_cast<int>(SkipInactive(row, 0, static_cast<std::size_t>(w)));
    if (first == w)
    {
      continue;
    }
    const int last = static_cast<int>(LastActiveEnd(row, static_cast<std::size_t>(w))) - 1;
    r.X0 = std::min(r.X0, first);
    r.X1 = std::max(r.X1, last + 1);
    r.Y0 = std::min(r.Y0, y);
    r.Y1 = y + 1;
  }
  if (r.Empty())
  {
    r = PixelRect();
  }
  return r;
}

namespace
{

// The run list both encoders write: (inactive count, active count) pairs.
struct RunTracker
{
  std::vector<std::uint32_t>& Runs;
  std::uint32_t I = 0; // inactive pixels in the open run
  std::uint32_t A = 0; // active pixels in the open run

  void Inactive(std::size_t k)
  {
    if (this->A)
    {
      this->Runs.push_back(this->I);
      this->Runs.push_back(this->A);
      this->I = 0;
      this->A = 0;
    }
    this->I += static_cast<std::uint32_t>(k);
  }
};

struct RunBuilder : RunTracker
{
  PixelKey* Active;
  std::size_t NumberOfActive = 0;
  std::size_t W = 1;
  // exact bounds of the active pixels seen (real coordinates)
  std::size_t BX0 = ~std::size_t(0), BY0 = ~std::size_t(0), BX1 = 0, BY1 = 0;

  // Scans pixels [a, a + n) of the image arrays.
  void Scan(const std::uint8_t* color, const float* depth, std::size_t a, std::size_t n,
    std::size_t, std::size_t)
  {
    const float* z = depth + a;
    const std::uint8_t* c = color + 4 * a;
    std::size_t i = 0;
    while (i < n)
    {
      std::size_t j = SkipInactive(z, i, n);
      if (j > i)
      {
        this->Inactive(j - i);
      }
      i = j;
      j = SkipActive(z, i, n);
      if (j > i) // Scan is called within one row: the stretch is one row piece
      {
        const std::size_t y = (a + i) / this->W, x0 = (a + i) % this->W, x1 = (a + j - 1) % this->W + 1;
        this->BX0 = std::min(this->BX0, x0);
        this->BX1 = std::max(this->BX1, x1);
        this->BY0 = std::min(this->BY0, y);
        this->BY1 = std::max(this->BY1, y + 1);
      }
      // all active: the vectorized conversion (no background mapping occurs)
      KeysFromImage(c + 4 * i, z + i, j - i, this->Active + this->NumberOfActive);
      this->NumberOfActive += j - i;
      this->A += static_cast<std::uint32_t>(j - i);
      i = j;
    }
  }

  void Finish()
  {
    if (this->I || this->A)
    {
      this->Runs.push_back(this->I);
      this->Runs.push_back(this->A);
    }
  }
};

#if SL_SPARSE_AVX2
// OpaqueBuilder::Active's conversion, 8 pixels per step: ordered depth bits
// to d, RGB triples to o (16-byte stores: 4 bytes of slack beyond the last
// triple are overwritten); *alpha &= every colour word. Returns the pixels done.
SL_TARGET_AVX2 std::size_t ActiveAvx2(const std::uint8_t* c, const float* z, std::size_t len,
  unsigned char* d, std::uint8_t* o, std::uint32_t* alpha)
{
  const __m256i hi = _mm256_set1_epi32(static_cast<int>(0x80000000u));
  const __m256i shuf = _mm256_setr_epi8(0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -128, -128, -128,
    -128, 0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -128, -128, -128, -128);
  __m256i acc = _mm256_set1_epi32(-1);
  std::size_t j = 0;
  for (; j + 8 <= len; j += 8)
  {
    const __m256i u = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(z + j));
    const __m256i m = _mm256_xor_si256(u, _mm256_or_si256(_mm256_srai_epi32(u, 31), hi));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(d + 4 * j), m);
    const __m256i px = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(c + 4 * j));
    acc = _mm256_and_si256(acc, px);
    const __m256i packed = _mm256_shuffle_epi8(px, shuf);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(o + 3 * j), _mm256_castsi256_si128(packed));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(o + 3 * j + 12), _mm256_extracti128_si256(packed, 1));
  }
  alignas(32) std::uint32_t a8[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(a8), acc);
  for (int k = 0; k < 8; ++k)
  {
    *alpha &= a8[k];
  }
  return j;
}

// ActiveMask for 64 depths.
SL_TARGET_AVX2 std::uint64_t ActiveMask64Avx2(const float* z)
{
  const __m256i one = _mm256_set1_epi32(0x3f800000);
  std::uint64_t mask = 0;
  for (int k = 0; k < 64; k += 16)
  {
    const __m256i a = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(z + k));
    const __m256i b = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(z + k + 8));
    const unsigned ma = static_cast<unsigned>(_mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpgt_epi32(one, a))));
    const unsigned mb = static_cast<unsigned>(_mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpgt_epi32(one, b))));
    mask |= static_cast<std::uint64_t>(ma | (mb << 8)) << k;
  }
  return mask;
}
#endif

// ActiveMask of n <= 64 depths with the kernels of SIMD width `width`
// (KernelSimdWidth(), read once by the caller's loop).
inline std::uint64_t ActiveMaskAt(int width, const float* z, std::size_t n)
{
#if SL_SPARSE_AVX2
  if (width == 2)
  {
    return n == 64 ? ActiveMask64Avx512(z) : ActiveMaskTailAvx512(z, n);
  }
  if (width == 1 && n == 64)
  {
    return ActiveMask64Avx2(z);
  }
#else
  (void)width;
#endif
  return ActiveMask(z, n);
}

// The opaque fast path's builder: active pixels go out as ordered depth bits
// (into D) and RGB triples (into RGB, 2 bytes of slack at the end), found with
// 64-pixel activity bit masks; AlphaAnd tells whether every alpha was 255.
struct OpaqueBuilder : RunTracker
{
  unsigned char* D;
  std::uint8_t* RGB;
  std::size_t NumberOfActive = 0;
  std::uint32_t AlphaAnd = 0xffffffffu;
  std::size_t BX0 = ~std::size_t(0), BY0 = ~std::size_t(0), BX1 = 0, BY1 = 0;
  /// EncodeSparseCanonicalize: the background inactive pixels scanned become
  /// (the image arrays are then the caller's writable ones).
  const std::uint8_t* CanonBg = nullptr;
  /// The AVX-512 scan also tracks the smallest / largest ordered depth it
  /// wrote (for SparseOpaqueNear; other paths find them in a pass after).
  bool RangeTracked = false;
  std::uint32_t DLo = ~std::uint32_t(0), DHi = 0;

  void Active(const std::uint8_t* c, const float* z, std::size_t len)
  {
    this->A += static_cast<std::uint32_t>(len);
    unsigned char* d = this->D + 4 * this->NumberOfActive;
    std::uint8_t* o = this->RGB + 3 * this->NumberOfActive;
    std::size_t j = 0;
    std::uint32_t acc = 0xffffffffu;
#if SL_SPARSE_AVX2
    if (len >= 8 && UseAvx2())
    {
      j = ActiveAvx2(c, z, len, d, o, &acc);
    }
#endif
#if defined(__SSE2__)
    {
      const __m128i hi = _mm_set1_epi32(static_cast<int>(0x80000000u));
      const __m128i rgbMask = _mm_set1_epi64x(0x00ffffff00ffffffll);
      const __m128i lowMask = _mm_set1_epi64x(0x0000000000ffffffll);
      const __m128i highMask = _mm_set1_epi64x(0x0000ffffff000000ll);
      __m128i alpha = _mm_set1_epi32(-1);
      for (; j + 4 <= len; j += 4)
      {
        const __m128i u = _mm_loadu_si128(reinterpret_cast<const __m128i*>(z + j));
        const __m128i m = _mm_xor_si128(u, _mm_or_si128(_mm_srai_epi32(u, 31), hi));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(d + 4 * j), m);
        // RGBA x 4 -> RGB x 4: per 64-bit lane (p0 | p1 << 32) the 48 bits
        // (p0 & 0xffffff) | (p1 & 0xffffff) << 24; two 8-byte stores (the 2
        // bytes beyond each are overwritten next; the staging area has slack).
        const __m128i px = _mm_loadu_si128(reinterpret_cast<const __m128i*>(c + 4 * j));
        alpha = _mm_and_si128(alpha, px);
        const __m128i t = _mm_and_si128(px, rgbMask);
        const __m128i packed = _mm_or_si128(
          _mm_and_si128(t, lowMask), _mm_and_si128(_mm_srli_epi64(t, 8), highMask));
        _mm_storel_epi64(reinterpret_cast<__m128i*>(o + 3 * j), packed);
        _mm_storel_epi64(reinterpret_cast<__m128i*>(o + 3 * j + 6), _mm_srli_si128(packed, 8));
      }
      alignas(16) std::uint32_t a4[4];
      _mm_store_si128(reinterpret_cast<__m128i*>(a4), alpha);
      acc &= a4[0] & a4[1] & a4[2] & a4[3];
    }
#endif
    for (std::size_t q = j; q < len; ++q)
    {
      std::uint32_t u;
      std::memcpy(&u, z + q, 4);
      const std::uint32_t m = (u & 0x80000000u) ? ~u : (u | 0x80000000u);
      std::memcpy(d + 4 * q, &m, 4);
    }
    for (; j < len; ++j)
    {
      std::uint32_t cc;
      std::memcpy(&cc, c + 4 * j, 4);
      std::memcpy(o + 3 * j, &cc, 4); // the 4th byte is overwritten next
      acc &= cc;
    }
    this->AlphaAnd &= acc;
    this->NumberOfActive += len;
  }

#if SL_SPARSE_AVX2
  // Scan with AVX-512: per 64 pixels one activity mask (4 compares); the
  // runs come from its bit transitions, and the active pixels of each 16 go
  // out with one compress each (ordered depth bits, and RGB triples packed
  // from the compressed colours): no per-run calls, no scalar tails, and
  // the colour of 16 pixels without an active one is never read.
  SL_TARGET_AVX512 void ScanAvx512(const std::uint8_t* c, const float* z, std::size_t n,
    std::size_t x, std::size_t y)
  {
    const __m512i one = _mm512_set1_epi32(0x3f800000);
    const __m512i hi = _mm512_set1_epi32(static_cast<int>(0x80000000u));
    const __m512i shuf = _mm512_broadcast_i32x4(
      _mm_setr_epi8(0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -128, -128, -128, -128));
    const __m512i pack = _mm512_setr_epi32(0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, 15, 15, 15, 15);
    __m512i alpha = _mm512_set1_epi32(-1);
    __m512i vlo = _mm512_set1_epi32(-1), vhi = _mm512_setzero_si512();
    unsigned char* d = this->D;
    std::uint8_t* o = this->RGB;
    std::size_t na = this->NumberOfActive;
    std::size_t rowMin = ~std::size_t(0), rowMax = 0;
    const bool canonBg = this->CanonBg != nullptr;
    const std::uint32_t bg = canonBg ? LoadBits32(this->CanonBg) : 0u;
    for (std::size_t base = 0; base < n; base += 64)
    {
      const std::size_t cnt = n - base < 64 ? n - base : 64;
      const std::uint64_t valid = cnt == 64 ? ~std::uint64_t(0) : (std::uint64_t(1) << cnt) - 1;
      const std::uint64_t mask = canonBg
        ? CanonicalActiveMaskAvx512(const_cast<std::uint8_t*>(c + 4 * base), const_cast<float*>(z + base), cnt, bg)
        : cnt == 64 ? ActiveMask64Avx512(z + base)
                    : ActiveMaskTailAvx512(z + base, cnt);
      if (!mask)
      {
        this->Inactive(cnt);
        continue;
      }
      rowMin = rowMin == ~std::size_t(0) ? base + static_cast<std::size_t>(__builtin_ctzll(mask)) : rowMin;
      rowMax = base + 64 - static_cast<std::size_t>(__builtin_clzll(mask));
      // Runs: alternate stretches of inactive / active bits.
      std::size_t pos = 0;
      while (pos < cnt)
      {
        const std::uint64_t above = valid & (~std::uint64_t(0) << pos);
        const std::uint64_t act = mask & above;
        if (!act)
        {
          this->Inactive(cnt - pos);
          break;
        }
        const std::size_t t = static_cast<std::size_t>(__builtin_ctzll(act));
        if (t > pos)
        {
          this->Inactive(t - pos);
        }
        const std::uint64_t inv = ~mask & valid & (~std::uint64_t(0) << t);
        const std::size_t e = inv ? static_cast<std::size_t>(__builtin_ctzll(inv)) : cnt;
        this->A += static_cast<std::uint32_t>(e - t);
        pos = e;
      }
      // The active pixels, 16 at a time.
      for (std::size_t k = 0; k < cnt; k += 16)
      {
        const __mmask16 mk = static_cast<__mmask16>(mask >> k);
        if (!mk)
        {
          continue;
        }
        const std::size_t m = static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(mk)));
        const __m512i u = _mm512_maskz_loadu_epi32(mk, z + base + k);
        const __m512i ord = _mm512_xor_si512(u, _mm512_or_si512(_mm512_srai_epi32(u, 31), hi));
        vlo = _mm512_mask_min_epu32(vlo, mk, vlo, ord);
        vhi = _mm512_mask_max_epu32(vhi, mk, vhi, ord);
        const __mmask16 out = static_cast<__mmask16>(m == 16 ? 0xffffu : (1u << m) - 1u);
        _mm512_mask_storeu_epi32(d + 4 * na, out, _mm512_maskz_compress_epi32(mk, ord));
        const __m512i px = _mm512_maskz_loadu_epi32(mk, c + 4 * (base + k));
        alpha = _mm512_mask_and_epi32(alpha, mk, alpha, px);
        const __m512i packed =
          _mm512_permutexvar_epi32(pack, _mm512_shuffle_epi8(_mm512_maskz_compress_epi32(mk, px), shuf));
        _mm512_mask_storeu_epi8(o + 3 * na, (std::uint64_t(1) << (3 * m)) - 1, packed);
        na += m;
      }
    }
    this->NumberOfActive = na;
    this->AlphaAnd &= static_cast<std::uint32_t>(_mm512_reduce_and_epi32(alpha));
    this->RangeTracked = true;
    this->DLo = std::min(this->DLo, static_cast<std::uint32_t>(_mm512_reduce_min_epu32(vlo)));
    this->DHi = std::max(this->DHi, static_cast<std::uint32_t>(_mm512_reduce_max_epu32(vhi)));
    if (rowMax)
    {
      this->BX0 = std::min(this->BX0, x + rowMin);
      this->BX1 = std::max(this->BX1, x + rowMax);
      this->BY0 = std::min(this->BY0, y);
      this->BY1 = std::max(this->BY1, y + 1);
    }
  }
#endif

  // Pixels [a, a + n) of the image arrays: one row piece starting at (x, y).
  void Scan(const std::uint8_t* color, const float* depth, std::size_t a, std::size_t n,
    std::size_t x, std::size_t y)
  {
#if SL_SPARSE_AVX2
    if (UseAvx512())
    {
      this->ScanAvx512(color + 4 * a, depth + a, n, x, y);
      return;
    }
#endif
    const float* z = depth + a;
    const std::uint8_t* c = color + 4 * a;
    std::size_t rowMin = ~std::size_t(0), rowMax = 0;
    constexpr std::size_t npos = ~std::size_t(0);
    std::size_t open = npos;
    const int width = KernelSimdWidth();
    for (std::size_t base = 0; base < n; base += 64)
    {
      const std::size_t cnt = std::min<std::size_t>(64, n - base);
      const std::uint64_t mask = ActiveMaskAt(width, z + base, cnt);
      // Active runs are emitted whole (one Active() call per run, not per
      // 64-pixel block): `open` is where the current active run began.
      const std::uint64_t valid = cnt == 64 ? ~std::uint64_t(0) : (std::uint64_t(1) << cnt) - 1;
      if (this->CanonBg && (mask & valid) != valid)
      {
        // The block is in L1 now: its inactive pixels' colours are one more
        // read of lines the next pass would otherwise fetch again.
        CanonicalizeBackground(const_cast<std::uint8_t*>(c + 4 * base), const_cast<float*>(z + base),
          cnt, this->CanonBg);
      }
      std::size_t pos = 0;
      while (pos < cnt)
      {
        const std::uint64_t above = valid & (~std::uint64_t(0) << pos);
        if (open != npos)
        {
          const std::uint64_t inv = ~mask & above;
          if (!inv)
          {
            break; // the run goes on in the next block
          }
          const std::size_t t = static_cast<std::size_t>(__builtin_ctzll(inv));
          this->Active(c + 4 * open, z + open, base + t - open);
          rowMin = std::min(rowMin, open);
          rowMax = std::max(rowMax, base + t);
          open = npos;
          pos = t;
        }
        const std::uint64_t m = mask & (valid & (~std::uint64_t(0) << pos));
        if (!m)
        {
          this->Inactive(cnt - pos);
          break;
        }
        const std::size_t t = static_cast<std::size_t>(__builtin_ctzll(m));
        if (t > pos)
        {
          this->Inactive(t - pos);
        }
        open = base + t;
        pos = t;
      }
    }
    if (open != npos)
    {
      this->Active(c + 4 * open, z + open, n - open);
      rowMin = std::min(rowMin, open);
      rowMax = n;
    }
    if (rowMax)
    {
      this->BX0 = std::min(this->BX0, x + rowMin);
      this->BX1 = std::max(this->BX1, x + rowMax);
      this->BY0 = std::min(this->BY0, y);
      this->BY1 = std::max(this->BY1, y + 1);
    }
  }

  void Finish()
  {
    if (this->I || this->A)
    {
      this->Runs.push_back(this->I);
      this->Runs.push_back(this->A);
    }
    if (!this->NumberOfActive)
    {
      this->BX0 = this->BY0 = this->BX1 = this->BY1 = 0;
    }
  }
};

void WriteHeader(PixelKey* out, const SparseHeader& h)
{
  std::memcpy(out, &h, sizeof(h));
}

// The smallest and largest of the n ordered depth words at d (n > 0).
#if SL_SPARSE_AVX2
SL_TARGET_AVX512 void DepthRangeAvx512(const unsigned char* d, std::size_t n, std::uint32_t* lo,
  std::uint32_t* hi)
{
  __m512i vlo = _mm512_set1_epi32(-1), vhi = _mm512_setzero_si512();
  for (std::size_t j = 0; j < n; j += 16)
  {
    const std::size_t cnt = n - j < 16 ? n - j : 16;
    const __mmask16 m = static_cast<__mmask16>(cnt == 16 ? 0xffffu : (1u << cnt) - 1u);
    const __m512i v = _mm512_maskz_loadu_epi32(m, d + 4 * j);
    vlo = _mm512_mask_min_epu32(vlo, m, vlo, v);
    vhi = _mm512_mask_max_epu32(vhi, m, vhi, v);
  }
  *lo = static_cast<std::uint32_t>(_mm512_reduce_min_epu32(vlo));
  *hi = static_cast<std::uint32_t>(_mm512_reduce_max_epu32(vhi));
}

SL_TARGET_AVX2 std::size_t DepthRangeAvx2(const unsigned char* d, std::size_t n, std::uint32_t* lo,
  std::uint32_t* hi)
{
  __m256i vlo = _mm256_set1_epi32(-1), vhi = _mm256_setzero_si256();
  std::size_t j = 0;
  for (; j + 8 <= n; j += 8)
  {
    const __m256i v = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(d + 4 * j));
    vlo = _mm256_min_epu32(vlo, v);
    vhi = _mm256_max_epu32(vhi, v);
  }
  alignas(32) std::uint32_t a[8], b[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(a), vlo);
  _mm256_store_si256(reinterpret_cast<__m256i*>(b), vhi);
  for (int k = 0; k < 8; ++k)
  {
    *lo = std::min(*lo, a[k]);
    *hi = std::max(*hi, b[k]);
  }
  return j;
}

// CompactDepth24 (below), 16 words a step, the tail masked.
SL_TARGET_AVX512 void CompactDepth24Avx512(unsigned char* d, std::size_t n, std::uint32_t base)
{
  const __m512i shuf = _mm512_broadcast_i32x4(
    _mm_setr_epi8(0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -128, -128, -128, -128));
  const __m512i pack = _mm512_setr_epi32(0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, 15, 15, 15, 15);
  const __m512i b = _mm512_set1_epi32(static_cast<int>(base));
  for (std::size_t j = 0; j < n; j += 16)
  {
    const std::size_t cnt = n - j < 16 ? n - j : 16;
    const __mmask16 m = static_cast<__mmask16>(cnt == 16 ? 0xffffu : (1u << cnt) - 1u);
    const __m512i v = _mm512_sub_epi32(_mm512_maskz_loadu_epi32(m, d + 4 * j), b);
    // loaded before the store: the store ends at 3j + 48 <= 4(j + 16)
    _mm512_mask_storeu_epi8(d + 3 * j, (std::uint64_t(1) << (3 * cnt)) - 1,
      _mm512_permutexvar_epi32(pack, _mm512_shuffle_epi8(v, shuf)));
  }
}

// 8 words a step (32-byte stores: [3j, 3j + 32) ends before the next
// unread word 4(j + 8)); returns the words done.
SL_TARGET_AVX2 std::size_t CompactDepth24Avx2(unsigned char* d, std::size_t n, std::uint32_t base)
{
  const __m256i shuf = _mm256_setr_epi8(0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -128, -128, -128,
    -128, 0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -128, -128, -128, -128);
  const __m256i perm = _mm256_setr_epi32(0, 1, 2, 4, 5, 6, 7, 7);
  const __m256i b = _mm256_set1_epi32(static_cast<int>(base));
  std::size_t j = 0;
  for (; j + 8 <= n; j += 8)
  {
    const __m256i v =
      _mm256_sub_epi32(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(d + 4 * j)), b);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(d + 3 * j),
      _mm256_permutevar8x32_epi32(_mm256_shuffle_epi8(v, shuf), perm));
  }
  return j;
}
#endif

void DepthRange(const unsigned char* d, std::size_t n, std::uint32_t* lo, std::uint32_t* hi)
{
  *lo = ~std::uint32_t(0);
  *hi = 0;
  std::size_t j = 0;
#if SL_SPARSE_AVX2
  if (UseAvx512())
  {
    DepthRangeAvx512(d, n, lo, hi);
    return;
  }
  if (UseAvx2())
  {
    j = DepthRangeAvx2(d, n, lo, hi);
  }
#endif
  for (; j < n; ++j)
  {
    const std::uint32_t v = LoadBits32(d + 4 * j);
    *lo = std::min(*lo, v);
    *hi = std::max(*hi, v);
  }
}

// In place: the n ordered depth words at d become n 3-byte little-endian
// offsets (word - base, < 2^24) at d; byte 3n may be overwritten.
void CompactDepth24(unsigned char* d, std::size_t n, std::uint32_t base)
{
  std::size_t j = 0;
#if SL_SPARSE_AVX2
  if (UseAvx512())
  {
    CompactDepth24Avx512(d, n, base);
    return;
  }
  if (UseAvx2())
  {
    j = CompactDepth24Avx2(d, n, base);
  }
#endif
  for (; j < n; ++j)
  {
    // [3j, 3j + 4) ends before the next unread word at 4(j + 1)
    StoreBits32(d + 3 * j, LoadBits32(d + 4 * j) - base);
  }
}

} // namespace

// Walks the span [begin, end) (virtual pixels with rowMap) row piece by row
// piece: b.Inactive(k) for pixels known inactive (outside rect), b.Scan(color,
// depth, real offset, length, x, y) for pieces inside it.
template <typename B>
void DriveSpan(B& b, const std::uint8_t* color, const float* depth, std::size_t w,
  std::size_t begin, std::size_t end, const PixelRect& rect, const std::int32_t* rowMap)
{
  const std::size_t n = end > begin ? end - begin : 0;
  if (n > 0 && rowMap && !rect.Empty())
  {
    // Virtual rows: virtual pixel v lies in real row rowMap[v / w].
    const std::size_t x0 = static_cast<std::size_t>(std::max(rect.X0, 0));
    const std::size_t x1 = std::min(static_cast<std::size_t>(std::max(rect.X1, 0)), w);
    std::size_t p = begin;
    while (p < end)
    {
      const std::size_t vy = p / w;
      const std::size_t rowStart = vy * w;
      const std::size_t segEnd = std::min(rowStart + w, end);
      const std::int32_t y = rowMap[vy];
      if (y < rect.Y0 || y >= rect.Y1)
      {
        b.Inactive(segEnd - p);
      }
      else
      {
        const std::size_t a = std::min(std::max(rowStart + x0, p), segEnd);
        const std::size_t c = std::max(std::min(rowStart + x1, segEnd), a);
        if (a > p)
        {
          b.Inactive(a - p);
        }
        if (c > a)
        {
          b.Scan(color, depth, static_cast<std::size_t>(y) * w + (a - rowStart), c - a, a - rowStart,
            static_cast<std::size_t>(y));
        }
        if (segEnd > c)
        {
          b.Inactive(segEnd - c);
        }
      }
      p = segEnd;
    }
  }
  else if (n > 0)
  {
    if (rect.Empty())
    {
      b.Inactive(n);
    }
    else
    {
      const std::size_t x0 = static_cast<std::size_t>(std::max(rect.X0, 0));
      const std::size_t x1 = std::min(static_cast<std::size_t>(std::max(rect.X1, 0)), w);
      const std::size_t y0 = static_cast<std::size_t>(std::max(rect.Y0, 0));
      const std::size_t y1 = static_cast<std::size_t>(std::max(rect.Y1, 0));
      // Rows before the rectangle in one go.
      std::size_t p = begin;
      const std::size_t rectStart = std::min(std::max(y0 * w, begin), end);
      if (rectStart > p)
      {
        b.Inactive(rectStart - p);
        p = rectStart;
      }
      const std::size_t rectEnd = std::max(std::min(y1 * w, end), p);
      while (p < rectEnd)
      {
        const std::size_t y = p / w;
        const std::size_t rowStart = y * w;
        const std::size_t segEnd = std::min(rowStart + w, rectEnd);
        const std::size_t a = std::min(std::max(rowStart + x0, p), segEnd);
        const std::size_t c = std::max(std::min(rowStart + x1, segEnd), a);
        if (a > p)
        {
          b.Inactive(a - p);
        }
        if (c > a)
        {
          b.Scan(color, depth, a, c - a, a - rowStart, y);
        }
        if (segEnd > c)
        {
          b.Inactive(segEnd - c);
        }
        p = segEnd;
      }
      if (end > p)
      {
        b.Inactive(end - p);
      }
    }
  }
}

namespace
{
std::size_t EncodeSparseImpl(const std::uint8_t* color, const float* depth, int width,
  std::size_t begin, std::size_t end, const PixelRect& rect, std::vector<PixelKey>& out,
  std::vector<std::uint32_t>& scratchRuns, const std::int32_t* rowMap, PixelRect* bounds,
  const std::uint8_t* canonBg);
}

std::size_t EncodeSparse(const std::uint8_t* color, const float* depth, int width,
  std::size_t begin, std::size_t end, const PixelRect& rect, std::vector<PixelKey>& out,
  std::vector<std::uint32_t>& scratchRuns, const std::int32_t* rowMap, PixelRect* bounds)
{
  return EncodeSparseImpl(
    color, depth, width, begin, end, rect, out, scratchRuns, rowMap, bounds, nullptr);
}

std::size_t EncodeSparseCanonicalize(std::uint8_t* color, float* depth, int width,
  std::size_t begin, std::size_t end, const PixelRect& rect, std::vector<PixelKey>& out,
  std::vector<std::uint32_t>& scratchRuns, const std::uint8_t background[4],
  const std::int32_t* rowMap, PixelRect* bounds)
{
  return EncodeSparseImpl(
    color, depth, width, begin, end, rect, out, scratchRuns, rowMap, bounds, background);
}

namespace
{
std::size_t EncodeSparseImpl(const std::uint8_t* color, const float* depth, int width,
  std::size_t begin, std::size_t end, const PixelRect& rect, std::vector<PixelKey>& out,
  std::vector<std::uint32_t>& scratchRuns, const std::int32_t* rowMap, PixelRect* bounds,
  const std::uint8_t* canonBg)
{
  const std::size_t n = end > begin ? end - begin : 0;
  // One spare word: room for the fast path's RGB staging (below).
  const std::size_t words = SparseBound(n) / 8 + 1;
  if (out.size() < words)
  {
    out.resize(words);
  }
  scratchRuns.clear();
  const std::size_t w = static_cast<std::size_t>(width > 0 ? width : 1);
  // Fast path: every active alpha 255 (what an opaque renderer writes),
  // written straight into the SparseOpaque layout in one pass: depth bits
  // from byte 32, RGB staged from byte 32 + 4n (3n + 2 bytes fit in the 4n + 8
  // left), moved down behind the depths at the end.
  {
    unsigned char* bytesOut = reinterpret_cast<unsigned char*>(out.data() + 4);
    std::uint8_t* rgb = bytesOut + 4 * n;
    OpaqueBuilder ob{ { scratchRuns }, bytesOut, rgb };
    ob.CanonBg = canonBg; // the general path below then reads canonical pixels (same keys when active)
    DriveSpan(ob, color, depth, w, begin, end, rect, rowMap);
    ob.Finish();
    const std::size_t pairs = scratchRuns.size() / 2;
    const std::size_t A = ob.NumberOfActive;
    const bool opaqueOk = A > 0 && (ob.AlphaAnd >> 24) == 0xffu;
    // SparseOpaqueNear would be smaller than the full span (and than
    // SparseOpaque: its 4 extra bytes pay off above 4 pixels) if the depth
    // range fits in 24 bits.
    const bool nearSmaller = opaqueOk && A > 4 && 6 * A + 8 * pairs + 4 <= 8 * n;
    std::uint32_t lo = 0, hi = ~std::uint32_t(0);
    if (nearSmaller)
    {
      if (ob.RangeTracked)
      {
        lo = ob.DLo;
        hi = ob.DHi;
      }
      else
      {
        DepthRange(bytesOut, A, &lo, &hi);
      }
    }
    // The header of either opaque form (they differ in Format only).
    const auto opaqueHeader = [&](std::uint32_t format) {
      SparseHeader h;
      h.Format = format;
      h.Pixels = static_cast<std::uint32_t>(n);
      h.Runs = static_cast<std::uint32_t>(pairs);
      h.Active = static_cast<std::uint32_t>(A);
      h.X0 = static_cast<int>(ob.BX0);
      h.Y0 = static_cast<int>(ob.BY0);
      h.X1 = static_cast<int>(ob.BX1);
      h.Y1 = static_cast<int>(ob.BY1);
      return h;
    };
    if (nearSmaller && hi - lo <= 0xffffffu)
    {
      // SparseOpaqueNear: 3-byte depth offsets from lo, 6 bytes per pixel.
      const SparseHeader h = opaqueHeader(SparseHeader::SparseOpaqueNear);
      WriteHeader(out.data(), h);
      CompactDepth24(bytesOut, A, lo);
      std::memmove(bytesOut + 3 * A, rgb, 3 * A);
      std::memcpy(bytesOut + 6 * A, scratchRuns.data(), 8 * pairs);
      std::memcpy(bytesOut + 6 * A + 8 * pairs, &lo, 4);
      if (bounds)
      {
        *bounds = PixelRect{ h.X0, h.Y0, h.X1, h.Y1 };
      }
      return sizeof(SparseHeader) + 6 * A + 8 * pairs + 4;
    }
    if (opaqueOk && 7 * A + 8 * pairs <= 8 * n)
    {
      const SparseHeader h = opaqueHeader(SparseHeader::SparseOpaque);
      WriteHeader(out.data(), h);
      if (4 * A != 4 * n)
      {
        std::memmove(bytesOut + 4 * A, rgb, 3 * A);
      }
      std::memcpy(bytesOut + 7 * A, scratchRuns.data(), 8 * pairs);
      if (bounds)
      {
        *bounds = PixelRect{ h.X0, h.Y0, h.X1, h.Y1 };
      }
      return sizeof(SparseHeader) + 7 * A + 8 * pairs;
    }
    if (A == 0) // nothing active: header + runs
    {
      SparseHeader h;
      h.Format = SparseHeader::Sparse;
      h.Pixels = static_cast<std::uint32_t>(n);
      h.Runs = static_cast<std::uint32_t>(pairs);
      h.Active = 0;
      h.X0 = h.Y0 = h.X1 = h.Y1 = 0;
      WriteHeader(out.data(), h);
      std::memcpy(bytesOut, scratchRuns.data(), 8 * pairs);
      if (bounds)
      {
        *bounds = PixelRect();
      }
      return sizeof(SparseHeader) + 8 * pairs;
    }
    scratchRuns.clear();
  }
  // General path (translucent alphas, or Raw).
  RunBuilder b{ { scratchRuns }, out.data() + 4 };
  b.W = w;
  DriveSpan(b, color, depth, w, begin, end, rect, rowMap);
  b.Finish();

  PixelRect exact;
  if (b.NumberOfActive)
  {
    exact.X0 = static_cast<int>(b.BX0);
    exact.Y0 = static_cast<int>(b.BY0);
    exact.X1 = static_cast<int>(b.BX1);
    exact.Y1 = static_cast<int>(b.BY1);
  }
  if (bounds)
  {
    *bounds = exact;
  }
  SparseHeader h;
  h.Pixels = static_cast<std::uint32_t>(n);
  h.X0 = exact.X0;
  h.Y0 = exact.Y0;
  h.X1 = exact.X1;
  h.Y1 = exact.Y1;
  const std::size_t pairs = scratchRuns.size() / 2;
  // Opaque: every active alpha is 255 (what an opaque renderer writes): store
  // depths and RGB only, 7 bytes per active pixel instead of 8.
  bool opaque = b.NumberOfActive > 0;
  {
    const PixelKey* act = out.data() + 4;
    for (std::size_t i = 0; i < b.NumberOfActive && opaque; ++i)
    {
      opaque = (act[i] & 0xff000000ull) == 0xff000000ull;
    }
  }
  const std::size_t sparseBytes = (opaque ? 7 : 8) * b.NumberOfActive + 8 * pairs;
  if (sparseBytes > 8 * n)
  {
    h.Format = SparseHeader::Raw;
    h.Runs = 0;
    h.Active = static_cast<std::uint32_t>(n);
    WriteHeader(out.data(), h);
    PixelKey* o = out.data() + 4;
    for (std::size_t i = 0; i < n; ++i)
    {
      const std::size_t v = begin + i;
      const std::size_t r = rowMap ? static_cast<std::size_t>(rowMap[v / w]) * w + v % w : v;
      o[i] = MakeKey(depth[r], color + 4 * r);
    }
    return SparseBound(n);
  }
  const std::size_t A = b.NumberOfActive;
  PixelKey* act = out.data() + 4;
  h.Runs = static_cast<std::uint32_t>(pairs);
  h.Active = static_cast<std::uint32_t>(A);
  if (!opaque)
  {
    h.Format = SparseHeader::Sparse;
    WriteHeader(out.data(), h);
    if (pairs)
    {
      std::memcpy(act + A, scratchRuns.data(), 8 * pairs);
    }
    return sizeof(SparseHeader) + 8 * (A + pairs);
  }
  h.Format = SparseHeader::SparseOpaque;
  WriteHeader(out.data(), h);
  thread_local std::vector<unsigned char> rgb;
  rgb.resize(3 * A);
  for (std::size_t i = 0; i < A; ++i)
  {
    const std::uint32_t c = static_cast<std::uint32_t>(act[i]);
    rgb[3 * i + 0] = static_cast<unsigned char>(c);
    rgb[3 * i + 1] = static_cast<unsigned char>(c >> 8);
    rgb[3 * i + 2] = static_cast<unsigned char>(c >> 16);
  }
  unsigned char* bytesOut = reinterpret_cast<unsigned char*>(act);
  for (std::size_t i = 0; i < A; ++i)
  {
    // In place and in order: bytes [4i, 4i + 4) belong to keys already read.
    const std::uint32_t m = static_cast<std::uint32_t>(act[i] >> 32);
    std::memcpy(bytesOut + 4 * i, &m, 4);
  }
  std::memcpy(bytesOut + 4 * A, rgb.data(), 3 * A);
  if (pairs)
  {
    std::memcpy(bytesOut + 7 * A, scratchRuns.data(), 8 * pairs);
  }
  return sizeof(SparseHeader) + 7 * A + 8 * pairs;
}
} // namespace

namespace
{
// Depth bits back from ordered bits (slZMerge.h DepthFromOrderedBits).
inline std::uint32_t UnorderBits(std::uint32_t m)
{
  return m ^ (static_cast<std::uint32_t>(static_cast<std::int32_t>(~m) >> 31) | 0x80000000u);
}

// The ordered depth bits of incoming pixel j: a word at d + 4j, or with
// Near a 3-byte offset at d + 3j plus base (the 4-byte load stays inside the
// message: the RGB triples follow).
template <bool Near>
inline std::uint32_t LoadOrdered(const unsigned char* d, std::size_t j, std::uint32_t base)
{
  return Near ? (LoadBits32(d + 3 * j) & 0x00ffffffu) + base : LoadBits32(d + 4 * j);
}

#if SL_SPARSE_AVX2
// 8 triples at c (exactly bytes [0, 24) are read) -> 8 words, high byte 0.
SL_TARGET_AVX2 inline __m256i LoadTriples8Avx2(const unsigned char* c)
{
  const __m256i shuf = _mm256_setr_epi8(0, 1, 2, -128, 3, 4, 5, -128, 6, 7, 8, -128, 9, 10, 11,
    -128, 4, 5, 6, -128, 7, 8, 9, -128, 10, 11, 12, -128, 13, 14, 15, -128);
  const __m128i lo = _mm_loadu_si128(reinterpret_cast<const __m128i*>(c));
  const __m128i hi = _mm_loadu_si128(reinterpret_cast<const __m128i*>(c + 8));
  const __m256i rgb = _mm256_inserti128_si256(_mm256_castsi128_si256(lo), hi, 1);
  return _mm256_shuffle_epi8(rgb, shuf);
}

// 8 RGB triples at c (exactly bytes [0, 24) are read) -> 8 RGBA words, alpha 255.
SL_TARGET_AVX2 inline __m256i LoadRgb8Avx2(const unsigned char* c)
{
  return _mm256_or_si256(LoadTriples8Avx2(c), _mm256_set1_epi32(static_cast<int>(0xff000000u)));
}

// 8 incoming ordered depth words (LoadOrdered).
template <bool Near>
SL_TARGET_AVX2 inline __m256i LoadOrdered8Avx2(const unsigned char* d, std::size_t j, __m256i base)
{
  return Near ? _mm256_add_epi32(LoadTriples8Avx2(d + 3 * j), base)
              : _mm256_loadu_si256(reinterpret_cast<const __m256i*>(d + 4 * j));
}

// Depth bits from ordered bits, 8 at a time (UnorderBits below).
SL_TARGET_AVX2 inline __m256i UnorderBits8Avx2(__m256i m)
{
  const __m256i sign = _mm256_set1_epi32(static_cast<int>(0x80000000u));
  const __m256i notm = _mm256_xor_si256(m, _mm256_set1_epi32(-1));
  return _mm256_xor_si256(m, _mm256_or_si256(_mm256_srai_epi32(notm, 31), sign));
}

// MergeOpaque (with Cull, SparseDecode::Cull), 8 pixels per step; returns the pixels
// done (a multiple of 8).
template <bool Near, bool Cull>
SL_TARGET_AVX2 std::size_t MergeOpaqueAvx2(std::uint8_t* color, float* depth,
  const unsigned char* d, const unsigned char* c, std::size_t l, std::uint32_t base)
{
  const __m256i sign = _mm256_set1_epi32(static_cast<int>(0x80000000u));
  const __m256i belowOne = _mm256_set1_epi32(0x3f7fffff);
  const __m256i vbase = _mm256_set1_epi32(static_cast<int>(base));
  std::size_t j = 0;
  for (; j + 8 <= l; j += 8)
  {
    __m256i* pz = reinterpret_cast<__m256i*>(depth + j);
    __m256i* pc = reinterpret_cast<__m256i*>(color + 4 * j);
    const __m256i mi = LoadOrdered8Avx2<Near>(d, j, vbase);
    const __m256i ci = LoadRgb8Avx2(c + 3 * j);
    const __m256i u = _mm256_loadu_si256(pz), oc = _mm256_loadu_si256(pc);
    const __m256i mo = _mm256_xor_si256(u, _mm256_or_si256(_mm256_srai_epi32(u, 31), sign));
    // unsigned comparisons as signed ones of sign-flipped values
    const __m256i lt = _mm256_cmpgt_epi32(_mm256_xor_si256(mo, sign), _mm256_xor_si256(mi, sign));
    const __m256i eq = _mm256_cmpeq_epi32(mi, mo);
    const __m256i inactive = _mm256_cmpgt_epi32(u, belowOne);
    if constexpr (Cull)
    {
      // own active, incoming key <= own key
      const __m256i cgt = _mm256_cmpgt_epi32(_mm256_xor_si256(ci, sign), _mm256_xor_si256(oc, sign));
      const __m256i cull = _mm256_andnot_si256(inactive, _mm256_or_si256(lt, _mm256_andnot_si256(cgt, eq)));
      _mm256_maskstore_epi32(reinterpret_cast<int*>(depth + j), cull, _mm256_set1_epi32(0x3f800000));
    }
    else
    {
      const __m256i clt = _mm256_cmpgt_epi32(_mm256_xor_si256(oc, sign), _mm256_xor_si256(ci, sign));
      const __m256i take = _mm256_or_si256(_mm256_or_si256(inactive, lt), _mm256_and_si256(eq, clt));
      _mm256_storeu_si256(pz, _mm256_blendv_epi8(u, UnorderBits8Avx2(mi), take));
      _mm256_storeu_si256(pc, _mm256_blendv_epi8(oc, ci, take));
    }
  }
  return j;
}

// WriteOpaque, 8 pixels per step; returns the pixels done.
template <bool Near>
SL_TARGET_AVX2 std::size_t WriteOpaqueAvx2(std::uint8_t* color, float* depth,
  const unsigned char* d, const unsigned char* c, std::size_t l, std::uint32_t base)
{
  const __m256i vbase = _mm256_set1_epi32(static_cast<int>(base));
  std::size_t j = 0;
  for (; j + 8 <= l; j += 8)
  {
    const __m256i mi = LoadOrdered8Avx2<Near>(d, j, vbase);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(depth + j), UnorderBits8Avx2(mi));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(color + 4 * j), LoadRgb8Avx2(c + 3 * j));
  }
  return j;
}
#endif

#if SL_SPARSE_AVX2
// Up to 16 triples at c (exactly 3 cnt bytes read, masked) -> words, high byte 0.
SL_TARGET_AVX512 inline __m512i LoadTriples16Avx512(const unsigned char* c, std::size_t cnt)
{
  const __m512i spread = _mm512_setr_epi32(0, 1, 2, 0, 3, 4, 5, 0, 6, 7, 8, 0, 9, 10, 11, 0);
  const __m512i shuf = _mm512_broadcast_i32x4(
    _mm_setr_epi8(0, 1, 2, -128, 3, 4, 5, -128, 6, 7, 8, -128, 9, 10, 11, -128));
  const __m512i raw = _mm512_maskz_loadu_epi8((std::uint64_t(1) << (3 * cnt)) - 1, c);
  return _mm512_shuffle_epi8(_mm512_permutexvar_epi32(spread, raw), shuf);
}

// Up to 16 RGB triples at c (exactly 3 cnt bytes read, masked) -> RGBA
// words with alpha 255.
SL_TARGET_AVX512 inline __m512i LoadRgb16Avx512(const unsigned char* c, std::size_t cnt)
{
  return _mm512_or_si512(
    LoadTriples16Avx512(c, cnt), _mm512_set1_epi32(static_cast<int>(0xff000000u)));
}

// Up to 16 incoming ordered depth words (LoadOrdered), masked by m.
template <bool Near>
SL_TARGET_AVX512 inline __m512i LoadOrdered16Avx512(
  const unsigned char* d, std::size_t j, std::size_t cnt, __mmask16 m, __m512i base)
{
  return Near ? _mm512_maskz_add_epi32(m, LoadTriples16Avx512(d + 3 * j, cnt), base)
              : _mm512_maskz_loadu_epi32(m, d + 4 * j);
}

// MergeOpaque (with Cull, SparseDecode::Cull), 16 pixels a step, the tail
// masked (any l).
template <bool Near, bool Cull>
SL_TARGET_AVX512 void MergeOpaqueAvx512(std::uint8_t* color, float* depth,
  const unsigned char* d, const unsigned char* c, std::size_t l, std::uint32_t base)
{
  const __m512i sign = _mm512_set1_epi32(static_cast<int>(0x80000000u));
  const __m512i belowOne = _mm512_set1_epi32(0x3f7fffff);
  const __m512i vbase = _mm512_set1_epi32(static_cast<int>(base));
  for (std::size_t j = 0; j < l; j += 16)
  {
    const std::size_t cnt = l - j < 16 ? l - j : 16;
    const __mmask16 m = static_cast<__mmask16>(cnt == 16 ? 0xffffu : (1u << cnt) - 1u);
    const __m512i mi = LoadOrdered16Avx512<Near>(d, j, cnt, m, vbase);
    const __m512i ci = LoadRgb16Avx512(c + 3 * j, cnt);
    const __m512i u = _mm512_maskz_loadu_epi32(m, depth + j);
    const __m512i oc = _mm512_maskz_loadu_epi32(m, color + 4 * j);
    const __m512i mo = _mm512_xor_si512(u, _mm512_or_si512(_mm512_srai_epi32(u, 31), sign));
    const __mmask16 inactive = _mm512_cmpgt_epi32_mask(u, belowOne);
    const __mmask16 lt = _mm512_cmplt_epu32_mask(mi, mo), eq = _mm512_cmpeq_epi32_mask(mi, mo);
    if constexpr (Cull)
    {
      const __mmask16 cull = static_cast<__mmask16>(
        m & ~inactive & (lt | (eq & _mm512_cmple_epu32_mask(ci, oc))));
      _mm512_mask_storeu_epi32(depth + j, cull, _mm512_set1_epi32(0x3f800000));
    }
    else
    {
      const __mmask16 take =
        static_cast<__mmask16>(m & (inactive | lt | (eq & _mm512_cmplt_epu32_mask(ci, oc))));
      const __m512i notm = _mm512_xor_si512(mi, _mm512_set1_epi32(-1));
      const __m512i z = _mm512_xor_si512(mi, _mm512_or_si512(_mm512_srai_epi32(notm, 31), sign));
      _mm512_mask_storeu_epi32(depth + j, take, z);
      _mm512_mask_storeu_epi32(color + 4 * j, take, ci);
    }
  }
}

// WriteOpaque, 16 pixels a step, the tail masked.
template <bool Near>
SL_TARGET_AVX512 void WriteOpaqueAvx512(std::uint8_t* color, float* depth,
  const unsigned char* d, const unsigned char* c, std::size_t l, std::uint32_t base)
{
  const __m512i sign = _mm512_set1_epi32(static_cast<int>(0x80000000u));
  const __m512i vbase = _mm512_set1_epi32(static_cast<int>(base));
  for (std::size_t j = 0; j < l; j += 16)
  {
    const std::size_t cnt = l - j < 16 ? l - j : 16;
    const __mmask16 m = static_cast<__mmask16>(cnt == 16 ? 0xffffu : (1u << cnt) - 1u);
    const __m512i mi = LoadOrdered16Avx512<Near>(d, j, cnt, m, vbase);
    const __m512i notm = _mm512_xor_si512(mi, _mm512_set1_epi32(-1));
    _mm512_mask_storeu_epi32(
      depth + j, m, _mm512_xor_si512(mi, _mm512_or_si512(_mm512_srai_epi32(notm, 31), sign)));
    _mm512_mask_storeu_epi32(color + 4 * j, m, LoadRgb16Avx512(c + 3 * j, cnt));
  }
}
#endif

// The SIMD dispatch of the opaque kernels below: the AVX-512 form does all
// l pixels (masked tail); else the AVX2 form the multiple of 8 it returns;
// the scalar form pixel by pixel does the rest. (SL_SIMD_ONLY: the vector
// forms' calls exist only where they are compiled.)
#if SL_SPARSE_AVX2
#define SL_SIMD_ONLY(...) __VA_ARGS__
#else
#define SL_SIMD_ONLY(...)
#endif
template <typename Avx512, typename Avx2, typename Scalar>
inline void DispatchOpaque(std::size_t l, Avx512&& avx512, Avx2&& avx2, Scalar&& scalar)
{
  std::size_t j0 = 0;
#if SL_SPARSE_AVX2
  if (UseAvx512())
  {
    avx512();
    return;
  }
  if (l >= 8 && UseAvx2())
  {
    j0 = avx2();
  }
#else
  (void)avx512;
  (void)avx2;
#endif
  for (std::size_t j = j0; j < l; ++j)
  {
    scalar(j);
  }
}

// z-merge of l opaque incoming pixels (ordered depth bits d, or with Near
// 3-byte offsets from base; RGB triples c) into (color, depth): the smaller
// key wins (slZMerge.h), every incoming pixel is active. With Cull,
// SparseDecode::Cull instead: an active destination pixel whose key is >=
// the incoming one's gets depth 1.0f (inactive); no other write.
template <bool Near, bool Cull>
inline void MergeOpaque(std::uint8_t* color, float* depth, const unsigned char* d,
  const unsigned char* c, std::size_t l, std::uint32_t base)
{
  DispatchOpaque(
    l, [&] { SL_SIMD_ONLY(MergeOpaqueAvx512<Near, Cull>(color, depth, d, c, l, base);) },
    [&]() -> std::size_t { SL_SIMD_ONLY(return MergeOpaqueAvx2<Near, Cull>(color, depth, d, c, l, base);) return 0; },
    [&](std::size_t j) {
      const std::uint32_t u = LoadBits32(depth + j), oc = LoadBits32(color + 4 * j);
      const std::uint32_t mi = LoadOrdered<Near>(d, j, base);
      const std::uint32_t ci = (LoadBits32(c + 3 * j) & 0x00ffffffu) | 0xff000000u;
      const std::int32_t su = static_cast<std::int32_t>(u);
      const std::uint32_t mo = u ^ (static_cast<std::uint32_t>(su >> 31) | 0x80000000u);
      if constexpr (Cull)
      {
        if ((su < 0x3f800000) & ((mi < mo) | ((mi == mo) & (ci <= oc))))
        {
          StoreBits32(depth + j, 0x3f800000u);
        }
      }
      else
      {
        const bool take = (su >= 0x3f800000) | (mi < mo) | ((mi == mo) & (ci < oc));
        StoreBits32(depth + j, take ? UnorderBits(mi) : u);
        StoreBits32(color + 4 * j, take ? ci : oc);
      }
    });
}

template <bool Near>
inline void WriteOpaque(std::uint8_t* color, float* depth, const unsigned char* d,
  const unsigned char* c, std::size_t l, std::uint32_t base)
{
  DispatchOpaque(
    l, [&] { SL_SIMD_ONLY(WriteOpaqueAvx512<Near>(color, depth, d, c, l, base);) },
    [&]() -> std::size_t { SL_SIMD_ONLY(return WriteOpaqueAvx2<Near>(color, depth, d, c, l, base);) return 0; },
    [&](std::size_t j) {
      StoreBits32(depth + j, UnorderBits(LoadOrdered<Near>(d, j, base)));
      StoreBits32(color + 4 * j, (LoadBits32(c + 3 * j) & 0x00ffffffu) | 0xff000000u);
    });
}

// SparseDecode::Cull of n incoming keys (any, BackgroundKey allowed).
inline void CullKeys(std::uint8_t* color, float* depth, const PixelKey* in, std::size_t n)
{
  for (std::size_t j = 0; j < n; ++j)
  {
    if (DepthIsActive(depth[j]) && in[j] <= MakeKey(depth[j], color + 4 * j))
    {
      StoreBits32(depth + j, 0x3f800000u);
    }
  }
}

// Copy (WriteOpaque), cull or z-merge (MergeOpaque) of l opaque incoming
// pixels.
template <bool Near>
inline void PlaceOpaque(SparseDecode mode, std::uint8_t* color, float* depth,
  const unsigned char* d, const unsigned char* c, std::size_t l, std::uint32_t base)
{
  if (mode == SparseDecode::Copy)
  {
    WriteOpaque<Near>(color, depth, d, c, l, base);
  }
  else if (mode == SparseDecode::Cull)
  {
    MergeOpaque<Near, true>(color, depth, d, c, l, base);
  }
  else
  {
    MergeOpaque<Near, false>(color, depth, d, c, l, base);
  }
}

// Copy, cull or z-merge (MergeFinal's canonicalisation aside: `finalBg`) of
// l incoming keys.
inline void PlaceKeys(SparseDecode mode, std::uint8_t* color, float* depth, const PixelKey* k,
  std::size_t l, const std::uint8_t* background, const std::uint8_t* finalBg)
{
  if (mode == SparseDecode::Copy)
  {
    WriteKeysToImage(color, depth, k, l, background);
  }
  else if (mode == SparseDecode::Cull)
  {
    CullKeys(color, depth, k, l);
  }
  else
  {
    MergeKeysIntoImage(color, depth, k, l, finalBg);
  }
}

// Calls f(real offset, length) for the real pieces of virtual pixels [v, v + len).
template <typename F>
inline void ForSegments(const std::int32_t* rowMap, std::size_t w, std::size_t v, std::size_t len, F&& f)
{
  if (!rowMap)
  {
    if (len)
    {
      f(v, len);
    }
    return;
  }
  while (len)
  {
    const std::size_t vy = v / w, off = v % w;
    const std::size_t l = std::min(len, w - off);
    f(static_cast<std::size_t>(rowMap[vy]) * w + off, l);
    v += l;
    len -= l;
  }
}
} // namespace

void GrowActiveBounds(const float* depth, int width, std::size_t offset, std::size_t n,
  PixelRect* bounds)
{
  const std::size_t w = static_cast<std::size_t>(width > 0 ? width : 1);
  std::size_t p = offset;
  const std::size_t end = offset + n;
  while (p < end)
  {
    const std::size_t rowStart = p - p % w;
    const std::size_t segEnd = std::min(rowStart + w, end);
    const std::size_t first = SkipInactive(depth, p, segEnd);
    if (first < segEnd)
    {
      const std::size_t last = p + LastActiveEnd(depth + p, segEnd - p); // one past
      const int y = static_cast<int>(rowStart / w);
      const PixelRect r{ static_cast<int>(first - rowStart), y, static_cast<int>(last - rowStart), y + 1 };
      *bounds = UnionRect(*bounds, r);
    }
    p = segEnd;
  }
}

void CanonicalizeRowExtents(std::uint8_t* color, float* depth, int width, int y0, int y1,
  const std::uint8_t background[4], std::int32_t* first, std::int32_t* last, PixelRect* bounds)
{
  const std::size_t w = static_cast<std::size_t>(width > 0 ? width : 0);
  for (int y = y0; y < y1; ++y)
  {
    const std::size_t row = static_cast<std::size_t>(y) * w;
    const float* z = depth + row;
    const std::size_t f = SkipInactive(z, 0, w);
    if (f == w)
    {
      first[y] = static_cast<std::int32_t>(w);
      last[y] = 0;
      continue;
    }
    const std::size_t l = LastActiveEnd(z, w);
    CanonicalizeBackground(color + 4 * (row + f), depth + row + f, l - f, background);
    first[y] = static_cast<std::int32_t>(f);
    last[y] = static_cast<std::int32_t>(l);
    *bounds = UnionRect(*bounds, PixelRect{ static_cast<int>(f), y, static_cast<int>(l), y + 1 });
  }
}

void CanonicalizeOutsideExtents(std::uint8_t* color, float* depth, int width, const PixelRect& rect,
  const std::uint8_t background[4], const std::int32_t* first, const std::int32_t* last)
{
  const std::size_t w = static_cast<std::size_t>(width > 0 ? width : 0);
  const int x0 = std::max(rect.X0, 0), x1 = std::min(rect.X1, width);
  for (int y = std::max(rect.Y0, 0); y < rect.Y1 && x0 < x1; ++y)
  {
    if (first[y] < 0)
    {
      continue;
    }
    const std::size_t row = static_cast<std::size_t>(y) * w;
    // [x0, min(first, x1)) and [max(last, x0), x1); one piece for a row without active pixels
    const int a = std::min(std::max(first[y], x0), x1);
    const int b = std::max(std::min(last[y], x1), a);
    if (a > x0)
    {
      CanonicalizeBackground(color + 4 * (row + x0), depth + row + x0, static_cast<std::size_t>(a - x0), background);
    }
    if (x1 > b)
    {
      CanonicalizeBackground(color + 4 * (row + b), depth + row + b, static_cast<std::size_t>(x1 - b), background);
    }
  }
}

namespace
{
// CanonicalizeBackground of the real pixels [offset, offset + n), growing
// *active by the rectangle of the active pixels met: row piece by row piece,
// each one pass (CanonicalizeBackgroundExtent) instead of a canonicalisation
// and a second read of the depths (GrowActiveBounds).
void CanonicalizeTracked(std::uint8_t* color, float* depth, std::size_t w, std::size_t offset,
  std::size_t n, const std::uint8_t background[4], PixelRect* active)
{
  std::size_t p = offset;
  const std::size_t end = offset + n;
  while (p < end)
  {
    const std::size_t rowStart = p - p % w;
    const std::size_t segEnd = std::min(rowStart + w, end);
    std::size_t first = 0, last = 0;
    CanonicalizeBackgroundExtent(color + 4 * p, depth + p, segEnd - p, background, &first, &last);
    if (first < last)
    {
      const int y = static_cast<int>(rowStart / w);
      const int x = static_cast<int>(p - rowStart);
      *active = UnionRect(
        *active, PixelRect{ x + static_cast<int>(first), y, x + static_cast<int>(last), y + 1 });
    }
    p = segEnd;
  }
}
} // namespace

void CanonicalizeRange(std::uint8_t* color, float* depth, int width, std::size_t offset,
  std::size_t n, const std::uint8_t background[4], const PixelRect* rect, PixelRect* active)
{
  if (!rect)
  {
    if (active)
    {
      CanonicalizeTracked(color, depth, static_cast<std::size_t>(width > 0 ? width : 1), offset, n,
        background, active);
    }
    else
    {
      CanonicalizeBackground(color + 4 * offset, depth + offset, n, background);
    }
    return;
  }
  if (rect->Empty() || n == 0)
  {
    return;
  }
  const std::size_t w = static_cast<std::size_t>(width > 0 ? width : 1);
  const std::size_t x0 = static_cast<std::size_t>(std::max(rect->X0, 0));
  const std::size_t x1 = std::min(static_cast<std::size_t>(std::max(rect->X1, 0)), w);
  const std::size_t y0 = static_cast<std::size_t>(std::max(rect->Y0, 0));
  const std::size_t y1 = static_cast<std::size_t>(std::max(rect->Y1, 0));
  const std::size_t end = offset + n;
  std::size_t p = std::max(offset, y0 * w);
  const std::size_t stop = std::min(end, y1 * w);
  while (p < stop)
  {
    const std::size_t rowStart = p - p % w;
    const std::size_t segEnd = std::min(rowStart + w, stop);
    const std::size_t a = std::max(p, rowStart + x0);
    const std::size_t b = std::min(segEnd, rowStart + x1);
    if (b > a && active)
    {
      CanonicalizeTracked(color, depth, w, a, b - a, background, active);
    }
    else if (b > a)
    {
      CanonicalizeBackground(color + 4 * a, depth + a, b - a, background);
    }
    p = segEnd;
  }
}

namespace
{
// Set bits among bits [a, b) of words.
inline std::size_t CountBits(const std::uint64_t* words, std::size_t a, std::size_t b)
{
  std::size_t c = 0;
  while (a < b)
  {
    const std::size_t k = a / 64, lo = a % 64;
    const std::size_t hi = std::min<std::size_t>(64, lo + (b - a));
    std::uint64_t m = words[k] >> lo;
    if (hi - lo < 64)
    {
      m &= (std::uint64_t(1) << (hi - lo)) - 1;
    }
    c += static_cast<std::size_t>(__builtin_popcountll(m));
    a += hi - lo;
  }
  return c;
}
} // namespace

void ActiveTileCounts(const float* depth, int w, int h, int tiles, const PixelRect& rect,
  std::uint32_t* counts)
{
  if (tiles <= 0)
  {
    return;
  }
  std::fill(counts, counts + static_cast<std::size_t>(tiles) * static_cast<std::size_t>(tiles), 0u);
  const int x0 = std::max(rect.X0, 0), x1 = std::min(rect.X1, w);
  const int y0 = std::max(rect.Y0, 0), y1 = std::min(rect.Y1, h);
  if (x0 >= x1 || y0 >= y1)
  {
    return;
  }
  auto edge = [tiles](int k, int extent) {
    return static_cast<int>(static_cast<std::int64_t>(k) * extent / tiles);
  };
  // Per row: the activity bits of [x0, x1) (bit i = pixel x0 + i), then per
  // tile column a popcount of its bits.
  const std::size_t span = static_cast<std::size_t>(x1 - x0);
  std::vector<std::uint64_t> bits((span + 63) / 64);
  std::vector<std::size_t> colA(static_cast<std::size_t>(tiles)), colB(static_cast<std::size_t>(tiles));
  for (int tx = 0; tx < tiles; ++tx)
  {
    const int ca = std::max(edge(tx, w), x0), cb = std::min(edge(tx + 1, w), x1);
    colA[static_cast<std::size_t>(tx)] = ca < cb ? static_cast<std::size_t>(ca - x0) : 0;
    colB[static_cast<std::size_t>(tx)] = ca < cb ? static_cast<std::size_t>(cb - x0) : 0;
  }
  const int width = KernelSimdWidth();
  for (int ty = 0; ty < tiles; ++ty)
  {
    const int ra = std::max(edge(ty, h), y0), rb = std::min(edge(ty + 1, h), y1);
    std::uint32_t* out = counts + static_cast<std::size_t>(ty) * static_cast<std::size_t>(tiles);
    for (int y = ra; y < rb; ++y)
    {
      const float* row = depth + static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + x0;
      for (std::size_t i = 0; i < span; i += 64)
      {
        bits[i / 64] = ActiveMaskAt(width, row + i, std::min<std::size_t>(64, span - i));
      }
      for (int tx = 0; tx < tiles; ++tx)
      {
        out[tx] += static_cast<std::uint32_t>(
          CountBits(bits.data(), colA[static_cast<std::size_t>(tx)], colB[static_cast<std::size_t>(tx)]));
      }
    }
  }
}

bool DecodeSparse(const void* data, std::size_t bytes, std::uint8_t* color, float* depth,
  int width, std::size_t begin, std::size_t end, SparseDecode mode, const std::uint8_t* background,
  PixelRect* rect, const std::int32_t* rowMap, const PixelRect* canonicalize, PixelRect* ownActive)
{
  if (mode != SparseDecode::MergeFinal)
  {
    ownActive = nullptr;
  }
  const std::size_t pixels = end > begin ? end - begin : 0;
  const std::size_t w = static_cast<std::size_t>(width > 0 ? width : 1);
  if (bytes < sizeof(SparseHeader) ||
    ((mode == SparseDecode::MergeFinal || mode == SparseDecode::Copy) && !background))
  {
    return false;
  }
  SparseHeader h;
  std::memcpy(&h, data, sizeof(h));
  if (h.Pixels != pixels)
  {
    return false;
  }
  const PixelKey* keys = static_cast<const PixelKey*>(data) + 4;
  const std::uint8_t* finalBg = mode == SparseDecode::MergeFinal ? background : nullptr;
  if (h.Format == SparseHeader::Raw)
  {
    if (bytes != SparseBound(pixels))
    {
      return false;
    }
    const PixelKey* k = keys;
    ForSegments(rowMap, w, begin, pixels, [&](std::size_t r, std::size_t l) {
      PlaceKeys(mode, color + 4 * r, depth + r, k, l, background, finalBg);
      if (ownActive)
      {
        GrowActiveBounds(depth, width, r, l, ownActive); // the result's own: a superset, exact
      }
      k += l;
    });
  }
  else if (h.Format == SparseHeader::Sparse || h.Format == SparseHeader::SparseOpaque ||
    h.Format == SparseHeader::SparseOpaqueNear)
  {
    const bool near = h.Format == SparseHeader::SparseOpaqueNear;
    const bool opaque = near || h.Format == SparseHeader::SparseOpaque;
    const std::size_t payload = (near ? 6 : opaque ? 7 : 8) * static_cast<std::size_t>(h.Active);
    if (h.Active > pixels ||
      bytes != sizeof(SparseHeader) + payload + 8 * std::size_t(h.Runs) + (near ? 4 : 0))
    {
      return false;
    }
    const unsigned char* runs =
      static_cast<const unsigned char*>(data) + sizeof(SparseHeader) + payload;
    // Opaque: ordered depth bits (Near: 3-byte offsets from base, stored
    // after the runs) and RGB triples, merged straight from the message (a
    // 4-byte load per triple: the runs follow, so it stays inside).
    const unsigned char* od = static_cast<const unsigned char*>(data) + sizeof(SparseHeader);
    const unsigned char* oc = od + (near ? 3 : 4) * std::size_t(h.Active);
    std::uint32_t base = 0;
    if (near)
    {
      std::memcpy(&base, runs + 8 * std::size_t(h.Runs), 4);
    }
    std::size_t pos = 0;
    std::size_t used = 0;
    for (std::uint32_t r = 0; r < h.Runs; ++r)
    {
      std::uint32_t ia[2];
      std::memcpy(ia, runs + 8 * std::size_t(r), 8);
      if (ia[0] > pixels - pos || ia[1] > pixels - pos - ia[0] || ia[1] > h.Active - used)
      {
        return false;
      }
      if (mode == SparseDecode::Copy || mode == SparseDecode::MergeFinal)
      {
        ForSegments(rowMap, w, begin + pos, ia[0], [&](std::size_t r, std::size_t l) {
          if (mode == SparseDecode::Copy)
          {
            FillBackground(color + 4 * r, depth + r, l, background);
          }
          else
          {
            CanonicalizeRange(color, depth, width, r, l, background, canonicalize, ownActive);
          }
        });
      }
      pos += ia[0];
      if (opaque)
      {
        std::size_t k = used;
        ForSegments(rowMap, w, begin + pos, ia[1], [&](std::size_t r, std::size_t l) {
          if (near)
          {
            PlaceOpaque<true>(mode, color + 4 * r, depth + r, od + 3 * k, oc + 3 * k, l, base);
          }
          else
          {
            PlaceOpaque<false>(mode, color + 4 * r, depth + r, od + 4 * k, oc + 3 * k, l, 0);
          }
          k += l;
        });
      }
      else
      {
        const PixelKey* k = keys + used;
        ForSegments(rowMap, w, begin + pos, ia[1], [&](std::size_t r, std::size_t l) {
          PlaceKeys(mode, color + 4 * r, depth + r, k, l, background, nullptr);
          k += l;
        });
      }
      pos += ia[1];
      used += ia[1];
    }
    if (pos != pixels || used != h.Active)
    {
      return false;
    }
  }
  else
  {
    return false;
  }
  if (rect)
  {
    rect->X0 = h.X0;
    rect->Y0 = h.Y0;
    rect->X1 = h.X1;
    rect->Y1 = h.Y1;
  }
  return true;
}

} // namespace sortlast
