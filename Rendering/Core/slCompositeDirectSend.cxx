#include "slCompositeDirectSend.h"

#include "slCompositeBinarySwap.h"

namespace sortlast
{

bool CompositeDirectSend::Run()
{
  const int rank = this->Comm->Rank();
  const int size = this->Comm->Size();
  int p2 = 1;
  while (2 * p2 <= size)
  {
    p2 *= 2;
  }
  bool ok = true;

  // Fold the remainder onto the first ranks.
  if (rank >= p2)
  {
    return this->SendSpan(rank - p2, TagFold, 0, this->N);
  }
  if (rank + p2 < size)
  {
    ok = this->ReceiveSpan(rank + p2, TagFold, 0, this->N, SparseDecode::Merge) && ok;
  }

  if (this->Options->Sparse && p2 > 1 && this->Height > 1)
  {
    if (this->InterlaceHeight != this->Height || this->InterlaceP2 != p2)
    {
      this->Interlace = InterlacedRowMap(this->Height, p2);
      this->InterlaceHeight = this->Height;
      this->InterlaceP2 = p2;
    }
    this->RowMap = this->Interlace.data();
  }

  // All-to-all of final spans as pairwise exchanges.
  std::size_t lo, hi;
  CompositeBinarySwap::FinalSpan(rank, p2, this->N, &lo, &hi);
  for (int k = 1; k < p2; ++k)
  {
    const int partner = rank ^ k;
    std::size_t b, e;
    CompositeBinarySwap::FinalSpan(partner, p2, this->N, &b, &e);
    const SparseDecode mode = k == p2 - 1 ? SparseDecode::MergeFinal : SparseDecode::Merge;
    ok = this->ExchangeSpan(partner, TagSwap, b, e, lo, hi, mode) && ok;
  }

  // Gather to rank 0.
  if (rank != 0)
  {
    return this->SendSpan(0, TagGather, lo, hi) && ok;
  }
  for (int r = 1; r < p2; ++r)
  {
    std::size_t b, e;
    CompositeBinarySwap::FinalSpan(r, p2, this->N, &b, &e);
    ok = this->ReceiveSpan(r, TagGather, b, e, SparseDecode::Copy) && ok;
  }
  return ok;
}

} // namespace sortlast
