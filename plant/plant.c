#include "plant.h"
#include <errno.h>
#include <poll.h>
#include <string.h>
#include "rig_operator_t.h"
#include "core/tick.h"

/* The channels the plant listens to, as its state reports their refusals */
static const seal_channel_t heard[] = { SEAL_CH_COMMAND, SEAL_CH_OPERATOR, SEAL_CH_FORCE };

/* Not the bound controller: refused, counted, named in the state and, the first time a source
 * is seen, on stderr (rare, and the lab must hear of it). */
static void foreign_command(plant_t *p, const seal_sender_t *from)
{
    seal_sender_t before = p->controller.last_other;
    bool first = p->controller.foreign == 0;
    seal_bind(&p->controller, from); /* counts it, keeps it as the newest other */
    seal_refuse(&p->seal, SEAL_CH_COMMAND, SEAL_FOREIGN);
    p->wd.rejected++;
    if (!first && seal_same(&before, from)) return;
    seal_sender_name(from, p->state.second_source);
    fprintf(stderr, "rig-plant: a second source of RIG_COMMAND, %s, refused: the plant takes commands from %s\n",
            p->state.second_source, p->controller_name);
}

void plant_on_command(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    plant_t *p = user;
    seal_sender_t from;
    int64_t wall_us = tick_wall_us();
    int len = seal_open(&p->seal, SEAL_CH_COMMAND, channel, rbuf->data, (int)rbuf->data_size, wall_us, &from);
    if (len < 0) {
        p->wd.rejected++;
        return;
    }
    if (p->controller.bound && !seal_same(&p->controller.who, &from)) {
        foreign_command(p, &from);
        return;
    }
    msg_command_t c;
    if (msg_command_decode(&c, rbuf->data, len)) {
        seal_refuse(&p->seal, SEAL_CH_COMMAND, SEAL_MALFORMED);
        p->wd.rejected++;
        p->wd.fault |= RIG_STATE_T_FAULT_COMMAND_INVALID;
        return;
    }
    if (!p->controller.bound) { /* the first to answer after start, an enable or a reset is the one */
        seal_bind(&p->controller, &from);
        fprintf(stderr, "rig-plant: commands from %s\n", seal_sender_name(&from, p->controller_name));
    }
    p->incoming = c;
    p->pending = true;
    p->arrival_mono_us = tick_monotonic_us();
    int64_t sent_us = seal_sent_us(rbuf->data, (int)rbuf->data_size);
    if (sent_us >= 0) timing_add(&p->command_transit, wall_us - sent_us);
}

static void on_operator(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    plant_t *p = user;
    msg_operator_t op;
    int size = (int)rbuf->data_size;
    int len = seal_open(&p->seal, SEAL_CH_OPERATOR, channel, rbuf->data, size, tick_wall_us(), NULL);
    bool authentic = len >= 0;
    if (msg_operator_decode(&op, rbuf->data, authentic ? len : seal_strip(rbuf->data, size))) {
        if (authentic) seal_refuse(&p->seal, SEAL_CH_OPERATOR, SEAL_MALFORMED);
        return;
    }
    /* an e-stop is taken from anyone (stopping is always allowed); every other action only
     * when authentic (the seal counted the refusal) */
    if (op.action == RIG_OPERATOR_T_ACTION_ESTOP) p->estop = true;
    if (!authentic) return;
    if (op.action == RIG_OPERATOR_T_ACTION_RESET) {
        p->estop = false;
        p->resets++;
    }
    if (op.action == RIG_OPERATOR_T_ACTION_RESET || op.action == RIG_OPERATOR_T_ACTION_ENABLE) {
        seal_unbind(&p->controller); /* the handover: the next controller to enable is bound */
        p->state.second_source[0] = '\0';
        if (p->controller_lost) {
            p->controller_lost = false;
            p->unanswered = 0;
            fprintf(stderr, "rig-plant: controller lost: cleared by the operator's %s\n",
                    op.action == RIG_OPERATOR_T_ACTION_RESET ? "reset" : "enable");
        }
    }
}

