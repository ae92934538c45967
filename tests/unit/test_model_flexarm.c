/* lib/sim/models/flexarm against independent references: the pinned-beam characteristic equation
 * (4.13)/(B.47) solved here by root bracketing, the exact static deflection (5.43), the
 * thesis's spline matrices (App. D.3) and tables (TAB 5.2), the digest's re-derived alpha values
 * (docs/sources.md, flexarm §9, targets 1-3, 5-10, 12, 15), energy conservation under an RK4
 * written here, and the skew-symmetry of dM/dt - 2C. Run from the repository root (make test
 * does): the shipped config/flexarm.yaml is read. Lines starting "# target" report the numbers. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "core/config.h"
#include "sim/models/flexarm.h"
#include "config_testing.h"

static model_t model;
static char err[ERR_LEN];

/* TAB 5.4 cases (L = 1.4, rho = 1, EI = 500): I_m, M_c, I_c, r_c */
static const double TAB54[4][4] = {
    { 10, 2, 0.36, 0 },   /* Nominal */
    { 10, 0, 0, 0 },      /* Cas 1 */
    { 10, 5, 1, 0.7 },    /* Cas 2 */
    { 0.01, 2, 0.36, 0 }, /* Cas 3 */
};
static const char *const CASE_NAME[4] = { "Nominal", "Cas 1", "Cas 2", "Cas 3" };

static void tab54(flexarm_params_t *p, int c, const char *shapes, int modes)
{
    flexarm_default_params(p);
    p->hub_inertia = TAB54[c][0];
    p->payload_mass = TAB54[c][1];
    p->payload_inertia = TAB54[c][2];
    p->payload_offset = TAB54[c][3];
    p->beam_length = 1.4;
    p->beam_density = 1;
    p->beam_stiffness = 500;
    p->hub_friction = p->beam_damping = 0;
    snprintf(p->shapes, sizeof p->shapes, "%s", shapes);
    p->modes = modes;
}

/* TAB 7.1 with r_c = 0, frictionless unless FRICTION */
static void tab71(flexarm_params_t *p, const char *shapes, int modes, int friction)
{
    flexarm_default_params(p);
    if (!friction) p->hub_friction = p->beam_damping = 0;
    snprintf(p->shapes, sizeof p->shapes, "%s", shapes);
    p->modes = modes;
}

/* The D.4 variant behind Annex D.4 and §7.3.2 (digest §1.4): L = 1, I_c = 0, I_t = 0.52781. */
static void d4_variant(flexarm_params_t *p, const char *shapes, int modes, int friction)
{
    tab71(p, shapes, modes, friction);
    p->beam_length = 1.0;
    p->payload_inertia = 0;
    p->hub_inertia = 0.52781 - 0.624 / 3 - 0.31; /* I_t = I_m + rho L^3/3 + M_c L^2 */
}

static void init_ok(flexarm_params_t *p)
{
    int rc = flexarm_init(&model, p, err);
    if (rc) fail_msg("flexarm_init: %s", err);
}

/* --- target 1: pinned-beam frequencies ------------------------------------------------------ */

typedef struct {
    double mu1, mu2, mu3, mu4, mu5;
} mus_t;

/* C = { I_m, M_c, I_c, r_c } on a beam of density RHO and length LEN */
static mus_t mus_of(const double c[4], double rho, double len)
{
    const double rl3 = rho * len * len * len;
    mus_t m = { c[2] / rl3, c[1] / (rho * len), c[0] / rl3, c[1] * c[3] / (rho * len * len), c[1] * c[3] * c[3] / rl3 };
    return m;
}

static mus_t mus(const double c[4]) { return mus_of(c, 1, 1.4); }

/* Expanded characteristic equation (4.13) */
static double char_4_13(const mus_t *m, double l)
{
    double C = cos(l), S = sin(l), Ch = cosh(l), Sh = sinh(l);
    double m1 = m->mu1, m2 = m->mu2, m3 = m->mu3, m4 = m->mu4, m5 = m->mu5;
    return (m1 * m2 * m3 + m2 * m3 * m5 - m3 * m4 * m4) * pow(l, 7) * (1 - C * Ch) -
           m3 * (m1 + m5) * pow(l, 6) * (S * Ch + C * Sh) - 2 * m3 * m4 * pow(l, 5) * S * Sh +
           (m2 * m5 + m1 * m2 + m2 * m3 - m4 * m4) * pow(l, 4) * (C * Sh - S * Ch) + m3 * pow(l, 3) * (1 + C * Ch) +
           2 * (m1 + m5) * pow(l, 3) * C * Ch + 2 * m4 * l * l * (C * Sh + S * Ch) + 2 * m2 * l * S * Sh + S * Ch -
           C * Sh;
}

/* The 2x2 determinant form (B.47) */
static double char_b47(const mus_t *m, double l)
{
    double C = cos(l), S = sin(l), Ch = cosh(l), Sh = sinh(l);
    double m1 = m->mu1, m2 = m->mu2, m3 = m->mu3, m4 = m->mu4, m5 = m->mu5;
    double a11 = (m2 * m3 * pow(l, 4) - 1) * (-C + Ch) + (m3 * m4 * pow(l, 5) - m2 * l) * (S + Sh) +
                 m3 * pow(l, 3) * (-S + Sh) - m4 * l * l * (C + Ch);
    double a12 = (C + Ch) + m2 * l * (-S + Sh) + m4 * l * l * (-C + Ch);
    double a21 = (S - Sh) - m3 * (m1 + m5) * pow(l, 6) * (S + Sh) + (m1 + m3 + m5) * pow(l, 3) * (C + Ch) +
                 m3 * m4 * pow(l, 5) * (C - Ch) + m4 * l * l * (S + Sh);
    double a22 = (S + Sh) + (m1 + m5) * pow(l, 3) * (C - Ch) + m4 * l * l * (S - Sh);
    return a11 * a22 - a21 * a12;
}

/* First COUNT positive roots of F by a 1e-3 scan and bisection. */
static void roots(double (*f)(const mus_t *, double), const mus_t *m, int count, double *out)
{
    int found = 0;
    double a = 1e-3, fa = f(m, a);
    while (found < count && a < 40) {
        double b = a + 1e-3, fb = f(m, b);
        if ((fa < 0) != (fb < 0)) {
            double lo = a, hi = b, flo = fa;
            for (int i = 0; i < 80; i++) {
                double mid = 0.5 * (lo + hi), fm = f(m, mid);
                if ((fm < 0) == (flo < 0)) {
                    lo = mid;
                    flo = fm;
                } else hi = mid;
            }
            out[found++] = 0.5 * (lo + hi);
        }
        a = b;
        fa = fb;
    }
    assert_int_equal(found, count);
}

