#include "slMarchingCubesTable.h"

#include <array>
#include <cmath>
#include <cstdlib>

namespace sortlast
{
namespace
{

int Corner(int x, int y, int z)
{
  return x + 2 * y + 4 * z;
}

// Edge joining corners a and b (which differ in exactly one coordinate).
int EdgeOf(int a, int b)
{
  const int d = a ^ b;
  const int lo = a < b ? a : b;
  const int x = lo & 1, y = (lo >> 1) & 1, z = (lo >> 2) & 1;
  switch (d)
  {
    case 1: return 0 + y + 2 * z; // along x
    case 2: return 4 + x + 2 * z; // along y
    case 4: return 8 + x + 2 * y; // along z
  }
  std::abort();
}

// The two faces (axis * 2 + side) that contain edge e.
void EdgeFaces(int e, int f[2])
{
  const int axis = e / 4, i = e % 4;
  const int f0 = axis == 0 ? 1 : 0;
  const int f1 = axis == 2 ? 1 : 2;
  f[0] = 2 * f0 + (i & 1);
  f[1] = 2 * f1 + ((i >> 1) & 1);
}

bool SharesFace(int a, int b)
{
  int fa[2], fb[2];
  EdgeFaces(a, fa);
  EdgeFaces(b, fb);
  return fa[0] == fb[0] || fa[0] == fb[1] || fa[1] == fb[0] || fa[1] == fb[1];
}

void Midpoint(int e, double p[3])
{
  int a, b;
  MarchingCubesEdgeCorners(e, a, b);
  for (int d = 0; d < 3; ++d)
    p[d] = 0.5 * (((a >> d) & 1) + ((b >> d) & 1));
}

double Distance(int a, int b)
{
  double p[3], q[3];
  Midpoint(a, p);
  Midpoint(b, q);
  return std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]));
}

struct Table
{
  std::array<MarchingCubesCase, 256> Cases;

  Table()
  {
    // The six faces, corners in counter-clockwise order seen from outside.
    int faces[6][4];
    for (int axis = 0; axis < 3; ++axis)
      for (int side = 0; side < 2; ++side)
      {
        const int u = (axis + 1) % 3, v = (axis + 2) % 3; // e_u x e_v = e_axis
        const int uv[4][2] = { { 0, 0 }, { 1, 0 }, { 1, 1 }, { 0, 1 } };
        int* f = faces[2 * axis + side];
        for (int i = 0; i < 4; ++i)
        {
          int c[3];
          c[axis] = side;
          c[u] = uv[i][0];
          c[v] = uv[i][1];
          f[side ? i : 3 - i] = Corner(c[0], c[1], c[2]); // outward normal -e_axis reverses
        }
      }

    for (int mask = 0; mask < 256; ++mask)
    {
      MarchingCubesCase& out = this->Cases[mask];
      out = MarchingCubesCase{};
      int next[12];
      int crossed = 0;
      for (int& n : next)
        n = -1;
      for (const auto& f : faces)
      {
        bool in[4];
        for (int i = 0; i < 4; ++i)
          in[i] = (mask >> f[i]) & 1;
        // Each maximal counter-clockwise run of inside corners s..t gives one
        // segment from edge (t, t+1) to edge (s-1, s): inside on the left.
        for (int s = 0; s < 4; ++s)
        {
          if (!in[s] || in[(s + 3) % 4])
            continue;
          int t = s;
          while (in[(t + 1) % 4])
            t = (t + 1) % 4;
          const int from = EdgeOf(f[t], f[(t + 1) % 4]);
          const int to = EdgeOf(f[(s + 3) % 4], f[s]);
          if (next[from] != -1)
            std::abort(); // two outgoing segments: the rules above are broken
          next[from] = to;
        }
      }
      for (int e = 0; e < 12; ++e)
      {
        int a, b;
        MarchingCubesEdgeCorners(e, a, b);
        const bool isCrossed = ((mask >> a) & 1) != ((mask >> b) & 1);
        if (isCrossed != (next[e] != -1))
          std::abort();
        crossed += isCrossed;
      }
      out.NumberOfEdges = static_cast<std::uint8_t>(crossed);
      bool seen[12] = {};
      int nt = 0;
      for (int e0 = 0; e0 < 12; ++e0)
      {
        if (next[e0] == -1 || seen[e0])
          continue;
        int loop[12];
        int n = 0;
        for (int e = e0; !seen[e]; e = next[e])
        {
          seen[e] = true;
          loop[n++] = e;
        }
        if (n < 3)
          std::abort();
        // Triangulate the loop without any diagonal between two points on a
        // common face (that chord would lie in the face, where the neighbour
        // cell could draw it too: four triangles on one edge). Among those,
        // the triangulation of least total diagonal length (edge midpoints),
        // by dynamic programming over sub-polygons.
        const double inf = 1e300;
        double cost[12][12] = {};
        int split[12][12] = {};
        auto weight = [&](int i, int j) {
          if (j == i + 1 || (i == 0 && j == n - 1))
            return 0.0;
          if (SharesFace(loop[i], loop[j]))
            return inf;
          return Distance(loop[i], loop[j]);
        };
        for (int len = 2; len < n; ++len)
          for (int i = 0; i + len < n; ++i)
          {
            const int j = i + len;
            cost[i][j] = inf;
            for (int k = i + 1; k < j; ++k)
            {
              const double c = cost[i][k] + cost[k][j] + weight(i, k) + weight(k, j);
              if (c < cost[i][j])
              {
                cost[i][j] = c;
                split[i][j] = k;
              }
            }
          }
        if (!(cost[0][n - 1] < inf))
          std::abort(); // no valid triangulation: the rules above are broken
        // The loop runs with the inside on its left seen from outside the
        // cube; (i, j, k) for i < k < j reverses it, facing away from inside.
        int stack[24][2];
        int top = 0;
        stack[top][0] = 0;
        stack[top][1] = n - 1;
        ++top;
        while (top > 0)
        {
          --top;
          const int i = stack[top][0], j = stack[top][1];
          if (j - i < 2)
            continue;
          const int k = split[i][j];
          out.Edges[3 * nt + 0] = static_cast<std::uint8_t>(loop[i]);
          out.Edges[3 * nt + 1] = static_cast<std::uint8_t>(loop[j]);
          out.Edges[3 * nt + 2] = static_cast<std::uint8_t>(loop[k]);
          ++nt;
          stack[top][0] = i;
          stack[top][1] = k;
          ++top;
          stack[top][0] = k;
          stack[top][1] = j;
          ++top;
        }
      }
      out.NumberOfTriangles = static_cast<std::uint8_t>(nt);
    }
  }
};

} // namespace

void MarchingCubesEdgeCorners(int e, int& a, int& b)
{
  const int axis = e / 4, i = e % 4;
  int lo[3];
  lo[axis] = 0;
  // The two free coordinates, in increasing axis order, take the bits of i.
  const int f0 = axis == 0 ? 1 : 0;
  const int f1 = axis == 2 ? 1 : 2;
  lo[f0] = i & 1;
  lo[f1] = (i >> 1) & 1;
  a = Corner(lo[0], lo[1], lo[2]);
  b = a | (1 << axis);
}

const MarchingCubesCase* MarchingCubesCases()
{
  static const Table table;
  return table.Cases.data();
}

} // namespace sortlast
