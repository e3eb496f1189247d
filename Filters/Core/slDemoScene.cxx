#include "slDemoScene.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <unordered_map>

namespace sortlast
{
namespace
{
struct Element
{
  int Z;
  float Radius; // Bondi van der Waals radii
  double Weight; // share of atoms, roughly a protein's
};
const Element Elements[] = { { 1, 1.20f, 0.45 }, { 6, 1.70f, 0.32 }, { 7, 1.55f, 0.09 },
  { 8, 1.52f, 0.12 }, { 16, 1.80f, 0.02 } };

// Uniform in [0,1) from the raw 32-bit output: std::uniform_real_distribution
// is implementation-defined, this is not.
double U01(std::mt19937& g)
{
  return g() * (1.0 / 4294967296.0);
}
}

DemoAtoms GenerateDemoAtoms(int n, unsigned int seed, double packingFraction)
{
  DemoAtoms atoms;
  if (n <= 0)
  {
    return atoms;
  }
  packingFraction = std::min(0.35, std::max(0.01, packingFraction));
  std::mt19937 gen(seed);

  // Pick elements first, so the box can be sized from the real volume.
  std::vector<int> kind(n);
  double volume = 0.0;
  for (int i = 0; i < n; ++i)
  {
    double u = U01(gen), acc = 0.0;
    int k = 0;
    for (; k < 4; ++k)
    {
      acc += Elements[k].Weight;
      if (u < acc)
      {
        break;
      }
    }
    kind[i] = k;
    const double r = Elements[k].Radius;
    volume += 4.0 / 3.0 * M_PI * r * r * r;
  }
  const double side = std::cbrt(volume / packingFraction);
  const double cell = 2.0 * 1.80; // largest diameter: neighbours are within one cell
  const int cells = std::max(1, static_cast<int>(side / cell));
  auto key = [cells](int i, int j, int k) { return (static_cast<long long>(i) * cells + j) * cells + k; };
  std::unordered_map<long long, std::vector<int>> grid;

  atoms.Points.reserve(3 * n);
  atoms.Radius.reserve(n);
  atoms.AtomicNumber.reserve(n);
  for (int i = 0; i < n; ++i)
  {
    const float r = Elements[kind[i]].Radius;
    for (int attempt = 0; attempt < 200; ++attempt)
    {
      const double p[3] = { U01(gen) * side, U01(gen) * side, U01(gen) * side };
      int c[3];
      for (int d = 0; d < 3; ++d)
      {
        c[d] = std::min(cells - 1, static_cast<int>(p[d] / side * cells));
      }
      bool free = true;
      for (int a = c[0] - 1; a <= c[0] + 1 && free; ++a)
        for (int b = c[1] - 1; b <= c[1] + 1 && free; ++b)
          for (int e = c[2] - 1; e <= c[2] + 1 && free; ++e)
          {
            if (a < 0 || b < 0 || e < 0 || a >= cells || b >= cells || e >= cells)
            {
              continue;
            }
            auto it = grid.find(key(a, b, e));
            if (it == grid.end())
            {
              continue;
            }
            for (int j : it->second)
            {
              const double* q = &atoms.Points[3 * j];
              const double dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
              const double rr = r + atoms.Radius[j];
              if (dx * dx + dy * dy + dz * dz < rr * rr)
              {
                free = false;
                break;
              }
            }
          }
      if (free)
      {
        const int id = static_cast<int>(atoms.Radius.size());
        atoms.Points.insert(atoms.Points.end(), p, p + 3);
        atoms.Radius.push_back(r);
        atoms.AtomicNumber.push_back(Elements[kind[i]].Z);
        grid[key(c[0], c[1], c[2])].push_back(id);
        break;
      }
    }
  }
  return atoms;
}

std::vector<std::size_t> SelectPiece(const DemoAtoms& atoms, int piece, int numberOfPieces)
{
  std::vector<std::size_t> result;
  if (numberOfPieces <= 0 || piece < 0 || piece >= numberOfPieces)
  {
    return result;
  }
  std::vector<std::size_t> order(atoms.Size());
  std::iota(order.begin(), order.end(), 0);
  // Ties broken by index so every rank computes the same split.
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const double xa = atoms.Points[3 * a], xb = atoms.Points[3 * b];
    return xa < xb || (xa == xb && a < b);
  });
  const std::size_t n = order.size();
  const std::size_t begin = n * piece / numberOfPieces;
  const std::size_t end = n * (piece + 1) / numberOfPieces;
  result.assign(order.begin() + begin, order.begin() + end);
  std::sort(result.begin(), result.end());
  return result;
}

} // namespace sortlast
