/* backend_can.c - the real arm (or rig-candrive): CiA 402 drives and a strain-gauge amplifier on
 * SocketCAN, as the rig file's can: section places them (lib/rig/can_rig.h), through lib/canopen.
 *
 * Start: the bus budget of the cycle (printed; refused above can.bus_load_limit), the socket,
 * NMT reset communication and every node's boot-up, the configuration by SDO (0x6060, the PDOs
 * 0x1400/0x1600/0x1800/0x1A00, heartbeat 0x1017, SYNC 0x1005/0x1006), the master's heartbeat
 * consumer, NMT start and every node operational, CiA 402 enable. Timeouts name the node and the
 * step. Then each tick k, the SYNC being the tick:
 *   SYNC k -> the drives' TPDOs (state of the model at t_k) -> RIG_STATE k (BACKEND_CAN)
 *   -> the command that answers it, through the watchdog -> one RPDO per drive in cycle k
 *   (controlword + target), or, when none came by the end of the cycle, the watchdog's output
 *   for the cycle (the held command, or zero) just before SYNC k+1.
 * Lockstep (--lockstep): the same cycle paced by the chain instead of the clock. The drives
 * integrate exactly one SYNC period per SYNC, so the master may take its time:
 *   SYNC k -> wait for every TPDO of SYNC k (wall timeout can.tpdo_timeout_ms: FAULT_BUS naming
 *   the node) -> RIG_STATE k -> wait for the command answering it (plant_lockstep_wait, the sim
 *   backend's wait) -> the RPDOs -> SYNC k+1.
 * The drives are told by SDO (CAN_RIG_IDX_LOCKSTEP, can_rig.h) to count their RPDO timeout in
 * SYNC periods and missed SYNCs by the SYNC counter (0x1019), which the master then sends; the
 * heartbeats stay in wall time on both sides (the consumer's timeout must allow for a slow host).
 * States carry the drives' time (utime = k * period), as the sim's lockstep states do.
 * Heartbeat loss, EMCY, a drive in Fault, bus-off: FAULT_DRIVE / FAULT_BUS with the node and
 * the reason in RIG_STATE, zero targets from the next RPDO on (within 2 cycles) and the drives
 * disabled, latched until the operator's reset, which asks the drives for a fault reset and
 * re-enables them. Frames that are malformed or not for the master are counted and ignored.
 * Nothing in the tick loop allocates or prints. */
#include <errno.h>
#include <math.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "rig/can_rig.h"
#include "canopen/co_busload.h"
#include "canopen/co_cia402.h"
#include "canopen/co_emcy.h"
#include "canopen/co_heartbeat.h"
#include "canopen/co_nmt.h"
#include "canopen/co_pdo.h"
#include "canopen/co_sdo_client.h"
#include "canopen/co_socket.h"
#include "canopen/co_sync.h"
#include "plant.h"
#include "core/tick.h"

#define MAX_NODES (CAN_RIG_MAX_JOINTS + 1)
#define MAX_WRITES 48

typedef struct {
    const can_rig_joint_t *cfg;
    /* mirrors of the drive's objects, for the PDOs */
    uint16_t controlword, statusword;
    int16_t  target_torque, torque;
    int32_t  target_velocity, target_position, position, velocity;
    co_od_entry_t entry[8];
    co_od_t  od;
    co_pdo_t rpdo, tpdo[2];       /* the drive's RPDO1 (we send), TPDO1/2 (we receive) */
    co_402_master_t cia;
    double   applied;             /* the target of the last RPDO, SI */
} axis_t;

typedef struct {
    int16_t  analog[CAN_RIG_MAX_GAUGES];
    co_od_entry_t entry[CAN_RIG_MAX_GAUGES];
    co_od_t  od;
    co_pdo_t tpdo[2];
    int      num_tpdo;
} gauges_t;

typedef struct {
    co_pdo_t *pdo;
    uint32_t received_at_sync;
    uint8_t  node;
    uint32_t late;                /* SYNCs whose state was published without it */
} expected_t;

/* The backend's state: its context (plant.h), one per backend opened. */
typedef struct {
    can_rig_t can;
    co_socket_t sock;
    co_txq_t tx;
    axis_t axis[CAN_RIG_MAX_JOINTS];
    gauges_t gauges;
    uint8_t node[MAX_NODES];
    int num_nodes;
    co_sdo_client_t sdo[MAX_NODES];
    co_sdo_write_t writes[MAX_NODES][MAX_WRITES];
    unsigned num_writes[MAX_NODES];
    co_nmt_master_t nmt;
    co_hb_consumer_t hb;
    co_emcy_consumer_t emcy;
    co_sync_producer_t sync;
    co_busload_t load;
    expected_t expected[2 * MAX_NODES];
    int num_expected;
    bool opened, published, rpdo_sent;
    uint32_t resets_seen;
    uint32_t unknown, bus_off_frames, emcys;
    uint32_t held_cycles;         /* cycles whose RPDO did not carry the answer to their state */
    uint32_t tpdo_timeouts;       /* lockstep: SYNCs whose TPDOs did not all come in time */
    int64_t  hb_clock_us;         /* when the heartbeat consumer was last advanced (monotonic) */
    char fault_reason[MSG_REASON_LEN];
    int32_t fault_node;
    int64_t enable_due_us, enable_waited_us;   /* the CiA 402 walk's pace (step_enable) */
} can_backend_t;

