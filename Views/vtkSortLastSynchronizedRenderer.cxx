#include "vtkSortLastSynchronizedRenderer.h"

#include "vtkCameraPass.h"
#include "vtkImageProcessingPass.h"
#include "vtkMultiProcessController.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkOpenGLRenderer.h"
#include "vtkSortLastClientServerSynchronizedRenderers.h"
#include "vtkPVSession.h"
#include "vtkProcessModule.h"
#include "vtkSortLastRenderPass.h"
#include "vtkSynchronizedRenderers.h"

vtkStandardNewMacro(vtkSortLastSynchronizedRenderer);

void vtkSortLastSynchronizedRenderer::SetSortLastPass(vtkSortLastRenderPass* pass)
{
  vtkSetObjectBodyMacro(SortLastPass, vtkSortLastRenderPass, pass);
  if (auto cs = vtkSortLastClientServerSynchronizedRenderers::SafeDownCast(this->CSSynchronizer))
  {
    cs->SetSortLastPass(pass);
  }
  this->SetupPasses();
}

vtkSortLastSynchronizedRenderer::vtkSortLastSynchronizedRenderer()
{
  this->DisableIceT = true;
}

vtkSortLastSynchronizedRenderer::~vtkSortLastSynchronizedRenderer()
{
  this->SetSortLastPass(nullptr);
}

void vtkSortLastSynchronizedRenderer::InitializeWithoutIceT(vtkPVSession* session)
{
  if (!session || this->CSSynchronizer || this->ParallelSynchronizer)
  {
    vtkErrorMacro("InitializeWithoutIceT needs a session and may be called only once.");
    return;
  }
  vtkProcessModule* pm = vtkProcessModule::GetProcessModule();
  switch (vtkProcessModule::GetProcessType())
  {
    case vtkProcessModule::PROCESS_CLIENT:
      if (auto cs = session->GetController(vtkPVSession::RENDER_SERVER_ROOT))
      {
        // The server's composite comes back LZ4-compressed and is drawn here.
        this->CSSynchronizer = vtkSortLastClientServerSynchronizedRenderers::New();
        this->CSSynchronizer->WriteBackImagesOn();
        // The server's image has a transparent background; put ours under it.
        this->CSSynchronizer->FixBackgroundOn();
        this->CSSynchronizer->SetRootProcessId(0);
        this->CSSynchronizer->SetParallelController(cs);
      }
      break;

    case vtkProcessModule::PROCESS_SERVER:
    case vtkProcessModule::PROCESS_RENDER_SERVER:
    case vtkProcessModule::PROCESS_BATCH:
      if (pm->GetNumberOfLocalPartitions() > 1)
      {
        // Camera/viewport sync and write-back only: its Master/SlaveEndRender
        // composite nothing. The pass has composited by then.
        this->ParallelSynchronizer = vtkSynchronizedRenderers::New();
        this->ParallelSynchronizer->SetParallelController(pm->GetGlobalController());
        this->ParallelSynchronizer->SetRootProcessId(0);
        const bool batchRoot =
          vtkProcessModule::GetProcessType() == vtkProcessModule::PROCESS_BATCH &&
          pm->GetPartitionId() == 0;
        // The pvbatch root's own clear draws the real background (gradient,
        // texture) and the pass draws only the composite's covered pixels
        // over it, so no background fix-up: the root then captures and pushes
        // back an image only to scale up a reduced one (ImageReductionFactor
        // > 1), not every frame (a full read + redraw: ~8 ms at 1024^2 here).
        // Elsewhere ranks render on transparent black for the client-server
        // hand-over, as before.
        this->ParallelSynchronizer->SetFixBackground(!batchRoot);
        this->ParallelSynchronizer->SetWriteBackImages(batchRoot);
      }
      if (auto client = session->GetController(vtkPVSession::CLIENT))
      {
        this->CSSynchronizer = vtkSortLastClientServerSynchronizedRenderers::New();
        this->CSSynchronizer->WriteBackImagesOff();
        this->CSSynchronizer->SetRootProcessId(1);
        this->CSSynchronizer->SetParallelController(client);
        this->CSSynchronizer->FixBackgroundOn();
        if (this->ParallelSynchronizer)
        {
          // Ship what the parallel synchronizer captured: the composite.
          this->CSSynchronizer->SetCaptureDelegate(this->ParallelSynchronizer);
          this->ParallelSynchronizer->AutomaticEventHandlingOff();
        }
      }
      break;

    default:
      break;
  }
}

void vtkSortLastSynchronizedRenderer::SetupPasses()
{
  if (!this->Renderer)
  {
    return;
  }
  vtkNew<vtkCameraPass> cameraPass;
  cameraPass->SetDelegatePass(this->SortLastPass);
  if (this->ImageProcessingPass)
  {
    this->Renderer->SetPass(this->ImageProcessingPass);
    this->ImageProcessingPass->SetDelegatePass(cameraPass);
  }
  else
  {
    this->Renderer->SetPass(cameraPass);
  }
}

const char* vtkSortLastSynchronizedRenderer::GetParallelSynchronizerClassName()
{
  return this->ParallelSynchronizer ? this->ParallelSynchronizer->GetClassName() : "none";
}

void vtkSortLastSynchronizedRenderer::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "ParallelSynchronizer: " << this->GetParallelSynchronizerClassName() << "\n";
  os << indent << "SortLastPass: " << this->SortLastPass << "\n";
}
