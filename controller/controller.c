#include "controller.h"
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include "core/lane.h"
#include "core/limits.h"
#include "core/tick.h"
#include "rig_operator_t.h"
#include "rig_probe_target_t.h"
#include "rig_status_t.h"

int controller_init(controller_t *c, const rig_config_t *cfg, const controller_options_t *opt, char err[ERR_LEN])
{
    memset(c, 0, sizeof *c);
    c->cfg = cfg;
    c->opt = *opt;
    c->monotonic_us = tick_monotonic_us;
    /* the laws' own checks (alpha_c, the model they need) before anything listens */
    char names[sizeof cfg->controller.laws + sizeof cfg->controller.law + 2];
    snprintf(names, sizeof names, "%s%s%s", cfg->controller.law, cfg->controller.laws[0] ? "," : "",
             cfg->controller.laws);
    char *rest = NULL;
    for (char *name = strtok_r(names, ", ", &rest); name; name = strtok_r(NULL, ", ", &rest)) {
        if (c->num_laws == CONTROLLER_MAX_LAWS) {
            controller_close(c);
            return err_set(err, "%s: controller.laws = %s: at most %d laws", cfg->doc.path, cfg->controller.laws,
                           CONTROLLER_MAX_LAWS);
        }
        if (law_init(&c->laws[c->num_laws], cfg, name, err)) {
            controller_close(c);
            return -1;
        }
        c->num_laws++;
    }
    if (law_check_sections(c->laws, c->num_laws, &cfg->doc, err)) {
        controller_close(c);
        return -1;
    }
    c->law = &c->laws[0];
    c->wall_us = tick_wall_us;
    if (seal_init(&c->seal, SEAL_CONTROLLER, cfg->bus.auth_key, cfg->bus.auth_window_us, err)) {
        controller_close(c);
        return err_wrap(err, "bus.auth_key");
    }
    for (int k = 0; k < SEAL_NUM_CHANNELS; k++)
        bus_channel(c->ch_in[k], cfg->channel_prefix, seal_channel_name((seal_channel_t)k));
    bool authenticated = cfg->link.auth_key[0];
    if (authenticated && link_key_load(&c->link_key, cfg->link.auth_key, err)) {
        controller_close(c);
        return err_wrap(err, "link.auth_key");
    }
    int64_t stream_timeout_us = PROBE_STREAM_TIMEOUT_US;
    for (int i = 0; i < c->num_laws; i++)
        if (c->laws[i].probe_stream_timeout_us) stream_timeout_us = c->laws[i].probe_stream_timeout_us;
    probe_intake_init(&c->probe, authenticated ? &c->link_key : NULL, stream_timeout_us, cfg->controller.max_lead_us);

    modes_init(&c->modes);
    targets_init(&c->targets, c->law->nq, cfg->controller.max_lead_us);
    timing_init(&c->lateness);
    timing_init(&c->compute);
    timing_init(&c->state_transit);
    timing_init(&c->wake_to_command);
    c->command.num_joints = c->law->nu;
    c->last_seq = -1;
    /* In lockstep a slow plant (a loaded machine) is not a danger, a dead one is: allow it as
     * long as a late target, so that a run does not fault on a scheduling hiccup. */
    c->state_timeout_us = cfg->controller.state_timeout_us;
    if (opt->lockstep && cfg->controller.lockstep_wait_us > c->state_timeout_us)
        c->state_timeout_us = cfg->controller.lockstep_wait_us;
    return 0;
}

void controller_bus(controller_t *c, lcm_t *lcm, lcm_t *lcm_command, const char *ch_command, const char *ch_status)
{
    c->lcm = lcm;
    c->lcm_command = lcm_command;
    snprintf(c->ch_command, sizeof c->ch_command, "%s", ch_command);
    snprintf(c->ch_status, sizeof c->ch_status, "%s", ch_status);
}

void controller_close(controller_t *c)
{
    for (int i = 0; i < CONTROLLER_MAX_LAWS; i++) law_close(&c->laws[i]);
    c->num_laws = 0;
    c->law = NULL;
}

static void publish(controller_t *c, lcm_t *lcm, const char *channel, const uint8_t *buf, int len)
{
    if (!lcm || len <= 0) return;
    int64_t now = c->wall_us();
    seal_publish_recorded(&c->seal, lcm, channel, buf, len, now, c->record, now);
}

