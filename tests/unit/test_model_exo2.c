/* lib/sim/models/exo2 against the seed (000_5bad0bc21c36caa1, docs/sources.md, exo2):
 * its printed C1, C2 written out literally below, its linearised numbers, and first-principles
 * energy. Run from the repository root (it loads config/exo2.yaml). */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#define TESTING_SEED 0x5bad0bc21c36caa1ull
#include "testing.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "sim/models/exo2.h"
#include "config_testing.h"

#define CONFIG "config/exo2.yaml"
#define NRANDOM 200

/* ---- helpers --------------------------------------------------------------------------------- */

static exo2_params_t load(void)
{
    exo2_params_t p;
    size_t n;
    const config_field_t *fields = exo2_config_fields(&n);
    char err[ERR_LEN] = "";
    memset(&p, 0, sizeof p);
    int rc = test_config_load_section(&p, fields, n, CONFIG, "model", NULL, 0, err);
    if (rc) fail_msg("%s", err);
    return p;
}


/* The seed's C1, C2 as printed (exo2.md "Equations"), term by term: the independent reference.
 * gd, dd = gamma_dot, delta_dot; gdd, ddd = the accelerations. */
static void seed_torques(const exo2_params_t *p, const double q[2], const double qd[2], const double qdd[2],
                         const double f[2], double c[2])
{
    double l1 = p->l1, m1 = p->m1, lambda1 = p->lambda1, B1 = p->b1;
    double l2 = p->l2, m2 = p->m2, lambda2 = p->lambda2, B2 = p->b2, g = p->g;
    double gamma = q[0], delta = q[1], gd = qd[0], dd = qd[1], gdd = qdd[0], ddd = qdd[1];
    double X_F = f[0], Z_F = f[1];
    c[0] = (B1 + B2 + m1 * lambda1 * lambda1 + m2 * l1 * l1 + m2 * lambda2 * lambda2) * gdd +
           (B2 + m2 * lambda2 * lambda2) * ddd +
           m2 * l1 *
               (lambda2 * (2 * gdd + ddd) * cos(delta) + lambda2 * (gd * gd - (gd + dd) * (gd + dd)) * sin(delta)) +
           m1 * g * lambda1 * sin(gamma) + m2 * g * (l1 * sin(gamma) + lambda2 * sin(gamma + delta)) -
           X_F * (l1 * cos(gamma) + l2 * cos(gamma + delta)) + Z_F * (l1 * sin(gamma) + l2 * sin(gamma + delta));
    c[1] = -l2 * X_F * cos(gamma + delta) + l2 * Z_F * sin(gamma + delta) + lambda2 * m2 * g * sin(gamma + delta) +
           gdd * (B2 + m2 * l1 * lambda2 * cos(delta) + m2 * lambda2 * lambda2) + ddd * (B2 + m2 * lambda2 * lambda2) +
           m2 * lambda2 * l1 * gd * gd * sin(delta);
}

/* N(q, F) = qdd - U under the inner loop C_a = B qd + C + A U, built from seed_torques only:
 * A's columns and Q F are differences of the (exactly linear) seed expressions. */
static void seed_n(const exo2_params_t *p, const double q[2], const double f[2], double n[2])
{
    const double zero[2] = { 0, 0 }, e0[2] = { 1, 0 }, e1[2] = { 0, 1 };
    double c0[2], ca[2], cb[2], cf[2];
    seed_torques(p, q, zero, zero, zero, c0);
    seed_torques(p, q, zero, e0, zero, ca);
    seed_torques(p, q, zero, e1, zero, cb);
    seed_torques(p, q, zero, zero, f, cf);
    double a00 = ca[0] - c0[0], a10 = ca[1] - c0[1], a01 = cb[0] - c0[0], a11 = cb[1] - c0[1];
    double r0 = -(cf[0] - c0[0]), r1 = -(cf[1] - c0[1]); /* -Q F */
    double det = a00 * a11 - a01 * a10;
    n[0] = (a11 * r0 - a01 * r1) / det;
    n[1] = (a00 * r1 - a10 * r0) / det;
}

/* Energy from first principles: G1 = lambda1 z1, G2 = l1 z1 + lambda2 z2, z_i = (sin, cos) of the
 * absolute angle in (x, z); gravity along +z, as the seed's gravity terms imply (exo2.h). */
