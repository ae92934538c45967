/* Plant backends keep their state in the context their open returns (plant/plant.h): two sim
 * backends opened side by side in one process, on memq:// with no other process, run in lockstep
 * open loop (the scenario drives the model, nothing to wait for) and each publishes exactly what
 * it publishes alone: the same number of states, the same state digest (FNV-1a of every state's
 * bytes: bit for bit) and the same integrator statistics. Run one after the other and at the same
 * time on two threads. Run from the repository root (make test does): config/ is read. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <pthread.h>
#include <stdio.h>
#include <string.h>
#include "plant/plant.h"

typedef struct {
    const char *rig;      /* config/<rig>.yaml */
    const char *scenario; /* plant.scenario, relative to the rig file */
} rig_input_t;

typedef struct {
    plant_t p;
    char config[96], set_scenario[160]; /* cli_parse keeps pointers to its arguments */
    void *backend;
    int rc;
    char stats[1024]; /* the backend's stats_json after the run */
} run_t;

static run_t runs[6]; /* large (the plant's histograms): static, not on the stack */

static void open_run(run_t *r, const rig_input_t *in)
{
    memset(r, 0, sizeof *r);
    snprintf(r->config, sizeof r->config, "config/%s.yaml", in->rig);
    snprintf(r->set_scenario, sizeof r->set_scenario, "plant.scenario=%s", in->scenario);
    char *argv[] = { "test_plant_backend",   "--config", r->config,       "--lockstep",
                     "--open-loop",          "--set",    r->set_scenario, "--set",
                     "plant.duration_s=0.6", NULL };
    static const char *const extra[] = { "--open-loop", NULL };
    const cli_spec_t spec = { "test_plant_backend", "", extra, "" };
    cli_parse(&r->p.cli, &spec, (int)(sizeof argv / sizeof argv[0]) - 1, argv, &r->p.cfg);
    r->p.lcm = lcm_create("memq://");
    assert_non_null(r->p.lcm);
    r->p.backend = &plant_backend_sim;
    plant_init(&r->p);
    int status = -1;
    r->backend = r->p.backend->open(&r->p, &status);
    if (!r->backend) fail_msg("%s: open: status %d: %s", in->rig, status, r->p.err);
    assert_int_equal(status, 0);
}

static void *run_thread(void *arg)
{
    run_t *r = arg;
    r->rc = r->p.backend->run(r->backend, &r->p);
    return NULL;
}

static void close_run(run_t *r)
{
    FILE *f = fmemopen(r->stats, sizeof r->stats - 1, "w");
    assert_non_null(f);
    r->p.backend->stats_json(r->backend, &r->p, f);
    fclose(f);
    r->p.backend->close(r->backend, &r->p);
    lcm_destroy(r->p.lcm);
    assert_int_equal(r->rc, 0);
}

static void assert_same_run(const run_t *r, const run_t *alone, const char *what)
{
    if (r->p.k != alone->p.k || r->p.digest != alone->p.digest)
        fail_msg("%s: %lld states, digest %016llx; alone %lld states, digest %016llx", what, (long long)r->p.k + 1,
                 (unsigned long long)r->p.digest, (long long)alone->p.k + 1, (unsigned long long)alone->p.digest);
    assert_string_equal(r->stats, alone->stats);
    assert_memory_equal(&r->p.state, &alone->p.state, sizeof r->p.state); /* the last state, every byte */
}

/* A and B alone, then side by side: opened both before either runs (one after the other, then
 * on two threads at once). */
static void side_by_side(const rig_input_t *a, const rig_input_t *b)
{
    run_t *alone_a = &runs[0], *alone_b = &runs[1];
    open_run(alone_a, a);
    run_thread(alone_a);
    close_run(alone_a);
    open_run(alone_b, b);
    run_thread(alone_b);
    close_run(alone_b);
    assert_int_equal(alone_a->p.k, 600);                 /* 0.6 s at 1 kHz: states 0..600 */
    assert_true(alone_a->p.digest != alone_b->p.digest); /* different runs, or the test proves nothing */

    run_t *seq_a = &runs[2], *seq_b = &runs[3];
    open_run(seq_a, a);
    open_run(seq_b, b);
    run_thread(seq_b); /* B first: A's context has waited, opened, behind B's */
    run_thread(seq_a);
    close_run(seq_a);
    close_run(seq_b);
    assert_same_run(seq_a, alone_a, "A, opened beside B, run after it");
    assert_same_run(seq_b, alone_b, "B, opened after A, run first");

    run_t *par_a = &runs[4], *par_b = &runs[5];
    open_run(par_a, a);
    open_run(par_b, b);
    pthread_t ta, tb;
    assert_int_equal(pthread_create(&ta, NULL, run_thread, par_a), 0);
    assert_int_equal(pthread_create(&tb, NULL, run_thread, par_b), 0);
    pthread_join(ta, NULL);
    pthread_join(tb, NULL);
    close_run(par_b);
    close_run(par_a);
    assert_same_run(par_a, alone_a, "A, run on a thread beside B");
    assert_same_run(par_b, alone_b, "B, run on a thread beside A");
}

/* The same rig, two force profiles. */
static void same_rig_different_inputs(void **unused)
{
    side_by_side(&(rig_input_t){ "twolink", "scenarios/twolink-open-loop.csv" },
                 &(rig_input_t){ "twolink", "scenarios/twolink-human.csv" });
}

/* Two rigs: two models, each with its own Jacobian (CVODE calls it on both at once). */
static void two_rigs(void **unused)
{
    side_by_side(&(rig_input_t){ "exo2", "scenarios/exo2-open-loop.csv" },
                 &(rig_input_t){ "penducobot", "scenarios/penducobot-open-loop.csv" });
}

/* A failed open returns no context, the exit status and the reason, and leaves nothing behind
 * (the next open on the same bus works). */
static void open_failure(void **unused)
{
    run_t *r = &runs[0];
    open_run(r, &(rig_input_t){ "twolink", "scenarios/twolink-open-loop.csv" });
    void *second = NULL;
    int status = -1;
    snprintf(r->p.cfg.plant.scenario, sizeof r->p.cfg.plant.scenario, "/nonexistent/profile.csv");
    second = r->p.backend->open(&r->p, &status);
    assert_null(second);
    assert_int_equal(status, 2);
    assert_non_null(strstr(r->p.err, "plant.scenario: /nonexistent/profile.csv"));
    run_thread(r);
    close_run(r);
    assert_int_equal(r->p.k, 600);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(same_rig_different_inputs),
        cmocka_unit_test(two_rigs),
        cmocka_unit_test(open_failure),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
