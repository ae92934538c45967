#include "force_queue.h"
#include <math.h>
#include <string.h>
#include "core/limits.h"

void force_queue_init(force_queue_t *q, int64_t max_lead_us, double max_force)
{
    memset(q, 0, sizeof *q);
    q->max_lead_us = max_lead_us;
    q->max_force = max_force;
}

int force_queue_push(force_queue_t *q, const model_t *m, const rig_force_t *msg, int64_t now_us)
{
    if (q->count == FORCE_QUEUE_CAPACITY || msg->num_values < 0 || msg->num_values > MODEL_MAX_F) return -1;
    if (msg->utime < 0 || limit_ahead_by_more(msg->utime, now_us, q->max_lead_us)) return -1;
    force_change_t c = { .utime = msg->utime, .num_values = msg->num_values };
    for (int i = 0; i < msg->num_values; i++) {
        c.force[i] = -1;
        for (int j = 0; j < m->nf && c.force[i] < 0; j++)
            if (!strcmp(msg->name[i], m->force_name[j])) c.force[i] = j;
        if (c.force[i] < 0 || !(fabs(msg->value[i]) <= q->max_force)) return -1; /* NaN fails too */
        c.value[i] = msg->value[i];
    }
    int i = q->count++;
    for (; i > 0 && q->change[i - 1].utime > c.utime; i--) q->change[i] = q->change[i - 1]; /* after equals */
    q->change[i] = c;
    return 0;
}

int force_queue_apply(force_queue_t *q, int64_t now, double *f)
{
    int due = 0;
    for (; due < q->count && q->change[due].utime <= now; due++) {
        const force_change_t *c = &q->change[due];
        for (int i = 0; i < c->num_values; i++) f[c->force[i]] = c->value[i];
    }
    memmove(q->change, q->change + due, sizeof q->change[0] * (size_t)(q->count - due));
    q->count -= due;
    return due;
}
