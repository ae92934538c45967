/* exo2.h - two-axis rehabilitation exoskeleton in a vertical plane (seed 000_5bad0bc21c36caa1,
 * Centrale-Supelec PSI 2010; docs/sources.md, exo2).
 *
 * Arm (body 1) angle gamma about y at O, forearm (body 2) angle delta about y at A; patient
 * force F = (X_F, Z_F) at the forearm tip B, components in R0. The seed's matrix form (Q1):
 *
 *   A(q) qdd + B(q, qd) qd + C(q) + Q(q) F = C_a,   q = (gamma, delta), C_a = (C1, C2)
 *
 * with s1 = sin(gamma), c1 = cos(gamma), s2, c2 of delta, s12, c12 of gamma + delta:
 *   A    = [[B1 + B2 + m1 lambda1^2 + m2 (l1^2 + lambda2^2 + 2 l1 lambda2 c2),
 *            B2 + m2 (lambda2^2 + l1 lambda2 c2)],
 *           [A12, B2 + m2 lambda2^2]]                                  symmetric
 *   B qd = m2 l1 lambda2 s2 (-(2 gamma_dot delta_dot + delta_dot^2), gamma_dot^2)
 *   C    = g ((m1 lambda1 + m2 l1) s1 + m2 lambda2 s12,  m2 lambda2 s12)   gravity
 *   Q    = [[-(l1 c1 + l2 c12), l1 s1 + l2 s12],
 *           [-l2 c12,           l2 s12]]                                  lever arms
 *
 * Sign conventions, read from the seed's printed equations (the figure is lost): OG1 = lambda1 z1,
 * OG2 = l1 z1 + lambda2 z2, OB = l1 z1 + l2 z2 with z1 = sin(gamma) x + cos(gamma) z, so Q = -J_B^T;
 * the gravity terms C are then those of gravity along +z (z pointing down, the arm hanging at
 * q = 0): potential V = -g (m1 lambda1 c1 + m2 (l1 c1 + lambda2 c12)). The digest's
 * "gravity along -z" would flip C; we keep the seed's equations as printed.
 *
 * State x = (gamma, delta, gamma_dot, delta_dot) rad, rad/s; u = (C1, C2) N m, saturated at the
 * transient limit; f = (X_F, Z_F) N. Functions never allocate and never print. */
#ifndef HILRIG_EXO2_H
#define HILRIG_EXO2_H

#include "core/config.h"
#include "sim/model.h"

typedef struct {
    /* arm (body 1, motors included), seed table */
    double l1;         /* OA, m */
    double m1;         /* kg */
    double lambda1;    /* OG1 = lambda1 z1, m */
    double a1, b1, d1; /* I(G1, 1) = diag(A1, B1, D1) in (x1, y1, z1), kg m^2; B1 acts */
    /* forearm (body 2) */
    double l2;         /* AB, m */
    double m2;         /* kg */
    double lambda2;    /* AG2 = lambda2 z2, m */
    double a2, b2, d2; /* I(G2, 2) = diag(A2, B2, D2) in (x2, y2, z2), kg m^2; B2 acts */
    double g;          /* gravity, m/s^2 */
    /* actuators, seed requirements */
    double transient_torque;  /* |C_i| the actuators deliver (4 x continuous), saturation, N m */
    double continuous_torque; /* |C_i| allowed in steady state, monitored, N m */
    /* initial state (not a physical parameter) */
    double initial_gamma;      /* rad */
    double initial_delta;      /* rad */
    double operating_force[2]; /* F0 = (X_F, Z_F) of the linearisation rig-modal reports, N */
} exo2_params_t;

enum { EXO2_GAMMA, EXO2_DELTA, EXO2_GAMMA_DOT, EXO2_DELTA_DOT, EXO2_NX };
enum { EXO2_NQ = 2 };

