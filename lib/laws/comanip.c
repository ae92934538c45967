#include "laws/comanip.h"
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "laws/law.h"
#include "sim/linalg.h"

#define POS DBL_MIN /* strictly positive */
#define BIG 1e12

/* ---- the designs (init only: linalg_solve allocates) ---------------------------------------- */

#define MAXN 16 /* the Lyapunov equation's unknowns */

static bool all_finite(const double *v, int n)
{
    for (int i = 0; i < n; i++)
        if (!isfinite(v[i])) return false;
    return true;
}

static double clamp(double u, double limit, long *count)
{
    if (u > limit) {
        (*count)++;
        return limit;
    }
    if (u < -limit) {
        (*count)++;
        return -limit;
    }
    return u;
}

/* The config table's ranges over the numeric fields of a params struct. */
static int check_fields(const void *p, const config_field_t *fields, size_t n, char err[ERR_LEN])
{
    for (size_t i = 0; i < n; i++) {
        if (fields[i].type != CONFIG_DOUBLE) continue;
        double v = *(const double *)((const char *)p + fields[i].offset);
        if (!isfinite(v) || v < fields[i].min || v > fields[i].max) {
            snprintf(err, ERR_LEN, "%s = %g: must be in %s%g, %g]", fields[i].key, v, fields[i].min == POS ? "(" : "[",
                     fields[i].min == POS ? 0 : fields[i].min, fields[i].max);
            return -1;
        }
    }
    return 0;
}

/* ---- two-link ---------------------------------------------------------------------------- */

#define TL(member) offsetof(comanip_twolink_params_t, member)

static const config_field_t twolink_fields[] = {
    RTTG_CONFIG_FIELDS(TL(rttg)),
    { "law.comanip.kp", CONFIG_DOUBLE, TL(kp), 0, 0, 1e8, "400" },
    { "law.comanip.kv", CONFIG_DOUBLE, TL(kv), 0, 0, 1e5, "40" },
    { "law.comanip.torque_limit", CONFIG_DOUBLE, TL(torque_limit), 0, POS, BIG, "2000" },
    { "law.comanip.min_elbow_sin", CONFIG_DOUBLE, TL(min_elbow_sin), 0, 1e-3, 0.9, "0.05" },
};

const config_field_t *comanip_twolink_config_fields(size_t *n)
{
    *n = sizeof twolink_fields / sizeof twolink_fields[0];
    return twolink_fields;
}

static double unwrap_near(double a, double near) { return a + 2 * M_PI * round((near - a) / (2 * M_PI)); }

int comanip_twolink_ik(const twolink_params_t *m, double elbow, double min_sin, const double x[2], const double xd[2],
                       const double xdd[2], const double q_near[2], double q[2], double qd[2], double qdd[2])
{
    double l1 = m->link1_length, l2 = m->link2_length;
    double c = (x[0] * x[0] + x[1] * x[1] - l1 * l1 - l2 * l2) / (2 * l1 * l2);
    if (!(c * c <= 1 - min_sin * min_sin)) return -1; /* also catches NaN */
    double s = (elbow < 0 ? -1 : 1) * sqrt(1 - c * c);
    double q1 = atan2(x[1], x[0]) - atan2(l2 * s, l1 + l2 * c);
    double q2 = q1 + atan2(s, c);
    double qq[2] = { unwrap_near(q1, q_near[0]), unwrap_near(q2, q_near[1]) };
    if (q) q[0] = qq[0], q[1] = qq[1];
    if (!xd) return 0;
    double j[2][2];
    twolink_tip_jacobian(m, qq, j);
    double det = j[0][0] * j[1][1] - j[0][1] * j[1][0]; /* L1 L2 sin(q2 - q1), >= L1 L2 min_sin */
    double v[2] = { (j[1][1] * xd[0] - j[0][1] * xd[1]) / det, (j[0][0] * xd[1] - j[1][0] * xd[0]) / det };
    if (qd) qd[0] = v[0], qd[1] = v[1];
    if (!xdd || !qdd) return 0;
    double bias[2];
    twolink_tip_bias_acceleration(m, qq, v, bias);
    double r[2] = { xdd[0] - bias[0], xdd[1] - bias[1] };
    qdd[0] = (j[1][1] * r[0] - j[0][1] * r[1]) / det;
    qdd[1] = (j[0][0] * r[1] - j[1][0] * r[0]) / det;
    return 0;
}

