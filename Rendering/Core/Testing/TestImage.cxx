#include "slCheck.h"
#include "slImage.h"
#include "slZMerge.h"

#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <utility>
#include <vector>

namespace
{
// CountActivePixels at every SIMD level (AVX-512 masks with a masked tail,
// AVX2, scalar) against a brute-force count of depths below 1 (NaN is not,
// -0 and negatives are): sizes 1x1, 997x1, 1x997, 509x503, every length
// 0..130, all background, all active, random mixes with special values.
void TestCountLevels()
{
  std::mt19937 g(11);
  const float values[] = { 0.0f, -0.0f, 0.5f, 0.99999994f, -3.0f, 1.0f, 1.5f,
    std::numeric_limits<float>::infinity(), std::numeric_limits<float>::quiet_NaN(),
    -std::numeric_limits<float>::quiet_NaN() };
  std::vector<std::pair<int, int>> sizes = { { 1, 1 }, { 997, 1 }, { 1, 997 }, { 509, 503 } };
  for (int n = 0; n <= 130; ++n)
  {
    sizes.emplace_back(n, 1);
  }
  const sortlast::KernelSimd levels[] = { sortlast::KernelSimd::Portable, sortlast::KernelSimd::Avx2,
    sortlast::KernelSimd::Best };
  int cases = 0;
  for (const auto& wh : sizes)
  {
    for (int pattern = 0; pattern < 3; ++pattern) // all background, all active, mixed
    {
      sortlast::ImageRGBAZ im;
      im.Resize(wh.first, wh.second);
      std::size_t want = 0;
      for (float& z : im.Depth)
      {
        z = pattern == 0 ? 1.0f : pattern == 1 ? 0.25f : values[g() % 10];
        want += z < 1.0f;
      }
      for (sortlast::KernelSimd level : levels)
      {
        sortlast::SetKernelSimd(level);
        SL_CHECK(im.CountActivePixels() == want);
        ++cases;
      }
    }
  }
  sortlast::SetKernelSimd(sortlast::KernelSimd::Best);
  std::printf("TestCountLevels: %d counts (SIMD width %d on this CPU)\n", cases, sortlast::KernelSimdWidth());
}
} // namespace

int main()
{
  sortlast::ImageRGBAZ im;
  im.Resize(3, 2);
  SL_CHECK(im.NumberOfPixels() == 6 && im.Color.size() == 24 && im.Depth.size() == 6);
  const unsigned char bg[4] = { 1, 2, 3, 4 };
  im.Clear(bg);
  SL_CHECK(im.CountActivePixels() == 0);
  SL_CHECK(im.Color[20] == 1 && im.Color[23] == 4);
  im.Depth[5] = 0.5f;
  SL_CHECK(im.CountActivePixels() == 1);
  im.Resize(-1, 4);
  SL_CHECK(im.Width == 0 && im.NumberOfPixels() == 0);
  TestCountLevels();
  return sortlast::test::Result();
}
