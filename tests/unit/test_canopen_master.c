/* lib/canopen's master (co_master_t) against its nodes (co_node_t) in one process: frame queue
 * to frame queue, injected time, no socket. Three drives (node 1 CSV, 2 CST, 3 CSP) and an
 * analog input node (10, five inputs: two TPDOs) on a 1 ms cycle: boot-up, configuration by SDO
 * (the nodes' objects compared with the master's mirrors), enable, 10 000 SYNC cycles in real
 * time and in lockstep (every TPDO value and RPDO target compared on the far side, no SYNC
 * missed, the bits on the bus per cycle = the master's budget), each fault kind the CAN backend
 * handles (heartbeat loss, EMCY, drive Fault, bus-off, the drives' RPDO timeout, a lockstep TPDO
 * timeout) with node and reason, the drives disabled within 2 cycles and recovered by the
 * operator's reset, malformed frames on both sides, the start-up's failures (missing node, SDO
 * abort, a drive that does not follow, a device name (0x1008) missing or broken off midway), and
 * a second start-up on running nodes. The harness
 * plays the bus: every frame of a station goes to every other one. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <cmocka.h>
#include <linux/can/error.h>
#include "canopen/co_master.h"
#include "canopen/co_node.h"

#define PERIOD_US 1000
#define NODES 4 /* three drives and the input node */
#define INPUTS 5
#define LOCKSTEP_INDEX 0x2100
#define TORQUE_LIMIT 32000
#define VELOCITY_LIMIT (1 << 30)

typedef struct {
    co_master_t m;
    co_txq_t mtx;
    co_node_t n[NODES];
    co_txq_t ntx[NODES];
    int num_nodes;
    bool no_tpdo[NODES];   /* a node whose TPDOs never go out */
    bool deaf[NODES];      /* a drive that ignores the controlword */
    int name_fault[NODES]; /* what the bus does to a node's answers about 0x1008 (NAME_*) */
    int name_segments[NODES];
    int64_t syncs[NODES]; /* SYNCs each node saw */
    int64_t now_us;
    /* the bus, counted: frames and worst-case bits of everything but heartbeats */
    uint32_t frames, bits;
} rig_t;

static rig_t R; /* large: static */

/* A node's 0x1008 upload as the bus delivers it: as sent; "object does not exist" instead of the
 * initiate answer (a node without a name); an abort (0x08000020) or nothing instead of the second
 * segment. */
enum { NAME_AS_SENT, NAME_MISSING, NAME_ABORT_MIDWAY, NAME_SILENT_MIDWAY, NAME_CONTROL_CODES };

static const uint8_t ids[NODES] = { 1, 2, 3, 10 };
static const int8_t modes[NODES] = { CO_402_MODE_CSV, CO_402_MODE_CST, CO_402_MODE_CSP, 0 };

/* CiA 301 / ISO 11898 by hand: 47 + 8n bits, plus one stuff bit per 4 of the 34 + 8n that may be stuffed. */
static uint32_t worst_bits(unsigned n) { return 47 + 8 * n + (34 + 8 * n - 1) / 4; }

static co_master_config_t master_config(bool lockstep)
{
    return (co_master_config_t){
        .bus = "memq",
        .bitrate = 1000000,
        .period_us = PERIOD_US,
        .boot_timeout_ms = 2000,
        .sdo_timeout_ms = 200,
        .transition_timeout_ms = 500,
        .tpdo_timeout_ms = 5000,
        .heartbeat_ms = 100,
        .heartbeat_timeout_ms = 300,
        .rpdo_timeout_ms = 20,
        .lockstep = lockstep,
        .sync_overflow = lockstep ? 240 : 0,
        .sync_clock_index = LOCKSTEP_INDEX,
    };
}

static co_node_config_t node_config(int i, uint16_t sync_clock_index)
{
    return (co_node_config_t){
        .id = ids[i],
        .mode = modes[i],
        .num_inputs = modes[i] ? 0 : INPUTS,
        .heartbeat_ms = 100,
        .sync_period_us = PERIOD_US,
        .rpdo_timeout_ms = 20,
        .torque_limit = TORQUE_LIMIT,
        .velocity_limit = VELOCITY_LIMIT,
        .sync_clock_index = sync_clock_index,
    };
}

/* The actual values of node I at its SYNC K, and the targets of cycle K: all distinct. */
static int32_t position_of(int i, int64_t k) { return (int32_t)(1000 * k + 17 * i - 40000); }
static int32_t velocity_of(int i, int64_t k) { return (int32_t)(-7 * k + i); }
static int16_t torque_of(int i, int64_t k) { return (int16_t)((k + 100 * i) % 2000 - 1000); }
static int16_t input_of(int g, int64_t k) { return (int16_t)((13 * k + 1000 * g) % 30000 - 15000); }

