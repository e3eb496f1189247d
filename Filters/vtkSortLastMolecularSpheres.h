/**
 * @class   vtkSortLastMolecularSpheres
 * @brief   atoms as instanced icospheres (and bonds as cylinders), tessellated
 *          only as finely as an error bound needs
 *
 * Input: a vtkPointSet whose points are atoms (as ParaView's PDB reader and
 * vtkSortLastDemoScene emit them: arrays "radius" (1 or 3 components, the
 * first is used), "rgb_colors", "atom_type" (atomic number), "chain",
 * "residue"; bonds as line cells, consecutive point pairs of each line), or a
 * vtkMolecule (Gaussian Cube, XYZ, CML readers: atomic numbers, bonds).
 *
 * Output: a vtkPolyData of triangles only. Each atom is the cached unit
 * icosphere of its level (Core/slSphereTessellation.h) scaled by its radius
 * and moved to its centre; bonds (GenerateBonds) are open cylinders from each
 * atom's centre to the bond's midpoint. Point data, only when asked for:
 * "Normals" (float, exact sphere / cylinder normals, the active normals) and
 * "Colors" (unsigned char RGB, per atom, the active scalars, so a mapper with
 * MapScalars off shows them as they are). Cells use 32-bit ids when they fit.
 * Output points are float unless float rounding of the coordinates could add
 * more than 5% of the smallest tessellation error bound (e.g. coordinates
 * offset by 1e7): then double (OutputPointsPrecision, default Automatic).
 *
 * Radius (RadiusMode): the array RadiusArrayName (default "radius"), or the
 * element's van der Waals or covalent radius (vtkPeriodicTable), times
 * RadiusScale. If the named array is missing, element van der Waals radii are
 * used, with a warning; without atomic numbers either, it is an error and the
 * output is empty.
 *
 * Colour (ColorMode): the array ColorArrayName (default "rgb_colors": 3+
 * components, unsigned char as is, other types scaled from [0,1] when their
 * range is within it, else clamped to [0,255]; a 1-component array is taken
 * as categories), element CPK colours (vtkPeriodicTable), by chain ("chain")
 * or residue ("residue") as categories, or random per atom (a hash of its
 * position and Seed, so the same atom has the same colour on any number of
 * ranks). A missing array falls back to element colours, with a warning.
 *
 * Tessellation (TessellationMode): FixedLevel (Level, 20*4^L triangles per
 * atom); WorldTolerance (the smallest level whose max distance to the true
 * sphere is at most WorldTolerance); ScreenTolerance (the same in pixels,
 * PixelTolerance, for the camera CameraPosition / CameraFocalPoint /
 * CameraViewAngle / ViewportHeight or ParallelProjection + ParallelScale,
 * using a bound that holds for every point of every atom, so near atoms get
 * more triangles and far ones fewer). Both tolerance modes stop at MaxLevel
 * (20*4^MaxLevel triangles); atoms that would need more are counted in the
 * warning. The tolerance modes choose among SphereFamily's meshes:
 * FEWEST_TRIANGLES (default: the mesh with the fewest triangles meeting the
 * tolerance among the convex hulls of 4..64 spread points, 2N-4 triangles,
 * and the geodesic frequencies; the hulls serve coarse tolerances, where the
 * geodesic steps 20, 80, 180 are too far apart), GEODESIC_FREQUENCIES
 * (frequency n, 20n^2 triangles, n = 1 .. 2^MaxLevel, so the count follows
 * the tolerance closely, and ~12% less error per triangle than the
 * icosphere) or ICOSPHERE_LEVELS (4x steps).
 * SpherePlacement INSCRIBED keeps the mesh inside the true sphere; BALANCED
 * halves the error of every mesh by letting it straddle the sphere;
 * PLACEMENT_AUTO (default) is BALANCED in the tolerance modes (the tolerance
 * is a two-sided distance bound: about half the triangles) and INSCRIBED at a
 * fixed level (so the fixed-level output, and the demo, are unchanged).
 *
 * Bad input: atoms with a NaN, infinite, negative or zero radius, or a
 * NaN/infinite coordinate, and bonds to them, are skipped; one warning counts
 * them. Empty input gives empty output.
 *
 * Parallel: each rank turns the atoms of its own input piece into triangles
 * (the piece request passes upstream); bonds join atoms of the same piece.
 * Multithreaded (std::thread, NumberOfThreads, 0 = all cores).
 *
 * Not done: ghost atoms are not treated specially, no sphere impostors, no
 * bond orders (one cylinder per bond), no caps on the cylinders (their ends
 * are inside the atoms unless BondRadius exceeds the atom radius), the camera
 * is not taken from a view automatically (set the properties).
 */
