#include "slCompositePairwiseTree.h"

namespace sortlast
{

bool CompositePairwiseTree::Run()
{
  const int rank = this->Comm->Rank();
  const int size = this->Comm->Size();
  bool ok = true;
  // No up-front canonicalisation on the root: rank 1 sends at once, so the
  // root hardly waits, and a pass over its image before the first receive
  // would delay the whole pipeline (the sender blocks until the root
  // receives). Its last merge canonicalises chunk by chunk instead
  // (MergeFinal), while the sender encodes the next chunk.
  for (int s = 1; s < size; s <<= 1)
  {
    if (rank & s)
    {
      return this->SendSpan(rank - s, TagData, 0, this->N) && ok;
    }
    if (rank + s < size)
    {
      // Rank 0's last merge also writes the canonical background.
      const bool last = rank == 0 && 2 * s >= size;
      ok = this->ReceiveSpan(rank + s, TagData, 0, this->N,
             last ? SparseDecode::MergeFinal : SparseDecode::Merge) &&
        ok;
    }
  }
  return ok;
}

} // namespace sortlast
