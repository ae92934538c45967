/* controller/comanip against Jlassi (2013) (seed 001, docs/sources.md, comanipulation
 * §4.1-4.4 and §9 targets 6, 9, 10, 15): the two-link joint-space law and the penducobot's
 * inversion + state feedback, each closed with its plant model (lib/models) integrated by a
 * fixed-step RK4 at 0.1 ms (and CVODE, lib/sim/sim.h, as a cross-check) and driven at 1 kHz by the
 * law with a zero-order hold, as the rig runs it. References: the digest's linearisation
 * entries written out here (not the model's Jacobian), Eigen's eigenvalues (lib/sim/linalg.h), the
 * RTTG's phase durations for the final angle, forward kinematics and forward dynamics for the
 * inverse kinematics and the computed torque. Run from the repository root. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#define TESTING_SEED 0x10b6944f7f752888ull
#include "testing.h"
#include "rttg_testing.h"
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "laws/comanip.h"
#include "sim/linalg.h"
#include "sim/sim.h"
#include "config_testing.h"

#define T_US 1000
#define DT 1e-3
#define SUB 10 /* RK4 substeps of the plant per tick */
#define DEG (M_PI / 180)

/* ---- helpers ------------------------------------------------------------------------------- */


static void assert_near(double a, double b, double tol, const char *what)
{
    if (!(fabs(a - b) <= tol)) fail_msg("%s: %.17g != %.17g (|diff| %.3g > %.3g)", what, a, b, fabs(a - b), tol);
}

static char *write_temp(const char *text)
{
    static char path[64];
    snprintf(path, sizeof path, "/tmp/test_comanip_%d.yaml", (int)getpid());
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
    return path;
}

/* the thesis' robots (III.3.3, III.4.3.2) */
static penducobot_params_t penducobot(void)
{
    penducobot_params_t p = { 10, 5, 4, 2, 0.5, 0.8, 0.8, 9.81, -M_PI / 4, 1.5 * M_PI };
    return p;
}

static twolink_params_t twolink(void)
{
    twolink_params_t p = { 10, 5, 8, 4, 2, 0, 0, 9.81, -M_PI / 3, M_PI / 18 };
    return p;
}

/* defaults of a table, loaded from an empty law section */
static void load_defaults(void *target, const config_field_t *fields, size_t n)
{
    char err[ERR_LEN] = "";
    char *path = write_temp("rig:\n  name: x\n");
    if (test_config_load_section(target, fields, n, path, "law", NULL, 0, err)) fail_msg("%s", err);
    unlink(path);
}

/* A law's parameters (SIZE bytes at TARGET) zeroed, then at the defaults of the table FIELDS_OF gives. */
static void law_defaults(void *target, size_t size, const config_field_t *(*fields_of)(size_t *n))
{
    size_t n;
    memset(target, 0, size);
    const config_field_t *fields = fields_of(&n);
    load_defaults(target, fields, n);
}

/* each test then sets what it is about */
static comanip_twolink_params_t twolink_law_defaults(void)
{
    comanip_twolink_params_t p;
    law_defaults(&p, sizeof p, comanip_twolink_config_fields);
    return p;
}

static comanip_penducobot_params_t penducobot_law_defaults(void)
{
    comanip_penducobot_params_t p;
    law_defaults(&p, sizeof p, comanip_penducobot_config_fields);
    return p;
}

/* ---- configuration ------------------------------------------------------------------------- */

static void config_tables(void **unused)
{
    size_t n;
    const config_field_t *fields = comanip_twolink_config_fields(&n);
    comanip_twolink_params_t tp;
    memset(&tp, 0, sizeof tp);
    load_defaults(&tp, fields, n);
    assert_float_equal(tp.rttg.f_th, 1, 0);
    assert_float_equal(tp.rttg.f_th_minus, 0.75, 0);
    assert_float_equal(tp.kp, 400, 0);
    assert_float_equal(tp.kv, 40, 0);
    twolink_params_t tm = twolink();
    comanip_twolink_t tl;
    char err[ERR_LEN] = "";
    if (comanip_twolink_init(&tl, &tp, &tm, err)) fail_msg("%s", err);

    /* one table for the whole law: section, both prefixes */
    const config_field_t *pf = comanip_penducobot_config_fields(&n);
    comanip_penducobot_params_t pp;
    memset(&pp, 0, sizeof pp);
    char *path = write_temp("law:\n  rttg:\n    f_th: 4.475\n    f_th_minus: 4.475\n    eps_rise: 0.6\n"
                            "    V0: 0.25\n  comanip:\n    design: lqr\n");
    if (test_config_load_section(&pp, pf, n, path, "law", NULL, 0, err)) fail_msg("%s", err);
    assert_string_equal(pp.design, "lqr");
    assert_float_equal(pp.rttg.f_th, 4.475, 0);
    assert_float_equal(pp.poles[3], -20, 0);
    assert_float_equal(pp.lqr_q[0], 1e4, 0);
    assert_float_equal(pp.lqr_r, 1e-9, 0);
    assert_true(pp.feedforward_midpoint);
    penducobot_params_t pm = penducobot();
    comanip_penducobot_t pc;
    if (comanip_penducobot_init(&pc, &pp, &pm, err)) fail_msg("%s", err);
    assert_float_equal(pc.rttg.vmax, 0.05, 1e-15); /* omega0 = V0 / L */

    /* a typo */
    path = write_temp("law:\n  comanip:\n    pole5: -3\n");
    assert_int_equal(test_config_load_section(&pp, pf, n, path, "law", NULL, 0, err), -1);
    assert_non_null(strstr(err, "law.comanip.pole5"));
    unlink(path);
}

