#include "slCompositeDirectSend.h"

namespace sortlast
{

bool CompositeDirectSend::Exchange(int rank, int p2, std::size_t* lo, std::size_t* hi)
{
  // All-to-all of final spans as pairwise exchanges.
  FinalSpan(rank, p2, this->N, lo, hi);
  bool ok = true;
  for (int k = 1; k < p2; ++k)
  {
    const int partner = rank ^ k;
    std::size_t b, e;
    FinalSpan(partner, p2, this->N, &b, &e);
    const SparseDecode mode = this->KeepMode(rank, partner, k == p2 - 1);
    ok = this->ExchangeSpan(partner, TagSwap, b, e, *lo, *hi, mode) && ok;
  }
  return ok;
}

} // namespace sortlast
