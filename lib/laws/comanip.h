/* comanip.h - the co-manipulation laws of Jlassi (2013) driven by the RTTG (rttg.h)
 * (docs/sources.md, comanipulation §2, §4.1-4.4).
 *
 * Two-link robot (twolink.h), after OTBIC's inner loop (III.4.2.5) in joint space:
 *   RTTG (planar, on the tip force F in the base frame) -> X_d, X_d', X_d''
 *   inverse kinematics: q_d (closed form, the elbow branch of the reset configuration),
 *   q_d' = J(q_d)^-1 X_d',  q_d'' = J(q_d)^-1 (X_d'' - J'(q_d, q_d') q_d')
 *   U = M(q) (q_d'' + Kv e' + Kp e) + C(q, q') q' + g(q) - W_f(q') - J(q)^T F,  e = q_d - q:
 *   the measured human torque is compensated (as III.4.2.5 does), so the tip follows the
 *   generator and the motors carry the load; friction is compensated with the model's law.
 *   A desired point within min_elbow_sin of the singular configurations sin(q2 - q1) = 0 (or
 *   out of reach) is not followed: the law holds the last reachable q_d (velocity reference 0)
 *   and stops the generator there (rttg hold), counted in workspace_holds. The arm itself,
 *   braking from the near-singular joint speeds, overshoots into the margin (computed: down to
 *   sin(q2 - q1) = 0.008 on a 0.25 m/s push outwards with the 2000 N m limit): a joint-speed
 *   bound would be the cure, not in the thesis.
 *
 * Penducobot (penducobot.h), the feed-forward + state feedback of III.3.1 / III.3.3:
 *   RTTG (signed variant on <F, v_theta> with omega0 = V0 / L) -> theta_d, theta_d', theta_d''
 *   inversion module: alpha_d'' = the passive row solved for alpha (penducobot_passive_
 *   acceleration), integrated by RK4 over each sample with theta_d in closed form (exact
 *   within the sample, rttg_sample); alpha_d(reset) = the hanging 3 pi/2 (+ 2 pi k)
 *   U = U_d - C_h(q) + K z,  z = (theta - theta_d, alpha - alpha_d, theta' - theta_d',
 *   alpha' - alpha_d') (alpha's error wrapped to (-pi, pi]), U = +K z as in (III.3.1.5),
 *   U_d = the actuated row of the inverse dynamics on q_d (III.3.1), C_h = L <F, v_theta> at
 *   the measured theta (the human torque compensated: C_m,d = tau_d - C_h).
 *   K from the model's linearisation about the hanging equilibrium at model.initial.theta
 *   (the thesis' theta_0 = -45 deg): pole placement (Ackermann; poles -2, -8, -8.5, -20 of
 *   III.3.3.1), LQ (III.3.3.2: cost on (theta~, theta~', phi~, phi~'), phi = alpha - theta -
 *   3 pi/2, solved by Newton-Kleinman from the pole-placement gain), or given. The closed loop
 *   A + B K must be Hurwitz (Routh-Hurwitz at init).
 *   feedforward_midpoint [not in the thesis, which is continuous-time]: the plant holds U over
 *   the tick that follows the sample (ZOH), so U_d is evaluated at the middle of that tick
 *   (the reference up to the next sample is known: no event can happen before it); this
 *   removes the half-tick lag of the feed-forward: in the thesis' run at 1 kHz the tracking
 *   error drops from 5.9e-6 rad to 9.9e-8 rad (what remains is the ZOH itself: a constant torque
 *   cannot follow U_d's slope within the tick; the continuous-time law tracks to 2e-13 rad).
 *
 * Both laws: actuator torques saturated at torque_limit (the thesis gives no limits), counted.
 * Non-finite measurements: the step returns -1 and outputs the feed-forward alone (computed on
 * the reference, not the measurement), so the controller can fault without dropping the arm.
 * Caller-owned structs, time injected, no allocation and no printing per step (init designs
 * the gains, solving with linalg_solve, which allocates). */
