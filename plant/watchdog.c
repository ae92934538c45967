#include "watchdog.h"
#include <math.h>
#include <string.h>

void watchdog_init(watchdog_t *w, int64_t limit_us, int64_t period_us, int num_joints, uint32_t mode_mask)
{
    memset(w, 0, sizeof *w);
    w->limit_us = limit_us;
    w->period_us = period_us;
    w->num_joints = num_joints;
    w->mode_mask = mode_mask | 1u << RIG_COMMAND_T_MODE_DISABLED;
    w->newest_state_seq = -1;
    w->fault = RIG_STATE_T_FAULT_COMMAND_STALE; /* nothing to apply yet */
}

void watchdog_published(watchdog_t *w, int64_t seq) { w->newest_state_seq = seq; }

static int refuse(watchdog_t *w, int32_t fault)
{
    w->rejected++;
    w->fault |= fault;
    /* an invalid command means the controller is broken: stop applying its last one too */
    if (fault & RIG_STATE_T_FAULT_COMMAND_INVALID) w->have_command = false;
    return -1;
}

int watchdog_offer(watchdog_t *w, const msg_command_t *c)
{
    if (c->state_seq < 0 || c->state_seq > w->newest_state_seq) return refuse(w, RIG_STATE_T_FAULT_STALE_CONTROLLER);
    if (w->have_command && c->state_seq < w->command.state_seq)
        return refuse(w, 0); /* reordered: an older answer than the one applied */
    if (c->num_joints != w->num_joints || c->mode < 0 || c->mode > 31 || !(w->mode_mask & 1u << c->mode))
        return refuse(w, RIG_STATE_T_FAULT_COMMAND_INVALID);
    for (int j = 0; j < c->num_joints; j++)
        if (!isfinite(c->value[j])) return refuse(w, RIG_STATE_T_FAULT_COMMAND_INVALID);
    w->command = *c;
    w->have_command = true;
    w->fault &= ~(RIG_STATE_T_FAULT_COMMAND_INVALID | RIG_STATE_T_FAULT_STALE_CONTROLLER);
    return 0;
}

int8_t watchdog_output(watchdog_t *w, int64_t now_us, double *value, int64_t *command_seq)
{
    /* held over [now, now + period]: fresh if that whole tick ends within the limit */
    int64_t age_at_end = now_us + w->period_us - w->command.state_seq * w->period_us;
    bool fresh = w->have_command && !(w->fault & RIG_STATE_T_FAULT_COMMAND_INVALID) && age_at_end <= w->limit_us;
    if (!fresh) {
        w->fault |= RIG_STATE_T_FAULT_COMMAND_STALE;
        for (int j = 0; j < w->num_joints; j++) value[j] = 0;
        *command_seq = -1;
        return RIG_COMMAND_T_MODE_DISABLED;
    }
    w->fault &= ~RIG_STATE_T_FAULT_COMMAND_STALE;
    *command_seq = w->command.seq;
    int disabled = w->command.mode == RIG_COMMAND_T_MODE_DISABLED;
    for (int j = 0; j < w->num_joints; j++) value[j] = disabled ? 0 : w->command.value[j];
    return w->command.mode;
}

int64_t watchdog_expiry_us(const watchdog_t *w)
{
    if (!w->have_command || (w->fault & RIG_STATE_T_FAULT_COMMAND_INVALID)) return INT64_MIN;
    return w->command.state_seq * w->period_us + w->limit_us;
}
