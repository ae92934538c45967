/* rig-plant: the clock of the rig. Ticks at the rig's period, publishes RIG_STATE every tick,
 * and applies the RIG_COMMAND that answers it through the watchdog to the rig's model
 * (rig.model, lib/models/). External forces come from the scenario's profile (plant.scenario)
 * plus RIG_FORCE, each taking effect at its utime.
 *   real time: ticks paced by clock_nanosleep; a command switches the held input at the moment
 *              it arrives (the zero-order hold is piecewise within a tick);
 *   lockstep:  state k is published, the plant waits for the command computed from it, then
 *              integrates one tick: deterministic and faster than real time. */
#include <errno.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "bus.h"
#include "cli.h"
#include "measure.h"
#include "msg.h"
#include "rig_force_t.h"
#include "rig_operator_t.h"
#include "scenario.h"
#include "sim.h"
#include "tick.h"
#include "timing.h"
#include "watchdog.h"

#define LATENCY_RING 64
#define FORCE_QUEUE 16

typedef struct {
    rig_config_t cfg;
    cli_t cli;
    lcm_t *lcm;
    char ch_state[BUS_CHANNEL_LEN], ch_command[BUS_CHANNEL_LEN], ch_operator[BUS_CHANNEL_LEN],
         ch_force[BUS_CHANNEL_LEN];

    model_t *model;
    sim_t *sim;
    watchdog_t wd;
    int64_t k;                  /* seq of the newest state */
    int64_t wall0_us;           /* utime of tick 0 in real time; 0 in lockstep */
    int64_t start_mono_us;
    double u[MODEL_MAX_U];      /* actuator inputs held now, after saturation */
    int8_t mode;

    scenario_t scenario;        /* force profile, and the inputs of an open-loop run */
    bool open_loop;             /* --open-loop: actuators follow the scenario, no controller */
    pid_state_t drive[MODEL_MAX_U];     /* the drive's speed loop, for MODE_VELOCITY commands */
    bool drive_active;
    int64_t drive_last_us;
    double f_script[MODEL_MAX_F], f_bus[MODEL_MAX_F], f[MODEL_MAX_F];   /* f = script + bus */
    rig_force_t forces[FORCE_QUEUE];    /* RIG_FORCE waiting for their utime, oldest first */
    int num_forces;
    int64_t rejected_forces;
    int64_t command_seq;
    bool estop;

    bool pending;               /* a command arrived and waits to be applied */
    msg_command_t incoming;
    int64_t arrival_mono_us;

    msg_state_t state;
    uint8_t buf[MSG_MAX_BYTES];
    int buf_len;

    int64_t published_mono_us[LATENCY_RING];
    uint64_t digest;
    lcm_eventlog_t *record;     /* --record: every state published, lossless (lockstep) */
    bool record_failed;            /* FNV-1a of every state published: equal runs, equal digests */
    timing_hist_t lateness, command_latency;
    int64_t missed;
    char err[256];
} plant_t;

static void on_command(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    plant_t *p = user;
    if (msg_command_decode(&p->incoming, rbuf->data, (int)rbuf->data_size)) {
        p->wd.rejected++;
        p->wd.fault |= RIG_STATE_T_FAULT_COMMAND_INVALID;
        return;
    }
    p->pending = true;
    p->arrival_mono_us = tick_monotonic_us();
}

/* RIG_FORCE is rare (an operator, a scenario tool): typed decode, copied into a fixed queue. */
static void on_force(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    plant_t *p = user;
    rig_force_t msg;
    if (rig_force_t_decode(rbuf->data, 0, (int)rbuf->data_size, &msg) < 0) { p->rejected_forces++; return; }
    bool ok = p->num_forces < FORCE_QUEUE && msg.num_values <= MODEL_MAX_F;
    for (int i = 0; ok && i < msg.num_values; i++) {
        int found = 0;
        for (int j = 0; j < p->model->nf; j++) found |= !strcmp(msg.name[i], p->model->force_name[j]);
        ok = found && isfinite(msg.value[i]);
    }
    if (ok) {
        rig_force_t *slot = &p->forces[p->num_forces++];
        *slot = (rig_force_t){ .utime = msg.utime, .seq = msg.seq, .num_values = msg.num_values };
        static char names[FORCE_QUEUE][MODEL_MAX_F][32];
        static char *name_ptr[FORCE_QUEUE][MODEL_MAX_F];
        static double values[FORCE_QUEUE][MODEL_MAX_F];
        int q = (int)(slot - p->forces);
        for (int i = 0; i < msg.num_values; i++) {
            snprintf(names[q][i], sizeof names[q][i], "%s", msg.name[i]);
            name_ptr[q][i] = names[q][i];
            values[q][i] = msg.value[i];
        }
        slot->name = name_ptr[q];
        slot->value = values[q];
    } else {
        p->rejected_forces++;
    }
    rig_force_t_decode_cleanup(&msg);
}

