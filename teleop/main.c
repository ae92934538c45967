/* rig-teleop: streams joint targets from a CSV script at the configured rate, with the
 * script's slope as velocity feed-forward when teleop.feed_forward is set; or an expert's probe
 * scan (a CSV of time,psi,theta,phi,force,engage); or, live, the expert at the keyboard
 * (--interactive) or on a gamepad (--joystick DEV): teleop/live.h. --loop (teleop.loop) plays
 * a script again and again, its time running on. Each target names
 * the time of the next one, so a lockstep controller waits for a target that is late. Each target is
 * sent lead_us before it takes effect and carries that time as its utime, so the controller
 * holds it when the state of that time arrives. The clock is the plant's state time in
 * lockstep (the script starts at sim time 0) and the wall clock in real time. */
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <string.h>
#include <time.h>
#include "core/bus.h"
#include "rig/cli.h"
#include "core/link_auth.h"
#include "live.h"
#include "core/msg.h"
#include "rig_probe_target_t.h"
#include "core/script.h"
#include "core/tick.h"

typedef struct {
    rig_config_t cfg;
    cli_t cli;
    lcm_t *lcm;
    char ch_state[BUS_CHANNEL_LEN], ch_target[BUS_CHANNEL_LEN], ch_probe[BUS_CHANNEL_LEN];
    bool probe;                /* the script is an expert's probe scan: time,psi,theta,phi,force,engage */
    script_t script;
    int64_t start_us;          /* utime of script time 0; -1 until known */
    int64_t clock_us;          /* latest state utime (lockstep) */
    int64_t sample;            /* next sample index */
    int64_t end_sample;        /* INT64_MAX when looping */
    bool loop;
    msg_joint_target_t target;
    link_key_t key;
    bool sign;                 /* link.auth_key: sign every RIG_PROBE_TARGET */
    uint8_t buf[MSG_MAX_BYTES];
} teleop_t;

static int64_t sample_time_us(const teleop_t *t, int64_t n)
{
    return (int64_t)llround((double)n * 1e6 / t->cfg.teleop.rate_hz);
}

static void on_state(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    teleop_t *t = user;
    msg_state_t s;
    if (msg_state_decode(&s, rbuf->data, (int)rbuf->data_size)) return;
    if (t->start_us < 0) t->start_us = s.utime;
    t->clock_us = s.utime;
}

/* The script's time at stream time TS: the same, or wrapped when looping. */
static int64_t script_time(const teleop_t *t, int64_t ts)
{
    int64_t end = script_end_us(&t->script);
    return t->loop && end > 0 ? ts % end : ts;
}

/* When the sample after the current one takes effect (the stream's promise); -1 after the last. */
static int64_t next_utime(const teleop_t *t)
{
    if (t->loop) return t->start_us + sample_time_us(t, t->sample + 1);
    if (t->sample >= t->end_sample) return -1;
    return t->start_us + (t->sample + 1 == t->end_sample ? script_end_us(&t->script) : sample_time_us(t, t->sample + 1));
}

/* Publishes every sample due by NOW_US (script time leads by lead_us). */
static void send_due(teleop_t *t, int64_t now_us)
{
    for (; t->sample <= t->end_sample; t->sample++) {
        int64_t ts = sample_time_us(t, t->sample);
        if (t->sample == t->end_sample && !t->loop) ts = script_end_us(&t->script);   /* last row exactly */
        if (t->start_us + ts - t->cfg.teleop.lead_us > now_us) break;
        if (t->probe) {   /* the expert's dummy probe: orientation, force, engage */
            double v[SCRIPT_MAX_COLUMNS];
            script_sample(&t->script, script_time(t, ts), v, NULL);
            rig_probe_target_t m = { .utime = t->start_us + ts, .seq = t->sample, .psi = v[0], .theta = v[1],
                                     .phi = v[2], .contact_force = v[3], .engage = v[4] > 0.5,
                                     .next_utime = next_utime(t) };
            if (t->sign) link_sign(&t->key, &m);
            int n = rig_probe_target_t_encode(t->buf, 0, sizeof t->buf, &m);
            if (n > 0) lcm_publish(t->lcm, t->ch_probe, t->buf, n);
            continue;
        }
        script_sample(&t->script, script_time(t, ts), t->target.position,
                      t->cfg.teleop.feed_forward ? t->target.velocity : NULL);
        if (t->cfg.teleop.feed_forward) {
            /* acceleration: the change of the script's slope across half a sample either side */
            int64_t h = sample_time_us(t, 1) / 2;
            double pos[SCRIPT_MAX_COLUMNS], before[SCRIPT_MAX_COLUMNS], after[SCRIPT_MAX_COLUMNS];
            script_sample(&t->script, script_time(t, ts - h), pos, before);
            script_sample(&t->script, script_time(t, ts + h), pos, after);
            for (int j = 0; j < t->target.num_joints; j++)
                t->target.acceleration[j] = (after[j] - before[j]) / (2 * (double)h * 1e-6);
        }
        t->target.utime = t->start_us + ts;
        t->target.seq = t->sample;
        t->target.next_utime = next_utime(t);
        int n = msg_joint_target_encode(&t->target, t->buf, sizeof t->buf);
        lcm_publish(t->lcm, t->ch_target, t->buf, n);
    }
}

