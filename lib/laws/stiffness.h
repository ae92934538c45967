/* stiffness.h - computed torque with a designed stiffness, for the exoskeleton (seed exo2,
 * docs/sources.md, exo2, Q5-Q9):
 *   inner  C_a = B(q, qd) qd + C(q) + A(q) U            (the patient force is not compensated:
 *                                                           it is what the stiffness answers)
 *   outer  U = U0 + qdd_ref + Kp (q_ref - q) + Kv (qd_ref - qd)
 * With q = q0 + q1 the closed loop is q1dd + Kv q1d + (Kp - A~) q1 = H~ f (seed Q6), so
 *   Kp = A~ + diag(w1^2, w2^2), Kv = diag(2 xi w1, 2 xi w2), w_i^2 = K_i |H~_i,z|
 * makes gamma1/Z_F and delta1/Z_F decoupled second-order responses whose static gains are
 * 1/K1, 1/K2 (|dZ_F/dgamma| = K1): the bandwidth follows from the stiffness (seed Q9).
 * U0 = -N(q0, F0) holds the operating point q0 (law.stiffness.gamma0/delta0) under its nominal
 * force F0 (model.operating_force), and q0 is the reference while no target is in effect. Torques saturate at the
 * transient limit; time above the continuous limit is counted. */
#ifndef HILRIG_STIFFNESS_H
#define HILRIG_STIFFNESS_H

#include <stdint.h>
#include "core/config.h"
#include "sim/models/exo2.h"

typedef struct {
    double stiffness[2]; /* K1, K2: |dZ_F/dgamma|, |dZ_F/ddelta|, N/rad */
    double damping;      /* xi of both responses */
    double posture[2];   /* q0 = (gamma0, delta0): the operating point, rad */
} stiffness_params_t;

typedef struct {
    const exo2_params_t *model;
    stiffness_params_t p;
    double q0[2], f0[2], u0[2];
    double kp[2][2], kv[2][2], omega[2];
    double time_above_s, peak_torque;
} stiffness_t;

const config_field_t *stiffness_config_fields(size_t *n);
/* Designs Kp, Kv at the operating point (P->posture, model.operating_force). */
int stiffness_init(stiffness_t *law, const stiffness_params_t *p, const exo2_params_t *model, char err[ERR_LEN]);
/* One tick: torques C_a[2] (saturated) from the measured q, qd and the references. */
void stiffness_step(stiffness_t *law, int64_t dt_us, const double q[2], const double qd[2], const double q_ref[2],
                    const double qd_ref[2], double torque[2]);

#endif
