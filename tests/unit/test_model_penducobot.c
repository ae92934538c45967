/* lib/sim/models/penducobot against Jlassi (2013) (seed 001, docs/sources.md, comanipulation
 * §3.1 and §9 targets 7 and 8): the thesis' Part II equations of motion (II.3.1.98-99) written
 * out literally below, its linearisation entries and controllability determinant (III.3.2.9),
 * first-principles energy, and CVODE. Eigenvalues come from the model's own Jacobian.
 * Run from the repository root (it loads config/penducobot.yaml). */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#define TESTING_SEED 0x10b6944f7f752888ull
#include "testing.h"
#include <complex.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "sim/models/penducobot.h"
#include "sim/sim.h"
#include "config_testing.h"
#include "model_testing.h"

#define CONFIG "config/penducobot.yaml"
#define NRANDOM 500
#define DEG (M_PI / 180)

/* ---- helpers ------------------------------------------------------------------------------- */

static penducobot_params_t load(void)
{
    penducobot_params_t p;
    size_t n;
    const config_field_t *fields = penducobot_config_fields(&n);
    char err[ERR_LEN] = "";
    memset(&p, 0, sizeof p);
    if (test_config_load_section(&p, fields, n, CONFIG, "model", NULL, 0, err)) fail_msg("%s", err);
    return p;
}


static void random_state(double q[2], double qd[2])
{
    for (int i = 0; i < 2; i++) {
        q[i] = uniform(-M_PI, 2 * M_PI);
        qd[i] = uniform(-3, 3);
    }
}

/* A = d(dx)/dx of the model at the equilibrium (theta0, alpha0) with U = U_0 */
static model_t model_of(penducobot_params_t *p)
{
    model_t m;
    char err[ERR_LEN] = "";
    if (penducobot_init(&m, p, err)) fail_msg("%s", err);
    return m;
}

static void linearise(model_t *m, double theta0, double alpha0, double a[4][4], double b[4])
{
    const penducobot_params_t *p = m->params;
    double x[4] = { theta0, alpha0, 0, 0 }, u = penducobot_holding_torque(p, theta0), f[2] = { 0, 0 };
    double flat[16], d1[4], d0[4], u1 = u + 1;
    m->jacobian(m, x, &u, f, flat);
    for (int r = 0; r < 4; r++)
        for (int c = 0; c < 4; c++) a[r][c] = flat[r * 4 + c];
    /* the dynamics are affine in U: B = f(x, U0 + 1) - f(x, U0) exactly */
    m->derivative(m, x, &u1, f, d1);
    m->derivative(m, x, &u, f, d0);
    for (int r = 0; r < 4; r++) b[r] = d1[r] - d0[r];
}

/* Eigenvalues of a 4 x 4: characteristic polynomial (Faddeev-LeVerrier), then its roots
 * (Durand-Kerner, then Newton polish). Sorted by imaginary part, then real part. */
static void eigenvalues(const double a[4][4], double complex ev[4])
{
    double mk[4][4] = { { 0 } }, coef[5]; /* p(s) = s^4 + coef[3] s^3 + ... + coef[0] */
    coef[4] = 1;
    for (int k = 1; k <= 4; k++) {
        double next[4][4];
        for (int r = 0; r < 4; r++)
            for (int c = 0; c < 4; c++) {
                next[r][c] = (r == c) * coef[4 - k + 1];
                for (int j = 0; j < 4; j++) next[r][c] += a[r][j] * mk[j][c];
            }
        memcpy(mk, next, sizeof mk);
        double tr = 0;
        for (int r = 0; r < 4; r++)
            for (int j = 0; j < 4; j++) tr += a[r][j] * mk[j][r];
        coef[4 - k] = -tr / k;
    }
    double complex z[4];
    for (int i = 0; i < 4; i++) z[i] = cpow(0.4 + 0.9 * I, i) * 3;
    for (int it = 0; it < 2000; it++)
        for (int i = 0; i < 4; i++) {
            double complex pz = 1, den = 1;
            pz = (((z[i] + coef[3]) * z[i] + coef[2]) * z[i] + coef[1]) * z[i] + coef[0];
            for (int j = 0; j < 4; j++)
                if (j != i) den *= z[i] - z[j];
            z[i] -= pz / den;
        }
    for (int i = 0; i < 4; i++)
        for (int it = 0; it < 5; it++) {
            double complex pz = (((z[i] + coef[3]) * z[i] + coef[2]) * z[i] + coef[1]) * z[i] + coef[0];
            double complex dp = ((4 * z[i] + 3 * coef[3]) * z[i] + 2 * coef[2]) * z[i] + coef[1];
            if (cabs(dp) > 0) z[i] -= pz / dp;
        }
    for (int i = 0; i < 4; i++)
        for (int j = i + 1; j < 4; j++)
            if (cimag(z[j]) < cimag(z[i]) || (cimag(z[j]) == cimag(z[i]) && creal(z[j]) < creal(z[i]))) {
                double complex t = z[i];
                z[i] = z[j];
                z[j] = t;
            }
    memcpy(ev, z, sizeof z);
}

