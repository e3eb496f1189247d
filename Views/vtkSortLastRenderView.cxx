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

  // Nobody looks at a satellite's window: the composite ends on rank 0 (and
  // goes to the client from there), and selection reads the back buffer. Its
  // swap only makes llvmpipe copy (and first clear) a frame no one sees:
  // ~7 ms of CPU per 1024^2 frame here, on cores rank 0 shares. Tile and
  // CAVE displays show the satellites' windows, so they keep the swap.
  vtkProcessModule* pm = vtkProcessModule::GetProcessModule();
  if (pm && pm->GetPartitionId() > 0 && !this->InTileDisplayMode() &&
    !this->InCaveDisplayMode() && this->GetRenderWindow())
  {
    this->GetRenderWindow()->SwapBuffersOff();
  }
}

vtkSortLastRenderView::~vtkSortLastRenderView()
{
  this->SortLastPass->Delete();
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
