// vtkSortLastIsosurface through the VTK pipeline (no MPI):
// - vtkRTAnalyticSource, 2 contour values: the same triangle count as VTK's
//   vtkFlyingEdges3D (same classification s >= v) and area within 0.5%;
// - pieces 1..7 (UpdatePiece, block split over x, y, z): the union of the pieces' triangles, as coordinate triples, is
//   exactly the serial set, and seam normals are bitwise equal;
// - ComputeScalars: each point carries its contour value; InterpolateAttributes:
//   a linear array (x + 2y + 3z) interpolates exactly;
// - direction matrix + origin + spacing: points land on the analytic sphere;
// - SetInputArrayToProcess picks a non-active array;
// - progress events increase to 1;
// - non-image input: the error names the type, empty output; no crossing: empty.
#include "vtkSortLastIsosurface.h"

#include "vtkCallbackCommand.h"
#include "vtkCellArray.h"
#include "vtkTypeInt32Array.h"
#include "vtkDoubleArray.h"
#include "vtkExecutive.h"
#include "vtkFlyingEdges3D.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkMath.h"
#include "vtkMatrix3x3.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"
#include "vtkRTAnalyticSource.h"
#include "vtkSmartPointer.h"
#include "vtkTriangle.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace
{
int failures = 0;
#define CHECK(c)                                                                                   \
  do                                                                                               \
  {                                                                                                \
    if (!(c))                                                                                      \
    {                                                                                              \
      ++failures;                                                                                  \
      std::printf("%s:%d: FAILED: %s\n", __FILE__, __LINE__, #c);                                  \
    }                                                                                              \
  } while (0)

using Tri = std::array<std::array<double, 3>, 3>;

std::multiset<Tri> Triangles(vtkPolyData* pd)
{
  std::multiset<Tri> out;
  vtkCellArray* polys = pd->GetPolys();
  vtkIdType n;
  const vtkIdType* ids;
  for (polys->InitTraversal(); polys->GetNextCell(n, ids);)
  {
    Tri t;
    for (int k = 0; k < 3; ++k)
      pd->GetPoint(ids[k], t[k].data());
    int f = 0;
    for (int k = 1; k < 3; ++k)
      if (t[k] < t[f])
        f = k;
    out.insert({ t[f], t[(f + 1) % 3], t[(f + 2) % 3] });
  }
  return out;
}

double Area(vtkPolyData* pd)
{
  double a = 0;
  for (const Tri& t : Triangles(pd))
    a += vtkTriangle::TriangleArea(t[0].data(), t[1].data(), t[2].data());
  return a;
}

struct ProgressLog
{
  std::vector<double> Values;
  static void Callback(vtkObject*, unsigned long, void* self, void* data)
  {
    static_cast<ProgressLog*>(self)->Values.push_back(*static_cast<double*>(data));
  }
};

struct ErrorCatcher
{
  std::string Text;
  static void Callback(vtkObject*, unsigned long, void* self, void* data)
  {
    static_cast<ErrorCatcher*>(self)->Text += static_cast<const char*>(data);
  }
};
} // namespace

int TestSortLastIsosurface(int, char*[])
{
  vtkNew<vtkRTAnalyticSource> rt;
  rt->SetWholeExtent(-16, 16, -16, 16, -16, 16);
  vtkNew<vtkSortLastIsosurface> iso;
  iso->SetInputConnection(rt->GetOutputPort());
  iso->SetValue(0, 150);
  iso->SetValue(1, 220);
  iso->ComputeNormalsOn();
  ProgressLog progress;
  vtkNew<vtkCallbackCommand> pcb;
  pcb->SetCallback(ProgressLog::Callback);
  pcb->SetClientData(&progress);
  iso->AddObserver(vtkCommand::ProgressEvent, pcb);
  iso->Update();
  // Progress: several increasing reports, the last one 1.
  bool increasing = progress.Values.size() >= 4;
  for (std::size_t i = 1; i < progress.Values.size(); ++i)
    increasing = increasing && progress.Values[i] >= progress.Values[i - 1];
  std::printf("progress reports: %zu\n", progress.Values.size());
  CHECK(increasing && progress.Values.back() == 1.0);
  vtkNew<vtkPolyData> serial;
  serial->DeepCopy(iso->GetOutput());
  vtkNew<vtkFlyingEdges3D> fe;
  fe->SetInputConnection(rt->GetOutputPort());
  fe->SetValue(0, 150);
  fe->SetValue(1, 220);
  fe->Update();
  const double a = Area(serial), af = Area(fe->GetOutput());
  std::printf("serial: %lld triangles (FlyingEdges %lld), area %.4f (FlyingEdges %.4f)\n",
    static_cast<long long>(serial->GetNumberOfCells()), static_cast<long long>(fe->GetOutput()->GetNumberOfCells()),
    a, af);
  CHECK(serial->GetNumberOfCells() > 1000);
  CHECK(serial->GetNumberOfCells() == fe->GetOutput()->GetNumberOfCells());
  // 32-bit cell storage with offsets 0, 3, 6, ...
  {
    vtkCellArray* ca = iso->GetOutput()->GetPolys();
    bool offsetsOk = !ca->IsStorage64Bit() && ca->GetOffsetsArray32() &&
      ca->GetOffsetsArray32()->GetNumberOfValues() == ca->GetNumberOfCells() + 1;
    for (vtkIdType c = 0; offsetsOk && c <= ca->GetNumberOfCells(); ++c)
      offsetsOk = ca->GetOffsetsArray32()->GetValue(c) == 3 * c;
    std::printf("32-bit cells: %d\n", offsetsOk ? 1 : 0);
    CHECK(offsetsOk);
  }
  CHECK(std::fabs(a / af - 1) < 0.005);

  // Scalars: the contour value of each point, contiguous per value.
  vtkDataArray* s = serial->GetPointData()->GetArray("RTData");
  CHECK(s && s->GetNumberOfTuples() == serial->GetNumberOfPoints());
  int wrong = 0;
  for (vtkIdType i = 0; s && i < s->GetNumberOfTuples(); ++i)
    wrong += s->GetTuple1(i) != 150 && s->GetTuple1(i) != 220;
  CHECK(wrong == 0);

  // Pieces: union = serial, seam normals equal.
  const std::multiset<Tri> ref = Triangles(serial);
  std::map<std::array<double, 3>, std::array<double, 3>> normals;
  for (vtkIdType i = 0; i < serial->GetNumberOfPoints(); ++i)
  {
    std::array<double, 3> p, n;
    serial->GetPoint(i, p.data());
    serial->GetPointData()->GetNormals()->GetTuple(i, n.data());
    normals[p] = n;
  }
  for (int pieces = 1; pieces <= 7; ++pieces)
  {
    std::multiset<Tri> got;
    int normalDiff = 0;
    for (int p = 0; p < pieces; ++p)
    {
      iso->UpdatePiece(p, pieces, 0);
      vtkPolyData* out = iso->GetOutput();
      const auto t = Triangles(out);
      got.insert(t.begin(), t.end());
      for (vtkIdType i = 0; i < out->GetNumberOfPoints(); ++i)
      {
        std::array<double, 3> q, n;
        out->GetPoint(i, q.data());
        out->GetPointData()->GetNormals()->GetTuple(i, n.data());
        auto it = normals.find(q);
        normalDiff += it == normals.end() || it->second != n;
      }
    }
    std::printf("%d pieces: %zu triangles, equal to serial %d, normals differing %d\n", pieces, got.size(),
      got == ref, normalDiff);
    CHECK(got == ref);
    CHECK(normalDiff == 0);
  }
  iso->UpdatePiece(0, 1, 0);

  // Direction matrix, origin, spacing; a chosen non-active array; attributes.
  vtkNew<vtkImageData> img;
  const int n = 31;
  img->SetDimensions(n, n, n);
  img->SetOrigin(5, -3, 2);
  img->SetSpacing(0.05, 0.06, 0.07);
  const double c = std::cos(0.4), sn = std::sin(0.4);
  img->SetDirectionMatrix(c, -sn, 0, sn, c, 0, 0, 0, 1);
  vtkNew<vtkDoubleArray> dist, lin, other;
  dist->SetName("dist");
  lin->SetName("lin");
  other->SetName("other");
  dist->SetNumberOfTuples(n * n * n);
  lin->SetNumberOfTuples(n * n * n);
  other->SetNumberOfTuples(n * n * n);
  double center[3];
  {
    const int ci[3] = { n / 2, n / 2, n / 2 };
    img->TransformIndexToPhysicalPoint(ci, center);
  }
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
      {
        const int ijk[3] = { i, j, k };
        double p[3];
        img->TransformIndexToPhysicalPoint(ijk, p);
        const vtkIdType id = (static_cast<vtkIdType>(k) * n + j) * n + i;
        dist->SetValue(id, std::sqrt(vtkMath::Distance2BetweenPoints(p, center)));
        lin->SetValue(id, p[0] + 2 * p[1] + 3 * p[2]);
        other->SetValue(id, -1);
      }
  img->GetPointData()->SetScalars(other);
  img->GetPointData()->AddArray(dist);
  img->GetPointData()->AddArray(lin);
  vtkNew<vtkSortLastIsosurface> iso2;
  iso2->SetInputData(img);
  iso2->SetInputArrayToProcess(0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, "dist");
  iso2->SetValue(0, 0.6);
  iso2->InterpolateAttributesOn();
  iso2->Update();
  vtkPolyData* o2 = iso2->GetOutput();
  double maxErr = 0, maxLin = 0;
  vtkDataArray* li = o2->GetPointData()->GetArray("lin");
  CHECK(li != nullptr);
  for (vtkIdType i = 0; li && i < o2->GetNumberOfPoints(); ++i)
  {
    double p[3];
    o2->GetPoint(i, p);
    maxErr = std::max(maxErr, std::fabs(std::sqrt(vtkMath::Distance2BetweenPoints(p, center)) - 0.6));
    maxLin = std::max(maxLin, std::fabs(li->GetTuple1(i) - (p[0] + 2 * p[1] + 3 * p[2])));
  }
  std::printf("rotated grid: %lld triangles, max |r - R| %.2e (spacing 0.05), attribute error %.2e\n",
    static_cast<long long>(o2->GetNumberOfCells()), maxErr, maxLin);
  CHECK(o2->GetNumberOfCells() > 500);
  CHECK(maxErr < 0.05 * 0.05);
  CHECK(maxLin < 1e-4); // float points
  CHECK(std::fabs(Area(o2) / (4 * vtkMath::Pi() * 0.36) - 1) < 0.01);

  // No crossing: empty, no error.
  iso2->SetValue(0, 100.0);
  iso2->Update();
  CHECK(iso2->GetOutput()->GetNumberOfCells() == 0 && iso2->GetOutput()->GetNumberOfPoints() == 0);

  // Non-image input: a clear error.
  ErrorCatcher catcher;
  vtkNew<vtkCallbackCommand> cb;
  cb->SetCallback(ErrorCatcher::Callback);
  cb->SetClientData(&catcher);
  vtkNew<vtkSortLastIsosurface> iso3;
  iso3->AddObserver(vtkCommand::ErrorEvent, cb);
  iso3->GetExecutive()->AddObserver(vtkCommand::ErrorEvent, cb);
  iso3->SetInputData(serial);
  iso3->SetValue(0, 1);
  iso3->Update();
  std::printf("non-image input error: %s\n", catcher.Text.c_str());
  CHECK(catcher.Text.find("needs vtkImageData input") != std::string::npos);
  CHECK(catcher.Text.find("vtkPolyData") != std::string::npos);
  CHECK(iso3->GetOutput()->GetNumberOfCells() == 0);

  std::printf("%s\n", failures ? "FAILED" : "OK");
  return failures ? 1 : 0;
}

int main(int argc, char* argv[])
{
  return TestSortLastIsosurface(argc, argv);
}
