/**
 * @class   vtkSortLastRenderPass
 * @brief   distributed software sort-last rendering as a vtkRenderPass
 *
 * Every rank rasterizes its own visible opaque geometry in software
 * (vtkSortLastRasterizer: transform, trivial reject, clip, scanline z-buffer,
 * shading) into an RGBA8 + float32 depth image of the renderer's viewport;
 * vtkSortLastCompositor merges the ranks' images over the controller; rank 0
 * draws the composite, colour and depth, into the framebuffer currently bound,
 * where VTK and ParaView display and capture it. No OpenGL draws geometry.
 *
 * Use it as the delegate of a vtkCameraPass (the camera pass clears the
 * framebuffer to the renderer's background, gradient or texture included; the
 * composite is drawn over it only where something was rasterized).
 *
 * Collective: Render() must run on every rank of the controller for every frame,
 * with the same viewport size on all ranks (the compositor checks and fails on
 * every rank otherwise, without deadlock). A rank with nothing visible still
 * takes part and, with sparse compositing, sends almost nothing.
 *
 * Hardware selection (picking, Select Points/Cells On): the selector draws its
 * ID passes with OpenGL as in any VTK renderer, and with several ranks the ID
 * images are z-composited onto rank 0 before the selector reads them back
 * (CompositeSelectionFramebuffer, called by the selector), as IceT does for
 * the stock view.
 *
 * Not done here: translucent actors, volumes and 2D actors are not rasterized
 * (translucent ones are counted and reported); 2D overlays drawn by later
 * renderers/layers (text, orientation axes) appear over the composite as usual.
 *
 * FrameStatistics: after each frame, a JSON object on rank 0 (and the local
 * part on every rank) with ranks, algorithm, sparse, total_ms and per-rank
 * lists (triangles, raster_ms, composite_ms, bytes_sent, bytes_received,
 * messages, skipped_props: props not drawn, e.g. translucent ones;
 * hidden_triangles: dropped by the rasterizer's hierarchical z test;
 * reversed: 1 where the rasterizer drew in reverse order; sorted: 1 where
 * it drew its chunks nearest first, tie_pixels: the depth ties it then
 * redrew in submission order (vtkSortLastRasterizer::GetDrawnSorted); convert_ms,
 * transform_ms, shade_ms, fill_ms: the rasterizer's stages (see
 * vtkSortLastRasterizer: ConvertTime, TransformTime, ShadeTime, RasterTime);
 * presented: 1 where the rank's window swaps (presents) its frames;
 * start_offset_ms: when the rank began the frame, after rank 0, by the wall
 * clocks; a rank's composite_ms includes waiting for later starters); push_ms
 * (rank 0 handing the composite to OpenGL, vtkSortLastCompositeDrawer:
 * read-back of the background, upload, copy or draw call; a deferred OpenGL
 * such as llvmpipe may execute part of it later, at the window's flush),
 * push_method ("upload", "shader" or "none"), push_depth (the depth buffer
 * an upload wrote: "d24s8", "d24", "d32", "d32f"; "" otherwise) and
 * active_rect [x, y, w, h] (the part of the composite drawn: the bounding box
 * of its pixels with depth < 1; only that part is uploaded).
 */
#ifndef vtkSortLastRenderPass_h
#define vtkSortLastRenderPass_h

#include "SortLastRenderingModule.h"
#include "vtkRenderPass.h"

#include <memory>
#include <string>

class vtkMultiProcessController;
class vtkSortLastCompositeDrawer;
class vtkSortLastCompositor;
class vtkSortLastRasterizer;

class SORTLASTRENDERING_EXPORT vtkSortLastRenderPass : public vtkRenderPass
{
public:
  static vtkSortLastRenderPass* New();
  vtkTypeMacro(vtkSortLastRenderPass, vtkRenderPass);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  void Render(const vtkRenderState* s) override;
  void ReleaseGraphicsResources(vtkWindow* w) override;

  ///@{
  /// Ranks that composite together; default the global controller. Null or a
  /// single process: no communication.
  void SetController(vtkMultiProcessController*);
  vtkGetObjectMacro(Controller, vtkMultiProcessController);
  ///@}

