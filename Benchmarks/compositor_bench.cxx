// Compositor benchmark driver (run by Benchmarks/compositor_benchmark.sh under
// mpirun): the same per-rank images composited by
//   - vtkSortLastCompositor: pairwise tree, binary swap, dynamic pairing, each
//     full and sparse;
//   - IceT as ParaView 5.11's vtkIceTCompositePass configures it (strategy
//     SEQUENTIAL for one tile, single-image strategy AUTOMATIC, RGBA_UBYTE +
//     FLOAT depth, COMPOSITE_ONE_BUFFER off, Z_BUFFER mode, FLOATING_VIEWPORT
//     on, per-rank bounds), through icetCompositeImage on pre-rendered buffers;
//   - the LIMIT for each of ours: the same bytes (the busiest rank's max of
//     sent / received) moved by a bare MPI_Sendrecv between rank pairs, all
//     pairs at once, plus one streaming 64-bit z-min over them; for sparse
//     rows without a hint also that plus the root's own 8 B/px pass (see
//     rootScratch below), a model of that mode's floor.
// Bytes and messages are counted for everyone the same way, by PMPI
// interposition of the MPI send calls made inside the timed call (point-to-
// point sends count their payload; a collective counts as one message of its
// send buffer, an approximation noted in the report). Our own statistics are
// printed too and must agree with the PMPI count.
//
// Scene: the project's demo molecule (sortlast::GenerateDemoAtoms, slab pieces
// per rank like a spatial decomposition), rotated, orthographic, atoms as
// spheres with exact depth. "molecular": the molecule fits in the middle of the
// view (most pixels background); "zoomed": it fills the whole view.
//
// Output: one JSON object per line on stdout from rank 0.
//   compositor_bench --size N --scene molecular|zoomed --frames F [--only METHOD[:full|:sparse|:sparse+hint|:sparse+canon|:sparse+bounded]] [--no-icet]
//   (--only / --no-icet are for profiling; the benchmark script runs everything)
#include "vtkMPICommunicator.h"
#include "vtkMPIController.h"
#include "vtkNew.h"
#include "vtkSortLastCompositor.h"

#include "slDemoScene.h"
#include "slImage.h"
#include "slZMerge.h"

#include <IceT.h>
#include <IceTMPI.h>
#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

// ---------------------------------------------------------------- PMPI counts
static bool g_counting = false;
static long long g_bytes = 0;
static long long g_msgs = 0;

static int CommRank(MPI_Comm comm)
{
  int r = 0;
  PMPI_Comm_rank(comm, &r);
  return r;
}

static void CountSend(int count, MPI_Datatype type)
{
  if (g_counting)
  {
    int s = 0;
    PMPI_Type_size(type, &s);
    g_bytes += static_cast<long long>(count) * s;
    g_msgs += 1;
  }
}

