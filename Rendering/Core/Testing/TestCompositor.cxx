// Compositor core tests at P = 1..8 ranks as threads (ThreadCommunicatorGroup
// with synchronous sends, so a protocol that would deadlock over MPI hangs
// here too and the harness timeout fails it).
//
// Every algorithm, full and sparse, must give the serial nearest-depth
// reference (TestCompositorScene.h) BIT FOR BIT, on: odd sizes as IceT's
// OddImageSizes (1x1, 997x1, 1x997, 509x503) and OddProcessCounts (all P in
// 1..8), random empty ranks (RenderEmpty), the root drawing nothing
// (DisplayNoDraw), all ranks empty, W*H < P. Plus: the same compositor
// reused over frames switching full/sparse; sizes disagreeing (false on every
// rank, no message left behind); dynamic pairing under shuffled arrival
// orders, its choice of pairs and its plan (PlanPair, over every order of
// arrival); the kernels (against scalar definitions) and the sparse codec.
// Every case also runs with a bounds hint on the inputs (slImage.h
// ImageBounds, clear colour = background or not), and the hint is shown to be
// used (a pixel outside it is not sent).
//
//   TestCompositor          the quick set
//   TestCompositor large    adds 8192 x 8192 at P = 2
#include "slCheck.h"
#include "slCompositeBinarySwap.h"
#include "slCompositeDynamicPairing.h"
#include "slCompositor.h"
#include "TestCompositorScene.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <numeric>
#include <random>
#include <string>
#include <thread>
#include <utility>

using namespace sortlast;