static void refused_parameters(void **unused)
{
    char err[ERR_LEN];
    twolink_params_t tm = twolink();
    comanip_twolink_params_t tp = twolink_law_defaults();
    comanip_twolink_t tl;
    /* target 15 through the law: V0 above ISO 10218's 0.25 m/s, naming the key */
    tp.rttg.V0 = 0.3;
    assert_int_equal(comanip_twolink_init(&tl, &tp, &tm, err), -1);
    assert_non_null(strstr(err, "law.rttg.V0"));
    tp.rttg.V0 = 0.2;
    tp.kp = -1;
    assert_int_equal(comanip_twolink_init(&tl, &tp, &tm, err), -1);
    assert_non_null(strstr(err, "law.comanip.kp"));
    tp.kp = 400;
    tm.initial_q2 = tm.initial_q1 + 0.01; /* all but folded */
    assert_int_equal(comanip_twolink_init(&tl, &tp, &tm, err), -1);
    assert_non_null(strstr(err, "law.comanip.min_elbow_sin"));
    tm = twolink();
    tm.link1_length = -1;
    assert_int_equal(comanip_twolink_init(&tl, &tp, &tm, err), -1);
    assert_non_null(strstr(err, "model.link1.length"));

    penducobot_params_t pm = penducobot();
    comanip_penducobot_params_t pp = penducobot_law_defaults();
    comanip_penducobot_t pc;
    pp.rttg.V0 = 0.26;
    assert_int_equal(comanip_penducobot_init(&pc, &pp, &pm, err), -1);
    assert_non_null(strstr(err, "law.rttg.V0"));
    pp.rttg.V0 = 0.25;
    strcpy(pp.design, "place");
    assert_int_equal(comanip_penducobot_init(&pc, &pp, &pm, err), -1);
    assert_non_null(strstr(err, "law.comanip.design"));
    /* given gains that destabilise (positive feedback on theta) are refused */
    strcpy(pp.design, "gains");
    pp.gains[0] = 1e4;
    assert_int_equal(comanip_penducobot_init(&pc, &pp, &pm, err), -1);
    assert_non_null(strstr(err, "not Hurwitz"));
    /* K = 0 is the feed-forward alone: the open loop at -45 deg is stable (target 8) */
    pp.gains[0] = 0;
    assert_int_equal(comanip_penducobot_init(&pc, &pp, &pm, err), 0);
    /* target 8: without friction the arm horizontal is not controllable (Remark 8) */
    strcpy(pp.design, "poles");
    pm.arm_friction = pm.pendulum_friction = 0;
    pm.initial_theta = 0;
    assert_int_equal(comanip_penducobot_init(&pc, &pp, &pm, err), -1);
    assert_non_null(strstr(err, "not controllable"));
    pm = penducobot();
    pp.poles[1] = 1;
    assert_int_equal(comanip_penducobot_init(&pc, &pp, &pm, err), -1);
    assert_non_null(strstr(err, "law.comanip.pole2"));
}

/* ---- two-link: inverse kinematics and computed torque -------------------------------------- */

static void twolink_inverse_kinematics(void **unused)
{
    twolink_params_t m = twolink();
    for (int i = 0; i < 2000; i++) {
        double q[2] = { uniform(-M_PI, M_PI), 0 }, elbow = i % 2 ? 1 : -1;
        q[1] = q[0] + elbow * uniform(0.06, M_PI - 0.06);
        double qd[2] = { uniform(-1, 1), uniform(-1, 1) }, qdd[2] = { uniform(-3, 3), uniform(-3, 3) };
        double x[2], j[2][2], bias[2], xd[2], xdd[2];
        twolink_tip(&m, q, x);
        twolink_tip_jacobian(&m, q, j);
        twolink_tip_bias_acceleration(&m, q, qd, bias);
        for (int r = 0; r < 2; r++) {
            xd[r] = j[r][0] * qd[0] + j[r][1] * qd[1];
            xdd[r] = j[r][0] * qdd[0] + j[r][1] * qdd[1] + bias[r];
        }
        double near[2] = { q[0] + uniform(-1, 1) + 2 * M_PI * (i % 3), q[1] + uniform(-1, 1) - 2 * M_PI };
        double qi[2], qdi[2], qddi[2];
        assert_int_equal(comanip_twolink_ik(&m, elbow, 0.05, x, xd, xdd, near, qi, qdi, qddi), 0);
        for (int r = 0; r < 2; r++) {
            assert_near(remainder(qi[r] - q[r], 2 * M_PI), 0, 1e-9, "q");
            assert_true(fabs(qi[r] - near[r]) <= M_PI + 1e-12); /* unwrapped next to the last */
            assert_near(qdi[r], qd[r], 1e-8, "qd = J^-1 xd");
            assert_near(qddi[r], qdd[r], 1e-7, "qdd = J^-1 (xdd - Jdot qd)");
        }
    }
    /* out of reach and within the singular margin */
    double far[2] = { 9.01, 0 }, near0[2] = { 0, 0 }, q[2];
    assert_int_equal(comanip_twolink_ik(&m, 1, 0.05, far, NULL, NULL, near0, q, NULL, NULL), -1);
    double edge[2] = { sqrt(25 + 16 + 40 * cos(0.04)), 0 }; /* sin(q2 - q1) = 0.04 < 0.05 */
    assert_int_equal(comanip_twolink_ik(&m, 1, 0.05, edge, NULL, NULL, near0, q, NULL, NULL), -1);
    double in[2] = { sqrt(25 + 16 + 40 * cos(0.06)), 0 };
    assert_int_equal(comanip_twolink_ik(&m, 1, 0.05, in, NULL, NULL, near0, q, NULL, NULL), 0);
    double nan_x[2] = { NAN, 1 };
    assert_int_equal(comanip_twolink_ik(&m, 1, 0.05, nan_x, NULL, NULL, near0, q, NULL, NULL), -1);
}

static void twolink_computed_torque(void **unused)
{
    /* exact linearisation: the model's forward dynamics under the law's U, with the same human
     * force, gives qdd = qdd_d + Kv e' + Kp e, whatever the force (it is compensated) */
    twolink_params_t m = twolink();
    m.joint1_friction = 0.7; /* friction compensated too */
    m.joint2_friction = 0.3;
    comanip_twolink_params_t p = twolink_law_defaults();
    p.torque_limit = 1e9;
    p.rttg.filter_hz = 0;
    comanip_twolink_t c;
    char err[ERR_LEN];
    if (comanip_twolink_init(&c, &p, &m, err)) fail_msg("%s", err);
    double f[2] = { 0.8, 2.5 };
    for (int k = 0; k < 600; k++) {
        double q[2] = { c.q_d[0] + uniform(-0.01, 0.01), c.q_d[1] + uniform(-0.01, 0.01) };
        double qd[2] = { c.qd_d[0] + uniform(-0.05, 0.05), c.qd_d[1] + uniform(-0.05, 0.05) };
        double u[2], qdd[2];
        assert_int_equal(comanip_twolink_step(&c, T_US, q, qd, f, u), 0);
        twolink_forward_dynamics(&m, q, qd, u, f, qdd);
        for (int i = 0; i < 2; i++) {
            double want = c.qdd_d[i] + 40 * (c.qd_d[i] - qd[i]) + 400 * (c.q_d[i] - q[i]);
            assert_near(qdd[i], want, 1e-9 * fmax(1, fabs(want)), "qdd under the computed torque");
        }
    }
    assert_true(c.rttg.out.phase == RTTG_CRUISE);
    /* no measurement: the feed-forward of the reference, flagged */
    double bad[2] = { NAN, 0 }, qd[2] = { 0, 0 }, u[2], ff[2];
    assert_int_equal(comanip_twolink_step(&c, T_US, bad, qd, f, u), -1);
    twolink_inverse_dynamics(&m, c.q_d, c.qd_d, c.qdd_d, f, ff);
    assert_near(u[0], ff[0], 1e-9, "feed-forward alone");
    assert_near(u[1], ff[1], 1e-9, "");
    assert_int_equal(c.bad_inputs, 1);
}

