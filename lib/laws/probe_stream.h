/* probe_stream.h - the expert's stream of probe orientations as a motion: the samples known now
 * (the one in effect, those sent ahead: teleop.lead_us) and the two before, and the rotation at
 * any time between them, smooth on SO(3):
 *   between samples i and i+1 a cubic Hermite on the log map seen from R_i,
 *     R(t) = R_i exp(h(s)),  s = (t - t_i) / (t_{i+1} - t_i),
 *     h = H10(s) dt m_i + H01(s) p + H11(s) dt m_{i+1},  p = log(R_i^T R_{i+1}),
 *   with the tangent m_k at each sample the slope of the parabola through it and the two before
 *   (the chord with one before; at rest with none), so that R passes through every sample with a
 *   continuous angular velocity once one sample is known ahead (teleop.lead_us = one period);
 *   past the newest sample the motion goes on at its last angular velocity for at most one sample
 *   period, then holds (a late or lost sample); before the first it holds the first.
 * Samples further apart than BREAK_US (a restarted stream, a cut) are not joined: the motion holds
 * each until the next. Caller-owned, no allocation. */
#ifndef HILRIG_PROBE_STREAM_H
#define HILRIG_PROBE_STREAM_H

#include <stdbool.h>
#include <stdint.h>

#define PROBE_STREAM_SAMPLES 24 /* two before, the one in effect, and up to the intake's 16 ahead */

typedef struct probe_target_in probe_target_in_t; /* laws/probe_law.h */

typedef struct {
    int64_t utime;
    double r[3][3];
} probe_sample_t;

typedef struct {
    int64_t key[4];            /* the utimes of the samples a segment depends on (its two, two before) */
    double p[3], ma[3], mb[3]; /* its chord and end tangents (in its first sample's frame) */
} probe_segment_t;

typedef struct {
    probe_sample_t sample[PROBE_STREAM_SAMPLES]; /* utime order */
    int n;
    int64_t break_us;
    probe_segment_t segment; /* the last segment used: a tick needs its logs once, not each time */
} probe_stream_t;

typedef enum {
    PROBE_STREAM_NONE,         /* no sample yet */
    PROBE_STREAM_INTERPOLATED, /* between two samples */
    PROBE_STREAM_EXTRAPOLATED, /* past the newest, within one period */
    PROBE_STREAM_HELD,         /* before the first, past the extrapolation, or across a break */
} probe_stream_kind_t;

void probe_stream_init(probe_stream_t *st, int64_t break_us);
/* Adds the targets T[0..N) (any order) not yet known (by utime), then forgets the samples no
 * longer needed for times from NOW_US on (all but the two before the one in effect at NOW_US:
 * the segment starts at the one in effect, its tangent needs the two before). */
void probe_stream_offer(probe_stream_t *st, const probe_target_in_t *t, int n, int64_t now_us);
/* The rotation at T_US into R. */
probe_stream_kind_t probe_stream_at(probe_stream_t *st, int64_t t_us, double r[3][3]);

#endif
