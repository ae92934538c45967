/* lane.h - a lane (core/bus.h) read by the loop itself, without LCM's receive thread (issue 14).
 *
 * LCM 1.3 reads each socket in a thread of its own and signals the loop through a pipe. One
 * priority below the loop (issue 12, W5: so that a flood keeping that thread busy cannot hold the
 * loop off its tick) the thread wakes the loop about twice per datagram (perf sched,
 * docs/timing.md). A lane carries one channel, so the loop reads the lane's socket itself: one
 * wake-up a hop, nothing between. The datagrams are LCM's wire format (big-endian), each
 * validated whole before the handler sees it:
 *   one datagram:  "LC02" (0x4c433032), seqno, the channel NUL-terminated, the payload;
 *   in fragments:  "LC03" (0x4c433033), seqno, message size, offset, fragment number, fragments,
 *                  then (fragment 0 only) the channel NUL-terminated, then the data.
 * A message in fragments is put together in the lane's own buffer (one message at a time, as an
 * LCM sender sends them: a fragment of another seqno drops the one under way). Anything else
 * (another magic, a channel that is not the lane's, a length or offset out of bounds, a
 * fragment out of order) is refused and counted; nothing reaches the handler but whole
 * messages on the lane's channel. */
#ifndef HILRIG_LANE_H
#define HILRIG_LANE_H

#include <lcm/lcm.h>
#include <stdint.h>
#include <stdio.h>
#include "core/bus.h"
#include "core/err.h"

#define LANE_MAX_MESSAGE 8192 /* bytes of one message put together (twice MSG_MAX_BYTES) */
#define LANE_MAX_DATAGRAM 65536

typedef struct lane {
    int fd;
    char channel[BUS_CHANNEL_LEN];
    lcm_msg_handler_t handler;
    void *user;
    int64_t received, refused; /* whole messages handed over; datagrams refused */
    /* the message in fragments under way */
    uint32_t seqno, size, got, fragments_left;
    int next_fragment; /* -1: none under way */
    uint8_t datagram[LANE_MAX_DATAGRAM];
    uint8_t message[LANE_MAX_MESSAGE];
} lane_t;

/* Opens the socket of LANE_URL (udpm://ADDR:PORT[?...], from bus_lane_url), joined to its group,
 * for CHANNEL's messages, each handed to HANDLER(rbuf, CHANNEL, USER) with rbuf->lcm NULL.
 * 0, or -1 with ERR naming the URL and the cause. */
int lane_open(lane_t *l, const char *lane_url, const char *channel, lcm_msg_handler_t handler, void *user,
              char err[ERR_LEN]);
/* Reads one datagram (the socket is non-blocking): 1 one was read (a message handed over, a
 * fragment taken, or refused and counted: something came, as LCM's handle says), 0 nothing
 * waiting, -1 the socket failed. */
int lane_handle(lane_t *l);
void lane_close(lane_t *l);
/* Writes ,"lane":{"channel":..,"received":..,"refused":..} (inside a stats object). */
void lane_json(FILE *f, const lane_t *l);

/* The parser alone, for tests and lane_handle: takes one datagram of LEN bytes. 1 a message is
 * whole (*DATA, *SIZE: in the lane's buffer or the datagram), 0 a fragment taken, -1 refused. */
int lane_take(lane_t *l, const uint8_t *datagram, int len, const uint8_t **data, uint32_t *size);

#endif