/* Outputs in model_output_t.aux (see exo2_init). */
enum {
    EXO2_AUX_CONTINUOUS_C1, /* "continuous_ratio_C1": |C1| / continuous_torque, applied */
    EXO2_AUX_CONTINUOUS_C2, /* "continuous_ratio_C2" */
    EXO2_AUX_HOLDING_C1,    /* "holding_ratio_C1": |C(q) + Q(q) F|_1 / continuous_torque */
    EXO2_AUX_HOLDING_C2,    /* "holding_ratio_C2" */
    EXO2_NAUX
};

/* Linearised closed inner loop about (q0, qd0 = 0, F0), seed Q6:
 *   q1dd = At q1 + Bt q1d + Gt u + Ht f,   q = q0 + q1, U = U0 + u, F = F0 + f. */
typedef struct {
    double at[2][2]; /* dN/dq, 1/s^2 */
    double bt[2][2]; /* dN/dqd, 1/s (zero: N does not depend on qd) */
    double gt[2][2]; /* identity: qdd = U + N */
    double ht[2][2]; /* dN/dF = M(q0), rad/(s^2 N) */
    double u0[2];    /* U0 = -N(q0, F0): the command that holds q0 under F0, rad/s^2 */
} exo2_linear_t;

/* Mass matrix A(q), symmetric positive definite, kg m^2 (N m per rad/s^2). */
void exo2_mass_matrix(const exo2_params_t *p, const double q[2], double a[2][2]);
/* Coriolis/centrifugal torques B(q, qd) qd, N m (q rad, qd rad/s). */
void exo2_coriolis(const exo2_params_t *p, const double q[2], const double qd[2], double h[2]);
/* Gravity torques C(q), N m: the torques that hold q with no force. */
void exo2_gravity(const exo2_params_t *p, const double q[2], double c[2]);
/* Force lever arms Q(q), m (N m per N); Q F is the torque the patient force costs. */
void exo2_force_matrix(const exo2_params_t *p, const double q[2], double qm[2][2]);
/* Inverse dynamics: C_a = A qdd + B qd + C + Q F, N m (computed-torque feed-forward). */
void exo2_inverse(const exo2_params_t *p, const double q[2], const double qd[2], const double qdd[2], const double f[2],
                  double torque[2]);
/* Forward dynamics: qdd = A^-1 (C_a - B qd - C - Q F), rad/s^2 (2x2 solved directly). */
void exo2_forward(const exo2_params_t *p, const double q[2], const double qd[2], const double torque[2],
                  const double f[2], double qdd[2]);
/* Seed Q5: M(q) = -A^-1 Q, rad/(s^2 N); with the inner loop, qdd = U + M F. */
void exo2_force_gain(const exo2_params_t *p, const double q[2], double mm[2][2]);
/* Seed Q6: the linearisation of qdd = U + N(q, qd, F), N = M F, at (q0, qd0 = 0, F0);
 * analytic derivatives (see exo2.c). */
void exo2_linearise(const exo2_params_t *p, const double q0[2], const double f0[2], exo2_linear_t *lin);
/* State jacobian d(dx)/dx of the plant, row-major EXO2_NX x EXO2_NX, analytic. */
void exo2_state_jacobian(const exo2_params_t *p, const double x[EXO2_NX], const double u[2], const double f[2],
                         double a[EXO2_NX][EXO2_NX]);
/* Clamps a joint torque to +-transient_torque, N m. */
double exo2_clamp_torque(const exo2_params_t *p, double c);

/* The rig file's model.* keys (model.arm.length, ...); seed values have no fallback. */
const config_field_t *exo2_config_fields(size_t *n);
/* Validates P and fills M: kind "exo2", x = (gamma, delta, gamma_dot, delta_dot), joints
 * "gamma", "delta" driven in torque (C1, C2), forces "X_F", "Z_F". Output: position, velocity,
 * effort = saturated torques, current NaN; force = (X_F, Z_F) as measured at B; aux (EXO2_AUX_*)
 * = torque ratios to the continuous limit, applied and static. Returns 0, or -1 with a message
 * naming the parameter in ERR. */
int exo2_init(model_t *m, exo2_params_t *p, char err[ERR_LEN]);

#endif
