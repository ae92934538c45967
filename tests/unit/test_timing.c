/* lib/timing: histogram quantiles against the nearest-rank quantile of the same samples
 * sorted (sorted[ceil(q n) - 1]), from a fixed-seed generator. Fine range (< 2 ms): exact;
 * coarse range (2 .. 100 ms): the bin's upper edge, so 0 .. 100 us above the reference;
 * overflow (>= 100 ms): the exact max. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "core/timing.h"

#define N_MAX 20000

/* Quantiles as thousandths, so the reference rank ceil(p n / 1000) is integer arithmetic. */
static const int PERMILLE[] = { 0, 1, 10, 100, 250, 500, 750, 900, 990, 999, 1000 };
#define NQ (int)(sizeof PERMILLE / sizeof PERMILLE[0])

static uint64_t rng = 0x9E3779B97F4A7C15ull; /* fixed seed: the runs are reproducible */
static uint64_t next_u64(void)               /* xorshift64* */
{
    rng ^= rng >> 12;
    rng ^= rng << 25;
    rng ^= rng >> 27;
    return rng * 0x2545F4914F6CDD1Dull;
}
static int64_t uniform(int64_t lo, int64_t hi) { return lo + (int64_t)(next_u64() % (uint64_t)(hi - lo + 1)); }

