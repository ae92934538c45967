/* rig-lawbench: the compute time of one tick of the rig's control law, off the bus: the law
 * steps on states of the rig's own model (integrated in between), and each law_step is timed
 * with CLOCK_MONOTONIC in ns. Prints one JSON line: p50/p99/max in ns and as a share of the
 * period; beside it the integration of each tick with the law's inputs as the plant does it
 * (saturate, CVODE to the next tick, measure: "integrate_ns"), and the model's size (nx, nq)
 * for make bench's scale section. Run it under `valgrind --tool=callgrind --toggle-collect=law_step` for the
 * instruction count per tick (make bench does). A benchmark, not a test.
 *   rig-lawbench --config FILE [--set KEY=VALUE ...] [--ticks N] */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "rig/cli.h"
#include "law_trial.h"

static int64_t now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static int by_value(const void *a, const void *b)
{
    int64_t d = *(const int64_t *)a - *(const int64_t *)b;
    return (d > 0) - (d < 0);
}

typedef struct {
    int64_t p50, p99, max;
} quantiles_t;

/* NS (COUNT samples) sorted in place, and its quantiles. */
static quantiles_t quantiles(int64_t *ns, int count)
{
    qsort(ns, (size_t)count, sizeof ns[0], by_value);
    return (quantiles_t){ ns[count / 2], ns[(int)(0.99 * (count - 1))], ns[count - 1] };
}

int main(int argc, char **argv)
{
    static rig_config_t cfg;
    static law_t law;
    cli_t cli;
    static const char *const extra[] = { "--ticks=N", NULL };
    const cli_spec_t spec = { "rig-lawbench", "Times one tick of the rig's control law (JSON).", extra,
                              "  --ticks N         ticks to time (default 10000)\n" };
    cli_parse(&cli, &spec, argc, argv, &cfg);
    const char *t = cli_extra(&cli, "--ticks");
    int ticks = t ? atoi(t) : 10000;
    if (ticks < 1 || ticks > 10000000) {
        fprintf(stderr, "rig-lawbench: --ticks %s: expected 1 .. 1e7\n", t);
        return 2;
    }
    char err[ERR_LEN];
    if (law_init(&law, &cfg, cfg.controller.law, err)) {
        fprintf(stderr, "rig-lawbench: %s\n", err);
        return 2;
    }
    model_t *m = &cfg.model.model;
    sim_t *sim = sim_create(m, m->x0, cfg.plant.rtol, cfg.plant.atol, err);
    if (!sim) {
        fprintf(stderr, "rig-lawbench: %s\n", err);
        return 1;
    }
    int64_t *ns = malloc(sizeof *ns * (size_t)ticks), *integrate_ns = malloc(sizeof *ns * (size_t)ticks);
    if (!ns || !integrate_ns) return 1;
    static law_trial_t trial;
    law_trial_start(&trial, &law, m, sim);
    if (law.probe_stream_timeout_us) law_trial_probe_stream(&trial, cfg.model.p.probe.alpha);
    for (int k = 0; k < ticks; k++) {
        int64_t t0 = now_ns();
        law_trial_step(&trial, cfg.period_us);
        int64_t t1 = now_ns();
        ns[k] = t1 - t0;
        if (law_trial_advance(&trial, (k + 1) * cfg.period_us * 1e-6, err)) {
            fprintf(stderr, "rig-lawbench: %s\n", err);
            return 1;
        }
        integrate_ns[k] = now_ns() - t1;
    }
    quantiles_t law_q = quantiles(ns, ticks), sim_q = quantiles(integrate_ns, ticks);
    double period_ns = cfg.period_us * 1e3;
    printf("{\"rig\":\"%s\",\"law\":\"%s\",\"ticks\":%d,\"ns\":{\"p50\":%lld,\"p99\":%lld,\"max\":%lld},"
           "\"share_of_period\":{\"p50\":%.3g,\"p99\":%.3g,\"max\":%.3g},"
           "\"integrate_ns\":{\"p50\":%lld,\"p99\":%lld,\"max\":%lld},\"nx\":%d,\"nq\":%d}\n",
           cfg.name, law.name, ticks, (long long)law_q.p50, (long long)law_q.p99, (long long)law_q.max,
           law_q.p50 / period_ns, law_q.p99 / period_ns, law_q.max / period_ns, (long long)sim_q.p50,
           (long long)sim_q.p99, (long long)sim_q.max, m->nx, m->nq);
    free(ns);
    free(integrate_ns);
    sim_destroy(sim);
    return 0;
}