extern "C"
{
  int MPI_Send(const void* b, int c, MPI_Datatype t, int d, int tag, MPI_Comm comm)
  {
    CountSend(c, t);
    return PMPI_Send(b, c, t, d, tag, comm);
  }
  int MPI_Ssend(const void* b, int c, MPI_Datatype t, int d, int tag, MPI_Comm comm)
  {
    CountSend(c, t);
    return PMPI_Ssend(b, c, t, d, tag, comm);
  }
  int MPI_Isend(const void* b, int c, MPI_Datatype t, int d, int tag, MPI_Comm comm, MPI_Request* r)
  {
    CountSend(c, t);
    return PMPI_Isend(b, c, t, d, tag, comm, r);
  }
  int MPI_Sendrecv(const void* sb, int sc, MPI_Datatype st, int d, int stag, void* rb, int rc,
    MPI_Datatype rt, int s, int rtag, MPI_Comm comm, MPI_Status* status)
  {
    CountSend(sc, st);
    return PMPI_Sendrecv(sb, sc, st, d, stag, rb, rc, rt, s, rtag, comm, status);
  }
  int MPI_Allgather(const void* sb, int sc, MPI_Datatype st, void* rb, int rc, MPI_Datatype rt, MPI_Comm comm)
  {
    CountSend(sc, st);
    return PMPI_Allgather(sb, sc, st, rb, rc, rt, comm);
  }
  int MPI_Gather(const void* sb, int sc, MPI_Datatype st, void* rb, int rc, MPI_Datatype rt, int root, MPI_Comm comm)
  {
    if (CommRank(comm) != root) // the root's own part does not travel
    {
      CountSend(sc, st);
    }
    return PMPI_Gather(sb, sc, st, rb, rc, rt, root, comm);
  }
  int MPI_Alltoall(const void* sb, int sc, MPI_Datatype st, void* rb, int rc, MPI_Datatype rt, MPI_Comm comm)
  {
    CountSend(sc, st);
    return PMPI_Alltoall(sb, sc, st, rb, rc, rt, comm);
  }
  int MPI_Gatherv(const void* sb, int sc, MPI_Datatype st, void* rb, const int* rc, const int* displs,
    MPI_Datatype rt, int root, MPI_Comm comm)
  {
    if (CommRank(comm) != root) // the root's own part does not travel
    {
      CountSend(sc, st);
    }
    return PMPI_Gatherv(sb, sc, st, rb, rc, displs, rt, root, comm);
  }
  int MPI_Allgatherv(const void* sb, int sc, MPI_Datatype st, void* rb, const int* rc,
    const int* displs, MPI_Datatype rt, MPI_Comm comm)
  {
    CountSend(sc, st);
    return PMPI_Allgatherv(sb, sc, st, rb, rc, displs, rt, comm);
  }
  int MPI_Reduce(const void* sb, void* rb, int c, MPI_Datatype t, MPI_Op op, int root, MPI_Comm comm)
  {
    if (CommRank(comm) != root) // the root's own part does not travel
    {
      CountSend(c, t);
    }
    return PMPI_Reduce(sb, rb, c, t, op, root, comm);
  }
  int MPI_Issend(const void* b, int c, MPI_Datatype t, int d, int tag, MPI_Comm comm, MPI_Request* r)
  {
    CountSend(c, t);
    return PMPI_Issend(b, c, t, d, tag, comm, r);
  }
  int MPI_Rsend(const void* b, int c, MPI_Datatype t, int d, int tag, MPI_Comm comm)
  {
    CountSend(c, t);
    return PMPI_Rsend(b, c, t, d, tag, comm);
  }
  int MPI_Bsend(const void* b, int c, MPI_Datatype t, int d, int tag, MPI_Comm comm)
  {
    CountSend(c, t);
    return PMPI_Bsend(b, c, t, d, tag, comm);
  }
  int MPI_Bcast(void* b, int c, MPI_Datatype t, int root, MPI_Comm comm)
  {
    if (CommRank(comm) == root)
    {
      CountSend(c, t);
    }
    return PMPI_Bcast(b, c, t, root, comm);
  }
  int MPI_Allreduce(const void* sb, void* rb, int c, MPI_Datatype t, MPI_Op op, MPI_Comm comm)
  {
    CountSend(c, t);
    return PMPI_Allreduce(sb, rb, c, t, op, comm);
  }
}

// ---------------------------------------------------------------- the scene
namespace
{
using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b)
{
  return std::chrono::duration<double, std::milli>(b - a).count();
}

struct Bounds
{
  int X0, Y0, X1, Y1; // active pixel rectangle, half-open
};

