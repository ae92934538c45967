/* bus.h - LCM helpers shared by every process: the URL, opening with an error that says how to
 * fix it, channel names with the rig's prefix, and a timed wait on the LCM file descriptor. */
#ifndef HILRIG_BUS_H
#define HILRIG_BUS_H

#include <lcm/lcm.h>
#include <stdint.h>
#include "core/err.h"

#define BUS_DEFAULT_URL "udpm://239.255.76.67:7667?ttl=0"
#define BUS_CHANNEL_LEN 64

/* URL: the explicit one if non-NULL, else $LCM_DEFAULT_URL, else BUS_DEFAULT_URL. */
const char *bus_url(const char *explicit_url);
/* Opens the bus; NULL with a message in ERR naming the URL and the likely fix. */
lcm_t *bus_open(const char *url, char err[ERR_LEN]);
/* PREFIX + NAME into OUT ("" prefix leaves NAME). */
const char *bus_channel(char out[BUS_CHANNEL_LEN], const char *prefix, const char *name);
/* Handles at most one message, waiting up to TIMEOUT_US (<0: forever).
 * Returns 1 handled, 0 timed out, -1 error (EINTR returns 0). */
int bus_handle(lcm_t *lcm, int64_t timeout_us);
/* Handles at most one message, waiting until TIMER_FD (core/tick.h: tick_timer_arm) fires.
 * Returns 1 handled, 2 the timer fired (read; nothing handled: the deadline comes first),
 * 0 interrupted by a signal, -1 error (TIMER_FD not a descriptor, LCM failed). */
int bus_handle_until(lcm_t *lcm, int timer_fd);

#endif
