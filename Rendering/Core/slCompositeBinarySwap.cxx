#include "slCompositeBinarySwap.h"

namespace sortlast
{

namespace
{
int LargestPowerOfTwoAtMost(int p)
{
  int p2 = 1;
  while (2 * p2 <= p)
  {
    p2 *= 2;
  }
  return p2;
}
} // namespace

void CompositeBinarySwap::FinalSpan(
  int rank, int p2, std::size_t n, std::size_t* begin, std::size_t* end)
{
  std::size_t lo = 0, hi = n;
  for (int bit = p2 / 2; bit >= 1; bit /= 2)
  {
    const std::size_t mid = lo + (hi - lo) / 2;
    if (rank & bit)
    {
      lo = mid;
    }
    else
    {
      hi = mid;
    }
  }
  *begin = lo;
  *end = hi;
}

bool CompositeBinarySwap::Run()
{
  const int rank = this->Comm->Rank();
  const int size = this->Comm->Size();
  const int p2 = LargestPowerOfTwoAtMost(size);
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

  // Sparse spans follow the interlaced row order.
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

  // Leave every rank with its final span merged.
  std::size_t lo = 0, hi = this->N;
  ok = this->Exchange(rank, p2, &lo, &hi) && ok;

  // Gather to rank 0.
  if (rank != 0)
  {
    return this->SendSpan(0, TagGather, lo, hi) && ok;
  }
  for (int r = 1; r < p2; ++r)
  {
    std::size_t b, e;
    FinalSpan(r, p2, this->N, &b, &e);
    ok = this->ReceiveSpan(r, TagGather, b, e, SparseDecode::Copy) && ok;
  }
  return ok;
}

bool CompositeBinarySwap::Exchange(int rank, int p2, std::size_t* lo, std::size_t* hi)
{
  bool ok = true;
  for (int bit = p2 / 2; bit >= 1; bit /= 2)
  {
    const int partner = rank ^ bit;
    const std::size_t mid = *lo + (*hi - *lo) / 2;
    // The last round also writes the canonical background of the final span.
    const SparseDecode mode = bit == 1 ? SparseDecode::MergeFinal : SparseDecode::Merge;
    if (rank & bit)
    {
      ok = this->ExchangeSpan(partner, TagSwap, *lo, mid, mid, *hi, mode) && ok;
      *lo = mid;
    }
    else
    {
      ok = this->ExchangeSpan(partner, TagSwap, mid, *hi, *lo, mid, mode) && ok;
      *hi = mid;
    }
  }
  return ok;
}

} // namespace sortlast
