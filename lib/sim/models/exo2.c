#include "sim/models/exo2.h"
#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include "rig_command_t.h"
#include "sim/models/arm2.h"

/* x = A^-1 b is arm2_solve (Cramer): A is positive definite here (exo2_init checks B1, B2 > 0),
 * so the determinant never vanishes and Cramer's rule is exact enough. (The 2-D array parameters
 * are not const: C11 does not convert double (*)[2] to const double (*)[2] implicitly.) */

static void mul2(double a[2][2], const double v[2], double out[2])
{
    double o0 = a[0][0] * v[0] + a[0][1] * v[1];
    double o1 = a[1][0] * v[0] + a[1][1] * v[1];
    out[0] = o0;
    out[1] = o1;
}

/* m2 l1 lambda2: the only coupling between the two bodies */
static double coupling(const exo2_params_t *p) { return p->m2 * p->l1 * p->lambda2; }

void exo2_mass_matrix(const exo2_params_t *p, const double q[2], double a[2][2])
{
    double k = coupling(p) * cos(q[1]);
    double a22 = p->b2 + p->m2 * p->lambda2 * p->lambda2;
    a[0][0] = p->b1 + p->m1 * p->lambda1 * p->lambda1 + p->m2 * p->l1 * p->l1 + a22 + 2 * k;
    a[0][1] = a[1][0] = a22 + k;
    a[1][1] = a22;
}

void exo2_coriolis(const exo2_params_t *p, const double q[2], const double qd[2], double h[2])
{
    /* the seed's m2 l1 lambda2 (gd^2 - (gd + dd)^2) sin d and m2 lambda2 l1 gd^2 sin d */
    double s = coupling(p) * sin(q[1]);
    h[0] = -s * (2 * qd[0] * qd[1] + qd[1] * qd[1]);
    h[1] = s * qd[0] * qd[0];
}

void exo2_gravity(const exo2_params_t *p, const double q[2], double c[2])
{
    double s12 = p->m2 * p->g * p->lambda2 * sin(q[0] + q[1]);
    c[0] = (p->m1 * p->lambda1 + p->m2 * p->l1) * p->g * sin(q[0]) + s12;
    c[1] = s12;
}

void exo2_force_matrix(const exo2_params_t *p, const double q[2], double qm[2][2])
{
    double c1 = cos(q[0]), s1 = sin(q[0]), c12 = cos(q[0] + q[1]), s12 = sin(q[0] + q[1]);
    qm[0][0] = -(p->l1 * c1 + p->l2 * c12);
    qm[0][1] = p->l1 * s1 + p->l2 * s12;
    qm[1][0] = -p->l2 * c12;
    qm[1][1] = p->l2 * s12;
}

/* B qd + C + Q F: every torque but the inertial one */
static void bias(const exo2_params_t *p, const double q[2], const double qd[2], const double f[2], double b[2])
{
    double h[2], c[2], qm[2][2], qf[2];
    exo2_coriolis(p, q, qd, h);
    exo2_gravity(p, q, c);
    exo2_force_matrix(p, q, qm);
    mul2(qm, f, qf);
    b[0] = h[0] + c[0] + qf[0];
    b[1] = h[1] + c[1] + qf[1];
}

void exo2_inverse(const exo2_params_t *p, const double q[2], const double qd[2], const double qdd[2], const double f[2],
                  double torque[2])
{
    double a[2][2], aq[2], b[2];
    exo2_mass_matrix(p, q, a);
    mul2(a, qdd, aq);
    bias(p, q, qd, f, b);
    torque[0] = aq[0] + b[0];
    torque[1] = aq[1] + b[1];
}

void exo2_forward(const exo2_params_t *p, const double q[2], const double qd[2], const double torque[2],
                  const double f[2], double qdd[2])
{
    double a[2][2], b[2], r[2];
    exo2_mass_matrix(p, q, a);
    bias(p, q, qd, f, b);
    r[0] = torque[0] - b[0];
    r[1] = torque[1] - b[1];
    arm2_solve(a, r, qdd);
}

void exo2_force_gain(const exo2_params_t *p, const double q[2], double mm[2][2])
{
    double a[2][2], qm[2][2];
    exo2_mass_matrix(p, q, a);
    exo2_force_matrix(p, q, qm);
    for (int j = 0; j < 2; j++) {
        double col[2] = { -qm[0][j], -qm[1][j] }, x[2];
        arm2_solve(a, col, x);
        mm[0][j] = x[0];
        mm[1][j] = x[1];
    }
}