static double det4(double m[4][4])
{
    double a[4][4], det = 1;
    memcpy(a, m, sizeof a);
    for (int piv = 0; piv < 4; piv++) {
        int best = piv;
        for (int r = piv + 1; r < 4; r++)
            if (fabs(a[r][piv]) > fabs(a[best][piv])) best = r;
        if (best != piv) {
            for (int j = 0; j < 4; j++) {
                double t = a[piv][j];
                a[piv][j] = a[best][j];
                a[best][j] = t;
            }
            det = -det;
        }
        if (a[piv][piv] == 0) return 0;
        det *= a[piv][piv];
        for (int r = piv + 1; r < 4; r++) {
            double f = a[r][piv] / a[piv][piv];
            for (int j = piv; j < 4; j++) a[r][j] -= f * a[piv][j];
        }
    }
    return det;
}

/* det [B AB A^2B A^3B] */
static double controllability_det(double a[4][4], const double b[4])
{
    double cm[4][4], col[4];
    memcpy(col, b, sizeof col);
    for (int k = 0; k < 4; k++) {
        double next[4];
        for (int r = 0; r < 4; r++) cm[r][k] = col[r];
        for (int r = 0; r < 4; r++) {
            next[r] = 0;
            for (int j = 0; j < 4; j++) next[r] += a[r][j] * col[j];
        }
        memcpy(col, next, sizeof col);
    }
    return det4(cm);
}

/* ---- the shipped config and the model_t ---------------------------------------------------- */

static void shipped_config_loads(void **unused)
{
    penducobot_params_t p = load();
    /* the thesis' values, III.3.3 */
    assert_float_equal(p.arm_mass, 10, 0);
    assert_float_equal(p.pendulum_mass, 2, 0);
    assert_float_equal(p.pivot_distance, 4, 0);
    assert_float_equal(p.arm_length, 5, 0);
    assert_float_equal(p.pendulum_length, 0.5, 0);
    assert_float_equal(p.arm_friction, 0.8, 0);
    assert_float_equal(p.pendulum_friction, 0.8, 0);
    assert_float_equal(p.gravity, 9.81, 0); /* [assumption] in the file */
    assert_float_equal(p.initial_theta, -45 * DEG, 1e-15);
    assert_float_equal(p.initial_alpha, 1.5 * M_PI, 1e-14);
    double q0[2] = { p.initial_theta, p.initial_alpha };
    assert_float_equal(penducobot_phi(q0), 45 * DEG, 1e-14); /* phi(0) = 45 deg */

    model_t m = model_of(&p);
    check_arm2_model(&m, &p, "penducobot", 1, "theta", "alpha"); /* nu 1: the pendulum is passive */
    for (int i = 0; i < 4; i++) assert_float_equal(m.x0[i], i == 0 ? q0[0] : i == 1 ? q0[1] : 0, 0);
}

/* ---- target 7: constants and equilibrium --------------------------------------------------- */

static void target7_constants(void **unused)
{
    penducobot_params_t p = load();
    penducobot_constants_t c;
    penducobot_constants(&p, &c);
    assert_float_equal(c.j_theta, 115.333, 1e-3);
    assert_float_equal(c.j_alpha, 0.5, 1e-12);
    assert_float_equal(c.j_alpha_theta, 4, 1e-12);
    assert_float_equal(c.gamma_theta, 33, 1e-12);
    assert_float_equal(c.gamma_alpha, 1, 1e-12);
    /* Part II's J_O = 4/3 m r_G^2 with r_G = L/2 is the bar's m L^2/3 */
    double rg = p.arm_length / 2;
    assert_close(c.j_theta, 4.0 / 3 * p.arm_mass * rg * rg + p.pendulum_mass * pow(p.pivot_distance, 2), 1e-15, 0,
                 "J_theta");
    /* the torque threshold L f_th = 22.375 N m (target 6): a 4.475 N normal force at P */
    double q[2] = { -45 * DEG, 1.5 * M_PI }, f[2], tau[2], h[2] = { 0, 4.475 };
    penducobot_force_from_sensor(q, h, f);
    penducobot_human_torque(&p, q, f, tau);
    assert_float_equal(tau[0], 22.375, 1e-12);
    assert_float_equal(tau[1], 0, 0);
}