  ///@{
  /// vtkSortLastCompositor::Algorithms (0 pairwise tree, 1 binary swap,
  /// 2 dynamic pairing, 3 direct send). Default 0.
  void SetCompositingAlgorithm(int);
  int GetCompositingAlgorithm();
  ///@}

  ///@{
  /// Sort-last-sparse (active pixels only) instead of full images. Default on.
  void SetSparseCompositing(bool);
  bool GetSparseCompositing();
  ///@}

  ///@{
  /// vtkSortLastRasterizer::ShadingModes (0 flat, 1 Gouraud, 2 Phong). Default 1.
  void SetShading(int);
  int GetShading();
  ///@}

  ///@{
  /// Load balancing, the seed's distributed triangle buffer: before
  /// rasterizing, every rank's triangles are spread so each rank holds
  /// floor/ceil of total/P of them (Core/slTriangleBalance.h), in their
  /// global order. Costs the triangle exchange every frame; pays when ranks
  /// hold very unequal shares. Default off. FrameStatistics then reports
  /// triangles per rank after balancing, and triangles_before,
  /// balance_ms, balance_bytes_sent per rank.
  vtkSetMacro(LoadBalancing, bool);
  vtkGetMacro(LoadBalancing, bool);
  vtkBooleanMacro(LoadBalancing, bool);
  ///@}

  ///@{
  /// Rasterizer threads per rank, 0 = all cores. Default 0.
  void SetNumberOfThreads(int);
  int GetNumberOfThreads();
  ///@}

  ///@{
  /// When set, every frame writes each rank's local image to
  /// <dir>/rank<R>.png and the composite to <dir>/composite.png (rank 0).
  /// Empty (default): nothing is written.
  vtkSetStdStringFromCharMacro(RankImageDirectory);
  vtkGetCharFromStdStringMacro(RankImageDirectory);
  ///@}

  ///@{
  /// Free text copied into FrameStatistics as "synchronizer": the view says
  /// there which synchronizer (never IceT's) runs the frames around the pass.
  vtkSetStdStringFromCharMacro(Synchronizer);
  vtkGetCharFromStdStringMacro(Synchronizer);
  ///@}

  /// JSON statistics of the last frame (complete on rank 0). See class doc.
  const char* GetFrameStatistics() { return this->FrameStatistics.c_str(); }

  /// Replaces the statistics with those of the ranks that really rendered
  /// the frame: in client-server mode the client's pass draws nothing and
  /// the server root's statistics arrive with the image.
  void SetRemoteFrameStatistics(const std::string& json) { this->FrameStatistics = json; }

  /// During a hardware-selection pass, before the selector reads the
  /// framebuffer back: reads this rank's ID colours and depth from OpenGL,
  /// z-composites them over the ranks and draws the result on rank 0.
  /// Collective; nothing to do on one rank or outside this pass's selection
  /// render. Call it from the selector's
  /// SavePixelBuffer() (vtkSortLastHardwareSelector does). idDepth false:
  /// the ID passes carry no depth (point selection); each rank's ID pixels
  /// then take the depth of its own rasterized surface (one extra raster per
  /// selection, at its actor pass).
  void CompositeSelectionFramebuffer(vtkRenderer* ren, bool idDepth = true);

  /// The rasterizer, compositor and the drawer that hands the composite to
  /// OpenGL, for settings not forwarded here.
  vtkSortLastRasterizer* GetRasterizer();
  vtkSortLastCompositor* GetCompositor();
  vtkSortLastCompositeDrawer* GetCompositeDrawer();

protected:

  vtkSortLastRenderPass();
  ~vtkSortLastRenderPass() override;

  vtkMultiProcessController* Controller = nullptr;
  bool LoadBalancing = false;
  std::string RankImageDirectory;
  std::string FrameStatistics = "{}";
  std::string Synchronizer;
  bool WarnedSelection = false;
  bool SelectionComposited = false;
  bool InSelectionRender = false;

private:
  vtkSortLastRenderPass(const vtkSortLastRenderPass&) = delete;
  void operator=(const vtkSortLastRenderPass&) = delete;

  struct vtkInternals;
  std::unique_ptr<vtkInternals> Internals;
};

#endif