/* The length of the message's encoding once its seal is opened, or -1 (refused, counted by the
 * seal). A replay (shadow) takes the log's messages as they were recorded: their seals are old. */
static int open_sealed(controller_t *c, seal_channel_t kind, const void *data, int len, seal_sender_t *from)
{
    if (!c->opt.shadow) return seal_open(&c->seal, kind, c->ch_in[kind], data, len, c->wall_us(), from);
    *from = (seal_sender_t){ 0 };
    return seal_strip(data, len);
}

/* A second plant, or a second controller: named in the status and, the first time, on stderr
 * (rare, and the lab must hear of it). */
static void second_source(controller_t *c, const seal_sender_t *from, const char *what)
{
    seal_sender_name(from, c->second_source);
    fprintf(stderr, "rig-controller: %s %s on the bus (this controller answers %s)\n", what, c->second_source,
            c->plant_name[0] ? c->plant_name : "no plant yet");
}

void controller_on_state(controller_t *c, const void *data, int len, int64_t mono_us, int64_t wall_us)
{
    seal_sender_t from;
    int64_t sent_us = seal_sent_us(data, len);
    if ((len = open_sealed(c, SEAL_CH_STATE, data, len, &from)) < 0) {
        c->rejected_state++;
        return;
    }
    if (c->plant.bound && !seal_same(&c->plant.who, &from)) {
        bool first = !c->plant.foreign || !seal_same(&c->plant.last_other, &from);
        seal_bind(&c->plant, &from); /* counts it, keeps it as the newest other */
        seal_refuse(&c->seal, SEAL_CH_STATE, SEAL_FOREIGN);
        c->rejected_state++;
        if (first) second_source(c, &from, "a second plant,");
        return;
    }
    msg_state_t s;
    /* a time or seq outside 0 .. LIMIT_TIME_US is refused before any arithmetic on it (issue 12,
     * D9: INT64_MAX overflowed the lateness and last_seq + 1) */
    if (msg_state_decode(&s, data, len) || len > MSG_MAX_BYTES || !limit_time_ok(s.utime) || !limit_time_ok(s.seq) ||
        (c->have_state && s.seq == c->last_seq &&
         (len != c->answered_len || memcmp(data, c->answered_bytes, (size_t)len)))) {
        /* undecodable, or a "resend" of the state answered last that is not that state */
        seal_refuse(&c->seal, SEAL_CH_STATE, SEAL_MALFORMED);
        c->rejected_state++;
        return;
    }
    /* an older state of our plant after a newer one: a resend overtaken on the way (lockstep), or
     * a datagram the network reordered. Answered or passed over already: answering it again
     * would send a second command for one state */
    if (c->plant.bound && ((c->have_state && s.seq < c->last_seq) || (c->state_pending && s.seq < c->state.seq))) {
        c->late_states++;
        return;
    }
    if (!c->plant.bound) {
        seal_bind(&c->plant, &from);
        seal_sender_name(&from, c->plant_name);
    }
    c->wake_mono_us = mono_us;
    c->wake_wall_us = wall_us;
    if (sent_us >= 0 && !c->opt.shadow) timing_add(&c->state_transit, wall_us - sent_us);
    c->last_state_mono_us = mono_us; /* the plant is alive, even if we wait to answer */
    c->state = s;
    memcpy(c->pending_bytes, data, (size_t)len);
    c->pending_len = len;
    c->state_pending = true;
}

void controller_on_target(controller_t *c, const void *data, int len)
{
    msg_joint_target_t t;
    seal_sender_t from;
    if ((len = open_sealed(c, SEAL_CH_JOINT_TARGET, data, len, &from)) < 0 || msg_joint_target_decode(&t, data, len) ||
        !targets_offer(&c->targets, &t))
        c->rejected_target++;
}

void controller_on_status(controller_t *c, const void *data, int len)
{
    seal_sender_t from;
    if (open_sealed(c, SEAL_CH_STATUS, data, len, &from) < 0 || !from.nonce || seal_same(&from, &c->seal.self)) return;
    if (!seal_same(&from, &c->other_controller)) second_source(c, &from, "a second controller,");
    c->other_controller = from;
}

