/* The controller's mode machine, transition by transition. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include "controller/modes.h"
#include "rig_status_t.h"

enum {
    D = RIG_STATUS_T_MODE_DISABLED,
    E = RIG_STATUS_T_MODE_ENABLED,
    F = RIG_STATUS_T_MODE_FAULT,
    S = RIG_STATUS_T_MODE_ESTOP
};

static void transition_table(void **unused)
{
    /* from, event, accepted, to */
    static const struct {
        int8_t from;
        modes_event_t ev;
        bool ok;
        int8_t to;
    } table[] = {
        { D, MODES_ENABLE, true, E },   { D, MODES_DISABLE, true, D }, { D, MODES_RESET, true, D },
        { D, MODES_ESTOP, true, S },    { D, MODES_FAULT, true, F },   { E, MODES_ENABLE, true, E },
        { E, MODES_DISABLE, true, D },  { E, MODES_ESTOP, true, S },   { E, MODES_FAULT, true, F },
        { E, MODES_RESET, true, E },    { F, MODES_ENABLE, false, F }, { F, MODES_DISABLE, false, F },
        { F, MODES_RESET, true, D },    { F, MODES_ESTOP, true, S },   { S, MODES_ENABLE, false, S },
        { S, MODES_DISABLE, false, S }, { S, MODES_FAULT, true, S },   { S, MODES_RESET, true, D },
    };
    for (size_t i = 0; i < sizeof table / sizeof table[0]; i++) {
        modes_t m = { table[i].from, table[i].from == F ? RIG_STATUS_T_FAULT_PLANT : 0 };
        bool ok = modes_handle(&m, table[i].ev, RIG_STATUS_T_FAULT_STATE_STALE);
        if (ok != table[i].ok || m.mode != table[i].to)
            fail_msg("row %zu: from %d event %d gave ok=%d mode %d", i, table[i].from, table[i].ev, ok, m.mode);
    }
}

static void faults_latch_until_reset(void **unused)
{
    modes_t m;
    modes_init(&m);
    assert_true(modes_handle(&m, MODES_ENABLE, 0));
    assert_true(modes_enabled(&m));
    modes_handle(&m, MODES_FAULT, RIG_STATUS_T_FAULT_STATE_STALE);
    modes_handle(&m, MODES_FAULT, RIG_STATUS_T_FAULT_PLANT);
    assert_int_equal(m.fault, RIG_STATUS_T_FAULT_STATE_STALE | RIG_STATUS_T_FAULT_PLANT);
    assert_false(modes_enabled(&m));
    assert_false(modes_handle(&m, MODES_ENABLE, 0)); /* no way back without reset */
    assert_true(modes_handle(&m, MODES_RESET, 0));
    assert_int_equal(m.fault, 0);
    assert_int_equal(m.mode, D); /* reset does not enable */
    assert_true(modes_handle(&m, MODES_ENABLE, 0));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(transition_table),
        cmocka_unit_test(faults_latch_until_reset),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