namespace
{

const CompositeAlgorithm Algorithms[] = { CompositeAlgorithm::PairwiseTree,
  CompositeAlgorithm::BinarySwap, CompositeAlgorithm::DynamicPairing,
  CompositeAlgorithm::DirectSend };

struct Case
{
  std::vector<ImageRGBAZ> Inputs;
  ImageRGBAZ Reference;
};

Case MakeCase(const test::SceneParams& p, const std::uint8_t bg[4])
{
  Case c;
  const auto spheres = test::MakeSpheres(p);
  c.Inputs.resize(static_cast<std::size_t>(p.Ranks));
  for (int r = 0; r < p.Ranks; ++r)
  {
    test::RenderRank(p, spheres, r, c.Inputs[static_cast<std::size_t>(r)]);
  }
  test::ReferenceComposite(c.Inputs, bg, c.Reference);
  return c;
}

// Runs one frame on P threads; returns rank 0's result and every rank's return value.
struct Frame
{
  ImageRGBAZ Result;
  std::vector<int> Returned;
  std::vector<CompositeStats> Stats;
  std::size_t Pending = 0;
};

Frame RunFrame(const std::vector<ImageRGBAZ>& inputs, std::vector<std::unique_ptr<Compositor>>& comps,
  const CompositeOptions& o, const std::vector<int>& delayMs = {})
{
  const int P = static_cast<int>(inputs.size());
  ThreadCommunicatorGroup group(P, true);
  std::vector<ImageRGBAZ> images = inputs;
  Frame f;
  f.Returned.assign(static_cast<std::size_t>(P), -1);
  f.Stats.resize(static_cast<std::size_t>(P));
  group.Run([&](Communicator& c) {
    const auto r = static_cast<std::size_t>(c.Rank());
    if (r < delayMs.size() && delayMs[r] > 0)
    {
      std::this_thread::sleep_for(std::chrono::milliseconds(delayMs[r]));
    }
    f.Returned[r] = comps[r]->Composite(c, images[r], o, &f.Stats[r]) ? 1 : 0;
  });
  f.Pending = group.PendingMessages();
  f.Result = std::move(images[0]);
  return f;
}

std::vector<std::unique_ptr<Compositor>> MakeCompositors(CompositeAlgorithm a, int P)
{
  std::vector<std::unique_ptr<Compositor>> v;
  for (int r = 0; r < P; ++r)
  {
    v.push_back(CreateCompositor(a));
  }
  return v;
}

int failuresReported = 0;

// The inputs with a bounds hint (slImage.h ImageBounds) as a renderer would
// give it: outside a rectangle around the active pixels (exact, or grown by a
// random margin; clipped) every pixel is set to (clear, 1.0f); inside, the
// inactive pixels keep their garbage. `clear` is the background (the outside
// needs no canonicalisation) or, with otherClear, another colour (it does).
// With strong, the inactive pixels inside become (clear, 1.0f) too and the
// hint says so (InsideCanonical).
// The reference does not change: inactive pixels come out as background.
std::vector<ImageRGBAZ> Hinted(const std::vector<ImageRGBAZ>& in, const std::uint8_t bg[4],
  bool otherClear, unsigned seed, bool strong = false)
{
  std::mt19937 g(seed);
  std::vector<ImageRGBAZ> out = in;
  for (ImageRGBAZ& im : out)
  {
    const PixelRect exact = ActiveRect(im.Depth.data(), im.Width, im.Height);
    PixelRect r = exact;
    if (!exact.Empty() && g() % 2)
    {
      r.X0 = std::max(0, r.X0 - static_cast<int>(g() % 4));
      r.Y0 = std::max(0, r.Y0 - static_cast<int>(g() % 4));
      r.X1 = std::min(im.Width, r.X1 + static_cast<int>(g() % 4));
      r.Y1 = std::min(im.Height, r.Y1 + static_cast<int>(g() % 4));
    }
    std::uint8_t clear[4] = { bg[0], bg[1], bg[2], bg[3] };
    if (otherClear)
    {
      clear[0] ^= 0x5a;
      clear[3] ^= 0xff;
    }
    for (int y = 0; y < im.Height; ++y)
    {
      for (int x = 0; x < im.Width; ++x)
      {
        const std::size_t i = static_cast<std::size_t>(y) * im.Width + x;
        if (x >= r.X0 && x < r.X1 && y >= r.Y0 && y < r.Y1 &&
          (!strong || DepthIsActive(im.Depth[i])))
        {
          continue;
        }
        im.Depth[i] = 1.0f;
        std::memcpy(&im.Color[4 * i], clear, 4);
      }
    }
    im.Bounds.Known = true;
    im.Bounds.X0 = r.X0;
    im.Bounds.Y0 = r.Y0;
    im.Bounds.X1 = r.X1;
    im.Bounds.Y1 = r.Y1;
    std::memcpy(im.Bounds.ClearColor, clear, 4);
    im.Bounds.InsideCanonical = strong;
    if (g() % 4 == 0 && !r.Empty()) // out-of-range rectangles are clipped
    {
      im.Bounds.X0 -= 5;
      im.Bounds.Y1 += 7;
    }
  }
  return out;
}

int lazyBoundedFrames = 0; // CheckAll: bounded frames without a hint whose outside is implied

void CheckAll(const Case& c, const char* what, const std::uint8_t bg[4])
{
  const int P = static_cast<int>(c.Inputs.size());
  const std::vector<ImageRGBAZ> hinted[4] = { Hinted(c.Inputs, bg, false, 7u * P + 1),
    Hinted(c.Inputs, bg, true, 7u * P + 2), Hinted(c.Inputs, bg, false, 7u * P + 3, true),
    Hinted(c.Inputs, bg, true, 7u * P + 4, true) };
  for (CompositeAlgorithm a : Algorithms)
  {
    auto comps = MakeCompositors(a, P);
    for (int variant = 0; variant < 15; ++variant)
    {
      // 10..14: sparse with CompositeOptions::BoundedResult
      const bool bounded = variant >= 10;
      const int sparse = bounded ? 1 : variant % 2;
      // 0 none, 1 hint with clear = background, 2 other clear, 3 and 4 the
      // same with the strong hint (inactive pixels inside canonical too)
      const int hint = bounded ? variant - 10 : variant / 2;
      CompositeOptions o;
      o.Sparse = sparse != 0;
      o.BoundedResult = bounded;
      std::memcpy(o.Background, bg, 4);
      Frame f = RunFrame(hint ? hinted[hint - 1] : c.Inputs, comps, o);
      if (bounded)
      {
        // The result's bounds: known, the background, canonical inside; the
        // outside implied exactly when rank 0 had a hint of another clear
        // colour (then the arrays there are its own inactive pixels: depth
        // >= 1). Without any hint rank 0 canonicalises everything and finds
        // the rectangle on the way: exact in memory, and the rectangle is the
        // composite's exact active rectangle (brute force). Filled in, the
        // image is the reference bit for bit.
        // Except: binary swap and direct send scan rank 0's rectangle first,
        // and the final receive of pairwise / dynamic pairing (whole rows, no
        // row map) canonicalises only between each row's first and last
        // active pixel plus the rest of the rectangle: implied outside too
        // (the latter counted, so that the path is shown to run).
        const ImageBounds& b = f.Result.Bounds;
        const bool implied = hint == 2 || hint == 4 || (hint == 0 && b.OutsideImplied);
        const bool scansFirst = a == CompositeAlgorithm::BinarySwap || a == CompositeAlgorithm::DirectSend;
        lazyBoundedFrames += hint == 0 && b.OutsideImplied && !scansFirst ? 1 : 0;
        SL_CHECK(b.Known && b.InsideCanonical && std::memcmp(b.ClearColor, bg, 4) == 0);
        SL_CHECK(b.OutsideImplied == implied);
        if (hint == 0)
        {
          const PixelRect e = ActiveRect(c.Reference.Depth.data(), c.Reference.Width, c.Reference.Height);
          const PixelRect got{ b.X0, b.Y0, b.X1, b.Y1 };
          const bool exact = (e.Empty() && got.Empty()) ||
            (got.X0 == e.X0 && got.Y0 == e.Y0 && got.X1 == e.X1 && got.Y1 == e.Y1);
          SL_CHECK(exact);
          if (!exact && failuresReported++ < 20)
          {
            std::printf("  case %s P=%d %s bounded: rect %d %d %d %d, exact %d %d %d %d\n", what, P,
              CompositeAlgorithmName(a), got.X0, got.Y0, got.X1, got.Y1, e.X0, e.Y0, e.X1, e.Y1);
          }
        }
        bool outsideInactive = true;
        for (int y = 0; y < f.Result.Height; ++y)
        {
          for (int x = 0; x < f.Result.Width; ++x)
          {
            if (!(x >= b.X0 && x < b.X1 && y >= b.Y0 && y < b.Y1))
            {
              outsideInactive = outsideInactive &&
                !DepthIsActive(f.Result.Depth[static_cast<std::size_t>(y) * f.Result.Width + x]);
            }
          }
        }
        SL_CHECK(outsideInactive);
        if (!implied)
        {
          SL_CHECK(test::SameBytes(f.Result, c.Reference)); // exact in memory already
        }
        f.Result.FillOutsideBounds();
        SL_CHECK(!f.Result.Bounds.OutsideImplied);
      }
      const bool same = test::SameBytes(f.Result, c.Reference);
      const bool allTrue = std::all_of(f.Returned.begin(), f.Returned.end(), [](int v) { return v == 1; });
      SL_CHECK(same);
      SL_CHECK(allTrue);
      SL_CHECK(f.Pending == 0);
      if ((!same || !allTrue || f.Pending) && failuresReported++ < 20)
      {
        std::printf("  case %s P=%d %s %s hint %d: same=%d allTrue=%d pending=%zu\n", what, P,
          CompositeAlgorithmName(a), bounded ? "sparse bounded" : sparse ? "sparse" : "full", hint,
          same, allTrue, f.Pending);
      }
      if (f.Result.Bounds.Known && !bounded)
      {
        SL_CHECK(!"the composite's bounds hint must be reset");
      }
    }
  }
}

void TestKernels()
{
  // Tie rule and background on single keys.
  const std::uint8_t red[4] = { 255, 0, 0, 255 }, blue[4] = { 0, 0, 255, 255 };
  SL_CHECK(MakeKey(0.25f, red) < MakeKey(0.5f, blue));
  SL_CHECK(MakeKey(0.5f, red) < MakeKey(0.5f, blue)); // packed 0xff0000ff < 0xffff0000
  SL_CHECK(MakeKey(1.0f, red) == BackgroundKey);
  SL_CHECK(MakeKey(2.0f, red) == BackgroundKey);
  SL_CHECK(MakeKey(std::numeric_limits<float>::quiet_NaN(), red) == BackgroundKey);
  SL_CHECK(MakeKey(0.99999994f, red) != BackgroundKey);
  SL_CHECK(MakeKey(0.0f, red) < MakeKey(1e-30f, red));
  SL_CHECK(MakeKey(-0.5f, red) < MakeKey(0.0f, red));
  SL_CHECK(DepthFromOrderedBits(OrderedDepthBits(0.375f)) == 0.375f);
  SL_CHECK(DepthFromOrderedBits(OrderedDepthBits(-2.5f)) == -2.5f);

  // Kernels against scalar definitions on random data (odd length).
  std::mt19937 g(5);
  const std::size_t n = 1001;
  std::vector<std::uint8_t> rgba(4 * n);
  std::vector<float> z(n);
  for (std::size_t i = 0; i < n; ++i)
  {
    for (int k = 0; k < 4; ++k)
    {
      rgba[4 * i + k] = static_cast<std::uint8_t>(g());
    }
    z[i] = (g() % 4 == 0) ? 1.0f : static_cast<float>(g() % 1000) / 1000.0f;
  }
  std::vector<PixelKey> keys(n), keys2(n), merged(n);
  KeysFromImage(rgba.data(), z.data(), n, keys.data());
  bool same = true;
  for (std::size_t i = 0; i < n; ++i)
  {
    same = same && keys[i] == MakeKey(z[i], &rgba[4 * i]);
  }
  SL_CHECK(same);
  std::reverse_copy(keys.begin(), keys.end(), keys2.begin());
  merged = keys;
  MergeKeys(merged.data(), keys2.data(), n);
  same = true;
  for (std::size_t i = 0; i < n; ++i)
  {
    same = same && merged[i] == std::min(keys[i], keys2[i]);
  }
  SL_CHECK(same);
  const std::uint8_t bg[4] = { 9, 8, 7, 6 };
  std::vector<std::uint8_t> rgba2(4 * n);
  std::vector<float> z2(n);
  ImageFromKeys(keys.data(), n, bg, rgba2.data(), z2.data());
  same = true;
  for (std::size_t i = 0; i < n; ++i)
  {
    if (z[i] < 1.0f)
    {
      same = same && z2[i] == z[i] && std::memcmp(&rgba2[4 * i], &rgba[4 * i], 4) == 0;
    }
    else
    {
      same = same && z2[i] == 1.0f && std::memcmp(&rgba2[4 * i], bg, 4) == 0;
    }
  }
  SL_CHECK(same);
  SL_CHECK(CountActiveKeys(keys.data(), n) == static_cast<std::size_t>(std::count_if(z.begin(), z.end(), [](float v) { return v < 1.0f; })));
}

// Scalar reference of the in-place merge: per pixel the smaller MakeKey wins
// (ties between two inactive pixels keep the destination); with `bg`,
// inactive results become (bg, 1).
void RefMerge(std::uint8_t* c, float* z, const std::uint8_t* ci, const float* zi, std::size_t n,
  const std::uint8_t* bg)
{
  for (std::size_t i = 0; i < n; ++i)
  {
    const PixelKey k = MakeKey(z[i], c + 4 * i), ki = MakeKey(zi[i], ci + 4 * i);
    if (ki < k)
    {
      std::memcpy(c + 4 * i, ci + 4 * i, 4);
      z[i] = zi[i];
    }
    if (bg && std::min(k, ki) == BackgroundKey)
    {
      std::memcpy(c + 4 * i, bg, 4);
      z[i] = 1.0f;
    }
  }
}

// SparseDecode::Cull by brute force: an active destination pixel whose key
// is >= the incoming pixel's gets depth 1.0f (its colour stays); nothing else
// changes.
void RefCull(std::uint8_t* c, float* z, const std::uint8_t* ci, const float* zi, std::size_t n)
{
  for (std::size_t i = 0; i < n; ++i)
  {
    if (DepthIsActive(z[i]) && MakeKey(zi[i], ci + 4 * i) <= MakeKey(z[i], c + 4 * i))
    {
      z[i] = 1.0f;
    }
  }
}

struct SoA
{
  std::vector<std::uint8_t> C;
  std::vector<float> Z;
  bool operator==(const SoA& o) const
  {
    return this->C == o.C && this->Z.size() == o.Z.size() &&
      std::memcmp(this->Z.data(), o.Z.data(), 4 * this->Z.size()) == 0;
  }
};

// A random span [b, e) of n pixels, or all of them when whole (both ends are
// drawn either way, so the generator's sequence does not depend on it).
std::pair<std::size_t, std::size_t> RandomSpan(std::mt19937& g, std::size_t n, bool whole)
{
  std::size_t b = g() % (n + 1);
  std::size_t e = g() % (n + 1);
  if (whole)
  {
    return { 0, n };
  }
  return b <= e ? std::make_pair(b, e) : std::make_pair(e, b);
}

SoA RandomImage(std::mt19937& g, int w, int h, int density)
{
  const std::size_t n = static_cast<std::size_t>(w) * h;
  SoA im;
  im.C.resize(4 * n);
  im.Z.resize(n);
  for (std::size_t i = 0; i < n; ++i)
  {
    const int x = static_cast<int>(i % w), y = static_cast<int>(i / w);
    const bool inBlob = x > w / 4 && x < w / 2 + 1 && y > h / 5 && y < h / 2 + 1;
    const bool active = (inBlob && density > 0) || (density == 4 && g() % 2) ||
      (density == 1 && g() % 97 == 0) || density == 5;
    const std::uint32_t c = static_cast<std::uint32_t>(g());
    std::memcpy(&im.C[4 * i], &c, 4);
    const unsigned k = g() % 3;
    im.Z[i] = active ? static_cast<float>(g() % 4096) / 4096.0f
                     : (k == 0 ? 1.0f : (k == 1 ? 1.5f : std::numeric_limits<float>::quiet_NaN()));
  }
  return im;
}

void TestKernelsInPlace()
{
  std::mt19937 g(29);
  const std::uint8_t bg[4] = { 1, 2, 3, 4 };
  for (int density : { 0, 1, 4, 5 })
  {
    SoA a = RandomImage(g, 101, 7, density), b = RandomImage(g, 101, 7, 4);
    const std::size_t n = a.Z.size();
    for (int fin = 0; fin < 2; ++fin)
    {
      SoA x = a, y = a;
      MergeImageSpan(x.C.data(), x.Z.data(), b.C.data(), b.Z.data(), n, fin ? bg : nullptr);
      RefMerge(y.C.data(), y.Z.data(), b.C.data(), b.Z.data(), n, fin ? bg : nullptr);
      SL_CHECK(x == y);
      std::vector<PixelKey> keys(n);
      KeysFromImage(b.C.data(), b.Z.data(), n, keys.data());
      x = a;
      MergeKeysIntoImage(x.C.data(), x.Z.data(), keys.data(), n, fin ? bg : nullptr);
      SL_CHECK(x == y);
    }
    SoA x = a;
    CanonicalizeBackground(x.C.data(), x.Z.data(), n, bg);
    bool same = true;
    for (std::size_t i = 0; i < n; ++i)
    {
      const bool act = a.Z[i] < 1.0f;
      same = same && (act ? (x.Z[i] == a.Z[i] && std::memcmp(&x.C[4 * i], &a.C[4 * i], 4) == 0)
                          : (x.Z[i] == 1.0f && std::memcmp(&x.C[4 * i], bg, 4) == 0));
    }
    SL_CHECK(same);
  }
}

void TestSparseCodec()
{
  // Random images of different densities, random spans, with an exact and a
  // whole-image rectangle: Copy-decoding gives the canonical span, Merge-
  // decoding equals the full in-place merge, MergeFinal its canonical form.
  std::mt19937 g(11);
  std::vector<PixelKey> enc;
  std::vector<std::uint32_t> runs;
  const std::uint8_t bg[4] = { 7, 7, 7, 0 };
  const int sizes[][2] = { { 1, 1 }, { 997, 1 }, { 1, 997 }, { 37, 23 }, { 128, 64 } };
  for (const auto& wh : sizes)
  {
    const int w = wh[0], h = wh[1];
    const std::size_t n = static_cast<std::size_t>(w) * h;
    for (int density = 0; density <= 5; ++density)
    {
      SoA im = RandomImage(g, w, h, density), other = RandomImage(g, w, h, 4);
      if (density % 2 == 1)
      {
        for (std::size_t i = 0; i < n; ++i)
        {
          im.C[4 * i + 3] = 255; // opaque: the 7-byte SparseOpaque format
        }
      }
      const PixelRect exact = ActiveRect(im.Z.data(), w, h);
      const PixelRect full{ 0, 0, w, h };
      if (density == 5 && n > 1)
      {
        // All active and opaque: 7 bytes per pixel + one run, below Raw's 8.
        const std::size_t bytes = EncodeSparse(im.C.data(), im.Z.data(), w, 0, n, full, enc, runs);
        SL_CHECK(bytes == sizeof(SparseHeader) + 7 * n + 8);
      }
      if (density == 0)
      {
        SL_CHECK(exact.Empty());
      }
      for (int trial = 0; trial < 6; ++trial)
      {
        std::size_t b = n ? g() % (n + 1) : 0, e = n ? g() % (n + 1) : 0;
        if (trial == 0)
        {
          b = 0;
          e = n;
        }
        if (b > e)
        {
          std::swap(b, e);
        }
        const std::size_t m = e - b;
        const PixelRect& rect = (trial % 2) ? full : exact;
        const std::size_t bytes = EncodeSparse(im.C.data(), im.Z.data(), w, b, e, rect, enc, runs);
        SL_CHECK(bytes <= SparseBound(m));
        // Copy
        SoA dec;
        dec.C.assign(4 * m, 99);
        dec.Z.assign(m, 0.25f);
        PixelRect got;
        SL_CHECK(DecodeSparse(enc.data(), bytes, dec.C.data(), dec.Z.data(), w, 0, m, SparseDecode::Copy, bg, &got));
        SoA want;
        want.C.assign(im.C.begin() + 4 * static_cast<std::ptrdiff_t>(b), im.C.begin() + 4 * static_cast<std::ptrdiff_t>(e));
        want.Z.assign(im.Z.begin() + static_cast<std::ptrdiff_t>(b), im.Z.begin() + static_cast<std::ptrdiff_t>(e));
        CanonicalizeBackground(want.C.data(), want.Z.data(), m, bg);
        SL_CHECK(dec == want);
        // The header's rectangle: the exact bounds of the span's active pixels.
        PixelRect want_r;
        want_r.X0 = w;
        want_r.Y0 = h;
        for (std::size_t i = b; i < e; ++i)
        {
          if (im.Z[i] < 1.0f)
          {
            const int x = static_cast<int>(i % w), y = static_cast<int>(i / w);
            want_r.X0 = std::min(want_r.X0, x);
            want_r.X1 = std::max(want_r.X1, x + 1);
            want_r.Y0 = std::min(want_r.Y0, y);
            want_r.Y1 = std::max(want_r.Y1, y + 1);
          }
        }
        if (want_r.Empty())
        {
          want_r = PixelRect();
        }
        SL_CHECK(got.X0 == want_r.X0 && got.X1 == want_r.X1 && got.Y0 == want_r.Y0 && got.Y1 == want_r.Y1);
        // Merge and MergeFinal
        for (int fin = 0; fin < 2; ++fin)
        {
          SoA x, y;
          x.C.assign(other.C.begin() + 4 * static_cast<std::ptrdiff_t>(b), other.C.begin() + 4 * static_cast<std::ptrdiff_t>(e));
          x.Z.assign(other.Z.begin() + static_cast<std::ptrdiff_t>(b), other.Z.begin() + static_cast<std::ptrdiff_t>(e));
          y = x;
          SL_CHECK(DecodeSparse(enc.data(), bytes, x.C.data(), x.Z.data(), w, 0, m,
            fin ? SparseDecode::MergeFinal : SparseDecode::Merge, bg));
          RefMerge(y.C.data(), y.Z.data(), im.C.data() + 4 * b, im.Z.data() + b, m, fin ? bg : nullptr);
          SL_CHECK(x == y);
        }
        // Cull (no background needed), also against a copy of the encoded
        // span itself: every active pixel ties, so all are culled.
        for (int self = 0; self < 2; ++self)
        {
          const SoA& dst = self ? im : other;
          SoA x, y;
          x.C.assign(dst.C.begin() + 4 * static_cast<std::ptrdiff_t>(b), dst.C.begin() + 4 * static_cast<std::ptrdiff_t>(e));
          x.Z.assign(dst.Z.begin() + static_cast<std::ptrdiff_t>(b), dst.Z.begin() + static_cast<std::ptrdiff_t>(e));
          y = x;
          SL_CHECK(DecodeSparse(enc.data(), bytes, x.C.data(), x.Z.data(), w, 0, m, SparseDecode::Cull, nullptr));
          RefCull(y.C.data(), y.Z.data(), im.C.data() + 4 * b, im.Z.data() + b, m);
          SL_CHECK(x == y);
          bool none = true;
          for (std::size_t i = 0; self && i < m; ++i)
          {
            none = none && !DepthIsActive(x.Z[i]);
          }
          SL_CHECK(none);
        }
        // Malformed input is refused, not read past.
        SL_CHECK(!DecodeSparse(enc.data(), bytes - 8, dec.C.data(), dec.Z.data(), w, 0, m, SparseDecode::Merge, bg));
        SL_CHECK(!DecodeSparse(enc.data(), bytes, dec.C.data(), dec.Z.data(), w, 0, m + 1, SparseDecode::Merge, bg));
      }
      if (density == 0)
      {
        const std::size_t bytes = EncodeSparse(im.C.data(), im.Z.data(), w, 0, n, exact, enc, runs);
        SL_CHECK(bytes <= sizeof(SparseHeader) + 8); // empty: one run at most
      }
      if (density == 4 && n > 100)
      {
        // Alternating pixels: falls back to Raw, never larger than the bound,
        // and still decodes exactly.
        SoA alt = im;
        for (std::size_t i = 0; i < n; ++i)
        {
          alt.Z[i] = (i % 2) ? 1.0f : 0.5f;
        }
        const std::size_t bytes = EncodeSparse(alt.C.data(), alt.Z.data(), w, 0, n, full, enc, runs);
        SL_CHECK(bytes == SparseBound(n));
        SoA dec = other;
        SL_CHECK(DecodeSparse(enc.data(), bytes, dec.C.data(), dec.Z.data(), w, 0, n, SparseDecode::Copy, bg));
        CanonicalizeBackground(alt.C.data(), alt.Z.data(), n, bg);
        SL_CHECK(dec == alt);
      }
    }
  }
  // Interlaced row order: a permutation; virtual spans encode / decode to the
  // mapped real pixels and touch nothing else.
  for (int h : { 1, 2, 7, 64, 503 })
  {
    for (int p2 : { 1, 2, 4, 8 })
    {
      const std::vector<std::int32_t> map = InterlacedRowMap(h, p2);
      std::vector<std::int32_t> sorted = map;
      std::sort(sorted.begin(), sorted.end());
      bool perm = static_cast<int>(map.size()) == h;
      for (int i = 0; perm && i < h; ++i)
      {
        perm = sorted[static_cast<std::size_t>(i)] == i;
      }
      SL_CHECK(perm);
      if (h >= 2 * p2 && p2 >= 2)
      {
        SL_CHECK(map[static_cast<std::size_t>(h / 2 - 1)] % 2 == 0 && map[static_cast<std::size_t>(h - 1)] % 2 == 1);
      }
      const int w = 13;
      const std::size_t n = static_cast<std::size_t>(w) * h;
      SoA im = RandomImage(g, w, h, 4), other = RandomImage(g, w, h, 4);
      const PixelRect exact = ActiveRect(im.Z.data(), w, h);
      for (int trial = 0; trial < 4; ++trial)
      {
        const auto [b, e] = RandomSpan(g, n, false);
        const std::size_t bytes = EncodeSparse(im.C.data(), im.Z.data(), w, b, e, exact, enc, runs, map.data());
        for (int mode = 0; mode < 4; ++mode)
        {
          SoA x = other, y = other;
          const SparseDecode dm = mode == 0 ? SparseDecode::Merge
            : mode == 1                     ? SparseDecode::MergeFinal
            : mode == 2                     ? SparseDecode::Copy
                                            : SparseDecode::Cull;
          SL_CHECK(DecodeSparse(enc.data(), bytes, x.C.data(), x.Z.data(), w, b, e, dm, bg, nullptr, map.data()));
          for (std::size_t v = b; v < e; ++v)
          {
            const std::size_t r = static_cast<std::size_t>(map[v / w]) * w + v % w;
            if (mode == 3)
            {
              RefCull(&y.C[4 * r], &y.Z[r], &im.C[4 * r], &im.Z[r], 1);
            }
            else if (mode == 2)
            {
              std::memcpy(&y.C[4 * r], &im.C[4 * r], 4);
              y.Z[r] = im.Z[r];
              CanonicalizeBackground(&y.C[4 * r], &y.Z[r], 1, bg);
            }
            else
            {
              RefMerge(&y.C[4 * r], &y.Z[r], &im.C[4 * r], &im.Z[r], 1, mode == 1 ? bg : nullptr);
            }
          }
          SL_CHECK(x == y);
        }
      }
    }
  }

  // Corrupt run counts.
  SoA im = RandomImage(g, 10, 10, 1);
  const std::size_t bytes = EncodeSparse(im.C.data(), im.Z.data(), 10, 0, 100, PixelRect{ 0, 0, 10, 10 }, enc, runs);
  std::vector<PixelKey> bad(enc.begin(), enc.end());
  std::uint32_t huge[2] = { 0xffffffffu, 0xffffffffu };
  std::memcpy(reinterpret_cast<unsigned char*>(bad.data()) + bytes - 8, huge, 8);
  SL_CHECK(!DecodeSparse(bad.data(), bytes, im.C.data(), im.Z.data(), 10, 0, 100, SparseDecode::Merge, bg));
}

// SparseOpaqueNear (slSparseImage.h): opaque spans whose active ordered
// depth bits lie within 2^24 of their minimum travel as 3-byte offsets +
// RGB (6 bytes per pixel + 4). At every SIMD level: the format chosen exactly
// at the range boundary (2^24 - 1 in, 2^24 out), below 5 active pixels, and
// with a translucent pixel; the size; depths straddling -0 / +0 and near 1;
// byte-identical encodings across levels; Copy / Merge / MergeFinal / Cull
// decodes against the references; truncated messages refused.
void TestNearDepthCodec()
{
  const std::uint8_t bg[4] = { 3, 1, 4, 1 };
  const KernelSimd levels[3] = { KernelSimd::Portable, KernelSimd::Avx2, KernelSimd::Best };
  std::mt19937 g(1234);
  std::vector<PixelKey> enc[3];
  std::vector<std::uint32_t> runs;
  int nearSeen = 0, wideSeen = 0;
  // lo: the smallest ordered depth word; spread: the largest - lo.
  const std::uint32_t los[] = { OrderedDepthBits(0.25f), OrderedDepthBits(0.6f),
    OrderedDepthBits(1.0f) - 0x1000000u, OrderedDepthBits(-0.0f) - 0x800000u,
    OrderedDepthBits(-1e-30f), OrderedDepthBits(0.0f) };
  const std::uint32_t spreads[] = { 0u, 1u, 0xfffffeu, 0xffffffu, 0x1000000u, 0x7fffffffu };
  int trial = 0;
  for (std::uint32_t lo : los)
  {
    for (std::uint32_t spread : spreads)
    {
      for (int variant = 0; variant < 4; ++variant, ++trial)
      {
        const int w = 1 + static_cast<int>(g() % 97), h = 1 + static_cast<int>(g() % 7);
        const std::size_t n = static_cast<std::size_t>(w) * h;
        SoA im = RandomImage(g, w, h, 0), other = RandomImage(g, w, h, 4);
        // variant 0: dense runs, 1: sparse pixels, 2: at most 4 active,
        // 3: dense with one translucent pixel.
        std::vector<std::size_t> act;
        for (std::size_t i = 0; i < n; ++i)
        {
          const bool on = variant == 1 ? g() % 5 == 0 : variant == 2 ? false : (i / 7) % 3 != 1;
          if (on)
          {
            act.push_back(i);
          }
        }
        if (variant == 2)
        {
          for (std::size_t k = 0; k < std::min<std::size_t>(n, 1 + g() % 4); ++k)
          {
            act.push_back(g() % n);
          }
          std::sort(act.begin(), act.end());
          act.erase(std::unique(act.begin(), act.end()), act.end());
        }
        for (std::size_t k = 0; k < act.size(); ++k)
        {
          const std::size_t i = act[k];
          // the first two active pixels carry lo and lo + spread exactly
          std::uint32_t bits = k == 0 ? lo : k == 1 ? lo + spread : lo + (spread ? g() % (spread + 1u) : 0u);
          float z = DepthFromOrderedBits(bits);
          if (!DepthIsActive(z) || std::isnan(z))
          {
            z = DepthFromOrderedBits(lo); // keep every chosen pixel active and a number
          }
          im.Z[i] = z;
          im.C[4 * i + 3] = 255;
        }
        if (variant == 3 && !act.empty())
        {
          im.C[4 * act[act.size() / 2] + 3] = 17;
        }
        const PixelRect full{ 0, 0, w, h };
        std::size_t bytes[3] = { 0, 0, 0 };
        for (int l = 0; l < 3; ++l)
        {
          SetKernelSimd(levels[l]);
          bytes[l] = EncodeSparse(im.C.data(), im.Z.data(), w, 0, n, full, enc[l], runs);
        }
        SetKernelSimd(KernelSimd::Best);
        SL_CHECK(bytes[0] == bytes[1] && bytes[0] == bytes[2]);
        SL_CHECK(std::memcmp(enc[0].data(), enc[1].data(), bytes[0]) == 0);
        SL_CHECK(std::memcmp(enc[0].data(), enc[2].data(), bytes[0]) == 0);
        SparseHeader hd;
        std::memcpy(&hd, enc[0].data(), sizeof(hd));
        // the real spread of the active words (some were clamped above)
        std::uint32_t rlo = ~0u, rhi = 0;
        for (std::size_t i : act)
        {
          rlo = std::min(rlo, OrderedDepthBits(im.Z[i]));
          rhi = std::max(rhi, OrderedDepthBits(im.Z[i]));
        }
        const std::size_t A = act.size(), R = hd.Runs;
        const bool opaque = variant != 3;
        const bool wantNear = opaque && A > 4 && rhi - rlo <= 0xffffffu &&
          6 * A + 8 * R + 4 <= 8 * n;
        SL_CHECK(wantNear == (hd.Format == SparseHeader::SparseOpaqueNear));
        if (hd.Format == SparseHeader::SparseOpaqueNear)
        {
          ++nearSeen;
          SL_CHECK(hd.Active == A);
          SL_CHECK(bytes[0] == sizeof(SparseHeader) + 6 * A + 8 * R + 4);
        }
        else if (opaque && A > 4)
        {
          ++wideSeen;
        }
        for (int l = 0; l < 3; ++l)
        {
          SetKernelSimd(levels[l]);
          SoA dec = other, want = im;
          SL_CHECK(DecodeSparse(enc[0].data(), bytes[0], dec.C.data(), dec.Z.data(), w, 0, n, SparseDecode::Copy, bg));
          CanonicalizeBackground(want.C.data(), want.Z.data(), n, bg);
          SL_CHECK(dec == want);
          for (int fin = 0; fin < 2; ++fin)
          {
            SoA x = other, y = other;
            SL_CHECK(DecodeSparse(enc[0].data(), bytes[0], x.C.data(), x.Z.data(), w, 0, n,
              fin ? SparseDecode::MergeFinal : SparseDecode::Merge, bg));
            RefMerge(y.C.data(), y.Z.data(), im.C.data(), im.Z.data(), n, fin ? bg : nullptr);
            SL_CHECK(x == y);
          }
          // Cull into `other` and into the span itself with each active
          // pixel's key nudged: equal, one ordered depth step up or down,
          // or the colour one up or down at equal depth (the compare's edges).
          SoA near = im;
          std::mt19937 gn(static_cast<unsigned>(trial));
          for (std::size_t i : act)
          {
            const unsigned k = gn() % 5;
            const std::uint32_t bits = OrderedDepthBits(im.Z[i]);
            const float z = k == 1 ? DepthFromOrderedBits(bits + 1) : k == 2 ? DepthFromOrderedBits(bits - 1) : im.Z[i];
            near.Z[i] = DepthIsActive(z) && !std::isnan(z) ? z : im.Z[i];
            near.C[4 * i] = static_cast<std::uint8_t>(im.C[4 * i] + (k == 3 ? 1 : k == 4 ? 255 : 0));
          }
          for (const SoA* dst : { &other, &near })
          {
            SoA x = *dst, y = *dst;
            SL_CHECK(DecodeSparse(enc[0].data(), bytes[0], x.C.data(), x.Z.data(), w, 0, n, SparseDecode::Cull, nullptr));
            RefCull(y.C.data(), y.Z.data(), im.C.data(), im.Z.data(), n);
            SL_CHECK(x == y);
          }
          SL_CHECK(!DecodeSparse(enc[0].data(), bytes[0] - 1, dec.C.data(), dec.Z.data(), w, 0, n, SparseDecode::Merge, bg));
          SL_CHECK(!DecodeSparse(enc[0].data(), bytes[0] + 4, dec.C.data(), dec.Z.data(), w, 0, n, SparseDecode::Merge, bg) ||
            bytes[0] + 4 > SparseBound(n));
        }
        SetKernelSimd(KernelSimd::Best);
      }
    }
  }
  std::printf("TestNearDepthCodec: %d trials, %d 6-byte (near) encodings, %d opaque ones too wide\n",
    trial, nearSeen, wideSeen);
  SL_CHECK(nearSeen > 20 && wideSeen > 10);
}

// The AVX2 sparse kernels (slZMerge.h KernelSimd::Best) against the
// portable ones and the scalar reference: byte-identical encodings and
// decoded images, on images with long runs (the vector loops), negative and
// tied depths, one translucent pixel deep inside a long opaque run (the
// vector alpha test), runs crossing 64-pixel blocks, and every tail length.
void TestFusedCanonicalEncode()
{
  // EncodeSparseCanonicalize against EncodeSparse + a brute-force
  // canonicalisation: the same encoding (bytes, or size and rectangle for a
  // Raw one, which carries the canonical keys of the inactive pixels), and
  // afterwards every inactive pixel the encoder scanned (in the span, inside
  // the rectangle) is (background, 1.0f), every other pixel untouched. Odd
  // sizes (chunk and SIMD block boundaries), spans at random, whole-image and
  // exact rectangles, with and without an interlacing row map. Also
  // GrowActiveBounds against a brute-force rectangle.
  std::mt19937 g(41);
  std::vector<PixelKey> encA, encB;
  std::vector<std::uint32_t> runs;
  const std::uint8_t bg[4] = { 9, 8, 7, 6 };
  const int sizes[][2] = { { 1, 1 }, { 997, 1 }, { 1, 997 }, { 509, 503 }, { 37, 23 } };
  int cases = 0;
  for (const auto& wh : sizes)
  {
    const int w = wh[0], h = wh[1];
    const std::size_t n = static_cast<std::size_t>(w) * h;
    for (int density = 0; density <= 5; ++density)
    {
      SoA im = RandomImage(g, w, h, density);
      if (density % 2 == 1)
      {
        for (std::size_t i = 0; i < n; ++i)
        {
          im.C[4 * i + 3] = 255;
        }
      }
      const PixelRect exact = ActiveRect(im.Z.data(), w, h);
      for (int trial = 0; trial < 8; ++trial)
      {
        const auto [b, e] = RandomSpan(g, n, trial == 0);
        const bool mapped = trial % 2 == 1 && h > 1;
        const std::vector<std::int32_t> map = mapped ? InterlacedRowMap(h, 4) : std::vector<std::int32_t>();
        const PixelRect rect = trial % 4 < 2 ? PixelRect{ 0, 0, w, h } : exact;
        SoA x = im;
        PixelRect ba, bb;
        const std::size_t bytesA = EncodeSparse(im.C.data(), im.Z.data(), w, b, e, rect, encA, runs,
          mapped ? map.data() : nullptr, &ba);
        const std::size_t bytesB = EncodeSparseCanonicalize(x.C.data(), x.Z.data(), w, b, e, rect,
          encB, runs, bg, mapped ? map.data() : nullptr, &bb);
        SL_CHECK(bytesA == bytesB);
        SL_CHECK(ba.X0 == bb.X0 && ba.Y0 == bb.Y0 && ba.X1 == bb.X1 && ba.Y1 == bb.Y1);
        SparseHeader ha;
        std::memcpy(&ha, encA.data(), sizeof(ha));
        if (ha.Format != SparseHeader::Raw && bytesA == bytesB)
        {
          SL_CHECK(std::memcmp(encA.data(), encB.data(), bytesA) == 0);
        }
        bool ok = true;
        for (std::size_t v = b; v < e; ++v)
        {
          const std::size_t r = mapped ? static_cast<std::size_t>(map[v / w]) * w + v % w : v;
          const int px = static_cast<int>(r % w), py = static_cast<int>(r / w);
          const bool scanned = px >= rect.X0 && px < rect.X1 && py >= rect.Y0 && py < rect.Y1;
          const bool inactive = !(im.Z[r] < 1.0f);
          if (scanned && inactive)
          {
            ok = ok && x.Z[r] == 1.0f && std::memcmp(&x.C[4 * r], bg, 4) == 0;
            x.Z[r] = im.Z[r]; // restored, for the untouched-elsewhere check below
            std::memcpy(&x.C[4 * r], &im.C[4 * r], 4);
          }
        }
        SL_CHECK(ok);
        SL_CHECK(x == im);
        ++cases;
      }
      // GrowActiveBounds over random real segments against brute force.
      for (int trial = 0; trial < 4; ++trial)
      {
        const auto [b, e] = RandomSpan(g, n, false);
        PixelRect got{ 3, 3, 3, 3 }; // empty to start with
        GrowActiveBounds(im.Z.data(), w, b, e - b, &got);
        PixelRect want;
        for (std::size_t i = b; i < e; ++i)
        {
          if (im.Z[i] < 1.0f)
          {
            const int px = static_cast<int>(i % w), py = static_cast<int>(i / w);
            want = UnionRect(want, PixelRect{ px, py, px + 1, py + 1 });
          }
        }
        SL_CHECK((got.Empty() && want.Empty()) ||
          (got.X0 == want.X0 && got.Y0 == want.Y0 && got.X1 == want.X1 && got.Y1 == want.Y1));
      }
    }
  }
  std::printf("TestFusedCanonicalEncode: %d encodes compared\n", cases);
}

// CanonicalizeBackgroundExtent (the one-pass canonicalisation + active
// extent) against a per-pixel reference, and CanonicalizeRange with active
// tracking (which uses it) against CanonicalizeBackground + a brute-force
// rectangle: every length 0..70 (the 16-pixel blocks and every tail), 997,
// 1024, 4099; all inactive (non-canonical: depth 1 with another colour, 1.5,
// +inf, +NaN), all active, one active pixel at each position, random runs
// crossing the 16-pixel blocks; negative depths, -0 and -NaN are active.
void TestCanonicalizeExtent()
{
  std::mt19937 g(53);
  const std::uint8_t bg[4] = { 200, 7, 0, 255 };
  const float inactiveValues[] = { 1.0f, 1.5f, std::numeric_limits<float>::infinity(),
    std::numeric_limits<float>::quiet_NaN() };
  auto negNaN = [] {
    const std::uint32_t u = 0xffc00001u;
    float f;
    std::memcpy(&f, &u, 4);
    return f;
  };
  const float activeValues[] = { 0.0f, -0.0f, 0.5f, 0.99999994f, -3.0f, negNaN() };
  auto isActive = [](float z) {
    std::int32_t s;
    std::memcpy(&s, &z, 4);
    return s < 0x3f800000;
  };
  int cases = 0;
  std::vector<std::size_t> lengths;
  for (std::size_t n = 0; n <= 70; ++n)
  {
    lengths.push_back(n);
  }
  lengths.push_back(997);
  lengths.push_back(1024);
  lengths.push_back(4099);
  for (std::size_t n : lengths)
  {
    // pattern: 0 all inactive, 1 all active, 2 one active pixel at p, 3 random runs
    for (int pattern = 0; pattern < 4; ++pattern)
    {
      const std::size_t positions = pattern == 2 ? std::min<std::size_t>(n, 40) : 1;
      for (std::size_t q = 0; q < positions; ++q)
      {
        const std::size_t at = pattern == 2 ? (q < 20 ? q : n - 1 - (q - 20)) : 0;
        SoA im;
        im.C.resize(4 * n);
        im.Z.resize(n);
        std::size_t left = 0;
        bool on = g() % 2 == 0;
        for (std::size_t i = 0; i < n; ++i)
        {
          if (pattern == 3 && left == 0)
          {
            on = !on;
            left = 1 + g() % 37;
          }
          --left;
          const bool a = pattern == 1 || (pattern == 2 && i == at) || (pattern == 3 && on);
          im.Z[i] = a ? activeValues[g() % 6] : inactiveValues[g() % 4];
          std::uint32_t c = static_cast<std::uint32_t>(g());
          if (!a && g() % 3 == 0)
          {
            std::memcpy(&c, bg, 4); // some inactive colours already the background
          }
          std::memcpy(&im.C[4 * i], &c, 4);
        }
        SoA want = im;
        std::size_t wf = n, wl = 0;
        for (std::size_t i = 0; i < n; ++i)
        {
          if (isActive(im.Z[i]))
          {
            wf = std::min(wf, i);
            wl = i + 1;
          }
          else
          {
            want.Z[i] = 1.0f;
            std::memcpy(&want.C[4 * i], bg, 4);
          }
        }
        SoA got = im;
        std::size_t gf = 12345, gl = 12345;
        CanonicalizeBackgroundExtent(got.C.data(), got.Z.data(), n, bg, &gf, &gl);
        SL_CHECK(got == want);
        SL_CHECK(gf == wf && gl == wl);
        if (!(got == want && gf == wf && gl == wl) && failuresReported++ < 20)
        {
          std::printf("  CanonicalizeBackgroundExtent n=%zu pattern=%d at=%zu: first %zu/%zu last %zu/%zu\n",
            n, pattern, at, gf, wf, gl, wl);
        }
        ++cases;
      }
    }
  }
  // CanonicalizeRange with tracking, over random segments of 2D images, with
  // and without a rectangle, against CanonicalizeBackground + brute force.
  const int sizes[][2] = { { 1, 1 }, { 997, 1 }, { 1, 997 }, { 509, 503 }, { 37, 23 } };
  for (const auto& wh : sizes)
  {
    const int w = wh[0], h = wh[1];
    const std::size_t n = static_cast<std::size_t>(w) * h;
    for (int density = 0; density <= 5; ++density)
    {
      const SoA im = RandomImage(g, w, h, density);
      for (int trial = 0; trial < 6; ++trial)
      {
        const auto [b, e] = RandomSpan(g, n, trial == 0);
        const bool useRect = trial % 2 == 1;
        const int rx0 = static_cast<int>(g() % (w + 1)), ry0 = static_cast<int>(g() % (h + 1));
        const PixelRect rect{ rx0, ry0, rx0 + static_cast<int>(g() % (w + 1)),
          ry0 + static_cast<int>(g() % (h + 1)) };
        SoA got = im, want = im;
        PixelRect ga{ 5, 5, 5, 5 }, wa; // ga starts empty
        CanonicalizeRange(got.C.data(), got.Z.data(), w, b, e - b, bg, useRect ? &rect : nullptr, &ga);
        for (std::size_t i = b; i < e; ++i)
        {
          const int px = static_cast<int>(i % w), py = static_cast<int>(i / w);
          if (useRect && !(px >= rect.X0 && px < rect.X1 && py >= rect.Y0 && py < rect.Y1))
          {
            continue;
          }
          if (isActive(im.Z[i]))
          {
            wa = UnionRect(wa, PixelRect{ px, py, px + 1, py + 1 });
          }
          else
          {
            want.Z[i] = 1.0f;
            std::memcpy(&want.C[4 * i], bg, 4);
          }
        }
        SL_CHECK(got == want);
        SL_CHECK((ga.Empty() && wa.Empty()) ||
          (ga.X0 == wa.X0 && ga.Y0 == wa.Y0 && ga.X1 == wa.X1 && ga.Y1 == wa.Y1));
        ++cases;
      }
    }
  }
  std::printf("TestCanonicalizeExtent: %d cases\n", cases);
}

void TestSimdLevels()
{
  std::printf("TestSimdLevels: AVX2 kernels %s on this CPU\n",
    [] { SetKernelSimd(KernelSimd::Best); return KernelSimdWidth() >= 1; }() ? "run" : "do NOT run (portable only)");
  std::mt19937 g(5);
  const std::uint8_t bg[4] = { 9, 8, 7, 6 };
  std::vector<PixelKey> encP, encB;
  std::vector<std::uint32_t> runs;
  for (int trial = 0; trial < 60; ++trial)
  {
    const int w = 1 + static_cast<int>(g() % 300), h = 1 + static_cast<int>(g() % 9);
    const std::size_t n = static_cast<std::size_t>(w) * h;
    SoA im = RandomImage(g, w, h, 0), other = RandomImage(g, w, h, trial % 2 ? 4 : 1);
    // Runs of random lengths 1..150, active ones opaque with depths drawn
    // from a few values (ties), some negative.
    std::size_t i = 0;
    bool act = g() % 2;
    while (i < n)
    {
      const std::size_t len = std::min<std::size_t>(n - i, 1 + g() % 150);
      for (std::size_t k = i; k < i + len; ++k)
      {
        if (act)
        {
          const float vals[] = { 0.25f, 0.5f, -0.0f, -0.75f, 0.999f };
          im.Z[k] = vals[g() % 5];
          im.C[4 * k + 3] = 255;
          if (g() % 4 == 0)
          {
            std::memcpy(&im.C[4 * k], &other.C[4 * k], 3); // colour ties with the other image
            im.Z[k] = other.Z[k] < 1.0f ? other.Z[k] : im.Z[k];
          }
        }
      }
      i += len;
      act = !act;
    }
    if (trial % 5 == 4 && n > 20)
    {
      for (std::size_t k = n / 2; k < n; ++k)
      {
        if (im.Z[k] < 1.0f)
        {
          im.C[4 * k + 3] = 254; // translucent: the 8-byte Sparse format
          break;
        }
      }
    }
    const PixelRect rect = (trial % 3) ? ActiveRect(im.Z.data(), w, h) : PixelRect{ 0, 0, w, h };
    const std::size_t b = (trial % 4 == 3) ? g() % (n + 1) : 0;
    const std::size_t e = b + g() % (n - b + 1);
    SetKernelSimd(KernelSimd::Portable);
    const std::size_t bytesP = EncodeSparse(im.C.data(), im.Z.data(), w, b, e, rect, encP, runs);
    SetKernelSimd(KernelSimd::Best);
    const std::size_t bytesB = EncodeSparse(im.C.data(), im.Z.data(), w, b, e, rect, encB, runs);
    SL_CHECK(bytesP == bytesB && std::memcmp(encP.data(), encB.data(), bytesP) == 0);
    const std::size_t m = e - b;
    for (int mode = 0; mode < 4; ++mode)
    {
      const SparseDecode dm = mode == 0 ? SparseDecode::Merge
        : mode == 1                     ? SparseDecode::MergeFinal
        : mode == 2                     ? SparseDecode::Copy
                                        : SparseDecode::Cull;
      SoA ref;
      ref.C.assign(other.C.begin() + 4 * static_cast<std::ptrdiff_t>(b), other.C.begin() + 4 * static_cast<std::ptrdiff_t>(e));
      ref.Z.assign(other.Z.begin() + static_cast<std::ptrdiff_t>(b), other.Z.begin() + static_cast<std::ptrdiff_t>(e));
      SoA xP = ref, xB = ref;
      if (mode == 3)
      {
        RefCull(ref.C.data(), ref.Z.data(), im.C.data() + 4 * b, im.Z.data() + b, m);
      }
      else if (mode == 2)
      {
        ref.C.assign(im.C.begin() + 4 * static_cast<std::ptrdiff_t>(b), im.C.begin() + 4 * static_cast<std::ptrdiff_t>(e));
        ref.Z.assign(im.Z.begin() + static_cast<std::ptrdiff_t>(b), im.Z.begin() + static_cast<std::ptrdiff_t>(e));
        CanonicalizeBackground(ref.C.data(), ref.Z.data(), m, bg);
      }
      else
      {
        RefMerge(ref.C.data(), ref.Z.data(), im.C.data() + 4 * b, im.Z.data() + b, m, mode == 1 ? bg : nullptr);
      }
      SetKernelSimd(KernelSimd::Portable);
      SL_CHECK(DecodeSparse(encP.data(), bytesP, xP.C.data(), xP.Z.data(), w, 0, m, dm, bg));
      SetKernelSimd(KernelSimd::Best);
      SL_CHECK(DecodeSparse(encB.data(), bytesB, xB.C.data(), xB.Z.data(), w, 0, m, dm, bg));
      SL_CHECK(xP == ref);
      SL_CHECK(xB == ref);
    }
  }
  SetKernelSimd(KernelSimd::Best);
}

// The depth-scanning kernels at every SIMD level (slZMerge.h KernelSimd:
// AVX-512 masks with masked tails, AVX2, SSE2 / scalar) against brute-force
// definitions: ActiveRect, GrowActiveBounds, CanonicalizeRowExtents,
// CanonicalizeBackground(Extent), CanonicalizeRange with tracking,
// CountActivePixels, and the encoding (the same bytes at every level). Images
// 1x1, 997x1, 1x997, 64x1, 65x3, 509x503 and random sizes; all background
// (canonical or not), all active, sparse random, a blob, single pixels at
// the row ends; -0, negative, -NaN active; 1, 1.5, +inf, +NaN inactive.
void TestKernelLevels()
{
  std::mt19937 g(77);
  const std::uint8_t bg[4] = { 3, 1, 4, 1 };
  std::uint32_t bgWord;
  std::memcpy(&bgWord, bg, 4);
  auto negNaN = [] {
    const std::uint32_t u = 0xffc00001u;
    float f;
    std::memcpy(&f, &u, 4);
    return f;
  };
  const float activeValues[] = { 0.0f, -0.0f, 0.5f, 0.99999994f, -2.0f, negNaN() };
  const float inactiveValues[] = { 1.0f, 1.5f, std::numeric_limits<float>::infinity(),
    std::numeric_limits<float>::quiet_NaN() };
  auto active = [](float z) {
    std::int32_t s;
    std::memcpy(&s, &z, 4);
    return s < 0x3f800000;
  };
  std::vector<std::pair<int, int>> sizes = { { 1, 1 }, { 997, 1 }, { 1, 997 }, { 64, 1 }, { 65, 3 },
    { 509, 503 }, { 16, 2 }, { 15, 1 }, { 17, 1 }, { 128, 2 } };
  for (int k = 0; k < 12; ++k)
  {
    sizes.emplace_back(1 + static_cast<int>(g() % 300), 1 + static_cast<int>(g() % 40));
  }
  const KernelSimd levels[] = { KernelSimd::Portable, KernelSimd::Avx2, KernelSimd::Best };
  int cases = 0;
  for (const auto& wh : sizes)
  {
    const int w = wh.first, h = wh.second;
    const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
    // pattern: 0 background canonical, 1 background not canonical, 2 all
    // active, 3 sparse random, 4 blob, 5 one pixel at each row end
    for (int pattern = 0; pattern < 6; ++pattern)
    {
      SoA im;
      im.C.resize(4 * n);
      im.Z.resize(n);
      for (std::size_t i = 0; i < n; ++i)
      {
        const int x = static_cast<int>(i % static_cast<std::size_t>(w));
        const int y = static_cast<int>(i / static_cast<std::size_t>(w));
        bool on = pattern == 2 || (pattern == 3 && g() % 13 == 0) ||
          (pattern == 4 && x > w / 3 && x <= w / 2 && y >= h / 4 && y <= h / 2) ||
          (pattern == 5 && (x == 0 || x == w - 1) && y % 3 == 1);
        const std::uint32_t c = pattern == 0 ? bgWord : static_cast<std::uint32_t>(g());
        std::memcpy(&im.C[4 * i], &c, 4);
        im.Z[i] = on ? activeValues[g() % 6] : (pattern == 0 ? 1.0f : inactiveValues[g() % 4]);
      }
      // References.
      PixelRect rect;
      std::size_t count = 0;
      std::vector<std::int32_t> refFirst(static_cast<std::size_t>(h)), refLast(static_cast<std::size_t>(h));
      for (int y = 0; y < h; ++y)
      {
        refFirst[static_cast<std::size_t>(y)] = w;
        refLast[static_cast<std::size_t>(y)] = 0;
        for (int x = 0; x < w; ++x)
        {
          const float z = im.Z[static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x)];
          if (active(z))
          {
            rect = UnionRect(rect, PixelRect{ x, y, x + 1, y + 1 });
            refFirst[static_cast<std::size_t>(y)] = std::min(refFirst[static_cast<std::size_t>(y)], x);
            refLast[static_cast<std::size_t>(y)] = x + 1;
          }
          count += z < 1.0f;
        }
      }
      SoA canon = im;
      for (std::size_t i = 0; i < n; ++i)
      {
        if (!active(canon.Z[i]))
        {
          canon.Z[i] = 1.0f;
          std::memcpy(&canon.C[4 * i], bg, 4);
        }
      }
      std::vector<PixelKey> enc0, enc;
      std::vector<std::uint32_t> runs;
      std::size_t bytes0 = 0;
      for (KernelSimd level : levels)
      {
        SetKernelSimd(level);
        ++cases;
        const PixelRect r = ActiveRect(im.Z.data(), w, h);
        SL_CHECK(r.X0 == rect.X0 && r.Y0 == rect.Y0 && r.X1 == rect.X1 && r.Y1 == rect.Y1);
        PixelRect grown;
        GrowActiveBounds(im.Z.data(), w, 0, n, &grown);
        SL_CHECK(grown.X0 == rect.X0 && grown.Y0 == rect.Y0 && grown.X1 == rect.X1 && grown.Y1 == rect.Y1);
        ImageRGBAZ asImage;
        asImage.Width = w;
        asImage.Height = h;
        asImage.Depth = im.Z;
        asImage.Color = im.C;
        SL_CHECK(asImage.CountActivePixels() == count);
        SoA x = im;
        CanonicalizeBackground(x.C.data(), x.Z.data(), n, bg);
        SL_CHECK(x == canon);
        x = im;
        std::size_t f = 0, l = 0;
        CanonicalizeBackgroundExtent(x.C.data(), x.Z.data(), n, bg, &f, &l);
        SL_CHECK(x == canon);
        std::size_t rf = n, rl = 0;
        for (std::size_t i = 0; i < n; ++i)
        {
          if (active(im.Z[i]))
          {
            rf = std::min(rf, i);
            rl = i + 1;
          }
        }
        SL_CHECK(f == rf && l == rl);
        x = im;
        PixelRect tracked;
        CanonicalizeRange(x.C.data(), x.Z.data(), w, 0, n, bg, nullptr, &tracked);
        SL_CHECK(x == canon);
        SL_CHECK(tracked.X0 == rect.X0 && tracked.Y0 == rect.Y0 && tracked.X1 == rect.X1 && tracked.Y1 == rect.Y1);
        // Row extents: outside [first, last) the pixels stay as they were.
        x = im;
        std::vector<std::int32_t> first(static_cast<std::size_t>(h)), last(static_cast<std::size_t>(h));
        PixelRect rows;
        CanonicalizeRowExtents(x.C.data(), x.Z.data(), w, 0, h, bg, first.data(), last.data(), &rows);
        SL_CHECK(first == refFirst && last == refLast);
        SL_CHECK(rows.X0 == rect.X0 && rows.Y0 == rect.Y0 && rows.X1 == rect.X1 && rows.Y1 == rect.Y1);
        bool rowsOk = true;
        for (std::size_t i = 0; i < n; ++i)
        {
          const std::int32_t xx = static_cast<std::int32_t>(i % static_cast<std::size_t>(w));
          const std::size_t y = i / static_cast<std::size_t>(w);
          const SoA& want = (xx >= refFirst[y] && xx < refLast[y]) ? canon : im;
          rowsOk = rowsOk && std::memcmp(&x.Z[i], &want.Z[i], 4) == 0 && std::memcmp(&x.C[4 * i], &want.C[4 * i], 4) == 0;
        }
        SL_CHECK(rowsOk);
        // The encoding: the same bytes at every level.
        const std::size_t bytes = EncodeSparse(im.C.data(), im.Z.data(), w, 0, n, PixelRect{ 0, 0, w, h }, enc, runs);
        if (level == KernelSimd::Portable)
        {
          enc0 = enc;
          bytes0 = bytes;
        }
        SL_CHECK(bytes == bytes0 && std::memcmp(enc.data(), enc0.data(), bytes) == 0);
      }
    }
  }
  SetKernelSimd(KernelSimd::Best);
  std::printf("TestKernelLevels: %d cases (AVX-512 %s on this CPU)\n", cases,
    KernelSimdWidth() == 2 ? "runs" : "does NOT run");
}

