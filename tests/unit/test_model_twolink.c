/* lib/sim/models/twolink against Jlassi (2013) (seed 001, docs/sources.md, comanipulation
 * §3.2 and §9 target 11): the thesis' scalar equations of motion (II.3.2.146-147) written out
 * literally below, its LFR (§4.5) closed by hand, its printed determinant, first-principles
 * energy, and CVODE. Run from the repository root (it loads config/twolink.yaml). */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#define TESTING_SEED 0x10b6944f7f752888ull
#include "testing.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "sim/sim.h"
#include "sim/models/twolink.h"
#include "config_testing.h"
#include "model_testing.h"

#define CONFIG "config/twolink.yaml"
#define NRANDOM 500

/* ---- helpers ------------------------------------------------------------------------------- */

static twolink_params_t load(void)
{
    twolink_params_t p;
    size_t n;
    const config_field_t *fields = twolink_config_fields(&n);
    char err[ERR_LEN] = "";
    memset(&p, 0, sizeof p);
    if (test_config_load_section(&p, fields, n, CONFIG, "model", NULL, 0, err)) fail_msg("%s", err);
    return p;
}


/* The shipped robot with friction and a random state, force and input, for the identities
 * that must hold for any parameters. */
static twolink_params_t with_friction(void)
{
    twolink_params_t p = load();
    p.joint1_friction = 0.7;
    p.joint2_friction = 1.3;
    return p;
}

static void random_state(double q[2], double qd[2])
{
    for (int i = 0; i < 2; i++) {
        q[i] = uniform(-M_PI, M_PI);
        qd[i] = uniform(-2, 2);
    }
}

/* ---- the shipped config and the model_t ---------------------------------------------------- */

static void shipped_config_loads(void **unused)
{
    twolink_params_t p = load();
    /* the thesis' values, III.4.3.2 = III.5.5 */
    assert_float_equal(p.link1_mass, 10, 0);
    assert_float_equal(p.link2_mass, 8, 0);
    assert_float_equal(p.payload_mass, 2, 0);
    assert_float_equal(p.link1_length, 5, 0);
    assert_float_equal(p.link2_length, 4, 0);
    assert_float_equal(p.gravity, 9.81, 0);
    assert_float_equal(p.joint1_friction, 0, 0); /* the thesis simulates without friction */
    assert_float_equal(p.joint2_friction, 0, 0);
    assert_float_equal(p.initial_q1, -M_PI / 3, 1e-15);
    assert_float_equal(p.initial_q2, M_PI / 18, 1e-15);

    model_t m;
    char err[ERR_LEN] = "";
    assert_int_equal(twolink_init(&m, &p, err), 0);
    check_arm2_model(&m, &p, "twolink", 2, "q1", "q2");
    assert_float_equal(m.x0[0], -M_PI / 3, 1e-15);
    assert_float_equal(m.x0[1], M_PI / 18, 1e-15);
    assert_float_equal(m.x0[2], 0, 0);
    assert_float_equal(m.x0[3], 0, 0);
}

/* ---- target 11: the model's values at q(0) = (-pi/3, pi/18) ---------------------------------- */

