/* timing.h - loop timing statistics without allocation per sample: a fixed histogram in a
 * caller-owned struct (1 us bins to 2 ms, then 100 us bins to 100 ms, then overflow). */
#ifndef HILRIG_TIMING_H
#define HILRIG_TIMING_H

#include <stdint.h>
#include <stdio.h>

#define TIMING_FINE_BINS 2000  /* 0 .. 1999 us, 1 us wide */
#define TIMING_COARSE_BINS 980 /* 2 ms .. 100 ms, 100 us wide */
#define TIMING_BINS (TIMING_FINE_BINS + TIMING_COARSE_BINS + 1)

typedef struct {
    uint32_t bins[TIMING_BINS];
    int64_t count, max_us;
    int64_t sum_us; /* for the mean: a wall time per tick is a mean, its floor too */
} timing_hist_t;

typedef struct {
    int64_t count, p50, p99, p999, max;
    double mean;
} timing_summary_t;

void timing_init(timing_hist_t *h);
void timing_add(timing_hist_t *h, int64_t us); /* negative samples count as 0 */
/* Upper edge of the bin holding quantile Q (0..1) of the samples; max is exact. */
int64_t timing_quantile(const timing_hist_t *h, double q);
timing_summary_t timing_summary(const timing_hist_t *h);
/* Writes "NAME":{"count":..,"p50":..,"p99":..,"p999":..,"max":..,"mean":..} (no trailing comma). */
void timing_json(FILE *out, const char *name, const timing_hist_t *h);
/* A histogram and its name in a stats JSON. */
typedef struct {
    const char *name;
    const timing_hist_t *h;
} timing_named_t;
/* Writes ,"NAME":{...} for each of the N of LIST (inside an object, after its first member). */
void timing_json_each(FILE *out, const timing_named_t *list, size_t n);

#endif
