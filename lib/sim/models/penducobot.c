#include "sim/models/penducobot.h"
#include <float.h>
#include <math.h>
#include <stdio.h>
#include "sim/models/arm2.h"

#define OFF(member) offsetof(penducobot_params_t, member)
#define NUM(key, member, lo, hi) \
    { \
        key, CONFIG_DOUBLE, OFF(member), 0, lo, hi, NULL \
    }
#define POS DBL_MIN /* strictly positive */

/* No fallbacks: every value is either the thesis' or a stated assumption in the rig file. */
static const config_field_t fields[] = {
    NUM("model.arm.mass", arm_mass, POS, 1e6),
    NUM("model.arm.length", arm_length, POS, 1e3),
    NUM("model.arm.viscous_friction", arm_friction, 0, 1e9),
    NUM("model.pendulum.pivot_distance", pivot_distance, POS, 1e3),
    NUM("model.pendulum.mass", pendulum_mass, POS, 1e6),
    NUM("model.pendulum.length", pendulum_length, POS, 1e3),
    NUM("model.pendulum.viscous_friction", pendulum_friction, 0, 1e9),
    NUM("model.gravity", gravity, 0, 100),
    NUM("model.initial.theta", initial_theta, -1e3, 1e3),
    NUM("model.initial.alpha", initial_alpha, -1e3, 1e3),
};

const config_field_t *penducobot_config_fields(size_t *n)
{
    *n = sizeof fields / sizeof fields[0];
    return fields;
}

int penducobot_check(const penducobot_params_t *p, char err[ERR_LEN])
{
    /* the same bounds as the config table, for params filled by hand */
    if (arm2_check_fields(fields, sizeof fields / sizeof fields[0], p, err)) return -1;
    if (p->pivot_distance > p->arm_length) {
        snprintf(err, ERR_LEN,
                 "model.pendulum.pivot_distance = %g: must be at most "
                 "model.arm.length = %g (the pivot A is on the arm)",
                 p->pivot_distance, p->arm_length);
        return -1;
    }
    return 0;
}

void penducobot_constants(const penducobot_params_t *p, penducobot_constants_t *c)
{
    double m = p->arm_mass, len = p->arm_length, l = p->pivot_distance;
    double mu = p->pendulum_mass, h = p->pendulum_length;
    c->j_theta = m * len * len / 3 + mu * l * l;
    c->j_alpha = mu * h * h;
    c->j_alpha_theta = mu * l * h;
    c->gamma_theta = m * len / 2 + mu * l;
    c->gamma_alpha = mu * h;
}

double penducobot_phi(const double q[2]) { return q[1] - q[0] - 1.5 * M_PI; }

void penducobot_mass_matrix(const penducobot_params_t *p, const double q[2], double mass[2][2])
{
    penducobot_constants_t c;
    penducobot_constants(p, &c);
    arm2_mass_matrix(c.j_theta, c.j_alpha, c.j_alpha_theta, q, mass);
}

void penducobot_coriolis(const penducobot_params_t *p, const double q[2], const double qd[2], double c[2][2])
{
    arm2_coriolis(p->pendulum_mass * p->pivot_distance * p->pendulum_length, q, qd, c);
}

void penducobot_gravity(const penducobot_params_t *p, const double q[2], double g[2])
{
    penducobot_constants_t c;
    penducobot_constants(p, &c);
    g[0] = c.gamma_theta * p->gravity * cos(q[0]);
    g[1] = c.gamma_alpha * p->gravity * cos(q[1]);
}

void penducobot_friction(const penducobot_params_t *p, const double qd[2], double wf[2])
{
    /* the sign convention that reproduces the thesis' printed A33..A44 (digest §3.1); the
     * pendulum's friction acts on phidot = alphadot - thetadot */
    arm2_friction(p->arm_friction, p->pendulum_friction, qd, wf);
}

double penducobot_holding_torque(const penducobot_params_t *p, double theta)
{
    double q[2] = { theta, 1.5 * M_PI }, g[2];
    penducobot_gravity(p, q, g);
    return g[0];
}

void penducobot_tip(const penducobot_params_t *p, const double q[2], double x[2])
{
    x[0] = p->arm_length * cos(q[0]);
    x[1] = p->arm_length * sin(q[0]);
}

void penducobot_tip_jacobian(const penducobot_params_t *p, const double q[2], double j[2][2])
{
    j[0][0] = -p->arm_length * sin(q[0]);
    j[0][1] = 0;
    j[1][0] = p->arm_length * cos(q[0]);
    j[1][1] = 0;
}

void penducobot_tip_bias_acceleration(const penducobot_params_t *p, const double q[2], const double qd[2], double a[2])
{
    double w2 = qd[0] * qd[0]; /* centripetal, towards O */
    a[0] = -p->arm_length * w2 * cos(q[0]);
    a[1] = -p->arm_length * w2 * sin(q[0]);
}

void penducobot_human_torque(const penducobot_params_t *p, const double q[2], const double f[2], double tau[2])
{
    /* C_h = L <F, v_theta>, the normal component only (digest §8.9: not L |F|) */
    tau[0] = p->arm_length * (-sin(q[0]) * f[0] + cos(q[0]) * f[1]);
    tau[1] = 0;
}

void penducobot_force_to_sensor(const double q[2], const double f[2], double h[2]) { arm2_to_frame(q[0], f, h); }

