/* controller/targets: the target queue, each case checked against hand-picked utimes and
 * positions (each target's position encodes which one it is, so the winner is identifiable). */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <string.h>
#include "controller/targets.h"
#include "core/limits.h"

#define JOINTS 2

/* A 2-joint target at UTIME with positions (ID, -ID) and velocities (0.5 ID, 0). */
static msg_joint_target_t mk(int64_t utime, double id)
{
    msg_joint_target_t m;
    memset(&m, 0, sizeof m);
    m.utime = utime;
    m.seq = (int64_t)id;
    m.num_joints = JOINTS;
    m.position[0] = id;
    m.position[1] = -id;
    m.velocity[0] = 0.5 * id;
    return m;
}

/* Which target (by ID) is current at NOW; 0 if none. Checks the whole message is intact. */
static double current_id(targets_t *t, int64_t now)
{
    const msg_joint_target_t *c = targets_at(t, now);
    if (!c) return 0;
    assert_int_equal(c->num_joints, JOINTS);
    assert_float_equal(c->position[1], -c->position[0], 0);
    assert_float_equal(c->velocity[0], 0.5 * c->position[0], 0);
    assert_int_equal(c->seq, (int64_t)c->position[0]);
    return c->position[0];
}

static void offer_ok(targets_t *t, int64_t utime, double id)
{
    msg_joint_target_t m = mk(utime, id);
    assert_true(targets_offer(t, &m));
}

/* Nothing offered: no current target at any time. */
static void empty_has_no_target(void **state)
{
    targets_t t;
    targets_init(&t, JOINTS, LIMIT_TIME_US);
    assert_null(targets_at(&t, 0));
    assert_null(targets_at(&t, INT64_MAX));
}

/* A target is not in effect 1 us before its utime, is at its utime, and stays after. */
static void takes_effect_at_utime(void **state)
{
    targets_t t;
    targets_init(&t, JOINTS, LIMIT_TIME_US);
    offer_ok(&t, 1000, 1);
    assert_float_equal(current_id(&t, 0), 0, 0);
    assert_float_equal(current_id(&t, 999), 0, 0);
    assert_float_equal(current_id(&t, 1000), 1, 0);
    assert_float_equal(current_id(&t, 5000), 1, 0); /* held until replaced */
    assert_int_equal(t.count, 0);
    /* a second one replaces it at its own utime only */
    offer_ok(&t, 6000, 2);
    assert_float_equal(current_id(&t, 5999), 1, 0);
    assert_float_equal(current_id(&t, 6000), 2, 0);
}

/* Offered 3, 1, 2 (by utime): they still take effect in utime order. */
static void out_of_order_is_sorted(void **state)
{
    targets_t t;
    targets_init(&t, JOINTS, LIMIT_TIME_US);
    offer_ok(&t, 3000, 3);
    offer_ok(&t, 1000, 1);
    offer_ok(&t, 4000, 4);
    offer_ok(&t, 2000, 2);
    assert_int_equal(t.count, 4);
    for (int i = 1; i < t.count; i++) assert_true(t.pending[i - 1].utime <= t.pending[i].utime);
    assert_float_equal(current_id(&t, 999), 0, 0);
    assert_float_equal(current_id(&t, 1000), 1, 0);
    assert_float_equal(current_id(&t, 1999), 1, 0);
    assert_float_equal(current_id(&t, 2000), 2, 0);
    assert_float_equal(current_id(&t, 3500), 3, 0);
    assert_float_equal(current_id(&t, 4000), 4, 0);
    assert_int_equal(t.count, 0);
}

/* Several due at once (the controller skipped ahead): the latest due wins, the rest are
 * consumed, the future one stays queued. */
