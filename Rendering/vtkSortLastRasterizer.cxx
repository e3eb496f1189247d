#include "vtkSortLastRasterizer.h"

#include "slClosedSurface.h"   // IsClosedConvexSurface
#include "slRasterTransform.h" // ComputeChunkBounds
#include "slRasterizer.h"

#include "vtkActor.h"
#include "vtkAlgorithm.h"
#include "vtkCamera.h"
#include "vtkCellArray.h"
#include "vtkCellData.h"
#include "vtkCompositeDataIterator.h"
#include "vtkCompositeDataSet.h"
#include "vtkDataArray.h"
#include "vtkDoubleArray.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkLight.h"
#include "vtkLightCollection.h"
#include "vtkMapper.h"
#include "vtkMatrix4x4.h"
#include "vtkObjectFactory.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"
#include "vtkPolyDataMapper.h"
#include "vtkProp.h"
#include "vtkPropCollection.h"
#include "vtkProperty.h"
#include "vtkRenderer.h"
#include "vtkScalarsToColors.h"
#include "vtkSmartPointer.h"
#include "vtkTypeInt32Array.h"
#include "vtkTypeInt64Array.h"
#include "vtkUnsignedCharArray.h"
#include "vtkWeakPointer.h"

#include <chrono>
#include <cmath>
#include <cstdint>
#include <map>
#include <utility>
#include <vector>

namespace
{
using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b)
{
  return std::chrono::duration<double, std::milli>(b - a).count();
}

struct Converted
{
  vtkWeakPointer<vtkActor> Actor;
  vtkSmartPointer<vtkPolyData> Data; // keeps the point array alive
  vtkMTimeType DataTime = 0, MapperTime = 0, LutTime = 0, PropertyTime = 0;
  bool ComputeNormals = false;
  bool Valid = false;
  bool Seen = false;

  const float* PointsFloat = nullptr;
  const double* PointsDouble = nullptr;
  std::size_t NumberOfPoints = 0;
  const float* Normals = nullptr;
  const std::uint8_t* Colors = nullptr;

  std::vector<std::uint32_t> Triangles;
  std::vector<vtkIdType> TriangleCell; // cell id of each triangle (for cell colours)
  std::vector<std::uint8_t> ColorStore;
  std::vector<float> NormalStore;
  std::vector<float> PointsFloatStore;
  std::vector<double> PointsDoubleStore;
  std::vector<float> ColorCoordinates; // InterpolateScalarsBeforeMapping: table coordinate per point
  std::vector<std::uint8_t> ColorTable;
  double Bounds[6] = { 0, 0, 0, 0, 0, 0 };
  std::vector<double> ChunkBounds; // sortlast::RasterMesh::ChunkBounds, with the conversion
  bool ClosedConvex = false;        // sortlast::RasterMesh::ClosedConvex, with the conversion

  // A mesh of this conversion's points and triangles (nothing else set).
  sortlast::RasterMesh Geometry() const
  {
    sortlast::RasterMesh m;
    m.PointsFloat = this->PointsFloat;
    m.PointsDouble = this->PointsDouble;
    m.NumberOfPoints = this->NumberOfPoints;
    m.Triangles = this->Triangles.data();
    m.NumberOfTriangles = this->Triangles.size() / 3;
    return m;
  }
};

template <typename T>
void AppendCells(const T* off, const T* conn, vtkIdType ncells, bool strips, vtkIdType cellBase,
  std::vector<std::uint32_t>& tris, std::vector<vtkIdType>& cells)
{
  for (vtkIdType c = 0; c < ncells; ++c)
  {
    const T b = off[c], e = off[c + 1];
    const T n = e - b;
    const T* p = conn + b;
    if (!strips)
    {
      for (T k = 1; k + 1 < n; ++k)
      {
        tris.push_back(static_cast<std::uint32_t>(p[0]));
        tris.push_back(static_cast<std::uint32_t>(p[k]));
        tris.push_back(static_cast<std::uint32_t>(p[k + 1]));
        cells.push_back(cellBase + c);
      }
    }
    else
    {
      for (T k = 0; k + 2 < n; ++k)
      {
        const bool even = (k % 2) == 0;
        tris.push_back(static_cast<std::uint32_t>(even ? p[k] : p[k + 1]));
        tris.push_back(static_cast<std::uint32_t>(even ? p[k + 1] : p[k]));
        tris.push_back(static_cast<std::uint32_t>(p[k + 2]));
        cells.push_back(cellBase + c);
      }
    }
  }
}

