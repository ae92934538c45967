/* force_queue.h - RIG_FORCE messages waiting for their utime in the sim backend, oldest first.
 * Each queued change owns its values (copied when queued, the names resolved to the model's
 * force indices then): what is queued later never changes what waits. A fixed ring of
 * FORCE_QUEUE_CAPACITY: nothing allocates, queueing and applying are O(values). */
#ifndef HILRIG_FORCE_QUEUE_H
#define HILRIG_FORCE_QUEUE_H

#include <stdint.h>
#include "rig_force_t.h"
#include "sim/model.h"

#define FORCE_QUEUE_CAPACITY 16

typedef struct {
    int64_t utime; /* when it takes effect */
    int num_values;
    int force[MODEL_MAX_F]; /* the model's force index of each value */
    double value[MODEL_MAX_F];
} force_change_t;

typedef struct {
    force_change_t change[FORCE_QUEUE_CAPACITY]; /* change[(head + i) % capacity], i < count */
    int head, count;
} force_queue_t;

void force_queue_init(force_queue_t *q);
/* Queues a copy of MSG. Returns 0, or -1 (nothing queued) when the queue is full, MSG has more
 * than MODEL_MAX_F values, a name is none of M's forces or a value is not finite. */
int force_queue_push(force_queue_t *q, const model_t *m, const rig_force_t *msg);
/* Writes into F (the model's nf forces) every queued change whose utime <= NOW, oldest first, and
 * drops it; each value holds until a later change replaces it. A change not yet due holds back
 * those queued after it. Returns how many were applied. */
int force_queue_apply(force_queue_t *q, int64_t now, double *f);

#endif
