#include "vtkSortLastRenderView.h"

#include "vtkObjectFactory.h"
#include "vtkProcessModule.h"
#include "vtkRenderWindow.h"
#include "vtkRenderViewBase.h"
#include "vtkRenderer.h"
#include "vtkSortLastHardwareSelector.h"
#include "vtkSortLastRenderPass.h"
#include "vtkSortLastSynchronizedRenderer.h"

vtkStandardNewMacro(vtkSortLastRenderView);

vtkSortLastRenderView::vtkSortLastRenderView()
{
  this->SortLastPass = vtkSortLastRenderPass::New();

  // vtkPVRenderView's constructor has already made a vtkPVSynchronizedRenderer
  // (with IceT on more than one rank). Its Initialize() runs in that
  // constructor, too early for a subclass to change; so replace the whole
  // object, on every rank alike (this constructor runs on all of them).
  // Detach the old one first: IceT's synchronizer resets the renderer's pass
  // and observers when it lets go of the renderer.
  this->SynchronizedRenderers->SetRenderer(nullptr);
  this->SynchronizedRenderers->Delete();
  vtkSortLastSynchronizedRenderer* sync = vtkSortLastSynchronizedRenderer::New();
  sync->InitializeWithoutIceT(this->GetSession());
  sync->SetSortLastPass(this->SortLastPass);
  sync->SetRenderer(this->RenderView->GetRenderer());
  this->SynchronizedRenderers = sync;
  this->SortLastPass->SetSynchronizer(sync->GetParallelSynchronizerClassName());

  // The selector composites its ID passes through the SortLast pass.
  vtkSortLastHardwareSelector* selector = vtkSortLastHardwareSelector::New();
  selector->SetView(this);
  selector->SetSortLastPass(this->SortLastPass);
  this->Selector->Delete();
  this->Selector = selector;

  this->RemoteRenderingThreshold = 0.0;
  this->UseFXAA = false;
}

vtkSortLastRenderView::~vtkSortLastRenderView()
{
  this->SortLastPass->Delete();
}

bool vtkSortLastRenderView::NeedsSwap()
{
  vtkRenderWindow* win = this->GetRenderWindow();
  if (!win || this->InTileDisplayMode() || this->InCaveDisplayMode())
  {
    return true; // those show every rank's window
  }
  vtkProcessModule* pm = vtkProcessModule::GetProcessModule();
  if (vtkProcessModule::GetProcessType() == vtkProcessModule::PROCESS_CLIENT)
  {
    return true; // the GUI's or pvpython's own window
  }
  if (pm && pm->GetPartitionId() > 0)
  {
    return false; // a satellite: the composite is on rank 0
  }
  // The pvbatch / pvserver root: captured from the back buffer (screenshots,
  // the image sent to the client); only a window on screen is presented.
  return !win->GetOffScreenRendering() && win->GetShowWindow();
}

void vtkSortLastRenderView::Render(bool interactive, bool skip_rendering)
{
  // Presenting a frame nobody sees made llvmpipe clear and copy it each
  // time: ~7 ms CPU per 1024^2 frame here, on cores the ranks share.
  if (vtkRenderWindow* win = this->GetRenderWindow())
  {
    win->SetSwapBuffers(this->NeedsSwap() ? 1 : 0);
  }
  this->Superclass::Render(interactive, skip_rendering);
}

void vtkSortLastRenderView::SetRemoteRenderingThreshold(double)
{
  this->Superclass::SetRemoteRenderingThreshold(0.0);
}

void vtkSortLastRenderView::Update()
{
  this->Superclass::Update();
  // Representations ask for ordered compositing when they are translucent
  // (opacity, RGBA colours with MapScalars off); the sort-last z-composite
  // needs no rank order, and the translucent parts are not drawn anyway.
  this->NeedsOrderedCompositing = false;
}

void vtkSortLastRenderView::SetUseFXAA(bool)
{
  this->Superclass::SetUseFXAA(false);
}

void vtkSortLastRenderView::SetCompositingAlgorithm(int a)
{
  this->SortLastPass->SetCompositingAlgorithm(a);
}

void vtkSortLastRenderView::SetSparseCompositing(bool s)
{
  this->SortLastPass->SetSparseCompositing(s);
}

void vtkSortLastRenderView::SetShading(int s)
{
  this->SortLastPass->SetShading(s);
}

void vtkSortLastRenderView::SetLoadBalancing(bool b)
{
  this->SortLastPass->SetLoadBalancing(b);
}

void vtkSortLastRenderView::SetNumberOfRasterizerThreads(int n)
{
  this->SortLastPass->SetNumberOfThreads(n);
}

void vtkSortLastRenderView::SetRankImageDirectory(const char* d)
{
  this->SortLastPass->SetRankImageDirectory(d ? d : "");
}

const char* vtkSortLastRenderView::GetFrameStatistics()
{
  return this->SortLastPass->GetFrameStatistics();
}

const char* vtkSortLastRenderView::GetParallelSynchronizerClassName()
{
  return static_cast<vtkSortLastSynchronizedRenderer*>(this->SynchronizedRenderers)
    ->GetParallelSynchronizerClassName();
}

void vtkSortLastRenderView::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "SortLastPass: " << this->SortLastPass << "\n";
}