/* --- frames in ------------------------------------------------------------------------------ */

static void raise_fault(can_backend_t *cb, plant_t *p, int32_t bit, int node, const char *reason)
{
    if (!p->backend_fault) {                            /* the first one since the reset names it */
        cb->fault_node = node;
        snprintf(cb->fault_reason, sizeof cb->fault_reason, "%s", reason);
        for (int j = 0; j < cb->can.num_joints; j++) co_402_master_want(&cb->axis[j].cia, CO_402_WANT_DISABLED, false);
    }
    p->backend_fault |= bit;
}

static void dispatch(can_backend_t *cb, plant_t *p, const struct can_frame *f)
{
    co_can_error_t e = co_can_error(f);
    if (e != CO_CAN_NO_ERROR) {
        if (e == CO_CAN_BUS_OFF) {
            char why[96];
            cb->bus_off_frames++;
            snprintf(why, sizeof why, "%s: bus-off (error frame 0x%08X)", cb->sock.ifname, (unsigned)f->can_id);
            raise_fault(cb, p, RIG_STATE_T_FAULT_BUS, 0, why);
        }
        return;
    }
    bool used = co_nmt_master_receive(&cb->nmt, f);
    used |= co_hb_consumer_receive(&cb->hb, f);
    if (co_emcy_consumer_receive(&cb->emcy, f)) {
        used = true;
        cb->emcys++;
        uint8_t node = cb->emcy.last_node;
        if (cb->emcy.node[node].code != CO_EMCY_NO_ERROR) {
            char why[MSG_REASON_LEN];
            co_emcy_describe(&cb->emcy, node, why, sizeof why);
            raise_fault(cb, p, RIG_STATE_T_FAULT_DRIVE, node, why);
        }
    }
    for (int i = 0; i < cb->num_nodes; i++) used |= co_sdo_client_receive(&cb->sdo[i], f);
    for (int i = 0; i < cb->num_expected; i++) used |= co_pdo_receive(cb->expected[i].pdo, f);
    if (!used) cb->unknown++;
}

/* The heartbeat consumer runs on the wall clock in both modes, advanced before frames are read
 * (a heartbeat read now resets the silence measured up to now). */
static void advance_heartbeats(can_backend_t *cb)
{
    int64_t now = tick_monotonic_us();
    if (cb->hb_clock_us) co_hb_consumer_process(&cb->hb, now - cb->hb_clock_us);
    cb->hb_clock_us = now;
}

/* Reads every frame waiting; -1 on a socket error. */
static int read_frames(can_backend_t *cb, plant_t *p)
{
    struct can_frame f;
    int got;
    advance_heartbeats(cb);
    while ((got = co_socket_read(&cb->sock, &f)) == 1) dispatch(cb, p, &f);
    if (got < 0) snprintf(p->err, sizeof p->err, "CAN %s: read: %s", cb->sock.ifname, strerror(errno));
    return got;
}

static int flush(can_backend_t *cb, plant_t *p)
{
    if (co_socket_flush(&cb->sock, &cb->tx) >= 0) return 0;
    snprintf(p->err, sizeof p->err, "CAN %s: write: %s", cb->sock.ifname, strerror(errno));
    return -1;
}

/* Waits up to TIMEOUT_US for CAN frames (and LCM messages with WITH_LCM), handles them. */
static int wait_bus(can_backend_t *cb, plant_t *p, int64_t timeout_us, bool with_lcm)
{
    struct pollfd pfd[2] = { { .fd = cb->sock.fd, .events = POLLIN }, { .fd = lcm_get_fileno(p->lcm), .events = POLLIN } };
    if (timeout_us < 0) timeout_us = 0;
    struct timespec ts = { timeout_us / 1000000, (timeout_us % 1000000) * 1000 };
    int n = ppoll(pfd, with_lcm ? 2 : 1, &ts, NULL);
    if (n < 0 && errno != EINTR) { snprintf(p->err, sizeof p->err, "poll: %s", strerror(errno)); return -1; }
    if (n > 0 && (pfd[0].revents & POLLIN) && read_frames(cb, p) < 0) return -1;
    if (n > 0 && with_lcm && (pfd[1].revents & POLLIN) && lcm_handle(p->lcm)) {
        snprintf(p->err, sizeof p->err, "LCM receive failed");
        return -1;
    }
    return 0;
}

/* --- start-up ------------------------------------------------------------------------------- */

