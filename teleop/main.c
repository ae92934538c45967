/* rig-teleop: streams joint targets from a CSV script at the configured rate, with the
 * script's slope as velocity feed-forward when teleop.feed_forward is set; or an expert's probe
 * scan (a CSV of time,psi,theta,phi,force,engage); or, live, the expert at the keyboard
 * (--interactive) or on a gamepad (--joystick DEV): teleop/live.h. --loop (teleop.loop) plays
 * a script again and again, its time running on. What is sent when is teleop/stream.h; this
 * file holds the command line, the bus and the wait. The clock is the plant's state time in
 * lockstep (the script starts at sim time 0) and the wall clock in real time. */
#include <stdbool.h>
#include <stdio.h>
#include <string.h>
#include <time.h>
#include "core/bus.h"
#include "rig/cli.h"
#include "core/link_auth.h"
#include "live.h"
#include "core/msg.h"
#include "core/record_report.h"
#include "rig_probe_target_t.h"
#include "core/script.h"
#include "core/tick.h"
#include "stream.h"

#define TELEOP_POLL_US 10000 /* longest wait, so that a silent plant is seen within it */
#define TELEOP_KEPT 64       /* targets kept as sent, for a lockstep resend */

/* A target as it was published (sealed): in lockstep a state the plant sends again means its
 * answer is late, perhaps for a target lost on the way, so those not yet in effect go again. */
typedef struct {
    int64_t utime;
    const char *channel;
    int len; /* 0: empty */
    uint8_t bytes[MSG_MAX_BYTES + SEAL_BYTES];
} kept_target_t;

typedef struct {
    rig_config_t cfg;
    cli_t cli;
    lcm_t *lcm;
    lcm_t *lcm_state; /* the state's lane (core/bus.h; without lanes: lcm), the only one it listens to */
    char ch_state[BUS_CHANNEL_LEN], ch_target[BUS_CHANNEL_LEN], ch_probe[BUS_CHANNEL_LEN];
    script_t script;
    stream_t stream;
    int64_t clock_us;     /* latest state utime (lockstep) */
    seal_binding_t plant; /* the plant whose states it follows (the first heard; another once it is silent) */
    /* the plant's liveness (issue 12, D4): a silent plant is said on stderr and the stream holds */
    int64_t last_state_mono_us; /* 0 until the first state */
    int64_t silent_after_us;    /* controller.state_timeout_us (lockstep: at least controller.lockstep_wait_us) */
    bool holding;
    link_key_t key;
    bool sign;                       /* link.auth_key: sign every RIG_PROBE_TARGET */
    seal_t seal;                     /* the bus's (core/seal.h) */
    record_t record;                 /* --record: every target published (core/record.h) */
    record_report_t report;          /* its health on RIG_RECORD (core/record_report.h) */
    peers_t peers;                   /* its hello, and the rig's other processes heard (rig/peers.h) */
    kept_target_t kept[TELEOP_KEPT]; /* the newest sent, for a lockstep resend */
    int kept_next;
    int64_t last_seq; /* of the newest state; -1 before one */
    int64_t resent;   /* targets sent again */
    uint8_t buf[MSG_MAX_BYTES];
} teleop_t;

/* The plant followed has been silent past the timeout at NOW (monotonic); never before a state. */
static bool plant_quiet(const teleop_t *t, int64_t now)
{
    return t->last_state_mono_us && now - t->last_state_mono_us > t->silent_after_us;
}

static void on_state(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    teleop_t *t = user;
    msg_state_t s;
    seal_sender_t from;
    int len = seal_open(&t->seal, SEAL_CH_STATE, channel, rbuf->data, (int)rbuf->data_size, tick_wall_us(), &from);
    if (len < 0 || msg_state_decode(&s, rbuf->data, len)) return;
    /* one plant's clock: a second plant's states (its own sim time, in lockstep) would pull the
     * stream's clock back and forth; another is taken once the one followed has gone silent */
    if (!seal_follow(&t->plant, &from, plant_quiet(t, tick_monotonic_us()))) return;
    if (t->cli.lockstep && s.seq == t->last_seq) /* sent again: its answer is late */
        for (int i = 0; i < TELEOP_KEPT; i++) {
            const kept_target_t *k = &t->kept[i];
            if (!k->len || k->utime < s.utime) continue; /* in effect already: not what it waits for */
            lcm_publish(t->lcm, k->channel, k->bytes, (unsigned)k->len);
            t->resent++;
        }
    t->last_seq = s.seq;
    t->clock_us = s.utime;
    t->last_state_mono_us = tick_monotonic_us();
}