static void pinned_frequencies(void **unused)
{
    /* digest §3.1: 160-element FEM and the characteristic equation agree; thesis's rounding */
    static const double digest[4][3] = { { 2.73941, 10.21998, 43.93303 },
                                         { 6.66074, 40.05376, 112.0411 },
                                         { 1.59508, 9.29525, 45.33590 },
                                         { 8.08666, 29.82542, 75.29529 } };
    static const double thesis[4][3] = {
        { 2.7, 10.2, 43.9 }, { 6.7, 40.1, 112 }, { 1.6, 9.3, 45.3 }, { 8.1, 29.8, 75.3 }
    };
    double worst_digest = 0, worst_ritz = 0, worst_spline[3] = { 0 };
    for (int c = 0; c < 4; c++) {
        mus_t m = mus(TAB54[c]);
        double l413[3], lb47[3], f[3];
        roots(char_4_13, &m, 3, l413);
        roots(char_b47, &m, 3, lb47);
        for (int i = 0; i < 3; i++) {
            assert_float_equal(l413[i], lb47[i], 1e-12); /* the two printed forms agree */
            /* omega = lam^2 sqrt(EI/(rho L^4)) */
            f[i] = l413[i] * l413[i] * sqrt(500 / (1 * pow(1.4, 4))) / (2 * M_PI);
            double rel = fabs(f[i] / digest[c][i] - 1);
            if (rel > worst_digest) worst_digest = rel;
            assert_true(rel < 1e-4);
            assert_true(fabs(f[i] - thesis[c][i]) <= 0.05 + 1e-12);
        }
        /* the Ritz model's eigenvalues: bp shapes (exact modes, so converged at nu = 5) */
        flexarm_params_t p;
        double fr[FLEXARM_MAX_MODES];
        tab54(&p, c, "bp", 5);
        init_ok(&p);
        assert_int_equal(flexarm_modes(&p, fr, NULL), 5);
        for (int i = 0; i < 3; i++) {
            double rel = fabs(fr[i] / f[i] - 1);
            if (rel > worst_ritz) worst_ritz = rel;
            assert_true(rel < 1e-8);
        }
        /* and a model that knows nothing of the eigenproblem: 7 uniform cs-c elements, converged
         * on f1 only (f2 within 2e-4, f3 1.4e-3: TAB 5.2 shows the same slow tail) */
        static const double spline_tol[3] = { 1e-4, 1e-3, 5e-3 };
        tab54(&p, c, "cs-c", 8);
        init_ok(&p);
        flexarm_modes(&p, fr, NULL);
        for (int i = 0; i < 3; i++) {
            double rel = fabs(fr[i] / f[i] - 1);
            if (rel > worst_spline[i]) worst_spline[i] = rel;
            assert_true(rel < spline_tol[i]);
        }
        print_message("# target 1 %-7s: char. eq. f = %.6f %.6f %.6f Hz\n", CASE_NAME[c], f[0], f[1], f[2]);
    }
    print_message("# target 1: max rel. error vs digest %.1e, bp Ritz (nu = 5) vs char. eq. %.1e, "
                  "cs-c (7 elements) f1 %.1e f2 %.1e f3 %.1e\n",
                  worst_digest, worst_ritz, worst_spline[0], worst_spline[1], worst_spline[2]);
}

/* The shipped rig's shapes (cp, TAB 7.1) as nu grows, what make bench's scale rows run: the Ritz
 * system frequencies against the exact ones, the roots of (4.13) for TAB 7.1. Nested bases, so
 * each frequency is an upper bound that never rises with nu (Rayleigh-Ritz); nu = 1 has f1 only. */
static void clamped_payload_mode_count(void **unused)
{
    flexarm_params_t p;
    tab71(&p, "cp", 1, 0);
    const double c[4] = { p.hub_inertia, p.payload_mass, p.payload_inertia, p.payload_offset };
    mus_t m = mus_of(c, p.beam_density, p.beam_length);
    double lam[3], exact[3];
    roots(char_4_13, &m, 3, lam);
    for (int i = 0; i < 3; i++)
        exact[i] = lam[i] * lam[i] * sqrt(p.beam_stiffness / (p.beam_density * pow(p.beam_length, 4))) / (2 * M_PI);
    /* the same numbers as alpha_pinned's exact (bp) modes, from the characteristic equation */
    static const double bp[3] = { 5.7069, 14.0895, 25.1657 };
    for (int i = 0; i < 3; i++) assert_float_equal(exact[i], bp[i], 1e-4);
    /* bounds of the relative error of each frequency at each nu: about twice what this model gives
     * (the printed line), so that the convergence is pinned; one cp mode is 14 % high on f1 */
    static const int nus[4] = { 1, 3, 5, 8 };
    static const double tol[4][3] = {
        { 0.15 }, { 2.5e-4, 3.5e-3, 6e-3 }, { 5e-6, 7e-5, 8e-5 }, { 1.2e-7, 1.5e-6, 2e-6 }
    };
    double prev[3] = { INFINITY, INFINITY, INFINITY }, rel[4][3] = { { 0 } };
    for (int k = 0; k < 4; k++) {
        double f[FLEXARM_MAX_MODES];
        tab71(&p, "cp", nus[k], 0);
        init_ok(&p);
        assert_int_equal(flexarm_modes(&p, f, NULL), nus[k]);
        for (int i = 0; i < 3 && i < nus[k]; i++) {
            rel[k][i] = f[i] / exact[i] - 1;
            assert_true(rel[k][i] > -1e-9);      /* an upper bound */
            assert_true(f[i] <= prev[i] + 1e-9); /* and it never rises with nu */
            assert_true(rel[k][i] < tol[k][i]);
            prev[i] = f[i];
        }
        if (nus[k] == 1) {
            /* closed form of one cp mode (B.53)-(B.55): M = [I_t beta; beta 1], K = diag(0, omega1^2),
             * omega1 = lambda1^2 sqrt(EI / (rho L^4)), beta = EI phi''(0) / omega1^2:
             * omega^2 = omega1^2 / (1 - beta^2 / I_t) */
            double dd0[FLEXARM_MAX_MODES], lam1 = p.d.lambda[0];
            flexarm_shape(&p, 0, NULL, NULL, dd0);
            double w1 = lam1 * lam1 * sqrt(p.beam_stiffness / (p.beam_density * pow(p.beam_length, 4)));
            double beta = p.beam_stiffness * dd0[0] / (w1 * w1);
            assert_float_equal(lam1, 1.43923, 1e-5); /* alpha_clamped_payload's lambda_1 */
            assert_float_equal(f[0], w1 / sqrt(1 - beta * beta / p.d.it) / (2 * M_PI), 1e-9 * f[0]);
        }
    }
    print_message("# cp, TAB 7.1: exact f = %.5f %.5f %.5f Hz; rel. error nu=1 %.1e; nu=3 %.1e %.1e %.1e; "
                  "nu=5 %.1e %.1e %.1e; nu=8 %.1e %.1e %.1e\n",
                  exact[0], exact[1], exact[2], rel[0][0], rel[1][0], rel[1][1], rel[1][2], rel[2][0], rel[2][1],
                  rel[2][2], rel[3][0], rel[3][1], rel[3][2]);
}

/* --- target 15c and the cp relations ---------------------------------------------------------- */

