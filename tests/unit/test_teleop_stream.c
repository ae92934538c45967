/* teleop/stream.h on no bus: what is sent when, against times and values worked out here from
 * the script's rows (not from script_sample): the lockstep start at sim time 0 with a lead, the
 * promise of each target (next_utime is the next one's utime, -1 after the last), the last
 * sample at the script's end exactly, the loop wrapping the script while time runs on, the
 * feed-forward (slope and its change across half a sample), a probe scan, and the refusals. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include <math.h>
#include <string.h>
#include "testing.h"
#include "teleop/stream.h"

#define TOL 1e-12 /* linear interpolation of O(1) values: a few ulps */
#define MAX_SENT 64

/* joints a, b: a holds 0 until 0.1 s, then rises at 10 rad/s to 0.45 at the end (0.145 s);
 * b holds 2 */
static int64_t joint_times[] = { 0, 100000, 145000 };
static double joint_values[] = { 0, 2, 0, 2, 0.45, 2 };
static const script_t joint_script = { 2, { "a", "b" }, 3, joint_times, joint_values };
static double expect_a(int64_t t_us)
{
    return t_us <= 100000 ? 0 : t_us >= 145000 ? 0.45 : 10 * (t_us - 100000) * 1e-6;
}
/* the slope of the segment that starts at or before T: 0 before 0.1 s and from the end on */
static double expect_slope(int64_t t_us) { return t_us >= 100000 && t_us < 145000 ? 10 : 0; }

static int64_t probe_times[] = { 0, 20000 };
static double probe_values[] = { 0.1, 0.2, 0.3, 1, 0, 0.3, 0.2, 0.1, 3, 1 };
static const script_t probe_script = { 5, { "psi", "theta", "phi", "force", "engage" }, 2, probe_times, probe_values };

static const model_t rig = { .nq = 2, .joint_name = { "a", "b" } };

typedef struct {
    msg_joint_target_t joint[MAX_SENT];
    rig_probe_target_t probe[MAX_SENT];
    int joints, probes;
} sent_t;

static void on_joint(void *user, const msg_joint_target_t *m)
{
    sent_t *s = user;
    if (s->joints < MAX_SENT) s->joint[s->joints] = *m;
    s->joints++;
}

static void on_probe(void *user, const rig_probe_target_t *m)
{
    sent_t *s = user;
    if (s->probes < MAX_SENT) s->probe[s->probes] = *m;
    s->probes++;
}

static sent_t sent; /* what the stream under test sent */

/* 100 Hz, 10 ms lead, no feed-forward, no loop */
static stream_config_t config(const script_t *script)
{
    return (stream_config_t){ script, &rig, "testrig", 100.0, 10000, false, false, on_joint, on_probe, &sent };
}

/* S on C, started at START_US, nothing sent yet */
static void begin(stream_t *s, stream_config_t c, int64_t start_us)
{
    char err[ERR_LEN];
    memset(&sent, 0, sizeof sent);
    assert_int_equal(stream_init(s, &c, err), 0);
    stream_start(s, start_us);
}

static void lockstep_start_sends_what_is_due_at_time_zero(void **state)
{
    stream_t s;
    begin(&s, config(&joint_script), 0);
    /* due: utime - lead <= now. At 0: the samples of 0 and 10 ms (lead 10 ms) */
    assert_int_equal(stream_due_us(&s), -10000);
    assert_int_equal(stream_process(&s, 0), 10000);
    assert_int_equal(sent.joints, 2);
    assert_int_equal(sent.joint[0].utime, 0);
    assert_int_equal(sent.joint[0].seq, 0);
    assert_int_equal(sent.joint[0].next_utime, 10000);
    assert_int_equal(sent.joint[1].utime, 10000);
    assert_int_equal(sent.joint[1].num_joints, 2);
    /* nothing more until the next one is due, then exactly it */
    assert_int_equal(stream_process(&s, 9999), 10000);
    assert_int_equal(sent.joints, 2);
    assert_int_equal(stream_process(&s, 10000), 20000);
    assert_int_equal(sent.joints, 3);
    assert_int_equal(sent.joint[2].utime, 20000);
    assert_int_equal(sent.probes, 0);
    assert_false(stream_done(&s));
    assert_int_equal(stream_sent(&s), 3);
}

