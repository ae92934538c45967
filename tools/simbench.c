/* rig-simbench: how fast and how accurately the plant's integrator (CVODE BDF) runs a rig's
 * model open loop, beside a fixed-step explicit RK4 written here, at the largest step (the
 * tick over a power of two) that is as accurate. Accuracy is measured against a reference run
 * of CVODE at tight tolerances, as the worst error over the ticks, per state component
 * relative to that component's range. Prints one JSON object.
 *   rig-simbench --config FILE [--set KEY=VALUE ...] [--duration S]
 * The inputs are the rig's open-loop scenario (plant.scenario with joint columns), held over
 * each tick as the plant does. A benchmark, not a test: it reports, it does not judge. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "rig/cli.h"
#include "sim/scenario.h"
#include "sim/sim.h"
#include "core/tick.h"

typedef struct {
    rig_config_t *cfg;
    const cli_t *cli;
    scenario_t scenario;
    int ticks, nx;
    double period_s;
} bench_t;

typedef struct {
    double wall_s, error;
    long rhs;
    int reps;
} result_t;

/* A fresh model per run: regimes (end stops, contact) live in its parameters. */
static model_t *fresh_model(bench_t *b, rig_model_t *rm)
{
    char err[ERR_LEN];
    if (models_load(rm, b->cfg->model_kind, &b->cfg->doc, err)) {
        fprintf(stderr, "rig-simbench: %s\n", err);
        exit(2);
    }
    return &rm->model;
}

static void inputs(bench_t *b, const model_t *m, int k, double *u, double *f)
{
    double raw[MODEL_MAX_U];
    scenario_at(&b->scenario, m, (int64_t)k * b->cfg->period_us, raw, f);
    if (m->saturate) m->saturate(m, raw, u);
    else memcpy(u, raw, sizeof raw);
}

/* CVODE at RTOL, ATOL; the state after every tick into X (ticks * nx). */
static long run_cvode(bench_t *b, double rtol, double atol, double *x)
{
    static rig_model_t rm;
    model_t *m = fresh_model(b, &rm);
    char err[ERR_LEN];
    sim_t *sim = sim_create(m, m->x0, rtol, atol, err);
    if (!sim) {
        fprintf(stderr, "rig-simbench: %s\n", err);
        exit(1);
    }
    double u[MODEL_MAX_U], f[MODEL_MAX_F];
    for (int k = 0; k < b->ticks; k++) {
        inputs(b, m, k, u, f);
        if (sim_advance(sim, (k + 1) * b->period_s, u, f, err)) {
            fprintf(stderr, "rig-simbench: %s\n", err);
            exit(1);
        }
        memcpy(x + (size_t)k * (size_t)b->nx, sim_state(sim), sizeof(double) * (size_t)b->nx);
    }
    long rhs = sim_rhs_evals(sim);
    sim_destroy(sim);
    return rhs;
}

/* Classical RK4 with SUBSTEPS steps per tick; events are caught at step resolution (the sign
 * of each root function compared across a step), which is all a fixed-step method can do. */