/* dA/dq_k: A depends on delta only */
static void mass_matrix_dq(const exo2_params_t *p, const double q[2], int k, double da[2][2])
{
    double s = k == 1 ? -coupling(p) * sin(q[1]) : 0;
    da[0][0] = 2 * s;
    da[0][1] = da[1][0] = s;
    da[1][1] = 0;
}

/* dQ/dq_k */
static void force_matrix_dq(const exo2_params_t *p, const double q[2], int k, double dq[2][2])
{
    double c12 = cos(q[0] + q[1]), s12 = sin(q[0] + q[1]);
    double l1 = k == 0 ? p->l1 : 0; /* the arm terms move with gamma only */
    dq[0][0] = l1 * sin(q[0]) + p->l2 * s12;
    dq[0][1] = l1 * cos(q[0]) + p->l2 * c12;
    dq[1][0] = p->l2 * s12;
    dq[1][1] = p->l2 * c12;
}

/* Analytic, not differenced: with N = -A^-1 Q F, A dN/dq_k = -(dA/dq_k N + dQ/dq_k F), so each
 * column costs one 2x2 solve and there is no step size to choose. N has no qd in it (the inner
 * loop cancels B qd exactly), hence Bt = 0 and Gt = I. */
void exo2_linearise(const exo2_params_t *p, const double q0[2], const double f0[2], exo2_linear_t *lin)
{
    double a[2][2], mm[2][2], n0[2];
    exo2_mass_matrix(p, q0, a);
    exo2_force_gain(p, q0, mm);
    mul2(mm, f0, n0);
    for (int k = 0; k < 2; k++) {
        double da[2][2], dq[2][2], dan[2], dqf[2], r[2], col[2];
        mass_matrix_dq(p, q0, k, da);
        force_matrix_dq(p, q0, k, dq);
        mul2(da, n0, dan);
        mul2(dq, f0, dqf);
        r[0] = -(dan[0] + dqf[0]);
        r[1] = -(dan[1] + dqf[1]);
        arm2_solve(a, r, col);
        lin->at[0][k] = col[0];
        lin->at[1][k] = col[1];
    }
    for (int r = 0; r < 2; r++)
        for (int c = 0; c < 2; c++) {
            lin->bt[r][c] = 0;
            lin->gt[r][c] = r == c;
            lin->ht[r][c] = mm[r][c];
        }
    lin->u0[0] = -n0[0];
    lin->u0[1] = -n0[1];
}

/* A qdd = C_a - b(q, qd, F) gives A d(qdd)/dx_k = -(db/dx_k + dA/dx_k qdd). */
void exo2_state_jacobian(const exo2_params_t *p, const double x[EXO2_NX], const double u[2], const double f[2],
                         double a[EXO2_NX][EXO2_NX])
{
    const double *q = x, *qd = x + 2;
    double am[2][2], qdd[2];
    exo2_mass_matrix(p, q, am);
    exo2_forward(p, q, qd, u, f, qdd);

    double k = coupling(p), s = k * sin(q[1]), c = k * cos(q[1]);
    double w = qd[1] * (2 * qd[0] + qd[1]); /* 2 gd dd + dd^2 */
    double g12 = p->m2 * p->g * p->lambda2 * cos(q[0] + q[1]);
    double g1 = (p->m1 * p->lambda1 + p->m2 * p->l1) * p->g * cos(q[0]);
    /* db/dx, columns gamma, delta, gamma_dot, delta_dot */
    double db[2][EXO2_NX] = {
        { g1 + g12, -c * w + g12, -2 * s * qd[1], -2 * s * (qd[0] + qd[1]) },
        { g12, c * qd[0] * qd[0] + g12, 2 * s * qd[0], 0 },
    };
    for (int j = 0; j < 2; j++) {
        double dq[2][2], dqf[2];
        force_matrix_dq(p, q, j, dq);
        mul2(dq, f, dqf);
        db[0][j] += dqf[0];
        db[1][j] += dqf[1];
    }
    for (int j = 0; j < EXO2_NX; j++) {
        double r[2] = { -db[0][j], -db[1][j] }, col[2];
        if (j < 2) {
            double da[2][2], daq[2];
            mass_matrix_dq(p, q, j, da);
            mul2(da, qdd, daq);
            r[0] -= daq[0];
            r[1] -= daq[1];
        }
        arm2_solve(am, r, col);
        a[0][j] = j == EXO2_GAMMA_DOT;
        a[1][j] = j == EXO2_DELTA_DOT;
        a[2][j] = col[0];
        a[3][j] = col[1];
    }
}

double exo2_clamp_torque(const exo2_params_t *p, double c)
{
    if (c > p->transient_torque) return p->transient_torque;
    if (c < -p->transient_torque) return -p->transient_torque;
    return c;
}