#ifndef vtkSortLastMolecularSpheres_h
#define vtkSortLastMolecularSpheres_h

#include "SortLastFiltersModule.h"
#include "vtkPolyDataAlgorithm.h"

#include <memory>

class SORTLASTFILTERS_EXPORT vtkSortLastMolecularSpheres : public vtkPolyDataAlgorithm
{
public:
  static vtkSortLastMolecularSpheres* New();
  vtkTypeMacro(vtkSortLastMolecularSpheres, vtkPolyDataAlgorithm);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  enum
  {
    FIXED_LEVEL = 0,
    WORLD_TOLERANCE = 1,
    SCREEN_TOLERANCE = 2
  };
  enum
  {
    RADIUS_FROM_ARRAY = 0,
    RADIUS_VAN_DER_WAALS = 1,
    RADIUS_COVALENT = 2
  };
  enum
  {
    COLOR_FROM_ARRAY = 0,
    COLOR_BY_ELEMENT = 1,
    COLOR_BY_CHAIN = 2,
    COLOR_BY_RESIDUE = 3,
    COLOR_RANDOM = 4
  };
  enum
  {
    INSCRIBED = 0,
    BALANCED = 1,
    PLACEMENT_AUTO = 2
  };
  enum
  {
    ICOSPHERE_LEVELS = 0,
    GEODESIC_FREQUENCIES = 1,
    FEWEST_TRIANGLES = 2
  };
  enum
  {
    POINTS_AUTOMATIC = 0,
    POINTS_FLOAT = 1,
    POINTS_DOUBLE = 2
  };

  ///@{
  /// FIXED_LEVEL (default), WORLD_TOLERANCE or SCREEN_TOLERANCE.
  vtkSetClampMacro(TessellationMode, int, 0, 2);
  vtkGetMacro(TessellationMode, int);
  ///@}

  ///@{
  /// Icosphere level of FIXED_LEVEL, 0..8 (default 3: 1280 triangles).
  vtkSetClampMacro(Level, int, 0, 8);
  vtkGetMacro(Level, int);
  ///@}

  ///@{
  /// Highest level the tolerance modes may use, 0..8 (default 6).
  vtkSetClampMacro(MaxLevel, int, 0, 8);
  vtkGetMacro(MaxLevel, int);
  ///@}

  ///@{
  /// INSCRIBED: sphere points on the true sphere, the mesh inside
  /// it (bounds within the atom's). BALANCED: points pushed out to
  /// R*2/(2-e) so the mesh straddles the sphere: the max distance (either
  /// side) is e/(2-e), about half, for the same triangles; the tolerance
  /// modes then need about half the triangles. PLACEMENT_AUTO (default):
  /// BALANCED in the tolerance modes, INSCRIBED at a fixed level.
  vtkSetClampMacro(SpherePlacement, int, 0, 2);
  vtkGetMacro(SpherePlacement, int);
  ///@}

  ///@{
  /// Meshes of the tolerance modes: FEWEST_TRIANGLES (default: hulls of
  /// spread points and geodesic frequencies, the fewest triangles meeting the
  /// tolerance), GEODESIC_FREQUENCIES or ICOSPHERE_LEVELS. FIXED_LEVEL always
  /// uses the icosphere of Level.
  vtkSetClampMacro(SphereFamily, int, 0, 2);
  vtkGetMacro(SphereFamily, int);
  ///@}

  ///@{
  /// WORLD_TOLERANCE: max distance from any triangle to the true sphere, in
  /// world units (default 0.01).
  vtkSetMacro(WorldTolerance, double);
  vtkGetMacro(WorldTolerance, double);
  ///@}

