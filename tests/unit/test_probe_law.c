/* The tele-echography law on the probe model (CVODE plant, 1 kHz, no bus): no motion until
 * the target and the actual orientation agree within 5 deg; then it follows within the joint
 * speed limit; a stale stream holds and the resume has no jump; T presses to the force set-point. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <string.h>
#include "sim/measure.h"
#include "sim/models/models.h"
#include "laws/probe_law.h"
#include "sim/sim.h"
#include "config_testing.h"

#define DEG (M_PI / 180)
static rig_model_t rm;
static probe_law_t law;
static sim_t *sim;
static msg_state_t s;
static int64_t now_us;
static double worst_rate; /* largest set-point speed seen on R1..R3, rad/s */

static void tick(const probe_target_in_t *t)
{
    char err[ERR_LEN];
    double u[4], before[3];
    memcpy(before, law.set, sizeof before);
    probe_law_step(&law, 1000, &s, t, NULL, 0, u);
    for (int a = 0; a < 3; a++) worst_rate = fmax(worst_rate, fabs(law.set[a] - before[a]) / 1e-3);
    rm.model.saturate(&rm.model, u, u);
    now_us += 1000;
    assert_int_equal(sim_advance(sim, now_us * 1e-6, u, NULL, err), 0);
    measure_state(&s, &rm.model, sim_state(sim), u, NULL);
    s.utime = now_us;
}

static probe_target_in_t toward(const double q[3], double force, bool engage)
{
    probe_euler_t e = probe_direct(rm.p.probe.alpha, q);
    return (probe_target_in_t){
        .utime = now_us, .psi = e.psi, .theta = e.theta, .phi = e.phi, .contact_force = force, .engage = engage
    };
}

static double orientation_error(const double q[3])
{
    double a[3][3], b[3][3], tr = 0;
    probe_rotation(rm.p.probe.alpha, q, a);
    probe_rotation(rm.p.probe.alpha, s.position, b);
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++) tr += a[k][i] * b[k][i];
    return acos(fmin(1, (tr - 1) / 2));
}

/* Issue 12, D9: the target's age at the int64 limits (a forged utime; the UBSan build aborted on
 * the subtraction): stale when the target is older than the timeout, whatever the two times, and
 * no overflow; a target from the future is not stale. */
static void ages_at_the_int64_limits(void **unused)
{
    char err[ERR_LEN];
    assert_int_equal(test_models_load(&rm, "probe", "config/probe.yaml", NULL, 0, err), 0);
    probe_law_params_t p = { 5 * DEG, 100000, 2.0, 20.0, 0.002, 0.02, 0 };
    pid_gains_t pos = { 55, 0, 0, 100, 13 }, spd = { 0.551, 4.0, 0, 0, 24 };
    assert_int_equal(probe_law_init(&law, &p, &rm.p.probe, &pos, &spd, err), 0);
    msg_state_t st = { .num_joints = 4 };
    probe_law_enable(&law, &st);
    const struct {
        int64_t state, target;
        bool stale;
    } cases[] = { { INT64_MAX, INT64_MIN, true },
                  { INT64_MIN, INT64_MAX, false },
                  { 0, INT64_MIN, true },
                  { INT64_MAX, 0, true },
                  { 100000, 0, false },
                  { 100001, 0, true },
                  { INT64_MIN, INT64_MIN, false },
                  { INT64_MAX, INT64_MAX - 100000, false } };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        st.utime = cases[i].state;
        probe_target_in_t t = { .utime = cases[i].target, .theta = 1.5 };
        double u[4];
        probe_law_step(&law, 1000, &st, &t, NULL, 0, u);
        if (law.stale != cases[i].stale)
            fail_msg("state %lld, target %lld: stale %d", (long long)cases[i].state, (long long)cases[i].target,
                     law.stale);
    }
}

/* The probe model at rest in CVODE and the law on it, with the rig's gains (config/probe.yaml) */
static void start_at_rest(void)
{
    char err[ERR_LEN];
    assert_int_equal(test_models_load(&rm, "probe", "config/probe.yaml", NULL, 0, err), 0);
    sim = sim_create(&rm.model, rm.model.x0, 1e-8, 1e-10, err);
    assert_non_null(sim);
    probe_law_params_t p = { 5 * DEG, 100000, 2.0, 20.0, 0.002, 0.02, 0 };
    pid_gains_t pos = { 55, 0, 0, 100, 13 }, spd = { 0.551, 4.0, 0, 0, 24 };
    assert_int_equal(probe_law_init(&law, &p, &rm.p.probe, &pos, &spd, err), 0);
    now_us = 0;
}