static double energy(const exo2_params_t *p, const double x[4])
{
    double g1 = x[0], g12 = x[0] + x[1], w1 = x[2], w12 = x[2] + x[3];
    double v1x = p->lambda1 * w1 * cos(g1), v1z = -p->lambda1 * w1 * sin(g1);
    double v2x = p->l1 * w1 * cos(g1) + p->lambda2 * w12 * cos(g12);
    double v2z = -p->l1 * w1 * sin(g1) - p->lambda2 * w12 * sin(g12);
    double kinetic = 0.5 * p->m1 * (v1x * v1x + v1z * v1z) + 0.5 * p->b1 * w1 * w1 +
                     0.5 * p->m2 * (v2x * v2x + v2z * v2z) + 0.5 * p->b2 * w12 * w12;
    double z1 = p->lambda1 * cos(g1), z2 = p->l1 * cos(g1) + p->lambda2 * cos(g12);
    double potential = -p->g * (p->m1 * z1 + p->m2 * z2);
    return kinetic + potential;
}

static model_t init_model(exo2_params_t *p)
{
    model_t m;
    char err[ERR_LEN] = "";
    if (exo2_init(&m, p, err)) fail_msg("%s", err);
    return m;
}

/* ---- 1. linearisation, seed Q6 ---------------------------------------------------------------- */

static void linearisation_reproduces_seed(void **unused)
{
    exo2_params_t p = load();
    const double q0[2] = { 0.6, 0.7 }, f0[2] = { 0, -5 };
    exo2_linear_t lin;
    exo2_linearise(&p, q0, f0, &lin);
    printf("# At = [[%.4f, %.4f], [%.4f, %.4f]]  Ht(z_F) = (%.4f, %.4f)  Ht(x_F) = (%.4f, %.4f)\n", lin.at[0][0],
           lin.at[0][1], lin.at[1][0], lin.at[1][1], lin.ht[0][1], lin.ht[1][1], lin.ht[0][0], lin.ht[1][0]);

    /* The seed prints At = [[-18.4, -33], [4, -56.5]], Ht z_F column = (-3.9, -45.4): the
     * magnitudes must round to the printed digits (half a unit of the last digit printed). */
    assert_true(fabs(fabs(lin.at[0][0]) - 18.4) <= 0.05);
    assert_true(fabs(fabs(lin.at[0][1]) - 33.0) <= 0.5);
    assert_true(fabs(fabs(lin.at[1][0]) - 4.0) <= 0.5);
    assert_true(fabs(fabs(lin.at[1][1]) - 56.5) <= 0.05);
    assert_true(fabs(fabs(lin.ht[0][1]) - 3.9) <= 0.05);
    assert_true(fabs(fabs(lin.ht[1][1]) - 45.4) <= 0.05);

    /* DEPARTURE FROM THE DOCUMENT: computed from the seed's own equations, the first row of At
     * and the first component of Ht come out POSITIVE (+18.36, +32.88; +3.86) where the seed
     * prints them negative; the second row agrees in sign (+3.94, -56.50; -45.42). We trust the
     * computation (checked below against central differences of the seed's printed C1, C2):
     * the printed signs of that row are an extraction or sign-convention slip (exo2.md). */
    assert_true(lin.at[0][0] > 0); /* seed prints -18.4 */
    assert_true(lin.at[0][1] > 0); /* seed prints -33 */
    assert_true(lin.ht[0][1] > 0); /* seed prints -3.9 */
    assert_true(lin.at[1][0] > 0); /* seed: 4, agrees */
    assert_true(lin.at[1][1] < 0); /* seed: -56.5, agrees */
    assert_true(lin.ht[1][1] < 0); /* seed: -45.4, agrees */

    /* the analytic derivatives against central differences of N built from the seed's printed
     * expressions only (h = 1e-5: truncation ~h^2 N''' ~ 1e-9 relative) */
    for (int k = 0; k < 2; k++) {
        double h = 1e-5, qp[2] = { q0[0], q0[1] }, qm[2] = { q0[0], q0[1] }, np[2], nm[2];
        qp[k] += h;
        qm[k] -= h;
        seed_n(&p, qp, f0, np);
        seed_n(&p, qm, f0, nm);
        for (int r = 0; r < 2; r++)
            assert_close(lin.at[r][k], (np[r] - nm[r]) / (2 * h), 1e-7, 1.0, "At vs differences");
    }
    /* Ht = dN/dF = N of a unit force (N is linear in F); Bt = 0; Gt = I */
    for (int k = 0; k < 2; k++) {
        double e[2] = { k == 0, k == 1 }, n[2];
        seed_n(&p, q0, e, n);
        for (int r = 0; r < 2; r++) {
            assert_close(lin.ht[r][k], n[r], 1e-12, 1e-3, "Ht vs seed");
            assert_true(lin.bt[r][k] == 0);
            assert_true(lin.gt[r][k] == (r == k));
        }
    }
    /* U0 holds q0 under F0: C_a = C(q0) + A(q0) U0 gives qdd = 0 (1e-12 rad/s^2) */
    double torque[2], qdd[2];
    const double zero[2] = { 0, 0 };
    exo2_inverse(&p, q0, zero, lin.u0, zero, torque);
    exo2_forward(&p, q0, zero, torque, f0, qdd);
    assert_true(fabs(qdd[0]) < 1e-12 && fabs(qdd[1]) < 1e-12);
}