static void modal_relations(void **unused)
{
    flexarm_params_t p;
    for (int c = 0; c < 4; c++) {
        tab54(&p, c, "bp", 4);
        init_ok(&p);
        const flexarm_derived_t *d = &p.d;
        double dd0[FLEXARM_MAX_MODES];
        flexarm_shape(&p, 0, NULL, NULL, dd0);
        for (int i = 0; i < 4; i++) {
            double w2 = 500 * pow(d->lambda[i] / 1.4, 4) / 1; /* omega^2 = EI beta^4 / rho */
            /* (4.16): beta_i = I_t EI phi''_i0 / (I_m omega_i^2);
             * (7.7): M_ff = I + beta beta^T/I_t, K_ff = diag(omega^2) */
            assert_float_equal(d->beta[i], d->it * 500 * dd0[i] / (p.hub_inertia * w2),
                               1e-8 * fabs(d->beta[i]) + 1e-10);
            for (int j = 0; j < 4; j++) {
                assert_float_equal(d->mff[i][j], (i == j) + d->beta[i] * d->beta[j] / d->it,
                                   1e-8 * (1 + fabs(d->mff[i][j])));
                assert_float_equal(d->kff[i][j], i == j ? w2 : 0, 1e-8 * w2);
            }
        }
        /* cp (B.53)-(B.55): beta_i = EI phi''_i0 / omega_i^2, M_ff = I, K_ff = diag(omega^2) */
        tab54(&p, c, "cp", 4);
        init_ok(&p);
        flexarm_shape(&p, 0, NULL, NULL, dd0);
        for (int i = 0; i < 4; i++) {
            double w2 = 500 * pow(d->lambda[i] / 1.4, 4);
            assert_float_equal(d->beta[i], 500 * dd0[i] / w2, 1e-8 * fabs(d->beta[i]) + 1e-10);
            for (int j = 0; j < 4; j++) {
                assert_float_equal(d->mff[i][j], i == j, 1e-8);
                assert_float_equal(d->kff[i][j], i == j ? w2 : 0, 1e-8 * w2);
            }
        }
    }
    /* cf (B.56)-(B.60), no payload (Cas 1): 1 + cos lam cosh lam = 0, rho int phi_i phi_j = delta_ij */
    tab54(&p, 1, "cf", 4);
    init_ok(&p);
    static const double cf[4] = { 1.87510, 4.69409, 7.85476, 10.99554 };
    for (int i = 0; i < 4; i++) {
        double w2 = 500 * pow(p.d.lambda[i] / 1.4, 4);
        assert_float_equal(p.d.lambda[i], cf[i], 1e-5);
        assert_float_equal(1 + cos(p.d.lambda[i]) * cosh(p.d.lambda[i]), 0, 1e-9);
        for (int j = 0; j < 4; j++) {
            assert_float_equal(p.d.mff[i][j], i == j, 1e-8);
            assert_float_equal(p.d.kff[i][j], i == j ? w2 : 0, 1e-8 * w2);
        }
    }
    /* digest §3.1: Nominal clamped-payload lambda */
    tab54(&p, 0, "cp", 4);
    init_ok(&p);
    static const double lam[4] = { 1.11089, 2.36399, 4.91676, 7.94937 };
    for (int i = 0; i < 4; i++) assert_float_equal(p.d.lambda[i], lam[i], 1e-5);
}

/* --- targets 2, 3, 6: cubic splines on curvatures --------------------------------------------- */

static void spline_tab52(void **unused)
{
    /* TAB 5.2 rows n = 1..7 (the 8-element row needs nu = 9), Hz; digits as printed */
    static const double tab[7][8] = {
        { 2.739505003, 10.2540626 },
        { 2.739429839, 10.2225165, 44.5945 },
        { 2.739428467, 10.2225156, 44.2413, 135.93 },
        { 2.739411520, 10.2201174, 44.0098, 116.87, 228.86 },
        { 2.739411518, 10.2201172, 44.0096, 116.86, 225.64, 518.86 },
        { 2.739411517, 10.2201080, 43.9809, 115.59, 225.42, 420.60, 810.6 },
        { 2.739411454, 10.2200411, 43.9370, 114.93, 225.00, 384.77, 621.1, 951.5 },
    };
    static const int decimals[8] = { 9, 7, 4, 2, 2, 2, 1, 1 };
    flexarm_params_t p;
    double prev[FLEXARM_MAX_MODES] = { 0 }, worst12 = 0;
    for (int n = 1; n <= 7; n++) {
        tab54(&p, 0, "cs-c", n + 1);
        snprintf(p.mesh, sizeof p.mesh, "nested");
        init_ok(&p);
        double f[FLEXARM_MAX_MODES];
        flexarm_modes(&p, f, NULL);
        for (int i = 0; i <= n; i++) {
            if (i < 2) {
                double rel = fabs(f[i] / tab[n - 1][i] - 1);
                if (rel > worst12) worst12 = rel;
                assert_true(rel < 1e-7);
            } else {
                /* +-1 in the last printed digit, after rounding to it */
                assert_true(fabs(f[i] - tab[n - 1][i]) <= 1.5 * pow(10, -decimals[i]));
            }
            /* inclusion principle (5.5) on nested meshes: each row bounds the next */
            if (n > 1 && i < n) assert_true(f[i] <= prev[i] * (1 + 1e-12));
            prev[i] = f[i];
        }
    }
    print_message("# target 2: TAB 5.2 rows 1-7 reproduced; max rel. error on f1, f2 %.1e\n", worst12);
}

