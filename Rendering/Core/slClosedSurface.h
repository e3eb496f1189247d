// SortLast rasterizer core: is a mesh made of closed convex surfaces?
//
// A mesh every connected component of which is the closed, outward-wound
// boundary of a convex solid (a tessellated sphere, a glyphed atom, a box)
// never shows a back face to a camera outside it: along every view ray the
// first surface crossed is a front face of the same component, nearer than
// any back face behind it. So the rasterizer may cull such a mesh's back
// faces without changing the image (RasterMesh::ClosedConvex, used when the
// whole mesh lies in front of the near plane: slRasterTransform's
// PrepareMesh). With opaque surfaces this halves the triangles a molecule
// scene draws.
//
// IsClosedConvexSurface decides it from the indices and the points, in
// double, once per mesh (callers cache it with the mesh):
//   closed    every edge of a triangle is shared by exactly one other
//             triangle, which runs it the other way (triangles with a
//             repeated index have no area and are skipped);
//   convex    every vertex of a component lies on the inner side of the
//             plane of each of its triangles (right-hand rule of the
//             winding = outward), within 1e-6 of the component's size plus
//             8 units in the last place of its largest coordinate (the
//             points' rounding), and some vertex lies strictly inside it
//             (a flat, two-sided sheet is closed but not a solid).
// Refused (false): an index out of range, a non-finite point, a component
// of more than maxComponentPoints points (the test is quadratic in a
// component's size; atoms have ~100), an empty mesh, a component whose
// points are too coarse for its size (that tolerance above 1e-3 of it).
//
// Does not: weld coincident points (a seam of duplicated points is an open
// edge here, so such a mesh is refused: never wrong, only not culled).
#ifndef slClosedSurface_h
#define slClosedSurface_h

#include "slRasterScene.h"

#include <cstddef>

namespace sortlast
{

bool IsClosedConvexSurface(const RasterMesh& mesh, std::size_t maxComponentPoints = 4096);

} // namespace sortlast

#endif