/* The external forces from sim time T_US on: the scenario's profile plus the RIG_FORCE values
 * that have taken effect (each holds until replaced). */
static void update_forces(plant_t *p, int64_t t_us)
{
    const model_t *m = p->model;
    scenario_at(&p->scenario, m, t_us, NULL, p->f_script);
    int64_t now = p->wall0_us + t_us;
    while (p->num_forces > 0 && p->forces[0].utime <= now) {
        const rig_force_t *g = &p->forces[0];
        for (int i = 0; i < g->num_values; i++)
            for (int j = 0; j < m->nf; j++)
                if (!strcmp(g->name[i], m->force_name[j])) p->f_bus[j] = g->value[i];
        memmove(p->forces, p->forces + 1, sizeof p->forces[0] * (size_t)--p->num_forces);
    }
    for (int j = 0; j < m->nf; j++) p->f[j] = p->f_script[j] + p->f_bus[j];
}

static void on_operator(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    plant_t *p = user;
    rig_operator_t op;
    if (rig_operator_t_decode(rbuf->data, 0, (int)rbuf->data_size, &op) < 0) return;
    if (op.action == RIG_OPERATOR_T_ACTION_ESTOP) p->estop = true;
    if (op.action == RIG_OPERATOR_T_ACTION_RESET) p->estop = false;
    rig_operator_t_decode_cleanup(&op);
}

static int64_t sim_us(const plant_t *p, int64_t seq) { return seq * p->cfg.period_us; }

/* The drive's own speed loop, as a real drive in velocity mode runs it: VALUE holds joint speed
 * references on entry and actuator inputs on return. It runs on the simulated motor at each
 * decision (each tick, and when a command arrives within one), its integral over the time since
 * the last decision; it starts bumplessly from zero output. */
static void drive_speed_loop(plant_t *p, double *value)
{
    const model_t *m = p->model;
    model_output_t out;
    m->output(m, sim_state(p->sim), p->u, p->f, &out);
    int64_t now = (int64_t)llround(sim_time(p->sim) * 1e6);
    for (int j = 0; j < m->nu; j++) {
        double ratio = models_motor_ratio(&p->cfg.model, j);
        if (!p->drive_active) {
            pid_init(&p->drive[j], &p->cfg.plant.drive_speed);
            pid_reset(&p->drive[j], out.velocity[j] / ratio, 0);
        }
        value[j] = pid_step(&p->drive[j], p->drive_active ? now - p->drive_last_us : p->cfg.period_us, value[j] / ratio,
                            out.velocity[j] / ratio);
    }
    p->drive_active = true;
    p->drive_last_us = now;
    p->mode = m->actuation;
}

/* Decides the input held from sim time NOW_US on, for the tick that starts at TICK_US. */
static void decide_input(plant_t *p, int64_t tick_us)
{
    const model_t *m = p->model;
    double value[MSG_MAX_JOINTS];
    if (p->open_loop) {
        scenario_at(&p->scenario, m, tick_us, value, NULL);
        p->mode = m->actuation;
        p->command_seq = -1;
    } else {
        p->mode = watchdog_output(&p->wd, tick_us, value, &p->command_seq);
    }
    if (p->mode == RIG_COMMAND_T_MODE_VELOCITY) drive_speed_loop(p, value);
    else p->drive_active = false;
    if (p->estop || p->mode != m->actuation) {
        p->mode = RIG_COMMAND_T_MODE_DISABLED;
        for (int j = 0; j < m->nu; j++) value[j] = 0;
    }
    if (m->saturate) m->saturate(m, value, p->u);
    else memcpy(p->u, value, sizeof(double) * (size_t)m->nu);
}

static int advance(plant_t *p, int64_t t_us)
{
    double t = (double)t_us * 1e-6;
    if (t <= sim_time(p->sim)) return 0;
    return sim_advance(p->sim, t, p->u, p->f, p->err, sizeof p->err);
}

static void fill_state(plant_t *p)
{
    msg_state_t *s = &p->state;
    measure_state(s, p->model, sim_state(p->sim), p->u, p->f);
    s->utime = p->wall0_us + sim_us(p, p->k);
    s->seq = p->k;
    s->applied_mode = p->mode;
    s->command_seq = p->command_seq;
    s->fault = p->wd.fault | (p->estop ? RIG_STATE_T_FAULT_ESTOP : 0);
}