void controller_on_record(controller_t *c, const void *data, int len)
{
    seal_sender_t from;
    msg_record_health_t h;
    if ((len = open_sealed(c, SEAL_CH_RECORD, data, len, &from)) < 0) return;
    if (msg_record_health_decode(&h, data, len) || !limit_time_ok(h.utime)) {
        seal_refuse(&c->seal, SEAL_CH_RECORD, SEAL_MALFORMED);
        return;
    }
    if (from.role == SEAL_PLANT && c->plant.bound && !seal_same(&c->plant.who, &from)) {
        seal_refuse(&c->seal, SEAL_CH_RECORD, SEAL_FOREIGN); /* another plant's: not this rig's arm */
        return;
    }
    int slot = 0;
    while (slot < c->num_heard_records && !seal_same(&c->heard_records[slot].who, &from)) slot++;
    if (slot == MSG_MAX_RECORDS - 1) { /* full: the oldest gives way */
        memmove(&c->heard_records[0], &c->heard_records[1], sizeof c->heard_records[0] * (size_t)--slot);
    } else if (slot == c->num_heard_records) {
        c->num_heard_records++;
    }
    c->heard_records[slot].who = from;
    c->heard_records[slot].health = h;
    seal_sender_name(&from, c->heard_records[slot].health.process); /* who sent it, as the seal says */
}