static void latest_due_wins(void **state)
{
    targets_t t;
    targets_init(&t, JOINTS, LIMIT_TIME_US);
    offer_ok(&t, 2000, 2);
    offer_ok(&t, 5000, 5);
    offer_ok(&t, 3000, 3);
    offer_ok(&t, 1000, 1);
    assert_float_equal(current_id(&t, 3500), 3, 0);
    assert_int_equal(t.count, 1);
    assert_int_equal(t.pending[0].utime, 5000);
    /* asking again earlier does not bring a consumed one back */
    assert_float_equal(current_id(&t, 1500), 3, 0);
    assert_float_equal(current_id(&t, 5000), 5, 0);
}

/* Two targets for the same utime: the one offered later (a resend or correction) wins,
 * whichever order they end up compared in. */
static void same_utime_later_offer_wins(void **state)
{
    targets_t t;
    targets_init(&t, JOINTS, LIMIT_TIME_US);
    offer_ok(&t, 1000, 1);
    offer_ok(&t, 2000, 7);
    offer_ok(&t, 2000, 8);
    assert_float_equal(current_id(&t, 2000), 8, 0);
}

/* Rejections keep nothing: wrong joint count (fewer, more), non-finite position in either
 * joint, infinite velocity. A NaN velocity ("no feed-forward") is accepted. */
static void rejects_bad_targets(void **state)
{
    targets_t t;
    targets_init(&t, JOINTS, LIMIT_TIME_US);
    msg_joint_target_t m = mk(1000, 1);
    m.num_joints = 1;
    assert_false(targets_offer(&t, &m));
    m.num_joints = 3;
    assert_false(targets_offer(&t, &m));
    m = mk(1000, 1);
    m.position[0] = NAN;
    assert_false(targets_offer(&t, &m));
    m = mk(1000, 1);
    m.position[1] = NAN; /* the last joint is checked too */
    assert_false(targets_offer(&t, &m));
    m = mk(1000, 1);
    m.position[0] = INFINITY;
    assert_false(targets_offer(&t, &m));
    m = mk(1000, 1);
    m.velocity[1] = -INFINITY;
    assert_false(targets_offer(&t, &m));
    m = mk(1000, 1);
    m.velocity[0] = INFINITY;
    assert_false(targets_offer(&t, &m));
    assert_int_equal(t.count, 0);
    assert_null(targets_at(&t, 1000000));

    m = mk(1000, 1);
    m.velocity[0] = NAN;
    assert_true(targets_offer(&t, &m));
    const msg_joint_target_t *c = targets_at(&t, 1000);
    assert_non_null(c);
    assert_true(isnan(c->velocity[0]));
    assert_float_equal(c->position[0], 1, 0);
}

/* A rejected target leaves the queue and the current one exactly as they were. */
static void rejection_keeps_state(void **state)
{
    targets_t t;
    targets_init(&t, JOINTS, LIMIT_TIME_US);
    offer_ok(&t, 1000, 1);
    assert_float_equal(current_id(&t, 1000), 1, 0);
    offer_ok(&t, 3000, 3);
    msg_joint_target_t bad = mk(2000, 2);
    bad.position[0] = NAN;
    assert_false(targets_offer(&t, &bad));
    assert_float_equal(current_id(&t, 2500), 1, 0);
    assert_float_equal(current_id(&t, 3000), 3, 0);
}

/* TARGETS_CAPACITY fit; one more is refused without disturbing the others; space freed by
 * a due target can be used again. */
static void full_queue(void **state)
{
    targets_t t;
    targets_init(&t, JOINTS, LIMIT_TIME_US);
    for (int i = 1; i <= TARGETS_CAPACITY; i++) offer_ok(&t, 1000 * i, i);
    assert_int_equal(t.count, TARGETS_CAPACITY);
    msg_joint_target_t extra = mk(500, 99); /* earliest of all: would sort first */
    assert_false(targets_offer(&t, &extra));
    assert_int_equal(t.count, TARGETS_CAPACITY);
    assert_float_equal(current_id(&t, 500), 0, 0);
    assert_float_equal(current_id(&t, 1000), 1, 0);
    assert_int_equal(t.count, TARGETS_CAPACITY - 1);
    offer_ok(&t, 1000 * (TARGETS_CAPACITY + 1), TARGETS_CAPACITY + 1);
    assert_false(targets_offer(&t, &extra));
    for (int i = 2; i <= TARGETS_CAPACITY + 1; i++) assert_float_equal(current_id(&t, 1000 * i), i, 0);
}