static void publish(plant_t *p)
{
    fill_state(p);
    watchdog_published(&p->wd, p->k);
    p->buf_len = msg_state_encode(&p->state, p->buf, sizeof p->buf);
    for (int i = 0; i < p->buf_len; i++) p->digest = (p->digest ^ p->buf[i]) * 0x100000001b3ull;   /* FNV-1a */
    p->published_mono_us[p->k % LATENCY_RING] = tick_monotonic_us();
    lcm_publish(p->lcm, p->ch_state, p->buf, p->buf_len);
    if (p->record) {   /* lockstep only: a file write may block, the lockstep loop can wait */
        lcm_eventlog_event_t ev = { .eventnum = p->k, .timestamp = p->state.utime,
                                    .channellen = (int32_t)strlen(p->ch_state), .datalen = p->buf_len,
                                    .channel = p->ch_state, .data = p->buf };
        if (lcm_eventlog_write_event(p->record, &ev)) p->record_failed = true;
    }
}

/* Offers the pending command; returns true if accepted. In real time the input switches at the
 * arrival time, so the tick is integrated piecewise. */
static bool take_command(plant_t *p, int64_t tick_us, bool realtime)
{
    p->pending = false;
    if (watchdog_offer(&p->wd, &p->incoming)) return false;
    int64_t seq = p->incoming.state_seq;
    if (p->k - seq < LATENCY_RING)
        timing_add(&p->command_latency, p->arrival_mono_us - p->published_mono_us[seq % LATENCY_RING]);
    if (realtime) {
        int64_t at = p->arrival_mono_us - p->start_mono_us;
        if (at > tick_us + p->cfg.period_us) at = tick_us + p->cfg.period_us;
        if (advance(p, at)) return false;
    }
    decide_input(p, tick_us);
    return true;
}

static bool done(const plant_t *p)
{
    return cli_stopping() ||
           (p->cfg.plant.duration_s > 0 && (double)sim_us(p, p->k) * 1e-6 >= p->cfg.plant.duration_s - 1e-9);
}

static int run_realtime(plant_t *p)
{
    tick_t tick;
    p->start_mono_us = tick_monotonic_us();
    p->wall0_us = tick_wall_us();
    tick_init(&tick, p->cfg.period_us, p->start_mono_us);
    tick.count = 1;
    publish(p);
    while (!done(p)) {
        int64_t tick_us = sim_us(p, p->k);
        for (int64_t left; (left = tick_deadline_us(&tick) - tick_monotonic_us()) > 0 && !cli_stopping();) {
            if (bus_handle(p->lcm, left) < 0) { snprintf(p->err, sizeof p->err, "LCM receive failed"); return -1; }
            if (p->pending) take_command(p, tick_us, true);
        }
        timing_add(&p->lateness, tick_wait(&tick, &p->missed));
        int64_t next = tick.count - 1;   /* skips ticks the process slept through */
        if (advance(p, sim_us(p, next))) return -1;
        p->k = next;
        decide_input(p, sim_us(p, p->k));
        update_forces(p, sim_us(p, p->k));
        publish(p);
    }
    return 0;
}

static int run_lockstep(plant_t *p)
{
    publish(p);
    while (p->open_loop && !done(p)) {   /* nothing to wait for: as fast as the model goes */
        decide_input(p, sim_us(p, p->k));
        if (advance(p, sim_us(p, p->k + 1))) return -1;
        p->k++;
        update_forces(p, sim_us(p, p->k));
        publish(p);
    }
    while (!done(p)) {
        bool answered = false;
        while (!answered && !cli_stopping()) {
            int rc = bus_handle(p->lcm, p->cfg.plant.lockstep_resend_us);
            if (rc < 0) { snprintf(p->err, sizeof p->err, "LCM receive failed"); return -1; }
            if (rc == 0) {   /* lost or not yet listening: say state k again */
                lcm_publish(p->lcm, p->ch_state, p->buf, p->buf_len);
                continue;
            }
            if (p->pending && take_command(p, sim_us(p, p->k), false))
                answered = p->wd.command.state_seq == p->k;
        }
        if (!answered) break;
        if (advance(p, sim_us(p, p->k + 1))) return -1;
        p->k++;
        update_forces(p, sim_us(p, p->k));
        publish(p);
    }
    return 0;
}

static void write_stats(const plant_t *p, const char *path)
{
    FILE *f = fopen(path, "w");
    if (!f) { fprintf(stderr, "rig-plant: cannot write --stats %s\n", path); return; }
    fprintf(f, "{\"process\":\"plant\",");
    timing_json(f, "lateness", &p->lateness);
    fputc(',', f);
    timing_json(f, "command_latency", &p->command_latency);
    fprintf(f, ",\"missed\":%lld,\"states\":%lld,\"rejected\":%lld,\"rhs_evals\":%ld,\"steps\":%ld,"
            "\"events\":%ld,\"rejected_forces\":%lld,\"state_digest\":\"%016llx\",\"sim_s\":%.6f}\n",
            (long long)p->missed, (long long)p->k + 1, (long long)p->wd.rejected, sim_rhs_evals(p->sim),
            sim_steps(p->sim), sim_events(p->sim), (long long)p->rejected_forces, (unsigned long long)p->digest,
            sim_time(p->sim));
    fclose(f);
}