/* ---- two-link closed loop (run R2) --------------------------------------------------------- */

typedef struct {
    const twolink_params_t *m;
    double u[2], f[2];
} tl_plant_t;

static void tl_rhs(const tl_plant_t *p, const double x[4], double dx[4])
{
    dx[0] = x[2];
    dx[1] = x[3];
    twolink_forward_dynamics(p->m, x, x + 2, p->u, p->f, dx + 2);
}

static void tl_rk4(const tl_plant_t *p, double x[4], double h)
{
    double k1[4], k2[4], k3[4], k4[4], t[4];
    tl_rhs(p, x, k1);
    for (int i = 0; i < 4; i++) t[i] = x[i] + h / 2 * k1[i];
    tl_rhs(p, t, k2);
    for (int i = 0; i < 4; i++) t[i] = x[i] + h / 2 * k2[i];
    tl_rhs(p, t, k3);
    for (int i = 0; i < 4; i++) t[i] = x[i] + h * k3[i];
    tl_rhs(p, t, k4);
    for (int i = 0; i < 4; i++) x[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
}

static void twolink_run_r2(void **unused)
{
    /* R2: force towards X(q_f), q_f = (-pi/6, pi/4), amplitude 3 sin(pi t / 10) N (max 3 N);
     * thresholds 1 / 0.75 N, eps 0.3 s, V0 = 0.25 m/s, the default 20 Hz filter */
    twolink_params_t m = twolink();
    comanip_twolink_params_t p = twolink_law_defaults();
    p.rttg.V0 = 0.25;
    comanip_twolink_t c;
    char err[ERR_LEN];
    if (comanip_twolink_init(&c, &p, &m, err)) fail_msg("%s", err);
    double qf[2] = { -M_PI / 6, M_PI / 4 }, x0[2], xf[2];
    double x[4] = { m.initial_q1, m.initial_q2, 0, 0 };
    twolink_tip(&m, x, x0);
    twolink_tip(&m, qf, xf);
    assert_near(x0[0], 6.4392, 1e-4, "X(q(0)) x (digest §5)");
    assert_near(x0[1], -3.6355, 1e-4, "X(q(0)) y");
    double d[2] = { xf[0] - x0[0], xf[1] - x0[1] }, dn = hypot(d[0], d[1]);
    d[0] /= dn;
    d[1] /= dn;
    tl_plant_t plant = { &m, { 0, 0 }, { 0, 0 } };
    double err_max = 0, angle_max = 0, length = 0, tip_prev[2] = { x0[0], x0[1] }, umax = 0;
    for (int k = 0; k <= 12000; k++) {
        double t = k * DT, a = t <= 10 ? 3 * sin(M_PI * t / 10) : 0;
        double f[2] = { a * d[0], a * d[1] }, u[2];
        assert_int_equal(comanip_twolink_step(&c, k ? T_US : 0, x, x + 2, f, u), 0);
        plant.u[0] = u[0];
        plant.u[1] = u[1];
        umax = fmax(umax, fmax(fabs(u[0]), fabs(u[1])));
        double tip[2], j[2][2];
        twolink_tip(&m, x, tip);
        err_max = fmax(err_max, hypot(tip[0] - c.rttg.out.x[0], tip[1] - c.rttg.out.x[1]));
        length += hypot(tip[0] - tip_prev[0], tip[1] - tip_prev[1]);
        tip_prev[0] = tip[0];
        tip_prev[1] = tip[1];
        if (c.rttg.out.phase == RTTG_CRUISE && t > 2) { /* the tip's velocity J qd along F */
            twolink_tip_jacobian(&m, x, j);
            double v[2] = { j[0][0] * x[2] + j[0][1] * x[3], j[1][0] * x[2] + j[1][1] * x[3] };
            angle_max = fmax(angle_max, fabs(atan2(v[0] * f[1] - v[1] * f[0], v[0] * f[0] + v[1] * f[1])));
        }
        for (int s = 0; s < SUB; s++) { /* the force moves slowly: held over the tick */
            plant.f[0] = f[0];
            plant.f[1] = f[1];
            tl_rk4(&plant, x, DT / SUB);
        }
    }
    print_message("R2: max |X - X_d| %.3g m, max angle(J qd, F) in cruise %.3g rad, path %.6f m "
                  "= %.4f V0, max |U| %.1f N m\n",
                  err_max, angle_max, length, length / 0.25, umax);
    /* "velocity colinear with F_h from the rising-threshold crossing until the stop" (R2) */
    assert_true(angle_max < 1e-3);
    /* "position errors tres negligeables": the ZOH at 1 kHz leaves micrometres */
    assert_true(err_max < 1e-4);
    /* the tip's path: V0 (t_f - t_r), t_r, t_f the filtered force's crossings (target 3) */
    assert_near(length, 8.1140 * 0.25, 0.03 * 0.25, "path length about 8.114 V0");
    assert_near(length, hypot(c.rttg.out.x[0] - x0[0], c.rttg.out.x[1] - x0[1]), 1e-4, "a straight path");
    assert_true(fabs(x[2]) < 1e-6 && fabs(x[3]) < 1e-6); /* at rest again */
    assert_true(umax < 1000);
    assert_int_equal(c.saturated, 0);
    assert_int_equal(c.rttg.rises, 1);
    assert_int_equal(c.rttg.falls, 1);
}

static void twolink_workspace_limit(void **unused)
{
    /* pushing outwards for 12 s would stretch the arm (singular): the law holds at the margin */
    twolink_params_t m = twolink();
    comanip_twolink_params_t p = twolink_law_defaults();
    p.rttg.V0 = 0.25;
    comanip_twolink_t c;
    char err[ERR_LEN];
    if (comanip_twolink_init(&c, &p, &m, err)) fail_msg("%s", err);
    double x[4] = { m.initial_q1, m.initial_q2, 0, 0 }, tip0[2];
    twolink_tip(&m, x, tip0);
    tl_plant_t plant = { &m, { 0, 0 }, { 0, 0 } };
    double r0 = hypot(tip0[0], tip0[1]), sin_min = 1;
    for (int k = 0; k <= 16000; k++) {
        double sign = k < 12000 ? 5 : -5; /* outwards, then back */
        double f[2] = { sign * tip0[0] / r0, sign * tip0[1] / r0 }, u[2];
        comanip_twolink_step(&c, k ? T_US : 0, x, x + 2, f, u);
        assert_true(isfinite(u[0]) && isfinite(u[1]));
        assert_true(fabs(sin(c.q_d[1] - c.q_d[0])) >= 0.05);
        sin_min = fmin(sin_min, fabs(sin(x[1] - x[0])));
        plant.u[0] = u[0];
        plant.u[1] = u[1];
        plant.f[0] = f[0];
        plant.f[1] = f[1];
        for (int s = 0; s < SUB; s++) tl_rk4(&plant, x, DT / SUB);
        if (k == 11999) {
            assert_true(c.holding);
            assert_true(c.workspace_holds > 100);
        }
    }
    assert_false(c.holding); /* pushed back in: it follows again */
    /* the reference never entered the margin; the arm, stopped from ~1 rad/s joint speed (the
     * Jacobian's inverse near stretched) under the 2000 N m limit, overshoots into it (computed:
     * sin(q2 - q1) down to ~0.008) but stays on its elbow branch */
    print_message("workspace: %ld holds, %ld saturated samples, min sin(q2 - q1) of the arm %.4f\n", c.workspace_holds,
                  c.saturated, sin_min);
    assert_true(sin_min > 0.005);
    assert_true(c.saturated > 0);
    double tip[2];
    twolink_tip(&m, x, tip);
    assert_true(hypot(tip[0], tip[1]) < 8.9);
}

/* ---- penducobot: linearisation, pole placement, LQ (targets 8-10) ------------------------ */

/* the digest's clean linearisation (III.3.2.9 with the corrected gravity entries) */
static void digest_linear(const penducobot_params_t *m, double x01, double a[4][4], double b[4])
{
    double mu = m->pendulum_mass, l = m->pivot_distance, h = m->pendulum_length, L = m->arm_length;
    double jt = m->arm_mass * L * L / 3 + mu * l * l, ja = mu * h * h, jat = mu * l * h;
    double gt = m->arm_mass * L / 2 + mu * l, ga = mu * h, g = m->gravity;
    double fa = m->pendulum_friction, fo = m->arm_friction, s = sin(x01);
    double dl = 1 / (ja * jt - jat * jat * s * s);
    memset(a, 0, 16 * sizeof(double));
    a[0][2] = a[1][3] = 1;
    a[2][0] = dl * ja * gt * g * s;
    a[2][1] = -dl * jat * ga * g * s;
    a[3][0] = dl * jat * gt * g * s * s;
    a[3][1] = -dl * jt * ga * g;
    a[2][2] = dl * (-(fa + fo) * ja + fa * jat * s);
    a[2][3] = dl * (fa * ja - fa * jat * s);
    a[3][2] = dl * (fa * jt - jat * s * (fa + fo));
    a[3][3] = dl * (-fa * jt + fa * jat * s);
    b[0] = b[1] = 0;
    b[2] = dl * ja;
    b[3] = dl * jat * s;
}

static void closed_loop_eigs(const double a[4][4], const double b[4], const double k[4], double re[4], double im[4])
{
    double acl[16];
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) acl[i * 4 + j] = a[i][j] + b[i] * k[j];
    assert_int_equal(linalg_eigenvalues(4, acl, re, im), 0);
    for (int i = 0; i < 4; i++) /* sort by real part, then imaginary */
        for (int j = i + 1; j < 4; j++)
            if (re[j] < re[i] - 1e-9 || (fabs(re[j] - re[i]) <= 1e-9 && im[j] < im[i])) {
                double t = re[i];
                re[i] = re[j];
                re[j] = t;
                t = im[i];
                im[i] = im[j];
                im[j] = t;
            }
}

