/* testing.h - what several unit tests share: a portable random generator (the same draws on
 * every platform, unlike rand()) and a relative comparison that names what it compares.
 * Include after cmocka.h; define TESTING_SEED first for a seed of the test's own. */
#ifndef HILRIG_TESTING_H
#define HILRIG_TESTING_H

#include <math.h>
#include <stdint.h>

#ifndef TESTING_SEED
#define TESTING_SEED 0x10b6944f7f752888ull
#endif

static uint64_t rng_state = TESTING_SEED;

/* xorshift64*, uniform in [LO, HI) */
static inline double uniform(double lo, double hi)
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    double u = (double)((rng_state * 2685821657736338717ull) >> 11) / 9007199254740992.0;
    return lo + (hi - lo) * u;
}

/* |a - b| <= rel * max(|b|, scale): relative, SCALE the size of the terms that cancel */
static inline void assert_close(double a, double b, double rel, double scale, const char *what)
{
    double tol = rel * fmax(fabs(b), scale);
    if (!(fabs(a - b) <= tol)) fail_msg("%s: %.17g != %.17g (|diff| %.3g > %.3g)", what, a, b, fabs(a - b), tol);
}

#endif
