/* backend_can.c - the real arm (or rig-candrive): CiA 402 drives and a strain-gauge amplifier on
 * SocketCAN, as the rig file's can: section places them (lib/rig/can_rig.h), through the master
 * object of lib/canopen (co_master_t, set up by lib/rig/can_bus.h). This file holds the rig's side:
 * the units (can_rig_*), the socket, the tick, RIG_STATE and the watchdog's command.
 *
 * Start: each node's EDS (can.joint.NAME.eds) against what the master will write and map, the
 * bus budget of the cycle (printed; refused above can.bus_load_limit), the socket,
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
#include "rig/can_bus.h"
#include "rig/can_rig.h"
#include "canopen/co_master.h"
#include "canopen/co_socket.h"
#include "plant.h"
#include "core/tick.h"

_Static_assert(CO_MASTER_REASON_LEN == MSG_REASON_LEN, "the master's fault reason is RIG_STATE's");
_Static_assert(CAN_RIG_MAX_JOINTS + 1 <= CO_MASTER_NODES_MAX, "every joint and the gauges have a node");

/* The backend's state: its context (plant.h), one per backend opened. */
typedef struct {
    can_rig_t can;
    co_socket_t sock;
    co_txq_t tx;
    co_master_t master;
    co_master_node_t *axis[CAN_RIG_MAX_JOINTS], *gauges; /* the master's nodes of the joints, the gauges */
    double applied[CAN_RIG_MAX_JOINTS];                  /* the target of the last RPDO, SI */
    bool opened, published, rpdo_sent;
    uint32_t resets_seen;
    uint32_t held_cycles; /* cycles whose RPDO did not carry the answer to their state */
    int64_t clock_us;     /* when the master's time was last advanced (monotonic) */
    /* The cycle step by step (docs/timing.md), on this process's monotonic clock: SYNC k written
     * -> the last TPDO of SYNC k read -> state k handed to LCM -> the command answering it read ->
     * the RPDOs written; and the whole. Only cycles that ran it all: every TPDO came, the RPDOs
     * carried the answer. */
    int64_t sync_out_us, tpdos_in_us; /* of the cycle running; 0: not yet */
    timing_hist_t sync_to_tpdos, tpdos_to_publish, publish_to_command, command_to_rpdos, sync_to_rpdos;
} can_backend_t;

/* --- frames in ------------------------------------------------------------------------------ */

/* The master's time runs on the wall clock in both modes (its heartbeat consumer, the start-up's
 * waits), advanced after the frames waiting were read (a heartbeat or an SDO answer read now is
 * not held late for a stall of this process). Returns co_master_process's status. */
static int advance(can_backend_t *cb, int64_t *next_us)
{
    int64_t now = tick_monotonic_us();
    int rc = co_master_process(&cb->master, now - cb->clock_us, next_us);
    cb->clock_us = now;
    return rc;
}

/* Reads every frame waiting; -1 on a socket error. */
static int read_frames(can_backend_t *cb, plant_t *p)
{
    struct can_frame f;
    int got;
    while ((got = co_socket_read(&cb->sock, &f)) == 1) co_master_receive(&cb->master, &f);
    if (cb->sync_out_us && !cb->tpdos_in_us && co_master_tpdos_in(&cb->master)) cb->tpdos_in_us = tick_monotonic_us();
    if (got < 0) snprintf(p->err, sizeof p->err, "CAN %s: read: %s", cb->sock.name, strerror(errno));
    advance(cb, NULL);
    return got;
}

static int flush(can_backend_t *cb, plant_t *p)
{
    if (co_socket_flush(&cb->sock, &cb->tx) >= 0) return 0;
    snprintf(p->err, sizeof p->err, "CAN %s: write: %s", cb->sock.name, strerror(errno));
    return -1;
}

