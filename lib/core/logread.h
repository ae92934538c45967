/* logread.h - reads an LCM event log (lcm-logger, the plant's --record) one event at a time.
 *
 * Each event: sync word 0xEDA1DA01, event number (int64), timestamp (int64), channel length
 * (int32), data length (int32), the channel, the data; all big-endian. The channel is at most
 * LCM_MAX_CHANNEL_NAME_LENGTH bytes and the data at most LOGREAD_MAX_DATA.
 *
 * One policy for a damaged log: reading stops at the first event that is not whole and well
 * formed (a torn last event when a logger is killed mid-write, a bad sync word, an absurd
 * length), with no attempt to find a later event; the events before it are good. The reader
 * keeps where the damage starts (the byte offset of that event), how many events were read and
 * why, and logread_damage() says it in the one form every tool prints:
 *   "LOG: damaged at byte N after K events: reason"
 * (with " (not an LCM log?)" when K is 0). */
#ifndef HILRIG_LOGREAD_H
#define HILRIG_LOGREAD_H

#include <stdbool.h>
#include <stdint.h>
#include "core/err.h"

#define LOGREAD_MAX_DATA (64 << 20) /* bytes of one event's data; more is damage, not a message */

typedef struct logread logread_t;

typedef struct {
    int64_t eventnum;    /* as written in the log */
    int64_t timestamp;   /* us */
    int64_t offset;      /* byte offset of the event in the file */
    const char *channel; /* NUL-terminated; valid until the next logread_next */
    const void *data;
    int32_t datalen;      /* the message's encoding: its seal (core/seal.h), if any, cut off: a log
                             keeps messages for what they say, their freshness is long gone */
    int32_t recorded_len; /* as recorded, seal included */
} logread_event_t;

/* Opens PATH (a regular file) for reading; NULL with "PATH: reason" in ERR. */
logread_t *logread_open(const char *path, char err[ERR_LEN]);
/* The next event into EV: 1, or 0 at the end of the log, whether clean or damaged
 * (logread_damaged says which; out of memory for an event's data stops it the same way, the
 * line then saying "unread at byte N" instead of "damaged"). */
int logread_next(logread_t *r, logread_event_t *ev);
/* Events read so far. */
int64_t logread_events(const logread_t *r);
/* Reading stopped at damage: where it starts (-1 when there is none). */
bool logread_damaged(const logread_t *r);
int64_t logread_damage_offset(const logread_t *r);
/* "PATH: damaged at byte N after K events: reason" into LINE, and LINE; "" when the log is whole. */
const char *logread_damage(const logread_t *r, char line[ERR_LEN]);
void logread_close(logread_t *r);

#endif