static void target11_values_at_start(void **unused)
{
    twolink_params_t p = load();
    twolink_constants_t c;
    twolink_constants(&p, &c);
    /* digest §3.2 derived constants, tolerance 1e-3 */
    assert_float_equal(c.j_alpha, 333.333, 1e-3);
    assert_float_equal(c.j_beta, 6, 1e-12);
    assert_float_equal(c.j_gamma, 74.667, 1e-3);
    assert_float_equal(c.j_epsilon, 75, 1e-12);
    assert_float_equal(c.j_eta, 20, 1e-12);

    double q[2] = { -M_PI / 3, M_PI / 18 }, mass[2][2], g[2], x[2], j[2][2];
    twolink_mass_matrix(&p, q, mass);
    assert_float_equal(mass[0][0], 333.333, 1e-3);
    assert_float_equal(mass[0][1], 41.042, 1e-3);
    assert_float_equal(mass[1][0], 41.042, 1e-3);
    assert_float_equal(mass[1][1], 74.667, 1e-3);
    twolink_gravity(&p, q, g);
    assert_float_equal(g[0], 367.875, 1e-3);
    assert_float_equal(g[1], 231.863, 1e-3);
    twolink_tip(&p, q, x);
    assert_float_equal(x[0], 6.4392, 1e-3);
    assert_float_equal(x[1], -3.6355, 1e-3);
    twolink_tip_jacobian(&p, q, j);
    assert_float_equal(j[0][0] * j[1][1] - j[0][1] * j[1][0], 18.794, 1e-3);
    /* R1's end point q_f = (-pi/6, pi/4): X = (7.1586, 0.3284) */
    double qf[2] = { -M_PI / 6, M_PI / 4 };
    twolink_tip(&p, qf, x);
    assert_float_equal(x[0], 7.1586, 1e-3);
    assert_float_equal(x[1], 0.3284, 1e-3);
    print_message("M(q0) = [%.4f %.4f; %.4f %.4f], g(q0) = (%.4f, %.4f), det J = %.4f\n", mass[0][0], mass[0][1],
                  mass[1][0], mass[1][1], g[0], g[1], j[0][0] * j[1][1] - j[0][1] * j[1][0]);

    /* target 12's model part: the mobility W = J M^-1 J^T at q(0) (digest §4.4) */
    double det = mass[0][0] * mass[1][1] - mass[0][1] * mass[1][0];
    double inv[2][2] = { { mass[1][1] / det, -mass[0][1] / det }, { -mass[1][0] / det, mass[0][0] / det } };
    double w[2][2] = { { 0 } };
    for (int r = 0; r < 2; r++)
        for (int s = 0; s < 2; s++)
            for (int a = 0; a < 2; a++)
                for (int b = 0; b < 2; b++) w[r][s] += j[r][a] * inv[a][b] * j[s][b];
    assert_float_equal(w[0][0], 0.07790, 5e-6);
    assert_float_equal(w[0][1], -0.03157, 5e-6);
    assert_float_equal(w[1][1], 0.20818, 5e-6);
}

/* det M >= 10488.9 for all q; det M equals the thesis' closed form (III.5.3.43) */
static void target11_mass_matrix_determinant(void **unused)
{
    twolink_params_t p = load();
    double m1 = p.link1_mass, m2 = p.link2_mass, mp = p.payload_mass;
    double l1 = p.link1_length, l2 = p.link2_length, lowest = INFINITY;
    for (int k = 0; k <= 36000; k++) {
        double q[2] = { 0.3, 0.3 + 2 * M_PI * k / 36000 }, mass[2][2];
        twolink_mass_matrix(&p, q, mass);
        double det = mass[0][0] * mass[1][1] - mass[0][1] * mass[1][0];
        double s = sin(q[1] - q[0]);
        double printed = l1 * l1 * l2 * l2 *
                         (mp * m1 / 3 + m1 * m2 / 9 + m2 * mp / 3 + m2 * m2 / 12 +
                          (m2 * mp + mp * mp + m2 * m2 / 4) * s * s);
        assert_close(det, printed, 1e-12, 0, "det M vs (III.5.3.43)");
        lowest = fmin(lowest, det);
    }
    print_message("min det M = %.4f (kg m^2)^2\n", lowest);
    /* digest: 10488.9 = J_a J_g - (J_b J_e)^2, at sin(q2 - q1) = 0 (stretched or folded) */
    twolink_constants_t c;
    twolink_constants(&p, &c);
    assert_close(lowest, c.j_alpha * c.j_gamma - pow(c.j_beta * c.j_eta, 2), 1e-12, 0, "min det M");
    assert_close(lowest, 10488.9, 1e-5, 0, "min det M vs digest");
}

/* The LFR of §4.5, closed with Delta = diag(d1, d1, d2, d3), reproduces M^-1 (-C qd + tau~),
 * the gravity-compensated frictionless dynamics, at random (q, qd, tau~). */