/* Whether to hold: the plant has been silent past the timeout. Said once when the stream holds and
 * once when states come again; SINCE_US is when the hold began (monotonic). */
static bool plant_silent(teleop_t *t, int64_t *since_us)
{
    int64_t now = tick_monotonic_us(), silence = now - t->last_state_mono_us;
    bool silent = plant_quiet(t, now);
    if (silent && !t->holding) {
        fprintf(stderr, "rig-teleop: no state from the plant for %lld ms: holding the last target, streaming stopped\n",
                (long long)(silence / 1000));
        *since_us = now;
    } else if (!silent && t->holding) {
        fprintf(stderr, "rig-teleop: states again after %.2f s: streaming on from where it held\n",
                (double)(now - *since_us) * 1e-6);
    }
    t->holding = silent;
    return silent;
}

/* Publishes the N bytes in t->buf on CHANNEL, sealed and recorded, and keeps them (a target
 * taking effect at UTIME) for a resend. */
static void publish_target(teleop_t *t, const char *channel, int n, int64_t utime)
{
    int64_t now = tick_wall_us();
    kept_target_t *k = &t->kept[t->kept_next];
    if (n > 0 && n <= MSG_MAX_BYTES) {
        memcpy(k->bytes, t->buf, (size_t)n);
        int sealed = seal_append(&t->seal, channel, k->bytes, n, (int)sizeof k->bytes, now);
        k->len = sealed > 0 ? sealed : 0;
        k->utime = utime, k->channel = channel;
        if (k->len) {
            t->kept_next = (t->kept_next + 1) % TELEOP_KEPT;
            lcm_publish(t->lcm, channel, k->bytes, (unsigned)k->len);
            record_put(&t->record, channel, now, k->bytes, k->len);
        }
    }
    record_report_process(&t->report, &t->seal, t->lcm, now, now);
}

static void publish_joint_target(void *user, const msg_joint_target_t *m)
{
    teleop_t *t = user;
    publish_target(t, t->ch_target, msg_joint_target_encode(m, t->buf, sizeof t->buf), m->utime);
}

/* the expert's dummy probe: orientation, force, engage */
static void publish_probe_target(void *user, const rig_probe_target_t *target)
{
    teleop_t *t = user;
    rig_probe_target_t m = *target;
    if (t->sign) link_sign(&t->key, &m);
    publish_target(t, t->ch_probe, rig_probe_target_t_encode(t->buf, 0, sizeof t->buf, &m), m.utime);
}

static const char *const extra_options[] = { "--script=FILE", "--loop", "--interactive", "--joystick=DEV", "--optional",
                                             "--record=FILE", NULL };
static const cli_spec_t spec = {
    "rig-teleop", "Streams targets: a CSV script (joints, or an expert's probe scan), or an expert live.",
    extra_options,
    "  --script FILE     CSV script (default: teleop.script of the config)\n"
    "  --loop            play the script again and again (teleop.loop)\n"
    "  --interactive     the expert at this terminal: keys nudge the probe (real time)\n"
    "  --joystick DEV    the expert on an evdev gamepad, e.g. /dev/input/event3 (real time)\n"
    "  --optional        no script: say there is nothing to stream and exit 0, not 2\n"
    "  --record FILE     write every target it publishes to an LCM log (through a ring of\n"
    "                    record.ring_bytes: the stream never waits)\n"
};

/* --interactive or --joystick DEV: the expert live, in real time on a probe rig; the exit status. */
/* The bus and the state's lane: 0, or -1 after a message on stderr. */
static int open_bus(teleop_t *t)
{
    if (!(t->lcm = cli_connect(&t->cli, &spec))) return -1;
    if ((t->lcm_state = cli_lane(&t->cli, &spec, &t->cfg, t->lcm, BUS_LANE_STATE, true))) return 0;
    lcm_destroy(t->lcm);
    return -1;
}