void AppendCellArray(vtkCellArray* ca, bool strips, vtkIdType cellBase, Converted& out)
{
  if (!ca || ca->GetNumberOfCells() == 0)
  {
    return;
  }
  if (ca->IsStorage64Bit())
  {
    AppendCells(ca->GetOffsetsArray64()->GetPointer(0), ca->GetConnectivityArray64()->GetPointer(0),
      ca->GetNumberOfCells(), strips, cellBase, out.Triangles, out.TriangleCell);
  }
  else
  {
    AppendCells(ca->GetOffsetsArray32()->GetPointer(0), ca->GetConnectivityArray32()->GetPointer(0),
      ca->GetNumberOfCells(), strips, cellBase, out.Triangles, out.TriangleCell);
  }
}

// Smooth area-weighted point normals (cross products summed per point).
void ComputeNormals(const Converted& c, std::vector<float>& normals)
{
  normals.assign(3 * c.NumberOfPoints, 0.0f);
  auto P = [&](std::uint32_t i, int k) {
    return c.PointsDouble ? c.PointsDouble[3 * i + k] : static_cast<double>(c.PointsFloat[3 * i + k]);
  };
  const std::size_t nt = c.Triangles.size() / 3;
  for (std::size_t t = 0; t < nt; ++t)
  {
    const std::uint32_t* v = &c.Triangles[3 * t];
    if (v[0] >= c.NumberOfPoints || v[1] >= c.NumberOfPoints || v[2] >= c.NumberOfPoints)
    {
      continue;
    }
    double a[3], b[3];
    for (int k = 0; k < 3; ++k)
    {
      a[k] = P(v[1], k) - P(v[0], k);
      b[k] = P(v[2], k) - P(v[0], k);
    }
    const double n[3] = { a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
      a[0] * b[1] - a[1] * b[0] };
    if (!(std::isfinite(n[0]) && std::isfinite(n[1]) && std::isfinite(n[2])))
    {
      continue;
    }
    for (int j = 0; j < 3; ++j)
    {
      for (int k = 0; k < 3; ++k)
      {
        normals[3 * v[j] + k] += static_cast<float>(n[k]);
      }
    }
  }
}

// Copies a 3-component array of any type to float.
void ToFloat3(vtkDataArray* a, std::vector<float>& out)
{
  const vtkIdType n = a->GetNumberOfTuples();
  out.resize(3 * n);
  if (auto* d = vtkDoubleArray::SafeDownCast(a))
  {
    const double* p = d->GetPointer(0);
    for (vtkIdType i = 0; i < 3 * n; ++i)
    {
      out[i] = static_cast<float>(p[i]);
    }
    return;
  }
  // Other types are rare for normals / points: one conversion per change.
  for (vtkIdType i = 0; i < n; ++i)
  {
    for (int k = 0; k < 3; ++k)
    {
      out[3 * i + k] = static_cast<float>(a->GetComponent(i, k));
    }
  }
}

void CopyMatrix(vtkMatrix4x4* m, double out[16])
{
  for (int i = 0; i < 4; ++i)
  {
    for (int j = 0; j < 4; ++j)
    {
      out[4 * i + j] = m->GetElement(i, j);
    }
  }
}
} // namespace

struct vtkSortLastRasterizer::vtkInternals
{
  sortlast::Rasterizer Rasterizer;
  std::map<std::pair<vtkActor*, vtkPolyData*>, Converted> Cache;
  int Conversions = 0; // cache misses of the BuildScene running

  bool Convert(vtkActor* actor, vtkMapper* mapper, vtkPolyData* pd, bool composite,
    bool computeNormals, Converted& c);
};

