// SortLast rendering core: direct send (radix-k with a single round of
// k = P2), then a gather to rank 0.
//
// Fold the remainder as binary swap does (ranks P2..P-1 send their image to
// rank - P2). Then the P2 ranks each own one final span (the same spans as
// binary swap, slCompositeBinarySwap.h FinalSpan, interlaced by rows in sparse
// mode) and every rank sends every other rank that rank's span of its OWN
// image: P2 - 1 pairwise exchanges, partner = rank XOR k for k = 1..P2-1
// (each exchange is a SendReceive, so the all-to-all cannot deadlock). Each
// rank merges what arrives into its span; the last merge writes the canonical
// background; the exchange with rank 0 is a cull (binary swap's KeepMode:
// rank 0's own pixels of this span stay in its image until the gather).
// Gather as binary swap.
//
// Cost (S = image bytes, full mode): (1 - 1/P2) S sent per rank in P2 - 1
// messages, + S/P2 in the gather: the same bytes as binary swap in full mode,
// but in sparse mode each rank sends only ITS OWN active pixels (density of one
// rank), never the denser merged images of later swap rounds, so it moves the
// fewest bytes when ranks' images overlap little; it needs P2 - 1 messages
// instead of log2 P2.
//
// Not here: choosing k per round (radix-k); large P (messages grow as P).
#ifndef slCompositeDirectSend_h
#define slCompositeDirectSend_h

#include "slCompositeBinarySwap.h"

namespace sortlast
{

class CompositeDirectSend : public CompositeBinarySwap
{
public:
  const char* Name() const override { return "direct-send"; }

protected:
  /// Binary swap's fold, row order and gather; only the middle phase differs.
  bool Exchange(int rank, int p2, std::size_t* lo, std::size_t* hi) override;
};

} // namespace sortlast

#endif
