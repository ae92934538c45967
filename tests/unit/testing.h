/* testing.h - what several unit tests share: a portable random generator (the same draws on
 * every platform, unlike rand()), a relative comparison that names what it compares, and a
 * temporary folder for the files a test writes. Include after cmocka.h; define TESTING_SEED
 * first for a seed of the test's own. */
#ifndef HILRIG_TESTING_H
#define HILRIG_TESTING_H

#include <ftw.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/stat.h>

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

/* The test's temporary folder: tmpdir_make("NAME") in the group setup makes it,
 * /tmp/hilrig-test-NAME-XXXXXX; tmpdir_remove() in the teardown removes it and all in it. */
static char tmpdir[64];

static inline int tmpdir_remove_entry(const char *path, const struct stat *sb, int flag, struct FTW *ftw)
{
    (void)sb;
    (void)flag;
    (void)ftw;
    return remove(path);
}

static inline int tmpdir_make(const char *name)
{
    snprintf(tmpdir, sizeof tmpdir, "/tmp/hilrig-test-%s-XXXXXX", name);
    return mkdtemp(tmpdir) ? 0 : -1;
}

static inline int tmpdir_remove(void) { return nftw(tmpdir, tmpdir_remove_entry, 8, FTW_DEPTH | FTW_PHYS); }

/* Writes TEXT to TMPDIR/NAME; returns the full path (a static buffer, overwritten by the next call). */
static inline const char *write_file(const char *name, const char *text)
{
    static char path[1024];
    snprintf(path, sizeof path, "%s/%s", tmpdir, name);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    assert_true(fputs(text, f) >= 0);
    assert_int_equal(fclose(f), 0);
    return path;
}

#endif
