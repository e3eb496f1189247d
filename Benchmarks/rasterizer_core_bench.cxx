// Core-only timing of the rasterizer (no VTK): the demo atoms as 224-triangle
// UV spheres (the layout vtkSphereSource(16, 9) gives), 1024 x 1024, headlight
// + specular, per shading mode and thread count. Prints stage times and
// fragment statistics. Used to tune the core; the real benchmark with the
// llvmpipe anchor is Benchmarks/rasterizer_benchmark.sh. Not built by CMake:
//   c++ -O3 -std=c++17 -IRendering/Core -IFilters/Core -IRendering/Core/Testing \
//     Benchmarks/rasterizer_core_bench.cxx <build>/lib/libSortLast{Rendering,Filters}Core.a -lpthread
//   rasterizer_core_bench [threads] [frames] [shading 0|1|2 or -1] [molecules|torus|file:FILE] [zoom, 1.2]
// file:FILE replays a scene rasterizer_benchmark --dump-scene FILE wrote (the
// VTK benchmark's exact frame: its meshes, camera and lights; zoom ignored).
// SORTLAST_ORDER=1|2|3 forces Forward / Reverse / Sorted (default Auto).
// SORTLAST_CHUNKTEST=0 turns RasterOptions::ChunkDepthTest off.
// SORTLAST_HIDDENBACK=0 turns RasterOptions::CullHiddenBackfaces off.
// SORTLAST_AZIMUTH=deg turns the scene about the vertical axis through its
// first mesh's centre (the view benchmark's camera turns likewise).
#include "slDemoScene.h"
#include "slClosedSurface.h"   // IsClosedConvexSurface
#include "slRasterTransform.h" // ComputeChunkBounds
#include "slRasterizer.h"

#include "TestRasterCommon.h" // rtest::LookAt

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

using namespace sortlast;

namespace
{
// rasterizer_benchmark's DumpScene format.
struct LoadedScene
{
  RasterScene Scene;
  std::vector<std::vector<char>> Store;
  std::vector<std::vector<double>> Chunks;
  template <typename T>
  const T* Get(std::FILE* f, std::size_t n)
  {
    this->Store.emplace_back(n * sizeof(T) + 1);
    if (std::fread(this->Store.back().data(), sizeof(T), n, f) != n)
      throw std::runtime_error("short scene file");
    return reinterpret_cast<const T*>(this->Store.back().data());
  }
  explicit LoadedScene(const char* path)
  {
    std::FILE* f = std::fopen(path, "rb");
    if (!f)
      throw std::runtime_error(std::string("cannot open ") + path);
    const std::uint64_t* head = this->Get<std::uint64_t>(f, 5);
    if (head[0] != 0x31534352534c53ull)
      throw std::runtime_error("not a scene file");
    this->Scene.Width = int(head[1]);
    this->Scene.Height = int(head[2]);
    const std::size_t nl = head[3], nm = head[4];
    this->Scene.Camera = *this->Get<RasterCamera>(f, 1);
    const RasterLight* l = this->Get<RasterLight>(f, nl);
    this->Scene.Lights.assign(l, l + nl);
    for (std::size_t i = 0; i < nm; ++i)
    {
      const std::uint64_t* mh = this->Get<std::uint64_t>(f, 7);
      RasterMesh m = *this->Get<RasterMesh>(f, 1);
      const std::size_t np = mh[0], nt = mh[1], nc = mh[5];
      m.PointsFloat = nullptr;
      m.PointsDouble = nullptr;
      if (mh[2])
        m.PointsDouble = this->Get<double>(f, 3 * np);
      else
        m.PointsFloat = this->Get<float>(f, 3 * np);
      m.Triangles = this->Get<std::uint32_t>(f, 3 * nt);
      m.Normals = mh[3] ? this->Get<float>(f, 3 * np) : nullptr;
      m.Colors = mh[4] ? this->Get<std::uint8_t>(f, 4 * np) : nullptr;
      m.ChunkBounds = nc ? this->Get<double>(f, 6 * nc) : nullptr;
      if (nc && nc != (nt + RasterChunkTriangles - 1) / RasterChunkTriangles)
      {
        // written with another chunk size: computed again, as the adapter does
        this->Chunks.emplace_back();
        ComputeChunkBounds(m, this->Chunks.back());
        m.ChunkBounds = this->Chunks.back().data();
      }
      m.ColorCoordinates = nullptr;
      m.ColorTable = nullptr;
      m.ColorTableSize = 0;
      // not trusted from the file (older files have no such field): decided
      // again, as the adapter does
      m.ClosedConvex = IsClosedConvexSurface(m);
      this->Scene.Meshes.push_back(m);
    }
    std::fclose(f);
  }
};
} // namespace

