/* lib/canopen PDO: the master writes a drive's RPDO1 and TPDO1 mapping by SDO (the CiA 301
 * procedure), then the same mapping is used both ways: controlword + target velocity from master
 * to drive, statusword + velocity actual back on SYNC, checked byte by byte. Mapping errors
 * abort with the CiA 301 codes; frames of the wrong length or with out-of-range values are
 * counted and never applied; the RPDO timeout fires once and recovers. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>
#include "canopen/co_pdo.h"
#include "canopen/co_sdo_server.h"

#define NODE 2

/* the drive */
static uint16_t d_controlword, d_statusword;
static int32_t d_target_velocity, d_velocity;
static int16_t d_torque;
static uint8_t d_mode = 9;
static co_pdo_t d_rpdo, d_tpdo;
static co_od_entry_t d_entries[6 + 26];
static co_od_t d_od;
static co_sdo_server_t server;

/* the master's mirror of it */
static uint16_t m_controlword, m_statusword;
static int32_t m_target_velocity, m_velocity;
static co_od_entry_t m_entries[] = {
    CO_OD_VAR(0x6040, 0, CO_OD_RW | CO_OD_PDO, &m_controlword),
    CO_OD_VAR(0x60FF, 0, CO_OD_RW | CO_OD_PDO, &m_target_velocity),
    CO_OD_VAR(0x6041, 0, CO_OD_RW | CO_OD_PDO, &m_statusword),
    CO_OD_VAR(0x606C, 0, CO_OD_RW | CO_OD_PDO, &m_velocity),
};
static co_od_t m_od = { m_entries, 4 };
static co_pdo_t m_rpdo_out, m_tpdo_in; /* the drive's RPDO1 (sent by the master), TPDO1 */
static co_sdo_client_t client;
static co_txq_t bus;

static int setup(void **unused)
{
    co_od_entry_t app[] = {
        CO_OD_VAR(0x6040, 0, CO_OD_RW | CO_OD_PDO, &d_controlword),
        CO_OD_RANGE(0x60FF, 0, CO_OD_RW | CO_OD_PDO, &d_target_velocity, -100000, 100000),
        CO_OD_VAR(0x6041, 0, CO_OD_R | CO_OD_PDO, &d_statusword),
        CO_OD_VAR(0x606C, 0, CO_OD_R | CO_OD_PDO, &d_velocity),
        CO_OD_VAR(0x6077, 0, CO_OD_R | CO_OD_PDO, &d_torque),
        CO_OD_VAR(0x6060, 0, CO_OD_RW, &d_mode), /* not mappable */
    };
    memcpy(d_entries, app, sizeof app);
    d_od = (co_od_t){ d_entries, 6 };
    /* the drive boots with both PDOs disabled and unmapped */
    co_pdo_init(&d_rpdo, &d_od, false, CO_PDO_COB_INVALID | CO_COB_RPDO(0, NODE), 1);
    co_pdo_init(&d_tpdo, &d_od, true, CO_PDO_COB_INVALID | CO_COB_TPDO(0, NODE), 1);
    d_od.count += co_pdo_od_entries(&d_rpdo, 0x1400, 0x1600, d_entries + d_od.count, 13);
    d_od.count += co_pdo_od_entries(&d_tpdo, 0x1800, 0x1A00, d_entries + d_od.count, 13);
    assert_int_equal(d_od.count, 32);
    co_sdo_server_init(&server, NODE, &d_od);
    co_sdo_client_init(&client, NODE, 10000);
    co_txq_clear(&bus);
    return 0;
}

/* runs the SDO list to its end; returns the status */
static co_sdo_status_t configure(const co_sdo_write_t *w, unsigned n)
{
    co_txq_t to_client = { .count = 0 };
    co_txq_clear(&bus);
    assert_int_equal(co_sdo_client_download_list(&client, w, n, &bus), 0);
    co_sdo_status_t s;
    do {
        for (unsigned i = 0; i < bus.count; i++) co_sdo_server_receive(&server, &bus.frame[i], &to_client);
        co_txq_clear(&bus);
        for (unsigned i = 0; i < to_client.count; i++) co_sdo_client_receive(&client, &to_client.frame[i]);
        co_txq_clear(&to_client);
    } while ((s = co_sdo_client_process(&client, 1000, &bus)) == CO_SDO_BUSY);
    return s;
}