int comanip_twolink_init(comanip_twolink_t *c, const comanip_twolink_params_t *p, const twolink_params_t *model,
                         char err[ERR_LEN])
{
    if (check_fields(p, twolink_fields, sizeof twolink_fields / sizeof twolink_fields[0], err) ||
        twolink_check(model, err))
        return -1;
    memset(c, 0, sizeof *c);
    c->model = model;
    c->p = *p;
    c->p.rttg.radius = 0; /* planar: the tip moves along the force */
    if (rttg_init(&c->rttg, &c->p.rttg, err)) return -1;
    double q0[2] = { model->initial_q1, model->initial_q2 };
    if (comanip_twolink_reset(c, q0)) {
        snprintf(err, ERR_LEN,
                 "model.initial.q1, q2 = %g, %g: |sin(q2 - q1)| below "
                 "law.comanip.min_elbow_sin = %g (too close to singular to start)",
                 q0[0], q0[1], p->min_elbow_sin);
        return -1;
    }
    return 0;
}

int comanip_twolink_reset(comanip_twolink_t *c, const double q[2])
{
    if (!all_finite(q, 2) || !(fabs(sin(q[1] - q[0])) >= c->p.min_elbow_sin)) return -1;
    c->elbow = sin(q[1] - q[0]) < 0 ? -1 : 1;
    double x[2];
    twolink_tip(c->model, q, x);
    rttg_reset(&c->rttg, x);
    for (int i = 0; i < 2; i++) {
        c->q_d[i] = q[i];
        c->qd_d[i] = c->qdd_d[i] = 0;
    }
    c->holding = false;
    return 0;
}

int comanip_twolink_step(comanip_twolink_t *c, int64_t dt_us, const double q[2], const double qd[2], const double f[2],
                         double u[2])
{
    const twolink_params_t *m = c->model;
    bool measured = all_finite(q, 2) && all_finite(qd, 2), forced = all_finite(f, 2);
    rttg_out_t o;
    int rc = rttg_step(&c->rttg, dt_us, f, &o);
    double qn[2], qdn[2], qddn[2];
    if (comanip_twolink_ik(m, c->elbow, c->p.min_elbow_sin, o.x, o.v, o.a, c->q_d, qn, qdn, qddn) == 0) {
        for (int i = 0; i < 2; i++) {
            c->q_d[i] = qn[i];
            c->qd_d[i] = qdn[i];
            c->qdd_d[i] = qddn[i];
        }
        c->holding = false;
    } else { /* the workspace limit: hold the last reachable reference, stop the generator */
        double xh[2];
        twolink_tip(m, c->q_d, xh);
        rttg_hold(&c->rttg, xh);
        for (int i = 0; i < 2; i++) c->qd_d[i] = c->qdd_d[i] = 0;
        c->holding = true;
        c->workspace_holds++;
    }
    double tau[2];
    if (measured) {
        double v[2];
        for (int i = 0; i < 2; i++) v[i] = c->qdd_d[i] + c->p.kv * (c->qd_d[i] - qd[i]) + c->p.kp * (c->q_d[i] - q[i]);
        twolink_inverse_dynamics(m, q, qd, v, forced ? f : NULL, tau);
    } else { /* no measurement: the feed-forward of the reference alone */
        twolink_inverse_dynamics(m, c->q_d, c->qd_d, c->qdd_d, forced ? f : NULL, tau);
    }
    for (int i = 0; i < 2; i++) u[i] = c->u[i] = clamp(tau[i], c->p.torque_limit, &c->saturated);
    if (!measured || !forced || rc) {
        c->bad_inputs++;
        return -1;
    }
    return 0;
}

