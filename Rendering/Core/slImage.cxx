#include "slImage.h"

#include "slZMerge.h"

#include <algorithm>
#include <cstring>

#if defined(__GNUC__) && defined(__x86_64__)
#define SL_IMAGE_SIMD 1
#include <immintrin.h>
#define SL_TARGET_AVX2 __attribute__((target("avx2")))
#define SL_TARGET_AVX512 __attribute__((target("avx512f,avx512bw")))
#endif

namespace sortlast
{

void ImageRGBAZ::Resize(int w, int h)
{
  this->Width = std::max(0, w);
  this->Height = std::max(0, h);
  this->Color.resize(4 * this->NumberOfPixels());
  this->Depth.resize(this->NumberOfPixels());
  this->Bounds = ImageBounds();
}

void ImageRGBAZ::Clear(const std::uint8_t rgba[4], float depth)
{
  const std::size_t n = this->NumberOfPixels();
  std::uint8_t* c = this->Color.data();
  for (std::size_t i = 0; i < n; ++i)
  {
    c[4 * i + 0] = rgba[0];
    c[4 * i + 1] = rgba[1];
    c[4 * i + 2] = rgba[2];
    c[4 * i + 3] = rgba[3];
  }
  std::fill(this->Depth.begin(), this->Depth.end(), depth);
  this->Bounds = ImageBounds();
}

void ImageRGBAZ::ComputeBounds(const std::uint8_t clear[4])
{
  this->Bounds = ImageBounds();
  const std::size_t n = this->NumberOfPixels();
  if (this->Color.size() != 4 * n || this->Depth.size() != n)
  {
    return;
  }
  ImageBounds b;
  b.X0 = this->Width;
  b.Y0 = this->Height;
  std::memcpy(b.ClearColor, clear, 4);
  std::uint32_t c;
  std::memcpy(&c, clear, 4);
  for (int y = 0; y < this->Height; ++y)
  {
    for (int x = 0; x < this->Width; ++x)
    {
      const std::size_t i = static_cast<std::size_t>(y) * static_cast<std::size_t>(this->Width) + x;
      std::int32_t z;
      std::uint32_t rgba;
      std::memcpy(&z, &this->Depth[i], 4);
      std::memcpy(&rgba, &this->Color[4 * i], 4);
      if (z < 0x3f800000) // active (sorts below 1.0f)
      {
        b.X0 = std::min(b.X0, x);
        b.X1 = std::max(b.X1, x + 1);
        b.Y0 = std::min(b.Y0, y);
        b.Y1 = std::max(b.Y1, y + 1);
      }
      else if (z != 0x3f800000 || rgba != c)
      {
        return; // an inactive pixel that is not the clear value: no hint
      }
    }
  }
  if (b.X0 >= b.X1 || b.Y0 >= b.Y1)
  {
    b.X0 = b.Y0 = b.X1 = b.Y1 = 0;
  }
  b.Known = true;
  b.InsideCanonical = true;
  this->Bounds = b;
}

void ImageRGBAZ::FillOutsideBounds()
{
  const std::size_t n = this->NumberOfPixels();
  if (!this->Bounds.Known || this->Color.size() != 4 * n || this->Depth.size() != n)
  {
    return;
  }
  const int x0 = std::min(std::max(this->Bounds.X0, 0), this->Width);
  const int x1 = std::min(std::max(this->Bounds.X1, x0), this->Width);
  const int y0 = std::min(std::max(this->Bounds.Y0, 0), this->Height);
  const int y1 = std::min(std::max(this->Bounds.Y1, y0), this->Height);
  const bool empty = x0 >= x1 || y0 >= y1;
  const std::size_t w = static_cast<std::size_t>(this->Width);
  auto fill = [this](std::size_t a, std::size_t b) {
    for (std::size_t i = a; i < b; ++i)
    {
      std::memcpy(&this->Color[4 * i], this->Bounds.ClearColor, 4);
      this->Depth[i] = 1.0f;
    }
  };
  for (int y = 0; y < this->Height; ++y)
  {
    const std::size_t row = static_cast<std::size_t>(y) * w;
    if (empty || y < y0 || y >= y1)
    {
      fill(row, row + w);
    }
    else
    {
      fill(row, row + static_cast<std::size_t>(x0));
      fill(row + static_cast<std::size_t>(x1), row + w);
    }
  }
  this->Bounds.OutsideImplied = false;
}

namespace
{
std::size_t CountBelowOneScalar(const float* z, std::size_t n)
{
  std::size_t count = 0;
  for (std::size_t i = 0; i < n; ++i)
  {
    count += z[i] < 1.0f;
  }
  return count;
}

#if SL_IMAGE_SIMD
// The same comparison (ordered, so NaN is not below 1), 64 depths a step:
// compare masks and a population count, no per-element work.
SL_TARGET_AVX512 std::size_t CountBelowOneAvx512(const float* z, std::size_t n)
{
  const __m512 one = _mm512_set1_ps(1.0f);
  std::size_t count = 0, i = 0;
  for (; i + 64 <= n; i += 64)
  {
    const std::uint64_t m =
      static_cast<std::uint64_t>(_mm512_cmp_ps_mask(_mm512_loadu_ps(z + i), one, _CMP_LT_OQ)) |
      static_cast<std::uint64_t>(_mm512_cmp_ps_mask(_mm512_loadu_ps(z + i + 16), one, _CMP_LT_OQ)) << 16 |
      static_cast<std::uint64_t>(_mm512_cmp_ps_mask(_mm512_loadu_ps(z + i + 32), one, _CMP_LT_OQ)) << 32 |
      static_cast<std::uint64_t>(_mm512_cmp_ps_mask(_mm512_loadu_ps(z + i + 48), one, _CMP_LT_OQ)) << 48;
    count += static_cast<std::size_t>(__builtin_popcountll(m));
  }
  for (; i < n; i += 16)
  {
    const std::size_t c = n - i < 16 ? n - i : 16;
    const __mmask16 valid = static_cast<__mmask16>(c == 16 ? 0xffffu : (1u << c) - 1u);
    const __m512 v = _mm512_maskz_loadu_ps(valid, z + i);
    count += static_cast<std::size_t>(
      __builtin_popcount(static_cast<unsigned>(_mm512_mask_cmp_ps_mask(valid, v, one, _CMP_LT_OQ))));
  }
  return count;
}

SL_TARGET_AVX2 std::size_t CountBelowOneAvx2(const float* z, std::size_t n)
{
  const __m256 one = _mm256_set1_ps(1.0f);
  std::size_t count = 0, i = 0;
  for (; i + 32 <= n; i += 32)
  {
    const unsigned m0 = static_cast<unsigned>(_mm256_movemask_ps(_mm256_cmp_ps(_mm256_loadu_ps(z + i), one, _CMP_LT_OQ)));
    const unsigned m1 = static_cast<unsigned>(_mm256_movemask_ps(_mm256_cmp_ps(_mm256_loadu_ps(z + i + 8), one, _CMP_LT_OQ)));
    const unsigned m2 = static_cast<unsigned>(_mm256_movemask_ps(_mm256_cmp_ps(_mm256_loadu_ps(z + i + 16), one, _CMP_LT_OQ)));
    const unsigned m3 = static_cast<unsigned>(_mm256_movemask_ps(_mm256_cmp_ps(_mm256_loadu_ps(z + i + 24), one, _CMP_LT_OQ)));
    count += static_cast<std::size_t>(__builtin_popcount(m0 | (m1 << 8) | (m2 << 16) | (m3 << 24)));
  }
  return count + CountBelowOneScalar(z + i, n - i);
}
#endif
} // namespace

std::size_t ImageRGBAZ::CountActivePixels() const
{
  const float* z = this->Depth.data();
  const std::size_t n = this->Depth.size();
#if SL_IMAGE_SIMD
  const int width = KernelSimdWidth();
  if (width == 2)
  {
    return CountBelowOneAvx512(z, n);
  }
  if (width == 1)
  {
    return CountBelowOneAvx2(z, n);
  }
#endif
  return CountBelowOneScalar(z, n);
}

} // namespace sortlast