int main(int argc, char **argv)
{
    static teleop_t t;
    static const char *const extra[] = { "--script=FILE", "--loop", "--interactive", "--joystick=DEV", "--optional", NULL };
    const cli_spec_t spec = { "rig-teleop", "Streams targets: a CSV script (joints, or an expert's probe scan), or an expert live.", extra,
                              "  --script FILE     CSV script (default: teleop.script of the config)\n"
                              "  --loop            play the script again and again (teleop.loop)\n"
                              "  --interactive     the expert at this terminal: keys nudge the probe (real time)\n"
                              "  --joystick DEV    the expert on an evdev gamepad, e.g. /dev/input/event3 (real time)\n"
                              "  --optional        no script: say there is nothing to stream and exit 0, not 2\n" };
    cli_parse(&t.cli, &spec, argc, argv, &t.cfg);
    t.loop = t.cfg.teleop.loop || cli_extra(&t.cli, "--loop");

    char err[512];
    if ((t.sign = t.cfg.link.auth_key[0]) && link_key_load(&t.key, t.cfg.link.auth_key, err, sizeof err)) {
        fprintf(stderr, "rig-teleop: link.auth_key: %s\n", err);
        return 2;
    }
    bool interactive = cli_extra(&t.cli, "--interactive") != NULL;
    const char *joystick = cli_extra(&t.cli, "--joystick");
    if (interactive || joystick) {
        if (t.cli.lockstep) { fprintf(stderr, "rig-teleop: --interactive and --joystick run in real time, not --lockstep\n"); return 2; }
        if (strcmp(t.cfg.model_kind, "probe")) {
            fprintf(stderr, "rig-teleop: %s: rig.model = %s: --interactive and --joystick stream probe orientations (rig.model = probe)\n",
                    t.cli.config_path, t.cfg.model_kind);
            return 2;
        }
        if (!(t.lcm = cli_connect(&t.cli, &spec))) return 1;
        cli_ready(&t.cli, &spec);
        live_options_t o = { &t.cfg, t.lcm, bus_url(t.cli.lcm_url), t.sign ? &t.key : NULL, interactive, joystick };
        int rc = live_run(&o);
        lcm_destroy(t.lcm);
        return rc;
    }
    const char *path = cli_extra(&t.cli, "--script");
    if (!path) path = t.cfg.teleop.script;
    if (!path[0] && cli_extra(&t.cli, "--optional")) {
        fprintf(stderr, "rig-teleop: nothing to stream: no script (teleop.script is empty; --script FILE or "
                "--set teleop.script=FILE streams one)\n");
        return 0;
    }
    if (!path[0]) { fprintf(stderr, "rig-teleop: no script: pass --script FILE or set teleop.script\n"); return 2; }
    if (script_load(&t.script, path, err, sizeof err)) { fprintf(stderr, "rig-teleop: %s\n", err); return 2; }
    /* the script's columns are the rig's joints, in order, or an expert's probe scan */
    const model_t *m = &t.cfg.model.model;
    static const char *const probe_columns[] = { "psi", "theta", "phi", "force", "engage" };
    t.probe = t.script.num_columns == 5;
    for (int j = 0; t.probe && j < 5; j++) t.probe = !strcmp(t.script.names[j], probe_columns[j]);
    bool match = t.probe || t.script.num_columns == m->nq;
    for (int j = 0; match && !t.probe && j < m->nq; j++) match = !strcmp(t.script.names[j], m->joint_name[j]);
    if (!match) {
        char want[128] = "time";
        for (int j = 0; j < m->nq; j++) snprintf(want + strlen(want), sizeof want - strlen(want), ",%s", m->joint_name[j]);
        fprintf(stderr, "rig-teleop: %s: columns must be '%s' (or time,psi,theta,phi,force,engage) for rig %s (found %d columns, first '%s')\n",
                path, want, t.cfg.name, t.script.num_columns, t.script.names[0]);
        return 2;
    }

    if (!(t.lcm = cli_connect(&t.cli, &spec))) return 1;
    bus_channel(t.ch_state, t.cfg.channel_prefix, "RIG_STATE");
    bus_channel(t.ch_target, t.cfg.channel_prefix, "RIG_JOINT_TARGET");
    bus_channel(t.ch_probe, t.cfg.channel_prefix, "RIG_PROBE_TARGET");
    lcm_subscription_set_queue_capacity(lcm_subscribe(t.lcm, t.ch_state, on_state, &t), 1);

    cli_ready(&t.cli, &spec);
    t.target.num_joints = m->nq;
    for (int j = 0; j < m->nq; j++) t.target.velocity[j] = t.target.acceleration[j] = NAN;
    t.start_us = -1;
    /* the last sample is the script's end itself, so a script ends exactly where it says */
    t.end_sample = t.loop ? INT64_MAX : (int64_t)ceil((double)script_end_us(&t.script) * t.cfg.teleop.rate_hz / 1e6);

    if (t.cli.lockstep) {
        /* lockstep time starts at 0: what is due then goes out before the plant's first state
         * (the plant starts last), so that even state 0 is answered with the stream's target */
        t.start_us = 0;
        send_due(&t, 0);
        while (!cli_stopping() && t.sample <= t.end_sample) {
            if (bus_handle(t.lcm, 100000) < 0) { fprintf(stderr, "rig-teleop: LCM receive failed\n"); return 1; }
            if (t.start_us >= 0) send_due(&t, t.clock_us);
        }
    } else {
        t.start_us = tick_wall_us() + t.cfg.teleop.lead_us;   /* first sample takes effect after one lead */
        while (!cli_stopping() && t.sample <= t.end_sample) {
            int64_t next = t.start_us + sample_time_us(&t, t.sample) - t.cfg.teleop.lead_us;
            int64_t wait = next - tick_wall_us();
            if (wait > 0) bus_handle(t.lcm, wait);   /* sleeps, and keeps the state queue drained */
            send_due(&t, tick_wall_us());
        }
    }
    int finished = t.sample > t.end_sample;
    fprintf(stderr, "rig-teleop: %s after %lld targets\n", finished ? "script done" : "stopped", (long long)t.sample);
    script_free(&t.script);
    lcm_destroy(t.lcm);
    return 0;
}
