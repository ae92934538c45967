/* lib/core/tick: the accounting of a tick woken by a timer of its own (tick_account), against
 * the deadlines worked out by hand; the absolute timer (tick_timer_*) and the wait for a datagram
 * or the timer (bus_handle_until) on memq://, with their failure paths. No timed assertion: a
 * timer armed in the past must fire, one an hour ahead must not have. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <poll.h>
#include <unistd.h>
#include "core/bus.h"
#include "core/tick.h"

static void account_on_time_and_late(void **state)
{
    (void)state;
    tick_t t;
    tick_init(&t, 1000, 5000); /* deadlines 5000 + 1000 k */
    t.count = 1;
    int64_t missed = 0;
    assert_int_equal(tick_account(&t, 6007, &missed), 7); /* deadline 6000 */
    assert_int_equal(t.count, 2);
    assert_int_equal(missed, 0);
    assert_int_equal(tick_deadline_us(&t), 7000);
    assert_int_equal(tick_account(&t, 6990, &missed), -10); /* early (a signal): negative, not skipped */
    assert_int_equal(t.count, 3);
    assert_int_equal(missed, 0);
}

static void account_skips_whole_periods(void **state)
{
    (void)state;
    tick_t t;
    tick_init(&t, 1000, 0);
    t.count = 1;
    int64_t missed = 2;
    /* woken 3.5 periods after the deadline of tick 1: ticks 2, 3, 4 slept through, next is 5 */
    assert_int_equal(tick_account(&t, 1000 + 3500, &missed), 3500);
    assert_int_equal(missed, 5);
    assert_int_equal(tick_deadline_us(&t), 5000);
    assert_int_equal(tick_account(&t, 5000, NULL), 0); /* NULL: not counted, still skipped right */
    assert_int_equal(tick_deadline_us(&t), 6000);
}

static void timer_fires_in_the_past_not_an_hour_ahead(void **state)
{
    (void)state;
    char err[ERR_LEN];
    int fd = tick_timer_open(err);
    assert_true(fd >= 0);
    struct pollfd pfd = { .fd = fd, .events = POLLIN };
    assert_int_equal(tick_timer_arm(fd, tick_monotonic_us() + 3600 * 1000000LL), 0);
    assert_int_equal(poll(&pfd, 1, 0), 0);
    assert_int_equal(tick_timer_arm(fd, tick_monotonic_us() - 1000), 0);
    assert_int_equal(poll(&pfd, 1, -1), 1); /* blocks until it fired: it must */
    close(fd);
    assert_int_equal(tick_timer_arm(-1, 1000), -1);
}

static int handled;
static void on_message(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)rbuf, (void)channel, (void)user;
    handled++;
}

static void handle_until_message_or_timer(void **state)
{
    (void)state;
    char err[ERR_LEN];
    lcm_t *lcm = bus_open("memq://", err);
    assert_non_null(lcm);
    lcm_subscribe(lcm, "T", on_message, NULL);
    bus_set_t set = { 0 };
    bus_set_add(&set, lcm);
    int fd = tick_timer_open(err);
    assert_true(fd >= 0);
    assert_int_equal(tick_timer_arm(fd, tick_monotonic_us() + 3600 * 1000000LL), 0);
    uint8_t byte = 1;
    assert_int_equal(lcm_publish(lcm, "T", &byte, 1), 0);
    assert_int_equal(bus_handle_until(&set, fd), 1); /* the message, the timer an hour away */
    assert_int_equal(handled, 1);
    assert_int_equal(tick_timer_arm(fd, tick_monotonic_us() - 1), 0);
    assert_int_equal(lcm_publish(lcm, "T", &byte, 1), 0);
    assert_int_equal(bus_handle_until(&set, fd), 2); /* both ready: the deadline first */
    assert_int_equal(handled, 1);
    assert_int_equal(bus_handle_until(&set, fd), 1); /* the timer read: then the message */
    assert_int_equal(handled, 2);
    close(fd);
    assert_int_equal(bus_handle_until(&set, fd), -1); /* not a descriptor: an error, never a hang */
    lcm_destroy(lcm);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(account_on_time_and_late),
        cmocka_unit_test(account_skips_whole_periods),
        cmocka_unit_test(timer_fires_in_the_past_not_an_hour_ahead),
        cmocka_unit_test(handle_until_message_or_timer),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
