/* rig-controller: runs the rig's loops once per RIG_STATE and answers it with one RIG_COMMAND
 * (sense -> compute -> actuate on one path, like libfranka). A wait timeout serves only as the
 * stale-state watchdog and keeps RIG_STATUS going when the plant is silent.
 *
 * --shadow (scripts/replay.sh): the same loop on a replayed log, answering on shadow channels
 * (PREFIX SHADOW_RIG_COMMAND, PREFIX SHADOW_RIG_STATUS) so that it can never drive a plant. The
 * only other differences: a deep state queue (a log player does not wait for us), and the
 * stale-state watchdog on the states' clock instead of the wall clock. docs/replay.md */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "core/bus.h"
#include "laws/law.h"
#include "rig/cli.h"
#include "modes.h"
#include "core/msg.h"
#include "rig_operator_t.h"
#include "probe_intake.h"
#include "rig_probe_target_t.h"
#include "rig_status_t.h"
#include "targets.h"
#include "core/tick.h"
#include "core/timing.h"

#define LOCKSTEP_POLL_US 1000     /* how often a lockstep wait for a target checks its timeout */
#define CONTROLLER_MAX_LAWS 4
#define AT_REST 1e-3              /* |joint rate| below which a law may be switched while enabled */
#define SHADOW_PREFIX "SHADOW_"   /* shadow mode: PREFIX SHADOW_RIG_COMMAND, PREFIX SHADOW_RIG_STATUS */
#define SHADOW_STATE_QUEUE 1000   /* shadow mode: states LCM may queue for us (1 s at 1 kHz) */

typedef struct {
    rig_config_t cfg;
    cli_t cli;
    lcm_t *lcm;
    char ch_state[BUS_CHANNEL_LEN], ch_command[BUS_CHANNEL_LEN], ch_target[BUS_CHANNEL_LEN],
         ch_probe[BUS_CHANNEL_LEN],
         ch_operator[BUS_CHANNEL_LEN], ch_status[BUS_CHANNEL_LEN];

    modes_t modes;
    law_t laws[CONTROLLER_MAX_LAWS];   /* controller.law first, then controller.laws */
    int num_laws;
    law_t *law;                   /* the one in effect */
    targets_t targets;
    double hold_position[MSG_MAX_JOINTS];   /* reference while no target is in effect */

    bool state_pending;
    msg_state_t state;
    int64_t wake_mono_us, wake_wall_us, last_state_mono_us;
    int64_t last_seq, last_utime;
    int32_t last_plant_fault;
    bool have_state;

    msg_command_t command;
    uint8_t buf[MSG_MAX_BYTES];
    int buf_len;
    int64_t next_status_utime, status_seq;
    uint8_t status_buf[2048];
    int64_t waiting_since_us;     /* lockstep: waiting for a promised target since (monotonic) */

    probe_intake_t probe;         /* RIG_PROBE_TARGET: checked, the newest kept */
    link_key_t link_key;          /* link.auth_key, in authenticated mode */
    int64_t rejected_state, rejected_target, rejected_operator, missed_states, missed_deadlines;
    timing_hist_t lateness, compute;
    char err[256];
} controller_t;

static void on_state(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    controller_t *c = user;
    c->wake_mono_us = tick_monotonic_us();
    c->wake_wall_us = tick_wall_us();
    c->last_state_mono_us = c->wake_mono_us;   /* the plant is alive, even if we wait to answer */
    if (msg_state_decode(&c->state, rbuf->data, (int)rbuf->data_size)) {
        c->rejected_state++;
        return;
    }
    c->state_pending = true;
}

static void on_target(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    controller_t *c = user;
    msg_joint_target_t t;
    if (msg_joint_target_decode(&t, rbuf->data, (int)rbuf->data_size) || !targets_offer(&c->targets, &t))
        c->rejected_target++;
}

/* RIG_PROBE_TARGET: a fixed-size message (lcm-gen's decoder allocates nothing for it). */
static void on_probe_target(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    controller_t *c = user;
    rig_probe_target_t m;
    if (rig_probe_target_t_decode(rbuf->data, 0, (int)rbuf->data_size, &m) < 0) {
        c->probe.count[PROBE_INVALID]++;
        return;
    }
    probe_intake_offer(&c->probe, &m, c->have_state ? c->last_utime : -1);
}

static void enable(controller_t *c)
{
    if (!c->have_state || !modes_handle(&c->modes, MODES_ENABLE, 0)) {
        c->rejected_operator++;
        return;
    }
    /* bumpless: hold where the axes are, loops start from zero output */
    targets_forget_due(&c->targets, c->state.utime);
    law_enable(c->law, &c->state, c->hold_position);
}