/* Waits up to TIMEOUT_US for CAN frames (and LCM messages with WITH_LCM), handles them. */
static int wait_bus(can_backend_t *cb, plant_t *p, int64_t timeout_us, bool with_lcm)
{
    struct pollfd pfd[1 + 2 * BUS_SET_MAX] = { { .fd = cb->sock.fd, .events = POLLIN } };
    const int lanes = 1 + p->rx.num; /* the lanes' descriptors after the LCM handles' */
    for (int i = 0; i < p->rx.num; i++) pfd[1 + i] = (struct pollfd){ lcm_get_fileno(p->rx.lcm[i]), POLLIN, 0 };
    for (int i = 0; i < p->rx.num_lanes; i++) pfd[lanes + i] = (struct pollfd){ p->rx.lane[i]->fd, POLLIN, 0 };
    if (timeout_us < 0) timeout_us = 0;
    struct timespec ts = { timeout_us / 1000000, (timeout_us % 1000000) * 1000 };
    with_lcm = with_lcm && plant_may_handle(p);
    int n = ppoll(pfd, with_lcm ? (nfds_t)(lanes + p->rx.num_lanes) : 1, &ts, NULL);
    if (n < 0 && errno != EINTR) {
        snprintf(p->err, sizeof p->err, "poll: %s", strerror(errno));
        return -1;
    }
    if (n > 0 && (pfd[0].revents & POLLIN) && read_frames(cb, p) < 0) return -1;
    for (int i = 0; n > 0 && with_lcm && i < p->rx.num_lanes; i++)
        if (pfd[lanes + i].revents & POLLIN) {
            p->handled++;
            if (lane_handle(p->rx.lane[i]) < 0) return err_set(p->err, "the command's lane: %s", strerror(errno));
        }
    for (int i = 0; n > 0 && with_lcm && i < p->rx.num; i++)
        if (pfd[1 + i].revents & POLLIN) {
            p->handled++;
            if (lcm_handle(p->rx.lcm[i])) {
                snprintf(p->err, sizeof p->err, "LCM receive failed");
                return -1;
            }
        }
    return 0;
}

/* The faults the master holds, as RIG_STATE's bits. */
static void take_faults(const can_backend_t *cb, plant_t *p)
{
    unsigned f = cb->master.faults;
    p->backend_fault = (f & CO_MASTER_FAULT_BUS ? RIG_STATE_T_FAULT_BUS : 0) |
                       (f & CO_MASTER_FAULT_DRIVE ? RIG_STATE_T_FAULT_DRIVE : 0);
}

/* --- start-up ------------------------------------------------------------------------------- */

/* What a refusal of the lockstep object (an SDO abort, or a node's EDS without it) means. */
static const char *lockstep_hint(const char *why)
{
    return strstr(why, "0x2100")
               ? " (--lockstep needs rig-candrive's lockstep object 0x2100: a real drive runs in real "
                 "time)"
               : "";
}

/* The master's start-up, at the pace it asks for: boot-up, configuration, start, enable. */
static int start_master(can_backend_t *cb, plant_t *p)
{
    co_master_start(&cb->master);
    cb->clock_us = tick_monotonic_us();
    for (int64_t next = 0;;) {
        if (flush(cb, p) || wait_bus(cb, p, next, false)) return -1;
        if (cli_stopping()) {
            snprintf(p->err, sizeof p->err, "stopped during the CAN start-up");
            return -1;
        }
        int rc = advance(cb, &next);
        take_faults(cb, p);
        if (rc == 0) return 0;
        if (rc > 0) continue;
        const char *e = cb->master.error;
        snprintf(p->err, sizeof p->err, "%s%s", e, !strncmp(e, "configuration: ", 15) ? lockstep_hint(e) : "");
        return -1;
    }
}

/* What each node calls itself (0x1008, read by the master at start-up). */
static void print_device_names(const co_master_t *m)
{
    fprintf(stderr, "rig-plant: CAN device names (0x1008):");
    for (int i = 0; i < m->num_nodes; i++) {
        const char *name = m->node[i].device_name, *sep = i ? "," : "";
        if (name[0]) fprintf(stderr, "%s node %u \"%s\"", sep, m->node[i].id, name);
        else fprintf(stderr, "%s node %u (none)", sep, m->node[i].id);
    }
    fprintf(stderr, "\n");
}

