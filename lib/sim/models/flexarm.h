/* flexarm.h - a single flexible link: hub motor, Euler-Bernoulli beam, offset payload, in the
 * horizontal or vertical plane (Saad 2003; docs/sources.md, flexarm, equations by
 * the thesis's numbers).
 *
 * Hub angle theta (= q_r; theta = 0 hangs straight down in the vertical plane, i0 along
 * gravity), beam deflection v(x, t) = phi(x)^T q_f in the rotating frame, clamped at the hub
 * (3.14). Generalised coordinates q = (theta, q_f), n = nu + 1. The discretised model (3.16)-(3.22):
 *
 *   M(q) qdd + C(q, qd) qd + B qd + K q + G(q) = [tau + F L; F phi_L]
 *   M(q) = [[I_t + q_f^T C_rr q_f, beta^T], [beta, M_ff]],  B = diag(b_m, kappa_e K_ff),
 *   K = diag(0, K_ff),  C(q, qd) qd = [2 thd q_f^T C_rr q_fd; -thd^2 C_rr q_f],
 *   G = [G_rr sin th + cos th G_rf^T q_f - 1/2 sin th q_f^T G_ff q_f; G_ff q_f cos th + G_rf sin th]
 *
 * The hub gravity term -1/2 sin th q_f^T G_ff q_f is not in the thesis's (3.20): it is the
 * theta-derivative of the 1/2 cos th q_f^T G_ff q_f potential that the beam equation keeps
 * (digest §8 item 8). With it the model is exactly Lagrangian, so T + V is conserved without
 * damping and torque in both planes. F is an optional lateral force at the beam tip (x = L),
 * along the rotating frame's j1 axis (towards increasing theta); its generalised force is
 * taken to first order.
 *
 * Range: second-order kinematics, so small slopes. M(q) stays positive definite while
 * q_f^T C_rr q_f > -(I_t - beta^T M_ff^-1 beta), about -I_m; with TAB 7.1's light hub that is
 * lost at slopes of ~0.3 rad (cp modes: 34 cm of tip deflection in the first, 2 cm in the
 * second), where the dropped higher-order terms matter and the model is out of range anyway.
 *
 * Three dynamics: "nonlinear" is the above with the full M(q) (3.23); "reduced" is the
 * chapter-8 model (8.1)-(8.3): constant M, no Coriolis/centrifugal terms, no G_ff; "linear" is
 * the horizontal-plane / low-speed model (7.1): M0 qdd + B qd + K q = [tau + F L; F phi_L],
 * M0 = M(q_f = 0), with the constant jacobian.
 *
 * Shape functions (TAB 5.3 labels), all built from the configured parameters:
 *   "cp"   clamped-payload eigenfunctions (B.51)-(B.55), normalised so M_ff = I
 *   "bp"   pinned beam with finite hub inertia and payload (4.3)-(4.16), normalised by (4.14):
 *          M_ff = I + beta beta^T / I_t, K_ff = diag(omega_i^2); the exact system modes
 *   "cf"   clamped-free eigenfunctions (B.56)-(B.60), rho int phi^2 = 1
 *   "pol"  polynomials (x/L)^(i+1) (4.1)
 *   "cs-c" cubic splines with the nodal curvatures y''_0 .. y''_n as coordinates and a free
 *          tip curvature (§4.2.1): nu = n + 1 for n elements, so nu >= 2; "uniform" mesh L/n or
 *          the "nested" mesh of TAB 5.2 (halve the leftmost longest element). The thesis's
 *          recommendation; a gauge at a node reads its coordinate directly.
 * Matrices are integrated by Gauss-Legendre quadrature (10 points on each spline element, or on
 * 32 equal panels: exact for splines, round-off level otherwise).
 *
 * State x = (theta, q_f[0..nu-1], theta_dot, q_f_dot[0..nu-1]): rad, coordinate units, rad/s,
 * per s. q_f is dimensionless for the eigenfunctions ("pol": m; "cs-c": 1/m, curvature).
 * u = (tau) hub torque, N m (no saturation: the thesis models none). f = (F) N, optional.
 * Outputs: position/velocity = theta, theta_dot; effort = tau; current NaN; strain at the
 * gauges eps = (t/2) v''(x_g) (the face on the -j1 side, stretched when v'' > 0); force = F;
 * aux "tip_deflection" v(L) m, "tip_velocity" dv(L)/dt m/s, then "q_f1" .. q_f (coordinate units).
 *
 * Functions never print; those marked "per tick" never allocate. Everything else is set-up
 * or analysis work (Eigen inside). */
