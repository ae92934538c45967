/* probe_law.h - the tele-echography law (probe.md): the expert's probe orientation through the
 * inverse geometric model (lib/sim/probe_geometry.h), joint speed and acceleration limited, into the
 * cascade of each rotary axis; axis T by an admittance on the contact force. Engagement as dVRK
 * does it: the arm follows only while the stream says engage and after the target and the
 * actual orientation have agreed within engage_angle; a stream older than stream_timeout holds
 * the arm (still engaged), which resumes from where it is when the stream returns (the rate
 * limiter starts from the held set-point: no jump).
 * The orientation followed is the expert's motion (probe_stream.h: the samples joined smoothly on
 * SO(3)) at the plant's time less law.probe.playout_us, through the inverse model; its joint
 * speed (the same motion a tick later, through the inverse model: J^-1 of the angular velocity,
 * with the model's continuity rules near the singularity) is the set-point's feed-forward. The
 * limiter brakes relative to that moving goal, so that engagement converges onto the moving
 * expert at a bounded acceleration, then tracks. */
#ifndef HILRIG_PROBE_LAW_H
#define HILRIG_PROBE_LAW_H

#include <stdbool.h>
#include <stdint.h>
#include "laws/cascade.h"
#include "core/config.h"
#include "core/msg.h"
#include "sim/models/probe.h"
#include "laws/probe_stream.h"
#include "sim/probe_geometry.h"

#define PROBE_STREAM_TIMEOUT_US 100000 /* law.probe.stream_timeout_us's default */

typedef struct {
    double engage_angle; /* rad */
    int64_t stream_timeout_us;
    double max_speed;        /* rad/s per rotary joint */
    double max_acceleration; /* rad/s^2 */
    double force_gain;       /* T admittance, m/s per N of force error */
    double max_travel_speed; /* m/s on T */
    int64_t playout_us;      /* the expert's motion is followed this much behind the plant's time */
} probe_law_params_t;

typedef struct probe_target_in { /* law.h names it */
    int64_t utime, seq;
    double psi, theta, phi, contact_force;
    bool engage;
} probe_target_in_t;

typedef struct {
    probe_law_params_t p;
    const probe_params_t *model;
    probe_stops_t stops;
    cascade_t axis[PROBE_AXES];
    double set[PROBE_AXES], rate[PROBE_AXES]; /* the rate-limited set-points */
    probe_stream_t stream;                    /* the expert's motion (interpolated samples) */
    probe_stream_kind_t followed;             /* how the last step's orientation was had */
    bool engaged, stale, projected;
    double angle; /* the expert's orientation (as followed) vs the actual one, rad */
} probe_law_t;

const config_field_t *probe_law_config_fields(size_t *n);
int probe_law_init(probe_law_t *law, const probe_law_params_t *p, const probe_params_t *model,
                   const pid_gains_t *position, const pid_gains_t *speed, char err[ERR_LEN]);
void probe_law_enable(probe_law_t *law, const msg_state_t *s);
/* One tick: voltages U[4]. TARGET is the target in effect (NULL: no stream yet), AHEAD[0..N)
 * those sent ahead of it (teleop.lead_us), in utime order: the samples of the expert's motion. */
void probe_law_step(probe_law_t *law, int64_t dt_us, const msg_state_t *s, const probe_target_in_t *target,
                    const probe_target_in_t *ahead, int n_ahead, double *u);

#endif
