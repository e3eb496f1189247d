#include "slZMerge.h"

#if defined(__GNUC__) && defined(__x86_64__) && !defined(__clang__)
#define SL_MULTIVERSION __attribute__((target_clones("avx2", "default")))
#else
#define SL_MULTIVERSION
#endif

namespace sortlast
{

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