static void axis_init(axis_t *ax, const can_rig_joint_t *jt, uint16_t rpdo_timeout_ms)
{
    memset(ax, 0, sizeof *ax);
    ax->cfg = jt;
    uint8_t id = (uint8_t)jt->node;
    co_od_entry_t e[] = {
        CO_OD_VAR(CO_IDX_CONTROLWORD, 0, CO_OD_RW | CO_OD_PDO, &ax->controlword),
        CO_OD_VAR(CO_IDX_TARGET_TORQUE, 0, CO_OD_RW | CO_OD_PDO, &ax->target_torque),
        CO_OD_VAR(CO_IDX_TARGET_VELOCITY, 0, CO_OD_RW | CO_OD_PDO, &ax->target_velocity),
        CO_OD_VAR(CO_IDX_TARGET_POSITION, 0, CO_OD_RW | CO_OD_PDO, &ax->target_position),
        CO_OD_VAR(CO_IDX_STATUSWORD, 0, CO_OD_RW | CO_OD_PDO, &ax->statusword),
        CO_OD_VAR(CO_IDX_POSITION_ACTUAL, 0, CO_OD_RW | CO_OD_PDO, &ax->position),
        /* what no drive may report: counted as out of range and ignored */
        CO_OD_RANGE(CO_IDX_VELOCITY_ACTUAL, 0, CO_OD_RW | CO_OD_PDO, &ax->velocity, -CAN_RIG_MAX_VELOCITY, CAN_RIG_MAX_VELOCITY),
        CO_OD_RANGE(CO_IDX_TORQUE_ACTUAL, 0, CO_OD_RW | CO_OD_PDO, &ax->torque, -CAN_RIG_MAX_PERMILLE, CAN_RIG_MAX_PERMILLE),
    };
    memcpy(ax->entry, e, sizeof e);
    ax->od = (co_od_t){ ax->entry, 8 };
    uint32_t target = jt->mode == CO_402_MODE_CST ? CO_PDO_MAP(CO_IDX_TARGET_TORQUE, 0, 16)
                    : jt->mode == CO_402_MODE_CSP ? CO_PDO_MAP(CO_IDX_TARGET_POSITION, 0, 32)
                                                  : CO_PDO_MAP(CO_IDX_TARGET_VELOCITY, 0, 32);
    uint32_t rmap[] = { CO_PDO_MAP(CO_IDX_CONTROLWORD, 0, 16), target };
    uint32_t t0[] = { CO_PDO_MAP(CO_IDX_STATUSWORD, 0, 16), CO_PDO_MAP(CO_IDX_POSITION_ACTUAL, 0, 32) };
    uint32_t t1[] = { CO_PDO_MAP(CO_IDX_VELOCITY_ACTUAL, 0, 32), CO_PDO_MAP(CO_IDX_TORQUE_ACTUAL, 0, 16) };
    co_pdo_init(&ax->rpdo, &ax->od, true, CO_COB_RPDO(0, id), 1);
    co_pdo_set_mapping(&ax->rpdo, rmap, 2);
    ax->rpdo.event_timer_ms = rpdo_timeout_ms;
    co_pdo_init(&ax->tpdo[0], &ax->od, false, CO_COB_TPDO(0, id), 1);
    co_pdo_set_mapping(&ax->tpdo[0], t0, 2);
    co_pdo_init(&ax->tpdo[1], &ax->od, false, CO_COB_TPDO(1, id), 1);
    co_pdo_set_mapping(&ax->tpdo[1], t1, 2);
}

static void gauges_init(gauges_t *g, const can_rig_t *c)
{
    memset(g, 0, sizeof *g);
    for (int i = 0; i < c->num_gauges; i++)
        g->entry[i] = (co_od_entry_t)CO_OD_VAR(CO_IDX_ANALOG_INPUT_16, i + 1, CO_OD_RW | CO_OD_PDO, &g->analog[i]);
    g->od = (co_od_t){ g->entry, (unsigned)c->num_gauges };
    g->num_tpdo = (c->num_gauges + 3) / 4;
    for (int t = 0; t < g->num_tpdo; t++) {
        uint32_t map[4];
        unsigned n = 0;
        for (int i = 4 * t; i < c->num_gauges && i < 4 * t + 4; i++) map[n++] = CO_PDO_MAP(CO_IDX_ANALOG_INPUT_16, i + 1, 16);
        co_pdo_init(&g->tpdo[t], &g->od, false, CO_COB_TPDO(t, c->gauge_node), 1);
        co_pdo_set_mapping(&g->tpdo[t], map, n);
    }
}

static void common_writes(can_backend_t *cb, int i, int64_t period_us)
{
    co_sdo_write_t *w = cb->writes[i];
    unsigned *n = &cb->num_writes[i];
    w[(*n)++] = (co_sdo_write_t){ CO_IDX_HB_PRODUCER, 0, 2, (uint32_t)cb->can.heartbeat_ms };
    w[(*n)++] = (co_sdo_write_t){ CO_IDX_SYNC_COB_ID, 0, 4, CO_COB_SYNC };
    w[(*n)++] = (co_sdo_write_t){ CO_IDX_SYNC_PERIOD, 0, 4, (uint32_t)period_us };
    if (cb->can.sync_overflow) {   /* lockstep: the SYNC counter, then the drives' SYNC clock */
        w[(*n)++] = (co_sdo_write_t){ CO_IDX_SYNC_OVERFLOW, 0, 1, cb->can.sync_overflow };
        w[(*n)++] = (co_sdo_write_t){ CAN_RIG_IDX_LOCKSTEP, 0, 1, 1 };
    }
}