static void target7_equilibrium_holds(void **unused)
{
    penducobot_params_t p = load();
    model_t m = model_of(&p);
    double u0 = penducobot_holding_torque(&p, -45 * DEG);
    print_message("U_0(-45 deg) = %.4f N m\n", u0);
    assert_float_equal(u0, 228.912, 1e-3);
    double x[4] = { -45 * DEG, 1.5 * M_PI, 0, 0 }, f[2] = { 0, 0 }, dx[4];
    m.derivative(&m, x, &u0, f, dx);
    assert_true(hypot(dx[2], dx[3]) < 1e-9);
    assert_true(hypot(dx[0], dx[1]) == 0);
    /* the thesis' equilibria: any theta, alpha = pi/2 + k pi, U_0 = gamma_t g cos theta */
    for (int k = -2; k <= 2; k++)
        for (double th = -3; th <= 3; th += 0.5) {
            double xe[4] = { th, M_PI / 2 + k * M_PI, 0, 0 }, ue = penducobot_holding_torque(&p, th);
            m.derivative(&m, xe, &ue, f, dx);
            assert_true(hypot(dx[2], dx[3]) < 1e-9);
        }
    /* and CVODE, the plant's integrator, keeps the state there for 10 s */
    char err[ERR_LEN];
    sim_t *sim = sim_create(&m, m.x0, 1e-10, 1e-12, err);
    assert_non_null(sim);
    for (int k = 1; k <= 100; k++) assert_int_equal(sim_advance(sim, k * 0.1, &u0, f, err), 0);
    const double *xs = sim_state(sim);
    double drift = 0;
    for (int i = 0; i < 4; i++) drift = fmax(drift, fabs(xs[i] - m.x0[i]));
    print_message("CVODE 10 s at the equilibrium: max drift %.2e\n", drift);
    assert_true(drift < 1e-9);
    sim_destroy(sim);
}

/* Only the hanging pendulum is stable (III.3.2.8): at alpha = pi/2 the linearisation has a
 * right-half-plane pole and the potential's Hessian (arm held by U_0) is indefinite. */
static void target7_upright_pendulum_unstable(void **unused)
{
    penducobot_params_t p = load();
    model_t m = model_of(&p);
    double a[4][4], b[4];
    double complex ev[4];
    linearise(&m, -45 * DEG, M_PI / 2, a, b);
    eigenvalues(a, ev);
    double most = -INFINITY;
    for (int i = 0; i < 4; i++) most = fmax(most, creal(ev[i]));
    print_message("alpha = pi/2: max Re(eig) = %+.4f\n", most);
    assert_true(most > 0.1);
    linearise(&m, -45 * DEG, 1.5 * M_PI, a, b);
    eigenvalues(a, ev);
    for (int i = 0; i < 4; i++) assert_true(creal(ev[i]) < 0);
    /* Hessian of V - U_0 theta, V = g (gamma_t sin theta + gamma_a sin alpha): diagonal */
    penducobot_constants_t c;
    penducobot_constants(&p, &c);
    double th = -45 * DEG;
    assert_true(-c.gamma_theta * p.gravity * sin(th) > 0);
    assert_true(-c.gamma_alpha * p.gravity * sin(1.5 * M_PI) > 0); /* hanging: minimum */
    assert_true(-c.gamma_alpha * p.gravity * sin(M_PI / 2) < 0);   /* upright: saddle */
    /* digest: open-loop stable only with the arm below the horizontal; at +45 deg a real pole +1.41 */
    linearise(&m, 45 * DEG, 1.5 * M_PI, a, b);
    eigenvalues(a, ev);
    most = -INFINITY;
    for (int i = 0; i < 4; i++) most = fmax(most, creal(ev[i]));
    print_message("theta = +45 deg: max Re(eig) = %+.4f\n", most);
    assert_float_equal(most, 1.41, 0.005);
}

/* ---- target 8: linearisation at theta0 = -45 deg ------------------------------------------- */

