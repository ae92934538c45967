#include "core/tick.h"
#include <errno.h>
#include <sched.h>
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/timerfd.h>
#include <time.h>

static int64_t clock_us(clockid_t id)
{
    struct timespec ts;
    clock_gettime(id, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

int64_t tick_monotonic_us(void) { return clock_us(CLOCK_MONOTONIC); }
int64_t tick_wall_us(void) { return clock_us(CLOCK_REALTIME); }

void tick_init(tick_t *t, int64_t period_us, int64_t now_us)
{
    t->period_us = period_us;
    t->start_us = now_us;
    t->count = 0;
}

int64_t tick_deadline_us(const tick_t *t) { return t->start_us + t->count * t->period_us; }

void tick_sleep_until(int64_t mono_us)
{
    struct timespec ts = { mono_us / 1000000, (mono_us % 1000000) * 1000 };
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR) {}
}

int64_t tick_wait(tick_t *t, int64_t *missed)
{
    tick_sleep_until(tick_deadline_us(t));
    return tick_account(t, tick_monotonic_us(), missed);
}

int64_t tick_account(tick_t *t, int64_t now_us, int64_t *missed)
{
    int64_t late = now_us - tick_deadline_us(t);
    t->count++;
    /* Falling behind by whole periods: skip them rather than fire a burst of late ticks. */
    int64_t behind = late / t->period_us;
    if (behind > 0) {
        t->count += behind;
        if (missed) *missed += behind;
    }
    return late;
}

int tick_timer_open(char err[ERR_LEN])
{
    int fd = timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
    if (fd < 0) snprintf(err, ERR_LEN, "timerfd_create: %s", strerror(errno));
    return fd;
}

int tick_timer_arm(int fd, int64_t mono_us)
{
    struct itimerspec its = { .it_value = { mono_us / 1000000, (mono_us % 1000000) * 1000 } };
    return timerfd_settime(fd, TFD_TIMER_ABSTIME, &its, NULL);
}

int tick_request_realtime(int priority, char err[ERR_LEN])
{
    struct sched_param sp = { .sched_priority = priority };
    if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
        snprintf(err, ERR_LEN,
                 "SCHED_FIFO priority %d refused (%s): running without real-time "
                 "priority; run as root or grant CAP_SYS_NICE / an rtprio limit",
                 priority, strerror(errno));
        return -1;
    }
    if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
        snprintf(err, ERR_LEN,
                 "mlockall refused (%s): memory is not locked; raise the memlock "
                 "limit (ulimit -l)",
                 strerror(errno));
        return -1;
    }
    return 0;
}