bool vtkSortLastRasterizer::vtkInternals::Convert(vtkActor* actor, vtkMapper* mapper,
  vtkPolyData* pd, bool composite, bool computeNormals, Converted& c)
{
  vtkProperty* prop = actor->GetProperty();
  vtkScalarsToColors* lut = mapper->GetLookupTable();
  const vtkMTimeType lutTime = lut ? lut->GetMTime() : 0;
  if (c.Valid && c.Actor.GetPointer() == actor && c.Data.GetPointer() == pd &&
    c.DataTime == pd->GetMTime() && c.MapperTime == mapper->GetMTime() && c.LutTime == lutTime &&
    c.PropertyTime == prop->GetMTime() && c.ComputeNormals == computeNormals)
  {
    return true;
  }
  ++this->Conversions;
  c = Converted();
  c.Actor = actor;
  c.Data = pd;
  c.DataTime = pd->GetMTime();
  c.MapperTime = mapper->GetMTime();
  c.LutTime = lutTime;
  c.PropertyTime = prop->GetMTime();
  c.ComputeNormals = computeNormals;

  vtkPoints* pts = pd->GetPoints();
  if (!pts || pts->GetNumberOfPoints() == 0)
  {
    c.Valid = true; // nothing to draw
    return true;
  }
  const vtkIdType np = pts->GetNumberOfPoints();
  if (static_cast<unsigned long long>(np) >= 0xffffffffull)
  {
    return false;
  }
  c.NumberOfPoints = static_cast<std::size_t>(np);
  if (pts->GetDataType() == VTK_FLOAT)
  {
    c.PointsFloat = static_cast<const float*>(pts->GetVoidPointer(0));
  }
  else if (pts->GetDataType() == VTK_DOUBLE)
  {
    c.PointsDouble = static_cast<const double*>(pts->GetVoidPointer(0));
  }
  else
  {
    c.PointsDoubleStore.resize(3 * c.NumberOfPoints);
    for (vtkIdType i = 0; i < np; ++i)
    {
      pts->GetPoint(i, &c.PointsDoubleStore[3 * i]);
    }
    c.PointsDouble = c.PointsDoubleStore.data();
  }
  pts->GetBounds(c.Bounds);

  const vtkIdType nverts = pd->GetNumberOfVerts(), nlines = pd->GetNumberOfLines();
  const vtkIdType npolys = pd->GetNumberOfPolys();
  AppendCellArray(pd->GetPolys(), false, nverts + nlines, c);
  AppendCellArray(pd->GetStrips(), true, nverts + nlines + npolys, c);
  sortlast::ComputeChunkBounds(c.Geometry(), c.ChunkBounds);
  // (of the points and triangles as read: a per-cell colour expansion below
  // duplicates points, the surface stays the same)
  c.ClosedConvex = sortlast::IsClosedConvexSurface(c.Geometry());

  // Colours through the mapper (its LUT, scalar mode, colour mode).
  bool cellColors = false;
  if (mapper->GetScalarVisibility())
  {
    if (composite)
    {
      mapper->ClearColorArrays(); // the mapper caches one array for one input
    }
    int cellFlag = 0;
    vtkUnsignedCharArray* colors = mapper->MapScalars(pd, 1.0, cellFlag);
    vtkFloatArray* tcoords = mapper->GetColorCoordinates();
    vtkImageData* texture = mapper->GetColorTextureMap();
    if (!colors && tcoords && texture && tcoords->GetNumberOfTuples() == np &&
      texture->GetNumberOfScalarComponents() == 4 && texture->GetScalarType() == VTK_UNSIGNED_CHAR)
    {
      // InterpolateScalarsBeforeMapping (ParaView's default): VTK mapped the
      // scalars to texture coordinates into a colour texture; look each
      // point's colour up there (nearest texel; row 1 is VTK's NaN colour).
      int dims[3];
      texture->GetDimensions(dims);
      const unsigned char* texels = static_cast<const unsigned char*>(texture->GetScalarPointer());
      const float* t = tcoords->GetPointer(0);
      const int nc = tcoords->GetNumberOfComponents();
      c.ColorStore.resize(4 * c.NumberOfPoints);
      // For Phong, a 1D table (texture row 0, then the NaN colour) and a
      // coordinate per point, interpolated per pixel like VTK's texture.
      const int nt = dims[0];
      c.ColorTable.assign(texels, texels + 4 * nt);
      const unsigned char* nanTexel = texels + 4 * static_cast<std::size_t>(dims[1] - 1) * nt;
      c.ColorTable.insert(c.ColorTable.end(), nanTexel, nanTexel + 4);
      c.ColorCoordinates.resize(c.NumberOfPoints);
      for (vtkIdType i = 0; i < np; ++i)
      {
        const float u = t[nc * i];
        int col = static_cast<int>(std::floor(u * dims[0]));
        col = col < 0 ? 0 : (col >= dims[0] ? dims[0] - 1 : col);
        int row = 0;
        if (nc > 1 && dims[1] > 1 && t[nc * i + 1] > 0.5f)
        {
          row = dims[1] - 1;
        }
        c.ColorCoordinates[i] = row ? (nt + 0.5f) / (nt + 1) : std::min(1.0f, std::max(0.0f, u)) * nt / (nt + 1);
        const unsigned char* px = texels + 4 * (static_cast<std::size_t>(row) * dims[0] + col);
        std::copy(px, px + 4, &c.ColorStore[4 * i]);
      }
    }
    else if (colors && colors->GetNumberOfComponents() == 4)
    {
      const std::uint8_t* p = colors->GetPointer(0);
      const vtkIdType nc = colors->GetNumberOfTuples();
      if (cellFlag == 0 && nc == np)
      {
        c.ColorStore.assign(p, p + 4 * nc);
      }
      else if (cellFlag == 1)
      {
        c.ColorStore.assign(p, p + 4 * nc);
        cellColors = true;
      }
      else if (nc > 0)
      {
        // field-data colouring: VTK uses one tuple; take the first
        c.ColorStore.assign(4 * c.NumberOfPoints, 0);
        for (std::size_t i = 0; i < c.NumberOfPoints; ++i)
        {
          std::copy(p, p + 4, &c.ColorStore[4 * i]);
        }
      }
    }
    if (composite)
    {
      mapper->ClearColorArrays();
    }
  }

  // Normals.
  const bool flat = prop->GetInterpolation() == VTK_FLAT;
  vtkDataArray* normals = pd->GetPointData()->GetNormals();
  if (!flat && normals && normals->GetNumberOfComponents() == 3 && normals->GetNumberOfTuples() == np)
  {
    if (auto* f = vtkFloatArray::SafeDownCast(normals))
    {
      c.Normals = f->GetPointer(0);
    }
    else
    {
      ToFloat3(normals, c.NormalStore);
      c.Normals = c.NormalStore.data();
    }
  }
  else if (!flat && computeNormals)
  {
    ComputeNormals(c, c.NormalStore);
    c.Normals = c.NormalStore.data();
  }

  if (cellColors)
  {
    // One colour per cell: give every triangle its own three vertices.
    const std::size_t nt = c.Triangles.size() / 3;
    const std::size_t ncell = c.ColorStore.size() / 4;
    std::vector<double> pd3(9 * nt);
    std::vector<float> nn(c.Normals ? 9 * nt : 0);
    std::vector<std::uint8_t> cc(12 * nt, 0);
    std::vector<std::uint32_t> tris(3 * nt);
    for (std::size_t t = 0; t < nt; ++t)
    {
      const vtkIdType cell = c.TriangleCell[t];
      for (int k = 0; k < 3; ++k)
      {
        std::uint32_t v = c.Triangles[3 * t + k];
        const std::size_t o = 3 * t + k;
        tris[o] = static_cast<std::uint32_t>(o);
        if (v >= c.NumberOfPoints)
        {
          v = 0; // out-of-range index: keep the slot, the triangle degenerates
          pd3[3 * o] = pd3[3 * o + 1] = pd3[3 * o + 2] = std::nan("");
        }
        else
        {
          for (int j = 0; j < 3; ++j)
          {
            pd3[3 * o + j] = c.PointsDouble ? c.PointsDouble[3 * v + j] : c.PointsFloat[3 * v + j];
          }
        }
        if (c.Normals)
        {
          for (int j = 0; j < 3; ++j)
          {
            nn[3 * o + j] = c.Normals[3 * v + j];
          }
        }
        if (cell >= 0 && static_cast<std::size_t>(cell) < ncell)
        {
          std::copy(&c.ColorStore[4 * cell], &c.ColorStore[4 * cell] + 4, &cc[4 * o]);
        }
      }
    }
    c.PointsDoubleStore.swap(pd3);
    c.PointsDouble = c.PointsDoubleStore.data();
    c.PointsFloat = nullptr;
    c.NumberOfPoints = 3 * nt;
    c.Triangles.swap(tris);
    c.ColorStore.swap(cc);
    if (c.Normals)
    {
      c.NormalStore.swap(nn);
      c.Normals = c.NormalStore.data();
    }
  }
  c.Colors = c.ColorStore.empty() ? nullptr : c.ColorStore.data();
  std::vector<vtkIdType>().swap(c.TriangleCell);
  c.Valid = true;
  return true;
}