/* printed LQ gains act on w = (theta~, theta~', phi~, phi~') with u = -K w: K_z = -K_w T */
static void from_w(const double kw[4], double kz[4])
{
    kz[0] = -(kw[0] - kw[2]);
    kz[1] = -kw[2];
    kz[2] = -(kw[1] - kw[3]);
    kz[3] = -kw[3];
}

static void penducobot_pole_placement(void **unused)
{
    penducobot_params_t m = penducobot();
    double a[4][4], b[4], ad[4][4], bd[4];
    comanip_penducobot_linearise(&m, -M_PI / 4, a, b);
    digest_linear(&m, -M_PI / 4, ad, bd);
    for (int i = 0; i < 4; i++) {
        assert_near(b[i], bd[i], 1e-12 * fabs(bd[2]), "B = the digest's");
        for (int j = 0; j < 4; j++) assert_near(a[i][j], ad[i][j], 1e-9 * fmax(1, fabs(ad[i][j])), "A = the digest's");
    }
    /* open loop (target 8): -0.0038 +- 1.3982j, -0.9787 +- 4.7085j */
    double zero[4] = { 0, 0, 0, 0 }, re[4], im[4];
    closed_loop_eigs(ad, bd, zero, re, im);
    assert_near(re[0], -0.9787, 5e-3 * 4.8, "fast mode");
    assert_near(fabs(im[0]), 4.7085, 5e-3 * 4.8, "");
    assert_near(re[2], -0.0038, 5e-3 * 1.4, "slow mode");
    assert_near(fabs(im[2]), 1.3982, 5e-3 * 1.4, "");

    /* target 9: K = [-13542.07, 2296.34, -9978.18, -1122.36], U = +K z */
    double poles[4] = { -2, -8, -8.5, -20 }, k[4];
    assert_int_equal(comanip_place_poles(a, b, poles, k), 0);
    double want[4] = { -13542.07, 2296.34, -9978.18, -1122.36 };
    print_message("pole placement K = [%.4f, %.4f, %.4f, %.4f]\n", k[0], k[1], k[2], k[3]);
    for (int i = 0; i < 4; i++) assert_near(k[i], want[i], 0.006, "pole-placement gain");
    /* ... and the same K in (theta~, phi~, ...): [-11245.73, 2296.34, -11100.54, -1122.36] */
    assert_near(k[0] + k[1], -11245.73, 0.01, "K_phi 1");
    assert_near(k[2] + k[3], -11100.54, 0.01, "K_phi 3");
    closed_loop_eigs(ad, bd, k, re, im); /* on the digest's A, B, by Eigen */
    double sorted[4] = { -20, -8.5, -8, -2 };
    for (int i = 0; i < 4; i++) {
        assert_near(re[i], sorted[i], 1e-6, "eig(A + B K)");
        assert_near(im[i], 0, 1e-6, "real poles");
    }
    assert_true(comanip_hurwitz(ad, bd, k));
    assert_false(comanip_hurwitz(ad, bd, (double[4]){ 1e4, 0, 0, 0 }));
    /* other poles, complex-free: still placed */
    double p2[4] = { -1, -3, -5, -7 };
    assert_int_equal(comanip_place_poles(a, b, p2, k), 0);
    closed_loop_eigs(a, b, k, re, im);
    for (int i = 0; i < 4; i++) assert_near(re[i], -7 + 2 * i, 1e-6, "other poles");
    /* uncontrollable pair (target 8): no friction, theta0 = 0 */
    m.arm_friction = m.pendulum_friction = 0;
    comanip_penducobot_linearise(&m, 0, a, b);
    assert_int_equal(comanip_place_poles(a, b, poles, k), -1);
}

