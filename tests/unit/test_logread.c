/* lib/core/logread.h against liblcm's own writer (lcm_eventlog_write_event): a log read back
 * exactly, event by event and byte offset by byte offset (the offsets worked out from the
 * format: 28 header bytes + channel + data per event); the last event cut at every byte, a bad
 * sync word, absurd lengths: each reported as damage where the event starts, after the events
 * before it, in the one line every tool prints. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include <lcm/lcm.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "core/logread.h"

#define NUM_EVENTS 5

static char dir[64], path[128], cut_path[160];
static const char *const channels[NUM_EVENTS] = { "RIG_STATE", "A", "RIG_JOINT_TARGET", "X_RIG_COMMAND", "RIG_STATE" };
static int32_t lengths[NUM_EVENTS] = { 100, 0, 7, 5000, 33 };
static int64_t offsets[NUM_EVENTS + 1]; /* where each event starts, and the end */

static uint8_t byte_of(int event, int i) { return (uint8_t)(event * 31 + i * 7); }

static int setup(void **state)
{
    snprintf(dir, sizeof dir, "/tmp/hilrig-test-logread-XXXXXX");
    if (!mkdtemp(dir)) return -1;
    snprintf(path, sizeof path, "%s/log.lcm", dir);
    snprintf(cut_path, sizeof cut_path, "%s/cut.lcm", dir);
    lcm_eventlog_t *log = lcm_eventlog_create(path, "w");
    if (!log) return -1;
    static uint8_t data[5000];
    offsets[0] = 0;
    for (int e = 0; e < NUM_EVENTS; e++) {
        for (int i = 0; i < lengths[e]; i++) data[i] = byte_of(e, i);
        lcm_eventlog_event_t ev = { .eventnum = e,
                                    .timestamp = 1000000 * e + 17,
                                    .channellen = (int32_t)strlen(channels[e]),
                                    .datalen = lengths[e],
                                    .channel = (char *)channels[e],
                                    .data = data };
        if (lcm_eventlog_write_event(log, &ev)) return -1;
        offsets[e + 1] = offsets[e] + 28 + (int64_t)strlen(channels[e]) + lengths[e];
    }
    lcm_eventlog_destroy(log);
    return 0;
}

static int teardown(void **state)
{
    unlink(path);
    unlink(cut_path);
    rmdir(dir);
    return 0;
}

/* The log's bytes; write_cut: N bytes as cut_path. */
static size_t read_all(uint8_t **bytes)
{
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    static uint8_t buf[1 << 16];
    size_t n = fread(buf, 1, sizeof buf, f);
    fclose(f);
    *bytes = buf;
    return n;
}

static void write_cut(const uint8_t *bytes, size_t n)
{
    FILE *f = fopen(cut_path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(bytes, 1, n, f), n);
    fclose(f);
}

/* Reads FILE to its end: the events read, and the damage line into LINE. */
static int64_t read_through(const char *file, char line[ERR_LEN])
{
    char err[ERR_LEN];
    logread_t *r = logread_open(file, err);
    assert_non_null(r);
    logread_event_t ev;
    while (logread_next(r, &ev) == 1) {}
    assert_int_equal(logread_next(r, &ev), 0); /* and stays at the end */
    int64_t n = logread_events(r);
    logread_damage(r, line);
    logread_close(r);
    return n;
}

static void reads_back_what_liblcm_wrote(void **state)
{
    char err[ERR_LEN], line[ERR_LEN];
    logread_t *r = logread_open(path, err);
    assert_non_null(r);
    logread_event_t ev;
    for (int e = 0; e < NUM_EVENTS; e++) {
        assert_int_equal(logread_next(r, &ev), 1);
        assert_int_equal(ev.eventnum, e);
        assert_int_equal(ev.timestamp, 1000000 * e + 17);
        assert_int_equal(ev.offset, offsets[e]);
        assert_string_equal(ev.channel, channels[e]);
        assert_int_equal(ev.datalen, lengths[e]);
        const uint8_t *d = ev.data;
        for (int i = 0; i < lengths[e]; i++)
            if (d[i] != byte_of(e, i)) fail_msg("event %d byte %d: %d != %d", e, i, d[i], byte_of(e, i));
    }
    assert_int_equal(logread_next(r, &ev), 0);
    assert_int_equal(logread_events(r), NUM_EVENTS);
    assert_false(logread_damaged(r));
    assert_int_equal(logread_damage_offset(r), -1);
    assert_string_equal(logread_damage(r, line), "");
    logread_close(r);

    uint8_t *bytes;
    assert_int_equal(read_all(&bytes), offsets[NUM_EVENTS]);
}

