// The vector loops must round exactly like the scalar ones (identical
// images at every SIMD level): no fused multiply-add, which the AVX-512
// target would otherwise allow the compiler to form. (Before every include,
// so inlining is not blocked by differing options.)
#pragma GCC optimize("fp-contract=off")

#include "slRasterizer.h"

#include "slRasterClip.h"
#include "slRasterSetup.h"
#include "slRasterShade.h"
#include "slRasterTransform.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <limits>
#include <memory>
#include <mutex>
#include <thread>
#include <type_traits>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#define SL_RASTER_AVX2 1
#include <immintrin.h>
#endif

namespace sortlast
{

namespace
{
using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b)
{
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// Worker threads kept between frames. Run(n, f) calls f(0) .. f(n - 1)
// once each, in parallel on the calling thread and at most n - 1 workers,
// each call claimed by whichever thread is free first, and returns when
// every call has returned. A worker that starts late (on a loaded machine:
// a time slice or more) finds the calls taken and leaves no one waiting
// for it; with a thread started per call (before), every stage waited at
// its join for the last thread to be scheduled, and a thread's start cost
// tens of microseconds in every stage of every frame.
class WorkerTeam
{
public:
  WorkerTeam() = default;
  WorkerTeam(const WorkerTeam&) = delete;
  WorkerTeam& operator=(const WorkerTeam&) = delete;
  ~WorkerTeam()
  {
    {
      std::lock_guard<std::mutex> lock(this->M);
      this->Stop = true;
    }
    this->Wake.notify_all();
    for (std::thread& w : this->Workers)
    {
      w.join();
    }
  }
  template <class F>
  void Run(int n, F&& f)
  {
    if (n <= 1)
    {
      f(0);
      return;
    }
    using G = typename std::remove_reference<F>::type;
    this->Start(n, [](void* c, int t) { (*static_cast<G*>(c))(t); },
      const_cast<void*>(static_cast<const void*>(&f)));
  }

private:
  using Call = void (*)(void*, int);
  std::mutex M;
  std::condition_variable Wake, Finished;
  std::vector<std::thread> Workers;
  bool Stop = false;
  // the current job (written under M): a worker copies it when it wakes
  std::uint32_t Generation = 0;
  Call CallF = nullptr;
  void* Ctx = nullptr;
  int N = 0;
  // the job's generation (high half) and next call (low half): a worker
  // still holding an older generation never claims a newer job's call
  std::atomic<std::uint64_t> Ticket{ 0 };
  std::atomic<int> Done{ 0 }; // calls returned, of this job

  void Start(int n, Call call, void* ctx)
  {
    std::uint32_t gen;
    {
      std::lock_guard<std::mutex> lock(this->M);
      while (static_cast<int>(this->Workers.size()) < n - 1)
      {
        const int index = static_cast<int>(this->Workers.size());
        this->Workers.emplace_back([this, index]() { this->Loop(index); });
      }
      this->CallF = call;
      this->Ctx = ctx;
      this->N = n;
      this->Done.store(0, std::memory_order_relaxed);
      gen = ++this->Generation;
      this->Ticket.store(static_cast<std::uint64_t>(gen) << 32, std::memory_order_release);
    }
    this->Wake.notify_all();
    this->Work(gen, call, ctx, n);
    if (this->Done.load(std::memory_order_acquire) != n)
    {
      std::unique_lock<std::mutex> lock(this->M);
      this->Finished.wait(lock, [&] { return this->Done.load(std::memory_order_acquire) == n; });
    }
  }
  void Work(std::uint32_t gen, Call call, void* ctx, int n)
  {
    for (;;)
    {
      std::uint64_t v = this->Ticket.load(std::memory_order_acquire);
      do
      {
        if (static_cast<std::uint32_t>(v >> 32) != gen || static_cast<int>(v & 0xffffffffu) >= n)
        {
          return;
        }
      } while (!this->Ticket.compare_exchange_weak(v, v + 1, std::memory_order_acq_rel, std::memory_order_acquire));
      call(ctx, static_cast<int>(v & 0xffffffffu));
      if (this->Done.fetch_add(1, std::memory_order_acq_rel) + 1 == n)
      {
        std::lock_guard<std::mutex> lock(this->M);
        this->Finished.notify_all();
      }
    }
  }
  void Loop(int index)
  {
    std::uint32_t seen = 0;
    std::unique_lock<std::mutex> lock(this->M);
    for (;;)
    {
      this->Wake.wait(lock, [&] { return this->Stop || this->Generation != seen; });
      if (this->Stop)
      {
        return;
      }
      seen = this->Generation;
      if (index + 1 >= this->N)
      {
        continue; // a job for fewer threads
      }
      const Call call = this->CallF;
      void* ctx = this->Ctx;
      const int n = this->N;
      lock.unlock();
      this->Work(seen, call, ctx, n);
      lock.lock();
    }
  }
};

struct PhongRecord
{
  float N[3][3];
  float P[3][3];
  float U[3]; // colour-table coordinates (meshes with a ColorTable)
  std::uint32_t Mesh;
};

struct VertexChunk
{
  std::size_t Mesh, Begin, End;
};

constexpr int MaxThreads = 63;
constexpr std::size_t RasterChunkBlock = 2048; // chunks per task of the per-chunk passes
constexpr int LocalBits = 26;
constexpr std::uint32_t LocalMask = (1u << LocalBits) - 1;
constexpr std::uint32_t PhongFlag = 1u << 30;
constexpr std::uint32_t BackFlag = 1u << 31;

inline void Unpack(std::uint32_t c, float out[4])
{
  out[0] = static_cast<float>(c & 0xff);
  out[1] = static_cast<float>((c >> 8) & 0xff);
  out[2] = static_cast<float>((c >> 16) & 0xff);
  out[3] = static_cast<float>(c >> 24);
}

inline void FaceNormal(const float* p0, const float* p1, const float* p2, float n[3])
{
  const float a[3] = { p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2] };
  const float b[3] = { p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2] };
  n[0] = a[1] * b[2] - a[2] * b[1];
  n[1] = a[2] * b[0] - a[0] * b[2];
  n[2] = a[0] * b[1] - a[1] * b[0];
  const float l2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
  const float il = l2 > 0 ? 1.0f / std::sqrt(l2) : 0.0f;
  n[0] *= il;
  n[1] *= il;
  n[2] *= il;
}

// Flat shading's inputs for a triangle (eye positions p, base colours rgba in
// the mesh's vertex order): the face normal turned towards the viewer, the
// centroid and the mean colour. (EmitTriangle lights them with ShadePoint;
// the batched flat path with ShadeVertices, parallel = true: the same flip.)
inline std::uint32_t FlatInputs(const float* const p[3], const std::uint32_t rgba[3], float fn[3], float c[3])
{
  FaceNormal(p[0], p[1], p[2], fn);
  if (fn[2] < 0) // towards the viewer, as VTK's derivative normals
  {
    fn[0] = -fn[0];
    fn[1] = -fn[1];
    fn[2] = -fn[2];
  }
  c[0] = (p[0][0] + p[1][0] + p[2][0]) / 3;
  c[1] = (p[0][1] + p[1][1] + p[2][1]) / 3;
  c[2] = (p[0][2] + p[1][2] + p[2][2]) / 3;
  float a[4] = { 0, 0, 0, 0 };
  for (int k = 0; k < 3; ++k)
  {
    float u[4];
    Unpack(rgba[k], u);
    for (int j = 0; j < 4; ++j)
    {
      a[j] += u[j];
    }
  }
  return static_cast<std::uint32_t>(a[0] / 3 + 0.5f) | (static_cast<std::uint32_t>(a[1] / 3 + 0.5f) << 8) |
    (static_cast<std::uint32_t>(a[2] / 3 + 0.5f) << 16) | (static_cast<std::uint32_t>(a[3] / 3 + 0.5f) << 24);
}

// Pixels where a fragment passed GL_LEQUAL at exactly the stored depth (a
// tie: its winner depends on the drawing order), as image pixel indices; a
// few per frame at most in practice (intersecting surfaces), so a fixed
// array; more than fit: Overflow.
struct TieList
{
  static constexpr std::uint32_t Capacity = 256;
  std::uint32_t N = 0;
  bool Overflow = false;
  std::uint32_t Pixel[Capacity];
  void Add(std::size_t i)
  {
    if (this->N < Capacity)
    {
      this->Pixel[this->N++] = static_cast<std::uint32_t>(i);
    }
    else
    {
      this->Overflow = true;
    }
  }
};

#if SL_RASTER_AVX2
// The pixel loop of a small triangle (vertices within 64 pixels of each
// other, so every edge value over the box and 8 pixels past it fits 30 bits),
// 8 pixels of a row per step in AVX2 lanes. Same arithmetic, in the same
// order and without FMA, as the scalar fragment loop in RasterTriangle, so the
// bytes written are identical (tested: TestRasterCoverage "simd").
struct SmallArgs
{
  std::uint8_t* Color;
  float* Depth;
  std::uint32_t* Visibility;
  float* Bary;
  std::uint32_t* Counter;
  int Width, Height; // (Height: whether a block's rows lie in the buffer)
  bool PhongFrame;
  bool Linear;
  int X0, X1, Y0, Y1;
  std::int32_t E[3], Sx[3], Sy[3], Bias[3]; // edge values at (X0, Y0) centre, steps
  float ZOrigin, DzDx, DzDy, ZLow;
  int MinY;
  float InvA, IW[3];
  float C0[4], D1[4], D2[4]; // colour + 0.5, differences
  std::uint32_t Rgba0, Vis;
  TieList* Ties; // where a fragment tied the stored depth (GL_LEQUAL only)
};

// Less: the depth test is GL_LESS (reverse drawing order), else GL_LEQUAL.
template <int Mode, bool Count, bool Less>
__attribute__((target("avx2"))) void RasterSmallAvx2(const SmallArgs& args)
{
  // Everything in locals: the masked stores below would otherwise make the
  // compiler reload args after each one (it may alias).
  std::uint8_t* const __restrict color = args.Color;
  float* const __restrict depth = args.Depth;
  std::uint32_t* const __restrict visibility = args.Visibility;
  float* const __restrict bary = args.Bary;
  std::uint32_t* const __restrict counter = args.Counter;
  const int W = args.Width, X0 = args.X0, X1 = args.X1, Y0 = args.Y0, Y1 = args.Y1, MinY = args.MinY;
  const bool phongFrame = args.PhongFrame, linear = args.Linear;
  const std::int32_t E0 = args.E[0], E1 = args.E[1], E2 = args.E[2];
  const std::int32_t Sx0 = args.Sx[0], Sx1 = args.Sx[1], Sx2 = args.Sx[2];
  const std::int32_t Sy0 = args.Sy[0], Sy1 = args.Sy[1], Sy2 = args.Sy[2];
  const float zOrigin = args.ZOrigin, dzdyS = args.DzDy;
  const __m256 zlow = _mm256_set1_ps(args.ZLow);
  const __m256i iota = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const __m256i vsx0 = _mm256_mullo_epi32(iota, _mm256_set1_epi32(Sx0));
  const __m256i vsx1 = _mm256_mullo_epi32(iota, _mm256_set1_epi32(Sx1));
  const __m256i vsx2 = _mm256_mullo_epi32(iota, _mm256_set1_epi32(Sx2));
  const __m256 zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.0f), v255 = _mm256_set1_ps(255.0f);
  const __m256 dzdx = _mm256_set1_ps(args.DzDx), invA = _mm256_set1_ps(args.InvA);
  const __m256 iw0 = _mm256_set1_ps(args.IW[0]), iw1 = _mm256_set1_ps(args.IW[1]),
               iw2 = _mm256_set1_ps(args.IW[2]);
  const __m256i bias1 = _mm256_set1_epi32(args.Bias[1]), bias2 = _mm256_set1_epi32(args.Bias[2]);
  const __m256i vrgba0 = _mm256_set1_epi32(static_cast<int>(args.Rgba0));
  const __m256i vvis = _mm256_set1_epi32(static_cast<int>(args.Vis));
  __m256 c0[4], d1[4], d2[4];
  for (int c = 0; c < 4; ++c)
  {
    c0[c] = _mm256_set1_ps(args.C0[c]);
    d1[c] = _mm256_set1_ps(args.D1[c]);
    d2[c] = _mm256_set1_ps(args.D2[c]);
  }
  for (int y = Y0; y <= Y1; ++y)
  {
    const std::int32_t r = y - Y0;
    const std::int32_t er0 = E0 + r * Sy0, er1 = E1 + r * Sy1, er2 = E2 + r * Sy2;
    const __m256 zrow = _mm256_set1_ps(zOrigin + dzdyS * static_cast<float>(y - MinY));
    const std::size_t rowBase = static_cast<std::size_t>(y) * W;
    for (int xs = X0; xs <= X1; xs += 8)
    {
      const std::int32_t off = xs - X0;
      const __m256i l0 = _mm256_add_epi32(_mm256_set1_epi32(er0 + off * Sx0), vsx0);
      const __m256i l1 = _mm256_add_epi32(_mm256_set1_epi32(er1 + off * Sx1), vsx1);
      const __m256i l2 = _mm256_add_epi32(_mm256_set1_epi32(er2 + off * Sx2), vsx2);
      const __m256i valid = _mm256_cmpgt_epi32(_mm256_set1_epi32(X1 - xs + 1), iota);
      const __m256i cov =
        _mm256_andnot_si256(_mm256_srai_epi32(_mm256_or_si256(_mm256_or_si256(l0, l1), l2), 31), valid);
      // No branch on coverage or on the depth test below: both are
      // unpredictable (overdraw), masked loads and stores instead.
      const std::size_t i = rowBase + xs;
      if (Count)
      {
        for (int m = _mm256_movemask_ps(_mm256_castsi256_ps(cov)); m; m &= m - 1)
        {
          ++counter[i + __builtin_ctz(static_cast<unsigned>(m))];
        }
      }
      const __m256i xi = _mm256_add_epi32(_mm256_set1_epi32(off), iota);
      __m256 z = _mm256_add_ps(zrow, _mm256_mul_ps(dzdx, _mm256_cvtepi32_ps(xi)));
      z = _mm256_min_ps(_mm256_max_ps(z, zlow), one);
      const __m256 d = _mm256_maskload_ps(depth + i, cov);
      const __m256i pass = _mm256_and_si256(_mm256_castps_si256(_mm256_cmp_ps(z, d, Less ? _CMP_LT_OQ : _CMP_LE_OQ)), cov);
      if (!Less)
      {
        for (int m = _mm256_movemask_ps(_mm256_and_ps(_mm256_cmp_ps(z, d, _CMP_EQ_OQ), _mm256_castsi256_ps(cov)));
             m; m &= m - 1)
        {
          args.Ties->Add(i + __builtin_ctz(static_cast<unsigned>(m)));
        }
      }
      _mm256_maskstore_ps(depth + i, pass, z);
      int* cp = reinterpret_cast<int*>(color + 4 * i);
      if (Mode != 2 && phongFrame)
      {
        _mm256_maskstore_epi32(reinterpret_cast<int*>(visibility + i), pass, _mm256_setzero_si256());
      }
      if (Mode == 0)
      {
        _mm256_maskstore_epi32(cp, pass, vrgba0);
        continue;
      }
      const __m256 w1 = _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_sub_epi32(l1, bias1)), invA);
      const __m256 w2 = _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_sub_epi32(l2, bias2)), invA);
      __m256 b1 = w1, b2 = w2;
      if (!linear)
      {
        const __m256 w0 = _mm256_sub_ps(_mm256_sub_ps(one, w1), w2);
        const __m256 q0 = _mm256_mul_ps(w0, iw0), q1 = _mm256_mul_ps(w1, iw1), q2 = _mm256_mul_ps(w2, iw2);
        const __m256 sc = _mm256_div_ps(one, _mm256_add_ps(_mm256_add_ps(q0, q1), q2));
        b1 = _mm256_mul_ps(q1, sc);
        b2 = _mm256_mul_ps(q2, sc);
      }
      __m256i packed = _mm256_setzero_si256();
      for (int c = 0; c < 4; ++c)
      {
        const __m256 v =
          _mm256_add_ps(c0[c], _mm256_add_ps(_mm256_mul_ps(b1, d1[c]), _mm256_mul_ps(b2, d2[c])));
        const __m256i q = _mm256_cvttps_epi32(_mm256_min_ps(_mm256_max_ps(v, zero), v255));
        packed = _mm256_or_si256(packed, _mm256_slli_epi32(q, 8 * c));
      }
      _mm256_maskstore_epi32(cp, pass, packed);
      if (Mode == 2)
      {
        _mm256_maskstore_epi32(reinterpret_cast<int*>(visibility + i), pass, vvis);
        // interleave b1, b2 per pixel: pixels 0-3 then 4-7
        const __m256 lo = _mm256_unpacklo_ps(b1, b2), hi = _mm256_unpackhi_ps(b1, b2);
        const __m256i mlo = _mm256_unpacklo_epi32(pass, pass), mhi = _mm256_unpackhi_epi32(pass, pass);
        _mm256_maskstore_ps(bary + 2 * i, _mm256_permute2x128_si256(mlo, mhi, 0x20),
          _mm256_permute2f128_ps(lo, hi, 0x20));
        _mm256_maskstore_ps(bary + 2 * i + 8, _mm256_permute2x128_si256(mlo, mhi, 0x31),
          _mm256_permute2f128_ps(lo, hi, 0x31));
      }
    }
  }
}

// The same pixel loop with 16 AVX-512 lanes as a block of LW x (16 / LW)
// pixels (4 x 4 for boxes up to 4 pixels wide, 8 x 2 up to 8, else 16 x 1),
// so small triangles use most lanes. Same arithmetic as the scalar loop.
#define SL_AVX512 __attribute__((target("avx2,avx512f,avx512vl,avx512bw,avx512dq")))
// A block's rows are read and written only up to its last row in the box
// (rows: how many): past the image's last row the memory may not be mapped,
// and a masked row store compiled as VEXTRACTF32X4 m128 {k} (GCC folds the
// extract into the store) faults there even with an empty mask (no memory
// fault suppression for that instruction: seen as a SIGSEGV on a 64 x 64
// image at the heap's end).
template <int LW>
SL_AVX512 inline __m512 LoadBlock(const float* p, int W, __mmask16 m, int rows)
{
  if (LW == 16)
  {
    return _mm512_maskz_loadu_ps(m, p);
  }
  else if (LW == 8)
  {
    const __m256 a = _mm256_maskz_loadu_ps(static_cast<__mmask8>(m), p);
    const __m256 b = rows > 1 ? _mm256_maskz_loadu_ps(static_cast<__mmask8>(m >> 8), p + W) : _mm256_setzero_ps();
    return _mm512_insertf32x8(_mm512_castps256_ps512(a), b, 1);
  }
  else
  {
    __m512 v = _mm512_castps128_ps512(_mm_maskz_loadu_ps(static_cast<__mmask8>(m & 0xf), p));
    if (rows > 1)
      v = _mm512_insertf32x4(v, _mm_maskz_loadu_ps(static_cast<__mmask8>((m >> 4) & 0xf), p + W), 1);
    if (rows > 2)
      v = _mm512_insertf32x4(v, _mm_maskz_loadu_ps(static_cast<__mmask8>((m >> 8) & 0xf), p + 2 * W), 2);
    if (rows > 3)
      v = _mm512_insertf32x4(v, _mm_maskz_loadu_ps(static_cast<__mmask8>(m >> 12), p + 3 * W), 3);
    return v;
  }
}

template <int LW>
SL_AVX512 inline void StoreBlock(float* p, int W, __mmask16 m, __m512 v, int rows)
{
  if (LW == 16)
  {
    _mm512_mask_storeu_ps(p, m, v);
  }
  else if (LW == 8)
  {
    _mm256_mask_storeu_ps(p, static_cast<__mmask8>(m), _mm512_castps512_ps256(v));
    if (rows > 1)
      _mm256_mask_storeu_ps(p + W, static_cast<__mmask8>(m >> 8), _mm512_extractf32x8_ps(v, 1));
  }
  else
  {
    _mm_mask_storeu_ps(p, static_cast<__mmask8>(m & 0xf), _mm512_castps512_ps128(v));
    if (rows > 1)
      _mm_mask_storeu_ps(p + W, static_cast<__mmask8>((m >> 4) & 0xf), _mm512_extractf32x4_ps(v, 1));
    if (rows > 2)
      _mm_mask_storeu_ps(p + 2 * W, static_cast<__mmask8>((m >> 8) & 0xf), _mm512_extractf32x4_ps(v, 2));
    if (rows > 3)
      _mm_mask_storeu_ps(p + 3 * W, static_cast<__mmask8>(m >> 12), _mm512_extractf32x4_ps(v, 3));
  }
}

