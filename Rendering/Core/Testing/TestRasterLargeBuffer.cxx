// slLargeBuffer (the storage of the rasterizer's per-vertex arrays):
//  - LargeBufferAllocate at sizes around the 2 MiB threshold: 64-byte
//    alignment always, 2 MiB aligned own mappings from the threshold on
//    (Linux), every byte writable, the live counters back where they were
//    after the frees; an impossible size throws std::bad_alloc;
//  - LargeVector: its storage is reused when resized down and up again (the
//    same pointer, no new mapping); where THP is "always" or "madvise" the
//    kernel reports the mapping THP-eligible (/proc/self/smaps THPeligible),
//    i.e. the advice took effect;
//  - the rasterizer uses it: rendering a 640k-vertex mesh makes the mappings
//    of its seven per-vertex arrays of 2 MiB or more, a second frame and a
//    smaller scene make none (reused), the frames give the same image as a
//    fresh rasterizer, and destroying the rasterizer frees them.
#include "TestRasterCommon.h"
#include "slCheck.h"
#include "slLargeBuffer.h"

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

using namespace sortlast;

namespace
{
bool Aligned(const void* p, std::size_t a)
{
  return reinterpret_cast<std::uintptr_t>(p) % a == 0;
}

void TestAllocate()
{
  const std::size_t M = LargeBufferHugeThreshold;
  const LargeBufferStats before = GetLargeBufferStats();
  for (std::size_t bytes : { std::size_t(0), std::size_t(1), std::size_t(63), std::size_t(64), std::size_t(4095),
         std::size_t(4096), M - 1, M, M + 1, 5 * M + 3 })
  {
    void* p = LargeBufferAllocate(bytes);
    SL_CHECK(p != nullptr);
    SL_CHECK(Aligned(p, LargeBufferAlignment));
    const LargeBufferStats s = GetLargeBufferStats();
    SL_CHECK(s.Blocks == before.Blocks + 1);
    const bool mapped = LargeBufferUsesMappings() && bytes >= M;
    SL_CHECK(s.Mappings == before.Mappings + (mapped ? 1 : 0));
    if (mapped)
    {
      SL_CHECK(Aligned(p, LargeBufferHugeAlignment));
      SL_CHECK(s.MappedBytes == before.MappedBytes + (bytes + M - 1) / M * M);
    }
    if (bytes)
    {
      std::memset(p, 0xab, bytes); // every byte writable
      SL_CHECK(static_cast<unsigned char*>(p)[bytes - 1] == 0xab);
    }
    LargeBufferFree(p, bytes);
    const LargeBufferStats after = GetLargeBufferStats();
    SL_CHECK(after.Blocks == before.Blocks);
    SL_CHECK(after.Mappings == before.Mappings);
    SL_CHECK(after.MappedBytes == before.MappedBytes);
  }
  bool threw = false;
  try
  {
    LargeBufferAllocator<double>().allocate(static_cast<std::size_t>(-1) / 4);
  }
  catch (const std::bad_alloc&)
  {
    threw = true;
  }
  SL_CHECK(threw);
  LargeBufferFree(nullptr, 123); // no-op
  SL_CHECK(GetLargeBufferStats().Blocks == before.Blocks);
}

// "THPeligible:" of the /proc/self/smaps mapping holding p: 1 or 0, -1 when
// not reported (no such field or file)
int ThpEligible(const void* p)
{
  std::ifstream f("/proc/self/smaps");
  std::string line;
  bool inside = false;
  const std::uintptr_t a = reinterpret_cast<std::uintptr_t>(p);
  while (std::getline(f, line))
  {
    unsigned long long lo, hi;
    char dash;
    std::istringstream head(line);
    if (line.find(':') == std::string::npos || line.find('-') < line.find(':'))
    {
      if (head >> std::hex >> lo >> dash >> hi && dash == '-')
      {
        inside = a >= lo && a < hi;
        continue;
      }
    }
    if (inside && line.compare(0, 12, "THPeligible:") == 0)
    {
      return std::atoi(line.c_str() + 12);
    }
  }
  return -1;
}

std::string ThpMode()
{
  std::ifstream f("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string s;
  std::getline(f, s);
  const std::size_t a = s.find('['), b = s.find(']');
  return a != std::string::npos && b > a ? s.substr(a + 1, b - a - 1) : std::string();
}

void TestVector()
{
  const LargeBufferStats before = GetLargeBufferStats();
  {
    LargeVector<float> v(3u << 20, 1.0f); // 12 MiB
    const float* p = v.data();
    SL_CHECK(Aligned(p, LargeBufferAlignment));
    SL_CHECK(v[0] == 1.0f && v.back() == 1.0f);
    if (LargeBufferUsesMappings())
    {
      SL_CHECK(Aligned(p, LargeBufferHugeAlignment));
      SL_CHECK(GetLargeBufferStats().MappingsMade == before.MappingsMade + 1);
    }
    v.resize(1u << 20);
    SL_CHECK(v.data() == p); // storage kept
    v.resize(3u << 20);
    SL_CHECK(v.data() == p);
    SL_CHECK(v[1u << 20] == 0.0f); // value-initialized again by resize
    v.assign(3u << 20, 2.0f);
    SL_CHECK(v.data() == p);
    SL_CHECK(GetLargeBufferStats().MappingsMade == before.MappingsMade + (LargeBufferUsesMappings() ? 1 : 0));
    const std::string mode = ThpMode();
    const int eligible = LargeBufferUsesMappings() ? ThpEligible(p) : -1;
    if (eligible < 0 || (mode != "always" && mode != "madvise"))
    {
      std::printf("THP eligibility not checked: THP mode '%s', smaps THPeligible %d\n", mode.c_str(), eligible);
    }
    else
    {
      SL_CHECK(eligible == 1);
      std::printf("THP mode %s: the vector's mapping is THP-eligible\n", mode.c_str());
    }
    LargeVector<float> w(std::move(v)); // moves keep the block
    SL_CHECK(w.data() == p);
  }
  const LargeBufferStats after = GetLargeBufferStats();
  SL_CHECK(after.Blocks == before.Blocks);
  SL_CHECK(after.Mappings == before.Mappings);
}

// n x n grid of points in [-1, 1]^2 at z = 0, two triangles per cell
void Grid(int n, std::vector<float>& pts, std::vector<float>& nrm, std::vector<std::uint32_t>& tri)
{
  pts.clear();
  nrm.clear();
  tri.clear();
  for (int j = 0; j < n; ++j)
  {
    for (int i = 0; i < n; ++i)
    {
      pts.insert(pts.end(), { -1.0f + 2.0f * i / (n - 1), -1.0f + 2.0f * j / (n - 1), 0.1f * ((i + j) % 3) });
      nrm.insert(nrm.end(), { 0.0f, 0.0f, 1.0f });
    }
  }
  for (int j = 0; j + 1 < n; ++j)
  {
    for (int i = 0; i + 1 < n; ++i)
    {
      const std::uint32_t a = j * n + i;
      tri.insert(tri.end(), { a, a + 1, a + n + 1, a, a + n + 1, a + n });
    }
  }
}

RasterScene GridScene(const std::vector<float>& pts, const std::vector<float>& nrm, const std::vector<std::uint32_t>& tri)
{
  const double eye[3] = { 0.3, 0.4, 3.0 };
  RasterScene s = rtest::LookAtOriginScene(256, 256, eye, 50, 0.5, 10);
  s.Lights.push_back(RasterLight());
  RasterMesh m;
  m.PointsFloat = pts.data();
  m.NumberOfPoints = pts.size() / 3;
  m.Normals = nrm.data();
  m.Triangles = tri.data();
  m.NumberOfTriangles = tri.size() / 3;
  s.Meshes.push_back(m);
  return s;
}

bool Same(const ImageRGBAZ& a, const ImageRGBAZ& b)
{
  return a.Width == b.Width && a.Height == b.Height && a.Color == b.Color &&
    std::memcmp(a.Depth.data(), b.Depth.data(), a.Depth.size() * sizeof(float)) == 0;
}

void TestRasterizerUses()
{
  std::vector<float> pts, nrm, small, smallN;
  std::vector<std::uint32_t> tri, smallT;
  Grid(800, pts, nrm, tri); // 640,000 vertices: 4-byte arrays 2.56 MB, Outcode 1.28 MB
  Grid(100, small, smallN, smallT);
  const RasterScene s = GridScene(pts, nrm, tri), s2 = GridScene(small, smallN, smallT);
  RasterOptions o;
  o.NumberOfThreads = 1;
  const LargeBufferStats before = GetLargeBufferStats();
  ImageRGBAZ first, second, third, fresh;
  RasterStats st;
  {
    Rasterizer r;
    SL_CHECK(r.Render(s, o, first, &st));
    SL_CHECK(st.TrianglesRasterized > 100000);
    const LargeBufferStats one = GetLargeBufferStats();
    // Fixed (8 B), WindowZ, InvW, Rgba, Lit (4 B), EyePosition, EyeNormal (12 B)
    const std::size_t expected = LargeBufferUsesMappings() ? 7 : 0;
    SL_CHECK(one.MappingsMade - before.MappingsMade >= expected);
    SL_CHECK(one.Mappings - before.Mappings >= expected);
    std::printf("first frame: %zu mappings, %zu MiB\n", one.Mappings - before.Mappings,
      (one.MappedBytes - before.MappedBytes) >> 20);
    SL_CHECK(r.Render(s, o, second));
    SL_CHECK(GetLargeBufferStats().MappingsMade == one.MappingsMade); // reused
    SL_CHECK(Same(first, second));
    SL_CHECK(r.Render(s2, o, third));
    SL_CHECK(GetLargeBufferStats().MappingsMade == one.MappingsMade); // smaller: reused
    SL_CHECK(r.Render(s, o, second));
    SL_CHECK(GetLargeBufferStats().MappingsMade == one.MappingsMade);
    SL_CHECK(Same(first, second));
  }
  SL_CHECK(GetLargeBufferStats().Mappings == before.Mappings); // freed with the rasterizer
  {
    Rasterizer r;
    o.Simd = RasterSimd::Scalar;
    SL_CHECK(r.Render(s, o, fresh));
  }
  SL_CHECK(Same(first, fresh));
  std::size_t covered = 0;
  for (float z : first.Depth)
  {
    covered += z < 1.0f;
  }
  SL_CHECK(covered > 20000); // the grid is in view
}
} // namespace

int main()
{
  TestAllocate();
  TestVector();
  TestRasterizerUses();
  return sortlast::test::Result();
}