static void target8_linearisation(void **unused)
{
    penducobot_params_t p = load();
    model_t m = model_of(&p);
    penducobot_constants_t c;
    penducobot_constants(&p, &c);
    double a[4][4], b[4], x0 = -45 * DEG, s = sin(x0), g = p.gravity;
    linearise(&m, x0, 1.5 * M_PI, a, b);

    /* the thesis' entries (III.3.2.9): friction entries as printed, gravity entries in the
     * clean derivation (the printed ones carry garbled cos^2 terms and make the open loop
     * unstable, contradicting the text: digest §3.1, §8.2) */
    double ja = c.j_alpha, jt = c.j_theta, jat = c.j_alpha_theta, fa = p.pendulum_friction, fo = p.arm_friction;
    double d = 1 / (ja * jt - jat * jat * s * s);
    double ref[4][4] = {
        { 0, 0, 1, 0 },
        { 0, 0, 0, 1 },
        { d * ja * c.gamma_theta * g * s, -d * jat * c.gamma_alpha * g * s, d * (-(fa + fo) * ja + fa * jat * s),
          d * (fa * ja - fa * jat * s) },
        { d * jat * c.gamma_theta * g * s * s, -d * jt * c.gamma_alpha * g, d * (fa * jt - jat * s * (fa + fo)),
          d * (-fa * jt + fa * jat * s) },
    };
    double bref[4] = { 0, 0, d * ja, d * jat * s };
    for (int r = 0; r < 4; r++) {
        for (int k = 0; k < 4; k++) assert_close(a[r][k], ref[r][k], 1e-12, 1, "A vs (III.3.2.9)");
        assert_close(b[r], bref[r], 1e-12, 1e-3, "B vs (III.3.2.9)");
    }

    /* open-loop modes: digest -0.0038 +- 1.3982j and -0.9787 +- 4.7085j, tolerance 0.5 % */
    double complex ev[4],
        want[4] = { -0.9787 - 4.7085 * I, -0.0038 - 1.3982 * I, -0.0038 + 1.3982 * I, -0.9787 + 4.7085 * I };
    eigenvalues(a, ev);
    for (int i = 0; i < 4; i++) {
        print_message("eig %d: %+.5f %+.5fj  (|s| %.4f rad/s, zeta %.5f)\n", i, creal(ev[i]), cimag(ev[i]), cabs(ev[i]),
                      -creal(ev[i]) / cabs(ev[i]));
        if (!(cabs(ev[i] - want[i]) <= 0.005 * cabs(want[i])))
            fail_msg("eigenvalue %d: %g%+gj, want %g%+gj", i, creal(ev[i]), cimag(ev[i]), creal(want[i]),
                     cimag(want[i]));
    }
    double rho1 = cabs(ev[2]), zeta1 = -creal(ev[2]) / rho1, rho2 = cabs(ev[3]), zeta2 = -creal(ev[3]) / rho2;
    assert_close(rho1, 1.398, 0.005, 0, "rho1");
    assert_close(rho2, 4.809, 0.005, 0, "rho2");
    assert_close(zeta1, 0.0027, 0.02, 0, "zeta1"); /* 0.0027 printed to two digits */
    assert_close(zeta2, 0.2035, 0.005, 0, "zeta2");
    /* The thesis reports rho1 ~ 1.4, xi1 ~ 0.027, rho2 ~ 4.8, xi2 ~ 0.2. The frequencies and
     * xi2 agree at its precision, but xi1 from its own model and parameters is ten times smaller
     * (0.0027): a typo in the thesis (digest §8.3). We trust the computation. */
    assert_close(rho1, 1.4, 0.05, 0, "thesis rho1");
    assert_close(rho2, 4.8, 0.05, 0, "thesis rho2");
    assert_close(zeta2, 0.2, 0.05, 0, "thesis xi2");
    assert_true(zeta1 < 0.027 / 5);
}