Bounds RenderPiece(int size, bool zoomed, int rank, int P, sortlast::ImageRGBAZ& im)
{
  static sortlast::DemoAtoms atoms = sortlast::GenerateDemoAtoms(2232, 1, 0.3);
  const auto piece = sortlast::SelectPiece(atoms, rank, P);
  im.Resize(size, size);
  const std::uint8_t bg[4] = { 0, 0, 0, 0 };
  im.Clear(bg, 1.0f);
  // Bounds and centre of the whole molecule.
  double lo[3] = { 1e30, 1e30, 1e30 }, hi[3] = { -1e30, -1e30, -1e30 };
  for (std::size_t i = 0; i < atoms.Size(); ++i)
  {
    for (int k = 0; k < 3; ++k)
    {
      lo[k] = std::min(lo[k], atoms.Points[3 * i + k]);
      hi[k] = std::max(hi[k], atoms.Points[3 * i + k]);
    }
  }
  const double c[3] = { 0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2]) };
  const double extent = std::max({ hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2] }) + 4.0;
  // View: rotate 35 deg about y then 20 deg about x.
  const double ay = 35 * M_PI / 180, ax = 20 * M_PI / 180;
  const double pxPerA = (zoomed ? 1.25 : 0.45) * size / extent;
  const double zScale = 0.4 / extent;
  Bounds b{ size, size, 0, 0 };
  for (std::size_t idx : piece)
  {
    const double* p = &atoms.Points[3 * idx];
    double x = p[0] - c[0], y = p[1] - c[1], z = p[2] - c[2];
    double x1 = std::cos(ay) * x + std::sin(ay) * z, z1 = -std::sin(ay) * x + std::cos(ay) * z;
    double y2 = std::cos(ax) * y - std::sin(ax) * z1, z2 = std::sin(ax) * y + std::cos(ax) * z1;
    const double sx = 0.5 * size + x1 * pxPerA, sy = 0.5 * size + y2 * pxPerA;
    const double zc = 0.5 - z2 * zScale; // nearer = smaller depth
    const double r = atoms.Radius[idx] * pxPerA;
    const int e = atoms.AtomicNumber[idx];
    const std::uint8_t col[3] = { static_cast<std::uint8_t>(e == 8 ? 230 : e == 7 ? 60 : e == 16 ? 230 : e == 1 ? 235 : 120),
      static_cast<std::uint8_t>(e == 8 ? 40 : e == 7 ? 80 : e == 16 ? 200 : e == 1 ? 235 : 120),
      static_cast<std::uint8_t>(e == 8 ? 40 : e == 7 ? 230 : e == 16 ? 40 : e == 1 ? 235 : 120) };
    const int xa = std::max(0, static_cast<int>(std::floor(sx - r))), xb = std::min(size - 1, static_cast<int>(std::ceil(sx + r)));
    const int ya = std::max(0, static_cast<int>(std::floor(sy - r))), yb = std::min(size - 1, static_cast<int>(std::ceil(sy + r)));
    for (int py = ya; py <= yb; ++py)
    {
      for (int px = xa; px <= xb; ++px)
      {
        const double dx = px + 0.5 - sx, dy = py + 0.5 - sy, h2 = r * r - dx * dx - dy * dy;
        if (h2 < 0)
        {
          continue;
        }
        const double h = std::sqrt(h2);
        const float depth = static_cast<float>(zc - h / pxPerA * zScale);
        const std::size_t i = static_cast<std::size_t>(py) * size + px;
        if (!(depth < im.Depth[i]))
        {
          continue;
        }
        im.Depth[i] = depth;
        const double shade = 0.25 + 0.75 * h / r;
        for (int k = 0; k < 3; ++k)
        {
          im.Color[4 * i + k] = static_cast<std::uint8_t>(col[k] * shade);
        }
        im.Color[4 * i + 3] = 255;
        b.X0 = std::min(b.X0, px);
        b.X1 = std::max(b.X1, px + 1);
        b.Y0 = std::min(b.Y0, py);
        b.Y1 = std::max(b.Y1, py + 1);
      }
    }
  }
  return b;
}

std::uint64_t Hash(const sortlast::ImageRGBAZ& im)
{
  std::uint64_t h = 1469598103934665603ull;
  auto feed = [&h](const unsigned char* p, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i)
    {
      h = (h ^ p[i]) * 1099511628211ull;
    }
  };
  feed(im.Color.data(), im.Color.size());
  feed(reinterpret_cast<const unsigned char*>(im.Depth.data()), 4 * im.Depth.size());
  return h;
}

double Median(std::vector<double> v)
{
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : (v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]));
}

struct Sample
{
  double Ms;         // max over ranks of this frame's time
  long long Bytes;   // max over ranks, PMPI count
  long long Msgs;    // max over ranks
  long long TotalBytes;
};

