/* record.h - a process's own record of what it publishes: an LCM event log written in real
 * time without touching the 1 kHz path's timing (issue 13).
 *
 * record_put, on the loop, only copies the encoded message (seal included: what was published)
 * into a ring of bytes allocated at record_open: no allocation, no system call, never waits. A
 * writer thread drains the ring into the log, one write(2) an event, so the file is readable up
 * to the last complete event at any moment (a torn last event at worst, which every reader of
 * lib/core/logread stops at). One producer (the thread that calls record_put) and one consumer
 * (the writer), through C11 atomics.
 *
 * Nothing is lost silently:
 *  - ring full (the writer fell behind by more than the ring holds): the event is dropped and
 *    counted (overflows, with the channel and seq of the first and the last lost); the writer
 *    says it on stderr once, record_close says the totals;
 *  - a write fails (disk full, I/O error): said once on stderr with errno, the event and what
 *    is lost (it and every later event: the record ends there); later events are drained and
 *    counted as unwritten.
 * A rig message begins with its fingerprint, utime and seq (lcmtypes/): the seq of an event is
 * read from its bytes 16..23 (-1 when shorter). */
#ifndef HILRIG_RECORD_H
#define HILRIG_RECORD_H

#include <pthread.h>
#ifdef __cplusplus /* C++ sources include it through seal.h; only C code touches the fields */
#define RECORD_ATOMIC(type) type
#else
#include <stdatomic.h>
#define RECORD_ATOMIC(type) _Atomic type
#endif
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include "core/err.h"

#define RECORD_MAX_CHANNEL 63         /* bytes of a channel name */
#define RECORD_MAX_DATA 8192          /* bytes of one message; longer ones are counted as lost */
#define RECORD_MIN_RING 4096          /* smallest ring record_open takes */
#define RECORD_DEFAULT_RING (1 << 20) /* bytes: about 2.5 s of a 1 kHz state stream */
#define RECORD_ERROR_LEN 64           /* bytes of a write error's text, with its NUL */

typedef struct {
    int64_t events, bytes;                       /* written to the log (bytes: the file's size) */
    int64_t high_water;                          /* most bytes ever waiting in the ring */
    int64_t capacity;                            /* the ring's bytes */
    int64_t overflows;                           /* events lost: the ring was full */
    int64_t lost_first_seq, lost_last_seq;       /* of the first and the last of them (-1: none) */
    char lost_channel[RECORD_MAX_CHANNEL + 1];   /* the first one's channel */
    int write_errno;                             /* the failed write's errno (0: none) */
    int64_t failed_at;                           /* the event number the record ends before (-1: it does not) */
    char failed_channel[RECORD_MAX_CHANNEL + 1]; /* that event's channel and seq (-1: none) */
    int64_t failed_seq;
    char write_error[RECORD_ERROR_LEN]; /* strerror of write_errno, taken by the writer ("" none) */
    int64_t unwritten;                  /* events drained after the write error, not written */
} record_stats_t;

/* Caller-owned; its fields are the module's. */
typedef struct {
    char path[256];
    int fd;
    uint8_t *ring;
    uint64_t capacity;
    RECORD_ATOMIC(uint64_t) head, tail; /* bytes put, bytes drained (head: the producer's, tail: the writer's) */
    RECORD_ATOMIC(int64_t) high_water, overflows, lost_first_seq, lost_last_seq;
    char lost_channel[RECORD_MAX_CHANNEL + 1]; /* set by the producer before overflows becomes 1 */
    RECORD_ATOMIC(int64_t) events, bytes, unwritten, failed_at;
    RECORD_ATOMIC(int) write_errno;              /* set last (release), after failed_*: */
    char failed_channel[RECORD_MAX_CHANNEL + 1]; /* the writer's, read once write_errno is set */
    int64_t failed_seq;
    char write_error[RECORD_ERROR_LEN]; /* said here, by the writer: the loop formats nothing */
    RECORD_ATOMIC(bool) stop;
    int64_t overflows_said;
    uint8_t *event; /* the writer's: one event as written */
    pthread_t writer;
    int wake_fd, drained_fd; /* eventfds: record_sync wakes the writer, the writer says it drained */
    RECORD_ATOMIC(bool) syncing;
    bool in_loop; /* record_open_in_loop: no writer thread, record_put writes */
    bool open;
} record_t;

/* Creates PATH (truncated) and starts the writer with a ring of CAPACITY_BYTES (at least
 * RECORD_MIN_RING). 0, or -1 with "PATH: reason" in ERR. */
int record_open(record_t *r, const char *path, int64_t capacity_bytes, char err[ERR_LEN]);
/* record_open without a writer thread: record_put writes each event at once, one write(2), on
 * the caller's thread (lockstep, where the loop may wait: a write costs less than waking a
 * writer thread and waiting for it, and a failure is seen at the event that failed). */
int record_open_in_loop(record_t *r, const char *path, int64_t capacity_bytes, char err[ERR_LEN]);
/* record_open, the events added at the end of PATH (a one-shot sender's record: rig-operator
 * and rig-force, an event an invocation). */
int record_open_append(record_t *r, const char *path, int64_t capacity_bytes, char err[ERR_LEN]);
/* The 1 kHz path: copies the LEN bytes of DATA on CHANNEL, received (published) at UTIME_US, into
 * the ring. 0, or -1 when dropped (ring full, or too long: counted as an overflow; in the loop's
 * record also once a write has failed). R NULL: 0. */
int record_put(record_t *r, const char *channel, int64_t utime_us, const void *data, int len);
/* Waits until everything put so far is written (lockstep: the loop may wait). 0, or -1 once a
 * write has failed (ERRNO in the stats). */
int record_sync(record_t *r);
/* The seq of a rig message's LEN-byte encoding (its bytes 16..23), or -1 when shorter. */
int64_t record_seq_of(const void *data, int len);
/* A snapshot of the counters (any thread). */
void record_stats(record_t *r, record_stats_t *st);
/* The events lost so far (overflows and unwritten): two atomic loads, for the loop to poll. */
int64_t record_lost(record_t *r);
/* The counters as JSON members: ,"record":{...} */
void record_json(record_t *r, FILE *f);
/* Drains what is left, stops the writer, closes the file, says on stderr what was lost (if
 * anything). 0, or -1 when anything was lost (overflow or write error). R not open: 0. */
int record_close(record_t *r);

#endif
