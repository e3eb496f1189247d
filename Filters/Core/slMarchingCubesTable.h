// SortLast filters core: the marching-cubes case table, generated here.
//
// Built programmatically (not copied from anywhere) the first time it is
// asked for, from three rules:
//   1. On each cube face the contour is a set of segments between crossed
//      edges. A face with two crossed edges has one segment. An ambiguous face
//      (inside corners on a diagonal, four crossed edges) always gets the two
//      segments that cut off the two INSIDE corners ("inside corners are
//      separated"). The rule reads only the face's four corner signs, so the
//      two cells sharing a face draw the same segments: crack-free.
//   2. Segments are oriented so that, looking at the face from outside the
//      cube, the inside corners lie to the left. Every crossed edge then has
//      exactly one outgoing and one incoming segment, so the segments chain
//      into closed loops.
//   3. Each loop is cut into a fan of (length - 2) triangles. Every loop edge
//      is shared with the neighbour cell's loop across that face and every fan
//      diagonal with the next fan triangle: on a closed surface every edge has
//      exactly two triangles.
// The winding makes each triangle's right-hand normal point from the inside
// (s >= iso) to the outside, i.e. toward decreasing scalar, like VTK's
// contour filters and like the gradient normals (-grad s).
//
// Numbering. Corner v = x + 2y + 4z (x, y, z in {0, 1}); case bit v is set when
// corner v is inside. Edges 0-3 run along x at (y, z) = (0,0) (1,0) (0,1)
// (1,1); edges 4-7 along y at (x, z) = (0,0) (1,0) (0,1) (1,1); edges 8-11
// along z at (x, y) = (0,0) (1,0) (0,1) (1,1).
//
// Not here: the trilinear interpolant's topology (MC33 / asymptotic decider).
#ifndef slMarchingCubesTable_h
#define slMarchingCubesTable_h

#include <cstdint>

namespace sortlast
{

struct MarchingCubesCase
{
  std::uint8_t NumberOfTriangles; // 0 .. 12
  std::uint8_t NumberOfEdges;     // crossed edges (= loop vertices)
  std::uint8_t Edges[36];         // 3 edge numbers per triangle
};

/// The 256 cases, indexed by the corner bit mask.
const MarchingCubesCase* MarchingCubesCases();

/// Corner numbers (0..7) at the two ends of edge e (0..11), lower corner first.
void MarchingCubesEdgeCorners(int e, int& a, int& b);

} // namespace sortlast

#endif