static void account(rig_t *r, const struct can_frame *f)
{
    if ((f->can_id & CAN_ERR_FLAG) || (f->can_id >= 0x701 && f->can_id <= 0x77F)) return;
    r->frames++;
    r->bits += worst_bits(f->len);
}

static void node_rx(rig_t *r, int i, const struct can_frame *f)
{
    co_node_t *n = &r->n[i];
    if (!(co_node_receive(n, f) & CO_NODE_RX_SYNC)) return;
    if (r->deaf[i]) n->controlword = 0;
    co_node_sync(n);
    int64_t k = r->syncs[i]++;
    if (co_node_is_drive(n)) {
        n->position = position_of(i, k);
        n->velocity = velocity_of(i, k);
        n->torque = torque_of(i, k);
    } else {
        for (int g = 0; g < INPUTS; g++) n->input[g] = input_of(g, k);
    }
    if (!r->no_tpdo[i]) co_node_send_tpdos(n, n->tx);
}

/* Node S's frame F on its way: false when the bus loses it. */
static bool tamper(rig_t *r, int s, struct can_frame *f)
{
    static const uint8_t no_object[8] = { 0x80, 0x08, 0x10, 0x00, 0x00, 0x00, 0x02, 0x06 },
                         midway[8] = { 0x80, 0x08, 0x10, 0x00, 0x20, 0x00, 0x00, 0x08 };
    if (r->name_fault[s] == NAME_AS_SENT || f->can_id != 0x580u + ids[s]) return true;
    if (r->name_fault[s] == NAME_MISSING && !memcmp(f->data, (const uint8_t[]){ 0x41, 0x08, 0x10, 0x00 }, 4))
        memcpy(f->data, no_object, 8);
    else if (r->name_fault[s] == NAME_CONTROL_CODES && (f->data[0] >> 5) == 0 && ++r->name_segments[s] == 1) {
        f->data[1] = 0x1B, f->data[2] = 0x07, f->data[3] = 0xFF; /* ESC, BEL, a byte above ASCII */
    } else if (r->name_fault[s] != NAME_MISSING && r->name_fault[s] != NAME_CONTROL_CODES && (f->data[0] >> 5) == 0 &&
               ++r->name_segments[s] == 2) {
        if (r->name_fault[s] == NAME_SILENT_MIDWAY) return false;
        memcpy(f->data, midway, 8);
    }
    return true;
}

/* Every frame waiting to every other station, until the bus is quiet. */
static void pump(rig_t *r)
{
    for (int round = 0; round < 64; round++) {
        bool any = false;
        co_txq_t q = r->mtx;
        co_txq_clear(&r->mtx);
        for (unsigned f = 0; f < q.count; f++, any = true) {
            account(r, &q.frame[f]);
            for (int i = 0; i < r->num_nodes; i++) node_rx(r, i, &q.frame[f]);
        }
        for (int s = 0; s < r->num_nodes; s++) {
            q = r->ntx[s];
            co_txq_clear(&r->ntx[s]);
            for (unsigned f = 0; f < q.count; f++, any = true) {
                if (!tamper(r, s, &q.frame[f])) continue;
                account(r, &q.frame[f]);
                co_master_receive(&r->m, &q.frame[f]);
                for (int i = 0; i < r->num_nodes; i++)
                    if (i != s) node_rx(r, i, &q.frame[f]);
            }
        }
        if (!any) return;
    }
    fail_msg("the bus does not come to rest");
}

/* DT_US for everyone: the master first (before the frames that came meanwhile, as the backend). */
static int advance(rig_t *r, int64_t dt_us)
{
    int rc = co_master_process(&r->m, dt_us, NULL);
    for (int i = 0; i < r->num_nodes; i++) {
        if (r->deaf[i]) r->n[i].controlword = 0;
        co_node_process(&r->n[i], dt_us, NULL);
    }
    r->now_us += dt_us;
    pump(r);
    return rc;
}

/* The master's nodes: the stations of IDS. */
static void add_nodes(co_master_t *m)
{
    for (int i = 0; i < NODES; i++) {
        if (modes[i]) assert_non_null(co_master_add_drive(m, ids[i], modes[i], TORQUE_LIMIT, VELOCITY_LIMIT));
        else assert_non_null(co_master_add_inputs(m, ids[i], INPUTS));
    }
}

/* The master and the nodes of IDS; the nodes' SYNC-clock object NODE_SYNC_CLOCK (0: none); EXTRA:
 * the master also has a drive 5 that is on no node. */
