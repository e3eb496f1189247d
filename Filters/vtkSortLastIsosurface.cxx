#include "vtkSortLastIsosurface.h"

#include "vtkCellArray.h"
#include "vtkContourValues.h"
#include "vtkDataArray.h"
#include "vtkDataSetAttributes.h"
#include "vtkDoubleArray.h"
#include "vtkExtentTranslator.h"
#include "vtkFloatArray.h"
#include "vtkIdTypeArray.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkMatrix3x3.h"
#include "vtkObjectFactory.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"
#include "vtkSMPTools.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkTypeInt32Array.h"
#include "vtkTypeInt64Array.h"

#include "slIsosurface.h"

#include <algorithm>
#include <cstdlib>
#include <memory>
#include <cmath>
#include <type_traits>
#include <vector>

vtkStandardNewMacro(vtkSortLastIsosurface);

namespace
{

bool ScalarType(int vtkType, sortlast::IsoScalarType& t)
{
  using T = sortlast::IsoScalarType;
  switch (vtkType)
  {
    case VTK_CHAR: t = T::Char; return true;
    case VTK_SIGNED_CHAR: t = T::SignedChar; return true;
    case VTK_UNSIGNED_CHAR: t = T::UnsignedChar; return true;
    case VTK_SHORT: t = T::Short; return true;
    case VTK_UNSIGNED_SHORT: t = T::UnsignedShort; return true;
    case VTK_INT: t = T::Int; return true;
    case VTK_UNSIGNED_INT: t = T::UnsignedInt; return true;
    case VTK_LONG: t = T::Long; return true;
    case VTK_UNSIGNED_LONG: t = T::UnsignedLong; return true;
    case VTK_LONG_LONG: t = T::LongLong; return true;
    case VTK_UNSIGNED_LONG_LONG: t = T::UnsignedLongLong; return true;
    case VTK_ID_TYPE:
      t = sizeof(vtkIdType) == 8 ? T::LongLong : T::Int;
      return true;
    case VTK_FLOAT: t = T::Float; return true;
    case VTK_DOUBLE: t = T::Double; return true;
  }
  return false;
}

// The cells of piece `piece` of `pieces` of the whole extent (block split
// by cells: neighbouring pieces share a plane of points). False if empty.
bool PieceExtent(int piece, int pieces, const int whole[6], int ext[6])
{
  for (int d = 0; d < 3; ++d)
    if (whole[2 * d + 1] < whole[2 * d])
      return false;
  if (pieces <= 1)
  {
    std::copy(whole, whole + 6, ext);
    return true;
  }
  vtkNew<vtkExtentTranslator> et;
  int w[6];
  std::copy(whole, whole + 6, w);
  if (!et->PieceToExtentThreadSafe(piece, pieces, 0, w, ext, vtkExtentTranslator::BLOCK_MODE, 0))
    return false;
  for (int d = 0; d < 3; ++d)
    if (ext[2 * d + 1] < ext[2 * d])
      return false;
  return true;
}

template <typename T>
void FillValue(T* out, vtkIdType begin, vtkIdType end, double v)
{
  std::fill(out + begin, out + end, static_cast<T>(v));
}

template <typename T>
void Interpolate(const T* in, T* out, int nc, const std::vector<sortlast::IsoEdge>& edges)
{
  vtkSMPTools::For(0, static_cast<vtkIdType>(edges.size()), [&](vtkIdType b, vtkIdType e) {
    for (vtkIdType p = b; p < e; ++p)
    {
      const sortlast::IsoEdge& ed = edges[p];
      const T* a = in + ed.A * nc;
      const T* c = in + ed.B * nc;
      for (int k = 0; k < nc; ++k)
      {
        const double v = static_cast<double>(a[k]) + ed.T * (static_cast<double>(c[k]) - static_cast<double>(a[k]));
        out[p * nc + k] = static_cast<T>(v);
      }
    }
  });
}

} // namespace

vtkSortLastIsosurface::vtkSortLastIsosurface()
{
  this->SetInputArrayToProcess(
    0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, vtkDataSetAttributes::SCALARS);
}

vtkSortLastIsosurface::~vtkSortLastIsosurface() = default;

