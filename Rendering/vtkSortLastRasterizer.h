/**
 * @class   vtkSortLastRasterizer
 * @brief   software rasterizer of a vtkRenderer's opaque polygonal actors
 *
 * Reads a vtkRenderer (its visible opaque vtkActors, active camera and
 * lights) and rasterizes it without OpenGL into a sortlast::ImageRGBAZ
 * (RGBA8 + float32 window depth in OpenGL's [0, 1] convention, rows bottom
 * first; uncovered pixels RGBA 0,0,0,0 and depth 1), using the plain C++
 * core in Core/ (slRasterizer.h: transform in double relative to the camera,
 * frustum reject, homogeneous near/far clipping with an x/y guard band,
 * 8-bit sub-pixel fixed point with a top-left fill rule, z-buffer, flat /
 * Gouraud / per-pixel Phong lighting in VTK's OpenGL2 model, std::thread
 * over horizontal bands).
 *
 * What is read, per visible actor without translucent geometry
 * (HasTranslucentPolygonalGeometry() false: opacity 1, opaque colours) whose
 * property's representation is VTK_SURFACE:
 * - the mapper's input: a vtkPolyData, or the vtkPolyData leaves of a
 *   composite input (vtkCompositePolyDataMapper(2)); polygons (fan
 *   triangulated, i.e. assumed convex, like VTK's OpenGL mapper) and triangle
 *   strips; vertices and lines are not drawn;
 * - the actor's matrix (position, orientation, scale, user matrix);
 * - vtkProperty ambient / diffuse / specular / specular power / colours /
 *   opacity / back- and front-face culling / Lighting (off: unlit ambient +
 *   diffuse colour); Interpolation FLAT draws that actor with face normals;
 * - scalar colouring: the mapper's vtkMapper::MapScalars (its lookup table,
 *   scalar mode, colour mode, range), once per leaf per change; point colours
 *   are interpolated, cell colours are per triangle. With
 *   InterpolateScalarsBeforeMapping (ParaView's default) VTK maps to a colour
 *   texture instead: PHONG then interpolates the texture coordinate per pixel
 *   and looks the colour up (nearest texel), as VTK does; FLAT and GOURAUD
 *   look each point's colour up and interpolate colours;
 * - point normals if the input has them; otherwise face normals (what VTK's
 *   OpenGL mapper does without normals), or, with ComputePointNormals on,
 *   smooth area-weighted point normals computed here;
 * - ren's active camera at aspect width/height (perspective or parallel)
 *   and ren's switched-on lights (headlight, camera lights, scene lights,
 *   a light kit's), each as a directional light with intensity and colour.
 *   No light at all and AutomaticLightCreation on: one headlight, as VTK.
 *
 * Converted geometry (triangle indices, colours, normals, the points' bounds
 * and per-chunk bounds: sortlast::RasterMesh::ChunkBounds) is cached per actor
 * and leaf, keyed on the MTimes of the data, the mapper, its lookup table and
 * the property, so repeated frames only transform and rasterize. Entries of
 * actors no longer rendered are dropped.
 *
 * Does not: draw the background, 2D actors, volumes, translucent actors,
 * wireframe / point representations, lines or vertices, textures (those
 * props are skipped and counted in NumberOfSkippedProps); does not touch
 * OpenGL or the render window.
 */
#ifndef vtkSortLastRasterizer_h
#define vtkSortLastRasterizer_h

#include "SortLastRenderingModule.h"
#include "vtkObject.h"
#include "slImage.h"       // for sortlast::ImageRGBAZ
#include "slRasterScene.h" // for sortlast::RasterScene

#include <memory>

class vtkRenderer;

class SORTLASTRENDERING_EXPORT vtkSortLastRasterizer : public vtkObject
{
public:
  static vtkSortLastRasterizer* New();
  vtkTypeMacro(vtkSortLastRasterizer, vtkObject);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  enum ShadingModes
  {
    FLAT = 0,
    GOURAUD = 1,
    PHONG = 2
  };

  ///@{
  /// FLAT (lighting per triangle, face normal), GOURAUD (per vertex,
  /// interpolated; default) or PHONG (per pixel, deferred).
  vtkSetClampMacro(ShadingMode, int, FLAT, PHONG);
  vtkGetMacro(ShadingMode, int);
  ///@}

  ///@{
  /// Rasterizer threads; 0 (default) = all cores.
  vtkSetMacro(NumberOfThreads, int);
  vtkGetMacro(NumberOfThreads, int);
  ///@}

  ///@{
  /// Compute smooth point normals for inputs without normals (default off:
  /// face normals, like VTK's OpenGL mapper).
  vtkSetMacro(ComputePointNormals, bool);
  vtkGetMacro(ComputePointNormals, bool);
  vtkBooleanMacro(ComputePointNormals, bool);
  ///@}

  ///@{
  /// Benchmarks: time the triangle setup alone with an extra pass that draws
  /// nothing (default off). The core fuses setup and raster, so without it
  /// SetupTime is 0 and RasterTime holds both; with it, TotalTime includes
  /// the extra pass.
  vtkSetMacro(MeasureSetup, bool);
  vtkGetMacro(MeasureSetup, bool);
  ///@}

  ///@{
  /// How several threads share the setup + raster (sortlast::RasterOptions::
  /// ThreadSplit; the image is the same): 0 automatic (default), 1 triangle
  /// ranges merged per pixel, 2 bands of rows. Benchmarks and tests.
  vtkSetClampMacro(ThreadSplit, int, 0, 2);
  vtkGetMacro(ThreadSplit, int);
  ///@}

