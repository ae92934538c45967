/* The cascade's anti-windup on the probe axis model, with an integral action in the position
 * loop (ki > 0) and a 3 rad/s speed limit: a 90 degree step keeps the position loop saturated
 * for half a second. With conditional integration the axis arrives without an overshoot
 * blow-up; the same loops written here with naive integrators (the reference) wind up and
 * overshoot by tens of percent. Plant: CVODE on the DC-axis model (lib/sim/sim.h). */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdbool.h>
#include <string.h>
#include "laws/cascade.h"
#include "sim/models/models.h"
#include "sim/sim.h"
#include "config_testing.h"

static rig_model_t rm;
static const pid_gains_t position = { 55.0, 300.0, 0, 100, 3.0 }, speed = { 0.551, 4.0, 0, 0, 24.0 };
static const double step = 90 * M_PI / 180;

/* A naive PI: the integral keeps growing while the output is clamped. */
static double naive_pi(const pid_gains_t *g, double *integral, double e)
{
    *integral += g->ki * 1e-3 * e;
    double u = g->kp * e + *integral;
    return u > g->limit ? g->limit : u < -g->limit ? -g->limit : u;
}

/* Runs 1.5 s; returns the overshoot in % of the step, and the time at the limit in *SATURATED_S. */
static double run(bool anti_windup, double *saturated_s)
{
    char err[ERR_LEN];
    assert_int_equal(test_models_load(&rm, "dcaxis", "config/probe-r1.yaml", NULL, 0, err), 0);
    double ratio = dcaxis_ratio(&rm.p.dcaxis);
    sim_t *sim = sim_create(&rm.model, rm.model.x0, 1e-8, 1e-10, err);
    assert_non_null(sim);
    cascade_t c;
    cascade_init(&c, &position, &speed, ratio);
    cascade_enable(&c, 0, 0);
    double naive_position = 0, naive_speed = 0, peak = 0;
    *saturated_s = 0;
    model_output_t out = { 0 };
    for (int k = 0; k < 1500; k++) {
        rm.model.output(&rm.model, sim_state(sim), NULL, NULL, &out);
        double q = out.position[0], qd = out.velocity[0], u;
        if (anti_windup) {
            u = cascade_step(&c, 1000, step, NAN, q, qd);
        } else {
            double w_ref = naive_pi(&position, &naive_position, step - q);
            u = naive_pi(&speed, &naive_speed, w_ref / ratio - qd / ratio);
        }
        if (fabs(anti_windup ? c.speed_reference : fmin(fmax(position.kp * (step - q) + naive_position, -3), 3)) >=
            position.limit - 1e-12)
            *saturated_s += 1e-3;
        assert_int_equal(sim_advance(sim, (k + 1) * 1e-3, &u, NULL, err), 0);
        if (q > peak) peak = q;
    }
    sim_destroy(sim);
    return (peak - step) / step * 100;
}

static void anti_windup_prevents_overshoot_blow_up(void **unused)
{
    double sat_aw, sat_naive;
    double os_aw = run(true, &sat_aw), os_naive = run(false, &sat_naive);
    print_message("90 deg step: position loop saturated %.2f s; overshoot %.2f %% with anti-windup, %.1f %% naive\n",
                  sat_aw, os_aw, os_naive);
    assert_true(sat_aw > 0.2);                                /* the case is a long saturation */
    assert_true(os_aw < 2.0);                                 /* arrives without a blow-up ... */
    assert_true(os_naive > 10 * (os_aw > 0.1 ? os_aw : 0.1)); /* ... where the naive loop overshoots */
}

/* Feed-forward on a 0.5 Hz, 20 degree sine (references exact at each tick): the velocity
 * feed-forward removes most of the P loop's lag (80x here); the acceleration feed-forward
 * (R J / k_c per motor rad/s^2: the current the acceleration needs) takes off a little more:
 * the 250 rad/s speed loop already follows the inertia closely. */
static double track(bool velocity, bool acceleration)
{
    char err[ERR_LEN];
    assert_int_equal(test_models_load(&rm, "dcaxis", "config/probe-r1.yaml", NULL, 0, err), 0);
    const dcaxis_params_t *p = &rm.p.dcaxis;
    double ratio = dcaxis_ratio(p);
    sim_t *sim = sim_create(&rm.model, rm.model.x0, 1e-8, 1e-10, err);
    assert_non_null(sim);
    pid_gains_t pos = position;
    pos.ki = 0;
    pos.limit = 13;
    cascade_t c;
    cascade_init(&c, &pos, &speed, ratio);
    c.acceleration_ff = acceleration ? p->resistance * p->inertia / p->torque_constant : 0;
    cascade_enable(&c, 0, 0);
    double w = 2 * M_PI * 0.5, amp = 20 * M_PI / 180, sum = 0;
    model_output_t out = { 0 };
    for (int k = 0; k < 2000; k++) {
        double t = k * 1e-3;
        rm.model.output(&rm.model, sim_state(sim), NULL, NULL, &out);
        double e = amp * sin(w * t) - out.position[0];
        if (k >= 1000) sum += e * e; /* the second period: past the start transient */
        double u = cascade_step_ff(&c, 1000, amp * sin(w * t), velocity ? amp * w * cos(w * t) : NAN,
                                   -amp * w * w * sin(w * t), out.position[0], out.velocity[0]);
        assert_int_equal(sim_advance(sim, t + 1e-3, &u, NULL, err), 0);
    }
    sim_destroy(sim);
    return sqrt(sum / 1000);
}

static void feed_forward_reduces_tracking_error(void **unused)
{
    double none = track(false, false), vel = track(true, false), both = track(true, true);
    print_message("RMS tracking error: %.4f deg without feed-forward, %.4f with velocity, %.5f with velocity "
                  "and acceleration\n",
                  none * 180 / M_PI, vel * 180 / M_PI, both * 180 / M_PI);
    assert_true(vel < none / 5);
    assert_true(both < 0.95 * vel);
}

int main(void)
{
    const struct CMUnitTest tests[] = { cmocka_unit_test(anti_windup_prevents_overshoot_blow_up),
                                        cmocka_unit_test(feed_forward_reduces_tracking_error) };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