static void engage_follow_hold_resume(void **unused)
{
    start_at_rest();
    measure_state(&s, &rm.model, sim_state(sim), (double[4]){ 0 }, NULL);
    probe_law_enable(&law, &s);
    double start[3] = { s.position[0], s.position[1], s.position[2] };

    /* 1. a target 25 deg away with engage: the arm holds */
    double far[3] = { 0.3, 110 * DEG, 0.2 };
    for (int k = 0; k < 300; k++) {
        probe_target_in_t t = toward(far, 0, true);
        tick(&t);
    }
    print_message("far target: angle %.1f deg, engaged %d, R1 moved %.2e rad\n", law.angle / DEG, law.engaged,
                  fabs(s.position[0] - start[0]));
    assert_false(law.engaged);
    assert_true(fabs(s.position[0] - start[0]) < 1e-4 && fabs(s.position[1] - start[1]) < 1e-4);

    /* 2. the expert brings the dummy probe to the robot's orientation (within 5 deg), then to
     *    the far one over 2 s: the arm engages and follows, within the speed limit */
    for (int k = 0; k <= 2000; k++) {
        double f = k / 2000.0, q[3];
        for (int j = 0; j < 3; j++) q[j] = start[j] + 0.02 + f * (far[j] - start[j] - 0.02);
        probe_target_in_t t = toward(q, 0, true);
        tick(&t);
        if (k == 5) assert_true(law.engaged);
    }
    for (int k = 0; k < 1000; k++) {
        probe_target_in_t t = toward(far, 0, true);
        tick(&t);
    }
    double err_follow = orientation_error(far);
    print_message("followed: orientation error %.3f deg, largest set-point speed %.3f rad/s (limit 2)\n",
                  err_follow / DEG, worst_rate);
    assert_true(law.engaged && err_follow < 0.2 * DEG && worst_rate <= 2.0 + 1e-9);

    /* 3. the stream stops (the last target grows old): hold; it comes back elsewhere: resume
     *    through the rate limiter, no jump */
    probe_target_in_t last = toward(far, 0, true);
    double held[3] = { law.set[0], law.set[1], law.set[2] };
    for (int k = 0; k < 1000; k++) tick(&last);
    assert_true(law.stale && law.engaged); /* engaged still: it holds, and will resume */
    for (int j = 0; j < 3; j++) assert_float_equal(law.set[j], held[j], 1e-12);
    double back[3] = { far[0] + 0.15, far[1] - 0.1, far[2] }; /* the expert moved on meanwhile */
    worst_rate = 0;
    for (int k = 0; k < 1000; k++) {
        probe_target_in_t t = toward(back, 0, true);
        tick(&t);
    }
    print_message("resumed: engaged %d, largest set-point speed %.3f rad/s, error %.3f deg\n", law.engaged, worst_rate,
                  orientation_error(back) / DEG);
    assert_true(law.engaged && worst_rate <= 2.0 + 1e-9 && orientation_error(back) < 0.2 * DEG);

    /* 4. engage off: hold; a contact-force set-point while engaged presses T onto the skin */
    for (int k = 0; k < 8000; k++) {
        probe_target_in_t t = toward(back, 5.0, true);
        tick(&t);
    }
    print_message("contact force %.3f N (set-point 5)\n", s.force[0]);
    assert_float_equal(s.force[0], 5.0, 0.05);
    sim_destroy(sim);
}

/* The expert's joint motion of the next test: a 0.5 Hz sweep from 2 deg off the arm */
static double sweep_start[3];
static void sweep(double t, double q[3])
{
    double w = sin(2 * M_PI * 0.5 * t);
    q[0] = sweep_start[0] + 0.035 + 0.3 * w;
    q[1] = sweep_start[1] + 0.2 * w;
    q[2] = sweep_start[2] - 0.25 * w;
}

static probe_target_in_t sweep_sample(int64_t utime)
{
    double q[3];
    sweep((double)utime * 1e-6, q);
    probe_euler_t e = probe_direct(rm.p.probe.alpha, q);
    return (probe_target_in_t){
        .utime = utime, .seq = utime / 10000, .psi = e.psi, .theta = e.theta, .phi = e.phi, .engage = true
    };
}

/* Issue 17: a 100 Hz stream of a moving expert, each sample sent one period ahead: the arm engages
 * while the expert moves, converges onto it at a bounded set-point acceleration (the limit, 20
 * rad/s^2, never exceeded), then tracks the expert's motion (not its held samples) within 0.02 deg. */
static void engages_onto_a_moving_expert(void **unused)
{
    char err[ERR_LEN];
    start_at_rest();
    measure_state(&s, &rm.model, sim_state(sim), (double[4]){ 0 }, NULL);
    s.utime = 0;
    probe_law_enable(&law, &s);
    memcpy(sweep_start, s.position, sizeof sweep_start);
    double worst_accel = 0, worst_error = 0;
    int64_t engaged_at = -1;
    for (int k = 0; k < 4000; k++) {
        int64_t in_effect = now_us / 10000 * 10000;
        probe_target_in_t t = sweep_sample(in_effect), ahead = sweep_sample(in_effect + 10000);
        double u[4], rate_before[3] = { law.rate[0], law.rate[1], law.rate[2] };
        probe_law_step(&law, 1000, &s, &t, &ahead, 1, u);
        for (int a = 0; a < 3; a++) worst_accel = fmax(worst_accel, fabs(law.rate[a] - rate_before[a]) / 1e-3);
        if (law.engaged && engaged_at < 0) engaged_at = now_us;
        rm.model.saturate(&rm.model, u, u);
        now_us += 1000;
        assert_int_equal(sim_advance(sim, now_us * 1e-6, u, NULL, err), 0);
        measure_state(&s, &rm.model, sim_state(sim), u, NULL);
        s.utime = now_us;
        if (engaged_at >= 0 && now_us > engaged_at + 1000000) {
            double q[3];
            sweep((double)now_us * 1e-6, q);
            worst_error = fmax(worst_error, orientation_error(q));
        }
    }
    print_message("engaged at %.3f s; set-point acceleration at most %.2f rad/s^2 (limit 20); from 1 s after, the "
                  "error against the expert's motion at most %.4f deg\n",
                  engaged_at * 1e-6, worst_accel, worst_error / DEG);
    assert_true(engaged_at >= 0 && engaged_at < 20000);
    assert_true(worst_accel <= 20.0 + 1e-9);
    assert_true(worst_error < 0.02 * DEG);
    assert_int_equal(law.followed, PROBE_STREAM_INTERPOLATED);
    sim_destroy(sim);
}

int main(void)
{
    const struct CMUnitTest tests[] = { cmocka_unit_test(engage_follow_hold_resume),
                                        cmocka_unit_test(engages_onto_a_moving_expert),
                                        cmocka_unit_test(ages_at_the_int64_limits) };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
