/* The probe axis model: the seed's derived numbers, and CVODE's integration of the DC motor
 * against the closed-form step response of the same linear system. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <string.h>
#include "sim/models/dcaxis.h"
#include "sim/sim.h"

/* seed DS03 Fig. 14 with J_eq at the top of its range, as config/probe-r1.yaml */
static dcaxis_params_t probe = {
    .resistance = 4.1,
    .inductance = 0.18e-3,
    .back_emf = 1.6e-2,
    .torque_constant = 1.6e-2,
    .inertia = 8.6e-6,
    .viscous_friction = 0,
    .supply_voltage = 24,
    .reducer = 1 / 30.7,
    .pulley_in = 0.013,
    .pulley_out = 0.042,
    .joint = "R1",
};

static void seed_derived_numbers(void **unused)
{
    assert_float_equal(dcaxis_electrical_time_constant(&probe), 43.9e-6, 0.05e-6); /* tau_e */
    assert_float_equal(dcaxis_mechanical_time_constant(&probe), 0.138, 0.0005);    /* tau_em, J max */
    dcaxis_params_t light = probe;
    light.inertia = 7.2e-6;
    assert_float_equal(dcaxis_mechanical_time_constant(&light), 0.115, 0.0005); /* tau_em, J min */
    /* K_R = -(D1/D0) r = -0.01008: the seed rounds it to 1/107, its own numbers give 1/99.2 */
    assert_float_equal(dcaxis_ratio(&probe), -0.01008, 0.000005);
    assert_float_equal(-1 / dcaxis_ratio(&probe), 99.2, 0.05);
    assert_float_equal(dcaxis_clamp_voltage(&probe, 100), 24, 0);
    assert_float_equal(dcaxis_clamp_voltage(&probe, -100), -24, 0);
}

/* Departure from the seed, said in a test: its speed-loop correction evaluates
 * K_i = tau_em / (4 K tau_e) with tau_e in ms. Computed in seconds, xi = 1 needs K_i ~ 161
 * (the digest's number), a closed-loop bandwidth of ~11 400 rad/s that a 1 kHz loop cannot
 * have; and the seed's K_i = 0.15 gives xi ~ 33, t5% ~ 0.56 s, not its 0.5 s. The rig tunes
 * its own loops (docs/tuning.md). */
static void seed_speed_loop_unit_error(void **unused)
{
    double k_vit = 8.3e-3, k_a = 9.4, k_m = 1 / probe.back_emf;
    double k = k_vit * k_a * k_m;
    assert_float_equal(k, 4.88, 0.005); /* open-loop gain */
    double tau_e = dcaxis_electrical_time_constant(&probe), tau_em = dcaxis_mechanical_time_constant(&probe);
    double ki_seconds = tau_em / (4 * k * tau_e), ki_ms = tau_em / (4 * k * tau_e * 1e3);
    assert_float_equal(ki_seconds, 161, 1);
    assert_float_equal(ki_ms, 0.161, 0.001); /* ~ the seed's 0.15 */
    double wn = sqrt(ki_seconds * k / (tau_em * tau_e));
    assert_float_equal(wn, 11400, 50);
    /* with the seed's K_i = 0.15: H_V = 1 / (1 + a p + b p^2) */
    double a = tau_em / (0.15 * k), b = tau_em * tau_e / (0.15 * k);
    double xi = a / (2 * sqrt(b));
    assert_float_equal(xi, 33, 0.5);
    /* overdamped: two real poles; the 5 % time of the step response, found numerically */
    double p1 = (-a + sqrt(a * a - 4 * b)) / (2 * b), p2 = (-a - sqrt(a * a - 4 * b)) / (2 * b);
    double t5 = 0;
    for (double t = 0; t < 2; t += 1e-5) {
        double y = 1 + (p2 * exp(p1 * t) - p1 * exp(p2 * t)) / (p1 - p2);
        if (y < 0.95) t5 = t;
    }
    assert_float_equal(t5, 0.56, 0.01);
}

/* Closed form: from rest, u = U: L J s^2 + R J s + k_e k_c = 0 has real roots s1, s2, and
 *   w(t) = U/k_e [1 + (s2 e^{s1 t} - s1 e^{s2 t}) / (s1 - s2)],
 *   theta(t) = U/k_e [t + (s2/s1 (e^{s1 t} - 1) - s1/s2 (e^{s2 t} - 1)) / (s1 - s2)],
 *   i(t) = J U/(k_e k_c) s1 s2 (e^{s1 t} - e^{s2 t}) / (s1 - s2). */
