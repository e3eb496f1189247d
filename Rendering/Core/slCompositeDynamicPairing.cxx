#include "slCompositeDynamicPairing.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <deque>

namespace sortlast
{

namespace
{
enum OrderKind : std::int32_t
{
  OrderSend = 1,
  OrderReceive = 2,
  OrderDone = 3
};

constexpr int Tiles = CompositeDynamicPairing::ReadyTiles;
constexpr std::size_t TileCount = static_cast<std::size_t>(Tiles) * Tiles;
constexpr std::size_t MaskWords = TileCount / 64; // uint64 words of a coverage mask
constexpr std::size_t FirstReadyWords = 4 + 2 * MaskWords; // int32 words

// Cell (tx, ty) of the Tiles x Tiles grid over a w x h image: pixels
// [tx w / Tiles, (tx + 1) w / Tiles) x likewise in y.
std::int64_t CellArea(int tx, int ty, int w, int h)
{
  auto edge = [](int k, int extent) { return static_cast<std::int64_t>(k) * extent / Tiles; };
  return (edge(tx + 1, w) - edge(tx, w)) * (edge(ty + 1, h) - edge(ty, h));
}
} // namespace

int CompositeDynamicPairing::FinalHolders(int size)
{
  int k = 0;
  while ((2 << k) <= size)
  {
    ++k;
  }
  return std::max(2, k); // floor(log2 P), at least 2
}

bool CompositeDynamicPairing::Run()
{
  this->Pairs.clear();
  return this->Comm->Rank() == 0 ? this->RunRoot() : this->RunOther();
}

bool CompositeDynamicPairing::RunOther()
{
  const int rank = this->Comm->Rank();
  const std::int32_t ready[4] = { rank, this->ImageValid ? this->Width : -1,
    this->ImageValid ? this->Height : -1, this->ImageValid ? 1 : 0 };
  bool ok;
  if (this->Options->Sparse && this->ImageValid && this->Comm->Size() > 3)
  {
    // The first READY also carries the image's active pixels per tile, so
    // that rank 0 can pair holders whose images overlap (one read of the
    // depths inside the hint, or of the whole image).
    std::int32_t first[FirstReadyWords];
    std::memcpy(first, ready, sizeof(ready));
    {
      const auto t0 = std::chrono::steady_clock::now();
      const PixelRect all{ 0, 0, this->Width, this->Height };
      this->CellCounts.resize(TileCount);
      ActiveTileCounts(this->Depth, this->Width, this->Height, Tiles,
        this->HintKnown ? this->HintRect : all, this->CellCounts.data());
      std::uint64_t mask[MaskWords] = {};
      for (int ty = 0; ty < Tiles; ++ty)
      {
        for (int tx = 0; tx < Tiles; ++tx)
        {
          const std::size_t t = static_cast<std::size_t>(ty * Tiles + tx);
          const std::int64_t c = this->CellCounts[t];
          if (c > 0 && 2 * c >= CellArea(tx, ty, this->Width, this->Height))
          {
            mask[t / 64] |= std::uint64_t(1) << (t % 64);
          }
        }
      }
      std::memcpy(first + 4, mask, sizeof(mask));
      this->Stats.EncodeMs +=
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    }
    ok = this->SendBytes(first, sizeof(first), 0, TagReady);
  }
  else
  {
    ok = this->SendSmall(ready, 0, TagReady);
  }
  for (;;)
  {
    std::int32_t order[4] = { 0, 0, 0, 0 };
    if (!this->ReceiveSmall(order, 0, TagOrder))
    {
      return false;
    }
    switch (order[0])
    {
      case OrderSend:
        ok = this->SendSpan(order[1], TagData, 0, this->N) && ok;
        break;
      case OrderReceive:
        ok = this->ReceiveSpan(order[1], TagData, 0, this->N, SparseDecode::Merge) && ok;
        ok = this->SendSmall(ready, 0, TagReady) && ok;
        break;
      case OrderDone:
        return ok && order[2] == 1;
      default:
        return false;
    }
  }
}

bool CompositeDynamicPairing::RunRoot()
{
  const int size = this->Comm->Size();
  const int finalHolders = FinalHolders(size);
  bool sizesOk = this->ImageValid;
  bool ok = true;
  int arrived = 0;     // ranks whose first READY came
  int outstanding = 0; // pairs ordered whose receiver has not reported back
  int holders = size - 1; // non-root ranks still holding unmerged data
  std::deque<int> queue;
  std::vector<char> seen(static_cast<std::size_t>(size), 0);
  std::vector<char> doneSent(static_cast<std::size_t>(size), 0);
  std::vector<int> finishedSenders; // got their last order, wait for DONE
  int rootReceives = 0;             // holders merged into the root so far

  // Per holder: a coverage mask, the cells of the Tiles x Tiles grid at
  // least half covered by its active pixels (from its first READY; a merged
  // holder gets the union), and whether known. Estimates only: they choose
  // pairs, never the result.
  std::vector<std::uint64_t> cover(static_cast<std::size_t>(size) * MaskWords, 0);
  std::vector<char> known(static_cast<std::size_t>(size), 0);
  auto mask = [&](int r) { return cover.data() + static_cast<std::size_t>(r) * MaskWords; };
  auto unionTotal = [&](int a, int b) {
    int s = 0;
    const std::uint64_t* ea = mask(a);
    const std::uint64_t* eb = mask(b);
    for (std::size_t k = 0; k < MaskWords; ++k)
    {
      s += __builtin_popcountll(ea[k] | eb[k]);
    }
    return s;
  };
  auto total = [&](int r) { return unionTotal(r, r); };

  auto order = [&](int r, std::int32_t kind, std::int32_t peer, std::int32_t verdict) {
    const std::int32_t m[4] = { kind, peer, verdict, 0 };
    ok = this->SendSmall(m, r, TagOrder) && ok;
  };
  auto done = [&](int r, bool verdict) {
    if (!doneSent[static_cast<std::size_t>(r)])
    {
      doneSent[static_cast<std::size_t>(r)] = 1;
      order(r, OrderDone, 0, verdict ? 1 : 0);
    }
  };
  // Takes one READY (blocking); false on a malformed one.
  std::int32_t m[FirstReadyWords];
  auto take = [&]() {
    std::size_t got = 0;
    if (!this->ReceiveBytes(m, sizeof(m), Communicator::AnySource, TagReady, &got) ||
      (got != 16 && got != sizeof(m)))
    {
      return false;
    }
    const int r = m[0];
    if (r < 1 || r >= size)
    {
      return false;
    }
    bool matches = true;
    if (!seen[static_cast<std::size_t>(r)])
    {
      seen[static_cast<std::size_t>(r)] = 1;
      ++arrived;
      matches = m[3] == 1 && m[1] == this->Width && m[2] == this->Height;
      if (!matches)
      {
        sizesOk = false;
      }
      else if (got == sizeof(m))
      {
        std::memcpy(mask(r), m + 4, 8 * MaskWords);
        known[static_cast<std::size_t>(r)] = 1;
      }
    }
    else
    {
      --outstanding;
    }
    if (sizesOk && matches)
    {
      queue.push_back(r);
    }
    return true;
  };

  for (;;)
  {
    const bool allArrived = arrived == size - 1;
    if (!sizesOk && allArrived && outstanding == 0)
    {
      for (int r = 1; r < size; ++r)
      {
        done(r, false);
      }
      return false;
    }
    if (sizesOk && allArrived)
    {
      for (int r : finishedSenders)
      {
        done(r, true);
      }
      finishedSenders.clear();
      // The last holders (FinalHolders: 2 up to P = 7, floor(log2 P) from
      // 8) send to the root, each as soon as it is ready, instead of merging
      // into one holder first: the largest message is then the composite of
      // about P / FinalHolders ranks, not of all but the root (session 7:
      // P = 8, zoomed molecule, one final holder: 7.3 MB), and the root
      // merges the first while the other pairs may still be merging.
      while (holders <= finalHolders && !queue.empty())
      {
        const int next = queue.front();
        queue.pop_front();
        const bool last = holders == 1 && outstanding == 0;
        if (this->Options->Sparse && rootReceives == 0 && !this->Pairs.empty())
        {
          // Only when pairs merged before: the root was waiting for them
          // anyway. At P = 2 rank 1 sends at once and MergeFinal
          // canonicalises chunk by chunk while it encodes the next one.
          this->CanonicalizeOwn();
        }
        this->Pairs.emplace_back(next, 0);
        order(next, OrderSend, 0, 0);
        --holders;
        ++rootReceives;
        ok = this->ReceiveSpan(next, TagData, 0, this->N,
               last ? SparseDecode::MergeFinal : SparseDecode::Merge) && ok;
        done(next, true);
        if (last)
        {
          return ok;
        }
        if (this->Options->Sparse && queue.empty())
        {
          // The other holders are still merging: the root would only wait.
          this->CanonicalizeOwn();
        }
      }
    }

    // Every READY that has arrived (the first one waited for), so that the
    // pairing below sees all ranks ready now, not only the first two.
    if (!take())
    {
      return false;
    }
    while (this->Comm->Probe(Communicator::AnySource, TagReady))
    {
      if (!take())
      {
        return false;
      }
    }
    while (sizesOk && queue.size() >= 2 && holders > finalHolders)
    {
      // Of the holders ready now, the pair whose union is smallest: the
      // fewest cells in the union of their coverage masks (ties: arrival
      // order); without masks, the first two. Of the pair, the holder with
      // fewer covered cells sends (ties: the earlier one).
      std::size_t bi = 0, bj = 1;
      bool allKnown = true;
      for (int r : queue)
      {
        allKnown = allKnown && known[static_cast<std::size_t>(r)];
      }
      if (allKnown && queue.size() > 2)
      {
        int best = 0;
        bool have = false;
        for (std::size_t i = 0; i < queue.size(); ++i)
        {
          for (std::size_t j = i + 1; j < queue.size(); ++j)
          {
            const int u = unionTotal(queue[i], queue[j]);
            if (!have || u < best)
            {
              best = u;
              bi = i;
              bj = j;
              have = true;
            }
          }
        }
      }
      int a = queue[bi], b = queue[bj];
      if (allKnown && total(b) < total(a))
      {
        std::swap(a, b);
      }
      queue.erase(queue.begin() + static_cast<std::ptrdiff_t>(bj));
      queue.erase(queue.begin() + static_cast<std::ptrdiff_t>(bi));
      if (allKnown)
      {
        const std::uint64_t* ea = mask(a);
        std::uint64_t* eb = mask(b);
        for (std::size_t k = 0; k < MaskWords; ++k)
        {
          eb[k] |= ea[k];
        }
      }
      else
      {
        known[static_cast<std::size_t>(b)] = 0;
      }
      this->Pairs.emplace_back(a, b);
      order(a, OrderSend, b, 0);
      order(b, OrderReceive, a, 0);
      finishedSenders.push_back(a);
      --holders;
      ++outstanding;
    }
  }
}

} // namespace sortlast
