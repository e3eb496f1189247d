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
//   [--sparse 0|1] [--algorithm 0|1|2] [--empty-root]
#include "vtkActor.h"
#include "vtkCamera.h"
#include "vtkCameraPass.h"
#include "vtkMPIController.h"
#include "vtkNew.h"
#include "vtkPolyDataMapper.h"
#include "vtkProperty.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkSortLastCompositor.h"
#include "vtkSortLastRenderPass.h"
#include "vtkSphereSource.h"
#include "vtkTesting.h"
#include "vtkWindowToImageFilter.h"

#include <cstdlib>
#include <cstring>
#include <iostream>
#include <string>

int main(int argc, char* argv[])
{
  vtkNew<vtkMPIController> controller;
  controller->Initialize(&argc, &argv);
  vtkMultiProcessController::SetGlobalController(controller);
  const int rank = controller->GetLocalProcessId();
  const int ranks = controller->GetNumberOfProcesses();

  std::string dataDir, tempDir, baselineDir;
  int algorithm = 0, sparse = 1;
  bool emptyRoot = false;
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
  }

  vtkNew<vtkRenderer> renderer;
  renderer->SetBackground(0.1, 0.2, 0.4);
  vtkNew<vtkRenderWindow> window;
  window->SetOffScreenRendering(1);
  window->SetMultiSamples(0);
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

  window->Render();
  window->Render(); // a second frame must give the same image (cached geometry)

  int result = 1;
  if (rank == 0)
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
