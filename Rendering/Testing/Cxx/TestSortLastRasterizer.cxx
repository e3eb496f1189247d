// vtkSortLastRasterizer against VTK's own OpenGL render (llvmpipe under Xvfb)
// of the same renderer, and against a baseline image.
//
//   TestSortLastRasterizer -D <data> -T <temp> -V <baseline dir> [compare|baseline|api]
//
// compare: a scene of lit spheres, scalar-coloured surfaces (point scalars as
//   colours and through VTK's colour texture, cell scalars; lookup tables) and a
//   composite (multiblock) input, with
//   the automatic headlight and with a vtkLightKit, perspective and parallel,
//   and a variant whose coarse cone is coloured through VTK's texture, and one
//   with vtkProperty front- and back-face culling set actor by actor (checked
//   to change VTK's depth in > 5000 px; with both set VTK culls back faces
//   only; there Phong, coverage and depth are asserted, the other modes'
//   colours reported: the spheres' concave insides).
//   VTK renders it; the rasterizer renders the same vtkRenderer; per shading
//   mode the per-pixel RGB difference over pixels both cover (mean, 99th
//   percentile, max, in 8-bit levels), coverage disagreement and depth
//   difference are printed. Asserted: Phong mean <= 0.25, p99 <= 2, max <= 8,
//   Gouraud mean <= 3 and p99 <= 60 (specular highlights lit per vertex on
//   40-64 segment spheres), flat mean <= 10, coverage disagreement <= 1.5 % of the
//   covered pixels, depth |difference| p99 <= 1e-4. (VTK's OpenGL2 mapper
//   lights per fragment, so Phong is the mode meant to match it.)
// baseline: the rasterizer's Gouraud image of a fixed scene compared with
//   Testing/Data/Baseline/TestSortLastRasterizer.png (written to the temp dir
//   when missing, and the test fails); pass --write-baseline to (re)generate.
// api: edge cases of the adapter: 0 x 0, 1 x 1, empty renderer, NaN points,
//   translucent / 2D props skipped and counted, cache reuse and invalidation.
#include "vtkSortLastRasterizer.h"

#include "vtkActor.h"
#include "vtkActor2D.h"
#include "vtkActorCollection.h"
#include "vtkCamera.h"
#include "vtkCellData.h"
#include "vtkCompositePolyDataMapper2.h"
#include "vtkConeSource.h"
#include "vtkElevationFilter.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkLightKit.h"
#include "vtkLookupTable.h"
#include "vtkMultiBlockDataSet.h"
#include "vtkNew.h"
#include "vtkPNGReader.h"
#include "vtkPNGWriter.h"
#include "vtkPlaneSource.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"
#include "vtkPolyDataMapper.h"
#include "vtkPolyDataNormals.h"
#include "vtkProperty.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkSphereSource.h"
#include "vtkUnsignedCharArray.h"
#include "vtksys/SystemTools.hxx"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

