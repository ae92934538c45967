/* plant.h - what rig-plant's two backends share: the bus (RIG_STATE out, RIG_COMMAND and
 * RIG_OPERATOR in), the watchdog between commands and actuators, the operator's e-stop and
 * reset, the state published each tick (with its digest and, in lockstep, its record), and the
 * timing statistics. A backend owns the actuators and the measurement:
 *   sim (backend_sim.c): the rig's model integrated with CVODE, real time or lockstep;
 *   can (backend_can.c): CiA 402 drives on SocketCAN, the SYNC is the tick, real time or
 *                        lockstep (the drives integrate one SYNC period per SYNC).
 * The contract (RIG_STATE / RIG_COMMAND, the watchdog) is the same for both. */
#ifndef HILRIG_PLANT_H
#define HILRIG_PLANT_H

#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <lcm/lcm.h>
#include "core/bus.h"
#include "rig/cli.h"
#include "core/msg.h"
#include "core/record_report.h"
#include "core/tick.h"
#include "core/timing.h"
#include "watchdog.h"
#include "core/err.h"

#define PLANT_LATENCY_RING 64
#define PLANT_COMMAND_QUEUE 16 /* RIG_COMMAND datagrams LCM may hold for the plant */
/* Real time: datagrams handled in one tick at most. A flood on the rig's channels must not keep
 * the loop busy: with SCHED_FIFO a loop that never sleeps uses up the kernel's real-time share
 * and every real-time thread is then stopped for tens of ms (issue 12, W5: 104 of 6001 ticks
 * lost under 50 000 junk RIG_COMMAND/s); past the budget the rest wait for the next tick, and
 * LCM drops what its queues cannot hold. A tick needs one command, and now and then an
 * operator's action or a force. */
#define PLANT_MESSAGES_PER_TICK 32

typedef struct plant plant_t;

/* A backend keeps its state in the context its open returns, never in the file: two backends
 * (of one kind or both) can run side by side in one process, each with its own plant_t. */
typedef struct {
    const char *name;
    /* After plant_init; before the first tick. Returns the backend's context, or NULL with the
     * exit status in *STATUS (2 bad configuration, 1 failure) and the reason in p->err (what it
     * had opened is closed again). */
    void *(*open)(plant_t *p, int *status);
    /* Ticks until done; 0, or -1 with the reason in p->err. */
    int (*run)(void *backend, plant_t *p);
    /* Its statistics as JSON members, each written as ,"name":value. */
    void (*stats_json)(const void *backend, const plant_t *p, FILE *f);
    /* Leaves the actuators safe, closes what open opened and frees BACKEND. */
    void (*close)(void *backend, plant_t *p);
} plant_backend_t;

extern const plant_backend_t plant_backend_sim, plant_backend_can;

struct plant {
    rig_config_t cfg;
    cli_t cli;
    lcm_t *lcm;          /* the rig's bus */
    lcm_t *lcm_state;    /* the state's lane, only published on (core/bus.h; without lanes: lcm) */
    lane_t command_lane; /* with lanes: the command's, read by the loop itself (core/lane.h) */
    bool command_on_lane;
    bus_set_t rx; /* what the plant receives on: lcm, and the command's lane */
    const plant_backend_t *backend;
    char ch_state[BUS_CHANNEL_LEN], ch_command[BUS_CHANNEL_LEN], ch_operator[BUS_CHANNEL_LEN],
        ch_force[BUS_CHANNEL_LEN];
    model_t *model; /* the rig's model: simulated (sim), or behind the drives (can) */

    seal_t seal;               /* the bus's seal: who sent each message, may it act (core/seal.h) */
    peers_t peers;             /* its hello, and the rig's other processes heard (rig/peers.h) */
    seal_binding_t controller; /* the one controller whose commands act: the first to answer after
                                  start, an operator's enable or a reset (the handover) */
    char controller_name[SEAL_NAME_LEN];

    watchdog_t wd;
    int64_t k;        /* seq of the newest state */
    int64_t wall0_us; /* utime of tick 0 in real time; 0 in lockstep */
    int64_t start_mono_us;
    int8_t mode; /* applied_mode of the next state */
    int64_t command_seq;
    bool estop;
    uint32_t resets; /* operator resets received (a backend acts on a change) */
    /* A controller gone or frozen (issue 12, W6): once a command has been accepted, states published
     * without one accepted since are counted (ticks the plant slept through are not: that pause
     * was its own); past plant.controller_timeout_us of them FAULT_CONTROLLER_LOST is latched and
     * every command refused (zero held) until the operator's reset or enable, so that a controller
     * that wakes up does not take the arm back by itself. */
    bool controller_seen, controller_lost;
    int64_t unanswered;

