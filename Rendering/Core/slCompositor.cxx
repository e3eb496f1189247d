#include "slCompositor.h"

#include "slCompositeBinarySwap.h"
#include "slCompositeDynamicPairing.h"
#include "slCompositePairwiseTree.h"

#include <algorithm>
#include <chrono>

namespace sortlast
{

namespace
{
using Clock = std::chrono::steady_clock;

struct StageTimer
{
  double& Target;
  Clock::time_point Start = Clock::now();
  explicit StageTimer(double& target)
    : Target(target)
  {
  }
  ~StageTimer()
  {
    this->Target += std::chrono::duration<double, std::milli>(Clock::now() - this->Start).count();
  }
};
} // namespace

bool Compositor::Composite(
  Communicator& comm, ImageRGBAZ& image, const CompositeOptions& options, CompositeStats* stats)
{
  this->Stats = CompositeStats();
  bool ok = false;
  {
    StageTimer total(this->Stats.TotalMs);
    this->Comm = &comm;
    this->Options = &options;
    this->Width = image.Width;
    this->Height = image.Height;
    this->N = image.NumberOfPixels();
    this->ImageValid = image.Width >= 0 && image.Height >= 0 && this->N <= MaxPixels &&
      image.Color.size() == 4 * this->N && image.Depth.size() == this->N;

    const bool checkFirst = comm.Size() > 1 && !this->ChecksSizesItself();
    if (checkFirst)
    {
      StageTimer t(this->Stats.CheckMs);
      ok = this->AgreeOnSize();
    }
    else
    {
      ok = this->ImageValid || comm.Size() > 1;
    }
    if (ok)
    {
      if (this->ImageValid)
      {
        StageTimer t(this->Stats.LoadMs);
        if (this->Keys.size() < this->N)
        {
          this->Keys.resize(this->N);
        }
        KeysFromImage(image.Color.data(), image.Depth.data(), this->N, this->Keys.data());
        this->Rect = options.Sparse ? ActiveRect(this->Keys.data(), this->Width, this->Height)
                                    : PixelRect{ 0, 0, this->Width, this->Height };
      }
      ok = comm.Size() > 1 ? this->Run() : true;
      if (ok && comm.Rank() == 0)
      {
        StageTimer t(this->Stats.StoreMs);
        ImageFromKeys(
          this->Keys.data(), this->N, options.Background, image.Color.data(), image.Depth.data());
      }
    }
  }
  if (stats)
  {
    *stats = this->Stats;
  }
  return ok;
}

bool Compositor::AgreeOnSize()
{
  const int rank = this->Comm->Rank();
  const int size = this->Comm->Size();
  const std::int32_t w = this->ImageValid ? this->Width : -1;
  const std::int32_t h = this->ImageValid ? this->Height : -1;
  std::int32_t v[4] = { w, w, h, h }; // min w, max w, min h, max h
  bool ok = true;
  int s = 1;
  for (; s < size; s <<= 1)
  {
    if (rank & s)
    {
      ok = this->SendSmall(v, rank - s, TagCheckUp) && ok;
      break;
    }
    if (rank + s < size)
    {
      std::int32_t u[4];
      ok = this->ReceiveSmall(u, rank + s, TagCheckUp) && ok;
      v[0] = std::min(v[0], u[0]);
      v[1] = std::max(v[1], u[1]);
      v[2] = std::min(v[2], u[2]);
      v[3] = std::max(v[3], u[3]);
    }
  }
  std::int32_t verdict[4] = { 0, 0, 0, 0 };
  if (rank == 0)
  {
    verdict[0] = (ok && v[0] == v[1] && v[2] == v[3] && v[0] >= 0 && v[2] >= 0) ? 1 : 0;
  }
  else
  {
    ok = this->ReceiveSmall(verdict, rank - s, TagCheckDown) && ok;
  }
  for (s >>= 1; s >= 1; s >>= 1)
  {
    if (rank + s < size)
    {
      ok = this->SendSmall(verdict, rank + s, TagCheckDown) && ok;
    }
  }
  return ok && verdict[0] == 1;
}

bool Compositor::SendSmall(const std::int32_t msg[4], int dest, int tag)
{
  StageTimer t(this->Stats.CommunicateMs);
  this->Stats.BytesSent += 16;
  this->Stats.MessagesSent += 1;
  return this->Comm->Send(msg, 16, dest, tag);
}

bool Compositor::ReceiveSmall(std::int32_t msg[4], int source, int tag, int* from)
{
  StageTimer t(this->Stats.CommunicateMs);
  std::size_t got = 0;
  const bool ok = this->Comm->Receive(msg, 16, source, tag, &got, from);
  this->Stats.BytesReceived += static_cast<std::int64_t>(got);
  this->Stats.MessagesReceived += 1;
  return ok && got == 16;
}

void Compositor::EnsureReceiveCapacity(std::size_t bytes)
{
  const std::size_t words = (bytes + 7) / 8;
  if (this->ReceiveBuffer.size() < words)
  {
    this->ReceiveBuffer.resize(words);
  }
}

bool Compositor::SendSpan(int dest, int tag, std::size_t begin, std::size_t end)
{
  const std::size_t n = end - begin;
  const void* data = this->Keys.data() + begin;
  std::size_t bytes = 8 * n;
  if (this->Options->Sparse)
  {
    StageTimer t(this->Stats.EncodeMs);
    bytes = EncodeSparse(
      this->Keys.data(), this->Width, begin, end, this->Rect, this->SendBuffer, this->RunsScratch);
    data = this->SendBuffer.data();
  }
  StageTimer t(this->Stats.CommunicateMs);
  this->Stats.BytesSent += static_cast<std::int64_t>(bytes);
  this->Stats.MessagesSent += 1;
  return this->Comm->Send(data, bytes, dest, tag);
}

bool Compositor::Decode(std::size_t bytes, std::size_t begin, std::size_t end, bool copy)
{
  StageTimer t(this->Stats.MergeMs);
  const std::size_t n = end - begin;
  PixelKey* dst = this->Keys.data() + begin;
  if (!this->Options->Sparse)
  {
    if (bytes != 8 * n)
    {
      return false;
    }
    if (!copy) // a copy was received in place
    {
      MergeKeys(dst, this->ReceiveBuffer.data(), n);
    }
    return true;
  }
  PixelRect r;
  const bool ok = copy ? CopySparse(this->ReceiveBuffer.data(), bytes, dst, n, &r)
                       : MergeSparse(this->ReceiveBuffer.data(), bytes, dst, n, &r);
  if (ok)
  {
    this->Rect = UnionRect(this->Rect, r);
  }
  return ok;
}

bool Compositor::ReceiveSpan(int source, int tag, std::size_t begin, std::size_t end, bool copy)
{
  const std::size_t n = end - begin;
  const std::size_t capacity = this->Options->Sparse ? SparseBound(n) : 8 * n;
  void* target;
  if (copy && !this->Options->Sparse)
  {
    target = this->Keys.data() + begin; // straight into place, no copy
  }
  else
  {
    this->EnsureReceiveCapacity(capacity);
    target = this->ReceiveBuffer.data();
  }
  std::size_t got = 0;
  bool ok;
  {
    StageTimer t(this->Stats.CommunicateMs);
    ok = this->Comm->Receive(target, capacity, source, tag, &got, nullptr);
    this->Stats.BytesReceived += static_cast<std::int64_t>(got);
    this->Stats.MessagesReceived += 1;
  }
  return ok && this->Decode(got, begin, end, copy);
}

bool Compositor::ExchangeSpan(int partner, int tag, std::size_t sendBegin, std::size_t sendEnd,
  std::size_t keepBegin, std::size_t keepEnd)
{
  const void* data = this->Keys.data() + sendBegin;
  std::size_t bytes = 8 * (sendEnd - sendBegin);
  if (this->Options->Sparse)
  {
    StageTimer t(this->Stats.EncodeMs);
    bytes = EncodeSparse(this->Keys.data(), this->Width, sendBegin, sendEnd, this->Rect,
      this->SendBuffer, this->RunsScratch);
    data = this->SendBuffer.data();
  }
  const std::size_t n = keepEnd - keepBegin;
  const std::size_t capacity = this->Options->Sparse ? SparseBound(n) : 8 * n;
  this->EnsureReceiveCapacity(capacity);
  std::size_t got = 0;
  bool ok;
  {
    StageTimer t(this->Stats.CommunicateMs);
    ok = this->Comm->SendReceive(
      data, bytes, partner, tag, this->ReceiveBuffer.data(), capacity, partner, tag, &got);
    this->Stats.BytesSent += static_cast<std::int64_t>(bytes);
    this->Stats.MessagesSent += 1;
    this->Stats.BytesReceived += static_cast<std::int64_t>(got);
    this->Stats.MessagesReceived += 1;
  }
  return ok && this->Decode(got, keepBegin, keepEnd, false);
}

std::unique_ptr<Compositor> CreateCompositor(CompositeAlgorithm algorithm)
{
  switch (algorithm)
  {
    case CompositeAlgorithm::PairwiseTree:
      return std::make_unique<CompositePairwiseTree>();
    case CompositeAlgorithm::BinarySwap:
      return std::make_unique<CompositeBinarySwap>();
    case CompositeAlgorithm::DynamicPairing:
      return std::make_unique<CompositeDynamicPairing>();
  }
  return nullptr;
}

const char* CompositeAlgorithmName(CompositeAlgorithm algorithm)
{
  switch (algorithm)
  {
    case CompositeAlgorithm::PairwiseTree:
      return "pairwise-tree";
    case CompositeAlgorithm::BinarySwap:
      return "binary-swap";
    case CompositeAlgorithm::DynamicPairing:
      return "dynamic-pairing";
  }
  return "unknown";
}

} // namespace sortlast