vtkStandardNewMacro(vtkSortLastRasterizer);

vtkSortLastRasterizer::vtkSortLastRasterizer()
  : Internals(new vtkInternals)
{
}

vtkSortLastRasterizer::~vtkSortLastRasterizer() = default;

void vtkSortLastRasterizer::ReleaseCache()
{
  this->Internals->Cache.clear();
}

bool vtkSortLastRasterizer::Render(
  vtkRenderer* ren, int width, int height, sortlast::ImageRGBAZ& image)
{
  const auto t0 = Clock::now();
  sortlast::RasterScene scene;
  if (!this->BuildScene(ren, width, height, scene))
  {
    return false;
  }
  const bool ok = this->RenderScene(scene, image);
  this->TotalTime = Ms(t0, Clock::now());
  return ok;
}

bool vtkSortLastRasterizer::BuildScene(
  vtkRenderer* ren, int width, int height, sortlast::RasterScene& scene)
{
  const auto t0 = Clock::now();
  this->NumberOfSkippedProps = 0;
  this->ConvertTime = 0;
  this->Internals->Conversions = 0;
  scene = sortlast::RasterScene();
  if (width <= 0 || height <= 0)
  {
    return true;
  }
  if (!ren)
  {
    vtkErrorMacro("Render: no renderer.");
    return false;
  }
  vtkInternals& in = *this->Internals;
  scene.Width = width;
  scene.Height = height;

  // Camera.
  vtkCamera* cam = ren->GetActiveCamera();
  const double aspect = static_cast<double>(width) / height;
  CopyMatrix(cam->GetViewTransformMatrix(), scene.Camera.View);
  CopyMatrix(cam->GetProjectionTransformMatrix(aspect, -1, 1), scene.Camera.Projection);
  cam->GetPosition(scene.Camera.Position);
  scene.Camera.Parallel = cam->GetParallelProjection() != 0;

  // Lights.
  vtkLightCollection* lights = ren->GetLights();
  int numberOfLights = 0;
  if (lights)
  {
    vtkCollectionSimpleIterator it;
    lights->InitTraversal(it);
    while (vtkLight* l = lights->GetNextLight(it))
    {
      ++numberOfLights;
      if (!l->GetSwitch() || l->GetIntensity() <= 0)
      {
        continue;
      }
      sortlast::RasterLight rl;
      if (l->LightTypeIsHeadlight())
      {
        rl.Type = sortlast::RasterLightType::Headlight;
      }
      else if (l->LightTypeIsCameraLight())
      {
        rl.Type = sortlast::RasterLightType::CameraLight;
        l->GetPosition(rl.Position);
        l->GetFocalPoint(rl.FocalPoint);
      }
      else
      {
        rl.Type = sortlast::RasterLightType::SceneLight;
        l->GetTransformedPosition(rl.Position);
        l->GetTransformedFocalPoint(rl.FocalPoint);
      }
      l->GetDiffuseColor(rl.Color);
      rl.Intensity = l->GetIntensity();
      scene.Lights.push_back(rl);
    }
  }
  if (numberOfLights == 0 && ren->GetAutomaticLightCreation())
  {
    scene.Lights.push_back(sortlast::RasterLight()); // VTK's automatic headlight
  }

  // Actors.
  for (auto& kv : in.Cache)
  {
    kv.second.Seen = false;
  }
  vtkPropCollection* props = ren->GetViewProps();
  vtkCollectionSimpleIterator pit;
  props->InitTraversal(pit);
  while (vtkProp* prop = props->GetNextProp(pit))
  {
    if (!prop->GetVisibility())
    {
      continue;
    }
    vtkActor* actor = vtkActor::SafeDownCast(prop);
    vtkMapper* mapper = actor ? actor->GetMapper() : nullptr;
    if (!actor || !mapper || actor->HasTranslucentPolygonalGeometry() ||
      actor->GetProperty()->GetRepresentation() != VTK_SURFACE)
    {
      ++this->NumberOfSkippedProps;
      continue;
    }
    vtkAlgorithm* up = mapper->GetStatic() ? nullptr : mapper->GetInputAlgorithm();
    if (up) // as vtkPolyDataMapper::Render does (Static mappers are not updated)
    {
      if (auto* pdm = vtkPolyDataMapper::SafeDownCast(mapper))
      {
        up->UpdatePiece(pdm->GetPiece(), pdm->GetNumberOfPieces(), pdm->GetGhostLevel());
      }
      else
      {
        up->Update();
      }
    }
    vtkDataObject* input = mapper->GetInputDataObject(0, 0);
    std::vector<vtkPolyData*> leaves;
    bool composite = false;
    if (auto* pd = vtkPolyData::SafeDownCast(input))
    {
      leaves.push_back(pd);
    }
    else if (auto* cd = vtkCompositeDataSet::SafeDownCast(input))
    {
      composite = true;
      vtkSmartPointer<vtkCompositeDataIterator> iter;
      iter.TakeReference(cd->NewIterator());
      for (iter->InitTraversal(); !iter->IsDoneWithTraversal(); iter->GoToNextItem())
      {
        if (auto* leaf = vtkPolyData::SafeDownCast(iter->GetCurrentDataObject()))
        {
          leaves.push_back(leaf);
        }
      }
    }
    if (leaves.empty())
    {
      ++this->NumberOfSkippedProps;
      continue;
    }
    double matrix[16];
    CopyMatrix(actor->GetMatrix(), matrix);
    vtkProperty* p = actor->GetProperty();
    sortlast::RasterMaterial mat;
    mat.Ambient = p->GetAmbient();
    mat.Diffuse = p->GetDiffuse();
    mat.Specular = p->GetSpecular();
    mat.SpecularPower = p->GetSpecularPower();
    p->GetAmbientColor(mat.AmbientColor);
    p->GetDiffuseColor(mat.DiffuseColor);
    p->GetSpecularColor(mat.SpecularColor);
    mat.Opacity = p->GetOpacity();
    for (vtkPolyData* leaf : leaves)
    {
      Converted& c = in.Cache[std::make_pair(actor, leaf)];
      const bool ok = in.Convert(actor, mapper, leaf, composite, this->ComputePointNormals, c);
      c.Seen = true;
      if (!ok)
      {
        vtkErrorMacro("Render: a polydata with 2^32 points or more is not supported.");
        c.Valid = false;
        continue;
      }
      if (c.Triangles.empty())
      {
        continue;
      }
      sortlast::RasterMesh m = c.Geometry();
      m.Normals = c.Normals;
      m.Colors = c.Colors;
      if (!c.ColorCoordinates.empty() && c.ColorCoordinates.size() == c.NumberOfPoints)
      {
        m.ColorCoordinates = c.ColorCoordinates.data();
        m.ColorTable = c.ColorTable.data();
        m.ColorTableSize = static_cast<int>(c.ColorTable.size() / 4);
      }
      std::copy(matrix, matrix + 16, m.Matrix);
      m.Material = mat;
      m.HasBounds = true;
      std::copy(c.Bounds, c.Bounds + 6, m.Bounds);
      if (c.ChunkBounds.size() == 6 * ((m.NumberOfTriangles + sortlast::RasterChunkTriangles - 1) /
                                      sortlast::RasterChunkTriangles))
      {
        m.ChunkBounds = c.ChunkBounds.data();
      }
      // as vtkOpenGLProperty: with both set, only back faces are culled
      m.BackfaceCulling = p->GetBackfaceCulling() != 0;
      m.FrontfaceCulling = p->GetFrontfaceCulling() != 0 && !m.BackfaceCulling;
      m.Lighting = p->GetLighting();
      m.ClosedConvex = c.ClosedConvex;
      scene.Meshes.push_back(m);
    }
  }
  for (auto it = in.Cache.begin(); it != in.Cache.end();)
  {
    it = it->second.Seen ? std::next(it) : in.Cache.erase(it);
  }
  this->ConvertTime = Ms(t0, Clock::now());
  this->NumberOfConvertedMeshes = this->Internals->Conversions;
  return true;
}