/* ---- penducobot: design ------------------------------------------------------------------ */

void comanip_penducobot_linearise(const penducobot_params_t *m, double theta0, double a[4][4], double b[4])
{
    /* the model's own analytic Jacobian (its model_t keeps a pointer: a local copy) */
    penducobot_params_t copy = *m;
    model_t model;
    char err[ERR_LEN];
    double flat[16];
    double x[4] = { theta0, 1.5 * M_PI, 0, 0 }, u = penducobot_holding_torque(m, theta0);
    double f[2] = { 0, 0 };
    if (penducobot_init(&model, &copy, err) == 0) {
        model.jacobian(&model, x, &u, f, flat);
    } else {
        for (int i = 0; i < 16; i++) flat[i] = NAN;
    }
    for (int r = 0; r < 4; r++)
        for (int col = 0; col < 4; col++) a[r][col] = flat[r * 4 + col];
    double mass[2][2], q[2] = { theta0, 1.5 * M_PI };
    penducobot_mass_matrix(m, q, mass);
    double det = mass[0][0] * mass[1][1] - mass[0][1] * mass[1][0];
    b[0] = b[1] = 0;
    b[2] = mass[1][1] / det; /* M^-1 (1, 0) */
    b[3] = -mass[1][0] / det;
}

int comanip_place_poles(const double a[4][4], const double b[4], const double poles[4], double k[4])
{
    /* Ackermann: u = -K_a z places eig(A - B K_a) at the roots of phi, K_a = e4^T C^-1 phi(A),
     * C = [B, AB, A^2B, A^3B]. Controllability is judged on the scaled pair (A / s, B / |B|),
     * s = max |A_ij|, whose C~ = C diag(1 / (|B| s^k)) has columns of natural size 1: rounding
     * noise in an uncontrollable direction stays ~1e-16 there, below the 1e-10 pivot bound. */
    double s = 0, nb = 0;
    for (int i = 0; i < 4; i++) {
        nb = fmax(nb, fabs(b[i]));
        for (int j = 0; j < 4; j++) s = fmax(s, fabs(a[i][j]));
    }
    if (!(s > 0 && nb > 0) || !isfinite(s) || !isfinite(nb)) return -1;
    double cols[4][4], m[16], e4[4] = { 0, 0, 0, 1 }, w[4];
    for (int i = 0; i < 4; i++) cols[0][i] = b[i] / nb;
    for (int j = 1; j < 4; j++)
        for (int i = 0; i < 4; i++) {
            double acc = 0;
            for (int l = 0; l < 4; l++) acc += a[i][l] / s * cols[j - 1][l];
            cols[j][i] = acc;
        }
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) m[i * 4 + j] = cols[i][j]; /* C~^T: row i = (A / s)^i B / |B| */
    if (linalg_solve(4, 4, m, e4, w)) return -1;
    double row[4]; /* e4^T C^-1 = e4^T C~^-1 / (|B| s^3) */
    for (int j = 0; j < 4; j++) row[j] = w[j] / (nb * s * s * s);
    for (int p = 0; p < 4; p++) { /* row <- row (A - p I) */
        double next[4];
        for (int j = 0; j < 4; j++) {
            double acc = -poles[p] * row[j];
            for (int l = 0; l < 4; l++) acc += row[l] * a[l][j];
            next[j] = acc;
        }
        memcpy(row, next, sizeof row);
    }
    for (int j = 0; j < 4; j++) k[j] = -row[j]; /* U = +K z */
    return all_finite(k, 4) ? 0 : -1;
}

