/* The plant's command gate: start-up guard, age limit, invalid commands, reordering; the limit
 * in sim time (watchdog_expiry_us, issue 12, D11), against the tick-by-tick judgement. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include "plant/watchdog.h"

#define LIMIT 5000
#define PERIOD 1000
#define VOLTAGE RIG_COMMAND_T_MODE_VOLTAGE

static watchdog_t wd;

static int setup(void **unused)
{
    watchdog_init(&wd, LIMIT, PERIOD, 1, 1u << VOLTAGE);
    return 0;
}

static msg_command_t cmd(int64_t state_seq, int8_t mode, double v)
{
    msg_command_t c = { .utime = state_seq * PERIOD,
                        .seq = state_seq + 100,
                        .state_seq = state_seq,
                        .mode = mode,
                        .num_joints = 1,
                        .value = { v } };
    return c;
}

static int8_t out(int64_t now_us, double *v)
{
    int64_t seq;
    return watchdog_output(&wd, now_us, v, &seq);
}

static void nothing_applied_before_a_command(void **unused)
{
    double v = 1;
    assert_int_equal(out(0, &v), RIG_COMMAND_T_MODE_DISABLED);
    assert_float_equal(v, 0, 0);
    assert_true(wd.fault & RIG_STATE_T_FAULT_COMMAND_STALE);
}

/* A controller left running from an earlier run answers states this plant never published. */
static void startup_guard(void **unused)
{
    msg_command_t c = cmd(0, VOLTAGE, 3.0);
    assert_int_equal(watchdog_offer(&wd, &c), -1); /* nothing published yet */
    assert_true(wd.fault & RIG_STATE_T_FAULT_STALE_CONTROLLER);
    watchdog_published(&wd, 0);
    msg_command_t future = cmd(7, VOLTAGE, 3.0);
    assert_int_equal(watchdog_offer(&wd, &future), -1);
    assert_int_equal(wd.rejected, 2);
    assert_int_equal(watchdog_offer(&wd, &c), 0);
    assert_false(wd.fault & RIG_STATE_T_FAULT_STALE_CONTROLLER);
}

/* The command answering state k (at k*T) may be held over the ticks that end by k*T + limit. */
static void age_limit_to_the_tick(void **unused)
{
    double v;
    watchdog_published(&wd, 10);
    msg_command_t c = cmd(10, VOLTAGE, 3.0);
    assert_int_equal(watchdog_offer(&wd, &c), 0);
    for (int64_t tick = 10; tick <= 14; tick++) {
        assert_int_equal(out(tick * PERIOD, &v), VOLTAGE);
        assert_float_equal(v, 3.0, 0);
    }
    assert_int_equal(out(15 * PERIOD, &v), RIG_COMMAND_T_MODE_DISABLED); /* would end at 16 ms */
    assert_float_equal(v, 0, 0);
    assert_true(wd.fault & RIG_STATE_T_FAULT_COMMAND_STALE);
    /* a fresh command clears it */
    watchdog_published(&wd, 15);
    msg_command_t d = cmd(15, VOLTAGE, -2.0);
    assert_int_equal(watchdog_offer(&wd, &d), 0);
    assert_int_equal(out(15 * PERIOD, &v), VOLTAGE);
    assert_float_equal(v, -2.0, 0);
    assert_false(wd.fault & RIG_STATE_T_FAULT_COMMAND_STALE);
}