static void target11_lfr_reproduces_dynamics(void **unused)
{
    twolink_params_t p = load(); /* frictionless, as the LPV design (III.5.3.1) */
    twolink_constants_t c;
    twolink_constants(&p, &c);
    double ja = c.j_alpha, jg = c.j_gamma, k = c.j_beta * c.j_eta, vmax = 2;
    /* scheduling bounds, deliberately off-centre so rho_N != 0 is exercised */
    double rho2_min = -vmax, rho2_max = 1.5 * vmax, rho3_min = -1.2 * vmax, rho3_max = vmax;
    double rn2 = (rho2_max + rho2_min) / 2, r02 = (rho2_max - rho2_min) / 2;
    double rn3 = (rho3_max + rho3_min) / 2, r03 = (rho3_max - rho3_min) / 2;
    double worst = 0;
    for (int n = 0; n < NRANDOM; n++) {
        double q[2], qd[2] = { uniform(-vmax, vmax), uniform(-vmax, vmax) }, tau[2];
        q[0] = uniform(-M_PI, M_PI);
        q[1] = uniform(-M_PI, M_PI);
        tau[0] = uniform(-500, 500);
        tau[1] = uniform(-200, 200);
        double x[4] = { q[0], q[1], qd[0], qd[1] };
        double s = sin(q[1] - q[0]);
        double d1 = cos(q[1] - q[0]), d2 = (qd[1] * s - rn2) / r02, d3 = (qd[0] * s - rn3) / r03;
        double delta[4] = { d1, d1, d2, d3 };
        /* the printed blocks (III.5.3.62-78), with delta_3 in the rho_3 term (digest §8.6) */
        double m11[4][4] = { { 0, 0, 1, 0 }, { 0, 0, 0, 1 }, { 0, 0, 0, k / ja * rn2 }, { 0, 0, -k / jg * rn3, 0 } };
        double m12[4][2] = { { 0, 0 }, { 0, 0 }, { 1 / ja, 0 }, { 0, 1 / jg } };
        double m13[4][4] = { { 0, 0, 0, 0 }, { 0, 0, 0, 0 }, { -1, 0, 1, 0 }, { 0, -1, 0, -1 } };
        double kk = k * k / (ja * jg);
        double m31[4][4] = {
            { 0, 0, -kk * rn3, 0 }, { 0, 0, 0, kk * rn2 }, { 0, 0, 0, k / ja * r02 }, { 0, 0, k / jg * r03, 0 }
        };
        double m32[4][2] = { { 0, k / (ja * jg) }, { k / (ja * jg), 0 }, { 0, 0 }, { 0, 0 } };
        double m33[4][4] = { { 0, -k / ja, 0, -k / ja }, { -k / jg, 0, k / jg, 0 }, { 0, 0, 0, 0 }, { 0, 0, 0, 0 } };
        /* v = Delta z, z = M31 x + M32 tau + M33 v  =>  (I - Delta M33) v = Delta (M31 x + M32 tau) */
        double a[4][5];
        for (int r = 0; r < 4; r++) {
            double rhs = 0;
            for (int j = 0; j < 4; j++) rhs += m31[r][j] * x[j];
            for (int j = 0; j < 2; j++) rhs += m32[r][j] * tau[j];
            for (int j = 0; j < 4; j++) a[r][j] = (r == j) - delta[r] * m33[r][j];
            a[r][4] = delta[r] * rhs;
        }
        for (int piv = 0; piv < 4; piv++) { /* Gauss-Jordan with partial pivoting */
            int best = piv;
            for (int r = piv + 1; r < 4; r++)
                if (fabs(a[r][piv]) > fabs(a[best][piv])) best = r;
            for (int j = 0; j < 5; j++) {
                double t = a[piv][j];
                a[piv][j] = a[best][j];
                a[best][j] = t;
            }
            for (int r = 0; r < 4; r++) {
                if (r == piv) continue;
                double f = a[r][piv] / a[piv][piv];
                for (int j = piv; j < 5; j++) a[r][j] -= f * a[piv][j];
            }
        }
        double v[4], dx[4];
        for (int r = 0; r < 4; r++) v[r] = a[r][4] / a[r][r];
        for (int r = 0; r < 4; r++) {
            dx[r] = 0;
            for (int j = 0; j < 4; j++) dx[r] += m11[r][j] * x[j] + m13[r][j] * v[j];
            for (int j = 0; j < 2; j++) dx[r] += m12[r][j] * tau[j];
        }
        /* the model: gravity compensated by the input, no force */
        double g[2], u[2], qdd[2];
        twolink_gravity(&p, q, g);
        u[0] = g[0] + tau[0];
        u[1] = g[1] + tau[1];
        twolink_forward_dynamics(&p, q, qd, u, NULL, qdd);
        double scale = fmax(fabs(qdd[0]) + fabs(qdd[1]), 1);
        for (int i = 0; i < 2; i++) {
            assert_close(dx[i], qd[i], 1e-15, 1, "LFR position rows");
            double e = fabs(dx[2 + i] - qdd[i]) / scale;
            worst = fmax(worst, e);
            assert_true(e <= 1e-12);
        }
    }
    print_message("LFR vs model: worst relative difference %.2e\n", worst);
}