#ifndef HILRIG_COMANIP_H
#define HILRIG_COMANIP_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include "core/config.h"
#include "sim/models/penducobot.h"
#include "laws/rttg.h"
#include "sim/models/twolink.h"

/* ---- two-link ---------------------------------------------------------------------------- */

typedef struct {
    rttg_params_t rttg;   /* law.rttg.* */
    double kp;            /* law.comanip.kp, 1/s^2 */
    double kv;            /* law.comanip.kv, 1/s */
    double torque_limit;  /* law.comanip.torque_limit, N m, on each of U1, U2 */
    double min_elbow_sin; /* law.comanip.min_elbow_sin: |sin(q2 - q1)| kept above this */
} comanip_twolink_params_t;

typedef struct {
    const twolink_params_t *model;
    comanip_twolink_params_t p;
    rttg_t rttg;
    double elbow;                     /* sign of sin(q2 - q1) kept by the inverse kinematics */
    double q_d[2], qd_d[2], qdd_d[2]; /* the reference of the last step */
    double u[2];                      /* the last torques (saturated) */
    bool holding;                     /* the last step held at the workspace limit */
    long saturated, workspace_holds, bad_inputs;
} comanip_twolink_t;

/* law.rttg.* and law.comanip.* into a comanip_twolink_params_t. Defaults: the RTTG's; kp 400,
 * kv 40 (critically damped at 20 rad/s) [assumption: the thesis gives no gains]; torque_limit
 * 2000 N m [assumption: ~5x the holding torque at q(0), 368 N m]; min_elbow_sin 0.05
 * [assumption: ~2.9 deg from stretched/folded]. */
const config_field_t *comanip_twolink_config_fields(size_t *n);
/* Checks P and MODEL (kept by pointer), the RTTG planar (radius forced to 0), resets at the
 * model's initial configuration. Returns 0, or -1 with a message naming the key. */
int comanip_twolink_init(comanip_twolink_t *c, const comanip_twolink_params_t *p, const twolink_params_t *model,
                         char err[ERR_LEN]);
/* Bumpless enable at the measured Q (at rest): X_d = P(q), q_d = q, the RTTG stopped.
 * Returns -1 (and changes nothing) at a configuration within min_elbow_sin of singular. */
int comanip_twolink_reset(comanip_twolink_t *c, const double q[2]);
/* One tick: U[2] (N m, the model's generalised torques) from the measured q, qd and the force
 * F at the tip (base frame, N). Returns 0, or -1 for non-finite inputs (see above). */
int comanip_twolink_step(comanip_twolink_t *c, int64_t dt_us, const double q[2], const double qd[2], const double f[2],
                         double u[2]);
/* The inverse kinematics: Q (near Q_NEAR, 2 pi unwrapped), QD, QDD (each may be NULL) of the
 * tip position X, velocity XD, acceleration XDD on the branch ELBOW = sign sin(q2 - q1).
 * Returns -1 when |sin(q2 - q1)| would be below MIN_SIN (or X is out of reach). */
int comanip_twolink_ik(const twolink_params_t *m, double elbow, double min_sin, const double x[2], const double xd[2],
                       const double xdd[2], const double q_near[2], double q[2], double qd[2], double qdd[2]);

/* ---- penducobot -------------------------------------------------------------------------- */

typedef struct {
    rttg_params_t rttg;        /* law.rttg.* (radius set to the model's L by init) */
    char design[8];            /* law.comanip.design: poles | lqr | gains */
    double poles[4];           /* law.comanip.pole1..pole4, real, < 0 (1/s) */
    double gains[4];           /* law.comanip.k1..k4: U = +K z (design gains) */
    double lqr_q[4];           /* law.comanip.lqr.q1..q4: diagonal weights on (theta~, theta~',
                                  phi~, phi~') (design lqr) */
    double lqr_r;              /* law.comanip.lqr.r */
    double torque_limit;       /* law.comanip.torque_limit, N m, on C_m */
    bool feedforward_midpoint; /* law.comanip.feedforward_midpoint */
} comanip_penducobot_params_t;

