/* co_sync.c - SYNC producer and consumer. */
#include "canopen/co_sync.h"

void co_sync_producer_init(co_sync_producer_t *p, uint32_t period_us, uint8_t overflow)
{
    *p = (co_sync_producer_t){ .cob_id = CO_COB_SYNC,
                               .period_us = period_us,
                               .overflow = overflow >= 2 && overflow <= 240 ? overflow : 0 };
}

bool co_sync_producer_send(co_sync_producer_t *p, co_txq_t *tx)
{
    p->sent++;
    if (!p->overflow) return co_txq_push(tx, p->cob_id & CAN_SFF_MASK, 0, NULL);
    p->counter = p->counter >= p->overflow ? 1 : p->counter + 1;
    return co_txq_push(tx, p->cob_id & CAN_SFF_MASK, 1, &p->counter);
}

bool co_sync_producer_process(co_sync_producer_t *p, int64_t dt_us, co_txq_t *tx)
{
    if (!p->period_us) return false;
    p->elapsed_us += dt_us;
    if (p->elapsed_us < p->period_us) return false;
    p->elapsed_us -= p->period_us;
    if (p->elapsed_us >= p->period_us) p->elapsed_us = 0; /* fell behind: no burst */
    return co_sync_producer_send(p, tx);
}

void co_sync_consumer_init(co_sync_consumer_t *c, uint32_t period_us)
{
    *c = (co_sync_consumer_t){ .cob_id = CO_COB_SYNC, .period_us = period_us };
}

/* periods lost in a gap of GAP us: none up to 1.5 periods, then one per period beyond the first */
static uint32_t lost(const co_sync_consumer_t *c, int64_t gap)
{
    if (!c->period_us || 2 * gap <= 3 * (int64_t)c->period_us) return 0;
    return (uint32_t)((gap + c->period_us / 2) / c->period_us - 1);
}

bool co_sync_consumer_receive(co_sync_consumer_t *c, const struct can_frame *f)
{
    if (co_frame_cob(f) != (int)(c->cob_id & CAN_SFF_MASK)) return false;
    if (f->len > 1) {
        c->malformed++;
        return false;
    }
    if (c->seen) c->missed += lost(c, c->since_us);
    c->seen = true;
    c->since_us = 0;
    c->counter = f->len ? f->data[0] : 0;
    c->received++;
    return true;
}

void co_sync_consumer_process(co_sync_consumer_t *c, int64_t dt_us)
{
    if (c->seen) c->since_us += dt_us;
}

uint32_t co_sync_consumer_missed(const co_sync_consumer_t *c)
{
    return c->missed + (c->seen ? lost(c, c->since_us) : 0);
}
