/* co_sync.h - SYNC producer and consumer (CiA 301 7.2.5). The producer sends COB-ID 0x080 every
 * period (0x1006, us), with a counter byte 1..overflow when 0x1019 is 2..240; the master at the
 * rig's tick can also send one per tick with co_sync_producer_send(). The consumer counts SYNCs
 * and the ones that did not come (a gap of more than 1.5 periods counts the periods lost). */
#ifndef HILRIG_CO_SYNC_H
#define HILRIG_CO_SYNC_H

#include "canopen/co_frame.h"

typedef struct {
    uint32_t cob_id;    /* 0x1005 (bit 30 = this node produces, ignored here) */
    uint32_t period_us; /* 0x1006; 0 = off (send by hand) */
    uint8_t overflow;   /* 0x1019; 0 = no counter byte */
    uint8_t counter;
    int64_t elapsed_us;
    uint32_t sent;
} co_sync_producer_t;

void co_sync_producer_init(co_sync_producer_t *p, uint32_t period_us, uint8_t overflow);
/* Sends one SYNC now. */
bool co_sync_producer_send(co_sync_producer_t *p, co_txq_t *tx);
/* Sends a SYNC each period. True when one was sent in this call. */
bool co_sync_producer_process(co_sync_producer_t *p, int64_t dt_us, co_txq_t *tx);

typedef struct {
    uint32_t cob_id;    /* 0x1005 */
    uint32_t period_us; /* 0x1006; 0 = no period check */
    int64_t since_us;   /* since the last SYNC */
    bool seen;
    uint8_t counter; /* the last counter byte (0 without) */
    uint32_t received, missed, malformed;
} co_sync_consumer_t;

void co_sync_consumer_init(co_sync_consumer_t *c, uint32_t period_us);
/* True when F is a SYNC (0 bytes, or 1 counter byte): the caller then runs its synchronous
 * PDOs. */
bool co_sync_consumer_receive(co_sync_consumer_t *c, const struct can_frame *f);
/* Advances the clock since the last SYNC. */
void co_sync_consumer_process(co_sync_consumer_t *c, int64_t dt_us);
/* SYNCs missed so far: those counted at each SYNC (c->missed) and those of the current gap. */
uint32_t co_sync_consumer_missed(const co_sync_consumer_t *c);

#endif
