/**
 * @class   vtkSortLastCompositor
 * @brief   z-composites every rank's RGBA8 + float32 depth image onto rank 0
 *
 * The VTK face of the compositor core (Core/slCompositor.h): runs one of the
 * core's algorithms over a vtkMultiProcessController.
 *
 * Composite() is COLLECTIVE over the controller: every rank calls it every
 * frame with its own image (sortlast::ImageRGBAZ, Core/slImage.h: rows bottom
 * first, depth in [0, 1], 1 = nothing drawn). On return rank 0 holds the
 * composite, written in place; other ranks' images are undefined afterwards
 * (every image is its rank's working buffer: no copy). It returns false on
 * every rank if the ranks disagree on the image size (or an image's buffers do
 * not match its size), without deadlock; rank 0's image is then unchanged.
 *
 * Result: per pixel the nearest surface; equal depths are broken by the
 * smaller packed colour (the 4 RGBA bytes as a little-endian uint32), so the
 * composite is the same bytes for every algorithm, Sparse on or off, any
 * number of ranks and any arrival order. Pixels no rank drew come out as
 * BackgroundColor (default 0,0,0,0: transparent black, so a caller can tell
 * them apart by alpha) with depth exactly 1. See Core/slZMerge.h.
 *
 * Algorithm (per frame): PAIRWISE_TREE (binomial tree, the seed's scheme),
 * BINARY_SWAP (with fold for non-powers of two, then gather), DYNAMIC_PAIRING
 * (ranks paired by rank 0 in the order they arrive), DIRECT_SEND (every rank
 * sends each other rank its share of its own image in one all-to-all round:
 * fewest bytes when ranks overlap little, P - 1 messages). Sparse (per frame):
 * send only the active pixels (bounding rectangle + runs) instead of whole
 * spans. Cost formulas in the core headers.
 *
 * Communication: no controller, or one process: no messages (the image is
 * only normalised). Otherwise point-to-point messages on the controller's
 * communicator with tags TAG_BASE .. TAG_BASE + 15 (TAG_BASE = 0x5A7C00,
 * 5929984; no ParaView/VTK tag is in that range), receive-from-any only on
 * tag TAG_BASE + 7 (dynamic pairing's READY). With a vtkMPICommunicator
 * exchanges use non-blocking sends; with any other communicator they are
 * ordered by rank (lower sends first), which is slower but cannot deadlock.
 *
 * Statistics: this rank's bytes / messages sent and received in the last
 * Composite() (every message, including the small size-check and pairing
 * messages) and its milliseconds, in total and per stage.
 *
 * Not done here: translucency / ordered blending, multiple tiles, reading or
 * writing OpenGL buffers (the render pass does that).
 */
#ifndef vtkSortLastCompositor_h
#define vtkSortLastCompositor_h

#include "SortLastRenderingModule.h"
#include "vtkObject.h"

#include "slImage.h"

#include <memory>

class vtkMultiProcessController;

class SORTLASTRENDERING_EXPORT vtkSortLastCompositor : public vtkObject
{
public:
  static vtkSortLastCompositor* New();
  vtkTypeMacro(vtkSortLastCompositor, vtkObject);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  enum Algorithms
  {
    PAIRWISE_TREE = 0,
    BINARY_SWAP = 1,
    DYNAMIC_PAIRING = 2,
    DIRECT_SEND = 3 // addition to the contract: one all-to-all round (radix-k, k = P)
  };

  /// First of the 16 message tags used (see the class comment).
  static constexpr int TAG_BASE = 0x5A7C00;

  ///@{
  /// The processes to composite over. Default: the global controller
  /// (vtkMultiProcessController::GetGlobalController()). Null or a single
  /// process: Composite() sends nothing.
  virtual void SetController(vtkMultiProcessController*);
  vtkGetObjectMacro(Controller, vtkMultiProcessController);
  ///@}

  ///@{
  /// Compositing algorithm (default PAIRWISE_TREE). May change per frame,
  /// but every rank must use the same one in a given frame.
  vtkSetClampMacro(Algorithm, int, PAIRWISE_TREE, DIRECT_SEND);
  vtkGetMacro(Algorithm, int);
  ///@}

  ///@{
  /// Sort-last-sparse (true) or full (false, default). Same result either
  /// way; every rank must use the same setting in a given frame.
  vtkSetMacro(Sparse, bool);
  vtkGetMacro(Sparse, bool);
  vtkBooleanMacro(Sparse, bool);
  ///@}

  ///@{
  /// Sparse only, opt-in (default false): rank 0's composite then carries
  /// image.Bounds (Core/slCompositor.h CompositeOptions::BoundedResult): a
  /// rectangle holding every active pixel, the composite bit for bit inside;
  /// outside, the background, in memory unless Bounds.OutsideImplied (rank 0's
  /// own image had a bounds hint of another clear colour: its own inactive
  /// values stay there, depth >= 1; image.FillOutsideBounds() writes the
  /// background). With a hint of the background it costs nothing; without
  /// any hint rank 0 canonicalises as without this option and finds the
  /// (exact) rectangle on the way. A caller that reads the whole image must
  /// fill it first when OutsideImplied is set.
  /// Every rank must use the same setting in a given frame.
  vtkSetMacro(BoundedResult, bool);
  vtkGetMacro(BoundedResult, bool);
  vtkBooleanMacro(BoundedResult, bool);
  ///@}

  ///@{
  /// RGBA written where no rank drew anything (default 0, 0, 0, 0).
  vtkSetVector4Macro(BackgroundColor, unsigned char);
  vtkGetVector4Macro(BackgroundColor, unsigned char);
  ///@}

  /// Collective: see the class comment.
  bool Composite(sortlast::ImageRGBAZ& image);

  ///@{
  /// This rank's statistics for the last Composite().
  vtkGetMacro(BytesSent, vtkTypeInt64);
  vtkGetMacro(BytesReceived, vtkTypeInt64);
  vtkGetMacro(MessagesSent, int);
  vtkGetMacro(MessagesReceived, int);
  vtkGetMacro(CompositeTime, double); // ms, whole call
  ///@}

  ///@{
  /// Milliseconds of the last Composite() per stage: the collective size
  /// check, the active-rectangle scan (sparse; at one process: background
  /// normalisation), sparse encoding, inside send/receive (includes waiting
  /// for other ranks), merging/decoding (in place), and a store stage that is
  /// 0 (the last merge writes the result).
  double GetCheckTime() const;
  double GetLoadTime() const;
  double GetEncodeTime() const;
  double GetCommunicateTime() const;
  double GetMergeTime() const;
  double GetStoreTime() const;
  ///@}

protected:
  vtkSortLastCompositor();
  ~vtkSortLastCompositor() override;

  vtkMultiProcessController* Controller = nullptr;
  int Algorithm = PAIRWISE_TREE;
  bool Sparse = false;
  bool BoundedResult = false;
  unsigned char BackgroundColor[4] = { 0, 0, 0, 0 };

  vtkTypeInt64 BytesSent = 0;
  vtkTypeInt64 BytesReceived = 0;
  int MessagesSent = 0;
  int MessagesReceived = 0;
  double CompositeTime = 0;

private:
  vtkSortLastCompositor(const vtkSortLastCompositor&) = delete;
  void operator=(const vtkSortLastCompositor&) = delete;

  struct Internals;
  std::unique_ptr<Internals> Internal;
};

#endif
