/* rig-controller: runs the rig's loops once per RIG_STATE and answers it with one RIG_COMMAND
 * (the core: controller.h). A wait timeout serves only as the stale-state watchdog and keeps
 * RIG_STATUS going when the plant is silent; each fault is said on stderr as it latches.
 *
 * --shadow (scripts/replay.sh): the same loop on a replayed log, answering on shadow channels
 * (PREFIX SHADOW_RIG_COMMAND, PREFIX SHADOW_RIG_STATUS) so that it can never drive a plant. The
 * only other differences: a deep state queue (a log player does not wait for us), and the
 * stale-state watchdog on the states' clock instead of the wall clock. docs/replay.md */
#include <stdio.h>
#include <string.h>
#include "core/outfile.h"
#include "core/bus.h"
#include "core/tick.h"
#include "rig/cli.h"
#include "controller.h"
#include "rig_status_t.h"

#define SHADOW_PREFIX "SHADOW_" /* shadow mode: PREFIX SHADOW_RIG_COMMAND, PREFIX SHADOW_RIG_STATUS */
#define SHADOW_STATE_QUEUE 1000 /* shadow mode: states LCM may queue for us (1 s at 1 kHz) */
/* live: room for a burst, so that a datagram arriving just before the plant's state (a foreign
 * one, refused in a few us) does not make LCM drop the state */
#define LIVE_STATE_QUEUE 16
/* Real time: datagrams handled in one tick's period at most. A flood must not keep the loop
 * busy: a SCHED_FIFO loop that never sleeps uses up the kernel's real-time share, and every
 * real-time thread, the plant's too, is then stopped for tens of ms (issue 12, W5). A period
 * brings one state, and now and then a target, an operator's action, a status. */
#define CONTROLLER_MESSAGES_PER_PERIOD 32

static void on_state(const lcm_recv_buf_t *rbuf, const char *channel, void *c)
{
    controller_on_state(c, rbuf->data, (int)rbuf->data_size, tick_monotonic_us(), tick_wall_us());
}

static void on_target(const lcm_recv_buf_t *rbuf, const char *channel, void *c)
{
    controller_on_target(c, rbuf->data, (int)rbuf->data_size);
}

static void on_probe_target(const lcm_recv_buf_t *rbuf, const char *channel, void *c)
{
    controller_on_probe_target(c, rbuf->data, (int)rbuf->data_size);
}

static void on_operator(const lcm_recv_buf_t *rbuf, const char *channel, void *c)
{
    controller_on_operator(c, rbuf->data, (int)rbuf->data_size);
}

static void on_record(const lcm_recv_buf_t *rbuf, const char *channel, void *c)
{
    controller_on_record(c, rbuf->data, (int)rbuf->data_size);
}

static void on_hello(void *c, const msg_hello_t *h) { controller_on_hello(c, h); }

static void on_status(const lcm_recv_buf_t *rbuf, const char *channel, void *c)
{
    controller_on_status(c, rbuf->data, (int)rbuf->data_size);
}

/* Says each new fault on stderr as it latches (once: it holds until a reset), with its reason. */
static void say_faults(controller_t *c, int32_t *said)
{
    int32_t fresh = c->modes.fault & ~*said;
    *said = c->modes.fault;
    if (!fresh) return;
    char plant[48] = "";
    if (fresh & RIG_STATUS_T_FAULT_PLANT)
        snprintf(plant, sizeof plant, " (plant fault bits 0x%x)", c->last_plant_fault);
    fprintf(stderr, "rig-controller: state %lld: %s:%s%s%s%s%s%s: holding, commands zero until reset and enable\n",
            (long long)c->last_seq, c->modes.mode == RIG_STATUS_T_MODE_ESTOP ? "ESTOP" : "FAULT",
            fresh & RIG_STATUS_T_FAULT_STATE_STALE ? " state stale" : "",
            fresh & RIG_STATUS_T_FAULT_STATE_INVALID ? " state invalid" : "",
            fresh & RIG_STATUS_T_FAULT_PLANT ? " plant" : "", plant, c->fault_why[0] ? ": " : "", c->fault_why);
    c->fault_why[0] = 0;
}

/* 0, or -1 after saying on stderr why the file is not whole. */
static int write_stats(const controller_t *c, const char *path)
{
    char err[ERR_LEN];
    FILE *f = outfile_open(path, err);
    if (f) controller_stats_json(c, f);
    if (!f || outfile_close(f, path, err)) {
        fprintf(stderr, "rig-controller: --stats %s\n", err);
        return -1;
    }
    return 0;
}

