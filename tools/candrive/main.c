/* rig-candrive: the rig's virtual drive set on a CAN interface. One CiA 402 node per actuated
 * joint and, for rigs with strain gauges, the amplifier node (the rig file's can: section,
 * lib/rig/can_rig.h), in front of the rig's plant model: the same model library, parameters and
 * CVODE tolerances (lib/sim/sim.h) as the plant's sim backend, and in CSV the same drive speed loop
 * (lib/sim/drive_loop.h, gains plant.drive.speed). The SYNCs it receives pace the model.
 *
 * Each SYNC: first integrate the cycle that just ended, [t, t + period], with the inputs
 * decided at t from the targets the RPDOs brought during that cycle; then sample the TPDOs from
 * the model at t + period and send them. This is the sim backend's lockstep tick exactly:
 * state k (TPDOs of SYNC k) -> command k (RPDO in cycle k) -> integrate [t_k, t_k+1] with it ->
 * state k+1 (SYNC k+1). Through CAN the model therefore runs one period behind the bus, and
 * a command acts from t_k rather than from its arrival (~0.1-0.5 ms later) as in the sim's
 * real time; up to the drives' integer units a CAN step equals a lockstep sim step.
 *
 * Nothing here runs on the wall clock but the heartbeats and, in real time, the RPDO timeout and
 * the SYNC gap check: so when the master says lockstep (CAN_RIG_IDX_LOCKSTEP, by SDO) the
 * drives wait for the SYNC as long as it takes, count their RPDO timeout in SYNC periods and
 * their missed SYNCs by the SYNC counter, and a CAN step equals a lockstep sim step.
 *
 * The drives answer SDO, follow NMT, send heartbeats, gate their output by the CiA 402 state
 * machine (not Operation enabled: zero input), fault on an RPDO timeout (EMCY 0x8250), and
 * inject faults on request (--fault, --fault-input, see --help), on the drives' clock (SYNCs
 * times the period) so that in lockstep a fault lands on the same cycle in every run. Nothing
 * in the SYNC path allocates or prints. */
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <linux/can/error.h>
#include "core/outfile.h"
#include "rig/can_rig.h"
#include "canopen/co_socket.h"
#include "rig/cli.h"
#include "sim/drive_loop.h"
#include "rig/can_bus.h"
#include "sim/sim.h"
#include "core/tick.h"
#include "core/timing.h"

#define MAX_NODES (CAN_RIG_MAX_JOINTS + 1)
#define MAX_FAULTS 32
#define DELAY_QUEUE 256

typedef enum {
    F_HEARTBEAT_STOP,
    F_HEARTBEAT_START,
    F_EMCY,
    F_FAULT,
    F_TPDO_DELAY,
    F_TPDO_DROP,
    F_BUS_OFF
} fault_kind_t;
static const char *const fault_names[] = { "heartbeat-stop", "heartbeat-start", "emcy",   "fault",
                                           "tpdo-delay",     "tpdo-drop",       "bus-off" };

typedef struct {
    fault_kind_t kind;
    int64_t at_us, for_us; /* drives' clock since the first SYNC; for: 0 = for ever (heartbeat, delay) */
    int node;              /* index into nodes */
    uint16_t code;
    int64_t delay_us;
    int count;
    bool started, ended;
    int64_t started_sync; /* the SYNC (counted from 0) after which it started */
} fault_t;

typedef struct {
    int64_t release_us;
    struct can_frame frame;
} delayed_t;