/* ---- 2. static torques, seed Q2 --------------------------------------------------------------- */

static void static_torques_are_the_seed_gravity_terms(void **unused)
{
    exo2_params_t p = load();
    const double zero[2] = { 0, 0 };
    double scale = p.g * (p.m1 * p.lambda1 + p.m2 * (p.l1 + p.lambda2)); /* max gravity torque */
    for (int i = 0; i < NRANDOM; i++) {
        double q[2] = { uniform(-M_PI, M_PI), uniform(-M_PI, M_PI) }, torque[2], c[2];
        double gamma = q[0], delta = q[1];
        double c1 = p.m1 * p.g * p.lambda1 * sin(gamma) +
                    p.m2 * p.g * (p.l1 * sin(gamma) + p.lambda2 * sin(gamma + delta));
        double c2 = p.lambda2 * p.m2 * p.g * sin(gamma + delta);
        exo2_inverse(&p, q, zero, zero, zero, torque);
        exo2_gravity(&p, q, c);
        assert_close(torque[0], c1, 1e-12, scale, "static C1");
        assert_close(torque[1], c2, 1e-12, scale, "static C2");
        assert_close(c[0], c1, 1e-12, scale, "gravity C1");
        assert_close(c[1], c2, 1e-12, scale, "gravity C2");
    }
    /* seed Q2: the worst posture is arm and forearm horizontal in line, q = (pi/2, 0):
     * C1 = 9.81 (2.3 * 0.05 + 0.3 (0.35 + 0.135)) = 2.55 N m, far below 50 N m */
    double q[2] = { M_PI / 2, 0 }, c[2];
    exo2_gravity(&p, q, c);
    assert_close(c[0], 9.81 * (2.3 * 0.05 + 0.3 * (0.35 + 0.135)), 1e-12, 0, "worst case");
}

/* ---- 3. inverse dynamics = the seed's C1, C2 -------------------------------------------------- */

/* A random motion and force: q in [-pi, pi] rad, qd in [-5, 5] rad/s, qdd in [-50, 50] rad/s^2,
 * F in [-50, 50] N (drawn in that order). */
static void random_motion(double q[2], double qd[2], double qdd[2], double f[2])
{
    for (int i = 0; i < 2; i++) q[i] = uniform(-M_PI, M_PI);
    for (int i = 0; i < 2; i++) qd[i] = uniform(-5, 5);
    for (int i = 0; i < 2; i++) qdd[i] = uniform(-50, 50);
    for (int i = 0; i < 2; i++) f[i] = uniform(-50, 50);
}

static void inverse_dynamics_is_the_seed_equations(void **unused)
{
    exo2_params_t p = load();
    for (int i = 0; i < NRANDOM; i++) {
        double q[2], qd[2], qdd[2], f[2];
        random_motion(q, qd, qdd, f);
        double ref[2], torque[2];
        seed_torques(&p, q, qd, qdd, f, ref);
        exo2_inverse(&p, q, qd, qdd, f, torque);
        /* scale: the largest single term, force 50 N x 0.62 m = 31 N m */
        assert_close(torque[0], ref[0], 1e-12, 31.0, "C1");
        assert_close(torque[1], ref[1], 1e-12, 31.0, "C2");
    }
}

/* ---- 4. forward dynamics, mass matrix, power balance, jacobian -------------------------------- */

static void forward_inverts_inverse(void **unused)
{
    exo2_params_t p = load();
    for (int i = 0; i < NRANDOM; i++) {
        double q[2], qd[2], qdd[2], f[2];
        random_motion(q, qd, qdd, f);
        double torque[2], back[2];
        exo2_inverse(&p, q, qd, qdd, f, torque);
        exo2_forward(&p, q, qd, torque, f, back);
        /* conditioning: cond(A) ~ 1e2 here, so 1e-10 leaves room */
        assert_close(back[0], qdd[0], 1e-10, 50, "gamma_dd");
        assert_close(back[1], qdd[1], 1e-10, 50, "delta_dd");
    }
}