static void map_both(void)
{
    const uint32_t rx_map[] = { CO_PDO_MAP(0x6040, 0, 16), CO_PDO_MAP(0x60FF, 0, 32) };
    const uint32_t tx_map[] = { CO_PDO_MAP(0x6041, 0, 16), CO_PDO_MAP(0x606C, 0, 32) };
    co_pdo_init(&m_rpdo_out, &m_od, true, CO_COB_RPDO(0, NODE), 1);
    co_pdo_init(&m_tpdo_in, &m_od, false, CO_COB_TPDO(0, NODE), 1);
    assert_int_equal(co_pdo_set_mapping(&m_rpdo_out, rx_map, 2), 0);
    assert_int_equal(co_pdo_set_mapping(&m_tpdo_in, tx_map, 2), 0);
    m_rpdo_out.event_timer_ms = 5; /* the drive's RPDO timeout */
    co_sdo_write_t w[2][16];
    unsigned n0 = co_pdo_config_writes(&m_rpdo_out, 0x1400, 0x1600, w[0], 16);
    unsigned n1 = co_pdo_config_writes(&m_tpdo_in, 0x1800, 0x1A00, w[1], 16);
    assert_int_equal(n0, 8); /* disable, count 0, 2 entries, count, type, timer, enable */
    assert_int_equal(w[0][0].value, 0x80000202u);
    assert_int_equal(w[0][7].value, 0x202u);
    assert_int_equal(configure(w[0], n0), CO_SDO_DONE);
    assert_int_equal(configure(w[1], n1), CO_SDO_DONE);
}

static void mapping_by_sdo_used_both_ways(void **unused)
{
    map_both();
    assert_int_equal(d_rpdo.map_count, 2);
    assert_int_equal(d_rpdo.map[1], 0x60FF0020u);
    assert_int_equal(d_rpdo.length, 6);
    assert_int_equal(d_rpdo.event_timer_ms, 5);
    assert_true(co_pdo_valid(&d_rpdo) && co_pdo_valid(&d_tpdo));

    /* master -> drive: controlword 0x000F, target velocity -12345 */
    m_controlword = 0x000F;
    m_target_velocity = -12345;
    co_txq_clear(&bus);
    assert_true(co_pdo_sync(&m_rpdo_out, &bus));
    const uint8_t rx[6] = { 0x0F, 0x00, 0xC7, 0xCF, 0xFF, 0xFF }; /* -12345 = 0xFFFFCFC7 */
    assert_int_equal(bus.frame[0].can_id, 0x202);
    assert_int_equal(bus.frame[0].len, 6);
    assert_memory_equal(bus.frame[0].data, rx, 6);
    assert_true(co_pdo_receive(&d_rpdo, &bus.frame[0]));
    assert_int_equal(d_controlword, 0x000F);
    assert_int_equal(d_target_velocity, -12345);

    /* drive -> master on SYNC: statusword 0x0637, velocity 100000 (0x000186A0) */
    d_statusword = 0x0637;
    d_velocity = 100000;
    co_txq_clear(&bus);
    assert_true(co_pdo_sync(&d_tpdo, &bus));
    const uint8_t tx[6] = { 0x37, 0x06, 0xA0, 0x86, 0x01, 0x00 };
    assert_int_equal(bus.frame[0].can_id, 0x182);
    assert_memory_equal(bus.frame[0].data, tx, 6);
    assert_true(co_pdo_receive(&m_tpdo_in, &bus.frame[0]));
    assert_int_equal(m_statusword, 0x0637);
    assert_int_equal(m_velocity, 100000);
    /* an RPDO object ignores its own direction's calls */
    assert_false(co_pdo_sync(&d_rpdo, &bus));
    assert_false(co_pdo_receive(&d_tpdo, &bus.frame[0]));
}

static void malformed_never_applied(void **unused)
{
    map_both();
    d_controlword = 0x0006;
    d_target_velocity = 77;
    struct can_frame f = { .can_id = 0x202, .len = 5, .data = { 0x0F, 0, 1, 0, 0, 0 } };
    for (int len = 0; len <= 8; len++) { /* every length but 6 */
        if (len == 6) continue;
        f.len = (uint8_t)len;
        assert_true(co_pdo_receive(&d_rpdo, &f));
    }
    assert_int_equal(d_rpdo.wrong_length, 8);
    /* 200000 > the range 100000: the whole frame is refused, the controlword too */
    f.len = 6;
    co_put_u32(f.data + 2, 200000);
    assert_true(co_pdo_receive(&d_rpdo, &f));
    assert_int_equal(d_rpdo.out_of_range, 1);
    assert_int_equal(d_rpdo.received, 0);
    assert_int_equal(d_controlword, 0x0006);
    assert_int_equal(d_target_velocity, 77);
    /* RTR and extended-id frames are not PDOs */
    co_put_u32(f.data + 2, 5);
    f.can_id = 0x202 | CAN_RTR_FLAG;
    assert_false(co_pdo_receive(&d_rpdo, &f));
    f.can_id = 0x202 | CAN_EFF_FLAG;
    assert_false(co_pdo_receive(&d_rpdo, &f));
    assert_int_equal(d_controlword, 0x0006);
    f.can_id = 0x202;
    assert_true(co_pdo_receive(&d_rpdo, &f));
    assert_int_equal(d_target_velocity, 5);
}

