// Driver of Benchmarks/rasterizer_benchmark.sh: one scene, one thread count,
// VTK + OpenGL (llvmpipe; LP_NUM_THREADS set by the caller) and
// vtkSortLastRasterizer rendering the SAME vtkRenderer (same actors, camera,
// lights) at size x size, side by side in this process. Prints one JSON
// object.
//
//   rasterizer_benchmark --scene molecules|isosurface|wavelet --threads N [--frames F] [--size S] [--split 0|1|2]
//     [--our-frames G] [--dump-scene FILE]
// F llvmpipe frames and G (default 5 F) of our Gouraud frames, interleaved
// (each llvmpipe frame followed by G / F of ours), medians; the
// JSON also lists every one of our frames' CPU ms and the median minor page
// faults per frame (0 in the steady state: nothing is allocated per frame).
// --dump-scene: also writes the scene vtkSortLastRasterizer::BuildScene reads
// (points, normals, colours, triangles, chunk bounds, camera, lights) to FILE,
// which rasterizer_core_bench replays without VTK (its "file:FILE" scene):
// the same frame for profiling the core alone.
//
// molecules: the demo scene's atoms (sortlast::GenerateDemoAtoms, 2232 atoms,
//   seed 1, packing 0.3) as UV spheres of 224 triangles (vtkSphereSource's
//   16 x 9 layout) with per-point RGB element colours: ~500,000 triangles.
// wavelet: the view benchmark's isosurface (vtkContourFilter of the
//   Wavelet source, extent +-100, at 157, normals: ~680,000 triangles), seen
//   as ParaView's default camera sees it (down -z); not in the .sh run.
// isosurface: vtkFlyingEdges3D (with normals) of sin(6 pi x)+... (x in [0,1]) on an
//   N^3 grid (N = 220, 6 periods per axis: ~2M triangles), one colour.
#include "vtkSortLastRasterizer.h"

#include "slDemoScene.h"
#include "slRasterScene.h"

#include "vtkActor.h"
#include "vtkCamera.h"
#include "vtkCellArray.h"
#include "vtkContourFilter.h"
#include "vtkFlyingEdges3D.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"
#include "vtkPolyDataMapper.h"
#include "vtkProperty.h"
#include "vtkRTAnalyticSource.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkSphereSource.h"
#include "vtkUnsignedCharArray.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <sys/resource.h>
#include <time.h>
#include <type_traits>
#include <vector>