static struct {
    rig_config_t cfg;
    cli_t cli;
    can_rig_t can;
    co_socket_t sock;
    co_txq_t tx;
    co_node_t node[MAX_NODES];            /* lib/canopen nodes: joints first, then the gauge amplifier */
    co_node_config_t node_cfg[MAX_NODES]; /* theirs: the rig file's, or their EDS's */
    int num_nodes;                        /* joints first, then the gauge node */
    model_t *model;
    sim_t *sim;
    drive_loop_t loop[CAN_RIG_MAX_JOINTS];
    double ratio[CAN_RIG_MAX_JOINTS];
    double u[MODEL_MAX_U], f[MODEL_MAX_F];
    bool synced;
    int64_t syncs;
    int fault_input; /* --fault-input: a FIFO of fault specs, -1 none */
    char input[256];
    size_t input_len;
    fault_t fault[MAX_FAULTS];
    int num_faults;
    int64_t delay_us[MAX_NODES];
    int drop_left[MAX_NODES];
    delayed_t delayed[DELAY_QUEUE];
    int num_delayed;
    uint32_t unknown_frames, tpdo_dropped, tpdo_delayed, error_frames_sent;
    bool bus_off_emulated;
    /* The SYNC's path (docs/timing.md), monotonic clock: woken with a SYNC waiting -> its TPDOs
     * written (the flush that follows; two SYNCs read at once, after a stall, are one sample), of which
     * the model's integration of the cycle. */
    int64_t sync_in_us; /* 0: no SYNC since the last flush */
    timing_hist_t sync_to_tpdos, integrate;
    char err[ERR_LEN];
} cd;

/* The index of node ID in cd.node (joints first, then the gauges), from the configuration. */
static int node_index(int id)
{
    for (int j = 0; j < cd.can.num_joints; j++)
        if (cd.can.joint[j].node == id) return j;
    return cd.can.num_gauges && cd.can.gauge_node == id ? cd.can.num_joints : -1;
}

/* KIND@SECONDS[:key=value,...], keys node, code, ms, count, for. */
static int parse_fault(const char *spec, fault_t *f)
{
    char kind[32];
    const char *at = strchr(spec, '@');
    if (!at || at - spec >= (int)sizeof kind) return -1;
    snprintf(kind, sizeof kind, "%.*s", (int)(at - spec), spec);
    int k = -1;
    for (int i = 0; i < (int)(sizeof fault_names / sizeof fault_names[0]); i++)
        if (!strcmp(kind, fault_names[i])) k = i;
    if (k < 0) return -1;
    *f = (fault_t){ .kind = (fault_kind_t)k,
                    .node = cd.num_nodes ? 0 : -1,
                    .count = 1,
                    .started_sync = -1,
                    .code = k == F_FAULT ? 0x2310 : 0x5000 }; /* over-current; device hardware */
    char *end;
    double t = strtod(at + 1, &end);
    if (end == at + 1 || t < 0) return -1;
    f->at_us = (int64_t)llround(t * 1e6);
    for (const char *p = *end == ':' ? end + 1 : end; *p;) {
        char key[16];
        const char *eq = strchr(p, '=');
        if (!eq || eq - p >= (int)sizeof key) return -1;
        snprintf(key, sizeof key, "%.*s", (int)(eq - p), p);
        double v = strtod(eq + 1, &end);
        if (end == eq + 1 || (*end && *end != ',')) return -1;
        if (!strcmp(key, "node")) {
            if ((f->node = node_index((int)v)) < 0) return -1;
        } else if (!strcmp(key, "code")) f->code = (uint16_t)v;
        else if (!strcmp(key, "ms")) f->delay_us = (int64_t)llround(v * 1000);
        else if (!strcmp(key, "count")) f->count = (int)v;
        else if (!strcmp(key, "for")) f->for_us = (int64_t)llround(v * 1e6);
        else return -1;
        p = *end ? end + 1 : end;
    }
    if (*end && *end != ',' && *end != ':') return -1;
    return 0;
}

/* The bus-off of a real controller arrives as an error frame; on vcan one can be sent by any
 * raw socket, and every socket that asked for CAN_ERR_BUSOFF receives it. */
static void send_bus_off(void)
{
    struct can_frame f = { .can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF, .len = CAN_ERR_DLC };
    if (co_socket_write(&cd.sock, &f) == 1) cd.error_frames_sent++;
}

/* A slot for one more fault: a new one while the table has room, then the first that is over
 * (started, and its for= ended or none given): an operator script may inject for hours. NULL
 * when all MAX_FAULTS are pending. The --stats list shows the table: the last faults. */
static fault_t *fault_slot(void)
{
    if (cd.num_faults < MAX_FAULTS) return &cd.fault[cd.num_faults++];
    for (int i = 0; i < MAX_FAULTS; i++)
        if (cd.fault[i].started && (cd.fault[i].for_us <= 0 || cd.fault[i].ended)) return &cd.fault[i];
    return NULL;
}