void plant_init(plant_t *p)
{
    bus_channel(p->ch_state, p->cfg.channel_prefix, "RIG_STATE");
    bus_channel(p->ch_command, p->cfg.channel_prefix, "RIG_COMMAND");
    bus_channel(p->ch_operator, p->cfg.channel_prefix, "RIG_OPERATOR");
    bus_channel(p->ch_force, p->cfg.channel_prefix, "RIG_FORCE");
    record_report_init(&p->record_report, p->record_path ? &p->record : NULL, "plant", p->cfg.channel_prefix);
    /* room for a burst: with one place a datagram arriving just before the controller's command
     * (a foreign one, refused in a few us) would make LCM drop the command */
    if (!p->lcm_state) p->lcm_state = p->lcm; /* no lanes */
    bus_set_add(&p->rx, p->lcm);
    if (p->command_on_lane) bus_set_add_lane(&p->rx, &p->command_lane);
    else
        lcm_subscription_set_queue_capacity(lcm_subscribe(p->lcm, p->ch_command, plant_on_command, p),
                                            PLANT_COMMAND_QUEUE);
    lcm_subscribe(p->lcm, p->ch_operator, on_operator, p);
    p->model = &p->cfg.model.model;
    const model_t *m = p->model;
    timing_init(&p->lateness);
    timing_init(&p->command_latency);
    timing_init(&p->wake_to_publish);
    timing_init(&p->integrate_after_wake);
    timing_init(&p->command_transit);
    timing_init(&p->lockstep_wait);
    timing_init(&p->lockstep_tick);
    p->command_seq = -1;
    p->digest = 0xcbf29ce484222325ull;
    p->state.num_joints = m->nq;
    p->state.num_refused = msg_refused_from_seal(p->state.refused, &p->seal, heard, sizeof heard / sizeof heard[0]);
    for (int j = 0; j < m->nq; j++) snprintf(p->state.joint_name[j], MSG_NAME_LEN, "%s", m->joint_name[j]);
}

void plant_start_real_time(plant_t *p, tick_t *tick)
{
    p->start_mono_us = tick_monotonic_us();
    p->wall0_us = tick_wall_us();
    tick_init(tick, p->cfg.period_us, p->start_mono_us);
    tick->count = 1;
}

void plant_publish(plant_t *p)
{
    msg_state_t *s = &p->state;
    p->handled = 0;
    s->utime = p->wall0_us + plant_tick_us(p, p->k);
    s->seq = p->k;
    s->applied_mode = p->mode;
    s->command_seq = p->command_seq;
    s->fault = p->wd.fault | p->backend_fault | (p->estop ? RIG_STATE_T_FAULT_ESTOP : 0);
    msg_refused_from_seal(s->refused, &p->seal, heard, s->num_refused);
    if (p->controller_seen && !p->controller_lost &&
        ++p->unanswered * p->cfg.period_us > p->cfg.plant.controller_timeout_us) {
        p->controller_lost = true; /* said once, when it latches */
        fprintf(stderr,
                "rig-plant: state %lld: no command accepted for %lld states (plant.controller_timeout_us = %lld): "
                "controller lost, zero held until the operator's reset or enable\n",
                (long long)p->k, (long long)p->unanswered, (long long)p->cfg.plant.controller_timeout_us);
    }
    if (p->controller_lost) s->fault |= RIG_STATE_T_FAULT_CONTROLLER_LOST;
    watchdog_published(&p->wd, p->k);
    p->buf_len = msg_state_encode(s, p->buf, sizeof p->buf);
    for (int i = 0; i < p->buf_len; i++) p->digest = (p->digest ^ p->buf[i]) * 0x100000001b3ull; /* FNV-1a */
    int64_t now_us = tick_monotonic_us();
    p->published_mono_us[p->k % PLANT_LATENCY_RING] = now_us;
    if (p->woke_mono_us) timing_add(&p->wake_to_publish, now_us - p->woke_mono_us);
    p->woke_mono_us = 0;
    if (p->last_publish_mono_us) timing_add(&p->lockstep_tick, now_us - p->last_publish_mono_us);
    else p->first_publish_mono_us = now_us;
    p->last_publish_mono_us = now_us;
    seal_publish_recorded(&p->seal, p->lcm_state, p->ch_state, p->buf, p->buf_len, tick_wall_us(), &p->record,
                          s->utime);
    /* lockstep: the loop's own record (cli_record) wrote it in the put, so a failure is seen at the
     * state that failed, and what is on disk is every state before it (the loop can wait; the
     * real-time one never does) */
    if (p->cli.lockstep && p->record_path && !p->record_failed && record_sync(&p->record)) {
        record_stats_t st;
        record_stats(&p->record, &st);
        p->record_failed = true;
        fprintf(stderr, "rig-plant: --record %s: state %lld: write failed: %s; stopping\n", p->record_path,
                (long long)p->k, strerror(st.write_errno));
    }
    int64_t wall_us = tick_wall_us();
    record_report_process(&p->record_report, &p->seal, p->lcm, s->utime, wall_us); /* after the state */
    peers_process(&p->peers, wall_us);
}

