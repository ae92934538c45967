#include "core/record.h"
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <string.h>
#include <sys/eventfd.h>
#include <time.h>
#include <unistd.h>

/* One event in the ring: this header, the channel, the data, padded to 8 bytes. */
typedef struct {
    uint32_t size; /* of the whole entry, padding included */
    uint32_t channel_len;
    int32_t data_len;
    uint32_t pad;
    int64_t utime_us;
} entry_t;

#define LOG_SYNC 0xEDA1DA01u
#define LOG_HEADER 28         /* sync, eventnum, timestamp, channel length, data length */
#define WRITER_NAP_NS 1000000 /* the writer's sleep when the ring is empty: 1 ms */

static uint64_t padded(uint64_t n) { return (n + 7) & ~(uint64_t)7; }

static void ring_copy_in(record_t *r, uint64_t at, const void *src, size_t n)
{
    size_t pos = (size_t)(at % r->capacity), first = r->capacity - pos < n ? r->capacity - pos : n;
    memcpy(r->ring + pos, src, first);
    memcpy(r->ring, (const uint8_t *)src + first, n - first);
}

static void ring_copy_out(const record_t *r, uint64_t at, void *dst, size_t n)
{
    size_t pos = (size_t)(at % r->capacity), first = r->capacity - pos < n ? r->capacity - pos : n;
    memcpy(dst, r->ring + pos, first);
    memcpy((uint8_t *)dst + first, r->ring, n - first);
}

int64_t record_seq_of(const void *data, int len)
{
    if (len < 24) return -1;
    const uint8_t *p = (const uint8_t *)data + 16;
    uint64_t v = 0;
    for (int i = 0; i < 8; i++) v = v << 8 | p[i];
    return (int64_t)v;
}

static void put_be(uint8_t *p, uint64_t v, int n)
{
    for (int i = n - 1; i >= 0; i--, v >>= 8) p[i] = (uint8_t)v;
}

static uint64_t drain(record_t *r);

int record_put(record_t *r, const char *channel, int64_t utime_us, const void *data, int len)
{
    if (!r || !r->open) return 0;
    size_t channel_len = strnlen(channel, RECORD_MAX_CHANNEL + 1);
    uint64_t size = padded(sizeof(entry_t) + channel_len + (uint64_t)(len > 0 ? len : 0));
    uint64_t head = atomic_load_explicit(&r->head, memory_order_relaxed);
    uint64_t used = head - atomic_load_explicit(&r->tail, memory_order_acquire);
    if (len < 0 || len > RECORD_MAX_DATA || channel_len > RECORD_MAX_CHANNEL || used + size > r->capacity) {
        int64_t seq = record_seq_of(data, len);
        if (atomic_load_explicit(&r->overflows, memory_order_relaxed) == 0) {
            memcpy(r->lost_channel, channel, channel_len < RECORD_MAX_CHANNEL ? channel_len : RECORD_MAX_CHANNEL);
            atomic_store_explicit(&r->lost_first_seq, seq, memory_order_relaxed);
        }
        atomic_store_explicit(&r->lost_last_seq, seq, memory_order_relaxed);
        atomic_fetch_add_explicit(&r->overflows, 1, memory_order_release);
        return -1;
    }
    entry_t e = { (uint32_t)size, (uint32_t)channel_len, len, 0, utime_us };
    ring_copy_in(r, head, &e, sizeof e);
    ring_copy_in(r, head + sizeof e, channel, channel_len);
    ring_copy_in(r, head + sizeof e + channel_len, data, (size_t)len);
    if ((int64_t)(used + size) > atomic_load_explicit(&r->high_water, memory_order_relaxed))
        atomic_store_explicit(&r->high_water, (int64_t)(used + size), memory_order_relaxed);
    atomic_store_explicit(&r->head, head + size, memory_order_release);
    if (r->in_loop) drain(r); /* the loop is the writer */
    return r->in_loop && atomic_load_explicit(&r->write_errno, memory_order_relaxed) ? -1 : 0;
}

