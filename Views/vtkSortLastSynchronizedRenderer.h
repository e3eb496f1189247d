/**
 * @class   vtkSortLastSynchronizedRenderer
 * @brief   vtkPVSynchronizedRenderer without IceT: SortLast does the compositing
 *
 * ParaView's vtkPVSynchronizedRenderer picks IceT (or VTK's tree compositer)
 * whenever there is more than one rank. This subclass keeps everything else
 * it does (camera, viewport and image-reduction sync from rank 0 to the
 * others, write-back of the image on the pvbatch root, capture of the
 * server's image for the client, LZ4 image delivery) but uses plain
 * vtkSynchronizedRenderers for the parallel part, which composite nothing:
 * the vtkSortLastRenderPass set here, behind a vtkCameraPass, rasterizes and
 * composites every frame on every rank.
 *
 * Not supported: tile-display and CAVE modes, FXAA, and replacing the render
 * pass through SetRenderPass (SSAO, value passes, ray tracing); the SortLast
 * pass always renders. An image-processing pass (e.g. EDL) is kept in front.
 */
#ifndef vtkSortLastSynchronizedRenderer_h
#define vtkSortLastSynchronizedRenderer_h

#include "SortLastViewsModule.h"
#include "vtkPVSynchronizedRenderer.h"

class vtkSortLastRenderPass;

class SORTLASTVIEWS_EXPORT vtkSortLastSynchronizedRenderer : public vtkPVSynchronizedRenderer
{
public:
  static vtkSortLastSynchronizedRenderer* New();
  vtkTypeMacro(vtkSortLastSynchronizedRenderer, vtkPVSynchronizedRenderer);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /// Sets up the client-server and parallel synchronizers for this process
  /// (use instead of vtkPVSynchronizedRenderer::Initialize; call once).
  void InitializeWithoutIceT(vtkPVSession* session);

  ///@{
  /// The pass that renders every frame. Call after InitializeWithoutIceT.
  void SetSortLastPass(vtkSortLastRenderPass*);
  vtkGetObjectMacro(SortLastPass, vtkSortLastRenderPass);
  ///@}

  /// Class name of the parallel synchronizer ("none" with one rank): lets a
  /// test check that no IceT synchronizer is in this view's path.
  const char* GetParallelSynchronizerClassName();

protected:
  vtkSortLastSynchronizedRenderer();
  ~vtkSortLastSynchronizedRenderer() override;

  void SetupPasses() override;

  vtkSortLastRenderPass* SortLastPass = nullptr;

private:
  vtkSortLastSynchronizedRenderer(const vtkSortLastSynchronizedRenderer&) = delete;
  void operator=(const vtkSortLastSynchronizedRenderer&) = delete;
};

#endif