bool comanip_hurwitz(const double a[4][4], const double b[4], const double k[4])
{
    double acl[4][4], mk[4][4], c[5] = { 1, 0, 0, 0, 0 };
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) {
            acl[i][j] = a[i][j] + b[i] * k[j];
            mk[i][j] = i == j;
        }
    /* Faddeev-LeVerrier: det(sI - A) = s^4 + c1 s^3 + c2 s^2 + c3 s + c4 */
    for (int n = 1; n <= 4; n++) {
        double am[4][4], tr = 0;
        for (int i = 0; i < 4; i++)
            for (int j = 0; j < 4; j++) {
                double s = 0;
                for (int l = 0; l < 4; l++) s += acl[i][l] * mk[l][j];
                am[i][j] = s;
            }
        for (int i = 0; i < 4; i++) tr += am[i][i];
        c[n] = -tr / n;
        for (int i = 0; i < 4; i++)
            for (int j = 0; j < 4; j++) mk[i][j] = am[i][j] + (i == j ? c[n] : 0);
    }
    for (int i = 1; i <= 4; i++)
        if (!(c[i] > 0)) return false;
    return c[1] * c[2] > c[3] && c[1] * c[2] * c[3] > c[3] * c[3] + c[1] * c[1] * c[4];
}

int comanip_lqr(const double a[4][4], const double b[4], const double q[4][4], double r, const double k0[4],
                double k[4])
{
    /* Newton-Kleinman in the u = -G z convention: (A - B G)^T P + P (A - B G) = -(Q + G^T R G),
     * G <- R^-1 B^T P; every iterate stabilising when G0 is, quadratic convergence near P. */
    if (!(r > 0)) return -1;
    double g[4];
    for (int i = 0; i < 4; i++) g[i] = -k0[i];
    for (int it = 0; it < 200; it++) {
        double acl[4][4], lhs[MAXN * MAXN], rhs[MAXN], p[MAXN];
        for (int i = 0; i < 4; i++)
            for (int j = 0; j < 4; j++) acl[i][j] = a[i][j] - b[i] * g[j];
        /* unknown P[k][l] at k * 4 + l; equation (i, j): sum_k acl[k][i] P[k][j] + sum_l P[i][l] acl[l][j] */
        memset(lhs, 0, sizeof lhs);
        for (int i = 0; i < 4; i++)
            for (int j = 0; j < 4; j++) {
                int row = i * 4 + j;
                for (int kk = 0; kk < 4; kk++) lhs[row * 16 + kk * 4 + j] += acl[kk][i];
                for (int l = 0; l < 4; l++) lhs[row * 16 + i * 4 + l] += acl[l][j];
                rhs[row] = -(q[i][j] + r * g[i] * g[j]);
            }
        if (linalg_solve(16, 16, lhs, rhs, p)) return -1;
        double gn[4], change = 0, size = 0;
        for (int j = 0; j < 4; j++) {
            double s = 0;
            for (int i = 0; i < 4; i++) s += b[i] * 0.5 * (p[i * 4 + j] + p[j * 4 + i]);
            gn[j] = s / r;
        }
        for (int j = 0; j < 4; j++) {
            change = fmax(change, fabs(gn[j] - g[j]));
            size = fmax(size, fabs(gn[j]));
            g[j] = gn[j];
        }
        if (change <= 1e-11 * size) {
            for (int j = 0; j < 4; j++) k[j] = -g[j];
            return comanip_hurwitz(a, b, k) ? 0 : -1;
        }
    }
    return -1;
}

/* ---- penducobot: the law ----------------------------------------------------------------- */

#define PC(member) offsetof(comanip_penducobot_params_t, member)
#define PNUM(key, member, lo, hi, dflt) \
    { \
        key, CONFIG_DOUBLE, PC(member), 0, lo, hi, dflt \
    }

