#include "targets.h"
#include <math.h>
#include <string.h>
#include "core/limits.h"

void targets_init(targets_t *t, int num_joints, int64_t max_lead_us)
{
    memset(t, 0, sizeof *t);
    t->num_joints = num_joints;
    promise_chain_init(&t->chain);
    t->max_lead_us = max_lead_us;
    t->now_us = -1;
}

static bool too_far_ahead(const targets_t *t, int64_t utime)
{
    return t->now_us >= 0 && limit_ahead_by_more(utime, t->now_us, t->max_lead_us);
}

/* The same target again (its seq and time): one held already, waiting or in effect. */
static bool held(const targets_t *t, const msg_joint_target_t *target)
{
    if (t->have_current && t->current.seq == target->seq && t->current.utime == target->utime) return true;
    for (int i = 0; i < t->count; i++)
        if (t->pending[i].seq == target->seq && t->pending[i].utime == target->utime) return true;
    return false;
}

bool targets_offer(targets_t *t, const msg_joint_target_t *target)
{
    if (target->num_joints == t->num_joints && held(t, target)) { /* a lockstep resend: taken once */
        t->duplicates++;
        return true;
    }
    if (target->num_joints != t->num_joints || t->count == TARGETS_CAPACITY) return false;
    if (!limit_time_ok(target->utime) || too_far_ahead(t, target->utime)) return false;
    if (t->have_current && target->utime < t->current.utime) return false; /* late: would step back */
    for (int j = 0; j < target->num_joints; j++)
        if (!isfinite(target->position[j]) || isinf(target->velocity[j]) || isinf(target->acceleration[j]))
            return false;
    int i = t->count;
    while (i > 0 && t->pending[i - 1].utime > target->utime) { /* insertion keeps utime order */
        t->pending[i] = t->pending[i - 1];
        i--;
    }
    t->pending[i] = *target;
    t->count++;
    promise_chain_add(&t->chain, target->utime, target->next_utime);
    return true;
}

const msg_joint_target_t *targets_at(targets_t *t, int64_t now_us)
{
    t->now_us = now_us;
    while (t->count > 0 && too_far_ahead(t, t->pending[t->count - 1].utime)) { /* the latest are last */
        t->count--;
        t->dropped++;
    }
    promise_chain_advance(&t->chain, now_us);
    int due = 0;
    while (due < t->count && t->pending[due].utime <= now_us) due++;
    if (due > 0) {
        t->current = t->pending[due - 1];
        t->have_current = true;
        memmove(t->pending, t->pending + due, sizeof t->pending[0] * (size_t)(t->count - due));
        t->count -= due;
    }
    return t->have_current ? &t->current : NULL;
}

bool targets_ready(const targets_t *t, int64_t now_us) { return promise_chain_ready(&t->chain, now_us); }

void targets_expect(targets_t *t, int64_t from_us) { promise_chain_announce(&t->chain, from_us); }

void targets_give_up(targets_t *t) { promise_chain_give_up(&t->chain); }

void targets_forget_due(targets_t *t, int64_t now_us)
{
    targets_at(t, now_us);
    t->have_current = false;
}
