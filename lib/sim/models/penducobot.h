/* penducobot.h - the underactuated "penducobot" of Jlassi (2013), Part II §3.1 and Part III
 * §3.2, in a vertical plane (docs/sources.md, comanipulation §3.1).
 *
 * An arm (homogeneous bar, mass m, length L) turns about the motor axis O; the human pushes at
 * its free end P (OP = L u_theta), where the force sensor sits. At A (OA = l u_theta) a passive
 * pivot carries a pendulum: massless rod of length h, point mass mu at its end.
 *   theta: arm angle from the horizontal x axis;  phi: pendulum angle relative to the arm;
 *   alpha = theta + phi + 3 pi/2: the rod's absolute angle from x (3 pi/2: hanging down).
 * In q = (theta, alpha) (Part III matrix form; gravity -g y):
 *   M(q) qdd + C(q, qd) qd + g(q) = U + J(q)^T F_h + W_f,   U = (C_m, 0)
 *   M = [J_t            J_at cos(a - t)]   C = [0                     -J_at ad sin(a - t)]
 *       [J_at cos(a - t) J_a           ]       [J_at td sin(a - t)     0                 ]
 *   g = (gamma_t g cos theta, gamma_a g cos alpha)
 *   J_t = m L^2/3 + mu l^2, J_a = mu h^2, J_at = mu l h, gamma_t = m L/2 + mu l, gamma_a = mu h
 *   W_f = (C_fA + C_fO, -C_fA), viscous: C_fO = -f_O thetadot, C_fA = +f_A phidot
 *   J^T F_h = (L <F_h, v_theta>, 0) = (C_h, 0): only the arm carries P.
 *
 * State x = (theta, alpha, thetadot, alphadot); u = C_m, the motor torque at O (N m,
 * RIG_COMMAND_T_MODE_TORQUE); the pendulum joint is passive. f = (F_x, F_y), the human force at
 * P in the base frame (N). The thesis gives no actuator limits: no saturate().
 * All functions: SI units (rad, rad/s, N m, N, m, kg), caller-owned arrays, no allocation. */
#ifndef HILRIG_MODELS_PENDUCOBOT_H
#define HILRIG_MODELS_PENDUCOBOT_H

#include <stddef.h>
#include "core/config.h"
#include "sim/model.h"

typedef struct {
    double arm_mass;          /* m, kg */
    double arm_length;        /* L = |OP|, m */
    double pivot_distance;    /* l = |OA|, m, at most L: the pendulum hangs on the arm */
    double pendulum_mass;     /* mu, kg, point mass */
    double pendulum_length;   /* h = |AM|, m */
    double arm_friction;      /* f_O, N m s/rad: viscous, frame - arm */
    double pendulum_friction; /* f_A, N m s/rad: viscous, arm - pendulum */
    double gravity;           /* g, m/s^2 */
    double initial_theta;     /* theta at t = 0, rad (at rest) */
    double initial_alpha;     /* alpha at t = 0, rad */
} penducobot_params_t;

enum { PENDUCOBOT_THETA, PENDUCOBOT_ALPHA, PENDUCOBOT_THETA_D, PENDUCOBOT_ALPHA_D, PENDUCOBOT_NX };

/* The thesis' constants (III.3.2): kg m^2 (J_*) and kg m (gamma_*). */
typedef struct {
    double j_theta, j_alpha, j_alpha_theta, gamma_theta, gamma_alpha;
} penducobot_constants_t;

/* The "model.*" keys of a rig file into a penducobot_params_t; N gets the number of fields. */
const config_field_t *penducobot_config_fields(size_t *n);

/* Checks P: every value finite, masses and lengths > 0, friction and gravity >= 0, l <= L,
 * initial angles within +-1000 rad.
 * Returns 0, or -1 with a message naming the parameter by its config key. */
int penducobot_check(const penducobot_params_t *p, char err[ERR_LEN]);

void penducobot_constants(const penducobot_params_t *p, penducobot_constants_t *c);
/* phi = alpha - theta - 3 pi/2, rad: the pendulum's angle on the arm, as its encoder reads. */
double penducobot_phi(const double q[2]);

