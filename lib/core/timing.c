#include "core/timing.h"
#include <math.h>
#include <string.h>

static int bin_of(int64_t us)
{
    if (us < TIMING_FINE_BINS) return (int)us;
    int64_t coarse = (us - TIMING_FINE_BINS) / 100;
    if (coarse < TIMING_COARSE_BINS) return TIMING_FINE_BINS + (int)coarse;
    return TIMING_BINS - 1;
}

static int64_t upper_edge(int bin, int64_t max_us)
{
    if (bin < TIMING_FINE_BINS) return bin;
    if (bin < TIMING_BINS - 1) return TIMING_FINE_BINS + (int64_t)(bin - TIMING_FINE_BINS + 1) * 100;
    return max_us;
}

void timing_init(timing_hist_t *h) { memset(h, 0, sizeof *h); }

void timing_add(timing_hist_t *h, int64_t us)
{
    if (us < 0) us = 0;
    h->bins[bin_of(us)]++;
    h->count++;
    h->sum_us += us;
    if (us > h->max_us) h->max_us = us;
}

int64_t timing_quantile(const timing_hist_t *h, double q)
{
    if (h->count == 0) return 0;
    /* the smallest bin whose cumulative count reaches ceil(q * count) */
    int64_t rank = (int64_t)ceil(q * (double)h->count - 1e-6); /* 0.007 * 20000 is 140.00000000000003 */
    if (rank < 1) rank = 1;
    int64_t seen = 0;
    for (int b = 0; b < TIMING_BINS; b++) {
        seen += h->bins[b];
        if (seen >= rank) {
            int64_t edge = upper_edge(b, h->max_us);
            return edge < h->max_us ? edge : h->max_us;
        }
    }
    return h->max_us;
}

timing_summary_t timing_summary(const timing_hist_t *h)
{
    timing_summary_t s = { h->count,
                           timing_quantile(h, 0.5),
                           timing_quantile(h, 0.99),
                           timing_quantile(h, 0.999),
                           h->max_us,
                           h->count ? (double)h->sum_us / (double)h->count : 0 };
    return s;
}

void timing_json_each(FILE *out, const timing_named_t *list, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        fputc(',', out);
        timing_json(out, list[i].name, list[i].h);
    }
}

void timing_json(FILE *out, const char *name, const timing_hist_t *h)
{
    timing_summary_t s = timing_summary(h);
    fprintf(out, "\"%s\":{\"count\":%lld,\"p50\":%lld,\"p99\":%lld,\"p999\":%lld,\"max\":%lld,\"mean\":%.1f}", name,
            (long long)s.count, (long long)s.p50, (long long)s.p99, (long long)s.p999, (long long)s.max, s.mean);
}