int main(int argc, char **argv)
{
    static rig_config_t cfg;
    static cli_t cli;
    static controller_t c;
    static record_t record;
    static const char *const extra[] = { "--stats=FILE", "--shadow", "--shadow-channel=NAME", "--record=FILE", NULL };
    static const char help[] = "  --stats FILE      write timing statistics as JSON at exit\n"
                               "  --record FILE     write every RIG_COMMAND and RIG_STATUS it publishes to an LCM log\n"
                               "                    (through a ring of record.ring_bytes: the loop never waits)\n"
                               "  --shadow          replay (scripts/replay.sh): answer on PREFIX" SHADOW_PREFIX
                               "RIG_COMMAND\n"
                               "                    and report on PREFIX" SHADOW_PREFIX
                               "RIG_STATUS, never on the live channels\n"
                               "  --shadow-channel NAME  with --shadow: the channel for the commands instead\n";
    const cli_spec_t spec = { "rig-controller", "Answers each RIG_STATE with a RIG_COMMAND from the rig's loops.",
                              extra, help };
    cli_parse(&cli, &spec, argc, argv, &cfg);
    bool shadow = cli_extra(&cli, "--shadow") != NULL;
    const char *shadow_channel = cli_extra(&cli, "--shadow-channel");
    if (shadow_channel) { /* never a channel the plant or the controller itself listens to */
        char live_command[BUS_CHANNEL_LEN], live_state[BUS_CHANNEL_LEN];
        bus_channel(live_command, cfg.channel_prefix, "RIG_COMMAND");
        bus_channel(live_state, cfg.channel_prefix, "RIG_STATE");
        bool live = !strcmp(shadow_channel, live_command) || !strcmp(shadow_channel, live_state);
        if (!shadow || live || !shadow_channel[0] || strlen(shadow_channel) >= BUS_CHANNEL_LEN) {
            fprintf(stderr, "rig-controller: --shadow-channel %s: %s\n", shadow_channel,
                    !shadow ? "needs --shadow"
                    : live  ? "is a live channel"
                            : "not a channel name (1 to 63 characters)");
            return 2;
        }
    }
    char err[ERR_LEN];
    const controller_options_t opt = { cli.lockstep, shadow };
    if (controller_init(&c, &cfg, &opt, err)) {
        fprintf(stderr, "rig-controller: %s\n", err);
        return 2;
    }
    if (cli_record(&record, &cli, &cfg, &spec)) return 1;
    if (cli_extra(&cli, "--record")) c.record = &record;
    lcm_t *lcm = cli_connect(&cli, &spec);
    if (!lcm) return 1;
    /* a replay plays its log on one URL: a shadow takes everything from there */
    lcm_t *lcm_command = shadow ? lcm : cli_lane(&cli, &spec, &cfg, lcm, BUS_LANE_COMMAND, false);
    if (!lcm_command) return 1;
    bus_set_t rx = { 0 };
    bus_set_add(&rx, lcm);
    const char *prefix = cfg.channel_prefix;
    char ch_state[BUS_CHANNEL_LEN], ch_command[BUS_CHANNEL_LEN], ch_target[BUS_CHANNEL_LEN], ch_probe[BUS_CHANNEL_LEN],
        ch_operator[BUS_CHANNEL_LEN], ch_status[BUS_CHANNEL_LEN];
    bus_channel(ch_state, prefix, "RIG_STATE");
    bus_channel(ch_command, prefix, "RIG_COMMAND");
    bus_channel(ch_target, prefix, "RIG_JOINT_TARGET");
    bus_channel(ch_probe, prefix, "RIG_PROBE_TARGET");
    bus_channel(ch_operator, prefix, "RIG_OPERATOR");
    bus_channel(ch_status, prefix, "RIG_STATUS");
    if (shadow) {
        char shadow_prefix[BUS_CHANNEL_LEN];
        snprintf(shadow_prefix, sizeof shadow_prefix, "%s" SHADOW_PREFIX, prefix);
        bus_channel(ch_command, shadow_prefix, "RIG_COMMAND");
        bus_channel(ch_status, shadow_prefix, "RIG_STATUS");
        if (shadow_channel) snprintf(ch_command, sizeof ch_command, "%s", shadow_channel);
        fprintf(stderr, "rig-controller: shadow mode: commands on %s, status on %s\n", ch_command, ch_status);
    }
    controller_bus(&c, lcm, lcm_command, ch_command, ch_status);
    /* Shadow: a log player does not wait for us, so a burst of states must queue, not be lost
     * (the order of every message is the log's either way). */
    static lane_t state_lane; /* with lanes: the state's, read by the loop itself */
    int on_lane = shadow ? 0 : cli_lane_reader(&state_lane, &cli, &spec, &cfg, BUS_LANE_STATE, ch_state, on_state, &c);
    if (on_lane < 0) return 1;
    if (on_lane) bus_set_add_lane(&rx, &state_lane), c.state_lane = &state_lane;
    else
        lcm_subscription_set_queue_capacity(lcm_subscribe(lcm, ch_state, on_state, &c),
                                            shadow ? SHADOW_STATE_QUEUE : LIVE_STATE_QUEUE);
    lcm_subscribe(lcm, ch_target, on_target, &c);
    lcm_subscribe(lcm, ch_probe, on_probe_target, &c);
    lcm_subscribe(lcm, ch_operator, on_operator, &c);
    /* a second controller on the live bus says so on RIG_STATUS (a replay's log holds the
     * recorded controller's: not a second one) */
    if (!shadow) lcm_subscription_set_queue_capacity(lcm_subscribe(lcm, ch_status, on_status, &c), 4);
    /* the plant's and teleop's record health, for RIG_STATUS (a replay's are the log's: old news) */
    if (!shadow) lcm_subscription_set_queue_capacity(lcm_subscribe(lcm, c.ch_in[SEAL_CH_RECORD], on_record, &c), 4);
    cli_ready(&cli, &spec);
    /* a replay plays the recorded processes' hellos: a shadow is nobody's peer */
    static peers_t peers;
    const cli_peers_t how = { .stream_from_us = -1, .on_peer = on_hello, .user = &c };
    int rc = shadow ? 0 : cli_peers(&peers, &cli, &spec, &cfg, lcm, &c.seal, SEAL_CONTROLLER, &how);
    if (rc < 0) {
        controller_close(&c);
        return 1;
    }
    rc = 0; /* stopped while starting: the loop ends at once, the stats are written as ever */
    int32_t faults_said = 0;
    /* real time: at most CONTROLLER_MESSAGES_PER_PERIOD waits that handled datagrams a tick's period (each
     * handles at most one per handle: the bus, the state's lane) */
    bool budgeted = !cli.lockstep && !shadow;
    int64_t window_end = 0;
    int handled = 0;
    while (!cli_stopping() && !peers.evicted) {
        int64_t now = tick_monotonic_us();
        if (now >= window_end) window_end = now + cfg.period_us, handled = 0;
        if (budgeted && handled >= CONTROLLER_MESSAGES_PER_PERIOD) {
            tick_sleep_until(window_end);
            controller_tick(&c, tick_monotonic_us());
            continue;
        }
        int n = bus_set_handle(&rx, -1, controller_wait_us(&c));
        handled += n > 0;
        if (n < 0) {
            fprintf(stderr, "rig-controller: LCM receive failed\n");
            rc = 1;
            break;
        }
        controller_tick(&c, tick_monotonic_us());
        if (!shadow) peers_process(&peers, tick_wall_us());
        if (c.modes.fault != faults_said) say_faults(&c, &faults_said);
    }
    if (cli_peers_evicted(&peers, &cli, &spec)) rc = 1; /* the older one under the prefix stays */
    const char *stats = cli_extra(&cli, "--stats");
    if (stats && write_stats(&c, stats)) rc = 1;
    fprintf(stderr, "rig-controller: %lld commands, %lld states refused, %lld missed\n", (long long)c.command.seq,
            (long long)c.rejected_state, (long long)c.missed_states);
    if (shadow) /* scripts/replay.sh reads this line to say why a command has no shadow */
        fprintf(stderr,
                "rig-controller: shadow: %lld commands on %s, %lld targets refused or never came, "
                "%lld operator inputs refused\n",
                (long long)c.command.seq, c.ch_command, (long long)c.rejected_target, (long long)c.rejected_operator);
    if (record_close(&record)) rc = 1; /* what was lost was said */
    controller_close(&c);
    if (on_lane) lane_close(&state_lane);
    cli_lane_close(lcm_command, lcm);
    lcm_destroy(lcm);
    return rc;
}
