/**
 * @class   vtkSortLastClientServerSynchronizedRenderers
 * @brief   ships the server's composite to the client, and its statistics
 *
 * ParaView's client-server image delivery (LZ4-compressed image from the
 * server root to the client, every remote frame), plus one small message
 * after the image: the server root's FrameStatistics JSON, so the client-side
 * view answers FrameStatistics with the numbers of the ranks that rendered.
 * Both sides make the extra exchange in the same frames as the image, so
 * they cannot get out of step.
 */
#ifndef vtkSortLastClientServerSynchronizedRenderers_h
#define vtkSortLastClientServerSynchronizedRenderers_h

#include "SortLastViewsModule.h"
#include "vtkPVClientServerSynchronizedRenderers.h"
#include "vtkWeakPointer.h"

class vtkSortLastRenderPass;

class SORTLASTVIEWS_EXPORT vtkSortLastClientServerSynchronizedRenderers
  : public vtkPVClientServerSynchronizedRenderers
{
public:
  static vtkSortLastClientServerSynchronizedRenderers* New();
  vtkTypeMacro(vtkSortLastClientServerSynchronizedRenderers, vtkPVClientServerSynchronizedRenderers);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /// The pass whose statistics are sent (server) or replaced (client).
  void SetSortLastPass(vtkSortLastRenderPass* pass);

  /// Tag of the statistics message on the client-server socket.
  enum
  {
    FRAME_STATISTICS_TAG = 0x5a17
  };

protected:
  vtkSortLastClientServerSynchronizedRenderers() = default;
  ~vtkSortLastClientServerSynchronizedRenderers() override = default;

  void MasterEndRender() override;
  void SlaveEndRender() override;

  vtkWeakPointer<vtkSortLastRenderPass> Pass;

private:
  vtkSortLastClientServerSynchronizedRenderers(
    const vtkSortLastClientServerSynchronizedRenderers&) = delete;
  void operator=(const vtkSortLastClientServerSynchronizedRenderers&) = delete;
};

#endif