/* Switches to another of the rig's laws (controller.laws), only while disabled or at rest, and
 * bumplessly: enabled, the new law starts from the state as an enable would. */
static void select_law(controller_t *c, const char *name)
{
    law_t *next = NULL;
    for (int i = 0; i < c->num_laws; i++)
        if (!strcmp(c->laws[i].name, name)) next = &c->laws[i];
    bool rest = c->have_state;
    for (int j = 0; rest && j < c->state.num_joints; j++) rest = fabs(c->state.velocity[j]) < AT_REST;
    bool enabled = modes_enabled(&c->modes);
    if (!next || (enabled && !rest) || c->modes.mode == RIG_STATUS_T_MODE_FAULT || c->modes.mode == RIG_STATUS_T_MODE_ESTOP) {
        c->rejected_operator++;
        return;
    }
    c->law = next;
    if (enabled) {
        targets_forget_due(&c->targets, c->state.utime);
        law_enable(c->law, &c->state, c->hold_position);
    }
}

static void on_operator(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    controller_t *c = user;
    rig_operator_t op;
    if (rig_operator_t_decode(rbuf->data, 0, (int)rbuf->data_size, &op) < 0) {
        c->rejected_operator++;
        return;
    }
    switch (op.action) {
    case RIG_OPERATOR_T_ACTION_ENABLE: enable(c); break;
    case RIG_OPERATOR_T_ACTION_DISABLE: modes_handle(&c->modes, MODES_DISABLE, 0); break;
    case RIG_OPERATOR_T_ACTION_ESTOP: modes_handle(&c->modes, MODES_ESTOP, 0); break;
    case RIG_OPERATOR_T_ACTION_RESET: modes_handle(&c->modes, MODES_RESET, 0); break;
    case RIG_OPERATOR_T_ACTION_SELECT_LAW: select_law(c, op.law); break;
    default: c->rejected_operator++;
    }
    rig_operator_t_decode_cleanup(&op);
}

static void publish_status(controller_t *c)
{
    timing_summary_t l = timing_summary(&c->lateness), k = timing_summary(&c->compute);
    rig_status_t s = {
        .utime = c->last_utime, .seq = c->status_seq++, .mode = c->modes.mode, .law = (char *)c->law->name,
        .fault = c->modes.fault, .last_state_seq = c->last_seq,
        .rejected_state = c->rejected_state,
        .rejected_target = c->rejected_target + c->probe.count[PROBE_INVALID] + c->probe.count[PROBE_OUT_OF_ORDER] +
                           c->probe.count[PROBE_UNSIGNED] + c->probe.count[PROBE_FORGED] + c->probe.count[PROBE_REPLAYED],
        .probe_accepted = c->probe.count[PROBE_ACCEPTED], .probe_unsigned = c->probe.count[PROBE_UNSIGNED],
        .probe_forged = c->probe.count[PROBE_FORGED], .probe_replayed = c->probe.count[PROBE_REPLAYED],
        .rejected_operator = c->rejected_operator, .missed_states = c->missed_states,
        .lateness = { l.count, (int32_t)l.p50, (int32_t)l.p99, (int32_t)l.p999, (int32_t)l.max },
        .compute = { k.count, (int32_t)k.p50, (int32_t)k.p99, (int32_t)k.p999, (int32_t)k.max },
        .missed_deadlines = c->missed_deadlines,
        .num_values = c->law->num_values, .value_name = (char **)c->law->value_name, .value = c->law->value,
    };
    /* encode into our own buffer: the generated _publish allocates one per call */
    int n = rig_status_t_encode(c->status_buf, 0, sizeof c->status_buf, &s);
    if (n > 0) lcm_publish(c->lcm, c->ch_status, c->status_buf, n);
}

static bool state_valid(const controller_t *c, const msg_state_t *s)
{
    if (s->num_joints != c->law->nq) return false;
    for (int j = 0; j < s->num_joints; j++)
        if (!isfinite(s->position[j]) || !isfinite(s->velocity[j])) return false;
    return true;
}

/* The plant faults the controller reacts to; a stale command (the plant waiting for us at
 * start-up) is not one of them. The plant's e-stop counts when it starts: states published
 * before the plant saw a reset still carry it, and must not e-stop a controller just reset. */