bool plant_offer_command(plant_t *p)
{
    p->pending = false;
    if (p->controller_lost || watchdog_offer(&p->wd, &p->incoming)) return false;
    p->controller_seen = true;
    p->unanswered = 0;
    int64_t seq = p->incoming.state_seq;
    if (p->k - seq < PLANT_LATENCY_RING)
        timing_add(&p->command_latency, p->arrival_mono_us - p->published_mono_us[seq % PLANT_LATENCY_RING]);
    return true;
}

/* Waits up to TIMEOUT_US for LCM or EXTRA_FD; handles what came. 1 something came, 0 timed out. */
static int wait_either(plant_t *p, int64_t timeout_us, int extra_fd, int (*on_extra)(plant_t *p, void *user),
                       void *user)
{
    int rc = bus_set_handle(&p->rx, extra_fd, timeout_us);
    if (rc < 0) return err_set(p->err, "LCM receive failed");
    if (rc == 2 && on_extra(p, user)) return -1;
    return rc > 0;
}

int plant_lockstep_wait(plant_t *p, int extra_fd, int (*on_extra)(plant_t *p, void *user), void *user)
{
    int64_t since = tick_monotonic_us(), quiet_since = since;
    while (!cli_stopping() && !p->peers.evicted) {
        int64_t now = tick_monotonic_us();
        peers_process(&p->peers, tick_wall_us());           /* a newcomer's hello is answered while we wait too */
        if (now - since > p->cfg.plant.lockstep_timeout_us) /* issue 12, W7: it waited forever */
            return err_set(p->err,
                           "lockstep: no command answering state %lld for %.1f s (plant.lockstep_timeout_us = %lld): "
                           "the controller is gone",
                           (long long)p->k, (double)(now - since) * 1e-6, (long long)p->cfg.plant.lockstep_timeout_us);
        int64_t left = quiet_since + p->cfg.plant.lockstep_resend_us - now;
        int rc = left > 0 ? wait_either(p, left, extra_fd, on_extra, user) : 0;
        if (rc < 0) return -1;
        if (rc == 0) { /* lost, or not yet listening: say state k again */
            seal_publish(&p->seal, p->lcm_state, p->ch_state, p->buf, p->buf_len, tick_wall_us());
            quiet_since = tick_monotonic_us();
            continue;
        }
        if (p->pending) {
            quiet_since = tick_monotonic_us();
            if (plant_offer_command(p) && p->wd.command.state_seq == p->k) {
                timing_add(&p->lockstep_wait, p->arrival_mono_us - p->published_mono_us[p->k % PLANT_LATENCY_RING]);
                return 1;
            }
        }
    }
    return 0;
}

void plant_close_bus(plant_t *p)
{
    cli_lane_close(p->lcm_state, p->lcm);
    if (p->command_on_lane) lane_close(&p->command_lane);
    lcm_destroy(p->lcm);
}

bool plant_done(const plant_t *p)
{
    return cli_stopping() || p->record_failed || p->peers.evicted ||
           (p->cfg.plant.duration_s > 0 && (double)plant_tick_us(p, p->k) * 1e-6 >= p->cfg.plant.duration_s - 1e-9);
}
