/**
 * @class   vtkSortLastRenderView
 * @brief   ParaView render view rendered by SortLast instead of OpenGL + IceT
 *
 * A vtkPVRenderView whose composited renderer is drawn by
 * vtkSortLastRenderPass on every rank: software rasterization of each rank's
 * own geometry, then SortLast's z-compositor. Its vtkPVSynchronizedRenderer is
 * a vtkSortLastSynchronizedRenderer, so IceT takes no part in this view's
 * frames; other views keep theirs.
 *
 * Rendering always happens where the data is (RemoteRenderThreshold is held
 * at 0): in client-server mode the server ranks render and the composite is
 * delivered to the client as an image, whatever the geometry size.
 *
 * No FXAA (held off, see SetUseFXAA): images do not depend on the rank count.
 *
 * Windows nobody sees are not presented (no swap): satellites' windows, and
 * an offscreen pvbatch / pvserver root's, whose images are read from the
 * back buffer (screenshots, the image sent to the client). Clients, windows
 * on screen and tile / CAVE displays swap as usual.
 *
 * Translucent geometry is not drawn (counted in the rasterizer); volumes are
 * not drawn. 2D overlays (text, orientation axes, scalar bars) are drawn by
 * ParaView's own overlay renderers over the composite.
 */
#ifndef vtkSortLastRenderView_h
#define vtkSortLastRenderView_h

#include "SortLastViewsModule.h"
#include "vtkPVRenderView.h"

class vtkSortLastRenderPass;

class SORTLASTVIEWS_EXPORT vtkSortLastRenderView : public vtkPVRenderView
{
public:
  static vtkSortLastRenderView* New();
  vtkTypeMacro(vtkSortLastRenderView, vtkPVRenderView);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  ///@{
  /// Forwarded to vtkSortLastRenderPass (see there).
  void SetCompositingAlgorithm(int);
  void SetSparseCompositing(bool);
  void SetShading(int);
  void SetLoadBalancing(bool);
  void SetNumberOfRasterizerThreads(int);
  void SetRankImageDirectory(const char*);
  ///@}

  /// JSON statistics of the last frame (complete on the root rank).
  const char* GetFrameStatistics();

  /// "none" or the class of the parallel synchronizer in this view's path
  /// (never an IceT class).
  const char* GetParallelSynchronizerClassName();

  /// Held at 0: this view always renders on the ranks that hold the data.
  void SetRemoteRenderingThreshold(double) override;

  /// After the stock update, turns ordered compositing off: this view draws
  /// translucent geometry not at all, so ParaView must not redistribute the
  /// data (a k-d tree exchange every update) to order ranks for blending.
  void Update() override;

  /// Held off: FXAA would smooth the composite on the root only when more
  /// than one rank renders, so the image would change with the rank count.
  void SetUseFXAA(bool) override;

  vtkSortLastRenderPass* GetSortLastPass() { return this->SortLastPass; }

protected:
  vtkSortLastRenderView();
  ~vtkSortLastRenderView() override;

  /// Sets the window's SwapBuffers from NeedsSwap() before each frame.
  void Render(bool interactive, bool skip_rendering) override;

  /// Whether this process's window is ever shown: false on satellites and on
  /// an offscreen pvbatch / pvserver root (their images are read from the
  /// back buffer); true on clients and in tile / CAVE display mode.
  bool NeedsSwap();

  vtkSortLastRenderPass* SortLastPass;

private:
  vtkSortLastRenderView(const vtkSortLastRenderView&) = delete;
  void operator=(const vtkSortLastRenderView&) = delete;
};

#endif
