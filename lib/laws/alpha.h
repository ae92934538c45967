/* alpha.h - the alpha-output law for the flexible arm (Saad 2003 §7.5, §8.4; digest
 * docs/sources.md, flexarm §4-§5, model lib/sim/models/flexarm.h).
 *
 * Output: the hub angle plus a fraction alpha of the tip deflection seen from the hub,
 *   q_alpha = theta + alpha v(L) / L,       y_alpha = dq_alpha/dt = theta_dot + (alpha/L) v_dot(L)
 * (8.4), (7.4). u -> y_alpha is passive for alpha < alpha_c (flexarm_alpha_critical: the alpha at
 * which a zero of G_alpha meets a pole, 0.8804 for TAB 7.1 with 3 clamped-payload modes); past it
 * the loop is non-minimum-phase.
 *
 * Two forms (law.alpha.form):
 *   "passive"  the strictly passive controller of §5.1, C(s) = K s / (1 + tau_f s) on the error
 *              e = r - q_alpha (= K/(1 + tau_f s) on r_dot - y_alpha), discretised by Tustin
 *              (bilinear, which maps positive-real to positive-real), with the actual dt:
 *                u_k = a u_(k-1) + c (e_k - e_(k-1)),  a = (2 tau_f - T)/(2 tau_f + T),
 *                                                     c = 2 K / (2 tau_f + T)
 *              Only q_alpha is needed (no rates). C has no integrator (the s cancels the plant's),
 *              so nothing winds up; the closed loop keeps the plant's absolute-position mode
 *              (an eigenvalue at z = 1), and from rest q_alpha reaches r exactly without friction.
 *   "pd"       tau = kp (r - q_alpha) - kd y_alpha (derivative on the measurement).
 * Both clamp the output to law.alpha.torque_limit if it is > 0 (the thesis models no limit).
 *
 * Flexible coordinates from the strain gauges (model.gauges, positions from the model):
 * curvature v''(x_g) = 2 eps_g / t at each gauge (the model's eps = (t/2) v''), then
 * q_f = P v'' with P = pseudo-inverse of [phi_i''(x_g)] (least squares, precomputed at init:
 * needs gauges >= modes and positions that separate the modes), v(L) = phi_L^T q_f. Rates
 * q_f_dot (for y_alpha: the pd form and the status) by a filtered backward difference, as
 * lib/core/pid.c's derivative: d_k = b d_(k-1) + (1 - b) (q_k - q_(k-1)) / T, b = exp(-2 pi fc T),
 * fc = law.alpha.rate_cutoff_hz. alpha_step_modal() takes q_f and q_f_dot instead (the true
 * modal state, for comparisons).
 *
 * Caller-owned struct, time injected, no allocation and no printing per step (init only:
 * flexarm_alpha_critical and lib/sim/linalg.h). */
#ifndef HILRIG_ALPHA_H
#define HILRIG_ALPHA_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include "core/config.h"
#include "sim/models/flexarm.h"

enum { ALPHA_FORM_PASSIVE, ALPHA_FORM_PD };

/* law.alpha.* (alpha_config_fields) */
typedef struct {
    double alpha;          /* law.alpha.alpha, in [0, 1]; required */
    char form[16];         /* law.alpha.form: "passive" (default) or "pd" */
    double k;              /* law.alpha.K, N m s/rad: C(s) = K s/(1 + tau_f s); default 10 (§7.5) */
    double tau_f;          /* law.alpha.tau_f, s, > 0; default 0.02 (§7.5) */
    double kp;             /* law.alpha.kp, N m/rad, pd form (> 0 there); default 0 */
    double kd;             /* law.alpha.kd, N m s/rad, pd form (>= 0); default 0 */
    double margin;         /* law.alpha.margin: alpha must be < alpha_c - margin; default 0.05 */
    bool force;            /* law.alpha.force: accept alpha >= alpha_c - margin; default false */
    double rate_cutoff_hz; /* law.alpha.rate_cutoff_hz, > 0: q_f_dot filter; default 100 */
    double torque_limit;   /* law.alpha.torque_limit, N m, |tau| <= it; 0 = none (default) */
} alpha_params_t;

/* What the controller reports (RIG_STATUS, logs); updated by enable and every step. */
typedef struct {
    double alpha, alpha_c;    /* configured alpha; the model's critical alpha (frictionless) */
    bool forced;              /* alpha >= alpha_c - margin, accepted because law.alpha.force */
    double q_alpha, y_alpha;  /* rad, rad/s (y_alpha from the filtered rates on the gauge path) */
    double error;             /* r - q_alpha, rad (0 until the first step) */
    double tip_deflection;    /* estimated v(L), m */
    double tip_velocity;      /* estimated v_dot(L), m/s */
    double tip_position;      /* L theta + v(L), m: the tip's arc position */
    double fit_residual;      /* rms curvature misfit of the gauge fit, 1/m (0 with gauges = modes) */
    double torque;            /* last output (after the clamp), N m */
    int64_t steps, saturated; /* steps since enable; of them clamped */
} alpha_status_t;