bool vtkSortLastRasterizer::RenderScene(
  const sortlast::RasterScene& scene, sortlast::ImageRGBAZ& image)
{
  const auto t0 = Clock::now();
  this->NumberOfTriangles = 0;
  this->NumberOfRejectedTriangles = this->NumberOfCulledTriangles = 0;
  this->NumberOfRasterizedTriangles = 0;
  this->NumberOfHiddenTriangles = 0;
  this->DrawnInReverse = false;
  this->DrawnSorted = false;
  this->NumberOfTiePixels = 0;
  this->TransformTime = this->SetupTime = this->RasterTime = 0;
  this->ShadeTime = this->TotalTime = 0;
  if (scene.Width <= 0 || scene.Height <= 0)
  {
    image.Resize(0, 0);
    return true;
  }
  vtkInternals& in = *this->Internals;
  sortlast::RasterOptions options;
  options.Shading = static_cast<sortlast::RasterShading>(this->ShadingMode);
  options.NumberOfThreads = this->NumberOfThreads;
  options.MeasureSetup = this->MeasureSetup;
  options.ThreadSplit = static_cast<sortlast::RasterOptions::Split>(this->ThreadSplit);
  options.CullHiddenBackfaces = this->CullHiddenBackfaces;
  sortlast::RasterStats st;
  std::string error;
  if (!in.Rasterizer.Render(scene, options, image, &st, &error))
  {
    vtkErrorMacro("Render: " << error);
    return false;
  }
  this->NumberOfTriangles = static_cast<vtkIdType>(st.TrianglesSubmitted);
  this->NumberOfRejectedTriangles = static_cast<vtkIdType>(st.TrianglesRejected);
  this->NumberOfCulledTriangles = static_cast<vtkIdType>(st.TrianglesCulled + st.TrianglesEmpty);
  this->NumberOfRasterizedTriangles = static_cast<vtkIdType>(st.TrianglesRasterized);
  this->NumberOfHiddenTriangles = static_cast<vtkIdType>(st.TrianglesHidden);
  this->DrawnInReverse = st.Reversed;
  this->DrawnSorted = st.Sorted;
  this->NumberOfTiePixels = static_cast<vtkIdType>(st.TiePixels);
  this->TransformTime = st.TransformMs;
  this->SetupTime = st.SetupMs;
  this->RasterTime = st.RasterMs;
  this->ShadeTime = st.ShadeMs;
  this->TotalTime = Ms(t0, Clock::now());
  return true;
}

