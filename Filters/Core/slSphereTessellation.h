// SortLast filters core: the unit sphere as an icosphere, and how finely to
// tessellate a sphere for a given error bound.
//
// Level L is the icosahedron with every face split L times into four by its
// edge midpoints pushed out to the sphere: 20*4^L triangles, 10*4^L+2 points,
// closed, counter-clockwise seen from outside. Each level is built once (from
// the level below it) and cached for the life of the process; access is
// thread-safe. The points lie exactly on the unit sphere (to double rounding),
// so each point is also its exact unit normal.
//
// Error. Every triangle is flat with its corners on the unit sphere, so it
// lies inside the ball and its distance to the true sphere at a point p is
// 1 - |p|. The worst point is the point of the triangle closest to the centre:
// the foot of the perpendicular from the centre on the triangle's plane, which
// is the triangle's circumcentre (the corners are equidistant from the
// centre, so the foot is equidistant from the corners). If the triangle is
// not obtuse the circumcentre is inside it and the gap is 1 - h, h the
// distance of the plane from the centre, h^2 = 1 - rc^2 (rc the circumradius).
// If it is obtuse, the closest point is on the longest edge, whose closest
// point to the centre is its midpoint: the gap is 1 - cos(a/2) = the sagitta
// of that edge (a its angle). The level's error is the max over its triangles
// (computed when it is built), and scales with the radius R.
//
// Placement. Inscribed (the default): points on the sphere, the mesh inside
// it, error e (one-sided). Balanced: points at radius s = 2/(2-e), so the
// mesh straddles the sphere: |p| ranges over [s(1-e), s] (the largest |p| of a
// flat triangle is at a corner), and the max distance max(s-1, 1-s(1-e)) is
// smallest, e/(2-e), when both sides are equal: about half the inscribed error
// for the same triangles (the mesh pokes out of the true sphere by that much).
//
// Screen space. With a perspective camera of vertical view angle va and a
// viewport H pixels high, the focal length is f = H/(2 tan(va/2)) pixels and
// a sphere of radius R at distance d projects to R_px = R*f/d pixels. The
// level chosen for a pixel tolerance uses a bound, not that estimate: the
// projection (X/Z, Y/Z) stretches lengths by at most f*|q-eye|/Z(q)^2 at a
// point q of depth Z(q) (the largest singular value of its Jacobian), so over
// the ball of the atom (|q-eye| <= d+R, Z >= z-R) an error e in world units is
// at most e*f*(d+R)/(z-R)^2 pixels. That is the exact worst case, slightly
// above e*f/d on the view axis. Parallel projection: f/d becomes
// H/(2*ParallelScale), exactly.
//
// Geodesic frequencies (the finer family for the tolerance modes). Frequency
// n splits every icosahedron face into n^2 triangles: 20n^2 triangles, 10n^2+2
// points, so the tolerance modes step by (1+1/n)^2 instead of 4x. Edge points
// are equal-arc (slerp) points of the icosahedron's edges, shared by the two
// faces; a face's inner point with barycentric steps (k, i, j) towards (A, B,
// C) is the normalised sum of the three equal-arc constructions, one from
// each corner (from A: the arc between the points i+j steps along AB and AC,
// at j/(i+j) of it; likewise from B and C), so the point does not depend on
// which corner is called A. Its triangles are more nearly equal than the
// recursive midpoint icosphere's: error x triangles ~5.0-5.1 against
// ~5.7-5.8 (frequency 2^L has the icosphere level L's triangles and ~12% less
// error). The error is the same exact max over the triangles as above. A
// perfect equilateral tiling would give 8 pi / (3 sqrt 3) ~ 4.84 (circumradius
// rc^2 = 16 pi / (3 sqrt(3) T), error ~ rc^2 / 2): no inscribed mesh does
// much better than this family.
//
// Hulls (the coarse family, for few triangles). The convex hull of N points
// spread over the unit sphere, N = 4 .. MaxHullPoints: 2N-4 triangles, N
// points, so the counts step by 2 where the geodesic family jumps 20, 80,
// 180. The points: a spherical Fibonacci set, then a few dozen repulsion
// steps (force ~ 1/d^5), then a few dozen minimax steps that move every point
// 0.7 of the way to the centre of the smallest cap holding the circumcentres
// of its hull triangles (its Voronoi cell's corners; exact, over the pairs and
// triples of corners), which lowers the covering radius; the configuration
// with the smallest covering radius seen is kept. Deterministic, built once
// per process at first use (all N together, ~50 ms of CPU) and cached. The
// hull: an incremental convex hull (every point on the sphere is a hull
// vertex), checked closed, 2-manifold, outward and convex before use; an N
// that failed the check would be left out of the family (none does: tested). Its error is computed exactly from the mesh like
// every other mesh's (max over the triangles of TriangleSphereGap), not from
// the covering radius, though the two agree: 1 - cos(r) inscribed.
//
// Fewest triangles (SphereFamily::Fewest, the filter's default for the
// tolerance modes). Every hull, and geodesic frequencies 1..3, ordered by
// triangle count (ties: geodesic first), keeping only the meshes with less
// error than every mesh before them (the Pareto front), then the geodesic
// frequencies 4 .. 2^MaxLevel (their errors keep falling: tested). The error
// falls strictly along the index, so the first index meeting a tolerance is
// the fewest-triangle mesh of all these meeting it.
//
// Not here: anything VTK, UV spheres, adaptive (non-uniform) subdivision.
#ifndef slSphereTessellation_h
#define slSphereTessellation_h