static void the_script_ends_where_it_says(void **state)
{
    stream_t s;
    begin(&s, config(&joint_script), 0);
    assert_int_equal(stream_process(&s, 1000000000), INT64_MAX);
    /* every 10 ms from 0 to 140 ms, then the end itself at 145 ms: 16 targets */
    assert_int_equal(sent.joints, 16);
    assert_true(stream_done(&s));
    assert_int_equal(stream_sent(&s), 16);
    for (int n = 0; n < 16; n++) {
        const msg_joint_target_t *t = &sent.joint[n];
        int64_t want = n < 15 ? n * 10000 : 145000;
        assert_int_equal(t->utime, want);
        assert_int_equal(t->seq, n);
        /* the promise: the next target's utime, -1 after the last */
        assert_int_equal(t->next_utime, n < 15 ? sent.joint[n + 1].utime : -1);
        assert_close(t->position[0], expect_a(want), TOL, 1, "a");
        assert_close(t->position[1], 2, TOL, 1, "b");
        assert_true(isnan(t->velocity[0]) && isnan(t->acceleration[1])); /* no feed-forward */
    }
    /* done: nothing more, ever */
    assert_int_equal(stream_process(&s, INT64_MAX - 1), INT64_MAX);
    assert_int_equal(sent.joints, 16);
}

static void real_time_start_waits_for_the_first_due(void **state)
{
    stream_t s;
    int64_t wall = 1700000000000000;
    begin(&s, config(&joint_script), wall + 10000); /* the first sample takes effect after one lead */
    assert_int_equal(stream_process(&s, wall - 1), wall);
    assert_int_equal(sent.joints, 0);
    assert_int_equal(stream_process(&s, wall + 25000), wall + 30000);
    assert_int_equal(sent.joints, 3); /* due at 0, 10, 20 ms: utimes a lead later */
    assert_int_equal(sent.joint[2].utime, wall + 10000 + 20000);
    assert_int_equal(sent.joint[2].next_utime, wall + 10000 + 30000);
}

/* A hold (the plant silent, teleop/main.c): what is still to come moves on by the pause, so the
 * script goes on from where it held; what was sent stays as it was. */
static void a_shift_resumes_where_it_held(void **state)
{
    stream_t s;
    int64_t wall = 1700000000000000;
    begin(&s, config(&joint_script), wall + 10000);
    assert_int_equal(stream_process(&s, wall + 10000), wall + 20000); /* samples 0 and 1 */
    stream_shift(&s, 500000);                                         /* held 0.5 s */
    assert_int_equal(stream_due_us(&s), wall + 520000);
    assert_int_equal(stream_process(&s, wall + 519999), wall + 520000);
    assert_int_equal(sent.joints, 2);
    assert_int_equal(stream_process(&s, wall + 520000), wall + 530000);
    assert_int_equal(sent.joints, 3);
    assert_int_equal(sent.joint[1].next_utime, wall + 10000 + 20000); /* promised before the hold */
    assert_int_equal(sent.joint[2].utime, wall + 510000 + 20000);     /* sample 2, 0.5 s on */
    assert_int_equal(sent.joint[2].seq, 2);
    assert_close(sent.joint[2].position[0], expect_a(20000), TOL, 1, "a");
}

static void feed_forward_is_the_slope_and_its_change(void **state)
{
    stream_t s;
    stream_config_t c = config(&joint_script);
    c.feed_forward = true;
    begin(&s, c, 0);
    stream_process(&s, 1000000);
    assert_int_equal(sent.joints, 16);
    for (int n = 0; n < 16; n++) {
        const msg_joint_target_t *t = &sent.joint[n];
        /* acceleration: the slopes 5 ms (half a sample) either side, over 10 ms */
        double acc = (expect_slope(t->utime + 5000) - expect_slope(t->utime - 5000)) / 0.01;
        assert_close(t->velocity[0], expect_slope(t->utime), TOL, 1, "a velocity");
        assert_close(t->acceleration[0], acc, 1e-9, 1, "a acceleration");
        assert_close(t->velocity[1], 0, TOL, 1, "b velocity");
        assert_close(t->acceleration[1], 0, TOL, 1, "b acceleration");
    }
    assert_close(sent.joint[10].acceleration[0], 1000, 1e-9, 1, "the kink at 0.1 s");
    assert_close(sent.joint[15].acceleration[0], -1000, 1e-9, 1, "the end");
}

