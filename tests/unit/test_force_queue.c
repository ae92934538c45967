/* The sim backend's RIG_FORCE queue (plant/force_queue.h): each queued change keeps its own
 * values whatever is queued or applied after it (the defect: values lived in storage by slot
 * while the entries shifted, so a change queued after an apply overwrote one still waiting),
 * order (by utime, queue order among equals: issue 12, D5, a change not yet due no longer holds
 * back those due before it), capacity, refusals (a far-future date, an absurd value: D5, D7);
 * and a long random run of pushes and applies against an independent reference (a plain list,
 * searched for the earliest). */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <string.h>
#include "plant/force_queue.h"
#include "testing.h"

/* the queue reads nf and force_name only */
static const model_t two_forces = { .kind = "test", .nf = 2, .force_name = { "F_x", "F_y" } };

#define LEAD_US 10000000 /* plant.max_force_lead_us's default */
#define MAX_FORCE 1000.0 /* plant.max_force's default, N */

static void init(force_queue_t *q) { force_queue_init(q, LEAD_US, MAX_FORCE); }

/* Pushes at plant time 0 (the cases below date their changes within the lead). */
static int push1(force_queue_t *q, int64_t utime, const char *name, double value)
{
    char *names[] = { (char *)name };
    rig_force_t msg = { .utime = utime, .seq = 0, .num_values = 1, .name = names, .value = &value };
    return force_queue_push(q, &two_forces, &msg, 0);
}

/* The case: A at 1 ms = 1 N, B at 3 ms = 2 N, apply A, queue C at 5 ms = 3 N: B is 2 N. */
static void queued_values_are_their_own(void **unused)
{
    force_queue_t q;
    init(&q);
    double f[2] = { 0, 0 };
    assert_int_equal(push1(&q, 1000, "F_x", 1), 0);
    assert_int_equal(push1(&q, 3000, "F_x", 2), 0);
    assert_int_equal(force_queue_apply(&q, 1000, f), 1);
    assert_true(f[0] == 1);
    assert_int_equal(push1(&q, 5000, "F_x", 3), 0);
    assert_int_equal(force_queue_apply(&q, 3000, f), 1);
    if (f[0] != 2) fail_msg("B (queued at 3 ms = 2 N) applied as %g N after C was queued", f[0]);
    assert_int_equal(force_queue_apply(&q, 5000, f), 1);
    assert_true(f[0] == 3);
    assert_true(f[1] == 0);
}

/* By utime: a change due earlier goes first, wherever it was queued (issue 12, D5: one not yet due
 * held back those after it, so one dated INT64_MAX blocked every later force); among changes due
 * at one time, queue order; values hold until replaced; a change names only the forces it
 * changes; the later of two due at once wins. */
static void order(void **unused)
{
    force_queue_t q;
    init(&q);
    double f[2] = { 0, 0 };
    assert_int_equal(force_queue_apply(&q, 1000000, f), 0); /* empty */
    assert_int_equal(push1(&q, 5000, "F_x", 1), 0);
    assert_int_equal(push1(&q, 2000, "F_x", 2), 0); /* due earlier, queued later */
    assert_int_equal(push1(&q, 2000, "F_y", 7), 0);
    assert_int_equal(force_queue_apply(&q, 1999, f), 0);
    assert_true(f[0] == 0 && f[1] == 0);
    assert_int_equal(force_queue_apply(&q, 4999, f), 2);
    if (f[0] != 2 || f[1] != 7) fail_msg("due at 2 ms, queued after one due at 5 ms: (%g, %g) at 4.999 ms", f[0], f[1]);
    assert_int_equal(force_queue_apply(&q, 5000, f), 1);
    assert_true(f[0] == 1 && f[1] == 7);
    assert_int_equal(push1(&q, 6000, "F_x", 3), 0); /* two at one time: the one queued last wins */
    assert_int_equal(push1(&q, 6000, "F_x", 4), 0);
    assert_int_equal(force_queue_apply(&q, 6000, f), 2);
    assert_true(f[0] == 4 && f[1] == 7);
    f[0] = 2;
    assert_int_equal(force_queue_apply(&q, 9000, f), 0);
    assert_true(f[0] == 2 && f[1] == 7); /* held */

    char *names[] = { "F_y", "F_x", "F_y" };
    double values[] = { -1, -2, -3 };
    rig_force_t msg = { .utime = 9000, .num_values = 3, .name = names, .value = values };
    assert_int_equal(force_queue_push(&q, &two_forces, &msg, 0), 0);
    values[0] = values[1] = values[2] = 99; /* the caller's buffer is reused */
    assert_int_equal(force_queue_apply(&q, 9000, f), 1);
    assert_true(f[0] == -2 && f[1] == -3); /* the last value of a name wins */

    rig_force_t none = { .utime = 9500, .num_values = 0 }; /* accepted, changes nothing */
    assert_int_equal(force_queue_push(&q, &two_forces, &none, 0), 0);
    assert_int_equal(force_queue_apply(&q, 9500, f), 1);
    assert_true(f[0] == -2 && f[1] == -3);
}

