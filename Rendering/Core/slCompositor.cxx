#include "slCompositor.h"

#include "slCompositeBinarySwap.h"
#include "slCompositeDirectSend.h"
#include "slCompositeDynamicPairing.h"
#include "slCompositePairwiseTree.h"

#include <algorithm>
#include <chrono>
#include <cstring>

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
    this->Color = image.Color.data();
    this->Depth = image.Depth.data();
    this->RowMap = nullptr;
    this->HintKnown = false;
    this->OutsideCanonical = false;
    this->OwnCanonical = false;
    this->ImpliedOutside = false;
    this->TrackOwnRect = false;
    this->OwnActiveRect = PixelRect();
    this->LazyRows = false;
    this->ChunkPixels = DefaultChunkPixels;
    this->LazyRect = PixelRect();
    this->CanonicalSpans.clear();
    this->ReceivedRect = PixelRect();
    this->HintRect = PixelRect();
    const bool bounded = options.Sparse && options.BoundedResult;
    if (this->ImageValid && image.Bounds.Known)
    {
      const ImageBounds& b = image.Bounds;
      PixelRect r;
      r.X0 = std::max(b.X0, 0);
      r.Y0 = std::max(b.Y0, 0);
      r.X1 = std::min(b.X1, this->Width);
      r.Y1 = std::min(b.Y1, this->Height);
      this->HintRect = r.Empty() ? PixelRect() : r;
      this->HintKnown = true;
      this->OutsideCanonical =
        std::memcmp(b.ClearColor, options.Background, 4) == 0 && !b.OutsideImplied;
      // The strong hint: every inactive pixel is the background already, and
      // sparse merges write only active pixels, full ones never replace a
      // pixel by an inactive one (all inactive keys are equal): the image
      // stays canonical, no pass needed (MergeFinal degrades to Merge).
      this->OwnCanonical = this->OutsideCanonical && b.InsideCanonical;
    }
    image.Bounds = ImageBounds(); // the image is merged into: the hint goes stale
    // Rank 0's pixels outside its own active rectangle are inactive: the
    // bounded result defines them as the background, so nothing of them is
    // read again or canonicalised (the rectangle: the hint's, else, for the
    // algorithms that want it (BoundedScansOwnRect), one scan made after the
    // size check so that the other ranks start meanwhile). Without any hint,
    // pairwise and dynamic pairing instead find the rectangle on the way
    // (TrackOwnRect, LazyRows): there the scan came before the first receive
    // and was measured to cost more than it saved.
    const bool ownRect = bounded && this->ImageValid && comm.Rank() == 0 && !this->OutsideCanonical;
    auto findOwnRect = [&] {
      if (!this->HintKnown && !this->BoundedScansOwnRect())
      {
        this->TrackOwnRect = true;
        return;
      }
      if (!this->HintKnown)
      {
        StageTimer t(this->Stats.LoadMs);
        this->HintRect = ActiveRect(this->Depth, this->Width, this->Height);
        this->HintKnown = true;
      }
      this->OutsideCanonical = true;
      this->ImpliedOutside = true;
    };

    if (comm.Size() <= 1)
    {
      ok = this->ImageValid;
      if (ok)
      {
        if (ownRect)
        {
          findOwnRect();
        }
        this->CanonicalizeOwn();
      }
    }
    else
    {
      ok = true;
      if (!this->ChecksSizesItself())
      {
        StageTimer t(this->Stats.CheckMs);
        ok = this->AgreeOnSize();
      }
      if (ok && ownRect)
      {
        findOwnRect();
      }
      this->RectKnown = this->HintKnown;
      this->Rect = this->HintRect;
      ok = ok && this->Run();
    }
    if (ok && bounded && comm.Rank() == 0)
    {
      this->FinishBounds(image);
    }
  }
  if (stats)
  {
    *stats = this->Stats;
  }
  return ok;
}