/* The drives' clock: SYNC periods since the first SYNC (wall time while no SYNC is missed). */
static int64_t drive_clock_us(void) { return cd.syncs > 0 ? (cd.syncs - 1) * cd.cfg.period_us : 0; }

static void run_faults(void)
{
    if (!cd.synced) return;
    int64_t t = drive_clock_us();
    for (int i = 0; i < cd.num_faults; i++) {
        fault_t *f = &cd.fault[i];
        co_node_t *n = f->node >= 0 ? &cd.node[f->node] : NULL;
        if (!f->started && t >= f->at_us) {
            f->started = true;
            f->started_sync = cd.syncs - 1;
            switch (f->kind) {
            case F_HEARTBEAT_STOP:
                if (n) n->hb.muted = true;
                break;
            case F_HEARTBEAT_START:
                if (n) n->hb.muted = false;
                break;
            case F_EMCY:
                if (n) co_emcy_producer_send(&n->emcy, f->code, NULL, &cd.tx);
                break;
            case F_FAULT:
                if (n) co_node_fault(n, f->code);
                break;
            case F_TPDO_DELAY: cd.delay_us[f->node] = f->delay_us; break;
            case F_TPDO_DROP: cd.drop_left[f->node] += f->count; break;
            case F_BUS_OFF: send_bus_off(); break;
            }
        }
        if (f->started && !f->ended && f->for_us > 0 && t >= f->at_us + f->for_us) {
            f->ended = true;
            if (f->kind == F_HEARTBEAT_STOP && n) n->hb.muted = false;
            if (f->kind == F_TPDO_DELAY) cd.delay_us[f->node] = 0;
        }
    }
}

/* The inputs held over the cycle that starts now, from the model state and the targets. */
static void decide_inputs(void)
{
    const model_t *m = cd.model;
    model_output_t out;
    m->output(m, sim_state(cd.sim), cd.u, cd.f, &out);
    int64_t now = (int64_t)llround(sim_time(cd.sim) * 1e6);
    double value[MODEL_MAX_U] = { 0 };
    for (int j = 0; j < cd.can.num_joints; j++) {
        co_node_t *n = &cd.node[j];
        const can_rig_joint_t *jt = &cd.can.joint[j];
        if (!co_402_drive_follows_targets(&n->drive)) {
            drive_loop_stop(&cd.loop[j]);
            continue;
        }
        double ref;
        switch (n->mode) {
        case CO_402_MODE_CST: value[j] = can_rig_torque_nm(jt, n->target_torque); continue;
        case CO_402_MODE_CSP:
            ref = jt->position_kp * (can_rig_position_rad(jt, n->target_position) - out.position[j]);
            break;
        default: ref = can_rig_velocity_rad(jt, n->target_velocity);
        }
        drive_loop_step(&cd.loop[j], 1, now, cd.cfg.period_us, &cd.ratio[j], &out.velocity[j], &ref, &value[j]);
    }
    if (m->saturate) m->saturate(m, value, cd.u);
    else memcpy(cd.u, value, sizeof(double) * (size_t)m->nu);
}

static void sample(void)
{
    const model_t *m = cd.model;
    model_output_t out;
    m->output(m, sim_state(cd.sim), cd.u, cd.f, &out);
    for (int j = 0; j < cd.can.num_joints; j++) {
        co_node_t *n = &cd.node[j];
        const can_rig_joint_t *jt = &cd.can.joint[j];
        n->position = can_rig_position_counts(jt, out.position[j]);
        n->velocity = can_rig_velocity_counts(jt, out.velocity[j]);
        n->torque = can_rig_torque_permille(jt, isfinite(out.effort[j]) ? out.effort[j] : 0);
    }
    if (cd.can.num_gauges) {
        co_node_t *g = &cd.node[cd.num_nodes - 1];
        for (int i = 0; i < cd.can.num_gauges && i < out.num_strain; i++)
            g->input[i] = can_rig_strain_counts(&cd.can, out.strain[i]);
    }
}