static void closed_form(double u, double t, double x[DCAXIS_NX])
{
    const dcaxis_params_t *p = &probe;
    double lj = p->inductance * p->inertia, rj = p->resistance * p->inertia, kk = p->back_emf * p->torque_constant;
    double d = sqrt(rj * rj - 4 * lj * kk), s1 = (-rj + d) / (2 * lj), s2 = (-rj - d) / (2 * lj);
    double e1 = exp(s1 * t), e2 = exp(s2 * t), w0 = u / p->back_emf;
    x[DCAXIS_W] = w0 * (1 + (s2 * e1 - s1 * e2) / (s1 - s2));
    x[DCAXIS_THETA] = w0 * (t + (s2 / s1 * (e1 - 1) - s1 / s2 * (e2 - 1)) / (s1 - s2));
    x[DCAXIS_I] = p->inertia * u / kk * s1 * s2 * (e1 - e2) / (s1 - s2);
}

/* 1 ms zero-order-hold steps, as the plant does: 10 V from rest, then 0 V from t = 0.2 s
 * (superposition: x(t) = f(10, t) - f(10, t - 0.2)). Tolerance 1e-6 relative to the scale. */
static void cvode_matches_closed_form(void **unused)
{
    char err[ERR_LEN];
    double x0[DCAXIS_NX] = { 0, 0, 0 };
    model_t model;
    assert_int_equal(dcaxis_init(&model, &probe, err), 0);
    sim_t *sim = sim_create(&model, x0, 1e-10, 1e-12, err);
    assert_non_null(sim);
    double worst[DCAXIS_NX] = { 0 },
           scale[DCAXIS_NX] = { 10 / probe.resistance, 10 / probe.back_emf, 10 / probe.back_emf };
    for (int k = 1; k <= 600; k++) {
        double t = k * 1e-3, u = t <= 0.2 + 1e-12 ? 10.0 : 0.0, ref[DCAXIS_NX], later[DCAXIS_NX] = { 0 };
        assert_int_equal(sim_advance(sim, t, &u, NULL, err), 0);
        closed_form(10.0, t, ref);
        if (t > 0.2) closed_form(10.0, t - 0.2, later);
        for (int s = 0; s < DCAXIS_NX; s++) {
            double e = fabs(sim_state(sim)[s] - (ref[s] - later[s])) / scale[s];
            if (e > worst[s]) worst[s] = e;
        }
    }
    print_message("worst relative error: i %.2e, w %.2e, theta %.2e (%ld CVODE steps)\n", worst[0], worst[1], worst[2],
                  sim_steps(sim));
    for (int s = 0; s < DCAXIS_NX; s++) assert_true(worst[s] < 1e-6);
    /* the speed reaches U/k_e (1 - e^{-t/tau_em}) at the scale of tau_em: a sanity check on the form */
    sim_destroy(sim);
}

static void sim_reports_bad_setup(void **unused)
{
    char err[ERR_LEN];
    double x0[MODEL_MAX_X + 1] = { 0 };
    model_t huge;
    assert_int_equal(dcaxis_init(&huge, &probe, err), 0);
    huge.nx = MODEL_MAX_X + 1;
    assert_null(sim_create(&huge, x0, 1e-8, 1e-10, err));
    assert_non_null(strstr(err, "too large"));
    model_t ok;
    assert_int_equal(dcaxis_init(&ok, &probe, err), 0);
    assert_null(sim_create(&ok, x0, -1, 1e-10, err)); /* CVODE refuses rtol < 0 */
    assert_non_null(strstr(err, "CVodeSStolerances"));
    probe.joint[0] = '\0';
    assert_int_equal(dcaxis_init(&ok, &probe, err), -1); /* a joint needs a name */
    assert_non_null(strstr(err, "model.joint"));
    snprintf(probe.joint, sizeof probe.joint, "R1");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(seed_derived_numbers),
        cmocka_unit_test(seed_speed_loop_unit_error),
        cmocka_unit_test(cvode_matches_closed_form),
        cmocka_unit_test(sim_reports_bad_setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
