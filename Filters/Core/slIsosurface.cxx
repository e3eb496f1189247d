#include "slIsosurface.h"

#include "slMarchingCubesTable.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>
#include <mutex>
#include <thread>
#include <type_traits>

#if defined(__linux__)
#include <sys/mman.h>
#endif
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace sortlast
{
namespace
{

// Sample classes: 0 outside, 1 inside, 2 non-finite. An edge is crossed
// exactly when the xor of its two classes is 1.
enum : std::uint8_t
{
  Out = 0,
  In = 1,
  Bad = 2
};

// The iso value rounded once into the sample type, so that s >= Threshold
// holds exactly when (double)s >= iso (long double is exact for 64-bit ints).
template <typename T>
struct Threshold
{
  T Value{};
  bool NoneInside = false;
  bool AllInside = false;
  explicit Threshold(double iso)
  {
    if constexpr (std::is_floating_point<T>::value)
    {
      T v = static_cast<T>(iso);
      if (static_cast<double>(v) < iso)
        v = std::nextafter(v, std::numeric_limits<T>::infinity());
      this->Value = v;
    }
    else
    {
      const long double c = std::ceil(static_cast<long double>(iso));
      if (c > static_cast<long double>(std::numeric_limits<T>::max()))
        this->NoneInside = true;
      else if (c <= static_cast<long double>(std::numeric_limits<T>::lowest()))
        this->AllInside = true;
      else
        this->Value = static_cast<T>(c);
    }
  }
};

struct SliceClass
{
  std::vector<std::uint8_t> C; // nx * ny classes
  std::vector<int> Lo, Hi;     // per row: first / last i with C[i] != C[i+1]
  std::vector<std::uint8_t> RowBad;
  std::int64_t XYCrossings = 0;
};

struct Layout
{
  int N[3];         // region vertex counts
  int O[3];         // region origin in the block
  int D[3];         // block dims
  std::int64_t S[3]; // element strides in the block
  std::int64_t TS[3]; // tuple strides in the block
};

// Per-task scratch: two slices of classes and the edge ids of two slices and
// one layer (bytes, typed by the task). Kept in a small process-wide pool so
// that a re-execution (and every slab after the first) reuses warm memory
// instead of faulting in fresh pages: for small grids that was a visible part
// of the fixed cost. At most PoolKeepBytes stay pooled between runs.
struct Scratch
{
  SliceClass S[2];
  std::unique_ptr<unsigned char[]> Ids;
  std::size_t IdBytes = 0;
  std::vector<std::uint64_t> Masks; // pass 1 bit masks (one thread, float)
  std::size_t Bytes() const
  {
    return this->IdBytes + this->Masks.capacity() * 8 + 2 * (this->S[0].C.capacity() + this->S[0].Lo.capacity() * 2 * sizeof(int) +
                                 this->S[0].RowBad.capacity());
  }
  void* IdMemory(std::size_t bytes)
  {
    if (bytes > this->IdBytes)
    {
      this->Ids.reset(new unsigned char[bytes]);
      this->IdBytes = bytes;
    }
    return this->Ids.get();
  }
};

class ScratchPool
{
public:
  static ScratchPool& Get()
  {
    static ScratchPool pool;
    return pool;
  }
  std::unique_ptr<Scratch> Acquire()
  {
    {
      std::lock_guard<std::mutex> lock(this->M);
      if (!this->Free.empty())
      {
        std::unique_ptr<Scratch> s = std::move(this->Free.back());
        this->Free.pop_back();
        return s;
      }
    }
    return std::unique_ptr<Scratch>(new Scratch);
  }
  void Release(std::unique_ptr<Scratch> s)
  {
    std::lock_guard<std::mutex> lock(this->M);
    this->Free.push_back(std::move(s));
  }
  // End of a run: keep what fits in PoolKeepBytes, free the rest.
  void Trim()
  {
    constexpr std::size_t PoolKeepBytes = std::size_t(4) << 20;
    std::vector<std::unique_ptr<Scratch>> drop;
    {
      std::lock_guard<std::mutex> lock(this->M);
      std::size_t kept = 0;
      std::vector<std::unique_ptr<Scratch>> keep;
      for (auto& s : this->Free)
      {
        const std::size_t b = s->Bytes();
        if (kept + b <= PoolKeepBytes && keep.size() < 8)
        {
          kept += b;
          keep.push_back(std::move(s));
        }
        else
          drop.push_back(std::move(s));
      }
      this->Free.swap(keep);
    }
  }

private:
  std::mutex M;
  std::vector<std::unique_ptr<Scratch>> Free;
};

struct ScratchLease
{
  std::unique_ptr<Scratch> S;
  ScratchLease()
    : S(ScratchPool::Get().Acquire())
  {
  }
  ~ScratchLease() { ScratchPool::Get().Release(std::move(this->S)); }
  Scratch* operator->() { return this->S.get(); }
};

// Eight classes at a time (SWAR on 64-bit words): classes are 0..2, so the
// xor of two is 1 exactly for a crossed edge, and such bytes are counted or
// visited without widening them.
constexpr std::uint64_t ByteLsb = 0x0101010101010101ull;
inline std::uint64_t Load8(const std::uint8_t* p)
{
  std::uint64_t w;
  std::memcpy(&w, p, 8);
  return w;
}
// Bit 0 of each byte k set when byte k of x is exactly 1.
inline std::uint64_t CrossBits(std::uint64_t x)
{
  return x & ~(x >> 1) & ByteLsb;
}
// Edges between a[i] and b[i] for i in [s, e) that are crossed.
inline int CrossCount(const std::uint8_t* a, const std::uint8_t* b, int s, int e)
{
  int n = 0, i = s;
  for (; i + 8 <= e; i += 8)
    n += static_cast<int>((CrossBits(Load8(a + i) ^ Load8(b + i)) * ByteLsb) >> 56);
  for (; i < e; ++i)
    n += (a[i] ^ b[i]) == 1;
  return n;
}
// f(i) for every crossed edge between a[i] and b[i], i in [s, e), increasing.
template <typename F>
inline void ForCrossings(const std::uint8_t* a, const std::uint8_t* b, int s, int e, F&& f)
{
  int i = s;
  for (; i + 8 <= e; i += 8)
  {
    std::uint64_t m = CrossBits(Load8(a + i) ^ Load8(b + i));
    while (m)
    {
      f(i + (__builtin_ctzll(m) >> 3));
      m &= m - 1;
    }
  }
  for (; i < e; ++i)
    if ((a[i] ^ b[i]) == 1)
      f(i);
}

#if defined(__SSE2__)
// Classes of p[0 .. 16 floor(n / 16)) into c (SSE2 is part of x86-64, so no
// dispatch): 0 out, 1 in (v >= thr), 2 non-finite; bad |= any non-finite.
// Returns how many were done (the caller does the rest).
inline int ClassifyFloats(const float* p, int n, float thr, std::uint8_t* c, std::uint8_t& bad)
{
  const __m128 t = _mm_set1_ps(thr);
  const __m128i expMask = _mm_set1_epi32(0x7f800000);
  const __m128i one = _mm_set1_epi32(1);
  __m128i anyBad = _mm_setzero_si128();
  int i = 0;
  for (; i + 16 <= n; i += 16)
  {
    __m128i q[4];
    for (int k = 0; k < 4; ++k)
    {
      const __m128 v = _mm_loadu_ps(p + i + 4 * k);
      const __m128i b = _mm_cmpeq_epi32(_mm_and_si128(_mm_castps_si128(v), expMask), expMask);
      const __m128i in = _mm_castps_si128(_mm_cmpge_ps(v, t));
      anyBad = _mm_or_si128(anyBad, b);
      // in and not bad -> 1, bad -> 2
      q[k] = _mm_or_si128(_mm_and_si128(_mm_andnot_si128(b, in), one), _mm_and_si128(b, _mm_add_epi32(one, one)));
    }
    const __m128i lo = _mm_packs_epi32(q[0], q[1]);
    const __m128i hi = _mm_packs_epi32(q[2], q[3]);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(c + i), _mm_packus_epi16(lo, hi));
  }
  if (_mm_movemask_epi8(anyBad))
    bad = 1;
  return i;
}
#endif

// Population count without relying on the POPCNT instruction (not in baseline x86-64).
inline int Pop(std::uint64_t x)
{
  x = x - ((x >> 1) & 0x5555555555555555ull);
  x = (x & 0x3333333333333333ull) + ((x >> 2) & 0x3333333333333333ull);
  x = (x + (x >> 4)) & 0x0f0f0f0f0f0f0f0full;
  return static_cast<int>((x * ByteLsb) >> 56);
}

// One row of n floats as bit masks, 64 samples a word (bits past n zero):
// in = finite and v >= thr, bad = non-finite.
inline void MaskFloats(const float* p, int n, float thr, std::uint64_t* in, std::uint64_t* bad)
{
  int i = 0, w = 0;
#if defined(__SSE2__)
  const __m128 t = _mm_set1_ps(thr);
  const __m128i expMask = _mm_set1_epi32(0x7f800000);
  for (; i + 64 <= n; i += 64, ++w)
  {
    std::uint64_t mi = 0, mb = 0;
    for (int k = 0; k < 16; ++k)
    {
      const __m128 v = _mm_loadu_ps(p + i + 4 * k);
      const __m128 b =
        _mm_castsi128_ps(_mm_cmpeq_epi32(_mm_and_si128(_mm_castps_si128(v), expMask), expMask));
      const __m128 ge = _mm_cmpge_ps(v, t);
      mi |= static_cast<std::uint64_t>(_mm_movemask_ps(_mm_andnot_ps(b, ge))) << (4 * k);
      mb |= static_cast<std::uint64_t>(_mm_movemask_ps(b)) << (4 * k);
    }
    in[w] = mi;
    bad[w] = mb;
  }
#endif
  for (; i < n; i += 64, ++w)
  {
    std::uint64_t mi = 0, mb = 0;
    for (int q = 0; q < 64 && i + q < n; ++q)
    {
      const float v = p[i + q];
      std::uint32_t u;
      std::memcpy(&u, &v, 4);
      const bool b = (u & 0x7f800000u) == 0x7f800000u;
      mi |= static_cast<std::uint64_t>(!b && v >= thr) << q;
      mb |= static_cast<std::uint64_t>(b) << q;
    }
    in[w] = mi;
    bad[w] = mb;
  }
}

// Crossed edges along a row (x) and between two rows (y or z) of masks.
inline std::int64_t CrossRowX(const std::uint64_t* in, const std::uint64_t* bad, int words, int n)
{
  std::int64_t c = 0;
  for (int w = 0; w < words; ++w)
  {
    const std::uint64_t ni = w + 1 < words ? in[w + 1] & 1 : 0;
    const std::uint64_t nb = w + 1 < words ? bad[w + 1] & 1 : 0;
    std::uint64_t e = (in[w] ^ ((in[w] >> 1) | (ni << 63))) & ~(bad[w] | (bad[w] >> 1) | (nb << 63));
    const int edges = n - 1 - 64 * w; // edges starting in this word
    if (edges < 64)
      e &= edges > 0 ? (std::uint64_t(1) << edges) - 1 : 0;
    c += Pop(e);
  }
  return c;
}
inline std::int64_t CrossRows(const std::uint64_t* i0, const std::uint64_t* b0, const std::uint64_t* i1,
  const std::uint64_t* b1, int words)
{
  std::int64_t c = 0;
  for (int w = 0; w < words; ++w)
    c += Pop((i0[w] ^ i1[w]) & ~(b0[w] | b1[w]));
  return c;
}

// Vertex range [start, end) of rows r[0..n) worth visiting for edges between
// the rows (outside it every row is constant and all rows agree).
__attribute__((always_inline)) inline void VertexRange(const SliceClass* const* s, const int* rows, int n, int nx, int& start, int& end)
{
  int lo = nx, hi = -1;
  bool firstEq = true, lastEq = true;
  const std::uint8_t f = s[0]->C[static_cast<std::size_t>(rows[0]) * nx];
  const std::uint8_t l = s[0]->C[static_cast<std::size_t>(rows[0]) * nx + nx - 1];
  for (int r = 0; r < n; ++r)
  {
    const SliceClass& c = *s[r];
    lo = std::min(lo, c.Lo[rows[r]]);
    hi = std::max(hi, c.Hi[rows[r]]);
    firstEq = firstEq && c.C[static_cast<std::size_t>(rows[r]) * nx] == f;
    lastEq = lastEq && c.C[static_cast<std::size_t>(rows[r]) * nx + nx - 1] == l;
  }
  start = firstEq ? lo + 1 : 0;
  end = lastEq ? hi + 1 : nx;
}

template <typename T>
class Contourer
{
public:
  const T* Base; // sample (0,0,0) of the block, component applied
  Layout L;
  double Iso;
  Threshold<T> Th;
  const IsoGrid* Grid;
  const IsoOptions* Opt;
  double A[12];  // index -> world
  double NM[9];  // gradient index -> world (inverse transpose of A's 3x3)
  const MarchingCubesCase* Cases;
  std::uint8_t TriCount[256];

  Contourer(const T* base, const Layout& l, double iso, const IsoGrid& g, const IsoOptions& o)
    : Base(base)
    , L(l)
    , Iso(iso)
    , Th(iso)
    , Grid(&g)
    , Opt(&o)
  {
    std::copy(g.IndexToWorld, g.IndexToWorld + 12, this->A);
    const double* m = this->A;
    const double a = m[0], b = m[1], c = m[2], d = m[4], e = m[5], f = m[6], gg = m[8], h = m[9],
                 i = m[10];
    const double det = a * (e * i - f * h) - b * (d * i - f * gg) + c * (d * h - e * gg);
    const double inv = det != 0 ? 1.0 / det : 0.0;
    // Inverse transpose = cofactor matrix / det.
    this->NM[0] = (e * i - f * h) * inv;
    this->NM[1] = -(d * i - f * gg) * inv;
    this->NM[2] = (d * h - e * gg) * inv;
    this->NM[3] = -(b * i - c * h) * inv;
    this->NM[4] = (a * i - c * gg) * inv;
    this->NM[5] = -(a * h - b * gg) * inv;
    this->NM[6] = (b * f - c * e) * inv;
    this->NM[7] = -(a * f - c * d) * inv;
    this->NM[8] = (a * e - b * d) * inv;
    this->Cases = MarchingCubesCases();
    for (int k = 0; k < 256; ++k)
      this->TriCount[k] = this->Cases[k].NumberOfTriangles;
  }

  bool Trivial() const { return this->Th.NoneInside || this->Th.AllInside; }

  void InitSlice(SliceClass& s) const
  {
    const std::size_t n = static_cast<std::size_t>(this->L.N[0]) * this->L.N[1];
    s.C.resize(n);
    s.Lo.resize(this->L.N[1]);
    s.Hi.resize(this->L.N[1]);
    s.RowBad.resize(this->L.N[1]);
  }

  // Classes of region slice k, row bounds, and x/y crossings of the slice.
  void Classify(int k, SliceClass& s) const
  {
    const int nx = this->L.N[0], ny = this->L.N[1];
    const T thr = this->Th.Value;
    s.XYCrossings = 0;
    for (int j = 0; j < ny; ++j)
    {
      const T* p = this->Base + (this->L.O[2] + k) * this->L.S[2] + (this->L.O[1] + j) * this->L.S[1] +
        this->L.O[0] * this->L.S[0];
      std::uint8_t* c = s.C.data() + static_cast<std::size_t>(j) * nx;
      const std::int64_t sx = this->L.S[0];
      std::uint8_t bad = 0;
      if constexpr (std::is_floating_point<T>::value)
      {
        // Branch-free so that it vectorizes: non-finite = all exponent bits set.
        using U = typename std::conditional<sizeof(T) == 4, std::uint32_t, std::uint64_t>::type;
        constexpr U expMask = sizeof(T) == 4 ? U(0x7f800000u) : U(0x7ff0000000000000ull);
        auto one = [&](T v) {
          U u;
          std::memcpy(&u, &v, sizeof(T));
          const std::uint8_t b = (u & expMask) == expMask;
          const std::uint8_t in = v >= thr;
          bad |= b;
          return static_cast<std::uint8_t>((in & (b ^ 1)) | (b << 1));
        };
        if (sx == 1)
        {
          int i = 0;
#if defined(__SSE2__)
          if constexpr (sizeof(T) == 4)
            i = ClassifyFloats(reinterpret_cast<const float*>(p), nx, static_cast<float>(thr), c, bad);
#endif
          for (; i < nx; ++i)
            c[i] = one(p[i]);
        }
        else
          for (int i = 0; i < nx; ++i)
            c[i] = one(p[i * sx]);
      }
      else
      {
        if (sx == 1)
          for (int i = 0; i < nx; ++i)
            c[i] = static_cast<std::uint8_t>(p[i] >= thr);
        else
          for (int i = 0; i < nx; ++i)
            c[i] = static_cast<std::uint8_t>(p[i * sx] >= thr);
      }
      s.RowBad[j] = bad;
      // First and last i with c[i] != c[i + 1], eight at a time.
      const int ne = nx - 1; // x-edges of the row
      int lo = -1, i = 0;
      for (; i + 8 <= ne; i += 8)
      {
        const std::uint64_t x = Load8(c + i) ^ Load8(c + i + 1);
        if (x)
        {
          lo = i + (__builtin_ctzll(x) >> 3);
          break;
        }
      }
      for (; lo < 0 && i < ne; ++i)
        if (c[i] != c[i + 1])
          lo = i;
      if (lo < 0)
      {
        s.Lo[j] = nx - 1;
        s.Hi[j] = -1;
        continue;
      }
      int hi = -1, e = ne;
      for (; e - 8 >= lo; e -= 8)
      {
        const std::uint64_t x = Load8(c + e - 8) ^ Load8(c + e - 7);
        if (x)
        {
          hi = e - 8 + ((63 - __builtin_clzll(x)) >> 3);
          break;
        }
      }
      for (; hi < 0 && e > lo; --e)
        if (c[e - 1] != c[e])
          hi = e - 1;
      s.Lo[j] = lo;
      s.Hi[j] = hi;
      s.XYCrossings += CrossCount(c, c + 1, lo, hi + 1);
    }
    // y-edges inside the slice.
    for (int j = 0; j + 1 < ny; ++j)
    {
      const SliceClass* ss[2] = { &s, &s };
      const int rows[2] = { j, j + 1 };
      int a, b;
      VertexRange(ss, rows, 2, nx, a, b);
      const std::uint8_t* c0 = s.C.data() + static_cast<std::size_t>(j) * nx;
      s.XYCrossings += CrossCount(c0, c0 + nx, a, b);
    }
  }

  std::int64_t CountZ(const SliceClass& s0, const SliceClass& s1) const
  {
    const int nx = this->L.N[0], ny = this->L.N[1];
    std::int64_t n = 0;
    for (int j = 0; j < ny; ++j)
    {
      const SliceClass* ss[2] = { &s0, &s1 };
      const int rows[2] = { j, j };
      int a, b;
      VertexRange(ss, rows, 2, nx, a, b);
      n += CrossCount(
        s0.C.data() + static_cast<std::size_t>(j) * nx, s1.C.data() + static_cast<std::size_t>(j) * nx, a, b);
    }
    return n;
  }

  // Visits every cell of layer k (between slices s0 and s1) that makes
  // triangles: f(case, j, i).
  template <typename F>
  void ForCells(const SliceClass& s0, const SliceClass& s1, F&& f) const
  {
    for (int j = 0; j + 1 < this->L.N[1]; ++j)
      this->ForCellsRow(s0, s1, j, f);
  }

  // The cells of row j of the layer (between vertex rows j and j + 1).
  template <typename F>
  void ForCellsRow(const SliceClass& s0, const SliceClass& s1, int j, F& f) const
  {
    const int nx = this->L.N[0];
    {
      const SliceClass* ss[4] = { &s0, &s0, &s1, &s1 };
      const int rows[4] = { j, j + 1, j, j + 1 };
      int a, b;
      VertexRange(ss, rows, 4, nx, a, b);
      // Cells i with both corners in [a - 1, b]: i in [a - 1, b).
      const int cs = std::max(a - 1, 0), ce = std::min(b, nx - 1);
      if (cs >= ce)
        return;
      const std::size_t o0 = static_cast<std::size_t>(j) * nx;
      const std::uint8_t* r0 = s0.C.data() + o0;
      const std::uint8_t* r1 = r0 + nx;
      const std::uint8_t* r2 = s1.C.data() + o0;
      const std::uint8_t* r3 = r2 + nx;
      const bool bad = s0.RowBad[j] | s0.RowBad[j + 1] | s1.RowBad[j] | s1.RowBad[j + 1];
      if (!bad)
      {
        // Skip 8 uniform cells at a time (corners i .. i + 8 of the 4 rows
        // all 0 or all 1), else one cell with a sliding column code.
        auto load = [](const std::uint8_t* p) {
          std::uint64_t w;
          std::memcpy(&w, p, 8);
          return w;
        };
        constexpr std::uint64_t ones = 0x0101010101010101ull;
        int i = cs;
        while (i < ce)
        {
          if (i + 9 <= nx)
          {
            const std::uint64_t a0 = load(r0 + i), a1 = load(r1 + i), a2 = load(r2 + i), a3 = load(r3 + i);
            const std::uint64_t b0 = load(r0 + i + 1), b1 = load(r1 + i + 1), b2 = load(r2 + i + 1),
                                b3 = load(r3 + i + 1);
            const std::uint64_t any = a0 | a1 | a2 | a3 | b0 | b1 | b2 | b3;
            const std::uint64_t all = a0 & a1 & a2 & a3 & b0 & b1 & b2 & b3;
            if (any == 0 || all == ones)
            {
              i += 8;
              continue;
            }
          }
          const int stop = std::min(ce, i + 8);
          unsigned q = r0[i] | (r1[i] << 2) | (r2[i] << 4) | (r3[i] << 6);
          for (; i < stop; ++i)
          {
            const unsigned qn = r0[i + 1] | (r1[i + 1] << 2) | (r2[i + 1] << 4) | (r3[i + 1] << 6);
            const unsigned cas = q | (qn << 1);
            q = qn;
            if (cas == 0 || cas == 255)
              continue;
            f(cas, j, i);
          }
        }
      }
      else
      {
        for (int i = cs; i < ce; ++i)
        {
          const unsigned v[8] = { r0[i], r0[i + 1], r1[i], r1[i + 1], r2[i], r2[i + 1], r3[i],
            r3[i + 1] };
          unsigned any = 0, cas = 0;
          for (int c = 0; c < 8; ++c)
          {
            any |= v[c];
            cas |= (v[c] & 1u) << c;
          }
          if ((any & Bad) || cas == 0 || cas == 255)
            continue;
          f(cas, j, i);
        }
      }
    }
  }

  std::int64_t CountTriangles(const SliceClass& s0, const SliceClass& s1) const
  {
    std::int64_t n = 0;
    this->ForCells(s0, s1, [&](unsigned cas, int, int) { n += this->TriCount[cas]; });
    return n;
  }

  T At(int x, int y, int z) const
  {
    return this->Base[x * this->L.S[0] + y * this->L.S[1] + z * this->L.S[2]];
  }

  // Index-space gradient at block vertex (x, y, z), finite where possible.
  void Gradient(int x, int y, int z, double g[3]) const
  {
    if (x > 0 && y > 0 && z > 0 && x + 1 < this->L.D[0] && y + 1 < this->L.D[1] && z + 1 < this->L.D[2])
    {
      const std::int64_t sx = this->L.S[0], sy = this->L.S[1], sz = this->L.S[2];
      const T* c = this->Base + x * sx + y * sy + z * sz;
      g[0] = 0.5 * (static_cast<double>(c[sx]) - static_cast<double>(c[-sx]));
      g[1] = 0.5 * (static_cast<double>(c[sy]) - static_cast<double>(c[-sy]));
      g[2] = 0.5 * (static_cast<double>(c[sz]) - static_cast<double>(c[-sz]));
      if constexpr (!std::is_floating_point<T>::value)
        return;
      else if (std::isfinite(g[0] + g[1] + g[2]))
        return;
    }
    this->GradientSlow(x, y, z, g);
  }

  void GradientSlow(int x, int y, int z, double g[3]) const
  {
    const int p[3] = { x, y, z };
    const double s = static_cast<double>(this->At(x, y, z));
    for (int d = 0; d < 3; ++d)
    {
      int q[3] = { x, y, z };
      const bool hasM = p[d] > 0, hasP = p[d] + 1 < this->L.D[d];
      double m = 0, pl = 0;
      if (hasM)
      {
        q[d] = p[d] - 1;
        m = static_cast<double>(this->At(q[0], q[1], q[2]));
      }
      if (hasP)
      {
        q[d] = p[d] + 1;
        pl = static_cast<double>(this->At(q[0], q[1], q[2]));
      }
      double v;
      if (hasM && hasP)
        v = 0.5 * (pl - m);
      else if (hasP)
        v = pl - s;
      else if (hasM)
        v = s - m;
      else
        v = 0;
      if constexpr (std::is_floating_point<T>::value)
      {
        if (!std::isfinite(v))
        {
          const double fw = hasP ? pl - s : NAN, bw = hasM ? s - m : NAN;
          v = std::isfinite(fw) ? fw : (std::isfinite(bw) ? bw : 0.0);
        }
      }
      g[d] = v;
    }
  }

  // Writes point `id` on the edge from region vertex (i, j, k) along `axis`.
  template <int axis>
  void EmitPoint(
    const IsoBuffers& out, std::int64_t id, int i, int j, int k) const
  {
    const int x = this->L.O[0] + i, y = this->L.O[1] + j, z = this->L.O[2] + k;
    const std::int64_t off = x * this->L.S[0] + y * this->L.S[1] + z * this->L.S[2];
    const double s0 = static_cast<double>(this->Base[off]);
    const double s1 = static_cast<double>(this->Base[off + this->L.S[axis]]);
    double t = (this->Iso - s0) / (s1 - s0);
    t = std::min(std::max(t, IsoEdgeMargin), 1.0 - IsoEdgeMargin);
    double p[3] = { static_cast<double>(x + this->Grid->IndexOffset[0]),
      static_cast<double>(y + this->Grid->IndexOffset[1]), static_cast<double>(z + this->Grid->IndexOffset[2]) };
    p[axis] += t;
    const double* m = this->A;
    const double w0 = m[0] * p[0] + m[1] * p[1] + m[2] * p[2] + m[3];
    const double w1 = m[4] * p[0] + m[5] * p[1] + m[6] * p[2] + m[7];
    const double w2 = m[8] * p[0] + m[9] * p[1] + m[10] * p[2] + m[11];
    if (out.PointsD)
    {
      double* o = out.PointsD + 3 * id;
      o[0] = w0;
      o[1] = w1;
      o[2] = w2;
    }
    else
    {
      float* o = out.PointsF + 3 * id;
      o[0] = static_cast<float>(w0);
      o[1] = static_cast<float>(w1);
      o[2] = static_cast<float>(w2);
    }
    if (out.Normals)
    {
      double g0[3], g1[3];
      this->Gradient(x, y, z, g0);
      int q[3] = { x, y, z };
      q[axis] += 1;
      this->Gradient(q[0], q[1], q[2], g1);
      double g[3];
      for (int d = 0; d < 3; ++d)
        g[d] = g0[d] + t * (g1[d] - g0[d]);
      double n[3];
      const double* a = this->NM;
      for (int pass = 0; pass < 2; ++pass)
      {
        n[0] = -(a[0] * g[0] + a[1] * g[1] + a[2] * g[2]);
        n[1] = -(a[3] * g[0] + a[4] * g[1] + a[5] * g[2]);
        n[2] = -(a[6] * g[0] + a[7] * g[1] + a[8] * g[2]);
        const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        if (len > 0 && std::isfinite(len))
        {
          const double inv = 1.0 / len;
          n[0] *= inv;
          n[1] *= inv;
          n[2] *= inv;
          break;
        }
        // Degenerate gradient: fall back to the difference along the edge.
        g[0] = g[1] = g[2] = 0;
        g[axis] = s1 - s0;
        if (pass == 1)
          n[0] = n[1] = n[2] = 0;
      }
      float* o = out.Normals + 3 * id;
      o[0] = static_cast<float>(n[0]);
      o[1] = static_cast<float>(n[1]);
      o[2] = static_cast<float>(n[2]);
    }
    if (out.Edges)
    {
      IsoEdge& e = out.Edges[id];
      e.A = x * this->L.TS[0] + y * this->L.TS[1] + z * this->L.TS[2];
      e.B = e.A + this->L.TS[axis];
      e.T = t;
    }
  }

  // Ids (and, when Write, points) of the x- and y-edges of slice k, in the
  // fixed order: row j's x-edges, then the y-edges between rows j and j+1.
  template <bool Write, typename Id>
  void Edges(int k, const SliceClass& s, Id* xid, Id* yid, std::int64_t& next,
    const IsoBuffers& out) const
  {
    for (int j = 0; j < this->L.N[1]; ++j)
      this->EdgesRow<Write, Id>(k, j, s, xid, yid, next, out);
  }

  template <bool Write, typename Id>
  void EdgesRow(int k, int j, const SliceClass& s, Id* xid, Id* yid, std::int64_t& next,
    const IsoBuffers& out) const
  {
    const int nx = this->L.N[0], ny = this->L.N[1];
    const std::size_t o = static_cast<std::size_t>(j) * nx;
    const std::uint8_t* c = s.C.data() + o;
    ForCrossings(c, c + 1, s.Lo[j], s.Hi[j] + 1, [&](int i) {
      xid[o + i] = static_cast<Id>(next);
      if (Write)
        this->EmitPoint<0>(out, next, i, j, k);
      ++next;
    });
    if (j + 1 < ny)
    {
      const SliceClass* ss[2] = { &s, &s };
      const int rows[2] = { j, j + 1 };
      int a, b;
      VertexRange(ss, rows, 2, nx, a, b);
      ForCrossings(c, c + nx, a, b, [&](int i) {
        yid[o + i] = static_cast<Id>(next);
        if (Write)
          this->EmitPoint<1>(out, next, i, j, k);
        ++next;
      });
    }
  }

  // Ids and points of the z-edges from slice k to k + 1 on row j.
  template <typename Id>
  void ZEdgesRow(int k, int j, const SliceClass& s0, const SliceClass& s1, Id* zid,
    std::int64_t& next, const IsoBuffers& out) const
  {
    const int nx = this->L.N[0];
    const SliceClass* ss[2] = { &s0, &s1 };
    const int rows[2] = { j, j };
    int a, b;
    VertexRange(ss, rows, 2, nx, a, b);
    const std::size_t o = static_cast<std::size_t>(j) * nx;
    const std::uint8_t* c0 = s0.C.data() + o;
    const std::uint8_t* c1 = s1.C.data() + o;
    ForCrossings(c0, c1, a, b, [&](int i) {
      zid[o + i] = static_cast<Id>(next);
      this->EmitPoint<2>(out, next, i, j, k);
      ++next;
    });
  }

  // Pass 1 over slices [a, b): points owned (x/y-edges of those slices, z-edges
  // leaving them) and triangles of layers [a, min(b, nz - 1)).
  // countTriangles false: tris stays 0 (a sequential run writes triangles in
  // order and needs only a bound, 4 per point, so pass 1 skips the cell walk).
  void Count(int a, int b, std::int64_t& points, std::int64_t& tris, bool countTriangles) const
  {
    const int nz = this->L.N[2];
    if constexpr (std::is_same<T, float>::value)
      if (!countTriangles && this->L.S[0] == 1)
      {
        tris = 0;
        points = this->CountPointsMasks(a, b);
        return;
      }
    ScratchLease lease;
    SliceClass* s = lease->S;
    this->InitSlice(s[0]);
    this->InitSlice(s[1]);
    points = tris = 0;
    this->Classify(a, s[0]);
    points += s[0].XYCrossings;
    for (int k = a; k < b && k + 1 < nz; ++k)
    {
      SliceClass& c0 = s[(k - a) & 1];
      SliceClass& c1 = s[(k - a + 1) & 1];
      this->Classify(k + 1, c1);
      points += this->CountZ(c0, c1);
      if (countTriangles)
        tris += this->CountTriangles(c0, c1);
      if (k + 1 < b)
        points += c1.XYCrossings;
    }
  }

  // Points owned by slices [a, b) from bit masks (64 samples a word): the
  // pass-1 count when triangles need not be counted, floats contiguous in x.
  std::int64_t CountPointsMasks(int a, int b) const
  {
    const int nx = this->L.N[0], ny = this->L.N[1], nz = this->L.N[2];
    const int words = (nx + 63) / 64;
    const std::size_t sliceWords = static_cast<std::size_t>(words) * ny;
    ScratchLease lease;
    std::vector<std::uint64_t>& m = lease->Masks;
    if (m.size() < 4 * sliceWords)
      m.resize(4 * sliceWords);
    std::uint64_t* in[2] = { m.data(), m.data() + sliceWords };
    std::uint64_t* bad[2] = { m.data() + 2 * sliceWords, m.data() + 3 * sliceWords };
    const float thr = static_cast<float>(this->Th.Value);
    auto classify = [&](int k, int c) {
      std::int64_t xy = 0;
      for (int j = 0; j < ny; ++j)
      {
        const float* p = reinterpret_cast<const float*>(this->Base) + (this->L.O[2] + k) * this->L.S[2] +
          (this->L.O[1] + j) * this->L.S[1] + this->L.O[0];
        std::uint64_t* ri = in[c] + static_cast<std::size_t>(j) * words;
        std::uint64_t* rb = bad[c] + static_cast<std::size_t>(j) * words;
        MaskFloats(p, nx, thr, ri, rb);
        xy += CrossRowX(ri, rb, words, nx);
        if (j > 0)
          xy += CrossRows(ri - words, rb - words, ri, rb, words);
      }
      return xy;
    };
    std::int64_t points = classify(a, 0);
    for (int k = a; k < b && k + 1 < nz; ++k)
    {
      const int c = (k - a) & 1, d = c ^ 1;
      const std::int64_t xy = classify(k + 1, d);
      points += CrossRows(in[c], bad[c], in[d], bad[d], static_cast<int>(sliceWords));
      if (k + 1 < b)
        points += xy;
    }
    return points;
  }

  // Pass 2 over slices [a, b): writes points [p0, p1) and triangles from t0
  // up to tEnd. Returns false if the point count of pass 1 is not met (a bug).
  // Id: the point id type of the triangles written (and of the scratch ids).
  template <typename Id>
  bool Generate(int a, int b, std::int64_t p0, std::int64_t p1, std::int64_t t0, std::int64_t& tEnd,
    const IsoBuffers& out, Id* tout) const
  {
    const int nx = this->L.N[0], ny = this->L.N[1], nz = this->L.N[2];
    const std::size_t n = static_cast<std::size_t>(nx) * ny;
    ScratchLease lease;
    SliceClass* s = lease->S;
    this->InitSlice(s[0]);
    this->InitSlice(s[1]);
    // Ids: x and y of two slices, z of one layer.
    Id* idmem = static_cast<Id*>(lease->IdMemory(5 * n * sizeof(Id)));
    Id* xid[2] = { idmem, idmem + n };
    Id* yid[2] = { idmem + 2 * n, idmem + 3 * n };
    Id* zid = idmem + 4 * n;
    std::int64_t next = p0, tri = t0;
    this->Classify(a, s[0]);
    this->Edges<true, Id>(a, s[0], xid[0], yid[0], next, out);
    for (int k = a; k < b && k + 1 < nz; ++k)
    {
      const int c = (k - a) & 1, d = c ^ 1;
      this->Classify(k + 1, s[d]);
      // Block order: Z(k) then XY(k + 1). Both are made row by row, interleaved
      // with the cell rows they complete, so the ids read back are still in
      // cache; the XY ids start after all of Z(k) (counted first).
      std::int64_t zNext = next;
      const bool ownXY = k + 1 < b;
      std::int64_t xyNext = ownXY ? next + this->CountZ(s[c], s[d]) : p1;
      const Id* e[12] = { xid[c], xid[c] + nx, xid[d], xid[d] + nx, yid[c], yid[c] + 1,
        yid[d], yid[d] + 1, zid, zid + 1, zid + nx, zid + nx + 1 };
      const MarchingCubesCase* cases = this->Cases;
      auto emit = [&](unsigned cas, int j, int i) {
        const MarchingCubesCase& mc = cases[cas];
        const std::size_t o = static_cast<std::size_t>(j) * nx + i;
        Id* t = tout + 3 * tri;
        const int m = 3 * mc.NumberOfTriangles;
        for (int v = 0; v < m; ++v)
          t[v] = e[mc.Edges[v]][o];
        tri += mc.NumberOfTriangles;
      };
      for (int j = 0; j < ny; ++j)
      {
        this->ZEdgesRow(k, j, s[c], s[d], zid, zNext, out);
        if (ownXY)
          this->EdgesRow<true, Id>(k + 1, j, s[d], xid[d], yid[d], xyNext, out);
        else
          this->EdgesRow<false, Id>(k + 1, j, s[d], xid[d], yid[d], xyNext, out);
        if (j > 0)
          this->ForCellsRow(s[c], s[d], j - 1, emit);
      }
      next = ownXY ? xyNext : zNext;
    }
    tEnd = tri;
    return next == p1;
  }
};

void DefaultParallelFor(int threads, std::size_t n, const std::function<void(std::size_t, std::size_t)>& body)
{
  if (threads <= 1 || n <= 1)
  {
    body(0, n);
    return;
  }
  std::atomic<std::size_t> nextItem{ 0 };
  auto work = [&]() {
    for (std::size_t i; (i = nextItem.fetch_add(1)) < n;)
      body(i, i + 1);
  };
  const int t = static_cast<int>(std::min<std::size_t>(threads, n));
  std::vector<std::thread> pool;
  for (int i = 1; i < t; ++i)
    pool.emplace_back(work);
  work();
  for (auto& th : pool)
    th.join();
}

template <typename T>
IsoResult Run(const IsoGrid& grid, const Layout& layout, const std::vector<double>& values,
  const IsoOptions& opt, const IsoAllocate& allocate)
{
  struct TrimAtExit
  {
    ~TrimAtExit() { ScratchPool::Get().Trim(); }
  } trimAtExit;
  IsoResult result;
  const std::size_t nv = values.size();
  result.PointsPerValue.assign(nv, 0);
  result.TrianglesPerValue.assign(nv, 0);
  const T* base = static_cast<const T*>(grid.Samples) + grid.Component;
  std::vector<std::unique_ptr<Contourer<T>>> work(nv);
  for (std::size_t v = 0; v < nv; ++v)
    if (std::isfinite(values[v]))
    {
      work[v].reset(new Contourer<T>(base, layout, values[v], grid, opt));
      if (work[v]->Trivial())
        work[v].reset();
    }

  int threads = opt.NumberOfThreads > 0 ? opt.NumberOfThreads
                                        : static_cast<int>(std::thread::hardware_concurrency());
  threads = std::max(1, threads);
  const int nz = layout.N[2];
  const std::int64_t sliceVertices = static_cast<std::int64_t>(layout.N[0]) * layout.N[1];
  // Below this many samples per slab, a slab (and a thread) costs more than it
  // saves: its extra boundary slice, a task, a thread wake-up.
  const std::int64_t minSlabSamples = std::max<std::int64_t>(0, opt.MinSlabSamples);
  std::size_t active = 0;
  for (const auto& w : work)
    active += w ? 1 : 0;
  if (sliceVertices * nz * static_cast<std::int64_t>(active) < 2 * minSlabSamples)
    threads = 1;
  // Slabs: enough for the threads and for progress, few enough that the extra
  // boundary slice each slab classifies stays cheap.
  const int wanted = std::max(8, 4 * threads);
  const int minLen =
    static_cast<int>(std::min<std::int64_t>(nz, (minSlabSamples + sliceVertices - 1) / sliceVertices));
  const int slabLen = std::max(std::max(4, std::max(minLen, (nz + wanted - 1) / wanted)), 1);
  const int slabs = (nz + slabLen - 1) / slabLen;
  const std::size_t items = nv * static_cast<std::size_t>(slabs);
  std::vector<std::int64_t> pts(items + 1, 0), tris(items + 1, 0);
  // One thread: items run in order, so triangles are appended and pass 1
  // need not count them (the buffer gets the bound 4 x points instead).
  const bool sequential = threads == 1;

  auto parallel = [&](std::size_t n, const std::function<void(std::size_t, std::size_t)>& body) {
    if (threads == 1 || n == 1)
      body(0, n);
    else if (opt.ParallelFor)
      opt.ParallelFor(n, body);
    else
      DefaultParallelFor(threads, n, body);
  };
  // Runs f over all items in rounds, reporting progress between rounds.
  const std::size_t round = static_cast<std::size_t>(std::max(threads, 1)) * 2;
  auto rounds = [&](double p0, double p1, const std::function<void(std::size_t)>& f) -> bool {
    for (std::size_t r0 = 0; r0 < items; r0 += round)
    {
      const std::size_t r1 = std::min(items, r0 + round);
      parallel(r1 - r0, [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i)
          f(r0 + i);
      });
      if (opt.Progress && !opt.Progress(p0 + (p1 - p0) * static_cast<double>(r1) / items))
        return false;
    }
    return true;
  };

  if (!rounds(0.0, 0.3, [&](std::size_t it) {
        const std::size_t v = it / slabs;
        const int s = static_cast<int>(it % slabs);
        if (!work[v])
          return;
        work[v]->Count(s * slabLen, std::min(nz, (s + 1) * slabLen), pts[it + 1], tris[it + 1], !sequential);
      }))
  {
    result.Aborted = true;
    return result;
  }
  for (std::size_t it = 0; it < items; ++it)
  {
    result.PointsPerValue[it / slabs] += pts[it + 1];
    result.TrianglesPerValue[it / slabs] += tris[it + 1];
    pts[it + 1] += pts[it];
    tris[it + 1] += tris[it];
  }
  result.NumberOfPoints = pts[items];
  // Each triangle of a cell uses crossed edges of that cell (a loop of n
  // edges gives n - 2 triangles) and an edge is in at most 4 cells: fewer
  // than 4 triangles per point.
  const std::int64_t triCapacity = sequential ? 4 * result.NumberOfPoints : tris[items];
  result.NumberOfTriangles = sequential ? 0 : tris[items];
  if (sequential)
    std::fill(result.TrianglesPerValue.begin(), result.TrianglesPerValue.end(), 0);
  IsoBuffers out = allocate(result.NumberOfPoints, triCapacity);
  if (result.NumberOfPoints == 0)
  {
    result.NumberOfTriangles = 0; // no point, no triangle
    std::fill(result.TrianglesPerValue.begin(), result.TrianglesPerValue.end(), 0);
    return result;
  }
  if ((!out.PointsD && !out.PointsF) || (!out.Triangles && !out.Triangles32) ||
    (opt.ComputeNormals && !out.Normals) || (opt.RecordEdges && !out.Edges))
  {
    result.Ok = false;
    result.Error = "the allocator returned no buffer";
    return result;
  }
  const bool ids32 = !out.Triangles;
  if (ids32 && result.NumberOfPoints > IsoMaxPoints32)
  {
    result.Ok = false;
    result.Error = "32-bit triangles asked for more than 2^31 - 1 points";
    return result;
  }
  if (!opt.ComputeNormals)
    out.Normals = nullptr;
  if (!opt.RecordEdges)
    out.Edges = nullptr;
  std::atomic<bool> consistent{ true };
  std::int64_t appended = 0; // sequential: triangles written so far
  if (!rounds(0.3, 1.0, [&](std::size_t it) {
        const std::size_t v = it / slabs;
        const int s = static_cast<int>(it % slabs);
        if (!work[v])
          return;
        const int a = s * slabLen, b = std::min(nz, (s + 1) * slabLen);
        const std::int64_t t0 = sequential ? appended : tris[it];
        std::int64_t tEnd = t0;
        const bool ok = ids32
          ? work[v]->template Generate<std::int32_t>(a, b, pts[it], pts[it + 1], t0, tEnd, out, out.Triangles32)
          : work[v]->template Generate<std::int64_t>(a, b, pts[it], pts[it + 1], t0, tEnd, out, out.Triangles);
        if (sequential)
        {
          appended = tEnd;
          result.TrianglesPerValue[v] += tEnd - t0;
        }
        else if (tEnd != tris[it + 1])
          consistent = false;
        if (!ok)
          consistent = false;
      }))
  {
    result.Aborted = true;
    return result;
  }
  if (sequential)
  {
    result.NumberOfTriangles = appended;
    if (appended > triCapacity)
      consistent = false;
  }
  if (!consistent)
  {
    result.Ok = false;
    result.Error = "internal error: pass 2 did not meet the counts of pass 1";
  }
  return result;
}

} // namespace