static const config_field_t penducobot_fields[] = {
    RTTG_CONFIG_FIELDS(PC(rttg)),
    { "law.comanip.design", CONFIG_STRING, PC(design), sizeof(((comanip_penducobot_params_t *)0)->design), 0, 0,
      "poles" },
    PNUM("law.comanip.pole1", poles[0], -1e4, -1e-6, "-2"),
    PNUM("law.comanip.pole2", poles[1], -1e4, -1e-6, "-8"),
    PNUM("law.comanip.pole3", poles[2], -1e4, -1e-6, "-8.5"),
    PNUM("law.comanip.pole4", poles[3], -1e4, -1e-6, "-20"),
    PNUM("law.comanip.k1", gains[0], -BIG, BIG, "0"),
    PNUM("law.comanip.k2", gains[1], -BIG, BIG, "0"),
    PNUM("law.comanip.k3", gains[2], -BIG, BIG, "0"),
    PNUM("law.comanip.k4", gains[3], -BIG, BIG, "0"),
    PNUM("law.comanip.lqr.q1", lqr_q[0], 0, BIG, "1e4"),
    PNUM("law.comanip.lqr.q2", lqr_q[1], 0, BIG, "1e-6"),
    PNUM("law.comanip.lqr.q3", lqr_q[2], 0, BIG, "1e-3"),
    PNUM("law.comanip.lqr.q4", lqr_q[3], 0, BIG, "1e-3"),
    PNUM("law.comanip.lqr.r", lqr_r, 1e-15, BIG, "1e-9"),
    PNUM("law.comanip.torque_limit", torque_limit, POS, BIG, "2000"),
    { "law.comanip.feedforward_midpoint", CONFIG_BOOL, PC(feedforward_midpoint), 0, 0, 0, "true" },
};

const config_field_t *comanip_penducobot_config_fields(size_t *n)
{
    *n = sizeof penducobot_fields / sizeof penducobot_fields[0];
    return penducobot_fields;
}

static int design(comanip_penducobot_t *c, char err[ERR_LEN])
{
    const comanip_penducobot_params_t *p = &c->p;
    double kpp[4];
    int placed = comanip_place_poles(c->a, c->b, p->poles, kpp);
    if (!strcmp(p->design, "poles")) {
        if (placed) {
            snprintf(err, ERR_LEN,
                     "law.comanip.design = poles: the linearisation at "
                     "model.initial.theta = %g is not controllable",
                     c->theta0);
            return -1;
        }
        memcpy(c->k, kpp, sizeof c->k);
    } else if (!strcmp(p->design, "lqr")) {
        /* the cost is on w = T z = (theta~, theta~', phi~, phi~'): Q_z = T^T diag(q) T */
        static const double t[4][4] = { { 1, 0, 0, 0 }, { 0, 0, 1, 0 }, { -1, 1, 0, 0 }, { 0, 0, -1, 1 } };
        double qz[4][4];
        for (int i = 0; i < 4; i++)
            for (int j = 0; j < 4; j++) {
                double s = 0;
                for (int l = 0; l < 4; l++) s += t[l][i] * p->lqr_q[l] * t[l][j];
                qz[i][j] = s;
            }
        if (placed || comanip_lqr(c->a, c->b, qz, p->lqr_r, kpp, c->k)) {
            snprintf(err, ERR_LEN,
                     "law.comanip.design = lqr: no LQ solution from "
                     "law.comanip.lqr.q1..q4, law.comanip.lqr.r at model.initial.theta = %g",
                     c->theta0);
            return -1;
        }
    } else if (!strcmp(p->design, "gains")) {
        memcpy(c->k, p->gains, sizeof c->k);
    } else {
        snprintf(err, ERR_LEN, "law.comanip.design = %s: unknown (poles, lqr or gains)", p->design);
        return -1;
    }
    if (!comanip_hurwitz(c->a, c->b, c->k)) {
        snprintf(err, ERR_LEN,
                 "law.comanip.k1..k4 = %g, %g, %g, %g (design %s): A + B K is "
                 "not Hurwitz at model.initial.theta = %g",
                 c->k[0], c->k[1], c->k[2], c->k[3], p->design, c->theta0);
        return -1;
    }
    return 0;
}

