#include "slZMerge.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#if defined(__GNUC__) && defined(__x86_64__) && !defined(__clang__)
#define SL_MULTIVERSION __attribute__((target_clones("avx2", "default")))
#else
#define SL_MULTIVERSION
#endif

#if defined(__GNUC__) && defined(__x86_64__)
#define SL_ZMERGE_AVX512 1
#include <atomic>
#include <immintrin.h>
#define SL_TARGET_AVX512 __attribute__((target("avx512f,avx512bw")))
#endif

namespace sortlast
{

namespace
{
#if SL_ZMERGE_AVX512
std::atomic<int> KernelSimdLevel{ static_cast<int>(KernelSimd::Best) };
int CpuSimdWidth()
{
  static const int width = !__builtin_cpu_supports("avx2") ? 0
    : (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw")) ? 2
                                                                              : 1;
  return width;
}
#endif
} // namespace

void SetKernelSimd(KernelSimd level)
{
#if SL_ZMERGE_AVX512
  KernelSimdLevel.store(static_cast<int>(level), std::memory_order_relaxed);
#else
  (void)level;
#endif
}

int KernelSimdWidth()
{
#if SL_ZMERGE_AVX512
  const int level = KernelSimdLevel.load(std::memory_order_relaxed);
  const int cpu = CpuSimdWidth();
  if (level == static_cast<int>(KernelSimd::Portable))
  {
    return 0;
  }
  return level == static_cast<int>(KernelSimd::Avx2) ? (cpu < 1 ? cpu : 1) : cpu;
#else
  return 0;
#endif
}

SL_MULTIVERSION
void KeysFromImage(const std::uint8_t* rgba, const float* depth, std::size_t n, PixelKey* keys)
{
  // memcpy loads: no aliasing of the byte / float storage as integers.
  for (std::size_t i = 0; i < n; ++i)
  {
    std::uint32_t u, c;
    std::memcpy(&u, depth + i, 4);
    std::memcpy(&c, rgba + 4 * i, 4);
    const std::uint32_t m = (u & 0x80000000u) ? ~u : (u | 0x80000000u);
    const PixelKey k = (static_cast<PixelKey>(m) << 32) | c;
    keys[i] = m < 0xbf800000u ? k : BackgroundKey;
  }
}

SL_MULTIVERSION
void ImageFromKeys(const PixelKey* keys, std::size_t n, const std::uint8_t background[4],
  std::uint8_t* rgba, float* depth)
{
  std::uint32_t bg;
  std::memcpy(&bg, background, 4);
  const std::uint32_t one = 0x3f800000u;
  for (std::size_t i = 0; i < n; ++i)
  {
    const PixelKey k = keys[i];
    const std::uint32_t m = static_cast<std::uint32_t>(k >> 32);
    const std::uint32_t u = (m & 0x80000000u) ? (m & 0x7fffffffu) : ~m;
    const bool active = k != BackgroundKey;
    const std::uint32_t c = active ? static_cast<std::uint32_t>(k) : bg;
    const std::uint32_t z = active ? u : one;
    std::memcpy(rgba + 4 * i, &c, 4);
    std::memcpy(depth + i, &z, 4);
  }
}

SL_MULTIVERSION
void MergeKeys(PixelKey* dst, const PixelKey* src, std::size_t n)
{
  for (std::size_t i = 0; i < n; ++i)
  {
    const PixelKey a = dst[i];
    const PixelKey b = src[i];
    dst[i] = b < a ? b : a;
  }
}

namespace
{
inline PixelKey KeyOf(std::uint32_t u, std::uint32_t c)
{
  const std::uint32_t m = (u & 0x80000000u) ? ~u : (u | 0x80000000u);
  return m < 0xbf800000u ? ((static_cast<PixelKey>(m) << 32) | c) : BackgroundKey;
}
inline std::uint32_t DepthBitsOfKey(PixelKey k)
{
  const std::uint32_t m = static_cast<std::uint32_t>(k >> 32);
  return (m & 0x80000000u) ? (m & 0x7fffffffu) : ~m;
}
} // namespace

#if defined(__SSE2__)
namespace
{
// Four pixels' keys as signed-comparable (high, low) halves: high = the
// ordered depth bits ^ 0x80000000, low = packed RGBA ^ 0x80000000, and both
// 0x7fffffff for inactive pixels (BackgroundKey); an active high is always
// below 0x3f800000, so the order is the key order of slZMerge.h.
struct Keys4
{
  __m128i Hi, Lo, Active;
};
inline Keys4 KeysOf4(__m128i u, __m128i c)
{
  const __m128i one = _mm_set1_epi32(0x3f800000);
  const __m128i top = _mm_set1_epi32(static_cast<int>(0x80000000u));
  const __m128i max = _mm_set1_epi32(0x7fffffff);
  Keys4 k;
  k.Active = _mm_cmplt_epi32(u, one);
  const __m128i hi = _mm_xor_si128(u, _mm_srli_epi32(_mm_srai_epi32(u, 31), 1));
  const __m128i lo = _mm_xor_si128(c, top);
  k.Hi = _mm_or_si128(_mm_and_si128(k.Active, hi), _mm_andnot_si128(k.Active, max));
  k.Lo = _mm_or_si128(_mm_and_si128(k.Active, lo), _mm_andnot_si128(k.Active, max));
  return k;
}
inline __m128i Select(__m128i m, __m128i a, __m128i b) // m ? a : b
{
  return _mm_or_si128(_mm_and_si128(m, a), _mm_andnot_si128(m, b));
}
// Of four pixels: those neither active nor already (background, 1.0f).
inline __m128i NotCanonical4(__m128i u, __m128i c, __m128i active, __m128i one, __m128i bgv)
{
  const __m128i ok = _mm_and_si128(_mm_cmpeq_epi32(u, one), _mm_cmpeq_epi32(c, bgv));
  return _mm_andnot_si128(_mm_or_si128(active, ok), _mm_set1_epi32(-1));
}
// The slow path of a block of 16 from i that needs it: every inactive pixel
// becomes (bg, 1.0f).
inline void CanonicalizeBlock16(std::uint8_t* color, float* depth, std::size_t i, std::uint32_t bg)
{
  for (std::size_t k = i; k < i + 16; ++k)
  {
    if (static_cast<std::int32_t>(LoadBits32(depth + k)) >= 0x3f800000)
    {
      StoreBits32(depth + k, 0x3f800000u);
      StoreBits32(color + 4 * k, bg);
    }
  }
}
} // namespace
#endif

SL_MULTIVERSION
void MergeImageSpan(std::uint8_t* color, float* depth, const std::uint8_t* inColor,
  const float* inDepth, std::size_t n, const std::uint8_t* background)
{
  std::size_t i0 = 0;
#if defined(__SSE2__)
  {
    const __m128i bgv = _mm_set1_epi32(background ? static_cast<int>(LoadBits32(background)) : 0);
    const __m128i onev = _mm_set1_epi32(0x3f800000);
    for (; i0 + 4 <= n; i0 += 4)
    {
      __m128i* pz = reinterpret_cast<__m128i*>(depth + i0);
      __m128i* pc = reinterpret_cast<__m128i*>(color + 4 * i0);
      const __m128i u = _mm_loadu_si128(pz), c = _mm_loadu_si128(pc);
      const __m128i ui = _mm_loadu_si128(reinterpret_cast<const __m128i*>(inDepth + i0));
      const __m128i ci = _mm_loadu_si128(reinterpret_cast<const __m128i*>(inColor + 4 * i0));
      const Keys4 k = KeysOf4(u, c), ki = KeysOf4(ui, ci);
      const __m128i take = _mm_or_si128(_mm_cmplt_epi32(ki.Hi, k.Hi),
        _mm_and_si128(_mm_cmpeq_epi32(ki.Hi, k.Hi), _mm_cmplt_epi32(ki.Lo, k.Lo)));
      __m128i z = Select(take, ui, u), col = Select(take, ci, c);
      if (background)
      {
        const __m128i active = Select(take, ki.Active, k.Active);
        z = Select(active, z, onev);
        col = Select(active, col, bgv);
      }
      _mm_storeu_si128(pz, z);
      _mm_storeu_si128(pc, col);
    }
  }
#endif
  if (!background)
  {
    for (std::size_t i = i0; i < n; ++i)
    {
      const std::uint32_t u = LoadBits32(depth + i), c = LoadBits32(color + 4 * i);
      const std::uint32_t ui = LoadBits32(inDepth + i), ci = LoadBits32(inColor + 4 * i);
      const bool take = KeyOf(ui, ci) < KeyOf(u, c);
      StoreBits32(depth + i, take ? ui : u);
      StoreBits32(color + 4 * i, take ? ci : c);
    }
    return;
  }
  const std::uint32_t bg = LoadBits32(background), one = 0x3f800000u;
  for (std::size_t i = i0; i < n; ++i)
  {
    const std::uint32_t u = LoadBits32(depth + i), c = LoadBits32(color + 4 * i);
    const std::uint32_t ui = LoadBits32(inDepth + i), ci = LoadBits32(inColor + 4 * i);
    const PixelKey k = KeyOf(u, c), ki = KeyOf(ui, ci);
    const PixelKey w = ki < k ? ki : k;
    const bool active = w != BackgroundKey;
    StoreBits32(depth + i, active ? (ki < k ? ui : u) : one);
    StoreBits32(color + 4 * i, active ? static_cast<std::uint32_t>(w) : bg);
  }
}

SL_MULTIVERSION
void MergeKeysIntoImage(std::uint8_t* color, float* depth, const PixelKey* in, std::size_t n,
  const std::uint8_t* background)
{
  const std::uint32_t bg = background ? LoadBits32(background) : 0u;
  const bool canonical = background != nullptr;
  for (std::size_t i = 0; i < n; ++i)
  {
    const std::uint32_t u = LoadBits32(depth + i), c = LoadBits32(color + 4 * i);
    const PixelKey k = KeyOf(u, c), ki = in[i];
    if (ki < k)
    {
      StoreBits32(depth + i, DepthBitsOfKey(ki));
      StoreBits32(color + 4 * i, static_cast<std::uint32_t>(ki));
    }
    else if (canonical && k == BackgroundKey && (u != 0x3f800000u || c != bg))
    {
      StoreBits32(depth + i, 0x3f800000u);
      StoreBits32(color + 4 * i, bg);
    }
  }
}

void WriteKeysToImage(std::uint8_t* color, float* depth, const PixelKey* in, std::size_t n,
  const std::uint8_t background[4])
{
  const std::uint32_t bg = LoadBits32(background);
  for (std::size_t i = 0; i < n; ++i)
  {
    const PixelKey k = in[i];
    const bool active = k != BackgroundKey;
    StoreBits32(depth + i, active ? DepthBitsOfKey(k) : 0x3f800000u);
    StoreBits32(color + 4 * i, active ? static_cast<std::uint32_t>(k) : bg);
  }
}

#if SL_ZMERGE_AVX512
namespace
{
// Of 16 pixels (depth bits u, colours c): the inactive ones not (bg, 1.0f).
SL_TARGET_AVX512 inline __mmask16 NotCanonical16(__m512i u, __m512i c, __m512i one, __m512i bgv)
{
  const __mmask16 inactive = _mm512_cmpge_epi32_mask(u, one);
  const __mmask16 ok = _mm512_mask_cmpeq_epi32_mask(_mm512_cmpeq_epi32_mask(u, one), c, bgv);
  return static_cast<__mmask16>(inactive & ~ok);
}

// CanonicalizeBackground (and the extent of the active pixels when first is
// given), 16 pixels a step with masked loads for the tail: every length in
// one loop, writing only the pixels that need it (masked stores).
SL_TARGET_AVX512 void CanonicalizeAvx512(std::uint8_t* color, float* depth, std::size_t n,
  std::uint32_t bg, std::size_t* first, std::size_t* last)
{
  const __m512i one = _mm512_set1_epi32(0x3f800000);
  const __m512i bgv = _mm512_set1_epi32(static_cast<int>(bg));
  std::size_t fa = n, la = 0;
  std::size_t i = 0;
  // Four blocks of 16 at a time (one branch per 64 pixels: usually nothing
  // to fix, so only loads and compares).
  for (; i + 64 <= n; i += 64)
  {
    __m512i u[4];
    __mmask16 fix[4];
    for (int k = 0; k < 4; ++k)
    {
      u[k] = _mm512_loadu_si512(depth + i + 16 * k);
      const __m512i c = _mm512_loadu_si512(color + 4 * (i + 16 * k));
      fix[k] = NotCanonical16(u[k], c, one, bgv);
    }
    if ((fix[0] | fix[1] | fix[2] | fix[3]) != 0)
    {
      for (int k = 0; k < 4; ++k)
      {
        _mm512_mask_storeu_epi32(depth + i + 16 * k, fix[k], one);
        _mm512_mask_storeu_epi32(color + 4 * (i + 16 * k), fix[k], bgv);
      }
    }
    if (first)
    {
      const std::uint64_t act = static_cast<std::uint64_t>(_mm512_cmplt_epi32_mask(u[0], one)) |
        static_cast<std::uint64_t>(_mm512_cmplt_epi32_mask(u[1], one)) << 16 |
        static_cast<std::uint64_t>(_mm512_cmplt_epi32_mask(u[2], one)) << 32 |
        static_cast<std::uint64_t>(_mm512_cmplt_epi32_mask(u[3], one)) << 48;
      if (act)
      {
        fa = fa == n ? i + static_cast<std::size_t>(__builtin_ctzll(act)) : fa;
        la = i + 64 - static_cast<std::size_t>(__builtin_clzll(act));
      }
    }
  }
  for (; i < n; i += 16)
  {
    const std::size_t cnt = n - i < 16 ? n - i : 16;
    const __mmask16 valid = static_cast<__mmask16>(cnt == 16 ? 0xffffu : (1u << cnt) - 1u);
    const __m512i u = _mm512_maskz_loadu_epi32(valid, depth + i);
    const __m512i c = _mm512_maskz_loadu_epi32(valid, color + 4 * i);
    const __mmask16 fix = static_cast<__mmask16>(NotCanonical16(u, c, one, bgv) & valid);
    if (fix)
    {
      _mm512_mask_storeu_epi32(depth + i, fix, one);
      _mm512_mask_storeu_epi32(color + 4 * i, fix, bgv);
    }
    const unsigned act = static_cast<unsigned>(_mm512_mask_cmplt_epi32_mask(valid, u, one));
    if (first && act)
    {
      fa = fa == n ? i + static_cast<std::size_t>(__builtin_ctz(act)) : fa;
      la = i + 32 - static_cast<std::size_t>(__builtin_clz(act));
    }
  }
  if (first)
  {
    *first = fa;
    *last = fa == n ? 0 : la;
  }
}
} // namespace
#endif

SL_MULTIVERSION
void CanonicalizeBackground(
  std::uint8_t* color, float* depth, std::size_t n, const std::uint8_t background[4])
{
  const std::uint32_t bg = LoadBits32(background);
#if SL_ZMERGE_AVX512
  if (n >= 4 && KernelSimdWidth() == 2)
  {
    CanonicalizeAvx512(color, depth, n, bg, nullptr, nullptr);
    return;
  }
#endif
  std::size_t i = 0;
  // Blocks of 16: usually already canonical (the renderer cleared to the
  // background), so only read; fix a block only when some pixel needs it.
#if defined(__SSE2__)
  {
    const __m128i one = _mm_set1_epi32(0x3f800000);
    const __m128i bgv = _mm_set1_epi32(static_cast<int>(bg));
    for (; i + 16 <= n; i += 16)
    {
      __m128i need = _mm_setzero_si128();
      for (int k = 0; k < 16; k += 4)
      {
        const __m128i u = _mm_loadu_si128(reinterpret_cast<const __m128i*>(depth + i + k));
        const __m128i c = _mm_loadu_si128(reinterpret_cast<const __m128i*>(color + 4 * (i + k)));
        const __m128i active = _mm_cmplt_epi32(u, one);
        need = _mm_or_si128(need, NotCanonical4(u, c, active, one, bgv));
      }
      if (_mm_movemask_epi8(need))
      {
        CanonicalizeBlock16(color, depth, i, bg);
      }
    }
  }
#endif
  for (; i + 16 <= n; i += 16)
  {
    std::uint32_t u[16], c[16];
    std::memcpy(u, depth + i, sizeof(u));
    std::memcpy(c, color + 4 * i, sizeof(c));
    int need = 0;
    for (int k = 0; k < 16; ++k)
    {
      const bool inactive = static_cast<std::int32_t>(u[k]) >= 0x3f800000;
      need |= inactive & ((u[k] != 0x3f800000u) | (c[k] != bg));
    }
    if (need)
    {
      for (int k = 0; k < 16; ++k)
      {
        const bool inactive = static_cast<std::int32_t>(u[k]) >= 0x3f800000;
        u[k] = inactive ? 0x3f800000u : u[k];
        c[k] = inactive ? bg : c[k];
      }
      std::memcpy(depth + i, u, sizeof(u));
      std::memcpy(color + 4 * i, c, sizeof(c));
    }
  }
  for (; i < n; ++i)
  {
    const std::uint32_t u = LoadBits32(depth + i);
    if (static_cast<std::int32_t>(u) >= 0x3f800000 && (u != 0x3f800000u || LoadBits32(color + 4 * i) != bg))
    {
      StoreBits32(depth + i, 0x3f800000u);
      StoreBits32(color + 4 * i, bg);
    }
  }
}

SL_MULTIVERSION
void CanonicalizeBackgroundExtent(std::uint8_t* color, float* depth, std::size_t n,
  const std::uint8_t background[4], std::size_t* first, std::size_t* last)
{
  const std::uint32_t bg = LoadBits32(background);
#if SL_ZMERGE_AVX512
  if (n >= 16 && KernelSimdWidth() == 2)
  {
    CanonicalizeAvx512(color, depth, n, bg, first, last);
    return;
  }
#endif
  // fb: start of the first block holding an active pixel; lb: end of the last
  // one (exact for pixels of the scalar loop); refined below.
  std::size_t fb = n, lb = 0;
  std::size_t i = 0;
#if defined(__SSE2__)
  {
    const __m128i one = _mm_set1_epi32(0x3f800000);
    const __m128i bgv = _mm_set1_epi32(static_cast<int>(bg));
    for (; i + 16 <= n; i += 16)
    {
      __m128i need = _mm_setzero_si128(), act = _mm_setzero_si128();
      for (int k = 0; k < 16; k += 4)
      {
        const __m128i u = _mm_loadu_si128(reinterpret_cast<const __m128i*>(depth + i + k));
        const __m128i c = _mm_loadu_si128(reinterpret_cast<const __m128i*>(color + 4 * (i + k)));
        const __m128i active = _mm_cmplt_epi32(u, one);
        need = _mm_or_si128(need, NotCanonical4(u, c, active, one, bgv));
        act = _mm_or_si128(act, active);
      }
      if (_mm_movemask_epi8(act))
      {
        fb = fb == n ? i : fb;
        lb = i + 16;
      }
      if (_mm_movemask_epi8(need))
      {
        CanonicalizeBlock16(color, depth, i, bg);
      }
    }
  }
#endif
  for (; i < n; ++i)
  {
    const std::uint32_t u = LoadBits32(depth + i);
    if (static_cast<std::int32_t>(u) < 0x3f800000)
    {
      fb = fb == n ? i : fb;
      lb = i + 1;
    }
    else if (u != 0x3f800000u || LoadBits32(color + 4 * i) != bg)
    {
      StoreBits32(depth + i, 0x3f800000u);
      StoreBits32(color + 4 * i, bg);
    }
  }
  if (fb == n)
  {
    *first = n;
    *last = 0;
    return;
  }
  // Both blocks hold an active pixel: the loops stop inside them.
  while (static_cast<std::int32_t>(LoadBits32(depth + fb)) >= 0x3f800000)
  {
    ++fb;
  }
  while (static_cast<std::int32_t>(LoadBits32(depth + lb - 1)) >= 0x3f800000)
  {
    --lb;
  }
  *first = fb;
  *last = lb;
}

void FillBackground(std::uint8_t* color, float* depth, std::size_t n, const std::uint8_t background[4])
{
  const std::uint32_t bg = LoadBits32(background);
  for (std::size_t i = 0; i < n; ++i)
  {
    StoreBits32(depth + i, 0x3f800000u);
    StoreBits32(color + 4 * i, bg);
  }
}

std::size_t CountActiveKeys(const PixelKey* keys, std::size_t n)
{
  std::size_t count = 0;
  for (std::size_t i = 0; i < n; ++i)
  {
    count += keys[i] != BackgroundKey;
  }
  return count;
}

} // namespace sortlast
