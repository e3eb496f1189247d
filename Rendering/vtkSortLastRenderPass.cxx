#include "vtkSortLastRenderPass.h"

#include "vtkHardwareSelector.h"
#include "vtkImageData.h"
#include "vtkMultiProcessController.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkPNGWriter.h"
#include "vtkPointData.h"
#include "vtkRenderState.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkSortLastCompositeDrawer.h"
#include "vtkSortLastCompositor.h"
#include "vtkSortLastControllerCommunicator.h"
#include "vtkSortLastRasterizer.h"
#include "vtkUnsignedCharArray.h"
#include "vtk_glew.h"

#include "slImage.h"
#include "slRasterScene.h"
#include "slSparseImage.h"
#include "slTriangleBalance.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <sstream>
#include <vector>

namespace
{
// The part of the composite to draw: the bounding rectangle of its pixels
// with depth < 1 (the compositor core's scan); empty if none. Only the
// image's bounds hint is scanned when it has one (nothing is active outside
// it; with ImageBounds::OutsideImplied the pixels there are not even read).
sortlast::PixelRect ActiveRect(const sortlast::ImageRGBAZ& image)
{
  if (!image.Bounds.Known)
  {
    return sortlast::ActiveRect(image.Depth.data(), image.Width, image.Height);
  }
  const int x0 = std::max(image.Bounds.X0, 0), x1 = std::min(image.Bounds.X1, image.Width);
  const int y0 = std::max(image.Bounds.Y0, 0), y1 = std::min(image.Bounds.Y1, image.Height);
  sortlast::PixelRect r;
  for (int y = y0; x0 < x1 && y < y1; ++y)
  {
    // one row of the hint at a time: the core scans whole rows of its width
    sortlast::PixelRect row = sortlast::ActiveRect(
      image.Depth.data() + static_cast<std::size_t>(y) * image.Width + x0, x1 - x0, 1);
    if (!row.Empty())
    {
      row = { x0 + row.X0, y, x0 + row.X1, y + 1 };
      r = sortlast::UnionRect(r, row);
    }
  }
  return r;
}

const char* AlgorithmName(int a)
{
  switch (a)
  {
    case vtkSortLastCompositor::BINARY_SWAP:
      return "Binary Swap";
    case vtkSortLastCompositor::DYNAMIC_PAIRING:
      return "Dynamic Pairing";
    case vtkSortLastCompositor::DIRECT_SEND:
      return "Direct Send";
    default:
      return "Pairwise Tree";
  }
}

double MillisecondsSince(std::chrono::steady_clock::time_point t0)
{
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

void WritePNG(const sortlast::ImageRGBAZ& image, const std::string& path)
{
  vtkNew<vtkImageData> data;
  data->SetDimensions(image.Width, image.Height, 1);
  data->AllocateScalars(VTK_UNSIGNED_CHAR, 4);
  auto* scalars = vtkUnsignedCharArray::SafeDownCast(data->GetPointData()->GetScalars());
  // Both are stored bottom row first.
  std::memcpy(scalars->GetPointer(0), image.Color.data(), image.Color.size());
  vtkNew<vtkPNGWriter> writer;
  writer->SetInputData(data);
  writer->SetFileName(path.c_str());
  writer->Write();
}
}

struct vtkSortLastRenderPass::vtkInternals
{
  vtkNew<vtkSortLastRasterizer> Rasterizer;
  vtkNew<vtkSortLastCompositor> Compositor;
  sortlast::ImageRGBAZ Image;
  sortlast::ImageRGBAZ SurfaceDepth; // point selection: this rank's own z-buffer
  vtkNew<vtkSortLastCompositeDrawer> Drawer;
};

vtkStandardNewMacro(vtkSortLastRenderPass);
vtkCxxSetObjectMacro(vtkSortLastRenderPass, Controller, vtkMultiProcessController);

vtkSortLastRenderPass::vtkSortLastRenderPass()
  : Internals(new vtkInternals)
{
  this->SetController(vtkMultiProcessController::GetGlobalController());
  this->Internals->Compositor->SetSparse(true);
}

vtkSortLastRenderPass::~vtkSortLastRenderPass()
{
  this->SetController(nullptr);
}

vtkSortLastRasterizer* vtkSortLastRenderPass::GetRasterizer()
{
  return this->Internals->Rasterizer;
}

vtkSortLastCompositor* vtkSortLastRenderPass::GetCompositor()
{
  return this->Internals->Compositor;
}

vtkSortLastCompositeDrawer* vtkSortLastRenderPass::GetCompositeDrawer()
{
  return this->Internals->Drawer;
}

// Forwarded settings: one place that knows which object owns which knob.
void vtkSortLastRenderPass::SetCompositingAlgorithm(int a)
{
  this->Internals->Compositor->SetAlgorithm(a);
  this->Modified();
}
int vtkSortLastRenderPass::GetCompositingAlgorithm()
{
  return this->Internals->Compositor->GetAlgorithm();
}
void vtkSortLastRenderPass::SetSparseCompositing(bool s)
{
  this->Internals->Compositor->SetSparse(s);
  this->Modified();
}
bool vtkSortLastRenderPass::GetSparseCompositing()
{
  return this->Internals->Compositor->GetSparse();
}
void vtkSortLastRenderPass::SetShading(int m)
{
  this->Internals->Rasterizer->SetShadingMode(m);
  this->Modified();
}
int vtkSortLastRenderPass::GetShading()
{
  return this->Internals->Rasterizer->GetShadingMode();
}
void vtkSortLastRenderPass::SetNumberOfThreads(int n)
{
  this->Internals->Rasterizer->SetNumberOfThreads(n);
  this->Modified();
}
int vtkSortLastRenderPass::GetNumberOfThreads()
{
  return this->Internals->Rasterizer->GetNumberOfThreads();
}

void vtkSortLastRenderPass::Render(const vtkRenderState* s)
{
  const auto frameStart = std::chrono::steady_clock::now();
  // Wall clock of the start, gathered so that rank 0 can report how late each
  // rank began this frame (one host: exact; several: as good as their clock sync).
  const double startEpochMs = std::chrono::duration<double, std::milli>(
    std::chrono::system_clock::now().time_since_epoch()).count();
  vtkInternals& in = *this->Internals;
  vtkRenderer* ren = s->GetRenderer();
  this->NumberOfRenderedProps = 0;

  vtkMultiProcessController* controller = this->Controller;
  const int rank = controller ? controller->GetLocalProcessId() : 0;
  const int ranks = controller ? controller->GetNumberOfProcesses() : 1;

  int width = 0, height = 0, x0 = 0, y0 = 0;
  ren->GetTiledSizeAndOrigin(&width, &height, &x0, &y0);

  // A hardware-selection render (picking, Select Points/Cells On): the selector
  // draws its ID colours with OpenGL as in any VTK renderer. With several
  // ranks the ID images must be z-composited before the selector reads them
  // back (inside its Render): a selector that calls
  // CompositeSelectionFramebuffer() from SavePixelBuffer() does that
  // (vtkSortLastHardwareSelector in the ParaView view).
  if (vtkHardwareSelector* selector = ren->GetSelector())
  {
    this->SelectionComposited = false;
    this->InSelectionRender = true; // CompositeSelectionFramebuffer acts only now
    this->NumberOfRenderedProps =
      selector->Render(ren, s->GetPropArray(), s->GetPropArrayCount());
    this->InSelectionRender = false;
    if (ranks > 1 && !this->SelectionComposited && rank == 0 && !this->WarnedSelection)
    {
      vtkWarningMacro("This hardware selector does not composite its ID passes over the ranks "
                      "(see CompositeSelectionFramebuffer); the selection sees rank 0's "
                      "geometry only.");
      this->WarnedSelection = true;
    }
    return;
  }

  // 0. Rank 0 draws the composite later: start a deferred OpenGL (llvmpipe)
  //    on the camera pass's clear now, so that it runs beside the rasterizer
  //    instead of when the composite is handed over. The other ranks' windows
  //    are never read in a normal frame (the view does not present them).
  if (rank == 0)
  {
    glFlush();
  }

  // 1. Rasterize this rank's geometry. A failure still leaves an empty image
  //    of the right size: the compositing below is collective.
  auto t0 = std::chrono::steady_clock::now();
  sortlast::BalanceStats balance;
  double balanceMs = 0;
  bool rastered = false;
  if (this->LoadBalancing && ranks > 1)
  {
    // Build this rank's scene, even out the triangles over the ranks
    // (collective: also when this rank's build failed), rasterize the share.
    sortlast::RasterScene scene;
    const bool built = in.Rasterizer->BuildScene(ren, width, height, scene);
    if (!built)
    {
      scene = sortlast::RasterScene();
      scene.Width = width;
      scene.Height = height;
    }
    const auto tb = std::chrono::steady_clock::now();
    vtkSortLastControllerCommunicator comm(controller);
    sortlast::TriangleSoup share;
    const bool balanced =
      sortlast::BalanceTriangles(comm, sortlast::FlattenScene(scene), share, &balance);
    balanceMs = MillisecondsSince(tb);
    if (!balanced)
    {
      vtkErrorMacro("Load balancing failed; this rank draws nothing this frame.");
      share.Clear();
    }
    sortlast::BalancedSceneStorage storage;
    rastered = built &&
      in.Rasterizer->RenderScene(sortlast::BuildBalancedScene(share, scene, storage), in.Image);
  }
  else
  {
    rastered = in.Rasterizer->Render(ren, width, height, in.Image);
    balance.TrianglesBefore = balance.TrianglesAfter = in.Rasterizer->GetNumberOfTriangles();
  }
  if (!rastered)
  {
    in.Image.Resize(width, height);
    const std::uint8_t none[4] = { 0, 0, 0, 0 };
    in.Image.Clear(none);
  }
  const double rasterMs = MillisecondsSince(t0) - balanceMs;
  const double triangles = static_cast<double>(in.Rasterizer->GetNumberOfTriangles());
  this->NumberOfRenderedProps = s->GetPropArrayCount();

  if (!this->RankImageDirectory.empty())
  {
    WritePNG(in.Image, this->RankImageDirectory + "/rank" + std::to_string(rank) + ".png");
  }

  // 2. Composite (collective on every rank, every frame). Bounded (sparse
  //    only): rank 0's composite comes with its rectangle, so the hand-over
  //    below scans only that; with the rasterizer's hint it costs nothing.
  in.Compositor->SetController(controller);
  in.Compositor->SetBoundedResult(true);
  const bool composited = in.Compositor->Composite(in.Image);
  if (!composited)
  {
    vtkErrorMacro("Compositing failed (ranks disagree on the image size?); frame not drawn.");
  }

  // 3. Statistics, gathered to rank 0 (also collective).
  constexpr int NumberOfStats = 20;
  vtkRenderWindow* window = ren->GetRenderWindow();
  const double mine[NumberOfStats] = { triangles, rasterMs, in.Compositor->GetCompositeTime(),
    static_cast<double>(in.Compositor->GetBytesSent()),
    static_cast<double>(in.Compositor->GetBytesReceived()),
    static_cast<double>(in.Compositor->GetMessagesSent()),
    static_cast<double>(balance.TrianglesBefore), balanceMs,
    static_cast<double>(balance.BytesSent),
    static_cast<double>(in.Rasterizer->GetNumberOfSkippedProps()),
    static_cast<double>(in.Rasterizer->GetNumberOfHiddenTriangles()),
    in.Rasterizer->GetDrawnInReverse() ? 1.0 : 0.0, in.Rasterizer->GetConvertTime(),
    in.Rasterizer->GetTransformTime(), in.Rasterizer->GetShadeTime(),
    in.Rasterizer->GetRasterTime(), window && window->GetSwapBuffers() ? 1.0 : 0.0,
    in.Rasterizer->GetDrawnSorted() ? 1.0 : 0.0,
    static_cast<double>(in.Rasterizer->GetNumberOfTiePixels()), startEpochMs };
  std::vector<double> all(NumberOfStats * ranks, 0.0);
  if (controller && ranks > 1)
  {
    controller->Gather(mine, all.data(), NumberOfStats, 0);
  }
  else
  {
    std::copy(mine, mine + NumberOfStats, all.begin());
  }
  for (int r = ranks - 1; r >= 0; --r)
  {
    all[NumberOfStats * r + NumberOfStats - 1] -= all[NumberOfStats - 1]; // relative to rank 0
  }

  // 4. The composite into rank 0's framebuffer: only its active rectangle is
  //    uploaded and drawn (the camera pass already cleared the rest to the
  //    background), so an empty or small composite costs little.
  const auto tp = std::chrono::steady_clock::now();
  sortlast::PixelRect active;
  int pushMethod = vtkSortLastCompositeDrawer::NONE;
  const char* pushDepth = "";
  if (rank == 0 && composited && width > 0 && height > 0)
  {
    if (!this->RankImageDirectory.empty())
    {
      in.Image.FillOutsideBounds(); // the whole image is written (bounded result)
      WritePNG(in.Image, this->RankImageDirectory + "/composite.png");
    }
    active = ActiveRect(in.Image);
    if (!in.Drawer->Draw(ren, x0, y0, in.Image, active))
    {
      vtkErrorMacro("Could not build the shader that draws the composite.");
    }
    pushMethod = in.Drawer->GetLastMethod();
    pushDepth = in.Drawer->GetLastDepthFormat();
  }
  const double pushMs = MillisecondsSince(tp);

  // 5. FrameStatistics as JSON (lists indexed by rank).
  std::ostringstream js;
  const char* names[NumberOfStats] = { "triangles", "raster_ms", "composite_ms", "bytes_sent",
    "bytes_received", "messages", "triangles_before", "balance_ms", "balance_bytes_sent",
    "skipped_props", "hidden_triangles", "reversed", "convert_ms", "transform_ms", "shade_ms",
    "fill_ms", "presented", "sorted", "tie_pixels", "start_offset_ms" };
  js << "{\"ranks\": " << ranks << ", \"rank\": " << rank
     << ", \"algorithm\": " << in.Compositor->GetAlgorithm()
     << ", \"algorithm_name\": \""
     << AlgorithmName(in.Compositor->GetAlgorithm())
     << "\", \"sparse\": " << (in.Compositor->GetSparse() ? "true" : "false")
     << ", \"synchronizer\": \"" << this->Synchronizer << "\""
     << ", \"shading\": " << in.Rasterizer->GetShadingMode() << ", \"width\": " << width
     << ", \"height\": " << height << ", \"composited\": " << (composited ? "true" : "false")
     << ", \"total_ms\": " << MillisecondsSince(frameStart) << ", \"push_ms\": " << pushMs
     << ", \"push_method\": \""
     << vtkSortLastCompositeDrawer::GetMethodName(pushMethod)
     << "\", \"push_depth\": \"" << pushDepth << "\""
     << ", \"active_rect\": [" << active.X0 << ", " << active.Y0 << ", "
     << active.X1 - active.X0 << ", " << active.Y1 - active.Y0 << "]";
  js << ", \"load_balancing\": " << (this->LoadBalancing ? "true" : "false");
  for (int k = 0; k < NumberOfStats; ++k)
  {
    js << ", \"" << names[k] << "\": [";
    for (int r = 0; r < ranks; ++r)
    {
      js << (r ? ", " : "") << all[NumberOfStats * r + k];
    }
    js << "]";
  }
  js << "}";
  this->FrameStatistics = js.str();
}

void vtkSortLastRenderPass::CompositeSelectionFramebuffer(vtkRenderer* ren, bool idDepth)
{
  vtkMultiProcessController* controller = this->Controller;
  // Only inside this pass's selection render, where every rank arrives once
  // per ID pass: a selector may save buffers at other times too.
  if (!this->InSelectionRender || !ren || !controller ||
    controller->GetNumberOfProcesses() <= 1)
  {
    return;
  }
  vtkInternals& in = *this->Internals;
  const int rank = controller->GetLocalProcessId();
  int width = 0, height = 0, x0 = 0, y0 = 0;
  ren->GetTiledSizeAndOrigin(&width, &height, &x0, &y0);
  in.Image.Resize(width, height);
  if (width > 0 && height > 0)
  {
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(x0, y0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, in.Image.Color.data());
    glReadPixels(x0, y0, width, height, GL_DEPTH_COMPONENT, GL_FLOAT, in.Image.Depth.data());
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    if (!idDepth)
    {
      // No usable depth (VTK draws a point selection's ID passes without
      // writing or clearing it). Points lie on this rank's surfaces, so give
      // each ID pixel the depth of this rank's own rasterized surface there:
      // the rank whose surface is nearest wins, as in a one-rank z-buffer.
      // Where this rank's surface does not cover the pixel (a point drawn at
      // a silhouette), just in front of the background. Both moved nearer by
      // P - rank ulps, so that two ranks' equal depths do not tie (the colour
      // tie rule would decide each ID pass on its own and mix ids and ranks).
      // Rasterized once per capture: at its first pass (the actor pass) or
      // when the size changed; the later ID passes share camera and geometry.
      vtkHardwareSelector* selector = ren->GetSelector();
      const bool firstPass =
        !selector || selector->GetCurrentPass() == vtkHardwareSelector::ACTOR_PASS;
      if ((firstPass || in.SurfaceDepth.Width != width || in.SurfaceDepth.Height != height) &&
        !in.Rasterizer->Render(ren, width, height, in.SurfaceDepth))
      {
        in.SurfaceDepth.Resize(width, height);
        const std::uint8_t none[4] = { 0, 0, 0, 0 };
        in.SurfaceDepth.Clear(none);
      }
      const std::uint32_t bias = static_cast<std::uint32_t>(controller->GetNumberOfProcesses() - rank);
      const unsigned char* c = in.Image.Color.data();
      const float* z = in.SurfaceDepth.Depth.data();
      float* d = in.Image.Depth.data();
      for (size_t i = 0, n = in.Image.Depth.size(); i < n; ++i, c += 4)
      {
        if (!(c[0] | c[1] | c[2]))
        {
          d[i] = 1.0f;
          continue;
        }
        // positive floats order like their bit patterns
        const float zi = (z[i] > 0.0f && z[i] < 1.0f) ? z[i] : 1.0f;
        std::uint32_t bits;
        std::memcpy(&bits, &zi, sizeof bits);
        bits = bits > bias ? bits - bias : 0;
        std::memcpy(&d[i], &bits, sizeof bits);
      }
    }
  }
  in.Compositor->SetController(controller);
  in.Compositor->SetBoundedResult(false); // the selector reads the whole buffers
  this->SelectionComposited = true;
  if (!in.Compositor->Composite(in.Image))
  {
    vtkErrorMacro("Compositing the selection buffers failed; the selection sees rank 0 only.");
    return;
  }
  // The selector's own ID pixels stay where the composite is uncovered,
  // depth included: keepDepthOutside.
  if (rank == 0 && width > 0 && height > 0 &&
    !in.Drawer->Draw(ren, x0, y0, in.Image, ActiveRect(in.Image), true))
  {
    vtkErrorMacro("Could not build the shader that draws the composite.");
  }
}

void vtkSortLastRenderPass::ReleaseGraphicsResources(vtkWindow* w)
{
  this->Internals->Drawer->ReleaseGraphicsResources(w);
}

void vtkSortLastRenderPass::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Controller: " << this->Controller << "\n";
  os << indent << "CompositingAlgorithm: " << this->Internals->Compositor->GetAlgorithm() << "\n";
  os << indent << "SparseCompositing: " << this->Internals->Compositor->GetSparse() << "\n";
  os << indent << "Shading: " << this->Internals->Rasterizer->GetShadingMode() << "\n";
  os << indent << "LoadBalancing: " << this->LoadBalancing << "\n";
  os << indent << "RankImageDirectory: " << this->RankImageDirectory << "\n";
  os << indent << "FrameStatistics: " << this->FrameStatistics << "\n";
}