int main(int argc, char** argv)
{
  const int threads = argc > 1 ? std::atoi(argv[1]) : 1;
  const int frames = argc > 2 ? std::atoi(argv[2]) : 5;
  const DemoAtoms atoms = GenerateDemoAtoms(2232, 1, 0.3);
  // UV sphere 16 x 9 (poles + 7 rings of 16)
  const int th = 16, ph = 9;
  std::vector<float> sp, sn;
  sp.insert(sp.end(), { 0, 0, 1 });
  sp.insert(sp.end(), { 0, 0, -1 });
  for (int j = 1; j < ph - 1; ++j)
  {
    const double phi = M_PI * j / (ph - 1);
    for (int i = 0; i < th; ++i)
    {
      const double t = 2 * M_PI * i / th;
      sp.insert(sp.end(), { float(std::sin(phi) * std::cos(t)), float(std::sin(phi) * std::sin(t)),
                            float(std::cos(phi)) });
    }
  }
  sn = sp;
  std::vector<std::uint32_t> st;
  auto ring = [&](int j, int i) { return std::uint32_t(2 + (j - 1) * th + (i % th)); };
  for (int i = 0; i < th; ++i)
  {
    st.insert(st.end(), { 0u, ring(1, i), ring(1, i + 1) });
    st.insert(st.end(), { 1u, ring(ph - 2, i + 1), ring(ph - 2, i) });
  }
  for (int j = 1; j < ph - 2; ++j)
    for (int i = 0; i < th; ++i)
    {
      st.insert(st.end(), { ring(j, i), ring(j + 1, i), ring(j + 1, i + 1) });
      st.insert(st.end(), { ring(j, i), ring(j + 1, i + 1), ring(j, i + 1) });
    }
  const std::size_t nsp = sp.size() / 3, nst = st.size() / 3;
  std::vector<float> P, N;
  std::vector<std::uint32_t> T;
  std::vector<std::uint8_t> C;
  double lo[3] = { 1e30, 1e30, 1e30 }, hi[3] = { -1e30, -1e30, -1e30 };
  for (std::size_t a = 0; a < atoms.Size(); ++a)
  {
    const std::uint32_t base = static_cast<std::uint32_t>(P.size() / 3);
    for (std::size_t i = 0; i < nsp; ++i)
      for (int k = 0; k < 3; ++k)
      {
        const double v = atoms.Points[3 * a + k] + atoms.Radius[a] * sp[3 * i + k];
        P.push_back(float(v));
        N.push_back(sn[3 * i + k]);
        lo[k] = std::min(lo[k], v);
        hi[k] = std::max(hi[k], v);
      }
    for (std::size_t i = 0; i < nsp; ++i)
      C.insert(C.end(), { std::uint8_t(100 + atoms.AtomicNumber[a] * 9), 150, 200, 255 });
    for (std::uint32_t v : st)
      T.push_back(base + v);
  }
  if (argc > 4 && std::string(argv[4]) == "torus")
  {
    // 2M small triangles: a 1024 x 1024 parametric torus grid
    P.clear();
    N.clear();
    T.clear();
    C.clear();
    const int nu = 1024, nv = 1024;
    const double R = 20, r0 = 7;
    for (int j = 0; j < nv; ++j)
      for (int i = 0; i < nu; ++i)
      {
        const double u = 2 * M_PI * i / nu, v = 2 * M_PI * j / nv;
        const double n[3] = { std::cos(u) * std::cos(v), std::sin(u) * std::cos(v), std::sin(v) };
        const double p[3] = { (R + r0 * std::cos(v)) * std::cos(u), (R + r0 * std::cos(v)) * std::sin(u),
          r0 * std::sin(v) };
        for (int k = 0; k < 3; ++k)
        {
          P.push_back(float(p[k]));
          N.push_back(float(n[k]));
          lo[k] = std::min(lo[k], p[k]);
          hi[k] = std::max(hi[k], p[k]);
        }
        C.insert(C.end(), { 200, 180, 120, 255 });
      }
    for (int j = 0; j < nv; ++j)
      for (int i = 0; i < nu; ++i)
      {
        const std::uint32_t a = j * nu + i, b = j * nu + (i + 1) % nu, c = ((j + 1) % nv) * nu + i,
                            d = ((j + 1) % nv) * nu + (i + 1) % nu;
        T.insert(T.end(), { a, b, d, a, d, c });
      }
  }
  std::unique_ptr<LoadedScene> loaded;
  if (argc > 4 && std::string(argv[4]).compare(0, 5, "file:") == 0)
    loaded.reset(new LoadedScene(argv[4] + 5));
  RasterScene scene;
  scene.Width = scene.Height = 1024;
  RasterMesh m;
  m.PointsFloat = P.data();
  m.NumberOfPoints = P.size() / 3;
  m.Triangles = T.data();
  m.NumberOfTriangles = T.size() / 3;
  m.Normals = N.data();
  m.Colors = C.data();
  m.Material.Ambient = 0.1;
  m.Material.Diffuse = 0.8;
  m.Material.Specular = 0.3;
  m.Material.SpecularPower = 30;
  // bounds given, as vtkSortLastRasterizer gives them (else every frame scans
  // the points for the trivial reject: ~4% of this frame, not in the real one)
  m.HasBounds = true;
  for (int k = 0; k < 3; ++k)
  {
    m.Bounds[2 * k] = lo[k];
    m.Bounds[2 * k + 1] = hi[k];
  }
  // chunk bounds too, as vtkSortLastRasterizer caches them with the mesh
  // (SORTLAST_NO_CHUNK_BOUNDS=1: without, for A/B runs)
  std::vector<double> chunkBounds;
  if (!std::getenv("SORTLAST_NO_CHUNK_BOUNDS"))
  {
    ComputeChunkBounds(m, chunkBounds);
    m.ChunkBounds = chunkBounds.data();
  }
  scene.Meshes.push_back(m);
  const double c[3] = { (lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2 };
  const double r = 0.5 * std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                     (hi[2] - lo[2]) * (hi[2] - lo[2]));
  const double d = r / std::sin(15 * M_PI / 180);
  const double dir[3] = { 0.5, 0.4, 0.77 };
  const double eye[3] = { c[0] + d * dir[0], c[1] + d * dir[1], c[2] + d * dir[2] };
  const double up[3] = { 0, 1, 0 };
  rtest::LookAt(eye, c, up, scene.Camera.View);
  std::copy(eye, eye + 3, scene.Camera.Position);
  // zoom as the benchmark's camera (vtkCamera::Zoom 1.2 after ResetCamera)
  const double zoom = argc > 5 ? std::atof(argv[5]) : 1.2;
  const double n = d - r, f = d + r, cot = zoom / std::tan(15 * M_PI / 180);
  double* Pm = scene.Camera.Projection;
  std::fill(Pm, Pm + 16, 0.0);
  Pm[0] = cot;
  Pm[5] = cot;
  Pm[10] = -(f + n) / (f - n);
  Pm[11] = -2 * f * n / (f - n);
  Pm[14] = -1;
  scene.Lights.push_back(RasterLight());
  if (loaded)
    scene = loaded->Scene;
  if (const char* az = std::getenv("SORTLAST_AZIMUTH"))
  {
    // every mesh turned by this many degrees about the vertical (y) axis
    // through the centre of the first mesh's bounds (model matrix; other
    // view angles of the same scene)
    const double a = std::atof(az) * M_PI / 180, ca = std::cos(a), sa = std::sin(a);
    const RasterMesh& m0 = scene.Meshes.at(0);
    const double cx = 0.5 * (m0.Bounds[0] + m0.Bounds[1]), cz = 0.5 * (m0.Bounds[4] + m0.Bounds[5]);
    const double R[16] = { ca, 0, sa, cx - ca * cx - sa * cz, 0, 1, 0, 0, -sa, 0, ca, cz + sa * cx - ca * cz, 0, 0, 0, 1 };
    for (RasterMesh& mm : scene.Meshes)
    {
      double out[16];
      for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j)
        {
          out[4 * i + j] = 0;
          for (int k = 0; k < 4; ++k)
            out[4 * i + j] += R[4 * i + k] * mm.Matrix[4 * k + j];
        }
      std::copy(out, out + 16, mm.Matrix);
    }
  }
  std::size_t ntri = 0, npts = 0;
  for (const RasterMesh& mm : scene.Meshes)
  {
    ntri += mm.NumberOfTriangles;
    npts += mm.NumberOfPoints;
  }
  std::printf("%zu triangles, %zu points\n", ntri, npts);
  const int W = scene.Width, H = scene.Height;
  const int only = argc > 3 ? std::atoi(argv[3]) : -1; // one shading mode only
  for (RasterShading sh : { RasterShading::Flat, RasterShading::Gouraud, RasterShading::Phong })
  {
    if (only >= 0 && int(sh) != only)
      continue;
    Rasterizer rz;
    RasterOptions o;
    o.NumberOfThreads = threads;
    o.Shading = sh;
    if (const char* ct = std::getenv("SORTLAST_CHUNKTEST")) // 0: RasterOptions::ChunkDepthTest off
      o.ChunkDepthTest = std::atoi(ct) != 0;
    if (const char* hb = std::getenv("SORTLAST_HIDDENBACK")) // 0: RasterOptions::CullHiddenBackfaces off
      o.CullHiddenBackfaces = std::atoi(hb) != 0;
    if (const char* split = std::getenv("SORTLAST_SPLIT")) // 1 ranges, 2 bands (default: auto)
      o.ThreadSplit = static_cast<RasterOptions::Split>(std::atoi(split));
    if (const char* order = std::getenv("SORTLAST_ORDER")) // 1 forward, 2 reverse, 3 sorted (default: auto)
      o.DrawOrder = static_cast<RasterOptions::Order>(std::atoi(order));
    ImageRGBAZ im;
    RasterStats best;
    double bestCpu = 0; // process CPU time of the frame (less sensitive to a loaded machine)
    std::vector<double> cpus;
    best.TotalMs = 1e30;
    for (int fr = 0; fr < frames; ++fr)
    {
      RasterStats s;
      timespec c0, c1;
      clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c0);
      rz.Render(scene, o, im, &s);
      clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c1);
      const double cpu = (c1.tv_sec - c0.tv_sec) * 1e3 + (c1.tv_nsec - c0.tv_nsec) * 1e-6;
      bestCpu = fr == 0 ? cpu : std::min(bestCpu, cpu);
      cpus.push_back(cpu);
      if (fr == 0)
        best = s;
      // each stage's minimum over the frames (the machine is shared)
      best.TotalMs = std::min(best.TotalMs, s.TotalMs);
      best.TransformMs = std::min(best.TransformMs, s.TransformMs);
      best.ShadeMs = std::min(best.ShadeMs, s.ShadeMs);
      best.SetupMs = std::min(best.SetupMs, s.SetupMs);
      best.RasterMs = std::min(best.RasterMs, s.RasterMs);
    }
    std::uint64_t hash = 1469598103934665603ull; // FNV-1a of colour + depth bytes
    auto mix = [&hash](const void* data, std::size_t n) {
      const unsigned char* c = static_cast<const unsigned char*>(data);
      for (std::size_t i = 0; i < n; ++i)
        hash = (hash ^ c[i]) * 1099511628211ull;
    };
    mix(im.Color.data(), im.Color.size());
    mix(im.Depth.data(), im.Depth.size() * sizeof(float));
    std::printf("image hash %016llx (bounds hint: inside canonical %d)\n", static_cast<unsigned long long>(hash),
      im.Bounds.InsideCanonical ? 1 : 0);
    {
      // setup alone (an extra pass that draws nothing): the fused
      // setup + raster pass is then split into the two
      RasterOptions mo = o;
      mo.MeasureSetup = true;
      double setup = 1e30, raster = 1e30;
      for (int fr = 0; fr < std::max(3, frames / 2); ++fr)
      {
        RasterStats s;
        rz.Render(scene, mo, im, &s);
        setup = std::min(setup, s.SetupMs);
        raster = std::min(raster, s.RasterMs);
      }
      best.SetupMs = setup;
      best.RasterMs = raster;
    }
    // every SIMD level must give the same bytes
    for (RasterSimd level : { RasterSimd::Scalar, RasterSimd::AVX2, RasterSimd::AVX512 })
    {
      RasterOptions lo = o;
      lo.Simd = level;
      ImageRGBAZ other;
      rz.Render(scene, lo, other);
      std::size_t diff = 0, first = 0;
      for (std::size_t i = 0; i < im.NumberOfPixels(); ++i)
      {
        if (std::memcmp(&im.Color[4 * i], &other.Color[4 * i], 4) != 0 || im.Depth[i] != other.Depth[i])
        {
          if (diff++ == 0)
            first = i;
        }
      }
      if (diff)
        std::printf("SIMD level %d differs from the default in %zu pixels, first (%zu, %zu): "
                    "rgba %08x vs %08x depth %.9g vs %.9g\n",
          int(level), diff, first % W, first / W, *reinterpret_cast<const unsigned*>(&im.Color[4 * first]),
          *reinterpret_cast<const unsigned*>(&other.Color[4 * first]), im.Depth[first], other.Depth[first]);
    }
    std::vector<std::uint32_t> cnt(std::size_t(W) * H, 0);
    o.CoverageCounter = cnt.data();
    rz.Render(scene, o, im);
    double frags = 0;
    for (auto v : cnt)
      frags += v;
    std::sort(cpus.begin(), cpus.end());
    std::printf("shading %d threads %d: cpu %.2f (median %.2f) %s%s, ties %zu; total %.2f ms (transform %.2f shade %.2f setup %.2f raster %.2f) "
                "rasterized %zu (hidden %zu) empty %zu culled %zu; chunks skipped %zu (%zu tri); fragments %.2fM, covered %zu px\n",
      int(sh), threads, bestCpu, cpus[cpus.size() / 2], best.Sorted ? "sorted" : (best.Reversed ? "reverse" : "forward"),
      best.SortFallback ? " (fallback)" : "", best.TiePixels, best.TotalMs, best.TransformMs, best.ShadeMs, best.SetupMs, best.RasterMs,
      best.TrianglesRasterized, best.TrianglesHidden, best.TrianglesEmpty, best.TrianglesCulled, best.ChunksSkipped,
      best.ChunkTrianglesSkipped, frags / 1e6,
      im.CountActivePixels());
  }
  return 0;
}