// A reads the triangle: SmallView (one SmallArgs) or BatchView (lane j of a
// 16-triangle setup batch, Batch16). (Not inlined: in DrawBatch512 its size
// slowed the 4 x 4 path of the isosurface's tiny triangles.)
template <int Mode, bool Count, bool Less, int LW, class A>
SL_AVX512 __attribute__((noinline)) bool RasterSmall512Impl(const A& args)
{
  constexpr int LH = 16 / LW;
  __mmask16 anyPass = 0;
  std::uint8_t* const __restrict color = args.Color();
  float* const __restrict depth = args.Depth();
  std::uint32_t* const __restrict visibility = args.Visibility();
  std::uint32_t* const __restrict counter = args.Counter();
  const int W = args.Width(), X0 = args.X0(), X1 = args.X1(), Y0 = args.Y0(), Y1 = args.Y1(),
            MinY = args.MinY();
  const bool phongFrame = args.PhongFrame(), linear = args.Linear();
  const std::int32_t E0 = args.E(0), E1 = args.E(1), E2 = args.E(2);
  const std::int32_t Sx0 = args.Sx(0), Sx1 = args.Sx(1), Sx2 = args.Sx(2);
  const std::int32_t Sy0 = args.Sy(0), Sy1 = args.Sy(1), Sy2 = args.Sy(2);
  const __m512i iota = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const __m512i lx = _mm512_and_si512(iota, _mm512_set1_epi32(LW - 1));
  const __m512i ly = _mm512_srli_epi32(iota, LW == 16 ? 4 : (LW == 8 ? 3 : 2));
  auto lane = [&](std::int32_t sx, std::int32_t sy) SL_AVX512 {
    return _mm512_add_epi32(
      _mm512_mullo_epi32(lx, _mm512_set1_epi32(sx)), _mm512_mullo_epi32(ly, _mm512_set1_epi32(sy)));
  };
  const __m512i vo0 = lane(Sx0, Sy0), vo1 = lane(Sx1, Sy1), vo2 = lane(Sx2, Sy2);
  const __m512 zero = _mm512_setzero_ps(), one = _mm512_set1_ps(1.0f), v255 = _mm512_set1_ps(255.0f);
  const __m512 dzdx = _mm512_set1_ps(args.DzDx()), dzdy = _mm512_set1_ps(args.DzDy());
  const __m512 zorig = _mm512_set1_ps(args.ZOrigin());
  const __m512 zlow = _mm512_set1_ps(args.ZLow());
  const __m512i vrgba0 = _mm512_set1_epi32(static_cast<int>(args.Rgba0()));
  for (int y = Y0; y <= Y1; y += LH)
  {
    const std::int32_t r = y - Y0;
    const std::int32_t er0 = E0 + r * Sy0, er1 = E1 + r * Sy1, er2 = E2 + r * Sy2;
    const __m512i yl = _mm512_add_epi32(_mm512_set1_epi32(y - MinY), ly);
    // z = (ZOrigin + DzDy (y - MinY)) + DzDx (x - X0), as the scalar loop
    const __m512 zrow = _mm512_add_ps(zorig, _mm512_mul_ps(dzdy, _mm512_cvtepi32_ps(yl)));
    const __mmask16 rowsValid =
      _mm512_cmplt_epi32_mask(ly, _mm512_set1_epi32(Y1 - y + 1));
    // (LoadBlock / StoreBlock: all LH rows, as masked rows past the box's
    // last one change nothing, unless they pass the buffer's end)
    const int blockRows = y + LH <= args.Height() ? LH : Y1 - y + 1;
    const std::size_t rowBase = static_cast<std::size_t>(y) * W;
    for (int xs = X0; xs <= X1; xs += LW)
    {
      const std::int32_t off = xs - X0;
      const __m512i l0 = _mm512_add_epi32(_mm512_set1_epi32(er0 + off * Sx0), vo0);
      const __m512i l1 = _mm512_add_epi32(_mm512_set1_epi32(er1 + off * Sx1), vo1);
      const __m512i l2 = _mm512_add_epi32(_mm512_set1_epi32(er2 + off * Sx2), vo2);
      const __mmask16 valid =
        _mm512_mask_cmplt_epi32_mask(rowsValid, lx, _mm512_set1_epi32(X1 - xs + 1));
      const __mmask16 cov = _mm512_mask_cmpge_epi32_mask(
        valid, _mm512_or_si512(_mm512_or_si512(l0, l1), l2), _mm512_setzero_si512());
      const std::size_t i = rowBase + xs;
      if (Count)
      {
        for (unsigned m = cov; m; m &= m - 1)
        {
          const int j = __builtin_ctz(m);
          ++counter[i + static_cast<std::size_t>(j / LW) * W + (j % LW)];
        }
      }
      const __m512i xi = _mm512_add_epi32(_mm512_set1_epi32(off), lx);
      __m512 z = _mm512_add_ps(zrow, _mm512_mul_ps(dzdx, _mm512_cvtepi32_ps(xi)));
      z = _mm512_min_ps(_mm512_max_ps(z, zlow), one);
      const __m512 d = LoadBlock<LW>(depth + i, W, cov, blockRows);
      const __mmask16 pass = _mm512_mask_cmp_ps_mask(cov, z, d, Less ? _CMP_LT_OQ : _CMP_LE_OQ);
      if (!pass)
      {
        // most blocks of an overdrawn scene lose the depth test everywhere
        // (molecules: 3 of 4): no stores at all (not even empty masked ones:
        // VTK molecules frame 26.2 -> 25.4 ms CPU)
        continue;
      }
      StoreBlock<LW>(depth + i, W, pass, z, blockRows);
      anyPass |= pass;
      if (!Less)
      {
        for (unsigned m = _mm512_mask_cmp_ps_mask(pass, z, d, _CMP_EQ_OQ); m; m &= m - 1)
        {
          const int j = __builtin_ctz(m);
          args.Ties()->Add(i + static_cast<std::size_t>(j / LW) * W + (j % LW));
        }
      }
      float* cp = reinterpret_cast<float*>(color + 4 * i);
      if (phongFrame)
      {
        StoreBlock<LW>(reinterpret_cast<float*>(visibility + i), W, pass, zero, blockRows);
      }
      if (Mode == 0)
      {
        StoreBlock<LW>(cp, W, pass, _mm512_castsi512_ps(vrgba0), blockRows);
        continue;
      }
      // (the triangle's constants read here, not held in registers over
      // the loop: fewer spills; asm: the compiler may not hoist the loads)
      const A* ap = &args;
      asm("" : "+r"(ap));
      const __m512 invA = _mm512_set1_ps(ap->InvA());
      const __m512 w1 = _mm512_mul_ps(_mm512_cvtepi32_ps(_mm512_sub_epi32(l1, _mm512_set1_epi32(ap->Bias(1)))), invA);
      const __m512 w2 = _mm512_mul_ps(_mm512_cvtepi32_ps(_mm512_sub_epi32(l2, _mm512_set1_epi32(ap->Bias(2)))), invA);
      __m512 b1 = w1, b2 = w2;
      if (!linear)
      {
        const __m512 w0 = _mm512_sub_ps(_mm512_sub_ps(one, w1), w2);
        const __m512 q0 = _mm512_mul_ps(w0, _mm512_set1_ps(ap->IW(0))), q1 = _mm512_mul_ps(w1, _mm512_set1_ps(ap->IW(1))),
                     q2 = _mm512_mul_ps(w2, _mm512_set1_ps(ap->IW(2)));
        const __m512 sc = _mm512_div_ps(one, _mm512_add_ps(_mm512_add_ps(q0, q1), q2));
        b1 = _mm512_mul_ps(q1, sc);
        b2 = _mm512_mul_ps(q2, sc);
      }
      __m512i packed = _mm512_setzero_si512();
      for (int c = 0; c < 4; ++c)
      {
        const __m512 v = _mm512_add_ps(_mm512_set1_ps(ap->C0(c)),
          _mm512_add_ps(_mm512_mul_ps(b1, _mm512_set1_ps(ap->D1(c))), _mm512_mul_ps(b2, _mm512_set1_ps(ap->D2(c)))));
        const __m512i q = _mm512_cvttps_epi32(_mm512_min_ps(_mm512_max_ps(v, zero), v255));
        packed = _mm512_or_si512(packed, _mm512_slli_epi32(q, 8 * c));
      }
      StoreBlock<LW>(cp, W, pass, _mm512_castsi512_ps(packed), blockRows);
    }
  }
  return anyPass != 0;
}

struct SmallView
{
  const SmallArgs& S;
  std::uint8_t* Color() const { return S.Color; }
  float* Depth() const { return S.Depth; }
  std::uint32_t* Visibility() const { return S.Visibility; }
  std::uint32_t* Counter() const { return S.Counter; }
  int Width() const { return S.Width; }
  int Height() const { return S.Height; }
  int X0() const { return S.X0; }
  int X1() const { return S.X1; }
  int Y0() const { return S.Y0; }
  int Y1() const { return S.Y1; }
  int MinY() const { return S.MinY; }
  bool PhongFrame() const { return S.PhongFrame; }
  bool Linear() const { return S.Linear; }
  std::int32_t E(int k) const { return S.E[k]; }
  std::int32_t Sx(int k) const { return S.Sx[k]; }
  std::int32_t Sy(int k) const { return S.Sy[k]; }
  std::int32_t Bias(int k) const { return S.Bias[k]; }
  float ZOrigin() const { return S.ZOrigin; }
  float ZLow() const { return S.ZLow; }
  float DzDx() const { return S.DzDx; }
  float DzDy() const { return S.DzDy; }
  float InvA() const { return S.InvA; }
  float IW(int k) const { return S.IW[k]; }
  float C0(int c) const { return S.C0[c]; }
  float D1(int c) const { return S.D1[c]; }
  float D2(int c) const { return S.D2[c]; }
  std::uint32_t Rgba0() const { return S.Rgba0; }
  TieList* Ties() const { return S.Ties; }
};

template <int Mode, bool Count, bool Less, int LW>
SL_AVX512 void RasterSmall512(const SmallArgs& args)
{
  RasterSmall512Impl<Mode, Count, Less, LW>(SmallView{ args });
}

// The first tests of SetupRange for 16 triangles: bad index or NaN vertex
// (culled), all outside one frustum plane (rejected), then for triangles
// needing no clipping zero area or culled facing (culled) and no pixel
// centre in the box (empty). Counts those; returns the mask of the others.
#define SL_AVX512_BMI2 __attribute__((target("avx2,avx512f,avx512vl,avx512bw,avx512dq,bmi2")))
// What the classifier learnt, for the batched setup (SetupBatch512).
struct Classified
{
  __m512i Ix[3], Fx[3], Fy[3];
  __m512 Z[3]; // window depths (when asked for), of the valid lanes
  __m512i Px0, Px1, Py0, Py1; // pixel box, clamped to the viewport
  __m512i MinX, MaxX, MinY, MaxY; // fixed-point extent
  __mmask16 NoClip, Neg;
};

SL_AVX512_BMI2 inline __attribute__((always_inline)) std::uint32_t ClassifyCore(
  const std::uint32_t* tri, std::uint32_t np, const std::uint16_t* outcode, const std::int32_t* fixed,
  int width, int height, bool cullBack, bool cullFront, std::size_t& culled, std::size_t& rejected,
  std::size_t& empty, Classified& out, const float* windowZ = nullptr)
{
  const __m512i idx3 = _mm512_mullo_epi32(
    _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15), _mm512_set1_epi32(3));
  const int* t = reinterpret_cast<const int*>(tri);
  __m512i ix[3];
  __mmask16 valid = 0xffff;
  const __m512i vnp = _mm512_set1_epi32(static_cast<int>(np));
  for (int k = 0; k < 3; ++k)
  {
    ix[k] = _mm512_i32gather_epi32(idx3, t + k, 4);
    valid &= _mm512_cmplt_epu32_mask(ix[k], vnp);
  }
  __m512i oc[3], fx[3], fy[3];
  const __m512i zero = _mm512_setzero_si512();
  // The vertex gathers depend on the indices only (not on the outcodes):
  // they all start at once. The fixed-point x, y and window depth of the
  // valid lanes needing clipping (or rejected) are read but not used:
  // every use below and in SetupBatch512 is masked by NoClip.
  for (int k = 0; k < 3; ++k)
  {
    fx[k] = _mm512_mask_i32gather_epi32(zero, valid, ix[k], fixed, 8);
    fy[k] = _mm512_mask_i32gather_epi32(zero, valid, ix[k], fixed + 1, 8);
    if (windowZ)
      out.Z[k] = _mm512_mask_i32gather_ps(_mm512_setzero_ps(), valid, ix[k], windowZ, 4);
  }
  for (int k = 0; k < 3; ++k)
  {
    // 4 bytes at the 16-bit outcode (the array has one spare element)
    oc[k] = _mm512_and_si512(
      _mm512_mask_i32gather_epi32(zero, valid, ix[k], outcode, 2), _mm512_set1_epi32(0xffff));
  }
  const __m512i oor = _mm512_or_si512(_mm512_or_si512(oc[0], oc[1]), oc[2]);
  const __m512i oand = _mm512_and_si512(_mm512_and_si512(oc[0], oc[1]), oc[2]);
  const __mmask16 nan = _mm512_mask_test_epi32_mask(valid, oor, _mm512_set1_epi32(OutNaN));
  const __mmask16 rej =
    _mm512_mask_test_epi32_mask(valid & ~nan, oand, _mm512_set1_epi32(OutRejectMask));
  const __mmask16 rest = valid & ~nan & ~rej;
  const __mmask16 noclip = _mm512_mask_testn_epi32_mask(rest, oor, _mm512_set1_epi32(OutClipMask));
  // doubled area in int64, even and odd lanes apart
  const __m512i dx1 = _mm512_sub_epi32(fx[1], fx[0]), dy2 = _mm512_sub_epi32(fy[2], fy[0]);
  const __m512i dx2 = _mm512_sub_epi32(fx[2], fx[0]), dy1 = _mm512_sub_epi32(fy[1], fy[0]);
  const __m512i aEven = _mm512_sub_epi64(_mm512_mul_epi32(dx1, dy2), _mm512_mul_epi32(dx2, dy1));
  const __m512i aOdd =
    _mm512_sub_epi64(_mm512_mul_epi32(_mm512_srli_epi64(dx1, 32), _mm512_srli_epi64(dy2, 32)),
      _mm512_mul_epi32(_mm512_srli_epi64(dx2, 32), _mm512_srli_epi64(dy1, 32)));
  const __mmask8 zEven = _mm512_cmpeq_epi64_mask(aEven, zero), zOdd = _mm512_cmpeq_epi64_mask(aOdd, zero);
  const __mmask8 nEven = _mm512_cmplt_epi64_mask(aEven, zero), nOdd = _mm512_cmplt_epi64_mask(aOdd, zero);
  const __mmask16 a0 = static_cast<__mmask16>(_pdep_u32(zEven, 0x5555u) | _pdep_u32(zOdd, 0xaaaau));
  const __mmask16 neg = static_cast<__mmask16>(_pdep_u32(nEven, 0x5555u) | _pdep_u32(nOdd, 0xaaaau));
  const __mmask16 facing =
    static_cast<__mmask16>((cullBack ? neg : 0) | (cullFront ? static_cast<__mmask16>(~neg) : 0));
  const __mmask16 degenerate = noclip & (a0 | facing);
  const __m512i h = _mm512_set1_epi32(RasterSubpixelScale / 2);
  const __m512i up = _mm512_set1_epi32(RasterSubpixelScale - 1 - RasterSubpixelScale / 2);
  const __m512i minx = _mm512_min_epi32(fx[0], _mm512_min_epi32(fx[1], fx[2]));
  const __m512i maxx = _mm512_max_epi32(fx[0], _mm512_max_epi32(fx[1], fx[2]));
  const __m512i miny = _mm512_min_epi32(fy[0], _mm512_min_epi32(fy[1], fy[2]));
  const __m512i maxy = _mm512_max_epi32(fy[0], _mm512_max_epi32(fy[1], fy[2]));
  const __m512i px0 = _mm512_max_epi32(zero, _mm512_srai_epi32(_mm512_add_epi32(minx, up), RasterSubpixelBits));
  const __m512i px1 = _mm512_min_epi32(
    _mm512_set1_epi32(width - 1), _mm512_srai_epi32(_mm512_sub_epi32(maxx, h), RasterSubpixelBits));
  const __m512i py0 = _mm512_max_epi32(zero, _mm512_srai_epi32(_mm512_add_epi32(miny, up), RasterSubpixelBits));
  const __m512i py1 = _mm512_min_epi32(
    _mm512_set1_epi32(height - 1), _mm512_srai_epi32(_mm512_sub_epi32(maxy, h), RasterSubpixelBits));
  const __mmask16 emp =
    noclip & ~degenerate & (_mm512_cmpgt_epi32_mask(px0, px1) | _mm512_cmpgt_epi32_mask(py0, py1));
  culled += static_cast<std::size_t>(__builtin_popcount((~valid & 0xffffu) | nan | degenerate));
  rejected += static_cast<std::size_t>(__builtin_popcount(rej));
  empty += static_cast<std::size_t>(__builtin_popcount(emp));
  for (int k = 0; k < 3; ++k)
  {
    out.Ix[k] = ix[k];
    out.Fx[k] = fx[k];
    out.Fy[k] = fy[k];
  }
  out.Px0 = px0;
  out.Px1 = px1;
  out.Py0 = py0;
  out.Py1 = py1;
  out.MinX = minx;
  out.MaxX = maxx;
  out.MinY = miny;
  out.MaxY = maxy;
  out.NoClip = noclip;
  out.Neg = neg;
  return static_cast<std::uint32_t>(rest & ~degenerate & ~emp);
}

SL_AVX512_BMI2 std::uint32_t ClassifyAvx512(const std::uint32_t* tri, std::uint32_t np,
  const std::uint16_t* outcode, const std::int32_t* fixed, int width, int height, bool cullBack,
  bool cullFront, std::size_t& culled, std::size_t& rejected, std::size_t& empty)
{
  Classified c;
  return ClassifyCore(
    tri, np, outcode, fixed, width, height, cullBack, cullFront, culled, rejected, empty, c);
}

// Setup of 16 triangles at once for the common case, lane by lane the same
// operations in the same order (and precision: double lanes where
// SetupDepthPlane uses double) as SetupFixed + SetupDepthPlane + the small
// path of RasterTriangle, so the pixels drawn from it are identical.
struct alignas(64) Batch16
{
  std::int32_t E[3][16], Sx[3][16], Sy[3][16], Bias[3][16];
  std::int32_t X0[16], X1[16], Y0[16], Y1[16]; // rows clipped to the thread's band
  std::int32_t MinY[16];                        // the box's first row (the depth plane's origin)
  float ZOrigin[16], DzDx[16], DzDy[16], InvA[16], IW[3][16];
  float ZNear[16]; // at most the depth of any fragment (HiZ test), clamped to [0, 1]
  float ZLow[16];  // SetupTriangle::ZLow
  float C0[4][16], D1[4][16], D2[4][16];
  std::uint32_t Rgba0[16];
  std::uint32_t Fast;   // lanes set up here (the rest of the live ones take the general path)
  std::uint32_t Draw;   // of those, to draw in this thread's band (not hidden)
  std::uint32_t Flat;   // one colour
  std::uint32_t Hidden; // skipped by the HiZ test (not in Fast nor in the live mask returned)
  // of the lanes to draw, those whose fragments may reach depth 1 (an upper
  // bound of their depths, ZNear's margin added, is not below 1; NaN too)
  std::uint32_t Far;
  std::uint32_t Linear; // screen-linear colours
};

struct BatchTarget
{
  std::uint8_t* Color;
  float* Depth;
  std::uint32_t* Counter;
  int Width;
  // HiZ: per 8 x 8 tile of the depth buffer an upper bound of its depths
  // (exact max after the batch path draws into it; stale, i.e. higher, after
  // other paths draw: depths only decrease); only whole tiles are kept.
  // Atomic: with triangle ranges the neighbouring thread reads them too
  // (relaxed loads, SetupBatch512); this thread stores them relaxed and
  // reads its own through a plain float view (same thread: no race).
  std::atomic<float>* TileMax;
  int TilesX, TilesY; // whole tiles
  // tiles drawn into since the last FlushTiles (each listed once)
  std::uint8_t* Dirty;
  std::uint32_t* DirtyList;
  std::size_t* DirtyCount;
  TieList* Ties; // SmallArgs::Ties
  int Height;    // (RasterBlock4: whether a block's 4 rows lie in the buffer)
};

static_assert(sizeof(std::atomic<float>) == sizeof(float) && alignof(std::atomic<float>) == alignof(float),
  "HiZ tiles: std::atomic<float> must have float's layout");
static_assert(std::atomic<float>::is_always_lock_free, "HiZ tiles: std::atomic<float> must be lock-free");

// The thread's own HiZ tiles as floats, for its gathers: only this thread
// stores them, so its plain reads do not race (the neighbour's reads of them
// are atomic loads).
inline const float* OwnTiles(const std::atomic<float>* tiles)
{
  return reinterpret_cast<const float*>(tiles);
}

// The largest of the tile maxima over tiles [tx0, tx1] x [ty0, ty1].
SL_AVX512 float TileRectMax(const float* tiles, int tilesX, int tx0, int tx1, int ty0, int ty1)
{
  __m512 m = _mm512_setzero_ps();
  for (int tx = tx0; tx <= tx1; tx += 16)
  {
    const int n = std::min(16, tx1 - tx + 1);
    const __mmask16 k = static_cast<__mmask16>((1u << n) - 1u);
    for (int ty = ty0; ty <= ty1; ++ty)
    {
      m = _mm512_max_ps(m, _mm512_maskz_loadu_ps(k, tiles + static_cast<std::size_t>(ty) * tilesX + tx));
    }
  }
  return _mm512_reduce_max_ps(m);
}

// Depth of every pixel in whole tile (tx, ty), maximum.
SL_AVX512 inline float TileDepthMax(const float* depth, int W, int tx, int ty)
{
  const float* p = depth + static_cast<std::size_t>(8 * ty) * W + 8 * tx;
  __m256 m = _mm256_loadu_ps(p);
  for (int r = 1; r < 8; ++r)
  {
    m = _mm256_max_ps(m, _mm256_loadu_ps(p + static_cast<std::size_t>(r) * W));
  }
  __m128 h = _mm_max_ps(_mm256_castps256_ps128(m), _mm256_extractf128_ps(m, 1));
  h = _mm_max_ps(h, _mm_movehl_ps(h, h));
  h = _mm_max_ss(h, _mm_shuffle_ps(h, h, 1));
  return _mm_cvtss_f32(h);
}

struct BatchView
{
  const Batch16& B;
  const BatchTarget& T;
  int J;
  std::uint8_t* Color() const { return T.Color; }
  float* Depth() const { return T.Depth; }
  std::uint32_t* Visibility() const { return nullptr; }
  std::uint32_t* Counter() const { return T.Counter; }
  int Width() const { return T.Width; }
  int Height() const { return T.Height; }
  int X0() const { return B.X0[J]; }
  int X1() const { return B.X1[J]; }
  int Y0() const { return B.Y0[J]; }
  int Y1() const { return B.Y1[J]; }
  int MinY() const { return B.MinY[J]; }
  bool PhongFrame() const { return false; }
  bool Linear() const { return (B.Linear >> J) & 1u; }
  std::int32_t E(int k) const { return B.E[k][J]; }
  std::int32_t Sx(int k) const { return B.Sx[k][J]; }
  std::int32_t Sy(int k) const { return B.Sy[k][J]; }
  std::int32_t Bias(int k) const { return B.Bias[k][J]; }
  float ZOrigin() const { return B.ZOrigin[J]; }
  float ZLow() const { return B.ZLow[J]; }
  float DzDx() const { return B.DzDx[J]; }
  float DzDy() const { return B.DzDy[J]; }
  float InvA() const { return B.InvA[J]; }
  float IW(int k) const { return B.IW[k][J]; }
  float C0(int c) const { return B.C0[c][J]; }
  float D1(int c) const { return B.D1[c][J]; }
  float D2(int c) const { return B.D2[c][J]; }
  std::uint32_t Rgba0() const { return B.Rgba0[J]; }
  TieList* Ties() const { return T.Ties; }
};

