#include "slMolecularSpheres.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <thread>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__linux__)
#include <sys/mman.h>
#include <unistd.h>
#endif

namespace sortlast
{
namespace
{
// Auto precision: double points when float rounding (|x| * 2^-24) could
// exceed this share of the smallest tessellation error bound.
constexpr double FloatRoundingShare = 0.05;

int ThreadCount(int requested, std::size_t work)
{
  int t = requested > 0 ? requested : int(std::thread::hardware_concurrency());
  t = std::max(1, std::min(t, 64));
  // Below ~64k output values a thread costs more than it saves.
  const std::size_t maxUseful = std::max<std::size_t>(1, work / 65536);
  return int(std::min<std::size_t>(std::size_t(t), maxUseful));
}

template <typename F>
void ParallelFor(std::size_t n, int threads, F&& fn)
{
  if (threads <= 1 || n < 2)
  {
    fn(std::size_t(0), n);
    return;
  }
  std::vector<std::thread> pool;
  const std::size_t chunk = (n + threads - 1) / threads;
  for (int t = 1; t < threads; ++t)
  {
    const std::size_t b = std::min(n, t * chunk), e = std::min(n, (t + 1) * chunk);
    if (b < e)
      pool.emplace_back([&fn, b, e]() { fn(b, e); });
  }
  fn(std::size_t(0), std::min(n, chunk));
  for (auto& th : pool)
    th.join();
}

// Staging batches of about this many points (~32 KiB of float points).
constexpr std::size_t BatchPoints = 2730;

// A growable buffer without value-initialisation.
template <typename T>
struct Buffer
{
  std::unique_ptr<T[]> Storage;
  T* Data = nullptr;
  std::size_t Capacity = 0;
  T* Grow(std::size_t n)
  {
    if (n > this->Capacity)
    {
      const std::size_t c = std::max(n, 2 * this->Capacity);
      std::unique_ptr<T[]> s(new T[c]);
      if (this->Data)
        std::memcpy(s.get(), this->Data, this->Capacity * sizeof(T));
      this->Storage = std::move(s);
      this->Data = this->Storage.get();
      this->Capacity = c;
    }
    return this->Data;
  }
};

// memcpy with non-temporal stores for the 16-byte aligned middle.
void StreamCopy(void* dst, const void* src, std::size_t bytes)
{
#if defined(__SSE2__)
  char* d = static_cast<char*>(dst);
  const char* s = static_cast<const char*>(src);
  std::size_t head = (16 - reinterpret_cast<std::uintptr_t>(d) % 16) % 16;
  head = std::min(head, bytes);
  std::memcpy(d, s, head);
  d += head;
  s += head;
  bytes -= head;
  const std::size_t n16 = bytes / 16;
  for (std::size_t i = 0; i < n16; ++i)
    _mm_stream_si128(reinterpret_cast<__m128i*>(d) + i,
      _mm_loadu_si128(reinterpret_cast<const __m128i*>(s) + i));
  std::memcpy(d + 16 * n16, s + 16 * n16, bytes - 16 * n16);
#else
  std::memcpy(dst, src, bytes);
#endif
}

void StreamFence()
{
#if defined(__SSE2__)
  _mm_sfence();
#endif
}

// Fresh output memory costs a page fault per 4 KiB page on first touch, the
// bound of this filter (measured here: ~0.7-2 GB/s of first-touched memory per
// process, whatever the thread count). MADV_POPULATE_WRITE (Linux 5.14) maps
// the whole range in one system call, about twice as fast as one fault per
// page; pages already mapped (reused heap memory) are skipped (mincore).
// Only the whole pages inside [p, p+bytes) are touched, so neighbouring
// ranges of other threads are never written; on failure (older kernels,
// other systems) the pages fault on first write as usual.
void PopulateForWrite(void* p, std::size_t bytes)
{
#if defined(__linux__)
#ifndef MADV_POPULATE_WRITE
#define MADV_POPULATE_WRITE 23
#endif
  static const std::uintptr_t page = std::uintptr_t(sysconf(_SC_PAGESIZE));
  if (!p || bytes < 4 * page)
    return;
  const std::uintptr_t b = (reinterpret_cast<std::uintptr_t>(p) + page - 1) / page * page;
  const std::uintptr_t e = (reinterpret_cast<std::uintptr_t>(p) + bytes) / page * page;
  if (e <= b)
    return;
  // Memory the allocator reused (freed heap pages) is mapped already, and
  // populating it again still walks every page (~0.2 us each here): mincore
  // (one byte per page, ~1000x cheaper) finds the runs that are not mapped.
  const std::size_t pages = (e - b) / page;
  std::vector<unsigned char> resident(pages);
  if (mincore(reinterpret_cast<void*>(b), e - b, resident.data()) != 0)
  {
    madvise(reinterpret_cast<void*>(b), e - b, MADV_POPULATE_WRITE);
    return;
  }
  for (std::size_t i = 0; i < pages;)
  {
    if (resident[i] & 1)
    {
      ++i;
      continue;
    }
    std::size_t j = i + 1;
    while (j < pages && !(resident[j] & 1))
      ++j;
    madvise(reinterpret_cast<void*>(b + i * page), (j - i) * page, MADV_POPULATE_WRITE);
    i = j;
  }
#else
  (void)p;
  (void)bytes;
#endif
}

bool Finite3(const double* p)
{
  return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
}

int ClampResolution(int r)
{
  return std::max(3, std::min(1024, r));
}

// Writes one open cylinder side from `s` to `e`: ring at s then ring at e,
// n points each, 2n outward triangles.
template <typename P, typename I>
void WriteHalfBond(const double s[3], const double e[3], double r, int n, const unsigned char* rgb,
  std::int64_t p0, std::int64_t t0, P* pts, float* nrm, unsigned char* col, I* conn)
{
  double d[3] = { e[0] - s[0], e[1] - s[1], e[2] - s[2] };
  const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  for (double& x : d)
    x /= len;
  // u perpendicular to d (crossed with the axis d is least aligned with), v = d x u.
  int k = 0;
  if (std::fabs(d[1]) < std::fabs(d[k]))
    k = 1;
  if (std::fabs(d[2]) < std::fabs(d[k]))
    k = 2;
  double ax[3] = { 0, 0, 0 };
  ax[k] = 1;
  double u[3] = { d[1] * ax[2] - d[2] * ax[1], d[2] * ax[0] - d[0] * ax[2],
    d[0] * ax[1] - d[1] * ax[0] };
  const double ul = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
  for (double& x : u)
    x /= ul;
  const double v[3] = { d[1] * u[2] - d[2] * u[1], d[2] * u[0] - d[0] * u[2],
    d[0] * u[1] - d[1] * u[0] };
  const double twoPi = 6.283185307179586476925;
  for (int i = 0; i < n; ++i)
  {
    const double a = twoPi * i / n;
    const double ca = std::cos(a), sa = std::sin(a);
    const double nv[3] = { ca * u[0] + sa * v[0], ca * u[1] + sa * v[1], ca * u[2] + sa * v[2] };
    for (int ring = 0; ring < 2; ++ring)
    {
      const double* c = ring ? e : s;
      const std::int64_t id = p0 + ring * n + i;
      for (int j = 0; j < 3; ++j)
        pts[3 * id + j] = static_cast<P>(c[j] + r * nv[j]);
      if (nrm)
        for (int j = 0; j < 3; ++j)
          nrm[3 * id + j] = static_cast<float>(nv[j]);
      if (col)
        for (int j = 0; j < 3; ++j)
          col[3 * id + j] = rgb[j];
    }
  }
  if (conn)
    for (int i = 0; i < n; ++i)
    {
      const int i1 = (i + 1) % n;
      I* t = conn + 3 * (t0 + 2 * i);
      const I s0 = I(p0 + i), s1 = I(p0 + i1), e0 = I(p0 + n + i), e1 = I(p0 + n + i1);
      t[0] = s0;
      t[1] = s1;
      t[2] = e1;
      t[3] = s0;
      t[4] = e1;
      t[5] = e0;
    }
}

template <typename P, typename I>
void Generate(const MolecularInput& in, const MolecularOptions& opt, const MolecularPlan& plan,
  P* pts, float* nrm, unsigned char* col, I* conn, I* offsets)
{
  std::vector<const UnitSphere*> unit(plan.LevelCount.size(), nullptr);
  for (std::size_t l = 0; l < plan.LevelCount.size(); ++l)
    if (plan.LevelCount[l])
      unit[l] = &GetSphereMesh(plan.Family, int(l));
  const int threads = ThreadCount(opt.NumberOfThreads, std::size_t(plan.NumberOfPoints) * 3);

  // Each thread builds a batch of consecutive atoms in small cache-resident
  // buffers, then streams the batch to the output (non-temporal stores: the
  // output is far bigger than the caches, and ordinary stores would first
  // read every destination line).
  ParallelFor(in.NumberOfAtoms, threads, [&](std::size_t b, std::size_t e) {
    if (opt.PopulateOutput)
    {
      const std::int64_t pb = plan.AtomPointOffset[b], pe = plan.AtomPointOffset[e];
      const std::int64_t tb = plan.AtomTriangleOffset[b], te = plan.AtomTriangleOffset[e];
      PopulateForWrite(pts + 3 * pb, std::size_t(3 * (pe - pb)) * sizeof(P));
      if (nrm)
        PopulateForWrite(nrm + 3 * pb, std::size_t(3 * (pe - pb)) * sizeof(float));
      if (col)
        PopulateForWrite(col + 3 * pb, std::size_t(3 * (pe - pb)));
      if (conn)
        PopulateForWrite(conn + 3 * tb, std::size_t(3 * (te - tb)) * sizeof(I));
    }
    Buffer<P> bp;
    Buffer<float> bn;
    Buffer<unsigned char> bc;
    Buffer<I> bt;
    std::size_t a = b;
    while (a < e)
    {
      const std::size_t first = a;
      std::size_t np = 0, nt = 0;
      while (a < e && (a == first || np < BatchPoints))
      {
        const int l = plan.AtomLevel[a];
        if (l >= 0)
        {
          const UnitSphere& s = *unit[l];
          const double* c = in.Points + 3 * a;
          const double r = in.Radius[a] * plan.VertexScale[l];
          const std::size_t sp = s.NumberOfPoints(), st = s.NumberOfTriangles();
          P* op = bp.Grow(3 * (np + sp)) + 3 * np;
          const double* u = s.Points.data();
          for (std::size_t i = 0; i < 3 * sp; i += 3)
          {
            op[i + 0] = static_cast<P>(c[0] + r * u[i + 0]);
            op[i + 1] = static_cast<P>(c[1] + r * u[i + 1]);
            op[i + 2] = static_cast<P>(c[2] + r * u[i + 2]);
          }
          if (nrm)
            std::memcpy(bn.Grow(3 * (np + sp)) + 3 * np, s.Normals.data(), 3 * sp * sizeof(float));
          if (col)
          {
            const unsigned char* rgb = in.Colors + 3 * a;
            unsigned char* o = bc.Grow(3 * (np + sp)) + 3 * np;
            for (std::size_t i = 0; i < 3 * sp; i += 3)
            {
              o[i] = rgb[0];
              o[i + 1] = rgb[1];
              o[i + 2] = rgb[2];
            }
          }
          if (conn)
          {
            const std::uint32_t* t = s.Triangles.data();
            I* o = bt.Grow(3 * (nt + st)) + 3 * nt;
            const I base = static_cast<I>(plan.AtomPointOffset[a]);
            for (std::size_t i = 0; i < 3 * st; ++i)
              o[i] = base + static_cast<I>(t[i]);
          }
          np += sp;
          nt += st;
        }
        ++a;
      }
      const std::int64_t p0 = plan.AtomPointOffset[first], t0 = plan.AtomTriangleOffset[first];
      StreamCopy(pts + 3 * p0, bp.Data, 3 * np * sizeof(P));
      if (nrm)
        StreamCopy(nrm + 3 * p0, bn.Data, 3 * np * sizeof(float));
      if (col)
        StreamCopy(col + 3 * p0, bc.Data, 3 * np);
      if (conn)
        StreamCopy(conn + 3 * t0, bt.Data, 3 * nt * sizeof(I));
    }
    StreamFence();
  });

  const int n = plan.BondResolution;
  ParallelFor(plan.KeptBonds.size(), threads, [&](std::size_t b, std::size_t e) {
    for (std::size_t k = b; k < e; ++k)
    {
      const std::int64_t bi = plan.KeptBonds[k];
      const std::int64_t i = in.Bonds[2 * bi], j = in.Bonds[2 * bi + 1];
      const double* ci = in.Points + 3 * i;
      const double* cj = in.Points + 3 * j;
      const double mid[3] = { 0.5 * (ci[0] + cj[0]), 0.5 * (ci[1] + cj[1]), 0.5 * (ci[2] + cj[2]) };
      const std::int64_t p0 = plan.SpherePoints + std::int64_t(k) * 4 * n;
      const std::int64_t t0 = plan.SphereTriangles + std::int64_t(k) * 4 * n;
      const unsigned char grey[3] = { 200, 200, 200 };
      const unsigned char* ri = in.Colors ? in.Colors + 3 * i : grey;
      const unsigned char* rj = in.Colors ? in.Colors + 3 * j : grey;
      WriteHalfBond(ci, mid, opt.BondRadius, n, ri, p0, t0, pts, nrm, col, conn);
      WriteHalfBond(cj, mid, opt.BondRadius, n, rj, p0 + 2 * n, t0 + 2 * n, pts, nrm, col, conn);
    }
  });

  if (offsets)
  {
    const std::size_t nt = std::size_t(plan.NumberOfTriangles);
    ParallelFor(nt + 1, threads, [&](std::size_t b, std::size_t e) {
      if (opt.PopulateOutput)
        PopulateForWrite(offsets + b, (e - b) * sizeof(I));
      constexpr std::size_t chunk = 4096;
      I buf[chunk];
      for (std::size_t t = b; t < e; t += chunk)
      {
        const std::size_t m = std::min(chunk, e - t);
        for (std::size_t i = 0; i < m; ++i)
          buf[i] = static_cast<I>(3 * (t + i));
        StreamCopy(offsets + t, buf, m * sizeof(I));
      }
      StreamFence();
    });
  }
}
}

std::size_t MolecularPlan::KeptAtoms() const
{
  std::size_t n = 0;
  for (std::size_t c : this->LevelCount)
    n += c;
  return n;
}

MolecularPlan PlanMolecularSpheres(const MolecularInput& in, const MolecularOptions& opt)
{
  MolecularPlan plan;
  const std::size_t n = in.NumberOfAtoms;
  plan.AtomLevel.assign(n, -1);
  plan.AtomPointOffset.assign(n + 1, 0);
  plan.AtomTriangleOffset.assign(n + 1, 0);
  const int maxLevel = std::max(0, std::min(MaxSphereLevel, opt.MaxLevel));
  const int fixed = std::max(0, std::min(MaxSphereLevel, opt.Level));
  plan.Family = opt.Mode == TessellationMode::FixedLevel ? SphereFamily::Icosphere : opt.Family;
  const SphereFamily family = plan.Family;
  const int maxIndex =
    opt.Mode == TessellationMode::FixedLevel ? fixed : MaxMeshIndex(family, maxLevel);
  plan.LevelCount.assign(std::size_t(maxIndex) + 1, 0);
  std::vector<std::int64_t> meshPoints(std::size_t(maxIndex) + 1), meshTriangles(meshPoints.size());
  for (int l = 0; l <= maxIndex; ++l)
  {
    meshPoints[l] = std::int64_t(MeshPoints(family, l));
    meshTriangles[l] = std::int64_t(MeshTriangles(family, l));
  }
  plan.VertexScale.assign(std::size_t(maxIndex) + 1, 1.0);
  double maxAbs = 0;
  double minBound = std::numeric_limits<double>::infinity();
  std::int64_t np = 0, nt = 0;
  for (std::size_t a = 0; a < n; ++a)
  {
    plan.AtomPointOffset[a] = np;
    plan.AtomTriangleOffset[a] = nt;
    const double r = in.Radius ? in.Radius[a] : std::numeric_limits<double>::quiet_NaN();
    const double* c = in.Points + 3 * a;
    if (!(r > 0) || !std::isfinite(r))
    {
      ++plan.SkippedRadius;
      continue;
    }
    if (!Finite3(c))
    {
      ++plan.SkippedPosition;
      continue;
    }
    int level = fixed;
    bool met = true;
    if (opt.Mode == TessellationMode::WorldTolerance)
      level = LevelForWorldTolerance(r, opt.WorldTolerance, maxLevel, &met, opt.Placement, family);
    else if (opt.Mode == TessellationMode::ScreenTolerance)
    {
      level = LevelForPixelTolerance(
        opt.Camera, c, r, opt.PixelTolerance, maxLevel, &met, opt.Placement, family);
      const double px = PixelErrorBound(opt.Camera, c, r, level, opt.Placement, family);
      if (std::isfinite(px))
        plan.MaxPixelError = std::max(plan.MaxPixelError, px);
    }
    plan.AtomsOverBound += !met;
    plan.AtomLevel[a] = std::int16_t(level);
    plan.LevelCount[level]++;
    const double err = r * SphereError(family, level, opt.Placement);
    plan.MaxWorldError = std::max(plan.MaxWorldError, err);
    minBound = std::min(minBound, err);
    maxAbs = std::max(maxAbs, std::max({ std::fabs(c[0]), std::fabs(c[1]), std::fabs(c[2]) }) + 1.5 * r);
    np += meshPoints[level];
    nt += meshTriangles[level];
  }
  for (std::size_t l = 0; l < plan.LevelCount.size(); ++l)
    if (plan.LevelCount[l])
      plan.VertexScale[l] = SphereVertexScale(family, int(l), opt.Placement);
  plan.AtomPointOffset[n] = np;
  plan.AtomTriangleOffset[n] = nt;
  plan.SpherePoints = np;
  plan.SphereTriangles = nt;

  if (opt.Bonds && in.Bonds && opt.BondRadius > 0 && std::isfinite(opt.BondRadius))
  {
    plan.BondResolution = ClampResolution(opt.BondResolution);
    for (std::size_t b = 0; b < in.NumberOfBonds; ++b)
    {
      const std::int64_t i = in.Bonds[2 * b], j = in.Bonds[2 * b + 1];
      const bool ok = i >= 0 && j >= 0 && std::size_t(i) < n && std::size_t(j) < n && i != j &&
        plan.AtomLevel[i] >= 0 && plan.AtomLevel[j] >= 0;
      if (ok)
      {
        const double* ci = in.Points + 3 * i;
        const double* cj = in.Points + 3 * j;
        if (ci[0] != cj[0] || ci[1] != cj[1] || ci[2] != cj[2])
        {
          plan.KeptBonds.push_back(std::int64_t(b));
          continue;
        }
      }
      ++plan.SkippedBonds;
    }
    if (!plan.KeptBonds.empty())
    {
      const double pi = 3.14159265358979323846;
      minBound = std::min(minBound, opt.BondRadius * (1 - std::cos(pi / plan.BondResolution)));
      maxAbs += opt.BondRadius;
    }
  }
  else if (opt.Bonds && in.Bonds)
    plan.SkippedBonds = in.NumberOfBonds;
  const std::int64_t bondItems = std::int64_t(plan.KeptBonds.size()) * 4 * plan.BondResolution;
  plan.NumberOfPoints = np + bondItems;
  plan.NumberOfTriangles = nt + bondItems;

  switch (opt.Precision)
  {
    case PointPrecision::Float:
      plan.DoublePoints = false;
      break;
    case PointPrecision::Double:
      plan.DoublePoints = true;
      break;
    default:
      plan.DoublePoints =
        std::isfinite(minBound) && maxAbs * std::ldexp(1.0, -24) > FloatRoundingShare * minBound;
  }
  return plan;
}

bool Fits32BitIds(const MolecularPlan& plan)
{
  const std::int64_t limit = std::numeric_limits<std::int32_t>::max();
  return plan.NumberOfPoints <= limit && 3 * plan.NumberOfTriangles <= limit;
}

void GenerateMolecularSpheres(const MolecularInput& in, const MolecularOptions& opt,
  const MolecularPlan& plan, const MolecularOutput& out)
{
  float* nrm = opt.Normals ? out.Normals : nullptr;
  unsigned char* col = (opt.Colors && in.Colors) ? out.Colors : nullptr;
  if (out.PointsD)
  {
    if (out.Connectivity32 || out.Offsets32)
      Generate<double, std::int32_t>(in, opt, plan, out.PointsD, nrm, col, out.Connectivity32, out.Offsets32);
    else
      Generate<double, std::int64_t>(in, opt, plan, out.PointsD, nrm, col, out.Connectivity64, out.Offsets64);
  }
  else if (out.PointsF)
  {
    if (out.Connectivity32 || out.Offsets32)
      Generate<float, std::int32_t>(in, opt, plan, out.PointsF, nrm, col, out.Connectivity32, out.Offsets32);
    else
      Generate<float, std::int64_t>(in, opt, plan, out.PointsF, nrm, col, out.Connectivity64, out.Offsets64);
  }
}

} // namespace sortlast