static void send_tpdos(int64_t now_us)
{
    for (int i = 0; i < cd.num_nodes; i++) {
        co_node_t *n = &cd.node[i];
        if (!co_node_operational(n)) continue;
        if (cd.drop_left[i] > 0) { /* the SYNC's TPDOs of this node never go out */
            cd.drop_left[i]--;
            cd.tpdo_dropped++;
            continue;
        }
        if (!cd.delay_us[i]) {
            co_node_send_tpdos(n, &cd.tx);
            continue;
        }
        co_txq_t later = { .count = 0 };
        co_node_send_tpdos(n, &later);
        for (unsigned f = 0; f < later.count && cd.num_delayed < DELAY_QUEUE; f++) {
            cd.delayed[cd.num_delayed++] = (delayed_t){ now_us + cd.delay_us[i], later.frame[f] };
            cd.tpdo_delayed++;
        }
    }
}

static int on_sync(int64_t now_us)
{
    if (cd.synced) {
        decide_inputs();
        double t_end = sim_time(cd.sim) + (double)cd.cfg.period_us * 1e-6;
        int64_t t0 = tick_monotonic_us();
        if (sim_advance(cd.sim, t_end, cd.u, cd.f, cd.err)) return -1;
        timing_add(&cd.integrate, tick_monotonic_us() - t0);
    } else {
        cd.synced = true;
    }
    cd.syncs++;
    sample();
    send_tpdos(now_us);
    return 0;
}

static void release_delayed(int64_t now_us)
{
    int kept = 0;
    for (int i = 0; i < cd.num_delayed; i++) {
        if (cd.delayed[i].release_us <= now_us)
            co_txq_push(&cd.tx, cd.delayed[i].frame.can_id, cd.delayed[i].frame.len, cd.delayed[i].frame.data);
        else cd.delayed[kept++] = cd.delayed[i];
    }
    cd.num_delayed = kept;
}

/* --fault-input: complete lines of fault specs, their time counted from now on the drives' clock.
 * Test equipment, not the SYNC path: a bad line is reported and skipped. */
static void read_fault_input(void)
{
    ssize_t got = read(cd.fault_input, cd.input + cd.input_len, sizeof cd.input - 1 - cd.input_len);
    if (got == 0 || (got < 0 && errno != EAGAIN && errno != EINTR)) { /* the writer is gone */
        close(cd.fault_input);
        cd.fault_input = -1;
        return;
    }
    if (got < 0) return;
    cd.input_len += (size_t)got;
    cd.input[cd.input_len] = 0;
    char *line = cd.input, *nl;
    while ((nl = strchr(line, '\n'))) {
        *nl = 0;
        fault_t spec, *slot = NULL;
        if (*line && !parse_fault(line, &spec) && (slot = fault_slot())) {
            spec.at_us += drive_clock_us();
            *slot = spec;
        } else if (*line) {
            fprintf(stderr, "rig-candrive: --fault-input: %s: not a fault spec (or %d faults pending), ignored\n", line,
                    MAX_FAULTS);
        }
        line = nl + 1;
    }
    cd.input_len = strlen(line);
    memmove(cd.input, line, cd.input_len + 1);
    if (cd.input_len == sizeof cd.input - 1) cd.input_len = 0; /* a line too long: dropped */
}

