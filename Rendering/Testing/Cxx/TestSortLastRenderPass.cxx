// vtkSortLastRenderPass in plain VTK over vtkMPIController, at any rank count.
//
// Sixteen spheres of four colours on a grid; rank r owns the spheres with
// index % P == r (so some ranks own nothing when P > 16 would hold; here rank
// counts 1..4 and 7 all own something, and the far-away spheres test
// depth). Every rank renders with the same camera; rank 0 compares the
// composite against one baseline image, the same for every P, so the test
// also shows the image does not change with the rank count.
//
// Arguments (from sortlast_add_cxx_test): -D <data> -T <temp> -V <baseline dir>
//   [--sparse 0|1] [--algorithm 0|1|2] [--empty-root] [--draw-methods [--stencil]]
//
// --draw-methods: over a gradient and over a solid background, the composite
// drawn into the framebuffer by vtkSortLastCompositeDrawer's UPLOAD (the
// default here) must give the same colour bytes as its SHADER method (the
// reference: a quad that discards uncovered pixels), depth within 2^-24, and
// the gradient must survive where nothing was drawn. The window has 32-bit
// depth, or with --stencil 24-bit depth + stencil (the upload's two packings;
// FrameStatistics' push_depth must name the one expected).
#include "vtkActor.h"
#include "vtkCamera.h"
#include "vtkCameraPass.h"
#include "vtkImageData.h"
#include "vtkMPIController.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkPolyDataMapper.h"
#include "vtkProperty.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkSortLastCompositeDrawer.h"
#include "vtkSortLastCompositor.h"
#include "vtkSortLastRenderPass.h"
#include "vtkSphereSource.h"
#include "vtkTesting.h"
#include "vtkUnsignedCharArray.h"
#include "vtkWindowToImageFilter.h"

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

// --draw-methods: renders (collectively) with UPLOAD, then SHADER, over a
// gradient and over a solid background; 0 on rank 0 if they agree.
int CheckDrawMethods(vtkRenderWindow* window, vtkRenderer* renderer,
  vtkSortLastRenderPass* pass, int rank, const std::string& depthFormat)
{
  int result = 0;
  // Every rank renders (collective); rank 0 owns the framebuffer checked.
  auto capture = [&](std::vector<unsigned char>& rgba, std::vector<float>& z) {
    window->Render();
    if (rank != 0)
    {
      return;
    }
    vtkNew<vtkWindowToImageFilter> grab;
    grab->SetInput(window);
    grab->ShouldRerenderOff();
    grab->ReadFrontBufferOff();
    grab->SetInputBufferTypeToRGBA();
    grab->Update();
    auto* c = vtkUnsignedCharArray::SafeDownCast(grab->GetOutput()->GetPointData()->GetScalars());
    rgba.assign(c->GetPointer(0), c->GetPointer(0) + c->GetNumberOfValues());
    const int* size = window->GetSize();
    z.resize(static_cast<size_t>(size[0]) * size[1]);
    window->GetZbufferData(0, 0, size[0] - 1, size[1] - 1, z.data());
  };
  // Gradient first (UPLOAD reads the rectangle back), then solid (it reads
  // one pixel of the clear).
  for (const bool gradient : { true, false })
  {
    renderer->SetGradientBackground(gradient);
    pass->GetCompositeDrawer()->SetMethod(vtkSortLastCompositeDrawer::AUTOMATIC);
    std::vector<unsigned char> upload, shader;
    std::vector<float> zUpload, zShader;
    capture(upload, zUpload);
    const std::string statistics = pass->GetFrameStatistics();
    pass->GetCompositeDrawer()->SetMethod(vtkSortLastCompositeDrawer::SHADER);
    capture(shader, zShader);
    if (rank != 0)
    {
      continue;
    }
    const std::string shaderStatistics = pass->GetFrameStatistics();
    if (statistics.find("\"push_method\": \"upload\", \"push_depth\": \"" + depthFormat + "\"") ==
        std::string::npos ||
      shaderStatistics.find("\"push_method\": \"shader\", \"push_depth\": \"\"") == std::string::npos)
    {
      std::cout << "FAIL: expected the upload into depth " << depthFormat
                << ", then the shader method: " << statistics << "\n"
                << shaderStatistics << std::endl;
      result = 1;
    }
    size_t colourDiff = 0, depthDiff = 0, covered = 0, redder = 0;
    for (size_t i = 0; i < zShader.size(); ++i)
    {
      colourDiff += std::memcmp(&upload[4 * i], &shader[4 * i], 4) != 0;
      depthDiff += std::fabs(zUpload[i] - zShader[i]) > 1.0f / 16777215.0f;
      covered += zShader[i] < 1.0f;
      // the solid colour's red is 0.1: uncovered pixels redder than that
      // are the gradient's, which UPLOAD read back and kept
      redder += zShader[i] >= 1.0f && upload[4 * i] > 0.2 * 255;
    }
    std::cout << (gradient ? "gradient" : "solid") << " background: " << covered
              << " covered pixels of " << zShader.size() << ", " << redder
              << " uncovered with red > 0.2; upload vs shader: " << colourDiff
              << " colours differ, " << depthDiff << " depths differ by more than 2^-24"
              << std::endl;
    if (colourDiff || depthDiff || covered < zShader.size() / 10 ||
      (gradient ? redder < zShader.size() / 10 : redder != 0))
    {
      std::cout << "FAIL: the two methods disagree or the scene is not what the test expects"
                << std::endl;
      result = 1;
    }
  }
  return result;
}