  ///@{
  /// Cull the back faces of polydata made of closed convex surfaces (each
  /// connected piece closed, outward-wound and convex: glyphed spheres,
  /// boxes; decided once per dataset, sortlast::IsClosedConvexSurface) in
  /// frames where the whole dataset lies in front of the near plane: they
  /// cannot be seen then, so the image is the same with about half the
  /// triangles (sortlast::RasterOptions::CullHiddenBackfaces). Default on;
  /// off draws them (tests compare the two).
  vtkSetMacro(CullHiddenBackfaces, bool);
  vtkGetMacro(CullHiddenBackfaces, bool);
  vtkBooleanMacro(CullHiddenBackfaces, bool);
  ///@}

  /// Rasterizes the visible opaque actors of `ren` with its active camera at
  /// aspect width/height and its lights into `image`, resized to width x
  /// height. Uncovered pixels: RGBA 0,0,0,0, depth 1. Width or height <= 0
  /// gives an empty image and true. Returns false (and vtkErrorMacro) on
  /// error (no renderer, viewport over 16384 pixels).
  bool Render(vtkRenderer* ren, int width, int height, sortlast::ImageRGBAZ& image);

  ///@{
  /// Render() in its two halves, for callers that change the scene between
  /// them (vtkSortLastRenderPass's load balancing moves triangles between
  /// ranks). BuildScene reads `ren` into `scene`, whose arrays point into this
  /// object's cache: valid until the next BuildScene/Render/ReleaseCache.
  /// RenderScene rasterizes any scene and sets the triangle counts and stage
  /// times (TotalTime: this call only).
  bool BuildScene(vtkRenderer* ren, int width, int height, sortlast::RasterScene& scene);
  bool RenderScene(const sortlast::RasterScene& scene, sortlast::ImageRGBAZ& image);
  ///@}

  /// Triangles submitted in the last Render.
  vtkGetMacro(NumberOfTriangles, vtkIdType);
  /// Of those: dropped as outside the frustum / as degenerate, NaN, culled
  /// faces / set up and drawn (after clipping, pieces count).
  vtkGetMacro(NumberOfRejectedTriangles, vtkIdType);
  vtkGetMacro(NumberOfCulledTriangles, vtkIdType);
  vtkGetMacro(NumberOfRasterizedTriangles, vtkIdType);
  /// Of the rasterized: skipped whole by the early depth test (behind every
  /// 8 x 8 tile they touch; same image), see sortlast::RasterStats.
  vtkGetMacro(NumberOfHiddenTriangles, vtkIdType);
  /// Whether the last Render drew the triangles last to first (with GL_LESS:
  /// the same image; chosen when the sequence runs away from the camera, so
  /// the early depth test hides more), see sortlast::RasterOptions::DrawOrder.
  vtkGetMacro(DrawnInReverse, bool);
  /// Whether the last Render drew its chunks nearest first (Order::Sorted,
  /// chosen for sequences far from depth order: same image) and at how many
  /// pixels it then redrew a depth tie in submission order.
  vtkGetMacro(DrawnSorted, bool);
  vtkGetMacro(NumberOfTiePixels, vtkIdType);
  /// Meshes the last BuildScene / Render converted from VTK (the others came
  /// from the cache: unchanged actor, data, mapper, lookup table, property).
  vtkGetMacro(NumberOfConvertedMeshes, int);
  /// Props of the last Render that were not drawn (translucent, 2D, volumes,
  /// non-surface representations, mappers without polygonal input).
  vtkGetMacro(NumberOfSkippedProps, int);

  ///@{
  /// Stage times of the last Render in milliseconds: ConvertTime is reading
  /// the VTK scene (cache hits are nearly free), then the core's stages;
  /// TotalTime is the whole call. SetupTime: see MeasureSetup.
  vtkGetMacro(ConvertTime, double);
  vtkGetMacro(TransformTime, double);
  vtkGetMacro(SetupTime, double);
  vtkGetMacro(RasterTime, double);
  vtkGetMacro(ShadeTime, double);
  vtkGetMacro(TotalTime, double);
  ///@}

  /// Drops the geometry cache.
  void ReleaseCache();

protected:
  vtkSortLastRasterizer();
  ~vtkSortLastRasterizer() override;

  int ShadingMode = GOURAUD;
  int NumberOfThreads = 0;
  bool ComputePointNormals = false;
  bool MeasureSetup = false;
  int ThreadSplit = 0;
  bool CullHiddenBackfaces = true;

  vtkIdType NumberOfTriangles = 0;
  vtkIdType NumberOfRejectedTriangles = 0;
  vtkIdType NumberOfCulledTriangles = 0;
  vtkIdType NumberOfRasterizedTriangles = 0;
  vtkIdType NumberOfHiddenTriangles = 0;
  bool DrawnInReverse = false;
  bool DrawnSorted = false;
  vtkIdType NumberOfTiePixels = 0;
  int NumberOfConvertedMeshes = 0;
  int NumberOfSkippedProps = 0;
  double ConvertTime = 0;
  double TransformTime = 0;
  double SetupTime = 0;
  double RasterTime = 0;
  double ShadeTime = 0;
  double TotalTime = 0;

private:
  vtkSortLastRasterizer(const vtkSortLastRasterizer&) = delete;
  void operator=(const vtkSortLastRasterizer&) = delete;

  struct vtkInternals;
  std::unique_ptr<vtkInternals> Internals;
};

#endif