/* 0, or -1 after saying on stderr why the file is not whole. */
static int write_stats(const char *path)
{
    char err[ERR_LEN];
    FILE *f = outfile_open(path, err);
    if (!f) {
        fprintf(stderr, "rig-candrive: --stats %s\n", err);
        return -1;
    }
    fprintf(f,
            "{\"process\":\"candrive\",\"syncs\":%lld,\"rx\":%u,\"tx\":%u,\"enobufs\":%u,\"unknown_frames\":%u,"
            "\"tpdo_dropped\":%u,\"tpdo_delayed\":%u,\"error_frames_sent\":%u",
            (long long)cd.syncs, cd.sock.rx_frames, cd.sock.tx_frames, cd.sock.enobufs, cd.unknown_frames,
            cd.tpdo_dropped, cd.tpdo_delayed, cd.error_frames_sent);
    const timing_named_t hists[] = { { "sync_to_tpdos", &cd.sync_to_tpdos }, { "integrate", &cd.integrate } };
    timing_json_each(f, hists, sizeof hists / sizeof hists[0]);
    fprintf(f, ",\"nodes\":[");
    for (int i = 0; i < cd.num_nodes; i++) {
        const co_node_t *n = &cd.node[i];
        fprintf(f,
                "%s{\"node\":%u,\"sync_received\":%u,\"sync_missed\":%u,\"sync_counter_missed\":%u,"
                "\"lockstep\":%u,\"sync_malformed\":%u,"
                "\"rpdo_received\":%u,\"rpdo_wrong_length\":%u,\"rpdo_out_of_range\":%u,\"rpdo_timeouts\":%u,"
                "\"sdo_requests\":%u,\"sdo_aborts\":%u,\"sdo_malformed\":%u,\"nmt_malformed\":%u,\"emcy_sent\":%u,"
                "\"state\":\"%s\"}",
                i ? "," : "", n->cfg.id, n->sync.received, co_node_sync_missed(n), n->sync_counter_missed,
                n->sync_clock, n->sync.malformed, n->rpdo.received, n->rpdo.wrong_length, n->rpdo.out_of_range,
                n->rpdo.timeouts, n->sdo.requests, n->sdo.aborts, n->sdo.malformed, n->nmt.malformed, n->emcy.sent,
                co_node_is_drive(n) ? co_402_state_name(n->drive.state) : "gauges");
    }
    fprintf(f, "],\"faults\":[");
    for (int i = 0; i < cd.num_faults; i++)
        fprintf(f, "%s{\"kind\":\"%s\",\"node\":%u,\"started_sync\":%lld}", i ? "," : "", fault_names[cd.fault[i].kind],
                cd.fault[i].node >= 0 ? cd.node[cd.fault[i].node].cfg.id : 0, (long long)cd.fault[i].started_sync);
    fprintf(f, "]}\n");
    if (outfile_close(f, path, err)) {
        fprintf(stderr, "rig-candrive: --stats %s\n", err);
        return -1;
    }
    return 0;
}

static const char *const extra_options[] = { "--iface=NAME",       "--eds=FILE",   "--fault=SPEC",
                                             "--fault-input=FILE", "--stats=FILE", NULL };
static const cli_spec_t spec = {
    "rig-candrive", "The rig's virtual CiA 402 drives (and strain-gauge amplifier) on a CAN interface.", extra_options,
    "  --iface NAME      CAN interface (default can.interface)\n"
    "  --eds FILE        every drive's CiA 306 EDS or DCF (default can.joint.NAME.eds; the\n"
    "                    amplifier's is can.gauges.eds): the drive takes its values after reset\n"
    "                    communication from it, and refuses to start unless its dictionary is the\n"
    "                    file's, entry by entry\n"
    "  --fault SPEC      inject a fault, KIND@SECONDS[:key=value,...], SECONDS after the first\n"
    "                    SYNC on the drives' clock (SYNCs x period: wall time while no SYNC is\n"
    "                    missed, the rig's time in lockstep); repeatable. KIND: heartbeat-stop\n"
    "                    (for=S resumes), heartbeat-start, emcy (code=), fault (to Fault with\n"
    "                    an EMCY, code=), tpdo-delay (ms= of wall time, for=), tpdo-drop (count=\n"
    "                    SYNCs), bus-off (an error frame CAN_ERR_BUSOFF); node=ID (default the\n"
    "                    first joint's)\n"
    "  --fault-input FILE  more SPECs, one a line, from FILE (a FIFO) while running; their\n"
    "                    SECONDS count from when the line is read (an operator's script)\n"
    "  --stats FILE      write the nodes' counters as JSON at exit\n"
};

/* The --fault options into cd.fault; -1 with ERR naming the first that is not a fault of the rig. */
static int take_fault_options(char err[ERR_LEN])
{
    for (int i = 0; i < cd.cli.num_extra; i++) {
        if (strcmp(cd.cli.extra_name[i], "--fault")) continue;
        if (cd.num_faults == MAX_FAULTS || parse_fault(cd.cli.extra_value[i], &cd.fault[cd.num_faults]))
            return err_set(err,
                           "--fault %s: expected KIND@SECONDS[:node=ID,code=N,ms=N,count=N,for=S] "
                           "with a KIND of heartbeat-stop, emcy, fault, tpdo-delay, tpdo-drop, bus-off and a node of "
                           "the rig (at most %d faults)",
                           cd.cli.extra_value[i], MAX_FAULTS);
        cd.num_faults++;
    }
    return 0;
}