static void setup(bool lockstep, uint16_t node_sync_clock, bool extra)
{
    memset(&R, 0, sizeof R);
    co_master_config_t mc = master_config(lockstep);
    co_master_init(&R.m, &mc, &R.mtx);
    add_nodes(&R.m);
    if (extra) assert_non_null(co_master_add_drive(&R.m, 5, CO_402_MODE_CSV, TORQUE_LIMIT, VELOCITY_LIMIT));
    R.num_nodes = NODES;
    for (int i = 0; i < NODES; i++) {
        co_node_config_t nc = node_config(i, node_sync_clock);
        co_node_init(&R.n[i], &nc, &R.ntx[i]);
    }
}

/* Runs the start-up at 1 ms steps: 0 once running, -1 failed; the time it took in *TOOK_US. */
static int start(rig_t *r, int64_t *took_us)
{
    int64_t t0 = r->now_us;
    co_master_start(&r->m);
    pump(r);
    int rc = 1;
    while (rc > 0 && r->now_us - t0 < 10000000) rc = advance(r, 1000);
    if (took_us) *took_us = r->now_us - t0;
    return rc;
}

/* One cycle as the CAN backend runs it: SYNC, the TPDOs, the targets (zero while a fault
 * holds), the RPDOs, the level checks. Checks what each side got when CHECK. */
static void cycle(rig_t *r, int64_t k, bool check)
{
    uint32_t frames0 = r->frames, bits0 = r->bits;
    co_master_sync(&r->m);
    pump(r);
    if (check) {
        if (!co_master_tpdos_in(&r->m)) fail_msg("cycle %lld: a TPDO missing", (long long)k);
        for (int i = 0; i < NODES; i++) {
            const co_master_node_t *nd = &r->m.node[i];
            const co_node_t *n = &r->n[i];
            int64_t s = r->syncs[i] - 1;
            if (co_node_is_drive(n)) {
                if (nd->position != position_of(i, s) || nd->velocity != velocity_of(i, s) ||
                    nd->torque != torque_of(i, s) || nd->statusword != n->statusword)
                    fail_msg("cycle %lld, node %u: TPDO values %d %d %d 0x%04X, sent %d %d %d 0x%04X", (long long)k,
                             n->cfg.id, nd->position, nd->velocity, nd->torque, nd->statusword, position_of(i, s),
                             velocity_of(i, s), torque_of(i, s), n->statusword);
            } else {
                for (int g = 0; g < INPUTS; g++)
                    if (nd->input[g] != input_of(g, s))
                        fail_msg("cycle %lld: input %d is %d, sent %d", (long long)k, g, nd->input[g], input_of(g, s));
            }
        }
    }
    co_master_take_cycle(&r->m);
    bool on = !r->m.faults;
    for (int i = 0; i < 3; i++) {
        co_master_node_t *nd = &r->m.node[i];
        nd->target_velocity = on ? (int32_t)(3 * k - 5000) : 0;
        nd->target_torque = on ? (int16_t)(k % 700 - 350) : 0;
        nd->target_position = on ? (int32_t)(-11 * k) : nd->position;
    }
    co_master_send_rpdos(&r->m);
    pump(r);
    if (check) {
        for (int i = 0; i < 3; i++) {
            const co_master_node_t *nd = &r->m.node[i];
            const co_node_t *n = &r->n[i];
            int32_t want = modes[i] == CO_402_MODE_CSV   ? nd->target_velocity
                           : modes[i] == CO_402_MODE_CST ? nd->target_torque
                                                         : nd->target_position;
            int32_t got = modes[i] == CO_402_MODE_CSV   ? n->target_velocity
                          : modes[i] == CO_402_MODE_CST ? n->target_torque
                                                        : n->target_position;
            if (got != want || n->controlword != nd->controlword)
                fail_msg("cycle %lld, node %u: RPDO target %d controlword 0x%04X, sent %d 0x%04X", (long long)k,
                         n->cfg.id, got, n->controlword, want, nd->controlword);
        }
    }
    advance(r, PERIOD_US);
    co_master_check(&r->m);
    /* what this cycle put on the bus besides heartbeats: SYNC, the RPDOs, the TPDOs */
    if (check) {
        double budget_bits = r->m.load.bits_per_s_worst * PERIOD_US * 1e-6 -
                             NODES * worst_bits(1) * (double)PERIOD_US / (100 * 1000);
        if (r->frames - frames0 != 1 + 3 + 8 || (double)(r->bits - bits0) != budget_bits)
            fail_msg("cycle %lld: %u frames, %u bits on the bus, the budget %.1f bits", (long long)k,
                     r->frames - frames0, r->bits - bits0, budget_bits);
    }
}

static bool all_enabled(const rig_t *r)
{
    for (int i = 0; i < 3; i++)
        if (r->n[i].drive.state != CO_402_OPERATION_ENABLED) return false;
    return true;
}

/* --- tests ---------------------------------------------------------------------------------- */