IsoResult Isosurface(
  const IsoGrid& grid, const std::vector<double>& values, const IsoOptions& options, const IsoAllocate& allocate)
{
  IsoResult bad;
  bad.Ok = false;
  bad.PointsPerValue.assign(values.size(), 0);
  bad.TrianglesPerValue.assign(values.size(), 0);
  Layout l;
  std::int64_t total = 1;
  for (int d = 0; d < 3; ++d)
  {
    if (grid.Dims[d] < 0)
    {
      bad.Error = "negative grid dimension";
      return bad;
    }
    l.D[d] = grid.Dims[d];
    total *= grid.Dims[d];
  }
  if (grid.NumberOfComponents < 1 || grid.Component < 0 || grid.Component >= grid.NumberOfComponents)
  {
    bad.Error = "component out of range";
    return bad;
  }
  if (total > 0 && !grid.Samples)
  {
    bad.Error = "no samples";
    return bad;
  }
  bool empty = total == 0;
  for (int d = 0; d < 3 && !empty; ++d)
  {
    const int lo = grid.RegionMin[d];
    const int hi = grid.RegionMax[d] < 0 ? grid.Dims[d] - 1 : grid.RegionMax[d];
    if (lo < 0 || hi >= grid.Dims[d])
    {
      bad.Error = "region outside the block";
      return bad;
    }
    l.O[d] = lo;
    l.N[d] = hi - lo + 1;
    empty = empty || l.N[d] < 2;
  }
  for (double v : grid.IndexToWorld)
    if (!std::isfinite(v))
    {
      bad.Error = "IndexToWorld is not finite";
      return bad;
    }
  if (empty)
  {
    IsoResult r;
    r.PointsPerValue.assign(values.size(), 0);
    r.TrianglesPerValue.assign(values.size(), 0);
    allocate(0, 0);
    return r;
  }
  const std::int64_t nc = grid.NumberOfComponents;
  l.TS[0] = 1;
  l.TS[1] = l.D[0];
  l.TS[2] = static_cast<std::int64_t>(l.D[0]) * l.D[1];
  for (int d = 0; d < 3; ++d)
    l.S[d] = l.TS[d] * nc;

  switch (grid.Type)
  {
    case IsoScalarType::Char: return Run<char>(grid, l, values, options, allocate);
    case IsoScalarType::SignedChar: return Run<signed char>(grid, l, values, options, allocate);
    case IsoScalarType::UnsignedChar: return Run<unsigned char>(grid, l, values, options, allocate);
    case IsoScalarType::Short: return Run<short>(grid, l, values, options, allocate);
    case IsoScalarType::UnsignedShort: return Run<unsigned short>(grid, l, values, options, allocate);
    case IsoScalarType::Int: return Run<int>(grid, l, values, options, allocate);
    case IsoScalarType::UnsignedInt: return Run<unsigned int>(grid, l, values, options, allocate);
    case IsoScalarType::Long: return Run<long>(grid, l, values, options, allocate);
    case IsoScalarType::UnsignedLong: return Run<unsigned long>(grid, l, values, options, allocate);
    case IsoScalarType::LongLong: return Run<long long>(grid, l, values, options, allocate);
    case IsoScalarType::UnsignedLongLong:
      return Run<unsigned long long>(grid, l, values, options, allocate);
    case IsoScalarType::Float: return Run<float>(grid, l, values, options, allocate);
    case IsoScalarType::Double: return Run<double>(grid, l, values, options, allocate);
  }
  bad.Error = "unknown scalar type";
  return bad;
}