/* Runs the start-up's waits: STEP(p) returns > 0 while waiting, 0 when done, < 0 failed (p->err). */
static int run_step(can_backend_t *cb, plant_t *p, int (*step)(can_backend_t *cb, plant_t *p, int64_t dt_us))
{
    int64_t last = tick_monotonic_us();
    for (;;) {
        if (flush(cb, p) || wait_bus(cb, p, 1000, false)) return -1;
        if (cli_stopping()) { snprintf(p->err, sizeof p->err, "stopped during the CAN start-up"); return -1; }
        int64_t now = tick_monotonic_us();
        int rc = step(cb, p, now - last);
        last = now;
        if (rc <= 0) return rc;
    }
}

static int step_nmt(can_backend_t *cb, plant_t *p, int64_t dt_us)
{
    int rc = co_nmt_master_process(&cb->nmt, dt_us);
    if (rc < 0) snprintf(p->err, sizeof p->err, "%s", cb->nmt.error);
    return rc;
}

static int step_sdo(can_backend_t *cb, plant_t *p, int64_t dt_us)
{
    int busy = 0;
    for (int i = 0; i < cb->num_nodes; i++) {
        co_sdo_status_t s = co_sdo_client_process(&cb->sdo[i], dt_us, &cb->tx);
        if (s == CO_SDO_FAILED) {
            snprintf(p->err, sizeof p->err, "configuration: %s%s", cb->sdo[i].error,
                     strstr(cb->sdo[i].error, "0x2100") ? " (--lockstep needs rig-candrive's lockstep object "
                     "0x2100: a real drive runs in real time)" : "");
            return -1;
        }
        busy += s == CO_SDO_BUSY;
    }
    return busy;
}

static bool all_tpdos_in(const can_backend_t *cb);
static void send_sync(can_backend_t *cb);

/* One cycle of the CiA 402 walk at the tick's period: controlwords and zero targets, SYNC. In
 * lockstep also no faster than the drives answer (a SYNC's TPDOs before the next SYNC, up to
 * can.tpdo_timeout_ms), so that no TPDO of the walk comes after the run's first SYNC. */
static int step_enable(can_backend_t *cb, plant_t *p, int64_t dt_us)
{
    cb->enable_due_us -= dt_us;
    if (cb->enable_due_us > 0) return 1;
    if (p->cli.lockstep && !all_tpdos_in(cb) && (cb->enable_waited_us += dt_us) < cb->can.tpdo_timeout_ms * 1000)
        return 1;
    cb->enable_waited_us = 0;
    if (cb->enable_due_us < 0) cb->enable_due_us = 0;
    cb->enable_due_us += p->cfg.period_us;
    int busy = 0;
    for (int j = 0; j < cb->can.num_joints; j++) {
        axis_t *ax = &cb->axis[j];
        ax->controlword = co_402_master_step(&ax->cia, ax->statusword, p->cfg.period_us);
        if (ax->cia.status == CO_402_MASTER_FAILED) {
            snprintf(p->err, sizeof p->err, "CiA 402 enable: %s", ax->cia.error);
            return -1;
        }
        busy += ax->cia.status != CO_402_MASTER_DONE;
    }
    if (!busy) return 0;       /* every drive said Operation enabled: the run's first SYNC is next */
    for (int j = 0; j < cb->can.num_joints; j++) {
        struct can_frame f;
        co_pdo_encode(&cb->axis[j].rpdo, &f);
        co_txq_push(&cb->tx, f.can_id, f.len, f.data);
    }
    send_sync(cb);
    return busy;
}

