/* co_cia402.c - CiA 402 state machine: statusword coding, the drive's transitions (numbers as in
 * CiA 402 figure 34), and the master's walk to a wanted state. */
#include "canopen/co_cia402.h"

#include <stdio.h>

const char *co_402_state_name(co_402_state_t s)
{
    switch (s) {
    case CO_402_UNKNOWN: return "unknown (statusword matches no state)";
    case CO_402_NOT_READY: return "Not ready to switch on";
    case CO_402_SWITCH_ON_DISABLED: return "Switch on disabled";
    case CO_402_READY: return "Ready to switch on";
    case CO_402_SWITCHED_ON: return "Switched on";
    case CO_402_OPERATION_ENABLED: return "Operation enabled";
    case CO_402_QUICK_STOP_ACTIVE: return "Quick stop active";
    case CO_402_FAULT_REACTION_ACTIVE: return "Fault reaction active";
    case CO_402_FAULT: return "Fault";
    }
    return "invalid state";
}

const char *co_402_mode_name(int8_t mode)
{
    switch (mode) {
    case CO_402_MODE_CSP: return "cyclic synchronous position";
    case CO_402_MODE_CSV: return "cyclic synchronous velocity";
    case CO_402_MODE_CST: return "cyclic synchronous torque";
    }
    return "unsupported mode";
}

/* statusword bits 0-6: the value of each state, and which of the bits define it */
static const struct {
    co_402_state_t state;
    uint16_t mask, value;
} coding[] = {
    { CO_402_NOT_READY, 0x4F, 0x00 },
    { CO_402_SWITCH_ON_DISABLED, 0x4F, 0x40 },
    { CO_402_READY, 0x6F, 0x21 },
    { CO_402_SWITCHED_ON, 0x6F, 0x23 },
    { CO_402_OPERATION_ENABLED, 0x6F, 0x27 },
    { CO_402_QUICK_STOP_ACTIVE, 0x6F, 0x07 },
    { CO_402_FAULT_REACTION_ACTIVE, 0x4F, 0x0F },
    { CO_402_FAULT, 0x4F, 0x08 },
};

co_402_state_t co_402_state(uint16_t statusword)
{
    for (unsigned i = 0; i < sizeof coding / sizeof coding[0]; i++)
        if ((statusword & coding[i].mask) == coding[i].value) return coding[i].state;
    return CO_402_UNKNOWN;
}

uint16_t co_402_statusword(co_402_state_t s)
{
    for (unsigned i = 0; i < sizeof coding / sizeof coding[0]; i++) {
        if (coding[i].state != s) continue;
        bool powered = s != CO_402_NOT_READY && s != CO_402_SWITCH_ON_DISABLED && s != CO_402_FAULT;
        return coding[i].value | (powered ? CO_402_SW_VOLTAGE : 0);
    }
    return 0;
}

/* --- slave --- */
typedef enum { CMD_DISABLE_VOLTAGE, CMD_QUICK_STOP, CMD_SHUTDOWN, CMD_SWITCH_ON, CMD_ENABLE } command_t;

/* CiA 402 table 28: bit 1 clear = disable voltage; bit 2 clear = quick stop; bit 0 clear =
 * shutdown; bit 3 = enable operation, else switch on / disable operation. */
static command_t command(uint16_t cw)
{
    if (!(cw & 0x02)) return CMD_DISABLE_VOLTAGE;
    if (!(cw & 0x04)) return CMD_QUICK_STOP;
    if (!(cw & 0x01)) return CMD_SHUTDOWN;
    return (cw & 0x08) ? CMD_ENABLE : CMD_SWITCH_ON;
}

void co_402_drive_init(co_402_drive_t *d) { *d = (co_402_drive_t){ .state = CO_402_NOT_READY }; }

void co_402_drive_fault(co_402_drive_t *d, uint16_t code)
{
    d->fault_pending = true;
    d->fault_code = code;
}