/* M(q), kg m^2: symmetric, positive definite (det = J_a J_t - J_at^2 cos^2 >= mu h^2 m L^2/3). */
void penducobot_mass_matrix(const penducobot_params_t *p, const double q[2], double mass[2][2]);
/* C(q, qd) of the thesis, kg m^2/s: the Coriolis/centrifugal torques are C qd. */
void penducobot_coriolis(const penducobot_params_t *p, const double q[2], const double qd[2], double c[2][2]);
/* g(q), N m: the torques gravity needs held. */
void penducobot_gravity(const penducobot_params_t *p, const double q[2], double g[2]);
/* W_f(qd), N m: the torques friction applies (on the same side as U). */
void penducobot_friction(const penducobot_params_t *p, const double qd[2], double wf[2]);
/* The motor torque U_0 = gamma_t g cos theta (N m) that holds the arm at THETA with the
 * pendulum hanging (alpha = 3 pi/2, III.3.2.8). */
double penducobot_holding_torque(const penducobot_params_t *p, double theta);

/* P in the base frame, m. */
void penducobot_tip(const penducobot_params_t *p, const double q[2], double x[2]);
/* J(q) = dP/dq, m/rad, row-major; its alpha column is zero. */
void penducobot_tip_jacobian(const penducobot_params_t *p, const double q[2], double j[2][2]);
/* Jdot(q, qd) qd, m/s^2: the acceleration of P at qdd = 0. */
void penducobot_tip_bias_acceleration(const penducobot_params_t *p, const double q[2], const double qd[2], double a[2]);
/* tau_h = J^T F = (C_h, 0), N m, C_h = L <F, v_theta>: the base-frame force F (N) at P. */
void penducobot_human_torque(const penducobot_params_t *p, const double q[2], const double f[2], double tau[2]);
/* The sensor frame (u_theta, v_theta) turns with the arm: base-frame F (N) to sensor
 * components (H_x along OP, H_y normal to it; II.3.1) and back. */
void penducobot_force_to_sensor(const double q[2], const double f[2], double h[2]);
void penducobot_force_from_sensor(const double q[2], const double h[2], double f[2]);

/* qdd (rad/s^2) from q, qd, motor torque U (N m) and the base-frame force F at P (N; NULL:
 * none). */
void penducobot_forward_dynamics(const penducobot_params_t *p, const double q[2], const double qd[2], double u,
                                 const double f[2], double qdd[2]);
/* The generalised torques (N m) that give qdd with force F at P (NULL: none):
 * tau = M qdd + C qd + g - W_f - J^T F. tau[0] is the motor torque C_m; tau[1] is what the
 * passive joint would have to supply: zero exactly when qdd is reachable. */
void penducobot_inverse_dynamics(const penducobot_params_t *p, const double q[2], const double qd[2],
                                 const double qdd[2], const double f[2], double tau[2]);
/* The pendulum's acceleration alphadd (rad/s^2) when the arm has thetadd: the passive row
 * solved for alphadd (the feed-forward's inversion module, III.3.1). Then
 * inverse_dynamics(q, qd, (thetadd, alphadd)) gives the motor torque with tau[1] = 0. */
double penducobot_passive_acceleration(const penducobot_params_t *p, const double q[2], const double qd[2],
                                       double thetadd);
/* Kinetic + potential energy, J (potential zero at O's height). */
double penducobot_energy(const penducobot_params_t *p, const double q[2], const double qd[2]);

/* Fills M for P (kept by pointer: P must outlive M): kind "penducobot", nx 4, nq 2, nu 1,
 * nf 2, joints "theta" "alpha", forces "F_x" "F_y" (base frame, at P), torque actuation of
 * theta, analytic jacobian, no saturate; output: q, qd, effort = (C_m, NaN), current NaN,
 * force = (H_x, H_y) as the end-effector sensor measures it (penducobot_force_to_sensor);
 * x0 = (initial_theta, initial_alpha, 0, 0).
 * Returns 0, or -1 with the penducobot_check() message. */
int penducobot_init(model_t *m, penducobot_params_t *p, char err[ERR_LEN]);

#endif