static void budget_by_hand(void **unused)
{
    setup(false, LOCKSTEP_INDEX, false);
    /* SYNC 0 bytes; RPDO 6 (CSV), 4 (CST), 6 (CSP); two 6-byte TPDOs a drive; inputs 8 + 2 bytes;
     * four heartbeats of 1 byte every 100 ms */
    double per_cycle = worst_bits(0) + 2 * worst_bits(6) + worst_bits(4) + 6 * worst_bits(6) + worst_bits(8) +
                       worst_bits(2);
    double hb = 4 * worst_bits(1) / 0.1;
    assert_true(R.m.load.bits_per_s_worst == per_cycle * 1000 + hb);
    assert_true(R.m.load.frames_per_s == 12 * 1000 + 4 * 10);
    assert_int_equal(worst_bits(0), 55); /* practice.md: a SYNC 47..55 bits, a 6-byte PDO 95..115 */
    assert_int_equal(worst_bits(6), 115);
    char err[ERR_LEN]; /* 1280 bits a 1 ms cycle: refused at 1 Mbit/s */
    assert_int_equal(co_busload_check(&R.m.load, 0.8, err), -1);
    if (!strstr(err, "exceeds the limit 80 %")) fail_msg("%s", err);
    co_master_config_t slow = master_config(false);
    slow.period_us = 2000; /* 640 bits every 2 ms: 32 % + heartbeats */
    co_master_init(&R.m, &slow, &R.mtx);
    add_nodes(&R.m);
    assert_true(R.m.load.bits_per_s_worst == per_cycle * 500 + hb);
    assert_int_equal(co_busload_check(&R.m.load, 0.8, err), 0);
    /* lockstep: the SYNC's counter byte */
    setup(true, LOCKSTEP_INDEX, false);
    assert_true(R.m.load.bits_per_s_worst == (per_cycle - worst_bits(0) + worst_bits(1)) * 1000 + hb);
    /* full */
    co_master_config_t mc = master_config(false);
    co_master_init(&R.m, &mc, &R.mtx);
    for (int i = 0; i < CO_MASTER_NODES_MAX; i++) assert_non_null(co_master_add_inputs(&R.m, (uint8_t)(i + 1), 1));
    assert_null(co_master_add_drive(&R.m, 100, CO_402_MODE_CSV, 1, 1));
    assert_null(co_master_add_inputs(&R.m, 101, CO_MASTER_INPUTS_MAX + 1));
}

static void boot_configure_enable(void **unused)
{
    setup(false, LOCKSTEP_INDEX, false);
    int64_t took;
    assert_int_equal(start(&R, &took), 0);
    assert_int_equal(R.m.phase, CO_MASTER_RUN);
    /* a few ms of SDO, a heartbeat period for "operational", a few cycles of the walk */
    print_message("start-up: %.1f ms of the rig's time\n", took * 1e-3);
    assert_true(took < 100000 + 20000);
    for (int i = 0; i < NODES; i++) {
        const co_node_t *n = &R.n[i];
        const co_master_node_t *nd = &R.m.node[i];
        assert_int_equal(n->nmt.state, CO_NMT_OPERATIONAL);
        assert_int_equal(R.m.nmt.node[ids[i]].state, CO_NMT_OPERATIONAL);
        assert_true(R.m.nmt.node[ids[i]].booted);
        /* the device name's upload (initiate and a segment request per 7 bytes), every configuration
         * write answered, none aborted */
        const char *name = co_node_is_drive(n) ? "hilrig virtual CiA 402 drive" : "hilrig virtual CiA 404 analog input";
        assert_string_equal(nd->device_name, name);
        assert_int_equal(n->sdo.requests, 1 + (strlen(name) + 6) / 7 + nd->num_writes);
        assert_int_equal(n->sdo.aborts, 0);
        assert_int_equal(n->hb.period_ms, 100);
        assert_int_equal(n->sync.period_us, PERIOD_US);
        assert_int_equal(n->sync_clock, 0); /* real time */
        assert_int_equal(n->num_tpdo, nd->num_tpdo);
        for (int t = 0; t < n->num_tpdo; t++) { /* the node's TPDO is the master's twin */
            assert_int_equal(n->tpdo[t].cob_id, nd->tpdo[t].cob_id);
            assert_int_equal(n->tpdo[t].map_count, nd->tpdo[t].map_count);
            assert_memory_equal(n->tpdo[t].map, nd->tpdo[t].map, sizeof n->tpdo[t].map);
            assert_true(co_pdo_valid(&n->tpdo[t]));
        }
        const co_hb_slot_t *slot = co_hb_consumer_slot(&R.m.hb, ids[i]);
        assert_non_null(slot);
        assert_int_equal(slot->state, CO_HB_ALIVE);
        if (!co_node_is_drive(n)) continue;
        assert_int_equal(n->mode, modes[i]);
        assert_int_equal(n->mode_display, modes[i]);
        assert_int_equal(n->rpdo.event_timer_ms, 20);
        assert_int_equal(n->rpdo.map_count, 2);
        assert_memory_equal(n->rpdo.map, nd->rpdo.map, sizeof n->rpdo.map);
        assert_int_equal(n->drive.state, CO_402_OPERATION_ENABLED);
        assert_int_equal(nd->cia.status, CO_402_MASTER_DONE);
    }
    assert_int_equal(R.m.faults, 0);
    assert_int_equal(R.m.not_for_master, 0);
}