/* Everything before the first tick; 0, or the exit status (plant_backend_t's open). */
static int can_start(can_backend_t *cb, plant_t *p)
{
    const model_t *m = p->model;
    char err[CONFIG_ERROR_LEN];
    if (can_rig_load(&cb->can, &p->cfg.model, p->cli.config_path, p->cli.sets, (size_t)p->cli.num_sets, err) ||
        can_rig_check(&cb->can, p->cli.config_path, m->actuation, true, err)) {
        snprintf(p->err, sizeof p->err, "%s", err);
        return 2;
    }
    const char *iface = cli_extra(&p->cli, "--iface");
    if (!iface) iface = cb->can.interface;
    if (p->cli.lockstep) cb->can.sync_overflow = CAN_RIG_SYNC_OVERFLOW;

    /* the budget first: nothing goes on a bus that cannot carry the cycle */
    can_rig_busload(&cb->can, p->cfg.period_us, &cb->load);
    double cycle_s = (double)p->cfg.period_us * 1e-6;
    fprintf(stderr, "rig-plant: CAN %s at %lld kbit/s, cycle %lld us: bus load %.2f %% worst case, %.2f %% nominal, "
            "%.1f frames/s (SYNC%s, %d RPDO, %d TPDO, %d heartbeats every %lld ms); per cycle %.2f frames, %.1f bits "
            "worst case, %.1f nominal; limit %.0f %%%s\n", iface,
            (long long)cb->can.bitrate / 1000, (long long)p->cfg.period_us, 100 * co_busload_worst(&cb->load),
            100 * co_busload_nominal(&cb->load), cb->load.frames_per_s, cb->can.sync_overflow ? " with counter" : "",
            cb->can.num_joints, 2 * cb->can.num_joints + (cb->can.num_gauges + 3) / 4, can_rig_num_nodes(&cb->can),
            (long long)cb->can.heartbeat_ms, cb->load.frames_per_s * cycle_s, cb->load.bits_per_s_worst * cycle_s,
            cb->load.bits_per_s_nominal * cycle_s, 100 * cb->can.bus_load_limit,
            p->cli.lockstep ? "; lockstep: a cycle per SYNC, as fast as the chain answers" : "");
    if (co_busload_check(&cb->load, cb->can.bus_load_limit, err, sizeof err)) {
        snprintf(p->err, sizeof p->err, "%s: %s (can.bus_load_limit)", p->cli.config_path, err);
        return 2;
    }
    if (co_socket_open(&cb->sock, iface, err, sizeof err)) { snprintf(p->err, sizeof p->err, "%s", err); return 1; }
    cb->opened = true;

    for (int j = 0; j < cb->can.num_joints; j++) {
        axis_t *ax = &cb->axis[j];
        axis_init(ax, &cb->can.joint[j], (uint16_t)cb->can.rpdo_timeout_ms);
        cb->node[cb->num_nodes] = (uint8_t)cb->can.joint[j].node;
        co_sdo_write_t *w = cb->writes[cb->num_nodes];
        unsigned *n = &cb->num_writes[cb->num_nodes];
        w[(*n)++] = (co_sdo_write_t){ CO_IDX_MODE, 0, 1, (uint32_t)(uint8_t)cb->can.joint[j].mode };
        *n += co_pdo_config_writes(&ax->rpdo, CO_IDX_RPDO_COMM, CO_IDX_RPDO_MAP, w + *n, MAX_WRITES - *n);
        for (int t = 0; t < 2; t++) {
            *n += co_pdo_config_writes(&ax->tpdo[t], (uint16_t)(CO_IDX_TPDO_COMM + t), (uint16_t)(CO_IDX_TPDO_MAP + t),
                                       w + *n, MAX_WRITES - *n);
            cb->expected[cb->num_expected++] = (expected_t){ .pdo = &ax->tpdo[t], .node = cb->node[cb->num_nodes] };
        }
        common_writes(cb, cb->num_nodes, p->cfg.period_us);
        co_402_master_init(&ax->cia, cb->node[cb->num_nodes], cb->can.transition_timeout_ms * 1000);
        cb->num_nodes++;
    }
    if (cb->can.num_gauges) {
        gauges_init(&cb->gauges, &cb->can);
        cb->node[cb->num_nodes] = (uint8_t)cb->can.gauge_node;
        for (int t = 0; t < cb->gauges.num_tpdo; t++) {
            cb->num_writes[cb->num_nodes] += co_pdo_config_writes(&cb->gauges.tpdo[t], (uint16_t)(CO_IDX_TPDO_COMM + t),
                (uint16_t)(CO_IDX_TPDO_MAP + t), cb->writes[cb->num_nodes] + cb->num_writes[cb->num_nodes],
                MAX_WRITES - cb->num_writes[cb->num_nodes]);
            cb->expected[cb->num_expected++] = (expected_t){ .pdo = &cb->gauges.tpdo[t],
                                                             .node = cb->node[cb->num_nodes] };
        }
        common_writes(cb, cb->num_nodes, p->cfg.period_us);
        cb->num_nodes++;
    }
    co_emcy_consumer_init(&cb->emcy);
    co_hb_consumer_init(&cb->hb);
    co_sync_producer_init(&cb->sync, 0, cb->can.sync_overflow);   /* one per tick, sent by hand */

    /* NMT: every node boots again */
    co_nmt_master_init(&cb->nmt);
    co_nmt_master_command(&cb->nmt, CO_NMT_RESET_COMM, 0, &cb->tx);
    for (int i = 0; i < cb->num_nodes; i++)
        co_nmt_master_wait_bootup(&cb->nmt, cb->node[i], cb->can.boot_timeout_ms * 1000, "reset communication");
    if (run_step(cb, p, step_nmt)) return 1;
    /* the configuration, every node at once */
    for (int i = 0; i < cb->num_nodes; i++) {
        co_sdo_client_init(&cb->sdo[i], cb->node[i], cb->can.sdo_timeout_ms * 1000);
        co_sdo_client_download_list(&cb->sdo[i], cb->writes[i], cb->num_writes[i], &cb->tx);
    }
    if (run_step(cb, p, step_sdo)) return 1;
    /* heartbeats watched from here on; operational */
    for (int i = 0; i < cb->num_nodes; i++) co_hb_consumer_set(&cb->hb, (unsigned)i, cb->node[i], (uint16_t)cb->can.heartbeat_timeout_ms);
    cb->hb_clock_us = tick_monotonic_us();
    co_nmt_master_command(&cb->nmt, CO_NMT_START, 0, &cb->tx);
    for (int i = 0; i < cb->num_nodes; i++)
        co_nmt_master_wait_state(&cb->nmt, cb->node[i], CO_NMT_OPERATIONAL, cb->can.boot_timeout_ms * 1000, "start");
    if (run_step(cb, p, step_nmt)) return 1;
    /* CiA 402: Operation enabled, a fault left from before reset once */
    for (int j = 0; j < cb->can.num_joints; j++) co_402_master_want(&cb->axis[j].cia, CO_402_WANT_ENABLED, true);
    cb->enable_due_us = 0;
    if (run_step(cb, p, step_enable)) return 1;
    fprintf(stderr, "rig-plant: CAN %s: %d node%s configured, operational, drives enabled\n", iface, cb->num_nodes,
            cb->num_nodes > 1 ? "s" : "");

    watchdog_init(&p->wd, p->cfg.plant.watchdog_us, p->cfg.period_us, m->nu, 1u << can_rig_command_mode(&cb->can));
    p->state.backend = RIG_STATE_T_BACKEND_CAN;
    p->mode = RIG_COMMAND_T_MODE_DISABLED;
    return 0;
}