int comanip_penducobot_init(comanip_penducobot_t *c, const comanip_penducobot_params_t *p,
                            const penducobot_params_t *model, char err[ERR_LEN])
{
    if (check_fields(p, penducobot_fields, sizeof penducobot_fields / sizeof penducobot_fields[0], err) ||
        penducobot_check(model, err))
        return -1;
    if (!memchr(p->design, 0, sizeof p->design)) {
        snprintf(err, ERR_LEN, "law.comanip.design: not a terminated string");
        return -1;
    }
    memset(c, 0, sizeof *c);
    c->model = model;
    c->p = *p;
    c->p.rttg.radius = model->arm_length; /* the profile is on theta: |P'| = L |theta'| */
    if (rttg_init(&c->rttg, &c->p.rttg, err)) return -1;
    c->theta0 = model->initial_theta;
    comanip_penducobot_linearise(model, c->theta0, c->a, c->b);
    if (design(c, err)) return -1;
    double alpha0 = 1.5 * M_PI + 2 * M_PI * round((model->initial_alpha - 1.5 * M_PI) / (2 * M_PI));
    comanip_penducobot_reset(c, model->initial_theta, alpha0);
    return 0;
}

void comanip_penducobot_reset(comanip_penducobot_t *c, double theta_d0, double alpha_d0)
{
    double x0[2] = { theta_d0, 0 };
    rttg_reset(&c->rttg, x0);
    c->alpha_d = alpha_d0;
    c->alphad_d = 0;
    c->q_d[0] = theta_d0;
    c->q_d[1] = alpha_d0;
    c->qd_d[0] = c->qd_d[1] = c->qdd_d[0] = c->qdd_d[1] = 0;
    c->u_ff = c->c_h = c->u_fb = c->u = 0;
}

/* alpha_d'' of the inversion module at AHEAD seconds after the last RTTG sample, pendulum Y */
static void inversion_rate(const comanip_penducobot_t *c, double ahead, const double y[2], double dy[2])
{
    rttg_out_t o;
    rttg_sample(&c->rttg, ahead, &o);
    double q[2] = { o.x[0], y[0] }, qd[2] = { o.v[0], y[1] };
    dy[0] = y[1];
    dy[1] = penducobot_passive_acceleration(c->model, q, qd, o.a[0]);
}

