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
/* tick_wait's accounting without its sleep, for a caller woken at NOW_US by a timer of its own
 * (tick_timer_*): the lateness, the tick advanced, whole periods behind skipped into *missed. */
int64_t tick_account(tick_t *t, int64_t now_us, int64_t *missed);

/* A timer for a poll set that fires at an absolute time on CLOCK_MONOTONIC (timerfd): a loop
 * that waits for datagrams and its deadline in one poll, the deadline kept by the kernel.
 * tick_timer_open returns the descriptor or -1 with the reason in ERR; tick_timer_arm sets it to
 * fire at MONO_US (0, or -1: errno). Reading the expiry is the caller's (bus_handle_until). */
int tick_timer_open(char err[ERR_LEN]);
int tick_timer_arm(int fd, int64_t mono_us);

/* Asks for SCHED_FIFO at PRIORITY and locks memory. Returns 0, or -1 with the reason in ERR
 * (the caller decides whether running without real-time is acceptable). */
int tick_request_realtime(int priority, char err[ERR_LEN]);

#endif
