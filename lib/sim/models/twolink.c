#include "sim/models/twolink.h"
#include <float.h>
#include <math.h>
#include <stdio.h>
#include "sim/models/arm2.h"

#define OFF(member) offsetof(twolink_params_t, member)
#define NUM(key, member, lo, hi) \
    { \
        key, CONFIG_DOUBLE, OFF(member), 0, lo, hi, NULL \
    }
#define POS DBL_MIN /* strictly positive */

/* No fallbacks: every value is either the thesis' or a stated assumption in the rig file. */
static const config_field_t fields[] = {
    NUM("model.link1.mass", link1_mass, POS, 1e6),
    NUM("model.link1.length", link1_length, POS, 1e3),
    NUM("model.link2.mass", link2_mass, POS, 1e6),
    NUM("model.link2.length", link2_length, POS, 1e3),
    NUM("model.payload.mass", payload_mass, 0, 1e6),
    NUM("model.joint1.viscous_friction", joint1_friction, 0, 1e9),
    NUM("model.joint2.viscous_friction", joint2_friction, 0, 1e9),
    NUM("model.gravity", gravity, 0, 100),
    NUM("model.initial.q1", initial_q1, -1e3, 1e3),
    NUM("model.initial.q2", initial_q2, -1e3, 1e3),
};

const config_field_t *twolink_config_fields(size_t *n)
{
    *n = sizeof fields / sizeof fields[0];
    return fields;
}

int twolink_check(const twolink_params_t *p, char err[ERR_LEN])
{
    /* the same bounds as the config table, for params filled by hand */
    if (arm2_check_fields(fields, sizeof fields / sizeof fields[0], p, err)) return -1;
    return 0;
}

void twolink_constants(const twolink_params_t *p, twolink_constants_t *c)
{
    double m1 = p->link1_mass, m2 = p->link2_mass, mp = p->payload_mass;
    double l1 = p->link1_length, l2 = p->link2_length;
    c->j_alpha = (m1 / 3 + m2 + mp) * l1 * l1;
    c->j_beta = m2 / 2 + mp;
    c->j_gamma = (mp + m2 / 3) * l2 * l2;
    c->j_epsilon = (m1 / 2 + m2 + mp) * l1;
    c->j_eta = l1 * l2;
}

void twolink_mass_matrix(const twolink_params_t *p, const double q[2], double mass[2][2])
{
    twolink_constants_t c;
    twolink_constants(p, &c);
    arm2_mass_matrix(c.j_alpha, c.j_gamma, c.j_beta * c.j_eta, q, mass);
}

void twolink_coriolis(const twolink_params_t *p, const double q[2], const double qd[2], double c[2][2])
{
    arm2_coriolis((p->link2_mass / 2 + p->payload_mass) * p->link1_length * p->link2_length, q, qd, c);
}

void twolink_gravity(const twolink_params_t *p, const double q[2], double g[2])
{
    twolink_constants_t c;
    twolink_constants(p, &c);
    g[0] = c.j_epsilon * p->gravity * cos(q[0]);
    g[1] = c.j_beta * p->link2_length * p->gravity * cos(q[1]);
}

void twolink_friction(const twolink_params_t *p, const double qd[2], double wf[2])
{
    /* viscous at the joints, on the joint (relative) rates theta1dot = qd1, theta2dot = qd2 - qd1 */
    arm2_friction(p->joint1_friction, p->joint2_friction, qd, wf);
}

void twolink_tip(const twolink_params_t *p, const double q[2], double x[2])
{
    x[0] = p->link1_length * cos(q[0]) + p->link2_length * cos(q[1]);
    x[1] = p->link1_length * sin(q[0]) + p->link2_length * sin(q[1]);
}

void twolink_tip_jacobian(const twolink_params_t *p, const double q[2], double j[2][2])
{
    j[0][0] = -p->link1_length * sin(q[0]);
    j[0][1] = -p->link2_length * sin(q[1]);
    j[1][0] = p->link1_length * cos(q[0]);
    j[1][1] = p->link2_length * cos(q[1]);
}

void twolink_tip_bias_acceleration(const twolink_params_t *p, const double q[2], const double qd[2], double a[2])
{
    /* centripetal: each link's contribution is -L w^2 along the link */
    double w1 = qd[0] * qd[0], w2 = qd[1] * qd[1];
    a[0] = -p->link1_length * w1 * cos(q[0]) - p->link2_length * w2 * cos(q[1]);
    a[1] = -p->link1_length * w1 * sin(q[0]) - p->link2_length * w2 * sin(q[1]);
}

void twolink_human_torque(const twolink_params_t *p, const double q[2], const double f[2], double tau[2])
{
    double j[2][2];
    twolink_tip_jacobian(p, q, j);
    tau[0] = j[0][0] * f[0] + j[1][0] * f[1];
    tau[1] = j[0][1] * f[0] + j[1][1] * f[1];
}

