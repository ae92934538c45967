/* controller.h - rig-controller's core: runs the rig's loops once per RIG_STATE and answers it
 * with one RIG_COMMAND (sense -> compute -> actuate on one path, like libfranka), keeps the mode
 * machine (RIG_OPERATOR, the plant's faults, the stale-state watchdog) and reports RIG_STATUS.
 * Caller-owned, time injected: the caller hands it each message's bytes with the time it came
 * (controller_on_*) and calls controller_tick after each wait; main.c owns the command line,
 * the subscriptions and the wait. Without a bus (lcm NULL) nothing is published and the last
 * command and status stay readable in the struct (unit tests).
 *
 * Lockstep: a state is answered only once the target streams have delivered what they
 * promised for its time (or after controller.lockstep_wait_us). Shadow (scripts/replay.sh,
 * docs/replay.md): the stale-state watchdog runs on the states' clock instead of the wall
 * clock. Nothing after controller_init allocates. */
#ifndef HILRIG_CONTROLLER_H
#define HILRIG_CONTROLLER_H

#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <lcm/lcm.h>
#include "modes.h"
#include "probe_intake.h"
#include "targets.h"
#include "core/bus.h"
#include "core/link_auth.h"
#include "core/msg.h"
#include "core/timing.h"
#include "laws/law.h"
#include "rig/rig_config.h"
#include "core/err.h"

#define CONTROLLER_MAX_LAWS 4
#define CONTROLLER_LOCKSTEP_POLL_US 1000 /* how often a lockstep wait for a target checks its timeout */
#define CONTROLLER_AT_REST 1e-3          /* |joint rate| below which a law may be switched while enabled */

typedef struct {
    bool lockstep; /* sim time: wait for promised targets, no lateness */
    bool shadow;   /* replay: the stale-state watchdog on the states' clock */
} controller_options_t;

typedef struct {
    const rig_config_t *cfg; /* the caller's, for the controller's lifetime */
    controller_options_t opt;
    int64_t state_timeout_us;      /* controller.state_timeout_us (lockstep: at least the wait) */
    lcm_t *lcm;                    /* NULL: publish nothing */
    lcm_t *lcm_command;            /* the command's lane (core/bus.h; without lanes: lcm) */
    record_t *record;              /* --record: what it publishes, as published (NULL: none) */
    const struct lane *state_lane; /* with lanes: the state's, read by the loop (its counts in the stats) */
    char ch_command[BUS_CHANNEL_LEN], ch_status[BUS_CHANNEL_LEN];
    int64_t (*monotonic_us)(void); /* times a step's computation (tick_monotonic_us) */
    int64_t (*wall_us)(void);      /* dates what arrives, for the seal's window (tick_wall_us) */
    seal_t seal;                   /* the bus's seal: who sent each message, may it act (core/seal.h) */
    char ch_in[SEAL_NUM_CHANNELS][BUS_CHANNEL_LEN]; /* the channels it hears, by kind */
    seal_binding_t plant;                           /* the plant whose states it answers: the first heard after start
                                      or an enable (the handover) */
    char plant_name[MSG_SOURCE_LEN], second_source[MSG_SOURCE_LEN];
    seal_sender_t other_controller; /* the newest other controller heard on RIG_STATUS */
    /* RIG_RECORD: the newest record health of each other process heard (the bound plant, any
     * teleop), relayed on RIG_STATUS.records after the controller's own; the oldest gives way */
    struct {
        seal_sender_t who;
        msg_record_health_t health;
    } heard_records[MSG_MAX_RECORDS - 1];
    int num_heard_records;

    modes_t modes;
    law_t laws[CONTROLLER_MAX_LAWS]; /* controller.law first, then controller.laws */
    int num_laws;
    law_t *law; /* the one in effect */
    targets_t targets;
    double hold_position[MSG_MAX_JOINTS]; /* reference while no target is in effect */

    bool state_pending;
    msg_state_t state;
    /* the encodings of the pending and the last answered state: a lockstep resend must be the
     * same bytes (the plant says its state again), anything else with that seq is refused */
    uint8_t pending_bytes[MSG_MAX_BYTES], answered_bytes[MSG_MAX_BYTES];
    int pending_len, answered_len;
    int64_t wake_mono_us, wake_wall_us, last_state_mono_us;
    int64_t last_seq, last_utime;
    int32_t last_plant_fault;
    bool have_state;

    msg_command_t command; /* the last one sent; command.seq counts them */
    uint8_t buf[MSG_MAX_BYTES];
    int buf_len;
    int64_t next_status_utime, status_seq;
    uint8_t status_buf[MSG_MAX_BYTES];
    int status_len;           /* the last RIG_STATUS encoded */
    int64_t waiting_since_us; /* lockstep: waiting for a promised target since (monotonic) */
    /* Supervision (issue 12, D4, W6): while the plant is silent RIG_STATUS goes on at its period
     * on the monotonic clock; a wake-up later than the wait asked by more than the state timeout
     * means this process was frozen (SIGSTOP, a stalled host) and it faults while enabled. */
    int64_t next_silent_status_us, expected_wake_us, last_tick_us;
    char fault_why[96]; /* why the newest fault of the controller's own came, for main.c to say */

    probe_intake_t probe; /* RIG_PROBE_TARGET: checked, the newest kept */
    link_key_t link_key;  /* link.auth_key, in authenticated mode */
    int64_t rejected_state, rejected_target, rejected_operator, missed_states, missed_deadlines;
    int64_t late_states; /* older than one answered or waiting: a resend overtaken, a reordered datagram */
    timing_hist_t lateness, compute;
    /* The critical path (docs/timing.md): a state's seal sent_us -> its arrival (wall clock,
     * one host); the arrival -> the command handed to LCM (compute: -> after the publish). */
    timing_hist_t state_transit, wake_to_command;
} controller_t;