static void watch_plant(controller_t *c, int32_t plant_fault)
{
    bool estop_began = plant_fault & ~c->last_plant_fault & RIG_STATE_T_FAULT_ESTOP;
    c->last_plant_fault = plant_fault;
    if (estop_began) modes_handle(&c->modes, MODES_ESTOP, 0);
    else if (modes_enabled(&c->modes) &&
             plant_fault & (RIG_STATE_T_FAULT_COMMAND_INVALID | RIG_STATE_T_FAULT_STALE_CONTROLLER |
                            RIG_STATE_T_FAULT_DRIVE | RIG_STATE_T_FAULT_BUS | RIG_STATE_T_FAULT_LIMIT))
        modes_handle(&c->modes, MODES_FAULT, RIG_STATUS_T_FAULT_PLANT);
}

static void step(controller_t *c)
{
    msg_state_t *s = &c->state;
    c->state_pending = false;
    if (c->have_state && s->seq == c->last_seq) {   /* lockstep resend: answer again, same bytes */
        lcm_publish(c->lcm, c->ch_command, c->buf, c->buf_len);
        return;
    }
    if (!state_valid(c, s)) {
        c->rejected_state++;
        modes_handle(&c->modes, MODES_FAULT, RIG_STATUS_T_FAULT_STATE_INVALID);
        return;
    }
    if (c->have_state && s->seq > c->last_seq + 1) c->missed_states += s->seq - c->last_seq - 1;
    int64_t dt_us = c->have_state && s->utime > c->last_utime ? s->utime - c->last_utime : c->cfg.period_us;
    bool first = !c->have_state;
    c->have_state = true;
    c->last_seq = s->seq;
    c->last_utime = s->utime;
    if (first && c->cfg.controller.start_enabled) enable(c);
    watch_plant(c, s->fault);

    const msg_joint_target_t *t = targets_at(&c->targets, s->utime);
    c->command.mode = RIG_COMMAND_T_MODE_DISABLED;
    for (int j = 0; j < c->law->nu; j++) c->command.value[j] = 0;
    if (modes_enabled(&c->modes)) {
        double q_ref[MSG_MAX_JOINTS], qd_ref[MSG_MAX_JOINTS], qdd_ref[MSG_MAX_JOINTS];
        for (int j = 0; j < c->law->nq; j++) {
            q_ref[j] = t ? t->position[j] : c->hold_position[j];
            qd_ref[j] = t ? t->velocity[j] : NAN;
            qdd_ref[j] = t ? t->acceleration[j] : NAN;
        }
        c->command.mode = c->law->mode;
        c->law->probe_target = probe_intake_at(&c->probe, s->utime);
        if (law_step(c->law, dt_us, s, q_ref, qd_ref, qdd_ref, c->command.value)) {
            modes_handle(&c->modes, MODES_FAULT, RIG_STATUS_T_FAULT_STATE_INVALID);   /* zero below */
            c->command.mode = RIG_COMMAND_T_MODE_DISABLED;
            for (int j = 0; j < c->law->nu; j++) c->command.value[j] = 0;
        }
    }
    c->command.utime = s->utime;
    c->command.state_seq = s->seq;
    c->buf_len = msg_command_encode(&c->command, c->buf, sizeof c->buf);
    lcm_publish(c->lcm, c->ch_command, c->buf, c->buf_len);
    c->command.seq++;

    int64_t compute_us = tick_monotonic_us() - c->wake_mono_us;
    timing_add(&c->compute, compute_us);
    if (!c->cli.lockstep) {   /* lockstep utime is sim time: lateness has no meaning there */
        int64_t late = c->wake_wall_us - s->utime;
        timing_add(&c->lateness, late);
        if (late + compute_us > c->cfg.period_us) c->missed_deadlines++;
    }
    if (s->utime >= c->next_status_utime) {
        publish_status(c);
        c->next_status_utime = s->utime - s->utime % c->cfg.controller.status_period_us +
                               c->cfg.controller.status_period_us;
    }
}

/* In lockstep a state is answered only once the target stream has delivered what it promised
 * for that time (or after a wall-clock timeout: the teleop died or a datagram was lost). In
 * real time nothing waits: a late target simply takes effect late. */
static bool ready(controller_t *c)
{
    if (!c->cli.lockstep || (targets_ready(&c->targets, c->state.utime) && probe_intake_ready(&c->probe, c->state.utime)) ||
        (c->have_state && c->state.seq == c->last_seq)) {
        c->waiting_since_us = 0;
        return true;
    }
    int64_t now = tick_monotonic_us();
    if (!c->waiting_since_us) c->waiting_since_us = now;
    if (now - c->waiting_since_us < c->cfg.controller.lockstep_wait_us) return false;
    targets_give_up(&c->targets);
    probe_intake_give_up(&c->probe);
    c->rejected_target++;   /* counted as a target that never came */
    c->waiting_since_us = 0;
    return true;
}