namespace
{
using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b)
{
  return std::chrono::duration<double, std::milli>(b - a).count();
}
// CPU time of the whole process (all its threads: ours, llvmpipe's), ms.
// On a shared machine wall time stretches with the load; CPU time much less.
double ProcessCpuMs()
{
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}
// Minor page faults of the process so far (a frame that touches freshly
// mapped memory faults once per 4 KiB page).
double MinorFaults()
{
  rusage u;
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_minflt);
}
double Median(std::vector<double> v)
{
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

vtkSmartPointer<vtkPolyData> Molecules()
{
  const sortlast::DemoAtoms atoms = sortlast::GenerateDemoAtoms(2232, 1, 0.3);
  vtkNew<vtkSphereSource> s;
  s->SetThetaResolution(16);
  s->SetPhiResolution(9);
  s->SetRadius(1.0);
  s->Update();
  vtkPolyData* t = s->GetOutput();
  const vtkIdType np = t->GetNumberOfPoints();
  std::vector<float> tp(3 * np), tn(3 * np);
  for (vtkIdType i = 0; i < np; ++i)
  {
    double p[3], n[3];
    t->GetPoint(i, p);
    t->GetPointData()->GetNormals()->GetTuple(i, n);
    for (int k = 0; k < 3; ++k)
    {
      tp[3 * i + k] = static_cast<float>(p[k]);
      tn[3 * i + k] = static_cast<float>(n[k]);
    }
  }
  std::vector<vtkIdType> tt;
  vtkCellArray* polys = t->GetPolys();
  polys->InitTraversal();
  vtkIdType npts;
  const vtkIdType* ids;
  while (polys->GetNextCell(npts, ids))
  {
    for (vtkIdType k = 1; k + 1 < npts; ++k)
    {
      tt.insert(tt.end(), { ids[0], ids[k], ids[k + 1] });
    }
  }
  const std::size_t na = atoms.Size();
  vtkNew<vtkFloatArray> pts;
  pts->SetNumberOfComponents(3);
  pts->SetNumberOfTuples(na * np);
  vtkNew<vtkFloatArray> nrm;
  nrm->SetName("Normals");
  nrm->SetNumberOfComponents(3);
  nrm->SetNumberOfTuples(na * np);
  vtkNew<vtkUnsignedCharArray> col;
  col->SetName("rgb");
  col->SetNumberOfComponents(3);
  col->SetNumberOfTuples(na * np);
  float* P = pts->GetPointer(0);
  float* N = nrm->GetPointer(0);
  unsigned char* C = col->GetPointer(0);
  for (std::size_t a = 0; a < na; ++a)
  {
    const int z = atoms.AtomicNumber[a];
    const unsigned char rgb[3] = { static_cast<unsigned char>(z == 8 ? 230 : (z == 6 ? 150 : (z == 7 ? 60 : (z == 16 ? 230 : 240)))),
      static_cast<unsigned char>(z == 8 ? 40 : (z == 6 ? 150 : (z == 7 ? 80 : (z == 16 ? 200 : 240)))),
      static_cast<unsigned char>(z == 8 ? 40 : (z == 6 ? 150 : (z == 7 ? 230 : (z == 16 ? 40 : 240)))) };
    for (vtkIdType i = 0; i < np; ++i)
    {
      const std::size_t o = a * np + i;
      for (int k = 0; k < 3; ++k)
      {
        P[3 * o + k] = static_cast<float>(atoms.Points[3 * a + k] + atoms.Radius[a] * tp[3 * i + k]);
        N[3 * o + k] = tn[3 * i + k];
        C[3 * o + k] = rgb[k];
      }
    }
  }
  const vtkIdType ntri = static_cast<vtkIdType>(tt.size() / 3);
  vtkNew<vtkIdTypeArray> conn, off;
  conn->SetNumberOfTuples(3 * ntri * na);
  off->SetNumberOfTuples(ntri * na + 1);
  for (std::size_t a = 0; a < na; ++a)
  {
    for (vtkIdType j = 0; j < 3 * ntri; ++j)
    {
      conn->SetValue(a * 3 * ntri + j, tt[j] + static_cast<vtkIdType>(a * np));
    }
  }
  for (vtkIdType c = 0; c <= ntri * static_cast<vtkIdType>(na); ++c)
  {
    off->SetValue(c, 3 * c);
  }
  vtkNew<vtkCellArray> cells;
  cells->SetData(off, conn);
  auto pd = vtkSmartPointer<vtkPolyData>::New();
  vtkNew<vtkPoints> points;
  points->SetData(pts);
  pd->SetPoints(points);
  pd->SetPolys(cells);
  pd->GetPointData()->SetNormals(nrm);
  pd->GetPointData()->SetScalars(col);
  return pd;
}

vtkSmartPointer<vtkPolyData> Isosurface(int n)
{
  vtkNew<vtkImageData> img;
  img->SetDimensions(n, n, n);
  img->SetSpacing(1.0 / (n - 1), 1.0 / (n - 1), 1.0 / (n - 1));
  img->AllocateScalars(VTK_FLOAT, 1);
  float* s = static_cast<float*>(img->GetScalarPointer());
  const double f = 12 * M_PI;
  for (int k = 0; k < n; ++k)
  {
    for (int j = 0; j < n; ++j)
    {
      for (int i = 0; i < n; ++i)
      {
        const double x = double(i) / (n - 1), y = double(j) / (n - 1), z = double(k) / (n - 1);
        s[(static_cast<std::size_t>(k) * n + j) * n + i] =
          static_cast<float>(std::sin(f * x) + std::sin(f * y) + std::sin(f * z));
      }
    }
  }
  vtkNew<vtkFlyingEdges3D> fe;
  fe->SetInputData(img);
  fe->SetValue(0, 0.3);
  fe->ComputeNormalsOn();
  fe->ComputeScalarsOff();
  fe->Update();
  auto pd = vtkSmartPointer<vtkPolyData>::New();
  pd->ShallowCopy(fe->GetOutput());
  return pd;
}
// The scene file rasterizer_core_bench reads (same machine, same build:
// plain structs written as they are in memory).
template <typename T>
void Put(std::FILE* f, const T* p, std::size_t n)
{
  static_assert(std::is_trivially_copyable<T>::value, "plain data only");
  std::fwrite(p, sizeof(T), n, f);
}
bool DumpScene(const sortlast::RasterScene& s, const char* path)
{
  std::FILE* f = std::fopen(path, "wb");
  if (!f)
  {
    return false;
  }
  const std::uint64_t head[5] = { 0x31534352534c53ull, std::uint64_t(s.Width), std::uint64_t(s.Height),
    s.Lights.size(), s.Meshes.size() }; // "SLSRCS1"
  Put(f, head, 5);
  Put(f, &s.Camera, 1);
  Put(f, s.Lights.data(), s.Lights.size());
  for (const sortlast::RasterMesh& m : s.Meshes)
  {
    const std::size_t nc = m.ChunkBounds
      ? (m.NumberOfTriangles + sortlast::RasterChunkTriangles - 1) / sortlast::RasterChunkTriangles
      : 0;
    const std::uint64_t mh[7] = { m.NumberOfPoints, m.NumberOfTriangles, m.PointsDouble ? 1u : 0u,
      m.Normals ? 1u : 0u, m.Colors ? 1u : 0u, nc, 0 };
    Put(f, mh, 7);
    Put(f, &m, 1); // the flags, matrix, material, bounds (the pointers are rewritten on reading)
    if (m.PointsDouble)
      Put(f, m.PointsDouble, 3 * m.NumberOfPoints);
    else
      Put(f, m.PointsFloat, 3 * m.NumberOfPoints);
    Put(f, m.Triangles, 3 * m.NumberOfTriangles);
    if (m.Normals)
      Put(f, m.Normals, 3 * m.NumberOfPoints);
    if (m.Colors)
      Put(f, m.Colors, 4 * m.NumberOfPoints);
    Put(f, m.ChunkBounds, 6 * nc);
  }
  return std::fclose(f) == 0;
}
} // namespace

