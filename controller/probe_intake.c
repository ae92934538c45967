#include "probe_intake.h"
#include <math.h>
#include <string.h>
#include "core/limits.h"

void probe_intake_init(probe_intake_t *in, const link_key_t *key, int64_t stream_timeout_us, int64_t max_lead_us)
{
    *in = (probe_intake_t){ .key = key,
                            .stream_timeout_us = stream_timeout_us,
                            .max_lead_us = max_lead_us,
                            .newest = { .seq = -1 },
                            .current = { .seq = -1 } };
    promise_chain_init(&in->chain);
}

/* Overtaken on the way by a later target, and still to take effect: new all the same. */
static bool overtaken(const probe_intake_t *in, const rig_probe_target_t *m, int64_t now_us)
{
    if (m->seq <= in->current.seq || m->utime <= now_us || (in->current.seq >= 0 && m->utime <= in->current.utime))
        return false;
    for (int i = 0; i < in->num_pending; i++)
        if (in->pending[i].seq == m->seq) return false;
    return true;
}

static bool same(const probe_target_in_t *t, const rig_probe_target_t *m)
{
    return t->seq == m->seq && t->utime == m->utime && t->psi == m->psi && t->theta == m->theta && t->phi == m->phi &&
           t->contact_force == m->contact_force && t->engage == m->engage;
}

/* The very target again, waiting or in effect: a resend, taken once. */
static bool held(const probe_intake_t *in, const rig_probe_target_t *m)
{
    if (in->current.seq >= 0 && same(&in->current, m)) return true;
    for (int i = 0; i < in->num_pending; i++)
        if (same(&in->pending[i], m)) return true;
    return false;
}

static probe_verdict_t judge(const probe_intake_t *in, const rig_probe_target_t *m, int64_t now_us)
{
    if (!isfinite(m->psi) || !isfinite(m->theta) || !isfinite(m->phi) || !isfinite(m->contact_force))
        return PROBE_INVALID;
    /* checked before any arithmetic on it (issue 12, D9: utime INT64_MAX overflowed below) */
    if (!limit_time_ok(m->utime) || (now_us >= 0 && limit_ahead_by_more(m->utime, now_us, in->max_lead_us)))
        return PROBE_INVALID;
    /* unauthenticated, a copy is a resend; with a key it cannot be told from a replay, and is one */
    if (!in->key && held(in, m)) return PROBE_DUPLICATE;
    /* newer: a higher seq, or a stream begun again (a restarted teleop counts from 0) */
    bool newer = in->newest.seq < 0 || m->seq > in->newest.seq || m->utime > in->newest.utime + in->stream_timeout_us ||
                 overtaken(in, m, now_us);
    if (in->key) {
        if (link_unsigned(m)) return PROBE_UNSIGNED;
        if (!link_verify(in->key, m)) return PROBE_FORGED;
        /* authentic: only what is new, and only while fresh, may move the arm */
        if (!newer || (now_us >= 0 && now_us - m->utime > in->stream_timeout_us)) return PROBE_REPLAYED;
    } else if (!newer) {
        return PROBE_OUT_OF_ORDER;
    }
    return PROBE_ACCEPTED;
}

probe_verdict_t probe_intake_offer(probe_intake_t *in, const rig_probe_target_t *m, int64_t now_us)
{
    probe_verdict_t v = judge(in, m, now_us);
    in->count[v]++;
    if (v == PROBE_ACCEPTED) {
        probe_target_in_t t = { .utime = m->utime,
                                .seq = m->seq,
                                .psi = m->psi,
                                .theta = m->theta,
                                .phi = m->phi,
                                .contact_force = m->contact_force,
                                .engage = m->engage };
        bool restarted = in->newest.seq >= 0 && m->seq <= in->newest.seq && !overtaken(in, m, now_us);
        if (restarted) promise_chain_restart(&in->chain);
        promise_chain_add(&in->chain, m->utime, m->next_utime);
        if (in->newest.seq < 0 || m->seq > in->newest.seq || restarted) in->newest = t;
        if (in->num_pending == PROBE_INTAKE_QUEUE) { /* drop the oldest: the newer ones matter */
            memmove(in->pending, in->pending + 1, sizeof in->pending[0] * (PROBE_INTAKE_QUEUE - 1));
            in->num_pending--;
            in->overflowed++;
        }
        int i = in->num_pending++;
        for (; i > 0 && in->pending[i - 1].utime > t.utime; i--) in->pending[i] = in->pending[i - 1];
        in->pending[i] = t;
    }
    return v;
}

const probe_target_in_t *probe_intake_at(probe_intake_t *in, int64_t now_us)
{
    while (in->num_pending > 0 &&
           limit_ahead_by_more(in->pending[in->num_pending - 1].utime, now_us, in->max_lead_us)) {
        in->num_pending--; /* the latest are last */
        in->dropped++;
    }
    promise_chain_advance(&in->chain, now_us);
    int due = 0;
    while (due < in->num_pending && in->pending[due].utime <= now_us) due++;
    if (due) {
        in->current = in->pending[due - 1];
        memmove(in->pending, in->pending + due, sizeof in->pending[0] * (size_t)(in->num_pending - due));
        in->num_pending -= due;
    }
    return in->current.seq >= 0 ? &in->current : NULL;
}

bool probe_intake_ready(const probe_intake_t *in, int64_t now_us) { return promise_chain_ready(&in->chain, now_us); }

void probe_intake_give_up(probe_intake_t *in) { promise_chain_give_up(&in->chain); }

void probe_intake_expect(probe_intake_t *in, int64_t from_us) { promise_chain_announce(&in->chain, from_us); }

const probe_target_in_t *probe_intake_newest(const probe_intake_t *in)
{
    return in->newest.seq >= 0 ? &in->newest : NULL;
}

const probe_target_in_t *probe_intake_ahead(const probe_intake_t *in, int64_t until_us, int *n)
{
    *n = 0;
    while (*n < in->num_pending && in->pending[*n].utime <= until_us) (*n)++;
    return in->pending;
}

const char *probe_verdict_name(probe_verdict_t v)
{
    static const char *const names[PROBE_VERDICTS] = { "accepted", "invalid",  "out of order", "unsigned",
                                                       "forged",   "replayed", "duplicate" };
    return v < PROBE_VERDICTS ? names[v] : "?";
}