static void mapping_errors(void **unused)
{
    co_pdo_t p;
    co_pdo_init(&p, &d_od, false, 0x202, 1);
    const uint32_t good[] = { CO_PDO_MAP(0x6040, 0, 16) };
    assert_int_equal(co_pdo_set_mapping(&p, good, 1), 0);
    uint32_t m[9];
    m[0] = CO_PDO_MAP(0x6041, 0, 16); /* read-only into an RPDO */
    assert_int_equal(co_pdo_set_mapping(&p, m, 1), CO_SDO_ABORT_NOT_MAPPABLE);
    m[0] = CO_PDO_MAP(0x6060, 0, 8); /* not marked mappable */
    assert_int_equal(co_pdo_set_mapping(&p, m, 1), CO_SDO_ABORT_NOT_MAPPABLE);
    m[0] = CO_PDO_MAP(0x6040, 0, 32); /* 32 bits of a 16-bit object */
    assert_int_equal(co_pdo_set_mapping(&p, m, 1), CO_SDO_ABORT_LENGTH);
    m[0] = CO_PDO_MAP(0x6099, 0, 16);
    assert_int_equal(co_pdo_set_mapping(&p, m, 1), CO_SDO_ABORT_NO_OBJECT);
    for (int i = 0; i < 3; i++) m[i] = CO_PDO_MAP(0x60FF, 0, 32); /* 96 bits */
    assert_int_equal(co_pdo_set_mapping(&p, m, 3), CO_SDO_ABORT_MAP_LENGTH);
    for (int i = 0; i < 9; i++) m[i] = CO_PDO_MAP(0x6040, 0, 16);
    assert_int_equal(co_pdo_set_mapping(&p, m, 9), CO_SDO_ABORT_MAP_LENGTH);
    assert_int_equal(co_pdo_set_mapping(&p, m, 4), 0); /* 4 x 16 = 64 bits: fits */
    assert_int_equal(p.length, 8);
    assert_int_equal(co_pdo_set_mapping(&p, good, 1), 0);

    /* through the dictionary: the procedure's order is enforced */
    map_both();
    assert_int_equal(co_od_write(&d_od, 0x1600, 0, 1, 1), CO_SDO_ABORT_STATE); /* PDO enabled */
    assert_int_equal(co_od_write(&d_od, 0x1600, 1, 0x60400010u, 4), CO_SDO_ABORT_STATE);
    assert_int_equal(co_od_write(&d_od, 0x1400, 1, 0x203, 4), CO_SDO_ABORT_RANGE);       /* change while valid */
    assert_int_equal(co_od_write(&d_od, 0x1400, 1, 0x20000202u, 4), CO_SDO_ABORT_RANGE); /* 29-bit */
    assert_int_equal(co_od_write(&d_od, 0x1400, 2, 0xFF, 1), CO_SDO_ABORT_RANGE);        /* not SYNC */
    assert_int_equal(co_od_write(&d_od, 0x1400, 0, 6, 1), CO_SDO_ABORT_READ_ONLY);
    assert_int_equal(co_od_write(&d_od, 0x1400, 1, 0x80000202u, 4), 0);                  /* disable */
    assert_int_equal(co_od_write(&d_od, 0x1600, 1, 0x60400010u, 4), CO_SDO_ABORT_STATE); /* count != 0 */
    assert_int_equal(co_od_write(&d_od, 0x1600, 0, 0, 1), 0);
    assert_int_equal(co_od_write(&d_od, 0x1600, 1, 0x60410010u, 4), 0); /* checked at count */
    assert_int_equal(co_od_write(&d_od, 0x1600, 0, 1, 1), CO_SDO_ABORT_NOT_MAPPABLE);
    assert_int_equal(d_rpdo.map_count, 0);
    assert_int_equal(co_od_write(&d_od, 0x1600, 0, 9, 1), CO_SDO_ABORT_MAP_LENGTH);
    /* a disabled PDO neither sends nor receives */
    struct can_frame f = { .can_id = 0x202, .len = 0 };
    assert_false(co_pdo_receive(&d_rpdo, &f));
}

static void rpdo_timeout_once_and_recovery(void **unused)
{
    map_both(); /* drive's RPDO1 timeout 5 ms */
    co_txq_clear(&bus);
    for (int k = 0; k < 100; k++) assert_false(co_pdo_process(&d_rpdo, 1000)); /* not armed yet */
    co_pdo_sync(&m_rpdo_out, &bus);
    co_pdo_receive(&d_rpdo, &bus.frame[0]);
    int fired = 0, at = -1;
    for (int k = 1; k <= 20; k++)
        if (co_pdo_process(&d_rpdo, 1000)) {
            fired++;
            at = k;
        }
    assert_int_equal(fired, 1);
    assert_int_equal(at, 6); /* 6 ms > 5 ms */
    assert_true(d_rpdo.timed_out);
    co_pdo_receive(&d_rpdo, &bus.frame[0]);
    assert_false(d_rpdo.timed_out);
    assert_int_equal(d_rpdo.timeouts, 1);
    /* every second SYNC: transmission type 2 */
    d_tpdo.trans_type = 2;
    co_txq_clear(&bus);
    for (int k = 0; k < 10; k++) co_pdo_sync(&d_tpdo, &bus);
    assert_int_equal(bus.count, 5);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(mapping_by_sdo_used_both_ways, setup),
        cmocka_unit_test_setup(malformed_never_applied, setup),
        cmocka_unit_test_setup(mapping_errors, setup),
        cmocka_unit_test_setup(rpdo_timeout_once_and_recovery, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