void TestSizes()
{
  const std::uint8_t bg[4] = { 10, 20, 30, 0 };
  const int sizes[][2] = { { 1, 1 }, { 997, 1 }, { 1, 997 }, { 509, 503 }, { 64, 48 }, { 3, 2 } };
  std::mt19937 g(3);
  for (int P = 1; P <= 8; ++P)
  {
    for (const auto& wh : sizes)
    {
      if (wh[0] == 509 && P % 2 == 0 && P != 8)
      {
        continue; // keep the quick test quick: 509x503 at P = 1, 3, 5, 7, 8
      }
      test::SceneParams p;
      p.Width = wh[0];
      p.Height = wh[1];
      p.Ranks = P;
      p.Seed = static_cast<unsigned>(100 * P + wh[0]);
      p.Spheres = (wh[0] * wh[1] > 1000) ? 60 : 6;
      p.RadiusFraction = (wh[0] * wh[1] > 1000) ? 0.06 : 0.5;
      if (wh[1] == 1 || wh[0] == 1)
      {
        p.RadiusFraction = 3.0; // thin images: spheres wide enough to cross them
      }
      char what[64];
      std::snprintf(what, sizeof(what), "%dx%d", wh[0], wh[1]);
      CheckAll(MakeCase(p, bg), what, bg);

      // RenderEmpty: random ranks draw nothing.
      p.Empty.assign(static_cast<std::size_t>(P), 0);
      for (int r = 0; r < P; ++r)
      {
        p.Empty[static_cast<std::size_t>(r)] = g() % 2;
      }
      std::snprintf(what, sizeof(what), "%dx%d random-empty", wh[0], wh[1]);
      CheckAll(MakeCase(p, bg), what, bg);

      // DisplayNoDraw: the root draws nothing.
      p.Empty.assign(static_cast<std::size_t>(P), 0);
      p.Empty[0] = 1;
      std::snprintf(what, sizeof(what), "%dx%d root-empty", wh[0], wh[1]);
      CheckAll(MakeCase(p, bg), what, bg);

      // All empty: the background only.
      p.Empty.assign(static_cast<std::size_t>(P), 1);
      std::snprintf(what, sizeof(what), "%dx%d all-empty", wh[0], wh[1]);
      Case c = MakeCase(p, bg);
      SL_CHECK(c.Reference.CountActivePixels() == 0);
      CheckAll(c, what, bg);
    }
  }
  // 0 x 0 images are allowed and agree.
  for (int P : { 1, 3 })
  {
    std::vector<ImageRGBAZ> in(static_cast<std::size_t>(P));
    for (CompositeAlgorithm a : Algorithms)
    {
      auto comps = MakeCompositors(a, P);
      Frame f = RunFrame(in, comps, CompositeOptions());
      SL_CHECK(std::all_of(f.Returned.begin(), f.Returned.end(), [](int v) { return v == 1; }));
      SL_CHECK(f.Pending == 0);
    }
  }
  // The row-extent path of BoundedResult ran (pairwise and dynamic pairing
  // without a hint at P >= 2 with at least one row).
  std::printf("TestSizes: %d bounded frames with the row-extent path\n", lazyBoundedFrames);
  SL_CHECK(lazyBoundedFrames > 0);
}