// Lane j of b when its box is at most 4 x 4 pixels: RasterSmall512Impl's
// one 4 x 4 block (LW 4) without its loops, the same arithmetic (the
// integer edge offsets lx Sx + ly Sy built with masked adds instead of
// multiplies: the same int32 values).
template <int Mode, bool Less>
SL_AVX512 inline __attribute__((always_inline)) bool RasterBlock4(const Batch16& b, const BatchTarget& target, int j)
{
  float* const __restrict depth = target.Depth;
  const int W = target.Width, X0 = b.X0[j], Y0 = b.Y0[j];
  const int w = b.X1[j] - X0 + 1, h = b.Y1[j] - Y0 + 1;
  const __m512i iota = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const __m512i lx = _mm512_and_si512(iota, _mm512_set1_epi32(3));
  const __m512i ly = _mm512_srli_epi32(iota, 2);
  auto edge = [&](int k) SL_AVX512 {
    const std::int32_t sx = b.Sx[k][j], sy = b.Sy[k][j];
    __m512i v = _mm512_set1_epi32(b.E[k][j]);
    v = _mm512_mask_add_epi32(v, 0xaaaa, v, _mm512_set1_epi32(sx));
    v = _mm512_mask_add_epi32(v, 0xcccc, v, _mm512_set1_epi32(static_cast<std::int32_t>(2u * static_cast<std::uint32_t>(sx))));
    v = _mm512_mask_add_epi32(v, 0xf0f0, v, _mm512_set1_epi32(sy));
    v = _mm512_mask_add_epi32(v, 0xff00, v, _mm512_set1_epi32(static_cast<std::int32_t>(2u * static_cast<std::uint32_t>(sy))));
    return v;
  };
  const __m512i l0 = edge(0), l1 = edge(1), l2 = edge(2);
  const __mmask16 valid = static_cast<__mmask16>((0x1111u * ((1u << w) - 1u)) & ((1u << (4 * h)) - 1u));
  const __mmask16 cov =
    _mm512_mask_cmpge_epi32_mask(valid, _mm512_or_si512(_mm512_or_si512(l0, l1), l2), _mm512_setzero_si512());
  if (!cov)
  {
    return false;
  }
  // (LoadBlock / StoreBlock: all 4 rows, as masked rows past the box's
  // last one change nothing, unless they pass the buffer's end)
  const int rows4 = Y0 + 4 <= target.Height ? 4 : h;
  const std::size_t i = static_cast<std::size_t>(Y0) * W + X0;
  const __m512 zero = _mm512_setzero_ps(), one = _mm512_set1_ps(1.0f);
  const __m512i yl = _mm512_add_epi32(_mm512_set1_epi32(Y0 - b.MinY[j]), ly);
  const __m512 zrow = _mm512_add_ps(_mm512_set1_ps(b.ZOrigin[j]), _mm512_mul_ps(_mm512_set1_ps(b.DzDy[j]), _mm512_cvtepi32_ps(yl)));
  __m512 z = _mm512_add_ps(zrow, _mm512_mul_ps(_mm512_set1_ps(b.DzDx[j]), _mm512_cvtepi32_ps(lx)));
  z = _mm512_min_ps(_mm512_max_ps(z, _mm512_set1_ps(b.ZLow[j])), one);
  const __m512 d = LoadBlock<4>(depth + i, W, cov, rows4);
  const __mmask16 pass = _mm512_mask_cmp_ps_mask(cov, z, d, Less ? _CMP_LT_OQ : _CMP_LE_OQ);
  if (!pass)
  {
    return false;
  }
  StoreBlock<4>(depth + i, W, pass, z, rows4);
  if (!Less)
  {
    for (unsigned m = _mm512_mask_cmp_ps_mask(pass, z, d, _CMP_EQ_OQ); m; m &= m - 1)
    {
      const int q = __builtin_ctz(m);
      target.Ties->Add(i + static_cast<std::size_t>(q / 4) * W + (q % 4));
    }
  }
  float* cp = reinterpret_cast<float*>(target.Color + 4 * i);
  if (Mode == 0)
  {
    StoreBlock<4>(cp, W, pass, _mm512_castsi512_ps(_mm512_set1_epi32(static_cast<int>(b.Rgba0[j]))), rows4);
    return true;
  }
  const __m512 invA = _mm512_set1_ps(b.InvA[j]);
  const __m512 w1 = _mm512_mul_ps(_mm512_cvtepi32_ps(_mm512_sub_epi32(l1, _mm512_set1_epi32(b.Bias[1][j]))), invA);
  const __m512 w2 = _mm512_mul_ps(_mm512_cvtepi32_ps(_mm512_sub_epi32(l2, _mm512_set1_epi32(b.Bias[2][j]))), invA);
  __m512 b1 = w1, b2 = w2;
  if (!((b.Linear >> j) & 1u))
  {
    const __m512 w0 = _mm512_sub_ps(_mm512_sub_ps(one, w1), w2);
    const __m512 q0 = _mm512_mul_ps(w0, _mm512_set1_ps(b.IW[0][j])), q1 = _mm512_mul_ps(w1, _mm512_set1_ps(b.IW[1][j])),
                 q2 = _mm512_mul_ps(w2, _mm512_set1_ps(b.IW[2][j]));
    const __m512 sc = _mm512_div_ps(one, _mm512_add_ps(_mm512_add_ps(q0, q1), q2));
    b1 = _mm512_mul_ps(q1, sc);
    b2 = _mm512_mul_ps(q2, sc);
  }
  const __m512 v255 = _mm512_set1_ps(255.0f);
  __m512i packed = _mm512_setzero_si512();
  for (int c = 0; c < 4; ++c)
  {
    const __m512 v = _mm512_add_ps(_mm512_set1_ps(b.C0[c][j]),
      _mm512_add_ps(_mm512_mul_ps(b1, _mm512_set1_ps(b.D1[c][j])), _mm512_mul_ps(b2, _mm512_set1_ps(b.D2[c][j]))));
    const __m512i q = _mm512_cvttps_epi32(_mm512_min_ps(_mm512_max_ps(v, zero), v255));
    packed = _mm512_or_si512(packed, _mm512_slli_epi32(q, 8 * c));
  }
  StoreBlock<4>(cp, W, pass, _mm512_castsi512_ps(packed), rows4);
  return true;
}

// Draws lane j of b; returns whether a fragment passed the depth test.
template <bool Count, bool Less>
SL_AVX512 inline bool DrawBatchPixels(const Batch16& b, const BatchTarget& target, int j)
{
  const BatchView v{ b, target, j };
  const int w = b.X1[j] - b.X0[j] + 1;
  // boxes of at most 4 x 4 pixels, one-pixel ones included, without a coverage counter
  if (!Count && w <= 4 && b.Y1[j] - b.Y0[j] < 4)
  {
    return ((b.Flat >> j) & 1u) ? RasterBlock4<0, Less>(b, target, j) : RasterBlock4<1, Less>(b, target, j);
  }
  if (w == 1 && b.Y0[j] == b.Y1[j])
  {
    // one pixel centre in the box: RasterTriangle's scalar fragment
    if ((b.E[0][j] | b.E[1][j] | b.E[2][j]) < 0)
    {
      return false;
    }
    const int x = b.X0[j], y = b.Y0[j];
    const std::size_t i = static_cast<std::size_t>(y) * target.Width + x;
    if (Count)
    {
      ++target.Counter[i];
    }
    const float z = std::min(1.0f,
      std::max(b.ZLow[j], b.ZOrigin[j] + b.DzDy[j] * static_cast<float>(y - b.MinY[j]) + b.DzDx[j] * 0.0f));
    if (Less ? !(z < target.Depth[i]) : !(z <= target.Depth[i]))
    {
      return false;
    }
    if (!Less && z == target.Depth[i])
    {
      target.Ties->Add(i);
    }
    target.Depth[i] = z;
    if ((b.Flat >> j) & 1u)
    {
      std::memcpy(target.Color + 4 * i, &b.Rgba0[j], 4);
      return true;
    }
    const float invA = b.InvA[j];
    const float w1 = static_cast<float>(b.E[1][j] - b.Bias[1][j]) * invA;
    const float w2 = static_cast<float>(b.E[2][j] - b.Bias[2][j]) * invA;
    float b1 = w1, b2 = w2;
    if (!((b.Linear >> j) & 1u))
    {
      const float w0 = 1.0f - w1 - w2;
      const float q0 = w0 * b.IW[0][j], q1 = w1 * b.IW[1][j], q2 = w2 * b.IW[2][j];
      const float sc = 1.0f / (q0 + q1 + q2);
      b1 = q1 * sc;
      b2 = q2 * sc;
    }
    const __m128 c0 = _mm_setr_ps(b.C0[0][j], b.C0[1][j], b.C0[2][j], b.C0[3][j]);
    const __m128 d1 = _mm_setr_ps(b.D1[0][j], b.D1[1][j], b.D1[2][j], b.D1[3][j]);
    const __m128 d2 = _mm_setr_ps(b.D2[0][j], b.D2[1][j], b.D2[2][j], b.D2[3][j]);
    const __m128 c = _mm_add_ps(c0, _mm_add_ps(_mm_mul_ps(_mm_set1_ps(b1), d1), _mm_mul_ps(_mm_set1_ps(b2), d2)));
    const __m128i q = _mm_cvttps_epi32(_mm_min_ps(_mm_max_ps(c, _mm_setzero_ps()), _mm_set1_ps(255.0f)));
    const __m128i p16 = _mm_packs_epi32(q, q);
    const int packed = _mm_cvtsi128_si32(_mm_packus_epi16(p16, p16));
    std::memcpy(target.Color + 4 * i, &packed, 4);
    return true;
  }
  if ((b.Flat >> j) & 1u)
  {
    if (w <= 4)
      return RasterSmall512Impl<0, Count, Less, 4>(v);
    else if (w <= 8)
      return RasterSmall512Impl<0, Count, Less, 8>(v);
    else
      return RasterSmall512Impl<0, Count, Less, 16>(v);
  }
  else
  {
    if (w <= 4)
      return RasterSmall512Impl<1, Count, Less, 4>(v);
    else if (w <= 8)
      return RasterSmall512Impl<1, Count, Less, 8>(v);
    else
      return RasterSmall512Impl<1, Count, Less, 16>(v);
  }
}

template <bool Count, bool Less>
SL_AVX512 void DrawBatch512(const Batch16& b, const BatchTarget& target, int j)
{
  const int tx0 = b.X0[j] >> 3, tx1 = b.X1[j] >> 3, ty0 = b.Y0[j] >> 3, ty1 = b.Y1[j] >> 3;
  const bool hiz = !Count && target.TileMax && tx1 < target.TilesX && ty1 < target.TilesY;
  if (DrawBatchPixels<Count, Less>(b, target, j) && hiz)
  {
    // recomputed once per batch (FlushTiles): neighbours share tiles
    for (int ty = ty0; ty <= ty1; ++ty)
    {
      for (int tx = tx0; tx <= tx1; ++tx)
      {
        // (no branch: the list's next slot is written always, kept if new)
        const std::uint32_t k = static_cast<std::uint32_t>(ty) * target.TilesX + tx;
        target.DirtyList[*target.DirtyCount] = k;
        *target.DirtyCount += target.Dirty[k] ^ 1u;
        target.Dirty[k] = 1;
      }
    }
  }
}

// The exact maximum depth of every tile drawn into since the last call.
SL_AVX512 void FlushTiles(const BatchTarget& target)
{
  for (std::size_t n = 0; n < *target.DirtyCount; ++n)
  {
    const std::uint32_t k = target.DirtyList[n];
    // (relaxed atomic: with triangle ranges another thread's HiZ test reads
    // these tiles too, see SetupBatch512)
    const float v = TileDepthMax(target.Depth, target.Width, static_cast<int>(k % target.TilesX),
      static_cast<int>(k / target.TilesX));
    target.TileMax[k].store(v, std::memory_order_relaxed);
    target.Dirty[k] = 0;
  }
  *target.DirtyCount = 0;
}


// Classifies 16 triangles (ClassifyCore) and sets up, into b, the live ones
// that need no clipping and lie within 64 pixels (b.Fast), for a Gouraud frame of a mesh with vertex colours
// lit (lit[]). Returns the live mask.
SL_AVX512_BMI2 std::uint32_t SetupBatch512(const std::uint32_t* tri, std::uint32_t np,
  const std::uint16_t* outcode, const std::int32_t* fixed, const float* windowZ, const float* invW,
  const std::uint32_t* lit, int width, int height, bool cullBack, bool cullFront, std::size_t& culled,
  std::size_t& rejected, std::size_t& empty, Batch16& b, int box[4], const float* tileMax, int tilesX,
  int tilesY, int bandY0, int bandY1, bool less, const std::atomic<float>* otherMax, bool otherLater,
  const std::uint32_t* triLit)
{
  Classified c;
  std::uint32_t live =
    ClassifyCore(tri, np, outcode, fixed, width, height, cullBack, cullFront, culled, rejected, empty, c, windowZ);
  const __m512i lim = _mm512_set1_epi32(64 * RasterSubpixelScale);
  __mmask16 fast = static_cast<__mmask16>(live) & c.NoClip;
  fast &= _mm512_cmple_epi32_mask(_mm512_sub_epi32(c.MaxX, c.MinX), lim);
  fast &= _mm512_cmple_epi32_mask(_mm512_sub_epi32(c.MaxY, c.MinY), lim);
  b.Fast = fast;
  b.Draw = 0;
  b.Hidden = 0;
  b.Far = 0;
  if (!fast)
  {
    return live;
  }
  if (bandY0 > 0 || bandY1 < height - 1)
  {
    // bands: nothing of this batch in this thread's rows (neighbouring
    // triangles mostly are in the same band): no setup (nor box: a
    // thread of their rows adds it)
    const __mmask16 inBand = fast & _mm512_cmple_epi32_mask(c.Py0, _mm512_set1_epi32(bandY1)) &
      _mm512_cmpge_epi32_mask(c.Py1, _mm512_set1_epi32(bandY0));
    if (!inBand)
    {
      return live;
    }
  }
  if (box)
  {
    // the union of the drawn boxes (ImageBounds), as DrawTriangle keeps it
    const int x0 = _mm512_mask_reduce_min_epi32(fast, c.Px0), y0 = _mm512_mask_reduce_min_epi32(fast, c.Py0);
    const int x1 = _mm512_mask_reduce_max_epi32(fast, c.Px1), y1 = _mm512_mask_reduce_max_epi32(fast, c.Py1);
    const bool none = box[2] < box[0];
    box[0] = none || x0 < box[0] ? x0 : box[0];
    box[1] = none || y0 < box[1] ? y0 : box[1];
    box[2] = none || x1 > box[2] ? x1 : box[2];
    box[3] = none || y1 > box[3] ? y1 : box[3];
  }
  // counter-clockwise: a back-facing triangle swaps vertices 1 and 2
  const __mmask16 back = c.Neg;
  const __m512i ox1 = _mm512_mask_blend_epi32(back, c.Ix[1], c.Ix[2]);
  const __m512i ox2 = _mm512_mask_blend_epi32(back, c.Ix[2], c.Ix[1]);
  const __m512i ox[3] = { c.Ix[0], ox1, ox2 };
  const __m512i X[3] = { c.Fx[0], _mm512_mask_blend_epi32(back, c.Fx[1], c.Fx[2]),
    _mm512_mask_blend_epi32(back, c.Fx[2], c.Fx[1]) };
  const __m512i Y[3] = { c.Fy[0], _mm512_mask_blend_epi32(back, c.Fy[1], c.Fy[2]),
    _mm512_mask_blend_epi32(back, c.Fy[2], c.Fy[1]) };
  // (lanes not fast: unused)
  const __m512 z[3] = { c.Z[0], _mm512_mask_blend_ps(back, c.Z[1], c.Z[2]),
    _mm512_mask_blend_ps(back, c.Z[2], c.Z[1]) };
  // this thread's rows of the box (one thread: all)
  const __m512i by0 = _mm512_max_epi32(c.Py0, _mm512_set1_epi32(bandY0));
  const __m512i by1 = _mm512_min_epi32(c.Py1, _mm512_set1_epi32(bandY1));
  __mmask16 draw = fast & _mm512_cmple_epi32_mask(by0, by1);
  _mm512_store_si512(b.X0, c.Px0);
  _mm512_store_si512(b.X1, c.Px1);
  _mm512_store_si512(b.Y0, by0);
  _mm512_store_si512(b.Y1, by1);
  _mm512_store_si512(b.MinY, c.Py0);
  // depth plane (SetupDepthPlane) in double, 8 lanes at a time (the float
  // results kept in registers too: a 16-lane load of two 8-lane stores
  // would wait for them to reach the cache)
  __m256 zoF[2], dzdxF[2], dzdyF[2];
  for (int h = 0; h < 2; ++h)
  {
    auto lo = [h](__m512i v) SL_AVX512_BMI2 {
      return _mm512_cvtepi32_pd(h == 0 ? _mm512_castsi512_si256(v) : _mm512_extracti64x4_epi64(v, 1));
    };
    auto lof = [h](__m512 v) SL_AVX512_BMI2 {
      return _mm512_cvtps_pd(h == 0 ? _mm512_castps512_ps256(v) : _mm512_extractf32x8_ps(v, 1));
    };
    const __m512d X0 = lo(X[0]), Y0 = lo(Y[0]);
    const __m512d x1 = _mm512_sub_pd(lo(X[1]), X0), y1 = _mm512_sub_pd(lo(Y[1]), Y0);
    const __m512d x2 = _mm512_sub_pd(lo(X[2]), X0), y2 = _mm512_sub_pd(lo(Y[2]), Y0);
    const __m512d a = _mm512_sub_pd(_mm512_mul_pd(x1, y2), _mm512_mul_pd(x2, y1));
    // (lanes not set up have a = 0: their results are not used)
    const __m512d ia = _mm512_div_pd(_mm512_set1_pd(1.0), a);
    const __m512d z0 = lof(z[0]);
    const __m512d z1 = _mm512_sub_pd(lof(z[1]), z0), z2 = _mm512_sub_pd(lof(z[2]), z0);
    const __m512d dzdx = _mm512_mul_pd(_mm512_sub_pd(_mm512_mul_pd(z1, y2), _mm512_mul_pd(z2, y1)), ia);
    const __m512d dzdy = _mm512_mul_pd(_mm512_sub_pd(_mm512_mul_pd(z2, x1), _mm512_mul_pd(z1, x2)), ia);
    const __m512d scale = _mm512_set1_pd(RasterSubpixelScale), half = _mm512_set1_pd(RasterSubpixelScale / 2);
    const __m512d cxd = _mm512_sub_pd(_mm512_add_pd(_mm512_mul_pd(lo(c.Px0), scale), half), X0);
    const __m512d cyd = _mm512_sub_pd(_mm512_add_pd(_mm512_mul_pd(lo(c.Py0), scale), half), Y0);
    const __m512d zo = _mm512_add_pd(_mm512_add_pd(z0, _mm512_mul_pd(dzdx, cxd)), _mm512_mul_pd(dzdy, cyd));
    zoF[h] = _mm512_cvtpd_ps(zo);
    dzdxF[h] = _mm512_cvtpd_ps(_mm512_mul_pd(dzdx, scale));
    dzdyF[h] = _mm512_cvtpd_ps(_mm512_mul_pd(dzdy, scale));
    _mm256_store_ps(b.ZOrigin + 8 * h, zoF[h]);
    _mm256_store_ps(b.DzDx + 8 * h, dzdxF[h]);
    _mm256_store_ps(b.DzDy + 8 * h, dzdyF[h]);
    _mm256_store_ps(b.InvA + 8 * h, _mm512_cvtpd_ps(ia));
  }
  const __m512 zOrigin16 = _mm512_insertf32x8(_mm512_castps256_ps512(zoF[0]), zoF[1], 1);
  const __m512 dzdx16 = _mm512_insertf32x8(_mm512_castps256_ps512(dzdxF[0]), dzdxF[1], 1);
  const __m512 dzdy16 = _mm512_insertf32x8(_mm512_castps256_ps512(dzdyF[0]), dzdyF[1], 1);
  {
    // ZNear, a lower bound of every fragment's depth: the plane at a covered
    // pixel centre is a convex combination of the vertex depths; the float
    // evaluation z = (ZOrigin + DzDy dy) + DzDx dx (|dx|, |dy| <= 64) and
    // the roundings of the plane to float are off by at most 4 ulp of
    // M = |ZOrigin| + 64 (|DzDx| + |DzDy|), i.e. 2^-22 M, and the double
    // plane by ~2^-21 (slivers); (M + 4) 2^-20 covers both 4 times. Clamped
    // like the fragments' depths; NaN gives 0 (never hidden).
    const __m512 zmin = _mm512_min_ps(z[0], _mm512_min_ps(z[1], z[2]));
    // (SetupDepthPlane's ZLow: the same float operations)
    _mm512_store_ps(b.ZLow,
      _mm512_max_ps(_mm512_sub_ps(zmin, _mm512_set1_ps(RasterDepthFloorMargin)), _mm512_setzero_ps()));
    const __m512 absMask = _mm512_castsi512_ps(_mm512_set1_epi32(0x7fffffff));
    const __m512 m = _mm512_add_ps(_mm512_and_ps(zOrigin16, absMask),
      _mm512_mul_ps(_mm512_set1_ps(64.0f),
        _mm512_add_ps(_mm512_and_ps(dzdx16, absMask), _mm512_and_ps(dzdy16, absMask))));
    const __m512 zn = _mm512_sub_ps(zmin, _mm512_mul_ps(_mm512_add_ps(m, _mm512_set1_ps(4.0f)), _mm512_set1_ps(0x1p-20f)));
    const __m512 znc = _mm512_min_ps(_mm512_max_ps(zn, _mm512_setzero_ps()), _mm512_set1_ps(1.0f));
    _mm512_store_ps(b.ZNear, znc);
    // ImageBounds::InsideCanonical: the same margin above the largest vertex
    // depth bounds every fragment's depth from above; a lane where it is not
    // below 1 may store a fragment at depth 1 (clamped) over the clear value
    const __m512 zmax = _mm512_max_ps(z[0], _mm512_max_ps(z[1], z[2]));
    const __m512 zf = _mm512_add_ps(zmax, _mm512_mul_ps(_mm512_add_ps(m, _mm512_set1_ps(4.0f)), _mm512_set1_ps(0x1p-20f)));
    b.Far = _mm512_mask_cmp_ps_mask(draw, zf, _mm512_set1_ps(1.0f), _CMP_NLT_UQ);
    if (tileMax)
    {
      // HiZ, for boxes within 2 x 2 whole tiles: behind the farthest depth
      // of each tile (as it was before this batch: stale maxima are only
      // higher), no fragment can pass the depth test (GL_LEQUAL): dropped
      // here, without a branch per triangle. With GL_LESS (reverse order)
      // also when the bound equals the tile's farthest depth.
      const __m512i tx0 = _mm512_srai_epi32(c.Px0, 3), tx1 = _mm512_srai_epi32(c.Px1, 3);
      const __m512i ty0 = _mm512_srai_epi32(by0, 3), ty1 = _mm512_srai_epi32(by1, 3);
      const __m512i one = _mm512_set1_epi32(1);
      __mmask16 test = draw & _mm512_cmplt_epi32_mask(tx1, _mm512_set1_epi32(tilesX)) &
        _mm512_cmplt_epi32_mask(ty1, _mm512_set1_epi32(tilesY)) &
        _mm512_cmple_epi32_mask(_mm512_sub_epi32(tx1, tx0), one) &
        _mm512_cmple_epi32_mask(_mm512_sub_epi32(ty1, ty0), one);
      if (test)
      {
        const __m512i tw = _mm512_set1_epi32(tilesX);
        const __m512i r0 = _mm512_mullo_epi32(ty0, tw), r1 = _mm512_mullo_epi32(ty1, tw);
        const __m512 big = _mm512_set1_ps(2.0f);
        __m512 tm = _mm512_mask_i32gather_ps(big, test, _mm512_add_epi32(r0, tx0), tileMax, 4);
        tm = _mm512_max_ps(tm, _mm512_mask_i32gather_ps(big, test, _mm512_add_epi32(r0, tx1), tileMax, 4));
        tm = _mm512_max_ps(tm, _mm512_mask_i32gather_ps(big, test, _mm512_add_epi32(r1, tx0), tileMax, 4));
        tm = _mm512_max_ps(tm, _mm512_mask_i32gather_ps(big, test, _mm512_add_epi32(r1, tx1), tileMax, 4));
        __mmask16 hidden = less ? _mm512_mask_cmp_ps_mask(test, znc, tm, _CMP_GE_OQ)
                                : _mm512_mask_cmp_ps_mask(test, znc, tm, _CMP_GT_OQ);
        if (otherMax)
        {
          // Triangle ranges: the tiles of the neighbouring thread's buffer
          // too (it draws concurrently; its maxima only decrease, a stale
          // one is higher). The per-pixel merge keeps the later thread's
          // fragment at equal depth, so a triangle whose every fragment is
          // >= (the other thread is later) or > (it is earlier) the other
          // buffer's final depth cannot change the merged pixel.
          // Read with relaxed atomic loads, one lane at a time (the other
          // thread stores them concurrently: a gather would be a data race),
          // only for the lanes this thread's own tiles left visible.
          const __mmask16 rest = test & ~hidden;
          if (rest)
          {
            alignas(64) std::int32_t k00[16], k01[16], k10[16], k11[16];
            alignas(64) float to[16];
            _mm512_store_si512(k00, _mm512_add_epi32(r0, tx0));
            _mm512_store_si512(k01, _mm512_add_epi32(r0, tx1));
            _mm512_store_si512(k10, _mm512_add_epi32(r1, tx0));
            _mm512_store_si512(k11, _mm512_add_epi32(r1, tx1));
            _mm512_store_ps(to, big);
            const auto mx = [](float a, float b) { return a > b ? a : b; }; // = _mm512_max_ps
            for (std::uint32_t m = rest; m; m &= m - 1)
            {
              const int i = __builtin_ctz(m);
              float v = otherMax[k00[i]].load(std::memory_order_relaxed);
              v = mx(v, otherMax[k01[i]].load(std::memory_order_relaxed));
              v = mx(v, otherMax[k10[i]].load(std::memory_order_relaxed));
              to[i] = mx(v, otherMax[k11[i]].load(std::memory_order_relaxed));
            }
            const __m512 tov = _mm512_load_ps(to);
            hidden |= otherLater ? _mm512_mask_cmp_ps_mask(rest, znc, tov, _CMP_GE_OQ)
                                 : _mm512_mask_cmp_ps_mask(rest, znc, tov, _CMP_GT_OQ);
          }
        }
        b.Hidden = hidden;
        draw &= ~hidden;
      }
    }
  }
  b.Draw = draw;
  if (!draw)
  {
    // all hidden or in other bands: no edges, colours
    return live;
  }
  __m512 iw[3];
  __m512i rgba[3];
  for (int k = 0; k < 3; ++k)
  {
    iw[k] = _mm512_mask_i32gather_ps(_mm512_set1_ps(1.0f), fast, ox[k], invW, 4);
    // (flat meshes: one colour per triangle, lit beforehand)
    rgba[k] = triLit ? _mm512_maskz_loadu_epi32(fast, triLit)
                     : _mm512_mask_i32gather_epi32(_mm512_setzero_si512(), fast, ox[k], lit, 4);
    _mm512_store_ps(b.IW[k], iw[k]);
  }
  // edges (RasterTriangle's small path, int32)
  const __m512i cx = _mm512_add_epi32(_mm512_slli_epi32(c.Px0, RasterSubpixelBits),
    _mm512_set1_epi32(RasterSubpixelScale / 2));
  const __m512i cy = _mm512_add_epi32(_mm512_slli_epi32(c.Py0, RasterSubpixelBits),
    _mm512_set1_epi32(RasterSubpixelScale / 2));
  const __m512i izero = _mm512_setzero_si512();
  for (int k = 0; k < 3; ++k)
  {
    const int ka = k == 2 ? 0 : k + 1;
    const int kb = k == 0 ? 2 : k - 1;
    const __m512i dx = _mm512_sub_epi32(X[kb], X[ka]);
    const __m512i dy = _mm512_sub_epi32(Y[kb], Y[ka]);
    const __mmask16 notTopLeft = _mm512_cmpgt_epi32_mask(dy, izero) |
      (_mm512_cmpeq_epi32_mask(dy, izero) & _mm512_cmpgt_epi32_mask(dx, izero));
    const __m512i bias = _mm512_mask_blend_epi32(notTopLeft, izero, _mm512_set1_epi32(-1));
    const __m512i e = _mm512_add_epi32(_mm512_sub_epi32(_mm512_mullo_epi32(dx, _mm512_sub_epi32(cy, Y[ka])),
                                         _mm512_mullo_epi32(dy, _mm512_sub_epi32(cx, X[ka]))),
      bias);
    _mm512_store_si512(b.Bias[k], bias);
    // (at the first row drawn: E + (Y0 - MinY) Sy, exact in int32 as every row's)
    _mm512_store_si512(b.E[k], _mm512_add_epi32(e, _mm512_mullo_epi32(_mm512_sub_epi32(by0, c.Py0),
                                                   _mm512_slli_epi32(dx, RasterSubpixelBits))));
    _mm512_store_si512(b.Sx[k], _mm512_sub_epi32(izero, _mm512_slli_epi32(dy, RasterSubpixelBits)));
    _mm512_store_si512(b.Sy[k], _mm512_slli_epi32(dx, RasterSubpixelBits));
  }
  // colours: base + 0.5 and differences, per channel
  const __m512i m8 = _mm512_set1_epi32(0xff);
  for (int ch = 0; ch < 4; ++ch)
  {
    const __m512 u0 = _mm512_cvtepi32_ps(_mm512_and_si512(_mm512_srli_epi32(rgba[0], 8 * ch), m8));
    const __m512 u1 = _mm512_cvtepi32_ps(_mm512_and_si512(_mm512_srli_epi32(rgba[1], 8 * ch), m8));
    const __m512 u2 = _mm512_cvtepi32_ps(_mm512_and_si512(_mm512_srli_epi32(rgba[2], 8 * ch), m8));
    _mm512_store_ps(b.C0[ch], _mm512_add_ps(u0, _mm512_set1_ps(0.5f)));
    _mm512_store_ps(b.D1[ch], _mm512_sub_ps(u1, u0));
    _mm512_store_ps(b.D2[ch], _mm512_sub_ps(u2, u0));
  }
  _mm512_store_si512(b.Rgba0, rgba[0]);
  b.Flat = _mm512_cmpeq_epi32_mask(rgba[0], rgba[1]) & _mm512_cmpeq_epi32_mask(rgba[1], rgba[2]);
  const __m512 wmin = _mm512_min_ps(iw[0], _mm512_min_ps(iw[1], iw[2]));
  const __m512 wmax = _mm512_max_ps(iw[0], _mm512_max_ps(iw[1], iw[2]));
  b.Linear = _mm512_cmp_ps_mask(wmax, _mm512_mul_ps(wmin, _mm512_set1_ps(1.005f)), _CMP_LE_OQ);
  return live;
}
#endif
} // namespace

