/* co_nmt.h - network management, both sides.
 *
 * Slave: initialising -> (boot-up frame 0x700+node, data 0x00) -> pre-operational; NMT commands
 * (frame 0x000: command, node or 0 for all) move it between pre-operational, operational and
 * stopped; reset node / reset communication go through initialising again (a new boot-up).
 *
 * Master: sends the commands and follows each node's state from its boot-up and heartbeat
 * frames; waits (boot-up after a reset, or a state reported by heartbeat) have a timeout whose
 * error names the node and the step:
 *   co_nmt_master_command(&m, CO_NMT_RESET_COMM, 0, &tx);
 *   co_nmt_master_wait_bootup(&m, 3, 2000000, "reset communication");
 *   ... each cycle: co_nmt_master_receive(&m, &frame) for every frame;
 *       if (co_nmt_master_process(&m, dt_us) < 0) fail(m.error);   // > 0: still waiting */
#ifndef HILRIG_CO_NMT_H
#define HILRIG_CO_NMT_H

#include "canopen/co_frame.h"

typedef enum {                             /* the heartbeat's state byte */
               CO_NMT_INITIALISING = 0x00, /* (the boot-up frame) */
               CO_NMT_STOPPED = 0x04,
               CO_NMT_OPERATIONAL = 0x05,
               CO_NMT_PRE_OPERATIONAL = 0x7F,
               CO_NMT_UNKNOWN = 0xFF, /* master side: nothing heard yet, or reset since */
} co_nmt_state_t;

typedef enum {
    CO_NMT_START = 0x01,
    CO_NMT_STOP = 0x02,
    CO_NMT_PRE_OP = 0x80,
    CO_NMT_RESET_NODE = 0x81,
    CO_NMT_RESET_COMM = 0x82,
} co_nmt_command_t;

const char *co_nmt_state_name(uint8_t state);
const char *co_nmt_command_name(uint8_t command);

/* --- slave --- */
typedef struct {
    uint8_t node;
    co_nmt_state_t state;
    uint8_t reset;      /* the last reset command obeyed (CO_NMT_RESET_*), 0 after read */
    uint32_t commands;  /* commands obeyed */
    uint32_t malformed; /* NMT frames that were not 2 bytes, or had an unknown command */
} co_nmt_slave_t;

/* Boots: initialising, the boot-up frame into TX, then pre-operational. */
void co_nmt_slave_init(co_nmt_slave_t *s, uint8_t node, co_txq_t *tx);
/* True when F was an NMT command for this node (or all) and was obeyed. After a reset the node
 * has booted again (boot-up frame in TX); the application reads s->reset to reload its
 * communication (RESET_COMM) or application (RESET_NODE) parameters, then clears it. */
bool co_nmt_slave_receive(co_nmt_slave_t *s, const struct can_frame *f, co_txq_t *tx);

/* --- master --- */
enum { CO_NMT_WAIT_NONE, CO_NMT_WAIT_BOOTUP, CO_NMT_WAIT_STATE };

typedef struct {
    co_nmt_state_t state;
    bool booted; /* boot-up seen since the master last reset the node */
    uint32_t bootups;
    int wait; /* CO_NMT_WAIT_* */
    co_nmt_state_t wait_state;
    int64_t wait_left_us, wait_total_us;
    const char *wait_step;
} co_nmt_node_t;

typedef struct {
    co_nmt_node_t node[CO_NODE_MAX + 1]; /* by node-ID; [0] unused */
    uint32_t unexpected_bootups;         /* a node rebooted without being told (power loss?) */
    uint32_t malformed;                  /* heartbeat frames with an invalid state byte */
    char error[160];
} co_nmt_master_t;

void co_nmt_master_init(co_nmt_master_t *m);
/* Sends COMMAND to NODE (0 = all). A reset marks the node(s) not booted, state unknown. */
void co_nmt_master_command(co_nmt_master_t *m, co_nmt_command_t command, uint8_t node, co_txq_t *tx);
/* True when F is a valid boot-up or heartbeat frame (from any node) and was recorded. */
bool co_nmt_master_receive(co_nmt_master_t *m, const struct can_frame *f);
/* Wait for NODE's boot-up (since the last reset sent), or for its heartbeat to report STATE;
 * STEP names what the wait is part of, for the error message (a string literal). */
void co_nmt_master_wait_bootup(co_nmt_master_t *m, uint8_t node, int64_t timeout_us, const char *step);
void co_nmt_master_wait_state(co_nmt_master_t *m, uint8_t node, co_nmt_state_t state, int64_t timeout_us,
                              const char *step);
/* Number of waits still pending, or -1 when one timed out (all waits are then dropped and
 * m->error names the node, the step, what was awaited and what was last heard). */
int co_nmt_master_process(co_nmt_master_t *m, int64_t dt_us);

#endif