void TestReuseAndSwitch()
{
  // One compositor object per rank over 6 frames with changing scenes,
  // alternating full and sparse: buffers reused, results still exact.
  const std::uint8_t bg[4] = { 0, 0, 0, 0 };
  for (CompositeAlgorithm a : Algorithms)
  {
    const int P = 5;
    auto comps = MakeCompositors(a, P);
    for (int frame = 0; frame < 6; ++frame)
    {
      test::SceneParams p;
      p.Width = 90 + 7 * frame;
      p.Height = 61 - 3 * frame;
      p.Ranks = P;
      p.Seed = static_cast<unsigned>(frame + 1);
      Case c = MakeCase(p, bg);
      CompositeOptions o;
      o.Sparse = frame % 2 == 1;
      Frame f = RunFrame(c.Inputs, comps, o);
      SL_CHECK(test::SameBytes(f.Result, c.Reference));
      SL_CHECK(std::all_of(f.Returned.begin(), f.Returned.end(), [](int v) { return v == 1; }));
    }
  }
}

void TestMismatch()
{
  // Sizes disagreeing, or a malformed image on one rank: every rank returns
  // false, nobody hangs, nothing is left in the mailboxes, rank 0's image
  // is unchanged.
  std::mt19937 g(17);
  for (int P = 1; P <= 8; ++P)
  {
    for (int bad = 0; bad < P; ++bad)
    {
      if (P > 4 && bad != 0 && bad != P - 1 && bad != P / 2)
      {
        continue;
      }
      for (int kind = (P == 1 ? 2 : 0); kind < 3; ++kind) // one rank's size always agrees
      {
        std::vector<ImageRGBAZ> in(static_cast<std::size_t>(P));
        for (int r = 0; r < P; ++r)
        {
          in[static_cast<std::size_t>(r)].Resize(20, 10);
          const std::uint8_t c[4] = { static_cast<std::uint8_t>(r), 1, 2, 3 };
          in[static_cast<std::size_t>(r)].Clear(c, 0.5f);
        }
        ImageRGBAZ& b = in[static_cast<std::size_t>(bad)];
        if (kind == 0)
        {
          b.Resize(21, 10); // wider
        }
        else if (kind == 1)
        {
          b.Resize(20, 11); // taller
        }
        else
        {
          b.Depth.pop_back(); // inconsistent buffers
        }
        const ImageRGBAZ root0 = in[0];
        for (CompositeAlgorithm a : Algorithms)
        {
          for (int sparse = 0; sparse < 2; ++sparse)
          {
            auto comps = MakeCompositors(a, P);
            CompositeOptions o;
            o.Sparse = sparse != 0;
            std::vector<int> delay(static_cast<std::size_t>(P));
            for (auto& d : delay)
            {
              d = static_cast<int>(g() % 3);
            }
            Frame f = RunFrame(in, comps, o, delay);
            const bool allFalse =
              std::all_of(f.Returned.begin(), f.Returned.end(), [](int v) { return v == 0; });
            SL_CHECK(allFalse);
            SL_CHECK(f.Pending == 0);
            SL_CHECK(test::SameBytes(f.Result, root0));
            if (!allFalse && failuresReported++ < 20)
            {
              std::printf("  mismatch P=%d bad=%d kind=%d %s\n", P, bad, kind, CompositeAlgorithmName(a));
            }
          }
        }
      }
    }
  }
}