/* ---- the equations of motion ------------------------------------------------------------- */

/* (II.3.2.146) and (II.3.2.147) as printed, in the thesis' RELATIVE angles theta1 = q1,
 * theta2 = q2 - q1, solved for C_m1 and C_m2. Printed "g cos theta1 + theta2 (...)" reads
 * g cos(theta1 + theta2) (...) (lost parentheses, digest §0). c2 = m1 L1^2/12 and
 * c = m2 L2^2/12 are the centroidal inertias of the homogeneous bars (II.3.2.125, .134);
 * x_G1 = L1/2, x_G2 = L2/2. Friction: C_fo1 = -f1 theta1dot, C_fo2 = f2 theta2dot (the viscous
 * law this model assumes; the thesis names the torques only). */
static void printed_equations(const twolink_params_t *p, const double q[2], const double qd[2], const double qdd[2],
                              const double f[2], double cm[2])
{
    double m1 = p->link1_mass, m2 = p->link2_mass, M = p->payload_mass, g = p->gravity;
    double L1 = p->link1_length, L2 = p->link2_length, xG1 = L1 / 2, xG2 = L2 / 2;
    double c2 = m1 * L1 * L1 / 12, c = m2 * L2 * L2 / 12;
    double th1 = q[0], th2 = q[1] - q[0];
    double th1d = qd[0], th2d = qd[1] - qd[0];
    double th1dd = qdd[0], th2dd = qdd[1] - qdd[0];
    /* F_h = H_x u_theta2 + H_y v_theta2, u_theta2 at the absolute angle theta1 + theta2 */
    double Hx = f[0] * cos(th1 + th2) + f[1] * sin(th1 + th2);
    double Hy = -f[0] * sin(th1 + th2) + f[1] * cos(th1 + th2);
    double Cf01 = -p->joint1_friction * th1d, Cf02 = p->joint2_friction * th2d;

    double lhs146 = ((c2 + m1 * xG1 * xG1) + (m2 + M) * L1 * L1 + (m2 * L1 * xG2 + M * L2 * L1) * cos(th2)) * th1dd +
                    (m2 * L1 * xG2 + M * L2 * L1) * cos(th2) * th2dd;
    /* = (m2 L1 xG2 + M L2 L1) sin th2 (th1d + th2d)^2 + Cm1 - m1 xG1 g cos th1 + L1 cos th2 Hy
     *   + L1 sin th2 Hx + Cf01 + Cf02 - (m2 + M) g L1 cos th1 */
    cm[0] = lhs146 -
            ((m2 * L1 * xG2 + M * L2 * L1) * sin(th2) * (th1d + th2d) * (th1d + th2d) - m1 * xG1 * g * cos(th1) +
             L1 * cos(th2) * Hy + L1 * sin(th2) * Hx + Cf01 + Cf02 - (m2 + M) * g * L1 * cos(th1));

    double lhs147 = (-M * L2 * L1 * cos(th2) - M * L2 * L2 - m2 * xG2 * L1 * cos(th2) - (c + m2 * xG2 * xG2)) * th1dd +
                    (-M * L2 * L2 - (c + m2 * xG2 * xG2)) * th2dd;
    /* = -L2 Hy - Cm2 + g cos(th1 + th2) (m2 xG2 + L2 M) + (M L2 + m2 xG2) L1 th1d^2 sin th2 + Cf02 */
    cm[1] = -L2 * Hy + g * cos(th1 + th2) * (m2 * xG2 + L2 * M) + (M * L2 + m2 * xG2) * L1 * th1d * th1d * sin(th2) +
            Cf02 - lhs147;
}