namespace
{
// Whether a fragment of tri (set up, with its vertices' window depths z) may
// reach depth 1: an upper bound of its fragments' depths, with the rounding
// of the depth plane and of its float evaluation, is not below 1 (or NaN).
// The float evaluation (ZOrigin + DzDy dy) + DzDx dx over the box and the
// plane's roundings to float are within a few ulp of M = |ZOrigin| + (box
// width) |DzDx| + (box height) |DzDy| (SetupBatch512's ZNear margin, for
// any box); the double plane within 2^-50 S D (S the relative size of its
// products over the area, D the largest offset in fixed-point units), taken
// 4 times.
bool FragmentsMayReachFar(const SetupTriangle& t, const float z[3])
{
  const double zmax = std::max(static_cast<double>(z[0]), std::max<double>(z[1], z[2]));
  const double x1 = static_cast<double>(t.X[1]) - t.X[0], y1 = static_cast<double>(t.Y[1]) - t.Y[0];
  const double x2 = static_cast<double>(t.X[2]) - t.X[0], y2 = static_cast<double>(t.Y[2]) - t.Y[0];
  const double z1 = std::fabs(static_cast<double>(z[1]) - z[0]), z2 = std::fabs(static_cast<double>(z[2]) - z[0]);
  const double a = std::fabs(x1 * y2 - x2 * y1);
  const double w = t.MaxX - t.MinX, h = t.MaxY - t.MinY;
  const double m = std::fabs(static_cast<double>(t.ZOrigin)) + w * std::fabs(static_cast<double>(t.DzDx)) +
    h * std::fabs(static_cast<double>(t.DzDy));
  const double s = (z1 * (std::fabs(y2) + std::fabs(x2)) + z2 * (std::fabs(y1) + std::fabs(x1))) / a;
  const double d = std::fabs(static_cast<double>(t.MinX) * RasterSubpixelScale - t.X[0]) +
    std::fabs(static_cast<double>(t.MinY) * RasterSubpixelScale - t.Y[0]) + RasterSubpixelScale * (w + h + 2);
  const double bound = zmax + (m + 4) * 0x1p-20 + s * d * 0x1p-48;
  return !(bound < 1.0);
}

// Every pixel of image inside b with depth >= 1 is (RGBA 0, 1.0).
bool InactiveCanonical(const ImageRGBAZ& image, const ImageBounds& b)
{
  const int x0 = std::max(0, b.X0), x1 = std::min(image.Width, b.X1);
  const int y0 = std::max(0, b.Y0), y1 = std::min(image.Height, b.Y1);
  for (int y = y0; y < y1; ++y)
  {
    const std::size_t row = static_cast<std::size_t>(y) * image.Width;
    for (int x = x0; x < x1; ++x)
    {
      const std::size_t i = row + x;
      std::int32_t zb;
      std::uint32_t c;
      std::memcpy(&zb, &image.Depth[i], 4);
      std::memcpy(&c, &image.Color[4 * i], 4);
      if (zb >= 0x3f800000 && (zb != 0x3f800000 || c != 0))
      {
        return false;
      }
    }
  }
  return true;
}
} // namespace

struct Rasterizer::Internals
{
  WorkerTeam Team; // every parallel stage's threads (Run)
  RasterVertices V;
  std::vector<RasterMeshFrame> Frames;
  std::vector<RasterShadeMaterial> Materials;
  std::vector<char> UseFlat; // per mesh: lit per triangle
  // With AVX-512, not Phong: the flat meshes' triangles lit beforehand (by
  // global triangle index; FlatInputs + ShadeVertices), for the batched setup
  LargeVector<std::uint32_t> FlatLit;
  bool HaveFlatLit = false;
  RasterLighting Lighting;
  RasterLighting Unlit; // Complexity 0, for meshes with Lighting off
  const RasterLighting& LightingOf(std::size_t mesh) const
  {
    return this->Scene->Meshes[mesh].Lighting ? this->Lighting : this->Unlit;
  }

  struct alignas(128) ThreadData // one per thread, counters bumped per triangle: no false sharing
  {
    std::vector<PhongRecord> Phong;
    std::size_t Count = 0;
    std::size_t Rejected = 0, Clipped = 0, Culled = 0, Empty = 0;
    std::size_t Hidden = 0; // skipped whole by the HiZ test (counted in Count too)
    // whole chunks skipped by the chunk depth test, and their triangles
    // (counted in nothing else)
    std::size_t ChunksSkipped = 0, ChunkTrianglesSkipped = 0;
    // union of the pixel boxes this thread drew (ImageRGBAZ::Bounds)
    int BoxX0 = 0, BoxY0 = 0, BoxX1 = -1, BoxY1 = -1;
    // a triangle drawn here may have stored a fragment at depth 1 (an upper
    // bound of its fragment depths is not below 1): then Render checks the
    // image before it sets ImageBounds::InsideCanonical
    bool MaybeFar = false;
    // where a fragment passed GL_LEQUAL at exactly the stored depth (a tie:
    // who wins depends on the drawing order); only Sorted frames look at it
    TieList Ties;
  };
  std::vector<ThreadData> Threads;
  LargeVector<std::uint32_t> Visibility; // Phong: (thread+1) << 26 | local, 0 = none
  LargeVector<float> Bary;               // Phong: 2 per pixel

  // frame state
  const RasterScene* Scene = nullptr;
  RasterShading Shading = RasterShading::Gouraud;
  int Width = 0, Height = 0, BandHeight = 32, NumBands = 0;
  // Setup + raster are fused: every thread sets up every triangle and draws
  // the rows of the bands it owns (band b belongs to thread b % RasterThreads;
  // one thread owns the whole image as one band), so no setup record is
  // stored (binning by value cost a write and a read of ~80 bytes per
  // triangle, and the stores stalled on forwarding).
  int RasterThreads = 1, RasterBandHeight = 32;
  // Bands: per mesh with RasterMesh::ChunkBounds, per chunk the one thread
  // whose band holds every row the chunk can draw (ChunkRows), -1 if several
  // or not known. Only that thread walks the chunk (and counts it); the
  // others skip it: it draws nothing in their rows. Empty: every thread
  // walks every triangle.
  std::vector<std::vector<int>> ChunkOwner;
  // The per-chunk passes over RasterMesh::ChunkBounds (ChunkOwner, the depth
  // spread's sums, the sort keys) run as tasks of the transform's threads,
  // RasterChunkBlock chunks each; each block's sums are its own (no shared
  // counter), added in block order (the same sums for every thread count).
  struct ChunkBlock
  {
    std::size_t Mesh = 0, Begin = 0, End = 0;
    std::size_t Owned = 0;         // triangles in chunks one band holds
    double E = 0, S1 = 0, S2 = 0, N = 0; // ChunkDepthSpread's sums
  };
  std::vector<ChunkBlock> ChunkBlocks;
  // per mesh (ChunkDepthSpread's meshes): SortChunks' keys, unsorted
  std::vector<std::vector<std::uint64_t>> ChunkKeys;
  bool ChunkKeysReady = false; // ChunkKeys computed for this frame
  std::vector<std::int32_t> FixRows, FixCols; // FixTies' chunk rows and columns (ChunkRowsMany)
  void ChunkBlockPass(ChunkBlock& blk, bool owners, bool sort, int bandHeight);
  bool NoDraw = false; // MeasureSetup's extra pass: set up, draw nothing
  bool ChunkTest = false; // RasterOptions::ChunkDepthTest (and AVX-512)
  bool FixingTies = false; // FixTies' pass: thread 0 alone, its tiles the bands' (no neighbour test)
  // Draw the triangles last to first with GL_LESS (RasterOptions::DrawOrder):
  // every target's depth is then cleared to 2 (a fragment at depth 1 must
  // pass), set back to 1 after drawing (FinishReverse).
  bool Reverse = false;
  // Sorted (RasterOptions::Order::Sorted): each mesh's chunks drawn in
  // ChunkOrder[mesh] (front to back), triangles within a chunk first to
  // last, GL_LEQUAL; empty ChunkOrder: the mesh in submission order.
  bool Sorted = false;
  std::vector<std::vector<std::uint32_t>> ChunkOrder;
  std::vector<std::uint64_t> SortScratch; // SortChunks' radix sort
  // Reverse clears depth to 2: GL_LESS must let a fragment at exactly 1
  // pass. (Sorted clears to 1 like Forward: a fragment at exactly 1 then
  // ties the clear and is listed as a tie, which FixTies or the fallback
  // resolves as for any tie; it saves the pass that sets 2 back to 1.)
  bool ClearsTo2() const { return this->Reverse; }
  // Where thread t draws. Thread 0 draws into the output image; with more
  // threads, thread t takes the t-th contiguous range of triangles (in
  // submission order) and draws it into its own buffers (Extras), cleared to
  // depth 2 (no fragment: every fragment's depth is in [0, 1]); MergeRows
  // then keeps, per pixel, the later thread's fragment when its depth is <=
  // (GL_LEQUAL), which is exactly what one thread drawing all triangles in
  // order leaves (the last fragment of the smallest depth).
  struct Target
  {
    std::uint8_t* Color = nullptr;
    float* Depth = nullptr;
    std::uint32_t* Visibility = nullptr;
    float* Bary = nullptr;
    std::uint32_t* Counter = nullptr;
  };
  struct ExtraBuffers
  {
    ImageRGBAZ Image;
    std::vector<std::uint32_t> Visibility, Counter;
    std::vector<float> Bary;
  };
  std::vector<Target> Targets;
  std::vector<ExtraBuffers> Extras;
  // per target (BatchTarget::TileMax)
  struct TileArray
  {
    std::unique_ptr<std::atomic<float>[]> V;
    std::size_t N = 0;
    bool empty() const { return this->N == 0; }
    std::atomic<float>* data() const { return this->V.get(); }
    void assign(std::size_t n, float value)
    {
      if (n != this->N)
      {
        this->V.reset(new std::atomic<float>[n]);
        this->N = n;
      }
      for (std::size_t k = 0; k < n; ++k)
      {
        this->V[k].store(value, std::memory_order_relaxed);
      }
    }
  };
  std::vector<TileArray> TileMax;
  std::vector<std::vector<std::uint8_t>> TileDirty;
  std::vector<std::vector<std::uint32_t>> TileDirtyList;
  void ClearTarget(int t, int y0, int y1);
  void FinishReverse(int y0, int y1);
  bool ChooseReverse(std::size_t ntri) const;
  bool ChooseSorted(const RasterOptions& options) const;
  double ChunkDepthSpread() const;
  double SortChunks(bool estimate);
  std::size_t FixTies(std::vector<std::uint32_t>& pixels);
  void MergeRows(int y0, int y1);
  std::uint32_t* Counter = nullptr;
  ImageRGBAZ* Image = nullptr;
  bool UseAvx2 = false;
  bool UseAvx512 = false;

  void SetupRange(int t, std::size_t gbegin, std::size_t gend);
  // the chunk depth test (RasterOptions::ChunkDepthTest)
  struct ChunkFootprint
  {
    std::int16_t X0, Y0, X1, Y1; // pixels, inside the image (none: X0 > X1)
    float ZNear;                 // at most every fragment's depth (-1: not known)
  };
  // per mesh with chunk bounds, per chunk (Sorted frames with the test)
  std::vector<std::vector<ChunkFootprint>> ChunkFeet;
  void ChunkFootprints(int t, int parts);
  bool ChunkHidden(int t, const ChunkFootprint& f) const;
  void EmitTriangle(int t, std::size_t mesh, const std::int32_t fx[3], const std::int32_t fy[3],
    const float z[3], const float iw[3], const std::uint32_t rgba[3], const float* const n[3],
    const float* const p[3], const float* u, bool mine);
  void DrawTriangle(int t, const SetupTriangle& tri);
  void ShadeBand(int band);
  template <int Mode, bool Count>
  void RasterTriangle(int t, const SetupTriangle& tri, int y0, int y1);
};

Rasterizer::Rasterizer()
  : Impl(new Internals)
{
}

Rasterizer::~Rasterizer() = default;

void Rasterizer::Internals::EmitTriangle(int t, std::size_t mesh, const std::int32_t fx[3],
  const std::int32_t fy[3], const float z[3], const float iw[3], const std::uint32_t rgba[3],
  const float* const n[3], const float* const p[3], const float* u, bool mine)
{
  ThreadData& td = this->Threads[t];
  const RasterMesh& m = this->Scene->Meshes[mesh];
  const RasterMeshFrame& fm = this->Frames[mesh];
  SetupTriangle tri;
  int order[3];
  bool back = false;
  const SetupResult r =
    SetupFixed(fx, fy, this->Width, this->Height, fm.CullBack, fm.CullFront, tri, order, back);
  if (r != SetupResult::Ok)
  {
    if (r == SetupResult::Empty)
    {
      td.Empty += mine;
    }
    else
    {
      td.Culled += mine;
    }
    return;
  }
  if (this->RasterThreads > 1)
  {
    // Does one of this thread's bands meet the triangle's rows? (The
    // statistics are counted either way, by the thread they belong to.)
    const int nt = this->RasterThreads;
    const int b0 = tri.MinY / this->RasterBandHeight, b1 = tri.MaxY / this->RasterBandHeight;
    const int first = b0 + ((t - b0 % nt) + nt) % nt;
    if (first > b1)
    {
      td.Count += mine;
      return;
    }
  }
  const float zo[3] = { z[order[0]], z[order[1]], z[order[2]] };
  for (int k = 0; k < 3; ++k)
  {
    tri.InvW[k] = iw[order[k]];
  }
  SetupDepthPlane(tri, zo);
  if (!td.MaybeFar && !this->NoDraw)
  {
    td.MaybeFar = FragmentsMayReachFar(tri, zo);
  }
  const bool flat = this->UseFlat[mesh] != 0;
  if (flat)
  {
    float fn[3], c[3];
    const std::uint32_t base = FlatInputs(p, rgba, fn, c);
    const std::uint32_t lit = ShadePoint(this->LightingOf(mesh), this->Materials[mesh], fn, c, base);
    tri.Rgba[0] = tri.Rgba[1] = tri.Rgba[2] = lit;
    tri.Extra = 0;
  }
  else
  {
    for (int k = 0; k < 3; ++k)
    {
      tri.Rgba[k] = rgba[order[k]];
    }
    tri.Extra = back ? BackFlag : 0u;
    if (this->Shading == RasterShading::Phong && td.Phong.size() < LocalMask)
    {
      PhongRecord rec;
      for (int k = 0; k < 3; ++k)
      {
        for (int j = 0; j < 3; ++j)
        {
          rec.N[k][j] = n[order[k]][j];
          rec.P[k][j] = p[order[k]][j];
        }
      }
      for (int k = 0; k < 3; ++k)
      {
        rec.U[k] = u ? u[order[k]] : 0.0f;
      }
      rec.Mesh = static_cast<std::uint32_t>(mesh) | (back ? BackFlag : 0u);
      tri.Extra |= PhongFlag | (static_cast<std::uint32_t>(td.Phong.size()) & LocalMask);
      td.Phong.push_back(rec);
    }
  }
  td.Count += mine;
  if (!this->NoDraw)
  {
    this->DrawTriangle(t, tri);
  }
}

void Rasterizer::Internals::ChunkFootprints(int t, int parts)
{
  // Part t of parts of every mesh's chunks: the window footprint
  // (ChunkWindowBox) clipped to the image, and the depth bound
  const RasterScene& scene = *this->Scene;
  for (std::size_t m = 0; m < scene.Meshes.size(); ++m)
  {
    const RasterMesh& mesh = scene.Meshes[m];
    std::vector<ChunkFootprint>& feet = this->ChunkFeet[m];
    const std::size_t nc = feet.size();
    int bx0[8], by0[8], bx1[8], by1[8];
    double bzn[8];
    unsigned known = 0;
    for (std::size_t c = nc * t / parts, c1 = nc * (t + 1) / parts, g = c; c < c1; ++c)
    {
      ChunkFootprint& f = feet[c];
      int x0, y0, x1, y1;
      double zn;
      bool ok;
      if (this->UseAvx512 && (c - g) % 8 == 0 && c + 8 <= c1)
      {
        // 8 at a time (the same bounds, 8 lanes)
        known = ChunkWindowBoxes8(
          this->Frames[m], mesh.ChunkBounds + 6 * c, this->Width, this->Height, bx0, by0, bx1, by1, bzn);
      }
      if (this->UseAvx512 && c + 8 - (c - g) % 8 <= c1)
      {
        const std::size_t l = (c - g) % 8;
        ok = (known >> l) & 1u;
        x0 = bx0[l];
        y0 = by0[l];
        x1 = bx1[l];
        y1 = by1[l];
        zn = bzn[l];
      }
      else
      {
        ok = ChunkWindowBox(this->Frames[m], mesh.ChunkBounds + 6 * c, this->Width, this->Height, x0, y0, x1, y1,
          zn, this->UseAvx512);
      }
      if (!ok)
      {
        f = ChunkFootprint{ 0, 0, static_cast<std::int16_t>(this->Width - 1),
          static_cast<std::int16_t>(this->Height - 1), -1.0f };
        continue;
      }
      f.X0 = static_cast<std::int16_t>(std::max(x0, 0));
      f.X1 = static_cast<std::int16_t>(std::min(x1, this->Width - 1));
      f.Y0 = static_cast<std::int16_t>(std::max(y0, 0));
      f.Y1 = static_cast<std::int16_t>(std::min(y1, this->Height - 1));
      // every fragment's depth is clamped to at least its triangle's ZLow:
      // max(0, nearest vertex depth - RasterDepthFloorMargin), rounded to
      // float (the vertices' window depths rounded to float too: half an ulp
      // of [0, 1] each; 2^-22 covers both and the float below), and to at
      // most 1
      const double z = std::min(1.0, zn - static_cast<double>(RasterDepthFloorMargin) - 0x1p-22);
      f.ZNear = static_cast<float>(z) > z ? static_cast<float>(z - 0x1p-22) : static_cast<float>(z);
    }
  }
}

bool Rasterizer::Internals::ChunkHidden(int t, const ChunkFootprint& f) const
{
  // The chunk depth test: every fragment the chunk's triangles can produce
  // in this thread's rows lies behind the farthest depth of every HiZ tile
  // its window footprint touches (exact maxima: the batches flush them),
  // so none passes the depth test (GL_LEQUAL; GL_LESS: also at equality).
  const int nrt = this->RasterThreads;
  const int y0 = nrt > 1 ? std::max<int>(f.Y0, t * this->RasterBandHeight) : f.Y0;
  const int y1 = nrt > 1 ? std::min<int>(f.Y1, (t + 1) * this->RasterBandHeight - 1) : f.Y1;
  if (f.X0 > f.X1 || y0 > y1)
  {
    return true; // nothing of it in this thread's rows of the image
  }
  const int tilesX = this->Width / 8, tilesY = this->Height / 8;
  const int tx0 = f.X0 >> 3, tx1 = f.X1 >> 3, ty0 = y0 >> 3, ty1 = y1 >> 3;
  if (tx1 >= tilesX || ty1 >= tilesY)
  {
    return false; // (partial tiles at the edges keep no maximum)
  }
#if SL_RASTER_AVX2
  const double m = TileRectMax(OwnTiles(this->TileMax[t].data()), tilesX, tx0, tx1, ty0, ty1);
  return this->Reverse ? f.ZNear >= m : f.ZNear > m;
#else
  return false;
#endif
}

