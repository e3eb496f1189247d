#include "vtkSortLastDemoScene.h"

#include "vtkCellArray.h"
#include "vtkFloatArray.h"
#include "vtkIdTypeArray.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkIntArray.h"
#include "vtkObjectFactory.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"
#include "vtkStreamingDemandDrivenPipeline.h"

#include "slDemoScene.h"

vtkStandardNewMacro(vtkSortLastDemoScene);

vtkSortLastDemoScene::vtkSortLastDemoScene()
{
  this->SetNumberOfInputPorts(0);
}

int vtkSortLastDemoScene::RequestInformation(
  vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector)
{
  outputVector->GetInformationObject(0)->Set(CAN_HANDLE_PIECE_REQUEST(), 1);
  return 1;
}

int vtkSortLastDemoScene::RequestData(
  vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector)
{
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  vtkPolyData* output = vtkPolyData::GetData(outInfo);
  const int piece = outInfo->Get(vtkStreamingDemandDrivenPipeline::UPDATE_PIECE_NUMBER());
  const int pieces = outInfo->Get(vtkStreamingDemandDrivenPipeline::UPDATE_NUMBER_OF_PIECES());

  // Every piece generates the whole set (cheap, deterministic) and keeps its slab.
  const sortlast::DemoAtoms atoms =
    sortlast::GenerateDemoAtoms(this->NumberOfAtoms, static_cast<unsigned>(this->Seed), this->PackingFraction);
  const std::vector<std::size_t> mine = sortlast::SelectPiece(atoms, piece, pieces);
  const vtkIdType n = static_cast<vtkIdType>(mine.size());

  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  points->SetNumberOfPoints(n);
  vtkNew<vtkFloatArray> radius;
  radius->SetName("radius");
  radius->SetNumberOfTuples(n);
  vtkNew<vtkIntArray> type;
  type->SetName("atom_type");
  type->SetNumberOfTuples(n);
  vtkNew<vtkIdTypeArray> conn;
  conn->SetNumberOfTuples(n);
  vtkNew<vtkIdTypeArray> offsets;
  offsets->SetNumberOfTuples(n + 1);

  double* p = static_cast<double*>(points->GetVoidPointer(0));
  for (vtkIdType i = 0; i < n; ++i)
  {
    const std::size_t a = mine[i];
    p[3 * i + 0] = atoms.Points[3 * a + 0];
    p[3 * i + 1] = atoms.Points[3 * a + 1];
    p[3 * i + 2] = atoms.Points[3 * a + 2];
    radius->SetValue(i, atoms.Radius[a]);
    type->SetValue(i, atoms.AtomicNumber[a]);
    conn->SetValue(i, i);
    offsets->SetValue(i, i);
  }
  offsets->SetValue(n, n);
  vtkNew<vtkCellArray> verts;
  verts->SetData(offsets, conn);

  output->SetPoints(points);
  output->SetVerts(verts);
  output->GetPointData()->AddArray(radius);
  output->GetPointData()->AddArray(type);
  output->GetPointData()->SetActiveScalars("radius");
  return 1;
}

void vtkSortLastDemoScene::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "NumberOfAtoms: " << this->NumberOfAtoms << "\n";
  os << indent << "Seed: " << this->Seed << "\n";
  os << indent << "PackingFraction: " << this->PackingFraction << "\n";
}