static void *can_open(plant_t *p, int *status)
{
    can_backend_t *cb = calloc(1, sizeof *cb);
    if (!cb) { snprintf(p->err, sizeof p->err, "out of memory"); *status = 1; return NULL; }
    *status = can_start(cb, p);
    if (!*status) return cb;
    if (cb->opened) co_socket_close(&cb->sock);
    free(cb);
    return NULL;
}

/* --- the tick ------------------------------------------------------------------------------- */

static void publish_state(can_backend_t *cb, plant_t *p)
{
    const model_t *m = p->model;
    msg_state_t *s = &p->state;
    for (int j = 0; j < m->nq; j++) {
        if (j >= cb->can.num_joints) {                  /* a passive joint: no drive measures it */
            s->position[j] = s->velocity[j] = s->effort[j] = s->current[j] = s->applied[j] = NAN;
            continue;
        }
        const axis_t *ax = &cb->axis[j];
        s->position[j] = can_rig_position_rad(ax->cfg, ax->position);
        s->velocity[j] = can_rig_velocity_rad(ax->cfg, ax->velocity);
        s->effort[j] = can_rig_torque_nm(ax->cfg, ax->torque);
        s->current[j] = NAN;
        s->applied[j] = ax->applied;
    }
    s->num_strain = cb->can.num_gauges;
    for (int i = 0; i < cb->can.num_gauges; i++) s->strain[i] = can_rig_strain(&cb->can, cb->gauges.analog[i]);
    s->num_force = s->num_aux = 0;
    s->fault_node = cb->fault_node;                      /* both cleared by the reset */
    memcpy(s->fault_reason, cb->fault_reason, sizeof s->fault_reason);
    for (int i = 0; i < cb->num_expected; i++)
        if (cb->expected[i].pdo->received == cb->expected[i].received_at_sync) cb->expected[i].late++;
    plant_publish(p);
    cb->published = true;
}

static bool all_tpdos_in(const can_backend_t *cb)
{
    for (int i = 0; i < cb->num_expected; i++)
        if (cb->expected[i].pdo->received == cb->expected[i].received_at_sync) return false;
    return true;
}

/* The RPDOs of cycle k: the watchdog's output for the tick that starts at t_k, zero unless the
 * command's mode is the drives' and no fault or e-stop holds. */
static void send_rpdos(can_backend_t *cb, plant_t *p)
{
    double value[MSG_MAX_JOINTS];
    int8_t mode = watchdog_output(&p->wd, plant_tick_us(p, p->k), value, &p->command_seq);
    if (!p->wd.have_command || p->wd.command.state_seq != p->k) cb->held_cycles++;
    bool on = mode == can_rig_command_mode(&cb->can) && !p->estop && !p->backend_fault;
    for (int j = 0; j < cb->can.num_joints; j++) {
        axis_t *ax = &cb->axis[j];
        const can_rig_joint_t *jt = ax->cfg;
        ax->controlword = co_402_master_step(&ax->cia, ax->statusword, p->cfg.period_us);
        double v = on ? value[j] : 0;
        switch (jt->mode) {
        case CO_402_MODE_CST: ax->target_torque = can_rig_torque_permille(jt, v); ax->applied = can_rig_torque_nm(jt, ax->target_torque); break;
        case CO_402_MODE_CSV: ax->target_velocity = can_rig_velocity_counts(jt, v); ax->applied = can_rig_velocity_rad(jt, ax->target_velocity); break;
        default:
            /* CSP: "zero" is holding where the axis is */
            ax->target_position = on ? can_rig_position_counts(jt, v) : ax->position;
            ax->applied = can_rig_position_rad(jt, ax->target_position);
        }
        struct can_frame f;
        co_pdo_encode(&ax->rpdo, &f);
        co_txq_push(&cb->tx, f.can_id, f.len, f.data);
        ax->rpdo.sent++;
    }
    p->mode = on ? mode : RIG_COMMAND_T_MODE_DISABLED;
    cb->rpdo_sent = true;
}

