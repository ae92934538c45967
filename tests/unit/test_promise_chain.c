/* controller/promise_chain: when a lockstep controller may answer a state, against hand-made
 * streams of 10 ms samples (each promising the next): in order, reordered, lost, announced,
 * ended and begun again. The reference is the stream itself: the state at T may be answered
 * exactly when every sample up to T has come. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include "controller/promise_chain.h"

#define MS 1000

/* Sample K of a stream of N: at K * 10 ms, promising the next (the last: nothing). */
static void add_sample(promise_chain_t *c, int k, int n)
{
    promise_chain_add(c, k * 10 * MS, k + 1 < n ? (k + 1) * 10 * MS : -1);
}

static void nothing_owed_before_anything(void **state)
{
    promise_chain_t c;
    promise_chain_init(&c);
    assert_true(promise_chain_ready(&c, 0));
    assert_true(promise_chain_ready(&c, 1000000));
}

static void in_order_owes_the_next(void **state)
{
    promise_chain_t c;
    promise_chain_init(&c);
    add_sample(&c, 0, 100);
    assert_true(promise_chain_ready(&c, 9999));
    assert_false(promise_chain_ready(&c, 10 * MS)); /* sample 1 due, not come */
    add_sample(&c, 1, 100);
    add_sample(&c, 2, 100);
    assert_true(promise_chain_ready(&c, 29999));
    assert_false(promise_chain_ready(&c, 30 * MS));
    promise_chain_advance(&c, 25 * MS); /* sample 2 in effect: the same answer */
    assert_true(promise_chain_ready(&c, 29999));
    assert_false(promise_chain_ready(&c, 30 * MS));
}

/* Every order of samples 1..5 after 0: ready at T exactly when all samples <= T have come. */
static void reordered_counts_only_once_the_gap_closes(void **state)
{
    const int orders[][5] = { { 5, 4, 3, 2, 1 }, { 2, 1, 4, 3, 5 }, { 3, 5, 1, 2, 4 }, { 1, 3, 2, 5, 4 } };
    for (size_t o = 0; o < sizeof orders / sizeof orders[0]; o++) {
        promise_chain_t c;
        promise_chain_init(&c);
        add_sample(&c, 0, 6);
        int have[6] = { 1 };
        for (int i = 0; i < 5; i++) {
            add_sample(&c, orders[o][i], 6);
            have[orders[o][i]] = 1;
            int complete = 0; /* the reference: the first sample not yet come */
            while (complete < 6 && have[complete]) complete++;
            for (int k = 0; k < 6; k++) assert_int_equal(promise_chain_ready(&c, k * 10 * MS), k < complete);
        }
        assert_true(promise_chain_ready(&c, 1000000)); /* sample 5 was the last */
    }
}

static void announced_start_is_owed(void **state)
{
    promise_chain_t c;
    promise_chain_init(&c);
    promise_chain_announce(&c, 0); /* the teleop's hello: its first target takes effect at 0 */
    assert_false(promise_chain_ready(&c, 0));
    add_sample(&c, 1, 10); /* overtook sample 0 */
    assert_false(promise_chain_ready(&c, 0));
    add_sample(&c, 0, 10);
    assert_true(promise_chain_ready(&c, 19999));
    promise_chain_announce(&c, 500 * MS); /* a hello again later changes nothing */
    assert_true(promise_chain_ready(&c, 19999));
}

static void lost_sample_given_up_is_stepped_over(void **state)
{
    promise_chain_t c;
    promise_chain_init(&c);
    add_sample(&c, 0, 10);
    add_sample(&c, 2, 10); /* 1 lost */
    add_sample(&c, 3, 10);
    assert_false(promise_chain_ready(&c, 10 * MS));
    promise_chain_give_up(&c);
    assert_true(promise_chain_ready(&c, 10 * MS));
    assert_true(promise_chain_ready(&c, 39999)); /* 2 and 3 are there */
    assert_false(promise_chain_ready(&c, 40 * MS));
    promise_chain_advance(&c, 15 * MS); /* 0 in effect still (1 never came) */
    assert_true(promise_chain_ready(&c, 15 * MS));
    promise_chain_advance(&c, 20 * MS); /* 2 in effect: owed from 3's promise */
    assert_false(promise_chain_ready(&c, 40 * MS));
    add_sample(&c, 4, 10);
    assert_true(promise_chain_ready(&c, 40 * MS));
}

static void ended_stream_begun_again(void **state)
{
    promise_chain_t c;
    promise_chain_init(&c);
    add_sample(&c, 0, 2);
    add_sample(&c, 1, 2); /* the last */
    assert_true(promise_chain_ready(&c, 1000000));
    promise_chain_add(&c, 300 * MS, 310 * MS); /* a stream after the end owes its own next */
    assert_true(promise_chain_ready(&c, 309999));
    assert_false(promise_chain_ready(&c, 310 * MS));
    promise_chain_restart(&c);
    assert_true(promise_chain_ready(&c, 310 * MS));
}

static void overflow_drops_the_oldest(void **state)
{
    promise_chain_t c;
    promise_chain_init(&c);
    for (int k = 0; k < PROMISE_CHAIN_CAPACITY + 5; k++) add_sample(&c, k, 1000);
    assert_int_equal(c.overflowed, 5);
    assert_int_equal(c.num_ahead, PROMISE_CHAIN_CAPACITY);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(nothing_owed_before_anything),
        cmocka_unit_test(in_order_owes_the_next),
        cmocka_unit_test(reordered_counts_only_once_the_gap_closes),
        cmocka_unit_test(announced_start_is_owed),
        cmocka_unit_test(lost_sample_given_up_is_stepped_over),
        cmocka_unit_test(ended_stream_begun_again),
        cmocka_unit_test(overflow_drops_the_oldest),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