void Compositor::FinishBounds(ImageRGBAZ& image)
{
  // Every active pixel of the composite is rank 0's own (inside HintRect) or
  // came in a sparse span (inside ReceivedRect).
  const PixelRect f = UnionRect(
    UnionRect(this->TrackOwnRect ? this->OwnActiveRect : this->HintRect, this->ReceivedRect),
    this->LazyRect);
  if (this->LazyRows && !f.Empty())
  {
    StageTimer t(this->Stats.MergeMs);
    CanonicalizeOutsideExtents(this->Color, this->Depth, this->Width, f, this->Options->Background,
      this->RowFirst.data(), this->RowLast.data());
  }
  if (this->ImpliedOutside && !f.Empty())
  {
    // Inside HintRect the final merges canonicalised; the rest of the result
    // rectangle holds rank 0's own inactive pixels (not yet canonical) and
    // received active ones: canonicalise it, as up to four rectangles.
    StageTimer t(this->Stats.MergeMs);
    const PixelRect& h = this->HintRect;
    PixelRect parts[4];
    int count = 0;
    if (h.Empty())
    {
      parts[count++] = f;
    }
    else
    {
      const int ya = std::max(f.Y0, h.Y0), yb = std::min(f.Y1, h.Y1);
      parts[count++] = PixelRect{ f.X0, f.Y0, f.X1, std::min(f.Y1, h.Y0) };   // below
      parts[count++] = PixelRect{ f.X0, std::max(f.Y0, h.Y1), f.X1, f.Y1 };   // above
      parts[count++] = PixelRect{ f.X0, ya, std::min(f.X1, h.X0), yb };       // left
      parts[count++] = PixelRect{ std::max(f.X0, h.X1), ya, f.X1, yb };       // right
    }
    for (int k = 0; k < count; ++k)
    {
      if (!parts[k].Empty())
      {
        CanonicalizeRange(this->Color, this->Depth, this->Width, 0, this->N,
          this->Options->Background, &parts[k]);
      }
    }
  }
  ImageBounds& b = image.Bounds;
  b = ImageBounds();
  b.Known = true;
  b.X0 = f.X0;
  b.Y0 = f.Y0;
  b.X1 = f.X1;
  b.Y1 = f.Y1;
  std::memcpy(b.ClearColor, this->Options->Background, 4);
  b.InsideCanonical = true;
  b.OutsideImplied = this->ImpliedOutside || this->LazyRows;
}

void Compositor::CanonicalizeOwn()
{
  if (this->OwnCanonical || !this->ImageValid)
  {
    return;
  }
  StageTimer t(this->Stats.LoadMs);
  this->OwnCanonical = true;
  CanonicalizeRange(this->Color, this->Depth, this->Width, 0, this->N, this->Options->Background,
    this->OutsideCanonical ? &this->HintRect : nullptr,
    this->TrackOwnRect ? &this->OwnActiveRect : nullptr);
}

