#include "vtkSortLastMolecularSpheres.h"

#include "vtkArrayDispatch.h"
#include "vtkCellArray.h"
#include "vtkDataArrayRange.h"
#include "vtkDataSetAttributes.h"
#include "vtkDoubleArray.h"
#include "vtkFloatArray.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkMolecule.h"
#include "vtkObjectFactory.h"
#include "vtkPeriodicTable.h"
#include "vtkPointData.h"
#include "vtkPointSet.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"
#include "vtkSmartPointer.h"
#include "vtkTypeInt32Array.h"
#include "vtkTypeInt64Array.h"
#include "vtkUnsignedCharArray.h"
#include "vtkUnsignedShortArray.h"

#include "slMolecularSpheres.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <sstream>
#include <vector>

vtkStandardNewMacro(vtkSortLastMolecularSpheres);

// The previous output's arrays (ReuseOutputMemory) and what they were made from.
struct vtkSortLastMolecularSpheres::Previous
{
  vtkSmartPointer<vtkDataArray> Points, Normals, Colors, Offsets, Connectivity;
  vtkMTimeType PointsTime = 0, NormalsTime = 0, ColorsTime = 0, OffsetsTime = 0, ConnTime = 0;
  std::vector<std::int16_t> AtomLevel;
  std::vector<std::int64_t> KeptBonds;
  int BondResolution = -1;
  int Family = -1;
};

namespace
{
// Copies `components` components of every tuple of an array into doubles.
struct ToDoubleWorker
{
  template <typename A>
  void operator()(A* array, int first, int components, std::vector<double>& out)
  {
    const auto range = vtk::DataArrayTupleRange(array);
    out.resize(std::size_t(range.size()) * components);
    std::size_t i = 0;
    for (const auto tuple : range)
      for (int c = 0; c < components; ++c)
        out[i++] = static_cast<double>(tuple[first + c]);
  }
};

void ToDouble(vtkDataArray* a, int first, int components, std::vector<double>& out)
{
  ToDoubleWorker w;
  if (!vtkArrayDispatch::Dispatch::Execute(a, w, first, components, out))
    w(a, first, components, out);
}

struct Elements
{
  std::vector<double> VanDerWaals, Covalent;
  std::vector<unsigned char> Rgb;
  Elements()
  {
    vtkNew<vtkPeriodicTable> table;
    const int n = table->GetNumberOfElements();
    for (int z = 0; z <= n; ++z)
    {
      // Unknown or absurd table entries (e.g. 1e38 for element 118) become 1.5 A.
      auto sane = [](double r) { return (r > 0 && r <= 5) ? r : 1.5; };
      this->VanDerWaals.push_back(sane(table->GetVDWRadius(static_cast<unsigned short>(z))));
      this->Covalent.push_back(sane(table->GetCovalentRadius(static_cast<unsigned short>(z))));
      float rgb[3];
      table->GetDefaultRGBTuple(static_cast<unsigned short>(z), rgb);
      for (float c : rgb)
        this->Rgb.push_back(static_cast<unsigned char>(std::lround(std::min(1.f, std::max(0.f, c)) * 255)));
    }
  }
  std::size_t Index(double z) const
  {
    const long i = std::lround(z);
    return (i >= 1 && std::size_t(i) < this->VanDerWaals.size()) ? std::size_t(i) : 0;
  }
};

const Elements& GetElements()
{
  static const Elements e;
  return e;
}

// A distinct colour per category: golden-ratio hues, fixed saturation/value.
void CategoryColor(double value, unsigned char rgb[3])
{
  const double h6 = std::fmod(std::fabs(value) * 0.6180339887498949, 1.0) * 6.0;
  const double s = 0.65, v = 0.95;
  const int i = int(h6) % 6;
  const double f = h6 - std::floor(h6);
  const double p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  double r, g, b;
  switch (i)
  {
    case 0: r = v; g = t; b = p; break;
    case 1: r = q; g = v; b = p; break;
    case 2: r = p; g = v; b = t; break;
    case 3: r = p; g = q; b = v; break;
    case 4: r = t; g = p; b = v; break;
    default: r = v; g = p; b = q; break;
  }
  rgb[0] = static_cast<unsigned char>(std::lround(r * 255));
  rgb[1] = static_cast<unsigned char>(std::lround(g * 255));
  rgb[2] = static_cast<unsigned char>(std::lround(b * 255));
}

std::uint64_t Mix(std::uint64_t x)
{
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ULL;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebULL;
  x ^= x >> 31;
  return x;
}

// Bonds from line cells: consecutive point pairs of each line.
template <typename T>
void LinePairs(const T* offsets, const T* conn, vtkIdType cells, std::vector<std::int64_t>& bonds)
{
  for (vtkIdType c = 0; c < cells; ++c)
    for (T k = offsets[c]; k + 1 < offsets[c + 1]; ++k)
    {
      bonds.push_back(static_cast<std::int64_t>(conn[k]));
      bonds.push_back(static_cast<std::int64_t>(conn[k + 1]));
    }
}
}

