/* co_emcy.h - emergency objects (CiA 301 7.2.7): 0x080+node, 8 bytes: error code (u16), error
 * register (0x1001), 5 manufacturer bytes. The producer keeps the error register from the codes
 * it sends (generic bit 0 plus the class bit; code 0x0000 clears it); the consumer keeps the
 * last EMCY of each node and counts. */
#ifndef HILRIG_CO_EMCY_H
#define HILRIG_CO_EMCY_H

#include "canopen/co_frame.h"

typedef struct {
    uint8_t node;
    uint8_t error_register; /* 0x1001 */
    uint32_t sent;
} co_emcy_producer_t;

void co_emcy_producer_init(co_emcy_producer_t *p, uint8_t node);
/* Sends CODE with VENDOR[5] (NULL = zeros); updates and returns the error register. */
uint8_t co_emcy_producer_send(co_emcy_producer_t *p, uint16_t code, const uint8_t *vendor, co_txq_t *tx);
/* The error register bits CiA 301 gives an error code (0 for 0x0000). */
uint8_t co_emcy_register_bits(uint16_t code);

typedef struct {
    uint16_t code;
    uint8_t error_register;
    uint8_t vendor[5];
    uint32_t count; /* EMCYs from this node */
} co_emcy_record_t;

typedef struct {
    co_emcy_record_t node[CO_NODE_MAX + 1];
    uint8_t last_node;            /* the node of the last EMCY received */
    uint32_t received, malformed; /* malformed: on 0x081..0x0FF but not 8 bytes */
} co_emcy_consumer_t;

void co_emcy_consumer_init(co_emcy_consumer_t *c);
/* True when F is a well-formed EMCY (recorded). */
bool co_emcy_consumer_receive(co_emcy_consumer_t *c, const struct can_frame *f);
/* "node 3: EMCY 0x8130 (life guard or heartbeat error), error register 0x11, data 00 00 00 00 00" */
void co_emcy_describe(const co_emcy_consumer_t *c, uint8_t node, char *buf, int len);

#endif
