/* force_queue.h - RIG_FORCE messages waiting for their utime in the sim backend, in utime order
 * (of two at one utime, the one queued first first). Each queued change owns its values (copied
 * when queued, the names resolved to the model's force indices then): what is queued later never
 * changes what waits. A change is refused when it is dated more than max_lead_us after the
 * plant's time, or a value is beyond +-max_force: a far-future change held the head of the queue
 * for good, and a finite but absurd force (1e300 N) made the integrator fail (issue 12, D5, D7).
 * A fixed array of FORCE_QUEUE_CAPACITY: nothing allocates, queueing and applying are
 * O(capacity + values). */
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
    force_change_t change[FORCE_QUEUE_CAPACITY]; /* change[i], i < count, in utime order */
    int count;
    int64_t max_lead_us; /* how far after the plant's time a change may take effect */
    double max_force;    /* the largest |value| taken */
} force_queue_t;

void force_queue_init(force_queue_t *q, int64_t max_lead_us, double max_force);
/* Queues a copy of MSG at plant time NOW_US. Returns 0, or -1 (nothing queued) when the queue is
 * full, MSG has more than MODEL_MAX_F values, a name is none of M's forces, a value is not finite
 * or beyond +-max_force, or its utime is negative or more than max_lead_us after NOW_US. */
int force_queue_push(force_queue_t *q, const model_t *m, const rig_force_t *msg, int64_t now_us);
/* Writes into F (the model's nf forces) every queued change whose utime <= NOW, in utime order,
 * and drops it; each value holds until a later change replaces it. Returns how many were
 * applied. */
int force_queue_apply(force_queue_t *q, int64_t now, double *f);

#endif
