// Per-rank test images for the compositor tests and benchmark, from known
// geometry, plus the serial reference composite.
//
// Scene: spheres seen along -z under an orthographic projection, each with
// exact depth z(x, y) = cz - sqrt(r^2 - dx^2 - dy^2) (normalised into [0, 1)),
// flat-shaded by a per-sphere colour times a cosine term. Sphere i belongs to
// rank OwnerOf(i); a few spheres are drawn by TWO ranks with the same depth
// and different colours, and a flat square at one depth by every rank with
// its own colour, so the tie rule is exercised. Background pixels carry
// garbage colours and depth 1, 1.5 or +NaN (all "inactive") to check they
// never leak into the composite.
//
// ReferenceComposite is written independently of slZMerge: a plain loop over
// ranks per pixel with float / integer comparisons of the documented rule.
#ifndef TestCompositorScene_h
#define TestCompositorScene_h

#include "slImage.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

namespace sortlast
{
namespace test
{

struct SceneParams
{
  int Width = 64;
  int Height = 48;
  int Ranks = 1;
  int Spheres = 40;
  double RadiusFraction = 0.08; // sphere radius / min(W, H)
  unsigned Seed = 1;
  bool Ties = true;                 // shared spheres and the flat square
  std::vector<char> Empty;          // Empty[r] != 0: rank r draws nothing
  bool GarbageBackground = true;
};

struct Sphere
{
  double X, Y, Z, R;
  std::uint8_t Color[4];
  int Owner, SecondOwner;
};

inline std::vector<Sphere> MakeSpheres(const SceneParams& p)
{
  std::mt19937 g(p.Seed);
  auto uni = [&g]() { return (g() >> 8) * (1.0 / 16777216.0); };
  std::vector<Sphere> s;
  const double m = std::min(p.Width, p.Height);
  for (int i = 0; i < p.Spheres; ++i)
  {
    Sphere a;
    a.X = uni() * p.Width;
    a.Y = uni() * p.Height;
    a.R = std::max(0.75, p.RadiusFraction * m * (0.5 + uni()));
    a.Z = 0.2 + 0.6 * uni();
    for (int c = 0; c < 3; ++c)
    {
      a.Color[c] = static_cast<std::uint8_t>(40 + (g() % 200));
    }
    a.Color[3] = 255;
    a.Owner = static_cast<int>(g() % static_cast<unsigned>(p.Ranks));
    a.SecondOwner = (p.Ties && i % 5 == 0) ? static_cast<int>(g() % static_cast<unsigned>(p.Ranks)) : -1;
    s.push_back(a);
  }
  return s;
}

/// The image of rank `rank`.
inline void RenderRank(const SceneParams& p, const std::vector<Sphere>& spheres, int rank, ImageRGBAZ& im)
{
  im.Resize(p.Width, p.Height);
  const std::size_t n = im.NumberOfPixels();
  std::mt19937 g(p.Seed * 7919u + static_cast<unsigned>(rank));
  for (std::size_t i = 0; i < n; ++i)
  {
    const std::uint32_t v = p.GarbageBackground ? static_cast<std::uint32_t>(g()) : 0u;
    std::memcpy(&im.Color[4 * i], &v, 4);
    const unsigned k = p.GarbageBackground ? (v >> 29) : 0u;
    im.Depth[i] = k == 7 ? std::numeric_limits<float>::quiet_NaN() : (k == 6 ? 1.5f : 1.0f);
  }
  const bool empty = rank < static_cast<int>(p.Empty.size()) && p.Empty[static_cast<std::size_t>(rank)];
  if (empty)
  {
    return;
  }
  const double scale = 1.0 / (2.0 * std::max(p.Width, p.Height));
  for (std::size_t si = 0; si < spheres.size(); ++si)
  {
    const Sphere& a = spheres[si];
    if (a.Owner != rank && a.SecondOwner != rank)
    {
      continue;
    }
    std::uint8_t col[4];
    std::memcpy(col, a.Color, 4);
    if (a.SecondOwner == rank && a.Owner != rank)
    {
      col[0] = static_cast<std::uint8_t>(col[0] ^ 0x5a); // same depth, other colour
    }
    const int x0 = std::max(0, static_cast<int>(std::floor(a.X - a.R)));
    const int x1 = std::min(p.Width - 1, static_cast<int>(std::ceil(a.X + a.R)));
    const int y0 = std::max(0, static_cast<int>(std::floor(a.Y - a.R)));
    const int y1 = std::min(p.Height - 1, static_cast<int>(std::ceil(a.Y + a.R)));
    for (int y = y0; y <= y1; ++y)
    {
      for (int x = x0; x <= x1; ++x)
      {
        const double dx = x + 0.5 - a.X, dy = y + 0.5 - a.Y;
        const double h2 = a.R * a.R - dx * dx - dy * dy;
        if (h2 < 0)
        {
          continue;
        }
        const double h = std::sqrt(h2);
        const float z = static_cast<float>(a.Z - h * scale);
        const std::size_t i = static_cast<std::size_t>(y) * p.Width + x;
        if (!(z < im.Depth[i]) && im.Depth[i] < 1.0f)
        {
          continue; // own z-buffer: nearest of this rank's spheres
        }
        const double shade = 0.3 + 0.7 * (h / a.R);
        im.Depth[i] = z;
        for (int c = 0; c < 3; ++c)
        {
          im.Color[4 * i + c] = static_cast<std::uint8_t>(col[c] * shade);
        }
        im.Color[4 * i + 3] = 255;
      }
    }
  }
  if (p.Ties)
  {
    // A flat square every rank draws at the same depth in its own colour.
    const int sx0 = p.Width / 3, sx1 = (2 * p.Width) / 3, sy0 = p.Height / 3, sy1 = (2 * p.Height) / 3;
    for (int y = sy0; y < sy1; ++y)
    {
      for (int x = sx0; x < sx1; ++x)
      {
        const std::size_t i = static_cast<std::size_t>(y) * p.Width + x;
        if (im.Depth[i] < 0.5f)
        {
          continue;
        }
        im.Depth[i] = 0.5f;
        im.Color[4 * i + 0] = static_cast<std::uint8_t>(17 * rank + 3);
        im.Color[4 * i + 1] = static_cast<std::uint8_t>(200 - 9 * rank);
        im.Color[4 * i + 2] = 90;
        im.Color[4 * i + 3] = 255;
      }
    }
  }
}

/// Serial nearest-depth composite of all ranks with the documented tie rule.
inline void ReferenceComposite(
  const std::vector<ImageRGBAZ>& ranks, const std::uint8_t background[4], ImageRGBAZ& out)
{
  out.Resize(ranks[0].Width, ranks[0].Height);
  const std::size_t n = out.NumberOfPixels();
  for (std::size_t i = 0; i < n; ++i)
  {
    int best = -1;
    float bz = 0;
    std::uint32_t bc = 0;
    for (std::size_t r = 0; r < ranks.size(); ++r)
    {
      const float z = ranks[r].Depth[i];
      if (!(z < 1.0f))
      {
        continue;
      }
      std::uint32_t c = 0;
      for (int k = 3; k >= 0; --k)
      {
        c = (c << 8) | ranks[r].Color[4 * i + static_cast<std::size_t>(k)];
      }
      if (best < 0 || z < bz || (z == bz && c < bc))
      {
        best = static_cast<int>(r);
        bz = z;
        bc = c;
      }
    }
    if (best < 0)
    {
      std::memcpy(&out.Color[4 * i], background, 4);
      out.Depth[i] = 1.0f;
    }
    else
    {
      std::memcpy(&out.Color[4 * i], &ranks[static_cast<std::size_t>(best)].Color[4 * i], 4);
      out.Depth[i] = bz;
    }
  }
}

inline bool SameBytes(const ImageRGBAZ& a, const ImageRGBAZ& b)
{
  return a.Width == b.Width && a.Height == b.Height && a.Color == b.Color &&
    a.Depth.size() == b.Depth.size() &&
    std::memcmp(a.Depth.data(), b.Depth.data(), 4 * a.Depth.size()) == 0;
}

} // namespace test
} // namespace sortlast

#endif
