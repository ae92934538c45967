/* lib/canopen CiA 402: the drive's state machine walked by the master (Switch on disabled ->
 * Operation enabled, quick stop, fault -> fault reset), every state's statusword checked against
 * CiA 402's table (written out here from the standard: bits 0-6, x = don't care), every
 * controlword command against the transitions of CiA 402 figure 34, and the master's timeout
 * message. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>
#include "canopen/co_cia402.h"

/* CiA 402 table 30, bits 6..0 (SOD, QS, VE, F, OE, SO, RTSO); -1 = x */
static const struct {
    co_402_state_t s;
    int bit[7];
} table[] = {
    /*                               RTSO SO OE  F VE QS SOD */
    { CO_402_NOT_READY, { 0, 0, 0, 0, -1, -1, 0 } },
    { CO_402_SWITCH_ON_DISABLED, { 0, 0, 0, 0, -1, -1, 1 } },
    { CO_402_READY, { 1, 0, 0, 0, -1, 1, 0 } },
    { CO_402_SWITCHED_ON, { 1, 1, 0, 0, -1, 1, 0 } },
    { CO_402_OPERATION_ENABLED, { 1, 1, 1, 0, -1, 1, 0 } },
    { CO_402_QUICK_STOP_ACTIVE, { 1, 1, 1, 0, -1, 0, 0 } },
    { CO_402_FAULT_REACTION_ACTIVE, { 1, 1, 1, 1, -1, -1, 0 } },
    { CO_402_FAULT, { 0, 0, 0, 1, -1, -1, 0 } },
};
#define NSTATES (sizeof table / sizeof table[0])

static bool matches(unsigned row, uint16_t sw)
{
    for (int b = 0; b < 7; b++)
        if (table[row].bit[b] >= 0 && ((sw >> b) & 1) != table[row].bit[b]) return false;
    return true;
}

static void expect_statusword(co_402_state_t s, uint16_t sw)
{
    for (unsigned r = 0; r < NSTATES; r++)
        if (table[r].s == s) {
            if (!matches(r, sw)) fail_msg("%s: statusword 0x%04X", co_402_state_name(s), sw);
            return;
        }
    fail_msg("state %d not in the table", s);
}

static void statusword_table(void **unused)
{
    for (unsigned r = 0; r < NSTATES; r++) expect_statusword(table[r].s, co_402_statusword(table[r].s));
    /* decoding: every 7-bit pattern (with any upper bits) decodes to the state whose row it
     * matches, or to unknown when it matches none */
    for (unsigned sw = 0; sw < 0x80; sw++) {
        co_402_state_t want = CO_402_UNKNOWN;
        for (unsigned r = 0; r < NSTATES; r++)
            if (matches(r, (uint16_t)sw)) want = table[r].s;
        assert_int_equal(co_402_state((uint16_t)(sw | 0xFE00)), want);
        assert_int_equal(co_402_state((uint16_t)sw), want);
    }
}

/* the drive after a given controlword, from a given state reached by a path */
static co_402_state_t after(const uint16_t *path, int n, uint16_t cw)
{
    co_402_drive_t d;
    co_402_drive_init(&d);
    co_402_drive_step(&d, 0, false); /* 1: Not ready -> Switch on disabled */
    for (int i = 0; i < n; i++) co_402_drive_step(&d, path[i], false);
    return co_402_drive_step(&d, cw, false);
}

