/* lib/canopen NMT, heartbeat, SYNC and EMCY, master and slave objects paired in memory with
 * injected time: boot -> pre-operational -> operational, the boot-up wait and its timeout
 * message, heartbeat loss detected within its timeout and the recovery, missed SYNC counting,
 * and EMCY encoding/decoding against CiA 301's layout. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>
#include "canopen/co_emcy.h"
#include "canopen/co_heartbeat.h"
#include "canopen/co_nmt.h"
#include "canopen/co_sync.h"

static co_txq_t bus; /* every frame sent, in order */

static void boot_to_operational(void **unused)
{
    co_nmt_master_t m;
    co_nmt_slave_t s3, s4;
    co_nmt_master_init(&m);
    co_txq_clear(&bus);
    co_nmt_master_command(&m, CO_NMT_RESET_COMM, 0, &bus);
    assert_int_equal(bus.frame[0].can_id, 0x000);
    assert_int_equal(bus.frame[0].len, 2);
    assert_int_equal(bus.frame[0].data[0], 0x82);
    assert_int_equal(bus.frame[0].data[1], 0);
    co_nmt_master_wait_bootup(&m, 3, 100000, "reset communication");
    co_nmt_master_wait_bootup(&m, 4, 100000, "reset communication");
    assert_int_equal(co_nmt_master_process(&m, 1000), 2);

    /* node 3 boots: the boot-up frame is 0x703 [00] and it is pre-operational */
    co_txq_clear(&bus);
    co_nmt_slave_init(&s3, 3, &bus);
    co_nmt_slave_init(&s4, 4, &bus);
    assert_int_equal(bus.count, 2);
    assert_int_equal(bus.frame[0].can_id, 0x703);
    assert_int_equal(bus.frame[0].len, 1);
    assert_int_equal(bus.frame[0].data[0], 0x00);
    assert_int_equal(s3.state, CO_NMT_PRE_OPERATIONAL);
    assert_true(co_nmt_master_receive(&m, &bus.frame[0]));
    assert_int_equal(co_nmt_master_process(&m, 1000), 1); /* node 4 not heard yet */
    assert_true(co_nmt_master_receive(&m, &bus.frame[1]));
    assert_int_equal(co_nmt_master_process(&m, 1000), 0);
    assert_int_equal(m.node[3].state, CO_NMT_PRE_OPERATIONAL);

    /* start node 3 only; its heartbeat reports operational */
    co_txq_clear(&bus);
    co_nmt_master_command(&m, CO_NMT_START, 3, &bus);
    assert_true(co_nmt_slave_receive(&s3, &bus.frame[0], &bus));
    assert_false(co_nmt_slave_receive(&s4, &bus.frame[0], &bus)); /* not for node 4 */
    assert_int_equal(s3.state, CO_NMT_OPERATIONAL);
    assert_int_equal(s4.state, CO_NMT_PRE_OPERATIONAL);
    co_nmt_master_wait_state(&m, 3, CO_NMT_OPERATIONAL, 50000, "start");
    co_hb_producer_t hb;
    co_hb_producer_init(&hb, 3, 10);
    co_txq_clear(&bus);
    for (int t = 0; t < 10; t++) co_hb_producer_process(&hb, 1000, s3.state, &bus);
    assert_int_equal(bus.count, 1);
    assert_int_equal(bus.frame[0].can_id, 0x703);
    assert_int_equal(bus.frame[0].data[0], 0x05);
    co_nmt_master_receive(&m, &bus.frame[0]);
    assert_int_equal(co_nmt_master_process(&m, 1000), 0);

    /* stop, pre-op, and reset node: a new boot-up, the reset reported to the application */
    struct can_frame cmd = { .can_id = 0, .len = 2, .data = { 0x02, 3 } };
    co_nmt_slave_receive(&s3, &cmd, &bus);
    assert_int_equal(s3.state, CO_NMT_STOPPED);
    cmd.data[0] = 0x80;
    co_nmt_slave_receive(&s3, &cmd, &bus);
    assert_int_equal(s3.state, CO_NMT_PRE_OPERATIONAL);
    co_txq_clear(&bus);
    cmd.data[0] = 0x81;
    co_nmt_slave_receive(&s3, &cmd, &bus);
    assert_int_equal(s3.reset, CO_NMT_RESET_NODE);
    assert_int_equal(bus.count, 1);
    assert_int_equal(bus.frame[0].can_id, 0x703);
    co_nmt_master_receive(&m, &bus.frame[0]);
    assert_int_equal(m.unexpected_bootups, 1); /* the master did not ask for this reset */
    /* malformed NMT: wrong length, unknown command: ignored and counted */
    struct can_frame bad = { .can_id = 0, .len = 1, .data = { 0x01 } };
    assert_false(co_nmt_slave_receive(&s3, &bad, &bus));
    bad.len = 2;
    bad.data[0] = 0x33;
    bad.data[1] = 3;
    assert_false(co_nmt_slave_receive(&s3, &bad, &bus));
    assert_int_equal(s3.malformed, 2);
    assert_int_equal(s3.state, CO_NMT_PRE_OPERATIONAL);
}

