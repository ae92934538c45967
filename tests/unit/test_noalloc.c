/* Nothing on the 1 kHz path allocates: this binary wraps malloc, calloc and realloc (linked with
 * -Wl,--wrap, see the Makefile) and counts the calls made during 10 000 ticks of every law and
 * of every model's integration, after their set-up (which may allocate). */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "core/record.h"
#include "core/seal.h"
#include "tools/law_trial.h"

static long allocations;
static volatile int counting; /* volatile: GCC knows malloc reads no globals and would move the stores */
void *__real_malloc(size_t n);
void *__real_calloc(size_t n, size_t m);
void *__real_realloc(void *p, size_t n);
void *__wrap_malloc(size_t n)
{
    allocations += counting;
    return __real_malloc(n);
}
void *__wrap_calloc(size_t n, size_t m)
{
    allocations += counting;
    return __real_calloc(n, m);
}
void *__wrap_realloc(void *p, size_t n)
{
    allocations += counting;
    return __real_realloc(p, n);
}

#define TICKS 10000

static rig_config_t cfg;

/* PATH, with the override SET ("KEY=VALUE"; NULL: none) */
static void load(const char *path, const char *set)
{
    char err[ERR_LEN];
    if (rig_config_load(&cfg, path, &set, set ? 1 : 0, err)) fail_msg("%s", err);
}

/* LAW over TICKS states of its own rig, the plant integrating its model in between (the probe
 * law on the expert's stream of law_trial.h: its interpolation on SO(3) each tick). */
static long ticks_of(const char *path, const char *set)
{
    char err[ERR_LEN];
    load(path, set);
    static law_t law;
    if (law_init(&law, &cfg, cfg.controller.law, err)) fail_msg("%s", err);
    model_t *m = &cfg.model.model;
    sim_t *sim = sim_create(m, m->x0, cfg.plant.rtol, cfg.plant.atol, err);
    assert_non_null(sim);
    static law_trial_t trial;
    law_trial_start(&trial, &law, m, sim);
    if (law.probe_stream_timeout_us) law_trial_probe_stream(&trial, cfg.model.p.probe.alpha);

    allocations = 0;
    counting = 1;
    for (int k = 0; k < TICKS; k++) {
        law_trial_step(&trial, 1000);
        if (law_trial_advance(&trial, (k + 1) * 1e-3, err)) break;
    }
    counting = 0;
    sim_destroy(sim);
    law_close(&law);
    return allocations;
}

static void every_law_and_model(void **unused)
{
    static const char *const rigs[] = { "config/probe-r1.yaml", "config/probe.yaml",   "config/exo2.yaml",
                                        "config/flexarm.yaml",  "config/twolink.yaml", "config/penducobot.yaml" };
    for (size_t i = 0; i <= sizeof rigs / sizeof rigs[0]; i++) {
        bool probe_law = i == sizeof rigs / sizeof rigs[0]; /* last: config/probe.yaml with its probe law */
        long n = probe_law ? ticks_of("config/probe.yaml", "controller.law=probe") : ticks_of(rigs[i], NULL);
        print_message("%s (%s, law %s): %ld allocations in %d ticks\n", cfg.doc.path, cfg.model.model.kind,
                      cfg.controller.law, n, TICKS);
        assert_int_equal(n, 0);
    }
    /* the counter itself works */
    counting = 1;
    void *volatile probe = malloc(8); /* volatile: the compiler may not elide the pair */
    free(probe);
    counting = 0;
    assert_int_equal(allocations, 1);
}

/* A process's record on the 1 kHz path: a state sealed, published (no bus here) and put into the
 * record's ring, 10 000 times, the writer draining beside it; its set-up may allocate. */
static void record_put_allocates_nothing(void **unused)
{
    static record_t r;
    static seal_t seal;
    char err[ERR_LEN];
    assert_int_equal(seal_init(&seal, SEAL_PLANT, NULL, 1000000, err), 0);
    assert_int_equal(record_open(&r, "/dev/null", 1 << 23, err), 0);
    static uint8_t buf[400 + SEAL_BYTES];
    long before = allocations;
    counting = 1;
    for (int k = 0; k < TICKS; k++) {
        buf[23] = (uint8_t)k;
        int n = seal_append(&seal, "RIG_STATE", buf, 400, (int)sizeof buf, k);
        record_put(&r, "RIG_STATE", k, buf, n);
    }
    counting = 0;
    record_stats_t st;
    record_sync(&r);
    record_stats(&r, &st);
    print_message("record_put: %ld allocations in %d puts (%lld written, %lld lost)\n", allocations - before, TICKS,
                  (long long)st.events, (long long)st.overflows);
    assert_int_equal(allocations - before, 0);
    assert_int_equal(record_close(&r) == 0, st.overflows == 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = { cmocka_unit_test(every_law_and_model),
                                        cmocka_unit_test(record_put_allocates_nothing) };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