static void penducobot_lq(void **unused)
{
    penducobot_params_t m = penducobot();
    comanip_penducobot_params_t p = penducobot_law_defaults();
    strcpy(p.design, "lqr"); /* Q2, R2 by default */
    p.rttg.f_th = p.rttg.f_th_minus = 4.475;
    comanip_penducobot_t c;
    char err[ERR_LEN];
    if (comanip_penducobot_init(&c, &p, &m, err)) fail_msg("%s", err);
    /* target 10: LQR(Q2, R2) in (theta~, theta~', phi~, phi~'), u = -K w: ~[3.1621e6, 2.60e4, 33, 15] */
    double kw[4] = { -(c.k[0] + c.k[1]), -(c.k[2] + c.k[3]), -c.k[1], -c.k[3] };
    print_message("LQR(Q2, R2), u = -K w: K = [%.6g, %.6g, %.6g, %.6g]\n", kw[0], kw[1], kw[2], kw[3]);
    assert_near(kw[0], 3.1621e6, 0.05 * 3.1621e6, "LQ K1");
    assert_near(kw[1], 2.60e4, 0.05 * 2.60e4, "LQ K2");
    assert_near(kw[0], 3.1621e6, 1e-3 * 3.1621e6, "the digest's recomputation, tighter");
    assert_near(kw[1], 2.5995e4, 1e-3 * 2.5995e4, "");
    assert_near(kw[2], 33.1, 0.02 * 33.1, "LQ K3 (the thesis prints 45.616: 27 % off, digest §4.3)");
    assert_near(kw[3], 14.87, 0.02 * 14.87, "LQ K4");
    /* closed-loop poles of the recomputed gain on the digest's A: the phi mode left nearly open */
    double ad[4][4], bd[4], re[4], im[4];
    digest_linear(&m, -M_PI / 4, ad, bd);
    closed_loop_eigs(ad, bd, c.k, re, im);
    assert_true(comanip_hurwitz(ad, bd, c.k));
    assert_near(re[3], -0.80, 0.05, "phi mode kept (-0.80 +- 4.36j)");
    assert_near(fabs(im[3]), 4.36, 0.05, "");
    /* the printed K2 and K1 under this reading: both Hurwitz, with the digest's poles */
    double k2w[4] = { 3162100, 25578, 45.616, 15.412 }, k1w[4] = { -3453.8, 27116, -34849, -2979.6 }, kz[4];
    from_w(k2w, kz);
    assert_true(comanip_hurwitz(ad, bd, kz));
    closed_loop_eigs(ad, bd, kz, re, im);
    assert_near(re[0], -128.5, 0.5, "printed K2: -128.5 +- 123.8j");
    assert_near(fabs(im[0]), 123.8, 0.5, "");
    assert_near(re[3], -0.80, 0.01, "printed K2: -0.80 +- 4.36j");
    assert_near(fabs(im[3]), 4.36, 0.01, "");
    from_w(k1w, kz);
    assert_true(comanip_hurwitz(ad, bd, kz));
    closed_loop_eigs(ad, bd, kz, re, im);
    assert_near(re[0], -468.8, 0.5, "printed K1: -468.8");
    assert_near(re[1], -3.28, 0.01, "-3.28");
    assert_near(re[3], -1.29, 0.01, "-1.29 +- 1.55j");
    assert_near(fabs(im[3]), 1.55, 0.01, "");
}

/* ---- penducobot closed loop (target 9) ----------------------------------------------------- */

typedef struct {
    const penducobot_params_t *m;
    double u;
    double fn;                       /* the human's force normal to the arm at P, N (follows the arm) */
    const comanip_penducobot_t *law; /* non-NULL: the continuous-time law, evaluated at t */
    double tau;                      /* time since the law's last sample */
} pc_plant_t;

static void pc_force(const pc_plant_t *p, const double x[4], double f[2]);

/* U(t) = U_d(t) - C_h(x) + K (x - x_d(t)): the law of III.3.1.5 in continuous time */
static double continuous_law(const pc_plant_t *p, double tau, const double x[4])
{
    const comanip_penducobot_t *c = p->law;
    double qd[2], qdd[2], vd[2], ud, f[2], th[2];
    comanip_penducobot_reference(c, tau, qd, vd, qdd, &ud);
    pc_force(p, x, f);
    penducobot_human_torque(p->m, x, f, th);
    double z[4] = { x[0] - qd[0], x[1] - qd[1], x[2] - vd[0], x[3] - vd[1] };
    return ud - th[0] + c->k[0] * z[0] + c->k[1] * z[1] + c->k[2] * z[2] + c->k[3] * z[3];
}

static void pc_force(const pc_plant_t *p, const double x[4], double f[2])
{
    f[0] = -sin(x[0]) * p->fn; /* fn v_theta */
    f[1] = cos(x[0]) * p->fn;
}

static void pc_rhs(const pc_plant_t *p, double tau, const double x[4], double dx[4])
{
    double f[2], u = p->law ? continuous_law(p, tau, x) : p->u;
    pc_force(p, x, f);
    dx[0] = x[2];
    dx[1] = x[3];
    penducobot_forward_dynamics(p->m, x, x + 2, u, f, dx + 2);
}