/* Everything before the first tick; 0, or the exit status (plant_backend_t's open). */
static int can_start(can_backend_t *cb, plant_t *p)
{
    const model_t *m = p->model;
    char err[ERR_LEN];
    if (can_rig_load(&cb->can, &p->cfg.model, &p->cfg.doc, err) ||
        can_rig_check(&cb->can, p->cli.config_path, m->actuation, true, err)) {
        snprintf(p->err, sizeof p->err, "%s", err);
        return 2;
    }
    const char *iface = cli_extra(&p->cli, "--iface");
    if (!iface) iface = cb->can.interface;
    if (p->cli.lockstep) cb->can.sync_overflow = CAN_RIG_SYNC_OVERFLOW;
    can_bus_master_init(&cb->master, &cb->can, p->cfg.period_us, iface, &cb->tx);
    for (int j = 0; j < cb->can.num_joints; j++) cb->axis[j] = &cb->master.node[j];
    if (cb->can.num_gauges) cb->gauges = &cb->master.node[cb->can.num_joints];
    /* each node's EDS allows what the master will write and map: no frame goes out otherwise */
    if (can_bus_check_eds(&cb->master, &cb->can, err)) {
        err_set(p->err, "%s: %s%s", p->cli.config_path, err, p->cli.lockstep ? lockstep_hint(err) : "");
        return 2;
    }

    /* the budget first: nothing goes on a bus that cannot carry the cycle */
    const co_busload_t *load = &cb->master.load;
    double cycle_s = (double)p->cfg.period_us * 1e-6;
    fprintf(stderr,
            "rig-plant: CAN %s at %lld kbit/s, cycle %lld us: bus load %.2f %% worst case, %.2f %% nominal, "
            "%.1f frames/s (SYNC%s, %d RPDO, %d TPDO, %d heartbeats every %lld ms); per cycle %.2f frames, %.1f bits "
            "worst case, %.1f nominal; limit %.0f %%%s\n",
            iface, (long long)cb->can.bitrate / 1000, (long long)p->cfg.period_us, 100 * co_busload_worst(load),
            100 * co_busload_nominal(load), load->frames_per_s, cb->can.sync_overflow ? " with counter" : "",
            cb->can.num_joints, 2 * cb->can.num_joints + (cb->can.num_gauges + 3) / 4, can_rig_num_nodes(&cb->can),
            (long long)cb->can.heartbeat_ms, load->frames_per_s * cycle_s, load->bits_per_s_worst * cycle_s,
            load->bits_per_s_nominal * cycle_s, 100 * cb->can.bus_load_limit,
            p->cli.lockstep ? "; lockstep: a cycle per SYNC, as fast as the chain answers" : "");
    if (co_busload_check(load, cb->can.bus_load_limit, err)) {
        err_set(p->err, "%s: %s (can.bus_load_limit)", p->cli.config_path, err);
        return 2;
    }
    if (co_socket_open(&cb->sock, iface, err)) {
        snprintf(p->err, sizeof p->err, "%s", err);
        return 1;
    }
    cb->opened = true;
    if (start_master(cb, p)) return 1;
    fprintf(stderr, "rig-plant: CAN %s: %d node%s configured, operational, drives enabled\n", iface,
            cb->master.num_nodes, cb->master.num_nodes > 1 ? "s" : "");
    print_device_names(&cb->master);

    watchdog_init(&p->wd, p->cfg.plant.watchdog_us, p->cfg.period_us, m->nu, 1u << can_rig_command_mode(&cb->can));
    p->state.backend = RIG_STATE_T_BACKEND_CAN;
    p->mode = RIG_COMMAND_T_MODE_DISABLED;
    return 0;
}

static void *can_open(plant_t *p, int *status)
{
    can_backend_t *cb = calloc(1, sizeof *cb); /* zeroed: the cycle's histograms empty (timing_init) */
    if (!cb) {
        snprintf(p->err, sizeof p->err, "out of memory");
        *status = 1;
        return NULL;
    }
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
        if (j >= cb->can.num_joints) { /* a passive joint: no drive measures it */
            s->position[j] = s->velocity[j] = s->effort[j] = s->current[j] = s->applied[j] = NAN;
            continue;
        }
        const can_rig_joint_t *jt = &cb->can.joint[j];
        const co_master_node_t *ax = cb->axis[j];
        s->position[j] = can_rig_position_rad(jt, ax->position);
        s->velocity[j] = can_rig_velocity_rad(jt, ax->velocity);
        s->effort[j] = can_rig_torque_nm(jt, ax->torque);
        s->current[j] = NAN;
        s->applied[j] = cb->applied[j];
    }
    s->num_strain = cb->can.num_gauges;
    for (int i = 0; i < cb->can.num_gauges; i++) s->strain[i] = can_rig_strain(&cb->can, cb->gauges->input[i]);
    s->num_force = s->num_aux = 0;
    s->fault_node = cb->master.fault_node; /* both cleared by the reset */
    memcpy(s->fault_reason, cb->master.fault_reason, sizeof s->fault_reason);
    co_master_take_cycle(&cb->master);
    take_faults(cb, p);
    plant_publish(p);
    cb->published = true;
}

/* The RPDOs of cycle k: the watchdog's output for the tick that starts at t_k, zero unless the
 * command's mode is the drives' and no fault or e-stop holds. */
