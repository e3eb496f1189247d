// SortLast rendering core: the interface every z-compositing algorithm
// implements (one file per algorithm, like IceT's strategies), and the
// machinery they share.
//
// Composite() is COLLECTIVE over a Communicator: every rank calls it every
// frame with its own RGBA8 + float32 depth image (slImage.h). On return rank 0
// holds the composite; other ranks' images are undefined (the images are the
// working buffers: merged in place, no conversion pass).
//
// Result (bit for bit the same for every algorithm, full or sparse, any P,
// any arrival order): per pixel, the minimum over all ranks of the key of
// slZMerge.h -- the smaller depth wins, equal depth -> the smaller packed
// RGBA (little-endian uint32 of the 4 bytes) wins. Pixels no rank drew
// (depth >= 1) come out as Options.Background with depth exactly 1.0f, even at
// P = 1, so an image does not change with the rank count.
//
// Sizes: every rank must pass an image of the same width x height with
// Color.size() == 4*W*H and Depth.size() == W*H, at most MaxPixels pixels
// (0 x 0 is allowed). Otherwise Composite() returns false on EVERY rank
// (the size check is itself collective and never deadlocks) and rank 0's
// image is unchanged.
//
// Sparse (per frame, Options.Sparse): spans travel as slSparseImage.h
// encodings (bounding rectangle + runs of active pixels) instead of whole colour
// + depth spans; a span sent one way (SendSpan) goes as up to 16 row-band
// chunks (one message each, pipelined: the receiver merges one while the
// sender encodes the next). The result is identical; only the bytes moved
// and the message count differ.
//
// Bounds hint (slImage.h ImageRGBAZ::Bounds, optional): when a rank's image
// says where its active pixels are, the sparse encoder scans only that
// rectangle, and when its clear colour is Options.Background the outside is
// not canonicalised either; with the strong form (ImageBounds::InsideCanonical)
// nothing of that image is (every MergeFinal is a plain Merge). Without it
// each span sent is scanned whole (in the encoding pass itself). Binary swap
// and direct send merge the gathered spans on rank 0 (SparseDecode::
// MergeFinal) instead of overwriting them: no background fill, rank 0's own
// inactive pixels are only read (and rewritten where not canonical). On
// return every rank's image has Bounds reset to not known, except rank 0's
// with CompositeOptions::BoundedResult (see there).
//
// Statistics (this rank, last frame): bytes and messages sent / received
// (every message counts, including the small control messages of the size
// check and of dynamic pairing), and milliseconds per stage.
//
// Not here: MPI or VTK (the Communicator abstracts them), colour blending or
// translucency (this is opaque z-compositing only), multi-tile displays.
#ifndef slCompositor_h
#define slCompositor_h

