// SortLast filters core: marching-cubes isosurfaces of a structured grid.
//
// What it does
// - Contours one component of a block of samples (x fastest, then y, z) of any
//   of the 13 C scalar types, at one or many iso values, into triangles. The
//   case table is our own (slMarchingCubesTable.h): ambiguous faces are always
//   split the same way from the face's own corner signs, so neighbouring cells
//   agree and a closed surface is watertight (every edge in exactly two
//   triangles).
// - Classification: a sample is inside when s >= iso (exact for every type:
//   the threshold is rounded to the sample type once). Non-finite samples
//   (NaN, +-Inf) are neither: a cell with one gives no triangle and an edge
//   with one gives no point.
// - Each crossed grid edge gets exactly one point, shared by all its cells, so
//   a piece has no duplicate points. The point is at t = (iso - s0)/(s1 - s0)
//   along the edge, clamped to [1/1024, 1 - 1/1024]: this is the "consistent
//   perturbation" of samples equal to iso (they count as inside, as iso +
//   epsilon, and their points stay 1/1024 of an edge away from the sample), so
//   an iso value equal to sample values gives no zero-area triangle and no two
//   points at one place. Cost: a vertex moves by at most spacing/1024.
// - Points are computed in double from block indices through IndexToWorld (a
//   3x4 affine map: origin, spacing and direction), so a grid at origin 1e7
//   with spacing 1e-2 keeps its surface when written as double points. Float
//   points are the caller's choice (IsoOptions::DoublePoints).
// - Optional normals: -gradient (central differences in the whole block, one-
//   sided at its border and next to non-finite samples), interpolated along
//   the edge, mapped to world space with the inverse transpose of
//   IndexToWorld, unit length. A piece that is given one ghost layer of
//   samples around its region computes exactly the normals of the serial run.
// - Optional edge records (sample indices + t) for the caller to interpolate
//   other point arrays.
// - Output is deterministic and independent of the number of threads: points
//   are numbered slice by slice, triangles layer by layer. Per iso value the
//   points and triangles are contiguous, in the order of `values`.
// - Triangle winding: right-hand normal toward decreasing scalar (like -grad,
//   and like VTK's contour filters).
//
// How: two passes over z-slabs, run in parallel through IsoOptions::ParallelFor
// (or std::thread). Pass 1 classifies the samples and counts points (and, on
// more than one thread, triangles) per slab; the caller's allocator is called
// once with the totals; pass 2 classifies again and writes points and
// triangles straight into the caller's buffers at the offsets of a prefix sum
// (one thread: appended in order). Scratch memory is a few slices per thread
// (one byte per sample and a 32- or 64-bit id per edge), pooled between runs
// up to 4 MiB. Classification and crossing counts run 8 to 16 samples at a
// time (SSE2, part of x86-64; plain C++ elsewhere).
//
// Not here: VTK, the trilinear interpolant's topology (MC33), point merging
// across pieces (pieces own disjoint cells; points on their shared plane are
// computed identically on both sides but stored once per piece).
#ifndef slIsosurface_h
#define slIsosurface_h

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace sortlast
{

enum class IsoScalarType
{
  Char,
  SignedChar,
  UnsignedChar,
  Short,
  UnsignedShort,
  Int,
  UnsignedInt,
  Long,
  UnsignedLong,
  LongLong,
  UnsignedLongLong,
  Float,
  Double
};

struct IsoGrid
{
  const void* Samples = nullptr;
  IsoScalarType Type = IsoScalarType::Float;
  int NumberOfComponents = 1; // tuples of this many values
  int Component = 0;          // the one contoured
  int Dims[3] = { 0, 0, 0 };  // samples in the block
  /// Vertex box (inclusive, block indices) whose cells are contoured; the rest
  /// of the block only feeds gradients. A negative RegionMax[d] means Dims[d]-1.
  int RegionMin[3] = { 0, 0, 0 };
  int RegionMax[3] = { -1, -1, -1 };
  /// world = M * (i + o0, j + o1, k + o2, 1), row major 3x4, (i, j, k) block
  /// indices, o = IndexOffset. Give pieces of one image the same M and their
  /// extent's start as offset: points on a shared plane are then bitwise equal.
  double IndexToWorld[12] = { 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0 };
  int IndexOffset[3] = { 0, 0, 0 };
};

/// Point p lies on the edge from sample A to sample B (tuple indices in the
/// block): p = A + T (B - A) for any point array of the block.
struct IsoEdge
{
  std::int64_t A, B;
  double T;
};

/// Where pass 2 writes. Exactly one of PointsF / PointsD (3 per point);
/// Normals (3 per point) when IsoOptions::ComputeNormals, Edges when
/// IsoOptions::RecordEdges; exactly one of Triangles / Triangles32 (3 point
/// ids each). Triangles32 (half the bytes, so half the fresh pages to fault
/// in) only when there are fewer than 2^31 points, else Ok = false.
struct IsoBuffers
{
  float* PointsF = nullptr;
  double* PointsD = nullptr;
  float* Normals = nullptr;
  std::int64_t* Triangles = nullptr;
  std::int32_t* Triangles32 = nullptr;
  IsoEdge* Edges = nullptr;
};

struct IsoOptions
{
  bool ComputeNormals = false;
  bool RecordEdges = false;
  bool DoublePoints = true;
  /// Threads for the built-in std::thread loop, and the parallelism the slab
  /// count is planned for. 0: std::thread::hardware_concurrency().
  int NumberOfThreads = 0;
  /// Smallest slab (samples per iso value): a smaller grid runs as fewer slabs
  /// and, below two slabs' worth, on the calling thread only (each slab
  /// classifies one extra slice, each task and thread wake-up has a fixed
  /// cost). 0: slabs of at least 4 slices, split for the threads however small.
  std::int64_t MinSlabSamples = std::int64_t(1) << 18;
  /// Optional: run body(b, e) over [0, n) split as it likes (e.g. vtkSMPTools).
  std::function<void(std::size_t n, const std::function<void(std::size_t, std::size_t)>& body)>
    ParallelFor;
  /// Optional: called on the calling thread with the fraction done (0..1);
  /// returning false aborts (the result says Aborted, buffers are partial).
  std::function<bool(double)> Progress;
};

/// Called once, after counting, with the exact number of points over all iso
/// values and a triangle capacity: the exact total when run on several
/// threads, else a bound (4 per point: a sequential run appends triangles in
/// order, so pass 1 skips counting them; pages of the buffer that are never
/// written cost nothing). IsoResult::NumberOfTriangles is the final count.
/// May return null pointers only when the point count is 0.
using IsoAllocate = std::function<IsoBuffers(std::int64_t points, std::int64_t triangles)>;

struct IsoResult
{
  bool Ok = true;
  bool Aborted = false;
  std::string Error;
  std::vector<std::int64_t> PointsPerValue; // in the order of the values
  std::vector<std::int64_t> TrianglesPerValue;
  std::int64_t NumberOfPoints = 0;
  std::int64_t NumberOfTriangles = 0;
};

/// Contours `grid` at every finite value of `values` (non-finite ones give
/// nothing). An empty grid, an empty region (fewer than 2 vertices along an
/// axis) or no crossing gives 0 points and 0 triangles, Ok. Bad arguments
/// (null samples, region outside the block, bad component) give Ok = false
/// and Error, without calling `allocate`.
IsoResult Isosurface(const IsoGrid& grid, const std::vector<double>& values, const IsoOptions& options,
  const IsoAllocate& allocate);

/// The same into vectors (points always double here), for tests and tools.
struct IsoMesh
{
  IsoResult Result;
  std::vector<double> Points;
  std::vector<float> Normals;
  std::vector<std::int64_t> Triangles;
  std::vector<IsoEdge> Edges;
};
IsoMesh IsosurfaceMesh(const IsoGrid& grid, const std::vector<double>& values, const IsoOptions& options);

/// An output buffer of `bytes` for IsoAllocate callbacks: plain malloc. Release with std::free. Null on failure. Transparent huge pages
/// are NOT asked for by default: measured here, madvise(MADV_HUGEPAGE) made
/// the first touch anywhere from 1.6x faster to 6x slower (direct compaction).
/// Environment SORTLAST_HUGE_PAGES set: 2 MiB aligned and advised to use them.
void* IsoAllocateOutput(std::size_t bytes);

/// Largest point count for which IsoBuffers::Triangles32 may be used.
constexpr std::int64_t IsoMaxPoints32 = 2147483647;

/// Smallest fraction of an edge between a point and either end of its edge.
constexpr double IsoEdgeMargin = 1.0 / 1024.0;

} // namespace sortlast

#endif
