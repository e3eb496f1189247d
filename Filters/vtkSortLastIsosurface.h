/**
 * @class   vtkSortLastIsosurface
 * @brief   watertight marching-cubes isosurface of vtkImageData, piece-aware
 *
 * A thin adapter around sortlast::Isosurface (Core/slIsosurface.h): it hands
 * the raw scalar pointer of the image (every VTK scalar type, component 0 of
 * multi-component arrays) to the core, which contours it in double precision
 * with our own crack-free case table, and copies nothing per element through
 * VTK calls.
 *
 * What it does
 * - Contours the active point scalars, or the point array chosen with
 *   SetInputArrayToProcess(0, 0, 0, FIELD_ASSOCIATION_POINTS, name), at every
 *   value of the contour list (SetValue / GetValue / SetNumberOfContours /
 *   GenerateValues, like vtkContourFilter, so ParaView's ContourValues
 *   property works). A sample is inside when s >= value.
 * - Output: triangles only, in vtkCellArray's 32-bit storage (connectivity
 *   and offsets vtkTypeInt32Array: 16 bytes per triangle instead of 32) while
 *   the ids fit, 64-bit beyond 2^31 points. Arrays are allocated once at
 *   their final size (the connectivity within a bound, trimmed in place) and
 *   written once, never grown or copied. Within a piece each crossed edge has one point;
 *   a closed surface is watertight (every edge in exactly two triangles).
 *   Vertices keep at least 1/1024 of an edge away from the samples, so iso
 *   values equal to sample values give no zero-area triangle and no
 *   duplicate point. NaN / Inf samples: no triangle in their cells.
 * - Honours origin, spacing and the direction matrix. Points are float when
 *   that keeps 1/4096 of the spacing over the whole extent, double otherwise
 *   (OutputPointsPrecision DEFAULT_PRECISION; SINGLE/DOUBLE_PRECISION force
 *   it): an image at origin 1e7 with spacing 1e-2 keeps its surface.
 * - ComputeNormals: unit -gradient (central differences) interpolated along
 *   the edge, as "Normals". ComputeScalars: the contour value per point, in
 *   the input array's type and name. InterpolateAttributes: every other point
 *   array (numeric) interpolated along the edge.
 * - Pieces: for output piece p of N it asks the input for block p of the
 *   image's cell split (vtkExtentTranslator, block mode) grown by one ghost
 *   layer, contours only the cells of block p and uses the ghost samples
 *   only for gradients. The union over the N pieces is the serial surface:
 *   no triangle twice, none missing, normals equal on the shared planes.
 *   (Points on a shared plane exist once in each of the two pieces.)
 * - Threads through vtkSMPTools (VTK_SMP_BACKEND_IN_USE=STDThread works); the
 *   result does not depend on the backend or the thread count. Grids under
 *   2^19 samples per value run on the calling thread (threads cost more than
 *   they save there). Reports progress and honours AbortExecute.
 *
 * What it does not do
 * - Other input types: a vtkErrorMacro names the type it got and the output
 *   is empty (use ParaView's Contour for unstructured data).
 * - 2D images (no cells in 3D): empty output, like no crossing.
 * - Cell data: an error. Point merging across pieces.
 */
#ifndef vtkSortLastIsosurface_h
#define vtkSortLastIsosurface_h

#include "SortLastFiltersModule.h"
#include "vtkNew.h"
#include "vtkPolyDataAlgorithm.h"

class vtkContourValues;

class SORTLASTFILTERS_EXPORT vtkSortLastIsosurface : public vtkPolyDataAlgorithm
{
public:
  static vtkSortLastIsosurface* New();
  vtkTypeMacro(vtkSortLastIsosurface, vtkPolyDataAlgorithm);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  ///@{
  /// The contour values (like vtkContourFilter).
  void SetValue(int i, double value);
  double GetValue(int i);
  double* GetValues();
  void GetValues(double* contourValues);
  void SetNumberOfContours(int number);
  vtkIdType GetNumberOfContours();
  void GenerateValues(int numContours, double range[2]);
  void GenerateValues(int numContours, double rangeStart, double rangeEnd);
  ///@}

  ///@{
  /// Normals from the scalar gradient (default off).
  vtkSetMacro(ComputeNormals, vtkTypeBool);
  vtkGetMacro(ComputeNormals, vtkTypeBool);
  vtkBooleanMacro(ComputeNormals, vtkTypeBool);
  ///@}

  ///@{
  /// The contour value as a point array named like the input array (default on).
  vtkSetMacro(ComputeScalars, vtkTypeBool);
  vtkGetMacro(ComputeScalars, vtkTypeBool);
  vtkBooleanMacro(ComputeScalars, vtkTypeBool);
  ///@}

  ///@{
  /// Interpolate the other point arrays onto the surface (default off).
  vtkSetMacro(InterpolateAttributes, vtkTypeBool);
  vtkGetMacro(InterpolateAttributes, vtkTypeBool);
  vtkBooleanMacro(InterpolateAttributes, vtkTypeBool);
  ///@}

  ///@{
  /// vtkAlgorithm::DEFAULT_PRECISION (automatic, see above), SINGLE_PRECISION
  /// or DOUBLE_PRECISION.
  vtkSetClampMacro(OutputPointsPrecision, int, 0, 2);
  vtkGetMacro(OutputPointsPrecision, int);
  ///@}

  vtkMTimeType GetMTime() override;

protected:
  vtkSortLastIsosurface();
  ~vtkSortLastIsosurface() override;

  int FillInputPortInformation(int port, vtkInformation* info) override;
  int RequestUpdateExtent(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

  vtkNew<vtkContourValues> ContourValues;
  vtkTypeBool ComputeNormals = 0;
  vtkTypeBool ComputeScalars = 1;
  vtkTypeBool InterpolateAttributes = 0;
  int OutputPointsPrecision = vtkAlgorithm::DEFAULT_PRECISION;

private:
  vtkSortLastIsosurface(const vtkSortLastIsosurface&) = delete;
  void operator=(const vtkSortLastIsosurface&) = delete;
};

#endif