    int handled;  /* datagrams handled since the last state (real time: PLANT_MESSAGES_PER_TICK) */
    bool pending; /* a command arrived and waits to be offered to the watchdog */
    msg_command_t incoming;
    int64_t arrival_mono_us;

    msg_state_t state;     /* the backend fills the measured part, plant_publish the rest */
    int32_t backend_fault; /* FAULT_* bits the backend holds (drive, bus) */
    uint8_t buf[MSG_MAX_BYTES];
    int buf_len;

    int64_t published_mono_us[PLANT_LATENCY_RING];
    uint64_t digest;               /* FNV-1a of every state published: equal runs, equal digests */
    record_t record;               /* --record: every state published, as published (core/record.h) */
    record_report_t record_report; /* its health on RIG_RECORD (core/record_report.h) */
    const char *record_path;
    bool record_failed; /* lockstep: a write failed (said on stderr at once): the run ends */
    timing_hist_t lateness, command_latency;
    /* The critical path step by step (docs/timing.md): the tick's wait returned -> its state
     * handed to LCM (mono), of which the integration after the wake-up; a command's seal sent_us
     * -> its arrival (wall clock, one host); lockstep: a state published -> its command accepted,
     * and one state published -> the next. */
    timing_hist_t wake_to_publish, integrate_after_wake, command_transit, lockstep_wait, lockstep_tick;
    int64_t woke_mono_us; /* real time: when the tick's wait returned (0: not timed) */
    int64_t first_publish_mono_us, last_publish_mono_us;
    int64_t missed;
    char err[ERR_LEN];
};

/* The start every backend shares, once p->cfg, p->lcm (and the lanes, or NULL: none) and p->seal
 * are set: the channels named, RIG_COMMAND and RIG_OPERATOR subscribed (the backend may subscribe
 * more), the model, the statistics, the digest's seed, the state's joint names. */
void plant_init(plant_t *p);
/* RIG_COMMAND's handler: subscribed by plant_init, or the command lane's (p->command_lane). */
void plant_on_command(const lcm_recv_buf_t *rbuf, const char *channel, void *user);
/* Destroys the bus and its lanes. */
void plant_close_bus(plant_t *p);
/* Sim time of tick SEQ, us. */
static inline int64_t plant_tick_us(const plant_t *p, int64_t seq) { return seq * p->cfg.period_us; }
/* Real time, both backends: tick 0 is now, on the monotonic clock (p->start_mono_us) and the
 * wall clock (p->wall0_us, the states' utime); TICK counts from there, its first wait for tick 1. */
void plant_start_real_time(plant_t *p, tick_t *tick);
/* Real time: true while the tick's budget of datagrams is not spent (then: sleep to the tick). */
static inline bool plant_may_handle(const plant_t *p) { return p->handled < PLANT_MESSAGES_PER_TICK; }
/* Publishes state k: the backend has filled the measured part of p->state. With --record, the
 * state is put into the record's ring; in lockstep it is also waited for until written, and the
 * first write that fails is said on stderr (errno, state k) and ends the run (plant_done); in
 * real time the record's writer says it and the loop goes on. */
void plant_publish(plant_t *p);
/* Offers the pending command to the watchdog (and times it); true if accepted. Refused while
 * FAULT_CONTROLLER_LOST is latched. */
bool plant_offer_command(plant_t *p);
/* Lockstep, both backends: waits for the command that answers state p->k (the one piece of code
 * for that wait), saying the state again after each plant.lockstep_resend_us of silence. With
 * EXTRA_FD >= 0 it also wakes when that descriptor is readable and calls ON_EXTRA(p), which
 * returns 0 or -1 (failed, reason in p->err). Returns 1 when the answer was accepted, 0 when
 * stopped by a signal, -1 on a failure or after plant.lockstep_timeout_us without an answer (the
 * controller is gone; p->err says so). */
int plant_lockstep_wait(plant_t *p, int extra_fd, int (*on_extra)(plant_t *p, void *user), void *user);
/* The run's end: a signal, plant.duration_s of ticks, or a failed --record write. */
bool plant_done(const plant_t *p);

#endif