static co_402_state_t next_state(const co_402_drive_t *d, uint16_t cw, bool stopped)
{
    command_t c = command(cw);
    bool reset_edge = (cw & CO_402_CW_FAULT_RESET) && !(d->last_controlword & CO_402_CW_FAULT_RESET);
    if (d->fault_pending && d->state != CO_402_FAULT_REACTION_ACTIVE && d->state != CO_402_FAULT)
        return CO_402_FAULT_REACTION_ACTIVE; /* 13 */
    switch (d->state) {
    case CO_402_NOT_READY: return CO_402_SWITCH_ON_DISABLED; /* 1 */
    case CO_402_SWITCH_ON_DISABLED:
        return c == CMD_SHUTDOWN && !(cw & CO_402_CW_FAULT_RESET) ? CO_402_READY : d->state; /* 2 */
    case CO_402_READY:
        if (c == CMD_SWITCH_ON) return CO_402_SWITCHED_ON;                                     /* 3 */
        if (c == CMD_ENABLE) return CO_402_OPERATION_ENABLED;                                  /* 3 + 4 */
        if (c == CMD_DISABLE_VOLTAGE || c == CMD_QUICK_STOP) return CO_402_SWITCH_ON_DISABLED; /* 7 */
        return d->state;
    case CO_402_SWITCHED_ON:
        if (c == CMD_ENABLE) return CO_402_OPERATION_ENABLED;                                  /* 4 */
        if (c == CMD_SHUTDOWN) return CO_402_READY;                                            /* 6 */
        if (c == CMD_DISABLE_VOLTAGE || c == CMD_QUICK_STOP) return CO_402_SWITCH_ON_DISABLED; /* 10 */
        return d->state;
    case CO_402_OPERATION_ENABLED:
        if (c == CMD_SWITCH_ON) return CO_402_SWITCHED_ON;              /* 5 */
        if (c == CMD_SHUTDOWN) return CO_402_READY;                     /* 8 */
        if (c == CMD_DISABLE_VOLTAGE) return CO_402_SWITCH_ON_DISABLED; /* 9 */
        if (c == CMD_QUICK_STOP) return CO_402_QUICK_STOP_ACTIVE;       /* 11 */
        return d->state;
    case CO_402_QUICK_STOP_ACTIVE: /* 12, option code 2 */
        return c == CMD_DISABLE_VOLTAGE || stopped ? CO_402_SWITCH_ON_DISABLED : d->state;
    case CO_402_FAULT_REACTION_ACTIVE: return stopped ? CO_402_FAULT : d->state; /* 14 */
    case CO_402_FAULT: return reset_edge ? CO_402_SWITCH_ON_DISABLED : d->state; /* 15 */
    case CO_402_UNKNOWN: break;
    }
    return CO_402_NOT_READY;
}

co_402_state_t co_402_drive_step(co_402_drive_t *d, uint16_t controlword, bool motion_stopped)
{
    co_402_state_t next = next_state(d, controlword, motion_stopped);
    if (next == CO_402_FAULT_REACTION_ACTIVE && d->state != next) d->fault_pending = false;
    if (next != d->state) d->transitions++;
    d->state = next;
    d->last_controlword = controlword;
    return next;
}

bool co_402_drive_follows_targets(const co_402_drive_t *d) { return d->state == CO_402_OPERATION_ENABLED; }

bool co_402_drive_powered(const co_402_drive_t *d)
{
    return d->state == CO_402_OPERATION_ENABLED || d->state == CO_402_QUICK_STOP_ACTIVE ||
           d->state == CO_402_FAULT_REACTION_ACTIVE;
}

/* --- master --- */
void co_402_master_init(co_402_master_t *m, uint8_t node, int64_t timeout_us)
{
    *m = (co_402_master_t){
        .node = node, .timeout_us = timeout_us, .want = CO_402_WANT_DISABLED, .state = CO_402_UNKNOWN
    };
}

void co_402_master_want(co_402_master_t *m, co_402_want_t want, bool reset_fault)
{
    m->want = want;
    m->reset_fault = reset_fault;
    m->status = CO_402_MASTER_BUSY;
    m->in_state_us = 0;
    m->error[0] = 0;
}