#include "slCommunicator.h"
#include "slImage.h"
#include "slSparseImage.h"
#include "slZMerge.h"

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace sortlast
{

enum class CompositeAlgorithm : int
{
  PairwiseTree = 0,   // slCompositePairwiseTree.h
  BinarySwap = 1,     // slCompositeBinarySwap.h
  DynamicPairing = 2, // slCompositeDynamicPairing.h
  DirectSend = 3,     // slCompositeDirectSend.h
};

struct CompositeOptions
{
  bool Sparse = false;
  std::uint8_t Background[4] = { 0, 0, 0, 0 };
  /// Sparse mode only, opt-in (default false: the whole image is the
  /// composite in memory). On success rank 0's image then carries Bounds:
  /// Known, a rectangle holding every active pixel of the composite,
  /// ClearColor = Background, InsideCanonical true (inside, the arrays are
  /// the composite bit for bit), and OutsideImplied when rank 0's own image
  /// had a hint of another clear colour: outside, the pixels are the
  /// background by definition and the arrays keep rank 0's own inactive
  /// values (depth >= 1; ImageRGBAZ::FillOutsideBounds() makes them real),
  /// and rank 0 canonicalises only inside the result's rectangle.
  /// With a hint of this background on rank 0 (a renderer's) it costs
  /// nothing and the result is exact in memory: a consumer then scans only
  /// the rectangle's rows for the active pixels.
  /// Without any hint on rank 0: binary swap and direct send scan rank 0's
  /// image for its rectangle first (depth only) and canonicalise only inside
  /// the result's (OutsideImplied). Pairwise and dynamic pairing do not scan
  /// first (it came before the first receive: session 5 measured it slower
  /// than plain sparse there); rank 0's final receive is merged, then per row
  /// only the pixels between the first and the last active one are
  /// canonicalised, and at the end what of the result's rectangle lies
  /// outside those extents (OutsideImplied; the rectangle is exact). Where a
  /// MergeFinal is not of whole rows (or at P = 1, or after dynamic
  /// pairing's up-front pass) rank 0 canonicalises as without BoundedResult
  /// and collects the exact rectangle on the way (OutsideImplied false).
  /// Measured (P = 2, molecule, pairwise, same mpirun, median ms): 2048^2
  /// 3.49 against 4.10 for collecting the rectangle on the way and 4.52 for
  /// the scan first; 1024^2 0.64 / 0.62 / 0.66.
  /// Every rank must use the same setting in a given frame. An input image
  /// whose Bounds say OutsideImplied is taken as having a hint whose outside
  /// is not canonical.
  bool BoundedResult = false;
};

struct CompositeStats
{
  std::int64_t BytesSent = 0;
  std::int64_t BytesReceived = 0;
  int MessagesSent = 0;
  int MessagesReceived = 0;
  double TotalMs = 0;       // whole Composite() call
  double CheckMs = 0;       // the collective size check
  double LoadMs = 0;        // canonicalising the own image up front (P = 1; rank 0 in sparse mode)
  double EncodeMs = 0;      // sparse encoding (and the active-rectangle scan)
  double CommunicateMs = 0; // inside Send / Receive / SendReceive (includes waiting)
  double MergeMs = 0;       // z-merge and decoding of received spans
  double StoreMs = 0;       // unused (kept 0: the last merge writes the result)
};

/// Message tags the compositors use (all below 16).
enum CompositeTag : int
{
  TagCheckUp = 1,
  TagCheckDown = 2,
  TagData = 3,
  TagFold = 4,
  TagSwap = 5,
  TagGather = 6,
  TagReady = 7,
  TagOrder = 8,
  NumberOfTags = 16
};

class Compositor
{
public:
  /// Images of more pixels are refused (messages stay below 2^31 bytes).
  static constexpr std::size_t MaxPixels = std::size_t(1) << 27;

  virtual ~Compositor() = default;
  virtual const char* Name() const = 0;

  /// Collective; see the file comment. False on every rank on a size
  /// mismatch; false on a rank that saw a malformed message.
  bool Composite(Communicator& comm, ImageRGBAZ& image, const CompositeOptions& options,
    CompositeStats* stats = nullptr);

  const CompositeStats& GetStats() const { return this->Stats; }

protected:
  /// The algorithm. Color / Depth point at the caller's image, which is the
  /// working buffer (merged in place); Rect is its conservative active
  /// rectangle (sparse mode). On return rank 0's image must be the composite,
  /// canonical (every inactive pixel = background, 1.0f): algorithms fuse that
  /// into their last merge (SparseDecode::MergeFinal). Called only when P > 1.
  virtual bool Run() = 0;
  /// True when Run() makes the size check itself (dynamic pairing does, so
  /// that ranks start pairing before the last one arrives). Run() is then
  /// called even when ImageValid is false.
  virtual bool ChecksSizesItself() const { return false; }
  /// BoundedResult, rank 0 without any hint: true to scan rank 0's image for
  /// its rectangle before Run() (binary swap and direct send: rank 0 encodes
  /// first anyway, and measured at 2048^2 the scan saves more than it costs:
  /// 4.5 vs 5.1 ms), false to find it on the way (TrackOwnRect).
  virtual bool BoundedScansOwnRect() const { return false; }

  // ---- shared helpers for Run() ----
  /// Collective over all ranks: true iff every rank has a valid image of the
  /// same size. Binomial reduce to rank 0 then binomial broadcast.
  bool AgreeOnSize();
  /// Sends pixels [begin, end): full mode as two messages (colour bytes, then
  /// depth bytes, straight from the image), sparse mode as one encoding.
  bool SendSpan(int dest, int tag, std::size_t begin, std::size_t end);
  /// Receives a span from source into pixels [begin, end) (merge, merge and
  /// canonicalise, or overwrite).
  bool ReceiveSpan(int source, int tag, std::size_t begin, std::size_t end, SparseDecode mode);
  /// Makes this rank's own image canonical now (inactive pixels ->
  /// background; only inside the image's bounds hint when the outside is
  /// known to be the background already), so that later sparse merges into
  /// it need no final canonicalisation (MergeFinal degrades to Merge). Only
  /// for a rank that would otherwise wait (the dynamic-pairing root while
  /// other pairs merge; P = 1): where the sender is ready at once, the pass
  /// would delay it (a send blocks until the receive), so MergeFinal
  /// canonicalises chunk by chunk instead. Idempotent within a frame.
  void CanonicalizeOwn();
  /// Rank 0, BoundedResult: canonicalises what of the result's rectangle is
  /// not canonical yet and writes the result's Bounds into image.
  void FinishBounds(ImageRGBAZ& image);
  /// Sparse mode, no rectangle known yet: Rect = the exact active rectangle
  /// of the whole image (slSparseImage.h ActiveRect, one read of the depths),
  /// RectKnown; later encodes scan only inside it.
  void LearnRect();
  /// Set for one SendSpan: a sparse chunk scans at least this many pixels
  /// (more: fewer, larger chunks, each one hand-off and one header less).
  /// Reset to DefaultChunkPixels by SendSpan.
  static constexpr std::size_t DefaultChunkPixels = 16384;
  std::size_t ChunkPixels = DefaultChunkPixels;
  /// Sends [sendBegin, sendEnd) to partner while receiving its version of
  /// [keepBegin, keepEnd) and merging it in.
  bool ExchangeSpan(int partner, int tag, std::size_t sendBegin, std::size_t sendEnd,
    std::size_t keepBegin, std::size_t keepEnd, SparseDecode mode);
  bool SendSmall(const std::int32_t msg[4], int dest, int tag);
  bool ReceiveSmall(std::int32_t msg[4], int source, int tag, int* from = nullptr);
  /// Plain byte messages, counted in the statistics.
  bool SendBytes(const void* data, std::size_t bytes, int dest, int tag);
  bool ReceiveBytes(void* data, std::size_t capacity, int source, int tag, std::size_t* got);

  Communicator* Comm = nullptr;
  const CompositeOptions* Options = nullptr;
  CompositeStats Stats;
  bool ImageValid = false;
  int Width = 0;
  int Height = 0;
  std::size_t N = 0;
  std::uint8_t* Color = nullptr;
  float* Depth = nullptr;
  PixelRect Rect;
  /// Rect is learnt by the first sparse encode of the whole image (fused
  /// with it): without a hint, an encode of part of the image scans that part
  /// whole (its own pass), so ranks that never send, or send each pixel once,
  /// read their depths only once. The exception: binary swap / direct send
  /// ranks other than 0 send their pixels twice (swap, then the gather of the
  /// merged final span) and learn it by one pass first (LearnRect).
  bool RectKnown = false;
  /// The image's bounds hint (slImage.h ImageBounds), clipped: HintKnown when
  /// given; OutsideCanonical when, besides, its clear colour is the
  /// background (pixels outside HintRect need no canonicalisation).
  bool HintKnown = false;
  bool OutsideCanonical = false;
  PixelRect HintRect;
  /// Set by CanonicalizeOwn(): every inactive pixel is already canonical.
  bool OwnCanonical = false;
  /// BoundedResult on rank 0 without a usable hint: HintRect is rank 0's own
  /// active rectangle and its pixels outside it count as the background
  /// (OutsideCanonical) by the result's definition, not in memory.
  bool ImpliedOutside = false;
  /// BoundedResult on rank 0 without any hint: no separate scan for rank 0's
  /// own rectangle; the frame runs as without BoundedResult (every inactive
  /// pixel canonicalised in memory) and the canonicalisation passes, which
  /// read each of rank 0's depths anyway, also collect the rectangle of the
  /// active pixels they meet (OwnActiveRect). Measured faster than the scan
  /// first (which delayed the first receive); see CompositeOptions.
  bool TrackOwnRect = false;
  PixelRect OwnActiveRect;
  /// TrackOwnRect, a MergeFinal of whole rows without a row map (the final
  /// receive of pairwise and dynamic pairing): decoded as a Merge, then per
  /// row only the pixels between the first and the last active one are
  /// canonicalised (slSparseImage.h CanonicalizeRowExtents, depth-only reads
  /// outside them); FinishBounds canonicalises what of the result's rectangle
  /// lies outside those extents, and the outside is implied (OutsideImplied).
  /// RowFirst[y] < 0: row y not processed so. LazyRect: their active rectangle.
  bool LazyRows = false;
  PixelRect LazyRect;
  std::vector<std::int32_t> RowFirst, RowLast;
  /// Union of the rectangles of every sparse span this rank decoded.
  PixelRect ReceivedRect;
  /// Rank 0, sparse: spans [CanonicalSpans[2k], CanonicalSpans[2k + 1]) (span
  /// indices, with RowMap when set) made canonical while being encoded for a
  /// partner (EncodeSparseCanonicalize): a later MergeFinal into them is a
  /// Merge. Only spans no merge writes to before that MergeFinal (binary swap
  /// and direct send: what rank 0 gives away, until the gather brings it back).
  std::vector<std::size_t> CanonicalSpans;
  /// Whether an encode by this rank now may canonicalise what it scans and
  /// count the span as canonical (see CanonicalSpans): rank 0, and the scan
  /// covers every pixel a MergeFinal would canonicalise.
  bool MayFuseCanonical() const;
  /// Sparse spans only: when set, span indices are virtual (slSparseImage.h
  /// rowMap: virtual row v = real row RowMap[v]); null = real pixel indices.
  const std::int32_t* RowMap = nullptr;
  std::vector<PixelKey> SendBuffer;
  std::vector<PixelKey> ReceiveBuffer;
  std::vector<std::uint32_t> ReceiveColor;
  std::vector<std::uint32_t> ReceiveDepth;
  std::vector<std::uint32_t> RunsScratch;

private:
  bool Decode(const void* data, std::size_t bytes, std::size_t begin, std::size_t end,
    SparseDecode mode);
  /// canonicalize: the encode also canonicalises (MayFuseCanonical()).
  std::size_t Encode(std::size_t begin, std::size_t end, bool canonicalize = false);
  /// Sparse spans travel as one or more messages (chunks of whole rows,
  /// virtual ones with a row map; each a complete SparseHeader encoding of
  /// its own pixel count; the first and last chunks half as tall), so that
  /// the receiver decodes chunk k while the sender encodes chunk k + 1. The
  /// receiver learns each chunk's size from its header.
  bool SendSparseChunks(int dest, int tag, std::size_t begin, std::size_t end, std::size_t minPixels);
  /// The chunk boundaries of a sparse span (bounds[0] = begin, last = end;
  /// chunks of at least minPixels to scan), the rectangle to scan, and
  /// whether the scan learns the exact rectangle (whole image, none known yet).
  void PlanChunks(std::size_t begin, std::size_t end, std::size_t minPixels,
    std::vector<std::size_t>& bounds, PixelRect* scan, bool* learn);
  /// Encodes [a, b) into SendBuffer: through Encode() when `single`, else
  /// inside `scan`, growing *exact by the chunk's bounds. Returns the bytes.
  /// (SendBuffer keeps its size between frames: no page faults.)
  std::size_t EncodeChunk(std::size_t a, std::size_t b, const PixelRect& scan, bool single,
    PixelRect* exact);
  std::vector<std::size_t> ChunkBounds;
  bool ReceiveSparseChunks(int source, int tag, std::size_t begin, std::size_t end, SparseDecode mode);
};

std::unique_ptr<Compositor> CreateCompositor(CompositeAlgorithm algorithm);
const char* CompositeAlgorithmName(CompositeAlgorithm algorithm);

} // namespace sortlast

#endif