void vtkSortLastIsosurface::SetValue(int i, double value)
{
  this->ContourValues->SetValue(i, value);
}
double vtkSortLastIsosurface::GetValue(int i)
{
  return this->ContourValues->GetValue(i);
}
double* vtkSortLastIsosurface::GetValues()
{
  return this->ContourValues->GetValues();
}
void vtkSortLastIsosurface::GetValues(double* contourValues)
{
  this->ContourValues->GetValues(contourValues);
}
void vtkSortLastIsosurface::SetNumberOfContours(int number)
{
  this->ContourValues->SetNumberOfContours(number);
}
vtkIdType vtkSortLastIsosurface::GetNumberOfContours()
{
  return this->ContourValues->GetNumberOfContours();
}
void vtkSortLastIsosurface::GenerateValues(int numContours, double range[2])
{
  this->ContourValues->GenerateValues(numContours, range);
}
void vtkSortLastIsosurface::GenerateValues(int numContours, double rangeStart, double rangeEnd)
{
  this->ContourValues->GenerateValues(numContours, rangeStart, rangeEnd);
}

vtkMTimeType vtkSortLastIsosurface::GetMTime()
{
  return std::max(this->Superclass::GetMTime(), this->ContourValues->GetMTime());
}

int vtkSortLastIsosurface::FillInputPortInformation(int, vtkInformation* info)
{
  // Any data set, so that a wrong type gets our clear error, not a pipeline one.
  info->Set(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkDataSet");
  return 1;
}

int vtkSortLastIsosurface::RequestUpdateExtent(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  vtkInformation* inInfo = inputVector[0]->GetInformationObject(0);
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  const int piece = outInfo->Get(vtkStreamingDemandDrivenPipeline::UPDATE_PIECE_NUMBER());
  const int pieces = outInfo->Get(vtkStreamingDemandDrivenPipeline::UPDATE_NUMBER_OF_PIECES());
  if (!inInfo->Has(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT()))
  {
    // Not structured: pass the piece request on; RequestData reports the type.
    inInfo->Set(vtkStreamingDemandDrivenPipeline::UPDATE_PIECE_NUMBER(), piece);
    inInfo->Set(vtkStreamingDemandDrivenPipeline::UPDATE_NUMBER_OF_PIECES(), pieces);
    return 1;
  }
  int whole[6], ext[6];
  inInfo->Get(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), whole);
  if (!PieceExtent(piece, pieces, whole, ext))
  {
    // Nothing to do here: ask for an empty extent.
    const int empty[6] = { 0, -1, 0, -1, 0, -1 };
    inInfo->Set(vtkStreamingDemandDrivenPipeline::UPDATE_EXTENT(), empty, 6);
    inInfo->Set(vtkStreamingDemandDrivenPipeline::UPDATE_PIECE_NUMBER(), 0);
    inInfo->Set(vtkStreamingDemandDrivenPipeline::UPDATE_NUMBER_OF_PIECES(), 1);
    return 1;
  }
  // One ghost layer of samples for the gradients at the piece's border.
  for (int d = 0; d < 3; ++d)
  {
    ext[2 * d] = std::max(whole[2 * d], ext[2 * d] - 1);
    ext[2 * d + 1] = std::min(whole[2 * d + 1], ext[2 * d + 1] + 1);
  }
  inInfo->Set(vtkStreamingDemandDrivenPipeline::UPDATE_EXTENT(), ext, 6);
  // The extent says it all: a piece request passed on as well would make the
  // producer intersect it with its own split.
  inInfo->Set(vtkStreamingDemandDrivenPipeline::UPDATE_PIECE_NUMBER(), 0);
  inInfo->Set(vtkStreamingDemandDrivenPipeline::UPDATE_NUMBER_OF_PIECES(), 1);
  inInfo->Set(vtkStreamingDemandDrivenPipeline::UPDATE_NUMBER_OF_GHOST_LEVELS(), 0);
  return 1;
}

