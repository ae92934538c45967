#include "core/logread.h"
#include "core/seal.h"
#include <errno.h>
#include <stdarg.h>
#include <lcm/lcm.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#define SYNC 0xEDA1DA01u
#define HEADER_LEN 28 /* sync 4, eventnum 8, timestamp 8, channel length 4, data length 4 */

struct logread {
    FILE *f;
    char path[4096];
    int64_t offset; /* of the next event */
    int64_t events;
    int64_t damage_offset; /* -1: none */
    bool unread;           /* stopped for want of memory, not damage */
    char reason[128];
    char channel[LCM_MAX_CHANNEL_NAME_LENGTH + 1];
    uint8_t *data;
    size_t capacity;
};

logread_t *logread_open(const char *path, char err[ERR_LEN])
{
    /* fopen() alone accepts a folder and then reads nothing */
    struct stat st;
    if (stat(path, &st) != 0) {
        err_set(err, "%s: %s", path, strerror(errno));
        return NULL;
    }
    if (!S_ISREG(st.st_mode)) {
        err_set(err, "%s: not a regular file", path);
        return NULL;
    }
    logread_t *r = calloc(1, sizeof *r);
    if (!r) {
        err_set(err, "%s: out of memory", path);
        return NULL;
    }
    if (!(r->f = fopen(path, "rb"))) {
        err_set(err, "%s: %s", path, strerror(errno));
        free(r);
        return NULL;
    }
    snprintf(r->path, sizeof r->path, "%s", path);
    r->damage_offset = -1;
    return r;
}

static uint64_t be(const uint8_t *p, int n)
{
    uint64_t v = 0;
    for (int i = 0; i < n; i++) v = v << 8 | p[i];
    return v;
}

/* Stops reading: the event at the current offset is damaged, for the reason given. */
static int damaged(logread_t *r, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static int damaged(logread_t *r, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(r->reason, sizeof r->reason, fmt, ap);
    va_end(ap);
    r->damage_offset = r->offset;
    return 0;
}

/* A short read: the end of the file (a torn event), or an error. */
static int short_read(logread_t *r, size_t got, size_t want, const char *what)
{
    if (ferror(r->f)) return damaged(r, "read error: %s", strerror(errno));
    return damaged(r, "truncated: %zu of %zu bytes of its %s", got, want, what);
}

int logread_next(logread_t *r, logread_event_t *ev)
{
    if (r->damage_offset >= 0) return 0;
    uint8_t h[HEADER_LEN];
    size_t got = fread(h, 1, sizeof h, r->f);
    if (got == 0 && feof(r->f)) return 0; /* the clean end */
    if (got < sizeof h) return short_read(r, got, sizeof h, "header");
    uint32_t sync = (uint32_t)be(h, 4);
    int32_t channel_len = (int32_t)be(h + 20, 4), data_len = (int32_t)be(h + 24, 4);
    if (sync != SYNC) return damaged(r, "bad sync word 0x%08x", sync);
    if (channel_len < 1 || channel_len > LCM_MAX_CHANNEL_NAME_LENGTH)
        return damaged(r, "absurd channel length %d (1..%d)", channel_len, LCM_MAX_CHANNEL_NAME_LENGTH);
    if (data_len < 0 || data_len > LOGREAD_MAX_DATA)
        return damaged(r, "absurd data length %d (0..%d)", data_len, LOGREAD_MAX_DATA);
    if ((size_t)data_len > r->capacity) {
        size_t capacity = r->capacity ? r->capacity : 4096;
        while (capacity < (size_t)data_len) capacity *= 2;
        uint8_t *grown = realloc(r->data, capacity);
        if (!grown) {
            r->unread = true;
            return damaged(r, "out of memory for its %d bytes of data", data_len);
        }
        r->data = grown;
        r->capacity = capacity;
    }
    size_t body = (size_t)channel_len + (size_t)data_len;
    got = fread(r->channel, 1, (size_t)channel_len, r->f);
    if (got == (size_t)channel_len) got += fread(r->data, 1, (size_t)data_len, r->f);
    if (got < body) return short_read(r, got, body, "channel and data");
    r->channel[channel_len] = '\0';
    *ev = (logread_event_t){ .eventnum = (int64_t)be(h + 4, 8),
                             .timestamp = (int64_t)be(h + 12, 8),
                             .offset = r->offset,
                             .channel = r->channel,
                             .data = r->data,
                             .datalen = seal_strip(r->data, data_len),
                             .recorded_len = data_len };
    r->offset += HEADER_LEN + (int64_t)body;
    r->events++;
    return 1;
}

int64_t logread_events(const logread_t *r) { return r->events; }
bool logread_damaged(const logread_t *r) { return r->damage_offset >= 0; }
int64_t logread_damage_offset(const logread_t *r) { return r->damage_offset; }

const char *logread_damage(const logread_t *r, char line[ERR_LEN])
{
    if (r->damage_offset < 0) line[0] = '\0';
    else
        err_set(line, "%s: %s at byte %lld after %lld events: %s%s", r->path, r->unread ? "unread" : "damaged",
                (long long)r->damage_offset, (long long)r->events, r->reason, r->events ? "" : " (not an LCM log?)");
    return line;
}

void logread_close(logread_t *r)
{
    if (!r) return;
    fclose(r->f);
    free(r->data);
    free(r);
}