static void run_cycles(bool lockstep)
{
    setup(lockstep, LOCKSTEP_INDEX, false);
    assert_int_equal(start(&R, NULL), 0);
    uint32_t syncs0 = R.m.sync.sent, hb0 = co_hb_consumer_slot(&R.m.hb, 1)->received;
    for (int64_t k = 0; k < 10000; k++) cycle(&R, k, true);
    assert_int_equal(R.m.sync.sent - syncs0, 10000);
    for (int i = 0; i < NODES; i++) {
        const co_node_t *n = &R.n[i];
        assert_int_equal(co_node_sync_missed(n), 0);
        assert_int_equal(n->sync.malformed, 0);
        assert_int_equal(n->sync_clock, lockstep);
        assert_int_equal(n->sync_overflow, lockstep ? 240 : 0);
        if (co_node_is_drive(n)) {
            assert_int_equal(n->rpdo.timeouts, 0);
            assert_int_equal(n->drive.state, CO_402_OPERATION_ENABLED);
        }
    }
    if (lockstep) assert_int_equal(R.m.sync.counter, 10000 % 240 ? (R.m.sync.sent - 1) % 240 + 1 : 240);
    /* heartbeats on the wall clock: one per 100 ms of the 10 s */
    uint32_t hb = co_hb_consumer_slot(&R.m.hb, 1)->received - hb0;
    assert_in_range(hb, 99, 101);
    uint32_t wrong, range, late;
    co_master_tpdo_counts(&R.m, &wrong, &range, &late);
    assert_int_equal(wrong + range + late, 0);
    assert_int_equal(R.m.faults, 0);
    assert_int_equal(R.m.not_for_master, 0);
    assert_int_equal(R.m.emcys, 0);
}

static void ten_thousand_cycles(void **unused) { run_cycles(false); }
static void ten_thousand_cycles_lockstep(void **unused) { run_cycles(true); }

typedef enum { HEARTBEAT, EMCY, DRIVE_FAULT, BUS_OFF, RPDO_TIMEOUT } fault_kind_t;

/* Runs until the fault is latched (up to LIMIT cycles); checks kind, node and reason, the drives
 * disabled within 2 cycles with zero targets, then the reset's recovery. */
static void fault_and_reset(fault_kind_t kind, unsigned bit, int node, const char *words, int limit)
{
    setup(false, LOCKSTEP_INDEX, false);
    assert_int_equal(start(&R, NULL), 0);
    int64_t k = 0;
    for (; k < 200; k++) cycle(&R, k, true);
    co_node_t *n1 = &R.n[0];
    switch (kind) {
    case HEARTBEAT: n1->hb.muted = true; break;
    case EMCY: co_emcy_producer_send(&n1->emcy, 0x4310, NULL, n1->tx); break;
    case DRIVE_FAULT: co_node_fault(n1, 0x2310); break;
    case BUS_OFF: {
        struct can_frame f = { .can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF, .len = CAN_ERR_DLC };
        assert_true(co_master_receive(&R.m, &f));
        break;
    }
    case RPDO_TIMEOUT: break;
    }
    int64_t at = k;
    for (; !R.m.faults && k < at + limit; k++) {
        if (kind == RPDO_TIMEOUT) { /* SYNCs without RPDOs: the drives time out */
            co_master_sync(&R.m);
            pump(&R);
            advance(&R, PERIOD_US);
            co_master_check(&R.m);
        } else {
            cycle(&R, k, false);
        }
    }
    if (!R.m.faults) fail_msg("no fault within %d cycles", limit);
    assert_int_equal(R.m.faults, bit);
    assert_int_equal(R.m.fault_node, node);
    if (!strstr(R.m.fault_reason, words)) fail_msg("reason \"%s\" without \"%s\"", R.m.fault_reason, words);
    /* the next RPDOs disable the drives with zero targets, within 2 cycles */
    for (int c = 0; c < 2; c++) cycle(&R, k++, false);
    for (int i = 0; i < 3; i++) {
        assert_int_not_equal(R.n[i].controlword, CO_402_CW_ENABLE_OPERATION);
        assert_false(co_402_drive_follows_targets(&R.n[i].drive));
    }
    assert_int_equal(R.n[0].target_velocity, 0);
    assert_int_equal(R.n[1].target_torque, 0);
    char first[CO_MASTER_REASON_LEN];
    snprintf(first, sizeof first, "%s", R.m.fault_reason);
    for (int c = 0; c < 20; c++) cycle(&R, k++, false);
    assert_string_equal(R.m.fault_reason, first); /* latched: the first fault stays named */
    assert_int_equal(R.m.fault_node, node);
    /* the cause goes, the operator resets: enabled again, targets followed */
    if (kind == HEARTBEAT) {
        n1->hb.muted = false;
        for (int c = 0; c < 150; c++) cycle(&R, k++, false);
        assert_int_equal(co_hb_consumer_slot(&R.m.hb, 1)->state, CO_HB_ALIVE);
    }
    co_master_clear_faults(&R.m);
    assert_int_equal(R.m.faults, 0);
    assert_int_equal(R.m.fault_reason[0], 0);
    int c = 0;
    for (; c < 20 && !all_enabled(&R); c++) cycle(&R, k++, false);
    assert_true(all_enabled(&R));
    for (c = 0; c < 50; c++) cycle(&R, k++, true);
    assert_int_equal(R.m.faults, 0);
    assert_int_equal(R.n[0].target_velocity, 3 * (k - 1) - 5000);
}