/* Writes all N bytes; 0, or -1 with errno. */
static int write_all(int fd, const uint8_t *p, size_t n)
{
    while (n > 0) {
        ssize_t k = write(fd, p, n);
        if (k < 0 && errno == EINTR) continue;
        if (k < 0) return -1;
        if (k == 0) {
            errno = EIO;
            return -1;
        }
        p += k;
        n -= (size_t)k;
    }
    return 0;
}

/* The writer's: one entry at TAIL from the ring to the log (or counted as unwritten once a write
 * has failed). Returns the entry's size. */
static uint64_t write_entry(record_t *r, uint64_t tail)
{
    entry_t e;
    ring_copy_out(r, tail, &e, sizeof e);
    int64_t eventnum = atomic_load_explicit(&r->events, memory_order_relaxed);
    if (atomic_load_explicit(&r->write_errno, memory_order_relaxed)) {
        atomic_fetch_add_explicit(&r->unwritten, 1, memory_order_relaxed);
        return e.size;
    }
    uint8_t *ev = r->event;
    put_be(ev, LOG_SYNC, 4);
    put_be(ev + 4, (uint64_t)eventnum, 8);
    put_be(ev + 12, (uint64_t)e.utime_us, 8);
    put_be(ev + 20, e.channel_len, 4);
    put_be(ev + 24, (uint64_t)(uint32_t)e.data_len, 4);
    ring_copy_out(r, tail + sizeof e, ev + LOG_HEADER, e.channel_len);
    ring_copy_out(r, tail + sizeof e + e.channel_len, ev + LOG_HEADER + e.channel_len, (size_t)e.data_len);
    size_t n = LOG_HEADER + e.channel_len + (size_t)e.data_len;
    if (write_all(r->fd, ev, n)) {
        int code = errno ? errno : EIO;
        memcpy(r->failed_channel, ev + LOG_HEADER, e.channel_len);
        r->failed_seq = record_seq_of(ev + LOG_HEADER + e.channel_len, e.data_len);
        snprintf(r->write_error, sizeof r->write_error, "%s", strerror(code));
        fprintf(stderr,
                "%s: --record %s: write failed at event %lld (%s seq %lld): %s; the record ends before it, "
                "that event and every later one not recorded\n",
                program_invocation_short_name, r->path, (long long)eventnum, r->failed_channel,
                (long long)r->failed_seq, strerror(code));
        atomic_store_explicit(&r->failed_at, eventnum, memory_order_relaxed);
        atomic_store_explicit(&r->write_errno, code, memory_order_release);
        atomic_fetch_add_explicit(&r->unwritten, 1, memory_order_relaxed);
        return e.size;
    }
    atomic_store_explicit(&r->bytes, atomic_load_explicit(&r->bytes, memory_order_relaxed) + (int64_t)n,
                          memory_order_relaxed);
    atomic_store_explicit(&r->events, eventnum + 1, memory_order_relaxed);
    return e.size;
}

static void say_overflows(record_t *r)
{
    int64_t n = atomic_load_explicit(&r->overflows, memory_order_acquire);
    if (n == 0 || r->overflows_said) return;
    r->overflows_said = n;
    fprintf(stderr,
            "%s: --record %s: ring full (%llu bytes): events lost from %s seq %lld on (the totals at exit); the "
            "loop goes on\n",
            program_invocation_short_name, r->path, (unsigned long long)r->capacity, r->lost_channel,
            (long long)atomic_load_explicit(&r->lost_first_seq, memory_order_relaxed));
}

/* Wakes whoever polls FD (an eventfd). */
static void poke(int fd)
{
    uint64_t one = 1;
    (void)!write(fd, &one, sizeof one);
}

/* Waits up to NS for FD (an eventfd) to be poked, and clears it. */
static void wait_poke(int fd, int ns)
{
    struct pollfd p = { .fd = fd, .events = POLLIN };
    struct timespec t = { 0, ns };
    uint64_t n;
    if (ppoll(&p, 1, &t, NULL) > 0) (void)!read(fd, &n, sizeof n);
}

/* The consumer's: writes every entry put so far; returns the tail reached. */
static uint64_t drain(record_t *r)
{
    uint64_t tail = atomic_load_explicit(&r->tail, memory_order_relaxed);
    uint64_t head = atomic_load_explicit(&r->head, memory_order_acquire);
    while (tail != head) {
        tail += write_entry(r, tail);
        atomic_store_explicit(&r->tail, tail, memory_order_release);
    }
    return tail;
}