static void a_loop_wraps_the_script_and_never_ends(void **state)
{
    stream_t s;
    stream_config_t c = config(&joint_script);
    c.loop = true;
    begin(&s, c, 0);
    assert_int_equal(stream_process(&s, 500000 - 10000), 500000);
    assert_int_equal(sent.joints, 51); /* 0 .. 500 ms, every 10 ms: time runs on */
    for (int n = 0; n < 51; n++) {
        const msg_joint_target_t *t = &sent.joint[n];
        assert_int_equal(t->utime, n * 10000);
        assert_int_equal(t->next_utime, (n + 1) * 10000);
        assert_close(t->position[0], expect_a(t->utime % 145000), TOL, 1, "a, wrapped");
    }
    assert_close(sent.joint[25].position[0], 0.05, TOL, 1, "250 ms is 105 ms into the second play");
    assert_false(stream_done(&s));
}

static void a_probe_scan_goes_to_the_probe(void **state)
{
    stream_t s;
    begin(&s, config(&probe_script), 0);
    stream_process(&s, 1000000);
    assert_int_equal(sent.joints, 0);
    assert_int_equal(sent.probes, 3); /* 0, 10, 20 ms */
    const rig_probe_target_t *mid = &sent.probe[1], *last = &sent.probe[2];
    assert_int_equal(mid->utime, 10000);
    assert_int_equal(mid->seq, 1);
    assert_int_equal(mid->next_utime, 20000);
    assert_close(mid->psi, 0.2, TOL, 1, "psi");
    assert_close(mid->theta, 0.2, TOL, 1, "theta");
    assert_close(mid->phi, 0.2, TOL, 1, "phi");
    assert_close(mid->contact_force, 2, TOL, 1, "force");
    assert_false(mid->engage); /* 0.5 is not engaged: above half */
    assert_true(last->engage);
    assert_int_equal(last->next_utime, -1);
    assert_true(stream_done(&s));
}

static void refusals_name_the_cause(void **state)
{
    stream_t s;
    char err[ERR_LEN] = "";
    static int64_t t[] = { 0, 10000 };
    static double v[] = { 0, 1 };
    static const script_t one_column = { 1, { "x" }, 2, t, v };
    stream_config_t c = config(&one_column);
    assert_int_equal(stream_init(&s, &c, err), -1);
    assert_string_equal(err, "columns must be 'time,a,b' (or time,psi,theta,phi,force,engage) for rig testrig "
                             "(found 1 columns, first 'x')");
    /* the joints in another order are not the rig's */
    static double v2[] = { 0, 0, 1, 1 };
    static const script_t swapped = { 2, { "b", "a" }, 2, t, v2 };
    c = config(&swapped);
    assert_int_equal(stream_init(&s, &c, err), -1);
    assert_non_null(strstr(err, "first 'b'"));
    c = config(&joint_script);
    c.rate_hz = 0;
    assert_int_equal(stream_init(&s, &c, err), -1);
    assert_string_equal(err, "teleop.rate_hz must be > 0 (is 0)");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(lockstep_start_sends_what_is_due_at_time_zero),
        cmocka_unit_test(the_script_ends_where_it_says),
        cmocka_unit_test(real_time_start_waits_for_the_first_due),
        cmocka_unit_test(a_shift_resumes_where_it_held),
        cmocka_unit_test(feed_forward_is_the_slope_and_its_change),
        cmocka_unit_test(a_loop_wraps_the_script_and_never_ends),
        cmocka_unit_test(a_probe_scan_goes_to_the_probe),
        cmocka_unit_test(refusals_name_the_cause),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