static int cmp_i64(const void *a, const void *b)
{
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

/* Nearest-rank reference from a sorted copy. */
static int64_t reference(const int64_t *sorted, int64_t n, int permille)
{
    int64_t rank = (permille * n + 999) / 1000;
    if (rank < 1) rank = 1;
    return sorted[rank - 1];
}

static int64_t samples[N_MAX], sorted_s[N_MAX];
static timing_hist_t h;

/* Feeds N samples to a fresh histogram and sorts a copy for the reference. */
static void fill(int64_t n)
{
    timing_init(&h);
    for (int64_t i = 0; i < n; i++) timing_add(&h, samples[i]);
    memcpy(sorted_s, samples, sizeof samples[0] * (size_t)n);
    qsort(sorted_s, (size_t)n, sizeof sorted_s[0], cmp_i64);
}

/* Fine range: every quantile equals the sorted reference exactly; count and max exact. */
static void fine_range_exact(void **state)
{
    const int64_t sizes[] = { 1, 2, 7, 1000, 12345 };
    for (size_t k = 0; k < sizeof sizes / sizeof sizes[0]; k++) {
        int64_t n = sizes[k];
        for (int64_t i = 0; i < n; i++) samples[i] = uniform(0, TIMING_FINE_BINS - 1);
        fill(n);
        assert_int_equal(h.count, n);
        for (int q = 0; q < NQ; q++)
            assert_int_equal(timing_quantile(&h, PERMILLE[q] / 1000.0), reference(sorted_s, n, PERMILLE[q]));
        assert_int_equal(h.max_us, sorted_s[n - 1]);
        timing_summary_t s = timing_summary(&h);
        assert_int_equal(s.count, n);
        assert_int_equal(s.p50, reference(sorted_s, n, 500));
        assert_int_equal(s.p99, reference(sorted_s, n, 990));
        assert_int_equal(s.p999, reference(sorted_s, n, 999));
        assert_int_equal(s.max, sorted_s[n - 1]);
    }
}

/* Coarse range: reference <= quantile <= reference + 100 us (one bin), never above max. */
static void coarse_range_within_a_bin(void **state)
{
    const int64_t n = 15001;
    for (int64_t i = 0; i < n; i++) samples[i] = uniform(TIMING_FINE_BINS, 99999);
    fill(n);
    for (int q = 0; q < NQ; q++) {
        int64_t got = timing_quantile(&h, PERMILLE[q] / 1000.0), ref = reference(sorted_s, n, PERMILLE[q]);
        assert_in_range(got, ref, ref + 100);
        assert_true(got <= sorted_s[n - 1]);
    }
    assert_int_equal(timing_quantile(&h, 1.0), sorted_s[n - 1]); /* max exact */
    assert_int_equal(timing_summary(&h).max, sorted_s[n - 1]);
}

/* Bin edges by hand: 1999 is the last fine bin; 2000..2099 share the bin with upper edge 2100;
 * 2100 starts the next; 99999 is in the last coarse bin (edge 100000). */
static void bin_edges_by_hand(void **state)
{
    timing_init(&h);
    timing_add(&h, 1999);
    timing_add(&h, 2000);
    timing_add(&h, 2099);
    timing_add(&h, 2100);
    timing_add(&h, 99999);
    timing_add(&h, 99999);
    timing_add(&h, 99999);
    timing_add(&h, 100001);
    /* ranks of 8 samples: 1/8 -> 1999; 2/8 and 3/8 -> edge 2100; 4/8 -> edge 2200;
     * 5/8..7/8 -> edge 100000; 8/8 -> max 100001 */
    assert_int_equal(timing_quantile(&h, 0.125), 1999);
    assert_int_equal(timing_quantile(&h, 0.25), 2100);
    assert_int_equal(timing_quantile(&h, 0.375), 2100);
    assert_int_equal(timing_quantile(&h, 0.5), 2200);
    assert_int_equal(timing_quantile(&h, 0.625), 100000);
    assert_int_equal(timing_quantile(&h, 0.875), 100000);
    assert_int_equal(timing_quantile(&h, 1.0), 100001);
    /* an upper edge beyond the largest sample is cut to the max */
    timing_init(&h);
    timing_add(&h, 2050);
    assert_int_equal(timing_quantile(&h, 0.5), 2050);
}

/* All ranges mixed, overflow included: per quantile, the reference's range decides the check. */
static void mixed_ranges(void **state)
{
    const int64_t n = 20000;
    for (int64_t i = 0; i < n; i++) {
        uint64_t r = next_u64() % 100; /* 70 % fine, 25 % coarse, 5 % beyond 100 ms */
        samples[i] = r < 70 ? uniform(0, 1999) : r < 95 ? uniform(2000, 99999) : uniform(100000, 5000000);
    }
    fill(n);
    const int64_t max = sorted_s[n - 1];
    for (int p = 0; p <= 1000; p++) {
        int64_t got = timing_quantile(&h, p / 1000.0), ref = reference(sorted_s, n, p);
        if (ref < TIMING_FINE_BINS) assert_int_equal(got, ref);
        else if (ref < 100000) assert_in_range(got, ref, ref + 100);
        else assert_int_equal(got, max);
    }
    assert_int_equal(h.max_us, max);
    assert_int_equal(h.count, n);
}

/* Negative samples (clock steps) count, as 0: they are the minimum and do not move max. */
static void negative_counts_as_zero(void **state)
{
    timing_init(&h);
    timing_add(&h, -5);
    timing_add(&h, -1000000);
    timing_add(&h, 7);
    assert_int_equal(h.count, 3);
    assert_int_equal(timing_quantile(&h, 0.0), 0);
    assert_int_equal(timing_quantile(&h, 0.5), 0); /* rank 2 of {0, 0, 7} */
    assert_int_equal(timing_quantile(&h, 1.0), 7);
    assert_int_equal(h.max_us, 7);
    /* only negatives: everything 0 but the count */
    timing_init(&h);
    timing_add(&h, -3);
    timing_summary_t s = timing_summary(&h);
    assert_int_equal(s.count, 1);
    assert_int_equal(s.p50, 0);
    assert_int_equal(s.p999, 0);
    assert_int_equal(s.max, 0);
}

/* Beyond 100 ms: still counted, max exact (not a bin edge), high quantiles report it. */
static void overflow_counts_and_max_exact(void **state)
{
    timing_init(&h);
    for (int i = 0; i < 998; i++) timing_add(&h, 10);
    timing_add(&h, 150000);
    timing_add(&h, 250123);
    assert_int_equal(h.count, 1000);
    assert_int_equal(h.max_us, 250123);
    timing_summary_t s = timing_summary(&h);
    assert_int_equal(s.count, 1000);
    assert_int_equal(s.p50, 10);
    assert_int_equal(s.p99, 10);      /* rank 990 */
    assert_int_equal(s.p999, 250123); /* rank 999 = 150000 lies in the overflow bin: max */
    assert_int_equal(s.max, 250123);
    /* a huge sample does not wrap */
    timing_add(&h, INT64_MAX / 2);
    assert_int_equal(h.count, 1001);
    assert_int_equal(timing_quantile(&h, 1.0), INT64_MAX / 2);
}

/* No samples: every statistic is 0. */
static void empty_is_zero(void **state)
{
    timing_init(&h);
    timing_summary_t s = timing_summary(&h);
    assert_int_equal(s.count, 0);
    assert_int_equal(s.p50, 0);
    assert_int_equal(s.p99, 0);
    assert_int_equal(s.p999, 0);
    assert_int_equal(s.max, 0);
    assert_int_equal(timing_quantile(&h, 1.0), 0);
    /* and timing_init really resets a used histogram */
    timing_add(&h, 500);
    timing_init(&h);
    assert_int_equal(timing_quantile(&h, 0.5), 0);
    assert_int_equal(h.count, 0);
}

/* The JSON fragment, byte for byte, for a hand-checked histogram {1, 2, 3, 4}. */
static void json_fragment(void **state)
{
    timing_init(&h);
    for (int i = 1; i <= 4; i++) timing_add(&h, i);
    char *buf = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    assert_non_null(f);
    timing_json(f, "loop", &h);
    assert_int_equal(fclose(f), 0);
    /* p50: rank 2 -> 2; p99: rank ceil(3.96) = 4 -> 4; p999: rank 4 -> 4; mean 10 / 4 */
    assert_string_equal(buf, "\"loop\":{\"count\":4,\"p50\":2,\"p99\":4,\"p999\":4,\"max\":4,\"mean\":2.5}");
    free(buf);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(fine_range_exact),        cmocka_unit_test(coarse_range_within_a_bin),
        cmocka_unit_test(bin_edges_by_hand),       cmocka_unit_test(mixed_ranges),
        cmocka_unit_test(negative_counts_as_zero), cmocka_unit_test(overflow_counts_and_max_exact),
        cmocka_unit_test(empty_is_zero),           cmocka_unit_test(json_fragment),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