static void inverse_dynamics_matches_printed_equations(void **unused)
{
    twolink_params_t p = with_friction();
    double worst = 0;
    for (int n = 0; n < NRANDOM; n++) {
        double q[2], qd[2], qdd[2] = { uniform(-5, 5), uniform(-5, 5) };
        double f[2] = { uniform(-50, 50), uniform(-50, 50) }, u[2], ref[2];
        random_state(q, qd);
        twolink_inverse_dynamics(&p, q, qd, qdd, f, u);
        printed_equations(&p, q, qd, qdd, f, ref);
        for (int i = 0; i < 2; i++) {
            double scale = 1000; /* the size of the gravity and inertia torques that sum here */
            worst = fmax(worst, fabs(u[i] - ref[i]) / scale);
            assert_close(u[i], ref[i], 1e-12, scale, "U vs (II.3.2.146-147)");
        }
    }
    print_message("inverse dynamics vs printed equations: worst %.2e of 1000 N m\n", worst);
}

static void forward_inverse_round_trip(void **unused)
{
    twolink_params_t p = with_friction();
    for (int n = 0; n < NRANDOM; n++) {
        double q[2], qd[2], u[2] = { uniform(-800, 800), uniform(-300, 300) };
        double f[2] = { uniform(-50, 50), uniform(-50, 50) }, qdd[2], back[2], again[2];
        random_state(q, qd);
        twolink_forward_dynamics(&p, q, qd, u, f, qdd);
        twolink_inverse_dynamics(&p, q, qd, qdd, f, back);
        for (int i = 0; i < 2; i++) assert_close(back[i], u[i], 1e-12, 1000, "inverse(forward(U))");
        double want[2] = { uniform(-5, 5), uniform(-5, 5) };
        twolink_inverse_dynamics(&p, q, qd, want, f, back);
        twolink_forward_dynamics(&p, q, qd, back, f, again);
        for (int i = 0; i < 2; i++) assert_close(again[i], want[i], 1e-12, 1, "forward(inverse(qdd))");
    }
    /* gravity compensation holds the arm still: U = g(q), qd = 0 */
    double q[2] = { -M_PI / 3, M_PI / 18 }, qd[2] = { 0, 0 }, g[2], qdd[2];
    twolink_gravity(&p, q, g);
    twolink_forward_dynamics(&p, q, qd, g, NULL, qdd);
    assert_true(fabs(qdd[0]) < 1e-14 && fabs(qdd[1]) < 1e-14);
}

/* M symmetric positive definite, at random q and random (valid) parameters */
static void mass_matrix_symmetric_positive_definite(void **unused)
{
    for (int n = 0; n < NRANDOM; n++) {
        twolink_params_t p = load();
        p.link1_mass = uniform(0.01, 50);
        p.link2_mass = uniform(0.01, 50);
        p.payload_mass = n % 5 ? uniform(0, 20) : 0;
        p.link1_length = uniform(0.05, 5);
        p.link2_length = uniform(0.05, 5);
        double q[2] = { uniform(-10, 10), uniform(-10, 10) }, mass[2][2];
        twolink_mass_matrix(&p, q, mass);
        assert_true(mass[0][1] == mass[1][0]);
        double det = mass[0][0] * mass[1][1] - mass[0][1] * mass[1][0];
        assert_true(mass[0][0] > 0);
        assert_true(det > 1e-9 * mass[0][0] * mass[1][1]); /* well inside, not rounding */
    }
}

/* Energy and power from first principles: the bars' and the payload's velocities and
 * accelerations from the geometry, qdd from derivative(). Power in = U.qd + F.v_P minus the
 * viscous dissipation f1 theta1dot^2 + f2 theta2dot^2. */