static void target8_controllability(void **unused)
{
    penducobot_params_t p = load();
    model_t m = model_of(&p);
    penducobot_constants_t c;
    penducobot_constants(&p, &c);
    double a[4][4], b[4];
    double ja = c.j_alpha, jt = c.j_theta, jat = c.j_alpha_theta, ga = c.gamma_alpha, g = p.gravity;

    /* at -45 deg: the digest's -1.2996e-4 and the thesis' printed closed form (III.3.2.9) */
    for (double x0 = -170 * DEG; x0 <= 170 * DEG; x0 += 5 * DEG) {
        double fa = p.pendulum_friction, s = sin(x0), d = 1 / (ja * jt - jat * jat * s * s);
        linearise(&m, x0, 1.5 * M_PI, a, b);
        double det = controllability_det(a, b);
        double printed = pow(d, 4) * ga * g * (fa * fa * jat * s - ga * g * jat * jat * s * s - fa * fa * ja);
        assert_close(det, printed, 1e-9, 0, "det C vs printed");
        if (fabs(x0 + 45 * DEG) < 1e-9) {
            print_message("det C(-45 deg) = %.5e\n", det);
            assert_close(det, -1.2996e-4, 5e-5, 0, "det C(-45 deg)");
        }
    }

    /* no friction, arm horizontal: not controllable (Remark 8); the size to compare with is
     * det C of the same robot at -45 deg */
    penducobot_params_t nf = p;
    nf.arm_friction = nf.pendulum_friction = 0;
    model_t mn = model_of(&nf);
    linearise(&mn, -45 * DEG, 1.5 * M_PI, a, b);
    double det45 = controllability_det(a, b);
    linearise(&mn, 0, 1.5 * M_PI, a, b);
    double det0 = controllability_det(a, b);
    print_message("frictionless: det C = %.3e at theta0 = 0, %.3e at -45 deg\n", det0, det45);
    assert_true(fabs(det0) <= 1e-12 * fabs(det45));

    /* the bound f_A < 2 mu h sqrt(h g) = 4.429: below it det C never vanishes; at it, det C
     * vanishes at sin(theta0) = 2 h / l (where f_A^2 = gamma_a g J_at^2 s^2 / (J_at s - J_a) is
     * least) */
    double bound = 2 * p.pendulum_mass * p.pendulum_length * sqrt(p.pendulum_length * g);
    print_message("controllability bound 2 mu h sqrt(h g) = %.4f N m s/rad\n", bound);
    assert_float_equal(bound, 4.429, 5e-4);
    assert_true(p.pendulum_friction < bound);
    penducobot_params_t at = p;
    at.pendulum_friction = 0.999 * bound;
    model_t ma = model_of(&at);
    linearise(&ma, -45 * DEG, 1.5 * M_PI, a, b);
    double ref = fabs(controllability_det(a, b)), closest = INFINITY;
    for (double x0 = -179 * DEG; x0 <= 179 * DEG; x0 += 0.25 * DEG) {
        linearise(&ma, x0, 1.5 * M_PI, a, b);
        double det = controllability_det(a, b);
        assert_true(det < 0);
        closest = fmin(closest, fabs(det) / ref);
    }
    print_message("f_A = 0.999 bound: min |det C| = %.2e of |det C(-45 deg)|\n", closest);
    assert_true(closest > 1e-6);
    at.pendulum_friction = bound;
    linearise(&ma, -45 * DEG, 1.5 * M_PI, a, b);
    ref = fabs(controllability_det(a, b));
    double worst = asin(2 * p.pendulum_length / p.pivot_distance);
    linearise(&ma, worst, 1.5 * M_PI, a, b);
    double det = controllability_det(a, b);
    print_message("f_A = bound, sin theta0 = 2h/l: det C = %.2e of |det C(-45 deg)|\n", fabs(det) / ref);
    assert_true(fabs(det) < 1e-9 * ref);
}

/* ---- the equations of motion ------------------------------------------------------------- */

/* (II.3.1.98) and (II.3.1.99) as printed, in theta and phi (M = mu there), with r_G = L/2,
 * C_h = L <F, v_theta> (digest §8.9), C_fO = -f_O thetadot, C_fA = +f_A phidot. Returns C_m
 * from (99) and the residual of (98), the torque the passive joint would need. */
static void printed_equations(const penducobot_params_t *p, const double q[2], const double qd[2], const double qdd[2],
                              const double f[2], double *cm, double *residual)
{
    double m = p->arm_mass, M = p->pendulum_mass, L = p->arm_length, l = p->pivot_distance;
    double h = p->pendulum_length, g = p->gravity, rG = L / 2;
    double th = q[0], phi = q[1] - q[0] - 1.5 * M_PI;
    double thd = qd[0], phid = qd[1] - qd[0], thdd = qdd[0], phidd = qdd[1] - qdd[0];
    double Ch = L * (-sin(th) * f[0] + cos(th) * f[1]);
    double CfO = -p->arm_friction * thd, CfA = p->pendulum_friction * phid;

    *residual = M * h * l * sin(phi) * thdd + M * h * h * (thdd + phidd) - M * h * l * cos(phi) * thd * thd +
                M * h * g * sin(th + phi) + CfA;
    *cm = (4.0 / 3 * m * rG * rG + M * l * l) * thdd + M * h * l * sin(phi) * (thdd + phidd) +
          M * h * l * cos(phi) * (thd + phid) * (thd + phid) + (m * rG + M * l) * g * cos(th) - CfA - CfO - Ch;
}

static void inverse_dynamics_matches_printed_equations(void **unused)
{
    penducobot_params_t p = load();
    double worst = 0;
    for (int n = 0; n < NRANDOM; n++) {
        double q[2], qd[2], qdd[2] = { uniform(-5, 5), uniform(-20, 20) };
        double f[2] = { uniform(-50, 50), uniform(-50, 50) }, tau[2], cm, res;
        random_state(q, qd);
        penducobot_inverse_dynamics(&p, q, qd, qdd, f, tau);
        printed_equations(&p, q, qd, qdd, f, &cm, &res);
        worst = fmax(worst, fabs(tau[0] - cm) / 1000);
        assert_close(tau[0], cm, 1e-12, 1000, "C_m vs (II.3.1.99)");
        assert_close(tau[1], res, 1e-12, 100, "passive torque vs (II.3.1.98)");
    }
    print_message("inverse dynamics vs printed equations: worst %.2e of 1000 N m\n", worst);
}