void vtkSortLastRasterizer::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "ShadingMode: " << this->ShadingMode << "\n";
  os << indent << "NumberOfThreads: " << this->NumberOfThreads << "\n";
  os << indent << "ComputePointNormals: " << this->ComputePointNormals << "\n";
  os << indent << "MeasureSetup: " << this->MeasureSetup << "\n";
  os << indent << "ThreadSplit: " << this->ThreadSplit << "\n";
  os << indent << "CullHiddenBackfaces: " << this->CullHiddenBackfaces << "\n";
  os << indent << "NumberOfTriangles: " << this->NumberOfTriangles << "\n";
  os << indent << "NumberOfRasterizedTriangles: " << this->NumberOfRasterizedTriangles << "\n";
  os << indent << "NumberOfHiddenTriangles: " << this->NumberOfHiddenTriangles << "\n";
  os << indent << "DrawnInReverse: " << this->DrawnInReverse << "\n";
  os << indent << "NumberOfSkippedProps: " << this->NumberOfSkippedProps << "\n";
  os << indent << "Times (ms): convert " << this->ConvertTime << ", transform "
     << this->TransformTime << ", setup " << this->SetupTime << ", raster " << this->RasterTime
     << ", shade " << this->ShadeTime << ", total " << this->TotalTime << "\n";
  os << indent << "CachedLeaves: " << this->Internals->Cache.size() << "\n";
}