static void pc_rk4(pc_plant_t *p, double x[4], double h)
{
    double k1[4], k2[4], k3[4], k4[4], t[4], tau = p->tau;
    pc_rhs(p, tau, x, k1);
    for (int i = 0; i < 4; i++) t[i] = x[i] + h / 2 * k1[i];
    pc_rhs(p, tau + h / 2, t, k2);
    for (int i = 0; i < 4; i++) t[i] = x[i] + h / 2 * k2[i];
    pc_rhs(p, tau + h / 2, t, k3);
    for (int i = 0; i < 4; i++) t[i] = x[i] + h * k3[i];
    pc_rhs(p, tau + h, t, k4);
    for (int i = 0; i < 4; i++) x[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    p->tau += h;
}

typedef struct {
    double err_max, alpha_err_max, theta_final, theta_d_final, err_at[6], umax;
    long saturated;
} pc_run_t;

/* The scenario of target 9: omega0 = 0.2 rad/s, a CCW force above the threshold for t in
 * [1, 6) s, eps 0.6 / 0.3 s, thresholds +-4.475 N (no filter, as the thesis); 8 s. */
enum { ZOH, CONTINUOUS, CVODE };

static pc_run_t penducobot_run(const char *design, double dtheta, double dalpha, bool midpoint, int plant_kind)
{
    penducobot_params_t m = penducobot();
    comanip_penducobot_params_t p = penducobot_law_defaults();
    p.rttg = rttg_test_params(4.475, 4.475, 0.2 * 5, 0.6, 0.3, 0);
    /* the thesis' run exceeds ISO 10218: omega0 L = 1 m/s; a deliberate override, no rig file can */
    p.rttg.speed_limit = 1.0;
    snprintf(p.design, sizeof p.design, "%s", design);
    p.feedforward_midpoint = midpoint;
    comanip_penducobot_t c;
    char err[ERR_LEN];
    if (comanip_penducobot_init(&c, &p, &m, err)) fail_msg("%s", err);
    assert_near(c.rttg.vmax, 0.2, 1e-15, "omega0");
    double x[4] = { -M_PI / 4 + dtheta, 1.5 * M_PI + dalpha, 0, 0 };
    pc_plant_t plant = { &m, 0, 0, plant_kind == CONTINUOUS ? &c : NULL, 0 };
    bool cvode = plant_kind == CVODE;
    model_t model;
    sim_t *sim = NULL;
    if (cvode) {
        assert_int_equal(penducobot_init(&model, &m, err), 0);
        sim = sim_create(&model, x, 1e-11, 1e-13, err);
        if (!sim) fail_msg("%s", err);
    }
    pc_run_t run;
    memset(&run, 0, sizeof run);
    for (int k = 0; k <= 8000; k++) {
        plant.fn = k >= 1000 && k < 6000 ? 5.0 : 0.0; /* <F, v_theta> = 5 N > 4.475 N */
        double f[2], u;
        pc_force(&plant, x, f);
        int rc = comanip_penducobot_step(&c, k ? T_US : 0, x, x + 2, f, &u);
        if (rc) fail_msg("step %d failed", k);
        double e = fabs(x[0] - c.q_d[0]);
        run.err_max = fmax(run.err_max, e);
        run.alpha_err_max = fmax(run.alpha_err_max, fabs(x[1] - c.q_d[1]));
        run.umax = fmax(run.umax, fabs(u));
        if (k % 1000 == 0 && k / 1000 <= 5) run.err_at[k / 1000] = e;
        if (k == 8000) break;
        plant.u = u;
        if (cvode) {
            /* the force held over the tick: at 5 N normal, its normal part changes by
             * 5 (1 - cos(0.2 ms rad)) ~ 1e-7 N within it */
            if (sim_advance(sim, (k + 1) * DT, &u, f, err)) fail_msg("%s", err);
            memcpy(x, sim_state(sim), sizeof x);
        } else {
            plant.tau = 0;
            for (int s = 0; s < SUB; s++) pc_rk4(&plant, x, DT / SUB);
        }
    }
    run.theta_final = x[0];
    run.theta_d_final = c.q_d[0];
    run.saturated = c.saturated;
    if (sim) sim_destroy(sim);
    return run;
}

static void penducobot_nominal_run(void **unused)
{
    pc_run_t run = penducobot_run("poles", 0, 0, true, ZOH);
    /* final theta = -45 deg + omega0 (eps_r / 2 + 4.4 s + eps_f / 2) = 10.577 deg, exact on the
     * 1 ms grid (the events fall on the samples t = 1 s, 6 s) */
    double expected = -45 + 0.2 * (0.3 + 4.4 + 0.15) / DEG;
    assert_near(expected, 10.577, 5e-4, "the digest's 10.577 deg");
    assert_near(run.theta_d_final / DEG, expected, 1e-9, "theta_d");
    assert_near(run.theta_final / DEG, expected, 1e-5, "theta, degrees");
    assert_int_equal(run.saturated, 0);
    assert_true(run.umax < 400);

    /* The digest's "tracking error < 1e-9 rad" holds for the law in continuous time (exact
     * inversion feed-forward): evaluated at every RK4 stage, the error is the integrators' */
    pc_run_t ct = penducobot_run("poles", 0, 0, true, CONTINUOUS);
    if (!(ct.err_max < 1e-9)) fail_msg("continuous-time tracking error %.3g rad", ct.err_max);
    assert_true(ct.alpha_err_max < 1e-9);
    assert_near(ct.theta_final / DEG, expected, 1e-7, "continuous-time law, degrees");

    print_message("nominal: final theta %.6f deg (theta_d %.6f); max |theta~| continuous-time law "
                  "%.3g rad, 1 kHz ZOH %.3g rad\n",
                  run.theta_final / DEG, run.theta_d_final / DEG, ct.err_max, run.err_max);
    /* At 1 kHz with the torque held over each tick (the rig) it cannot hold: a constant torque
     * cannot follow U_d's slope U_d' (~370 N m/s in the rise) within the tick. With U_d taken at
     * mid-tick the velocity matches at the tick's end but the position lags by U_d' T^3 / (12 J)
     * per tick, which the feedback (slowest pole 2 1/s) holds at ~1e-7 rad: computed, not the
     * digest's number */
    if (!(run.err_max < 2e-7)) fail_msg("1 kHz tracking error %.3g rad", run.err_max);
    assert_true(run.err_max > 1e-9);
    /* without the mid-tick evaluation the half-tick lag of U_d shows: ~1e-5 rad */
    pc_run_t lag = penducobot_run("poles", 0, 0, false, ZOH);
    print_message("nominal without mid-tick feed-forward: max |theta~| %.3g rad\n", lag.err_max);
    assert_true(lag.err_max > 20 * run.err_max && lag.err_max < 1e-4);
    assert_near(lag.theta_final / DEG, expected, 1e-3, "same end point");

    /* CVODE (lib/sim/sim.h) as the plant instead of RK4: the same run */
    pc_run_t cv = penducobot_run("poles", 0, 0, true, CVODE);
    assert_near(cv.theta_final, run.theta_final, 1e-9, "CVODE = RK4");
    assert_near(cv.err_max, run.err_max, 0.01 * run.err_max, "");
}

static void penducobot_perturbed_run(void **unused)
{
    /* theta(0), alpha(0) + 0.05 rad: |theta~| 2.865 -> 0.864 (1 s) -> 0.138 (2 s) -> 0.017 (3 s)
     * -> 5e-4 deg (5 s), rate ~ 2 1/s; tolerance 10 % */
    pc_run_t run = penducobot_run("poles", 0.05, 0.05, true, ZOH);
    double want[6] = { 2.865, 0.864, 0.138, 0.017, -1, 5e-4 };
    print_message("perturbed: |theta~| = %.4f, %.4f, %.4f, %.5f, %.3g, %.3g deg at 0..5 s; max |U| %.1f N m\n",
                  run.err_at[0] / DEG, run.err_at[1] / DEG, run.err_at[2] / DEG, run.err_at[3] / DEG,
                  run.err_at[4] / DEG, run.err_at[5] / DEG, run.umax);
    for (int i = 0; i < 6; i++) {
        if (want[i] < 0) continue;
        double got = run.err_at[i] / DEG;
        if (!(fabs(got - want[i]) <= 0.1 * want[i]))
            fail_msg("|theta~|(%d s) = %.4g deg, digest %.4g deg", i, got, want[i]);
    }
    assert_near(run.theta_final / DEG, 10.577, 1e-3, "same end point");
    assert_int_equal(run.saturated, 0);

    /* LQ (Q2, R2) stabilises the same perturbation; its theta gain is 230x larger, so a 0.05 rad
     * error asks ~1.6e5 N m: the 2000 N m limit clamps the first samples */
    pc_run_t lq = penducobot_run("lqr", 0.05, 0.05, true, ZOH);
    print_message("perturbed, LQ: |theta~| = %.4f, %.3g, %.3g deg at 0, 1, 2 s; max |U| %.1f N m\n", lq.err_at[0] / DEG,
                  lq.err_at[1] / DEG, lq.err_at[2] / DEG, lq.umax);
    assert_near(lq.theta_final / DEG, 10.577, 1e-3, "LQ end point");
    assert_true(lq.err_at[1] < run.err_at[1]);
    assert_true(lq.saturated > 0);
}

static void penducobot_torque_threshold(void **unused)
{
    /* target 6 through the law: the normal force at P against f_th = 4.475 N, i.e. the torque
     * L <F, v_theta> against 22.375 N m; a force along the arm does not count */
    penducobot_params_t m = penducobot();
    comanip_penducobot_params_t p = penducobot_law_defaults();
    p.rttg = rttg_test_params(4.475, 4.475, 0.25, 0.6, 0.3, 0);
    struct {
        double normal, along;
        int sense;
    } cases[] = { { 4.4, 0, 0 }, { 4.5, 0, 1 }, { -4.5, 0, -1 }, { -4.4, 0, 0 }, { 4.4, 30, 0 }, { 0, -50, 0 } };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        comanip_penducobot_t c;
        char err[ERR_LEN];
        if (comanip_penducobot_init(&c, &p, &m, err)) fail_msg("%s", err);
        double x[4] = { -M_PI / 4, 1.5 * M_PI, 0, 0 }, u;
        double th = x[0];
        double f[2] = { cases[i].normal * -sin(th) + cases[i].along * cos(th),
                        cases[i].normal * cos(th) + cases[i].along * sin(th) };
        for (int k = 0; k < 1000; k++) assert_int_equal(comanip_penducobot_step(&c, T_US, x, x + 2, f, &u), 0);
        assert_near(c.c_h, 5 * cases[i].normal, 1e-12, "C_h = L <F, v_theta>");
        if (cases[i].sense == 0) {
            assert_int_equal(c.rttg.rises, 0);
            /* at rest: U = U_0 - C_h, the human torque compensated */
            assert_near(u, penducobot_holding_torque(&m, th) - c.c_h, 1e-9, "holding");
        } else {
            assert_int_equal(c.rttg.rises, 1);
            assert_near(c.qd_d[0], cases[i].sense * 0.05, 1e-15, "omega0~");
        }
    }
    /* non-finite measurement: -1, the feed-forward alone (finite) */
    comanip_penducobot_t c;
    char err[ERR_LEN];
    if (comanip_penducobot_init(&c, &p, &m, err)) fail_msg("%s", err);
    double q[2] = { NAN, 1.5 * M_PI }, qd[2] = { 0, 0 }, f[2] = { 0, 0 }, u;
    assert_int_equal(comanip_penducobot_step(&c, T_US, q, qd, f, &u), -1);
    assert_near(u, penducobot_holding_torque(&m, -M_PI / 4), 1e-9, "feed-forward at rest");
    double q2[2] = { -M_PI / 4, 1.5 * M_PI }, fbad[2] = { INFINITY, 0 };
    assert_int_equal(comanip_penducobot_step(&c, T_US, q2, qd, fbad, &u), -1);
    assert_true(isfinite(u));
    assert_int_equal(c.bad_inputs, 2);
    /* saturation */
    p.torque_limit = 100;
    if (comanip_penducobot_init(&c, &p, &m, err)) fail_msg("%s", err);
    assert_int_equal(comanip_penducobot_step(&c, T_US, q2, qd, f, &u), 0);
    assert_near(u, 100, 0, "clamped");
    assert_int_equal(c.saturated, 1);
}