/* RIG_PROBE_TARGET: bounded, whole, as every message (core/msg.h). */
void controller_on_probe_target(controller_t *c, const void *data, int len)
{
    rig_probe_target_t m;
    seal_sender_t from;
    if ((len = open_sealed(c, SEAL_CH_PROBE_TARGET, data, len, &from)) < 0 || msg_probe_target_decode(&m, data, len)) {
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
    for (int j = 0; rest && j < c->state.num_joints; j++) rest = fabs(c->state.velocity[j]) < CONTROLLER_AT_REST;
    bool enabled = modes_enabled(&c->modes);
    if (!next || (enabled && !rest) || c->modes.mode == RIG_STATUS_T_MODE_FAULT ||
        c->modes.mode == RIG_STATUS_T_MODE_ESTOP) {
        c->rejected_operator++;
        return;
    }
    c->law = next;
    if (enabled) {
        targets_forget_due(&c->targets, c->state.utime);
        law_enable(c->law, &c->state, c->hold_position);
    }
}

void controller_on_operator(controller_t *c, const void *data, int len)
{
    msg_operator_t op;
    seal_sender_t from;
    int opened = open_sealed(c, SEAL_CH_OPERATOR, data, len, &from);
    if (msg_operator_decode(&op, data, opened >= 0 ? opened : seal_strip(data, len))) {
        c->rejected_operator++;
        return;
    }
    /* an e-stop is taken from anyone (stopping is always allowed), every other action only
     * when authentic (the seal counted the refusal) */
    if (opened < 0 && op.action != RIG_OPERATOR_T_ACTION_ESTOP) {
        c->rejected_operator++;
        return;
    }
    switch (op.action) {
    case RIG_OPERATOR_T_ACTION_ENABLE:
        enable(c);
        seal_unbind(&c->plant); /* the handover: the next plant heard is the one */
        c->plant_name[0] = '\0';
        break;
    case RIG_OPERATOR_T_ACTION_DISABLE: modes_handle(&c->modes, MODES_DISABLE, 0); break;
    case RIG_OPERATOR_T_ACTION_ESTOP: modes_handle(&c->modes, MODES_ESTOP, 0); break;
    case RIG_OPERATOR_T_ACTION_RESET: modes_handle(&c->modes, MODES_RESET, 0); break;
    case RIG_OPERATOR_T_ACTION_SELECT_LAW: select_law(c, op.law); break;
    default: c->rejected_operator++;
    }
}

void controller_publish_status(controller_t *c)
{
    timing_summary_t l = timing_summary(&c->lateness), k = timing_summary(&c->compute);
    static const seal_channel_t heard[] = { SEAL_CH_STATE,    SEAL_CH_JOINT_TARGET, SEAL_CH_PROBE_TARGET,
                                            SEAL_CH_OPERATOR, SEAL_CH_STATUS,       SEAL_CH_RECORD };
    enum { HEARD = sizeof heard / sizeof heard[0] };
    msg_refused_t counts[HEARD];
    rig_refused_t refused[HEARD];
    int num_refused = msg_refused_from_seal(counts, &c->seal, heard, HEARD);
    msg_refused_lcm(refused, counts, num_refused);
    record_stats_t rec;
    record_stats(c->record, &rec); /* atomic loads: no system call */
    msg_record_health_t records[MSG_MAX_RECORDS];
    int num_records = 0;
    if (c->record) msg_record_health(&records[num_records++], &rec, "controller", c->last_utime);
    for (int i = 0; i < c->num_heard_records; i++) records[num_records++] = c->heard_records[i].health;
    rig_record_health_t records_view[MSG_MAX_RECORDS];
    msg_record_health_lcm(records_view, records, num_records);
    rig_status_t s = {
        .utime = c->last_utime,
        .seq = c->status_seq++,
        .mode = c->modes.mode,
        .law = (char *)c->law->name,
        .fault = c->modes.fault,
        .last_state_seq = c->last_seq,
        .rejected_state = c->rejected_state,
        .rejected_target = c->rejected_target + c->targets.dropped + c->probe.dropped + c->probe.count[PROBE_INVALID] +
                           c->probe.count[PROBE_OUT_OF_ORDER] + c->probe.count[PROBE_UNSIGNED] +
                           c->probe.count[PROBE_FORGED] + c->probe.count[PROBE_REPLAYED],
        .probe_accepted = c->probe.count[PROBE_ACCEPTED],
        .probe_unsigned = c->probe.count[PROBE_UNSIGNED],
        .probe_forged = c->probe.count[PROBE_FORGED],
        .probe_replayed = c->probe.count[PROBE_REPLAYED],
        .rejected_operator = c->rejected_operator,
        .missed_states = c->missed_states,
        .lateness = { l.count, (int32_t)l.p50, (int32_t)l.p99, (int32_t)l.p999, (int32_t)l.max },
        .compute = { k.count, (int32_t)k.p50, (int32_t)k.p99, (int32_t)k.p999, (int32_t)k.max },
        .missed_deadlines = c->missed_deadlines,
        .num_values = c->law->num_values,
        .value_name = (char **)c->law->value_name,
        .value = c->law->value,
        .plant = c->plant_name,
        .second_source = c->second_source,
        .num_refused = num_refused,
        .refused = refused,
        .num_records = num_records,
        .records = records_view,
    };
    /* encode into our own buffer: the generated _publish allocates one per call */
    c->status_len = rig_status_t_encode(c->status_buf, 0, sizeof c->status_buf, &s);
    publish(c, c->lcm, c->ch_status, c->status_buf, c->status_len);
}

static bool state_valid(const controller_t *c, const msg_state_t *s)
{
    if (s->num_joints != c->law->nq) return false;
    for (int j = 0; j < s->num_joints; j++)
        if (!isfinite(s->position[j]) || !isfinite(s->velocity[j])) return false;
    return true;
}

/* A fault of the controller's own, with the reason main.c says on stderr. */
static __attribute__((format(printf, 3, 4))) void fault(controller_t *c, int32_t bits, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(c->fault_why, sizeof c->fault_why, fmt, ap);
    va_end(ap);
    modes_handle(&c->modes, MODES_FAULT, bits);
}

/* The plant faults the controller reacts to; a stale command (the plant waiting for us at
 * start-up) is not one of them. The plant's e-stop counts when it starts: states published
 * before the plant saw a reset still carry it, and must not e-stop a controller just reset. */
static void watch_plant(controller_t *c, int32_t plant_fault)
{
    bool estop_began = plant_fault & ~c->last_plant_fault & RIG_STATE_T_FAULT_ESTOP;
    /* lost counts when it starts too: the plant latched it while we were gone, and states sent
     * before the plant saw the enable that clears it still carry it */
    bool lost_began = plant_fault & ~c->last_plant_fault & RIG_STATE_T_FAULT_CONTROLLER_LOST;
    c->last_plant_fault = plant_fault;
    if (estop_began) modes_handle(&c->modes, MODES_ESTOP, 0);
    else if (modes_enabled(&c->modes) && lost_began)
        fault(c, RIG_STATUS_T_FAULT_PLANT, "the plant lost us (no command from us for its controller timeout)");
    else if (modes_enabled(&c->modes) &&
             plant_fault & (RIG_STATE_T_FAULT_COMMAND_INVALID | RIG_STATE_T_FAULT_STALE_CONTROLLER |
                            RIG_STATE_T_FAULT_DRIVE | RIG_STATE_T_FAULT_BUS | RIG_STATE_T_FAULT_LIMIT))
        modes_handle(&c->modes, MODES_FAULT, RIG_STATUS_T_FAULT_PLANT);
}

static void step(controller_t *c)
{
    const rig_config_t *cfg = c->cfg;
    msg_state_t *s = &c->state;
    c->state_pending = false;
    if (c->have_state && s->seq == c->last_seq) { /* lockstep resend: answer again, same bytes */
        publish(c, c->lcm_command, c->ch_command, c->buf, c->buf_len);
        return;
    }
    memcpy(c->answered_bytes, c->pending_bytes, (size_t)c->pending_len);
    c->answered_len = c->pending_len;
    if (!state_valid(c, s)) {
        c->rejected_state++;
        modes_handle(&c->modes, MODES_FAULT, RIG_STATUS_T_FAULT_STATE_INVALID);
        return;
    }
    if (c->have_state && s->seq > c->last_seq + 1) { /* saturates: forged seqs may jump by 2^62 */
        int64_t gap = s->seq - c->last_seq - 1;
        c->missed_states = c->missed_states > INT64_MAX - gap ? INT64_MAX : c->missed_states + gap;
    }
    int64_t dt_us = c->have_state && s->utime > c->last_utime ? s->utime - c->last_utime : cfg->period_us;
    bool first = !c->have_state;
    c->have_state = true;
    c->last_seq = s->seq;
    c->last_utime = s->utime;
    if (first && cfg->controller.start_enabled) enable(c);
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
        c->law->probe_ahead = probe_intake_ahead(&c->probe, s->utime + cfg->teleop.lead_us, &c->law->probe_ahead_count);
        if (law_step(c->law, dt_us, s, q_ref, qd_ref, qdd_ref, c->command.value)) {
            modes_handle(&c->modes, MODES_FAULT, RIG_STATUS_T_FAULT_STATE_INVALID); /* zero below */
            c->command.mode = RIG_COMMAND_T_MODE_DISABLED;
            for (int j = 0; j < c->law->nu; j++) c->command.value[j] = 0;
        }
    }
    c->command.utime = s->utime;
    c->command.state_seq = s->seq;
    c->buf_len = msg_command_encode(&c->command, c->buf, sizeof c->buf);
    timing_add(&c->wake_to_command, c->monotonic_us() - c->wake_mono_us);
    publish(c, c->lcm_command, c->ch_command, c->buf, c->buf_len);
    c->command.seq++;

    int64_t compute_us = c->monotonic_us() - c->wake_mono_us;
    timing_add(&c->compute, compute_us);
    if (!c->opt.lockstep) { /* lockstep utime is sim time: lateness has no meaning there */
        int64_t late = c->wake_wall_us - s->utime;
        timing_add(&c->lateness, late);
        if (late + compute_us > cfg->period_us) c->missed_deadlines++;
    }
    if (s->utime >= c->next_status_utime) {
        controller_publish_status(c);
        c->next_status_utime = s->utime - s->utime % cfg->controller.status_period_us +
                               cfg->controller.status_period_us;
    }
}