typedef struct {
    const penducobot_params_t *model;
    comanip_penducobot_params_t p;
    rttg_t rttg;
    double theta0;                    /* linearisation point, rad */
    double a[4][4], b[4];             /* z' = A z + B v there, z = (th, al, thd, ald) - eq. */
    double k[4];                      /* U = U_d - C_h + K z */
    double alpha_d, alphad_d;         /* the inversion module's state */
    double q_d[2], qd_d[2], qdd_d[2]; /* the reference of the last step */
    double u_ff, c_h, u_fb, u;        /* feed-forward U_d, human torque, feedback, output */
    long saturated, bad_inputs;
} comanip_penducobot_t;

/* law.rttg.* and law.comanip.* into a comanip_penducobot_params_t. Defaults: the RTTG's (the
 * rig file sets the penducobot's 4.475 N, 0.6 / 0.3 s); design poles at -2, -8, -8.5, -20
 * (III.3.3.1); k1..k4 0; lqr weights Q2 = diag(1e4, 1e-6, 1e-3, 1e-3), R2 = 1e-9 (III.3.3.2
 * case 2, the one whose printed gain the LQ recomputation reproduces); torque_limit 2000 N m
 * [assumption: ~9x the holding torque 228.9 N m at -45 deg]; feedforward_midpoint true. */
const config_field_t *comanip_penducobot_config_fields(size_t *n);
/* Checks P and MODEL (kept by pointer), designs K, resets at (model.initial.theta, the hanging
 * alpha nearest model.initial.alpha). Returns 0, or -1 with a message naming the key. */
int comanip_penducobot_init(comanip_penducobot_t *c, const comanip_penducobot_params_t *p,
                            const penducobot_params_t *model, char err[ERR_LEN]);
/* Enable with the reference at (THETA_D0, ALPHA_D0) at rest (the thesis: theta_d(0) = theta(0),
 * alpha_d(0) = 3 pi/2); the RTTG stopped. */
void comanip_penducobot_reset(comanip_penducobot_t *c, double theta_d0, double alpha_d0);
/* One tick: the motor torque C_m (N m) from the measured q = (theta, alpha), qd and the force F
 * at P (base frame, N). Returns 0, or -1 for non-finite inputs (see above). */
int comanip_penducobot_step(comanip_penducobot_t *c, int64_t dt_us, const double q[2], const double qd[2],
                            const double f[2], double *u);

/* The reference and its feed-forward U_d (the motor torque with no human force) AHEAD_S seconds
 * after the last step, on the segment in effect (no event can come before the next sample):
 * theta_d in closed form, alpha_d by one RK4 step of the inversion module. Any output may be
 * NULL. The step uses it at half a tick (feedforward_midpoint); a test can evaluate the
 * continuous-time law with it. */
void comanip_penducobot_reference(const comanip_penducobot_t *c, double ahead_s, double q_d[2], double qd_d[2],
                                  double qdd_d[2], double *u_d);

/* The model's linearisation about the hanging equilibrium (THETA0, 3 pi/2) with U = U_0. */
void comanip_penducobot_linearise(const penducobot_params_t *m, double theta0, double a[4][4], double b[4]);
/* K with eig(A + B K) = POLES (real; Ackermann). Returns -1 if (A, B) is not controllable. */
int comanip_place_poles(const double a[4][4], const double b[4], const double poles[4], double k[4]);
/* K = -R^-1 B^T P of the LQ problem min Int z^T Q z + R v^2 (U = +K z), from the stabilising K0
 * (Newton-Kleinman). Returns -1 if an iteration fails or does not converge. */
int comanip_lqr(const double a[4][4], const double b[4], const double q[4][4], double r, const double k0[4],
                double k[4]);
/* Whether A + B K is Hurwitz (Routh-Hurwitz on its characteristic polynomial). */
bool comanip_hurwitz(const double a[4][4], const double b[4], const double k[4]);

#endif
