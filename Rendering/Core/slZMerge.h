// SortLast rendering core: the per-pixel z-merge every compositor uses.
//
// THE TIE RULE (a total order, so the composite is the same bytes for any
// number of ranks and any merge order): each pixel becomes one 64-bit key
//
//     key = (OrderedDepthBits(depth) << 32) | PackedRGBA
//
// where OrderedDepthBits maps the float's bits to an unsigned integer that
// sorts like the float (IEEE total order: -NaN < -inf < ... < -0 < +0 < ...
// < 1 < ... < +inf < +NaN), and PackedRGBA is the 4 colour bytes read as a
// little-endian uint32 (R | G<<8 | B<<16 | A<<24). The merge keeps the
// SMALLER key: the smaller depth wins; at equal depth bits the smaller packed
// colour wins (compare A, then B, then G, then R). min() over a total order is
// associative and commutative, hence order independence.
//
// Background: a pixel is ACTIVE when its depth sorts below 1.0f in that order
// (for ordinary values: depth < 1; also -0, negative values and -NaN).
// Inactive pixels (depth >= 1, +NaN) lose to every active pixel whatever
// their colour: on input they all become BackgroundKey, and on output they
// are written as the caller's background colour with depth exactly 1.0f.
//
// Kernels are streaming loops over raw arrays, compiled for AVX2 with a
// generic fallback chosen at run time.
//
// Not here: images, ranks, messages.
#ifndef slZMerge_h
#define slZMerge_h

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace sortlast
{

using PixelKey = std::uint64_t;

/// Every inactive pixel's key (sorts after every active key).
constexpr PixelKey BackgroundKey = ~PixelKey(0);

/// The 4 bytes at p as one word (pixels and depths are moved and compared as
/// bits; memcpy keeps it free of alignment and aliasing rules).
inline std::uint32_t LoadBits32(const void* p)
{
  std::uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}
inline void StoreBits32(void* p, std::uint32_t v)
{
  std::memcpy(p, &v, 4);
}

inline std::uint32_t OrderedDepthBits(float depth)
{
  std::uint32_t u;
  std::memcpy(&u, &depth, 4);
  return (u & 0x80000000u) ? ~u : (u | 0x80000000u);
}

inline float DepthFromOrderedBits(std::uint32_t m)
{
  const std::uint32_t u = (m & 0x80000000u) ? (m & 0x7fffffffu) : ~m;
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}

/// Keys below this are active (depth sorts below 1.0f).
constexpr PixelKey ActiveKeyLimit = static_cast<PixelKey>(0x3f800000u | 0x80000000u) << 32;

inline PixelKey MakeKey(float depth, const std::uint8_t rgba[4])
{
  std::uint32_t c;
  std::memcpy(&c, rgba, 4);
  const PixelKey k = (static_cast<PixelKey>(OrderedDepthBits(depth)) << 32) | c;
  return k < ActiveKeyLimit ? k : BackgroundKey;
}

/// keys[i] = MakeKey(depth[i], rgba + 4i) for n pixels.
void KeysFromImage(const std::uint8_t* rgba, const float* depth, std::size_t n, PixelKey* keys);

/// Inverse of KeysFromImage for active keys; BackgroundKey becomes
/// (background colour, depth 1.0f).
void ImageFromKeys(
  const PixelKey* keys, std::size_t n, const std::uint8_t background[4], std::uint8_t* rgba, float* depth);

/// dst[i] = min(dst[i], src[i]) for n keys: the z-merge.
void MergeKeys(PixelKey* dst, const PixelKey* src, std::size_t n);

/// Number of keys that are not BackgroundKey.
std::size_t CountActiveKeys(const PixelKey* keys, std::size_t n);

// ---- Kernels working in place on an image's own arrays (what the
// compositors use: no conversion pass; keys are formed on the fly) ----

/// True when a depth value is active (sorts below 1.0f, see above).
inline bool DepthIsActive(float depth)
{
  std::int32_t s;
  std::memcpy(&s, &depth, 4);
  return s < 0x3f800000;
}

/// The z-merge of an incoming span into (color, depth): per pixel the smaller
/// key wins. With `background` non-null the result is also canonical: pixels
/// that end up inactive become (background, 1.0f).
void MergeImageSpan(std::uint8_t* color, float* depth, const std::uint8_t* inColor,
  const float* inDepth, std::size_t n, const std::uint8_t* background = nullptr);

/// The z-merge of n incoming keys (any, BackgroundKey allowed) into (color,
/// depth); `background` as for MergeImageSpan.
void MergeKeysIntoImage(std::uint8_t* color, float* depth, const PixelKey* in, std::size_t n,
  const std::uint8_t* background = nullptr);

/// Writes n keys into (color, depth): active keys exactly, BackgroundKey as
/// (background, 1.0f).
void WriteKeysToImage(std::uint8_t* color, float* depth, const PixelKey* in, std::size_t n,
  const std::uint8_t background[4]);

/// Inactive pixels become (background, 1.0f); active ones are untouched.
/// Only writes pixels that differ.
void CanonicalizeBackground(
  std::uint8_t* color, float* depth, std::size_t n, const std::uint8_t background[4]);

/// CanonicalizeBackground, and in the same pass the extent of the active
/// pixels: *first = the first active pixel's index, *last = one past the last
/// one's (n and 0 when there is none). The activity test rides on the
/// 16-pixel blocks the canonicalisation reads anyway (SSE2, the x86-64
/// baseline; scalar elsewhere and for the tail), so tracking costs no second
/// read of the depths.
void CanonicalizeBackgroundExtent(std::uint8_t* color, float* depth, std::size_t n,
  const std::uint8_t background[4], std::size_t* first, std::size_t* last);

/// Every pixel becomes (background, 1.0f).
void FillBackground(std::uint8_t* color, float* depth, std::size_t n, const std::uint8_t background[4]);

/// Vector code the compositing kernels may use (here, slSparseImage.h and
/// slImage.h ImageRGBAZ::CountActivePixels): Best = AVX-512 (F + BW) where
/// the CPU has it (checked at run time; the build assumes only SSE2), else
/// AVX2, else SSE2 / scalar; Avx2 = at most AVX2; Portable = SSE2 / scalar
/// only (what a CPU without AVX2 runs). Process-wide, for tests and
/// benchmarks: every level gives the same bytes.
enum class KernelSimd : int
{
  Best = 0,
  Portable = 1,
  Avx2 = 2
};
void SetKernelSimd(KernelSimd level);
/// What runs now: 0 = SSE2 / scalar, 1 = AVX2, 2 = AVX-512.
int KernelSimdWidth();

} // namespace sortlast

#endif