void controller_on_hello(controller_t *c, const msg_hello_t *h)
{
    if (!c->opt.lockstep || h->role != SEAL_TELEOP || !h->lockstep) return;
    if (h->stream == RIG_HELLO_T_STREAM_PROBE) probe_intake_expect(&c->probe, h->stream_from_us);
    else if (h->stream == RIG_HELLO_T_STREAM_JOINT) targets_expect(&c->targets, h->stream_from_us);
}

/* In lockstep a state is answered only once the target stream has delivered what it promised
 * for that time (or after a wall-clock timeout: the teleop died or a datagram was lost), and of
 * the probe stream what it sends ahead too (teleop.lead_us, the same rig file on every host):
 * the probe law joins those samples into the expert's motion, so which it sees must not depend
 * on arrival order. In real time nothing waits: a late target simply takes effect late. */
static bool ready(controller_t *c, int64_t now_us)
{
    if (!c->opt.lockstep ||
        (targets_ready(&c->targets, c->state.utime) &&
         probe_intake_ready(&c->probe, c->state.utime + c->cfg->teleop.lead_us)) ||
        (c->have_state && c->state.seq == c->last_seq)) {
        c->waiting_since_us = 0;
        return true;
    }
    if (!c->waiting_since_us) c->waiting_since_us = now_us;
    if (now_us - c->waiting_since_us < c->cfg->controller.lockstep_wait_us) return false;
    targets_give_up(&c->targets);
    probe_intake_give_up(&c->probe);
    c->rejected_target++; /* counted as a target that never came */
    c->waiting_since_us = 0;
    return true;
}