#define NUM(key, member, lo, hi, dflt) CONFIG_FIELD_DOUBLE(exo2_params_t, key, member, lo, hi, dflt)
#define POS DBL_MIN /* strictly positive */
/* the rows of one segment: the arm (1) and the forearm (2) take the same keys and ranges */
#define SEGMENT(name, i) \
    NUM("model." name ".length", l##i, POS, 10, NULL), NUM("model." name ".mass", m##i, POS, 1e3, NULL), \
        NUM("model." name ".center_of_mass", lambda##i, -10, 10, NULL), \
        NUM("model." name ".inertia.x", a##i, 0, 1e3, NULL), NUM("model." name ".inertia.y", b##i, POS, 1e3, NULL), \
        NUM("model." name ".inertia.z", d##i, 0, 1e3, NULL)
static const config_field_t fields[] = {
    SEGMENT("arm", 1),
    SEGMENT("forearm", 2),
    NUM("model.gravity", g, 0, 100, NULL),
    NUM("model.actuator.transient_torque", transient_torque, POS, 1e6, NULL),
    NUM("model.actuator.continuous_torque", continuous_torque, POS, 1e6, NULL),
    NUM("model.initial.gamma", initial_gamma, -1e3, 1e3, "0"),
    NUM("model.initial.delta", initial_delta, -1e3, 1e3, "0"),
    NUM("model.operating_force.x_f", operating_force[0], -1e4, 1e4, NULL),
    NUM("model.operating_force.z_f", operating_force[1], -1e4, 1e4, NULL),
};

const config_field_t *exo2_config_fields(size_t *n)
{
    *n = sizeof fields / sizeof fields[0];
    return fields;
}

static void derivative(const model_t *m, const double *x, const double *u, const double *f, double *dx)
{
    double qdd[2];
    exo2_forward(m->params, x, x + 2, u, f, qdd);
    dx[EXO2_GAMMA] = x[EXO2_GAMMA_DOT];
    dx[EXO2_DELTA] = x[EXO2_DELTA_DOT];
    dx[EXO2_GAMMA_DOT] = qdd[0];
    dx[EXO2_DELTA_DOT] = qdd[1];
}

static void jacobian(const model_t *m, const double *x, const double *u, const double *f, double *a)
{
    exo2_state_jacobian(m->params, x, u, f, (double(*)[EXO2_NX])a);
}

static void saturate(const model_t *m, const double *u_in, double *u_out)
{
    u_out[0] = exo2_clamp_torque(m->params, u_in[0]);
    u_out[1] = exo2_clamp_torque(m->params, u_in[1]);
}

/* The 50 N m limit is a steady-state (thermal) one: exceeding it for a transient is allowed, so
 * a boolean "exceeded now" would flag every acceleration. The model reports ratios instead and
 * leaves the time window to the monitor: the applied torque over the limit (average or RMS it),
 * and the static torque C(q) + Q(q) F over the limit (> 1: this posture under this force cannot
 * be held, whatever the controller does; seed Q2, Q3). */
static void output(const model_t *m, const double *x, const double *u, const double *f, model_output_t *out)
{
    const exo2_params_t *p = m->params;
    double hold[2], c[2], qm[2][2], qf[2];
    exo2_gravity(p, x, c);
    exo2_force_matrix(p, x, qm);
    mul2(qm, f, qf);
    hold[0] = c[0] + qf[0];
    hold[1] = c[1] + qf[1];
    for (int i = 0; i < EXO2_NQ; i++) {
        double torque = exo2_clamp_torque(p, u[i]); /* idempotent if u is already saturated */
        out->position[i] = x[EXO2_GAMMA + i];
        out->velocity[i] = x[EXO2_GAMMA_DOT + i];
        out->effort[i] = torque;
        out->current[i] = NAN; /* motors not modelled: ideal torque source */
        out->force[i] = f[i];  /* ideal force sensor at B, R0 components */
        out->aux[EXO2_AUX_CONTINUOUS_C1 + i] = fabs(torque) / p->continuous_torque;
        out->aux[EXO2_AUX_HOLDING_C1 + i] = fabs(hold[i]) / p->continuous_torque;
    }
    out->num_strain = 0;
    out->num_force = 2;
    out->num_aux = EXO2_NAUX;
}

/* the config ranges hold for a loaded file; a caller may fill the struct itself */
#define REQUIRE(ok, key, value, why) \
    do { \
        if (!(ok)) { \
            snprintf(err, ERR_LEN, "exo2: %s = %g: %s", key, value, why); \
            return -1; \
        } \
    } while (0)

/* rig-modal: the seed's Q6 linearisation at the initial posture and the operating force. */
static void print2(FILE *out, const char *name, const double a[2][2])
{
    fprintf(out, ",\"%s\":[[%.10g,%.10g],[%.10g,%.10g]]", name, a[0][0], a[0][1], a[1][0], a[1][1]);
}

static void modal_json(const model_t *m, FILE *out)
{
    const exo2_params_t *p = m->params;
    double q0[2] = { p->initial_gamma, p->initial_delta };
    exo2_linear_t lin;
    exo2_linearise(p, q0, p->operating_force, &lin);
    fprintf(out, ",\"operating_point\":{\"q0\":[%.10g,%.10g],\"F0\":[%.10g,%.10g]}", q0[0], q0[1],
            p->operating_force[0], p->operating_force[1]);
    print2(out, "A_tilde", lin.at);
    print2(out, "B_tilde", lin.bt);
    print2(out, "G_tilde", lin.gt);
    print2(out, "H_tilde", lin.ht);
    fprintf(out, ",\"U0\":[%.10g,%.10g]", lin.u0[0], lin.u0[1]);
}

int exo2_init(model_t *m, exo2_params_t *p, char err[ERR_LEN])
{
    REQUIRE(p->l1 > 0 && p->l1 <= 10, "model.arm.length", p->l1, "must be in (0, 10] m");
    REQUIRE(p->m1 > 0 && p->m1 <= 1e3, "model.arm.mass", p->m1, "must be in (0, 1000] kg");
    REQUIRE(fabs(p->lambda1) <= p->l1, "model.arm.center_of_mass", p->lambda1, "must lie within the arm length");
    REQUIRE(p->a1 >= 0 && p->a1 <= 1e3, "model.arm.inertia.x", p->a1, "must be in [0, 1000] kg m^2");
    /* B1, B2 > 0 keep A positive definite at every q (both bodies then store energy) */
    REQUIRE(p->b1 > 0 && p->b1 <= 1e3, "model.arm.inertia.y", p->b1, "must be in (0, 1000] kg m^2");
    REQUIRE(p->d1 >= 0 && p->d1 <= 1e3, "model.arm.inertia.z", p->d1, "must be in [0, 1000] kg m^2");
    REQUIRE(p->l2 > 0 && p->l2 <= 10, "model.forearm.length", p->l2, "must be in (0, 10] m");
    REQUIRE(p->m2 > 0 && p->m2 <= 1e3, "model.forearm.mass", p->m2, "must be in (0, 1000] kg");
    REQUIRE(fabs(p->lambda2) <= p->l2, "model.forearm.center_of_mass", p->lambda2,
            "must lie within the forearm length");
    REQUIRE(p->a2 >= 0 && p->a2 <= 1e3, "model.forearm.inertia.x", p->a2, "must be in [0, 1000] kg m^2");
    REQUIRE(p->b2 > 0 && p->b2 <= 1e3, "model.forearm.inertia.y", p->b2, "must be in (0, 1000] kg m^2");
    REQUIRE(p->d2 >= 0 && p->d2 <= 1e3, "model.forearm.inertia.z", p->d2, "must be in [0, 1000] kg m^2");
    REQUIRE(p->g >= 0 && p->g <= 100, "model.gravity", p->g, "must be in [0, 100] m/s^2");
    REQUIRE(p->transient_torque > 0 && p->transient_torque <= 1e6, "model.actuator.transient_torque",
            p->transient_torque, "must be in (0, 1e6] N m");
    REQUIRE(p->continuous_torque > 0 && p->continuous_torque <= p->transient_torque, "model.actuator.continuous_torque",
            p->continuous_torque, "must be in (0, transient_torque] N m");
    REQUIRE(isfinite(p->initial_gamma), "model.initial.gamma", p->initial_gamma, "must be finite");
    REQUIRE(isfinite(p->initial_delta), "model.initial.delta", p->initial_delta, "must be finite");

    *m = (model_t){
        .kind = "exo2",
        .nx = EXO2_NX,
        .nq = EXO2_NQ,
        .nu = 2,
        .nf = 2,
        .joint_name = { "gamma", "delta" },
        .force_name = { "X_F", "Z_F" },
        .aux_name = { "continuous_ratio_C1", "continuous_ratio_C2", "holding_ratio_C1", "holding_ratio_C2" },
        .actuation = RIG_COMMAND_T_MODE_TORQUE,
        .params = p,
        .derivative = derivative,
        .jacobian = jacobian,
        .saturate = saturate,
        .output = output,
        .modal_json = modal_json,
    };
    m->x0[EXO2_GAMMA] = p->initial_gamma;
    m->x0[EXO2_DELTA] = p->initial_delta;
    return 0;
}
