/**
 * @class   vtkSortLastDemoScene
 * @brief   generated default scene: a random close-packed set of atoms
 *
 * Produces atoms the way ParaView's PDB reader emits them, so every filter
 * downstream treats it like a real molecule: points with a "radius" array
 * (float, Angstrom), an "atom_type" array (atomic number) and one vertex
 * cell per atom. No bonds. The atoms come from sortlast::GenerateDemoAtoms
 * (Core/slDemoScene.h) and are deterministic in Seed.
 *
 * Piece-aware: each piece gets one x-slab holding 1/N of the atoms, like a
 * spatial domain decomposition, so N ranks each render their own atoms.
 */
#ifndef vtkSortLastDemoScene_h
#define vtkSortLastDemoScene_h

#include "SortLastFiltersModule.h"
#include "vtkPolyDataAlgorithm.h"

class SORTLASTFILTERS_EXPORT vtkSortLastDemoScene : public vtkPolyDataAlgorithm
{
public:
  static vtkSortLastDemoScene* New();
  vtkTypeMacro(vtkSortLastDemoScene, vtkPolyDataAlgorithm);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  ///@{
  /// Number of atoms over all pieces (default 2232, about 500,000 triangles
  /// as 224-triangle spheres). Clamped to [0, 50,000,000].
  vtkSetClampMacro(NumberOfAtoms, int, 0, 50000000);
  vtkGetMacro(NumberOfAtoms, int);
  ///@}

  ///@{
  /// Seed of the generator (default 1).
  vtkSetMacro(Seed, int);
  vtkGetMacro(Seed, int);
  ///@}

  ///@{
  /// Sphere volume over box volume, clamped to [0.01, 0.35] (default 0.3).
  vtkSetClampMacro(PackingFraction, double, 0.01, 0.35);
  vtkGetMacro(PackingFraction, double);
  ///@}

protected:
  vtkSortLastDemoScene();
  ~vtkSortLastDemoScene() override = default;

  int RequestInformation(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

  int NumberOfAtoms = 2232;
  int Seed = 1;
  double PackingFraction = 0.3;

private:
  vtkSortLastDemoScene(const vtkSortLastDemoScene&) = delete;
  void operator=(const vtkSortLastDemoScene&) = delete;
};

#endif