int main(int argc, char* argv[])
{
  vtkNew<vtkMPIController> controller;
  controller->Initialize(&argc, &argv);
  vtkMultiProcessController::SetGlobalController(controller);
  const int rank = controller->GetLocalProcessId();
  const int ranks = controller->GetNumberOfProcesses();

  std::string dataDir, tempDir, baselineDir;
  int algorithm = 0, sparse = 1;
  bool emptyRoot = false, drawMethods = false, stencil = false;
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    if (a == "-D" && i + 1 < argc)
      dataDir = argv[++i];
    else if (a == "-T" && i + 1 < argc)
      tempDir = argv[++i];
    else if (a == "-V" && i + 1 < argc)
      baselineDir = argv[++i];
    else if (a == "--algorithm" && i + 1 < argc)
      algorithm = std::atoi(argv[++i]);
    else if (a == "--sparse" && i + 1 < argc)
      sparse = std::atoi(argv[++i]);
    else if (a == "--empty-root")
      emptyRoot = true;
    else if (a == "--draw-methods")
      drawMethods = true;
    else if (a == "--stencil")
      stencil = true;
  }

  vtkNew<vtkRenderer> renderer;
  renderer->SetBackground(0.1, 0.2, 0.4);
  vtkNew<vtkRenderWindow> window;
  window->SetOffScreenRendering(1);
  window->SetMultiSamples(0);
  window->SetStencilCapable(stencil ? 1 : 0); // 24-bit depth + stencil, else 32-bit depth
  window->SetSize(300, 240);
  window->AddRenderer(renderer);

  const double colours[4][3] = { { 0.9, 0.3, 0.2 }, { 0.2, 0.8, 0.3 }, { 0.3, 0.4, 0.95 },
    { 0.9, 0.85, 0.2 } };
  vtkNew<vtkSphereSource> sphere;
  sphere->SetThetaResolution(24);
  sphere->SetPhiResolution(16);
  int owners = 0;
  for (int i = 0; i < 16; ++i)
  {
    const int owner = emptyRoot && ranks > 1 ? 1 + i % (ranks - 1) : i % ranks;
    if (owner != rank)
    {
      continue;
    }
    ++owners;
    vtkNew<vtkPolyDataMapper> mapper;
    mapper->SetInputConnection(sphere->GetOutputPort());
    vtkNew<vtkActor> actor;
    actor->SetMapper(mapper);
    actor->SetPosition(i % 4 - 1.5, i / 4 - 1.5, (i % 3) * -0.6);
    actor->SetScale(0.9 + 0.15 * (i % 3));
    actor->GetProperty()->SetColor(colours[i % 4][0], colours[i % 4][1], colours[i % 4][2]);
    actor->GetProperty()->SetSpecular(0.3);
    actor->GetProperty()->SetSpecularPower(20);
    renderer->AddActor(actor);
  }

  vtkCamera* camera = renderer->GetActiveCamera();
  camera->SetPosition(1.0, -2.0, 9.0);
  camera->SetFocalPoint(0.0, 0.0, -0.5);
  camera->SetViewUp(0, 1, 0);
  camera->SetViewAngle(40);
  camera->SetClippingRange(4.0, 16.0);

  vtkNew<vtkSortLastRenderPass> pass;
  pass->SetController(controller);
  pass->SetCompositingAlgorithm(algorithm);
  pass->SetSparseCompositing(sparse != 0);
  vtkNew<vtkCameraPass> cameraPass;
  cameraPass->SetDelegatePass(pass);
  renderer->SetPass(cameraPass);

  if (drawMethods)
  {
    renderer->SetBackground2(0.7, 0.6, 0.3); // CheckDrawMethods turns the gradient on and off
  }
  window->Render();
  window->Render(); // a second frame must give the same image (cached geometry)
  int result = 1;
  if (drawMethods)
  {
    result = CheckDrawMethods(window, renderer, pass, rank, stencil ? "d24s8" : "d32");
  }
  else if (rank == 0)
  {
    std::cout << "FrameStatistics: " << pass->GetFrameStatistics() << std::endl;
    vtkNew<vtkTesting> testing;
    testing->AddArgument("-T");
    testing->AddArgument(tempDir.c_str());
    testing->AddArgument("-V");
    testing->AddArgument((baselineDir + "/TestSortLastRenderPass.png").c_str());
    // Capture without re-rendering: a render on rank 0 alone would wait
    // forever for the other ranks in the (collective) compositing.
    vtkNew<vtkWindowToImageFilter> capture;
    capture->SetInput(window);
    capture->ShouldRerenderOff();
    capture->ReadFrontBufferOff();
    // Threshold as VTK's tests use; the image itself is deterministic.
    result = testing->RegressionTest(capture, 10) == vtkTesting::PASSED ? 0 : 1;
    if (owners != 0 && emptyRoot)
    {
      std::cout << "root was meant to be empty" << std::endl;
      result = 1;
    }
  }
  controller->Broadcast(&result, 1, 0);
  vtkMultiProcessController::SetGlobalController(nullptr);
  controller->Finalize();
  return result;
}