/* forget_due drops the current target and the already-due ones (not making any current),
 * and keeps the future ones, which still take effect at their utime. */
static void forget_due_keeps_future(void **state)
{
    targets_t t;
    targets_init(&t, JOINTS, LIMIT_TIME_US);
    offer_ok(&t, 1000, 1);
    assert_float_equal(current_id(&t, 1000), 1, 0);
    offer_ok(&t, 2000, 2);
    offer_ok(&t, 2500, 25);
    offer_ok(&t, 3000, 3);
    offer_ok(&t, 4000, 4);
    targets_forget_due(&t, 2500);
    assert_null(targets_at(&t, 2500));
    assert_null(targets_at(&t, 2999));
    assert_int_equal(t.count, 2);
    assert_float_equal(current_id(&t, 3000), 3, 0);
    assert_float_equal(current_id(&t, 4000), 4, 0);

    /* with nothing due, only the current one goes */
    targets_forget_due(&t, 4000);
    assert_null(targets_at(&t, 1000000));
    /* and on an empty queue it is harmless */
    targets_forget_due(&t, 0);
    assert_null(targets_at(&t, 0));
}

/* A one-joint queue (the probe rig) checks exactly one joint: joint 1's garbage is ignored. */
static void one_joint_queue(void **state)
{
    targets_t t;
    targets_init(&t, 1, LIMIT_TIME_US);
    msg_joint_target_t m;
    memset(&m, 0, sizeof m);
    m.utime = 10;
    m.num_joints = 1;
    m.position[0] = 0.25;
    m.position[1] = NAN; /* beyond num_joints: not part of the message */
    assert_true(targets_offer(&t, &m));
    m.num_joints = 2;
    assert_false(targets_offer(&t, &m));
    const msg_joint_target_t *c = targets_at(&t, 10);
    assert_non_null(c);
    assert_float_equal(c->position[0], 0.25, 0);
}

/* A stream's promise: not ready at the promised time until that target arrives; a target
 * without a promise (next_utime <= utime) or the last of a stream ends the wait; give_up too. */
/* Reordered on the way, and announced before the first came (the teleop's hello): a state is
 * answered once every target promised up to its time is here, whatever the order. */
static void promised_targets_reordered_and_announced(void **state)
{
    targets_t t;
    targets_init(&t, JOINTS, LIMIT_TIME_US);
    targets_expect(&t, 0);
    assert_false(targets_ready(&t, 0)); /* the stream's first is owed */
    msg_joint_target_t m[3];
    for (int k = 0; k < 3; k++) {
        m[k] = mk(10000 * k, k + 1);
        m[k].next_utime = 10000 * (k + 1);
    }
    assert_true(targets_offer(&t, &m[2]));
    assert_true(targets_offer(&t, &m[1]));
    assert_false(targets_ready(&t, 0));
    assert_true(targets_offer(&t, &m[0]));
    assert_true(targets_ready(&t, 29999));
    assert_false(targets_ready(&t, 30000));
    assert_true(targets_offer(&t, &m[1])); /* sent again (a lockstep resend): held once */
    assert_int_equal(t.count, 3);
    assert_int_equal(t.duplicates, 1);
    for (int k = 0; k < 3; k++) assert_true(current_id(&t, 10000 * k) == k + 1);
    assert_true(targets_offer(&t, &m[2])); /* the one in effect again */
    assert_int_equal(t.count, 0);
    assert_int_equal(t.duplicates, 2);
    msg_joint_target_t other = mk(15000, 9); /* seq 9 at 15 ms: not a copy, and late */
    assert_false(targets_offer(&t, &other));
}

