/* rttg.h - the event-controlled real-time trajectory generator (RTTG / OTG) of Jlassi (2013),
 * Part III ch.2, with the penducobot's signed-threshold variant (III.3.2.2) and the hysteresis
 * of III.4.3.1 (docs/sources.md, comanipulation §2).
 *
 * Two discrete states, four phases in a fixed cycle (Fig. 2.3, 2.4):
 *   Sigma_imm:  phi_stop (V = 0)  --h_r-->  Sigma_mouv: phi_rise (eps_rise) -> phi_cruise (V0)
 *   Sigma_mouv: --h_f--> Sigma_imm: phi_fall (eps_fall) -> phi_stop
 * on the first-order low-pass filtered human force F_f (a Schmitt trigger):
 *   h_r: |F_f| >= f_th while immobile,  h_f: |F_f| < f_th_minus while moving (f_th_minus <= f_th).
 * Signed variant (penducobot, III.3.2.7): the input is the signed normal force <F, v_theta>;
 *   start CCW when F_f >= +f_th (h_r+), CW when F_f <= -f_th (h_f-); while moving with sense s,
 *   stop when s F_f < f_th_minus (h_f+ / h_r-, and a reversal). omega0~ = s |omega0|.
 *
 * Profile (III.2.2.1), evaluated in closed form from the last event time t0 (not integrated):
 *   V(t) = V_i + (V_f - V_i) b(s),  b(s) = 10 s^3 - 15 s^4 + 6 s^5,  s = (t - t0) / T in [0, 1]
 *   rise: T = eps_rise, V_f = V0;  fall: T = eps_fall, V_f = 0;  V(t) = V_f once s >= 1.
 * V_i := the profile's value at the event (continuity when a transient is interrupted: digest
 * §2.7), not Table 2.1's 0 / V0; the fall uses 1 - b (Table 2.1's fall line is a typo, §6).
 * Planar variant: Xd' = V u, u = F_f / |F_f| (colinear with the filtered force, same sense:
 * III.2.2.2; no atan, so the sense is kept), u frozen at its last value in motion during the
 * fall (the thesis leaves it open, §2.6). The speed is continuous through every event; the
 * direction follows the force, so a push in another direction during a fall turns the velocity
 * at once (colinearity first, as the thesis asks). |Xd'| <= V0 holds by construction (V is a
 * convex combination of values in [0, V0]); a runtime check clamps and counts violations.
 *
 * Desired position: the arc length D(t) = Int V is exact in closed form (B(s) = 5/2 s^4 - 3 s^5
 * + s^6). Signed variant: theta_d = theta_event + D(t - t0), exact (no accumulation). Planar:
 * Xd advances each sample by the exact arc-length increment along the mean of the previous and
 * current directions (exact for a fixed direction, second order in the turn per sample).
 * Desired acceleration, analytic: Xd'' = V' u + V theta_h' u_perp, theta_h' = F_f x F_f' /
 * |F_f|^2 with F_f' the filter's own rate ((1 - a) / (a T) (F - F_f), a = exp(-2 pi f_c T):
 * exact on a ramp, 2 pi f_c (F - F_f) as T -> 0); 0 with the filter off (a sampled direction
 * has no rate). The thesis instead Euler-integrates Xd' and differentiates it numerically.
 *
 * V0 is always the interaction point's speed in m/s: the signed variant generates the angle
 * with omega0 = V0 / radius (penducobot: radius = L, so |Xd'| = L |theta_d'|). It must not
 * exceed 0.25 m/s (ISO 10218 as quoted in III.2.1.2): rttg_init() refuses a larger V0.
 *
 * Caller-owned struct, time injected in microseconds, no allocation, no printing. */
#ifndef HILRIG_RTTG_H
#define HILRIG_RTTG_H

#include <float.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include "core/config.h"

#define RTTG_ISO_SPEED_LIMIT 0.25 /* m/s, ISO 10218 collaborative end-effector speed */

