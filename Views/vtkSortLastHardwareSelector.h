/**
 * @class   vtkSortLastHardwareSelector
 * @brief   ParaView's hardware selector for the SortLast view: ID passes composited over ranks
 *
 * vtkHardwareSelector renders each ID pass (actor, process, cell/point ids)
 * with OpenGL on every rank and reads the framebuffer back in
 * SavePixelBuffer(). With IceT the stock view's framebuffer on rank 0 already
 * holds every rank's nearest IDs at that moment; here SavePixelBuffer() first
 * has the SortLast pass z-composite the ranks' ID images onto rank 0
 * (collective: every rank saves every pass), then reads them as usual. The
 * owning rank of a pixel is the composited process pass, not the data's
 * vtkProcessId array (UseProcessIdFromData off: geometry never moves here).
 *
 * Not done here: anything but the compositing; selection logic is ParaView's.
 */
#ifndef vtkSortLastHardwareSelector_h
#define vtkSortLastHardwareSelector_h

#include "SortLastViewsModule.h"
#include "vtkPVHardwareSelector.h"

class vtkSortLastRenderPass;

class SORTLASTVIEWS_EXPORT vtkSortLastHardwareSelector : public vtkPVHardwareSelector
{
public:
  static vtkSortLastHardwareSelector* New();
  vtkTypeMacro(vtkSortLastHardwareSelector, vtkPVHardwareSelector);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /// The pass that composites the ID images (not reference counted: the view
  /// owns both).
  void SetSortLastPass(vtkSortLastRenderPass* pass) { this->SortLastPass = pass; }

  void SavePixelBuffer(int passNo) override;

protected:
  vtkSortLastHardwareSelector();
  ~vtkSortLastHardwareSelector() override = default;

  vtkSortLastRenderPass* SortLastPass = nullptr;

private:
  vtkSortLastHardwareSelector(const vtkSortLastHardwareSelector&) = delete;
  void operator=(const vtkSortLastHardwareSelector&) = delete;
};

#endif
