/* watchdog.h - the plant's gate between RIG_COMMAND and the actuators.
 *
 * A command is accepted only if it answers a state this plant published in this run (a
 * controller left running from an earlier run answers states that were never sent: start-up
 * guard), has the rig's joint count, a mode the actuators accept and finite values; an invalid
 * one also withdraws the command before it (zero until a fresh valid command). What is held over
 * the tick [t, t + period] is the last accepted command if it is still younger than the limit at
 * the end of that tick, its age counted from the state it answers; after that, or before any
 * command, zero actuation (MODE_DISABLED), with FAULT_COMMAND_STALE set until a fresh valid
 * command arrives. Time is injected (sim us). */
#ifndef HILRIG_WATCHDOG_H
#define HILRIG_WATCHDOG_H

#include <stdbool.h>
#include <stdint.h>
#include "core/msg.h"

typedef struct {
    int64_t limit_us, period_us;
    int num_joints;
    uint32_t mode_mask;       /* 1 << MODE_* the plant's actuators accept */
    int64_t newest_state_seq; /* -1 until the first state is published */
    bool have_command;
    msg_command_t command; /* last accepted */
    int32_t fault;         /* rig_state_t FAULT_* bits currently set */
    int64_t rejected;      /* commands refused since start */
} watchdog_t;

void watchdog_init(watchdog_t *w, int64_t limit_us, int64_t period_us, int num_joints, uint32_t mode_mask);
/* The plant published state SEQ, at sim time SEQ * period. */
void watchdog_published(watchdog_t *w, int64_t seq);
/* Returns 0 if accepted; -1 if refused (counted, fault bit set). */
int watchdog_offer(watchdog_t *w, const msg_command_t *c);
/* What to hold over the tick starting at NOW_US: returns the mode and fills VALUE[num_joints]. */
int8_t watchdog_output(watchdog_t *w, int64_t now_us, double *value, int64_t *command_seq);
/* Until when (sim us) the last accepted command may be applied: its state's time plus the limit;
 * INT64_MIN when there is none to apply. A backend that integrates over ticks it slept through
 * applies the command up to there and zero from there on. */
int64_t watchdog_expiry_us(const watchdog_t *w);

#endif