static void spline_matrices(void **unused)
{
    /* App. D.3 with distinct rho, M_c, I_c, L so each coefficient is checked */
    const double rho = 0.7, mc = 0.3, ic = 0.05, len = 1.3, ei = 11;
    flexarm_params_t p;
    flexarm_default_params(&p);
    p.beam_length = len;
    p.beam_density = rho;
    p.beam_stiffness = ei;
    p.payload_mass = mc;
    p.payload_inertia = ic;
    snprintf(p.shapes, sizeof p.shapes, "cs-c");
    snprintf(p.mesh, sizeof p.mesh, "nested");
    const double l4 = pow(len, 4), l5 = pow(len, 5), l3 = pow(len, 3), l2 = len * len;
#define COEF(r4, m3, i1) ((r4)*rho * l4 + (m3)*mc * l3 + (i1)*ic * len)
#define COEF5(r5, m4, i2) ((r5)*rho * l5 + (m4)*mc * l4 + (i2)*ic * l2)
    /* 1 element */
    p.modes = 2;
    init_ok(&p);
    const flexarm_derived_t *d = &p.d;
    double tol = 1e-12;
    assert_float_equal(d->beta[0], COEF(11.0 / 120, 1.0 / 3, 0.5), tol);
    assert_float_equal(d->beta[1], COEF(1.0 / 30, 1.0 / 6, 0.5), tol);
    assert_float_equal(d->mff[0][0], COEF5(11.0 / 420, 1.0 / 9, 0.25), tol);
    assert_float_equal(d->mff[0][1], COEF5(5.0 / 504, 1.0 / 18, 0.25), tol);
    assert_float_equal(d->mff[1][1], COEF5(1.0 / 252, 1.0 / 36, 0.25), tol);
    assert_float_equal(d->kff[0][0], len * ei / 3, tol);
    assert_float_equal(d->kff[0][1], len * ei / 6, tol);
    /* 2 elements (nodes 0, L/2, L) */
    p.modes = 3;
    init_ok(&p);
    assert_float_equal(d->beta[0], COEF(121.0 / 1920, 5.0 / 24, 0.25), tol);
    assert_float_equal(d->beta[1], COEF(11.0 / 192, 0.25, 0.5), tol);
    assert_float_equal(d->beta[2], COEF(3.0 / 640, 1.0 / 24, 0.25), tol);
    assert_float_equal(d->mff[0][0], COEF5(61.0 / 5040, 25.0 / 576, 1.0 / 16), tol);
    assert_float_equal(d->mff[0][1], COEF5(607.0 / 53760, 5.0 / 96, 1.0 / 8), tol);
    assert_float_equal(d->mff[0][2], COEF5(11.0 / 11520, 5.0 / 576, 1.0 / 16), tol);
    assert_float_equal(d->mff[1][1], COEF5(451.0 / 40320, 1.0 / 16, 0.25), tol);
    assert_float_equal(d->mff[1][2], COEF5(169.0 / 161280, 1.0 / 96, 1.0 / 8), tol);
    assert_float_equal(d->mff[2][2], COEF5(1.0 / 8064, 1.0 / 576, 1.0 / 16), tol);
    assert_float_equal(d->kff[0][0], len * ei / 6, tol);
    assert_float_equal(d->kff[0][1], len * ei / 12, tol);
    assert_float_equal(d->kff[0][2], 0, tol);
    assert_float_equal(d->kff[1][1], len * ei / 3, tol);
    /* 3 elements (nodes 0, L/4, L/2, L) */
    p.modes = 4;
    init_ok(&p);
    assert_float_equal(d->node[1], len / 4, 1e-15);
    assert_float_equal(d->beta[0], COEF(1121.0 / 30720, 11.0 / 96, 1.0 / 8), tol);
    assert_float_equal(d->beta[1], COEF(163.0 / 3072, 3.0 / 16, 0.25), tol);
    assert_float_equal(d->beta[2], COEF(63.0 / 2048, 5.0 / 32, 3.0 / 8), tol);
    assert_float_equal(d->beta[3], COEF(3.0 / 640, 1.0 / 24, 0.25), tol);
    assert_float_equal(d->mff[0][0], COEF5(863.0 / 215040, 121.0 / 9216, 1.0 / 64), tol);
    assert_float_equal(d->mff[0][1], COEF5(10127.0 / 1720320, 11.0 / 512, 1.0 / 32), tol);
    assert_float_equal(d->mff[0][2], COEF5(85.0 / 24576, 55.0 / 3072, 3.0 / 64), tol);
    assert_float_equal(d->mff[0][3], COEF5(49.0 / 92160, 11.0 / 2304, 1.0 / 32), tol);
    assert_float_equal(d->mff[1][1], COEF5(11371.0 / 1290240, 9.0 / 256, 1.0 / 16), tol);
    assert_float_equal(d->mff[1][2], COEF5(27721.0 / 5160960, 15.0 / 512, 3.0 / 32), tol);
    assert_float_equal(d->mff[1][3], COEF5(13.0 / 15360, 1.0 / 128, 1.0 / 16), tol);
    assert_float_equal(d->mff[2][2], COEF5(1553.0 / 430080, 25.0 / 1024, 9.0 / 64), tol);
    assert_float_equal(d->mff[2][3], COEF5(403.0 / 645120, 5.0 / 768, 3.0 / 32), tol);
    assert_float_equal(d->mff[3][3], COEF5(1.0 / 8064, 1.0 / 576, 1.0 / 16), tol);
    assert_float_equal(d->kff[0][0], len * ei / 12, tol);
    assert_float_equal(d->kff[0][1], len * ei / 24, tol);
    assert_float_equal(d->kff[1][1], len * ei / 6, tol);
    assert_float_equal(d->kff[2][2], len * ei / 4, tol);
    assert_float_equal(d->kff[2][3], len * ei / 12, tol);
    assert_float_equal(d->kff[3][3], len * ei / 6, tol);
    assert_float_equal(d->it, p.hub_inertia + rho * l3 / 3 + ic + mc * l2, tol);
#undef COEF
#undef COEF5
}

static void spline_small_basis(void **unused)
{
    /* Cas 2, three cs-c functions (2 elements): f2 error ~0.047 % against the exact 9.29525 Hz */
    flexarm_params_t p;
    tab54(&p, 2, "cs-c", 3);
    init_ok(&p);
    double f[FLEXARM_MAX_MODES];
    flexarm_modes(&p, f, NULL);
    mus_t m = mus(TAB54[2]);
    double l[2];
    roots(char_4_13, &m, 2, l);
    double exact = l[1] * l[1] * sqrt(500 / pow(1.4, 4)) / (2 * M_PI), e = 100 * (f[1] - exact) / exact;
    print_message("# target 6: Cas 2, cs-c 3 functions: f2 error %.4f %%\n", e);
    assert_float_equal(e, 0.047, 0.005);
}

/* --- target 5: static deflection -------------------------------------------------------------- */

static void static_deflection(void **unused)
{
    static const double expected[2] = { -0.045313, -0.166447 }; /* digest §3.4, 6 digits */
    const int cases[2] = { 0, 2 };
    for (int k = 0; k < 2; k++) {
        flexarm_params_t p;
        tab54(&p, cases[k], "pol", 3);
        snprintf(p.plane, sizeof p.plane, "vertical");
        init_ok(&p);
        double qf[FLEXARM_MAX_MODES], tau, v, x;
        assert_int_equal(flexarm_equilibrium(&p, M_PI / 2, qf, &tau), 0);
        /* (5.43) at several points: pol with nu = 3 spans the exact quartic */
        const double g = 9.81, len = 1.4, ei = 500, rho = 1, mc = p.payload_mass, rc = p.payload_offset;
        for (int i = 1; i <= 4; i++) {
            x = len * i / 4;
            double s = -(g * x * x / (24 * ei)) *
                       (rho * (x * x - 4 * x * len + 6 * len * len) + mc * (12 * len + 12 * rc - 4 * x));
            flexarm_deflection(&p, qf, x, &v, NULL, NULL);
            assert_float_equal(v, s, 1e-9);
            if (i == 4) {
                print_message("# target 5 %s: s(L) = %.9f m (exact %.9f)\n", CASE_NAME[cases[k]], v, s);
                assert_float_equal(v, expected[k], 1e-6);
            }
        }
        /* the holding torque at pi/2 is G_rr less the foreshortening's share -1/2 q_f^T G_ff q_f:
         * the sagging arm's weight acts on a shorter lever */
        double qgq = 0;
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) qgq += qf[i] * p.d.gff[i][j] * qf[j];
        assert_float_equal(tau, p.d.grr - 0.5 * qgq, 1e-12 * p.d.grr);
        assert_true(tau < p.d.grr);
        /* and the state is an equilibrium of the nonlinear model under that torque */
        double xs[FLEXARM_MAX_NX] = { M_PI / 2 }, dx[FLEXARM_MAX_NX];
        memcpy(xs + 1, qf, sizeof(double) * 3);
        flexarm_derivative(&p, xs, tau, NULL, dx);
        for (int i = 0; i < p.d.nx; i++) assert_float_equal(dx[i], 0, 1e-9);
    }
}