void twolink_force_to_sensor(const double q[2], const double f[2], double h[2]) { arm2_to_frame(q[1], f, h); }

void twolink_force_from_sensor(const double q[2], const double h[2], double f[2]) { arm2_from_frame(q[1], h, f); }

/* The right-hand side r = U + J^T F + W_f - C qd - g, so that M qdd = r. */
static void generalised_force(const twolink_params_t *p, const double q[2], const double qd[2], const double u[2],
                              const double f[2], double r[2])
{
    double c[2][2], g[2], wf[2], th[2] = { 0, 0 };
    twolink_coriolis(p, q, qd, c);
    twolink_gravity(p, q, g);
    twolink_friction(p, qd, wf);
    if (f) twolink_human_torque(p, q, f, th);
    arm2_right_hand_side(u, th, wf, c, qd, g, r);
}

/* x = M^-1 b for a 2 x 2 positive-definite M (Cramer: det > 0 is guaranteed by twolink_check) */
void twolink_forward_dynamics(const twolink_params_t *p, const double q[2], const double qd[2], const double u[2],
                              const double f[2], double qdd[2])
{
    double mass[2][2], r[2];
    twolink_mass_matrix(p, q, mass);
    generalised_force(p, q, qd, u, f, r);
    arm2_solve(mass, r, qdd);
}

void twolink_inverse_dynamics(const twolink_params_t *p, const double q[2], const double qd[2], const double qdd[2],
                              const double f[2], double u[2])
{
    /* r(U = 0) = M qdd - U  =>  U = M qdd - r(0) */
    double mass[2][2], r0[2], zero[2] = { 0, 0 };
    twolink_mass_matrix(p, q, mass);
    generalised_force(p, q, qd, zero, f, r0);
    arm2_torques(mass, qdd, r0, u);
}

double twolink_energy(const twolink_params_t *p, const double q[2], const double qd[2])
{
    double mass[2][2];
    twolink_constants_t c;
    twolink_mass_matrix(p, q, mass);
    twolink_constants(p, &c);
    double kinetic = arm2_kinetic_energy(mass, qd);
    double potential = p->gravity * (c.j_epsilon * sin(q[0]) + c.j_beta * p->link2_length * sin(q[1]));
    return kinetic + potential;
}

/* --- model_t ------------------------------------------------------------------------------ */

static void derivative(const model_t *m, const double *x, const double *u, const double *f, double *dx)
{
    dx[TWOLINK_Q1] = x[TWOLINK_QD1];
    dx[TWOLINK_Q2] = x[TWOLINK_QD2];
    twolink_forward_dynamics(m->params, &x[TWOLINK_Q1], &x[TWOLINK_QD1], u, f, &dx[TWOLINK_QD1]);
}

/* d(dx)/dx, row-major 4 x 4. With M qdd = r(q, qd): d qdd = M^-1 (dr - dM qdd), where
 * dM/dq1 = -dM/dq2 = [0 k s; k s 0] (k = J_b J_e, s = sin(q2 - q1)). */
static void jacobian(const model_t *m, const double *x, const double *u, const double *f, double *a)
{
    const twolink_params_t *p = m->params;
    const double *q = &x[TWOLINK_Q1], *qd = &x[TWOLINK_QD1];
    twolink_constants_t c;
    twolink_constants(p, &c);
    double mass[2][2], qdd[2];
    twolink_mass_matrix(p, q, mass);
    twolink_forward_dynamics(p, q, qd, u, f, qdd);
    arm2_terms_t t = { c.j_beta * c.j_eta,
                       { c.j_epsilon, c.j_beta * p->link2_length },
                       { p->link1_length, p->link2_length },
                       { p->joint1_friction, p->joint2_friction },
                       p->gravity };
    arm2_jacobian(&t, mass, qdd, q, qd, f, a);
}

static void output(const model_t *m, const double *x, const double *u, const double *f, model_output_t *out)
{
    (void)m;                            /* everything comes from x, u and f */
    arm2_output(x, f, TWOLINK_Q2, out); /* the sensor frame turns with link 2 */
    for (int i = 0; i < 2; i++) out->effort[i] = u[i];
}

int twolink_init(model_t *m, twolink_params_t *p, char err[ERR_LEN])
{
    if (twolink_check(p, err)) return -1;
    _Static_assert(TWOLINK_NX == 4, "arm2_model's layout");
    arm2_model(m, "twolink", 2, "q1", "q2", p); /* the thesis gives no torque limits: no saturate */
    m->derivative = derivative;
    m->jacobian = jacobian;
    m->output = output;
    m->x0[TWOLINK_Q1] = p->initial_q1; /* at rest: the thesis' runs start still */
    m->x0[TWOLINK_Q2] = p->initial_q2;
    return 0;
}