void Rasterizer::Internals::SetupRange(int t, std::size_t gbegin, std::size_t gend)
{
  ThreadData& td = this->Threads[t];
  const RasterVertices& V = this->V;
  const RasterScene& scene = *this->Scene;
  const bool gouraud = this->Shading == RasterShading::Gouraud;
  // Every raster thread walks every triangle; each counts the statistics of
  // every RasterThreads-th one (mine), so the sums are the frame's.
  const int nrt = this->RasterThreads;
  int rr = static_cast<int>(gbegin % static_cast<std::size_t>(nrt));
  // Reverse: the triangles of [gbegin, gend) last to first (meshes too),
  // drawn with GL_LESS (see Render). The statistics' round robin (mine)
  // only needs every thread to walk the same sequence.
  const bool reverse = this->Reverse;
  const std::size_t nmesh = scene.Meshes.size();
  for (std::size_t mk = 0; mk < nmesh; ++mk)
  {
    const std::size_t mi = reverse ? nmesh - 1 - mk : mk;
    const RasterMesh& mesh = scene.Meshes[mi];
    const RasterMeshFrame& fr = this->Frames[mi];
    const std::size_t mb = fr.TriangleBase;
    const std::size_t me = mb + mesh.NumberOfTriangles;
    const std::size_t b = std::max(gbegin, mb);
    const std::size_t e = std::min(gend, me);
    if (b >= e)
    {
      continue;
    }
    if (fr.Rejected)
    {
      td.Rejected += t == 0 ? e - b : 0;
      rr = static_cast<int>((rr + (e - b)) % static_cast<std::size_t>(nrt));
      continue;
    }
    const bool flat = this->UseFlat[mi] != 0;
    const bool useLit = gouraud && !flat;
    const std::uint32_t np = static_cast<std::uint32_t>(
      std::min<std::size_t>(mesh.NumberOfPoints, 0xffffffffu));
    const std::size_t vb = fr.VertexBase;
    const float* cu = (this->Shading == RasterShading::Phong && mesh.ColorTable && mesh.ColorTableSize > 0)
      ? mesh.ColorCoordinates
      : nullptr;
    // a chunk only this thread walks (ChunkOwner): every statistic is its
    // own, and the shared round robin (rr) is left alone
    bool ownChunk = false;
    auto one = [&](std::size_t ti) {
      const bool mine = ownChunk || nrt == 1 || rr == t;
      if (!ownChunk)
      {
        rr = rr + 1 == nrt ? 0 : rr + 1;
      }
      const std::uint32_t* ix = mesh.Triangles + 3 * ti;
      if (ix[0] >= np || ix[1] >= np || ix[2] >= np)
      {
        td.Culled += mine;
        return;
      }
      const std::size_t v[3] = { vb + ix[0], vb + ix[1], vb + ix[2] };
      const std::uint16_t o0 = V.Outcode[v[0]], o1 = V.Outcode[v[1]], o2 = V.Outcode[v[2]];
      const std::uint16_t oor = o0 | o1 | o2;
      if (oor & OutNaN)
      {
        td.Culled += mine;
        return;
      }
      if (o0 & o1 & o2 & OutRejectMask)
      {
        td.Rejected += mine;
        return;
      }
      std::uint32_t rgba[3];
      const float* n[3];
      const float* p[3];
      for (int k = 0; k < 3; ++k)
      {
        rgba[k] = useLit ? V.Lit[v[k]] : V.Rgba[v[k]];
        n[k] = &V.EyeNormal[3 * v[k]];
        p[k] = &V.EyePosition[3 * v[k]];
      }
      if ((oor & OutClipMask) == 0)
      {
        const std::int32_t fx[3] = { V.Fixed[2 * v[0]], V.Fixed[2 * v[1]], V.Fixed[2 * v[2]] };
        const std::int32_t fy[3] = { V.Fixed[2 * v[0] + 1], V.Fixed[2 * v[1] + 1],
          V.Fixed[2 * v[2] + 1] };
        {
          // Early out, before anything else is read: the classification of
          // SetupFixed (zero area, facing, no pixel centre in the box) and,
          // with several threads, whether this thread owns one of its rows
          // (asked first when the statistics are another thread's).
          if (!mine)
          {
            const int h = RasterSubpixelScale / 2;
            const std::int32_t miny = std::min(fy[0], std::min(fy[1], fy[2]));
            const std::int32_t maxy = std::max(fy[0], std::max(fy[1], fy[2]));
            const std::int32_t py0 = std::max(0, (miny - h + RasterSubpixelScale - 1) >> RasterSubpixelBits);
            const std::int32_t py1 = std::min(this->Height - 1, (maxy - h) >> RasterSubpixelBits);
            const int b0 = py0 / this->RasterBandHeight, b1 = py1 / this->RasterBandHeight;
            if (py0 > py1 || b0 + ((t - b0 % nrt) + nrt) % nrt > b1)
            {
              return;
            }
          }
          const std::int64_t a = static_cast<std::int64_t>(fx[1] - fx[0]) * (fy[2] - fy[0]) -
            static_cast<std::int64_t>(fx[2] - fx[0]) * (fy[1] - fy[0]);
          if (a == 0 || (a < 0 ? fr.CullBack : fr.CullFront))
          {
            td.Culled += mine;
            return;
          }
          const int h = RasterSubpixelScale / 2;
          const std::int32_t minx = std::min(fx[0], std::min(fx[1], fx[2]));
          const std::int32_t maxx = std::max(fx[0], std::max(fx[1], fx[2]));
          const std::int32_t miny = std::min(fy[0], std::min(fy[1], fy[2]));
          const std::int32_t maxy = std::max(fy[0], std::max(fy[1], fy[2]));
          const std::int32_t px0 = std::max(0, (minx - h + RasterSubpixelScale - 1) >> RasterSubpixelBits);
          const std::int32_t px1 = std::min(this->Width - 1, (maxx - h) >> RasterSubpixelBits);
          const std::int32_t py0 = std::max(0, (miny - h + RasterSubpixelScale - 1) >> RasterSubpixelBits);
          const std::int32_t py1 = std::min(this->Height - 1, (maxy - h) >> RasterSubpixelBits);
          if (px0 > px1 || py0 > py1)
          {
            td.Empty += mine;
            return;
          }
          if (nrt > 1)
          {
            const int b0 = py0 / this->RasterBandHeight, b1 = py1 / this->RasterBandHeight;
            if (b0 + ((t - b0 % nrt) + nrt) % nrt > b1)
            {
              td.Count += mine;
              return;
            }
          }
        }
        const float z[3] = { V.WindowZ[v[0]], V.WindowZ[v[1]], V.WindowZ[v[2]] };
        const float iw[3] = { V.InvW[v[0]], V.InvW[v[1]], V.InvW[v[2]] };
        float u[3] = { 0, 0, 0 };
        if (cu)
        {
          u[0] = cu[ix[0]];
          u[1] = cu[ix[1]];
          u[2] = cu[ix[2]];
        }
        this->EmitTriangle(t, mi, fx, fy, z, iw, rgba, n, p, cu ? u : nullptr, mine);
        return;
      }
      // Slow path: clip against near / far / w / guard band.
      td.Clipped += mine;
      ClipVertex poly[RasterMaxClipVertices];
      double cc0[4], cc1[4], cc2[4];
      TransformPoint(mesh, fr, ix[0], cc0);
      TransformPoint(mesh, fr, ix[1], cc1);
      TransformPoint(mesh, fr, ix[2], cc2);
      const int cn = ClipTriangle(cc0, cc1, cc2, oor & OutClipMask, this->Width, this->Height, poly);
      if (cn < 3)
      {
        td.Rejected += mine;
        return;
      }
      std::int32_t px[RasterMaxClipVertices], py[RasterMaxClipVertices];
      float pz[RasterMaxClipVertices], piw[RasterMaxClipVertices];
      std::uint32_t pc[RasterMaxClipVertices];
      float pn[RasterMaxClipVertices][3], pe[RasterMaxClipVertices][3], pu[RasterMaxClipVertices];
      float cf[3][4];
      for (int k = 0; k < 3; ++k)
      {
        Unpack(rgba[k], cf[k]);
      }
      for (int i = 0; i < cn; ++i)
      {
        const ClipVertex& cv = poly[i];
        if (cv.Original >= 0 && (V.Outcode[v[cv.Original]] & OutClipMask) == 0)
        {
          const std::size_t o = v[cv.Original];
          px[i] = V.Fixed[2 * o];
          py[i] = V.Fixed[2 * o + 1];
          pz[i] = V.WindowZ[o];
          piw[i] = V.InvW[o];
        }
        else
        {
          ClipToWindow(cv.C[0], cv.C[1], cv.C[2], cv.C[3], this->Width, this->Height, px[i], py[i],
            pz[i], piw[i]);
        }
        float c[4];
        for (int j = 0; j < 4; ++j)
        {
          c[j] = static_cast<float>(cv.B[0] * cf[0][j] + cv.B[1] * cf[1][j] + cv.B[2] * cf[2][j]);
          c[j] = c[j] < 0 ? 0 : (c[j] > 255 ? 255 : c[j]);
        }
        pc[i] = static_cast<std::uint32_t>(c[0] + 0.5f) | (static_cast<std::uint32_t>(c[1] + 0.5f) << 8) |
          (static_cast<std::uint32_t>(c[2] + 0.5f) << 16) |
          (static_cast<std::uint32_t>(c[3] + 0.5f) << 24);
        for (int j = 0; j < 3; ++j)
        {
          pn[i][j] = static_cast<float>(cv.B[0] * n[0][j] + cv.B[1] * n[1][j] + cv.B[2] * n[2][j]);
          pe[i][j] = static_cast<float>(cv.B[0] * p[0][j] + cv.B[1] * p[1][j] + cv.B[2] * p[2][j]);
        }
        pu[i] = cu ? static_cast<float>(cv.B[0] * cu[ix[0]] + cv.B[1] * cu[ix[1]] + cv.B[2] * cu[ix[2]])
                   : 0.0f;
      }
      for (int q = 1; q + 1 < cn; ++q)
      {
        const int i = reverse ? cn - 1 - q : q;
        const int s[3] = { 0, i, i + 1 };
        std::int32_t fx[3], fy[3];
        float z[3], iw[3], uu[3];
        const float* nn[3];
        const float* pp[3];
        std::uint32_t cc[3];
        for (int k = 0; k < 3; ++k)
        {
          fx[k] = px[s[k]];
          fy[k] = py[s[k]];
          z[k] = pz[s[k]];
          iw[k] = piw[s[k]];
          cc[k] = pc[s[k]];
          nn[k] = pn[s[k]];
          uu[k] = pu[s[k]];
          // Flat shading uses the original face (centroid and normal).
          pp[k] = flat ? p[k] : pe[s[k]];
        }
        this->EmitTriangle(t, mi, fx, fy, z, iw, cc, nn, pp, cu ? uu : nullptr, mine);
      }
    };
    // triangles [ti, tEnd) of the mesh, in drawing order
    auto segment = [&](std::size_t ti, std::size_t tEnd) {
#if SL_RASTER_AVX2
    if (this->UseAvx512 && np < (1u << 30))
    {
      // 16 triangles at a time: drop the culled, rejected and empty ones
      // (counted there, same classification and order as below) without a
      // branch each; the rest take the path below.
      // Gouraud frames: the ones needing no clipping and within 64 pixels
      // are also set up there, 16 at a time, and
      // drawn straight away (same bytes as the path below).
      const bool flatBatch = flat && this->HaveFlatLit;
      const bool batch = (useLit && this->Shading == RasterShading::Gouraud) || flatBatch;
      const Target& target = this->Targets[t];
      std::size_t dirtyCount = 0;
      const BatchTarget bt{ target.Color, target.Depth, target.Counter, this->Width,
        (this->TileMax[t].empty() || target.Counter) ? nullptr : this->TileMax[t].data(), this->Width / 8,
        this->Height / 8, this->TileDirty[t].data(), this->TileDirtyList[t].data(), &dirtyCount,
        &td.Ties, this->Height };
      alignas(64) Batch16 setup;
      // triangle ranges: the HiZ test also reads a neighbour's tiles
      const std::atomic<float>* otherMax = nullptr;
      bool otherLater = false;
      if (bt.TileMax && nrt == 1 && this->Targets.size() > 1 && !this->NoDraw && !this->FixingTies)
      {
        const std::size_t u = static_cast<std::size_t>(t) + 1 < this->Targets.size() ? t + 1 : t - 1;
        otherMax = this->TileMax[u].data();
        otherLater = u > static_cast<std::size_t>(t);
      }
      // With bands (RasterThreads > 1) every thread walks every triangle:
      // the 16-triangle classification and set-up statistics are thread
      // 0's; the rest (path below) are counted by one thread each (mine).
      std::size_t sink[3] = { 0, 0, 0 };
      const bool counts = ownChunk || nrt == 1 || t == 0;
      std::size_t& culled = counts ? td.Culled : sink[0];
      std::size_t& rejected = counts ? td.Rejected : sink[1];
      std::size_t& emptied = counts ? td.Empty : sink[2];
      const int bandY0 = nrt > 1 ? t * this->RasterBandHeight : 0;
      const int bandY1 = nrt > 1 ? std::min(this->Height, (t + 1) * this->RasterBandHeight) - 1 : this->Height - 1;
      const bool less = reverse;
      // HiZ tiles drawn into are brought up to date (FlushTiles) after 16
      // batches that drew, or once 256 are listed, and at the segment's end
      // (was: after every batch). Stale maxima (higher) hide a little less
      // meanwhile, but a tile the next batches draw into again (neighbours)
      // is recomputed once, not after each of them (isosurface: 0.1 % fewer
      // hidden, the same image, ~1.5 ms of 48 less)
      constexpr std::size_t flushAt = 256;
      constexpr int flushBatches = 16;
      int sinceFlush = 0;
      // forward: [ti, ti + 16) from ti up; reverse: [tEnd - 16, tEnd) from
      // tEnd down, lanes last to first
      while (ti + 16 <= tEnd)
      {
        const std::size_t tb = reverse ? tEnd - 16 : ti;
        if (reverse)
          tEnd -= 16;
        else
          ti += 16;
        std::uint32_t live, fast = 0, draw = 0;
        if (batch)
        {
          int box[4] = { td.BoxX0, td.BoxY0, td.BoxX1, td.BoxY1 };
          if (np > 0)
          {
            // the first triangle of the batch `dist` on in drawing order,
            // clamped to this segment's first / last batch
            const auto ahead = [&](std::size_t dist) {
              return reverse ? (tb >= ti + 16u * dist ? tb - 16u * dist : ti)
                             : std::min(tb + 16u * dist, tEnd - 16u);
            };
            // the vertex data of the batch 6 on (in drawing order) fetched
            // ahead, for the vertices of its triangles 0 and 14: they lie in
            // the 2-3 places (isosurface: this slice and the previous one)
            // where the batches' vertices move along; the hardware's own
            // prefetch misses many of these lines (the first gather of a
            // batch was its slowest instruction). (Triangle 0 alone: ~1 ms
            // less gained; 0, 7 and 14: ~1 ms less)
            const std::uint32_t* ia = mesh.Triangles + 3 * ahead(6);
            {
              // the 192 index bytes of the batch 12 on (in drawing order),
              // so the loads of the vertex prefetch below find them in cache
              // (they missed there, the reverse walk's index stream going
              // down: isosurface, 1 thread, paired A/B -0.97 -1.22 -1.40 ms
              // of ~44; distance 6: -0.8, 20: -1.0, 32: -0.5; molecules +0.1)
              const char* ip = reinterpret_cast<const char*>(mesh.Triangles + 3 * ahead(12));
              __builtin_prefetch(ip);
              __builtin_prefetch(ip + 64);
              __builtin_prefetch(ip + 128);
              __builtin_prefetch(ip + 191);
            }
            for (int q = 0; q < 6; ++q)
            {
              const std::size_t v = vb + std::min(ia[q < 3 ? q : 3 * 14 + q - 3], np - 1);
              __builtin_prefetch(V.Fixed.data() + 2 * v);
              __builtin_prefetch(V.WindowZ.data() + v);
              __builtin_prefetch(V.Outcode.data() + v);
              __builtin_prefetch(V.InvW.data() + v);
              __builtin_prefetch(V.Lit.data() + v);
            }
          }
          live = SetupBatch512(mesh.Triangles + 3 * tb, np, V.Outcode.data() + vb, V.Fixed.data() + 2 * vb,
            V.WindowZ.data() + vb, V.InvW.data() + vb, V.Lit.data() + vb, this->Width, this->Height,
            fr.CullBack, fr.CullFront, culled, rejected, emptied, setup,
            this->NoDraw ? nullptr : box, this->NoDraw ? nullptr : OwnTiles(bt.TileMax), bt.TilesX, bt.TilesY, bandY0,
            bandY1, less, otherMax, otherLater, flatBatch ? this->FlatLit.data() + mb + tb : nullptr);
          fast = setup.Fast;
          draw = this->NoDraw ? 0u : setup.Draw;
          td.Count += counts ? static_cast<std::size_t>(__builtin_popcount(fast)) : 0;
          td.Hidden += static_cast<std::size_t>(__builtin_popcount(setup.Hidden));
          td.MaybeFar |= setup.Far != 0;
          td.BoxX0 = box[0];
          td.BoxY0 = box[1];
          td.BoxX1 = box[2];
          td.BoxY1 = box[3];
        }
        else
        {
          live = ClassifyAvx512(mesh.Triangles + 3 * tb, np, V.Outcode.data() + vb, V.Fixed.data() + 2 * vb,
            this->Width, this->Height, fr.CullBack, fr.CullFront, culled, rejected, emptied);
        }
        // the lanes with something to do: set up here and to draw in this
        // band (not hidden), or for the path below (the rest of the batch
        // needs nothing more: no branch per hidden triangle)
        for (std::uint32_t todo = (live & ~fast) | (live & fast & draw); todo;)
        {
          const int j = reverse ? 31 - __builtin_clz(todo) : __builtin_ctz(todo);
          todo &= ~(1u << j);
          if ((fast >> j) & 1u)
          {
            if (bt.Counter)
              less ? DrawBatch512<true, true>(setup, bt, j) : DrawBatch512<true, false>(setup, bt, j);
            else
              less ? DrawBatch512<false, true>(setup, bt, j) : DrawBatch512<false, false>(setup, bt, j);
          }
          else
          {
            one(tb + j);
          }
        }
        if (dirtyCount && (dirtyCount >= flushAt || ++sinceFlush >= flushBatches))
        {
          FlushTiles(bt);
          sinceFlush = 0;
        }
      }
      if (dirtyCount)
      {
        FlushTiles(bt);
      }
    }
#endif
    if (reverse)
    {
      while (tEnd > ti)
      {
        one(--tEnd);
      }
    }
    else
    {
      for (; ti < tEnd; ++ti)
      {
        one(ti);
      }
    }
    };
    const std::vector<int>* owners =
      nrt > 1 && mi < this->ChunkOwner.size() && !this->ChunkOwner[mi].empty() ? &this->ChunkOwner[mi] : nullptr;
    const std::vector<std::uint32_t>* sorted =
      this->Sorted && mi < this->ChunkOrder.size() && !this->ChunkOrder[mi].empty() ? &this->ChunkOrder[mi]
                                                                                   : nullptr;
    if (!owners && !sorted)
    {
      segment(b - mb, e - mb);
      continue;
    }
    // chunk by chunk, in drawing order (sorted: every chunk of the mesh, the
    // range being the whole mesh then): the ones another thread owns are
    // skipped (nothing of them in this band; the owner counts them)
    const std::size_t lo = b - mb, hi = e - mb, C = RasterChunkTriangles;
    const std::size_t c0 = lo / C, c1 = (hi - 1) / C;
    std::size_t runB = 0, runE = 0; // a run of chunks not yet drawn (not sorted)
    bool runOwn = false, haveRun = false;
    auto flushRun = [&]() {
      if (haveRun)
      {
        ownChunk = runOwn;
        segment(runB, runE);
        ownChunk = false;
        haveRun = false;
      }
    };
    const bool chunkTest = sorted && this->ChunkTest && !this->NoDraw && !this->Counter && !this->TileMax[t].empty() &&
      mi < this->ChunkFeet.size() && this->ChunkFeet[mi].size() == c1 - c0 + 1;
    for (std::size_t k = 0; k <= c1 - c0; ++k)
    {
      const std::size_t c = sorted ? (*sorted)[c0 + k] : reverse ? c1 - k : c0 + k;
      if (sorted && owners && (*owners)[c] >= 0 && (*owners)[c] != t)
      {
        continue; // another band's (and nothing to fetch for it)
      }
      if (sorted)
      {
        // sorted chunks lie anywhere in memory: fetch ahead the indices of
        // the chunk after next, and the vertices near the first index of the
        // next (its indices fetched one chunk ago; a chunk's vertices are
        // mostly within a few dozen of each other); with bands the next ones
        // this thread walks (a few places on at most)
        auto nextWalked = [&](std::size_t from) {
          std::size_t n = from;
          for (int s = 0; owners && s < 8 && n <= c1 - c0; ++s, ++n)
          {
            const int o = (*owners)[(*sorted)[c0 + n]];
            if (o < 0 || o == t)
            {
              break;
            }
          }
          return n;
        };
        const std::size_t n1 = nextWalked(k + 1), n2 = n1 <= c1 - c0 ? nextWalked(n1 + 1) : n1;
        if (n2 <= c1 - c0)
        {
          const char* ip = reinterpret_cast<const char*>(mesh.Triangles + 3 * C * (*sorted)[c0 + n2]);
          for (std::size_t l = 0; l < (12 * C + 63) / 64 + 1; ++l)
          {
            __builtin_prefetch(ip + 64 * l);
          }
        }
        if (n1 <= c1 - c0)
        {
          const std::uint32_t v0 = mesh.Triangles[3 * C * (*sorted)[c0 + n1]];
          if (v0 < np)
          {
            const std::size_t v = vb + v0;
            for (int l = 0; l < 6; ++l)
            {
              __builtin_prefetch(reinterpret_cast<const char*>(V.Fixed.data() + 2 * v) + 64 * l);
            }
            for (int l = 0; l < 3; ++l)
            {
              __builtin_prefetch(reinterpret_cast<const char*>(V.WindowZ.data() + v) + 64 * l);
              __builtin_prefetch(reinterpret_cast<const char*>(V.InvW.data() + v) + 64 * l);
              __builtin_prefetch(reinterpret_cast<const char*>((useLit ? V.Lit : V.Rgba).data() + v) + 64 * l);
            }
            __builtin_prefetch(reinterpret_cast<const char*>(V.Outcode.data() + v));
            __builtin_prefetch(reinterpret_cast<const char*>(V.Outcode.data() + v) + 64);
          }
        }
      }
      const int owner = owners ? (*owners)[c] : -1;
      if (owner >= 0 && owner != t)
      {
        continue;
      }
      const bool own = owner == t;
      const std::size_t sb = std::max(lo, c * C), se = std::min(hi, (c + 1) * C);
      if (sorted)
      {
        // the chunk depth test, before anything of the chunk is read
        if (chunkTest && (own || nrt == 1) && this->ChunkHidden(t, this->ChunkFeet[mi][c]))
        {
          ++td.ChunksSkipped;
          td.ChunkTrianglesSkipped += se - sb;
          continue;
        }
        ownChunk = own;
        segment(sb, se);
        ownChunk = false;
        continue;
      }
      // in memory order: neighbouring chunks this thread walks alike (its
      // own, or every thread's) drawn as one segment (the same sequence;
      // the 16-triangle batches may then cross chunk borders: same bytes)
      if (haveRun && own == runOwn && (reverse ? se == runB : sb == runE))
      {
        (reverse ? runB : runE) = reverse ? sb : se;
        continue;
      }
      flushRun();
      runB = sb;
      runE = se;
      runOwn = own;
      haveRun = true;
    }
    flushRun();
  }
}