static void transitions(void **unused)
{
    co_402_drive_t d;
    co_402_drive_init(&d);
    assert_int_equal(d.state, CO_402_NOT_READY);
    const uint16_t to_ready[] = { 0x06 }, to_on[] = { 0x06, 0x07 }, to_op[] = { 0x06, 0x07, 0x0F };
    assert_int_equal(after(NULL, 0, 0x06), CO_402_READY);              /* 2 */
    assert_int_equal(after(NULL, 0, 0x07), CO_402_SWITCH_ON_DISABLED); /* no such transition */
    assert_int_equal(after(NULL, 0, 0x0F), CO_402_SWITCH_ON_DISABLED);
    assert_int_equal(after(to_ready, 1, 0x07), CO_402_SWITCHED_ON);        /* 3 */
    assert_int_equal(after(to_ready, 1, 0x0F), CO_402_OPERATION_ENABLED);  /* 3 + 4 */
    assert_int_equal(after(to_ready, 1, 0x00), CO_402_SWITCH_ON_DISABLED); /* 7 disable voltage */
    assert_int_equal(after(to_ready, 1, 0x02), CO_402_SWITCH_ON_DISABLED); /* 7 quick stop */
    assert_int_equal(after(to_on, 2, 0x0F), CO_402_OPERATION_ENABLED);     /* 4 */
    assert_int_equal(after(to_on, 2, 0x06), CO_402_READY);                 /* 6 */
    assert_int_equal(after(to_on, 2, 0x0D), CO_402_SWITCH_ON_DISABLED);    /* 10: bit 1 clear */
    assert_int_equal(after(to_op, 3, 0x07), CO_402_SWITCHED_ON);           /* 5 */
    assert_int_equal(after(to_op, 3, 0x0E), CO_402_READY);                 /* 8 */
    assert_int_equal(after(to_op, 3, 0x00), CO_402_SWITCH_ON_DISABLED);    /* 9 */
    assert_int_equal(after(to_op, 3, 0x0B), CO_402_QUICK_STOP_ACTIVE);     /* 11: bit 2 clear */
    assert_int_equal(after(to_op, 3, 0x0F), CO_402_OPERATION_ENABLED);     /* stays */
}

static void quick_stop_and_fault(void **unused)
{
    co_402_drive_t d;
    co_402_drive_init(&d);
    const uint16_t walk[] = { 0, 0x06, 0x07, 0x0F };
    for (int i = 0; i < 4; i++) co_402_drive_step(&d, walk[i], false);
    assert_int_equal(d.state, CO_402_OPERATION_ENABLED);
    assert_true(co_402_drive_follows_targets(&d));
    co_402_drive_step(&d, 0x02, false);
    assert_int_equal(d.state, CO_402_QUICK_STOP_ACTIVE);
    assert_false(co_402_drive_follows_targets(&d));
    assert_true(co_402_drive_powered(&d));
    co_402_drive_step(&d, 0x02, false); /* still braking */
    assert_int_equal(d.state, CO_402_QUICK_STOP_ACTIVE);
    co_402_drive_step(&d, 0x02, true); /* 12: stopped */
    assert_int_equal(d.state, CO_402_SWITCH_ON_DISABLED);
    expect_statusword(d.state, co_402_statusword(d.state));

    for (int i = 1; i < 4; i++) co_402_drive_step(&d, walk[i], false);
    co_402_drive_fault(&d, 0x8611);
    co_402_drive_step(&d, 0x0F, false); /* 13 */
    assert_int_equal(d.state, CO_402_FAULT_REACTION_ACTIVE);
    co_402_drive_step(&d, 0x0F, true); /* 14 */
    assert_int_equal(d.state, CO_402_FAULT);
    co_402_drive_step(&d, 0x0F, true);
    co_402_drive_step(&d, 0x06, true); /* no reset, no way out */
    assert_int_equal(d.state, CO_402_FAULT);
    co_402_drive_step(&d, 0x80, true); /* 15: rising edge of bit 7 */
    assert_int_equal(d.state, CO_402_SWITCH_ON_DISABLED);
    /* a fault reset held high is not an edge: a second fault stays until bit 7 drops and rises */
    co_402_drive_fault(&d, 0x8611);
    co_402_drive_step(&d, 0x80, true);
    co_402_drive_step(&d, 0x80, true);
    assert_int_equal(d.state, CO_402_FAULT);
    co_402_drive_step(&d, 0x80, true);
    assert_int_equal(d.state, CO_402_FAULT);
    co_402_drive_step(&d, 0x00, true);
    co_402_drive_step(&d, 0x80, true);
    assert_int_equal(d.state, CO_402_SWITCH_ON_DISABLED);
}