/* Each node's configuration: the rig file's, or built from the node's EDS (--eds, can.joint.NAME.eds,
 * can.gauges.eds), which its dictionary must then match. -1 with ERR. */
static int node_configs(char err[ERR_LEN])
{
    const char *eds = cli_extra(&cd.cli, "--eds");
    for (int i = 0; i < cd.num_nodes; i++) {
        bool gauges = i == cd.can.num_joints;
        const can_rig_joint_t *jt = gauges ? NULL : &cd.can.joint[i];
        cd.node_cfg[i] = can_bus_node_config(&cd.can, jt, cd.cfg.period_us);
        char key[64];
        const char *path = gauges ? cd.can.gauge_eds : eds ? eds : jt->eds;
        if (gauges) snprintf(key, sizeof key, "can.gauges.eds");
        else if (eds) snprintf(key, sizeof key, "--eds");
        else snprintf(key, sizeof key, "can.joint.%s.eds", jt->name);
        if (path[0] && can_bus_node_from_eds(&cd.node_cfg[i], path, key, err)) return -1;
    }
    return 0;
}

/* The command line and the rig's can: section: the drives' speed loops, the nodes, the faults to
 * inject, the --fault-input FIFO opened. -1 with ERR (bad usage or configuration: exit 2). */
static int take_options(int argc, char **argv, char err[ERR_LEN])
{
    cli_parse(&cd.cli, &spec, argc, argv, &cd.cfg);
    if (cd.cli.lockstep)
        return err_set(err,
                       "--lockstep: the drives follow the master's SYNC; rig-plant --backend can "
                       "--lockstep tells them so by SDO (0x%04X)",
                       CAN_RIG_IDX_LOCKSTEP);
    cd.model = &cd.cfg.model.model;
    if (can_rig_load(&cd.can, &cd.cfg.model, &cd.cfg.doc, err) ||
        can_rig_check(&cd.can, cd.cli.config_path, cd.model->actuation,
                      drive_loop_configured(&cd.cfg.plant.drive_speed), err))
        return -1;
    for (int j = 0; j < cd.can.num_joints; j++) {
        drive_loop_init(&cd.loop[j], &cd.cfg.plant.drive_speed);
        cd.ratio[j] = models_motor_ratio(&cd.cfg.model, j);
    }
    cd.num_nodes = cd.can.num_joints + (cd.can.num_gauges > 0);
    if (node_configs(err)) return -1;
    if (take_fault_options(err)) return -1;
    cd.fault_input = -1;
    const char *input = cli_extra(&cd.cli, "--fault-input");
    if (input && (cd.fault_input = open(input, O_RDONLY | O_NONBLOCK)) < 0)
        return err_set(err, "--fault-input %s: %s", input, strerror(errno));
    return 0;
}

#define CANDRIVE_RT_PRIORITY (CLI_RT_PRIORITY - 10)

/* The socket on IFACE, the model at its initial state, the nodes initialised and their first
 * TPDO values sampled; says it is ready. -1 with ERR. */
static int open_drives(const char *iface, char err[ERR_LEN])
{
    cli_catch_signals();
    /* below the master and the controller (CLI_RT_PRIORITY): the drives stand for hardware of
     * their own, and one of their model's integration steps (up to a few ms on a stiff model)
     * must not hold the SYNC master or the controller off a CPU */
    if (cd.cli.realtime && tick_request_realtime(CANDRIVE_RT_PRIORITY, err))
        fprintf(stderr, "rig-candrive: --rt: %s\n", err);
    if (co_socket_open(&cd.sock, iface, err)) return -1;
    cd.sim = sim_create(cd.model, cd.model->x0, cd.cfg.plant.rtol, cd.cfg.plant.atol, err);
    if (!cd.sim) return -1;
    for (int i = 0; i < cd.num_nodes; i++) co_node_init(&cd.node[i], &cd.node_cfg[i], &cd.tx);
    sample();
    fprintf(stderr, "rig-candrive: ready on %s: %d node%s (", iface, cd.num_nodes, cd.num_nodes > 1 ? "s" : "");
    for (int i = 0; i < cd.num_nodes; i++)
        fprintf(stderr, "%s%u %s", i ? ", " : "", cd.node[i].cfg.id,
                co_node_is_drive(&cd.node[i]) ? co_402_mode_name(cd.node[i].cfg.mode) : "strain gauges");
    fprintf(stderr, ")\n");
    return 0;
}

