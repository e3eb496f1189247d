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

// Cells in the union of two coverage masks.
int UnionCells(const std::uint64_t* a, const std::uint64_t* b)
{
  int s = 0;
  for (std::size_t k = 0; k < MaskWords; ++k)
  {
    s += __builtin_popcountll(a[k] | b[k]);
  }
  return s;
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

std::pair<int, int> CompositeDynamicPairing::PlanPair(
  int finalHolders, const std::vector<const std::uint64_t*>& masks, std::size_t ready)
{
  const std::size_t h = masks.size();
  const std::size_t groups = static_cast<std::size_t>(std::max(finalHolders, 1));
  if (h <= groups || ready < 2)
  {
    return { -1, -1 };
  }
  // The plan: join the two groups whose union has the fewest cells (ties:
  // the earliest pair) until `groups` are left. u holds the groups' pairwise
  // union cells, updated for the joined group only: O(h^2) unions in all.
  std::vector<int> group(h);
  std::vector<std::uint64_t> gm(h * MaskWords);
  for (std::size_t i = 0; i < h; ++i)
  {
    group[i] = static_cast<int>(i);
    std::memcpy(&gm[i * MaskWords], masks[i], 8 * MaskWords);
  }
  std::vector<int> u(h * h, 0);
  for (std::size_t i = 0; i < h; ++i)
  {
    for (std::size_t j = i + 1; j < h; ++j)
    {
      u[i * h + j] = UnionCells(&gm[i * MaskWords], &gm[j * MaskWords]);
    }
  }
  std::vector<char> alive(h, 1);
  for (std::size_t left = h; left > groups; --left)
  {
    std::size_t bi = 0, bj = 0;
    int best = -1;
    for (std::size_t i = 0; i < h; ++i)
    {
      for (std::size_t j = i + 1; alive[i] && j < h; ++j)
      {
        if (alive[j] && (best < 0 || u[i * h + j] < best))
        {
          best = u[i * h + j];
          bi = i;
          bj = j;
        }
      }
    }
    alive[bj] = 0;
    for (std::size_t k = 0; k < MaskWords; ++k)
    {
      gm[bi * MaskWords + k] |= gm[bj * MaskWords + k];
    }
    for (std::size_t k = 0; k < h; ++k)
    {
      if (group[k] == static_cast<int>(bj))
      {
        group[k] = static_cast<int>(bi);
      }
      if (alive[k] && k != bi)
      {
        u[std::min(k, bi) * h + std::max(k, bi)] = UnionCells(&gm[bi * MaskWords], &gm[k * MaskWords]);
      }
    }
  }
  // Of the ready holders, the pair of one group whose union is smallest.
  std::pair<int, int> pick{ -1, -1 };
  int best = -1;
  for (std::size_t i = 0; i < ready && i < h; ++i)
  {
    for (std::size_t j = i + 1; j < ready && j < h; ++j)
    {
      if (group[i] == group[j])
      {
        const int c = UnionCells(masks[i], masks[j]);
        if (best < 0 || c < best)
        {
          best = c;
          pick = { static_cast<int>(i), static_cast<int>(j) };
        }
      }
    }
  }
  return pick;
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
  std::vector<char> holding(static_cast<std::size_t>(size), 0); // arrived, data not sent yet
  auto mask = [&](int r) { return cover.data() + static_cast<std::size_t>(r) * MaskWords; };
  auto total = [&](int r) { return UnionCells(mask(r), mask(r)); };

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
      else
      {
        holding[static_cast<std::size_t>(r)] = 1;
        if (got == sizeof(m))
        {
          std::memcpy(mask(r), m + 4, 8 * MaskWords);
          known[static_cast<std::size_t>(r)] = 1;
        }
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
        holding[static_cast<std::size_t>(next)] = 0;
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
      // With every queued holder's coverage known: PlanPair over the known
      // holders (the queued ones first, in arrival order, then those still
      // merging), which may say wait. Without masks, the first two.
      std::size_t bi = 0, bj = 1;
      bool allKnown = true;
      for (int r : queue)
      {
        allKnown = allKnown && known[static_cast<std::size_t>(r)];
      }
      if (allKnown)
      {
        std::vector<int> who(queue.begin(), queue.end());
        for (int r = 1; r < size; ++r)
        {
          if (holding[static_cast<std::size_t>(r)] && known[static_cast<std::size_t>(r)] &&
            std::find(queue.begin(), queue.end(), r) == queue.end())
          {
            who.push_back(r);
          }
        }
        std::vector<const std::uint64_t*> masks;
        for (int r : who)
        {
          masks.push_back(mask(r));
        }
        const std::pair<int, int> pr = PlanPair(finalHolders, masks, queue.size());
        if (pr.first < 0)
        {
          break; // wait for more READYs
        }
        bi = static_cast<std::size_t>(std::min(pr.first, pr.second));
        bj = static_cast<std::size_t>(std::max(pr.first, pr.second));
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
      holding[static_cast<std::size_t>(a)] = 0;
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
