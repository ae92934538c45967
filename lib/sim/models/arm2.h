/* arm2.h - what the two-joint arms (twolink, penducobot) share: their mass matrix has the form
 * [[a, k cos(q2 - q1)], [k cos(q2 - q1), b]], their Coriolis matrix [[0, -k' qd2], [k' qd1, 0]]
 * (k' = k sin(q2 - q1)), viscous friction at the two joints, the same right-hand side
 * r = U + tau_h + W_f - C qd - g of M qdd = r, the same state layout (q1, q2, qd1, qd2) and an
 * end-effector sensor frame turned by one joint angle. So both solve a 2x2 system and build the
 * state Jacobian of (q, qd) the same way. The 2x2 solve serves the exoskeleton (exo2.c) too. */
#ifndef HILRIG_ARM2_H
#define HILRIG_ARM2_H

#include <stddef.h>
#include "core/config.h"
#include "sim/model.h"

/* The config table's bounds, for params filled by hand: each of the N CONFIG_DOUBLE FIELDS of
 * PARAMS finite and in [min, max]. Returns 0, or -1 with "KEY = VALUE: must be in [min, max]". */
int arm2_check_fields(const config_field_t *fields, size_t n, const void *params, char err[ERR_LEN]);

/* M = [[A, K cos(q2 - q1)], [K cos(q2 - q1), B]]. */
void arm2_mass_matrix(double a, double b, double k, const double q[2], double mass[2][2]);
/* C = [[0, -k' qd2], [k' qd1, 0]], k' = K sin(q2 - q1): the Coriolis/centrifugal torques are C qd. */
void arm2_coriolis(double k, const double q[2], const double qd[2], double c[2][2]);
/* W_f: viscous F1 at joint 1 (frame - link 1, on qd1), F2 at joint 2 (on qd2 - qd1). */
void arm2_friction(double f1, double f2, const double qd[2], double wf[2]);
/* r = U + TH + WF - C qd - G, so that M qdd = r. */
void arm2_right_hand_side(const double u[2], const double th[2], const double wf[2], double c[2][2], const double qd[2],
                          const double g[2], double r[2]);
/* TAU = M qdd - R0, the torques that give qdd when R0 is the right-hand side without them. */
void arm2_torques(double mass[2][2], const double qdd[2], const double r0[2], double tau[2]);
/* qd^T M qd / 2. */
double arm2_kinetic_energy(double mass[2][2], const double qd[2]);

/* A base-frame vector F into the frame turned by ANGLE (H), and back. */
void arm2_to_frame(double angle, const double f[2], double h[2]);
void arm2_from_frame(double angle, const double h[2], double f[2]);

/* The model output of state X (q1, q2, qd1, qd2) with base-frame force F at the tip (NULL:
 * none): q, qd, current NaN (the thesis models torques, not motors), the force in the sensor
 * frame turned by joint SENSOR_JOINT's angle, no strain, no aux. The efforts are the caller's. */
void arm2_output(const double *x, const double *f, int sensor_joint, model_output_t *out);

/* The numbers that tell the arms' r(q, qd) apart, for its derivatives: the coupling K of M12 =
 * K cos(q2 - q1) (and of C), the gravity torques g_i = GRAVITY_MOMENT[i] G cos(q_i), the human
 * force's torques LEVER[i] <F, (-sin q_i, cos q_i)> (0: the joint takes none) and the viscous
 * FRICTION of joint 1 and joint 2 (arm2_friction). */
typedef struct {
    double coupling, gravity_moment[2], lever[2], friction[2], gravity;
} arm2_terms_t;

/* The 4x4 state Jacobian A (row-major) of qdd = M^-1 r at Q, QD with base-frame force F (NULL:
 * none), given M(q) (MASS) and qdd there (QDD). */
void arm2_jacobian(const arm2_terms_t *t, double mass[2][2], const double qdd[2], const double q[2], const double qd[2],
                   const double *f, double a[16]);

/* Resets M to a two-joint arm: KIND, nx 4, nq 2, NU torque inputs, nf 2, joints JOINT0 JOINT1,
 * forces "F_x" "F_y" (base frame, at the tip), torque actuation, PARAMS kept by pointer, no
 * saturate (the thesis gives no torque limits), x0 = 0. The caller adds its functions and x0. */
void arm2_model(model_t *m, const char *kind, int nu, const char *joint0, const char *joint1, void *params);

/* X = A^-1 B (Cramer); X may be B. */
void arm2_solve(double a[2][2], const double b[2], double x[2]);

/* The 4x4 state Jacobian A (row-major) of qdd = M(q)^-1 r(q, qd): DR[col] holds d r / d x_col
 * without the inertia term, which this adds: dM/dq1 qdd = KS (qdd2, qdd1), dM/dq2 qdd = -that,
 * KS = k sin(q2 - q1). */
void arm2_state_jacobian(double mass[2][2], double ks, const double qdd[2], double dr[4][2], double a[16]);

#endif
