/* bus.h - LCM helpers shared by every process: the URL, opening with an error that says how to
 * fix it, channel names with the rig's prefix, and a timed wait on the LCM file descriptor. */
#ifndef HILRIG_BUS_H
#define HILRIG_BUS_H

#include <lcm/lcm.h>
#include <stdint.h>
#include "core/err.h"

#define BUS_DEFAULT_URL "udpm://239.255.76.67:7667?ttl=0"
#define BUS_CHANNEL_LEN 64
#define BUS_URL_LEN 256

/* Lanes (the rig file's bus.lanes): on a udpm URL the two 1 kHz channels travel on ports of their
 * own, the state on the rig's port + BUS_LANE_STATE and the command on + BUS_LANE_COMMAND, same
 * group and options. A datagram then wakes only the processes that listen to its channel: a
 * state wakes neither the logger nor its sender (a handle that only publishes has no receive
 * thread), a command not teleop. Everything else stays on the rig's URL. */
enum { BUS_LANE_STATE = 1, BUS_LANE_COMMAND = 2 };

/* URL: the explicit one if non-NULL, else $LCM_DEFAULT_URL, else BUS_DEFAULT_URL. */
const char *bus_url(const char *explicit_url);
/* Opens the bus; NULL with a message in ERR naming the URL and the likely fix. */
lcm_t *bus_open(const char *url, char err[ERR_LEN]);
/* PREFIX + NAME into OUT ("" prefix leaves NAME). */
const char *bus_channel(char out[BUS_CHANNEL_LEN], const char *prefix, const char *name);
/* The URL of LANE beside URL into OUT: 0, or -1 with ERR when URL is not udpm://ADDR:PORT[?OPTIONS]
 * or the lane's port is past 65535. */
int bus_lane_url(char out[BUS_URL_LEN], const char *url, int lane, char err[ERR_LEN]);

/* The handles a loop receives on (its bus, the lanes it listens to), each once: LCM handles, and
 * lanes it reads itself (core/lane.h). */
#define BUS_SET_MAX 3
struct lane;
typedef struct {
    lcm_t *lcm[BUS_SET_MAX];
    int num;
    struct lane *lane[BUS_SET_MAX];
    int num_lanes;
} bus_set_t;
/* Adds LCM to S unless it is NULL or already in it (without lanes a lane is the bus itself). */
void bus_set_add(bus_set_t *s, lcm_t *lcm);
/* Adds a lane the loop reads itself (NULL: nothing). */
void bus_set_add_lane(bus_set_t *s, struct lane *lane);
/* Handles the messages ready on S, waiting for the first up to TIMEOUT_US (<0: forever) or until
 * OTHER_FD (>= 0: a timer, a CAN socket) is readable, which comes first and is not read.
 * Returns 1 handled, 2 OTHER_FD readable (nothing handled), 0 timed out or interrupted by a
 * signal, -1 error (OTHER_FD not a descriptor, LCM failed). */
int bus_set_handle(const bus_set_t *s, int other_fd, int64_t timeout_us);

/* Handles at most one message, waiting up to TIMEOUT_US (<0: forever).
 * Returns 1 handled, 0 timed out, -1 error (EINTR returns 0). */
int bus_handle(lcm_t *lcm, int64_t timeout_us);
/* Handles what is ready on S, waiting until TIMER_FD (core/tick.h: tick_timer_arm) fires.
 * Returns 1 handled, 2 the timer fired (read; nothing handled: the deadline comes first),
 * 0 interrupted by a signal, -1 error (TIMER_FD not a descriptor, LCM failed). */
int bus_handle_until(const bus_set_t *s, int timer_fd);

#endif
