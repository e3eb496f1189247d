// SortLast rendering core: load balancing, the seed's distributed triangle
// buffer.
//
// Before rasterizing, every rank's triangles are spread so that each rank
// holds floor or ceil of (total / P) of them. Triangles keep their order:
// rank r's triangles get global numbers after those of ranks 0..r-1, and rank
// q receives the global range [q*T/P, (q+1)*T/P). So the moved triangles and
// the result do not depend on timing, and a rank that already holds its share
// sends nothing.
//
// Stages, each a plain function (testable on its own):
//   FlattenScene     meshes -> self-contained triangles in world coordinates:
//                    points through the modeling matrix in double, normals
//                    through its inverse transpose, per-vertex RGBA8 colour,
//                    a material index. Triangles with an index out of range
//                    are dropped (the rasterizer would cull them too).
//   PlanBalance      counts of every rank -> what this rank sends to and
//                    receives from whom.
//   BalanceTriangles runs both over a Communicator (P-1 paired exchange
//                    rounds: never deadlocks), and BuildBalancedScene turns
//                    the result into a RasterScene for the rasterizer.
//
// Not here: anything VTK or MPI; clipping or culling (the rasterizer does
// it); materials are sent with the triangles that use them. Colour-table
// coordinates (RasterMesh::ColorCoordinates) are not moved: moved triangles
// carry their per-vertex colours, so Phong interpolates colours for them
// instead of looking the table up per pixel.
#ifndef slTriangleBalance_h
#define slTriangleBalance_h

#include "slCommunicator.h"
#include "slRasterScene.h"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace sortlast
{

/// How one source mesh's triangles are drawn: its material, its one colour,
/// whether it had point normals / point colours, its face culling.
struct SoupMaterial
{
  RasterMaterial Material;
  std::uint8_t Color[4] = { 255, 255, 255, 255 };
  std::uint8_t HasNormals = 0; // else the rasterizer uses face normals
  std::uint8_t HasColors = 0;  // per-vertex colours replace Color (as in VTK)
  std::uint8_t BackfaceCulling = 0;
  std::uint8_t FrontfaceCulling = 0;
  std::uint8_t Lighting = 1;
};

/// Triangles with everything needed to draw them, 3 vertices each.
struct TriangleSoup
{
  std::vector<double> Points;          // 9 per triangle, world coordinates
  std::vector<float> Normals;          // 9 per triangle, world (zeros if none)
  std::vector<std::uint8_t> Colors;    // 12 per triangle, RGBA8 per vertex
  std::vector<std::uint32_t> Material; // 1 per triangle, index into Materials
  std::vector<SoupMaterial> Materials;

  std::size_t Size() const { return this->Material.size(); }
  void Clear();
  /// Appends triangles [first, first + count) of `other` (materials remapped).
  void Append(const TriangleSoup& other, std::size_t first, std::size_t count);
};

/// Meshes of `scene` as world-space triangles (see header).
TriangleSoup FlattenScene(const RasterScene& scene);

struct BalanceTransfer
{
  int Peer = 0;
  std::uint64_t First = 0; // first local triangle sent (sends only)
  std::uint64_t Count = 0;
};

struct BalancePlan
{
  std::vector<BalanceTransfer> Sends;    // to other ranks, in increasing peer order
  std::vector<BalanceTransfer> Receives; // from other ranks, in increasing peer order
  std::uint64_t KeepFirst = 0;           // local triangles this rank keeps
  std::uint64_t KeepCount = 0;
  std::uint64_t Total = 0;
};

/// What `rank` sends and receives, given every rank's triangle count.
BalancePlan PlanBalance(const std::vector<std::uint64_t>& counts, int rank);

struct BalanceStats
{
  std::uint64_t TrianglesBefore = 0; // this rank, before
  std::uint64_t TrianglesAfter = 0;  // this rank, after
  std::uint64_t BytesSent = 0;
  std::uint64_t BytesReceived = 0;
  int Messages = 0;
  double Milliseconds = 0;
};

/// Collective over `comm`: every rank calls it with its own soup and gets its
/// balanced share back in `out`, in global order (received from lower ranks,
/// kept, received from higher ranks). False on a communication error.
bool BalanceTriangles(
  Communicator& comm, const TriangleSoup& mine, TriangleSoup& out, BalanceStats* stats = nullptr);

/// A RasterScene over `soup` (one mesh per material, identity matrices) with
/// the camera, lights and size of `like`. `storage` owns the arrays the scene
/// points into: keep it alive, unchanged, while the scene is used.
struct BalancedSceneStorage
{
  std::vector<std::vector<double>> Points;
  std::vector<std::vector<float>> Normals;
  std::vector<std::vector<std::uint8_t>> Colors;
  std::vector<std::vector<std::uint32_t>> Triangles;
};
RasterScene BuildBalancedScene(
  const TriangleSoup& soup, const RasterScene& like, BalancedSceneStorage& storage);

} // namespace sortlast

#endif