int main(int argc, char* argv[])
{
  std::string scene = "molecules";
  int threads = 1, frames = 10, size = 1024, grid = 220, split = 0, ourFrames = -1;
  std::string dump;
  for (int i = 1; i + 1 < argc; i += 2)
  {
    const std::string a = argv[i];
    if (a == "--scene")
      scene = argv[i + 1];
    else if (a == "--threads")
      threads = std::atoi(argv[i + 1]);
    else if (a == "--frames")
      frames = std::atoi(argv[i + 1]);
    else if (a == "--our-frames") // default 5 x --frames
      ourFrames = std::atoi(argv[i + 1]);
    else if (a == "--size")
      size = std::atoi(argv[i + 1]);
    else if (a == "--grid")
      grid = std::atoi(argv[i + 1]);
    else if (a == "--split") // 0 auto (default), 1 ranges, 2 bands: for A/B runs
      split = std::atoi(argv[i + 1]);
    else if (a == "--dump-scene")
      dump = argv[i + 1];
  }
  if (ourFrames < 1)
  {
    // Our Gouraud frames, 5x llvmpipe's count: ~2 s of them instead of
    // ~0.4, so a burst of the machine's slow periods (whole-VM, seconds
    // long: they slow unrelated calibration loops at the same moments)
    // rarely covers most of them; llvmpipe's frames span seconds already.
    ourFrames = 5 * std::max(1, frames);
  }
  const auto tb = Clock::now();
  vtkSmartPointer<vtkPolyData> pd;
  if (scene == "wavelet")
  {
    vtkNew<vtkRTAnalyticSource> wav;
    wav->SetWholeExtent(-100, 100, -100, 100, -100, 100);
    vtkNew<vtkContourFilter> cf;
    cf->SetInputConnection(wav->GetOutputPort());
    cf->SetInputArrayToProcess(0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, "RTData");
    cf->SetValue(0, 157.0);
    cf->SetComputeNormals(1);
    cf->SetComputeScalars(0);
    cf->Update();
    pd = vtkSmartPointer<vtkPolyData>::New();
    pd->ShallowCopy(cf->GetOutput());
  }
  else
  {
    pd = scene == "isosurface" ? Isosurface(grid) : Molecules();
  }
  const double buildMs = Ms(tb, Clock::now());

  vtkNew<vtkPolyDataMapper> mapper;
  mapper->SetInputData(pd);
  vtkNew<vtkActor> actor;
  actor->SetMapper(mapper);
  actor->GetProperty()->SetSpecular(0.3);
  actor->GetProperty()->SetSpecularPower(30);
  if (scene == "isosurface")
  {
    actor->GetProperty()->SetColor(0.85, 0.75, 0.55);
  }
  vtkNew<vtkRenderer> ren;
  ren->AddActor(actor);
  ren->SetBackground(0, 0, 0);
  vtkNew<vtkRenderWindow> win;
  win->SetOffScreenRendering(1);
  win->SetMultiSamples(0);
  win->SetSize(size, size);
  win->AddRenderer(ren);
  ren->GetActiveCamera()->SetPosition(scene == "wavelet" ? 0 : 1, scene == "wavelet" ? 0 : 0.8, 1.6);
  ren->GetActiveCamera()->SetFocalPoint(0, 0, 0);
  ren->ResetCamera();
  ren->GetActiveCamera()->Zoom(scene == "isosurface" ? 1.1 : (scene == "wavelet" ? 1.0 : 1.2));
  ren->ResetCameraClippingRange();

  // First frames apart (uploads, allocations), for both.
  auto t0 = Clock::now();
  win->Render();
  win->WaitForCompletion();
  const double glFirst = Ms(t0, Clock::now());

  vtkNew<vtkSortLastRasterizer> r;
  r->SetNumberOfThreads(threads);
  r->SetThreadSplit(split);
  sortlast::ImageRGBAZ im;
  t0 = Clock::now();
  r->Render(ren, size, size, im);
  const double oursFirst = Ms(t0, Clock::now());

  // Steady state, interleaved: each llvmpipe frame is followed by its share
  // of our Gouraud frames, so both sides sample the same stretch of time and
  // a slow period of the VM (seconds long, see rasterizer.md) lands on both
  // rather than on one side's whole series.
  struct Frame
  {
    double Total, Convert, Transform, Shade, Setup, Raster;
  };
  std::vector<Frame> ours;
  std::vector<double> totals, oursCpu, oursFaults;
  std::vector<double> gl, glCpu;
  const int perGl = (ourFrames + frames - 1) / std::max(1, frames);
  for (int f = 0; f < frames || static_cast<int>(ours.size()) < ourFrames; ++f)
  {
    if (f < frames)
    {
      const double c0 = ProcessCpuMs();
      t0 = Clock::now();
      win->Render();
      win->WaitForCompletion();
      gl.push_back(Ms(t0, Clock::now()));
      glCpu.push_back(ProcessCpuMs() - c0);
    }
    for (int k = 0; k < perGl && static_cast<int>(ours.size()) < ourFrames; ++k)
    {
      const double c0 = ProcessCpuMs(), pf0 = MinorFaults();
      t0 = Clock::now();
      r->Render(ren, size, size, im);
      const double ms = Ms(t0, Clock::now());
      oursCpu.push_back(ProcessCpuMs() - c0);
      oursFaults.push_back(MinorFaults() - pf0);
      ours.push_back({ ms, r->GetConvertTime(), r->GetTransformTime(), r->GetShadeTime(),
        r->GetSetupTime(), r->GetRasterTime() });
      totals.push_back(ms);
    }
  }
  // read back once so the comparison below is of finished pixels
  std::vector<float> glz(static_cast<std::size_t>(size) * size);
  win->GetZbufferData(0, 0, size - 1, size - 1, glz.data());

  if (!dump.empty())
  {
    sortlast::RasterScene sc;
    if (!r->BuildScene(ren, size, size, sc) || !DumpScene(sc, dump.c_str()))
    {
      std::fprintf(stderr, "cannot write the scene to %s\n", dump.c_str());
      return 1;
    }
  }
  const double oursMed = Median(totals);
  Frame med{};
  for (const Frame& f : ours)
  {
    if (f.Total == oursMed)
    {
      med = f;
    }
  }
  {
    // The core fuses setup and raster: split them with frames that run the
    // setup once more alone (MeasureSetup), medians of those.
    r->SetMeasureSetup(true);
    std::vector<double> su, ra;
    for (int f = 0; f < frames; ++f)
    {
      r->Render(ren, size, size, im);
      su.push_back(r->GetSetupTime());
      ra.push_back(r->GetRasterTime());
    }
    r->SetMeasureSetup(false);
    med.Setup = Median(su);
    med.Raster = Median(ra);
  }
  // the other shading modes, same frames
  double modeMs[3] = { 0, oursMed, 0 };
  for (int mode : { 0, 2 })
  {
    r->SetShadingMode(mode);
    r->Render(ren, size, size, im);
    std::vector<double> t;
    for (int f = 0; f < frames; ++f)
    {
      t0 = Clock::now();
      r->Render(ren, size, size, im);
      t.push_back(Ms(t0, Clock::now()));
    }
    modeMs[mode] = Median(t);
  }
  r->SetShadingMode(1);
  r->Render(ren, size, size, im);
  // coverage agreement with OpenGL (sanity: same scene drawn)
  std::size_t covGL = 0, disagree = 0;
  for (std::size_t i = 0; i < glz.size(); ++i)
  {
    const bool a = glz[i] < 1.0f, b = im.Depth[i] < 1.0f;
    covGL += a;
    disagree += a != b;
  }
  std::string cpuList; // every steady-state frame's CPU ms, in order
  for (double c : oursCpu)
  {
    char b[32];
    std::snprintf(b, sizeof b, "%s%.2f", cpuList.empty() ? "" : ", ", c);
    cpuList += b;
  }
  const double tris = static_cast<double>(r->GetNumberOfTriangles());
  const double points = static_cast<double>(pd->GetNumberOfPoints());
  std::printf("{\"scene\": \"%s\", \"threads\": %d, \"size\": %d, \"triangles\": %.0f, \"points\": %.0f, "
              "\"rasterized\": %lld, \"hidden\": %lld, \"reversed\": %d, \"sorted\": %d, \"tie_pixels\": %lld, \"culled\": %lld, \"frames\": %d, \"our_frames\": %d, \"build_ms\": %.1f, "
              "\"llvmpipe_first_ms\": %.2f, \"llvmpipe_ms\": %.2f, \"ours_first_ms\": %.2f, "
              "\"ours_ms\": %.2f, \"convert_ms\": %.3f, \"transform_ms\": %.3f, \"shade_ms\": %.3f, "
              "\"setup_ms\": %.3f, \"raster_ms\": %.3f, \"covered_px\": %zu, \"coverage_disagree_px\": "
              "%zu, \"ours_flat_ms\": %.2f, \"ours_phong_ms\": %.2f, \"llvmpipe_cpu_ms\": %.2f, "
              "\"ours_cpu_ms\": %.2f, \"ours_cpu_min_ms\": %.2f, \"ours_page_faults_per_frame\": %.0f, "
              "\"ours_cpu_frames_ms\": [%s]}\n",
    scene.c_str(), threads, size, tris, points,
    static_cast<long long>(r->GetNumberOfRasterizedTriangles()),
    static_cast<long long>(r->GetNumberOfHiddenTriangles()), r->GetDrawnInReverse() ? 1 : 0,
    r->GetDrawnSorted() ? 1 : 0, static_cast<long long>(r->GetNumberOfTiePixels()),
    static_cast<long long>(r->GetNumberOfCulledTriangles()), frames, ourFrames, buildMs, glFirst, Median(gl),
    oursFirst, oursMed, med.Convert, med.Transform, med.Shade, med.Setup, med.Raster, covGL, disagree,
    modeMs[0], modeMs[2], Median(glCpu), Median(oursCpu),
    *std::min_element(oursCpu.begin(), oursCpu.end()), Median(oursFaults), cpuList.c_str());
  return 0;
}
