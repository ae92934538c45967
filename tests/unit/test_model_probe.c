/* The probe holder: its geometry against the seed's expressions, and its end stops and skin
 * contact, integrated by the plant's CVODE wrapper with root finding, against closed forms. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "sim/models/models.h"
#include "sim/probe_geometry.h"
#include "sim/sim.h"
#include "config_testing.h"

#define DEG (M_PI / 180)
static const double alpha = 22.5 * DEG;

static double uniform(double lo, double hi) { return lo + (hi - lo) * rand() / (double)RAND_MAX; }

/* theta = 2 alpha = 45 deg with the arm stretched (theta2 = 0), 0 folded (theta2 = 180 deg),
 * and cos theta = cos^2 alpha - sin^2 alpha cos theta2 (seed Q12) in between. */
static void seed_geometry(void **unused)
{
    double stretched[3] = { 0.3, 0, -0.2 }, folded[3] = { 0.3, M_PI, -0.2 };
    assert_float_equal(probe_direct(alpha, stretched).theta, 45 * DEG, 1e-12);
    assert_float_equal(probe_direct(alpha, folded).theta, 0, 1e-7);
    assert_float_equal(probe_direct(alpha, folded).psi, PROBE_SINGULAR_PSI, 0); /* the seed's 90 deg */
    srand(7);
    for (int k = 0; k < 200; k++) {
        double q[3] = { uniform(-M_PI, M_PI), uniform(-M_PI, M_PI), uniform(-M_PI, M_PI) };
        double c = cos(alpha), s = sin(alpha), s1 = sin(q[0]), c1 = cos(q[0]), s2 = sin(q[1]), c2 = cos(q[1]);
        /* the seed's z3, written out as printed (probe.md) */
        double z3[3] = { c * s * s1 + s * (c * s1 * c2 + c1 * s2), -c * s * c1 - s * (c * c1 * c2 - s1 * s2),
                         c * c - s * s * c2 };
        double z[3];
        probe_axis(alpha, q, z);
        for (int i = 0; i < 3; i++) assert_float_equal(z[i], z3[i], 1e-12);
        probe_euler_t e = probe_direct(alpha, q);
        assert_float_equal(cos(e.theta), c * c - s * s * c2, 1e-12);
        /* seed eq. 1, 2: psi from the x and y components */
        if (sin(e.theta) > 1e-3) {
            double cpsi = s * (-s1 * s2 + c * c1 * (1 + c2)) / sin(e.theta);
            double spsi = s * (c1 * s2 + c * s1 * (1 + c2)) / sin(e.theta);
            assert_float_equal(cos(e.psi), cpsi, 1e-9);
            assert_float_equal(sin(e.psi), spsi, 1e-9);
        }
        /* ZXZ round trip: Rz(psi) Rx(theta) Rz(phi) rebuilds R_S */
        double r[3][3], rb[3][3], zero[3] = { e.psi, 0, 0 };
        probe_rotation(alpha, q, r);
        (void)zero;
        double cp = cos(e.psi), sp = sin(e.psi), ct = cos(e.theta), st = sin(e.theta), cf = cos(e.phi), sf = sin(e.phi);
        double m[3][3] = { { cp * cf - sp * ct * sf, -cp * sf - sp * ct * cf, sp * st },
                           { sp * cf + cp * ct * sf, -sp * sf + cp * ct * cf, -cp * st },
                           { st * sf, st * cf, ct } };
        memcpy(rb, m, sizeof m);
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) assert_float_equal(r[i][j], rb[i][j], 1e-9);
    }
}

static rig_model_t rm;
static char err[ERR_LEN];

static int load(void **unused)
{
    const char *sets[] = { "model.initial.r1=2.6" }; /* 150 deg: near the R1 max stop */
    return test_models_load(&rm, "probe", "config/probe.yaml", sets, 1, err) ? (print_error("%s\n", err), -1) : 0;
}

/* Full voltage into the R1 max stop for 1 s: the stop engages at the crossing the integrator
 * locates (no tunnelling: the joint never goes deeper than the impact allows), settles at the
 * static penetration |tau_stall| / k, and switches regime a handful of times, not every step. */