static void mass_matrix_symmetric_positive_definite(void **unused)
{
    exo2_params_t p = load();
    for (int i = 0; i < NRANDOM; i++) {
        double q[2] = { uniform(-M_PI, M_PI), uniform(-M_PI, M_PI) }, a[2][2];
        exo2_mass_matrix(&p, q, a);
        assert_true(a[0][1] == a[1][0]);
        assert_true(a[0][0] > 0);
        assert_true(a[0][0] * a[1][1] - a[0][1] * a[1][0] > 0); /* Sylvester, 2x2 */
        /* and it is the kinetic energy's: T = 1/2 qd' A qd, first principles (1e-12) */
        double qd[2] = { uniform(-5, 5), uniform(-5, 5) };
        double x[4] = { q[0], q[1], qd[0], qd[1] }, x0[4] = { q[0], q[1], 0, 0 };
        double t = energy(&p, x) - energy(&p, x0);
        double tq = 0.5 * (a[0][0] * qd[0] * qd[0] + 2 * a[0][1] * qd[0] * qd[1] + a[1][1] * qd[1] * qd[1]);
        assert_close(tq, t, 1e-12, 1e-3, "kinetic energy");
    }
}

/* dE/dt = grad E . dx, by central differences along dx, Richardson-extrapolated (error O(h^4)).
 * The step is 1e-3 in state units along dx / |dx| (dx holds accelerations of ~1e3 rad/s^2). */
static double energy_rate(const exo2_params_t *p, const double x[4], const double dx[4])
{
    double norm = 0, d[2];
    for (int i = 0; i < 4; i++) norm = fmax(norm, fabs(dx[i]));
    if (norm == 0) return 0;
    for (int k = 0; k < 2; k++) {
        double h = (k == 0 ? 1e-3 : 0.5e-3) / norm, xp[4], xm[4];
        for (int i = 0; i < 4; i++) {
            xp[i] = x[i] + h * dx[i];
            xm[i] = x[i] - h * dx[i];
        }
        d[k] = (energy(p, xp) - energy(p, xm)) / (2 * h);
    }
    return (4 * d[1] - d[0]) / 3;
}

static void power_balance(void **unused)
{
    exo2_params_t p = load();
    model_t m = init_model(&p);
    for (int i = 0; i < NRANDOM; i++) {
        double x[4] = { uniform(-M_PI, M_PI), uniform(-M_PI, M_PI), uniform(-3, 3), uniform(-3, 3) };
        double u[2] = { uniform(-200, 200), uniform(-200, 200) };
        double f[2] = { uniform(-50, 50), uniform(-50, 50) };
        double dx[4];
        m.derivative(&m, x, u, f, dx);
        double rate = energy_rate(&p, x, dx);

        /* q_dot . (C_a - Q F), Q written out from the seed's force terms */
        double g1 = x[0], g12 = x[0] + x[1];
        double qf0 = -f[0] * (p.l1 * cos(g1) + p.l2 * cos(g12)) + f[1] * (p.l1 * sin(g1) + p.l2 * sin(g12));
        double qf1 = -p.l2 * f[0] * cos(g12) + p.l2 * f[1] * sin(g12);
        double power = x[2] * (u[0] - qf0) + x[3] * (u[1] - qf1);
        /* and -q_dot . Q F is F . v_B with B = l1 z1 + l2 z2: the force acts where it should */
        double vbx = p.l1 * x[2] * cos(g1) + p.l2 * (x[2] + x[3]) * cos(g12);
        double vbz = -p.l1 * x[2] * sin(g1) - p.l2 * (x[2] + x[3]) * sin(g12);
        double scale = 3 * (200 + 31 + 3); /* |qd| (|C_a| + |Q F| + |C|): the cancelling terms */
        assert_close(-(x[2] * qf0 + x[3] * qf1), f[0] * vbx + f[1] * vbz, 1e-12, 100, "F . v_B");
        assert_close(rate, power, 1e-9, scale, "dE/dt");

        /* no torque, no force: energy is conserved */
        const double zero[2] = { 0, 0 };
        m.derivative(&m, x, zero, zero, dx);
        assert_true(fabs(energy_rate(&p, x, dx)) <= 1e-9 * scale);
    }
}