void TestArrivalOrder()
{
  // Dynamic pairing with shuffled, staggered arrivals: identical bytes every
  // time, whatever the pairing. Also the other algorithms under the same delays.
  const std::uint8_t bg[4] = { 0, 0, 0, 255 };
  std::mt19937 g(23);
  int distinctPairings = 0;
  for (int P : { 3, 6, 8 })
  {
    test::SceneParams p;
    p.Width = 160;
    p.Height = 120;
    p.Ranks = P;
    p.Seed = static_cast<unsigned>(P);
    Case c = MakeCase(p, bg);
    std::vector<std::vector<std::pair<int, int>>> seen;
    for (int trial = 0; trial < 6; ++trial)
    {
      std::vector<int> order(static_cast<std::size_t>(P));
      std::iota(order.begin(), order.end(), 0);
      std::shuffle(order.begin(), order.end(), g);
      std::vector<int> delay(static_cast<std::size_t>(P));
      for (int k = 0; k < P; ++k)
      {
        delay[static_cast<std::size_t>(order[static_cast<std::size_t>(k)])] = 6 * k + static_cast<int>(g() % 4);
      }
      for (CompositeAlgorithm a : Algorithms)
      {
        auto comps = MakeCompositors(a, P);
        CompositeOptions o;
        o.Sparse = trial % 2 == 1;
        std::memcpy(o.Background, bg, 4);
        Frame f = RunFrame(c.Inputs, comps, o, delay);
        SL_CHECK(test::SameBytes(f.Result, c.Reference));
        SL_CHECK(std::all_of(f.Returned.begin(), f.Returned.end(), [](int v) { return v == 1; }));
        SL_CHECK(f.Pending == 0);
        if (a == CompositeAlgorithm::DynamicPairing)
        {
          const auto& pairs = static_cast<CompositeDynamicPairing*>(comps[0].get())->GetLastPairs();
          SL_CHECK(static_cast<int>(pairs.size()) == P - 1); // P-1 merges in all
          if (std::find(seen.begin(), seen.end(), pairs) == seen.end())
          {
            seen.push_back(pairs);
          }
        }
      }
    }
    distinctPairings += static_cast<int>(seen.size());
    std::printf("dynamic pairing P=%d: %zu distinct pairings over 6 arrival orders\n", P, seen.size());
  }
  (void)distinctPairings;
}

