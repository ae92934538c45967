/* co_heartbeat.h - heartbeat producer (0x1017, period in ms) and consumer (0x1016, one entry a
 * monitored node: node-ID << 16 | timeout ms). A slot is monitored from the first heartbeat of
 * its node on (CiA 301), reported late once when none came within its timeout, and recovered
 * when one comes again. Both keep their parameters in their own fields, for the dictionary to
 * point at (co_hb_consumer_od_entries). */
#ifndef HILRIG_CO_HEARTBEAT_H
#define HILRIG_CO_HEARTBEAT_H

#include "canopen/co_frame.h"
#include "canopen/co_od.h"

typedef struct {
    uint8_t node;
    uint16_t period_ms; /* 0x1017; 0 = off */
    bool muted;         /* fault injection: keep time but send nothing */
    int64_t elapsed_us;
    uint32_t sent;
} co_hb_producer_t;

void co_hb_producer_init(co_hb_producer_t *p, uint8_t node, uint16_t period_ms);
/* Sends the heartbeat (NMT_STATE, a co_nmt_state_t) when a period has elapsed. True if sent. */
bool co_hb_producer_process(co_hb_producer_t *p, int64_t dt_us, uint8_t nmt_state, co_txq_t *tx);

#define CO_HB_CONSUMER_MAX 16

typedef enum { CO_HB_OFF, CO_HB_WAITING, CO_HB_ALIVE, CO_HB_LATE } co_hb_slot_state_t;

typedef struct {
    co_hb_slot_state_t state;
    uint32_t entry;    /* the 0x1016 value this slot runs on */
    int64_t silent_us; /* since the last heartbeat */
    uint8_t nmt_state; /* the last one reported */
    bool changed;      /* became late or recovered since the last process */
    uint32_t received, late_events, recoveries;
    uint32_t received_before; /* co_hb_consumer_process_received: received at its last call */
} co_hb_slot_t;

typedef struct {
    uint8_t count;                      /* 0x1016 sub 0 */
    uint32_t entry[CO_HB_CONSUMER_MAX]; /* 0x1016 sub 1.. */
    co_hb_slot_t slot[CO_HB_CONSUMER_MAX];
    uint32_t unmonitored; /* heartbeats of nodes no slot watches */
    char error[128];      /* the last late node */
} co_hb_consumer_t;

void co_hb_consumer_init(co_hb_consumer_t *c);
/* Fills slot I (0-based) directly: the master's way (a slave gets its entries by SDO). */
int co_hb_consumer_set(co_hb_consumer_t *c, unsigned i, uint8_t node, uint16_t timeout_ms);
/* True when F is a heartbeat (or boot-up) of a monitored node. */
bool co_hb_consumer_receive(co_hb_consumer_t *c, const struct can_frame *f);
/* Advances the timers. Returns how many slots became late or recovered since the last call;
 * c->error names the last node found late ("node 3: heartbeat late: ..."). */
int co_hb_consumer_process(co_hb_consumer_t *c, int64_t dt_us);
/* The same for a caller that gives the consumer the frames first and then the time that passed
 * (CANopenNode's order): a slot whose heartbeat came since the last call restarts its silence at
 * the end of DT_US, so that a heartbeat waiting to be read is not held late for the wait. */
int co_hb_consumer_process_received(co_hb_consumer_t *c, int64_t dt_us);
/* The slot watching NODE, or NULL. */
const co_hb_slot_t *co_hb_consumer_slot(const co_hb_consumer_t *c, uint8_t node);
/* Dictionary entries for 0x1016 (sub 0 read-only count, sub 1..count read-write) into OUT;
 * returns how many (1 + count, at most MAX). */
unsigned co_hb_consumer_od_entries(co_hb_consumer_t *c, co_od_entry_t *out, unsigned max);

#endif
