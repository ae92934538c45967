/* tick.h - a periodic tick on CLOCK_MONOTONIC with absolute deadlines, and the real-time
 * request (SCHED_FIFO + mlockall) that says clearly when the system refused it. */
#ifndef HILRIG_TICK_H
#define HILRIG_TICK_H

#include <stdint.h>
#include "core/err.h"

typedef struct {
    int64_t period_us;
    int64_t start_us; /* CLOCK_MONOTONIC at tick 0 */
    int64_t count;    /* ticks elapsed: the deadline of the next one is start + count*period */
} tick_t;

int64_t tick_monotonic_us(void);
int64_t tick_wall_us(void); /* CLOCK_REALTIME, LCM's utime convention */

void tick_init(tick_t *t, int64_t period_us, int64_t now_us);
int64_t tick_deadline_us(const tick_t *t); /* monotonic time of the next tick */
/* Sleeps until MONO_US on CLOCK_MONOTONIC (signals do not end it early). */
void tick_sleep_until(int64_t mono_us);
/* Sleeps until the next deadline; returns the wake-up lateness in us and advances. When the
 * loop fell more than one period behind, the missed ticks are skipped and counted in *missed. */
int64_t tick_wait(tick_t *t, int64_t *missed);

/* Asks for SCHED_FIFO at PRIORITY and locks memory. Returns 0, or -1 with the reason in ERR
 * (the caller decides whether running without real-time is acceptable). */
int tick_request_realtime(int priority, char err[ERR_LEN]);

#endif