void penducobot_force_from_sensor(const double q[2], const double h[2], double f[2]) { arm2_from_frame(q[0], h, f); }

/* The right-hand side r = U + J^T F + W_f - C qd - g with U = (u, 0), so that M qdd = r. */
static void generalised_force(const penducobot_params_t *p, const double q[2], const double qd[2], double u,
                              const double f[2], double r[2])
{
    double c[2][2], g[2], wf[2], th[2] = { 0, 0 }, torques[2] = { u, 0 };
    penducobot_coriolis(p, q, qd, c);
    penducobot_gravity(p, q, g);
    penducobot_friction(p, qd, wf);
    if (f) penducobot_human_torque(p, q, f, th);
    arm2_right_hand_side(torques, th, wf, c, qd, g, r);
}

/* x = M^-1 b for a 2 x 2 positive-definite M (Cramer: det > 0 is guaranteed by the check) */
void penducobot_forward_dynamics(const penducobot_params_t *p, const double q[2], const double qd[2], double u,
                                 const double f[2], double qdd[2])
{
    double mass[2][2], r[2];
    penducobot_mass_matrix(p, q, mass);
    generalised_force(p, q, qd, u, f, r);
    arm2_solve(mass, r, qdd);
}

void penducobot_inverse_dynamics(const penducobot_params_t *p, const double q[2], const double qd[2],
                                 const double qdd[2], const double f[2], double tau[2])
{
    double mass[2][2], r0[2];
    penducobot_mass_matrix(p, q, mass);
    generalised_force(p, q, qd, 0, f, r0);
    arm2_torques(mass, qdd, r0, tau);
}

double penducobot_passive_acceleration(const penducobot_params_t *p, const double q[2], const double qd[2],
                                       double thetadd)
{
    /* passive row: M21 thetadd + M22 alphadd = r2 (no input, no human torque on alpha) */
    double mass[2][2], r[2];
    penducobot_mass_matrix(p, q, mass);
    generalised_force(p, q, qd, 0, NULL, r);
    return (r[1] - mass[1][0] * thetadd) / mass[1][1];
}

double penducobot_energy(const penducobot_params_t *p, const double q[2], const double qd[2])
{
    double mass[2][2];
    penducobot_constants_t c;
    penducobot_mass_matrix(p, q, mass);
    penducobot_constants(p, &c);
    double kinetic = arm2_kinetic_energy(mass, qd);
    double potential = p->gravity * (c.gamma_theta * sin(q[0]) + c.gamma_alpha * sin(q[1]));
    return kinetic + potential;
}

/* --- model_t ------------------------------------------------------------------------------ */

static void derivative(const model_t *m, const double *x, const double *u, const double *f, double *dx)
{
    dx[PENDUCOBOT_THETA] = x[PENDUCOBOT_THETA_D];
    dx[PENDUCOBOT_ALPHA] = x[PENDUCOBOT_ALPHA_D];
    penducobot_forward_dynamics(m->params, &x[PENDUCOBOT_THETA], &x[PENDUCOBOT_THETA_D], u[0], f,
                                &dx[PENDUCOBOT_THETA_D]);
}

/* d(dx)/dx, row-major 4 x 4. With M qdd = r(q, qd): d qdd = M^-1 (dr - dM qdd), where
 * dM/dtheta = -dM/dalpha = [0 k s; k s 0] (k = J_at, s = sin(alpha - theta)). */
static void jacobian(const model_t *m, const double *x, const double *u, const double *f, double *a)
{
    const penducobot_params_t *p = m->params;
    const double *q = &x[PENDUCOBOT_THETA], *qd = &x[PENDUCOBOT_THETA_D];
    penducobot_constants_t c;
    penducobot_constants(p, &c);
    double mass[2][2], qdd[2];
    penducobot_mass_matrix(p, q, mass);
    penducobot_forward_dynamics(p, q, qd, u[0], f, qdd);
    /* the human force acts on theta only (tau_h = (C_h, 0)) */
    arm2_terms_t t = { c.j_alpha_theta,
                       { c.gamma_theta, c.gamma_alpha },
                       { p->arm_length, 0 },
                       { p->arm_friction, p->pendulum_friction },
                       p->gravity };
    arm2_jacobian(&t, mass, qdd, q, qd, f, a);
}

static void output(const model_t *m, const double *x, const double *u, const double *f, model_output_t *out)
{
    (void)m;                                  /* everything comes from x, u and f */
    arm2_output(x, f, PENDUCOBOT_THETA, out); /* the sensor frame turns with the arm */
    out->effort[0] = u[0];
    out->effort[1] = NAN; /* the pendulum joint is passive */
}

int penducobot_init(model_t *m, penducobot_params_t *p, char err[ERR_LEN])
{
    if (penducobot_check(p, err)) return -1;
    _Static_assert(PENDUCOBOT_NX == 4, "arm2_model's layout");
    arm2_model(m, "penducobot", 1, "theta", "alpha", p); /* the thesis gives no torque limits: no saturate */
    m->derivative = derivative;
    m->jacobian = jacobian;
    m->output = output;
    m->x0[PENDUCOBOT_THETA] = p->initial_theta; /* at rest: the thesis' runs start still */
    m->x0[PENDUCOBOT_ALPHA] = p->initial_alpha;
    return 0;
}