static void *writer_main(void *arg)
{
    record_t *r = arg;
    for (;;) {
        bool stopping = atomic_load(&r->stop);
        uint64_t tail = drain(r);
        say_overflows(r);
        if (atomic_load(&r->syncing)) poke(r->drained_fd);
        if (stopping) return NULL; /* drained after the stop was asked: nothing can come later */
        if (atomic_load_explicit(&r->head, memory_order_acquire) == tail) wait_poke(r->wake_fd, WRITER_NAP_NS);
    }
}

static int open_with(record_t *r, const char *path, int64_t capacity_bytes, int mode, bool in_loop, char err[ERR_LEN])
{
    memset(r, 0, sizeof *r);
    r->fd = -1;
    if (snprintf(r->path, sizeof r->path, "%s", path) >= (int)sizeof r->path)
        return err_set(err, "%s: path too long", path);
    if (capacity_bytes < RECORD_MIN_RING)
        return err_set(err, "%s: ring of %lld bytes: at least %d", path, (long long)capacity_bytes, RECORD_MIN_RING);
    r->capacity = (uint64_t)capacity_bytes;
    atomic_store(&r->lost_first_seq, -1);
    atomic_store(&r->lost_last_seq, -1);
    atomic_store(&r->failed_at, -1);
    r->failed_seq = -1;
    r->ring = malloc(r->capacity);
    r->event = malloc(LOG_HEADER + RECORD_MAX_CHANNEL + RECORD_MAX_DATA);
    if (!r->ring || !r->event) {
        free(r->ring);
        free(r->event);
        return err_set(err, "%s: ring of %lld bytes: out of memory", path, (long long)capacity_bytes);
    }
    memset(r->ring, 0, r->capacity); /* touched now, not on the loop's first lap */
    r->fd = open(path, O_WRONLY | O_CREAT | O_CLOEXEC | mode, 0644);
    if (r->fd < 0) {
        err_set(err, "%s: cannot create: %s", path, strerror(errno));
        free(r->ring);
        free(r->event);
        return -1;
    }
    r->wake_fd = eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
    r->drained_fd = eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
    r->in_loop = in_loop;
    int rc = r->wake_fd < 0 || r->drained_fd < 0 ? errno
             : in_loop                           ? 0
                                                 : pthread_create(&r->writer, NULL, writer_main, r);
    if (rc) {
        close(r->fd);
        if (r->wake_fd >= 0) close(r->wake_fd);
        if (r->drained_fd >= 0) close(r->drained_fd);
        free(r->ring);
        free(r->event);
        return err_set(err, "%s: writer thread: %s", path, strerror(rc));
    }
    r->open = true;
    return 0;
}

int record_open(record_t *r, const char *path, int64_t capacity_bytes, char err[ERR_LEN])
{
    return open_with(r, path, capacity_bytes, O_TRUNC, false, err);
}

int record_open_in_loop(record_t *r, const char *path, int64_t capacity_bytes, char err[ERR_LEN])
{
    return open_with(r, path, capacity_bytes, O_TRUNC, true, err);
}

int record_open_append(record_t *r, const char *path, int64_t capacity_bytes, char err[ERR_LEN])
{
    return open_with(r, path, capacity_bytes, O_APPEND, false, err);
}

int record_sync(record_t *r)
{
    if (!r || !r->open) return 0;
    if (r->in_loop) return atomic_load_explicit(&r->write_errno, memory_order_relaxed) ? -1 : 0; /* written */
    uint64_t target = atomic_load_explicit(&r->head, memory_order_relaxed);
    atomic_store(&r->syncing, true);
    while (atomic_load_explicit(&r->tail, memory_order_acquire) < target) {
        poke(r->wake_fd);
        wait_poke(r->drained_fd, WRITER_NAP_NS);
    }
    atomic_store(&r->syncing, false);
    return atomic_load_explicit(&r->write_errno, memory_order_relaxed) ? -1 : 0;
}