static void send_rpdos(can_backend_t *cb, plant_t *p)
{
    double value[MSG_MAX_JOINTS];
    int8_t mode = watchdog_output(&p->wd, plant_tick_us(p, p->k), value, &p->command_seq);
    if (!p->wd.have_command || p->wd.command.state_seq != p->k) cb->held_cycles++;
    take_faults(cb, p);
    bool on = mode == can_rig_command_mode(&cb->can) && !p->estop && !p->backend_fault;
    for (int j = 0; j < cb->can.num_joints; j++) {
        co_master_node_t *ax = cb->axis[j];
        const can_rig_joint_t *jt = &cb->can.joint[j];
        double v = on ? value[j] : 0;
        switch (jt->mode) {
        case CO_402_MODE_CST:
            ax->target_torque = can_rig_torque_permille(jt, v);
            cb->applied[j] = can_rig_torque_nm(jt, ax->target_torque);
            break;
        case CO_402_MODE_CSV:
            ax->target_velocity = can_rig_velocity_counts(jt, v);
            cb->applied[j] = can_rig_velocity_rad(jt, ax->target_velocity);
            break;
        default:
            /* CSP: "zero" is holding where the axis is */
            ax->target_position = on ? can_rig_position_counts(jt, v) : ax->position;
            cb->applied[j] = can_rig_position_rad(jt, ax->target_position);
        }
    }
    co_master_send_rpdos(&cb->master);
    p->mode = on ? mode : RIG_COMMAND_T_MODE_DISABLED;
    cb->rpdo_sent = true;
}

/* Level checks at the end of each cycle: heartbeats, drive states; the operator's reset. */
static void check_faults(can_backend_t *cb, plant_t *p)
{
    if (p->resets != cb->resets_seen) {
        cb->resets_seen = p->resets;
        co_master_clear_faults(&cb->master);
    }
    advance(cb, NULL);
    co_master_check(&cb->master);
    take_faults(cb, p);
}

/* SYNC k out, the cycle's clock started. */
static int send_sync(can_backend_t *cb, plant_t *p)
{
    co_master_sync(&cb->master);
    cb->published = cb->rpdo_sent = false;
    cb->tpdos_in_us = 0;
    int rc = flush(cb, p);
    cb->sync_out_us = tick_monotonic_us();
    return rc;
}

/* The RPDOs of cycle k are out: its steps timed, if it ran them all (the TPDOs came, the RPDOs
 * carry the answer to state k). */
static void time_cycle(can_backend_t *cb, const plant_t *p)
{
    int64_t rpdos_out = tick_monotonic_us(), published = p->published_mono_us[p->k % PLANT_LATENCY_RING];
    if (!cb->tpdos_in_us || !cb->published || !p->wd.have_command || p->wd.command.state_seq != p->k) return;
    timing_add(&cb->sync_to_tpdos, cb->tpdos_in_us - cb->sync_out_us);
    timing_add(&cb->tpdos_to_publish, published - cb->tpdos_in_us);
    timing_add(&cb->publish_to_command, p->arrival_mono_us - published);
    timing_add(&cb->command_to_rpdos, rpdos_out - p->arrival_mono_us);
    timing_add(&cb->sync_to_rpdos, rpdos_out - cb->sync_out_us);
}

static int can_run(can_backend_t *cb, plant_t *p)
{
    tick_t tick;
    plant_start_real_time(p, &tick);
    if (send_sync(cb, p)) return -1;
    for (;;) {
        for (int64_t left; (left = tick_deadline_us(&tick) - tick_monotonic_us()) > 0 && !cli_stopping();) {
            if (wait_bus(cb, p, left, true)) return -1;
            if (!cb->published && co_master_tpdos_in(&cb->master)) publish_state(cb, p);
            /* the answer to state k goes out at once; anything else waits for the end of the cycle */
            if (p->pending && plant_offer_command(p) && cb->published && !cb->rpdo_sent &&
                p->wd.command.state_seq == p->k) {
                send_rpdos(cb, p);
                if (flush(cb, p)) return -1;
                time_cycle(cb, p);
            }
        }
        if (cli_stopping()) break;
        timing_add(&p->lateness, tick_wait(&tick, &p->missed));
        if (!cb->published) publish_state(cb, p); /* a TPDO is late: the state says what came */
        check_faults(cb, p);
        if (!cb->rpdo_sent) send_rpdos(cb, p);
        if (plant_done(p)) break;
        p->k++; /* one tick per SYNC: the drives' clock */
        if (send_sync(cb, p)) return -1;
    }
    co_master_disable(&cb->master); /* leave the drives disabled */
    return 0;
}

/* Lockstep: reads the CAN frames that woke plant_lockstep_wait. */
static int on_can_readable(plant_t *p, void *backend) { return read_frames(backend, p) < 0 ? -1 : 0; }

