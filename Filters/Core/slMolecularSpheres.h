// SortLast filters core: atoms as instanced icospheres, bonds as cylinders.
//
// Every atom becomes the cached unit icosphere of its level
// (slSphereTessellation.h) scaled by its radius (times the placement's vertex
// scale: 1 inscribed, 2/(2-e) balanced) and moved to its centre, no
// sphere generated per atom. The level is fixed, or the smallest one whose
// error bound meets a world tolerance or a pixel tolerance for a camera, per
// atom (icosphere levels, the finer geodesic frequencies, or the
// fewest-triangle front of hulls and geodesic frequencies: Family). Bonds become open cylinders of BondResolution sides from each atom's
// centre to the bond's midpoint, so each half takes its atom's colour.
//
// Two steps, so a caller can allocate its own arrays of exactly the right
// size: PlanMolecularSpheres (levels, counts, offsets, skipped atoms) and
// GenerateMolecularSpheres (fills raw arrays, on several threads: every atom
// writes its own disjoint range).
//
// Bad input: atoms whose radius is NaN, infinite, negative or zero, or whose
// centre has a NaN / infinite coordinate, are skipped and counted; bonds to a
// skipped or non-existent atom, and zero-length bonds, are skipped and counted.
//
// Precision: points are computed in double as centre + R*unit point. Float
// output rounds that once, an error of up to |x|*2^-24; PointPrecision::Auto
// picks double output whenever that rounding could exceed 5% of the smallest
// tessellation error bound of the atoms (e.g. coordinates offset by 1e7), else
// float (half the bytes).
//
// Not here: anything VTK, picking, ghost atoms, transparency sorting.
#ifndef slMolecularSpheres_h
#define slMolecularSpheres_h

#include "slSphereTessellation.h"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace sortlast
{

struct MolecularInput
{
  std::size_t NumberOfAtoms = 0;
  const double* Points = nullptr;        // 3 per atom
  const double* Radius = nullptr;        // per atom, world units (scale applied)
  const unsigned char* Colors = nullptr; // 3 per atom (RGB), may be null
  std::size_t NumberOfBonds = 0;
  const std::int64_t* Bonds = nullptr; // 2 atom indices per bond
};

enum class TessellationMode
{
  FixedLevel = 0,
  WorldTolerance = 1,
  ScreenTolerance = 2
};

enum class PointPrecision
{
  Auto = 0,
  Float = 1,
  Double = 2
};

struct MolecularOptions
{
  TessellationMode Mode = TessellationMode::FixedLevel;
  int Level = 2;               // FixedLevel
  double WorldTolerance = 0.01; // WorldTolerance: max distance to the true sphere
  double PixelTolerance = 0.5; // ScreenTolerance: the same in pixels
  SphereCamera Camera;         // ScreenTolerance
  int MaxLevel = 6;            // cap of the tolerance modes, clamped to MaxSphereLevel
  // Meshes of the tolerance modes: icosphere levels 0..MaxLevel, geodesic
  // frequencies 1..2^MaxLevel (finer steps, ~12% fewer triangles per error),
  // or Fewest: the fewest-triangle front of spread-point hulls (4..124
  // triangles) and geodesic frequencies, up to 20*4^MaxLevel triangles.
  // FixedLevel always uses the icosphere of Level.
  SphereFamily Family = SphereFamily::Icosphere;
  SpherePlacement Placement = SpherePlacement::Inscribed; // see slSphereTessellation.h
  bool Normals = true;
  bool Colors = true; // only if MolecularInput::Colors is given
  bool Bonds = false;
  double BondRadius = 0.15;
  int BondResolution = 8; // sides, clamped to [3, 1024]
  PointPrecision Precision = PointPrecision::Auto;
  int NumberOfThreads = 0; // 0: std::thread::hardware_concurrency
  // Map each thread's fresh output pages in one madvise(MADV_POPULATE_WRITE)
  // call before writing them (Linux; elsewhere a no-op): the same bytes,
  // fewer page-fault entries. Output is identical either way.
  bool PopulateOutput = true;
};

struct MolecularPlan
{
  SphereFamily Family = SphereFamily::Icosphere; // of AtomLevel's indices
  std::vector<std::int16_t> AtomLevel;         // level, frequency or front index; -1: skipped
  std::vector<std::int64_t> AtomPointOffset;   // NumberOfAtoms + 1 (exclusive prefix sum)
  std::vector<std::int64_t> AtomTriangleOffset; // NumberOfAtoms + 1
  std::vector<std::int64_t> KeptBonds;         // indices into MolecularInput::Bonds
  int BondResolution = 0;
  std::int64_t SpherePoints = 0, SphereTriangles = 0;
  std::int64_t NumberOfPoints = 0, NumberOfTriangles = 0; // spheres + bonds
  std::size_t SkippedRadius = 0;   // NaN, infinite, negative or zero radius
  std::size_t SkippedPosition = 0; // NaN or infinite coordinate (and valid radius)
  std::size_t SkippedBonds = 0;
  std::size_t AtomsOverBound = 0; // tolerance not met even at MaxLevel
  double MaxWorldError = 0;       // max over kept atoms of R * SphereError(level, placement)
  double MaxPixelError = 0;       // ScreenTolerance: max of the pixel bound
  std::vector<std::size_t> LevelCount; // atoms per level (frequency, front index), 0..max index
  std::vector<double> VertexScale;     // SphereVertexScale of each level used
  bool DoublePoints = false;
  std::size_t KeptAtoms() const;
};

MolecularPlan PlanMolecularSpheres(const MolecularInput& in, const MolecularOptions& opt);

/// Raw output arrays, sized from the plan: exactly one of PointsF / PointsD
/// (plan.DoublePoints says which), 3 * NumberOfPoints; Normals 3 *
/// NumberOfPoints or null; Colors 3 * NumberOfPoints or null; exactly one of
/// the connectivity types, 3 * NumberOfTriangles ids, and the matching
/// offsets, NumberOfTriangles + 1 values (0, 3, 6, ...), or null.
struct MolecularOutput
{
  float* PointsF = nullptr;
  double* PointsD = nullptr;
  float* Normals = nullptr;
  unsigned char* Colors = nullptr;
  std::int32_t* Connectivity32 = nullptr;
  std::int32_t* Offsets32 = nullptr;
  std::int64_t* Connectivity64 = nullptr;
  std::int64_t* Offsets64 = nullptr;
};

/// True if 32-bit connectivity can index this plan's output.
bool Fits32BitIds(const MolecularPlan& plan);

void GenerateMolecularSpheres(const MolecularInput& in, const MolecularOptions& opt,
  const MolecularPlan& plan, const MolecularOutput& out);

} // namespace sortlast

#endif
