/* The laws' table (lib/laws/law.h) as the controller uses it: what RIG_STATUS reports of a law
 * after a step that failed, the alpha law's estimator for the overlay, a law closed and
 * initialised again. Run from the repository root. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include <math.h>
#include <string.h>
#include "laws/alpha.h"
#include "laws/law.h"
#include "sim/measure.h"

static rig_config_t cfg;

static void load(const char *path)
{
    char err[ERR_LEN];
    if (rig_config_load(&cfg, path, NULL, 0, err)) fail_msg("%s", err);
}

/* A failed step leaves the status as the last step that succeeded made it, even across an
 * enable (which moves the alpha law's q_alpha): RIG_STATUS reports what the law computed. */
static void status_kept_by_a_failed_step(void **unused)
{
    load("config/flexarm.yaml");
    static law_t law;
    char err[ERR_LEN];
    if (law_init(&law, &cfg, "alpha", err)) fail_msg("%s", err);
    assert_int_equal(law.num_values, 8);
    assert_string_equal(law.value_name[2], "q_alpha");
    const model_t *m = &cfg.model.model;
    double x[MODEL_MAX_X], u[MODEL_MAX_U] = { 0 }, f[MODEL_MAX_F] = { 0 };
    memcpy(x, m->x0, sizeof x);
    x[m->nq] = 0.3; /* the first flexible coordinate: the arm bent */
    msg_state_t s = { .num_joints = m->nq };
    measure_state(&s, m, x, u, f);
    double hold[MSG_MAX_JOINTS], q_ref[MSG_MAX_JOINTS] = { 0.1 }, none[MSG_MAX_JOINTS] = { NAN }, cmd[MSG_MAX_JOINTS];
    for (int i = 0; i < LAW_MAX_VALUES; i++) assert_true(law.value[i] == 0); /* nothing stepped yet */
    law_enable(&law, &s, hold);
    assert_int_equal(law_step(&law, 1000, &s, q_ref, none, none, cmd), 0);
    double reported[LAW_MAX_VALUES];
    memcpy(reported, law.value, sizeof reported);
    assert_true(reported[2] != 0);
    s.position[0] += 0.05; /* enabled again elsewhere: q_alpha moves */
    law_enable(&law, &s, hold);
    assert_true(hold[0] != reported[2]);
    s.num_strain--; /* a gauge short: the law cannot use the state */
    assert_int_equal(law_step(&law, 1000, &s, q_ref, none, none, cmd), -1);
    assert_memory_equal(law.value, reported, sizeof reported);
    s.num_strain++;
    assert_int_equal(law_step(&law, 1000, &s, q_ref, none, none, cmd), 0);
    assert_true(law.value[2] != reported[2]);
    law_close(&law);
}

static void alpha_estimator_of_the_alpha_law_only(void **unused)
{
    load("config/flexarm.yaml");
    static law_t alpha, cascade;
    char err[ERR_LEN];
    if (law_init(&alpha, &cfg, "alpha", err) || law_init(&cascade, &cfg, "cascade", err)) fail_msg("%s", err);
    const alpha_t *a = alpha_of_law(&alpha);
    assert_non_null(a);
    assert_int_equal(a->ng, cfg.model.p.flexarm.gauges);
    assert_null(alpha_of_law(&cascade));
    law_close(&alpha);
    law_close(&cascade);
    assert_null(alpha.state);
    law_close(&alpha); /* closing a closed law is harmless */
    if (law_init(&alpha, &cfg, "alpha", err)) fail_msg("%s", err);
    assert_non_null(alpha_of_law(&alpha));
    law_close(&alpha);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(status_kept_by_a_failed_step),
        cmocka_unit_test(alpha_estimator_of_the_alpha_law_only),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