/* The laws of CFG (controller.law, controller.laws, their sections of cfg->doc) with their own
 * checks, the bus's seal and the link key, the mode machine (DISABLED). Returns 0, or -1 with a one-line message
 * naming the cause (the controller then holds nothing). */
int controller_init(controller_t *c, const rig_config_t *cfg, const controller_options_t *opt, char err[ERR_LEN]);
/* Publishes commands on CH_COMMAND through LCM_COMMAND (the command's lane, or LCM) and status on
 * CH_STATUS through LCM (NULL: nowhere). */
void controller_bus(controller_t *c, lcm_t *lcm, lcm_t *lcm_command, const char *ch_command, const char *ch_status);
void controller_close(controller_t *c);

/* The messages, as received (bytes) at MONO_US / WALL_US (monotonic and wall clocks, us). Each
 * is opened by the seal first (refused: counted there and in rejected_*), then decoded: one that
 * does not decode, or is refused, is counted (rejected_*, probe.count). A state from another
 * plant than the bound one is refused and named (second_source). */
void controller_on_state(controller_t *c, const void *data, int len, int64_t mono_us, int64_t wall_us);
void controller_on_target(controller_t *c, const void *data, int len);
void controller_on_probe_target(controller_t *c, const void *data, int len);
void controller_on_operator(controller_t *c, const void *data, int len);
/* RIG_HELLO of a peer (rig/peers.h): in lockstep, a teleop's announced stream is owed from its
 * first target's time, so that state 0 waits for it wherever the teleop runs. */
void controller_on_hello(controller_t *c, const msg_hello_t *h);
/* RIG_RECORD: a plant's (the bound one's) or teleop's record health, kept for RIG_STATUS. */
void controller_on_record(controller_t *c, const void *data, int len);
/* RIG_STATUS as heard on the live channel: another controller's is named (second_source). */
void controller_on_status(controller_t *c, const void *data, int len);

/* After each wait, at NOW_US (monotonic): a wake-up far later than asked faults while enabled (the
 * process was frozen), then answers the pending state when it is ready, then the live stale-state
 * watchdog (faults, and reports RIG_STATUS at its period while no state comes, whatever else does). */
void controller_tick(controller_t *c, int64_t now_us);
/* How long the next wait may last, us. */
int64_t controller_wait_us(const controller_t *c);
/* Publishes RIG_STATUS now. */
void controller_publish_status(controller_t *c);
/* --stats: the timing statistics as one JSON object. */
void controller_stats_json(const controller_t *c, FILE *f);

#endif
