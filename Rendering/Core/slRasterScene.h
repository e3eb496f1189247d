// SortLast rasterizer core, stage 0: the input.
//
// A RasterScene is everything the software rasterizer reads, as plain arrays
// the caller owns (the VTK adapter points them into vtkPolyData / its own
// converted copies; tests fill them by hand):
//   - meshes: triangles as 3 point indices each, points as float or double
//     xyz, optional per-point normals (float xyz), optional per-point RGBA8
//     colours (else one colour), a 4x4 double modeling matrix and a material
//     (VTK's vtkProperty model: ambient, diffuse, specular, specular power,
//     ambient/diffuse/specular colours, opacity);
//   - the camera: view and projection matrices as VTK/OpenGL give them
//     (row-major, column vectors: clip = Projection * View * Model * p, clip z
//     in [-w, w], i.e. vtkCamera::GetCompositeProjectionTransformMatrix's
//     convention), the camera position in world coordinates, the image size;
//   - lights: directional lights in VTK's model: a headlight, camera lights
//     (position / focal point given in camera-light coordinates) and scene
//     lights (world coordinates), each with a colour and an intensity, as a
//     vtkLightKit produces them.
//
// Does not: own data, hold textures, translucency, lines/points, positional
// (spot) light attenuation or cones (a positional light is taken as a
// directional light from its position towards its focal point).
#ifndef slRasterScene_h
#define slRasterScene_h

#include <cstddef>
#include <cstdint>
#include <vector>

namespace sortlast
{

enum class RasterShading : int
{
  Flat = 0,    // one lighting evaluation per triangle with its face normal
  Gouraud = 1, // lighting per vertex, colours interpolated (the default)
  Phong = 2    // normals and positions interpolated, lighting per pixel
};

/// vtkProperty's lighting model. Colours are linear RGB in [0, 1]; when a
/// mesh has per-point colours they replace AmbientColor and DiffuseColor
/// (VTK's default scalar material mode), their alpha multiplies Opacity.
struct RasterMaterial
{
  double Ambient = 0.0;
  double Diffuse = 1.0;
  double Specular = 0.0;
  double SpecularPower = 1.0;
  double AmbientColor[3] = { 1, 1, 1 };
  double DiffuseColor[3] = { 1, 1, 1 };
  double SpecularColor[3] = { 1, 1, 1 };
  double Opacity = 1.0;
};

// Triangles per chunk of RasterMesh::ChunkBounds. (32: Sorted frames of the
// benchmark's molecules hide 348k triangles instead of 334k with 64 and
// cost 12 % less CPU; 16 hides 350k but costs more per chunk.)
constexpr std::size_t RasterChunkTriangles = 32;

struct RasterMesh
{
  // Points: exactly one of PointsFloat / PointsDouble, 3 values per point.
  const float* PointsFloat = nullptr;
  const double* PointsDouble = nullptr;
  std::size_t NumberOfPoints = 0;
  // Triangles: 3 indices per triangle into the points. Indices out of range
  // make the triangle count as culled, never a crash.
  const std::uint32_t* Triangles = nullptr;
  std::size_t NumberOfTriangles = 0;
  // Optional per-point normals (3 floats per point, any length; normalized
  // after transformation). Without them Gouraud and Phong use face normals.
  const float* Normals = nullptr;
  // Optional per-point colours, RGBA8 (4 bytes per point); else Color.
  const std::uint8_t* Colors = nullptr;
  std::uint8_t Color[4] = { 255, 255, 255, 255 };
  // Optional colour-table coordinates (VTK's InterpolateScalarsBeforeMapping):
  // one float per point in [0, 1] into ColorTable (ColorTableSize RGBA8
  // entries, nearest entry). Phong interpolates the coordinate per pixel and
  // looks the colour up there (what VTK's colour texture does); Gouraud and
  // flat use Colors, which the caller fills with the per-point lookups.
  const float* ColorCoordinates = nullptr;
  const std::uint8_t* ColorTable = nullptr;
  int ColorTableSize = 0;
  // Modeling matrix, row-major (vtkMatrix4x4::Element order), p' = M p.
  double Matrix[16] = { 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1 };
  RasterMaterial Material;
  // Optional bounds of the points in model coordinates (xmin, xmax, ymin,
  // ymax, zmin, zmax) for the trivial frustum reject; HasBounds false = none.
  bool HasBounds = false;
  double Bounds[6] = { 0, 0, 0, 0, 0, 0 };
  // Optional bounds per chunk of RasterChunkTriangles consecutive triangles
  // (the last chunk may be shorter), 6 doubles per chunk as Bounds, in model
  // coordinates, of the finite points its triangles index (ComputeChunkBounds
  // in slRasterTransform.h fills them; a caller caches them with the mesh).
  // With several threads drawing bands, a chunk whose rows all lie in one
  // band is walked by that band's thread only (the others would draw nothing
  // of it). Same image either way; wrong bounds give a wrong image.
  const double* ChunkBounds = nullptr;
  bool BackfaceCulling = false;
  bool FrontfaceCulling = false;
  // vtkProperty::Lighting: false draws ambient + diffuse colour, unlit.
  bool Lighting = true;
  // The caller's promise that every connected component of the mesh is a
  // closed, outward-wound convex surface (IsClosedConvexSurface in
  // slClosedSurface.h decides it; cache it with the mesh). Its back faces are
  // then hidden whenever the whole mesh lies in front of the near plane, and
  // the rasterizer culls them (RasterOptions::CullHiddenBackfaces). A wrong
  // promise gives a wrong image.
  bool ClosedConvex = false;
};

struct RasterCamera
{
  double View[16] = { 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1 };
  double Projection[16] = { 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1 };
  // Eye position in world coordinates (used to keep the transform relative
  // to the camera; View must agree with it).
  double Position[3] = { 0, 0, 0 };
  // True for a parallel projection (view direction is then constant).
  bool Parallel = false;
};

enum class RasterLightType : int
{
  Headlight = 0,   // at the camera, pointing where it looks
  CameraLight = 1, // Position / FocalPoint in camera-light coordinates (VTK)
  SceneLight = 2   // Position / FocalPoint in world coordinates
};

struct RasterLight
{
  RasterLightType Type = RasterLightType::Headlight;
  double Position[3] = { 0, 0, 1 };
  double FocalPoint[3] = { 0, 0, 0 };
  double Color[3] = { 1, 1, 1 }; // vtkLight::DiffuseColor
  double Intensity = 1.0;
};

struct RasterScene
{
  std::vector<RasterMesh> Meshes;
  RasterCamera Camera;
  // Switched-on lights. None: unlit (ambient + diffuse colour), as VTK does
  // with every light switched off.
  std::vector<RasterLight> Lights;
  int Width = 0;
  int Height = 0;
};

} // namespace sortlast

#endif