// Every rank: one timed call; returns the cross-rank reduction.
template <typename F>
Sample Timed(F&& call)
{
  MPI_Barrier(MPI_COMM_WORLD);
  g_bytes = g_msgs = 0;
  g_counting = true;
  const auto t0 = Clock::now();
  call();
  const auto t1 = Clock::now();
  g_counting = false;
  double ms = Ms(t0, t1), maxMs = 0;
  long long v[2] = { g_bytes, g_msgs }, mx[2] = { 0, 0 }, tot = 0;
  PMPI_Allreduce(&ms, &maxMs, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  PMPI_Allreduce(v, mx, 2, MPI_LONG_LONG, MPI_MAX, MPI_COMM_WORLD);
  PMPI_Allreduce(&v[0], &tot, 1, MPI_LONG_LONG, MPI_SUM, MPI_COMM_WORLD);
  return Sample{ maxMs, mx[0], mx[1], tot };
}

void ZMin(std::uint64_t* dst, const std::uint64_t* src, std::size_t n)
{
  for (std::size_t i = 0; i < n; ++i)
  {
    dst[i] = src[i] < dst[i] ? src[i] : dst[i];
  }
}

} // namespace

int main(int argc, char* argv[])
{
  vtkNew<vtkMPIController> controller;
  controller->Initialize(&argc, &argv);
  vtkMultiProcessController::SetGlobalController(controller);
  const int rank = controller->GetLocalProcessId();
  const int P = controller->GetNumberOfProcesses();

  int size = 1024, frames = 5;
  std::string scene = "molecular";
  std::string only;  // --only NAME[:full|:sparse|:sparse+hint|:sparse+canon|:sparse+bounded]: one variant (for profiling)
  bool skipIceT = false;
  for (int i = 1; i < argc; ++i)
  {
    if (!std::strcmp(argv[i], "--no-icet"))
    {
      skipIceT = true;
      continue;
    }
    if (i + 1 >= argc)
      break;
    if (!std::strcmp(argv[i], "--only"))
      only = argv[++i];
    else
    if (!std::strcmp(argv[i], "--size"))
      size = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--frames"))
      frames = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--scene"))
      scene = argv[++i];
  }
  sortlast::ImageRGBAZ mine;
  const Bounds bounds = RenderPiece(size, scene == "zoomed", rank, P, mine);
  const long long N = static_cast<long long>(size) * size;
  long long activeLocal = static_cast<long long>(mine.CountActivePixels()), activeSum = 0;
  PMPI_Allreduce(&activeLocal, &activeSum, 1, MPI_LONG_LONG, MPI_SUM, MPI_COMM_WORLD);
  // The same image with the bounds hint a renderer can give (slImage.h
  // ImageBounds: the rectangle it drew into, cleared to the background
  // outside); the same rectangle IceT gets as this rank's bounds below.
  sortlast::ImageRGBAZ hinted = mine;
  hinted.Bounds.Known = true;
  hinted.Bounds.X0 = std::min(bounds.X0, bounds.X1);
  hinted.Bounds.Y0 = std::min(bounds.Y0, bounds.Y1);
  hinted.Bounds.X1 = bounds.X1;
  hinted.Bounds.Y1 = bounds.Y1;
  // The strong hint (ImageBounds::InsideCanonical): the inactive pixels
  // inside the rectangle are the clear value too. True of these images
  // (cleared, then only depths < 1 drawn): checked, not assumed.
  sortlast::ImageRGBAZ canonical = hinted;
  {
    sortlast::ImageRGBAZ check = mine;
    check.ComputeBounds(hinted.Bounds.ClearColor);
    canonical.Bounds.InsideCanonical = check.Bounds.Known;
    if (!check.Bounds.Known)
    {
      std::fprintf(stderr, "rank %d: image not canonical, sparse+canon runs with the weak hint\n", rank);
    }
  }

  // The root's own pass for sparse rows without a hint: under the present
  // result contract (every inactive pixel of rank 0's composite is the
  // background in memory) rank 0 must read every depth of its image and, at
  // each inactive pixel, read (or write) its colour: 8 bytes per pixel. Timed
  // as the compositor's own canonicalisation kernel over a canonical copy of
  // rank 0's image (read only: nothing to fix), beside the limit.
  sortlast::ImageRGBAZ rootCanonical = mine;
  const std::uint8_t rootBackground[4] = { 0, 0, 0, 0 };
  sortlast::CanonicalizeBackground(rootCanonical.Color.data(), rootCanonical.Depth.data(),
    rootCanonical.NumberOfPixels(), rootBackground);
  sortlast::ImageRGBAZ rootScratch = rootCanonical;
  sortlast::ImageRGBAZ scanCopy; // the depth scan's fresh copy of the input

  vtkNew<vtkSortLastCompositor> comp;
  std::uint64_t refHash = 0;
  sortlast::ImageRGBAZ ours; // rank 0: the composite of the first variant run
  const char* names[] = { "pairwise-tree", "binary-swap", "dynamic-pairing", "direct-send" };
  // Buffers for the limit.
  std::vector<std::uint64_t> sendBuf, recvBuf, dstBuf;

  for (int algorithm = 0; algorithm < 4; ++algorithm)
  {
    // full, sparse, sparse + bounds hint, sparse + strong (canonical) hint,
    // sparse without a hint with the bounded result (CompositeOptions::
    // BoundedResult: rank 0's composite carries its rectangle, the outside is
    // the background by definition)
    for (int mode = 0; mode < 5; ++mode)
    {
      const int sparse = mode > 0 ? 1 : 0;
      const bool hint = mode == 2 || mode == 3;
      const bool bounded = mode == 4;
      const char* modeName = mode == 0 ? "full"
        : mode == 1                    ? "sparse"
        : mode == 2                    ? "sparse+hint"
        : mode == 3                    ? "sparse+canon"
                                       : "sparse+bounded";
      if (!only.empty())
      {
        const std::string full = std::string(names[algorithm]) + ":" + modeName;
        if (only != names[algorithm] && only != full)
        {
          continue;
        }
      }
      const sortlast::ImageRGBAZ& source = mode == 3 ? canonical : hint ? hinted : mine;
      comp->SetAlgorithm(algorithm);
      comp->SetSparse(sparse != 0);
      comp->SetBoundedResult(bounded);
      // Warm-up frame: also gives the bytes the limit moves.
      sortlast::ImageRGBAZ im = source;
      bool ok = comp->Composite(im);
      long long ownSent = comp->GetBytesSent(), ownRecv = comp->GetBytesReceived();
      long long ownMax[2] = { 0, 0 }, ownV[2] = { ownSent, std::max(ownSent, ownRecv) };
      PMPI_Allreduce(ownV, ownMax, 2, MPI_LONG_LONG, MPI_MAX, MPI_COMM_WORLD);
      // The limit: the busiest rank's bytes (max of sent and received) moved
      // by one bare MPI_Sendrecv between pairs (r, r^1), all at once, plus a
      // streaming z-min over them. Sparse work cannot avoid reading each
      // depth buffer once to find the active pixels: that pass is timed too.
      // Frames interleave method / exchange / z-min / scan so that load
      // changes on the shared machine hit both sides of every ratio.
      const long long B = ownMax[1];
      const std::size_t words = static_cast<std::size_t>((B + 7) / 8);
      sendBuf.assign(words, 0x1234567890abcdefull ^ static_cast<std::uint64_t>(rank));
      recvBuf.assign(words, 0);
      dstBuf.assign(words, ~0ull);
      const int partner = rank ^ 1;
      std::vector<double> ms, xms, zms, sms, ratio, ratioScan, lims, limsScan, rms, ratioRoot, limsRoot;
      std::vector<double> stage[5];
      std::vector<double> x1ms, ratio1; // one-way exchange // this rank's own stage times per frame
      Sample last{};
      for (int f = 0; f < frames; ++f)
      {
        im = source; // copy outside the timed region
        last = Timed([&] { ok = comp->Composite(im) && ok; });
        stage[0].push_back(comp->GetCompositeTime());
        stage[1].push_back(comp->GetEncodeTime());
        stage[2].push_back(comp->GetCommunicateTime());
        stage[3].push_back(comp->GetMergeTime());
        stage[4].push_back(comp->GetCheckTime() + comp->GetLoadTime());
        Sample x = Timed([&] {
          if (partner < P)
          {
            PMPI_Sendrecv(sendBuf.data(), static_cast<int>(8 * words), MPI_BYTE, partner, 77,
              recvBuf.data(), static_cast<int>(8 * words), MPI_BYTE, partner, 77, MPI_COMM_WORLD,
              MPI_STATUS_IGNORE);
          }
        });
        Sample z = Timed([&] { ZMin(dstBuf.data(), recvBuf.data(), words); });
        // The same bytes one way only (odd rank -> even rank), the pattern of
        // a pairwise step: reported beside the two-way limit.
        Sample x1 = Timed([&] {
          if (partner < P && (rank & 1))
          {
            PMPI_Send(sendBuf.data(), static_cast<int>(8 * words), MPI_BYTE, partner, 78, MPI_COMM_WORLD);
          }
          else if (partner < P)
          {
            PMPI_Recv(recvBuf.data(), static_cast<int>(8 * words), MPI_BYTE, partner, 78, MPI_COMM_WORLD,
              MPI_STATUS_IGNORE);
          }
        });
        x1ms.push_back(x1.Ms);
        ratio1.push_back(last.Ms / std::max(1e-6, x1.Ms + z.Ms));
        double scan = 0;
        if (sparse)
        {
          // One read of the depth buffer at the machine's speed
          // (CountActivePixels: AVX-512 / AVX2 compare masks + popcount,
          // chosen at run time), over a fresh copy of the input made the way
          // each frame's is (outside the timing): the same cache state as
          // the compositor's input, not a buffer last touched long ago.
          scanCopy = source; // not im: it holds the composite, hashed below
          volatile std::size_t sink = 0;
          scan = Timed([&] { sink = scanCopy.CountActivePixels(); }).Ms;
          (void)sink;
        }
        if (mode == 1)
        {
          rootScratch = rootCanonical; // fresh, like the input (see above)
          const double root = Timed([&] {
            if (rank == 0)
            {
              sortlast::CanonicalizeBackground(rootScratch.Color.data(), rootScratch.Depth.data(),
                rootScratch.NumberOfPixels(), rootBackground);
            }
          }).Ms;
          rms.push_back(root);
          limsRoot.push_back(x.Ms + z.Ms + root);
          ratioRoot.push_back(last.Ms / std::max(1e-6, x.Ms + z.Ms + root));
        }
        ms.push_back(last.Ms);
        xms.push_back(x.Ms);
        zms.push_back(z.Ms);
        sms.push_back(scan);
        lims.push_back(x.Ms + z.Ms);
        limsScan.push_back(x.Ms + z.Ms + scan);
        ratio.push_back(last.Ms / std::max(1e-6, x.Ms + z.Ms));
        ratioScan.push_back(last.Ms / std::max(1e-6, x.Ms + z.Ms + scan));
      }
      if (std::getenv("SORTLAST_BENCH_DEBUG"))
      {
        std::fprintf(stderr,
          "rank %d %s %s: median over frames of own stages: total %.2f encode %.2f comm %.2f "
          "merge %.2f check+load %.2f ms (min total %.2f); last frame: sent %lld B in %d msgs, "
          "received %lld B\n",
          rank, names[algorithm], modeName, Median(stage[0]), Median(stage[1]), Median(stage[2]),
          Median(stage[3]), Median(stage[4]), *std::min_element(stage[0].begin(), stage[0].end()),
          static_cast<long long>(comp->GetBytesSent()), comp->GetMessagesSent(),
          static_cast<long long>(comp->GetBytesReceived()));
      }
      bool identical = true;
      if (rank == 0)
      {
        im.FillOutsideBounds(); // the bounded result, made real (outside the timed frames)
        const std::uint64_t h = Hash(im);
        if (ours.Depth.empty()) // the first variant run (pairwise full, or --only's first)
        {
          refHash = h;
          ours = im;
        }
        identical = h == refHash;
      }
      const double scanMs = Median(sms);
      const double limit = Median(xms) + Median(zms);
      if (rank == 0)
      {
        std::printf("{\"scene\": \"%s\", \"size\": %d, \"P\": %d, \"method\": \"%s\", \"sparse\": %s, \"bounds_hint\": %s, \"inside_canonical\": %s, \"bounded_result\": %s, "
                    "\"ms\": %.3f, \"ms_min\": %.3f, \"bytes_max_rank\": %lld, \"bytes_total\": %lld, "
                    "\"msgs_max_rank\": %lld, \"own_bytes_sent_max_rank\": %lld, \"limit_bytes\": %lld, "
                    "\"limit_exchange_ms\": %.3f, \"limit_oneway_exchange_ms\": %.3f, \"ratio_vs_oneway_limit\": %.3f, \"limit_zmin_ms\": %.3f, \"limit_ms\": %.3f, \"depth_scan_ms\": %.3f, "
                    "\"ratio_vs_limit\": %.3f, \"ratio_vs_limit_with_scan\": %.3f, "
                    "\"best_ratio_vs_limit\": %.3f, \"best_ratio_vs_limit_with_scan\": %.3f, "
                    "\"root_pass_ms\": %.3f, \"ratio_vs_limit_with_root_pass\": %.3f, \"best_ratio_vs_limit_with_root_pass\": %.3f, "
                    "\"identical_to_first\": %s, \"ok\": %s, \"rank_active_fraction_mean\": %.4f, "
                    "\"composite_active_fraction\": %.4f}\n",
          scene.c_str(), size, P, names[algorithm], sparse ? "true" : "false", hint ? "true" : "false",
          mode == 3 && source.Bounds.InsideCanonical ? "true" : "false", bounded ? "true" : "false", Median(ms),
          *std::min_element(ms.begin(), ms.end()), last.Bytes, last.TotalBytes, last.Msgs,
          ownMax[0], B, Median(xms), Median(x1ms), Median(ratio1), Median(zms), limit, scanMs, Median(ratio), Median(ratioScan),
          *std::min_element(ms.begin(), ms.end()) / std::max(1e-6, *std::min_element(lims.begin(), lims.end())),
          *std::min_element(ms.begin(), ms.end()) / std::max(1e-6, *std::min_element(limsScan.begin(), limsScan.end())),
          rms.empty() ? 0.0 : Median(rms), ratioRoot.empty() ? 0.0 : Median(ratioRoot),
          limsRoot.empty() ? 0.0
                           : *std::min_element(ms.begin(), ms.end()) /
              std::max(1e-6, *std::min_element(limsRoot.begin(), limsRoot.end())),
          identical ? "true" : "false",
          ok ? "true" : "false", static_cast<double>(activeSum) / static_cast<double>(N) / P,
          static_cast<double>(ours.CountActivePixels()) / static_cast<double>(N));
        std::fflush(stdout);
      }
    }
  }

  // IceT, configured like vtkIceTCompositePass for one tile.
  if (!skipIceT)
  {
    IceTCommunicator icomm = icetCreateMPICommunicator(MPI_COMM_WORLD);
    IceTContext ctx = icetCreateContext(icomm);
    (void)ctx;
    icetResetTiles();
    icetAddTile(0, 0, size, size, 0);
    icetPhysicalRenderSize(size, size);
    icetStrategy(ICET_STRATEGY_SEQUENTIAL);
    icetSingleImageStrategy(ICET_SINGLE_IMAGE_STRATEGY_AUTOMATIC);
    icetSetColorFormat(ICET_IMAGE_COLOR_RGBA_UBYTE);
    icetSetDepthFormat(ICET_IMAGE_DEPTH_FLOAT);
    icetDisable(ICET_COMPOSITE_ONE_BUFFER);
    icetCompositeMode(ICET_COMPOSITE_MODE_Z_BUFFER);
    icetEnable(ICET_FLOATING_VIEWPORT);
    icetDisable(ICET_ORDERED_COMPOSITE);
    icetDisable(ICET_RENDER_EMPTY_IMAGES);
    icetDataReplicationGroupColor(static_cast<IceTInt>(rank));
    // Bounds: this rank's active rectangle in normalised device coordinates
    // (identity matrices), what ParaView's projected data bounds give IceT.
    const double x0 = 2.0 * bounds.X0 / size - 1, x1 = 2.0 * bounds.X1 / size - 1;
    const double y0 = 2.0 * bounds.Y0 / size - 1, y1 = 2.0 * bounds.Y1 / size - 1;
    if (bounds.X1 > bounds.X0)
    {
      icetBoundingBoxd(x0, x1, y0, y1, -1, 1);
    }
    const IceTDouble identity[16] = { 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1 };
    const IceTFloat background[4] = { 0, 0, 0, 0 };
    IceTInt valid[4] = { 0, 0, 0, 0 };
    if (bounds.X1 > bounds.X0)
    {
      valid[0] = bounds.X0;
      valid[1] = bounds.Y0;
      valid[2] = bounds.X1 - bounds.X0;
      valid[3] = bounds.Y1 - bounds.Y0;
    }
    std::vector<double> ms;
    Sample last{};
    IceTImage result = icetImageNull();
    for (int f = 0; f <= frames; ++f)
    {
      last = Timed([&] {
        result = icetCompositeImage(mine.Color.data(), mine.Depth.data(), valid, identity, identity, background);
      });
      if (f > 0)
      {
        ms.push_back(last.Ms);
      }
    }
    IceTInt icetBytes = 0;
    icetGetIntegerv(ICET_BYTES_SENT, &icetBytes);
    if (std::getenv("SORTLAST_BENCH_DEBUG"))
    {
      std::fprintf(stderr, "rank %d: icet PMPI bytes %lld msgs %lld, ICET_BYTES_SENT %d\n", rank,
        g_bytes, g_msgs, static_cast<int>(icetBytes));
    }
    long long ib = icetBytes, ibMax = 0;
    PMPI_Allreduce(&ib, &ibMax, 1, MPI_LONG_LONG, MPI_MAX, MPI_COMM_WORLD);
    IceTInt strategy = 0;
    icetGetIntegerv(ICET_SINGLE_IMAGE_STRATEGY, &strategy);
    long long differing = -1;
    if (rank == 0 && !icetImageIsNull(result))
    {
      const IceTUByte* c = icetImageGetColorcub(result);
      const IceTFloat* z = icetImageGetDepthcf(result);
      differing = 0;
      for (long long i = 0; i < N; ++i)
      {
        const bool bgOurs = !(ours.Depth[static_cast<std::size_t>(i)] < 1.0f);
        const bool bgIceT = !(z[i] < 1.0f);
        if (bgOurs != bgIceT || (!bgOurs && (std::memcmp(c + 4 * i, &ours.Color[4 * i], 4) != 0 ||
                                               z[i] != ours.Depth[static_cast<std::size_t>(i)])))
        {
          ++differing;
        }
      }
    }
    if (rank == 0)
    {
      std::printf("{\"scene\": \"%s\", \"size\": %d, \"P\": %d, \"method\": \"icet\", \"sparse\": null, "
                  "\"ms\": %.3f, \"ms_min\": %.3f, \"bytes_max_rank\": %lld, \"bytes_total\": %lld, "
                  "\"msgs_max_rank\": %lld, \"icet_bytes_sent_max_rank\": %lld, "
                  "\"icet_single_image_strategy\": \"0x%x\", \"pixels_differing_from_ours\": %lld}\n",
        scene.c_str(), size, P, Median(ms), *std::min_element(ms.begin(), ms.end()), last.Bytes,
        last.TotalBytes, last.Msgs, ibMax, static_cast<unsigned>(strategy), differing);
      std::fflush(stdout);
    }
    icetDestroyContext(ctx);
  }
  controller->Finalize();
  return 0;
}