static void promised_targets(void **state)
{
    targets_t t;
    targets_init(&t, JOINTS, LIMIT_TIME_US);
    assert_true(targets_ready(&t, 0)); /* no stream: never wait */
    msg_joint_target_t a = mk(0, 1);
    a.next_utime = 10000;
    assert_true(targets_offer(&t, &a));
    assert_true(targets_ready(&t, 9999));
    assert_false(targets_ready(&t, 10000)); /* due, not here */
    msg_joint_target_t b = mk(10000, 2);
    b.next_utime = 20000;
    assert_true(targets_offer(&t, &b));
    assert_true(targets_ready(&t, 19000));
    assert_false(targets_ready(&t, 25000));
    targets_give_up(&t);
    assert_true(targets_ready(&t, 25000));
    msg_joint_target_t c = mk(30000, 3);
    c.next_utime = 40000;
    assert_true(targets_offer(&t, &c));
    assert_false(targets_ready(&t, 40000)); /* a new promise after giving up */
    msg_joint_target_t last = mk(40000, 4);
    last.next_utime = -1; /* the end of the stream */
    assert_true(targets_offer(&t, &last));
    assert_true(targets_ready(&t, 1000000));
    assert_true(current_id(&t, 40000) == 4);
}

/* Issue 12, D6: 80 targets at INT64_MAX filled the queue for good (the stream was refused from
 * then on; disable/enable did not clear it). Dated outside 0 .. LIMIT_TIME_US, or more than the
 * lead after the state time, a target is refused; one queued before the first state (no state
 * time to bound it by yet) past the lead is dropped, and counted, at the first state. The stream
 * goes on through a burst at every tick. */
static void far_future_refused(void **state)
{
    enum { LEAD = 1000000 };
    targets_t t;
    targets_init(&t, JOINTS, LEAD);
    msg_joint_target_t m;
    for (int i = 0; i < 80; i++) {
        m = mk(INT64_MAX - i, 7);
        assert_false(targets_offer(&t, &m));
    }
    m = mk(-1, 7);
    assert_false(targets_offer(&t, &m));
    m = mk(INT64_MIN, 7);
    assert_false(targets_offer(&t, &m));
    for (int i = 0; i < TARGETS_CAPACITY; i++) offer_ok(&t, LIMIT_TIME_US - i, 7); /* before any state */
    m = mk(5000, 1);
    assert_false(targets_offer(&t, &m));         /* full */
    assert_float_equal(current_id(&t, 0), 0, 0); /* the first state: dropped */
    assert_int_equal(t.count, 0);
    assert_int_equal(t.dropped, TARGETS_CAPACITY);
    for (int k = 1; k <= 200; k++) { /* 1 kHz states, a 5 ms lead */
        for (int i = 0; i < 80; i++) {
            m = mk(INT64_MAX - i, 7);
            assert_false(targets_offer(&t, &m));
        }
        m = mk(1000 * (k - 1) + LEAD + 1, 7); /* the lead counts from the state time (k - 1) */
        assert_false(targets_offer(&t, &m));
        offer_ok(&t, 1000 * k + 4000, k + 4);
        if (k > 5) assert_float_equal(current_id(&t, 1000 * k), k, 0);
        else current_id(&t, 1000 * k);
    }
    offer_ok(&t, 200000 + LEAD, 300); /* the lead itself is taken */
    assert_int_equal(t.dropped, TARGETS_CAPACITY);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(empty_has_no_target),
        cmocka_unit_test(takes_effect_at_utime),
        cmocka_unit_test(out_of_order_is_sorted),
        cmocka_unit_test(latest_due_wins),
        cmocka_unit_test(same_utime_later_offer_wins),
        cmocka_unit_test(rejects_bad_targets),
        cmocka_unit_test(rejection_keeps_state),
        cmocka_unit_test(full_queue),
        cmocka_unit_test(forget_due_keeps_future),
        cmocka_unit_test(one_joint_queue),
        cmocka_unit_test(promised_targets),
        cmocka_unit_test(promised_targets_reordered_and_announced),
        cmocka_unit_test(far_future_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