static void fault_heartbeat_loss(void **unused)
{
    /* the consumer's 300 ms after the last heartbeat (up to 100 ms before the mute) */
    fault_and_reset(HEARTBEAT, CO_MASTER_FAULT_BUS, 1, "node 1: heartbeat lost: none for", 420);
}
static void fault_emcy(void **unused) { fault_and_reset(EMCY, CO_MASTER_FAULT_DRIVE, 1, "node 1: EMCY 0x4310", 2); }
static void fault_drive(void **unused) { fault_and_reset(DRIVE_FAULT, CO_MASTER_FAULT_DRIVE, 1, "EMCY 0x2310", 2); }
static void fault_bus_off(void **unused) { fault_and_reset(BUS_OFF, CO_MASTER_FAULT_BUS, 0, "memq: bus-off", 1); }
static void fault_rpdo_timeout(void **unused)
{
    fault_and_reset(RPDO_TIMEOUT, CO_MASTER_FAULT_DRIVE, 1, "EMCY 0x8250", 25);
    assert_int_equal(R.n[0].rpdo.timeouts, 1);
}

/* A drive in Fault whose EMCY was lost: the statusword says it. */
static void fault_statusword(void **unused)
{
    setup(false, LOCKSTEP_INDEX, false);
    assert_int_equal(start(&R, NULL), 0);
    int64_t k = 0;
    for (; k < 10; k++) cycle(&R, k, true);
    co_402_drive_fault(&R.n[1].drive, 0x2310); /* no EMCY */
    cycle(&R, k++, false);
    cycle(&R, k++, false);
    assert_int_equal(R.m.faults, CO_MASTER_FAULT_DRIVE);
    assert_int_equal(R.m.fault_node, 2);
    assert_string_equal(R.m.fault_reason, "node 2: drive in Fault reaction active (statusword 0x021F)");
}

static void lockstep_tpdo_timeout(void **unused)
{
    setup(true, LOCKSTEP_INDEX, false);
    assert_int_equal(start(&R, NULL), 0);
    for (int64_t k = 0; k < 10; k++) cycle(&R, k, true);
    R.no_tpdo[1] = true;
    co_master_sync(&R.m);
    pump(&R);
    assert_false(co_master_tpdos_in(&R.m));
    assert_true(co_master_tpdo_timeout(&R.m, 10));
    assert_int_equal(R.m.faults, CO_MASTER_FAULT_BUS);
    assert_int_equal(R.m.fault_node, 2);
    assert_string_equal(R.m.fault_reason, "node 2: TPDO 0x182 of SYNC 10 not received within 5000 ms (lockstep)");
    assert_int_equal(R.m.tpdo_timeouts, 1);
    co_master_take_cycle(&R.m);
    uint32_t wrong, range, late;
    co_master_tpdo_counts(&R.m, &wrong, &range, &late);
    assert_int_equal(late, 2); /* node 2's two TPDOs */
    R.no_tpdo[1] = false;
    co_master_sync(&R.m);
    pump(&R);
    assert_false(co_master_tpdo_timeout(&R.m, 11));
}