static long run_rk4(bench_t *b, int substeps, double *x_out)
{
    static rig_model_t rm;
    model_t *m = fresh_model(b, &rm);
    int n = m->nx;
    double x[MODEL_MAX_X], k1[MODEL_MAX_X], k2[MODEL_MAX_X], k3[MODEL_MAX_X], k4[MODEL_MAX_X], t[MODEL_MAX_X];
    double g0[16], g1[16], u[MODEL_MAX_U], f[MODEL_MAX_F];
    int crossed[16];
    memcpy(x, m->x0, sizeof(double) * (size_t)n);
    double h = b->period_s / substeps;
    long rhs = 0;
    if (m->nroots) m->roots(m, x, g0);
    for (int k = 0; k < b->ticks; k++) {
        inputs(b, m, k, u, f);
        for (int s = 0; s < substeps; s++) {
            m->derivative(m, x, u, f, k1);
            for (int i = 0; i < n; i++) t[i] = x[i] + 0.5 * h * k1[i];
            m->derivative(m, t, u, f, k2);
            for (int i = 0; i < n; i++) t[i] = x[i] + 0.5 * h * k2[i];
            m->derivative(m, t, u, f, k3);
            for (int i = 0; i < n; i++) t[i] = x[i] + h * k3[i];
            m->derivative(m, t, u, f, k4);
            for (int i = 0; i < n; i++) x[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
            rhs += 4;
            if (m->nroots) {
                m->roots(m, x, g1);
                int any = 0;
                for (int r = 0; r < m->nroots; r++) {
                    crossed[r] = (g0[r] < 0 && g1[r] >= 0) ? 1 : (g0[r] > 0 && g1[r] <= 0) ? -1 : 0;
                    any |= crossed[r];
                    g0[r] = g1[r];
                }
                if (any) m->on_root(m, x, crossed);
            }
        }
        memcpy(x_out + (size_t)k * (size_t)n, x, sizeof(double) * (size_t)n);
    }
    return rhs;
}

/* Worst |x - ref| over the ticks, per component relative to the component's range in REF. */
static double error_of(const bench_t *b, const double *x, const double *ref)
{
    double worst = 0;
    for (int i = 0; i < b->nx; i++) {
        double lo = INFINITY, hi = -INFINITY, e = 0;
        for (int k = 0; k < b->ticks; k++) {
            double r = ref[(size_t)k * (size_t)b->nx + (size_t)i];
            lo = fmin(lo, r);
            hi = fmax(hi, r);
            e = fmax(e, fabs(x[(size_t)k * (size_t)b->nx + (size_t)i] - r));
        }
        double range = hi - lo;
        if (range > 1e-12) worst = fmax(worst, e / range);
    }
    return worst;
}

/* Repeats RUN until 0.2 s of wall time (at most 50 times) so short runs are timed fairly. */
#define TIMED(result, call) \
    do { \
        int64_t t0_ = tick_monotonic_us(), spent_ = 0; \
        (result).reps = 0; \
        do { \
            (result).rhs = (call); \
            (result).reps++; \
            spent_ = tick_monotonic_us() - t0_; \
        } while (spent_ < 200000 && (result).reps < 50); \
        (result).wall_s = (double)spent_ * 1e-6 / (result).reps; \
    } while (0)

int main(int argc, char **argv)
{
    static rig_config_t cfg;
    cli_t cli;
    static const char *const extra[] = { "--duration=S", NULL };
    const cli_spec_t spec = { "rig-simbench", "CVODE against a fixed-step RK4 on the rig's model, open loop (JSON).",
                              extra, "  --duration S      simulated seconds (default 2)\n" };
    cli_parse(&cli, &spec, argc, argv, &cfg);
    const char *d = cli_extra(&cli, "--duration");
    double duration = d ? atof(d) : 2.0;
    if (!(duration > 0 && duration < 1000)) {
        fprintf(stderr, "rig-simbench: --duration %s: expected (0, 1000) s\n", d);
        return 2;
    }

    bench_t b = { .cfg = &cfg, .cli = &cli, .period_s = cfg.period_us * 1e-6 };
    b.ticks = (int)llround(duration / b.period_s);
    b.nx = cfg.model.model.nx;
    char err[ERR_LEN];
    if (scenario_load(&b.scenario, cfg.plant.scenario, &cfg.model.model, true, err)) {
        fprintf(stderr, "rig-simbench: %s\n", err);
        return 2;
    }
    size_t n = (size_t)b.ticks * (size_t)b.nx;
    double *ref = malloc(n * sizeof *ref), *x = malloc(n * sizeof *x);
    if (!ref || !x) {
        fprintf(stderr, "rig-simbench: out of memory\n");
        return 1;
    }

    run_cvode(&b, 1e-12, 1e-14, ref);
    result_t cv;
    TIMED(cv, run_cvode(&b, cfg.plant.rtol, cfg.plant.atol, x));
    cv.error = error_of(&b, x, ref);

    /* the largest RK4 step, tick / 2^k, at least as accurate as CVODE; unstable steps blow up */
    result_t rk = { .error = INFINITY };
    int substeps = 1;
    for (; substeps <= 4096; substeps *= 2) {
        run_rk4(&b, substeps, x);
        rk.error = error_of(&b, x, ref);
        if (rk.error <= cv.error) break;
    }
    if (substeps > 4096) substeps = 4096;
    TIMED(rk, run_rk4(&b, substeps, x));
    rk.error = error_of(&b, x, ref);

    printf("{\"rig\":\"%s\",\"model\":\"%s\",\"sim_s\":%g,"
           "\"cvode\":{\"rtol\":%g,\"wall_s\":%.6g,\"rhs_evals\":%ld,\"error\":%.3g,\"realtime_factor\":%.4g},"
           "\"rk4\":{\"step_s\":%.6g,\"wall_s\":%.6g,\"rhs_evals\":%ld,\"error\":%.3g,\"realtime_factor\":%.4g},"
           "\"wall_ratio_rk4_over_cvode\":%.4g,\"rhs_ratio_rk4_over_cvode\":%.4g}\n",
           cfg.name, cfg.model.model.kind, duration, cfg.plant.rtol, cv.wall_s, cv.rhs, cv.error, duration / cv.wall_s,
           b.period_s / substeps, rk.wall_s, rk.rhs, rk.error, duration / rk.wall_s, rk.wall_s / cv.wall_s,
           (double)rk.rhs / (double)cv.rhs);
    free(ref);
    free(x);
    scenario_free(&b.scenario);
    return 0;
}