// slSparseImage.h ActiveTileCounts against a brute-force count, at every
// SIMD level: odd sizes, tiles more than pixels, rectangles clipping tiles.
void TestTileCounts()
{
  std::mt19937 g(77);
  const KernelSimd levels[3] = { KernelSimd::Portable, KernelSimd::Avx2, KernelSimd::Best };
  const int sizes[][2] = { { 1, 1 }, { 997, 1 }, { 1, 997 }, { 509, 503 }, { 65, 3 }, { 130, 70 } };
  int cases = 0;
  for (const auto& wh : sizes)
  {
    const int w = wh[0], h = wh[1];
    for (int density : { 0, 1, 4, 5 })
    {
      SoA im = RandomImage(g, w, h, density);
      for (int tiles : { 1, 3, 16, 64 })
      {
        for (int rt = 0; rt < 3; ++rt)
        {
          PixelRect rect{ 0, 0, w, h };
          if (rt == 1)
          {
            rect = PixelRect{ static_cast<int>(g() % w), static_cast<int>(g() % h), 0, 0 };
            rect.X1 = rect.X0 + 1 + static_cast<int>(g() % (w - rect.X0));
            rect.Y1 = rect.Y0 + 1 + static_cast<int>(g() % (h - rect.Y0));
          }
          else if (rt == 2)
          {
            rect = PixelRect{ -5, -3, w + 9, h + 2 }; // clipped to the image
          }
          std::vector<std::uint32_t> want(static_cast<std::size_t>(tiles * tiles), 0);
          for (int y = std::max(rect.Y0, 0); y < std::min(rect.Y1, h); ++y)
          {
            for (int x = std::max(rect.X0, 0); x < std::min(rect.X1, w); ++x)
            {
              if (DepthIsActive(im.Z[static_cast<std::size_t>(y) * w + x]))
              {
                // the tile holding x: the largest tx with tx w / tiles <= x
                int tx = 0, ty = 0;
                while (tx + 1 < tiles && static_cast<long long>(tx + 1) * w / tiles <= x)
                {
                  ++tx;
                }
                while (ty + 1 < tiles && static_cast<long long>(ty + 1) * h / tiles <= y)
                {
                  ++ty;
                }
                ++want[static_cast<std::size_t>(ty * tiles + tx)];
              }
            }
          }
          for (KernelSimd l : levels)
          {
            SetKernelSimd(l);
            std::vector<std::uint32_t> got(static_cast<std::size_t>(tiles * tiles), 12345);
            ActiveTileCounts(im.Z.data(), w, h, tiles, rect, got.data());
            SL_CHECK(got == want);
            ++cases;
          }
          SetKernelSimd(KernelSimd::Best);
        }
      }
    }
  }
  std::printf("TestTileCounts: %d cases\n", cases);
}