/* FORCE_QUEUE_CAPACITY changes wait; one more is refused until one is applied; the ring wraps. */
static void capacity(void **unused)
{
    force_queue_t q;
    init(&q);
    double f[2] = { 0, 0 };
    for (int round = 0; round < 5; round++) {
        int64_t t0 = 100000 * round;
        for (int i = 0; i < FORCE_QUEUE_CAPACITY; i++) assert_int_equal(push1(&q, t0 + i, "F_y", round * 100 + i), 0);
        assert_int_equal(push1(&q, t0, "F_y", -1), -1);
        assert_int_equal(q.count, FORCE_QUEUE_CAPACITY);
        assert_int_equal(force_queue_apply(&q, t0, f), 1);
        assert_true(f[1] == round * 100);
        assert_int_equal(push1(&q, t0 + FORCE_QUEUE_CAPACITY, "F_y", round * 100 + FORCE_QUEUE_CAPACITY), 0);
        for (int i = 1; i <= FORCE_QUEUE_CAPACITY; i++) { /* one at a time, each its own value */
            assert_int_equal(force_queue_apply(&q, t0 + i, f), 1);
            assert_true(f[1] == round * 100 + i);
        }
        assert_int_equal(q.count, 0);
    }
}

/* Refused: an unknown name, a value not finite, too many values; nothing queued then. */
static void refusals(void **unused)
{
    force_queue_t q;
    init(&q);
    double f[2] = { 0, 0 };
    assert_int_equal(push1(&q, 0, "NOT_A_FORCE", 1), -1);
    assert_int_equal(push1(&q, 0, "F_X", 1), -1); /* names are exact */
    assert_int_equal(push1(&q, 0, "F_x", NAN), -1);
    assert_int_equal(push1(&q, 0, "F_x", INFINITY), -1);
    assert_int_equal(push1(&q, 0, "F_x", -INFINITY), -1);
    char *names[MODEL_MAX_F + 1];
    double values[MODEL_MAX_F + 1];
    for (int i = 0; i <= MODEL_MAX_F; i++) {
        names[i] = "F_x";
        values[i] = i;
    }
    rig_force_t many = { .utime = 0, .num_values = MODEL_MAX_F + 1, .name = names, .value = values };
    assert_int_equal(force_queue_push(&q, &two_forces, &many, 0), -1);
    char *half[] = { "F_x", "nope" }; /* one bad value refuses the message */
    rig_force_t mixed = { .utime = 0, .num_values = 2, .name = half, .value = values };
    assert_int_equal(force_queue_push(&q, &two_forces, &mixed, 0), -1);
    assert_int_equal(q.count, 0);
    assert_int_equal(force_queue_apply(&q, 1000000, f), 0);
    assert_true(f[0] == 0 && f[1] == 0);
    many.num_values = MODEL_MAX_F; /* the limit itself is accepted */
    assert_int_equal(force_queue_push(&q, &two_forces, &many, 0), 0);
    assert_int_equal(force_queue_apply(&q, 0, f), 1);
    assert_true(f[0] == MODEL_MAX_F - 1);
}

/* 20 000 random pushes and applies against a reference: a plain list of copied changes in queue
 * order, the earliest due taken out by a search. Same refusals (3 % dated past the lead, 3 % with
 * a value past the bound), same count applied, the same forces bit for bit after every apply. */