/* Waits for a frame, the fault FIFO or the wall timers: the heartbeats and, in real time, the
 * RPDO timeout need no finer than 1 ms; in lockstep only the heartbeats (a slow host's CPU is
 * better left to the chain). -1 with cd.err. */
static int wait_bus(struct pollfd pfd[2])
{
    bool lockstep = true;
    for (int i = 0; i < cd.num_nodes; i++) lockstep &= cd.node[i].sync_clock != 0;
    struct timespec ts = { 0, lockstep ? 10000000 : 1000000 };
    pfd[1].fd = cd.fault_input; /* negative: not polled */
    if (ppoll(pfd, 2, &ts, NULL) < 0 && errno != EINTR) return err_set(cd.err, "poll: %s", strerror(errno));
    return 0;
}

/* Every frame waiting, to the nodes; a SYNC steps the model. -1 with cd.err. */
static int receive_frames(int64_t now_us)
{
    int rc = 0, got;
    struct can_frame f;
    while (rc == 0 && (got = co_socket_read(&cd.sock, &f)) == 1) {
        if (f.can_id & CAN_ERR_FLAG) continue; /* our own bus-off, or the controller's */
        int rx = 0;
        for (int i = 0; i < cd.num_nodes; i++) rx |= co_node_receive(&cd.node[i], &f);
        if (!(rx & CO_NODE_RX_USED)) cd.unknown_frames++;
        if (rx & CO_NODE_RX_SYNC) {
            for (int i = 0; i < cd.num_nodes; i++) co_node_sync(&cd.node[i]); /* RPDO timeout, controlword */
            cd.sync_in_us = now_us;
            rc = on_sync(now_us);
            run_faults(); /* on the SYNC it is due */
        }
    }
    if (got < 0) rc = err_set(cd.err, "CAN read: %s", strerror(errno));
    return rc;
}

/* Until a signal or a failure (-1 with cd.err): what the nodes queued goes out, then the frames
 * that came in, the nodes' wall timers, the faults due and the delayed TPDOs released. */
static int serve(void)
{
    int rc = 0;
    int64_t last = tick_monotonic_us();
    struct pollfd pfd[2] = { { .fd = cd.sock.fd, .events = POLLIN }, { .fd = -1, .events = POLLIN } };
    while (!cli_stopping() && rc == 0) {
        if (co_socket_flush(&cd.sock, &cd.tx) < 0) return err_set(cd.err, "CAN write: %s", strerror(errno));
        if (cd.sync_in_us) timing_add(&cd.sync_to_tpdos, tick_monotonic_us() - cd.sync_in_us);
        cd.sync_in_us = 0;
        if (wait_bus(pfd)) return -1;
        if (pfd[1].revents & (POLLIN | POLLHUP)) read_fault_input();
        int64_t now = tick_monotonic_us(), dt = now - last;
        last = now;
        for (int i = 0; i < cd.num_nodes; i++) co_node_process(&cd.node[i], dt, NULL);
        rc = receive_frames(now);
        run_faults();
        release_delayed(now);
    }
    return rc;
}

/* The end: the failure said, the --stats written, the counts said. */
static int finish(int rc)
{
    if (rc) fprintf(stderr, "rig-candrive: %s\n", cd.err);
    const char *stats = cli_extra(&cd.cli, "--stats");
    if (stats && write_stats(stats)) rc = 1;
    fprintf(stderr, "rig-candrive: %lld SYNCs; %u frames received, %u sent, %u not for any node\n", (long long)cd.syncs,
            cd.sock.rx_frames, cd.sock.tx_frames, cd.unknown_frames);
    sim_destroy(cd.sim);
    co_socket_close(&cd.sock);
    return rc ? 1 : 0;
}

int main(int argc, char **argv)
{
    char err[ERR_LEN];
    if (take_options(argc, argv, err)) {
        fprintf(stderr, "rig-candrive: %s\n", err);
        return 2;
    }
    const char *iface = cli_extra(&cd.cli, "--iface");
    if (open_drives(iface ? iface : cd.can.interface, err)) {
        fprintf(stderr, "rig-candrive: %s\n", err);
        return 1;
    }
    return finish(serve());
}