static void forward_inverse_round_trip(void **unused)
{
    penducobot_params_t p = load();
    for (int n = 0; n < NRANDOM; n++) {
        double q[2], qd[2], u = uniform(-800, 800), f[2] = { uniform(-50, 50), uniform(-50, 50) };
        double qdd[2], tau[2];
        random_state(q, qd);
        penducobot_forward_dynamics(&p, q, qd, u, f, qdd);
        penducobot_inverse_dynamics(&p, q, qd, qdd, f, tau);
        assert_close(tau[0], u, 1e-12, 1000, "inverse(forward(U))");
        assert_close(tau[1], 0, 1e-12, 100, "passive joint needs no torque");
        /* the inversion module: the arm's acceleration chosen, the pendulum's follows */
        double want = uniform(-5, 5), again[2];
        double want2[2] = { want, penducobot_passive_acceleration(&p, q, qd, want) };
        penducobot_inverse_dynamics(&p, q, qd, want2, NULL, tau);
        assert_close(tau[1], 0, 1e-12, 100, "passive row solved");
        penducobot_forward_dynamics(&p, q, qd, tau[0], NULL, again);
        assert_close(again[0], want2[0], 1e-12, 1, "forward(inverse(thetadd))");
        assert_close(again[1], want2[1], 1e-12, 10, "forward(inverse(alphadd))");
    }
}

static void mass_matrix_symmetric_positive_definite(void **unused)
{
    for (int n = 0; n < NRANDOM; n++) {
        penducobot_params_t p = load();
        p.arm_mass = uniform(0.01, 50);
        p.arm_length = uniform(0.05, 5);
        p.pivot_distance = uniform(0.01, 1) * p.arm_length;
        p.pendulum_mass = uniform(0.01, 20);
        p.pendulum_length = uniform(0.01, 2);
        double q[2] = { uniform(-10, 10), uniform(-10, 10) }, mass[2][2];
        penducobot_mass_matrix(&p, q, mass);
        assert_true(mass[0][1] == mass[1][0]);
        double det = mass[0][0] * mass[1][1] - mass[0][1] * mass[1][0];
        double bound = p.pendulum_mass * pow(p.pendulum_length, 2) * p.arm_mass * pow(p.arm_length, 2) / 3;
        assert_true(mass[0][0] > 0);
        assert_true(det >= bound * (1 - 1e-12)); /* the header's lower bound */
        assert_true(det > 1e-9 * mass[0][0] * mass[1][1]);
    }
}

/* Energy and power from first principles: the arm (bar about O) and the point mass at
 * M = l u_theta - h v_(theta+phi), from the geometry in theta and phi; qdd from derivative().
 * Power in = C_m thetadot + F.v_P minus the viscous dissipation f_O thetadot^2 + f_A phidot^2. */
static void geometric_power(const penducobot_params_t *p, const double q[2], const double qd[2], const double qdd[2],
                            double *de_dt, double *scale, double *energy)
{
    double m = p->arm_mass, mu = p->pendulum_mass, L = p->arm_length, l = p->pivot_distance;
    double h = p->pendulum_length, g = p->gravity;
    double th = q[0], psi = q[0] + penducobot_phi(q); /* theta + phi */
    double thd = qd[0], psid = qd[1], thdd = qdd[0], psidd = qdd[1];
    /* M = l (cos th, sin th) + h (sin psi, -cos psi) */
    double vm[2] = { -l * thd * sin(th) + h * psid * cos(psi), l * thd * cos(th) + h * psid * sin(psi) };
    double am[2] = { -l * (thdd * sin(th) + thd * thd * cos(th)) + h * (psidd * cos(psi) - psid * psid * sin(psi)),
                     l * (thdd * cos(th) - thd * thd * sin(th)) + h * (psidd * sin(psi) + psid * psid * cos(psi)) };
    double io = m * L * L / 3;
    double terms[4] = {
        io * thd * thdd,
        mu * (vm[0] * am[0] + vm[1] * am[1]),
        m * g * L / 2 * cos(th) * thd,
        mu * g * vm[1],
    };
    *de_dt = 0;
    *scale = 0;
    for (int i = 0; i < 4; i++) {
        *de_dt += terms[i];
        *scale += fabs(terms[i]);
    }
    double ym = l * sin(th) - h * cos(psi);
    *energy = 0.5 * io * thd * thd + 0.5 * mu * (vm[0] * vm[0] + vm[1] * vm[1]) + g * (m * L / 2 * sin(th) + mu * ym);
}