static void geometric_power(const twolink_params_t *p, const double q[2], const double qd[2], const double qdd[2],
                            double *de_dt, double *scale, double *energy)
{
    double m1 = p->link1_mass, m2 = p->link2_mass, mp = p->payload_mass, g = p->gravity;
    double L1 = p->link1_length, L2 = p->link2_length;
    double u1[2] = { cos(q[0]), sin(q[0]) }, v1[2] = { -sin(q[0]), cos(q[0]) };
    double u2[2] = { cos(q[1]), sin(q[1]) }, v2[2] = { -sin(q[1]), cos(q[1]) };
    double vg2[2], ag2[2], vp[2], ap[2], yg2, yp;
    for (int i = 0; i < 2; i++) {
        vg2[i] = L1 * qd[0] * v1[i] + L2 / 2 * qd[1] * v2[i];
        ag2[i] = L1 * (qdd[0] * v1[i] - qd[0] * qd[0] * u1[i]) + L2 / 2 * (qdd[1] * v2[i] - qd[1] * qd[1] * u2[i]);
        vp[i] = L1 * qd[0] * v1[i] + L2 * qd[1] * v2[i];
        ap[i] = L1 * (qdd[0] * v1[i] - qd[0] * qd[0] * u1[i]) + L2 * (qdd[1] * v2[i] - qd[1] * qd[1] * u2[i]);
    }
    yg2 = L1 * u1[1] + L2 / 2 * u2[1];
    yp = L1 * u1[1] + L2 * u2[1];
    double i1 = m1 * L1 * L1 / 3, i2 = m2 * L2 * L2 / 12; /* bar 1 about O1, bar 2 about G2 */
    double terms[7] = {
        i1 * qd[0] * qdd[0],
        m2 * (vg2[0] * ag2[0] + vg2[1] * ag2[1]),
        i2 * qd[1] * qdd[1],
        mp * (vp[0] * ap[0] + vp[1] * ap[1]),
        m1 * g * L1 / 2 * cos(q[0]) * qd[0],
        m2 * g * vg2[1],
        mp * g * vp[1],
    };
    *de_dt = 0;
    *scale = 0;
    for (int i = 0; i < 7; i++) {
        *de_dt += terms[i];
        *scale += fabs(terms[i]);
    }
    *energy = 0.5 * i1 * qd[0] * qd[0] + 0.5 * m2 * (vg2[0] * vg2[0] + vg2[1] * vg2[1]) + 0.5 * i2 * qd[1] * qd[1] +
              0.5 * mp * (vp[0] * vp[0] + vp[1] * vp[1]) + g * (m1 * L1 / 2 * u1[1] + m2 * yg2 + mp * yp);
}

static void power_balance(void **unused)
{
    /* no friction, no torque, no force: d/dt energy = 0, 1e-9 relative */
    twolink_params_t p = load();
    model_t m;
    char err[ERR_LEN];
    assert_int_equal(twolink_init(&m, &p, err), 0);
    double worst = 0;
    for (int n = 0; n < NRANDOM; n++) {
        double x[4], dx[4], u[2] = { 0, 0 }, f[2] = { 0, 0 }, de, scale, e;
        random_state(&x[0], &x[2]);
        m.derivative(&m, x, u, f, dx);
        geometric_power(&p, &x[0], &x[2], &dx[2], &de, &scale, &e);
        worst = fmax(worst, fabs(de) / scale);
        assert_true(fabs(de) <= 1e-9 * scale);
        assert_close(twolink_energy(&p, &x[0], &x[2]), e, 1e-12, 1000, "energy vs geometry");
    }
    print_message("conservative: worst |dE/dt| %.2e of the power terms\n", worst);

    /* and the full balance with friction, torques and a force */
    twolink_params_t pf = with_friction();
    assert_int_equal(twolink_init(&m, &pf, err), 0);
    for (int n = 0; n < NRANDOM; n++) {
        double x[4], dx[4], u[2] = { uniform(-500, 500), uniform(-200, 200) };
        double f[2] = { uniform(-50, 50), uniform(-50, 50) }, de, scale, e, j[2][2];
        random_state(&x[0], &x[2]);
        m.derivative(&m, x, u, f, dx);
        geometric_power(&pf, &x[0], &x[2], &dx[2], &de, &scale, &e);
        twolink_tip_jacobian(&pf, &x[0], j);
        double vp[2] = { j[0][0] * x[2] + j[0][1] * x[3], j[1][0] * x[2] + j[1][1] * x[3] };
        double rel = x[3] - x[2];
        double in = u[0] * x[2] + u[1] * x[3] + f[0] * vp[0] + f[1] * vp[1] - pf.joint1_friction * x[2] * x[2] -
                    pf.joint2_friction * rel * rel;
        assert_close(de, in, 1e-9, scale + fabs(in), "dE/dt = power in");
    }
}

/* ---- kinematics, force mapping, Jacobian ----------------------------------------------------- */

