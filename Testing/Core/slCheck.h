// Minimal checks for the plain C++ core tests (no VTK, no framework).
//   SL_CHECK(cond)            records a failure with file:line and the text
//   SL_CHECK_NEAR(a, b, tol)  |a - b| <= tol, printing both values
//   return sortlast::test::Result();  at the end of main: 0 only if all passed
#ifndef slCheck_h
#define slCheck_h

#include <cmath>
#include <cstdio>

namespace sortlast
{
namespace test
{
inline int& Failures()
{
  static int failures = 0;
  return failures;
}
inline int& Checks()
{
  static int checks = 0;
  return checks;
}
inline int Result()
{
  std::printf("%d checks, %d failed\n", Checks(), Failures());
  return (Failures() == 0 && Checks() > 0) ? 0 : 1;
}
}
}

#define SL_CHECK(cond)                                                                             \
  do                                                                                               \
  {                                                                                                \
    ++sortlast::test::Checks();                                                                    \
    if (!(cond))                                                                                   \
    {                                                                                              \
      ++sortlast::test::Failures();                                                                \
      std::printf("%s:%d: FAILED: %s\n", __FILE__, __LINE__, #cond);                               \
    }                                                                                              \
  } while (0)

#define SL_CHECK_NEAR(a, b, tol)                                                                   \
  do                                                                                               \
  {                                                                                                \
    ++sortlast::test::Checks();                                                                    \
    const double sl_a_ = (a), sl_b_ = (b);                                                         \
    if (!(std::fabs(sl_a_ - sl_b_) <= (tol)))                                                      \
    {                                                                                              \
      ++sortlast::test::Failures();                                                                \
      std::printf("%s:%d: FAILED: %s = %.17g, %s = %.17g, tolerance %g\n", __FILE__, __LINE__, #a, \
        sl_a_, #b, sl_b_, static_cast<double>(tol));                                               \
    }                                                                                              \
  } while (0)

#endif
