/* probe_stream.c - the expert's motion between the samples of the stream. */
#include "laws/probe_stream.h"

#include <stdint.h>
#include <string.h>
#include "laws/probe_law.h"
#include "sim/probe_geometry.h"
#include "sim/so3.h"

void probe_stream_init(probe_stream_t *st, int64_t break_us)
{
    memset(st, 0, sizeof *st);
    st->break_us = break_us;
}

static void insert(probe_stream_t *st, const probe_target_in_t *t)
{
    int i = st->n;
    while (i > 0 && st->sample[i - 1].utime > t->utime) i--;
    if (i > 0 && st->sample[i - 1].utime == t->utime) return; /* known */
    if (st->n == PROBE_STREAM_SAMPLES) {                      /* full: the oldest goes */
        if (i == 0) return;
        memmove(st->sample, st->sample + 1, sizeof st->sample[0] * (size_t)(--i));
        st->n--;
    }
    memmove(st->sample + i + 1, st->sample + i, sizeof st->sample[0] * (size_t)(st->n - i));
    st->sample[i].utime = t->utime;
    probe_rotation_of_euler((probe_euler_t){ t->psi, t->theta, t->phi }, st->sample[i].r);
    st->n++;
}

void probe_stream_offer(probe_stream_t *st, const probe_target_in_t *t, int n, int64_t now_us)
{
    for (int k = 0; k < n; k++) insert(st, &t[k]);
    int in_effect = 0; /* the last with utime <= now; two before it are kept for its tangent */
    while (in_effect + 1 < st->n && st->sample[in_effect + 1].utime <= now_us) in_effect++;
    int drop = in_effect - 2; /* the one in effect starts the segment; its tangent needs two more */
    if (drop > 0) {
        memmove(st->sample, st->sample + drop, sizeof st->sample[0] * (size_t)(st->n - drop));
        st->n -= drop;
    }
}

/* The rotation vector of sample B seen from sample A. */
static void delta(const probe_sample_t *a, const probe_sample_t *b, double w[3])
{
    double rel[3][3];
    so3_between(a->r, b->r, rel);
    so3_log(rel, w);
}

static bool joined(const probe_stream_t *st, int i, int j)
{
    return i >= 0 && j < st->n && st->sample[j].utime - st->sample[i].utime <= st->break_us;
}

/* The angular velocity at sample I (rad/s, in its frame), from I and the two before it: the
 * slope at I of the parabola through the three (one before: the chord; none: at rest). Only
 * samples up to I: a tangent never changes once its sample is known, so the motion stays
 * C1 as samples arrive with one sent ahead (teleop.lead_us = one period). */
static void tangent(const probe_stream_t *st, int i, double m[3])
{
    memset(m, 0, 3 * sizeof m[0]);
    if (!joined(st, i - 1, i)) return;
    double p1[3], p0[3], h2 = (double)(st->sample[i].utime - st->sample[i - 1].utime) * 1e-6;
    delta(&st->sample[i], &st->sample[i - 1], p1);
    if (!joined(st, i - 2, i - 1)) {
        for (int k = 0; k < 3; k++) m[k] = -p1[k] / h2;
        return;
    }
    double h1 = (double)(st->sample[i - 1].utime - st->sample[i - 2].utime) * 1e-6;
    delta(&st->sample[i], &st->sample[i - 2], p0);
    for (int k = 0; k < 3; k++) m[k] = p0[k] * h2 / (h1 * (h1 + h2)) - p1[k] * (h1 + h2) / (h1 * h2);
}

static void rotate(const double base[3][3], const double w[3], double r[3][3])
{
    double e[3][3];
    so3_exp(w, e);
    so3_mul(base, e, r);
}

/* Segment I's chord and tangents, from the cache when its samples are the same */
static const probe_segment_t *segment(probe_stream_t *st, int i)
{
    probe_segment_t *g = &st->segment;
    int64_t key[4];
    for (int k = 0; k < 4; k++) key[k] = i - 2 + k >= 0 && i - 2 + k < st->n ? st->sample[i - 2 + k].utime : INT64_MIN;
    if (!memcmp(key, g->key, sizeof key)) return g;
    memcpy(g->key, key, sizeof key);
    delta(&st->sample[i], &st->sample[i + 1], g->p);
    tangent(st, i, g->ma);
    tangent(st, i + 1, g->mb);
    /* MB is an angular velocity at R_b; in R_a's tangent space, at p, it is J_r(p)^-1 MB, to
     * first order MB + p x MB / 2 (R_a's own tangent, at 0, needs nothing) */
    const double *p = g->p, *mb = g->mb;
    double pxm[3] = { p[1] * mb[2] - p[2] * mb[1], p[2] * mb[0] - p[0] * mb[2], p[0] * mb[1] - p[1] * mb[0] };
    for (int k = 0; k < 3; k++) g->mb[k] += pxm[k] / 2;
    return g;
}

probe_stream_kind_t probe_stream_at(probe_stream_t *st, int64_t t_us, double r[3][3])
{
    if (st->n == 0) return PROBE_STREAM_NONE;
    const probe_sample_t *first = &st->sample[0], *last = &st->sample[st->n - 1];
    if (t_us <= first->utime) {
        memcpy(r, first->r, sizeof first->r);
        return PROBE_STREAM_HELD;
    }
    if (t_us >= last->utime) { /* past the newest: on at its angular velocity for one period */
        int i = st->n - 1;
        if (!joined(st, i - 1, i)) {
            memcpy(r, last->r, sizeof last->r);
            return PROBE_STREAM_HELD;
        }
        int64_t period = last->utime - st->sample[i - 1].utime, ahead = t_us - last->utime;
        bool beyond = ahead > period;
        double m[3], w[3];
        tangent(st, i, m);
        for (int k = 0; k < 3; k++) w[k] = m[k] * (double)(beyond ? period : ahead) * 1e-6;
        rotate(last->r, w, r);
        return beyond ? PROBE_STREAM_HELD : PROBE_STREAM_EXTRAPOLATED;
    }
    int i = 0;
    while (st->sample[i + 1].utime <= t_us) i++;
    const probe_sample_t *a = &st->sample[i], *b = &st->sample[i + 1];
    if (!joined(st, i, i + 1)) {
        memcpy(r, a->r, sizeof a->r);
        return PROBE_STREAM_HELD;
    }
    double dt = (double)(b->utime - a->utime) * 1e-6, s = (double)(t_us - a->utime) * 1e-6 / dt, h[3];
    const probe_segment_t *g = segment(st, i);
    const double *p = g->p, *ma = g->ma, *mb = g->mb;
    /* Hermite basis: h00 = 2s^3 - 3s^2 + 1 (p0 = 0), h10 = s^3 - 2s^2 + s, h01 = -2s^3 + 3s^2, h11 = s^3 - s^2 */
    double s2 = s * s, s3 = s2 * s, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
    for (int k = 0; k < 3; k++) h[k] = h10 * dt * ma[k] + h01 * p[k] + h11 * dt * mb[k];
    rotate(a->r, h, r);
    return PROBE_STREAM_INTERPOLATED;
}