static void jacobian_matches_differences(void **unused)
{
    exo2_params_t p = load();
    model_t m = init_model(&p);
    assert_non_null(m.jacobian);
    for (int i = 0; i < 50; i++) {
        double x[4] = { uniform(-M_PI, M_PI), uniform(-M_PI, M_PI), uniform(-3, 3), uniform(-3, 3) };
        double u[2] = { uniform(-200, 200), uniform(-200, 200) };
        double f[2] = { uniform(-50, 50), uniform(-50, 50) };
        double a[16];
        m.jacobian(&m, x, u, f, a);
        for (int k = 0; k < 4; k++) {
            double h = 1e-5, xp[4], xm[4], dp[4], dm[4];
            memcpy(xp, x, sizeof xp);
            memcpy(xm, x, sizeof xm);
            xp[k] += h;
            xm[k] -= h;
            m.derivative(&m, xp, u, f, dp);
            m.derivative(&m, xm, u, f, dm);
            /* the entries reach ~1e4 1/s^2; differences are good to ~1e-6 of that */
            for (int r = 0; r < 4; r++) assert_close(a[r * 4 + k], (dp[r] - dm[r]) / (2 * h), 1e-6, 1e3, "jacobian");
        }
    }
}

/* ---- 5. limits, validation, config ------------------------------------------------------------ */

static void saturate_at_transient_limit(void **unused)
{
    exo2_params_t p = load();
    model_t m = init_model(&p);
    double in[][2] = { { 250, -300 }, { 199.5, -50 }, { 200, -200 }, { -1e9, 1e9 } };
    double want[][2] = { { 200, -200 }, { 199.5, -50 }, { 200, -200 }, { -200, 200 } };
    for (size_t i = 0; i < sizeof in / sizeof in[0]; i++) {
        double out[2];
        m.saturate(&m, in[i], out);
        assert_true(out[0] == want[i][0] && out[1] == want[i][1]);
    }
}

static void model_fields_and_output(void **unused)
{
    exo2_params_t p = load();
    model_t m = init_model(&p);
    assert_string_equal(m.kind, "exo2");
    assert_int_equal(m.nx, 4);
    assert_int_equal(m.nq, 2);
    assert_int_equal(m.nu, 2);
    assert_int_equal(m.nf, 2);
    assert_int_equal(m.actuation, 1); /* RIG_COMMAND_T_MODE_TORQUE */
    assert_string_equal(m.joint_name[0], "gamma");
    assert_string_equal(m.joint_name[1], "delta");
    assert_string_equal(m.force_name[0], "X_F");
    assert_string_equal(m.force_name[1], "Z_F");
    assert_true(m.x0[0] == 0.6 && m.x0[1] == 0.7 && m.x0[2] == 0 && m.x0[3] == 0);
    assert_int_equal(m.nroots, 0);

    double x[4] = { 0.6, 0.7, 0.1, -0.2 }, u[2] = { 250, 10 }, f[2] = { 3, -5 };
    model_output_t out;
    memset(&out, 0, sizeof out);
    m.output(&m, x, u, f, &out);
    assert_true(out.position[0] == 0.6 && out.position[1] == 0.7);
    assert_true(out.velocity[0] == 0.1 && out.velocity[1] == -0.2);
    assert_true(out.effort[0] == 200 && out.effort[1] == 10); /* saturated */
    assert_true(isnan(out.current[0]) && isnan(out.current[1]));
    assert_int_equal(out.num_strain, 0);
    assert_int_equal(out.num_force, 2);
    assert_true(out.force[0] == 3 && out.force[1] == -5);
    assert_int_equal(out.num_aux, 4);
    assert_string_equal(m.aux_name[0], "continuous_ratio_C1");
    assert_string_equal(m.aux_name[3], "holding_ratio_C2");
    assert_close(out.aux[0], 200.0 / 50, 1e-15, 0, "ratio C1");
    assert_close(out.aux[1], 10.0 / 50, 1e-15, 0, "ratio C2");
    /* holding torque = the seed's C1, C2 with qd = qdd = 0 under the present force */
    const double zero[2] = { 0, 0 };
    double hold[2];
    seed_torques(&p, x, zero, zero, f, hold);
    assert_close(out.aux[2], fabs(hold[0]) / 50, 1e-12, 0.01, "holding C1");
    assert_close(out.aux[3], fabs(hold[1]) / 50, 1e-12, 0.01, "holding C2");
}