/* Level checks at the end of each cycle: heartbeats, drive states; the operator's reset. */
static void check_faults(can_backend_t *cb, plant_t *p)
{
    if (p->resets != cb->resets_seen) {
        cb->resets_seen = p->resets;
        p->backend_fault = 0;
        cb->fault_node = 0;
        cb->fault_reason[0] = 0;
        for (int j = 0; j < cb->can.num_joints; j++) co_402_master_want(&cb->axis[j].cia, CO_402_WANT_ENABLED, true);
    }
    advance_heartbeats(cb);
    for (int i = 0; i < cb->num_nodes; i++) {
        const co_hb_slot_t *s = co_hb_consumer_slot(&cb->hb, cb->node[i]);
        if (s && s->state == CO_HB_LATE) {
            char why[MSG_REASON_LEN];
            snprintf(why, sizeof why, "node %u: heartbeat lost: none for %lld ms (consumer timeout %lld ms)",
                     cb->node[i], (long long)(s->silent_us / 1000), (long long)cb->can.heartbeat_timeout_ms);
            raise_fault(cb, p, RIG_STATE_T_FAULT_BUS, cb->node[i], why);
        }
    }
    for (int j = 0; j < cb->can.num_joints; j++) {
        axis_t *ax = &cb->axis[j];
        co_402_state_t s = co_402_state(ax->statusword);
        char why[MSG_REASON_LEN];
        if ((s == CO_402_FAULT || s == CO_402_FAULT_REACTION_ACTIVE) && !ax->cia.reset_fault) {
            snprintf(why, sizeof why, "node %u: drive in %s (statusword 0x%04X)", (unsigned)ax->cfg->node,
                     co_402_state_name(s), ax->statusword);
            raise_fault(cb, p, RIG_STATE_T_FAULT_DRIVE, (int)ax->cfg->node, why);
        } else if (ax->cia.status == CO_402_MASTER_FAILED) {
            raise_fault(cb, p, RIG_STATE_T_FAULT_DRIVE, (int)ax->cfg->node, ax->cia.error);
        }
    }
}

static void send_sync(can_backend_t *cb)
{
    for (int i = 0; i < cb->num_expected; i++) cb->expected[i].received_at_sync = cb->expected[i].pdo->received;
    co_sync_producer_send(&cb->sync, &cb->tx);
    cb->published = cb->rpdo_sent = false;
}

static int can_run(can_backend_t *cb, plant_t *p)
{
    tick_t tick;
    p->start_mono_us = tick_monotonic_us();
    p->wall0_us = tick_wall_us();
    tick_init(&tick, p->cfg.period_us, p->start_mono_us);
    tick.count = 1;
    send_sync(cb);
    if (flush(cb, p)) return -1;
    for (;;) {
        for (int64_t left; (left = tick_deadline_us(&tick) - tick_monotonic_us()) > 0 && !cli_stopping();) {
            if (wait_bus(cb, p, left, true)) return -1;
            if (!cb->published && all_tpdos_in(cb)) publish_state(cb, p);
            /* the answer to state k goes out at once; anything else waits for the end of the cycle */
            if (p->pending && plant_offer_command(p) && cb->published && !cb->rpdo_sent &&
                p->wd.command.state_seq == p->k) {
                send_rpdos(cb, p);
                if (flush(cb, p)) return -1;
            }
        }
        if (cli_stopping()) break;
        timing_add(&p->lateness, tick_wait(&tick, &p->missed));
        if (!cb->published) publish_state(cb, p);           /* a TPDO is late: the state says what came */
        check_faults(cb, p);
        if (!cb->rpdo_sent) send_rpdos(cb, p);
        if (plant_done(p)) break;
        p->k++;                                         /* one tick per SYNC: the drives' clock */
        send_sync(cb);
        if (flush(cb, p)) return -1;
    }
    /* leave the drives disabled */
    for (int j = 0; j < cb->can.num_joints; j++) co_402_master_want(&cb->axis[j].cia, CO_402_WANT_DISABLED, false);
    return 0;
}

/* Lockstep: reads the CAN frames that woke plant_lockstep_wait. */
static int on_can_readable(plant_t *p, void *backend) { return read_frames(backend, p) < 0 ? -1 : 0; }

/* Lockstep: waits for every TPDO of the SYNC just sent, up to can.tpdo_timeout_ms; with FAULT,
 * a timeout is FAULT_BUS naming the first node missing (the state then says what came). */