  ///@{
  /// SCREEN_TOLERANCE: the same in pixels (default 0.5).
  vtkSetMacro(PixelTolerance, double);
  vtkGetMacro(PixelTolerance, double);
  ///@}

  ///@{
  /// SCREEN_TOLERANCE camera: eye, focal point, vertical view angle (degrees),
  /// viewport height (pixels), parallel projection and its scale (half the
  /// viewport height in world units), like vtkCamera.
  vtkSetVector3Macro(CameraPosition, double);
  vtkGetVector3Macro(CameraPosition, double);
  vtkSetVector3Macro(CameraFocalPoint, double);
  vtkGetVector3Macro(CameraFocalPoint, double);
  vtkSetClampMacro(CameraViewAngle, double, 0.01, 179.0);
  vtkGetMacro(CameraViewAngle, double);
  vtkSetClampMacro(ViewportHeight, int, 1, 1 << 20);
  vtkGetMacro(ViewportHeight, int);
  vtkSetMacro(ParallelProjection, bool);
  vtkGetMacro(ParallelProjection, bool);
  vtkBooleanMacro(ParallelProjection, bool);
  vtkSetMacro(ParallelScale, double);
  vtkGetMacro(ParallelScale, double);
  ///@}

  ///@{
  /// RADIUS_FROM_ARRAY (default), RADIUS_VAN_DER_WAALS or RADIUS_COVALENT.
  vtkSetClampMacro(RadiusMode, int, 0, 2);
  vtkGetMacro(RadiusMode, int);
  ///@}

  ///@{
  /// Point (or atom) array of RADIUS_FROM_ARRAY (default "radius"); its first
  /// component is the radius.
  vtkSetStringMacro(RadiusArrayName);
  vtkGetStringMacro(RadiusArrayName);
  ///@}

  ///@{
  /// Radii are multiplied by this (default 1).
  vtkSetMacro(RadiusScale, double);
  vtkGetMacro(RadiusScale, double);
  ///@}

  ///@{
  /// COLOR_FROM_ARRAY (default), COLOR_BY_ELEMENT, COLOR_BY_CHAIN,
  /// COLOR_BY_RESIDUE or COLOR_RANDOM.
  vtkSetClampMacro(ColorMode, int, 0, 4);
  vtkGetMacro(ColorMode, int);
  ///@}

  ///@{
  /// Array of COLOR_FROM_ARRAY (default "rgb_colors").
  vtkSetStringMacro(ColorArrayName);
  vtkGetStringMacro(ColorArrayName);
  ///@}

  ///@{
  /// Seed of COLOR_RANDOM (default 1).
  vtkSetMacro(Seed, int);
  vtkGetMacro(Seed, int);
  ///@}

  ///@{
  /// Produce the "Normals" / "Colors" point arrays (both on by default).
  vtkSetMacro(GenerateNormals, bool);
  vtkGetMacro(GenerateNormals, bool);
  vtkBooleanMacro(GenerateNormals, bool);
  vtkSetMacro(GenerateColors, bool);
  vtkGetMacro(GenerateColors, bool);
  vtkBooleanMacro(GenerateColors, bool);
  ///@}

  ///@{
  /// Bonds as cylinders (off by default), their radius (default 0.15, world
  /// units, not scaled by RadiusScale) and number of sides (3..1024, default 8).
  vtkSetMacro(GenerateBonds, bool);
  vtkGetMacro(GenerateBonds, bool);
  vtkBooleanMacro(GenerateBonds, bool);
  vtkSetMacro(BondRadius, double);
  vtkGetMacro(BondRadius, double);
  vtkSetClampMacro(BondResolution, int, 3, 1024);
  vtkGetMacro(BondResolution, int);
  ///@}

  ///@{
  /// POINTS_AUTOMATIC (default: float unless precision needs double),
  /// POINTS_FLOAT or POINTS_DOUBLE.
  vtkSetClampMacro(OutputPointsPrecision, int, 0, 2);
  vtkGetMacro(OutputPointsPrecision, int);
  ///@}

  ///@{
  /// Threads of the generation (default 0: all cores).
  vtkSetClampMacro(NumberOfThreads, int, 0, 256);
  vtkGetMacro(NumberOfThreads, int);
  ///@}