static void bootup_timeout_names_node_and_step(void **unused)
{
    co_nmt_master_t m;
    co_nmt_master_init(&m);
    co_txq_clear(&bus);
    co_nmt_master_command(&m, CO_NMT_RESET_NODE, 7, &bus);
    co_nmt_master_wait_bootup(&m, 7, 2000000, "reset node");
    for (int t = 0; t < 1999; t++) assert_int_equal(co_nmt_master_process(&m, 1000), 1);
    assert_int_equal(co_nmt_master_process(&m, 1000), -1);
    assert_string_equal(m.error, "node 7: reset node: no boot-up within 2000 ms (last heard: unknown (nothing heard))");
    assert_int_equal(co_nmt_master_process(&m, 1000), 0); /* the waits were dropped */
    /* a heartbeat with an invalid state byte is not recorded */
    struct can_frame f = { .can_id = 0x707, .len = 1, .data = { 0x33 } };
    assert_false(co_nmt_master_receive(&m, &f));
    assert_int_equal(m.malformed, 1);
    assert_int_equal(m.node[7].state, CO_NMT_UNKNOWN);
    co_nmt_master_wait_state(&m, 7, CO_NMT_OPERATIONAL, 3000, "start");
    f.data[0] = 0x7F;
    co_nmt_master_receive(&m, &f);
    for (int t = 0; t < 2; t++) co_nmt_master_process(&m, 1000);
    assert_int_equal(co_nmt_master_process(&m, 1000), -1);
    assert_string_equal(m.error,
                        "node 7: start: no heartbeat reporting operational within 3 ms (last heard: pre-operational)");
}

static void heartbeat_loss_and_recovery(void **unused)
{
    co_hb_producer_t p;
    co_hb_consumer_t c;
    co_hb_producer_init(&p, 2, 20); /* 20 ms */
    co_hb_consumer_init(&c);
    co_hb_consumer_set(&c, 0, 2, 50); /* timeout 50 ms */
    assert_int_equal(c.entry[0], 0x00020032u);
    int64_t t = 0, lost_at = 0, late_at = -1, back_at = -1;
    for (; t < 1000000; t += 1000) { /* 1 s at 1 kHz; the producer goes silent at 0.3 s */
        co_txq_clear(&bus);
        p.muted = t >= 300000 && t < 600000;
        if (p.muted && !lost_at) lost_at = t;
        co_hb_producer_process(&p, 1000, CO_NMT_OPERATIONAL, &bus);
        for (unsigned i = 0; i < bus.count; i++) co_hb_consumer_receive(&c, &bus.frame[i]);
        int changes = co_hb_consumer_process(&c, 1000);
        const co_hb_slot_t *s = co_hb_consumer_slot(&c, 2);
        if (changes && s->state == CO_HB_LATE) late_at = t;
        if (changes && s->state == CO_HB_ALIVE) back_at = t;
    }
    /* heartbeats every 20 ms from the 20th step (t = 19, 39, ... ms): the last before the
     * silence at 299 ms. The consumer counts 1 ms per step from the frame's step on, so it sees
     * 51 ms > 50 ms of silence 50 steps later: 349 ms, within the timeout of the last one heard.
     * The producer's clock ran on through the silence: the next heartbeat at 619 ms. */
    assert_int_equal(late_at, 349000);
    assert_int_equal(back_at, 619000);
    const co_hb_slot_t *s = co_hb_consumer_slot(&c, 2);
    assert_int_equal(s->late_events, 1);
    assert_int_equal(s->recoveries, 1);
    assert_int_equal(s->received, p.sent);
    assert_non_null(strstr(c.error, "node 2: heartbeat late: none for 51 ms (consumer timeout 50 ms, 0x1016:01)"));
    /* a node never heard is not reported (monitoring starts with its first heartbeat) */
    co_hb_consumer_set(&c, 1, 9, 10);
    int changes = 0;
    for (int k = 0; k < 100; k++) changes += co_hb_consumer_process(&c, 1000);
    assert_int_equal(changes, 1); /* node 2's (its producer stopped with the loop) */
    assert_int_equal(co_hb_consumer_slot(&c, 2)->state, CO_HB_LATE);
    assert_int_equal(co_hb_consumer_slot(&c, 9)->state, CO_HB_WAITING);
    /* the dictionary view: sub 0 = count, sub 1.. = entries; a write there re-arms the slot */
    co_od_entry_t e[4];
    assert_int_equal(co_hb_consumer_od_entries(&c, e, 4), 3);
    co_od_t od = { e, 3 };
    assert_int_equal(co_od_write(&od, 0x1016, 0, 1, 1), CO_SDO_ABORT_READ_ONLY);
    assert_int_equal(co_od_write(&od, 0x1016, 2, 0x000A0064u, 4), 0);
    co_hb_consumer_process(&c, 1000);
    assert_null(co_hb_consumer_slot(&c, 9));
    assert_int_equal(co_hb_consumer_slot(&c, 10)->state, CO_HB_WAITING);
}