static void malformed_frames(void **unused)
{
    setup(false, LOCKSTEP_INDEX, false);
    assert_int_equal(start(&R, NULL), 0);
    int64_t k = 0;
    for (; k < 5; k++) cycle(&R, k, true);
    int32_t position = R.m.node[0].position, velocity = R.m.node[0].velocity, target = R.n[0].target_velocity;
    /* to the master: TPDO1 of a wrong length, TPDO2 with a velocity beyond the range, a COB-ID nobody uses */
    struct can_frame to_master[] = {
        { .can_id = 0x181, .len = 2, .data = { 1, 2 } },
        { .can_id = 0x281, .len = 6, .data = { 0xFF, 0xFF, 0xFF, 0x7F, 0, 0 } },
        { .can_id = 0x123, .len = 4, .data = { 0xDE, 0xAD, 0xBE, 0xEF } },
    };
    for (unsigned i = 0; i < 3; i++) co_master_receive(&R.m, &to_master[i]);
    uint32_t wrong, range, late;
    co_master_tpdo_counts(&R.m, &wrong, &range, &late);
    assert_int_equal(wrong, 1);
    assert_int_equal(range, 1);
    assert_int_equal(R.m.not_for_master, 1);
    assert_int_equal(R.m.node[0].position, position); /* nothing applied */
    assert_int_equal(R.m.node[0].velocity, velocity);
    /* to the drive: RPDO1 of a wrong length, a target beyond the range, an SDO request of 3 bytes */
    struct can_frame to_node[] = {
        { .can_id = 0x201, .len = 1, .data = { 0 } },
        { .can_id = 0x201, .len = 6, .data = { 0x0F, 0, 0xFF, 0xFF, 0xFF, 0x7F } },
        { .can_id = 0x601, .len = 3, .data = { 0x40, 0x00, 0x60 } },
    };
    for (unsigned i = 0; i < 3; i++) co_node_receive(&R.n[0], &to_node[i]);
    assert_int_equal(R.n[0].rpdo.wrong_length, 1);
    assert_int_equal(R.n[0].rpdo.out_of_range, 1);
    assert_int_equal(R.n[0].sdo.malformed, 1);
    assert_int_equal(R.n[0].target_velocity, target);
    assert_int_equal(R.ntx[0].count, 0);     /* no answer to the short SDO request */
    for (; k < 100; k++) cycle(&R, k, true); /* and the cycle goes on */
    assert_int_equal(R.m.faults, 0);
}

static void startup_missing_node(void **unused)
{
    setup(false, LOCKSTEP_INDEX, true); /* node 5 is not on the bus */
    int64_t took;
    assert_int_equal(start(&R, &took), -1);
    assert_int_equal(R.m.phase, CO_MASTER_FAILED);
    assert_in_range(took, 2000000, 2002000);
    if (!strstr(R.m.error, "node 5") || !strstr(R.m.error, "reset communication")) fail_msg("%s", R.m.error);
    assert_int_equal(co_master_process(&R.m, 1000, NULL), -1); /* stays failed */
}

static void startup_sdo_abort(void **unused)
{
    setup(true, 0, false); /* lockstep, but the nodes have no SYNC-clock object */
    assert_int_equal(start(&R, NULL), -1);
    if (strncmp(R.m.error, "configuration: node 1", 21) || !strstr(R.m.error, "0x2100")) fail_msg("%s", R.m.error);
}

/* 0x1008 is optional: a node without it starts, its name empty */
static void startup_device_name_missing(void **unused)
{
    setup(false, LOCKSTEP_INDEX, false);
    R.name_fault[2] = NAME_MISSING;
    assert_int_equal(start(&R, NULL), 0);
    assert_string_equal(R.m.node[2].device_name, "");
    assert_string_equal(R.m.node[1].device_name, "hilrig virtual CiA 402 drive");
    assert_string_equal(R.m.node[3].device_name, "hilrig virtual CiA 404 analog input");
}

/* A name is the drive's to say, not to print: bytes outside VISIBLE_STRING's 0x20..0x7E are '?' */
static void startup_device_name_control_codes(void **unused)
{
    setup(false, LOCKSTEP_INDEX, false);
    R.name_fault[1] = NAME_CONTROL_CODES;
    assert_int_equal(start(&R, NULL), 0);
    assert_string_equal(R.m.node[1].device_name, "???rig virtual CiA 402 drive");
    assert_string_equal(R.m.node[0].device_name, "hilrig virtual CiA 402 drive");
}