static void against_a_reference(void **unused)
{
    struct {
        int64_t utime;
        int n;
        int force[3];
        double value[3];
    } ref[FORCE_QUEUE_CAPACITY];
    int num_ref = 0;
    force_queue_t q;
    init(&q);
    double f[2] = { 0, 0 }, f_ref[2] = { 0, 0 };
    int64_t now = 0;
    for (int step = 0; step < 20000; step++) {
        if (uniform(0, 1) < 0.55) {
            char *names[3];
            double values[3];
            int n = (int)uniform(1, 4), force[3];
            for (int i = 0; i < n; i++) {
                force[i] = uniform(0, 1) < 0.5;
                names[i] = force[i] ? "F_y" : "F_x";
                values[i] = uniform(-50, 50);
            }
            int64_t utime = now + (int64_t)uniform(-2000, 8000);
            bool far = uniform(0, 1) < 0.03, absurd = uniform(0, 1) < 0.03;
            if (far) utime = now + LEAD_US + 1 + (int64_t)uniform(0, 1e12);
            if (absurd) values[n - 1] = (uniform(0, 1) < 0.5 ? -1 : 1) * MAX_FORCE * uniform(1.0001, 1e6);
            rig_force_t msg = { .utime = utime, .num_values = n, .name = names, .value = values };
            int rc = force_queue_push(&q, &two_forces, &msg, now);
            assert_int_equal(rc, num_ref == FORCE_QUEUE_CAPACITY || utime < 0 || far || absurd ? -1 : 0);
            if (rc == 0) {
                ref[num_ref].utime = utime;
                ref[num_ref].n = n;
                memcpy(ref[num_ref].force, force, sizeof force);
                memcpy(ref[num_ref].value, values, sizeof values);
                num_ref++;
            }
        } else {
            now += (int64_t)uniform(0, 3000);
            int expect = 0;
            for (;;) { /* the earliest due, the first queued of equals, until none is due */
                int e = 0;
                for (int k = 1; k < num_ref; k++)
                    if (ref[k].utime < ref[e].utime) e = k;
                if (num_ref == 0 || ref[e].utime > now) break;
                for (int i = 0; i < ref[e].n; i++) f_ref[ref[e].force[i]] = ref[e].value[i];
                for (int k = e + 1; k < num_ref; k++) ref[k - 1] = ref[k];
                num_ref--;
                expect++;
            }
            assert_int_equal(force_queue_apply(&q, now, f), expect);
            assert_memory_equal(f, f_ref, sizeof f);
        }
        assert_int_equal(q.count, num_ref);
    }
}

/* Issue 12, D5: a change dated INT64_MAX (or past the lead) is refused, so the force sent after it
 * takes effect at its time; D7: a finite but absurd value (1e300 N) is refused, the bound itself
 * taken; a negative date is refused. The lead counts from the plant's time, at any time. */
static void far_future_and_absurd(void **unused)
{
    force_queue_t q;
    init(&q);
    double f[2] = { 0, 0 };
    assert_int_equal(push1(&q, INT64_MAX, "F_x", 9), -1);
    assert_int_equal(push1(&q, 1000, "F_x", 5), 0);
    assert_int_equal(force_queue_apply(&q, 1000, f), 1);
    if (f[0] != 5) fail_msg("the force after one dated INT64_MAX: %g N, not 5", f[0]);
    assert_int_equal(push1(&q, LEAD_US, "F_x", 1), 0); /* the lead itself */
    assert_int_equal(push1(&q, LEAD_US + 1, "F_x", 1), -1);
    assert_int_equal(push1(&q, -1, "F_x", 1), -1);
    assert_int_equal(push1(&q, INT64_MIN, "F_x", 1), -1);
    assert_int_equal(push1(&q, 0, "F_y", 1e300), -1);
    assert_int_equal(push1(&q, 0, "F_y", -1e300), -1);
    assert_int_equal(push1(&q, 0, "F_y", nextafter(MAX_FORCE, INFINITY)), -1);
    assert_int_equal(push1(&q, 0, "F_y", -MAX_FORCE), 0);
    assert_int_equal(q.count, 2);
    double v = 1;
    char *names[] = { "F_x" };
    rig_force_t late = { .utime = INT64_MAX, .num_values = 1, .name = names, .value = &v };
    assert_int_equal(force_queue_push(&q, &two_forces, &late, INT64_MAX - 1), 0); /* no overflow */
    late.utime = INT64_MAX - LEAD_US - 1;
    assert_int_equal(force_queue_push(&q, &two_forces, &late, -1), -1);
    late.utime = 0;
    assert_int_equal(force_queue_push(&q, &two_forces, &late, INT64_MIN), -1); /* any clock: far */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(queued_values_are_their_own),
        cmocka_unit_test(order),
        cmocka_unit_test(capacity),
        cmocka_unit_test(refusals),
        cmocka_unit_test(against_a_reference),
        cmocka_unit_test(far_future_and_absurd),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