/* ---- the designs' linear solves (linalg_solve since the private Gaussian elimination went) ---- */

/* det(sI - ACL) = s^4 + c1 s^3 + ... + c4 by Faddeev-LeVerrier, in long double. */
static void charpoly_ld(const long double acl[4][4], long double c[5])
{
    long double mk[4][4];
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) mk[i][j] = i == j;
    c[0] = 1;
    for (int n = 1; n <= 4; n++) {
        long double am[4][4], tr = 0;
        for (int i = 0; i < 4; i++)
            for (int j = 0; j < 4; j++) {
                long double s = 0;
                for (int l = 0; l < 4; l++) s += acl[i][l] * mk[l][j];
                am[i][j] = s;
            }
        for (int i = 0; i < 4; i++) tr += am[i][i];
        c[n] = -tr / n;
        for (int i = 0; i < 4; i++)
            for (int j = 0; j < 4; j++) mk[i][j] = am[i][j] + (i == j ? c[n] : 0);
    }
}

/* Largest relative error of the coefficients of det(sI - A - B K) against prod (s - p_i). */
static double placement_error(const double a[4][4], const double b[4], const double k[4], const double poles[4])
{
    long double acl[4][4], c[5], want[5] = { 1, 0, 0, 0, 0 };
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) acl[i][j] = (long double)a[i][j] + (long double)b[i] * k[j];
    charpoly_ld(acl, c);
    for (int p = 0; p < 4; p++) /* multiply by (s - p) */
        for (int n = p + 1; n >= 1; n--) want[n] -= poles[p] * want[n - 1];
    double worst = 0;
    for (int n = 1; n <= 4; n++) worst = fmax(worst, (double)fabsl((c[n] - want[n]) / want[n]));
    return worst;
}

