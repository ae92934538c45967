/* co_nmt.c - NMT slave state machine, NMT master commands and node tracking. */
#include "canopen/co_nmt.h"

#include <stdio.h>

const char *co_nmt_state_name(uint8_t state)
{
    switch (state) {
    case CO_NMT_INITIALISING: return "initialising (boot-up)";
    case CO_NMT_STOPPED: return "stopped";
    case CO_NMT_OPERATIONAL: return "operational";
    case CO_NMT_PRE_OPERATIONAL: return "pre-operational";
    case CO_NMT_UNKNOWN: return "unknown (nothing heard)";
    }
    return "invalid state";
}

const char *co_nmt_command_name(uint8_t command)
{
    switch (command) {
    case CO_NMT_START: return "start remote node";
    case CO_NMT_STOP: return "stop remote node";
    case CO_NMT_PRE_OP: return "enter pre-operational";
    case CO_NMT_RESET_NODE: return "reset node";
    case CO_NMT_RESET_COMM: return "reset communication";
    }
    return "unknown command";
}

static void boot(co_nmt_slave_t *s, co_txq_t *tx)
{
    s->state = CO_NMT_INITIALISING;
    uint8_t bootup = CO_NMT_INITIALISING;
    co_txq_push(tx, CO_COB_HEARTBEAT + s->node, 1, &bootup);
    s->state = CO_NMT_PRE_OPERATIONAL; /* autonomously, once initialised */
}

void co_nmt_slave_init(co_nmt_slave_t *s, uint8_t node, co_txq_t *tx)
{
    *s = (co_nmt_slave_t){ .node = node };
    boot(s, tx);
}

bool co_nmt_slave_receive(co_nmt_slave_t *s, const struct can_frame *f, co_txq_t *tx)
{
    if (co_frame_cob(f) != CO_COB_NMT) return false;
    if (f->len != 2) {
        s->malformed++;
        return false;
    }
    uint8_t command = f->data[0], target = f->data[1];
    if (target != 0 && target != s->node) return false;
    switch (command) {
    case CO_NMT_START: s->state = CO_NMT_OPERATIONAL; break;
    case CO_NMT_STOP: s->state = CO_NMT_STOPPED; break;
    case CO_NMT_PRE_OP: s->state = CO_NMT_PRE_OPERATIONAL; break;
    case CO_NMT_RESET_NODE:
    case CO_NMT_RESET_COMM:
        s->reset = command;
        boot(s, tx);
        break;
    default: s->malformed++; return false;
    }
    s->commands++;
    return true;
}

void co_nmt_master_init(co_nmt_master_t *m)
{
    *m = (co_nmt_master_t){ 0 };
    for (int n = 0; n <= CO_NODE_MAX; n++) m->node[n].state = CO_NMT_UNKNOWN;
}

void co_nmt_master_command(co_nmt_master_t *m, co_nmt_command_t command, uint8_t node, co_txq_t *tx)
{
    uint8_t d[2] = { (uint8_t)command, node };
    co_txq_push(tx, CO_COB_NMT, 2, d);
    if ((command != CO_NMT_RESET_NODE && command != CO_NMT_RESET_COMM) || node > CO_NODE_MAX) return;
    for (int n = node ? node : 1; n <= (node ? node : CO_NODE_MAX); n++) {
        m->node[n].booted = false;
        m->node[n].state = CO_NMT_UNKNOWN;
    }
}

bool co_nmt_master_receive(co_nmt_master_t *m, const struct can_frame *f)
{
    uint8_t node, state;
    if (!co_frame_heartbeat(f, &node, &state)) return false;
    if (state != CO_NMT_INITIALISING && state != CO_NMT_STOPPED && state != CO_NMT_OPERATIONAL &&
        state != CO_NMT_PRE_OPERATIONAL) {
        m->malformed++;
        return false;
    }
    co_nmt_node_t *n = &m->node[node];
    if (state == CO_NMT_INITIALISING) {
        if (n->booted) m->unexpected_bootups++;
        n->booted = true;
        n->bootups++;
        n->state = CO_NMT_PRE_OPERATIONAL; /* where a node goes by itself after boot-up */
    } else {
        n->state = (co_nmt_state_t)state;
    }
    return true;
}

static void wait(co_nmt_master_t *m, uint8_t node, int kind, co_nmt_state_t state, int64_t timeout_us, const char *step)
{
    if (node < 1 || node > CO_NODE_MAX) return;
    co_nmt_node_t *n = &m->node[node];
    n->wait = kind;
    n->wait_state = state;
    n->wait_left_us = n->wait_total_us = timeout_us;
    n->wait_step = step;
}

void co_nmt_master_wait_bootup(co_nmt_master_t *m, uint8_t node, int64_t timeout_us, const char *step)
{
    wait(m, node, CO_NMT_WAIT_BOOTUP, CO_NMT_PRE_OPERATIONAL, timeout_us, step);
}

void co_nmt_master_wait_state(co_nmt_master_t *m, uint8_t node, co_nmt_state_t state, int64_t timeout_us,
                              const char *step)
{
    wait(m, node, CO_NMT_WAIT_STATE, state, timeout_us, step);
}

int co_nmt_master_process(co_nmt_master_t *m, int64_t dt_us)
{
    int pending = 0, failed = 0;
    for (int i = 1; i <= CO_NODE_MAX; i++) {
        co_nmt_node_t *n = &m->node[i];
        if (n->wait == CO_NMT_WAIT_NONE) continue;
        bool met = n->wait == CO_NMT_WAIT_BOOTUP ? n->booted : n->state == n->wait_state;
        if (met) {
            n->wait = CO_NMT_WAIT_NONE;
            continue;
        }
        n->wait_left_us -= dt_us;
        if (n->wait_left_us > 0) {
            pending++;
            continue;
        }
        if (!failed++)
            snprintf(m->error, sizeof m->error, "node %d: %s: no %s within %lld ms (last heard: %s)", i,
                     n->wait_step ? n->wait_step : "NMT",
                     n->wait == CO_NMT_WAIT_BOOTUP         ? "boot-up"
                     : n->wait_state == CO_NMT_OPERATIONAL ? "heartbeat reporting operational"
                     : n->wait_state == CO_NMT_STOPPED     ? "heartbeat reporting stopped"
                                                           : "heartbeat reporting pre-operational",
                     (long long)(n->wait_total_us / 1000), co_nmt_state_name(n->state));
    }
    if (!failed) return pending;
    for (int i = 1; i <= CO_NODE_MAX; i++) m->node[i].wait = CO_NMT_WAIT_NONE;
    return -1;
}