/* Shadow mode: the stale-state watchdog on the states' own clock. The live one counts wall time
 * since the last state, which a replay does not reproduce (the player may stall, or play faster);
 * what the live controller saw as silence is a gap between two states' ticks. */
static void shadow_watchdog(controller_t *c)
{
    const msg_state_t *s = &c->state;
    if (c->have_state && s->seq != c->last_seq && s->utime - c->last_utime > c->state_timeout_us &&
        (c->modes.mode == RIG_STATUS_T_MODE_ENABLED || !(c->modes.fault & RIG_STATUS_T_FAULT_STATE_STALE)))
        modes_handle(&c->modes, MODES_FAULT, RIG_STATUS_T_FAULT_STATE_STALE);
}

void controller_tick(controller_t *c, int64_t now_us)
{
    /* before the state that woke us is answered: what we would send was computed by a loop that
     * was not running, and the plant may have gone on without us */
    int64_t overrun = now_us - c->expected_wake_us;
    if (!c->opt.shadow && c->expected_wake_us && overrun > c->state_timeout_us && modes_enabled(&c->modes))
        fault(c, RIG_STATUS_T_FAULT_STATE_STALE, "woke %lld ms later than its wait asked (frozen?)",
              (long long)(overrun / 1000));
    if (c->state_pending && ready(c, now_us)) {
        if (c->opt.shadow) shadow_watchdog(c);
        step(c);
    }
    int64_t silence = now_us - c->last_state_mono_us;
    if (!c->opt.shadow && c->have_state && silence > c->state_timeout_us) {
        if (c->modes.mode == RIG_STATUS_T_MODE_ENABLED || !(c->modes.fault & RIG_STATUS_T_FAULT_STATE_STALE))
            fault(c, RIG_STATUS_T_FAULT_STATE_STALE, "no state from the plant for %lld ms",
                  (long long)(silence / 1000));
        /* the plant is silent: keep reporting at the status period, whatever else comes (a target
         * stream kept it quiet when it reported only after a wait with nothing at all: issue 12, D4) */
        if (now_us >= c->next_silent_status_us) {
            controller_publish_status(c);
            c->next_silent_status_us = now_us + c->cfg->controller.status_period_us;
        }
    }
    c->last_tick_us = now_us;
    c->expected_wake_us = now_us + controller_wait_us(c);
}

int64_t controller_wait_us(const controller_t *c)
{
    int64_t wait = c->waiting_since_us ? CONTROLLER_LOCKSTEP_POLL_US : c->cfg->controller.status_period_us;
    /* wake at the stale-state deadline, not up to a period after it (issue 12, D4: within 100 ms) */
    int64_t to_deadline = c->last_state_mono_us + c->state_timeout_us + 1 - c->last_tick_us;
    if (!c->opt.shadow && c->have_state && to_deadline > 0 && to_deadline < wait) wait = to_deadline;
    return wait;
}

void controller_stats_json(const controller_t *c, FILE *f)
{
    fprintf(f, "{\"process\":\"controller\"");
    const timing_named_t hists[] = { { "lateness", &c->lateness },
                                     { "compute", &c->compute },
                                     { "state_transit", &c->state_transit },
                                     { "wake_to_command", &c->wake_to_command } };
    timing_json_each(f, hists, sizeof hists / sizeof hists[0]);
    fprintf(f, ",\"missed\":%lld,\"missed_states\":%lld,\"late_states\":%lld,\"duplicate_targets\":%lld",
            (long long)c->missed_deadlines, (long long)c->missed_states, (long long)c->late_states,
            (long long)(c->targets.duplicates + c->probe.count[PROBE_DUPLICATE]));
    if (c->record) record_json(c->record, f);
    if (c->state_lane) lane_json(f, c->state_lane);
    fprintf(f, "}\n");
}