/* One RK4 step of H seconds of the inversion module from Y at AHEAD after the last sample. */
static void inversion_rk4(const comanip_penducobot_t *c, double ahead, double h, double y[2])
{
    double k1[2], k2[2], k3[2], k4[2], t[2];
    inversion_rate(c, ahead, y, k1);
    for (int i = 0; i < 2; i++) t[i] = y[i] + h / 2 * k1[i];
    inversion_rate(c, ahead + h / 2, t, k2);
    for (int i = 0; i < 2; i++) t[i] = y[i] + h / 2 * k2[i];
    inversion_rate(c, ahead + h / 2, t, k3);
    for (int i = 0; i < 2; i++) t[i] = y[i] + h * k3[i];
    inversion_rate(c, ahead + h, t, k4);
    for (int i = 0; i < 2; i++) y[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
}

/* U_d: the actuated row of the inverse dynamics on the reference (q, qd, thetadd), tau[1] = 0 */
static double feedforward(const penducobot_params_t *m, const double q[2], const double qd[2], double thetadd)
{
    double qdd[2] = { thetadd, penducobot_passive_acceleration(m, q, qd, thetadd) }, tau[2];
    penducobot_inverse_dynamics(m, q, qd, qdd, NULL, tau);
    return tau[0];
}

void comanip_penducobot_reference(const comanip_penducobot_t *c, double ahead_s, double q_d[2], double qd_d[2],
                                  double qdd_d[2], double *u_d)
{
    double y[2] = { c->alpha_d, c->alphad_d };
    if (ahead_s > 0) inversion_rk4(c, 0, ahead_s, y);
    rttg_out_t o;
    rttg_sample(&c->rttg, ahead_s, &o);
    double q[2] = { o.x[0], y[0] }, qd[2] = { o.v[0], y[1] };
    double qdd[2] = { o.a[0], penducobot_passive_acceleration(c->model, q, qd, o.a[0]) };
    if (q_d) q_d[0] = q[0], q_d[1] = q[1];
    if (qd_d) qd_d[0] = qd[0], qd_d[1] = qd[1];
    if (qdd_d) qdd_d[0] = qdd[0], qdd_d[1] = qdd[1];
    if (u_d) *u_d = feedforward(c->model, q, qd, qdd[0]);
}

int comanip_penducobot_step(comanip_penducobot_t *c, int64_t dt_us, const double q[2], const double qd[2],
                            const double f[2], double *u)
{
    const penducobot_params_t *m = c->model;
    bool measured = all_finite(q, 2) && all_finite(qd, 2), forced = all_finite(f, 2);
    double dt = dt_us > 0 ? (double)dt_us / 1e6 : 0;

    /* 1. the inversion module over the tick that ends now, on the segment that held over it */
    double y[2] = { c->alpha_d, c->alphad_d };
    if (dt > 0) inversion_rk4(c, 0, dt, y);
    c->alpha_d = y[0];
    c->alphad_d = y[1];

    /* 2. the generator, on the signed normal force at the measured arm angle */
    double theta = measured ? q[0] : c->q_d[0];
    double fn = forced ? -sin(theta) * f[0] + cos(theta) * f[1] : NAN;
    rttg_out_t o;
    int rc = rttg_step_signed(&c->rttg, dt_us, fn, &o);
    c->q_d[0] = o.x[0];
    c->q_d[1] = c->alpha_d;
    c->qd_d[0] = o.v[0];
    c->qd_d[1] = c->alphad_d;
    c->qdd_d[0] = o.a[0];
    c->qdd_d[1] = penducobot_passive_acceleration(m, c->q_d, c->qd_d, o.a[0]);

    /* 3. feed-forward, at the middle of the tick the command will be held over */
    if (c->p.feedforward_midpoint && dt > 0) {
        comanip_penducobot_reference(c, dt / 2, NULL, NULL, NULL, &c->u_ff);
    } else {
        c->u_ff = feedforward(m, c->q_d, c->qd_d, c->qdd_d[0]);
    }

    /* 4. the human torque, compensated where it acts */
    double th[2] = { 0, 0 }, qh[2] = { theta, measured ? q[1] : c->q_d[1] };
    if (forced) penducobot_human_torque(m, qh, f, th);
    c->c_h = th[0];

    /* 5. state feedback U = +K z */
    c->u_fb = 0;
    if (measured) {
        double z[4] = { q[0] - c->q_d[0], remainder(q[1] - c->q_d[1], 2 * M_PI), qd[0] - c->qd_d[0],
                        qd[1] - c->qd_d[1] };
        for (int i = 0; i < 4; i++) c->u_fb += c->k[i] * z[i];
    }
    *u = c->u = clamp(c->u_ff - c->c_h + c->u_fb, c->p.torque_limit, &c->saturated);
    if (!measured || !forced || rc) {
        c->bad_inputs++;
        return -1;
    }
    return 0;
}

/* ---- the controller's view (law.h): comanip on each of its two rigs --------------------------- */

static int comanip_twolink_law_init(law_t *law, const rig_config_t *cfg, char err[ERR_LEN])
{
    size_t n;
    comanip_twolink_params_t p = { 0 }; /* fields outside the table (speed_limit) stay 0 */
    const config_field_t *fields = comanip_twolink_config_fields(&n);
    if (config_load_section(&cfg->doc, law->ops->sections, &p, fields, n, err)) return -1;
    if (comanip_twolink_init(law->state, &p, &cfg->model.p.twolink, err)) return err_wrap(err, "%s", cfg->doc.path);
    return 0;
}

static int comanip_penducobot_law_init(law_t *law, const rig_config_t *cfg, char err[ERR_LEN])
{
    size_t n;
    comanip_penducobot_params_t p = { 0 };
    const config_field_t *fields = comanip_penducobot_config_fields(&n);
    if (config_load_section(&cfg->doc, law->ops->sections, &p, fields, n, err)) return -1;
    if (comanip_penducobot_init(law->state, &p, &cfg->model.p.penducobot, err))
        return err_wrap(err, "%s", cfg->doc.path);
    return 0;
}

static void comanip_twolink_law_enable(law_t *law, const msg_state_t *s, double *hold)
{
    comanip_twolink_reset(law->state, s->position);
}

static void comanip_penducobot_law_enable(law_t *law, const msg_state_t *s, double *hold)
{
    double a = s->position[1]; /* the pendulum's reference: hanging, on its nearest turn */
    comanip_penducobot_reset(law->state, s->position[0],
                             3 * M_PI / 2 + 2 * M_PI * round((a - 3 * M_PI / 2) / (2 * M_PI)));
}

static int comanip_twolink_law_step(law_t *law, int64_t dt_us, const msg_state_t *s, const double *q_ref,
                                    const double *qd_ref, const double *qdd_ref, double *u)
{
    double f[2]; /* the sensor turns with the last link: the law wants the base frame */
    twolink_force_from_sensor(s->position, s->force, f);
    return comanip_twolink_step(law->state, dt_us, s->position, s->velocity, f, u);
}

static int comanip_penducobot_law_step(law_t *law, int64_t dt_us, const msg_state_t *s, const double *q_ref,
                                       const double *qd_ref, const double *qdd_ref, double *u)
{
    double f[2];
    penducobot_force_from_sensor(s->position, s->force, f);
    return comanip_penducobot_step(law->state, dt_us, s->position, s->velocity, f, &u[0]);
}

/* The RTTG's view, for RIG_STATUS. */
static void rttg_values(const rttg_t *r, long saturated, double *value)
{
    double v[6] = { (double)r->out.phase, r->out.speed,      (double)r->rises,
                    (double)r->falls,     (double)saturated, (double)r->violations };
    memcpy(value, v, sizeof v);
}

static void comanip_twolink_law_status(const law_t *law, double *value)
{
    const comanip_twolink_t *c = law->state;
    rttg_values(&c->rttg, c->saturated, value);
}

static void comanip_penducobot_law_status(const law_t *law, double *value)
{
    const comanip_penducobot_t *c = law->state;
    rttg_values(&c->rttg, c->saturated, value);
}

static const char *const comanip_values[] = { "phase", "speed", "rises", "falls", "saturated", "speed_violations" };
const law_ops_t comanip_twolink_law_ops = {
    /* the RTTG feeding the rig's co-manipulation law */
    .name = "comanip",
    .model = "twolink",
    .sections = "law.rttg,law.comanip",
    .state_size = sizeof(comanip_twolink_t),
    .num_values = 6,
    .value_name = comanip_values,
    .init = comanip_twolink_law_init,
    .enable = comanip_twolink_law_enable,
    .step = comanip_twolink_law_step,
    .status = comanip_twolink_law_status,
};
const law_ops_t comanip_penducobot_law_ops = {
    .name = "comanip",
    .model = "penducobot",
    .sections = "law.rttg,law.comanip",
    .state_size = sizeof(comanip_penducobot_t),
    .num_values = 6,
    .value_name = comanip_values,
    .init = comanip_penducobot_law_init,
    .enable = comanip_penducobot_law_enable,
    .step = comanip_penducobot_law_step,
    .status = comanip_penducobot_law_status,
};
