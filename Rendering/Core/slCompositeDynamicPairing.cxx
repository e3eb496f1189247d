#include "slCompositeDynamicPairing.h"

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
  bool ok = this->SendSmall(ready, 0, TagReady);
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
      // The last two holders (or the only one) send to the root, each as
      // soon as it is ready, instead of merging into one holder first: the
      // largest message is then the composite of about half the ranks, not
      // of all but the root (P = 8, zoomed molecule: 7.3 MB -> see
      // Benchmarks/results/compositor.md), and the root merges the first
      // while the other pair may still be merging.
      while (holders <= 2 && !queue.empty())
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
          // The other holder is still merging: the root would only wait.
          this->CanonicalizeOwn();
        }
      }
    }

    std::int32_t m[4];
    if (!this->ReceiveSmall(m, Communicator::AnySource, TagReady))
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
    }
    else
    {
      --outstanding;
    }
    if (sizesOk && matches)
    {
      queue.push_back(r);
    }
    while (sizesOk && queue.size() >= 2 && holders > 2)
    {
      const int a = queue.front();
      queue.pop_front();
      const int b = queue.front();
      queue.pop_front();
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