  ///@{
  /// Map the fresh output pages with one madvise(MADV_POPULATE_WRITE) per
  /// array range and thread before writing them (Linux 5.14+, else no
  /// effect; default on): the same output, about half the page-fault cost,
  /// which bounds this filter's speed.
  vtkSetMacro(PopulateOutput, bool);
  vtkGetMacro(PopulateOutput, bool);
  vtkBooleanMacro(PopulateOutput, bool);
  ///@}

  ///@{
  /// Re-execution with the same output sizes (e.g. MD time steps) writes
  /// into the previous output's arrays instead of fresh memory (default on),
  /// but only arrays nothing else holds any more (reference count: the filter
  /// keeps one reference; a downstream filter or representation that shallow
  /// copied the output keeps the arrays alive and then fresh ones are
  /// allocated, so what others hold is never overwritten) and whose MTime is
  /// unchanged since this filter wrote them. If the atoms' levels (and bonds)
  /// are the same too, the connectivity, offsets and (without bonds) normals
  /// are already right and are not rewritten. The output is the same as a
  /// fresh execution's. Off: always fresh arrays, no reference kept.
  vtkSetMacro(ReuseOutputMemory, bool);
  vtkGetMacro(ReuseOutputMemory, bool);
  vtkBooleanMacro(ReuseOutputMemory, bool);
  ///@}

  /// What the last execution reused: 0 nothing (fresh arrays), 1 the
  /// previous output's points array (and any other array nothing held), 2
  /// its connectivity and offsets, unchanged and not rewritten (each array is
  /// reused or not on its own).
  vtkGetMacro(LastReuse, int);

  ///@{
  /// What the last execution did (this rank): atoms skipped for their radius
  /// or position, bonds skipped, atoms whose tolerance MaxLevel could not
  /// meet, the largest error bound (world units; pixels for the screen mode).
  vtkGetMacro(SkippedRadiusAtoms, vtkIdType);
  vtkGetMacro(SkippedPositionAtoms, vtkIdType);
  vtkGetMacro(SkippedBonds, vtkIdType);
  vtkGetMacro(AtomsOverBound, vtkIdType);
  vtkGetMacro(MaxWorldError, double);
  vtkGetMacro(MaxPixelError, double);
  ///@}

protected:
  vtkSortLastMolecularSpheres();
  ~vtkSortLastMolecularSpheres() override;

  int FillInputPortInformation(int port, vtkInformation* info) override;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

  int TessellationMode = FIXED_LEVEL;
  int Level = 3;
  int MaxLevel = 6;
  int SpherePlacement = PLACEMENT_AUTO;
  int SphereFamily = FEWEST_TRIANGLES;
  double WorldTolerance = 0.01;
  double PixelTolerance = 0.5;
  double CameraPosition[3] = { 0, 0, 100 };
  double CameraFocalPoint[3] = { 0, 0, 0 };
  double CameraViewAngle = 30;
  int ViewportHeight = 1080;
  bool ParallelProjection = false;
  double ParallelScale = 1;
  int RadiusMode = RADIUS_FROM_ARRAY;
  char* RadiusArrayName = nullptr;
  double RadiusScale = 1;
  int ColorMode = COLOR_FROM_ARRAY;
  char* ColorArrayName = nullptr;
  int Seed = 1;
  bool GenerateNormals = true;
  bool GenerateColors = true;
  bool GenerateBonds = false;
  double BondRadius = 0.15;
  int BondResolution = 8;
  int OutputPointsPrecision = POINTS_AUTOMATIC;
  int NumberOfThreads = 0;
  bool PopulateOutput = true;
  bool ReuseOutputMemory = true;
  int LastReuse = 0;
  struct Previous;
  std::unique_ptr<Previous> Kept;

  vtkIdType SkippedRadiusAtoms = 0;
  vtkIdType SkippedPositionAtoms = 0;
  vtkIdType SkippedBonds = 0;
  vtkIdType AtomsOverBound = 0;
  double MaxWorldError = 0;
  double MaxPixelError = 0;

private:
  vtkSortLastMolecularSpheres(const vtkSortLastMolecularSpheres&) = delete;
  void operator=(const vtkSortLastMolecularSpheres&) = delete;
};

#endif