template <int Mode, bool Count>
void Rasterizer::Internals::RasterTriangle(int t, const SetupTriangle& tri, int y0, int y1)
{
  // Mode 0: flat colour, 1: interpolated colour, 2: Phong visibility buffer
  // (+ interpolated base colour).
#if SL_RASTER_AVX2
  // (a box of one pixel takes the scalar path below: cheaper than setting
  // up the vector loop)
  if (this->UseAvx2 && !(tri.MinX == tri.MaxX && y0 == y1))
  {
    // Vector loops for triangles with vertices within 64 pixels: every edge
    // value over the box (and 16 pixels past it) fits 30 bits, so the edge
    // setup below is exact in int32 too.
    const std::int32_t ex0 = std::min(tri.X[0], std::min(tri.X[1], tri.X[2]));
    const std::int32_t ex1 = std::max(tri.X[0], std::max(tri.X[1], tri.X[2]));
    const std::int32_t ey0 = std::min(tri.Y[0], std::min(tri.Y[1], tri.Y[2]));
    const std::int32_t ey1 = std::max(tri.Y[0], std::max(tri.Y[1], tri.Y[2]));
    if (ex1 - ex0 <= 64 * RasterSubpixelScale && ey1 - ey0 <= 64 * RasterSubpixelScale)
    {
      SmallArgs a;
      const Target& target = this->Targets[t];
      a.Ties = &this->Threads[t].Ties;
      a.Color = target.Color;
      a.Depth = target.Depth;
      a.Visibility = target.Visibility;
      a.Bary = target.Bary;
      a.Counter = target.Counter;
      a.Width = this->Width;
      a.Height = this->Height;
      a.PhongFrame = this->Shading == RasterShading::Phong;
      const float iw0 = tri.InvW[0], iw1 = tri.InvW[1], iw2 = tri.InvW[2];
      const float wmin = std::min(iw0, std::min(iw1, iw2)), wmax = std::max(iw0, std::max(iw1, iw2));
      a.Linear = wmax <= wmin * 1.005f;
      a.X0 = tri.MinX;
      a.X1 = tri.MaxX;
      a.Y0 = y0;
      a.Y1 = y1;
      const std::int32_t cx = tri.MinX * RasterSubpixelScale + RasterSubpixelScale / 2;
      const std::int32_t cy = y0 * RasterSubpixelScale + RasterSubpixelScale / 2;
      for (int k = 0; k < 3; ++k)
      {
        const int ka = k == 2 ? 0 : k + 1;
        const int kb = k == 0 ? 2 : k - 1;
        const std::int32_t dx = tri.X[kb] - tri.X[ka];
        const std::int32_t dy = tri.Y[kb] - tri.Y[ka];
        a.Bias[k] = -(static_cast<int>(dy > 0) | (static_cast<int>(dy == 0) & static_cast<int>(dx > 0)));
        a.E[k] = dx * (cy - tri.Y[ka]) - dy * (cx - tri.X[ka]) + a.Bias[k];
        a.Sx[k] = -dy * RasterSubpixelScale;
        a.Sy[k] = dx * RasterSubpixelScale;
      }
      a.ZOrigin = tri.ZOrigin;
      a.ZLow = tri.ZLow;
      a.DzDx = tri.DzDx;
      a.DzDy = tri.DzDy;
      a.MinY = tri.MinY;
      a.InvA = tri.InvArea;
      a.IW[0] = iw0;
      a.IW[1] = iw1;
      a.IW[2] = iw2;
      if (Mode != 0)
      {
        float u0[4], u1[4], u2[4];
        Unpack(tri.Rgba[0], u0);
        Unpack(tri.Rgba[1], u1);
        Unpack(tri.Rgba[2], u2);
        for (int j = 0; j < 4; ++j)
        {
          a.C0[j] = u0[j] + 0.5f;
          a.D1[j] = u1[j] - u0[j];
          a.D2[j] = u2[j] - u0[j];
        }
      }
      else
      {
        std::fill(a.C0, a.C0 + 4, 0.0f);
        std::fill(a.D1, a.D1 + 4, 0.0f);
        std::fill(a.D2, a.D2 + 4, 0.0f);
      }
      a.Rgba0 = tri.Rgba[0];
      a.Vis = ((static_cast<std::uint32_t>(t) + 1) << LocalBits) | (tri.Extra & LocalMask);
      if (Mode != 2 && this->UseAvx512)
      {
        const int w = tri.MaxX - tri.MinX + 1;
        if (w <= 4)
          (this->Reverse ? RasterSmall512<Mode == 2 ? 1 : Mode, Count, true, 4> : RasterSmall512<Mode == 2 ? 1 : Mode, Count, false, 4>)(a);
        else if (w <= 8)
          (this->Reverse ? RasterSmall512<Mode == 2 ? 1 : Mode, Count, true, 8> : RasterSmall512<Mode == 2 ? 1 : Mode, Count, false, 8>)(a);
        else
          (this->Reverse ? RasterSmall512<Mode == 2 ? 1 : Mode, Count, true, 16> : RasterSmall512<Mode == 2 ? 1 : Mode, Count, false, 16>)(a);
        return;
      }
      (this->Reverse ? RasterSmallAvx2<Mode, Count, true> : RasterSmallAvx2<Mode, Count, false>)(a);
      return;
    }
  }
#endif
  const int x0 = tri.MinX, x1 = tri.MaxX;
  const std::int64_t cx = static_cast<std::int64_t>(x0) * RasterSubpixelScale + RasterSubpixelScale / 2;
  const std::int64_t cy = static_cast<std::int64_t>(y0) * RasterSubpixelScale + RasterSubpixelScale / 2;
  std::int64_t e[3], sx[3], sy[3], bias[3];
  for (int k = 0; k < 3; ++k)
  {
    const int a = k == 2 ? 0 : k + 1;
    const int b = k == 0 ? 2 : k - 1;
    const std::int64_t dx = static_cast<std::int64_t>(tri.X[b]) - tri.X[a];
    const std::int64_t dy = static_cast<std::int64_t>(tri.Y[b]) - tri.Y[a];
    // top-left edges (dy < 0, or dy == 0 and dx < 0) keep their centres: bias 0,
    // others -1; branch-free (the winding makes this unpredictable)
    bias[k] = -static_cast<std::int64_t>(static_cast<int>(dy > 0) | (static_cast<int>(dy == 0) & static_cast<int>(dx > 0)));
    e[k] = dx * (cy - tri.Y[a]) - dy * (cx - tri.X[a]) + bias[k];
    sx[k] = -dy * RasterSubpixelScale;
    sy[k] = dx * RasterSubpixelScale;
  }
  const float invA = tri.InvArea;
  const float dzdx = tri.DzDx;
#if defined(__SSE2__)
  auto unpack = [](std::uint32_t c) {
    const __m128i z = _mm_setzero_si128();
    const __m128i b = _mm_cvtsi32_si128(static_cast<int>(c));
    return _mm_cvtepi32_ps(_mm_unpacklo_epi16(_mm_unpacklo_epi8(b, z), z));
  };
  const __m128 u0 = unpack(tri.Rgba[0]);
  const __m128 vd1 = _mm_sub_ps(unpack(tri.Rgba[1]), u0), vd2 = _mm_sub_ps(unpack(tri.Rgba[2]), u0);
  const __m128 vc0 = _mm_add_ps(u0, _mm_set1_ps(0.5f));
  const __m128 v255 = _mm_set1_ps(255.0f);
#else
  float c0[4] = { 0, 0, 0, 0 }, d1[4] = { 0, 0, 0, 0 }, d2[4] = { 0, 0, 0, 0 };
  if (Mode != 0)
  {
    float c1[4], c2[4];
    Unpack(tri.Rgba[0], c0);
    Unpack(tri.Rgba[1], c1);
    Unpack(tri.Rgba[2], c2);
    for (int j = 0; j < 4; ++j)
    {
      d1[j] = c1[j] - c0[j];
      d2[j] = c2[j] - c0[j];
      c0[j] += 0.5f;
    }
  }
#endif
  const float iw0 = tri.InvW[0], iw1 = tri.InvW[1], iw2 = tri.InvW[2];
  const std::uint32_t vis = ((static_cast<std::uint32_t>(t) + 1) << LocalBits) | (tri.Extra & LocalMask);
  const int W = this->Width;
  const bool phongFrame = this->Shading == RasterShading::Phong;
  const Target& target = this->Targets[t];
  std::uint8_t* color = target.Color;
  float* depth = target.Depth;
  // Screen-linear colours when 1/w varies by under 0.5 % over the triangle
  // (small or screen-parallel triangles): no per-pixel division.
  const float wmin = std::min(iw0, std::min(iw1, iw2)), wmax = std::max(iw0, std::max(iw1, iw2));
  const bool linear = wmax <= wmin * 1.005f;
  const bool less = this->Reverse;
  // One covered fragment at (x, y) with edge values f1, f2 (biased).
  auto fragment = [&](int x, int y, std::int64_t f1, std::int64_t f2) {
    const std::size_t i = static_cast<std::size_t>(y) * W + x;
    if (Count)
    {
      ++target.Counter[i];
    }
    const float z = std::min(1.0f,
      std::max(tri.ZLow,
        tri.ZOrigin + tri.DzDy * static_cast<float>(y - tri.MinY) + dzdx * static_cast<float>(x - x0)));
    if (less ? !(z < depth[i]) : !(z <= depth[i]))
    {
      return;
    }
    if (!less && z == depth[i])
    {
      this->Threads[t].Ties.Add(i);
    }
    depth[i] = z;
    if (Mode != 2 && phongFrame)
    {
      target.Visibility[i] = 0; // a lit-already triangle now owns the pixel
    }
    if (Mode == 0)
    {
      std::memcpy(color + 4 * i, &tri.Rgba[0], 4);
      return;
    }
    const float w1 = static_cast<float>(f1 - bias[1]) * invA;
    const float w2 = static_cast<float>(f2 - bias[2]) * invA;
    float b1 = w1, b2 = w2;
    if (!linear)
    {
      const float w0 = 1.0f - w1 - w2;
      const float q0 = w0 * iw0, q1 = w1 * iw1, q2 = w2 * iw2;
      const float sc = 1.0f / (q0 + q1 + q2);
      b1 = q1 * sc;
      b2 = q2 * sc;
    }
#if defined(__SSE2__)
    const __m128 v = _mm_add_ps(
      vc0, _mm_add_ps(_mm_mul_ps(_mm_set1_ps(b1), vd1), _mm_mul_ps(_mm_set1_ps(b2), vd2)));
    const __m128i q = _mm_cvttps_epi32(_mm_min_ps(_mm_max_ps(v, _mm_setzero_ps()), v255));
    const __m128i p16 = _mm_packs_epi32(q, q);
    const int packed = _mm_cvtsi128_si32(_mm_packus_epi16(p16, p16));
    std::memcpy(color + 4 * i, &packed, 4);
#else
    std::uint8_t* px = color + 4 * i;
    for (int k = 0; k < 4; ++k)
    {
      float v = c0[k] + b1 * d1[k] + b2 * d2[k];
      v = v < 0 ? 0 : (v > 255.0f ? 255.0f : v);
      px[k] = static_cast<std::uint8_t>(v);
    }
#endif
    if (Mode == 2)
    {
      target.Visibility[i] = vis;
      target.Bary[2 * i] = b1;
      target.Bary[2 * i + 1] = b2;
    }
  };

  if (x0 == x1 && y0 == y1)
  {
    // One pixel centre in the box (most sub-pixel triangles)
    if ((e[0] | e[1] | e[2]) >= 0)
    {
      fragment(x0, y0, e[1], e[2]);
    }
    return;
  }
  if (x1 - x0 < 8 && y1 - y0 < 8)
  {
    // Small triangle: one 64-bit coverage mask for the whole box (8 bits a
    // row), then one iteration per covered pixel.
    std::uint64_t mask = 0;
#if defined(__SSE2__)
    const std::int32_t ex0 = std::min(tri.X[0], std::min(tri.X[1], tri.X[2]));
    const std::int32_t ex1 = std::max(tri.X[0], std::max(tri.X[1], tri.X[2]));
    const std::int32_t ey0 = std::min(tri.Y[0], std::min(tri.Y[1], tri.Y[2]));
    const std::int32_t ey1 = std::max(tri.Y[0], std::max(tri.Y[1], tri.Y[2]));
    if (ex1 - ex0 < 16 * RasterSubpixelScale && ey1 - ey0 < 16 * RasterSubpixelScale)
    {
      // Vertices within 16 pixels: every edge value in the box fits 26 bits,
      // so 4 pixels at a time in 32-bit lanes (sign bit = outside).
      __m128i vs[3], vstep4[3];
      for (int k = 0; k < 3; ++k)
      {
        const std::int32_t sxk = static_cast<std::int32_t>(sx[k]);
        vs[k] = _mm_set_epi32(3 * sxk, 2 * sxk, sxk, 0);
        vstep4[k] = _mm_set1_epi32(4 * sxk);
      }
      const std::uint32_t wmask = (1u << (x1 - x0 + 1)) - 1u;
      for (int y = y0; y <= y1; ++y)
      {
        const std::int64_t r = y - y0;
        __m128i l[3], h[3];
        for (int k = 0; k < 3; ++k)
        {
          l[k] = _mm_add_epi32(_mm_set1_epi32(static_cast<std::int32_t>(e[k] + r * sy[k])), vs[k]);
          h[k] = _mm_add_epi32(l[k], vstep4[k]);
        }
        const __m128i lo = _mm_or_si128(_mm_or_si128(l[0], l[1]), l[2]);
        const __m128i hi = _mm_or_si128(_mm_or_si128(h[0], h[1]), h[2]);
        const std::uint32_t out = static_cast<std::uint32_t>(_mm_movemask_ps(_mm_castsi128_ps(lo))) |
          (static_cast<std::uint32_t>(_mm_movemask_ps(_mm_castsi128_ps(hi))) << 4);
        mask |= static_cast<std::uint64_t>(~out & wmask) << (8 * r);
      }
    }
    else
#endif
    {
      std::int64_t r0 = e[0], r1 = e[1], r2 = e[2];
      for (int y = y0; y <= y1; ++y)
      {
        std::int64_t a0 = r0, a1 = r1, a2 = r2;
        const int sh = 8 * (y - y0);
        for (int x = x0; x <= x1; ++x)
        {
          mask |= (static_cast<std::uint64_t>(~(a0 | a1 | a2)) >> 63) << (sh + x - x0);
          a0 += sx[0];
          a1 += sx[1];
          a2 += sx[2];
        }
        r0 += sy[0];
        r1 += sy[1];
        r2 += sy[2];
      }
    }
    while (mask)
    {
      const int j = __builtin_ctzll(mask);
      mask &= mask - 1;
      const int dxp = j & 7, dyp = j >> 3;
      fragment(x0 + dxp, y0 + dyp, e[1] + dxp * sx[1] + dyp * sy[1], e[2] + dxp * sx[2] + dyp * sy[2]);
    }
    return;
  }
  for (int y = y0; y <= y1; ++y)
  {
    // Coverage of up to 64 pixels at a time as a bit mask (no branch per
    // pixel), then one iteration per covered pixel.
    for (int xs = x0; xs <= x1; xs += 64)
    {
      const int n = std::min(64, x1 - xs + 1);
      const std::int64_t off = static_cast<std::int64_t>(xs - x0);
      const std::int64_t s0 = e[0] + off * sx[0], s1 = e[1] + off * sx[1], s2 = e[2] + off * sx[2];
      std::uint64_t mask = 0;
      {
        std::int64_t a0 = s0, a1 = s1, a2 = s2;
        for (int j = 0; j < n; ++j)
        {
          mask |= (static_cast<std::uint64_t>(~(a0 | a1 | a2)) >> 63) << j;
          a0 += sx[0];
          a1 += sx[1];
          a2 += sx[2];
        }
      }
      while (mask)
      {
        const int j = __builtin_ctzll(mask);
        mask &= mask - 1;
        fragment(xs + j, y, s1 + j * sx[1], s2 + j * sx[2]);
      }
    }
    e[0] += sy[0];
    e[1] += sy[1];
    e[2] += sy[2];
  }
}

void Rasterizer::Internals::ClearTarget(int t, int y0, int y1)
{
  // rows [y0, y1); a thread's own buffers (t > 0 without bands) are cleared
  // to depth 2 (no fragment) and their coverage counts to 0
  const Target& g = this->Targets[t];
  const bool own = (t > 0 && this->RasterThreads == 1) || this->ClearsTo2();
  const std::size_t a = static_cast<std::size_t>(this->Width) * y0;
  const std::size_t n = static_cast<std::size_t>(this->Width) * (y1 - y0);
  std::memset(g.Color + 4 * a, 0, 4 * n);
  std::fill(g.Depth + a, g.Depth + a + n, own ? 2.0f : 1.0f);
  if (g.Visibility)
  {
    std::fill(g.Visibility + a, g.Visibility + a + n, 0u);
  }
  if (t > 0 && this->RasterThreads == 1 && g.Counter)
  {
    std::fill(g.Counter + a, g.Counter + a + n, 0u);
  }
  if (this->UseAvx512)
  {
    const std::size_t tiles = static_cast<std::size_t>(this->Width / 8) * (this->Height / 8);
    // (TileMax: set by Render before the threads start)
    this->TileDirty[t].assign(tiles, 0);
    this->TileDirtyList[t].resize(tiles + 1); // + 1: DrawBatch512 writes the next slot always
  }
}

void Rasterizer::Internals::FinishReverse(int y0, int y1)
{
  // rows [y0, y1) of the image: depth 2 (no fragment) back to the clear value 1
  float* d = this->Targets[0].Depth;
  const std::size_t a = static_cast<std::size_t>(this->Width) * y0;
  const std::size_t b = static_cast<std::size_t>(this->Width) * y1;
  for (std::size_t i = a; i < b; ++i)
  {
    d[i] = d[i] > 1.0f ? 1.0f : d[i];
  }
}

// Auto: at most this rank correlation of submission and depth order to sort
constexpr double RasterSortedMaxOrder = 0.5;
// Auto: at most this ratio of the chunks' depth extents to the spread of
// their depths to sort (ChunkDepthSpread)
constexpr double RasterSortedMaxSpread = 1.0;

double Rasterizer::Internals::ChunkDepthSpread() const
{
  // Whether the chunks' boxes can be put in depth order at all: the mean
  // eye-depth extent of a chunk's box over the standard deviation of the
  // boxes' centre depths, per mesh, chunk-weighted. Atoms in chain order:
  // ~0.5 (each chunk a part of a sphere, the spheres spread through the
  // molecule); a vtkContourFilter isosurface seen along its rows: ~30
  // (every chunk, a run along a row, spans most of the depth), where sorting
  // hides no more triangles than submission order (Wavelet contour, 677k
  // triangles, 2 threads: 155k hidden in every order) and reading the
  // chunks out of memory order costs 10-15 %.
  // (The sums: ChunkBlockPass's, a mesh's blocks added in order.)
  const RasterScene& scene = *this->Scene;
  double extents = 0, spreads = 0;
  for (std::size_t i = 0; i < this->ChunkBlocks.size();)
  {
    const std::size_t m = this->ChunkBlocks[i].Mesh;
    double e = 0, s1 = 0, s2 = 0, n = 0;
    for (; i < this->ChunkBlocks.size() && this->ChunkBlocks[i].Mesh == m; ++i)
    {
      const ChunkBlock& blk = this->ChunkBlocks[i];
      e += blk.E;
      s1 += blk.S1;
      s2 += blk.S2;
      n += blk.N;
    }
    const RasterMesh& mesh = scene.Meshes[m];
    if (!mesh.ChunkBounds || this->Frames[m].Rejected || mesh.NumberOfTriangles <= RasterChunkTriangles)
    {
      continue;
    }
    if (n > 0)
    {
      const double var = s2 / n - (s1 / n) * (s1 / n);
      extents += e;
      spreads += n * 0.5 * std::sqrt(std::max(0.0, var));
    }
  }
  if (!(extents < std::numeric_limits<double>::infinity()))
  {
    return std::numeric_limits<double>::infinity(); // (NaN too)
  }
  return spreads > 0 ? extents / spreads : (extents > 0 ? std::numeric_limits<double>::infinity() : 0.0);
}

namespace
{
// SortChunks' key of chunk c (box b): the eye-space distance of the box's
// centre as float bits that sort as unsigned integers, then the index
inline std::uint64_t ChunkSortKey(const double* mv, const double* b, std::size_t c)
{
  const double cx = 0.5 * (b[0] + b[1]), cy = 0.5 * (b[2] + b[3]), cz = 0.5 * (b[4] + b[5]);
  float d = static_cast<float>(-(mv[0] * cx + mv[1] * cy + mv[2] * cz + mv[3]));
  if (!(d == d))
  {
    d = std::numeric_limits<float>::infinity(); // NaN bounds: last
  }
  // (negative: flipped)
  std::uint32_t u;
  std::memcpy(&u, &d, 4);
  u = (u & 0x80000000u) ? ~u : (u | 0x80000000u);
  return (static_cast<std::uint64_t>(u) << 32) | static_cast<std::uint32_t>(c);
}
} // namespace

void Rasterizer::Internals::ChunkBlockPass(ChunkBlock& blk, bool owners, bool sort, int bandHeight)
{
  // chunks [Begin, End) of mesh Mesh: with owners, ChunkOwner (the one band
  // holding every row the chunk can draw, -1 if several or not known) and the
  // triangles of owned chunks; with sort, ChunkDepthSpread's sums and the
  // chunks' sort keys (ChunkKeys)
  const RasterMesh& mesh = this->Scene->Meshes[blk.Mesh];
  const RasterMeshFrame& fr = this->Frames[blk.Mesh];
  const int height = this->Scene->Height;
  blk.Owned = 0;
  blk.E = blk.S1 = blk.S2 = blk.N = 0;
  if (owners)
  {
    int* own = this->ChunkOwner[blk.Mesh].data();
    std::size_t owned = 0;
    std::int32_t rows[2 * RasterChunkBlock];
    ChunkRowsMany(fr, mesh.ChunkBounds + 6 * blk.Begin, blk.End - blk.Begin, height, rows, this->UseAvx512);
    for (std::size_t c = blk.Begin; c < blk.End; ++c)
    {
      int r0 = rows[2 * (c - blk.Begin)], r1 = rows[2 * (c - blk.Begin) + 1];
      own[c] = -1;
      if (r0 != std::numeric_limits<std::int32_t>::min())
      {
        // rows outside the image: nothing drawn, thread 0 counts it
        r0 = std::max(0, std::min(r0, height - 1));
        r1 = std::max(0, std::min(r1, height - 1));
        const int b0 = r0 / bandHeight, b1 = r1 / bandHeight;
        own[c] = b0 == b1 ? b0 : -1;
        owned += own[c] >= 0
          ? std::min(RasterChunkTriangles, mesh.NumberOfTriangles - c * RasterChunkTriangles)
          : 0;
      }
    }
    blk.Owned = owned;
  }
  if (sort)
  {
    const double* mv = fr.ModelView + 8; // eye z row (the camera looks down -z)
    const double ax = std::fabs(mv[0]), ay = std::fabs(mv[1]), az = std::fabs(mv[2]);
    std::uint64_t* keys = this->ChunkKeys[blk.Mesh].data();
    double e = 0, s1 = 0, s2 = 0, n = 0;
    for (std::size_t c = blk.Begin; c < blk.End; ++c)
    {
      const double* b = mesh.ChunkBounds + 6 * c;
      keys[c] = ChunkSortKey(mv, b, c);
      if (!(b[1] >= b[0] && b[3] >= b[2] && b[5] >= b[4])) // no point (or NaN)
      {
        continue;
      }
      const double d = mv[0] * (b[0] + b[1]) + mv[1] * (b[2] + b[3]) + mv[2] * (b[4] + b[5]); // 2 z
      e += ax * (b[1] - b[0]) + ay * (b[3] - b[2]) + az * (b[5] - b[4]);
      s1 += d;
      s2 += d * d;
      n += 1;
    }
    blk.E = e;
    blk.S1 = s1;
    blk.S2 = s2;
    blk.N = n;
  }
}

