/* co_heartbeat.c - heartbeat producer and consumer. */
#include "canopen/co_heartbeat.h"

#include <stdio.h>

void co_hb_producer_init(co_hb_producer_t *p, uint8_t node, uint16_t period_ms)
{
    *p = (co_hb_producer_t){ .node = node, .period_ms = period_ms };
}

bool co_hb_producer_process(co_hb_producer_t *p, int64_t dt_us, uint8_t nmt_state, co_txq_t *tx)
{
    if (!p->period_ms) {
        p->elapsed_us = 0;
        return false;
    }
    p->elapsed_us += dt_us;
    int64_t period_us = (int64_t)p->period_ms * 1000;
    if (p->elapsed_us < period_us) return false;
    p->elapsed_us = p->elapsed_us >= 2 * period_us ? 0 : p->elapsed_us - period_us;
    if (p->muted) return false;
    p->sent++;
    return co_txq_push(tx, CO_COB_HEARTBEAT + p->node, 1, &nmt_state);
}

static uint8_t entry_node(uint32_t e) { return (uint8_t)(e >> 16); }
static uint16_t entry_timeout_ms(uint32_t e) { return (uint16_t)e; }

void co_hb_consumer_init(co_hb_consumer_t *c) { *c = (co_hb_consumer_t){ 0 }; }

int co_hb_consumer_set(co_hb_consumer_t *c, unsigned i, uint8_t node, uint16_t timeout_ms)
{
    if (i >= CO_HB_CONSUMER_MAX) return -1;
    c->entry[i] = (uint32_t)node << 16 | timeout_ms;
    if (c->count < i + 1) c->count = (uint8_t)(i + 1);
    return 0;
}

/* A slot follows its 0x1016 entry: a changed entry (by SDO) starts over. */
static co_hb_slot_t *sync_slot(co_hb_consumer_t *c, unsigned i)
{
    co_hb_slot_t *s = &c->slot[i];
    uint32_t e = i < c->count ? c->entry[i] : 0;
    if (s->entry != e || (s->state == CO_HB_OFF && e)) {
        uint8_t node = entry_node(e);
        bool on = node >= 1 && node <= CO_NODE_MAX && entry_timeout_ms(e);
        *s = (co_hb_slot_t){ .entry = e, .state = on ? CO_HB_WAITING : CO_HB_OFF };
    }
    return s;
}

bool co_hb_consumer_receive(co_hb_consumer_t *c, const struct can_frame *f)
{
    uint8_t node, state;
    if (!co_frame_heartbeat(f, &node, &state)) return false;
    bool watched = false;
    for (unsigned i = 0; i < CO_HB_CONSUMER_MAX; i++) {
        co_hb_slot_t *s = sync_slot(c, i);
        if (s->state == CO_HB_OFF || entry_node(s->entry) != node) continue;
        watched = true;
        if (s->state == CO_HB_LATE) {
            s->recoveries++;
            s->changed = true;
        }
        s->state = CO_HB_ALIVE;
        s->silent_us = 0;
        s->nmt_state = state;
        s->received++;
    }
    if (!watched) c->unmonitored++;
    return watched;
}

int co_hb_consumer_process(co_hb_consumer_t *c, int64_t dt_us)
{
    int changes = 0;
    for (unsigned i = 0; i < CO_HB_CONSUMER_MAX; i++) {
        co_hb_slot_t *s = sync_slot(c, i);
        if (s->state == CO_HB_ALIVE) {
            s->silent_us += dt_us;
            if (s->silent_us > (int64_t)entry_timeout_ms(s->entry) * 1000) {
                s->state = CO_HB_LATE;
                s->late_events++;
                s->changed = true;
                snprintf(c->error, sizeof c->error,
                         "node %u: heartbeat late: none for %lld ms (consumer timeout %u ms, 0x1016:%02X)",
                         entry_node(s->entry), (long long)(s->silent_us / 1000), entry_timeout_ms(s->entry), i + 1);
            }
        } else if (s->state == CO_HB_LATE) {
            s->silent_us += dt_us;
        }
        if (s->changed) {
            changes++;
            s->changed = false;
        }
    }
    return changes;
}

int co_hb_consumer_process_received(co_hb_consumer_t *c, int64_t dt_us)
{
    for (unsigned i = 0; i < CO_HB_CONSUMER_MAX; i++) {
        co_hb_slot_t *s = &c->slot[i];
        if (s->received == s->received_before) continue;
        s->received_before = s->received;
        if (s->state == CO_HB_ALIVE) s->silent_us = -dt_us; /* 0 once the interval is added */
    }
    return co_hb_consumer_process(c, dt_us);
}

const co_hb_slot_t *co_hb_consumer_slot(const co_hb_consumer_t *c, uint8_t node)
{
    for (unsigned i = 0; i < CO_HB_CONSUMER_MAX; i++)
        if (c->slot[i].state != CO_HB_OFF && entry_node(c->slot[i].entry) == node) return &c->slot[i];
    return NULL;
}

unsigned co_hb_consumer_od_entries(co_hb_consumer_t *c, co_od_entry_t *out, unsigned max)
{
    unsigned n = 0;
    if (n < max) out[n++] = (co_od_entry_t)CO_OD_VAR(CO_IDX_HB_CONSUMER, 0, CO_OD_R, &c->count);
    for (unsigned i = 0; i < c->count && n < max; i++)
        out[n++] = (co_od_entry_t)CO_OD_VAR(CO_IDX_HB_CONSUMER, (uint8_t)(i + 1), CO_OD_RW, &c->entry[i]);
    return n;
}