vtkSortLastMolecularSpheres::vtkSortLastMolecularSpheres()
{
  this->SetRadiusArrayName("radius");
  this->SetColorArrayName("rgb_colors");
}

vtkSortLastMolecularSpheres::~vtkSortLastMolecularSpheres()
{
  this->Kept.reset();
  this->SetRadiusArrayName(nullptr);
  this->SetColorArrayName(nullptr);
}

int vtkSortLastMolecularSpheres::FillInputPortInformation(int, vtkInformation* info)
{
  info->Remove(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE());
  info->Append(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkPointSet");
  info->Append(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkMolecule");
  return 1;
}

int vtkSortLastMolecularSpheres::RequestData(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  vtkDataObject* input = vtkDataObject::GetData(inputVector[0], 0);
  vtkPolyData* output = vtkPolyData::GetData(outputVector, 0);
  // Drop the previous output's references (the executive normally did), so
  // that the arrays only this filter still holds can be reused below.
  output->Initialize();
  this->LastReuse = 0;
  if (!this->ReuseOutputMemory)
    this->Kept.reset();
  this->SkippedRadiusAtoms = this->SkippedPositionAtoms = this->SkippedBonds = 0;
  this->AtomsOverBound = 0;
  this->MaxWorldError = this->MaxPixelError = 0;

  // Gather atoms: positions, attributes, atomic numbers, bonds.
  vtkPoints* points = nullptr;
  vtkDataSetAttributes* attributes = nullptr;
  vtkDataArray* atomicNumbers = nullptr;
  std::vector<std::int64_t> bonds;
  vtkMolecule* molecule = vtkMolecule::SafeDownCast(input);
  vtkPointSet* pointSet = vtkPointSet::SafeDownCast(input);
  if (molecule)
  {
    points = molecule->GetAtomicPositionArray();
    attributes = molecule->GetVertexData();
    atomicNumbers = molecule->GetAtomicNumberArray();
    if (this->GenerateBonds)
    {
      // Molecules from the Cube / XYZ / CML readers are small: per-bond calls are fine.
      const vtkIdType nb = molecule->GetNumberOfBonds();
      bonds.reserve(2 * nb);
      for (vtkIdType b = 0; b < nb; ++b)
      {
        bonds.push_back(molecule->GetSourceVertex(b));
        bonds.push_back(molecule->GetTargetVertex(b));
      }
    }
  }
  else if (pointSet)
  {
    points = pointSet->GetPoints();
    attributes = pointSet->GetPointData();
    atomicNumbers = attributes->GetArray("atom_type");
    vtkPolyData* pd = vtkPolyData::SafeDownCast(pointSet);
    if (this->GenerateBonds && pd && pd->GetLines() && pd->GetLines()->GetNumberOfCells() > 0)
    {
      vtkCellArray* lines = pd->GetLines();
      if (lines->IsStorage64Bit())
        LinePairs(lines->GetOffsetsArray64()->GetPointer(0),
          lines->GetConnectivityArray64()->GetPointer(0), lines->GetNumberOfCells(), bonds);
      else
        LinePairs(lines->GetOffsetsArray32()->GetPointer(0),
          lines->GetConnectivityArray32()->GetPointer(0), lines->GetNumberOfCells(), bonds);
    }
  }
  else if (input)
  {
    vtkErrorMacro("Input is a " << input->GetClassName() << ", not a vtkPointSet or vtkMolecule.");
    return 0;
  }
  const vtkIdType n = points ? points->GetNumberOfPoints() : 0;
  if (n == 0)
    return 1; // empty in, empty out

  std::vector<double> xyz;
  ToDouble(points->GetData(), 0, 3, xyz);
  std::vector<double> z;
  if (atomicNumbers && atomicNumbers->GetNumberOfTuples() == n)
    ToDouble(atomicNumbers, 0, 1, z);
  const Elements& elements = GetElements();

  // Radius.
  std::vector<double> radius;
  int radiusMode = this->RadiusMode;
  if (radiusMode == RADIUS_FROM_ARRAY)
  {
    vtkDataArray* r = this->RadiusArrayName ? attributes->GetArray(this->RadiusArrayName) : nullptr;
    if (r && r->GetNumberOfTuples() == n)
      ToDouble(r, 0, 1, radius);
    else
    {
      radiusMode = RADIUS_VAN_DER_WAALS;
      if (!z.empty())
        vtkWarningMacro("No radius array \"" << (this->RadiusArrayName ? this->RadiusArrayName : "")
                                             << "\": using element van der Waals radii.");
    }
  }
  if (radiusMode != RADIUS_FROM_ARRAY)
  {
    if (z.empty())
    {
      vtkErrorMacro("No radius array and no atomic numbers (\"atom_type\"): cannot size the atoms.");
      return 1;
    }
    const std::vector<double>& table =
      radiusMode == RADIUS_COVALENT ? elements.Covalent : elements.VanDerWaals;
    radius.resize(n);
    for (vtkIdType i = 0; i < n; ++i)
      radius[i] = table[elements.Index(z[i])];
  }
  for (double& r : radius)
    r *= this->RadiusScale;

  // Colour.
  std::vector<unsigned char> rgb;
  if (this->GenerateColors)
  {
    rgb.resize(3 * std::size_t(n));
    int colorMode = this->ColorMode;
    vtkDataArray* source = nullptr;
    if (colorMode == COLOR_FROM_ARRAY)
      source = this->ColorArrayName ? attributes->GetArray(this->ColorArrayName) : nullptr;
    else if (colorMode == COLOR_BY_CHAIN)
      source = attributes->GetArray("chain");
    else if (colorMode == COLOR_BY_RESIDUE)
      source = attributes->GetArray("residue");
    if (colorMode != COLOR_BY_ELEMENT && colorMode != COLOR_RANDOM &&
      (!source || source->GetNumberOfTuples() != n))
    {
      vtkWarningMacro("No colour array \""
        << (colorMode == COLOR_FROM_ARRAY ? (this->ColorArrayName ? this->ColorArrayName : "")
                                          : (colorMode == COLOR_BY_CHAIN ? "chain" : "residue"))
        << "\": colouring by element.");
      colorMode = COLOR_BY_ELEMENT;
      source = nullptr;
    }
    if (colorMode == COLOR_BY_ELEMENT)
    {
      for (vtkIdType i = 0; i < n; ++i)
      {
        const std::size_t e = z.empty() ? 0 : elements.Index(z[i]);
        std::memcpy(&rgb[3 * i], &elements.Rgb[3 * e], 3);
      }
    }
    else if (colorMode == COLOR_RANDOM)
    {
      for (vtkIdType i = 0; i < n; ++i)
      {
        std::uint64_t h = Mix(std::uint64_t(std::uint32_t(this->Seed)) + 0x9e3779b97f4a7c15ULL);
        for (int k = 0; k < 3; ++k)
        {
          std::uint64_t bits;
          const double c = xyz[3 * i + k];
          std::memcpy(&bits, &c, sizeof bits);
          h = Mix(h ^ bits);
        }
        rgb[3 * i] = static_cast<unsigned char>(h);
        rgb[3 * i + 1] = static_cast<unsigned char>(h >> 8);
        rgb[3 * i + 2] = static_cast<unsigned char>(h >> 16);
      }
    }
    else if (source->GetNumberOfComponents() >= 3)
    {
      vtkUnsignedCharArray* uc = vtkUnsignedCharArray::FastDownCast(source);
      if (uc)
      {
        const int nc = uc->GetNumberOfComponents();
        const unsigned char* s = uc->GetPointer(0);
        for (vtkIdType i = 0; i < n; ++i)
          std::memcpy(&rgb[3 * i], s + std::size_t(i) * nc, 3);
      }
      else
      {
        std::vector<double> c;
        ToDouble(source, 0, 3, c);
        double hi = 0;
        for (double v : c)
          hi = std::max(hi, std::isfinite(v) ? v : 0.0);
        const double scale = hi <= 1.0 ? 255.0 : 1.0;
        for (std::size_t i = 0; i < c.size(); ++i)
        {
          const double v = std::isfinite(c[i]) ? c[i] * scale : 0.0;
          rgb[i] = static_cast<unsigned char>(std::lround(std::min(255.0, std::max(0.0, v))));
        }
      }
    }
    else
    {
      std::vector<double> c;
      ToDouble(source, 0, 1, c);
      for (vtkIdType i = 0; i < n; ++i)
        CategoryColor(c[i], &rgb[3 * i]);
    }
  }

  // Plan, allocate exactly, generate.
  sortlast::MolecularInput in;
  in.NumberOfAtoms = std::size_t(n);
  in.Points = xyz.data();
  in.Radius = radius.data();
  in.Colors = rgb.empty() ? nullptr : rgb.data();
  in.NumberOfBonds = bonds.size() / 2;
  in.Bonds = bonds.empty() ? nullptr : bonds.data();
  sortlast::MolecularOptions opt;
  opt.Mode = static_cast<sortlast::TessellationMode>(this->TessellationMode);
  opt.Level = this->Level;
  opt.MaxLevel = this->MaxLevel;
  int placement = this->SpherePlacement;
  if (placement == PLACEMENT_AUTO)
    placement = this->TessellationMode == FIXED_LEVEL ? INSCRIBED : BALANCED;
  opt.Placement = static_cast<sortlast::SpherePlacement>(placement);
  opt.Family = static_cast<sortlast::SphereFamily>(this->SphereFamily);
  opt.PopulateOutput = this->PopulateOutput;
  opt.WorldTolerance = this->WorldTolerance;
  opt.PixelTolerance = this->PixelTolerance;
  for (int k = 0; k < 3; ++k)
  {
    opt.Camera.Position[k] = this->CameraPosition[k];
    opt.Camera.FocalPoint[k] = this->CameraFocalPoint[k];
  }
  opt.Camera.ViewAngle = this->CameraViewAngle;
  opt.Camera.ViewportHeight = this->ViewportHeight;
  opt.Camera.Parallel = this->ParallelProjection;
  opt.Camera.ParallelScale = this->ParallelScale;
  opt.Normals = this->GenerateNormals;
  opt.Colors = this->GenerateColors;
  opt.Bonds = this->GenerateBonds;
  opt.BondRadius = this->BondRadius;
  opt.BondResolution = this->BondResolution;
  opt.Precision = static_cast<sortlast::PointPrecision>(this->OutputPointsPrecision);
  opt.NumberOfThreads = this->NumberOfThreads;
  const sortlast::MolecularPlan plan = sortlast::PlanMolecularSpheres(in, opt);

  this->SkippedRadiusAtoms = static_cast<vtkIdType>(plan.SkippedRadius);
  this->SkippedPositionAtoms = static_cast<vtkIdType>(plan.SkippedPosition);
  this->SkippedBonds = static_cast<vtkIdType>(plan.SkippedBonds);
  this->AtomsOverBound = static_cast<vtkIdType>(plan.AtomsOverBound);
  this->MaxWorldError = plan.MaxWorldError;
  this->MaxPixelError = plan.MaxPixelError;
  if (plan.SkippedRadius || plan.SkippedPosition || plan.SkippedBonds || plan.AtomsOverBound)
  {
    std::ostringstream msg;
    msg << (plan.SkippedRadius + plan.SkippedPosition) << " of " << n << " atoms skipped ("
        << plan.SkippedRadius << " with a NaN, infinite, negative or zero radius, "
        << plan.SkippedPosition << " with a NaN or infinite position), " << plan.SkippedBonds
        << " bonds skipped (to skipped or missing atoms, or of zero length)";
    if (plan.AtomsOverBound)
      msg << "; " << plan.AtomsOverBound << " atoms need more than MaxLevel " << this->MaxLevel
          << " to meet the tolerance (they get MaxLevel)";
    vtkWarningMacro(<< msg.str() << ".");
  }

  const vtkIdType np = plan.NumberOfPoints, nt = plan.NumberOfTriangles;
  sortlast::MolecularOutput out;
  // Arrays: the previous output's when only this filter holds them and they
  // fit exactly (ReuseOutputMemory), else fresh ones of exactly the right size.
  Previous* prev = this->ReuseOutputMemory ? this->Kept.get() : nullptr;
  auto reusable = [](vtkDataArray* a, vtkMTimeType t, int type, vtkIdType tuples, int comps) {
    return a && a->GetReferenceCount() == 1 && a->GetMTime() == t && a->GetDataType() == type &&
      a->GetNumberOfTuples() == tuples && a->GetNumberOfComponents() == comps;
  };
  auto fresh = [](vtkDataArray* a, vtkIdType tuples, int comps) {
    a->SetNumberOfComponents(comps);
    a->SetNumberOfTuples(tuples);
    return vtkSmartPointer<vtkDataArray>::Take(a);
  };
  const bool ids32 = sortlast::Fits32BitIds(plan);
  const int idType = ids32 ? VTK_TYPE_INT32 : VTK_TYPE_INT64;
  vtkSmartPointer<vtkDataArray> pts, nrm, col, off, conn;
  bool reused = false;
  if (prev && reusable(prev->Points, prev->PointsTime, plan.DoublePoints ? VTK_DOUBLE : VTK_FLOAT, np, 3))
  {
    pts = prev->Points;
    reused = true;
  }
  else
    pts = plan.DoublePoints ? fresh(vtkDoubleArray::New(), np, 3) : fresh(vtkFloatArray::New(), np, 3);
  if (this->GenerateNormals)
  {
    if (prev && reusable(prev->Normals, prev->NormalsTime, VTK_FLOAT, np, 3))
      nrm = prev->Normals;
    else
      nrm = fresh(vtkFloatArray::New(), np, 3);
  }
  if (in.Colors)
  {
    if (prev && reusable(prev->Colors, prev->ColorsTime, VTK_UNSIGNED_CHAR, np, 3))
      col = prev->Colors;
    else
      col = fresh(vtkUnsignedCharArray::New(), np, 3);
  }
  const bool topoReusable = prev && reusable(prev->Offsets, prev->OffsetsTime, idType, nt + 1, 1) &&
    reusable(prev->Connectivity, prev->ConnTime, idType, 3 * nt, 1);
  if (topoReusable)
  {
    off = prev->Offsets;
    conn = prev->Connectivity;
  }
  else
  {
    off = ids32 ? fresh(vtkTypeInt32Array::New(), nt + 1, 1) : fresh(vtkTypeInt64Array::New(), nt + 1, 1);
    conn = ids32 ? fresh(vtkTypeInt32Array::New(), 3 * nt, 1) : fresh(vtkTypeInt64Array::New(), 3 * nt, 1);
  }
  // The same levels, bonds and family: the topology (and, without bonds, the
  // normals) already in the reused arrays is what would be written.
  const bool sameShape = prev && prev->AtomLevel == plan.AtomLevel && prev->KeptBonds == plan.KeptBonds &&
    prev->BondResolution == plan.BondResolution && prev->Family == int(plan.Family);
  const bool skipTopology = topoReusable && sameShape;
  const bool skipNormals = skipTopology && plan.KeptBonds.empty() && nrm && nrm.Get() == prev->Normals.Get();
  this->LastReuse = skipTopology ? 2 : (reused ? 1 : 0);

  if (plan.DoublePoints)
    out.PointsD = static_cast<double*>(pts->GetVoidPointer(0));
  else
    out.PointsF = static_cast<float*>(pts->GetVoidPointer(0));
  if (nrm && !skipNormals)
    out.Normals = static_cast<float*>(nrm->GetVoidPointer(0));
  if (col)
    out.Colors = static_cast<unsigned char*>(col->GetVoidPointer(0));
  if (!skipTopology)
  {
    if (ids32)
    {
      out.Offsets32 = static_cast<std::int32_t*>(off->GetVoidPointer(0));
      out.Connectivity32 = static_cast<std::int32_t*>(conn->GetVoidPointer(0));
    }
    else
    {
      out.Offsets64 = static_cast<std::int64_t*>(off->GetVoidPointer(0));
      out.Connectivity64 = static_cast<std::int64_t*>(conn->GetVoidPointer(0));
    }
  }
  // (No id pointers: no cells written. Reused pages are mapped already.)
  opt.PopulateOutput = opt.PopulateOutput && !reused;
  sortlast::GenerateMolecularSpheres(in, opt, plan, out);
  for (vtkDataArray* a : { pts.Get(), nrm.Get(), col.Get() })
    if (a)
      a->Modified();
  if (!skipTopology)
  {
    off->Modified();
    conn->Modified();
  }
  if (nrm)
    nrm->SetName("Normals");
  if (col)
    col->SetName("Colors");

  vtkNew<vtkPoints> outPoints;
  outPoints->SetData(pts);
  vtkNew<vtkCellArray> polys;
  if (ids32)
    polys->SetData(vtkTypeInt32Array::SafeDownCast(off), vtkTypeInt32Array::SafeDownCast(conn));
  else
    polys->SetData(vtkTypeInt64Array::SafeDownCast(off), vtkTypeInt64Array::SafeDownCast(conn));

  if (this->ReuseOutputMemory)
  {
    if (!this->Kept)
      this->Kept.reset(new Previous);
    Previous& k = *this->Kept;
    k.Points = pts;
    k.Normals = nrm;
    k.Colors = col;
    k.Offsets = off;
    k.Connectivity = conn;
    k.PointsTime = pts->GetMTime();
    k.NormalsTime = nrm ? nrm->GetMTime() : 0;
    k.ColorsTime = col ? col->GetMTime() : 0;
    k.OffsetsTime = off->GetMTime();
    k.ConnTime = conn->GetMTime();
    k.AtomLevel = plan.AtomLevel;
    k.KeptBonds = plan.KeptBonds;
    k.BondResolution = plan.BondResolution;
    k.Family = int(plan.Family);
  }
  output->SetPoints(outPoints);
  output->SetPolys(polys);
  if (nrm)
    output->GetPointData()->SetNormals(nrm);
  if (col)
    output->GetPointData()->SetScalars(col);
  return 1;
}

void vtkSortLastMolecularSpheres::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "TessellationMode: " << this->TessellationMode << "\n";
  os << indent << "Level: " << this->Level << "\n";
  os << indent << "MaxLevel: " << this->MaxLevel << "\n";
  os << indent << "SpherePlacement: " << this->SpherePlacement << "\n";
  os << indent << "SphereFamily: " << this->SphereFamily << "\n";
  os << indent << "WorldTolerance: " << this->WorldTolerance << "\n";
  os << indent << "PixelTolerance: " << this->PixelTolerance << "\n";
  os << indent << "CameraPosition: " << this->CameraPosition[0] << " " << this->CameraPosition[1]
     << " " << this->CameraPosition[2] << "\n";
  os << indent << "CameraFocalPoint: " << this->CameraFocalPoint[0] << " "
     << this->CameraFocalPoint[1] << " " << this->CameraFocalPoint[2] << "\n";
  os << indent << "CameraViewAngle: " << this->CameraViewAngle << "\n";
  os << indent << "ViewportHeight: " << this->ViewportHeight << "\n";
  os << indent << "ParallelProjection: " << this->ParallelProjection << "\n";
  os << indent << "ParallelScale: " << this->ParallelScale << "\n";
  os << indent << "RadiusMode: " << this->RadiusMode << "\n";
  os << indent << "RadiusArrayName: " << (this->RadiusArrayName ? this->RadiusArrayName : "(none)") << "\n";
  os << indent << "RadiusScale: " << this->RadiusScale << "\n";
  os << indent << "ColorMode: " << this->ColorMode << "\n";
  os << indent << "ColorArrayName: " << (this->ColorArrayName ? this->ColorArrayName : "(none)") << "\n";
  os << indent << "Seed: " << this->Seed << "\n";
  os << indent << "GenerateNormals: " << this->GenerateNormals << "\n";
  os << indent << "GenerateColors: " << this->GenerateColors << "\n";
  os << indent << "GenerateBonds: " << this->GenerateBonds << "\n";
  os << indent << "BondRadius: " << this->BondRadius << "\n";
  os << indent << "BondResolution: " << this->BondResolution << "\n";
  os << indent << "OutputPointsPrecision: " << this->OutputPointsPrecision << "\n";
  os << indent << "NumberOfThreads: " << this->NumberOfThreads << "\n";
  os << indent << "PopulateOutput: " << this->PopulateOutput << "\n";
  os << indent << "ReuseOutputMemory: " << this->ReuseOutputMemory << "\n";
  os << indent << "LastReuse: " << this->LastReuse << "\n";
  os << indent << "SkippedRadiusAtoms: " << this->SkippedRadiusAtoms << "\n";
  os << indent << "SkippedPositionAtoms: " << this->SkippedPositionAtoms << "\n";
  os << indent << "SkippedBonds: " << this->SkippedBonds << "\n";
  os << indent << "AtomsOverBound: " << this->AtomsOverBound << "\n";
  os << indent << "MaxWorldError: " << this->MaxWorldError << "\n";
  os << indent << "MaxPixelError: " << this->MaxPixelError << "\n";
}