void* IsoAllocateOutput(std::size_t bytes)
{
  constexpr std::size_t huge = std::size_t(2) << 20;
  if (bytes < huge || !std::getenv("SORTLAST_HUGE_PAGES"))
    return std::malloc(bytes > 0 ? bytes : 1);
  const std::size_t rounded = (bytes + huge - 1) / huge * huge;
  void* p = std::aligned_alloc(huge, rounded);
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  if (p)
    madvise(p, rounded, MADV_HUGEPAGE);
#endif
  return p;
}

IsoMesh IsosurfaceMesh(const IsoGrid& grid, const std::vector<double>& values, const IsoOptions& options)
{
  IsoMesh m;
  IsoOptions o = options;
  o.DoublePoints = true;
  m.Result = Isosurface(grid, values, o, [&](std::int64_t np, std::int64_t nt) {
    // nt: a capacity; trimmed to the final count below.
    m.Points.resize(3 * np);
    m.Triangles.resize(3 * nt);
    if (o.ComputeNormals)
      m.Normals.resize(3 * np);
    if (o.RecordEdges)
      m.Edges.resize(np);
    IsoBuffers b;
    b.PointsD = m.Points.data();
    b.Normals = m.Normals.data();
    b.Triangles = m.Triangles.data();
    b.Edges = m.Edges.data();
    return b;
  });
  if (m.Result.Ok && !m.Result.Aborted)
    m.Triangles.resize(3 * m.Result.NumberOfTriangles);
  return m;
}

} // namespace sortlast