/* ... but an upload that breaks off is a start-up failure naming node, object, segment and step */
static void startup_device_name_abort_midway(void **unused)
{
    setup(false, LOCKSTEP_INDEX, false);
    R.name_fault[1] = NAME_ABORT_MIDWAY;
    assert_int_equal(start(&R, NULL), -1);
    assert_string_equal(R.m.error, "identification (device name): node 2: SDO upload 0x1008:00 (manufacturer device "
                                   "name): segment 2 after 7 of 28 bytes: aborted by the drive: 0x08000020 (data "
                                   "cannot be transferred or stored)");
    assert_int_equal(R.m.phase, CO_MASTER_FAILED);
    assert_in_range(R.n[0].sdo.requests, 1, 1 + 4); /* node 1: its upload at most, no configuration */
    setup(false, LOCKSTEP_INDEX, false);
    R.name_fault[3] = NAME_SILENT_MIDWAY;
    int64_t took;
    assert_int_equal(start(&R, &took), -1);
    assert_string_equal(R.m.error, "identification (device name): node 10: SDO upload 0x1008:00 (manufacturer device "
                                   "name): segment 2 after 7 of 35 bytes: no answer within 200 ms: 0x05040000 (SDO "
                                   "protocol timed out)");
    assert_int_equal(R.n[3].sdo.client_aborts, 1); /* the master's abort ended the node's transfer */
    assert_int_equal(R.n[3].sdo.state, CO_SDO_SERVER_IDLE);
}

static void startup_drive_not_following(void **unused)
{
    setup(false, LOCKSTEP_INDEX, false);
    R.deaf[1] = true;
    int64_t took;
    assert_int_equal(start(&R, &took), -1);
    if (strncmp(R.m.error, "CiA 402 enable: node 2: transition", 34) || !strstr(R.m.error, "timed out"))
        fail_msg("%s", R.m.error);
}

/* A second start-up on running nodes: reset communication brings them back to their defaults, the
 * configuration and the walk run again, and so does the cycle. */
static void restart(void **unused)
{
    setup(true, LOCKSTEP_INDEX, false);
    assert_int_equal(start(&R, NULL), 0);
    int64_t k = 0;
    for (; k < 100; k++) cycle(&R, k, true);
    co_master_config_t mc = master_config(true);
    co_master_init(&R.m, &mc, &R.mtx);
    add_nodes(&R.m);
    co_master_start(&R.m);
    pump(&R);
    assert_int_equal(R.n[0].sync_clock, 0); /* reset communication: the defaults */
    int rc = 1;
    while (rc > 0) rc = advance(&R, 1000);
    assert_int_equal(rc, 0);
    assert_true(R.m.nmt.node[1].booted);
    assert_int_equal(R.m.nmt.unexpected_bootups, 0);
    assert_int_equal(R.n[0].sync_clock, 1);
    for (; k < 200; k++) cycle(&R, k, true);
    assert_int_equal(R.m.faults, 0);
}

/* The master's process stalls with frames waiting for it (the backend reads them, then gives the
 * time): an SDO answer or a heartbeat that came during the stall is not timed out for it. */
static void stall_with_frames_waiting(void **unused)
{
    setup(true, LOCKSTEP_INDEX, false); /* lockstep: the drives' RPDO timeout does not see the stall */
    co_master_start(&R.m);
    pump(&R);
    while (R.m.phase != CO_MASTER_CONFIGURE) assert_true(advance(&R, 1000) > 0);
    assert_true(co_master_process(&R.m, 500000, NULL) > 0); /* 500 ms > the SDO timeout, answers in */
    pump(&R);
    int rc;
    while ((rc = advance(&R, 1000)) > 0) {}
    assert_int_equal(rc, 0);
    for (int i = 0; i < NODES; i++) co_node_process(&R.n[i], 400000, NULL); /* a heartbeat each */
    pump(&R);
    co_master_process(&R.m, 400000, NULL); /* > the consumer's 300 ms */
    co_master_check(&R.m);
    assert_int_equal(R.m.faults, 0);
    co_master_process(&R.m, 400000, NULL); /* and now none came: late */
    co_master_check(&R.m);
    assert_int_equal(R.m.faults, CO_MASTER_FAULT_BUS);
    if (!strstr(R.m.fault_reason, "heartbeat lost: none for 400 ms")) fail_msg("%s", R.m.fault_reason);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(budget_by_hand),
        cmocka_unit_test(boot_configure_enable),
        cmocka_unit_test(ten_thousand_cycles),
        cmocka_unit_test(ten_thousand_cycles_lockstep),
        cmocka_unit_test(fault_heartbeat_loss),
        cmocka_unit_test(fault_emcy),
        cmocka_unit_test(fault_drive),
        cmocka_unit_test(fault_bus_off),
        cmocka_unit_test(fault_rpdo_timeout),
        cmocka_unit_test(fault_statusword),
        cmocka_unit_test(lockstep_tpdo_timeout),
        cmocka_unit_test(malformed_frames),
        cmocka_unit_test(startup_missing_node),
        cmocka_unit_test(startup_sdo_abort),
        cmocka_unit_test(startup_device_name_missing),
        cmocka_unit_test(startup_device_name_control_codes),
        cmocka_unit_test(startup_device_name_abort_midway),
        cmocka_unit_test(startup_drive_not_following),
        cmocka_unit_test(restart),
        cmocka_unit_test(stall_with_frames_waiting),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