static void close_bus(teleop_t *t)
{
    cli_lane_close(t->lcm_state, t->lcm);
    lcm_destroy(t->lcm);
}

static int run_live(teleop_t *t, bool interactive, const char *joystick)
{
    if (t->cli.lockstep) {
        fprintf(stderr, "rig-teleop: --interactive and --joystick run in real time, not --lockstep\n");
        return 2;
    }
    if (strcmp(t->cfg.model_kind, "probe")) {
        fprintf(stderr,
                "rig-teleop: %s: rig.model = %s: --interactive and --joystick stream probe orientations "
                "(rig.model = probe)\n",
                t->cli.config_path, t->cfg.model_kind);
        return 2;
    }
    if (open_bus(t)) return 1;
    cli_ready(&t->cli, &spec);
    live_options_t o = {
        &t->cfg,  t->lcm,     t->lcm_state, bus_url(t->cli.lcm_url), t->sign ? &t->key : NULL, &t->seal, interactive,
        joystick, &t->record, &t->report
    };
    int rc = live_run(&o);
    if (record_close(&t->record) && !rc) rc = 1;
    close_bus(t);
    return rc;
}

/* The script (--script, else teleop.script) loaded and its stream set up: true, or false with
 * the exit status in *STATUS (0 with --optional and no script, after saying so). */
static bool prepare_stream(teleop_t *t, int *status)
{
    char err[ERR_LEN];
    const char *path = cli_extra(&t->cli, "--script");
    if (!path) path = t->cfg.teleop.script;
    *status = 2;
    if (!path[0] && cli_extra(&t->cli, "--optional")) {
        fprintf(stderr, "rig-teleop: nothing to stream: no script (teleop.script is empty; --script FILE or "
                        "--set teleop.script=FILE streams one)\n");
        *status = 0;
        return false;
    }
    if (!path[0]) {
        fprintf(stderr, "rig-teleop: no script: pass --script FILE or set teleop.script\n");
        return false;
    }
    if (script_load(&t->script, path, err)) {
        fprintf(stderr, "rig-teleop: %s\n", err);
        return false;
    }
    /* the script's columns are the rig's joints, in order, or an expert's probe scan */
    const stream_config_t sc = { &t->script,
                                 &t->cfg.model.model,
                                 t->cfg.name,
                                 t->cfg.teleop.rate_hz,
                                 t->cfg.teleop.lead_us,
                                 t->cfg.teleop.feed_forward,
                                 t->cfg.teleop.loop || cli_extra(&t->cli, "--loop"),
                                 publish_joint_target,
                                 publish_probe_target,
                                 t };
    if (stream_init(&t->stream, &sc, err)) {
        fprintf(stderr, "rig-teleop: %s: %s\n", path, err);
        return false;
    }
    return true;
}

/* Lockstep: the stream on the plant's state time, until done or stopped; -1 when LCM fails. */
static int stream_lockstep(teleop_t *t)
{
    /* lockstep time starts at 0: what is due then goes out before the plant's first state
     * (the plant starts last), so that even state 0 is answered with the stream's target */
    stream_start(&t->stream, 0);
    stream_process(&t->stream, 0);
    int64_t held_since = 0;
    while (!cli_stopping() && !stream_done(&t->stream) && !t->peers.evicted) {
        if (bus_handle(t->lcm_state, TELEOP_POLL_US) < 0) return -1;
        if (!plant_silent(t, &held_since)) stream_process(&t->stream, t->clock_us); /* sim time: nothing to shift */
        /* a controller that joins now is owed the stream from the next target on */
        peers_set_stream(&t->peers, t->peers.self.stream, stream_due_us(&t->stream) + t->cfg.teleop.lead_us);
        peers_process(&t->peers, tick_wall_us());
    }
    return 0;
}