#ifndef HILRIG_FLEXARM_H
#define HILRIG_FLEXARM_H

#include <stdint.h>
#include "core/config.h"
#include "sim/model.h"

#ifdef __cplusplus
extern "C" {
#endif

#define FLEXARM_MAX_MODES 8 /* nu */
#define FLEXARM_MAX_GAUGES 8
static_assert(FLEXARM_MAX_GAUGES <= MODEL_MAX_SENSORS, "the flexarm's gauges are the model's sensors");
#define FLEXARM_MAX_N (FLEXARM_MAX_MODES + 1) /* generalised coordinates */
#define FLEXARM_MAX_NX (2 * FLEXARM_MAX_N)
#define FLEXARM_GRAVITY 9.81 /* m/s^2, the thesis's value (ROBOFLEX) */

enum { FLEXARM_SHAPES_CP, FLEXARM_SHAPES_BP, FLEXARM_SHAPES_CF, FLEXARM_SHAPES_POL, FLEXARM_SHAPES_CSC };
enum { FLEXARM_NONLINEAR, FLEXARM_REDUCED, FLEXARM_LINEAR };
/* RIG_STATE.aux of a flexarm: v(L), dv(L)/dt, then the flexible coordinates q_f1 .. q_fnu
 * ("q_f1" ...), so a log has the true beam shape (rig-render draws it): FLEXARM_AUX_QF + nu
 * values, at most FLEXARM_NAUX. */
enum {
    FLEXARM_AUX_TIP_DEFLECTION,
    FLEXARM_AUX_TIP_VELOCITY,
    FLEXARM_AUX_QF,
    FLEXARM_NAUX = FLEXARM_AUX_QF + FLEXARM_MAX_MODES
};

/* What flexarm_init computes from the parameters; indices run over the nu flexible
 * coordinates, matrices are [row][column]. Read-only for users. */
typedef struct {
    int nu, n, nx;                  /* flexible coordinates, n = nu + 1, nx = 2 n */
    int shapes, dynamics, vertical; /* FLEXARM_SHAPES_*, FLEXARM_NONLINEAR..., plane */
    double g;                       /* gravity, m/s^2: 0 in the horizontal plane */
    double it;                      /* I_t = I_m + rho L^3/3 + I_c + M_c (L + r_c)^2, kg m^2 */
    double ip;                      /* I_p = I_c + M_c r_c (L + r_c), kg m^2 */
    double beta[FLEXARM_MAX_MODES]; /* hub-beam coupling (3.16) */
    double mff[FLEXARM_MAX_MODES][FLEXARM_MAX_MODES];
    double crr[FLEXARM_MAX_MODES][FLEXARM_MAX_MODES]; /* q_f-dependent hub inertia (3.16) */
    double kff[FLEXARM_MAX_MODES][FLEXARM_MAX_MODES]; /* EI int phi'' phi''^T */
    double bff[FLEXARM_MAX_MODES][FLEXARM_MAX_MODES]; /* kappa_e K_ff (3.18) */
    double grr;                                       /* 1/2 rho g L^2 + M_c g (L + r_c), N m */
    double grf[FLEXARM_MAX_MODES];
    double gff[FLEXARM_MAX_MODES][FLEXARM_MAX_MODES];
    double phi_l[FLEXARM_MAX_MODES];                             /* phi_i(L) */
    double dphi_l[FLEXARM_MAX_MODES];                            /* phi_i'(L) */
    double gauge_ddphi[FLEXARM_MAX_GAUGES][FLEXARM_MAX_MODES];   /* phi_i''(x_gauge) */
    double minv[FLEXARM_MAX_N][FLEXARM_MAX_N];                   /* M0^-1 */
    double a[FLEXARM_MAX_NX][FLEXARM_MAX_NX], b[FLEXARM_MAX_NX]; /* linear model (7.1): dx = A x + b tau */
    /* shape data: eigenfunctions phi_i = sum_k coef[i][k] u_k(x/L) with u = (cos lam xi,
     * sin lam xi, exp(-lam xi), exp(lam (xi - 1)), xi), a basis that stays well conditioned
     * for high modes (cosh/sinh would cancel to e^lam * eps) */
    double lambda[FLEXARM_MAX_MODES]; /* lambda_i = beta_i L of the shape's own eigenproblem */
    double coef[FLEXARM_MAX_MODES][5];
    /* cs-c: nodes x_0 = 0 .. x_(nu-1) = L; shape j has y''_i = delta_ij, displacements node_y[j][i] */
    double node[FLEXARM_MAX_MODES];
    double node_y[FLEXARM_MAX_MODES][FLEXARM_MAX_MODES];
} flexarm_derived_t;

typedef struct {
    /* hub (TAB 7.1) */
    double hub_inertia;  /* I_m, kg m^2 */
    double hub_friction; /* b_m, N m s/rad */
    /* beam */
    double beam_length;    /* L, m */
    double beam_density;   /* rho, mass per unit length, kg/m */
    double beam_stiffness; /* EI_z, N m^2 */
    double beam_damping;   /* kappa_e, Kelvin-Voigt, s: B_ff = kappa_e K_ff */
    double beam_thickness; /* t, m, for the gauges' surface strain; 0 = not given */
    /* payload: rigid body, centre of mass r_c beyond the tip along the tip tangent */
    double payload_mass;    /* M_c, kg */
    double payload_inertia; /* I_c about its own centre of mass, kg m^2 */
    double payload_offset;  /* r_c, m */
    /* discretisation and plane */
    char plane[16];                            /* "horizontal" (g = 0) or "vertical" (g = 9.81) */
    char dynamics[16];                         /* "nonlinear", "reduced" (8.1) or "linear" (7.1) */
    char shapes[8];                            /* "cp", "bp", "cf", "pol", "cs-c" */
    char mesh[16];                             /* cs-c: "uniform" or "nested" */
    int64_t modes;                             /* nu, 1..FLEXARM_MAX_MODES (cs-c: 2..) */
    int64_t gauges;                            /* strain gauges used, 0..FLEXARM_MAX_GAUGES */
    double gauge_position[FLEXARM_MAX_GAUGES]; /* x from the hub, m, in [0, L] */
    double initial_angle;                      /* theta at t = 0, rad; the beam starts at rest in its
                                                  static deflection there */
    flexarm_derived_t d;                       /* filled by flexarm_init */
} flexarm_params_t;

/* TAB 7.1 (r_c = 0, which reproduces the thesis's numbers), horizontal plane, nonlinear,
 * 3 clamped-payload modes (the chapter-7 control model), no gauges, t = 3.1 mm [assumption]. */
void flexarm_default_params(flexarm_params_t *p);

/* The rig file's model.* keys: model.hub.inertia, model.hub.friction, model.beam.length,
 * model.beam.mass_per_length, model.beam.bending_stiffness, model.beam.damping,
 * model.beam.thickness, model.payload.mass, model.payload.inertia, model.payload.offset,
 * model.plane, model.dynamics, model.shapes, model.mesh, model.modes, model.gauges,
 * model.gauge1.position .. model.gauge8.position, model.initial_angle. Physical parameters,
 * plane, shapes and modes have no fallback. */
const config_field_t *flexarm_config_fields(size_t *n);

/* Validates P, builds the shape functions and matrices into P->d and fills M: kind "flexarm",
 * nx = 2 (nu + 1), joint "hub" driven in torque (RIG_COMMAND_T_MODE_TORQUE), nf = 1 force
 * "tip_lateral", strain at the gauges, aux "tip_deflection", "tip_velocity", "q_f1".."q_fnu"; x0 = theta_0 with
 * the beam at rest in its static deflection. M->params = P, so P must outlive M.
 * Returns 0, or -1 with a message naming the parameter in ERR. */
int flexarm_init(model_t *m, flexarm_params_t *p, char err[ERR_LEN]);

/* --- the model (per tick: no allocation) ---------------------------------------------------- */

/* dx = f(x, tau, F) for the configured dynamics. x, dx: nx; F may be NULL (0). Per tick. */
void flexarm_derivative(const flexarm_params_t *p, const double *x, double tau, const double *f, double *dx);
/* Deflection at X (m from the hub) and its first two x-derivatives for coordinates QF:
 * v m, v' rad, v'' 1/m (any output may be NULL). */
void flexarm_deflection(const flexarm_params_t *p, const double *qf, double x, double *v, double *dv, double *ddv);
/* The shape functions at X: phi_i, phi_i' (1/m), phi_i'' (1/m^2) times the coordinate units;
 * arrays of nu, any may be NULL. */
void flexarm_shape(const flexarm_params_t *p, double x, double *phi, double *dphi, double *ddphi);

/* --- matrices and energy (analysis, tests) -------------------------------------------------- */

/* M(q) of (3.16)/(3.23), row-major n x n, SI (kg m^2 on the hub entry); M0 = M(q_f = 0) for
 * the reduced and linear dynamics. */
void flexarm_mass_matrix(const flexarm_params_t *p, const double *q, double *mq);
/* C(q, qd) of (3.25), row-major n x n, such that C qd is the Coriolis/centrifugal vector of
 * (3.22) and dM/dt - 2 C is skew-symmetric (Proposition 1); zero for reduced and linear. */
void flexarm_coriolis_matrix(const flexarm_params_t *p, const double *q, const double *qd, double *c);
/* T + V of (3.16)-(3.17), J (V = -G_rr hanging at rest), for the configured dynamics: the
 * reduced model has M0 and no G_ff term, the linear one no gravity. Each of the three is
 * Lagrangian with it, so it is conserved when b_m = kappa_e = tau = F = 0. */
double flexarm_energy(const flexarm_params_t *p, const double *x);
/* Static equilibrium at hub angle THETA: K_ff q_f + G_ff q_f cos th + G_rf sin th = 0 gives
 * QF (nu), and the holding torque TAU (N m, may be NULL), for the configured dynamics (the
 * "reduced" model drops G_ff; "linear" has no gravity, so q_f = 0, tau = 0). At theta = pi/2
 * this is the static deflection q_f = -K_ff^-1 G_rf of (5.44). Returns 0, or -1 if gravity
 * cancels the beam's stiffness (buckling, upright arm). */
int flexarm_equilibrium(const flexarm_params_t *p, double theta, double *qf, double *tau);
/* Row c (nx) with y_alpha = c x = theta_dot + (alpha/L) v_dot(L) (7.4). */
void flexarm_alpha_output(const flexarm_params_t *p, double alpha, double *c);

/* --- modal and passivity analysis, linear model (7.1), whatever the plane -------------------- */

/* Undamped natural frequencies of M0 qdd + K q = 0, rigid mode left out, ascending, Hz
 * (FREQ_HZ: nu), and for each mode k the alpha_k = -L theta_k / v_k(L) at which it becomes
 * unobservable in y_alpha (ALPHA: nu, may be NULL; INFINITY if the mode does not move the
 * tip). Returns nu, or -1 if the eigensolver failed. */
int flexarm_modes(const flexarm_params_t *p, double *freq_hz, double *alpha);
/* The critical alpha for the configured nu, frictionless: the smallest positive alpha_k.
 *
 * Definition used by this project (digest §4.4 caveat, targets 7-9): in modal form
 *   G_alpha(s) = 1/(I_t s) + sum_k theta_k (theta_k + alpha v_k(L)/L) s / (s^2 + omega_k^2)
 * for mass-normalised system modes (theta_k, q_k), so G_alpha is reactive (passive) exactly
 * while every residue theta_k^2 + alpha theta_k v_k(L)/L >= 0, i.e. for alpha <= alpha_c =
 * min{alpha_k > 0}; at alpha_k a zero meets the pole +-j omega_k. For "bp" shapes this equals
 * the thesis's (7.13) min L beta_i / (I_t phi_i(L)); for other shapes the thesis's formula is
 * exact only for nu = 1 (flexarm_alpha_shapes gives it). INFINITY if no alpha_k is positive. */
double flexarm_alpha_critical(const flexarm_params_t *p);
/* The thesis's per-shape formula (7.13)/(7.20): alpha_i = L beta_i / (I_t phi_i(L)) (nu values;
 * INFINITY where phi_i(L) = 0). For "cp" shapes this is Proposition 8, exact only for nu = 1. */
void flexarm_alpha_shapes(const flexarm_params_t *p, double *alpha);
/* With the model's damping B = diag(b_m, kappa_e K_ff): the largest alpha with
 * Re G_alpha(j omega) >= 0 for every omega (positive-real test of Fig. 7.1, by a frequency sweep
 * from omega_1/1000 to 1000 omega_nu with golden-section refinement of each minimum; matches
 * the digest's 0.749648 / 0.748275 / 0.748297 to 1e-6).
 * Without damping it returns flexarm_alpha_critical(). */
double flexarm_alpha_passive(const flexarm_params_t *p);

#ifdef __cplusplus
}
#endif

#endif
