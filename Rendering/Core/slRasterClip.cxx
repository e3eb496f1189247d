#include "slRasterClip.h"

#include "slRasterTransform.h"

#include <algorithm>

namespace sortlast
{

namespace
{
// Signed distance to a plane; >= 0 is inside.
inline double Distance(const double* c, int plane, double gx, double gy)
{
  switch (plane)
  {
    case 0: // near: z >= -w
      return c[2] + c[3];
    case 1: // far: z <= w
      return c[3] - c[2];
    case 2: // w >= min
      return c[3] - RasterMinW;
    case 3:
      return c[0] + gx * c[3];
    case 4:
      return gx * c[3] - c[0];
    case 5:
      return c[1] + gy * c[3];
    default:
      return gy * c[3] - c[1];
  }
}
} // namespace

int ClipTriangle(const double* c0, const double* c1, const double* c2, std::uint16_t planes, int width,
  int height, ClipVertex out[RasterMaxClipVertices])
{
  ClipVertex bufA[RasterMaxClipVertices], bufB[RasterMaxClipVertices];
  ClipVertex* cur = bufA;
  ClipVertex* nxt = bufB;
  const double* in[3] = { c0, c1, c2 };
  for (int k = 0; k < 3; ++k)
  {
    std::copy(in[k], in[k] + 4, cur[k].C);
    cur[k].B[0] = cur[k].B[1] = cur[k].B[2] = 0.0;
    cur[k].B[k] = 1.0;
    cur[k].Original = k;
  }
  int n = 3;
  const double gx = RasterGuardBandPixels / std::max(1, width);
  const double gy = RasterGuardBandPixels / std::max(1, height);
  const std::uint16_t bits[7] = { OutNear, OutFar, OutW, OutGuardLeft, OutGuardRight,
    OutGuardBottom, OutGuardTop };
  for (int p = 0; p < 7 && n > 0; ++p)
  {
    if (!(planes & bits[p]))
    {
      continue;
    }
    int m = 0;
    for (int i = 0; i < n; ++i)
    {
      const ClipVertex& a = cur[i];
      const ClipVertex& b = cur[(i + 1) % n];
      const double da = Distance(a.C, p, gx, gy);
      const double db = Distance(b.C, p, gx, gy);
      const bool ina = da >= 0;
      const bool inb = db >= 0;
      if (ina)
      {
        nxt[m++] = a;
      }
      if (ina != inb && m < RasterMaxClipVertices)
      {
        // From the inside vertex to the outside one, whatever the edge direction.
        const ClipVertex& s = ina ? a : b;
        const ClipVertex& o = ina ? b : a;
        const double ds = ina ? da : db;
        const double dout = ina ? db : da;
        const double t = ds / (ds - dout);
        ClipVertex& v = nxt[m++];
        for (int k = 0; k < 4; ++k)
        {
          v.C[k] = s.C[k] + t * (o.C[k] - s.C[k]);
        }
        for (int k = 0; k < 3; ++k)
        {
          v.B[k] = s.B[k] + t * (o.B[k] - s.B[k]);
        }
        v.Original = -1;
      }
    }
    n = m;
    std::swap(cur, nxt);
  }
  for (int i = 0; i < n; ++i)
  {
    out[i] = cur[i];
  }
  return n;
}

} // namespace sortlast