/* Real time: the stream on the wall clock, until done or stopped. */
static void stream_real_time(teleop_t *t)
{
    stream_start(&t->stream, tick_wall_us() + t->cfg.teleop.lead_us); /* first sample takes effect after one lead */
    int64_t held_since = 0;
    for (int64_t due = stream_due_us(&t->stream); !cli_stopping() && !stream_done(&t->stream) && !t->peers.evicted;) {
        int64_t wait = t->holding ? TELEOP_POLL_US : due - tick_wall_us(); /* holding: nothing is due */
        if (wait > TELEOP_POLL_US) wait = TELEOP_POLL_US; /* the plant's silence is seen within one poll */
        if (wait > 0) bus_handle(t->lcm_state, wait);     /* sleeps, and keeps the state queue drained */
        peers_process(&t->peers, tick_wall_us());
        bool was_holding = t->holding;
        if (plant_silent(t, &held_since)) continue;
        /* the script goes on from where it held, not from where the wall clock has got to */
        if (was_holding) stream_shift(&t->stream, tick_monotonic_us() - held_since);
        due = stream_process(&t->stream, tick_wall_us());
    }
}

int main(int argc, char **argv)
{
    static teleop_t t;
    t.last_seq = -1;
    cli_parse(&t.cli, &spec, argc, argv, &t.cfg);
    char err[ERR_LEN];
    if ((t.sign = t.cfg.link.auth_key[0]) && link_key_load(&t.key, t.cfg.link.auth_key, err)) {
        fprintf(stderr, "rig-teleop: link.auth_key: %s\n", err);
        return 2;
    }
    if (cli_seal(&t.seal, SEAL_TELEOP, &t.cfg, &spec)) return 2;
    bool interactive = cli_extra(&t.cli, "--interactive") != NULL;
    const char *joystick = cli_extra(&t.cli, "--joystick");
    if (cli_record(&t.record, &t.cli, &t.cfg, &spec)) return 1;
    record_report_init(&t.report, &t.record, "teleop", t.cfg.channel_prefix);
    if (interactive || joystick) return run_live(&t, interactive, joystick);
    int status;
    if (!prepare_stream(&t, &status)) return status;

    if (open_bus(&t)) return 1;
    bus_channel(t.ch_state, t.cfg.channel_prefix, "RIG_STATE");
    bus_channel(t.ch_target, t.cfg.channel_prefix, "RIG_JOINT_TARGET");
    bus_channel(t.ch_probe, t.cfg.channel_prefix, "RIG_PROBE_TARGET");
    lcm_subscription_set_queue_capacity(lcm_subscribe(t.lcm_state, t.ch_state, on_state, &t), 1);
    t.silent_after_us = t.cfg.controller.state_timeout_us;
    if (t.cli.lockstep && t.cfg.controller.lockstep_wait_us > t.silent_after_us)
        t.silent_after_us = t.cfg.controller.lockstep_wait_us; /* as the controller's: a slow plant is no danger */
    cli_ready(&t.cli, &spec);
    /* lockstep: the first targets go out once the controller listens, and the hello tells it from
     * when the stream is owed (its state 0 then waits for them, wherever each process runs) */
    stream_start(&t.stream, 0);
    const cli_peers_t how = { .wait = t.cli.lockstep ? PEER_BIT(SEAL_CONTROLLER) : 0,
                              .stream = t.stream.probe ? RIG_HELLO_T_STREAM_PROBE : RIG_HELLO_T_STREAM_JOINT,
                              .stream_from_us = t.cli.lockstep ? stream_due_us(&t.stream) + t.cfg.teleop.lead_us : -1 };
    int peers = cli_peers(&t.peers, &t.cli, &spec, &t.cfg, t.lcm, &t.seal, SEAL_TELEOP, &how);
    if (peers) {
        close_bus(&t);
        return peers < 0 ? 1 : 0;
    }
    if (!t.cli.lockstep) stream_real_time(&t);
    else if (stream_lockstep(&t)) {
        fprintf(stderr, "rig-teleop: LCM receive failed\n");
        return 1;
    }
    bool evicted = cli_peers_evicted(&t.peers, &t.cli, &spec); /* the older one under the prefix stays */
    if (t.resent) fprintf(stderr, "rig-teleop: %lld targets sent again, for states sent again\n", (long long)t.resent);
    fprintf(stderr, "rig-teleop: %s after %lld targets\n", stream_done(&t.stream) ? "script done" : "stopped",
            (long long)stream_sent(&t.stream));
    script_free(&t.script);
    close_bus(&t);
    return record_close(&t.record) || evicted ? 1 : 0; /* what was lost was said */
}