bool Rasterizer::Internals::ChooseSorted(const RasterOptions& options) const
{
  if ((options.DrawOrder != RasterOptions::Order::Sorted && options.DrawOrder != RasterOptions::Order::Auto) ||
    options.CoverageCounter)
  {
    return false; // (a counter counts every fragment: a second draw would count twice)
  }
  if (options.Shading == RasterShading::Phong)
  {
    return false; // (its visibility records are per thread and draw)
  }
  // every mesh drawn with chunk bounds (FixTies redraws chunks by their
  // boxes), and one of them with several chunks
  const RasterScene& scene = *this->Scene;
  bool several = false;
  for (std::size_t m = 0; m < scene.Meshes.size(); ++m)
  {
    const RasterMesh& mesh = scene.Meshes[m];
    if (this->Frames[m].Rejected || mesh.NumberOfTriangles == 0)
    {
      continue;
    }
    if (!mesh.ChunkBounds)
    {
      return false;
    }
    several = several || mesh.NumberOfTriangles > RasterChunkTriangles;
  }
  return several;
}

std::size_t Rasterizer::Internals::FixTies(std::vector<std::uint32_t>& pixels)
{
  // Sorted drew every pixel's nearest depth (a minimum: order free) and,
  // where no fragment tied, its one fragment of that depth. At the tied
  // pixels GL_LEQUAL in submission order keeps the last of the fragments of
  // the nearest depth: every chunk whose box covers one is drawn again, in
  // submission order, over the finished image. Its fragments of the nearest
  // depth pass GL_LEQUAL again, the last one stays; elsewhere nothing
  // changes (the nearest fragment is unique there and drawn again with the
  // same bits). Statistics and boxes are kept from the first draw.
  std::sort(pixels.begin(), pixels.end());
  pixels.erase(std::unique(pixels.begin(), pixels.end()), pixels.end());
  const RasterScene& scene = *this->Scene;
  const int W = this->Width, H = this->Height;
  const std::vector<ThreadData> saved = this->Threads;
  const int savedThreads = this->RasterThreads, savedBand = this->RasterBandHeight;
  this->Sorted = false;
  this->RasterThreads = 1;
  this->RasterBandHeight = std::max(1, H);
  for (auto& own : this->ChunkOwner)
  {
    own.clear();
  }
  if (this->UseAvx512 && !this->TileMax.empty() && !this->TileMax[0].empty())
  {
    // The HiZ test on the first draw's tiles: each band's own (8-row
    // aligned: every tile lies in one band) gathered into thread 0's, which
    // draws this pass. They hold at least the farthest depth of their
    // pixels, and a triangle dropped by them has every fragment behind the
    // stored depth (the test is strict with GL_LEQUAL): it could not tie
    // nor win anywhere. Not the neighbour test of triangle ranges (FixingTies).
    const int tilesX = W / 8, tilesY = H / 8;
    for (int b = 1; savedThreads > 1 && b < savedThreads && b < static_cast<int>(this->TileMax.size()); ++b)
    {
      const int ty0 = std::min(tilesY, b * savedBand / 8), ty1 = std::min(tilesY, (b + 1) * savedBand / 8);
      for (std::size_t k = static_cast<std::size_t>(ty0) * tilesX; k < static_cast<std::size_t>(ty1) * tilesX; ++k)
      {
        this->TileMax[0].V[k].store(this->TileMax[b].V[k].load(std::memory_order_relaxed), std::memory_order_relaxed);
      }
    }
  }
  this->FixingTies = true;
  for (std::size_t m = 0; m < scene.Meshes.size(); ++m)
  {
    const RasterMesh& mesh = scene.Meshes[m];
    const RasterMeshFrame& fr = this->Frames[m];
    if (fr.Rejected || mesh.NumberOfTriangles == 0)
    {
      continue;
    }
    // the box's columns: ChunkRows on a frame whose y row is the x row
    RasterMeshFrame cols = fr;
    std::copy(fr.ClipMatrix, fr.ClipMatrix + 4, cols.ClipMatrix + 4);
    const std::size_t nc = (mesh.NumberOfTriangles + RasterChunkTriangles - 1) / RasterChunkTriangles;
    // (the tied pixels' rows, sorted: most chunks miss all of them, and
    // their columns are then not needed)
    const std::uint32_t rowMin = pixels.front() / static_cast<std::uint32_t>(W);
    const std::uint32_t rowMax = pixels.back() / static_cast<std::uint32_t>(W);
    // (the chunk depth test's footprints, when this frame has them: the
    // same kind of bound, already computed; else the chunks' rows and
    // columns first, 8 a step with AVX-512)
    const bool feet = m < this->ChunkFeet.size() && this->ChunkFeet[m].size() == nc;
    std::size_t runBegin = 0, runEnd = 0;
    if (!feet)
    {
      this->FixRows.resize(2 * nc);
      this->FixCols.resize(2 * nc);
      ChunkRowsMany(fr, mesh.ChunkBounds, nc, H, this->FixRows.data(), this->UseAvx512);
      ChunkRowsMany(cols, mesh.ChunkBounds, nc, W, this->FixCols.data(), this->UseAvx512);
    }
    for (std::size_t c = 0; c < nc; ++c)
    {
      constexpr std::int32_t unknown = std::numeric_limits<std::int32_t>::min();
      const double* b = mesh.ChunkBounds + 6 * c;
      int r0 = -1, r1 = H, c0 = -1, c1 = W;
      bool known;
      const bool foot = feet && this->ChunkFeet[m][c].ZNear >= 0.0f;
      if (foot)
      {
        const ChunkFootprint& f = this->ChunkFeet[m][c];
        known = true;
        r0 = f.Y0;
        r1 = f.X0 <= f.X1 ? f.Y1 : -1; // (none in the image: no row)
        c0 = f.X0;
        c1 = f.X1;
      }
      else if (feet)
      {
        known = ChunkRows(fr, b, H, r0, r1);
      }
      else
      {
        known = this->FixRows[2 * c] != unknown;
        if (known)
        {
          r0 = this->FixRows[2 * c];
          r1 = this->FixRows[2 * c + 1];
        }
      }
      if (known && (r1 < 0 || static_cast<std::uint32_t>(r1) < rowMin || r0 > static_cast<int>(rowMax)))
      {
        continue; // known rows, none of them tied
      }
      if (known && !foot)
      {
        if (feet)
        {
          known = ChunkRows(cols, b, W, c0, c1);
        }
        else
        {
          known = this->FixCols[2 * c] != unknown;
          if (known)
          {
            c0 = this->FixCols[2 * c];
            c1 = this->FixCols[2 * c + 1];
          }
        }
      }
      bool covers = !known;
      for (std::size_t k = 0; known && k < pixels.size() && !covers; ++k)
      {
        const int x = static_cast<int>(pixels[k] % static_cast<std::uint32_t>(W));
        const int y = static_cast<int>(pixels[k] / static_cast<std::uint32_t>(W));
        covers = x >= c0 && x <= c1 && y >= r0 && y <= r1;
      }
      if (covers)
      {
        // (neighbouring covering chunks drawn as one range: the same order)
        const std::size_t gb = fr.TriangleBase + c * RasterChunkTriangles;
        const std::size_t ge = std::min(gb + RasterChunkTriangles, fr.TriangleBase + mesh.NumberOfTriangles);
        if (runEnd != gb)
        {
          if (runEnd > runBegin)
          {
            this->SetupRange(0, runBegin, runEnd);
          }
          runBegin = gb;
        }
        runEnd = ge;
      }
    }
    if (runEnd > runBegin)
    {
      this->SetupRange(0, runBegin, runEnd);
    }
  }
  this->FixingTies = false;
  this->Threads = saved;
  this->RasterThreads = savedThreads;
  this->RasterBandHeight = savedBand;
  return pixels.size();
}

namespace
{
// Sorts keys (high 32 bits a key, low 32 bits distinct and ascending in the
// input) as std::sort would: LSD radix sort of the high 32 bits, 8 at a
// time, stable, so equal keys stay in ascending low order.
void RadixSortHigh(std::vector<std::uint64_t>& keys, std::vector<std::uint64_t>& scratch)
{
  const std::size_t n = keys.size();
  if (n < 512)
  {
    std::sort(keys.begin(), keys.end());
    return;
  }
  scratch.resize(n);
  std::size_t count[4][256] = {};
  for (const std::uint64_t k : keys)
  {
    for (int p = 0; p < 4; ++p)
    {
      ++count[p][(k >> (32 + 8 * p)) & 0xff];
    }
  }
  std::uint64_t* from = keys.data();
  std::uint64_t* to = scratch.data();
  for (int p = 0; p < 4; ++p)
  {
    std::size_t* c = count[p];
    if (c[(from[0] >> (32 + 8 * p)) & 0xff] == n)
    {
      continue; // every key has the same digit here
    }
    std::size_t sum = 0;
    for (int d = 0; d < 256; ++d)
    {
      const std::size_t v = c[d];
      c[d] = sum;
      sum += v;
    }
    for (std::size_t i = 0; i < n; ++i)
    {
      to[c[(from[i] >> (32 + 8 * p)) & 0xff]++] = from[i];
    }
    std::swap(from, to);
  }
  if (from != keys.data())
  {
    std::copy(from, from + n, keys.data());
  }
}
} // namespace

// SortChunks(estimate): a mesh of at least this many chunks has its rank
// correlation estimated first from RasterSortedSample evenly spaced chunks;
// above RasterSortedSkipOrder (every such mesh) the full sort is skipped
constexpr std::size_t RasterSortedSample = 1024;
constexpr double RasterSortedSkipOrder = 0.75;

double Rasterizer::Internals::SortChunks(bool estimate)
{
  // Per mesh with chunk bounds, its chunks by the eye-space distance of
  // their boxes' centres, nearest first (only the speed depends on this
  // order: the tied pixels of a Sorted frame are drawn again, FixTies).
  // Returns how ordered the submission already was: the rank correlation
  // (Spearman) of chunk index and sorted place, |rho| weighted by chunks.
  // With estimate, when every mesh is large and the sample estimate of that
  // (the sample's own rank correlation; standard error ~0.03) is above
  // RasterSortedSkipOrder, returns the estimate and sorts nothing (the
  // caller does not sort above RasterSortedMaxOrder = 0.5): an isosurface's
  // slabs, rho ~1, saved the sort (0.3 ms for 21k chunks).
  const RasterScene& scene = *this->Scene;
  this->ChunkOrder.resize(scene.Meshes.size());
  this->ChunkKeys.resize(scene.Meshes.size());
  auto sorts = [&](std::size_t m) {
    const RasterMesh& mesh = scene.Meshes[m];
    return mesh.ChunkBounds && !this->Frames[m].Rejected && mesh.NumberOfTriangles > RasterChunkTriangles;
  };
  for (std::size_t m = 0; m < scene.Meshes.size(); ++m)
  {
    this->ChunkOrder[m].clear();
    const RasterMesh& mesh = scene.Meshes[m];
    std::vector<std::uint64_t>& keys = this->ChunkKeys[m];
    const std::size_t nc = (mesh.NumberOfTriangles + RasterChunkTriangles - 1) / RasterChunkTriangles;
    if (sorts(m) && (!this->ChunkKeysReady || keys.size() != nc))
    {
      // (not computed by the transform's threads: here)
      const double* mv = this->Frames[m].ModelView + 8;
      keys.resize(nc);
      for (std::size_t c = 0; c < nc; ++c)
      {
        keys[c] = ChunkSortKey(mv, mesh.ChunkBounds + 6 * c, c);
      }
    }
  }
  auto rank = [](const std::vector<std::uint64_t>& sorted, double n) {
    double d2 = 0;
    for (std::size_t c = 0; c < sorted.size(); ++c)
    {
      const double d = static_cast<double>(c) - static_cast<double>(static_cast<std::uint32_t>(sorted[c]));
      d2 += d * d;
    }
    return std::fabs(1.0 - 6.0 * d2 / (n * (n * n - 1.0)));
  };
  if (estimate)
  {
    double rhoSum = 0, weight = 0;
    bool all = true;
    std::vector<std::uint64_t> sample(RasterSortedSample);
    for (std::size_t m = 0; m < scene.Meshes.size() && all; ++m)
    {
      if (!sorts(m))
      {
        continue;
      }
      const std::vector<std::uint64_t>& keys = this->ChunkKeys[m];
      const std::size_t nc = keys.size(), S = RasterSortedSample;
      if (nc < 4 * S)
      {
        all = false;
        break;
      }
      for (std::size_t i = 0; i < S; ++i)
      {
        // the sample's own index in the low bits (its rank in chunk order)
        sample[i] = (keys[nc * (2 * i + 1) / (2 * S)] & 0xffffffff00000000ull) | i;
      }
      std::sort(sample.begin(), sample.end());
      const double n = static_cast<double>(nc);
      rhoSum += n * rank(sample, static_cast<double>(S));
      weight += n;
    }
    if (all && weight > 0 && rhoSum / weight > RasterSortedSkipOrder)
    {
      return rhoSum / weight;
    }
  }
  double rhoSum = 0, weight = 0;
  for (std::size_t m = 0; m < scene.Meshes.size(); ++m)
  {
    if (!sorts(m))
    {
      continue;
    }
    std::vector<std::uint32_t>& order = this->ChunkOrder[m];
    std::vector<std::uint64_t>& keys = this->ChunkKeys[m];
    const std::size_t nc = keys.size();
    RadixSortHigh(keys, this->SortScratch);
    order.resize(nc);
    for (std::size_t c = 0; c < nc; ++c)
    {
      order[c] = static_cast<std::uint32_t>(keys[c]);
    }
    const double n = static_cast<double>(nc);
    rhoSum += n * rank(keys, n);
    weight += n;
  }
  return weight > 0 ? rhoSum / weight : 1.0;
}

bool Rasterizer::Internals::ChooseReverse(std::size_t ntri) const
{
  // Is the end of the triangle sequence nearer the camera than its start?
  // (Then drawing it last to first is closer to front to back, and the HiZ
  // test hides more.) The mean window depth of the inside vertices of 256
  // evenly spaced triangles, first half against second half.
  constexpr std::size_t S = 256;
  if (ntri < 2 * S)
  {
    return false;
  }
  const RasterScene& scene = *this->Scene;
  double sum[2] = { 0, 0 };
  std::size_t cnt[2] = { 0, 0 };
  std::size_t mi = 0;
  for (std::size_t s = 0; s < S; ++s)
  {
    const std::size_t g = ntri * (2 * s + 1) / (2 * S);
    while (mi + 1 < scene.Meshes.size() && g >= this->Frames[mi].TriangleBase + scene.Meshes[mi].NumberOfTriangles)
    {
      ++mi;
    }
    const RasterMesh& mesh = scene.Meshes[mi];
    const RasterMeshFrame& fr = this->Frames[mi];
    if (fr.Rejected || g < fr.TriangleBase || g >= fr.TriangleBase + mesh.NumberOfTriangles)
    {
      continue;
    }
    const std::uint32_t* ix = mesh.Triangles + 3 * (g - fr.TriangleBase);
    for (int k = 0; k < 3; ++k)
    {
      if (ix[k] >= mesh.NumberOfPoints)
      {
        continue;
      }
      const std::size_t v = fr.VertexBase + ix[k];
      if ((this->V.Outcode[v] & (OutNaN | OutRejectMask | OutClipMask)) == 0)
      {
        sum[2 * s / S] += this->V.WindowZ[v];
        ++cnt[2 * s / S];
      }
    }
  }
  if (cnt[0] < S / 4 || cnt[1] < S / 4)
  {
    return false;
  }
  return sum[1] / static_cast<double>(cnt[1]) < sum[0] / static_cast<double>(cnt[0]);
}

#if SL_RASTER_AVX2
namespace
{
// MergeRows' colour + depth loop, 16 pixels per step; returns where it stopped.
SL_AVX512 std::size_t MergeAvx512(float* __restrict od, std::uint8_t* __restrict oc, const float* __restrict gd,
  const std::uint8_t* __restrict gc, std::size_t p0, std::size_t p1)
{
  std::size_t i = p0;
  for (; i + 16 <= p1; i += 16)
  {
    const __m512 a = _mm512_loadu_ps(od + i), b = _mm512_loadu_ps(gd + i);
    const __mmask16 k = _mm512_cmp_ps_mask(b, a, _CMP_LE_OQ);
    _mm512_mask_storeu_ps(od + i, k, b);
    _mm512_mask_storeu_epi32(oc + 4 * i, k, _mm512_loadu_si512(gc + 4 * i));
  }
  return i;
}
} // namespace
#endif

void Rasterizer::Internals::MergeRows(int y0, int y1)
{
  const std::size_t p0 = static_cast<std::size_t>(y0) * this->Width;
  const std::size_t p1 = static_cast<std::size_t>(y1) * this->Width;
  const Target& out = this->Targets[0];
  for (std::size_t t = 1; t < this->Targets.size(); ++t)
  {
    const Target& g = this->Targets[t];
    std::size_t start = p0;
#if SL_RASTER_AVX2
    if (this->UseAvx512 && !out.Visibility)
    {
      start = MergeAvx512(out.Depth, out.Color, g.Depth, g.Color, p0, p1);
    }
#endif
    for (std::size_t i = start; i < p1; ++i)
    {
      if (g.Depth[i] <= out.Depth[i])
      {
        out.Depth[i] = g.Depth[i];
        std::memcpy(out.Color + 4 * i, g.Color + 4 * i, 4);
        if (out.Visibility)
        {
          out.Visibility[i] = g.Visibility[i];
          out.Bary[2 * i] = g.Bary[2 * i];
          out.Bary[2 * i + 1] = g.Bary[2 * i + 1];
        }
      }
    }
    if (out.Counter)
    {
      for (std::size_t i = p0; i < p1; ++i)
      {
        out.Counter[i] += g.Counter[i];
      }
    }
  }
}

void Rasterizer::Internals::DrawTriangle(int t, const SetupTriangle& tri)
{
  ThreadData& td = this->Threads[t];
  if (td.BoxX1 < td.BoxX0)
  {
    td.BoxX0 = tri.MinX;
    td.BoxY0 = tri.MinY;
    td.BoxX1 = tri.MaxX;
    td.BoxY1 = tri.MaxY;
  }
  else
  {
    td.BoxX0 = std::min(td.BoxX0, static_cast<int>(tri.MinX));
    td.BoxY0 = std::min(td.BoxY0, static_cast<int>(tri.MinY));
    td.BoxX1 = std::max(td.BoxX1, static_cast<int>(tri.MaxX));
    td.BoxY1 = std::max(td.BoxY1, static_cast<int>(tri.MaxY));
  }
  const bool phong = this->Shading == RasterShading::Phong;
  const bool flatTri = tri.Rgba[0] == tri.Rgba[1] && tri.Rgba[1] == tri.Rgba[2];
  const int mode = (phong && (tri.Extra & PhongFlag)) ? 2 : (flatTri ? 0 : 1);
  const int nt = this->RasterThreads, bh = this->RasterBandHeight;
  const int b1 = tri.MaxY / bh;
  for (int b = tri.MinY / bh + ((t - (tri.MinY / bh) % nt) + nt) % nt; b <= b1; b += nt)
  {
    const int ya = std::max(b * bh, static_cast<int>(tri.MinY));
    const int yb = std::min(b * bh + bh - 1, static_cast<int>(tri.MaxY));
    if (this->Counter)
    {
      if (mode == 0)
        this->RasterTriangle<0, true>(t, tri, ya, yb);
      else if (mode == 1)
        this->RasterTriangle<1, true>(t, tri, ya, yb);
      else
        this->RasterTriangle<2, true>(t, tri, ya, yb);
    }
    else
    {
      if (mode == 0)
        this->RasterTriangle<0, false>(t, tri, ya, yb);
      else if (mode == 1)
        this->RasterTriangle<1, false>(t, tri, ya, yb);
      else
        this->RasterTriangle<2, false>(t, tri, ya, yb);
    }
  }
}

void Rasterizer::Internals::ShadeBand(int band)
{
  const int y0 = band * this->BandHeight;
  const int y1 = std::min(this->Height, y0 + this->BandHeight);
  const std::size_t p0 = static_cast<std::size_t>(y0) * this->Width;
  const std::size_t p1 = static_cast<std::size_t>(y1) * this->Width;
  std::uint8_t* color = this->Image->Color.data();
  for (std::size_t i = p0; i < p1; ++i)
  {
    const std::uint32_t vis = this->Visibility[i];
    if (vis == 0)
    {
      continue;
    }
    const ThreadData& td = this->Threads[(vis >> LocalBits) - 1];
    const std::uint32_t local = vis & LocalMask;
    const PhongRecord& rec = td.Phong[local];
    const float b1 = this->Bary[2 * i], b2 = this->Bary[2 * i + 1];
    const float b0 = 1.0f - b1 - b2;
    float n[3], p[3];
    for (int j = 0; j < 3; ++j)
    {
      n[j] = b0 * rec.N[0][j] + b1 * rec.N[1][j] + b2 * rec.N[2][j];
      p[j] = b0 * rec.P[0][j] + b1 * rec.P[1][j] + b2 * rec.P[2][j];
    }
    const float l2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
    float il = l2 > 0 ? 1.0f / std::sqrt(l2) : 0.0f;
    // The raster pass left the interpolated base colour in the pixel; with a
    // colour table the interpolated coordinate picks the colour instead.
    std::uint32_t base;
    std::memcpy(&base, color + 4 * i, 4);
    const RasterMesh& mesh = this->Scene->Meshes[rec.Mesh & ~BackFlag];
    if (mesh.ColorTable && mesh.ColorTableSize > 0 && mesh.ColorCoordinates)
    {
      const float u = b0 * rec.U[0] + b1 * rec.U[1] + b2 * rec.U[2];
      const int n = mesh.ColorTableSize;
      int k = static_cast<int>(u * n);
      k = u < 0 ? 0 : (k >= n ? n - 1 : k);
      std::memcpy(&base, mesh.ColorTable + 4 * k, 4);
    }
    // Two-sided lighting: a back face (clockwise in the window) gets -n.
    if (rec.Mesh & BackFlag)
    {
      il = -il;
    }
    n[0] *= il;
    n[1] *= il;
    n[2] *= il;
    const std::uint32_t c =
      ShadePoint(this->LightingOf(rec.Mesh & ~BackFlag), this->Materials[rec.Mesh & ~BackFlag], n, p, base);
    std::memcpy(color + 4 * i, &c, 4);
  }
}

