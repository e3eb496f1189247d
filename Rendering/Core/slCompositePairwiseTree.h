// SortLast rendering core: the seed's pairwise scheme (a binomial tree).
//
// Round k = 0, 1, ... (stride s = 2^k): every rank with bit k set sends its
// whole image (raw or sparse) to rank - s and is done; every rank r with the
// low k+1 bits clear and r + s < P receives from r + s and merges. After
// ceil(log2 P) rounds rank 0 holds the composite. Works for any P.
//
// Cost per frame (S = image bytes, full mode): every non-root rank sends S
// once; rank 0 receives ceil(log2 P) images and merges them one after
// another, so it is the bottleneck (see binary swap for the balanced one).
//
// Not here: load balancing, any dependence on arrival order.
#ifndef slCompositePairwiseTree_h
#define slCompositePairwiseTree_h

#include "slCompositor.h"

namespace sortlast
{

class CompositePairwiseTree : public Compositor
{
public:
  const char* Name() const override { return "pairwise-tree"; }

protected:
  bool Run() override;
};

} // namespace sortlast

#endif