/* master and drive in a loop, one step a millisecond */
static int run(co_402_master_t *m, co_402_drive_t *d, int steps, co_402_state_t *seen, int *nseen)
{
    uint16_t sw = co_402_statusword(d->state);
    for (int k = 0; k < steps; k++) {
        uint16_t cw = co_402_master_step(m, sw, 1000);
        if (m->status != CO_402_MASTER_BUSY) return k;
        co_402_state_t s = co_402_drive_step(d, cw, true);
        sw = co_402_statusword(s);
        expect_statusword(s, sw);
        if (seen && (*nseen == 0 || seen[*nseen - 1] != s)) seen[(*nseen)++] = s;
    }
    return steps;
}

static void master_walks_the_drive(void **unused)
{
    co_402_master_t m;
    co_402_drive_t d;
    co_402_master_init(&m, 4, 100000);
    co_402_drive_init(&d);
    co_402_master_want(&m, CO_402_WANT_ENABLED, false);
    co_402_state_t seen[16];
    int n = 0;
    assert_true(run(&m, &d, 50, seen, &n) < 50);
    assert_int_equal(m.status, CO_402_MASTER_DONE);
    const co_402_state_t expect[] = { CO_402_SWITCH_ON_DISABLED, CO_402_READY, CO_402_SWITCHED_ON,
                                      CO_402_OPERATION_ENABLED };
    assert_int_equal(n, 4);
    assert_memory_equal(seen, expect, sizeof expect);
    assert_int_equal(m.controlword, 0x0F);

    /* a fault: the master reports it and keeps the drive down until asked to reset */
    co_402_drive_fault(&d, 0x2310);
    co_402_drive_step(&d, 0x0F, true);
    co_402_drive_step(&d, 0x0F, true);
    assert_int_equal(d.state, CO_402_FAULT);
    co_402_master_step(&m, co_402_statusword(d.state), 1000);
    assert_int_equal(m.status, CO_402_MASTER_FAILED);
    assert_string_equal(m.error, "node 4: drive in Fault (statusword 0x0008); a fault reset was not requested");
    assert_int_equal(m.controlword, 0x00);
    co_402_master_want(&m, CO_402_WANT_ENABLED, true);
    n = 0;
    run(&m, &d, 50, seen, &n);
    assert_int_equal(m.status, CO_402_MASTER_DONE);
    assert_int_equal(seen[0], CO_402_SWITCH_ON_DISABLED); /* fault reset worked */
    assert_int_equal(d.state, CO_402_OPERATION_ENABLED);
    /* back down to disabled */
    co_402_master_want(&m, CO_402_WANT_DISABLED, false);
    run(&m, &d, 50, NULL, NULL);
    assert_int_equal(m.status, CO_402_MASTER_DONE);
    assert_int_equal(d.state, CO_402_SWITCH_ON_DISABLED);
}

static void master_timeout_names_transition(void **unused)
{
    co_402_master_t m;
    co_402_master_init(&m, 3, 500000);
    co_402_master_want(&m, CO_402_WANT_ENABLED, false);
    /* a drive stuck in Switched on (answers 0x0233 whatever it is told) */
    int k = 0;
    while (k < 1000 && (co_402_master_step(&m, 0x0233, 1000), m.status == CO_402_MASTER_BUSY)) k++;
    assert_int_equal(m.status, CO_402_MASTER_FAILED);
    assert_int_equal(k, 501); /* the first step starts the clock at 0; fails at 501 ms > 500 */
    assert_string_equal(
        m.error, "node 3: transition Switched on -> Operation enabled timed out after 501 ms (statusword 0x0233)");
    assert_int_equal(co_402_master_step(&m, 0x0233, 1000), 0x00); /* failed: disable voltage */
    assert_string_equal(co_402_mode_name(CO_402_MODE_CSV), "cyclic synchronous velocity");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(statusword_table),
        cmocka_unit_test(transitions),
        cmocka_unit_test(quick_stop_and_fault),
        cmocka_unit_test(master_walks_the_drive),
        cmocka_unit_test(master_timeout_names_transition),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
