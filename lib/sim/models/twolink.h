/* twolink.h - the fully actuated two-link ("two-arm") planar robot of Jlassi (2013), Part II
 * §3.2 and Part III §4.3/§5.3, in a vertical plane, with a point payload at the end effector P
 * where the human pushes (docs/sources.md, comanipulation §3.2).
 *
 * Coordinates are the thesis' ABSOLUTE link angles from the horizontal x axis (II.3.2.140):
 *   q = (q1, q2) = (theta1, theta1 + theta2); gravity is -g y.
 *   M(q) qdd + C(q, qd) qd + g(q) = U + J(q)^T F_h + W_f                  (II.3.2.139, III.1.2.4)
 *   M = [J_a            J_b J_e c21]   C = [0                  -J_b J_e s21 qd2]
 *       [J_b J_e c21    J_g        ]       [J_b J_e s21 qd1     0              ]
 *   g = [J_eps g cos q1, J_b L2 g cos q2],  c21 = cos(q2 - q1), s21 = sin(q2 - q1)
 *   with J_a = (m1/3 + m2 + M) L1^2, J_b = m2/2 + M, J_g = (M + m2/3) L2^2,
 *        J_eps = (m1/2 + m2 + M) L1, J_e = L1 L2                         (III.4.3.9-11)
 *   P = L1 (cos q1, sin q1) + L2 (cos q2, sin q2)
 *
 * U: the thesis' generalised torques on q (its U = [C_m1, C_m2] + human part, II.3.2.141).
 * Motors physically at the joints (C_m2 of link 1 on link 2, reacting on link 1) give
 * U = (tau_j1 - tau_j2, tau_j2); the thesis writes U1 = C_m1 and so does this model.
 * Friction: the thesis names joint torques C_fo1 (frame on link 1) and C_fo2 (link 2 on link 1),
 * W_f = (C_fo1 + C_fo2, -C_fo2) (II.3.2.145), without a law; here they are viscous like the
 * penducobot's, C_fo1 = -f1 theta1dot, C_fo2 = +f2 theta2dot, i.e. W_f = -F qd with
 * F = [f1+f2 -f2; -f2 f2]. The thesis' simulations have none (f1 = f2 = 0).
 *
 * State x = (q1, q2, qd1, qd2); u = U (N m, RIG_COMMAND_T_MODE_TORQUE); f = (F_x, F_y), the
 * human force at P in the base frame (N). The thesis gives no actuator limits: no saturate().
 * All functions: SI units (rad, rad/s, N m, N, m, kg), caller-owned arrays, no allocation. */
#ifndef HILRIG_MODELS_TWOLINK_H
#define HILRIG_MODELS_TWOLINK_H

#include <stddef.h>
#include "core/config.h"
#include "sim/model.h"

typedef struct {
    double link1_mass;      /* m1, kg: homogeneous bar O1-O2 */
    double link1_length;    /* L1, m */
    double link2_mass;      /* m2, kg: homogeneous bar O2-P */
    double link2_length;    /* L2, m */
    double payload_mass;    /* M, kg: point mass at P */
    double joint1_friction; /* f1, N m s/rad: viscous, frame - link 1 */
    double joint2_friction; /* f2, N m s/rad: viscous, link 1 - link 2 */
    double gravity;         /* g, m/s^2 */
    double initial_q1;      /* q1 at t = 0, rad (at rest) */
    double initial_q2;      /* q2 at t = 0, rad */
} twolink_params_t;

enum { TWOLINK_Q1, TWOLINK_Q2, TWOLINK_QD1, TWOLINK_QD2, TWOLINK_NX };

/* The thesis' compact constants (III.4.3.9-11): kg m^2, kg, kg m^2, kg m, m^2. */
typedef struct {
    double j_alpha, j_beta, j_gamma, j_epsilon, j_eta;
} twolink_constants_t;

/* The "model.*" keys of a rig file into a twolink_params_t; N gets the number of fields. */
const config_field_t *twolink_config_fields(size_t *n);

/* Checks P: every value finite, masses and lengths > 0 (payload >= 0), friction and gravity
 * >= 0, initial angles within +-1000 rad. Returns 0, or -1 with a message naming the parameter by its config key. */
int twolink_check(const twolink_params_t *p, char err[ERR_LEN]);

void twolink_constants(const twolink_params_t *p, twolink_constants_t *c);

/* M(q), kg m^2: symmetric, positive definite (det >= L1^2 L2^2 (M m1/3 + m1 m2/9 + m2 M/3
 * + m2^2/12), III.5.3.43). */
void twolink_mass_matrix(const twolink_params_t *p, const double q[2], double mass[2][2]);
/* C(q, qd) of the thesis, kg m^2/s: the Coriolis/centrifugal torques are C qd. */
void twolink_coriolis(const twolink_params_t *p, const double q[2], const double qd[2], double c[2][2]);
/* g(q), N m: the torques gravity needs held. */
void twolink_gravity(const twolink_params_t *p, const double q[2], double g[2]);
/* W_f(qd), N m: the torques friction applies (on the same side as U). */
void twolink_friction(const twolink_params_t *p, const double qd[2], double wf[2]);

/* P in the base frame, m. */
void twolink_tip(const twolink_params_t *p, const double q[2], double x[2]);
/* J(q) = dP/dq, m/rad, row-major; det J = L1 L2 sin(q2 - q1). */
void twolink_tip_jacobian(const twolink_params_t *p, const double q[2], double j[2][2]);
/* Jdot(q, qd) qd, m/s^2: the acceleration of P at qdd = 0 (Pdd = J qdd + Jdot qd). */
void twolink_tip_bias_acceleration(const twolink_params_t *p, const double q[2], const double qd[2], double a[2]);
/* tau_h = J^T F, N m: the joint torques of the base-frame force F (N) at P. */
void twolink_human_torque(const twolink_params_t *p, const double q[2], const double f[2], double tau[2]);
/* The end-effector sensor's frame (u, v) turns with link 2: u along O2->P, v normal to it.
 * Base-frame force F (N) to sensor components (H_x, H_y) and back (II.3.2.141). */
void twolink_force_to_sensor(const double q[2], const double f[2], double h[2]);
void twolink_force_from_sensor(const double q[2], const double h[2], double f[2]);

/* qdd (rad/s^2) from q, qd, U (N m) and the base-frame force F at P (N; NULL: none). */
void twolink_forward_dynamics(const twolink_params_t *p, const double q[2], const double qd[2], const double u[2],
                              const double f[2], double qdd[2]);
/* U (N m) that gives qdd with force F at P (NULL: none): M qdd + C qd + g - W_f - J^T F. */
void twolink_inverse_dynamics(const twolink_params_t *p, const double q[2], const double qd[2], const double qdd[2],
                              const double f[2], double u[2]);
/* Kinetic + potential energy, J (potential zero with both links horizontal). */
double twolink_energy(const twolink_params_t *p, const double q[2], const double qd[2]);

/* Fills M for P (kept by pointer: P must outlive M): kind "twolink", nx 4, nq 2, nu 2, nf 2,
 * joints "q1" "q2" (absolute link angles), forces "F_x" "F_y" (base frame, at P), torque
 * actuation, analytic jacobian, no saturate; output: q, qd, effort = U, current NaN,
 * force = (H_x, H_y) as the end-effector sensor measures it (twolink_force_to_sensor);
 * x0 = (initial_q1, initial_q2, 0, 0).
 * Returns 0, or -1 with the twolink_check() message. */
int twolink_init(model_t *m, twolink_params_t *p, char err[ERR_LEN]);

#endif