typedef struct {
    double f_th;       /* N, start threshold (law.rttg.f_th) */
    double f_th_minus; /* N, stop threshold, 0 < f_th_minus <= f_th (law.rttg.f_th_minus) */
    double V0;         /* m/s, cruise speed of the interaction point (law.rttg.V0) */
    double eps_rise;   /* s, rise duration (law.rttg.eps_rise) */
    double eps_fall;   /* s, fall duration (law.rttg.eps_fall) */
    double filter_hz;  /* Hz, first-order low-pass on the force; 0: off (law.rttg.filter_hz) */
    /* Not config keys (zero from a config load): */
    double radius;      /* m; > 0: signed variant on an angle, omega0 = V0 / radius (set by the
                           law from its model: the penducobot's L); 0: planar variant */
    double speed_limit; /* m/s; 0: RTTG_ISO_SPEED_LIMIT (law.rttg.speed_limit). Raising it is
                           only for reproducing the thesis' runs (omega0 = 0.2 rad/s at L = 5 m
                           is 1 m/s): no shipped rig file does */
} rttg_params_t;

typedef enum { RTTG_STOP, RTTG_RISE, RTTG_CRUISE, RTTG_FALL } rttg_phase_t;

enum {                           /* rttg_out_t.events bits, one step's */
       RTTG_EVENT_RISE = 1,      /* h_r (h_r+ or h_f- signed): enters Sigma_mouv, phi_rise */
       RTTG_EVENT_FALL = 2,      /* h_f (h_f+ or h_r- signed): enters Sigma_imm, phi_fall */
       RTTG_EVENT_CRUISE = 4,    /* rise over: phi_cruise */
       RTTG_EVENT_STOP = 8,      /* fall over: phi_stop */
       RTTG_EVENT_BAD_INPUT = 16 /* non-finite force (taken as zero) or negative dt (taken as 0) */
};

typedef struct {
    double x[2], v[2], a[2]; /* desired task position (m), velocity (m/s), acceleration (m/s^2);
                                signed variant: [0] = angle (rad, rad/s, rad/s^2), [1] = 0 */
    double profile;          /* V(t) in the profile's unit (m/s planar, signed rad/s) */
    double speed;            /* |Xd'| of the interaction point, m/s: <= V0 */
    double force[2];         /* filtered force (N); signed variant: [0] the signed normal force */
    double direction[2];     /* planar: u, the unit direction of motion (frozen in the fall);
                                signed: [0] = the sense s (+1 CCW, -1 CW) */
    double since_event;      /* s since the last h_r / h_f (or reset) */
    rttg_phase_t phase;
    unsigned events; /* RTTG_EVENT_* of this step */
} rttg_out_t;

typedef struct {
    rttg_params_t p;
    double vmax;              /* cruise value of the profile: V0 or V0 / radius */
    int64_t t_us, t0_us;      /* time since reset, last event */
    bool moving;              /* Sigma_mouv */
    double vi, vf, period;    /* current segment: V from vi to vf over period (s) from t0 */
    double anchor[2];         /* desired position at t0 (signed variant: [0]) */
    double x[2];              /* desired position at t */
    double dist;              /* D(t - t0): arc length since the event */
    double u[2];              /* planar: direction; signed: u[0] = sense */
    double ff[2], ff_rate[2]; /* filtered force and its rate */
    long rises, falls;        /* events since init */
    long violations;          /* speed-bound clamps (should stay 0) */
    long bad_inputs;
    rttg_out_t out; /* the last step's output */
} rttg_t;