bool Rasterizer::Render(const RasterScene& scene, const RasterOptions& options, ImageRGBAZ& image,
  RasterStats* stats, std::string* error)
{
  const auto tStart = Clock::now();
  RasterStats st;
  Internals& I = *this->Impl;
  auto fail = [&](const char* msg) {
    if (error)
    {
      *error = msg;
    }
    return false;
  };
  if (scene.Width < 0 || scene.Height < 0)
  {
    return fail("negative image size");
  }
  if (scene.Width > RasterMaxViewport || scene.Height > RasterMaxViewport)
  {
    return fail("image larger than 16384 pixels on a side (fixed-point range)");
  }
  for (const RasterMesh& m : scene.Meshes)
  {
    if (m.NumberOfTriangles > 0 && (!m.Triangles || (!m.PointsFloat && !m.PointsDouble)))
    {
      return fail("a mesh has triangles but no points or indices");
    }
    st.TrianglesSubmitted += m.NumberOfTriangles;
  }
  image.Resize(scene.Width, scene.Height);
  if (scene.Width == 0 || scene.Height == 0)
  {
    st.TotalMs = Ms(tStart, Clock::now());
    if (stats)
    {
      *stats = st;
    }
    return true;
  }
  int nt = options.NumberOfThreads > 0 ? options.NumberOfThreads
                                       : static_cast<int>(std::thread::hardware_concurrency());
  nt = std::max(1, std::min(nt, MaxThreads));
  st.Threads = nt;
  I.Scene = &scene;
  I.Shading = options.Shading;
  I.Width = scene.Width;
  I.Height = scene.Height;
  I.BandHeight = std::max(1, options.BandHeight);
  I.NumBands = (scene.Height + I.BandHeight - 1) / I.BandHeight;
  I.Counter = options.CoverageCounter;
#if SL_RASTER_AVX2
  static const bool hasAvx2 = __builtin_cpu_supports("avx2");
  static const bool hasAvx512 = hasAvx2 && __builtin_cpu_supports("avx512f") &&
    __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512bw") &&
    __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("bmi2");
  I.UseAvx2 = options.Simd >= RasterSimd::AVX2 && hasAvx2;
  I.UseAvx512 = options.Simd >= RasterSimd::AVX512 && hasAvx512;
#else
  I.UseAvx2 = false;
  I.UseAvx512 = false;
#endif
  I.Image = &image;
  I.ChunkTest = options.ChunkDepthTest && I.UseAvx512;

  // ---- transform
  const auto t0 = Clock::now();
  const std::size_t nm = scene.Meshes.size();
  I.Frames.resize(nm);
  I.Materials.resize(nm);
  I.UseFlat.resize(nm);
  std::size_t nv = 0, ntri = 0;
  std::vector<VertexChunk> chunks;
  const std::size_t chunk = 16384;
  for (std::size_t m = 0; m < nm; ++m)
  {
    const RasterMesh& mesh = scene.Meshes[m];
    RasterMeshFrame& fr = I.Frames[m];
    PrepareMesh(mesh, scene.Camera, fr);
    const bool hiddenBack = fr.BackfacesHidden && options.CullHiddenBackfaces && !options.CoverageCounter &&
      !mesh.FrontfaceCulling && !mesh.BackfaceCulling;
    fr.CullBack = mesh.BackfaceCulling || hiddenBack;
    fr.CullFront = mesh.FrontfaceCulling;
    st.MeshesBackfacesHidden += hiddenBack && !fr.Rejected && mesh.NumberOfTriangles > 0;
    fr.VertexBase = nv;
    fr.TriangleBase = ntri;
    nv += mesh.NumberOfPoints;
    ntri += mesh.NumberOfTriangles;
    PrepareShadeMaterial(mesh, I.Materials[m]);
    I.UseFlat[m] = (options.Shading == RasterShading::Flat || !mesh.Normals) ? 1 : 0;
    if (fr.Rejected || mesh.NumberOfTriangles == 0)
    {
      continue;
    }
    for (std::size_t b = 0; b < mesh.NumberOfPoints; b += chunk)
    {
      chunks.push_back({ m, b, std::min(mesh.NumberOfPoints, b + chunk) });
    }
  }
  PrepareLighting(scene, I.Lighting);
  I.V.Resize(nv);
  // How setup + raster will be shared (see below), known already: the
  // per-chunk passes (ChunkOwner for bands; the depth spread and sort keys
  // for Sorted) then run as more tasks of the transform's threads.
  const std::size_t npix = static_cast<std::size_t>(scene.Width) * scene.Height;
  // a few thousand triangles per thread at least: each costs a buffer clear
  const int splits = static_cast<int>(std::max<std::size_t>(1,
    std::min<std::size_t>(static_cast<std::size_t>(nt), ntri / 4096)));
  const bool bandsPossible = splits > 1 && I.UseAvx512 && options.ThreadSplit != RasterOptions::Split::Ranges;
  const int bandHeight = 8 * ((scene.Height + 8 * splits - 1) / (8 * splits));
  const bool sortPossible = I.ChooseSorted(options);
  I.ChunkBlocks.clear();
  I.ChunkOwner.resize(nm);
  I.ChunkKeys.resize(nm);
  I.ChunkKeysReady = sortPossible;
  for (std::size_t m = 0; m < nm; ++m)
  {
    const RasterMesh& mesh = scene.Meshes[m];
    I.ChunkOwner[m].clear();
    if (!mesh.ChunkBounds || I.Frames[m].Rejected || !(bandsPossible || sortPossible))
    {
      continue;
    }
    const std::size_t nc = (mesh.NumberOfTriangles + RasterChunkTriangles - 1) / RasterChunkTriangles;
    if (bandsPossible)
    {
      I.ChunkOwner[m].resize(nc);
    }
    if (sortPossible && mesh.NumberOfTriangles > RasterChunkTriangles)
    {
      I.ChunkKeys[m].resize(nc);
    }
    for (std::size_t c = 0; c < nc; c += RasterChunkBlock)
    {
      Internals::ChunkBlock blk;
      blk.Mesh = m;
      blk.Begin = c;
      blk.End = std::min(nc, c + RasterChunkBlock);
      I.ChunkBlocks.push_back(blk);
    }
  }
  // Gouraud meshes lit per vertex: each block of vertices is lit as soon as
  // it is transformed, its eye positions, normals and base colours kept in
  // a small buffer in cache (nothing else reads them in such a frame:
  // the clipper's interpolated ones feed Phong and flat only), instead of
  // stored for the whole mesh and read back in a pass of its own (the
  // isosurface's 1.09M vertices: ~80 MB less memory traffic per frame)
  const bool gouraud = options.Shading == RasterShading::Gouraud;
  const int transformThreads = std::min<int>(nt, static_cast<int>(std::max<std::size_t>(1, chunks.size())));
  double shadeSum = 0; // ms, over the threads
  {
    // (~20 ns a chunk: with the vertex chunks, after them)
    std::atomic<std::size_t> next(0);
    std::mutex shadeLock;
    const std::size_t tasks = chunks.size() + I.ChunkBlocks.size();
    const bool parallel = scene.Camera.Parallel;
    I.Team.Run(transformThreads, [&](int) {
      constexpr std::size_t block = 1024;
      std::vector<float> ep, en;
      std::vector<std::uint32_t> rgba;
      double shadeMs = 0;
      for (std::size_t c; (c = next.fetch_add(1)) < tasks;)
      {
        if (c >= chunks.size())
        {
          Internals::ChunkBlock& blk = I.ChunkBlocks[c - chunks.size()];
          I.ChunkBlockPass(blk, bandsPossible, sortPossible &&
            scene.Meshes[blk.Mesh].NumberOfTriangles > RasterChunkTriangles, bandHeight);
          continue;
        }
        const VertexChunk& k = chunks[c];
        if (!gouraud || I.UseFlat[k.Mesh])
        {
          TransformVertices(scene.Meshes[k.Mesh], I.Frames[k.Mesh], scene.Width, scene.Height, k.Begin,
            k.End, I.V, I.UseAvx512);
          continue;
        }
        if (ep.empty())
        {
          ep.resize(3 * block);
          en.resize(3 * block);
          rgba.resize(block);
        }
        const RasterVertexScratch local{ ep.data(), en.data(), rgba.data() };
        const RasterShadeMaterial& mat = I.Materials[k.Mesh];
        const RasterLighting& lighting = I.LightingOf(k.Mesh);
        for (std::size_t b = k.Begin; b < k.End; b += block)
        {
          const std::size_t e = std::min(k.End, b + block);
          TransformVertices(
            scene.Meshes[k.Mesh], I.Frames[k.Mesh], scene.Width, scene.Height, b, e, I.V, I.UseAvx512, &local);
          const auto s0 = Clock::now();
          ShadeVertices(lighting, mat, parallel, ep.data(), en.data(), rgba.data(),
            &I.V.Lit[I.Frames[k.Mesh].VertexBase + b], e - b, I.UseAvx512);
          shadeMs += Ms(s0, Clock::now());
        }
      }
      std::lock_guard<std::mutex> lock(shadeLock);
      shadeSum += shadeMs;
    });
  }
  const auto t1 = Clock::now();
  // (the lighting done with the transform: its share of the stage)
  const double fusedShadeMs = std::min(Ms(t0, t1), shadeSum / transformThreads);
  st.TransformMs = Ms(t0, t1) - fusedShadeMs;

  // ---- flat meshes (AVX-512, not Phong): one lit colour per triangle, so
  // the batched setup draws them (same colours as EmitTriangle's)
  I.HaveFlatLit = false;
  if (I.UseAvx512 && options.Shading != RasterShading::Phong)
  {
    std::vector<VertexChunk> tchunks;
    for (std::size_t m = 0; m < nm; ++m)
    {
      if (I.UseFlat[m] && !I.Frames[m].Rejected)
      {
        for (std::size_t b = 0; b < scene.Meshes[m].NumberOfTriangles; b += chunk)
        {
          tchunks.push_back({ m, b, std::min(scene.Meshes[m].NumberOfTriangles, b + chunk) });
        }
      }
    }
    if (!tchunks.empty())
    {
      I.FlatLit.resize(ntri);
      std::atomic<std::size_t> next(0);
      I.Team.Run(std::min<int>(nt, static_cast<int>(tchunks.size())), [&](int) {
        std::vector<float> fn, fc;
        std::vector<std::uint32_t> fb;
        for (std::size_t c; (c = next.fetch_add(1)) < tchunks.size();)
        {
          const VertexChunk& k = tchunks[c];
          const RasterMesh& mesh = scene.Meshes[k.Mesh];
          const std::size_t vb = I.Frames[k.Mesh].VertexBase, n = k.End - k.Begin;
          fn.assign(3 * n, 0.0f);
          fc.assign(3 * n, 0.0f);
          fb.assign(n, 0u);
          for (std::size_t i = 0; i < n; ++i)
          {
            const std::uint32_t* ix = mesh.Triangles + 3 * (k.Begin + i);
            if (ix[0] >= mesh.NumberOfPoints || ix[1] >= mesh.NumberOfPoints || ix[2] >= mesh.NumberOfPoints)
            {
              continue; // culled, never drawn
            }
            const float* p[3];
            std::uint32_t rgba[3];
            for (int j = 0; j < 3; ++j)
            {
              p[j] = &I.V.EyePosition[3 * (vb + ix[j])];
              rgba[j] = I.V.Rgba[vb + ix[j]];
            }
            fb[i] = FlatInputs(p, rgba, &fn[3 * i], &fc[3 * i]);
          }
          ShadeVertices(I.LightingOf(k.Mesh), I.Materials[k.Mesh], true, fc.data(), fn.data(), fb.data(),
            &I.FlatLit[I.Frames[k.Mesh].TriangleBase + k.Begin], n, true);
        }
      });
      I.HaveFlatLit = true;
    }
  }
  const auto t2 = Clock::now();
  st.ShadeMs = fusedShadeMs + Ms(t1, t2);

  // ---- drawing order. Triangles last to first with a strict depth test
  // (GL_LESS) leave exactly what first to last with GL_LEQUAL leaves: in
  // both, a pixel keeps the last triangle (in submission order) of those of
  // its smallest fragment depth, with that depth. So the order nearer front
  // to back may be chosen (more of the HiZ test's hiding; same bytes).
  I.Reverse = options.DrawOrder == RasterOptions::Order::Reverse ||
    (options.DrawOrder == RasterOptions::Order::Auto && I.ChooseReverse(ntri));

  // ---- setup + raster, fused. Several threads: with AVX-512 (the
  // 16-triangle setup is cheap) each thread walks every triangle and draws
  // the rows of its band (RasterThreads, one band of RasterBandHeight rows,
  // a multiple of 8, per thread) into the image: the HiZ tiles see every
  // triangle in order, no buffer to clear or merge. Else each thread takes
  // a contiguous range of triangles into its own buffers, then merged (see
  // Targets). Both give what one thread gives.
  // Bands: per chunk with bounds (RasterMesh::ChunkBounds), the one thread
  // whose band holds all the rows it can draw (-1: several or not known):
  // ChunkOwner, computed with the transform (ChunkBlockPass)
  std::size_t ownedTriangles = 0;
  for (const Internals::ChunkBlock& blk : I.ChunkBlocks)
  {
    ownedTriangles += blk.Owned;
  }
  // Auto: bands when there are at most as many triangles as pixels, or when
  // at least half the triangles lie in chunks one band holds (the setup is
  // then mostly not duplicated: isosurface of 2.15M triangles, 1024^2, 2
  // threads, CPU ms 73-74 against ranges' 87-114 under load; bands also keep
  // one thread's HiZ hiding)
  const bool bands = bandsPossible &&
    (options.ThreadSplit == RasterOptions::Split::Bands || ntri <= npix || 2 * ownedTriangles >= ntri);
  if (!bands)
  {
    for (auto& own : I.ChunkOwner)
    {
      own.clear();
    }
  }
  I.RasterThreads = bands ? splits : 1;
  I.RasterBandHeight = bands ? bandHeight : std::max(1, scene.Height);
  I.Threads.resize(nt);
  // Sorted: chunks front to back (one thread or bands: every thread walks
  // the one sequence; not with triangle ranges, whose merge breaks ties by
  // thread). Where no fragment ties a stored depth every pixel holds its
  // unique nearest fragment, whatever the order; the kernels list the tied
  // pixels and FixTies draws them again in submission order (see below).
  I.Sorted = (splits == 1 || bands) && I.ChooseSorted(options);
  if (I.Sorted && options.DrawOrder == RasterOptions::Order::Auto &&
    !(I.ChunkDepthSpread() <= RasterSortedMaxSpread))
  {
    // chunks long in depth (isosurface rows seen along them): no depth
    // order to find, only the memory order to lose
    I.Sorted = false;
  }
  if (I.Sorted)
  {
    // Auto sorts only a sequence far from depth order (molecules in chain
    // order: |rho| ~0); one close to it (isosurface slabs seen along them)
    // keeps its memory order, forward or reverse: reading the chunks out of
    // order costs more than the few more hidden triangles gain
    const double rho = I.SortChunks(options.DrawOrder == RasterOptions::Order::Auto);
    if (options.DrawOrder == RasterOptions::Order::Auto && rho > RasterSortedMaxOrder)
    {
      I.Sorted = false;
    }
    else
    {
      I.Reverse = false;
    }
  }
  // the chunk depth test's footprints (ChunkWindowBox), once per frame
  I.ChunkFeet.resize(nm);
  std::size_t footChunks = 0;
  for (std::size_t m = 0; m < nm; ++m)
  {
    const RasterMesh& mesh = scene.Meshes[m];
    const bool use = I.Sorted && I.ChunkTest && m < I.ChunkOrder.size() && !I.ChunkOrder[m].empty();
    I.ChunkFeet[m].resize(use ? (mesh.NumberOfTriangles + RasterChunkTriangles - 1) / RasterChunkTriangles : 0);
    footChunks += I.ChunkFeet[m].size();
  }
  if (footChunks)
  {
    // (~10 ns a chunk: in parallel for many)
    const int parts = footChunks >= 8192 ? splits : 1;
    I.Team.Run(parts, [&](int t) { I.ChunkFootprints(t, parts); });
  }
  auto resetThreads = [&I]() {
    for (auto& td : I.Threads)
    {
      td.Count = 0;
      td.Phong.clear();
      td.Rejected = td.Clipped = td.Culled = td.Empty = td.Hidden = 0;
      td.ChunksSkipped = td.ChunkTrianglesSkipped = 0;
      td.MaybeFar = false;
      td.Ties.N = 0;
      td.Ties.Overflow = false;
      td.BoxX0 = td.BoxY0 = 0;
      td.BoxX1 = td.BoxY1 = -1;
    }
  };
  resetThreads();
  const bool phongFrame = options.Shading == RasterShading::Phong;
  if (phongFrame)
  {
    I.Visibility.resize(npix);
    I.Bary.resize(2 * npix);
  }
  I.Targets.assign(splits, Internals::Target());
  I.Extras.resize(splits);
  I.TileMax.resize(splits);
  I.TileDirty.resize(splits);
  I.TileDirtyList.resize(splits);
  for (int t = 0; t < splits; ++t)
  {
    Internals::Target& g = I.Targets[t];
    if (t == 0 || bands)
    {
      g.Color = image.Color.data();
      g.Depth = image.Depth.data();
      g.Visibility = phongFrame ? I.Visibility.data() : nullptr;
      g.Bary = phongFrame ? I.Bary.data() : nullptr;
      g.Counter = options.CoverageCounter;
      continue;
    }
    Internals::ExtraBuffers& x = I.Extras[t];
    x.Image.Resize(scene.Width, scene.Height);
    g.Color = x.Image.Color.data();
    g.Depth = x.Image.Depth.data();
    if (phongFrame)
    {
      x.Visibility.resize(npix);
      x.Bary.resize(2 * npix);
      g.Visibility = x.Visibility.data();
      g.Bary = x.Bary.data();
    }
    if (options.CoverageCounter)
    {
      x.Counter.resize(npix);
      g.Counter = x.Counter.data();
    }
  }
  auto tSetup = t2;
  if (options.MeasureSetup)
  {
    // the same setup once more, drawing nothing, to time it alone
    I.NoDraw = true;
    I.Team.Run(splits, [&](int t) {
      I.SetupRange(t, bands ? 0 : ntri * t / splits, bands ? ntri : ntri * (t + 1) / splits);
    });
    I.NoDraw = false;
    resetThreads();
    const auto tEnd = Clock::now();
    st.SetupMs = Ms(t2, tEnd);
    tSetup = tEnd;
  }
  auto draw = [&]() {
    if (I.UseAvx512)
    {
      // every HiZ tile array before any thread draws (with triangle ranges a
      // thread reads its neighbour's): depth 2 where the buffer starts at 2
      const std::size_t tiles = static_cast<std::size_t>(scene.Width / 8) * (scene.Height / 8);
      for (int t = 0; t < splits; ++t)
      {
        I.TileMax[t].assign(tiles, (t > 0 && !bands) || I.ClearsTo2() ? 2.0f : 1.0f);
      }
    }
    I.Team.Run(splits, [&](int t) {
      if (bands)
      {
        const int y0 = t * I.RasterBandHeight, y1 = std::min(scene.Height, (t + 1) * I.RasterBandHeight);
        I.ClearTarget(t, std::min(y0, y1), y1);
        I.SetupRange(t, 0, ntri);
        if (I.ClearsTo2())
        {
          I.FinishReverse(std::min(y0, y1), y1);
        }
      }
      else
      {
        I.ClearTarget(t, 0, scene.Height);
        I.SetupRange(t, ntri * t / splits, ntri * (t + 1) / splits);
        if (I.ClearsTo2() && splits == 1)
        {
          I.FinishReverse(0, scene.Height);
        }
      }
    });
    if (splits > 1 && !bands)
    {
      // (each range drawn in reverse with GL_LESS equals it drawn forward, so
      // the merge is the same either way)
      I.Team.Run(splits, [&](int t) {
        I.MergeRows(scene.Height * t / splits, scene.Height * (t + 1) / splits);
        if (I.Reverse)
        {
          I.FinishReverse(scene.Height * t / splits, scene.Height * (t + 1) / splits);
        }
      });
    }
  };
  draw();
  std::vector<std::uint32_t> ties;
  bool tieOverflow = false;
  for (int t = 0; I.Sorted && t < splits; ++t)
  {
    const TieList& tl = I.Threads[t].Ties;
    ties.insert(ties.end(), tl.Pixel, tl.Pixel + tl.N);
    tieOverflow = tieOverflow || tl.Overflow;
  }
  st.Sorted = I.Sorted;
  if (I.Sorted && !ties.empty() && !tieOverflow)
  {
    // a few ties: those pixels again, in submission order (FixTies)
    st.TiePixels = I.FixTies(ties);
  }
  else if (I.Sorted && tieOverflow)
  {
    // more tied pixels than the lists hold: the whole frame again in
    // submission order (or its exact reverse), as without Sorted
    I.Sorted = false;
    I.Reverse = options.DrawOrder == RasterOptions::Order::Auto && I.ChooseReverse(ntri);
    resetThreads();
    draw();
    st.Sorted = false;
    st.SortFallback = true;
  }
  st.Reversed = I.Reverse;
  const auto t4 = Clock::now();
  st.RasterMs = std::max(0.0, Ms(tSetup, t4) - st.SetupMs);
  // The bounds hint for the compositor: every pixel outside the union of
  // the drawn triangles' pixel boxes is still the clear value (RGBA 0,
  // depth 1); the deferred Phong pass only relights covered pixels.
  ImageBounds bounds;
  bounds.Known = true;
  for (int t = 0; t < splits; ++t)
  {
    const Internals::ThreadData& td = I.Threads[t];
    if (td.BoxX1 < td.BoxX0)
    {
      continue;
    }
    if (bounds.X1 <= bounds.X0)
    {
      bounds.X0 = td.BoxX0;
      bounds.Y0 = td.BoxY0;
      bounds.X1 = td.BoxX1 + 1;
      bounds.Y1 = td.BoxY1 + 1;
    }
    else
    {
      bounds.X0 = std::min(bounds.X0, td.BoxX0);
      bounds.Y0 = std::min(bounds.Y0, td.BoxY0);
      bounds.X1 = std::max(bounds.X1, td.BoxX1 + 1);
      bounds.Y1 = std::max(bounds.Y1, td.BoxY1 + 1);
    }
  }
  // each triangle was counted by one thread
  for (int t = 0; t < splits; ++t)
  {
    const Internals::ThreadData& td = I.Threads[t];
    st.TrianglesRejected += td.Rejected;
    st.TrianglesClipped += td.Clipped;
    st.TrianglesCulled += td.Culled;
    st.TrianglesEmpty += td.Empty;
    st.TrianglesRasterized += td.Count;
    st.TrianglesHidden += td.Hidden;
    st.ChunksSkipped += td.ChunksSkipped;
    st.ChunkTrianglesSkipped += td.ChunkTrianglesSkipped;
  }
  bool maybeFar = false;
  for (int t = 0; t < splits; ++t)
  {
    maybeFar = maybeFar || I.Threads[t].MaybeFar;
  }

  // ---- deferred per-pixel lighting (Phong)
  if (options.Shading == RasterShading::Phong)
  {
    std::atomic<int> next(0);
    I.Team.Run(std::min(nt, I.NumBands), [&](int) {
      for (int b; (b = next.fetch_add(1)) < I.NumBands;)
      {
        I.ShadeBand(b);
      }
    });
    st.ShadeMs += Ms(t4, Clock::now());
  }
  // The strong hint (ImageBounds::InsideCanonical): every inactive pixel
  // (depth >= 1) is (RGBA 0, 1.0). Pixels no fragment reached are; a
  // fragment's depth is clamped to [0, 1], so only one stored at exactly 1
  // (GL_LEQUAL over the clear, or GL_LESS over reverse's 2) breaks it. No
  // drawn triangle could store one (their depth bounds, maybeFar): set. Else
  // the rectangle is checked (rare: geometry at the far plane).
  bounds.InsideCanonical = !maybeFar || InactiveCanonical(image, bounds);
  image.Bounds = bounds;
  st.TotalMs = Ms(tStart, Clock::now()) - (options.MeasureSetup ? st.SetupMs : 0.0);
  I.Scene = nullptr;
  I.Image = nullptr;
  if (stats)
  {
    *stats = st;
  }
  return true;
}

} // namespace sortlast