/* Shadow mode: the stale-state watchdog on the states' own clock. The live one counts wall time
 * since the last state, which a replay does not reproduce (the player may stall, or play faster);
 * what the live controller saw as silence is a gap between two states' ticks. */
static void shadow_watchdog(controller_t *c, int64_t timeout_us)
{
    const msg_state_t *s = &c->state;
    if (c->have_state && s->seq != c->last_seq && s->utime - c->last_utime > timeout_us &&
        (c->modes.mode == RIG_STATUS_T_MODE_ENABLED || !(c->modes.fault & RIG_STATUS_T_FAULT_STATE_STALE)))
        modes_handle(&c->modes, MODES_FAULT, RIG_STATUS_T_FAULT_STATE_STALE);
}

static void write_stats(const controller_t *c, const char *path)
{
    FILE *f = fopen(path, "w");
    if (!f) { fprintf(stderr, "rig-controller: cannot write --stats %s\n", path); return; }
    fprintf(f, "{\"process\":\"controller\",");
    timing_json(f, "lateness", &c->lateness);
    fputc(',', f);
    timing_json(f, "compute", &c->compute);
    fprintf(f, ",\"missed\":%lld,\"missed_states\":%lld}\n", (long long)c->missed_deadlines,
            (long long)c->missed_states);
    fclose(f);
}