/* --- targets 7-10, 12: the alpha output --------------------------------------------------------- */

static void alpha_pinned(void **unused)
{
    flexarm_params_t p;
    tab71(&p, "bp", 3, 0);
    init_ok(&p);
    double f[FLEXARM_MAX_MODES], a[FLEXARM_MAX_MODES], as[FLEXARM_MAX_MODES];
    flexarm_modes(&p, f, a);
    flexarm_alpha_shapes(&p, as);
    static const double freq[3] = { 5.7069, 14.0895, 25.1657 }, alpha[3] = { 0.88049, 1.03442, 1.01994 };
    for (int i = 0; i < 3; i++) {
        assert_float_equal(f[i], freq[i], 1e-4);
        assert_float_equal(a[i], alpha[i], 1e-3);
        assert_float_equal(as[i], a[i], 1e-8); /* (7.13) = the system-mode definition for bp */
        /* digest §4.3: beta_i^2 / I_t, the residues of G_0 */
    }
    assert_float_equal(p.d.beta[0] * p.d.beta[0] / p.d.it, 14.5859, 1e-3);
    assert_float_equal(p.d.beta[0] * p.d.phi_l[0] / p.beam_length, 16.5656, 1e-3);
    double ac = flexarm_alpha_critical(&p);
    print_message("# target 7: bp, TAB 7.1, nu = 3: f = %.4f %.4f %.4f Hz, alpha_k = %.5f %.5f %.5f, alpha_c = %.5f\n",
                  f[0], f[1], f[2], a[0], a[1], a[2], ac);
    assert_float_equal(ac, 0.8805, 0.001);
}

static void alpha_clamped_payload(void **unused)
{
    flexarm_params_t p;
    double f[FLEXARM_MAX_MODES], a[FLEXARM_MAX_MODES], as[FLEXARM_MAX_MODES];
    tab71(&p, "cp", 3, 0);
    init_ok(&p);
    static const double lam[3] = { 1.43923, 3.90624, 6.21780 };
    for (int i = 0; i < 3; i++) assert_float_equal(p.d.lambda[i], lam[i], 1e-5);
    /* the thesis's formula (7.20): 0.918, the others negative */
    flexarm_alpha_shapes(&p, as);
    double formula[3] = { as[0], as[1], as[2] };
    assert_float_equal(as[0], 0.91827, 1e-3);
    assert_float_equal(as[1], -0.329, 1e-3);
    assert_float_equal(as[2], -1.883, 1e-3);
    /* the project's definition (pole-zero coincidence of the nu-mode model): 0.8804 */
    flexarm_modes(&p, f, a);
    double ac3 = flexarm_alpha_critical(&p);
    assert_float_equal(ac3, 0.8804, 1e-3);
    tab71(&p, "cp", 2, 0);
    init_ok(&p);
    double ac2 = flexarm_alpha_critical(&p);
    assert_float_equal(ac2, 0.88046, 1e-4);
    tab71(&p, "cp", 1, 0);
    init_ok(&p);
    flexarm_alpha_shapes(&p, as);
    assert_float_equal(flexarm_alpha_critical(&p), as[0], 1e-8); /* exact for nu = 1 */
    print_message("# target 8: cp formula (7.20) %.5f %.3f %.3f; alpha_c (system modes) nu=2 %.5f, nu=3 %.5f\n",
                  formula[0], formula[1], formula[2], ac2, ac3);
}

static void alpha_mode_count(void **unused)
{
    flexarm_params_t p;
    tab71(&p, "bp", 8, 0);
    init_ok(&p);
    double f[FLEXARM_MAX_MODES], a[FLEXARM_MAX_MODES];
    flexarm_modes(&p, f, a);
    static const double digest[8] = { 0.8805, 1.0344, 1.0199, 0.8851, 1.2941, 0.760, 1.671, 0.673 };
    for (int i = 0; i < 8; i++) assert_float_equal(a[i], digest[i], 0.002);
    static const double crit[9] = { 0, 0.8805, 0.8805, 0.8805, 0.8805, 0.8805, 0.760, 0.760, 0.673 };
    for (int nu = 1; nu <= 8; nu++) {
        tab71(&p, "bp", nu, 0);
        init_ok(&p);
        assert_float_equal(flexarm_alpha_critical(&p), crit[nu], 0.002);
    }
    print_message("# target 9: bp alpha_k, k = 1..8: %.4f %.4f %.4f %.4f %.4f %.4f %.4f %.4f\n", a[0], a[1], a[2], a[3],
                  a[4], a[5], a[6], a[7]);
}

static void alpha_friction(void **unused)
{
    static const double d4[3] = { 0.74964, 0.748275, 0.748297 }, printed[3] = { 0.7396, 0.7381, 0.7381 };
    double got[2][3];
    for (int nu = 1; nu <= 3; nu++) {
        flexarm_params_t p;
        d4_variant(&p, "cp", nu, 1);
        init_ok(&p);
        got[0][nu - 1] = flexarm_alpha_passive(&p);
        assert_float_equal(got[0][nu - 1], d4[nu - 1], 5e-5);
        tab71(&p, "cp", nu, 1);
        init_ok(&p);
        got[1][nu - 1] = flexarm_alpha_passive(&p);
        assert_float_equal(got[1][nu - 1], printed[nu - 1], 5e-4);
        /* Proposition 10: the frictionless bound is only sufficient; friction lowers it here */
    }
    print_message("# target 10: PR alpha with friction, D.4 variant %.6f %.6f %.6f; TAB 7.1 %.5f %.5f %.5f\n",
                  got[0][0], got[0][1], got[0][2], got[1][0], got[1][1], got[1][2]);
}

static void alpha_splines(void **unused)
{
    /* App. D.4 guardian-map roots, nested meshes, D.4 variant, frictionless */
    static const double expect[3][4] = { { 0.89913, 1.10921 },
                                         { 0.79679, 0.88638, 1.06322 },
                                         { 0.88638, 0.88663, 1.06450, 1.52245 } };
    for (int n = 1; n <= 3; n++) {
        flexarm_params_t p;
        d4_variant(&p, "cs-c", n + 1, 0);
        snprintf(p.mesh, sizeof p.mesh, "nested");
        init_ok(&p);
        double f[FLEXARM_MAX_MODES], a[FLEXARM_MAX_MODES];
        flexarm_modes(&p, f, a);
        /* sort the alpha_k (roots of the guardian map, listed ascending) */
        for (int i = 0; i <= n; i++)
            for (int j = i + 1; j <= n; j++)
                if (a[j] < a[i]) {
                    double t = a[i];
                    a[i] = a[j];
                    a[j] = t;
                }
        for (int i = 0; i <= n; i++) assert_float_equal(a[i], expect[n - 1][i], 2e-4);
        assert_float_equal(flexarm_alpha_critical(&p), expect[n - 1][0], 2e-4);
        print_message("# target 12: %d element(s): alpha_k = %.5f %.5f%s\n", n, a[0], a[1], n > 1 ? " ..." : "");
    }
}

