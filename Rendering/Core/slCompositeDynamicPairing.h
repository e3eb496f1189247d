// SortLast rendering core: dynamic pairing, ranks merged in the order they
// become ready, so a slow rank does not stall the others.
//
// Root-coordinated: rank 0 is the coordinator and the final receiver.
//  - Each rank r > 0 sends READY(r, W, H) to rank 0 when it enters
//    Composite() (i.e. when it finished rasterizing).
//  - Rank 0 keeps a queue of ready ranks (in arrival order). After each
//    READY it also takes every other READY that has already arrived
//    (Communicator::Probe; without it, one at a time). Whenever two or more
//    are queued it pairs two, a and b, and orders "a: send your image to b",
//    "b: receive from a". b merges and reports READY again; a is done with
//    data. Which two: in sparse mode at P >= 4 each rank's first READY
//    carries a coverage mask of its image (ReadyTiles^2 cells, a bit where
//    at least half the cell's pixels are active; a merged holder gets the
//    OR), and rank 0 pairs the two queued holders whose masks' union has the
//    fewest cells (ties: arrival order), the one with fewer cells sending:
//    images that overlap on screen merge first, so later messages carry
//    smaller unions (session 9: pairing in arrival order merged distant
//    slabs; P = 8 zoomed, busiest rank 1.31x IceT's bytes). With only two
//    queued there is no choice: ranks are still paired as they finish.
//  - Once FinalHolders(P) holders are left (max(2, floor(log2 P)); P <= 3
//    starts there) pairing stops: every rank has arrived, so rank 0 orders
//    each remaining holder, as soon as it is ready, to send to rank 0, which
//    merges it into its own image (the last one with the final
//    canonicalisation). So the largest message is the composite of about
//    P / FinalHolders ranks rather than of all but the root (session 7: P =
//    8, zoomed molecule, busiest rank 7.33 MB, 1.35x IceT, with one final
//    holder; see Benchmarks/results/compositor.md for now).
//  - The size check rides on READY: rank 0 pairs only ranks whose size
//    matches its own. On any mismatch it stops pairing, lets the pairs in
//    flight finish, and once every rank has reported tells every rank
//    DONE(false). Otherwise every rank gets DONE(true) after its last order
//    and once all ranks have arrived. So every rank returns the same verdict
//    and no rank waits for a message that never comes.
// Output bytes do not depend on the pairing (slZMerge.h: the merge is min
// over a total order; the masks choose pairs, never pixels). Messages: per
// non-root rank 1 data send, 1 + (number of merges it did) READY (the first
// one 16 + 512 bytes with a mask, the others 16), 1 ORDER per action, 1 DONE.
// Sends are whole images (raw or sparse).
//
// Not here: a decentralised tournament. Rank 0 must have entered Composite()
// before any pairing happens (its own arrival is not waited for otherwise:
// it merges only the last two holders).
#ifndef slCompositeDynamicPairing_h
#define slCompositeDynamicPairing_h

#include "slCompositor.h"

namespace sortlast
{

class CompositeDynamicPairing : public Compositor
{
public:
  const char* Name() const override { return "dynamic-pairing"; }

  /// Sparse mode, P >= 4: the first READY also carries the rank's coverage
  /// mask, one bit per cell of a ReadyTiles x ReadyTiles grid over the image,
  /// set when at least half the cell's pixels are active (slSparseImage.h
  /// ActiveTileCounts; 16 + 512 bytes).
  static constexpr int ReadyTiles = 64;
  /// Holders left when pairing stops and each sends to rank 0:
  /// max(2, floor(log2 P)).
  static int FinalHolders(int size);

  /// For tests: the (sender, receiver) pairs rank 0 ordered in the last frame.
  const std::vector<std::pair<int, int>>& GetLastPairs() const { return this->Pairs; }

protected:
  bool Run() override;
  bool ChecksSizesItself() const override { return true; }

private:
  bool RunRoot();
  bool RunOther();
  std::vector<std::pair<int, int>> Pairs;
  std::vector<std::uint32_t> CellCounts;
};

} // namespace sortlast

#endif
