// Times the isosurface core (sortlast::Isosurface) on a raw float32 volume.
//   isosurface_core_bench RAW NX NY NZ ISO THREADS NORMALS(0|1) REPEAT [double] [ids64] [warm]
// Prints one JSON object: best wall time over REPEAT runs (ms), points,
// triangles, peak RSS (KiB, of this process: volume + output + scratch), and
// whether the surface is closed (every directed edge once, reverse once),
// checked on the last run outside the timing.
// Output arrays are allocated once per run like a filter would (float points
// unless "double"; 32-bit triangle ids like the filter unless "ids64"), never
// reused, so page faults are part of the cost as in VTK. "warm": the buffers
// of the previous run are reused when large enough (a re-execution), reported
// separately: the first run is always cold.
#include "slIsosurface.h"

#include <sys/resource.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <unordered_map>
#include <vector>

int main(int argc, char** argv)
{
  if (argc < 9)
  {
    std::fprintf(stderr, "usage: %s RAW NX NY NZ ISO THREADS NORMALS REPEAT [double]\n", argv[0]);
    return 2;
  }
  const int dims[3] = { std::atoi(argv[2]), std::atoi(argv[3]), std::atoi(argv[4]) };
  const double iso = std::atof(argv[5]);
  const int threads = std::atoi(argv[6]);
  const bool normals = std::atoi(argv[7]) != 0;
  const int repeat = std::max(1, std::atoi(argv[8]));
  bool dbl = false, ids64 = false, warm = false;
  for (int a = 9; a < argc; ++a)
  {
    const std::string w = argv[a];
    dbl = dbl || w == "double";
    ids64 = ids64 || w == "ids64";
    warm = warm || w == "warm";
  }
  const std::size_t n = static_cast<std::size_t>(dims[0]) * dims[1] * dims[2];
  std::vector<float> v(n);
  FILE* f = std::fopen(argv[1], "rb");
  if (!f || std::fread(v.data(), sizeof(float), n, f) != n)
  {
    std::fprintf(stderr, "cannot read %zu floats from %s\n", n, argv[1]);
    return 1;
  }
  std::fclose(f);
  struct rusage loaded;
  getrusage(RUSAGE_SELF, &loaded);

  sortlast::IsoGrid g;
  g.Samples = v.data();
  g.Type = sortlast::IsoScalarType::Float;
  for (int d = 0; d < 3; ++d)
    g.Dims[d] = dims[d];
  sortlast::IsoOptions o;
  o.NumberOfThreads = threads;
  o.ComputeNormals = normals;
  o.DoublePoints = dbl;

  double best = 1e300, bestCpu = 1e300, first = 0, firstCpu = 0;
  auto cpuNow = [] {
    timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
  };
  std::int64_t np = 0, nt = 0;
  // Output buffers as the filter allocates them (sortlast::IsoAllocateOutput).
  struct Free
  {
    void operator()(void* p) const { std::free(p); }
  };
  std::unique_ptr<float[], Free> pf, nf;
  std::unique_ptr<double[], Free> pd;
  std::unique_ptr<std::int64_t[], Free> tri;
  std::unique_ptr<std::int32_t[], Free> tri32;
  std::size_t capP = 0, capN = 0, capT = 0; // bytes of the kept buffers (warm)
  auto alloc = [](std::size_t bytes) { return sortlast::IsoAllocateOutput(bytes); };
  for (int r = 0; r < repeat; ++r)
  {
    if (!warm)
    {
      pf.reset();
      nf.reset();
      pd.reset();
      tri.reset();
      tri32.reset();
      capP = capN = capT = 0;
    }
    const double c0 = cpuNow();
    const auto t0 = std::chrono::steady_clock::now();
    const sortlast::IsoResult res = sortlast::Isosurface(g, { iso }, o, [&](std::int64_t p, std::int64_t t) {
      sortlast::IsoBuffers b;
      auto need = [](std::size_t& cap, std::size_t bytes) {
        if (bytes <= cap)
          return false;
        cap = bytes;
        return true;
      };
      if (dbl)
      {
        if (need(capP, sizeof(double) * (3 * p + 1)))
          pd.reset(static_cast<double*>(alloc(capP)));
        b.PointsD = pd.get();
      }
      else
      {
        if (need(capP, sizeof(float) * (3 * p + 1)))
          pf.reset(static_cast<float*>(alloc(capP)));
        b.PointsF = pf.get();
      }
      if (normals)
      {
        if (need(capN, sizeof(float) * (3 * p + 1)))
          nf.reset(static_cast<float*>(alloc(capN)));
        b.Normals = nf.get();
      }
      if (ids64 || p > sortlast::IsoMaxPoints32)
      {
        if (need(capT, sizeof(std::int64_t) * (3 * t + 1)))
          tri.reset(static_cast<std::int64_t*>(alloc(capT)));
        b.Triangles = tri.get();
      }
      else
      {
        if (need(capT, sizeof(std::int32_t) * (3 * t + 1)))
          tri32.reset(static_cast<std::int32_t*>(alloc(capT)));
        b.Triangles32 = tri32.get();
      }
      return b;
    });
    // Trim the triangles to the final count as the filter does (the core was
    // given a capacity; realloc shrinks in place).
    if (res.Ok && !warm && res.NumberOfTriangles > 0)
    {
      if (tri)
        tri.reset(static_cast<std::int64_t*>(std::realloc(tri.release(), sizeof(std::int64_t) * 3 * res.NumberOfTriangles)));
      if (tri32)
        tri32.reset(static_cast<std::int32_t*>(std::realloc(tri32.release(), sizeof(std::int32_t) * 3 * res.NumberOfTriangles)));
    }
    const auto t1 = std::chrono::steady_clock::now();
    bestCpu = std::min(bestCpu, cpuNow() - c0);
    if (r == 0)
    {
      first = std::chrono::duration<double, std::milli>(t1 - t0).count();
      firstCpu = cpuNow() - c0;
    }
    if (!res.Ok)
    {
      std::fprintf(stderr, "error: %s\n", res.Error.c_str());
      return 1;
    }
    best = std::min(best, std::chrono::duration<double, std::milli>(t1 - t0).count());
    np = res.NumberOfPoints;
    nt = res.NumberOfTriangles;
  }
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  // Closedness of the last output (after timing): each directed edge once
  // and its reverse once.
  std::unordered_map<std::uint64_t, int> directed;
  directed.reserve(static_cast<std::size_t>(3 * nt));
  bool fits = np < (1ll << 31) && !std::getenv("SL_BENCH_NO_CHECK");
  for (std::int64_t t = 0; fits && t < nt; ++t)
    for (int k = 0; k < 3; ++k)
    {
      auto id = [&](std::int64_t i) -> std::uint64_t { return tri ? tri[i] : static_cast<std::uint32_t>(tri32[i]); };
      const std::uint64_t a = id(3 * t + k), b = id(3 * t + (k + 1) % 3);
      directed[(a << 32) | b]++;
    }
  std::int64_t boundary = 0, nonManifold = 0;
  for (const auto& e : directed)
  {
    if (e.second != 1)
      ++nonManifold;
    const std::uint64_t r = (e.first << 32) | (e.first >> 32);
    if (directed.find(r) == directed.end())
      ++boundary;
  }
  std::printf("{\"ms\": %.3f, \"cpu_ms\": %.3f, \"first_ms\": %.3f, \"first_cpu_ms\": %.3f, \"points\": %lld, \"triangles\": %lld, \"peak_rss_kib\": %ld, \"loaded_rss_kib\": %ld, "
              "\"boundary_edges\": %lld, \"nonmanifold_edges\": %lld}\n",
    best, bestCpu, first, firstCpu, static_cast<long long>(np), static_cast<long long>(nt), ru.ru_maxrss, loaded.ru_maxrss,
    static_cast<long long>(boundary), static_cast<long long>(nonManifold));
  return 0;
}
