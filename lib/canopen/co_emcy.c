/* co_emcy.c - EMCY producer and consumer. */
#include "canopen/co_emcy.h"

#include <stdio.h>
#include <string.h>

uint8_t co_emcy_register_bits(uint16_t code)
{
    if (code == CO_EMCY_NO_ERROR) return 0;
    uint8_t bits = 0x01; /* generic error */
    switch (code >> 12) {
    case 0x2: bits |= 0x02; break; /* current */
    case 0x3: bits |= 0x04; break; /* voltage */
    case 0x4: bits |= 0x08; break; /* temperature */
    case 0x8: bits |= 0x10; break; /* communication */
    case 0xF:
        if (code >> 8 == 0xFF) bits |= 0x80;
        break; /* manufacturer specific */
    }
    return bits;
}

void co_emcy_producer_init(co_emcy_producer_t *p, uint8_t node) { *p = (co_emcy_producer_t){ .node = node }; }

uint8_t co_emcy_producer_send(co_emcy_producer_t *p, uint16_t code, const uint8_t *vendor, co_txq_t *tx)
{
    p->error_register = code == CO_EMCY_NO_ERROR ? 0 : p->error_register | co_emcy_register_bits(code);
    uint8_t d[8] = { 0 };
    co_put_u16(d, code);
    d[2] = p->error_register;
    if (vendor) memcpy(d + 3, vendor, 5);
    co_txq_push(tx, CO_COB_EMCY + p->node, 8, d);
    p->sent++;
    return p->error_register;
}

void co_emcy_consumer_init(co_emcy_consumer_t *c) { *c = (co_emcy_consumer_t){ 0 }; }

bool co_emcy_consumer_receive(co_emcy_consumer_t *c, const struct can_frame *f)
{
    int cob = co_frame_cob(f);
    if (cob <= CO_COB_EMCY || cob > CO_COB_EMCY + CO_NODE_MAX) return false;
    if (f->len != 8) {
        c->malformed++;
        return false;
    }
    uint8_t node = (uint8_t)(cob - CO_COB_EMCY);
    co_emcy_record_t *r = &c->node[node];
    r->code = co_get_u16(f->data);
    r->error_register = f->data[2];
    memcpy(r->vendor, f->data + 3, 5);
    r->count++;
    c->last_node = node;
    c->received++;
    return true;
}

void co_emcy_describe(const co_emcy_consumer_t *c, uint8_t node, char *buf, int len)
{
    if (node < 1 || node > CO_NODE_MAX) {
        snprintf(buf, len, "node %u: no such node", node);
        return;
    }
    const co_emcy_record_t *r = &c->node[node];
    if (!r->count) {
        snprintf(buf, len, "node %u: no EMCY", node);
        return;
    }
    snprintf(buf, len, "node %u: EMCY 0x%04X (%s), error register 0x%02X, data %02X %02X %02X %02X %02X", node, r->code,
             co_emcy_name(r->code), r->error_register, r->vendor[0], r->vendor[1], r->vendor[2], r->vendor[3],
             r->vendor[4]);
}