static void kinematics_and_force_mapping(void **unused)
{
    twolink_params_t p = load();
    for (int n = 0; n < NRANDOM; n++) {
        double q[2], qd[2], h = 1e-6;
        random_state(q, qd);
        /* J by central differences of the tip */
        double j[2][2], xp[2], xm[2];
        twolink_tip_jacobian(&p, q, j);
        for (int c = 0; c < 2; c++) {
            double qp[2] = { q[0], q[1] }, qm[2] = { q[0], q[1] };
            qp[c] += h;
            qm[c] -= h;
            twolink_tip(&p, qp, xp);
            twolink_tip(&p, qm, xm);
            check_jacobian_column(j, c, xp, xm, h);
        }
        assert_close(j[0][0] * j[1][1] - j[0][1] * j[1][0], p.link1_length * p.link2_length * sin(q[1] - q[0]), 1e-12,
                     20, "det J");
        /* Jdot qd = d/dt (J) qd along qd */
        double a[2], jp[2][2], jm[2][2];
        double qp[2] = { q[0] + h * qd[0], q[1] + h * qd[1] }, qm[2] = { q[0] - h * qd[0], q[1] - h * qd[1] };
        twolink_tip_bias_acceleration(&p, q, qd, a);
        twolink_tip_jacobian(&p, qp, jp);
        twolink_tip_jacobian(&p, qm, jm);
        check_bias_acceleration(a, jp, jm, qd, h);
        /* tau_h = J^T F is the thesis' (II.3.2.141): (L1 cos th2 H_y + L1 sin th2 H_x, L2 H_y) */
        double f[2] = { uniform(-50, 50), uniform(-50, 50) }, hs[2], tau[2], back[2];
        twolink_force_to_sensor(q, f, hs);
        twolink_human_torque(&p, q, f, tau);
        double th2 = q[1] - q[0];
        assert_close(tau[0], p.link1_length * (cos(th2) * hs[1] + sin(th2) * hs[0]), 1e-12, 500, "tau_h1");
        assert_close(tau[1], p.link2_length * hs[1], 1e-12, 500, "tau_h2");
        twolink_force_from_sensor(q, hs, back);
        for (int i = 0; i < 2; i++) assert_close(back[i], f[i], 1e-13, 50, "sensor round trip");
    }
}

static void model_output(void **unused)
{
    twolink_params_t p = load();
    model_t m;
    char err[ERR_LEN];
    assert_int_equal(twolink_init(&m, &p, err), 0);
    double x[4] = { -M_PI / 3, M_PI / 18, 0.3, -0.2 }, u[2] = { 12, -7 }, f[2] = { 3, 0 };
    model_output_t out;
    memset(&out, 0, sizeof out);
    m.output(&m, x, u, f, &out);
    for (int i = 0; i < 2; i++) {
        assert_float_equal(out.position[i], x[i], 0);
        assert_float_equal(out.velocity[i], x[2 + i], 0);
        assert_float_equal(out.effort[i], u[i], 0);
        assert_true(isnan(out.current[i]));
    }
    assert_int_equal(out.num_strain, 0);
    assert_int_equal(out.num_aux, 0);
    /* the sensor turns with link 2 (at pi/18): a horizontal 3 N has a small negative normal part */
    assert_int_equal(out.num_force, 2);
    assert_float_equal(out.force[0], 3 * cos(M_PI / 18), 1e-14);
    assert_float_equal(out.force[1], -3 * sin(M_PI / 18), 1e-14);
}

/* The analytic jacobian() against central differences of derivative(), friction and force on */
static void jacobian_matches_differences(void **unused)
{
    twolink_params_t p = with_friction();
    model_t m;
    char err[ERR_LEN];
    assert_int_equal(twolink_init(&m, &p, err), 0);
    double worst = 0;
    for (int n = 0; n < NRANDOM; n++) {
        double x[4], u[2] = { uniform(-800, 800), uniform(-300, 300) };
        double f[2] = { uniform(-50, 50), uniform(-50, 50) };
        random_state(&x[0], &x[2]);
        worst = fmax(worst, check_jacobian_by_differences(&m, x, u, f));
    }
    print_message("jacobian vs differences: worst %.2e\n", worst);
}

