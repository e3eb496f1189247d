// SortLast rendering core: dynamic pairing, ranks merged in the order they
// become ready, so a slow rank does not stall the others.
//
// Root-coordinated: rank 0 is the coordinator and the final receiver.
//  - Each rank r > 0 sends READY(r, W, H) to rank 0 when it enters
//    Composite() (i.e. when it finished rasterizing).
//  - Rank 0 keeps a queue of ready ranks (in arrival order). After each
//    READY it also takes every other READY that has already arrived
//    (Communicator::Probe; without it, one at a time). With two or more
//    queued it may pair two, a and b, ordering "a: send your image to b",
//    "b: receive from a". b merges and reports READY again; a is done with
//    data. Which two: in sparse mode at P >= 4 each rank's first READY
//    carries a coverage mask of its image (ReadyTiles^2 cells, a bit where
//    at least half the cell's pixels are active; a merged holder gets the
//    OR), and rank 0 plans (PlanPair): the holders whose masks it knows are
//    split into FinalHolders(P) groups by joining, again and again, the two
//    groups whose union has the fewest cells; it pairs two queued holders of
//    one planned group (the smallest union; ties: arrival order), the one
//    with fewer cells sending, and otherwise waits for the next READY.
//    Why: each holder's data reaches rank 0 inside one message, its final
//    group's union, so the busiest rank sends the largest final group; the
//    plan keeps those groups of overlapping images and balanced (before
//    every mask is in, a plan of the known ones: a late rank joins a group
//    later, which the plan then allows for). Session 10 paired
//    the two queued holders with the smallest union: early arrivals made
//    groups of distant slabs and left one of 4-5 ranks (P = 8 zoomed: 1.06-
//    1.10x IceT's bytes measured, up to 1.16 over simulated arrival orders;
//    with the plan 0.88 for every simulated order and measured, session 11).
//    Ranks are still paired as they finish: the plan waits only while the
//    known holders are no more than FinalHolders, or for a holder of the
//    same group that is still merging. Without masks: the first two queued.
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

  /// The pairing rule (rank 0; public for tests and simulations). masks: the
  /// coverage masks (ReadyTiles^2 / 64 words) of the holders rank 0 knows,
  /// the first `ready` of them queued now. Plans them into finalHolders
  /// groups (see the file comment) and returns the indices (i < j) of the
  /// two queued holders of one group whose union has the fewest cells, or
  /// (-1, -1) to wait. O(h^2) mask unions for h holders.
  static std::pair<int, int> PlanPair(
    int finalHolders, const std::vector<const std::uint64_t*>& masks, std::size_t ready);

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