// Dynamic pairing's choice (sparse, P >= 4): every rank draws one vertical
// band of columns, neighbours' bands overlapping by a few columns, so the
// union of two ranks' images is smallest for neighbours (the last band is
// clipped by the image edge: the smallest of all). With rank 0 late, every
// other rank is ready when it starts pairing: the first pair must be the
// smallest union (P = 4: ranks 3 and 2, the narrower band 3 sending; P = 8:
// 7 -> 6), and the pairs rank 0 orders from those first READYs must all be
// neighbours. Against the serial reference bit for bit, and the busiest
// rank's bytes against the band geometry. Arrival-order pairing (no
// coverage information) would pair the first two to arrive.
void TestPairingChoice()
{
  const std::uint8_t bg[4] = { 5, 6, 7, 255 };
  for (int P : { 4, 8 })
  {
    const int w = 256, h = 40, o = 6;
    std::vector<ImageRGBAZ> inputs(static_cast<std::size_t>(P));
    for (int r = 0; r < P; ++r)
    {
      ImageRGBAZ& im = inputs[static_cast<std::size_t>(r)];
      im.Resize(w, h);
      const int x0 = std::max(0, r * w / P - o), x1 = std::min(w, (r + 1) * w / P + o);
      for (int y = 0; y < h; ++y)
      {
        for (int x = 0; x < w; ++x)
        {
          const std::size_t i = static_cast<std::size_t>(y) * w + x;
          const bool on = x >= x0 && x < x1;
          im.Depth[i] = on ? 0.5f + 0.001f * static_cast<float>((x * 7 + y * 3 + r * 11) % 97) : 1.0f;
          const std::uint8_t c[4] = { static_cast<std::uint8_t>(x), static_cast<std::uint8_t>(y),
            static_cast<std::uint8_t>(r * 30), 255 };
          std::memcpy(&im.Color[4 * i], on ? c : bg, 4);
        }
      }
    }
    ImageRGBAZ ref;
    test::ReferenceComposite(inputs, bg, ref);
    // One sparse frame with these start delays, checked against the
    // reference; returns the pairs rank 0 ordered.
    auto runFrame = [&](const std::vector<int>& delay, Frame& f) {
      auto comps = MakeCompositors(CompositeAlgorithm::DynamicPairing, P);
      CompositeOptions op;
      op.Sparse = true;
      std::memcpy(op.Background, bg, 4);
      f = RunFrame(inputs, comps, op, delay);
      SL_CHECK(test::SameBytes(f.Result, ref));
      SL_CHECK(std::all_of(f.Returned.begin(), f.Returned.end(), [](int v) { return v == 1; }));
      SL_CHECK(f.Pending == 0);
      const auto pairs = static_cast<CompositeDynamicPairing*>(comps[0].get())->GetLastPairs();
      SL_CHECK(static_cast<int>(pairs.size()) == P - 1);
      return pairs;
    };
    for (int trial = 0; trial < 3; ++trial)
    {
      std::vector<int> delay(static_cast<std::size_t>(P), 0);
      delay[0] = 150; // every other rank is ready before rank 0 pairs
      Frame f;
      const auto pairs = runFrame(delay, f);
      if (pairs.size() != static_cast<std::size_t>(P - 1))
      {
        continue;
      }
      SL_CHECK(pairs[0] == std::make_pair(P - 1, P - 2));
      // P = 8: 7 holders ready, pairing stops at FinalHolders(8) = 3: the
      // first three pairs come from those 7 and each is of neighbours.
      const int firstRound = P == 8 ? 3 : 1;
      SL_CHECK(CompositeDynamicPairing::FinalHolders(P) == (P == 8 ? 3 : 2));
      for (int k = 0; k < firstRound; ++k)
      {
        const auto& pr = pairs[static_cast<std::size_t>(k)];
        SL_CHECK(pr.second != 0 && std::abs(pr.first - pr.second) == 1);
      }
      // Bytes: no rank sends more than the composite of half the bands
      // would take at 6 bytes a pixel (+ headers, runs, control): the
      // neighbours' unions are contiguous column ranges.
      std::int64_t busiest = 0;
      for (const CompositeStats& st : f.Stats)
      {
        busiest = std::max(busiest, st.BytesSent);
      }
      const std::int64_t halfBands = static_cast<std::int64_t>(h) * (w / 2 + 2 * o);
      SL_CHECK(busiest <= 6 * halfBands + 4096);
      if (trial == 0)
      {
        std::printf("TestPairingChoice P=%d: first pair %d->%d, busiest rank sent %lld bytes (half the bands at 6 B/px: %lld)\n",
          P, pairs[0].first, pairs[0].second, static_cast<long long>(busiest),
          static_cast<long long>(6 * halfBands));
      }
    }
    if (P == 8)
    {
      // Ranks 1 and 5 (distant bands) first, the others 120 ms later: rank 0
      // knows two holders, no more than FinalHolders, and waits; pairing
      // the two queued (session 10) joined them first.
      std::vector<int> delay(static_cast<std::size_t>(P), 120);
      delay[0] = delay[1] = delay[5] = 0;
      Frame f;
      const auto pairs = runFrame(delay, f);
      // The first pair is not 1 and 5. Only the first: once the others
      // arrive, the plan may legitimately group the two single bands (e.g.
      // 3 and 7 known besides: unions 1+3, 1+5 and 3+5 tie, and the tie goes
      // to the earliest queued; seen once in a loaded run as 7->6 1->5), and
      // which ones arrive first is up to the scheduler. Every first pair has
      // an overlapping partner among >= 4 known bands of 1..7 (the one set
      // without neighbours, 1 3 5 7, joins 5 and 7, band 7 being clipped: 22
      // tile columns against 24 for 1 and 5). TestPairingPlan checks the plan
      // itself for every arrival order.
      SL_CHECK(!pairs.empty() &&
        !(std::min(pairs[0].first, pairs[0].second) == 1 && std::max(pairs[0].first, pairs[0].second) == 5));
      std::printf("TestPairingChoice P=8, ranks 1 and 5 first: pairs");
      for (const auto& pr : pairs)
      {
        std::printf(" %d->%d", pr.first, pr.second);
      }
      std::printf("\n");
    }
  }
}

// Dynamic pairing's plan (PlanPair) on its own, without threads: seven
// holders whose coverage masks are overlapping vertical bands of the 64 x 64
// grid (band r: tile columns [8r - 1, 8r + 9), clipped; rank 0 holds band 0),
// FinalHolders(8) = 3. Every holder's data ends in its group's one message to
// rank 0, so the largest group union is the busiest rank's send.
//  - Two distant holders queued and nothing else known: wait (pairing them,
//    as the smallest queued union did, starts a group of distant bands).
//  - Every holder known, only 1 and 5 queued: wait (different groups).
//  - Every order of arrival one at a time, each merge done before the next
//    arrival (the order alone decides): no group covers more than 3 bands
//    (ceil(7 / 3) holders a group; the best split, by brute force, needs
//    25 tile columns, 3 bands 30); the smallest-queued-union rule, which
//    pairs each arrival with the one holder queued, ends with a group of 5
//    bands for every order.
void TestPairingPlan()
{
  constexpr int Words = CompositeDynamicPairing::ReadyTiles * CompositeDynamicPairing::ReadyTiles / 64;
  const int H = 7, F = CompositeDynamicPairing::FinalHolders(8);
  std::vector<std::vector<std::uint64_t>> band(H + 1, std::vector<std::uint64_t>(Words, 0));
  for (int r = 1; r <= H; ++r)
  {
    for (int ty = 0; ty < 64; ++ty)
    {
      for (int tx = std::max(0, 8 * r - 1); tx < std::min(64, 8 * r + 9); ++tx)
      {
        band[r][static_cast<std::size_t>((ty * 64 + tx) / 64)] |= std::uint64_t(1) << ((ty * 64 + tx) % 64);
      }
    }
  }
  auto cells = [&](const std::vector<std::uint64_t>& m) {
    int c = 0;
    for (std::uint64_t w : m)
    {
      c += __builtin_popcountll(w);
    }
    return c;
  };
  auto unite = [](std::vector<std::uint64_t> a, const std::vector<std::uint64_t>& b) {
    for (std::size_t k = 0; k < a.size(); ++k)
    {
      a[k] |= b[k];
    }
    return a;
  };
  SL_CHECK(CompositeDynamicPairing::PlanPair(F, { band[1].data(), band[5].data() }, 2) ==
    std::make_pair(-1, -1));
  {
    std::vector<const std::uint64_t*> m = { band[1].data(), band[5].data() };
    for (int r : { 2, 3, 4, 6, 7 })
    {
      m.push_back(band[static_cast<std::size_t>(r)].data());
    }
    SL_CHECK(CompositeDynamicPairing::PlanPair(F, m, 2) == std::make_pair(-1, -1));
    // All queued (in that order): the narrowest neighbours, 6 and 7.
    SL_CHECK(CompositeDynamicPairing::PlanPair(F, m, m.size()) == std::make_pair(5, 6));
  }
  // The best split into F groups, by brute force over group labels.
  int best = 1 << 30;
  for (int code = 0; code < 2187; ++code) // 3^7
  {
    std::vector<std::vector<std::uint64_t>> g(3, std::vector<std::uint64_t>(Words, 0));
    for (int r = 1, c = code; r <= H; ++r, c /= 3)
    {
      g[static_cast<std::size_t>(c % 3)] = unite(g[static_cast<std::size_t>(c % 3)], band[r]);
    }
    best = std::min(best, std::max({ cells(g[0]), cells(g[1]), cells(g[2]) }));
  }
  std::vector<int> order = { 1, 2, 3, 4, 5, 6, 7 };
  int worst = 0, orders = 0;
  do
  {
    // Rank 0's loop with instantaneous merges: holders in queue order.
    std::vector<std::vector<std::uint64_t>> queue;
    int holders = H;
    for (std::size_t k = 0; k < order.size(); ++k)
    {
      queue.push_back(band[static_cast<std::size_t>(order[k])]);
      while (holders > F && queue.size() >= 2)
      {
        std::vector<const std::uint64_t*> m;
        for (const auto& q : queue)
        {
          m.push_back(q.data());
        }
        const auto pr = CompositeDynamicPairing::PlanPair(F, m, m.size());
        if (pr.first < 0)
        {
          break;
        }
        SL_CHECK(pr.first < pr.second && pr.second < static_cast<int>(queue.size()));
        auto merged = unite(queue[static_cast<std::size_t>(pr.first)], queue[static_cast<std::size_t>(pr.second)]);
        queue.erase(queue.begin() + pr.second);
        queue.erase(queue.begin() + pr.first);
        queue.push_back(std::move(merged)); // the receiver reports READY again
        --holders;
      }
    }
    SL_CHECK(static_cast<int>(queue.size()) == F);
    for (const auto& q : queue)
    {
      worst = std::max(worst, cells(q));
    }
    ++orders;
  } while (std::next_permutation(order.begin(), order.end()));
  SL_CHECK(best == 25 * 64);
  SL_CHECK(worst <= 3 * cells(band[2])); // 3 bands of 10 columns
  std::printf("TestPairingPlan: %d arrival orders, largest group %d cells (best split %d, 3 bands %d)\n",
    orders, worst, best, 3 * cells(band[2]));
}

void TestStats()
{
  // Byte counts against the cost formulas (full mode, P = 4, 64 x 48).
  const int P = 4;
  test::SceneParams p;
  p.Ranks = P;
  const std::uint8_t bg[4] = { 0, 0, 0, 0 };
  Case c = MakeCase(p, bg);
  const std::int64_t S = 8LL * 64 * 48;
  {
    auto comps = MakeCompositors(CompositeAlgorithm::PairwiseTree, P);
    Frame f = RunFrame(c.Inputs, comps, CompositeOptions());
    // size check: 16 bytes up + 16 down per non-root edge
    SL_CHECK(f.Stats[1].BytesSent == S + 16);
    SL_CHECK(f.Stats[0].BytesReceived == 2 * S + 2 * 16);
    SL_CHECK(f.Stats[0].MessagesReceived == 6); // 2 size checks + 2 x (colour, depth)
    std::int64_t sent = 0, recv = 0;
    for (const auto& s : f.Stats)
    {
      sent += s.BytesSent;
      recv += s.BytesReceived;
    }
    SL_CHECK(sent == recv);
  }
  {
    auto comps = MakeCompositors(CompositeAlgorithm::BinarySwap, P);
    Frame f = RunFrame(c.Inputs, comps, CompositeOptions());
    // rank 3: S/2 + S/4 in the swap, S/4 in the gather, 16 in the size check
    SL_CHECK(f.Stats[3].BytesSent == S / 2 + S / 4 + S / 4 + 16);
    SL_CHECK(f.Stats[0].BytesSent == S / 2 + S / 4 + 2 * 16);
  }
  {
    // Sparse on a mostly empty image moves far fewer bytes.
    test::SceneParams q = p;
    q.Spheres = 3;
    q.Ties = false;
    Case d = MakeCase(q, bg);
    auto comps = MakeCompositors(CompositeAlgorithm::BinarySwap, P);
    CompositeOptions o;
    Frame full = RunFrame(d.Inputs, comps, o);
    o.Sparse = true;
    Frame sparse = RunFrame(d.Inputs, comps, o);
    SL_CHECK(sparse.Stats[1].BytesSent * 3 < full.Stats[1].BytesSent);
    SL_CHECK(test::SameBytes(full.Result, sparse.Result));
  }
}