static void the_last_event_cut_at_every_byte(void **state)
{
    uint8_t *bytes;
    size_t n = read_all(&bytes);
    int64_t last = offsets[NUM_EVENTS - 1];
    char line[ERR_LEN], want[ERR_LEN];
    for (int64_t cut = last; cut <= (int64_t)n; cut++) {
        write_cut(bytes, (size_t)cut);
        int64_t events = read_through(cut_path, line);
        if (cut == last || cut == (int64_t)n) { /* whole events only: a clean end */
            assert_int_equal(events, cut == last ? NUM_EVENTS - 1 : NUM_EVENTS);
            assert_string_equal(line, "");
            continue;
        }
        assert_int_equal(events, NUM_EVENTS - 1);
        int64_t got = cut - last, body = (int64_t)strlen(channels[NUM_EVENTS - 1]) + lengths[NUM_EVENTS - 1];
        int n = snprintf(want, sizeof want, "%s: damaged at byte %lld after 4 events: truncated: ", cut_path,
                         (long long)last);
        if (got < 28) snprintf(want + n, sizeof want - n, "%lld of 28 bytes of its header", (long long)got);
        else
            snprintf(want + n, sizeof want - n, "%lld of %lld bytes of its channel and data", (long long)(got - 28),
                     (long long)body);
        assert_string_equal(line, want);
    }
}

/* Event E's header with FIELD_OFFSET (0 sync, 20 channel length, 24 data length) set to VALUE. */
static void corrupt(int e, int field_offset, uint32_t value)
{
    uint8_t *bytes;
    size_t n = read_all(&bytes);
    static uint8_t copy[1 << 16];
    memcpy(copy, bytes, n);
    uint8_t *p = copy + offsets[e] + field_offset;
    p[0] = (uint8_t)(value >> 24), p[1] = (uint8_t)(value >> 16), p[2] = (uint8_t)(value >> 8), p[3] = (uint8_t)value;
    write_cut(copy, n);
}

static void bad_sync_and_absurd_lengths(void **state)
{
    /* event E's header field at byte FIELD (0 sync, 20 channel length, 24 data length) set to VALUE:
     * the damage starts at event E, after the E events before it */
    static const struct {
        int event, field;
        uint32_t value;
        const char *reason;
    } cases[] = {
        { 2, 0, 0xEDA1DA02, "bad sync word 0xeda1da02" },
        { 3, 24, 0x7fffffff, "absurd data length 2147483647 (0..67108864)" },
        { 1, 24, 0xffffffff, "absurd data length -1 (0..67108864)" },
        { 4, 20, 64, "absurd channel length 64 (1..63)" },
        { 0, 0, 0x12345678, "bad sync word 0x12345678 (not an LCM log?)" }, /* nothing read: maybe no log */
    };
    assert_int_equal(LOGREAD_MAX_DATA, 67108864);
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char line[ERR_LEN], want[ERR_LEN];
        corrupt(cases[i].event, cases[i].field, cases[i].value);
        assert_int_equal(read_through(cut_path, line), cases[i].event);
        snprintf(want, sizeof want, "%s: damaged at byte %lld after %d events: %s", cut_path,
                 (long long)offsets[cases[i].event], cases[i].event, cases[i].reason);
        assert_string_equal(line, want);
    }
}

static void an_empty_file_is_a_clean_end(void **state)
{
    char line[ERR_LEN];
    write_cut((const uint8_t *)"", 0);
    assert_int_equal(read_through(cut_path, line), 0);
    assert_string_equal(line, "");
}

static void open_refuses_a_missing_file_and_a_folder(void **state)
{
    char err[ERR_LEN], want[ERR_LEN];
    snprintf(want, sizeof want, "%s/none.lcm", dir);
    assert_null(logread_open(want, err));
    strcat(want, ": No such file or directory");
    assert_string_equal(err, want);
    assert_null(logread_open(dir, err));
    snprintf(want, sizeof want, "%s: not a regular file", dir);
    assert_string_equal(err, want);
    logread_close(NULL); /* allowed, like free(NULL) */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(reads_back_what_liblcm_wrote),
        cmocka_unit_test(the_last_event_cut_at_every_byte),
        cmocka_unit_test(bad_sync_and_absurd_lengths),
        cmocka_unit_test(an_empty_file_is_a_clean_end),
        cmocka_unit_test(open_refuses_a_missing_file_and_a_folder),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
