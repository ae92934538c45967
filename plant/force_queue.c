#include "force_queue.h"
#include <math.h>
#include <string.h>

void force_queue_init(force_queue_t *q) { memset(q, 0, sizeof *q); }

int force_queue_push(force_queue_t *q, const model_t *m, const rig_force_t *msg)
{
    if (q->count == FORCE_QUEUE_CAPACITY || msg->num_values < 0 || msg->num_values > MODEL_MAX_F) return -1;
    force_change_t *c = &q->change[(q->head + q->count) % FORCE_QUEUE_CAPACITY];
    for (int i = 0; i < msg->num_values; i++) {
        c->force[i] = -1;
        for (int j = 0; j < m->nf && c->force[i] < 0; j++)
            if (!strcmp(msg->name[i], m->force_name[j])) c->force[i] = j;
        if (c->force[i] < 0 || !isfinite(msg->value[i])) return -1; /* the free slot only: nothing queued */
        c->value[i] = msg->value[i];
    }
    c->utime = msg->utime;
    c->num_values = msg->num_values;
    q->count++;
    return 0;
}

int force_queue_apply(force_queue_t *q, int64_t now, double *f)
{
    int applied = 0;
    for (; q->count > 0 && q->change[q->head].utime <= now; applied++) {
        const force_change_t *c = &q->change[q->head];
        for (int i = 0; i < c->num_values; i++) f[c->force[i]] = c->value[i];
        q->head = (q->head + 1) % FORCE_QUEUE_CAPACITY;
        q->count--;
    }
    return applied;
}