typedef struct {
    alpha_params_t p;
    int form;
    int nu, ng;                                          /* modes, gauges */
    double length;                                       /* L, m */
    double phi_l[FLEXARM_MAX_MODES];                     /* phi_i(L) */
    double ddphi[FLEXARM_MAX_GAUGES][FLEXARM_MAX_MODES]; /* phi_i''(x_g) */
    double pinv[FLEXARM_MAX_MODES][FLEXARM_MAX_GAUGES];  /* strain -> q_f: P * 2/t */
    double curvature_per_strain;                         /* 2 / t, 1/m */
    double gauge_condition;                              /* of [phi_i''(x_g)], columns scaled to 1 */
    /* state */
    bool enabled;
    double u_prev, e_prev; /* passive filter (unclamped output, error) */
    double qf[FLEXARM_MAX_MODES], qf_prev[FLEXARM_MAX_MODES], qfd[FLEXARM_MAX_MODES];
    alpha_status_t status;
} alpha_t;

/* The table's fallbacks: form passive, K 10, tau_f 0.02, kp = kd = 0, margin 0.05, force
 * false, rate_cutoff_hz 100, torque_limit 0; alpha NAN (it has no fallback). */
void alpha_default_params(alpha_params_t *p);
/* law.alpha.alpha, law.alpha.form, law.alpha.K, law.alpha.tau_f, law.alpha.kp, law.alpha.kd,
 * law.alpha.margin, law.alpha.force, law.alpha.rate_cutoff_hz, law.alpha.torque_limit, over
 * alpha_params_t (config_load_section(..., "law", ...)). */
const config_field_t *alpha_config_fields(size_t *n);

/* Checks P against MODEL (flexarm_init done; MODEL may be freed afterwards: what is needed is
 * copied), computes alpha_c = flexarm_alpha_critical(MODEL) and refuses alpha >= alpha_c - margin
 * unless P->force, and builds the gauge pseudo-inverse. Returns 0, or -1 with a one-line message
 * naming the key (law.alpha.* or model.*) in ERR. Not for the 1 kHz path (Eigen allocates). */
int alpha_init(alpha_t *a, const alpha_params_t *p, const flexarm_params_t *model, char err[ERR_LEN]);

/* Bumpless start from the measurement: the rate filter starts at the present q_f (rates 0), the
 * passive filter continues from TORQUE (the torque applied now, e.g. 0) with the present error,
 * so a constant error gives no kick. REFERENCE NaN: hold here (error 0). Afterwards
 * a->status.q_alpha is the present q_alpha: the reference that holds the arm where it is.
 * Returns 0, or -1 (NUM_STRAIN differs from the model's gauges, or a non-finite input). */
int alpha_enable(alpha_t *a, double theta, double theta_dot, const double *strain, int num_strain, double reference,
                 double torque);
/* One tick, per tick (no allocation): TORQUE = the hub torque, N m, for REFERENCE (rad, for
 * q_alpha) from the hub angle/speed and the gauges' strain. Returns 0, or -1 with *TORQUE = 0
 * and the state untouched if not enabled, dt_us <= 0, NUM_STRAIN is not the model's gauge count
 * or an input is not finite. */
int alpha_step(alpha_t *a, int64_t dt_us, double theta, double theta_dot, const double *strain, int num_strain,
               double reference, double *torque);

/* The same with the modal state given (QF, QFD: nu each, the model's coordinates) instead of
 * the gauge estimate and the rate filter. */
int alpha_enable_modal(alpha_t *a, double theta, double theta_dot, const double *qf, const double *qfd,
                       double reference, double torque);
int alpha_step_modal(alpha_t *a, int64_t dt_us, double theta, double theta_dot, const double *qf, const double *qfd,
                     double reference, double *torque);

/* q_f from the gauges' strain by the init-time pseudo-inverse (NU values), the tip deflection
 * v(L) returned; per tick. NUM_STRAIN must be the model's gauge count (else NaN). */
double alpha_estimate(const alpha_t *a, const double *strain, int num_strain, double *qf);

/* The estimator of a controller law (laws/law.h) that is the alpha law; NULL for another. */
struct law;
const alpha_t *alpha_of_law(const struct law *law);

#endif
