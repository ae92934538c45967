/* stream.h - teleop's stream: the samples of a CSV script (joint targets, or an expert's probe
 * scan) at teleop.rate_hz, each sent lead_us before it takes effect and carrying that time as its
 * utime and the time of the next one as its next_utime (a lockstep controller waits for a target
 * that is late). The last sample is the script's end itself, so a script ends exactly where it
 * says; with loop the script plays again and again, its time running on. Time is injected: the
 * caller passes the clock (the plant's state time in lockstep, the wall clock in real time), and
 * each due sample goes to the caller's callback; the stream itself never touches a bus. */
#ifndef HILRIG_TELEOP_STREAM_H
#define HILRIG_TELEOP_STREAM_H

#include <stdbool.h>
#include <stdint.h>
#include "core/err.h"
#include "core/msg.h"
#include "core/script.h"
#include "rig_probe_target_t.h"
#include "sim/model.h"

typedef struct {
    const script_t *script; /* the caller's, outliving the stream */
    const model_t *model;   /* the rig's joints: a joint script's columns, in order */
    const char *rig_name;   /* named in the columns' error */
    double rate_hz;         /* samples per second */
    int64_t lead_us;        /* a sample is sent this long before it takes effect */
    bool feed_forward;      /* joint targets carry the script's slope and its change */
    bool loop;
    /* one call per sample due, in order; a probe scan goes to probe_target, joints to joint_target */
    void (*joint_target)(void *user, const msg_joint_target_t *m);
    void (*probe_target)(void *user, const rig_probe_target_t *m);
    void *user;
} stream_config_t;

typedef struct {
    stream_config_t cfg;
    bool probe;         /* the script is a probe scan: time,psi,theta,phi,force,engage */
    int64_t start_us;   /* utime of script time 0 */
    int64_t sample;     /* next sample index: the number sent so far */
    int64_t end_sample; /* the last sample's index; INT64_MAX when looping */
    msg_joint_target_t target;
} stream_t;

/* Checks the script's columns against the rig (its joints, or a probe scan) and the rate.
 * Returns 0, or -1 with the reason in ERR. The stream starts with stream_start. */
int stream_init(stream_t *s, const stream_config_t *cfg, char err[ERR_LEN]);
/* Script time 0 takes effect at START_US: 0 in lockstep (what is due then goes out before the
 * plant's first state), the wall clock plus one lead in real time. */
void stream_start(stream_t *s, int64_t start_us);
/* Moves what is still to come DT_US later: the stream goes on from where it held (a pause). */
void stream_shift(stream_t *s, int64_t dt_us);
/* Sends every sample due by NOW_US (its utime - lead_us <= NOW_US). Returns stream_due_us. */
int64_t stream_process(stream_t *s, int64_t now_us);
/* When the next sample is due to be sent (before the start in lockstep: a lead ahead of time 0);
 * INT64_MAX once done. */
int64_t stream_due_us(const stream_t *s);
/* The last sample has been sent (never when looping). */
bool stream_done(const stream_t *s);
/* The samples sent so far. */
int64_t stream_sent(const stream_t *s);

#endif