static void shipped_config_loads(void **unused)
{
    exo2_params_t p = load();
    /* the seed's values, SI */
    assert_true(p.l1 == 0.350 && p.m1 == 2.3 && p.lambda1 == 0.050);
    assert_true(p.a1 == 2.4e-2 && p.b1 == 2.3e-2 && p.d1 == 2.1e-3);
    assert_true(p.l2 == 0.270 && p.m2 == 0.3 && p.lambda2 == 0.135);
    assert_true(p.a2 == 1.8e-3 && p.b2 == 1.8e-3 && p.d2 == 4.3e-5);
    assert_true(p.g == 9.81 && p.transient_torque == 200 && p.continuous_torque == 50);
    size_t n;
    const config_field_t *fields = exo2_config_fields(&n);
    for (size_t i = 0; i < n; i++) {
        assert_true(strncmp(fields[i].key, "model.", 6) == 0);
        /* only the initial state (not a seed value) may be left out of the file */
        if (strncmp(fields[i].key, "model.initial.", 14) != 0) assert_null(fields[i].fallback);
    }
}

static void config_rejects_bad_values(void **unused)
{
    size_t n;
    const config_field_t *fields = exo2_config_fields(&n);
    exo2_params_t p;
    char err[ERR_LEN] = "";
    const char *neg[] = { "model.arm.mass=-2.3" };
    assert_int_equal(test_config_load_section(&p, fields, n, CONFIG, "model", neg, 1, err), -1);
    assert_non_null(strstr(err, "model.arm.mass"));

    /* a seed value left out is an error, not a silent default */
    char path[] = "/tmp/test_exo2_XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    FILE *in = fopen(CONFIG, "r"), *out = fdopen(fd, "w");
    assert_non_null(in);
    assert_non_null(out);
    char line[512];
    while (fgets(line, sizeof line, in))
        if (!strstr(line, "gravity:")) fputs(line, out);
    fclose(in);
    fclose(out);
    int rc = test_config_load_section(&p, fields, n, path, "model", NULL, 0, err);
    unlink(path);
    assert_int_equal(rc, -1);
    assert_non_null(strstr(err, "model.gravity"));
    assert_non_null(strstr(err, "missing"));
}

static void init_rejects_bad_params(void **unused)
{
    struct {
        const char *key;
        size_t offset;
        double value;
    } bad[] = {
        { "model.arm.mass", offsetof(exo2_params_t, m1), -2.3 },
        { "model.forearm.mass", offsetof(exo2_params_t, m2), 0 },
        { "model.arm.length", offsetof(exo2_params_t, l1), -0.35 },
        { "model.forearm.length", offsetof(exo2_params_t, l2), -0.27 },
        { "model.forearm.center_of_mass", offsetof(exo2_params_t, lambda2), 0.3 }, /* > l2 */
        { "model.arm.inertia.y", offsetof(exo2_params_t, b1), 0 },
        { "model.gravity", offsetof(exo2_params_t, g), NAN },
        { "model.actuator.continuous_torque", offsetof(exo2_params_t, continuous_torque), 250 },
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        exo2_params_t p = load();
        memcpy((char *)&p + bad[i].offset, &bad[i].value, sizeof(double));
        model_t m;
        char err[ERR_LEN] = "";
        assert_int_equal(exo2_init(&m, &p, err), -1);
        if (!strstr(err, bad[i].key)) fail_msg("'%s' does not name %s", err, bad[i].key);
    }
    /* the message stays inside its ERR_LEN buffer (the bytes after it are untouched) */
    exo2_params_t p = load();
    p.m1 = -1;
    model_t m;
    struct {
        char err[ERR_LEN];
        char guard[8];
    } out;
    memset(&out, 'G', sizeof out);
    assert_int_equal(exo2_init(&m, &p, out.err), -1);
    assert_true(strlen(out.err) < ERR_LEN);
    for (size_t i = 0; i < sizeof out.guard; i++) assert_int_equal(out.guard[i], 'G');
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(linearisation_reproduces_seed),
        cmocka_unit_test(static_torques_are_the_seed_gravity_terms),
        cmocka_unit_test(inverse_dynamics_is_the_seed_equations),
        cmocka_unit_test(forward_inverts_inverse),
        cmocka_unit_test(mass_matrix_symmetric_positive_definite),
        cmocka_unit_test(power_balance),
        cmocka_unit_test(jacobian_matches_differences),
        cmocka_unit_test(saturate_at_transient_limit),
        cmocka_unit_test(model_fields_and_output),
        cmocka_unit_test(shipped_config_loads),
        cmocka_unit_test(config_rejects_bad_values),
        cmocka_unit_test(init_rejects_bad_params),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