static void sync_producer_and_missed(void **unused)
{
    co_sync_producer_t p;
    co_sync_consumer_t c;
    co_sync_producer_init(&p, 1000, 0);
    co_sync_consumer_init(&c, 1000);
    int dropped = 0;
    for (int t = 0; t < 10000; t++) { /* 10 s at 1 kHz... in 1 ms steps: 10 000 SYNC */
        co_txq_clear(&bus);
        co_sync_producer_process(&p, 1000, &bus);
        co_sync_consumer_process(&c, 1000);
        assert_int_equal(bus.count, 1);
        assert_int_equal(bus.frame[0].can_id, 0x080);
        assert_int_equal(bus.frame[0].len, 0);
        bool drop = (t >= 5000 && t < 5003) || t == 7000; /* 3 in a row, then 1 */
        if (drop) {
            dropped++;
            continue;
        }
        assert_true(co_sync_consumer_receive(&c, &bus.frame[0]));
    }
    assert_int_equal(p.sent, 10000);
    assert_int_equal(c.received, 10000 - dropped);
    assert_int_equal(c.missed, 4);
    /* while none comes, the current gap counts: 10 ms of silence after the last = 9 missed */
    for (int t = 0; t < 9; t++) co_sync_consumer_process(&c, 1000);
    assert_int_equal(co_sync_consumer_missed(&c), 4 + 8);
    co_sync_consumer_process(&c, 1000);
    assert_int_equal(co_sync_consumer_missed(&c), 4 + 9);
    /* a counter byte 1..overflow, and a 2-byte SYNC is malformed */
    co_sync_producer_init(&p, 1000, 3);
    co_txq_clear(&bus);
    for (int k = 0; k < 4; k++) co_sync_producer_send(&p, &bus);
    assert_int_equal(bus.frame[0].data[0], 1);
    assert_int_equal(bus.frame[2].data[0], 3);
    assert_int_equal(bus.frame[3].data[0], 1);
    struct can_frame two = { .can_id = 0x080, .len = 2 };
    assert_false(co_sync_consumer_receive(&c, &two));
    assert_int_equal(c.malformed, 1);
}

static void emcy_encode_decode(void **unused)
{
    co_emcy_producer_t p;
    co_emcy_consumer_t c;
    co_emcy_producer_init(&p, 6);
    co_emcy_consumer_init(&c);
    co_txq_clear(&bus);
    const uint8_t vendor[5] = { 1, 2, 3, 4, 5 };
    /* 0x8130 heartbeat error: error register = generic (bit 0) | communication (bit 4) */
    assert_int_equal(co_emcy_producer_send(&p, CO_EMCY_HEARTBEAT, vendor, &bus), 0x11);
    const uint8_t expect[8] = { 0x30, 0x81, 0x11, 1, 2, 3, 4, 5 };
    assert_int_equal(bus.frame[0].can_id, 0x086);
    assert_int_equal(bus.frame[0].len, 8);
    assert_memory_equal(bus.frame[0].data, expect, 8);
    assert_true(co_emcy_consumer_receive(&c, &bus.frame[0]));
    assert_int_equal(c.last_node, 6);
    assert_int_equal(c.node[6].code, 0x8130);
    assert_int_equal(c.node[6].error_register, 0x11);
    char text[160];
    co_emcy_describe(&c, 6, text, sizeof text);
    assert_string_equal(
        text, "node 6: EMCY 0x8130 (life guard or heartbeat error), error register 0x11, data 01 02 03 04 05");
    /* 0x2310 current: bits 0 and 1 added; 0x0000 resets */
    assert_int_equal(co_emcy_producer_send(&p, 0x2310, NULL, &bus), 0x13);
    assert_int_equal(co_emcy_producer_send(&p, CO_EMCY_NO_ERROR, NULL, &bus), 0x00);
    for (unsigned i = 1; i < bus.count; i++) co_emcy_consumer_receive(&c, &bus.frame[i]);
    assert_int_equal(c.node[6].count, 3);
    assert_int_equal(c.node[6].code, 0);
    /* wrong length: ignored, the record unchanged; SYNC (0x080) is not an EMCY */
    struct can_frame f = { .can_id = 0x086, .len = 7, .data = { 0x50, 0x82 } };
    assert_false(co_emcy_consumer_receive(&c, &f));
    f.can_id = 0x080;
    f.len = 8;
    assert_false(co_emcy_consumer_receive(&c, &f));
    assert_int_equal(c.malformed, 1);
    assert_int_equal(c.received, 3);
    assert_int_equal(c.node[6].count, 3);
    assert_string_equal(co_emcy_name(0x8250), "RPDO timeout");
    assert_string_equal(co_emcy_name(0x8140), "recovered from bus off");
    assert_string_equal(co_emcy_name(0x4210), "temperature");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(boot_to_operational),         cmocka_unit_test(bootup_timeout_names_node_and_step),
        cmocka_unit_test(heartbeat_loss_and_recovery), cmocka_unit_test(sync_producer_and_missed),
        cmocka_unit_test(emcy_encode_decode),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
