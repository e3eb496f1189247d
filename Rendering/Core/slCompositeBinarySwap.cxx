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

  // Without a hint, a rank other than 0 finds its active rectangle first
  // (one read of its depths, AVX-512 where the CPU has it): every encode of
  // the swap rounds and the gather then scans only inside it, where
  // otherwise each encode scanned its whole span and the gather scanned the
  // final span a second time. Rank 0 keeps the scan fused with its encodes
  // (they canonicalise what it gives away, MayFuseCanonical).
  if (this->Options->Sparse && rank != 0 && !this->RectKnown && this->ImageValid && p2 > 1)
  {
    this->LearnRect();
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

  // Gather to rank 0, in chunks: rank 0 decodes chunk k while this rank
  // encodes chunk k + 1; twice SendSpan's default chunk size (each chunk is
  // a hand-off, a blocking send waits for its receive, and a header).
  // Except when rank 0's last merge canonicalises every inactive pixel of
  // its span (8 bytes per pixel; no bounds hint and no bounded result,
  // assuming rank 0's input is like this rank's) and this rank's rectangle
  // covers at most half the image: that merge outlasts this encode, so the
  // span is encoded whole meanwhile and goes as one message.
  // Measured (P = 2, molecular, ms / limit, 3 runs each, same session):
  // sparse+hint 1024^2 1.61-1.93 whole -> 1.45-1.65, 2048^2 1.43-1.45 ->
  // 1.26-1.30; sparse+canon 1.59-1.85 -> 1.37-1.64, 1.37-1.46 -> 1.23-1.31;
  // sparse+bounded 2048^2 2.06-2.10 -> 1.72-1.80; plain sparse 1024^2
  // whole 2.04-2.19, in chunks 2.10-2.56 (direct send: slower).
  // With the cull (rank 1's span is its winners only) no other size was
  // better beyond noise: at least 16384 / 65536 / 131072 pixels, at most 6 /
  // 8 chunks, or whole (P = 2, molecular and zoomed, 1024^2 / 2048^2, 3-6
  // alternated runs each); 8192 was slower at 1024^2. At P = 2 both ranks
  // are busy to the end (rank 1 culls and encodes while rank 0 merges and
  // decodes): the time is the sum of the passes, not the schedule.
  if (rank != 0)
  {
    const std::size_t area = this->RectKnown && !this->Rect.Empty()
      ? static_cast<std::size_t>(this->Rect.X1 - this->Rect.X0) *
        static_cast<std::size_t>(this->Rect.Y1 - this->Rect.Y0)
      : this->N;
    const bool whole = !this->HintKnown && !this->Options->BoundedResult && 2 * area <= this->N;
    this->ChunkPixels = whole ? this->N : 2 * DefaultChunkPixels;
    return this->SendSpan(0, TagGather, lo, hi) && ok;
  }
  const SparseDecode gather = this->GatherMode();
  for (int r = 1; r < p2; ++r)
  {
    std::size_t b, e;
    FinalSpan(r, p2, this->N, &b, &e);
    ok = this->ReceiveSpan(r, TagGather, b, e, gather) && ok;
  }
  return ok;
}

SparseDecode CompositeBinarySwap::LastMergeMode(int rank) const
{
  // Full spans travel as raw bytes: they must be canonical. A sparse span
  // carries active pixels only, and rank 0 writes the background under its
  // inactive runs itself: other ranks need not canonicalise what they send.
  return (rank == 0 || !this->Options->Sparse) ? SparseDecode::MergeFinal : SparseDecode::Merge;
}

SparseDecode CompositeBinarySwap::GatherMode() const
{
  if (!this->Options->Sparse)
  {
    return SparseDecode::Copy;
  }
  // Rank 0's pixel in another rank's final span is a z-merge of a set of
  // ranks' pixels that includes its own, the composite there the z-merge over
  // all ranks: the composite key is <= rank 0's, so Merge leaves exactly the
  // composite where it is active, and where it is inactive so is rank 0's
  // pixel, which MergeFinal canonicalises only where it may not be canonical
  // (nowhere with the strong hint, else inside the hint rectangle: sparse
  // merges never wrote an inactive pixel; without a hint, everywhere under
  // the inactive runs). That replaces Copy's write of the background over
  // every inactive run by a read of rank 0's pixels there, which writes only
  // the pixels not canonical yet (none, for a renderer that cleared to the
  // background): 8 bytes per pixel read instead of written (a write costs
  // the read for ownership too; measured 1.8 vs 2.8 ms over 2048^2).
  return SparseDecode::MergeFinal;
}

SparseDecode CompositeBinarySwap::KeepMode(int rank, int partner, bool last) const
{
  // What rank 0 sends in the swap it never merges into again: at the gather
  // its image there still holds exactly those pixels, and merges the
  // gathered span into them. So the receiver need not take rank 0's pixels
  // in, only drop its own that they beat (Cull): its span, merged with what
  // else it receives and sends, then carries only the pixels that change
  // rank 0's; the gather and any swap round after this one move fewer bytes.
  if (this->Options->Sparse && partner == 0)
  {
    return SparseDecode::Cull;
  }
  return last ? this->LastMergeMode(rank) : SparseDecode::Merge;
}

bool CompositeBinarySwap::Exchange(int rank, int p2, std::size_t* lo, std::size_t* hi)
{
  bool ok = true;
  for (int bit = p2 / 2; bit >= 1; bit /= 2)
  {
    const int partner = rank ^ bit;
    const std::size_t mid = *lo + (*hi - *lo) / 2;
    // The last round also writes the canonical background of the final span.
    const SparseDecode mode = this->KeepMode(rank, partner, bit == 1);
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
