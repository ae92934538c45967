/* lib/pid against hand-derived closed forms of its difference equations. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include "core/pid.h"

#define T_US 1000
#define T 1e-3

static pid_state_t make(double kp, double ki, double kd, double fc, double limit)
{
    pid_gains_t g = { kp, ki, kd, fc, limit };
    pid_state_t p;
    pid_init(&p, &g);
    return p;
}

static void proportional_and_integral(void **unused)
{
    pid_state_t p = make(2.0, 10.0, 0, 0, 1e9);
    /* u_k = kp e + ki T e (k + 1): backward-Euler integral includes the current error */
    for (int k = 0; k < 100; k++) {
        double u = pid_step(&p, T_US, 3.0, 0.0);
        assert_float_equal(u, 2.0 * 3.0 + 10.0 * T * 3.0 * (k + 1), 1e-12);
    }
}

static void clamp_and_anti_windup(void **unused)
{
    pid_state_t p = make(1.0, 100.0, 0, 0, 1.0);
    for (int k = 0; k < 1000; k++) assert_float_equal(pid_step(&p, T_US, 5.0, 0.0), 1.0, 0);
    /* Without anti-windup the integral would hold 100 * 1 s * 5 = 500 and keep the output at +1
     * for seconds; with conditional integration it never grew, so the output follows the
     * reversed error at once: -0.5 + ki T (-0.5). */
    assert_float_equal(p.integral, 0.0, 0);
    assert_float_equal(pid_step(&p, T_US, -0.5, 0.0), -0.5 - 100.0 * T * 0.5, 1e-12);
    /* and integrating towards the limit from inside is allowed */
    pid_state_t q = make(0.0, 100.0, 0, 0, 1.0);
    for (int k = 0; k < 5; k++) pid_step(&q, T_US, 1.0, 0.0);
    assert_float_equal(q.integral, 0.5, 1e-12);
    for (int k = 0; k < 20; k++) pid_step(&q, T_US, 1.0, 0.0);
    assert_true(q.integral <= 1.0 + 0.1 + 1e-12); /* stops within one step of the limit */
}

static void filtered_derivative_on_measurement(void **unused)
{
    double fc = 10.0, a = exp(-2 * M_PI * fc * T), slope = 2.0;
    pid_state_t p = make(0, 0, 1.0, fc, 1e9);
    /* measurement ramp y = slope t; D_k = a D_{k-1} - (1 - a) kd slope => D_k = -slope (1 - a^k) */
    assert_float_equal(pid_step(&p, T_US, 0.0, 0.0), 0.0, 0); /* first step: no history, no kick */
    for (int k = 1; k <= 300; k++) {
        double u = pid_step(&p, T_US, 0.0, slope * k * T);
        assert_float_equal(u, -slope * (1 - pow(a, k)), 1e-9);
    }
    /* a reference step does not kick the derivative (it acts on the measurement only) */
    pid_state_t r = make(0, 0, 1.0, fc, 1e9);
    pid_step(&r, T_US, 0.0, 0.0);
    assert_float_equal(pid_step(&r, T_US, 10.0, 0.0), 0.0, 0);
}

static void bumpless_reset(void **unused)
{
    pid_state_t p = make(2.0, 5.0, 1.0, 50.0, 10.0);
    pid_reset(&p, 0.3, 0.7);
    assert_float_equal(pid_step(&p, T_US, 0.3, 0.3), 0.7, 1e-12); /* continues from 0.7 */
    pid_state_t q = make(2.0, 0.0, 0.0, 0.0, 10.0);
    pid_reset(&q, 0.3, 0.7); /* no integrator: cannot hold */
    assert_float_equal(pid_step(&q, T_US, 0.3, 0.3), 0.0, 0);
    pid_state_t r = make(1.0, 1.0, 0.0, 0.0, 0.5);
    pid_reset(&r, 0.0, 3.0); /* clamped to the limit */
    assert_float_equal(pid_step(&r, T_US, 0.0, 0.0), 0.5, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(proportional_and_integral),
        cmocka_unit_test(clamp_and_anti_windup),
        cmocka_unit_test(filtered_derivative_on_measurement),
        cmocka_unit_test(bumpless_reset),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
