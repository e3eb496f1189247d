// SortLast rendering core: binary swap with a fold for non-powers of two,
// then a gather to rank 0.
//
// Let P2 be the largest power of two <= P. Fold: ranks P2..P-1 send their
// whole image to rank - P2 (which merges it) and are done. Swap: for each bit
// b of P2, from the highest, rank r and r^b split the pixel span they still
// own in two halves [lo, mid) / [mid, hi) (mid = lo + (hi - lo) / 2; the rank
// without bit b keeps the lower half), send each other the half the other
// keeps and merge what arrives. After log2 P2 rounds each rank owns about
// N/P2 pixels of the final image. Gather: ranks 1..P2-1 send their span to
// rank 0, which places it (GatherMode: overwrite, or in sparse mode a
// merge, which gives the same bytes and writes less). In sparse mode the
// rank that receives rank 0's pixels in a round culls its own by them
// instead of merging them in (KeepMode, SparseDecode::Cull): rank 0 still
// holds exactly those pixels when the gather merges into them, so what is
// sent on from there need only carry the pixels that beat rank 0's (at
// P = 2 rank 1's gather is its own winners, not the merged half).
//
// Spans are contiguous pixel ranges of the row-major image, not rectangles,
// so any W x H (1 x 1, 997 x 1, W*H not divisible by P) works; spans may be
// empty (0-byte messages) when N < P. In sparse mode the spans are taken in
// an interlaced row order (slSparseImage.h InterlacedRowMap, IceT's idea):
// each final span holds every P2-th row, so a scene in the middle of the view
// does not pile its active pixels onto a few ranks.
//
// Cost (full mode, S = image bytes): (1 - 1/P2) S sent per swapping rank in
// log2 P2 messages, + S/P2 in the gather; the fold adds S for each extra rank.
// Molecular scene, 2048^2, P = 2, sparse: busiest rank 5.50 -> 3.35 MB with
// the cull (P = 4: -7 %, zoomed P = 4: -15 %, P = 8: -3 % / 0 %).
//
// Not here: radix-k, telescoping (the fold is simpler and, per Moreland
// 2018, about as good for small remainders).
#ifndef slCompositeBinarySwap_h
#define slCompositeBinarySwap_h

#include "slCompositor.h"

namespace sortlast
{

class CompositeBinarySwap : public Compositor
{
public:
  const char* Name() const override { return "binary-swap"; }

  /// The span [*begin, *end) of n pixels that rank `rank` of the P2 swapping
  /// ranks owns after the swap rounds.
  static void FinalSpan(int rank, int p2, std::size_t n, std::size_t* begin, std::size_t* end);

protected:
  /// Fold, then Exchange, then the gather to rank 0.
  bool Run() override;
  /// The middle phase: on entry [*lo, *hi) is the whole image; on return it
  /// is this rank's FinalSpan, merged over the P2 ranks (the last merge with
  /// SparseDecode::MergeFinal). Binary swap: log2 P2 halving rounds.
  virtual bool Exchange(int rank, int p2, std::size_t* lo, std::size_t* hi);
  /// The decode mode of this rank's last merge in Exchange: MergeFinal, but
  /// plain Merge on ranks other than 0 in sparse mode (their span travels as
  /// active pixels only; rank 0 writes the background under inactive runs).
  SparseDecode LastMergeMode(int rank) const;
  /// The decode mode of a merge in Exchange into the span this rank keeps,
  /// of `partner`'s pixels (`last`: this rank's last merge): sparse and from
  /// rank 0, SparseDecode::Cull; else LastMergeMode or Merge.
  SparseDecode KeepMode(int rank, int partner, bool last) const;
  /// How rank 0 takes in the gathered spans: full mode Copy (overwrite),
  /// sparse mode MergeFinal (the composite never loses to rank 0's pixel;
  /// only inactive pixels that are not canonical are rewritten, and only
  /// inside the hint rectangle when the outside is known canonical).
  SparseDecode GatherMode() const;
  /// Yes (see Compositor): rank 0's first step is an encode, not a receive.
  bool BoundedScansOwnRect() const override { return true; }

private:
  std::vector<std::int32_t> Interlace;
  int InterlaceHeight = -1;
  int InterlaceP2 = 0;
};

} // namespace sortlast

#endif