static int wait_tpdos(can_backend_t *cb, plant_t *p, bool fault)
{
    int64_t deadline = tick_monotonic_us() + cb->can.tpdo_timeout_ms * 1000;
    for (int64_t left; !all_tpdos_in(cb) && (left = deadline - tick_monotonic_us()) > 0 && !cli_stopping();)
        if (wait_bus(cb, p, left, false)) return -1;
    for (int i = 0; fault && i < cb->num_expected && !cli_stopping(); i++) {
        const expected_t *e = &cb->expected[i];
        if (e->pdo->received != e->received_at_sync) continue;
        char why[MSG_REASON_LEN];
        snprintf(why, sizeof why, "node %u: TPDO 0x%03X of SYNC %lld not received within %lld ms (lockstep)",
                 (unsigned)e->node, (unsigned)(e->pdo->cob_id & CAN_SFF_MASK), (long long)p->k,
                 (long long)cb->can.tpdo_timeout_ms);
        raise_fault(cb, p, RIG_STATE_T_FAULT_BUS, e->node, why);
        cb->tpdo_timeouts++;
        break;
    }
    return 0;
}

static int can_run_lockstep(can_backend_t *cb, plant_t *p)
{
    p->start_mono_us = tick_monotonic_us();
    p->wall0_us = 0;                                    /* the drives' time, as the sim's lockstep */
    if (wait_tpdos(cb, p, false)) return -1;                /* the CiA 402 walk's last SYNC */
    for (;;) {
        send_sync(cb);
        if (flush(cb, p) || wait_tpdos(cb, p, true)) return -1;
        if (cli_stopping()) break;
        check_faults(cb, p);                                /* what the TPDOs said is in state k */
        publish_state(cb, p);
        int rc = plant_lockstep_wait(p, cb->sock.fd, on_can_readable, cb);
        if (rc < 0) return -1;
        if (rc == 0) break;
        if (read_frames(cb, p) < 0) return -1;
        check_faults(cb, p);                                /* and what came while the chain answered */
        send_rpdos(cb, p);
        if (flush(cb, p)) return -1;
        if (plant_done(p)) break;
        p->k++;
    }
    for (int j = 0; j < cb->can.num_joints; j++) co_402_master_want(&cb->axis[j].cia, CO_402_WANT_DISABLED, false);
    return 0;
}

static int can_run_any(void *backend, plant_t *p)
{
    can_backend_t *cb = backend;
    return p->cli.lockstep ? can_run_lockstep(cb, p) : can_run(cb, p);
}

static void can_stats(const void *backend, const plant_t *p, FILE *f)
{
    const can_backend_t *cb = backend;
    uint32_t wrong = 0, range = 0, late = 0;
    for (int i = 0; i < cb->num_expected; i++) {
        wrong += cb->expected[i].pdo->wrong_length;
        range += cb->expected[i].pdo->out_of_range;
        late += cb->expected[i].late;
    }
    fprintf(f, ",\"syncs\":%u,\"bus_load_worst\":%.6f,\"bus_load_nominal\":%.6f,\"frames_per_s\":%.3f,"
            "\"tpdo_late\":%u,\"tpdo_wrong_length\":%u,\"tpdo_out_of_range\":%u,\"emcy_malformed\":%u,"
            "\"nmt_malformed\":%u,\"not_for_master\":%u,\"emcys\":%u,\"bus_off_frames\":%u,\"enobufs\":%u,"
            "\"rx\":%u,\"tx\":%u,\"held_cycles\":%u,\"tpdo_timeouts\":%u,\"lockstep\":%s,\"fault_reason\":\"%s\"", cb->sync.sent, co_busload_worst(&cb->load),
            co_busload_nominal(&cb->load), cb->load.frames_per_s, late, wrong, range, cb->emcy.malformed,
            cb->nmt.malformed, cb->unknown, cb->emcys, cb->bus_off_frames, cb->sock.enobufs, cb->sock.rx_frames,
            cb->sock.tx_frames, cb->held_cycles, cb->tpdo_timeouts, p->cli.lockstep ? "true" : "false",
            cb->fault_reason);
}

static void can_close(void *backend, plant_t *p)
{
    can_backend_t *cb = backend;
    if (cb->opened) {
        for (int j = 0; j < cb->can.num_joints; j++) {
            axis_t *ax = &cb->axis[j];
            ax->controlword = CO_402_CW_DISABLE_VOLTAGE;
            ax->target_torque = 0;
            ax->target_velocity = 0;
            struct can_frame f;
            co_pdo_encode(&ax->rpdo, &f);
            co_txq_push(&cb->tx, f.can_id, f.len, f.data);
        }
        co_socket_flush(&cb->sock, &cb->tx);
        uint32_t wrong = 0, range = 0;
        for (int i = 0; i < cb->num_expected; i++) {
            wrong += cb->expected[i].pdo->wrong_length;
            range += cb->expected[i].pdo->out_of_range;
        }
        fprintf(stderr, "rig-plant: CAN: %u SYNCs; malformed frames ignored: %u TPDO of a wrong length, %u TPDO out "
                "of range, %u EMCY, %u NMT; %u not for the master%s%s\n", cb->sync.sent, wrong, range,
                cb->emcy.malformed, cb->nmt.malformed, cb->unknown, cb->fault_reason[0] ? "; last fault: " : "",
                cb->fault_reason);
        co_socket_close(&cb->sock);
    }
    free(cb);
}

const plant_backend_t plant_backend_can = { "can", can_open, can_run_any, can_stats, can_close };