/* CVODE (the plant's integrator) on the frictionless robot released at q(0): energy stays */
static void cvode_conserves_energy(void **unused)
{
    twolink_params_t p = load();
    model_t m;
    char err[ERR_LEN];
    assert_int_equal(twolink_init(&m, &p, err), 0);
    sim_t *sim = sim_create(&m, m.x0, 1e-10, 1e-12, err);
    assert_non_null(sim);
    double u[2] = { 0, 0 }, f[2] = { 0, 0 }, e0 = twolink_energy(&p, &m.x0[0], &m.x0[2]), worst = 0;
    double scale = fabs(e0) + 1;
    for (int k = 1; k <= 3000; k++) {
        assert_int_equal(sim_advance(sim, k * 1e-3, u, f, err), 0);
        const double *x = sim_state(sim);
        worst = fmax(worst, fabs(twolink_energy(&p, &x[0], &x[2]) - e0) / scale);
    }
    print_message("CVODE 3 s free swing: energy drift %.2e of %.1f J (%ld steps)\n", worst, scale, sim_steps(sim));
    assert_true(worst < 1e-6);
    sim_destroy(sim);
}

/* ---- failure paths ------------------------------------------------------------------------- */

static void init_rejects_bad_parameters(void **unused)
{
    struct {
        size_t offset;
        double value;
        const char *key;
    } bad[] = {
        { offsetof(twolink_params_t, link1_mass), 0, "model.link1.mass" },
        { offsetof(twolink_params_t, link1_mass), -3, "model.link1.mass" },
        { offsetof(twolink_params_t, link1_length), 0, "model.link1.length" },
        { offsetof(twolink_params_t, link2_mass), NAN, "model.link2.mass" },
        { offsetof(twolink_params_t, link2_length), INFINITY, "model.link2.length" },
        { offsetof(twolink_params_t, payload_mass), -0.1, "model.payload.mass" },
        { offsetof(twolink_params_t, joint1_friction), -1, "model.joint1.viscous_friction" },
        { offsetof(twolink_params_t, joint2_friction), NAN, "model.joint2.viscous_friction" },
        { offsetof(twolink_params_t, gravity), -9.81, "model.gravity" },
        { offsetof(twolink_params_t, initial_q1), NAN, "model.initial.q1" },
        { offsetof(twolink_params_t, initial_q2), 1e4, "model.initial.q2" },
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        twolink_params_t p = load();
        *(double *)((char *)&p + bad[i].offset) = bad[i].value;
        model_t m;
        char err[ERR_LEN] = "";
        assert_int_equal(twolink_init(&m, &p, err), -1);
        if (!strstr(err, bad[i].key)) fail_msg("'%s' does not name %s", err, bad[i].key);
    }
    /* a payload of zero is a valid robot */
    twolink_params_t p = load();
    p.payload_mass = 0;
    model_t m;
    char err[ERR_LEN];
    assert_int_equal(twolink_init(&m, &p, err), 0);
}

static void config_rejects_bad_files(void **unused)
{
    size_t n;
    const config_field_t *fields = twolink_config_fields(&n);
    assert_int_equal(n, 10);
    for (size_t i = 0; i < n; i++) {
        assert_memory_equal(fields[i].key, "model.", 6);
        assert_null(fields[i].fallback); /* every value said in the rig file */
    }
    twolink_params_t p;
    expect_override_refused(&p, fields, n, CONFIG, "model", "model.link1.mass=0", "model.link1.mass");
    expect_override_refused(&p, fields, n, CONFIG, "model", "model.link1.mas=3", "model.link1.mas");
    /* a file missing a key */
    expect_missing_key_refused(&p, fields, n, "twolink", "model", "model:\n  link1:\n    mass: 10\n");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(shipped_config_loads),
        cmocka_unit_test(target11_values_at_start),
        cmocka_unit_test(target11_mass_matrix_determinant),
        cmocka_unit_test(target11_lfr_reproduces_dynamics),
        cmocka_unit_test(inverse_dynamics_matches_printed_equations),
        cmocka_unit_test(forward_inverse_round_trip),
        cmocka_unit_test(mass_matrix_symmetric_positive_definite),
        cmocka_unit_test(power_balance),
        cmocka_unit_test(kinematics_and_force_mapping),
        cmocka_unit_test(model_output),
        cmocka_unit_test(jacobian_matches_differences),
        cmocka_unit_test(cvode_conserves_energy),
        cmocka_unit_test(init_rejects_bad_parameters),
        cmocka_unit_test(config_rejects_bad_files),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