int main(int argc, char **argv)
{
    static plant_t p;   /* large histograms: static, not on the stack */
    static const char *const extra[] = { "--stats=FILE", "--open-loop", "--record=FILE", NULL };
    const cli_spec_t spec = { "rig-plant", "Simulates the rig's model and publishes RIG_STATE each tick.", extra,
                              "  --stats FILE      write timing statistics as JSON at exit\n"
                              "  --open-loop       actuators follow the scenario's joint columns; no controller\n"
                              "  --record FILE     lockstep: write every state published to an LCM log (a\n"
                              "                    subscriber such as lcm-logger may drop some on a busy host)\n"
                              "                    (in lockstep the plant then runs as fast as it can)\n" };
    cli_parse(&p.cli, &spec, argc, argv, &p.cfg);
    p.open_loop = cli_extra(&p.cli, "--open-loop") != NULL;
    const char *record = cli_extra(&p.cli, "--record");
    if (record && !p.cli.lockstep) {
        fprintf(stderr, "rig-plant: --record %s: lockstep only (a file write would block the real-time loop)\n", record);
        return 2;
    }
    if (record && !(p.record = lcm_eventlog_create(record, "w"))) {
        fprintf(stderr, "rig-plant: --record %s: cannot create: %s\n", record, strerror(errno));
        return 1;
    }
    if (!(p.lcm = cli_connect(&p.cli, &spec))) return 1;
    bus_channel(p.ch_state, p.cfg.channel_prefix, "RIG_STATE");
    bus_channel(p.ch_command, p.cfg.channel_prefix, "RIG_COMMAND");
    bus_channel(p.ch_operator, p.cfg.channel_prefix, "RIG_OPERATOR");
    bus_channel(p.ch_force, p.cfg.channel_prefix, "RIG_FORCE");
    lcm_subscription_set_queue_capacity(lcm_subscribe(p.lcm, p.ch_command, on_command, &p), 1);
    lcm_subscribe(p.lcm, p.ch_operator, on_operator, &p);
    lcm_subscribe(p.lcm, p.ch_force, on_force, &p);

    cli_ready(&p.cli, &spec);
    p.model = &p.cfg.model.model;
    const model_t *m = p.model;
    char why[512];
    if (scenario_load(&p.scenario, p.cfg.plant.scenario, m, p.open_loop, why, sizeof why)) {
        fprintf(stderr, "rig-plant: plant.scenario: %s\n", why);
        return 2;
    }
    update_forces(&p, 0);
    p.sim = sim_create(p.model, m->x0, p.cfg.plant.rtol, p.cfg.plant.atol, p.err, sizeof p.err);
    if (!p.sim) { fprintf(stderr, "rig-plant: %s\n", p.err); return 1; }
    /* a drive with its own speed loop (plant.drive.speed) also takes speed commands */
    uint32_t modes = 1u << m->actuation;
    if (p.cfg.plant.drive_speed.kp > 0 && p.cfg.plant.drive_speed.limit > 0) modes |= 1u << RIG_COMMAND_T_MODE_VELOCITY;
    watchdog_init(&p.wd, p.cfg.plant.watchdog_us, p.cfg.period_us, m->nu, modes);
    timing_init(&p.lateness);
    timing_init(&p.command_latency);
    p.command_seq = -1;
    p.digest = 0xcbf29ce484222325ull;
    p.state.backend = RIG_STATE_T_BACKEND_SIM;
    p.state.num_joints = m->nq;
    for (int j = 0; j < m->nq; j++) snprintf(p.state.joint_name[j], MSG_NAME_LEN, "%s", m->joint_name[j]);

    int rc = p.cli.lockstep ? run_lockstep(&p) : run_realtime(&p);
    if (rc) fprintf(stderr, "rig-plant: %s\n", p.err);
    const char *stats = cli_extra(&p.cli, "--stats");
    if (stats) write_stats(&p, stats);
    fprintf(stderr, "rig-plant: %lld ticks (%lld of them slept through, not published), %lld commands refused\n",
            (long long)p.k + 1, (long long)p.missed, (long long)p.wd.rejected);
    if (p.record) {
        lcm_eventlog_destroy(p.record);
        if (p.record_failed) { fprintf(stderr, "rig-plant: --record: a write failed\n"); rc = -1; }
    }
    sim_destroy(p.sim);
    lcm_destroy(p.lcm);
    return rc ? 1 : 0;
}