/* Newton-Kleinman's fixed point in long double: G = -K, P from the Lyapunov equation of A - B G
 * (Gaussian elimination with partial pivoting, 64-bit mantissa), then |R^-1 B^T P - G| / |G|. */
static double lqr_residual(const double a[4][4], const double b[4], const double q[4][4], double r, const double k[4])
{
    long double lhs[16][17], g[4], acl[4][4], p[16];
    for (int i = 0; i < 4; i++) g[i] = -(long double)k[i];
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) acl[i][j] = a[i][j] - b[i] * g[j];
    memset(lhs, 0, sizeof lhs);
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) {
            int row = i * 4 + j;
            for (int kk = 0; kk < 4; kk++) lhs[row][kk * 4 + j] += acl[kk][i];
            for (int l = 0; l < 4; l++) lhs[row][i * 4 + l] += acl[l][j];
            lhs[row][16] = -(q[i][j] + r * g[i] * g[j]);
        }
    for (int col = 0; col < 16; col++) {
        int piv = col;
        for (int rr = col + 1; rr < 16; rr++)
            if (fabsl(lhs[rr][col]) > fabsl(lhs[piv][col])) piv = rr;
        for (int cc = 0; cc < 17; cc++) {
            long double t = lhs[col][cc];
            lhs[col][cc] = lhs[piv][cc];
            lhs[piv][cc] = t;
        }
        for (int rr = col + 1; rr < 16; rr++) {
            long double f = lhs[rr][col] / lhs[col][col];
            for (int cc = col; cc < 17; cc++) lhs[rr][cc] -= f * lhs[col][cc];
        }
    }
    for (int rr = 15; rr >= 0; rr--) {
        long double s = lhs[rr][16];
        for (int cc = rr + 1; cc < 16; cc++) s -= lhs[rr][cc] * p[cc];
        p[rr] = s / lhs[rr][rr];
    }
    long double worst = 0, size = 0;
    for (int j = 0; j < 4; j++) {
        long double s = 0;
        for (int i = 0; i < 4; i++) s += b[i] * 0.5L * (p[i * 4 + j] + p[j * 4 + i]);
        worst = fmaxl(worst, fabsl(s / r - g[j]));
        size = fmaxl(size, fabsl(g[j]));
    }
    return (double)(worst / size);
}

/* The designs solve with linalg_solve (Eigen's pivoted QR) where a private Gaussian elimination
 * did: the gains differ in their last bits (the digests do not see it: at rest on its reference
 * the penducobot's state error is zero). The gains the elimination gave (recorded below, from the
 * model of config/penducobot.yaml) against the new ones, each measured in long double: pole
 * placement 2.3e-16 (was 4.3e-16), the LQ fixed point 3.5e-16 (was 3.1e-16): both within the
 * rounding of a double. */
static void designs_no_less_accurate(void **unused)
{
    penducobot_params_t m = penducobot();
    double a[4][4], b[4], poles[4] = { -2, -8, -8.5, -20 }, k[4], klq[4];
    comanip_penducobot_linearise(&m, m.initial_theta, a, b);
    assert_int_equal(comanip_place_poles(a, b, poles, k), 0);
    double q[4][4] = { { 1e4 }, { 0, 1 }, { 0, 0, 1e4 }, { 0, 0, 0, 1 } }, r = 1e-3;
    assert_int_equal(comanip_lqr(a, b, q, r, k, klq), 0);
    static const double k_gauss[4] = { -0x1.a7309000349bbp+13, 0x1.1f0ac00736b54p+11, -0x1.37d16b5b55b37p+13,
                                       -0x1.18970e71c4166p+10 },
                        klq_gauss[4] = { -0x1.6fb47e4114436p+11, -0x1.45d48cde85252p+5, -0x1.96742f069ff26p+11,
                                         -0x1.85bb002a48185p+2 };
    double e_new = placement_error(a, b, k, poles), e_old = placement_error(a, b, k_gauss, poles);
    double l_new = lqr_residual(a, b, q, r, klq), l_old = lqr_residual(a, b, q, r, klq_gauss);
    print_message("pole placement: coefficient error %.3g (Gaussian %.3g); LQ fixed-point residual %.3g "
                  "(Gaussian %.3g)\n",
                  e_new, e_old, l_new, l_old);
    /* no worse, or both within two units in the last place (the rounding of the gains themselves) */
    assert_true(e_new <= fmax(e_old, 2 * DBL_EPSILON));
    assert_true(l_new <= fmax(l_old, 2 * DBL_EPSILON));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(config_tables),
        cmocka_unit_test(refused_parameters),
        cmocka_unit_test(twolink_inverse_kinematics),
        cmocka_unit_test(twolink_computed_torque),
        cmocka_unit_test(twolink_run_r2),
        cmocka_unit_test(twolink_workspace_limit),
        cmocka_unit_test(penducobot_pole_placement),
        cmocka_unit_test(penducobot_lq),
        cmocka_unit_test(penducobot_nominal_run),
        cmocka_unit_test(penducobot_perturbed_run),
        cmocka_unit_test(penducobot_torque_threshold),
        cmocka_unit_test(designs_no_less_accurate),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