/* The law.rttg.* fields at byte offset BASE of an enclosing struct, for a law's own table. */
/* a table, one field a line */
/* clang-format off */
#define RTTG_CONFIG_FIELDS(BASE)                                                                 \
    { "law.rttg.f_th", CONFIG_DOUBLE, (BASE) + offsetof(rttg_params_t, f_th), 0, DBL_MIN, 1e4, "1" }, \
    { "law.rttg.f_th_minus", CONFIG_DOUBLE, (BASE) + offsetof(rttg_params_t, f_th_minus), 0, DBL_MIN, 1e4,     \
      "0.75" },                                                                                      \
    { "law.rttg.V0", CONFIG_DOUBLE, (BASE) + offsetof(rttg_params_t, V0), 0, DBL_MIN, 1e3, "0.1" },  \
    { "law.rttg.eps_rise", CONFIG_DOUBLE, (BASE) + offsetof(rttg_params_t, eps_rise), 0, 1e-3, 100, "0.3" }, \
    { "law.rttg.eps_fall", CONFIG_DOUBLE, (BASE) + offsetof(rttg_params_t, eps_fall), 0, 1e-3, 100, "0.3" }, \
    { "law.rttg.filter_hz", CONFIG_DOUBLE, (BASE) + offsetof(rttg_params_t, filter_hz), 0, 0, 1e4, "20" }, \
    { "law.rttg.speed_limit", CONFIG_DOUBLE, (BASE) + offsetof(rttg_params_t, speed_limit), 0, 0, 10, "0" }
#define RTTG_NUM_CONFIG_FIELDS 7
/* clang-format on */

/* The law.rttg.* keys into an rttg_params_t (radius is left alone). Defaults:
 * f_th 1 N, f_th_minus 0.75 N, eps 0.3 s (two-arm robot, III.4.3.1-2; the penducobot's rig file
 * sets 4.475 / 4.475 N, 0.6 / 0.3 s, III.3.3); V0 0.1 m/s [assumption: the thesis gives no value;
 * below the ISO 0.25 m/s]; filter 20 Hz [assumption: the thesis filters nothing; intentional
 * motion reaches 6 Hz (Miyoshi & Murata, III.2), which a 20 Hz first order passes at 96 %]. */
const config_field_t *rttg_config_fields(size_t *n);

/* Checks P (the config ranges, f_th_minus <= f_th, radius >= 0, V0 <= the speed limit).
 * Returns 0, or -1 with a message naming the offending key. */
int rttg_check(const rttg_params_t *p, char err[ERR_LEN]);
/* Checks P, then rttg_reset(r, 0). Returns 0, or -1 with the rttg_check() message. */
int rttg_init(rttg_t *r, const rttg_params_t *p, char err[ERR_LEN]);
/* Phase stop at desired position X0 (signed: angle X0[0]), time 0, filter at zero force. */
void rttg_reset(rttg_t *r, const double x0[2]);
/* Stops at X at once, time and filter kept: the velocity reference drops to zero without a
 * fall (a jump of at most V0). For a law whose reference meets a workspace limit; a force still
 * above f_th starts a new rise on the next sample. */
void rttg_hold(rttg_t *r, const double x[2]);
/* One sample DT_US after the previous one, with the measured force at the interaction point
 * (planar: base-frame F (N); signed variant: rttg_step_signed with <F, v_theta> (N)). Fills
 * OUT (may be NULL; r->out always holds it). Returns 0, or -1 (RTTG_EVENT_BAD_INPUT) when the
 * force was not finite (taken as zero: the robot stops) or DT_US < 0 (taken as 0). A planar
 * step on a signed generator or the reverse returns -1 and changes nothing. */
int rttg_step(rttg_t *r, int64_t dt_us, const double force[2], rttg_out_t *out);
int rttg_step_signed(rttg_t *r, int64_t dt_us, double force, rttg_out_t *out);
/* The current segment evaluated AHEAD_S seconds after the last step (no state change; no event
 * can happen before the next sample, so this is the reference until then; planar: the
 * direction held). For feed-forward between samples and the inversion module's integration. */
void rttg_sample(const rttg_t *r, double ahead_s, rttg_out_t *out);

/* The closed-form profile from VI to VF over PERIOD seconds at TAU seconds after its start
 * (TAU <= 0: the start; TAU >= PERIOD: VF): value V, its first two time derivatives (DV the
 * acceleration, DDV the jerk) and the distance Int_0^TAU V. Any output may be NULL. */
void rttg_profile(double vi, double vf, double period, double tau, double *v, double *dv, double *ddv, double *dist);

#endif