int vtkSortLastIsosurface::RequestData(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  vtkInformation* inInfo = inputVector[0]->GetInformationObject(0);
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  vtkDataObject* inObj = vtkDataObject::GetData(inInfo);
  vtkPolyData* output = vtkPolyData::GetData(outInfo);
  vtkImageData* input = vtkImageData::SafeDownCast(inObj);
  if (!input)
  {
    vtkErrorMacro("Marching Cubes Isosurface needs vtkImageData input (uniform grid); got "
      << (inObj ? inObj->GetClassName() : "no data")
      << ". Use the Contour filter for other data types.");
    return 0;
  }
  int extent[6];
  input->GetExtent(extent);
  if (input->GetNumberOfPoints() == 0)
    return 1;
  int association = 0;
  vtkDataArray* array = this->GetInputArrayToProcess(0, inputVector, association);
  vtkInformation* sel = this->GetInputArrayInformation(0);
  const char* selName = sel && sel->Has(vtkDataObject::FIELD_NAME()) ? sel->Get(vtkDataObject::FIELD_NAME()) : nullptr;
  if (!array && (!selName || !*selName))
  {
    // No array chosen (e.g. an empty ContourBy): the active point scalars.
    array = input->GetPointData()->GetScalars();
    association = vtkDataObject::FIELD_ASSOCIATION_POINTS;
  }
  if (!array)
  {
    vtkWarningMacro("No point scalars to contour: the output is empty.");
    return 1;
  }
  if (association != vtkDataObject::FIELD_ASSOCIATION_POINTS)
  {
    vtkErrorMacro("Array " << (array->GetName() ? array->GetName() : "(unnamed)")
                           << " is not a point array; marching cubes contours point data.");
    return 0;
  }
  sortlast::IsoGrid grid;
  if (!ScalarType(array->GetDataType(), grid.Type))
  {
    vtkErrorMacro("Array " << (array->GetName() ? array->GetName() : "(unnamed)") << " has type "
                           << array->GetDataTypeAsString() << ", which cannot be contoured.");
    return 0;
  }
  if (array->GetNumberOfTuples() != input->GetNumberOfPoints())
  {
    vtkErrorMacro("Array has " << array->GetNumberOfTuples() << " tuples for "
                               << input->GetNumberOfPoints() << " points.");
    return 0;
  }
  grid.Samples = array->GetVoidPointer(0);
  grid.NumberOfComponents = array->GetNumberOfComponents();
  grid.Component = 0;
  for (int d = 0; d < 3; ++d)
    grid.Dims[d] = extent[2 * d + 1] - extent[2 * d] + 1;

  // The cells this piece owns: its block of the split, within what we got.
  const int piece = outInfo->Get(vtkStreamingDemandDrivenPipeline::UPDATE_PIECE_NUMBER());
  const int pieces = outInfo->Get(vtkStreamingDemandDrivenPipeline::UPDATE_NUMBER_OF_PIECES());
  int whole[6];
  if (inInfo->Has(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT()))
    inInfo->Get(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), whole);
  else
    std::copy(extent, extent + 6, whole);
  int own[6];
  const bool hasOwn = PieceExtent(piece, pieces, whole, own);
  if (!hasOwn)
    return 1;
  for (int d = 0; d < 3; ++d)
  {
    const int lo = std::max(own[2 * d], extent[2 * d]);
    const int hi = std::min(own[2 * d + 1], extent[2 * d + 1]);
    if (hi - lo < 1)
      return 1; // no cell here
    grid.RegionMin[d] = lo - extent[2 * d];
    grid.RegionMax[d] = hi - extent[2 * d];
  }

  // index (block) -> world: origin + D diag(spacing) (extent_lo + index),
  // the offset added in the core so that pieces agree bit for bit on seams.
  double origin[3], spacing[3];
  input->GetOrigin(origin);
  input->GetSpacing(spacing);
  const double* D = input->GetDirectionMatrix()->GetData();
  double minSpacing = VTK_DOUBLE_MAX;
  for (int r = 0; r < 3; ++r)
  {
    for (int c = 0; c < 3; ++c)
      grid.IndexToWorld[4 * r + c] = D[3 * r + c] * spacing[c];
    grid.IndexToWorld[4 * r + 3] = origin[r];
    grid.IndexOffset[r] = extent[2 * r];
    minSpacing = std::min(minSpacing, std::fabs(spacing[r]));
  }
  // Automatic precision: float while its rounding (2^-24 of the largest
  // coordinate) stays under 2^-12 of the spacing, i.e. |x| <= 4096 spacing.
  double maxAbs = 0;
  for (int corner = 0; corner < 8; ++corner)
  {
    // Over the whole extent, so that every piece makes the same choice.
    const double idx[3] = { static_cast<double>(whole[(corner & 1) ? 1 : 0]),
      static_cast<double>(whole[(corner & 2) ? 3 : 2]), static_cast<double>(whole[(corner & 4) ? 5 : 4]) };
    for (int r = 0; r < 3; ++r)
      maxAbs = std::max(maxAbs,
        std::fabs(grid.IndexToWorld[4 * r] * idx[0] + grid.IndexToWorld[4 * r + 1] * idx[1] +
          grid.IndexToWorld[4 * r + 2] * idx[2] + grid.IndexToWorld[4 * r + 3]));
  }
  bool useDouble = this->OutputPointsPrecision == vtkAlgorithm::DOUBLE_PRECISION;
  if (this->OutputPointsPrecision == vtkAlgorithm::DEFAULT_PRECISION)
    useDouble = !(maxAbs <= 4096.0 * minSpacing);

  std::vector<double> values;
  for (vtkIdType i = 0; i < this->ContourValues->GetNumberOfContours(); ++i)
    values.push_back(this->ContourValues->GetValue(static_cast<int>(i)));

  sortlast::IsoOptions opt;
  opt.ComputeNormals = this->ComputeNormals != 0;
  opt.RecordEdges = this->InterpolateAttributes != 0;
  opt.DoublePoints = useDouble;
  opt.NumberOfThreads = vtkSMPTools::GetEstimatedNumberOfThreads();
  opt.ParallelFor = [](std::size_t n, const std::function<void(std::size_t, std::size_t)>& body) {
    auto functor = [&](vtkIdType b, vtkIdType e) {
      body(static_cast<std::size_t>(b), static_cast<std::size_t>(e));
    };
    vtkSMPTools::For(0, static_cast<vtkIdType>(n), 1, functor);
  };
  opt.Progress = [this](double f) {
    this->UpdateProgress(f);
    return !this->GetAbortExecute();
  };

  // Output arrays allocated at their exact size after the core's counting
  // pass (no growth, no copy), written once by the core, handed to VTK to free().
  vtkNew<vtkPoints> points;
  vtkNew<vtkFloatArray> pointsF;
  vtkNew<vtkDoubleArray> pointsD;
  pointsF->SetNumberOfComponents(3);
  pointsD->SetNumberOfComponents(3);
  vtkNew<vtkFloatArray> normals;
  normals->SetName("Normals");
  normals->SetNumberOfComponents(3);
  // Cells in vtkCellArray's 32-bit storage whenever the ids and offsets fit:
  // 16 bytes per triangle (connectivity + offset) instead of 32, so half the
  // fresh pages to fault in; 64-bit storage otherwise.
  vtkNew<vtkTypeInt32Array> conn32, offsets32;
  vtkNew<vtkTypeInt64Array> conn64, offsets64;
  bool cells32 = true;
  std::vector<sortlast::IsoEdge> edges;
  bool allocated = true;
  struct Free
  {
    void operator()(void* p) const { std::free(p); }
  };
  std::unique_ptr<void, Free> connMem;
  std::size_t connBytes = 0;
  auto give = [&allocated](auto* array, std::size_t values) {
    using V = typename std::remove_pointer<decltype(array->GetPointer(0))>::type;
    V* mem = static_cast<V*>(sortlast::IsoAllocateOutput(sizeof(V) * std::max<std::size_t>(values, 1)));
    if (!mem)
    {
      allocated = false;
      return static_cast<V*>(nullptr);
    }
    array->SetArray(mem, static_cast<vtkIdType>(values), 0, vtkAbstractArray::VTK_DATA_ARRAY_FREE);
    return mem;
  };

  const sortlast::IsoResult res =
    sortlast::Isosurface(grid, values, opt, [&](std::int64_t np, std::int64_t nt) {
      sortlast::IsoBuffers b;
      if (useDouble)
        b.PointsD = give(pointsD.Get(), 3 * np);
      else
        b.PointsF = give(pointsF.Get(), 3 * np);
      if (opt.ComputeNormals)
        b.Normals = give(normals.Get(), 3 * np);
      if (opt.RecordEdges)
      {
        edges.resize(np);
        b.Edges = edges.data();
      }
      // nt is a capacity (on one thread a bound, 4 per point): the buffer is
      // trimmed to the final count below; its unwritten pages are never touched.
      cells32 = np <= sortlast::IsoMaxPoints32 && 3 * nt <= sortlast::IsoMaxPoints32;
      connBytes = (cells32 ? sizeof(std::int32_t) : sizeof(std::int64_t)) * std::max<std::size_t>(3 * nt, 1);
      connMem.reset(sortlast::IsoAllocateOutput(connBytes));
      if (!connMem)
        allocated = false;
      else if (cells32)
        b.Triangles32 = static_cast<std::int32_t*>(connMem.get());
      else
        b.Triangles = static_cast<std::int64_t*>(connMem.get());
      return b;
    });
  if (!allocated)
  {
    vtkErrorMacro("Out of memory for the isosurface.");
    return 0;
  }
  if (!res.Ok)
  {
    vtkErrorMacro("Isosurface failed: " << res.Error);
    return 0;
  }
  if (res.Aborted)
    return 1;
  const vtkIdType np = res.NumberOfPoints, nt = res.NumberOfTriangles;
  if (nt == 0)
    return 1; // no crossing: empty output, quietly

  // Trim the connectivity to its final size (in place: no copy) and hand it to VTK.
  {
    const std::size_t bytes = (cells32 ? sizeof(std::int32_t) : sizeof(std::int64_t)) * 3 * nt;
    void* mem = bytes < connBytes ? std::realloc(connMem.get(), bytes) : connMem.get();
    if (mem)
      connMem.release();
    else
      mem = connMem.release(); // could not shrink: keep the larger block
    if (cells32)
      conn32->SetArray(static_cast<std::int32_t*>(mem), 3 * nt, 0, vtkAbstractArray::VTK_DATA_ARRAY_FREE);
    else
      conn64->SetArray(
        static_cast<vtkTypeInt64*>(mem), 3 * nt, 0, vtkAbstractArray::VTK_DATA_ARRAY_FREE);
  }
  vtkNew<vtkCellArray> polys;
  auto fillOffsets = [&](auto* offsets) {
    using V = typename std::remove_pointer<decltype(offsets->GetPointer(0))>::type;
    V* off = give(offsets, nt + 1);
    if (!off)
      return false;
    if (nt + 1 < 65536 || vtkSMPTools::GetEstimatedNumberOfThreads() <= 1)
      for (vtkIdType i = 0; i <= nt; ++i)
        off[i] = static_cast<V>(3 * i);
    else
      vtkSMPTools::For(0, nt + 1, [off](vtkIdType b, vtkIdType e) {
        for (vtkIdType i = b; i < e; ++i)
          off[i] = static_cast<V>(3 * i);
      });
    return true;
  };
  if (!(cells32 ? fillOffsets(offsets32.Get()) : fillOffsets(offsets64.Get())))
  {
    vtkErrorMacro("Out of memory for the isosurface.");
    return 0;
  }
  if (cells32)
    polys->SetData(offsets32, conn32);
  else
    polys->SetData(offsets64, conn64);
  if (useDouble)
    points->SetData(pointsD);
  else
    points->SetData(pointsF);
  output->SetPoints(points);
  output->SetPolys(polys);
  vtkPointData* outPD = output->GetPointData();
  if (opt.ComputeNormals)
    outPD->SetNormals(normals);

  if (this->ComputeScalars)
  {
    vtkDataArray* s = vtkDataArray::CreateDataArray(array->GetDataType());
    s->SetName(array->GetName() ? array->GetName() : "Scalars");
    s->SetNumberOfComponents(1);
    s->SetNumberOfTuples(np);
    vtkIdType begin = 0;
    for (std::size_t v = 0; v < values.size(); ++v)
    {
      const vtkIdType end = begin + res.PointsPerValue[v];
      switch (s->GetDataType())
      {
        vtkTemplateMacro(FillValue(static_cast<VTK_TT*>(s->GetVoidPointer(0)), begin, end, values[v]));
      }
      begin = end;
    }
    outPD->SetScalars(s);
    s->Delete();
  }

  if (opt.RecordEdges)
  {
    vtkPointData* inPD = input->GetPointData();
    for (int a = 0; a < inPD->GetNumberOfArrays(); ++a)
    {
      vtkDataArray* in = inPD->GetArray(a);
      if (!in || in->GetNumberOfTuples() != input->GetNumberOfPoints() || in->GetDataType() == VTK_BIT)
        continue;
      if ((this->ComputeScalars && in == array) ||
        (in->GetName() && std::string(in->GetName()) == vtkDataSetAttributes::GhostArrayName()))
        continue;
      if (in->GetName() && outPD->GetArray(in->GetName()))
        continue;
      vtkDataArray* out = in->NewInstance();
      out->SetName(in->GetName());
      out->SetNumberOfComponents(in->GetNumberOfComponents());
      out->SetNumberOfTuples(np);
      switch (in->GetDataType())
      {
        vtkTemplateMacro(Interpolate(static_cast<const VTK_TT*>(in->GetVoidPointer(0)),
          static_cast<VTK_TT*>(out->GetVoidPointer(0)), in->GetNumberOfComponents(), edges));
      }
      outPD->AddArray(out);
      out->Delete();
    }
  }
  return 1;
}

void vtkSortLastIsosurface::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  this->ContourValues->PrintSelf(os, indent.GetNextIndent());
  os << indent << "ComputeNormals: " << this->ComputeNormals << "\n";
  os << indent << "ComputeScalars: " << this->ComputeScalars << "\n";
  os << indent << "InterpolateAttributes: " << this->InterpolateAttributes << "\n";
  os << indent << "OutputPointsPrecision: " << this->OutputPointsPrecision << "\n";
}