/* --- target 15: energy, skew symmetry ----------------------------------------------------------- */

static void rk4(const flexarm_params_t *p, double *x, double h)
{
    const int nx = p->d.nx;
    double k1[FLEXARM_MAX_NX], k2[FLEXARM_MAX_NX], k3[FLEXARM_MAX_NX], k4[FLEXARM_MAX_NX], y[FLEXARM_MAX_NX];
    flexarm_derivative(p, x, 0, NULL, k1);
    for (int i = 0; i < nx; i++) y[i] = x[i] + 0.5 * h * k1[i];
    flexarm_derivative(p, y, 0, NULL, k2);
    for (int i = 0; i < nx; i++) y[i] = x[i] + 0.5 * h * k2[i];
    flexarm_derivative(p, y, 0, NULL, k3);
    for (int i = 0; i < nx; i++) y[i] = x[i] + h * k3[i];
    flexarm_derivative(p, y, 0, NULL, k4);
    for (int i = 0; i < nx; i++) x[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
}

/* Integrates 10 s from a moving, deflected state with b_m = kappa_e = tau = 0; returns the
 * largest |E - E0| / |E0|. Step: omega_max h = 0.01, so RK4's own energy error is ~1e-9. */
static double energy_drift(flexarm_params_t *p, double theta0, double *tip_travel)
{
    p->hub_friction = p->beam_damping = 0;
    init_ok(p);
    double f[FLEXARM_MAX_MODES];
    flexarm_modes(p, f, NULL);
    double h = 0.01 / (2 * M_PI * f[p->d.nu - 1]);
    int steps = (int)ceil(10.0 / h);
    h = 10.0 / steps;
    double x[FLEXARM_MAX_NX] = { 0 };
    const int n = p->d.n;
    x[0] = theta0;
    x[n] = 2.0; /* hub at 2 rad/s: centrifugal terms act */
    /* each shape deflected by up to 1 cm / (i + 1) and moving at 0.3 m/s / (i + 1) at its
     * largest point: small deformations (slopes ~0.02 rad), the model's range */
    double peak[FLEXARM_MAX_MODES] = { 0 }, phi[FLEXARM_MAX_MODES];
    for (int k = 1; k <= 100; k++) {
        flexarm_shape(p, p->beam_length * k / 100, phi, NULL, NULL);
        for (int i = 0; i < p->d.nu; i++)
            if (fabs(phi[i]) > peak[i]) peak[i] = fabs(phi[i]);
    }
    for (int i = 0; i < p->d.nu; i++) {
        x[1 + i] = 0.01 / ((i + 1) * peak[i]);
        x[n + 1 + i] = (i % 2 ? 0.3 : -0.3) / ((i + 1) * peak[i]);
    }
    double e0 = flexarm_energy(p, x), worst = 0, vmin = 0, vmax = 0;
    for (int k = 0; k < steps; k++) {
        rk4(p, x, h);
        if (k % 16 == 0) {
            double e = fabs(flexarm_energy(p, x) - e0) / fabs(e0), v;
            if (e > worst) worst = e;
            flexarm_deflection(p, x + 1, p->beam_length, &v, NULL, NULL);
            if (v < vmin) vmin = v;
            if (v > vmax) vmax = v;
        }
    }
    *tip_travel = vmax - vmin;
    return worst;
}

static void energy_conservation(void **unused)
{
    struct {
        const char *shapes, *plane, *dynamics;
        int modes;
        double theta0;
    } runs[] = {
        { "cp", "horizontal", "nonlinear", 3, 0 },
        { "cp", "vertical", "nonlinear", 3, M_PI / 2 }, /* released horizontal: swings through */
        { "cs-c", "vertical", "nonlinear", 4, 1.0 },
        { "bp", "vertical", "reduced", 3, 2.0 },
        { "cp", "horizontal", "linear", 3, 0 },
    };
    for (size_t r = 0; r < sizeof runs / sizeof runs[0]; r++) {
        flexarm_params_t p;
        tab71(&p, runs[r].shapes, runs[r].modes, 0);
        snprintf(p.plane, sizeof p.plane, "%s", runs[r].plane);
        snprintf(p.dynamics, sizeof p.dynamics, "%s", runs[r].dynamics);
        double travel, drift = energy_drift(&p, runs[r].theta0, &travel);
        print_message("# target 15a %s %s %s nu=%d: max |dE/E0| over 10 s = %.1e (tip deflection range %.3f m)\n",
                      runs[r].shapes, runs[r].plane, runs[r].dynamics, runs[r].modes, drift, travel);
        assert_true(drift < 1e-6);
        assert_true(travel > 0.005); /* the beam did move */
    }
}

static double urand(void) { return 2.0 * rand() / RAND_MAX - 1; }

static void skew_symmetry(void **unused)
{
    srand(12345);
    const char *shapes[] = { "cp", "cs-c", "bp", "pol" };
    double worst = 0;
    for (int s = 0; s < 4; s++) {
        flexarm_params_t p;
        tab71(&p, shapes[s], 4, 0);
        snprintf(p.plane, sizeof p.plane, "vertical");
        init_ok(&p);
        const int n = p.d.n;
        for (int trial = 0; trial < 50; trial++) {
            double q[FLEXARM_MAX_N], qd[FLEXARM_MAX_N], v[FLEXARM_MAX_N], qp[FLEXARM_MAX_N], qm[FLEXARM_MAX_N];
            for (int i = 0; i < n; i++) {
                q[i] = urand() * (i ? 0.05 : 3);
                qd[i] = urand() * (i ? 1 : 5);
                v[i] = urand();
                qp[i] = q[i] + qd[i];
                qm[i] = q[i] - qd[i];
            }
            /* dM/dt along qd: M(q) is quadratic in q, so the central difference is exact */
            double mp[FLEXARM_MAX_N * FLEXARM_MAX_N], mm[FLEXARM_MAX_N * FLEXARM_MAX_N],
                c[FLEXARM_MAX_N * FLEXARM_MAX_N];
            flexarm_mass_matrix(&p, qp, mp);
            flexarm_mass_matrix(&p, qm, mm);
            flexarm_coriolis_matrix(&p, q, qd, c);
            /* scale: the magnitudes the rounding acts on (M itself, then C) */
            double form = 0, scale = 0;
            for (int i = 0; i < n; i++)
                for (int j = 0; j < n; j++) {
                    double nij = 0.5 * (mp[i * n + j] - mm[i * n + j]) - 2 * c[i * n + j];
                    form += v[i] * nij * v[j];
                    scale += fabs(v[i]) * (fabs(mp[i * n + j]) + fabs(mm[i * n + j]) + 2 * fabs(c[i * n + j])) *
                             fabs(v[j]);
                }
            double rel = fabs(form) / scale;
            if (rel > worst) worst = rel;
            assert_true(rel < 1e-12);
        }
        /* and C qd is the derivative's Coriolis vector: M qdd + C qd + K q + G = 0 (tau = 0) */
        p.hub_friction = p.beam_damping = 0;
        init_ok(&p);
        double x[FLEXARM_MAX_NX], dx[FLEXARM_MAX_NX], mq[FLEXARM_MAX_N * FLEXARM_MAX_N],
            c[FLEXARM_MAX_N * FLEXARM_MAX_N];
        for (int i = 0; i < n; i++) {
            x[i] = urand() * (i ? 0.05 : 3);
            x[n + i] = urand() * (i ? 1 : 5);
        }
        flexarm_derivative(&p, x, 0, NULL, dx);
        flexarm_mass_matrix(&p, x, mq);
        flexarm_coriolis_matrix(&p, x, x + n, c);
        const flexarm_derived_t *d = &p.d;
        double th = x[0], qgq = 0;
        for (int i = 0; i < d->nu; i++)
            for (int j = 0; j < d->nu; j++) qgq += x[1 + i] * d->gff[i][j] * x[1 + j];
        for (int i = 0; i < n; i++) {
            double r = 0, size = 0;
            for (int j = 0; j < n; j++) {
                r += mq[i * n + j] * dx[n + j] + c[i * n + j] * x[n + j];
                size += fabs(mq[i * n + j] * dx[n + j]);
            }
            if (i == 0) {
                r += d->grr * sin(th) - 0.5 * sin(th) * qgq;
                for (int j = 0; j < d->nu; j++) r += cos(th) * d->grf[j] * x[1 + j];
            } else {
                r += d->grf[i - 1] * sin(th);
                for (int j = 0; j < d->nu; j++) r += (d->kff[i - 1][j] + cos(th) * d->gff[i - 1][j]) * x[1 + j];
            }
            assert_true(fabs(r) <= 1e-9 * (size + 1));
        }
    }
    print_message("# target 15b: max |x^T (dM/dt - 2C) x| / scale = %.1e over 200 random states\n", worst);
}

/* --- the model_t interface ---------------------------------------------------------------------- */

static void linear_and_jacobian(void **unused)
{
    flexarm_params_t p;
    tab71(&p, "cs-c", 4, 1);
    snprintf(p.dynamics, sizeof p.dynamics, "linear");
    init_ok(&p);
    assert_non_null(model.jacobian);
    const int nx = model.nx;
    double a[FLEXARM_MAX_NX * FLEXARM_MAX_NX], x[FLEXARM_MAX_NX], dx[FLEXARM_MAX_NX], zero[FLEXARM_MAX_NX] = { 0 };
    double u = 0.7, f = 0;
    srand(7);
    for (int i = 0; i < nx; i++) x[i] = urand();
    model.jacobian(&model, x, &u, &f, a);
    model.derivative(&model, x, &u, &f, dx);
    for (int i = 0; i < nx; i++) {
        double ax = p.d.b[i] * u;
        for (int j = 0; j < nx; j++) ax += a[i * nx + j] * x[j];
        assert_float_equal(dx[i], ax, 1e-9 * (1 + fabs(ax)));
    }
    /* a tip force F acts as the hub torque F L plus F phi_L on the beam: the virtual work of F */
    double dxf[FLEXARM_MAX_NX], dx0[FLEXARM_MAX_NX], fl = 2.0, u0 = 0;
    model.derivative(&model, zero, &u0, &fl, dxf);
    model.derivative(&model, zero, &u0, &f, dx0);
    double mq[FLEXARM_MAX_N * FLEXARM_MAX_N], gen[FLEXARM_MAX_N];
    const int n = p.d.n;
    flexarm_mass_matrix(&p, zero, mq);
    for (int i = 0; i < n; i++) {
        gen[i] = 0;
        for (int j = 0; j < n; j++) gen[i] += mq[i * n + j] * (dxf[n + j] - dx0[n + j]);
    }
    assert_float_equal(gen[0], fl * p.beam_length, 1e-9);
    for (int i = 0; i < p.d.nu; i++) assert_float_equal(gen[1 + i], fl * p.d.phi_l[i], 1e-9);
    /* the nonlinear model is not given a jacobian (CVODE differences it) */
    snprintf(p.dynamics, sizeof p.dynamics, "nonlinear");
    init_ok(&p);
    assert_null(model.jacobian);
}

static void outputs_and_gauges(void **unused)
{
    flexarm_params_t p;
    tab71(&p, "cs-c", 4, 1); /* 3 uniform elements: nodes 0, L/3, 2L/3, L */
    p.gauges = 3;
    p.gauge_position[0] = 0;
    p.gauge_position[1] = p.beam_length / 3;
    p.gauge_position[2] = 0.5;
    init_ok(&p);
    assert_string_equal(model.kind, "flexarm");
    assert_int_equal(model.nx, 10);
    assert_int_equal(model.nq, 1);
    assert_int_equal(model.nu, 1);
    assert_int_equal(model.nf, 1);
    assert_int_equal(model.actuation, 1); /* RIG_COMMAND_T_MODE_TORQUE */
    assert_string_equal(model.joint_name[0], "hub");
    assert_string_equal(model.force_name[0], "tip_lateral");
    assert_string_equal(model.aux_name[FLEXARM_AUX_TIP_DEFLECTION], "tip_deflection");
    assert_string_equal(model.aux_name[FLEXARM_AUX_TIP_VELOCITY], "tip_velocity");
    assert_string_equal(model.aux_name[FLEXARM_AUX_QF], "q_f1");
    assert_string_equal(model.aux_name[FLEXARM_AUX_QF + 3], "q_f4");
    assert_null(model.aux_name[FLEXARM_AUX_QF + 4]);
    assert_ptr_equal(model.params, &p);
    double x[10] = { 0.3, 0.8, -0.2, 0.1, 0.05, 1.5, 2.0, 1.0, -3.0, 0.5 }, u = 0.25, f = 1.5;
    model_output_t out;
    model.output(&model, x, &u, &f, &out);
    assert_float_equal(out.position[0], 0.3, 0);
    assert_float_equal(out.velocity[0], 1.5, 0);
    assert_float_equal(out.effort[0], 0.25, 0);
    assert_true(isnan(out.current[0]));
    assert_int_equal(out.num_strain, 3);
    /* curvature coordinates: a gauge at a node reads its coordinate, eps = (t/2) y''_i */
    assert_float_equal(out.strain[0], 0.5 * p.beam_thickness * 0.8, 1e-15);
    assert_float_equal(out.strain[1], 0.5 * p.beam_thickness * -0.2, 1e-15);
    double v, vd, v2;
    flexarm_deflection(&p, x + 1, 0.5, NULL, NULL, &v2);
    assert_float_equal(out.strain[2], 0.5 * p.beam_thickness * v2, 1e-15);
    flexarm_deflection(&p, x + 1, p.beam_length, &v, NULL, NULL);
    flexarm_deflection(&p, x + 6, p.beam_length, &vd, NULL, NULL);
    assert_int_equal(out.num_aux, FLEXARM_AUX_QF + 4);
    for (int i = 0; i < 4; i++) assert_float_equal(out.aux[FLEXARM_AUX_QF + i], x[1 + i], 0);
    assert_float_equal(out.aux[FLEXARM_AUX_TIP_DEFLECTION], v, 1e-14);
    assert_float_equal(out.aux[FLEXARM_AUX_TIP_VELOCITY], vd, 1e-14);
    assert_int_equal(out.num_force, 1);
    assert_float_equal(out.force[0], 1.5, 0);
    /* y_alpha row: theta_dot + (alpha/L) v_dot(L) */
    double c[10], y = 0;
    flexarm_alpha_output(&p, 0.8, c);
    for (int i = 0; i < 10; i++) y += c[i] * x[i];
    assert_float_equal(y, 1.5 + 0.8 / p.beam_length * vd, 1e-12);

    /* vertical plane: x0 is the static deflection at the initial angle, at rest */
    snprintf(p.plane, sizeof p.plane, "vertical");
    p.initial_angle = M_PI / 2;
    init_ok(&p);
    double qf[FLEXARM_MAX_MODES], tau;
    flexarm_equilibrium(&p, M_PI / 2, qf, &tau);
    assert_float_equal(model.x0[0], M_PI / 2, 0);
    for (int i = 0; i < 4; i++) assert_float_equal(model.x0[1 + i], qf[i], 0);
    for (int i = 5; i < 10; i++) assert_float_equal(model.x0[i], 0, 0);
    flexarm_deflection(&p, qf, p.beam_length, &v, NULL, NULL);
    assert_true(v < -0.01); /* sags: at theta = pi/2 gravity in R1 is (0, -g), along -j1 */
}

static void shipped_config(void **unused)
{
    static flexarm_params_t p;
    size_t n;
    const config_field_t *fields = flexarm_config_fields(&n);
    for (size_t i = 0; i < n; i++) assert_int_equal(strncmp(fields[i].key, "model.", 6), 0);
    memset(&p, 0, sizeof p);
    int rc = test_config_load_section(&p, fields, n, "config/flexarm.yaml", "model", NULL, 0, err);
    if (rc) fail_msg("%s", err);
    flexarm_params_t ref;
    flexarm_default_params(&ref); /* TAB 7.1 */
    assert_float_equal(p.hub_inertia, ref.hub_inertia, 0);
    assert_float_equal(p.hub_friction, ref.hub_friction, 0);
    assert_float_equal(p.beam_length, ref.beam_length, 0);
    assert_float_equal(p.beam_density, ref.beam_density, 0);
    assert_float_equal(p.beam_stiffness, ref.beam_stiffness, 0);
    assert_float_equal(p.beam_damping, ref.beam_damping, 0);
    assert_float_equal(p.beam_thickness, ref.beam_thickness, 0);
    assert_float_equal(p.payload_mass, ref.payload_mass, 0);
    assert_float_equal(p.payload_inertia, ref.payload_inertia, 0);
    assert_float_equal(p.payload_offset, 0, 0);
    assert_string_equal(p.plane, "horizontal");
    assert_string_equal(p.shapes, "cp");
    assert_int_equal(p.modes, 3);
    assert_int_equal(p.gauges, 4); /* one per mode at least, for the alpha law's gauge fit */
    rc = flexarm_init(&model, &p, err);
    if (rc) fail_msg("%s", err);
    assert_int_equal(model.nx, 8);
    /* the shipped model's passivity bound (frictionless definition) */
    assert_float_equal(flexarm_alpha_critical(&p), 0.8804, 1e-3);
    /* an override goes through the table's range check */
    const char *over[] = { "model.modes=9" };
    assert_int_equal(test_config_load_section(&p, fields, n, "config/flexarm.yaml", "model", over, 1, err), -1);
    assert_non_null(strstr(err, "model.modes"));
}

static void rejects_bad_params(void **unused)
{
    flexarm_params_t p;
#define REJECT(stmt, key) \
    do { \
        tab71(&p, "cp", 3, 1); \
        stmt; \
        assert_int_equal(flexarm_init(&model, &p, err), -1); \
        if (!strstr(err, key)) fail_msg("message '%s' does not name %s", err, key); \
    } while (0)
    REJECT(p.hub_inertia = 0, "model.hub.inertia");
    REJECT(p.hub_friction = -1, "model.hub.friction");
    REJECT(p.beam_length = NAN, "model.beam.length");
    REJECT(p.beam_density = -0.6, "model.beam.mass_per_length");
    REJECT(p.beam_stiffness = 0, "model.beam.bending_stiffness");
    REJECT(p.beam_damping = INFINITY, "model.beam.damping");
    REJECT(p.payload_mass = -1, "model.payload.mass");
    REJECT(p.payload_inertia = NAN, "model.payload.inertia");
    REJECT(p.payload_offset = -0.1, "model.payload.offset");
    REJECT(snprintf(p.plane, sizeof p.plane, "sideways"), "model.plane");
    REJECT(snprintf(p.shapes, sizeof p.shapes, "fem"), "model.shapes");
    REJECT(snprintf(p.dynamics, sizeof p.dynamics, "exact"), "model.dynamics");
    REJECT(snprintf(p.mesh, sizeof p.mesh, "random"), "model.mesh");
    REJECT(p.modes = 0, "model.modes");
    REJECT(p.modes = 9, "model.modes");
    REJECT((snprintf(p.shapes, sizeof p.shapes, "cs-c"), p.modes = 1), "model.modes");
    REJECT((p.gauges = 1, p.beam_thickness = 0), "model.beam.thickness");
    REJECT((p.gauges = 2, p.gauge_position[1] = 1.2), "model.gauge2.position");
    REJECT(p.gauges = 9, "model.gauges");
    REJECT((snprintf(p.dynamics, sizeof p.dynamics, "linear"), snprintf(p.plane, sizeof p.plane, "vertical")),
           "model.dynamics");
    REJECT(p.initial_angle = NAN, "model.initial_angle");
#undef REJECT
    /* and the defaults pass */
    tab71(&p, "cp", 3, 1);
    init_ok(&p);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(pinned_frequencies),  cmocka_unit_test(modal_relations),
        cmocka_unit_test(spline_tab52),        cmocka_unit_test(spline_matrices),
        cmocka_unit_test(spline_small_basis),  cmocka_unit_test(static_deflection),
        cmocka_unit_test(alpha_pinned),        cmocka_unit_test(alpha_clamped_payload),
        cmocka_unit_test(alpha_mode_count),    cmocka_unit_test(clamped_payload_mode_count),
        cmocka_unit_test(alpha_friction),      cmocka_unit_test(alpha_splines),
        cmocka_unit_test(energy_conservation), cmocka_unit_test(skew_symmetry),
        cmocka_unit_test(linear_and_jacobian), cmocka_unit_test(outputs_and_gauges),
        cmocka_unit_test(shipped_config),      cmocka_unit_test(rejects_bad_params),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