void TestHintUsed()
{
  // The hint is trusted in sparse mode: a (wrongly) active pixel outside a
  // rank's rectangle is not sent, so it does not reach the composite; in
  // full mode, and without the hint, it does. Also ComputeBounds.
  const std::uint8_t bg[4] = { 0, 0, 0, 0 };
  test::SceneParams p;
  p.Width = 400;
  p.Height = 300;
  p.Ranks = 2;
  p.GarbageBackground = false;
  Case c = MakeCase(p, bg);
  std::vector<ImageRGBAZ> in = c.Inputs;
  for (ImageRGBAZ& im : in)
  {
    im.ComputeBounds(bg);
    SL_CHECK(im.Bounds.Known);
    SL_CHECK(im.Bounds.InsideCanonical); // it checked every pixel
    const PixelRect exact = ActiveRect(im.Depth.data(), im.Width, im.Height);
    SL_CHECK(im.Bounds.X0 == exact.X0 && im.Bounds.Y0 == exact.Y0 && im.Bounds.X1 == exact.X1 &&
      im.Bounds.Y1 == exact.Y1);
  }
  // rank 1: an active pixel in a corner outside its rectangle
  ImageRGBAZ& r1 = in[1];
  std::size_t corner = ~std::size_t(0);
  for (int cy : { 0, p.Height - 1 })
  {
    for (int cx : { 0, p.Width - 1 })
    {
      const bool inside =
        cx >= r1.Bounds.X0 && cx < r1.Bounds.X1 && cy >= r1.Bounds.Y0 && cy < r1.Bounds.Y1;
      if (!inside && corner == ~std::size_t(0))
      {
        corner = static_cast<std::size_t>(cy) * p.Width + cx;
      }
    }
  }
  SL_CHECK(corner != ~std::size_t(0));
  corner = corner == ~std::size_t(0) ? 0 : corner;
  r1.Depth[corner] = 0.0f;
  const std::uint8_t red[4] = { 255, 0, 0, 255 };
  std::memcpy(&r1.Color[4 * corner], red, 4);
  for (CompositeAlgorithm a : Algorithms)
  {
    auto comps = MakeCompositors(a, 2);
    CompositeOptions o;
    o.Sparse = true;
    Frame f = RunFrame(in, comps, o);
    SL_CHECK(f.Result.Depth[corner] == 1.0f); // not sent: the hint was used
    SL_CHECK(!f.Result.Bounds.Known);
    o.Sparse = false;
    f = RunFrame(in, comps, o);
    SL_CHECK(f.Result.Depth[corner] == 0.0f); // full mode moves every pixel
    std::vector<ImageRGBAZ> noHint = in;
    noHint[1].Bounds = ImageBounds();
    o.Sparse = true;
    f = RunFrame(noHint, comps, o);
    SL_CHECK(f.Result.Depth[corner] == 0.0f);
  }
  // ComputeBounds refuses images whose inactive pixels are not the clear value.
  ImageRGBAZ g = c.Inputs[0];
  g.Color[4 * (g.NumberOfPixels() - 1)] ^= 1;
  g.ComputeBounds(bg);
  SL_CHECK(!g.Bounds.Known);
  g.Resize(3, 3);
  g.Clear(bg);
  g.ComputeBounds(bg);
  SL_CHECK(g.Bounds.Known && g.Bounds.X0 >= g.Bounds.X1); // empty: nothing drawn
  g.Clear(bg);
  SL_CHECK(!g.Bounds.Known); // Clear resets the hint
}

void TestStrongHintUsed()
{
  // The strong hint (ImageBounds::InsideCanonical) is trusted: with the flag,
  // an inactive pixel that is NOT canonical (a wrong hint: colour and depth
  // planted on every rank, where no rank draws, inside every rectangle) keeps
  // its planted value in the composite, for every algorithm, full and
  // sparse, P = 1..4: nothing canonicalised it. The same images with the
  // weak hint (flag off) give the reference bit for bit.
  const std::uint8_t bg[4] = { 7, 8, 9, 255 };
  const std::uint8_t junk[4] = { 200, 1, 2, 3 };
  for (int P = 1; P <= 4; ++P)
  {
    test::SceneParams p;
    p.Width = 123;
    p.Height = 77;
    p.Ranks = P;
    p.Seed = 40u + static_cast<unsigned>(P);
    Case c = MakeCase(p, bg);
    std::vector<ImageRGBAZ> weak = Hinted(c.Inputs, bg, false, 100u + P, true);
    const std::size_t n = c.Reference.NumberOfPixels();
    std::vector<std::size_t> planted;
    for (std::size_t q : { std::size_t(0), n / 3, n / 2, (2 * n) / 3 + 5, n - 1 })
    {
      while (q < n && DepthIsActive(c.Reference.Depth[q]))
      {
        ++q;
      }
      if (q < n)
      {
        planted.push_back(q);
      }
    }
    SL_CHECK(planted.size() >= 3);
    for (ImageRGBAZ& im : weak)
    {
      im.Bounds.X0 = im.Bounds.Y0 = 0; // conservative: the whole image
      im.Bounds.X1 = im.Width;
      im.Bounds.Y1 = im.Height;
      im.Bounds.InsideCanonical = false;
      for (std::size_t k = 0; k < planted.size(); ++k)
      {
        im.Depth[planted[k]] = k % 2 ? 1.0f : 1.5f;
        std::memcpy(&im.Color[4 * planted[k]], junk, 4);
      }
    }
    std::vector<ImageRGBAZ> strong = weak;
    for (ImageRGBAZ& im : strong)
    {
      im.Bounds.InsideCanonical = true;
    }
    for (CompositeAlgorithm a : Algorithms)
    {
      auto comps = MakeCompositors(a, P);
      for (int sparse = 0; sparse < 2; ++sparse)
      {
        CompositeOptions o;
        o.Sparse = sparse != 0;
        std::memcpy(o.Background, bg, 4);
        Frame f = RunFrame(weak, comps, o);
        SL_CHECK(test::SameBytes(f.Result, c.Reference));
        f = RunFrame(strong, comps, o);
        int kept = 0;
        for (std::size_t k = 0; k < planted.size(); ++k)
        {
          const std::size_t q = planted[k];
          kept += f.Result.Depth[q] == (k % 2 ? 1.0f : 1.5f) &&
            std::memcmp(&f.Result.Color[4 * q], junk, 4) == 0;
        }
        SL_CHECK(kept == static_cast<int>(planted.size()));
        // everything else is the reference
        for (std::size_t q : planted)
        {
          f.Result.Depth[q] = c.Reference.Depth[q];
          std::memcpy(&f.Result.Color[4 * q], &c.Reference.Color[4 * q], 4);
        }
        SL_CHECK(test::SameBytes(f.Result, c.Reference));
        if (kept != static_cast<int>(planted.size()) && failuresReported++ < 20)
        {
          std::printf("  strong hint P=%d %s %s: %d of %zu planted pixels kept\n", P,
            CompositeAlgorithmName(a), sparse ? "sparse" : "full", kept, planted.size());
        }
      }
    }
  }
}

void TestGatherMerges()
{
  // Binary swap and direct send, sparse, with the (weak) bounds hint: rank 0
  // merges the gathered spans (GatherMode MergeFinal) instead of overwriting
  // them, canonicalising only inside its rectangle. Shown by a wrong hint: a
  // non-canonical inactive pixel planted in rank 0's image outside its
  // rectangle, inside rank 1's final span, survives; without rank 0's hint
  // (MergeFinal canonicalising every inactive pixel under the gathered
  // inactive runs) the result is the reference.
  const std::uint8_t bg[4] = { 0, 0, 0, 0 };
  test::SceneParams p;
  p.Width = 160;
  p.Height = 120;
  p.Ranks = 2;
  p.RadiusFraction = 0.05;
  p.Spheres = 12;
  Case c = MakeCase(p, bg);
  std::vector<ImageRGBAZ> in = Hinted(c.Inputs, bg, false, 5u);
  const ImageBounds& b0 = in[0].Bounds;
  const std::size_t n = c.Reference.NumberOfPixels();
  const std::size_t w = static_cast<std::size_t>(p.Width);
  const std::vector<std::int32_t> map = InterlacedRowMap(p.Height, 2);
  std::size_t sb = 0, se = 0;
  CompositeBinarySwap::FinalSpan(1, 2, n, &sb, &se);
  std::size_t q = n;
  for (std::size_t v = sb; v < se && q == n; ++v)
  {
    const int x = static_cast<int>(v % w), y = map[v / w];
    const std::size_t i = static_cast<std::size_t>(y) * w + static_cast<std::size_t>(x);
    const bool inside = x >= b0.X0 && x < b0.X1 && y >= b0.Y0 && y < b0.Y1;
    if (!inside && !DepthIsActive(c.Reference.Depth[i]))
    {
      q = i;
    }
  }
  SL_CHECK(q < n);
  q = q < n ? q : 0;
  const std::uint8_t junk[4] = { 9, 99, 199, 255 };
  in[0].Depth[q] = 1.5f;
  std::memcpy(&in[0].Color[4 * q], junk, 4);
  for (CompositeAlgorithm a : { CompositeAlgorithm::BinarySwap, CompositeAlgorithm::DirectSend })
  {
    auto comps = MakeCompositors(a, 2);
    CompositeOptions o;
    o.Sparse = true;
    Frame f = RunFrame(in, comps, o);
    SL_CHECK(f.Result.Depth[q] == 1.5f && std::memcmp(&f.Result.Color[4 * q], junk, 4) == 0);
    std::vector<ImageRGBAZ> noHint = in;
    noHint[0].Bounds = ImageBounds();
    f = RunFrame(noHint, comps, o);
    SL_CHECK(test::SameBytes(f.Result, c.Reference));
  }
}

void TestLarge()
{
  // 8192 x 8192 at P = 2: pairwise tree full, binary swap sparse.
  const std::uint8_t bg[4] = { 0, 0, 0, 0 };
  test::SceneParams p;
  p.Width = 8192;
  p.Height = 8192;
  p.Ranks = 2;
  p.Spheres = 30;
  p.RadiusFraction = 0.02;
  p.GarbageBackground = false;
  Case c = MakeCase(p, bg);
  {
    auto comps = MakeCompositors(CompositeAlgorithm::PairwiseTree, 2);
    Frame f = RunFrame(c.Inputs, comps, CompositeOptions());
    SL_CHECK(test::SameBytes(f.Result, c.Reference));
  }
  {
    auto comps = MakeCompositors(CompositeAlgorithm::BinarySwap, 2);
    CompositeOptions o;
    o.Sparse = true;
    Frame f = RunFrame(c.Inputs, comps, o);
    SL_CHECK(test::SameBytes(f.Result, c.Reference));
    const std::int64_t active = static_cast<std::int64_t>(c.Reference.CountActivePixels());
    std::printf("8192^2 sparse: rank 1 sent %lld bytes, %lld active pixels in the composite\n",
      static_cast<long long>(f.Stats[1].BytesSent), static_cast<long long>(active));
    SL_CHECK(f.Stats[1].BytesSent < 8 * active + 8LL * 8192 * 8192 / 100);
  }
}

} // namespace

int main(int argc, char* argv[])
{
  TestKernels();
  TestKernelsInPlace();
  SetKernelSimd(KernelSimd::Portable); // the fallback kernels, as a CPU without AVX2 runs them
  TestSparseCodec();
  TestFusedCanonicalEncode();
  TestCanonicalizeExtent();
  SetKernelSimd(KernelSimd::Best);
  TestSparseCodec();
  TestFusedCanonicalEncode();
  TestCanonicalizeExtent();
  SetKernelSimd(KernelSimd::Avx2); // AVX2 without AVX-512
  TestSparseCodec();
  TestFusedCanonicalEncode();
  TestCanonicalizeExtent();
  SetKernelSimd(KernelSimd::Best);
  TestNearDepthCodec();
  TestKernelLevels();
  TestSimdLevels();
  TestSizes();
  TestReuseAndSwitch();
  TestMismatch();
  TestArrivalOrder();
  TestTileCounts();
  TestPairingChoice();
  TestPairingPlan();
  TestStats();
  TestHintUsed();
  TestStrongHintUsed();
  TestGatherMerges();
  if (argc > 1 && std::string(argv[1]) == "large")
  {
    TestLarge();
  }
  return sortlast::test::Result();
}
