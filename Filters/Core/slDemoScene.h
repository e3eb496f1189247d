// SortLast filters core: the generated default scene.
//
// A random close-packed "molecule": N atoms of a few elements (H, C, N, O, S,
// with their van der Waals radii) placed by random sequential addition in a
// cube, rejecting overlaps, so the scene looks like packed atoms and needs no
// download. Deterministic: the same (count, seed, packing) gives the same
// atoms on every machine (own uniform generator over std::mt19937, whose
// output sequence the C++ standard fixes).
//
// Not here: bonds, dynamics, anything VTK.
#ifndef slDemoScene_h
#define slDemoScene_h

#include <cstddef>
#include <vector>

namespace sortlast
{

struct DemoAtoms
{
  std::vector<double> Points; // 3 per atom
  std::vector<float> Radius;  // van der Waals radius, Angstrom
  std::vector<int> AtomicNumber;
  std::size_t Size() const { return this->Radius.size(); }
};

/// N atoms at a target packing fraction (sum of sphere volumes / box volume,
/// clamped to [0.01, 0.35]: random sequential addition jams near 0.38).
/// Atoms that find no free place after many tries are dropped, so the result
/// may hold slightly fewer than n atoms at high packing.
DemoAtoms GenerateDemoAtoms(int n, unsigned int seed, double packingFraction);

/// The atoms of piece `piece` of `numberOfPieces`: slabs along x holding equal
/// numbers of atoms (what a spatial domain decomposition gives each rank).
/// Returns indices into `atoms`. Out-of-range pieces get nothing.
std::vector<std::size_t> SelectPiece(const DemoAtoms& atoms, int piece, int numberOfPieces);

} // namespace sortlast

#endif