/* Non-finite, wrong-mode or mis-sized: zero at once, until a valid command arrives. */
static void invalid_commands_zero_at_once(void **unused)
{
    double v;
    watchdog_published(&wd, 1);
    msg_command_t good = cmd(1, VOLTAGE, 3.0);
    assert_int_equal(watchdog_offer(&wd, &good), 0);
    msg_command_t bad[] = { cmd(1, VOLTAGE, NAN), cmd(1, VOLTAGE, INFINITY), cmd(1, RIG_COMMAND_T_MODE_TORQUE, 1.0),
                            cmd(1, 99, 1.0),      cmd(1, -1, 1.0),           cmd(1, VOLTAGE, 1.0) };
    bad[5].num_joints = 2;
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        assert_int_equal(watchdog_offer(&wd, &good), 0);
        assert_int_equal(out(1 * PERIOD, &v), VOLTAGE);
        assert_int_equal(watchdog_offer(&wd, &bad[i]), -1);
        assert_int_equal(out(1 * PERIOD, &v), RIG_COMMAND_T_MODE_DISABLED);
        assert_float_equal(v, 0, 0);
        assert_true(wd.fault & RIG_STATE_T_FAULT_COMMAND_INVALID);
    }
    assert_int_equal(wd.rejected, 6);
    assert_int_equal(watchdog_offer(&wd, &good), 0);
    assert_int_equal(out(1 * PERIOD, &v), VOLTAGE);
    assert_false(wd.fault & RIG_STATE_T_FAULT_COMMAND_INVALID);
}

static void reordered_and_disabled(void **unused)
{
    double v;
    watchdog_published(&wd, 3);
    msg_command_t c3 = cmd(3, VOLTAGE, 3.0), c2 = cmd(2, VOLTAGE, 2.0), off = cmd(3, RIG_COMMAND_T_MODE_DISABLED, 9.0);
    assert_int_equal(watchdog_offer(&wd, &c3), 0);
    assert_int_equal(watchdog_offer(&wd, &c2), -1); /* older than the one applied */
    assert_int_equal(out(3 * PERIOD, &v), VOLTAGE);
    assert_float_equal(v, 3.0, 0);
    assert_int_equal(watchdog_offer(&wd, &off), 0); /* DISABLED: zero, not a fault */
    assert_int_equal(out(3 * PERIOD, &v), RIG_COMMAND_T_MODE_DISABLED);
    assert_float_equal(v, 0, 0);
    assert_int_equal(wd.fault, 0);
}

/* Issue 12, D11: ticks the plant slept through were integrated with the old command. The command
 * of state k may be applied until k*T + limit of sim time, the end of the last tick it is held
 * over, and from there on zero: expiry agrees with watchdog_output tick by tick for every state,
 * limit and period; no command, or an invalid one, has no expiry (INT64_MIN: zero at once). */
static void expiry_in_sim_time(void **unused)
{
    assert_int_equal(watchdog_expiry_us(&wd), INT64_MIN); /* nothing accepted */
    const int64_t limits[] = { PERIOD, LIMIT, 5500, 200000 };
    for (size_t i = 0; i < sizeof limits / sizeof limits[0]; i++) {
        watchdog_init(&wd, limits[i], PERIOD, 1, 1u << VOLTAGE);
        for (int64_t k = 0; k < 50; k += 7) {
            watchdog_published(&wd, k);
            msg_command_t c = cmd(k, VOLTAGE, 3.0);
            assert_int_equal(watchdog_offer(&wd, &c), 0);
            int64_t until = watchdog_expiry_us(&wd);
            assert_int_equal(until, k * PERIOD + limits[i]);
            for (int64_t tick = k; tick < k + limits[i] / PERIOD + 3; tick++) {
                double v;
                bool held = out(tick * PERIOD, &v) == VOLTAGE;
                if (held != (tick * PERIOD + PERIOD <= until))
                    fail_msg("limit %lld, state %lld, tick %lld: held %d, expiry %lld", (long long)limits[i],
                             (long long)k, (long long)tick, held, (long long)until);
            }
        }
    }
    msg_command_t bad = cmd(49, VOLTAGE, NAN);
    assert_int_equal(watchdog_offer(&wd, &bad), -1);
    assert_int_equal(watchdog_expiry_us(&wd), INT64_MIN);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(nothing_applied_before_a_command, setup),
        cmocka_unit_test_setup(startup_guard, setup),
        cmocka_unit_test_setup(age_limit_to_the_tick, setup),
        cmocka_unit_test_setup(invalid_commands_zero_at_once, setup),
        cmocka_unit_test_setup(reordered_and_disabled, setup),
        cmocka_unit_test_setup(expiry_in_sim_time, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
