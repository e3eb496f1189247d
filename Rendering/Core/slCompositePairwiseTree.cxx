#include "slCompositePairwiseTree.h"

namespace sortlast
{

bool CompositePairwiseTree::Run()
{
  const int rank = this->Comm->Rank();
  const int size = this->Comm->Size();
  bool ok = true;
  if (rank == 0 && size > 1 && this->Options->Sparse)
  {
    // The root waits for its first message anyway: make its own background
    // canonical now, so the merges need not (MergeFinal becomes Merge).
    this->CanonicalizeOwn();
  }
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