/* The command that moves the drive from its state towards the wanted one, and where it leads. */
static uint16_t towards(const co_402_master_t *m, co_402_state_t *leads_to)
{
    bool enable = m->want == CO_402_WANT_ENABLED;
    switch (m->state) {
    case CO_402_SWITCH_ON_DISABLED: *leads_to = CO_402_READY; return CO_402_CW_SHUTDOWN;
    case CO_402_READY:
        *leads_to = enable ? CO_402_SWITCHED_ON : CO_402_SWITCH_ON_DISABLED;
        return enable ? CO_402_CW_SWITCH_ON : CO_402_CW_DISABLE_VOLTAGE;
    case CO_402_SWITCHED_ON:
        *leads_to = enable ? CO_402_OPERATION_ENABLED : CO_402_SWITCH_ON_DISABLED;
        return enable ? CO_402_CW_ENABLE_OPERATION : CO_402_CW_DISABLE_VOLTAGE;
    case CO_402_FAULT: /* the rising edge: every other command has bit 7 clear */
        *leads_to = CO_402_SWITCH_ON_DISABLED;
        return CO_402_CW_FAULT_RESET;
    case CO_402_NOT_READY: /* the drive leaves these by itself */
        *leads_to = CO_402_SWITCH_ON_DISABLED;
        return CO_402_CW_DISABLE_VOLTAGE;
    case CO_402_FAULT_REACTION_ACTIVE: *leads_to = CO_402_FAULT; return CO_402_CW_DISABLE_VOLTAGE;
    default: /* operation enabled (to disable), quick stop, unknown */
        *leads_to = CO_402_SWITCH_ON_DISABLED;
        return CO_402_CW_DISABLE_VOLTAGE;
    }
}

uint16_t co_402_master_step(co_402_master_t *m, uint16_t statusword, int64_t dt_us)
{
    co_402_state_t s = co_402_state(statusword);
    if (s != m->state) {
        if (m->state == CO_402_FAULT) m->reset_fault = false; /* one reset was asked for */
        m->state = s;
        m->in_state_us = 0;
    } else {
        m->in_state_us += dt_us;
    }
    if (m->status == CO_402_MASTER_FAILED) return m->controlword = CO_402_CW_DISABLE_VOLTAGE;
    co_402_state_t wanted = m->want == CO_402_WANT_ENABLED ? CO_402_OPERATION_ENABLED : CO_402_SWITCH_ON_DISABLED;
    bool disabled_enough = m->want == CO_402_WANT_DISABLED && s == CO_402_FAULT && !m->reset_fault;
    if (s == wanted || disabled_enough) {
        m->status = CO_402_MASTER_DONE;
        m->reset_fault = false; /* the reset was for the way here: a later Fault is a new one */
        return m->controlword = s == CO_402_OPERATION_ENABLED ? CO_402_CW_ENABLE_OPERATION : CO_402_CW_DISABLE_VOLTAGE;
    }
    m->status = CO_402_MASTER_BUSY;
    if (s == CO_402_FAULT && !m->reset_fault) {
        m->status = CO_402_MASTER_FAILED;
        snprintf(m->error, sizeof m->error,
                 "node %u: drive in Fault (statusword 0x%04X); a fault reset was not requested", m->node, statusword);
        return m->controlword = CO_402_CW_DISABLE_VOLTAGE;
    }
    co_402_state_t leads_to;
    uint16_t cw = towards(m, &leads_to);
    if (m->in_state_us > m->timeout_us) {
        m->status = CO_402_MASTER_FAILED;
        snprintf(m->error, sizeof m->error, "node %u: transition %s -> %s timed out after %lld ms (statusword 0x%04X)",
                 m->node, co_402_state_name(s), co_402_state_name(leads_to), (long long)(m->in_state_us / 1000),
                 statusword);
        return m->controlword = CO_402_CW_DISABLE_VOLTAGE;
    }
    return m->controlword = cw;
}
