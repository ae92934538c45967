/* targets.h - joint targets scheduled on the state time base. A target takes effect at its
 * utime; the teleop sends it ahead (its lead), so in lockstep the controller already holds the
 * target for a state when that state arrives: runs do not depend on message timing. A target
 * dated more than controller.max_lead_us after the state time is refused (and one queued before
 * the first state is dropped at it): a far-future target would hold its place in the queue for
 * good (issue 12, D6: 80 targets at INT64_MAX filled it, the stream was refused from then on). */
#ifndef HILRIG_TARGETS_H
#define HILRIG_TARGETS_H

#include <stdbool.h>
#include <stdint.h>
#include "core/msg.h"
#include "promise_chain.h"

#define TARGETS_CAPACITY 32

typedef struct {
    msg_joint_target_t pending[TARGETS_CAPACITY]; /* sorted by utime */
    int count;
    msg_joint_target_t current; /* in effect */
    bool have_current;
    int num_joints;
    promise_chain_t chain; /* what the stream owes ahead of the state time (lockstep) */
    int64_t max_lead_us;   /* how far after now_us a target may take effect */
    int64_t now_us;        /* the state time last asked (targets_at); -1: none yet */
    int64_t dropped;       /* queued before the first state, past its lead: dropped at it */
    int64_t duplicates;    /* the same target again (a lockstep resend): kept once */
} targets_t;

void targets_init(targets_t *t, int num_joints, int64_t max_lead_us);
/* Queues a target; the same target again (seq and utime of one held: a lockstep resend) is
 * counted in duplicates and changes nothing. Returns false (and keeps nothing) for a wrong joint count, a non-finite
 * position, a utime outside 0 .. LIMIT_TIME_US or more than max_lead_us after the state time,
 * a full queue, or a time before the target in effect (it arrived too late). */
bool targets_offer(targets_t *t, const msg_joint_target_t *target);
/* Makes every pending target with utime <= NOW_US current; returns the current one or NULL.
 * Drops (and counts) those more than max_lead_us after NOW_US: queued before there was a state
 * time to bound them by. */
const msg_joint_target_t *targets_at(targets_t *t, int64_t now_us);
/* False while the stream has promised a target due by NOW_US that has not arrived (or one came
 * before another promised earlier): in lockstep the controller waits for it, so that runs do not
 * depend on message timing or order (promise_chain.h). */
bool targets_ready(const targets_t *t, int64_t now_us);
/* The stream's sender announced its first target at FROM_US (its hello): owed from then. */
void targets_expect(targets_t *t, int64_t from_us);
/* Stops waiting for the promised target (its sender died or the datagram was lost). */
void targets_give_up(targets_t *t);
/* Forgets the current target and those already due at NOW_US (on enable: a target sent while
 * disabled must not make the axis jump); later ones stay queued. */
void targets_forget_due(targets_t *t, int64_t now_us);

#endif