int main(int argc, char **argv)
{
    static controller_t c;
    static const char *const extra[] = { "--stats=FILE", "--shadow", "--shadow-channel=NAME", NULL };
    const cli_spec_t spec = { "rig-controller", "Answers each RIG_STATE with a RIG_COMMAND from the rig's loops.",
                              extra, "  --stats FILE      write timing statistics as JSON at exit\n"
                                     "  --shadow          replay (scripts/replay.sh): answer on PREFIX" SHADOW_PREFIX "RIG_COMMAND\n"
                                     "                    and report on PREFIX" SHADOW_PREFIX "RIG_STATUS, never on the live channels\n"
                                     "  --shadow-channel NAME  with --shadow: the channel for the commands instead\n" };
    cli_parse(&c.cli, &spec, argc, argv, &c.cfg);
    bool shadow = cli_extra(&c.cli, "--shadow") != NULL;
    const char *shadow_channel = cli_extra(&c.cli, "--shadow-channel");
    if (shadow_channel) {   /* never a channel the plant or the controller itself listens to */
        char live_command[BUS_CHANNEL_LEN], live_state[BUS_CHANNEL_LEN];
        bus_channel(live_command, c.cfg.channel_prefix, "RIG_COMMAND");
        bus_channel(live_state, c.cfg.channel_prefix, "RIG_STATE");
        bool live = !strcmp(shadow_channel, live_command) || !strcmp(shadow_channel, live_state);
        if (!shadow || live || !shadow_channel[0] || strlen(shadow_channel) >= BUS_CHANNEL_LEN) {
            fprintf(stderr, "rig-controller: --shadow-channel %s: %s\n", shadow_channel,
                    !shadow ? "needs --shadow" : live ? "is a live channel" : "not a channel name (1 to 63 characters)");
            return 2;
        }
    }
    /* the laws' own checks (alpha_c, the model they need) before anything listens */
    char err[ERR_LEN], names[sizeof c.cfg.controller.laws + sizeof c.cfg.controller.law + 2];
    snprintf(names, sizeof names, "%s%s%s", c.cfg.controller.law, c.cfg.controller.laws[0] ? "," : "", c.cfg.controller.laws);
    for (char *name = strtok(names, ", "); name; name = strtok(NULL, ", ")) {
        if (c.num_laws == CONTROLLER_MAX_LAWS) {
            fprintf(stderr, "rig-controller: %s: controller.laws = %s: at most %d laws\n", c.cli.config_path,
                    c.cfg.controller.laws, CONTROLLER_MAX_LAWS);
            return 2;
        }
        if (law_init(&c.laws[c.num_laws], &c.cfg, name, err)) {
            fprintf(stderr, "rig-controller: %s\n", err);
            return 2;
        }
        c.num_laws++;
    }
    if (law_check_sections(c.laws, c.num_laws, &c.cfg.doc, err)) {
        fprintf(stderr, "rig-controller: %s\n", err);
        return 2;
    }
    c.law = &c.laws[0];
    bool authenticated = c.cfg.link.auth_key[0];
    if (authenticated && link_key_load(&c.link_key, c.cfg.link.auth_key, err, sizeof err)) {
        fprintf(stderr, "rig-controller: link.auth_key: %s\n", err);
        return 2;
    }
    int64_t stream_timeout_us = PROBE_STREAM_TIMEOUT_US;
    for (int i = 0; i < c.num_laws; i++)
        if (c.laws[i].kind == LAW_PROBE) stream_timeout_us = c.laws[i].u.probe.p.stream_timeout_us;
    probe_intake_init(&c.probe, authenticated ? &c.link_key : NULL, stream_timeout_us);
    if (!(c.lcm = cli_connect(&c.cli, &spec))) return 1;
    const char *prefix = c.cfg.channel_prefix;
    bus_channel(c.ch_state, prefix, "RIG_STATE");
    bus_channel(c.ch_command, prefix, "RIG_COMMAND");
    bus_channel(c.ch_target, prefix, "RIG_JOINT_TARGET");
    bus_channel(c.ch_operator, prefix, "RIG_OPERATOR");
    bus_channel(c.ch_status, prefix, "RIG_STATUS");
    if (shadow) {
        char shadow_prefix[BUS_CHANNEL_LEN];
        snprintf(shadow_prefix, sizeof shadow_prefix, "%s" SHADOW_PREFIX, prefix);
        bus_channel(c.ch_command, shadow_prefix, "RIG_COMMAND");
        bus_channel(c.ch_status, shadow_prefix, "RIG_STATUS");
        if (shadow_channel) snprintf(c.ch_command, sizeof c.ch_command, "%s", shadow_channel);
        fprintf(stderr, "rig-controller: shadow mode: commands on %s, status on %s\n", c.ch_command, c.ch_status);
    }
    /* Live: the newest state only. Shadow: a log player does not wait for us, so a burst of
     * states must queue, not be lost (the order of every message is the log's either way). */
    lcm_subscription_set_queue_capacity(lcm_subscribe(c.lcm, c.ch_state, on_state, &c), shadow ? SHADOW_STATE_QUEUE : 1);
    lcm_subscribe(c.lcm, c.ch_target, on_target, &c);
    bus_channel(c.ch_probe, prefix, "RIG_PROBE_TARGET");
    lcm_subscribe(c.lcm, c.ch_probe, on_probe_target, &c);
    lcm_subscribe(c.lcm, c.ch_operator, on_operator, &c);

    cli_ready(&c.cli, &spec);
    modes_init(&c.modes);
    targets_init(&c.targets, c.law->nq);
    timing_init(&c.lateness);
    timing_init(&c.compute);
    c.command.num_joints = c.law->nu;
    c.last_seq = -1;

    /* In lockstep a slow plant (a loaded machine) is not a danger, a dead one is: allow it as
     * long as a late target, so that a run does not fault on a scheduling hiccup. */
    int64_t state_timeout_us = c.cfg.controller.state_timeout_us;
    if (c.cli.lockstep && c.cfg.controller.lockstep_wait_us > state_timeout_us)
        state_timeout_us = c.cfg.controller.lockstep_wait_us;
    int rc = 0;
    while (!cli_stopping()) {
        int n = bus_handle(c.lcm, c.waiting_since_us ? LOCKSTEP_POLL_US : c.cfg.controller.status_period_us);
        if (n < 0) { fprintf(stderr, "rig-controller: LCM receive failed\n"); rc = 1; break; }
        if (c.state_pending && ready(&c)) {
            if (shadow) shadow_watchdog(&c, state_timeout_us);
            step(&c);
        }
        if (!shadow && c.have_state && tick_monotonic_us() - c.last_state_mono_us > state_timeout_us) {
            if (c.modes.mode == RIG_STATUS_T_MODE_ENABLED || !(c.modes.fault & RIG_STATUS_T_FAULT_STATE_STALE))
                modes_handle(&c.modes, MODES_FAULT, RIG_STATUS_T_FAULT_STATE_STALE);
            if (n == 0) publish_status(&c);   /* the plant is silent: keep reporting */
        }
    }
    const char *stats = cli_extra(&c.cli, "--stats");
    if (stats) write_stats(&c, stats);
    fprintf(stderr, "rig-controller: %lld commands, %lld states refused, %lld missed\n",
            (long long)c.command.seq, (long long)c.rejected_state, (long long)c.missed_states);
    if (shadow)   /* scripts/replay.sh reads this line to say why a command has no shadow */
        fprintf(stderr, "rig-controller: shadow: %lld commands on %s, %lld targets refused or never came, "
                "%lld operator inputs refused\n", (long long)c.command.seq, c.ch_command,
                (long long)c.rejected_target, (long long)c.rejected_operator);
    lcm_destroy(c.lcm);
    return rc;
}