bool Compositor::MayFuseCanonical() const
{
  // The encode scans the whole image when no rectangle is known, else Rect,
  // which holds HintRect: the region a MergeFinal canonicalises (everything,
  // or HintRect when the outside is canonical).
  return this->Options->Sparse && this->ImageValid && this->Comm->Rank() == 0 &&
    !this->OwnCanonical && (!this->RectKnown || this->OutsideCanonical);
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

bool Compositor::SendBytes(const void* data, std::size_t bytes, int dest, int tag)
{
  StageTimer t(this->Stats.CommunicateMs);
  this->Stats.BytesSent += static_cast<std::int64_t>(bytes);
  this->Stats.MessagesSent += 1;
  return this->Comm->Send(data, bytes, dest, tag);
}

bool Compositor::ReceiveBytes(void* data, std::size_t capacity, int source, int tag, std::size_t* got)
{
  StageTimer t(this->Stats.CommunicateMs);
  *got = 0;
  const bool ok = this->Comm->Receive(data, capacity, source, tag, got, nullptr);
  this->Stats.BytesReceived += static_cast<std::int64_t>(*got);
  this->Stats.MessagesReceived += 1;
  return ok;
}

void Compositor::LearnRect()
{
  StageTimer t(this->Stats.EncodeMs);
  this->Rect = ActiveRect(this->Depth, this->Width, this->Height);
  this->RectKnown = true;
}

bool Compositor::SendSpan(int dest, int tag, std::size_t begin, std::size_t end)
{
  const std::size_t n = end - begin;
  const std::size_t minPixels = this->ChunkPixels;
  this->ChunkPixels = DefaultChunkPixels;
  if (!this->Options->Sparse)
  {
    return this->SendBytes(this->Color + 4 * begin, 4 * n, dest, tag) &&
      this->SendBytes(this->Depth + begin, 4 * n, dest, tag);
  }
  return this->SendSparseChunks(dest, tag, begin, end, minPixels);
}

namespace
{
// Chunking of sparse spans into whole rows: at most this many chunks (and
// at least ChunkPixels, by default DefaultChunkPixels, pixels to scan per
// chunk: the per-message cost stays small).
constexpr std::size_t MaxChunks = 16;

// End of chunk k (1-based) of `chunks` over rows [yA, yB): the first and the
// last chunk are half as tall as the others, so the pipeline fills (receiver
// idle until chunk 1 is encoded) and drains (sender idle while the last one
// is decoded) in half the time.
std::size_t ChunkEndRow(std::size_t yA, std::size_t yB, std::size_t k, std::size_t chunks)
{
  if (chunks < 3)
  {
    return yA + (yB - yA) * k / chunks;
  }
  const std::size_t total = 2 * chunks - 2; // 1 + 2 (chunks - 2) + 1 half-units
  const std::size_t units = k == chunks ? total : 2 * k - 1;
  return yA + (yB - yA) * units / total;
}
} // namespace

void Compositor::PlanChunks(std::size_t begin, std::size_t end, std::size_t minPixels,
  std::vector<std::size_t>& bounds, PixelRect* scanRect, bool* learn)
{
  bounds.clear();
  bounds.push_back(begin);
  const std::size_t w = static_cast<std::size_t>(this->Width > 0 ? this->Width : 1);
  const bool whole = begin == 0 && end == this->N && !this->RowMap;
  *learn = false;
  if (end - begin < 2 * minPixels)
  {
    *scanRect = this->Rect; // one chunk; Encode() knows what to do
    bounds.push_back(end);
    return;
  }
  // Rows to scan: the known rectangle's, else the whole span's (learning the
  // exact rectangle on the way; kept for later encodes only when the span is
  // the whole image). With a row map the span's rows are virtual (spread
  // over the image): chunks split those between the first and the last
  // that lie in the rectangle evenly (the rows before and after go with the
  // first and the last chunk: no message for rows known empty), and the
  // rows in the rectangle give the pixels to scan.
  *learn = !this->RectKnown;
  const PixelRect scan = *learn ? PixelRect{ 0, 0, this->Width, this->Height } : this->Rect;
  *scanRect = scan;
  std::size_t yA = begin / w, yB = (end + w - 1) / w;
  std::size_t scanPixels = 0;
  if (this->RowMap)
  {
    const auto inRect = [&](std::size_t v) {
      return this->RowMap[v] >= scan.Y0 && this->RowMap[v] < scan.Y1;
    };
    std::size_t rows = 0;
    for (std::size_t v = yA; v < yB && !scan.Empty(); ++v)
    {
      rows += inRect(v) ? 1 : 0;
    }
    while (rows && !inRect(yA))
    {
      ++yA;
    }
    while (rows && !inRect(yB - 1))
    {
      --yB;
    }
    scanPixels = rows * static_cast<std::size_t>(scan.X1 - scan.X0);
  }
  else
  {
    if (!scan.Empty())
    {
      yA = std::max(yA, static_cast<std::size_t>(scan.Y0));
      yB = std::min(yB, static_cast<std::size_t>(scan.Y1));
    }
    scanPixels = (scan.Empty() || yB <= yA) ? 0 : (yB - yA) * static_cast<std::size_t>(scan.X1 - scan.X0);
  }
  const std::size_t chunks = std::max<std::size_t>(1, std::min(MaxChunks, scanPixels / minPixels));
  for (std::size_t k = 1; k < chunks; ++k)
  {
    const std::size_t b = std::min(end, std::max(bounds.back(), ChunkEndRow(yA, yB, k, chunks) * w));
    if (b > bounds.back())
    {
      bounds.push_back(b);
    }
  }
  if (end > bounds.back() || bounds.size() == 1)
  {
    bounds.push_back(end);
  }
}

std::size_t Compositor::EncodeChunk(
  std::size_t a, std::size_t b, const PixelRect& scan, bool single, PixelRect* exact)
{
  if (single)
  {
    return this->Encode(a, b);
  }
  StageTimer t(this->Stats.EncodeMs);
  PixelRect bounds;
  const std::size_t bytes = EncodeSparse(this->Color, this->Depth, this->Width, a, b, scan, this->SendBuffer,
    this->RunsScratch, this->RowMap, &bounds);
  *exact = UnionRect(*exact, bounds);
  return bytes;
}

bool Compositor::SendSparseChunks(
  int dest, int tag, std::size_t begin, std::size_t end, std::size_t minPixels)
{
  PixelRect scan, exact;
  bool learn = false;
  this->PlanChunks(begin, end, minPixels, this->ChunkBounds, &scan, &learn);
  const bool single = this->ChunkBounds.size() == 2 && !learn;
  bool ok = true;
  for (std::size_t k = 0; k + 1 < this->ChunkBounds.size(); ++k)
  {
    const std::size_t bytes =
      this->EncodeChunk(this->ChunkBounds[k], this->ChunkBounds[k + 1], scan, single, &exact);
    ok = this->SendBytes(this->SendBuffer.data(), bytes, dest, tag) && ok;
  }
  if (learn && this->ChunkBounds.front() == 0 && this->ChunkBounds.back() == this->N && !this->RowMap)
  {
    this->RectKnown = true;
    this->Rect = exact;
  }
  return ok;
}

bool Compositor::ReceiveSparseChunks(
  int source, int tag, std::size_t begin, std::size_t end, SparseDecode mode)
{
  const std::size_t capacity = SparseBound(end - begin);
  if (this->ReceiveBuffer.size() < capacity / 8)
  {
    this->ReceiveBuffer.resize(capacity / 8);
  }
  std::size_t pos = begin;
  do
  {
    std::size_t got = 0;
    if (!this->ReceiveBytes(this->ReceiveBuffer.data(), SparseBound(end - pos), source, tag, &got) ||
      got < sizeof(SparseHeader))
    {
      return false;
    }
    SparseHeader h;
    std::memcpy(&h, this->ReceiveBuffer.data(), sizeof(h));
    if (h.Pixels > end - pos || (h.Pixels == 0 && pos < end))
    {
      return false;
    }
    if (!this->Decode(this->ReceiveBuffer.data(), got, pos, pos + h.Pixels, mode))
    {
      return false;
    }
    pos += h.Pixels;
  } while (pos < end);
  return true;
}

std::size_t Compositor::Encode(std::size_t begin, std::size_t end, bool canonicalize)
{
  StageTimer t(this->Stats.EncodeMs);
  if (canonicalize)
  {
    // Rank 0 gives this span away and gets its composite back at the end
    // (nothing merges into it meanwhile): canonicalise it now, while the
    // encoder has each block in cache, instead of reading it all again in
    // the gather's MergeFinal.
    const PixelRect scan = this->RectKnown ? this->Rect : PixelRect{ 0, 0, this->Width, this->Height };
    PixelRect exact;
    const std::size_t bytes = EncodeSparseCanonicalize(this->Color, this->Depth, this->Width, begin,
      end, scan, this->SendBuffer, this->RunsScratch, this->Options->Background, this->RowMap, &exact);
    this->CanonicalSpans.push_back(begin);
    this->CanonicalSpans.push_back(end);
    if (this->TrackOwnRect)
    {
      this->OwnActiveRect = UnionRect(this->OwnActiveRect, exact);
    }
    if (!this->RectKnown && begin == 0 && end == this->N && !this->RowMap)
    {
      this->RectKnown = true;
      this->Rect = exact;
    }
    return bytes;
  }
  if (!this->RectKnown)
  {
    // No rectangle known: scan the whole span, in the same pass as the
    // encoding (no separate ActiveRect pass over the whole image: of the
    // span's rows only the encoder's own reads). The exact rectangle it finds
    // is kept for later encodes when the span is the whole image; a part of
    // the image says nothing about the rest, so the next span is scanned
    // whole too (together the spans a rank sends cover each pixel about once).
    const bool whole = begin == 0 && end == this->N && !this->RowMap;
    PixelRect exact;
    const std::size_t bytes = EncodeSparse(this->Color, this->Depth, this->Width, begin, end,
      PixelRect{ 0, 0, this->Width, this->Height }, this->SendBuffer, this->RunsScratch,
      this->RowMap, &exact);
    if (whole)
    {
      this->RectKnown = true;
      this->Rect = exact;
    }
    return bytes;
  }
  return EncodeSparse(this->Color, this->Depth, this->Width, begin, end, this->Rect,
    this->SendBuffer, this->RunsScratch, this->RowMap);
}

bool Compositor::Decode(
  const void* data, std::size_t bytes, std::size_t begin, std::size_t end, SparseDecode mode)
{
  StageTimer t(this->Stats.MergeMs);
  if (mode == SparseDecode::MergeFinal && this->OwnCanonical)
  {
    mode = SparseDecode::Merge;
  }
  for (std::size_t k = 0; mode == SparseDecode::MergeFinal && k < this->CanonicalSpans.size(); k += 2)
  {
    if (this->CanonicalSpans[k] <= begin && end <= this->CanonicalSpans[k + 1])
    {
      mode = SparseDecode::Merge;
    }
  }
  const std::size_t w = static_cast<std::size_t>(this->Width > 0 ? this->Width : 1);
  const bool lazy = this->TrackOwnRect && mode == SparseDecode::MergeFinal && !this->RowMap &&
    begin % w == 0 && (end % w == 0 || end == this->N) && this->Width > 0;
  PixelRect r;
  const bool ok = DecodeSparse(data, bytes, this->Color, this->Depth, this->Width, begin, end,
    lazy ? SparseDecode::Merge : mode, this->Options->Background, &r, this->RowMap,
    this->OutsideCanonical ? &this->HintRect : nullptr,
    this->TrackOwnRect ? &this->OwnActiveRect : nullptr);
  if (ok && lazy)
  {
    // The rows are final now (a MergeFinal is the last merge into them).
    if (!this->LazyRows)
    {
      this->LazyRows = true;
      this->RowFirst.assign(static_cast<std::size_t>(this->Height), -1);
      this->RowLast.assign(static_cast<std::size_t>(this->Height), -1);
    }
    CanonicalizeRowExtents(this->Color, this->Depth, this->Width, static_cast<int>(begin / w),
      static_cast<int>((end + w - 1) / w), this->Options->Background, this->RowFirst.data(),
      this->RowLast.data(), &this->LazyRect);
  }
  if (ok && mode != SparseDecode::Cull) // a cull writes none of the sender's pixels
  {
    if (this->RectKnown)
    {
      this->Rect = UnionRect(this->Rect, r);
    }
    this->ReceivedRect = UnionRect(this->ReceivedRect, r);
  }
  return ok;
}

bool Compositor::ReceiveSpan(int source, int tag, std::size_t begin, std::size_t end, SparseDecode mode)
{
  const std::size_t n = end - begin;
  std::size_t got1 = 0, got2 = 0;
  if (!this->Options->Sparse)
  {
    if (mode == SparseDecode::Copy) // straight into place
    {
      return this->ReceiveBytes(this->Color + 4 * begin, 4 * n, source, tag, &got1) &&
        this->ReceiveBytes(this->Depth + begin, 4 * n, source, tag, &got2) && got1 == 4 * n &&
        got2 == 4 * n;
    }
    if (this->ReceiveColor.size() < n)
    {
      this->ReceiveColor.resize(n);
      this->ReceiveDepth.resize(n);
    }
    if (!this->ReceiveBytes(this->ReceiveColor.data(), 4 * n, source, tag, &got1) ||
      !this->ReceiveBytes(this->ReceiveDepth.data(), 4 * n, source, tag, &got2) || got1 != 4 * n ||
      got2 != 4 * n)
    {
      return false;
    }
    StageTimer t(this->Stats.MergeMs);
    MergeImageSpan(this->Color + 4 * begin, this->Depth + begin,
      reinterpret_cast<const std::uint8_t*>(this->ReceiveColor.data()),
      reinterpret_cast<const float*>(this->ReceiveDepth.data()), n,
      mode == SparseDecode::MergeFinal && !this->OwnCanonical ? this->Options->Background : nullptr);
    return true;
  }
  return this->ReceiveSparseChunks(source, tag, begin, end, mode);
}

bool Compositor::ExchangeSpan(int partner, int tag, std::size_t sendBegin, std::size_t sendEnd,
  std::size_t keepBegin, std::size_t keepEnd, SparseDecode mode)
{
  const std::size_t ns = sendEnd - sendBegin;
  const std::size_t nk = keepEnd - keepBegin;
  auto exchange = [&](const void* data, std::size_t bytes, void* recv, std::size_t capacity,
                    std::size_t* got) {
    StageTimer t(this->Stats.CommunicateMs);
    *got = 0;
    const bool ok =
      this->Comm->SendReceive(data, bytes, partner, tag, recv, capacity, partner, tag, got);
    this->Stats.BytesSent += static_cast<std::int64_t>(bytes);
    this->Stats.MessagesSent += 1;
    this->Stats.BytesReceived += static_cast<std::int64_t>(*got);
    this->Stats.MessagesReceived += 1;
    return ok;
  };
  std::size_t got1 = 0, got2 = 0;
  if (!this->Options->Sparse)
  {
    if (this->ReceiveColor.size() < nk)
    {
      this->ReceiveColor.resize(nk);
      this->ReceiveDepth.resize(nk);
    }
    if (!exchange(this->Color + 4 * sendBegin, 4 * ns, this->ReceiveColor.data(), 4 * nk, &got1) ||
      !exchange(this->Depth + sendBegin, 4 * ns, this->ReceiveDepth.data(), 4 * nk, &got2) ||
      got1 != 4 * nk || got2 != 4 * nk)
    {
      return false;
    }
    StageTimer t(this->Stats.MergeMs);
    MergeImageSpan(this->Color + 4 * keepBegin, this->Depth + keepBegin,
      reinterpret_cast<const std::uint8_t*>(this->ReceiveColor.data()),
      reinterpret_cast<const float*>(this->ReceiveDepth.data()), nk,
      mode == SparseDecode::MergeFinal && !this->OwnCanonical ? this->Options->Background : nullptr);
    return true;
  }
  // Sparse: one encoding each way. (Exchanging it in row-band chunks, step k
  // = encode, exchange, decode chunk k, was tried: both ranks do the same
  // work at the same time, so it only adds hand-offs, and with more ranks
  // than cores each hand-off can cost a time slice: P = 4 got slower.)
  const std::size_t bytes = this->Encode(sendBegin, sendEnd, this->MayFuseCanonical());
  const std::size_t capacity = SparseBound(nk);
  if (this->ReceiveBuffer.size() < capacity / 8)
  {
    this->ReceiveBuffer.resize(capacity / 8);
  }
  return exchange(this->SendBuffer.data(), bytes, this->ReceiveBuffer.data(), capacity, &got1) &&
    this->Decode(this->ReceiveBuffer.data(), got1, keepBegin, keepEnd, mode);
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
    case CompositeAlgorithm::DirectSend:
      return std::make_unique<CompositeDirectSend>();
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
    case CompositeAlgorithm::DirectSend:
      return "direct-send";
  }
  return "unknown";
}

} // namespace sortlast