static void power_balance(void **unused)
{
    /* no friction, no torque, no force: d/dt energy = 0, 1e-9 relative */
    penducobot_params_t p = load();
    p.arm_friction = p.pendulum_friction = 0;
    model_t m = model_of(&p);
    double worst = 0;
    for (int n = 0; n < NRANDOM; n++) {
        double x[4], dx[4], u = 0, f[2] = { 0, 0 }, de, scale, e;
        random_state(&x[0], &x[2]);
        m.derivative(&m, x, &u, f, dx);
        geometric_power(&p, &x[0], &x[2], &dx[2], &de, &scale, &e);
        worst = fmax(worst, fabs(de) / scale);
        assert_true(fabs(de) <= 1e-9 * scale);
        assert_close(penducobot_energy(&p, &x[0], &x[2]), e, 1e-12, 1000, "energy vs geometry");
    }
    print_message("conservative: worst |dE/dt| %.2e of the power terms\n", worst);

    /* the full balance with the shipped friction, a torque and a force */
    penducobot_params_t pf = load();
    model_t mf = model_of(&pf);
    for (int n = 0; n < NRANDOM; n++) {
        double x[4], dx[4], u = uniform(-500, 500), f[2] = { uniform(-50, 50), uniform(-50, 50) };
        double de, scale, e, j[2][2];
        random_state(&x[0], &x[2]);
        mf.derivative(&mf, x, &u, f, dx);
        geometric_power(&pf, &x[0], &x[2], &dx[2], &de, &scale, &e);
        penducobot_tip_jacobian(&pf, &x[0], j);
        double vp[2] = { j[0][0] * x[2], j[1][0] * x[2] }, phid = x[3] - x[2];
        double in = u * x[2] + f[0] * vp[0] + f[1] * vp[1] - pf.arm_friction * x[2] * x[2] -
                    pf.pendulum_friction * phid * phid;
        assert_close(de, in, 1e-9, scale + fabs(in), "dE/dt = power in");
    }
}

/* ---- kinematics, force mapping, Jacobian, output ------------------------------------------- */

static void kinematics_and_force_mapping(void **unused)
{
    penducobot_params_t p = load();
    for (int n = 0; n < NRANDOM; n++) {
        double q[2], qd[2], h = 1e-6, j[2][2], xp[2], xm[2];
        random_state(q, qd);
        penducobot_tip_jacobian(&p, q, j);
        for (int c = 0; c < 2; c++) {
            double qp[2] = { q[0], q[1] }, qm[2] = { q[0], q[1] };
            qp[c] += h;
            qm[c] -= h;
            penducobot_tip(&p, qp, xp);
            penducobot_tip(&p, qm, xm);
            check_jacobian_column(j, c, xp, xm, h);
        }
        double a[2], jp[2][2], jm[2][2];
        double qp[2] = { q[0] + h * qd[0], q[1] + h * qd[1] }, qm[2] = { q[0] - h * qd[0], q[1] - h * qd[1] };
        penducobot_tip_bias_acceleration(&p, q, qd, a);
        penducobot_tip_jacobian(&p, qp, jp);
        penducobot_tip_jacobian(&p, qm, jm);
        check_bias_acceleration(a, jp, jm, qd, h);
        /* tau_h = J^T F = (L H_y, 0): Part II's C_h = L H~_y; Part III's L |F| only for F normal */
        double f[2] = { uniform(-50, 50), uniform(-50, 50) }, hs[2], tau[2], back[2];
        penducobot_force_to_sensor(q, f, hs);
        penducobot_human_torque(&p, q, f, tau);
        assert_close(tau[0], p.arm_length * hs[1], 1e-12, 250, "C_h = L H_y");
        assert_float_equal(tau[1], 0, 0);
        assert_close(tau[0], j[0][0] * f[0] + j[1][0] * f[1], 1e-12, 250, "J^T F");
        penducobot_force_from_sensor(q, hs, back);
        for (int i = 0; i < 2; i++) assert_close(back[i], f[i], 1e-13, 50, "sensor round trip");
    }
}

static void model_output(void **unused)
{
    penducobot_params_t p = load();
    model_t m = model_of(&p);
    double x[4] = { -45 * DEG, 1.5 * M_PI, 0.2, -0.1 }, u = 228.9, f[2] = { 2, 2 };
    model_output_t out;
    memset(&out, 0, sizeof out);
    m.output(&m, x, &u, f, &out);
    for (int i = 0; i < 2; i++) {
        assert_float_equal(out.position[i], x[i], 0);
        assert_float_equal(out.velocity[i], x[2 + i], 0);
        assert_true(isnan(out.current[i]));
    }
    assert_float_equal(out.effort[0], u, 0);
    assert_true(isnan(out.effort[1])); /* passive joint */
    assert_int_equal(out.num_strain, 0);
    assert_int_equal(out.num_aux, 0);
    /* (2, 2) N at -45 deg is normal to the arm: (H_x, H_y) = (0, 2 sqrt 2) */
    assert_int_equal(out.num_force, 2);
    assert_float_equal(out.force[0], 0, 1e-14);
    assert_float_equal(out.force[1], 2 * sqrt(2), 1e-14);
}