namespace
{
int failures = 0;
#define CHECK(cond)                                                                                \
  do                                                                                               \
  {                                                                                                \
    if (!(cond))                                                                                   \
    {                                                                                              \
      ++failures;                                                                                  \
      std::printf("%s:%d: FAILED: %s\n", __FILE__, __LINE__, #cond);                               \
    }                                                                                              \
  } while (0)

const int W = 400, H = 300;

vtkSmartPointer<vtkActor> SphereActor(double x, double y, double z, double r, const double col[3],
  int res, double specular)
{
  vtkNew<vtkSphereSource> s;
  s->SetCenter(x, y, z);
  s->SetRadius(r);
  s->SetThetaResolution(res);
  s->SetPhiResolution(res);
  vtkNew<vtkPolyDataMapper> m;
  m->SetInputConnection(s->GetOutputPort());
  auto a = vtkSmartPointer<vtkActor>::New();
  a->SetMapper(m);
  a->GetProperty()->SetColor(col[0], col[1], col[2]);
  a->GetProperty()->SetAmbient(0.1);
  a->GetProperty()->SetDiffuse(0.8);
  a->GetProperty()->SetSpecular(specular);
  a->GetProperty()->SetSpecularPower(20);
  return a;
}

// The shared scene: spheres, an elevation-coloured cone (point scalars),
// a plane with cell scalars, and a multiblock of two spheres.
void BuildScene(vtkRenderer* ren, bool textureCone = false)
{
  const double red[3] = { 0.9, 0.3, 0.2 }, green[3] = { 0.3, 0.85, 0.35 },
               blue[3] = { 0.3, 0.45, 0.95 };
  ren->AddActor(SphereActor(0, 0, 0, 1.0, red, 64, 0.5));
  ren->AddActor(SphereActor(2.1, 0.3, -0.8, 0.8, green, 48, 0.3));
  auto unlit = SphereActor(-1.8, -0.4, 0.6, 0.6, blue, 40, 0.0);
  unlit->GetProperty()->LightingOff(); // ambient + diffuse colour, no shading
  ren->AddActor(unlit);

  vtkNew<vtkConeSource> cone;
  cone->SetResolution(60);
  cone->SetCenter(0.2, 1.6, -0.5);
  cone->SetHeight(1.2);
  cone->SetRadius(0.5);
  cone->SetDirection(0.3, 1, 0.2);
  vtkNew<vtkPolyDataNormals> cn;
  cn->SetInputConnection(cone->GetOutputPort());
  cn->SetFeatureAngle(40);
  vtkNew<vtkElevationFilter> elev;
  elev->SetInputConnection(cn->GetOutputPort());
  elev->SetLowPoint(0, 1.0, 0);
  elev->SetHighPoint(0, 2.2, 0);
  vtkNew<vtkLookupTable> lut;
  lut->SetHueRange(0.66, 0.0);
  lut->Build();
  vtkNew<vtkPolyDataMapper> cm;
  cm->SetInputConnection(elev->GetOutputPort());
  cm->SetLookupTable(lut);
  cm->SetScalarRange(0, 1);
  // Coarse (apex + base ring): VTK interpolates the scalar through its colour
  // texture, so only Phong's per-pixel table lookup matches it.
  cm->SetInterpolateScalarsBeforeMapping(textureCone);
  vtkNew<vtkActor> ca;
  ca->SetMapper(cm);
  ca->GetProperty()->SetSpecular(0.2);
  ren->AddActor(ca);

  // A dense sphere coloured by elevation with InterpolateScalarsBeforeMapping
  // (VTK colours through a texture, ParaView's default; the adapter looks the
  // colours up per point).
  vtkNew<vtkSphereSource> es;
  es->SetCenter(-1.0, 1.3, -1.2);
  es->SetRadius(0.55);
  es->SetThetaResolution(64);
  es->SetPhiResolution(64);
  vtkNew<vtkElevationFilter> elev2;
  elev2->SetInputConnection(es->GetOutputPort());
  elev2->SetLowPoint(0, 0.75, 0);
  elev2->SetHighPoint(0, 1.85, 0);
  vtkNew<vtkPolyDataMapper> em;
  em->SetInputConnection(elev2->GetOutputPort());
  em->SetLookupTable(lut);
  em->SetScalarRange(0, 1);
  em->InterpolateScalarsBeforeMappingOn();
  vtkNew<vtkActor> ea;
  ea->SetMapper(em);
  ren->AddActor(ea);

  // A tilted plane with cell scalars (flat colours per cell).
  vtkNew<vtkPlaneSource> plane;
  plane->SetOrigin(-3, -1.6, -2.5);
  plane->SetPoint1(3, -1.6, -2.5);
  plane->SetPoint2(-3, -1.0, 1.5);
  plane->SetResolution(6, 4);
  plane->Update();
  vtkNew<vtkPolyData> pd;
  pd->DeepCopy(plane->GetOutput());
  vtkNew<vtkFloatArray> cs;
  cs->SetName("cellid");
  for (vtkIdType i = 0; i < pd->GetNumberOfCells(); ++i)
  {
    cs->InsertNextValue(static_cast<float>((i * 7) % 24) / 23.0f);
  }
  pd->GetCellData()->SetScalars(cs);
  vtkNew<vtkPolyDataMapper> pm;
  pm->SetInputData(pd);
  pm->SetScalarRange(0, 1);
  pm->SetScalarModeToUseCellData();
  vtkNew<vtkActor> pa;
  pa->SetMapper(pm);
  ren->AddActor(pa);

  // Composite input.
  vtkNew<vtkMultiBlockDataSet> mb;
  for (int b = 0; b < 2; ++b)
  {
    vtkNew<vtkSphereSource> s;
    s->SetCenter(1.2 + 0.7 * b, -0.9, 1.0);
    s->SetRadius(0.3);
    s->SetThetaResolution(32);
    s->SetPhiResolution(32);
    s->Update();
    mb->SetBlock(b, s->GetOutput());
  }
  vtkNew<vtkCompositePolyDataMapper2> mm;
  mm->SetInputDataObject(mb);
  vtkNew<vtkActor> ma;
  ma->SetMapper(mm);
  ma->GetProperty()->SetColor(0.9, 0.8, 0.3);
  ma->GetProperty()->SetSpecular(0.4);
  ma->GetProperty()->SetSpecularPower(40);
  ma->SetPosition(0.1, 0.05, 0); // a modeling matrix
  ren->AddActor(ma);
}

struct Diff
{
  double Mean = 0, P99 = 0, Max = 0, CoverageDisagree = 0, DepthP99 = 0;
  std::size_t Covered = 0;
};

Diff Compare(const std::vector<unsigned char>& gl, const std::vector<float>& glz,
  const sortlast::ImageRGBAZ& im)
{
  Diff d;
  std::vector<int> diffs;
  std::vector<float> dz;
  std::size_t disagree = 0, covered = 0;
  for (int i = 0; i < W * H; ++i)
  {
    const bool a = glz[i] < 1.0f, b = im.Depth[i] < 1.0f;
    covered += a;
    if (a != b)
    {
      ++disagree;
      continue;
    }
    if (!a)
    {
      continue;
    }
    int m = 0;
    for (int k = 0; k < 3; ++k)
    {
      m = std::max(m, std::abs(int(gl[4 * i + k]) - int(im.Color[4 * i + k])));
    }
    diffs.push_back(m);
    dz.push_back(std::fabs(glz[i] - im.Depth[i]));
  }
  d.Covered = covered;
  d.CoverageDisagree = covered ? double(disagree) / covered : 1.0;
  if (!diffs.empty())
  {
    double s = 0;
    for (int v : diffs)
    {
      s += v;
    }
    d.Mean = s / diffs.size();
    std::sort(diffs.begin(), diffs.end());
    std::sort(dz.begin(), dz.end());
    d.P99 = diffs[static_cast<std::size_t>(0.99 * (diffs.size() - 1))];
    d.Max = diffs.back();
    d.DepthP99 = dz[static_cast<std::size_t>(0.99 * (dz.size() - 1))];
  }
  return d;
}

void WritePNG(const sortlast::ImageRGBAZ& im, const std::string& file)
{
  vtkNew<vtkImageData> img;
  img->SetDimensions(im.Width, im.Height, 1);
  img->AllocateScalars(VTK_UNSIGNED_CHAR, 4);
  std::copy(im.Color.begin(), im.Color.end(),
    static_cast<unsigned char*>(img->GetScalarPointer()));
  vtkNew<vtkPNGWriter> w;
  w->SetFileName(file.c_str());
  w->SetInputData(img);
  w->Write();
}

int TestCompare(const std::string& temp)
{
  struct Variant
  {
    const char* Name;
    bool LightKit;
    bool Parallel;
    bool TextureCone;
    bool Culling; // vtkProperty Backface/FrontfaceCulling, actor by actor
  };
  const Variant variants[] = { { "headlight", false, false, false, false },
    { "lightkit", true, false, false, false }, { "lightkit-parallel", true, true, false, false },
    { "texture-cone", false, false, true, false }, { "culling", false, false, false, true } };
  std::vector<float> headlightZ; // OpenGL's depth of the headlight variant (same scene, no culling)
  for (const Variant& v : variants)
  {
    vtkNew<vtkRenderer> ren;
    ren->SetBackground(0, 0, 0);
    vtkNew<vtkRenderWindow> win;
    win->SetOffScreenRendering(1);
    win->SetMultiSamples(0);
    win->SetSize(W, H);
    win->AddRenderer(ren);
    BuildScene(ren, v.TextureCone);
    if (v.Culling)
    {
      // front faces culled on the first actor, back faces on the second,
      // both on the third, and so on (VTK then shows the spheres' insides,
      // and drops the planes and open surfaces seen from behind)
      vtkActorCollection* actors = ren->GetActors();
      actors->InitTraversal();
      int k = 0;
      for (vtkActor* a = actors->GetNextActor(); a; a = actors->GetNextActor(), ++k)
      {
        a->GetProperty()->SetFrontfaceCulling(k % 3 != 1);
        a->GetProperty()->SetBackfaceCulling(k % 3 != 0);
      }
    }
    if (v.LightKit)
    {
      vtkNew<vtkLightKit> kit;
      kit->AddLightsToRenderer(ren);
    }
    ren->GetActiveCamera()->SetPosition(1.5, 2.0, 8);
    ren->GetActiveCamera()->SetFocalPoint(0.2, 0.1, 0);
    ren->GetActiveCamera()->SetViewUp(0, 1, 0);
    ren->GetActiveCamera()->SetParallelProjection(v.Parallel);
    ren->ResetCamera();
    ren->GetActiveCamera()->Zoom(1.3);
    ren->ResetCameraClippingRange();
    win->Render();
    std::vector<unsigned char> gl(4 * W * H);
    std::vector<float> glz(W * H);
    {
      vtkNew<vtkUnsignedCharArray> px;
      win->GetRGBACharPixelData(0, 0, W - 1, H - 1, 0, px);
      std::copy(px->GetPointer(0), px->GetPointer(0) + 4 * W * H, gl.begin());
    }
    win->GetZbufferData(0, 0, W - 1, H - 1, glz.data());
    if (!v.Culling && !v.LightKit && !v.TextureCone)
    {
      headlightZ = glz;
    }
    if (v.Culling)
    {
      // the culling changes VTK's image (else this variant would test nothing)
      std::size_t changed = 0;
      for (std::size_t i = 0; i < glz.size() && i < headlightZ.size(); ++i)
      {
        changed += std::fabs(glz[i] - headlightZ[i]) > 1e-3f ? 1 : 0;
      }
      std::printf("culling: OpenGL's depth differs from the unculled scene in %zu px\n", changed);
      CHECK(changed > 5000);
    }
    {
      sortlast::ImageRGBAZ glim;
      glim.Resize(W, H);
      std::copy(gl.begin(), gl.end(), glim.Color.begin());
      WritePNG(glim, temp + "/TestSortLastRasterizer-" + v.Name + "-opengl.png");
    }
    vtkNew<vtkSortLastRasterizer> r;
    r->SetNumberOfThreads(2);
    const char* names[3] = { "flat", "gouraud", "phong" };
    for (int mode = 0; mode < 3; ++mode)
    {
      r->SetShadingMode(mode);
      sortlast::ImageRGBAZ im;
      CHECK(r->Render(ren, W, H, im));
      WritePNG(im, temp + "/TestSortLastRasterizer-" + v.Name + "-" + names[mode] + ".png");
      const Diff d = Compare(gl, glz, im);
      std::printf("%-18s %-8s vs OpenGL: RGB |diff| mean %.3f p99 %.0f max %.0f (levels); coverage "
                  "disagrees on %.3f%% of %zu px; depth p99 %.2g; %lld triangles, %.2f ms\n",
        v.Name, names[mode], d.Mean, d.P99, d.Max, 100 * d.CoverageDisagree, d.Covered, d.DepthP99,
        static_cast<long long>(r->GetNumberOfTriangles()), r->GetTotalTime());
      CHECK(d.Covered > (v.Culling ? 15000u : 20000u));
      CHECK(d.CoverageDisagree <= 0.015);
      CHECK(d.DepthP99 <= 1e-4);
      if (mode == 2)
      {
        CHECK(d.Mean <= 0.25 && d.P99 <= 2 && d.Max <= 8);
      }
      // texture-cone: VTK interpolates the cone's scalar between apex and base
      // through its colour texture; only Phong does that per pixel, Gouraud and
      // flat interpolate colours (reported, not asserted).
      // culling: the spheres' insides (back faces, lit two-sided) are concave,
      // their highlights fall between vertices: only Phong's colours are
      // asserted there
      if (mode == 1 && !v.TextureCone && !v.Culling)
      {
        CHECK(d.Mean <= 3 && d.P99 <= 60);
      }
      if (mode == 0 && !v.TextureCone && !v.Culling)
      {
        CHECK(d.Mean <= 10);
      }
    }
  }
  return failures;
}

void BaselineScene(vtkRenderer* ren)
{
  BuildScene(ren);
  ren->GetActiveCamera()->SetPosition(1.5, 2.0, 8);
  ren->GetActiveCamera()->SetFocalPoint(0.2, 0.1, 0);
  ren->GetActiveCamera()->SetViewUp(0, 1, 0);
  ren->ResetCamera();
  ren->GetActiveCamera()->Zoom(1.3);
  ren->ResetCameraClippingRange();
}

int TestBaseline(const std::string& baselineDir, const std::string& temp, bool write)
{
  vtkNew<vtkRenderer> ren; // no render window: the rasterizer needs none
  BaselineScene(ren);
  vtkNew<vtkSortLastRasterizer> r;
  r->SetShadingMode(vtkSortLastRasterizer::GOURAUD);
  sortlast::ImageRGBAZ im;
  CHECK(r->Render(ren, W, H, im));
  const std::string base = baselineDir + "/TestSortLastRasterizer.png";
  const std::string out = temp + "/TestSortLastRasterizer.png";
  WritePNG(im, out);
  if (write)
  {
    WritePNG(im, base);
    std::printf("wrote %s\n", base.c_str());
    return failures;
  }
  if (!vtksys::SystemTools::FileExists(base))
  {
    std::printf("baseline %s missing; this run's image is %s\n", base.c_str(), out.c_str());
    return ++failures;
  }
  vtkNew<vtkPNGReader> rd;
  rd->SetFileName(base.c_str());
  rd->Update();
  vtkImageData* b = rd->GetOutput();
  int dims[3];
  b->GetDimensions(dims);
  CHECK(dims[0] == W && dims[1] == H && b->GetNumberOfScalarComponents() == 4);
  if (failures)
  {
    return failures;
  }
  const unsigned char* p = static_cast<const unsigned char*>(b->GetScalarPointer());
  int bad = 0, maxd = 0;
  for (int i = 0; i < W * H; ++i)
  {
    int m = 0;
    for (int k = 0; k < 4; ++k)
    {
      m = std::max(m, std::abs(int(p[4 * i + k]) - int(im.Color[4 * i + k])));
    }
    maxd = std::max(maxd, m);
    bad += m > 2;
  }
  std::printf("baseline: %d pixels differ by more than 2 levels (max %d)\n", bad, maxd);
  CHECK(bad <= W * H / 1000);
  return failures;
}

int TestApi()
{
  vtkNew<vtkSortLastRasterizer> r;
  sortlast::ImageRGBAZ im;
  vtkNew<vtkRenderer> ren;
  // empty renderer
  CHECK(r->Render(ren, 7, 5, im));
  CHECK(im.Width == 7 && im.Height == 5 && im.CountActivePixels() == 0);
  CHECK(std::all_of(im.Color.begin(), im.Color.end(), [](unsigned char c) { return c == 0; }));
  // 0 x 0 and nullptr
  CHECK(r->Render(ren, 0, 0, im) && im.NumberOfPixels() == 0);
  CHECK(r->Render(ren, 0, 10, im) && im.NumberOfPixels() == 0);
  BaselineScene(ren);
  // translucent actor and a 2D actor: skipped and counted
  const double c[3] = { 1, 1, 1 };
  auto glass = SphereActor(0, 0, 3, 0.5, c, 16, 0);
  glass->GetProperty()->SetOpacity(0.5);
  ren->AddActor(glass);
  vtkNew<vtkActor2D> a2d;
  ren->AddActor2D(a2d);
  // NaN points
  vtkNew<vtkPolyData> nanpd;
  vtkNew<vtkPoints> pts;
  pts->InsertNextPoint(std::numeric_limits<double>::quiet_NaN(), 0, 0);
  pts->InsertNextPoint(1, 0, 0);
  pts->InsertNextPoint(0, 1, 0);
  pts->InsertNextPoint(0, 0, 1);
  nanpd->SetPoints(pts);
  vtkNew<vtkCellArray> polys;
  const vtkIdType t0[3] = { 0, 1, 2 }, t1[3] = { 1, 2, 3 }, t2[3] = { 1, 2, 7 };
  polys->InsertNextCell(3, t0);
  polys->InsertNextCell(3, t1);
  polys->InsertNextCell(3, t2); // index out of range
  nanpd->SetPolys(polys);
  vtkNew<vtkPolyDataMapper> nm;
  nm->SetInputData(nanpd);
  vtkNew<vtkActor> na;
  na->SetMapper(nm);
  ren->AddActor(na);
  CHECK(r->Render(ren, 1, 1, im)); // converts everything
  CHECK(im.Width == 1 && im.Height == 1);
  const double firstConvert = r->GetConvertTime();
  const int converted = r->GetNumberOfConvertedMeshes();
  CHECK(converted > 0);
  CHECK(r->Render(ren, W, H, im));
  std::printf("api: %lld triangles, %lld culled, %d props skipped, convert %.2f ms\n",
    static_cast<long long>(r->GetNumberOfTriangles()),
    static_cast<long long>(r->GetNumberOfCulledTriangles()), r->GetNumberOfSkippedProps(),
    r->GetConvertTime());
  CHECK(r->GetNumberOfSkippedProps() == 2);
  CHECK(r->GetNumberOfCulledTriangles() >= 2);
  const std::vector<unsigned char> first = im.Color;
  // cached: same image, nothing converted again (the times are printed
  // only: a timing comparison fails at random on a loaded machine)
  CHECK(r->GetNumberOfConvertedMeshes() == 0); // the second render of the same scene
  CHECK(r->Render(ren, W, H, im));
  std::printf("api: cached convert %.3f ms (first %.3f ms, %d meshes converted)\n",
    r->GetConvertTime(), firstConvert, converted);
  CHECK(im.Color == first);
  CHECK(r->GetNumberOfConvertedMeshes() == 0);
  // invalidation: move a point of the NaN mesh into view -> that mesh is
  // converted again and the image changes
  pts->SetPoint(0, -0.5, -0.5, 2.0);
  pts->Modified();
  CHECK(r->Render(ren, W, H, im));
  CHECK(r->GetNumberOfConvertedMeshes() == 1);
  CHECK(im.Color != first);
  // shading mode clamp
  r->SetShadingMode(7);
  CHECK(r->GetShadingMode() == vtkSortLastRasterizer::PHONG);
  // too large
  CHECK(!r->Render(ren, 20000, 4, im));
  return failures;
}
} // namespace

int main(int argc, char* argv[])
{
  std::string baselineDir = ".", temp = ".", mode = "compare";
  bool write = false;
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    if (a == "-V" && i + 1 < argc)
      baselineDir = argv[++i];
    else if (a == "-T" && i + 1 < argc)
      temp = argv[++i];
    else if (a == "-D" && i + 1 < argc)
      ++i;
    else if (a == "--write-baseline")
      write = true;
    else
      mode = a;
  }
  vtksys::SystemTools::MakeDirectory(temp);
  int f = 0;
  if (mode == "compare")
    f = TestCompare(temp);
  else if (mode == "baseline")
    f = TestBaseline(baselineDir, temp, write);
  else if (mode == "api")
    f = TestApi();
  else
  {
    std::printf("unknown mode %s\n", mode.c_str());
    return 1;
  }
  std::printf("%s: %d failures\n", mode.c_str(), f);
  return f == 0 ? 0 : 1;
}