static void hard_push_into_the_stop(void **unused)
{
    probe_params_t *p = &rm.p.probe;
    sim_t *sim = sim_create(&rm.model, rm.model.x0, 1e-8, 1e-10, err);
    assert_non_null(sim);
    double u[4] = { -24, 0, 0, 0 }; /* the pulleys reverse: negative volts drive R1 up */
    double q_max = -1e9, v_max = 0;
    model_output_t out;
    for (int k = 1; k <= 1000; k++) {
        assert_int_equal(sim_advance(sim, k * 1e-3, u, NULL, err), 0);
        rm.model.output(&rm.model, sim_state(sim), u, NULL, &out);
        if (out.position[0] > q_max) q_max = out.position[0];
        if (out.position[0] < p->stop_max[0] && fabs(out.velocity[0]) > v_max) v_max = fabs(out.velocity[0]);
    }
    double ratio = probe_ratio(p, PROBE_R1), j_joint = p->inertia[0] / (ratio * ratio);
    double tau_stall = p->motor.torque_constant * 24 / p->motor.resistance / fabs(ratio);
    double static_depth = tau_stall / p->stop_stiffness;
    double impact_depth = v_max * sqrt(j_joint / p->stop_stiffness) + static_depth; /* undamped bound */
    double depth = out.position[0] - p->stop_max[0];
    print_message("impact at %.2f rad/s: deepest %.3f mrad (bound %.3f), settled %.4f mrad (static %.4f), %ld events\n",
                  v_max, (q_max - p->stop_max[0]) * 1e3, impact_depth * 1e3, depth * 1e3, static_depth * 1e3,
                  sim_events(sim));
    assert_int_equal(p->stop_engaged[0], +1);
    assert_true(q_max - p->stop_max[0] < impact_depth);
    assert_float_equal(depth, static_depth, 1e-3 * static_depth);
    assert_true(sim_events(sim) >= 1 && sim_events(sim) <= 4);

    u[0] = +24; /* back out: the stop lets go at the crossing */
    for (int k = 1001; k <= 1300; k++) assert_int_equal(sim_advance(sim, k * 1e-3, u, NULL, err), 0);
    rm.model.output(&rm.model, sim_state(sim), u, NULL, &out);
    assert_true(out.position[0] < p->stop_max[0]);
    assert_int_equal(p->stop_engaged[0], 0);
    sim_destroy(sim);
}

/* T pushes the probe on the skin at 1 V: contact starts at the skin position (one event) and
 * the force settles at the stall force k_c (U/R) / ratio_T that the screw delivers. */
static void skin_contact_force(void **unused)
{
    probe_params_t *p = &rm.p.probe;
    sim_t *sim = sim_create(&rm.model, rm.model.x0, 1e-8, 1e-10, err);
    assert_non_null(sim);
    double u[4] = { 0, 0, 0, 1.0 };
    model_output_t out;
    /* back-EMF damping at the screw, k_e k_c / (R ratio^2) = 616 N s/m on the 1000 N/m skin:
     * tau = 0.62 s; 8 s leaves e^-13 */
    for (int k = 1; k <= 8000; k++) assert_int_equal(sim_advance(sim, k * 1e-3, u, NULL, err), 0);
    rm.model.output(&rm.model, sim_state(sim), u, NULL, &out);
    double stall = p->motor.torque_constant * (1.0 / p->motor.resistance) / probe_ratio(p, PROBE_T);
    print_message("contact force %.4f N (stall %.4f N), depth %.3f mm, %ld events\n", out.force[0], stall,
                  (out.position[3] - p->skin_position) * 1e3, sim_events(sim));
    assert_int_equal(p->in_contact, 1);
    assert_float_equal(out.force[0], stall, 1e-3 * stall);
    assert_float_equal(out.position[3] - p->skin_position, stall / p->skin_stiffness, 1e-3 * stall / p->skin_stiffness);
    assert_int_equal(sim_events(sim), 1);
    sim_destroy(sim);
}

static void bad_parameters(void **unused)
{
    rig_model_t bad;
    const char *outside[] = { "model.initial.r2=0" }; /* theta2 = 0 is outside [20, 340] deg */
    assert_int_equal(test_models_load(&bad, "probe", "config/probe.yaml", outside, 1, err), -1);
    assert_non_null(strstr(err, "model.initial.r2 = 0 is not inside its stops"));
    const char *crossed[] = { "model.stops.r1_min=3", "model.stops.r1_max=2" };
    assert_int_equal(test_models_load(&bad, "probe", "config/probe.yaml", crossed, 2, err), -1);
    assert_non_null(strstr(err, "r1_min must be below r1_max"));
    const char *on_skin[] = { "model.initial.t=0.02" };
    assert_int_equal(test_models_load(&bad, "probe", "config/probe.yaml", on_skin, 1, err), -1);
    assert_non_null(strstr(err, "must start off the skin"));
    assert_int_equal(test_models_load(&bad, "nosuch", "config/probe.yaml", NULL, 0, err), -1);
    assert_non_null(strstr(err, "unknown model (known: dcaxis probe"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(seed_geometry),
        cmocka_unit_test_setup(hard_push_into_the_stop, load),
        cmocka_unit_test_setup(skin_contact_force, load),
        cmocka_unit_test(bad_parameters),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