static void jacobian_matches_differences(void **unused)
{
    penducobot_params_t p = load();
    model_t m = model_of(&p);
    double worst = 0;
    for (int n = 0; n < NRANDOM; n++) {
        double x[4], u = uniform(-800, 800), f[2] = { uniform(-50, 50), uniform(-50, 50) };
        random_state(&x[0], &x[2]);
        worst = fmax(worst, check_jacobian_by_differences(&m, x, &u, f));
    }
    print_message("jacobian vs differences: worst %.2e\n", worst);
}

/* ---- failure paths ------------------------------------------------------------------------- */

static void init_rejects_bad_parameters(void **unused)
{
    struct {
        size_t offset;
        double value;
        const char *key;
    } bad[] = {
        { offsetof(penducobot_params_t, arm_mass), 0, "model.arm.mass" },
        { offsetof(penducobot_params_t, arm_length), -5, "model.arm.length" },
        { offsetof(penducobot_params_t, arm_friction), -0.8, "model.arm.viscous_friction" },
        { offsetof(penducobot_params_t, pivot_distance), 0, "model.pendulum.pivot_distance" },
        { offsetof(penducobot_params_t, pivot_distance), 5.5, "model.pendulum.pivot_distance" }, /* > L */
        { offsetof(penducobot_params_t, pendulum_mass), 0, "model.pendulum.mass" },
        { offsetof(penducobot_params_t, pendulum_length), NAN, "model.pendulum.length" },
        { offsetof(penducobot_params_t, pendulum_friction), INFINITY, "model.pendulum.viscous_friction" },
        { offsetof(penducobot_params_t, gravity), -1, "model.gravity" },
        { offsetof(penducobot_params_t, initial_theta), NAN, "model.initial.theta" },
        { offsetof(penducobot_params_t, initial_alpha), -1e4, "model.initial.alpha" },
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        penducobot_params_t p = load();
        *(double *)((char *)&p + bad[i].offset) = bad[i].value;
        model_t m;
        char err[ERR_LEN] = "";
        assert_int_equal(penducobot_init(&m, &p, err), -1);
        if (!strstr(err, bad[i].key)) fail_msg("'%s' does not name %s", err, bad[i].key);
    }
}

static void config_rejects_bad_files(void **unused)
{
    size_t n;
    const config_field_t *fields = penducobot_config_fields(&n);
    assert_int_equal(n, 10);
    for (size_t i = 0; i < n; i++) {
        assert_memory_equal(fields[i].key, "model.", 6);
        assert_null(fields[i].fallback);
    }
    penducobot_params_t p;
    char err[ERR_LEN];
    expect_override_refused(&p, fields, n, CONFIG, "model", "model.pendulum.viscous_friction=-1",
                            "model.pendulum.viscous_friction");
    expect_override_refused(&p, fields, n, CONFIG, "model", "model.pendulum.lenght=1", "model.pendulum.lenght");
    expect_missing_key_refused(&p, fields, n, "penducobot", "model", "model:\n  arm:\n    mass: 10\n");
    /* an override that passes the table but not the geometry: init says so */
    const char *far[] = { "model.pendulum.pivot_distance=6" };
    assert_int_equal(test_config_load_section(&p, fields, n, CONFIG, "model", far, 1, err), 0);
    model_t m;
    char why[ERR_LEN];
    assert_int_equal(penducobot_init(&m, &p, why), -1);
    assert_non_null(strstr(why, "model.arm.length"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(shipped_config_loads),
        cmocka_unit_test(target7_constants),
        cmocka_unit_test(target7_equilibrium_holds),
        cmocka_unit_test(target7_upright_pendulum_unstable),
        cmocka_unit_test(target8_linearisation),
        cmocka_unit_test(target8_controllability),
        cmocka_unit_test(inverse_dynamics_matches_printed_equations),
        cmocka_unit_test(forward_inverse_round_trip),
        cmocka_unit_test(mass_matrix_symmetric_positive_definite),
        cmocka_unit_test(power_balance),
        cmocka_unit_test(kinematics_and_force_mapping),
        cmocka_unit_test(model_output),
        cmocka_unit_test(jacobian_matches_differences),
        cmocka_unit_test(init_rejects_bad_parameters),
        cmocka_unit_test(config_rejects_bad_files),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
