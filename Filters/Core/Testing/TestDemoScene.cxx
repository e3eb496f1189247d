// The demo scene: deterministic, no overlapping atoms (checked brute force),
// pieces partition the atoms exactly.
#include "slCheck.h"
#include "slDemoScene.h"

#include <vector>

int main()
{
  const sortlast::DemoAtoms a = sortlast::GenerateDemoAtoms(1500, 7, 0.3);
  const sortlast::DemoAtoms b = sortlast::GenerateDemoAtoms(1500, 7, 0.3);
  SL_CHECK(a.Size() > 1400 && a.Size() <= 1500);
  SL_CHECK(a.Points == b.Points && a.Radius == b.Radius && a.AtomicNumber == b.AtomicNumber);

  int overlaps = 0;
  for (std::size_t i = 0; i < a.Size(); ++i)
    for (std::size_t j = i + 1; j < a.Size(); ++j)
    {
      double d2 = 0;
      for (int k = 0; k < 3; ++k)
      {
        const double d = a.Points[3 * i + k] - a.Points[3 * j + k];
        d2 += d * d;
      }
      const double rr = a.Radius[i] + a.Radius[j];
      overlaps += d2 < rr * rr;
    }
  SL_CHECK(overlaps == 0);

  for (int pieces : { 1, 2, 3, 7 })
  {
    std::vector<int> seen(a.Size(), 0);
    for (int p = 0; p < pieces; ++p)
      for (std::size_t i : sortlast::SelectPiece(a, p, pieces))
        seen[i]++;
    bool once = true;
    for (int s : seen)
      once = once && s == 1;
    SL_CHECK(once);
  }
  SL_CHECK(sortlast::SelectPiece(a, 3, 3).empty());
  SL_CHECK(sortlast::GenerateDemoAtoms(0, 1, 0.3).Size() == 0);
  SL_CHECK(sortlast::GenerateDemoAtoms(-5, 1, 0.3).Size() == 0);
  return sortlast::test::Result();
}