/* Lockstep: waits for every TPDO of the SYNC just sent, up to can.tpdo_timeout_ms; with FAULT,
 * a timeout is FAULT_BUS naming the first node missing (the state then says what came). */
static int wait_tpdos(can_backend_t *cb, plant_t *p, bool fault)
{
    int64_t deadline = tick_monotonic_us() + cb->can.tpdo_timeout_ms * 1000;
    for (int64_t left;
         !co_master_tpdos_in(&cb->master) && (left = deadline - tick_monotonic_us()) > 0 && !cli_stopping();)
        if (wait_bus(cb, p, left, false)) return -1;
    if (fault && !cli_stopping()) co_master_tpdo_timeout(&cb->master, p->k);
    return 0;
}

static int can_run_lockstep(can_backend_t *cb, plant_t *p)
{
    p->start_mono_us = tick_monotonic_us();
    p->wall0_us = 0;                         /* the drives' time, as the sim's lockstep */
    if (wait_tpdos(cb, p, false)) return -1; /* the CiA 402 walk's last SYNC */
    for (;;) {
        if (send_sync(cb, p) || wait_tpdos(cb, p, true)) return -1;
        if (cli_stopping()) break;
        check_faults(cb, p); /* what the TPDOs said is in state k */
        publish_state(cb, p);
        int rc = plant_lockstep_wait(p, cb->sock.fd, on_can_readable, cb);
        if (rc < 0) return -1;
        if (rc == 0) break;
        if (read_frames(cb, p) < 0) return -1;
        check_faults(cb, p); /* and what came while the chain answered */
        send_rpdos(cb, p);
        if (flush(cb, p)) return -1;
        time_cycle(cb, p);
        if (plant_done(p)) break;
        p->k++;
    }
    co_master_disable(&cb->master);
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
    const co_master_t *m = &cb->master;
    uint32_t wrong, range, late;
    co_master_tpdo_counts(m, &wrong, &range, &late);
    fprintf(f,
            ",\"syncs\":%u,\"bus_load_worst\":%.6f,\"bus_load_nominal\":%.6f,\"frames_per_s\":%.3f,"
            "\"tpdo_late\":%u,\"tpdo_wrong_length\":%u,\"tpdo_out_of_range\":%u,\"emcy_malformed\":%u,"
            "\"nmt_malformed\":%u,\"not_for_master\":%u,\"emcys\":%u,\"bus_off_frames\":%u,\"enobufs\":%u,"
            "\"rx\":%u,\"tx\":%u,\"held_cycles\":%u,\"tpdo_timeouts\":%u,\"lockstep\":%s,\"fault_reason\":\"%s\"",
            m->sync.sent, co_busload_worst(&m->load), co_busload_nominal(&m->load), m->load.frames_per_s, late, wrong,
            range, m->emcy.malformed, m->nmt.malformed, m->not_for_master, m->emcys, m->bus_off_frames,
            cb->sock.enobufs, cb->sock.rx_frames, cb->sock.tx_frames, cb->held_cycles, m->tpdo_timeouts,
            p->cli.lockstep ? "true" : "false", m->fault_reason);
    const timing_named_t steps[] = { { "sync_to_tpdos", &cb->sync_to_tpdos },
                                     { "tpdos_to_publish", &cb->tpdos_to_publish },
                                     { "publish_to_command", &cb->publish_to_command },
                                     { "command_to_rpdos", &cb->command_to_rpdos },
                                     { "sync_to_rpdos", &cb->sync_to_rpdos } };
    timing_json_each(f, steps, sizeof steps / sizeof steps[0]);
}

static void can_close(void *backend, plant_t *p)
{
    can_backend_t *cb = backend;
    const co_master_t *m = &cb->master;
    if (cb->opened) {
        co_master_shutdown(&cb->master);
        co_socket_flush(&cb->sock, &cb->tx);
        uint32_t wrong, range, late;
        co_master_tpdo_counts(m, &wrong, &range, &late);
        fprintf(stderr,
                "rig-plant: CAN: %u SYNCs; malformed frames ignored: %u TPDO of a wrong length, %u TPDO out "
                "of range, %u EMCY, %u NMT; %u not for the master%s%s\n",
                m->sync.sent, wrong, range, m->emcy.malformed, m->nmt.malformed, m->not_for_master,
                m->fault_reason[0] ? "; last fault: " : "", m->fault_reason);
        co_socket_close(&cb->sock);
    }
    free(cb);
}

const plant_backend_t plant_backend_can = { "can", can_open, can_run_any, can_stats, can_close };