void record_stats(record_t *r, record_stats_t *st)
{
    memset(st, 0, sizeof *st);
    st->lost_first_seq = st->lost_last_seq = st->failed_at = st->failed_seq = -1;
    if (!r || !r->open) return;
    st->overflows = atomic_load_explicit(&r->overflows, memory_order_acquire);
    if (st->overflows) {
        memcpy(st->lost_channel, r->lost_channel, sizeof st->lost_channel);
        st->lost_first_seq = atomic_load_explicit(&r->lost_first_seq, memory_order_relaxed);
        st->lost_last_seq = atomic_load_explicit(&r->lost_last_seq, memory_order_relaxed);
    }
    st->events = atomic_load_explicit(&r->events, memory_order_relaxed);
    st->bytes = atomic_load_explicit(&r->bytes, memory_order_relaxed);
    st->high_water = atomic_load_explicit(&r->high_water, memory_order_relaxed);
    st->capacity = (int64_t)r->capacity;
    st->write_errno = atomic_load_explicit(&r->write_errno, memory_order_acquire);
    if (st->write_errno) {
        memcpy(st->failed_channel, r->failed_channel, sizeof st->failed_channel);
        st->failed_seq = r->failed_seq;
        memcpy(st->write_error, r->write_error, sizeof st->write_error);
    }
    st->failed_at = atomic_load_explicit(&r->failed_at, memory_order_relaxed);
    st->unwritten = atomic_load_explicit(&r->unwritten, memory_order_relaxed);
}

int64_t record_lost(record_t *r)
{
    if (!r || !r->open) return 0;
    return atomic_load_explicit(&r->overflows, memory_order_relaxed) +
           atomic_load_explicit(&r->unwritten, memory_order_relaxed);
}

void record_json(record_t *r, FILE *f)
{
    record_stats_t st;
    record_stats(r, &st);
    fprintf(
        f,
        ",\"record\":{\"path\":\"%s\",\"events\":%lld,\"bytes\":%lld,\"ring_bytes\":%lld,\"high_water\":%lld,"
        "\"overflows\":%lld,\"lost_channel\":\"%s\",\"lost_first_seq\":%lld,\"lost_last_seq\":%lld,"
        "\"write_error\":\"%s\",\"failed_at\":%lld,\"failed_channel\":\"%s\",\"failed_seq\":%lld,\"unwritten\":%lld}",
        r && r->open ? r->path : "", (long long)st.events, (long long)st.bytes, (long long)st.capacity,
        (long long)st.high_water, (long long)st.overflows, st.lost_channel, (long long)st.lost_first_seq,
        (long long)st.lost_last_seq, st.write_error, (long long)st.failed_at, st.failed_channel,
        (long long)st.failed_seq, (long long)st.unwritten);
}

int record_close(record_t *r)
{
    if (!r || !r->open) return 0;
    atomic_store(&r->stop, true);
    poke(r->wake_fd);
    if (!r->in_loop) pthread_join(r->writer, NULL);
    say_overflows(r); /* in the loop's record: an event too long for the ring */
    record_stats_t st;
    record_stats(r, &st);
    int rc = 0;
    if (close(r->fd) && !st.write_errno) {
        fprintf(stderr, "%s: --record %s: close: %s\n", program_invocation_short_name, r->path, strerror(errno));
        rc = -1;
    }
    if (st.overflows) {
        fprintf(stderr,
                "%s: --record %s: %lld events lost, the ring full (%lld bytes): %s seq %lld to %lld among them\n",
                program_invocation_short_name, r->path, (long long)st.overflows, (long long)st.capacity,
                st.lost_channel, (long long)st.lost_first_seq, (long long)st.lost_last_seq);
        rc = -1;
    }
    if (st.write_errno) {
        fprintf(stderr, "%s: --record %s: %lld events written, %lld not after the write error (%s)\n",
                program_invocation_short_name, r->path, (long long)st.events, (long long)st.unwritten,
                strerror(st.write_errno));
        rc = -1;
    }
    close(r->wake_fd);
    close(r->drained_fd);
    free(r->ring);
    free(r->event);
    r->open = false;
    return rc;
}