#include <cstddef>
#include <cstdint>
#include <vector>

namespace sortlast
{

/// Highest level built: 20*4^8 = 1,310,720 triangles per sphere.
constexpr int MaxSphereLevel = 8;
/// Highest geodesic frequency: 2^MaxSphereLevel (the same triangles).
constexpr int MaxGeodesicFrequency = 1 << MaxSphereLevel;
/// Point counts of the hull family: 2N-4 triangles.
constexpr int MinHullPoints = 4;
constexpr int MaxHullPoints = 64;

/// Which meshes the tolerance modes choose from: the icosphere levels (4x
/// steps) or the geodesic frequencies 1..2^MaxLevel (fine steps, less error
/// per triangle), or the fewest-triangle front of hulls and geodesic
/// frequencies (above). A mesh "index" is a level, a frequency, or a position
/// in that front.
enum class SphereFamily
{
  Icosphere = 0,
  Geodesic = 1,
  Fewest = 2
};

struct UnitSphere
{
  int Level = 0;     // icosphere level (Icosphere family), or -1
  int Frequency = 0; // geodesic frequency (Geodesic family), or 0
  int HullPoints = 0; // hull of that many spread points, or 0
  std::vector<double> Points;           // 3 per point, |p| = 1: also the exact normal
  std::vector<float> Normals;           // the same, rounded to float
  std::vector<std::uint32_t> Triangles; // 3 point ids per triangle, outward (CCW)
  double MaxError = 0;                  // max over the triangles of TriangleSphereGap
  std::size_t NumberOfPoints() const { return this->Points.size() / 3; }
  std::size_t NumberOfTriangles() const { return this->Triangles.size() / 3; }
};

/// The cached icosphere of `level` (clamped to [0, MaxSphereLevel]).
const UnitSphere& GetUnitIcosphere(int level);

/// Max distance from the unit sphere of the triangle (a, b, c) whose corners
/// are on the unit sphere: the closed form above (circumcentre or longest
/// edge's midpoint). For radius R multiply by R.
double TriangleSphereGap(const double a[3], const double b[3], const double c[3]);

/// Error of level `level` for the unit sphere (GetUnitIcosphere(level).MaxError).
double IcosphereError(int level);

/// The cached geodesic sphere of `frequency` (clamped to [1, MaxGeodesicFrequency]).
const UnitSphere& GetGeodesicSphere(int frequency);

/// The cached hull of `points` spread points (clamped to [MinHullPoints,
/// MaxHullPoints]), or nullptr if its construction failed the check.
const UnitSphere* GetHullSphere(int points);

/// The convex hull of n points on the unit sphere (3 doubles each, unit
/// length): 2n-4 outward (counter-clockwise from outside) triangles, every
/// point a vertex. False (and no triangles) if the points are degenerate
/// (fewer than 4, all on one plane, duplicates, a point inside the hull of
/// the others, four or more points on one plane of a face: cospherical ties
/// such as the cube's squares, within 1e-13) or the result fails the closed /
/// manifold / outward / convex check. O(n^2) time, O(n^2) memory.
bool SphereConvexHull(const double* points, int n, std::vector<std::uint32_t>& triangles);

/// The mesh `index` of a family: a level (Icosphere), a frequency
/// (Geodesic), or a position in the fewest-triangle front (Fewest).
const UnitSphere& GetSphereMesh(SphereFamily family, int index);

/// Points and triangles of the mesh `index` (without building a geodesic or
/// icosphere mesh: closed forms).
std::size_t MeshPoints(SphereFamily family, int index);
std::size_t MeshTriangles(SphereFamily family, int index);

/// Smallest index of a family (0, 1, 0), and the largest allowed by a level
/// cap: maxLevel, the frequency 2^maxLevel, or the last front mesh with at
/// most 20*4^maxLevel triangles.
int MinMeshIndex(SphereFamily family);
int MaxMeshIndex(SphereFamily family, int maxLevel);

/// Triangles and points of level L: 20*4^L and 10*4^L+2.
inline std::size_t IcosphereTriangles(int level)
{
  return std::size_t(20) << (2 * level);
}
inline std::size_t IcospherePoints(int level)
{
  return (std::size_t(10) << (2 * level)) + 2;
}

enum class SpherePlacement
{
  Inscribed = 0,
  Balanced = 1
};

/// Max distance to the unit sphere of level `level` placed as `placement`:
/// e (Inscribed) or e/(2-e) (Balanced), e = IcosphereError(level).
double SphereError(int level, SpherePlacement placement);

/// Radius at which the unit points are placed: 1 or 2/(2-e).
double SphereVertexScale(int level, SpherePlacement placement);

/// The same for the mesh `index` of a family.
double SphereError(SphereFamily family, int index, SpherePlacement placement);
double SphereVertexScale(SphereFamily family, int index, SpherePlacement placement);

/// Smallest level in [0, maxLevel] whose error R*SphereError(L) is at most
/// `tolerance`. If none is, returns maxLevel and sets *met = false (when given).
/// tolerance <= 0 or not finite gives maxLevel (and *met = false unless R = 0).
/// Geodesic family: the smallest frequency in [1, 2^maxLevel] likewise;
/// Fewest: the smallest front index (the fewest triangles) likewise.
int LevelForWorldTolerance(double radius, double tolerance, int maxLevel, bool* met = nullptr,
  SpherePlacement placement = SpherePlacement::Inscribed,
  SphereFamily family = SphereFamily::Icosphere);

struct SphereCamera
{
  double Position[3] = { 0, 0, 1 };
  double FocalPoint[3] = { 0, 0, 0 };
  double ViewAngle = 30;       // degrees, vertical (vtkCamera's ViewAngle)
  double ViewportHeight = 1080; // pixels
  bool Parallel = false;
  double ParallelScale = 1; // half the viewport height in world units
};

/// R*f/d: the projected radius in pixels of a sphere (the usual estimate:
/// f = H/(2 tan(va/2)), d the distance from the eye to the centre);
/// parallel: R*H/(2*ParallelScale). Returns +inf when d <= 0.
double ProjectedRadiusPixels(const SphereCamera& camera, const double center[3], double radius);

/// An upper bound of how many pixels one world unit of error can become
/// anywhere on the ball (center, radius): f*(d+R)/(z-R)^2 (see above), z the
/// depth of the centre along the view direction. +inf if the ball reaches the
/// eye's plane (z-R <= 0); 0 if it is wholly behind the eye (z+R <= 0).
/// Parallel: H/(2*ParallelScale).
double PixelsPerWorldUnitBound(const SphereCamera& camera, const double center[3], double radius);

/// Smallest level whose error in pixels, R*SphereError(L) times the bound
/// above over the ball the mesh fills (radius R*SphereVertexScale(L)), is at
/// most `pixelTolerance`; maxLevel and *met = false if none is. Spheres wholly
/// behind the eye get level 0 (they are not seen) and *met = true.
/// Geodesic family: the smallest frequency in [1, 2^maxLevel] likewise (1
/// for spheres behind the eye); Fewest: the smallest front index (0 behind
/// the eye: the 4-triangle hull).
int LevelForPixelTolerance(const SphereCamera& camera, const double center[3], double radius,
  double pixelTolerance, int maxLevel, bool* met = nullptr,
  SpherePlacement placement = SpherePlacement::Inscribed,
  SphereFamily family = SphereFamily::Icosphere);

/// The pixel error bound of level (or frequency) `level` for this sphere (as above).
double PixelErrorBound(const SphereCamera& camera, const double center[3], double radius, int level,
  SpherePlacement placement = SpherePlacement::Inscribed,
  SphereFamily family = SphereFamily::Icosphere);

} // namespace sortlast

#endif
