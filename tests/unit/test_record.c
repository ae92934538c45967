/* lib/core/record.h against the independent reader lib/core/logread: what is put is read back
 * byte for byte, in order, with its channel and timestamp; a ring too small for the burst loses
 * events and counts each one (written + lost = put, and the seqs the reader misses are the lost
 * ones, first and last as counted); a writer on a full disk (/dev/full) says the error, counts
 * every event after it as unwritten, and record_sync / record_close fail. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "core/logread.h"
#include "core/record.h"
#include "tests/unit/testing.h"

/* A message as the rig's types start: fingerprint, utime, seq (big-endian), then LEN - 24 bytes. */
static int message(uint8_t *buf, int64_t seq, int len)
{
    memset(buf, 0, 24);
    for (int i = 0; i < 8; i++) buf[16 + i] = (uint8_t)((uint64_t)seq >> (56 - 8 * i));
    for (int i = 24; i < len; i++) buf[i] = (uint8_t)(seq * 13 + i);
    return len;
}

static const char *path_of(const char *name)
{
    static char path[256];
    snprintf(path, sizeof path, "%s/%s", tmpdir, name);
    return path;
}

/* The event K of the test stream: its channel, its timestamp and its message (LEN bytes in BUF). */
static const char *channel_of(int k) { return k % 3 ? "RIG_STATE" : "X_RIG_COMMAND"; }
static int message_of(uint8_t *buf, int k) { return message(buf, k, 24 + (k * 37) % 700); }

/* PATH holds events 0..N-1 of the test stream, byte for byte, read by the independent reader. */
static void assert_stream(const char *path, int n)
{
    char err[ERR_LEN];
    static uint8_t buf[RECORD_MAX_DATA];
    logread_t *lr = logread_open(path, err);
    assert_non_null(lr);
    logread_event_t ev;
    int k = 0;
    while (logread_next(lr, &ev)) {
        int len = message_of(buf, k);
        assert_int_equal(ev.eventnum, k);
        assert_int_equal(ev.timestamp, 1000000 + k);
        assert_string_equal(ev.channel, channel_of(k));
        assert_int_equal(ev.recorded_len, len);
        assert_memory_equal(ev.data, buf, (size_t)ev.datalen);
        k++;
    }
    assert_false(logread_damaged(lr));
    logread_close(lr);
    assert_int_equal(k, n);
}

static void test_round_trip(void **state)
{
    (void)state;
    record_t r;
    char err[ERR_LEN];
    const char *path = path_of("round.lcm");
    assert_int_equal(record_open(&r, path, 1 << 16, err), 0);
    enum { N = 3000 };
    static uint8_t buf[RECORD_MAX_DATA];
    for (int k = 0; k < N; k++) {
        assert_int_equal(record_put(&r, channel_of(k), 1000000 + k, buf, message_of(buf, k)), 0);
        if (k % 50 == 0) assert_int_equal(record_sync(&r), 0);
    }
    assert_int_equal(record_close(&r), 0);
    assert_stream(path, N);
}

/* The counters once synced: every event and byte written, nothing lost. */
static void test_stats_before_close(void **state)
{
    (void)state;
    record_t r;
    char err[ERR_LEN];
    const char *path = path_of("stats.lcm");
    assert_int_equal(record_open(&r, path, 1 << 16, err), 0);
    static uint8_t buf[RECORD_MAX_DATA];
    int64_t bytes = 0;
    for (int k = 0; k < 100; k++) {
        int len = message(buf, k, 100);
        assert_int_equal(record_put(&r, "RIG_STATE", k, buf, len), 0);
        bytes += 28 + 9 + len;
    }
    assert_int_equal(record_sync(&r), 0);
    record_stats_t st;
    record_stats(&r, &st);
    assert_int_equal(st.events, 100);
    assert_int_equal(st.bytes, bytes);
    assert_int_equal(st.overflows, 0);
    assert_int_equal(st.write_errno, 0);
    assert_int_equal(st.failed_at, -1);
    assert_true(st.high_water > 0 && st.high_water <= 1 << 16);
    assert_int_equal(record_close(&r), 0);
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    fseek(f, 0, SEEK_END);
    assert_int_equal(ftell(f), bytes);
    fclose(f);
}

/* A burst into the smallest ring: the writer cannot keep up with a loop that never waits. */
static void test_overflow_counted_exactly(void **state)
{
    (void)state;
    record_t r;
    char err[ERR_LEN];
    const char *path = path_of("small.lcm");
    assert_int_equal(record_open(&r, path, RECORD_MIN_RING, err), 0);
    enum { N = 200000, LEN = 600 };
    static uint8_t buf[RECORD_MAX_DATA];
    int64_t refused = 0;
    for (int k = 0; k < N; k++) refused += record_put(&r, "RIG_STATE", k, buf, message(buf, k, LEN)) != 0;
    /* one too long for any ring: refused and counted, never written */
    message(buf, N, 24);
    refused += record_put(&r, "RIG_STATE", N, buf, RECORD_MAX_DATA + 1) != 0;
    assert_int_equal(record_sync(&r), 0);
    record_stats_t st;
    record_stats(&r, &st);
    assert_int_equal(record_close(&r), -1); /* something was lost: said, and close fails */
    assert_true(refused > 0);
    assert_int_equal(st.overflows, refused);
    assert_int_equal(st.events + st.overflows, N + 1);
    assert_true(st.high_water <= RECORD_MIN_RING);
    assert_string_equal(st.lost_channel, "RIG_STATE");

    logread_t *lr = logread_open(path, err);
    assert_non_null(lr);
    logread_event_t ev;
    int64_t read = 0, expect = 0, missing = 0, first_missing = -1;
    while (logread_next(lr, &ev)) {
        int64_t seq = 0;
        for (int i = 0; i < 8; i++) seq = seq << 8 | ((const uint8_t *)ev.data)[16 + i];
        if (seq < expect)
            fail_msg("event %lld: seq %lld after %lld", (long long)read, (long long)seq, (long long)expect - 1);
        if (seq > expect) {
            if (first_missing < 0) first_missing = expect;
            missing += seq - expect;
        }
        message(buf, seq, LEN);
        assert_memory_equal(ev.data, buf, LEN);
        expect = seq + 1;
        read++;
    }
    if (expect < N) {
        if (first_missing < 0) first_missing = expect;
        missing += N - expect;
    }
    assert_false(logread_damaged(lr));
    logread_close(lr);
    assert_int_equal(read, st.events);
    assert_int_equal(missing + 1, st.overflows); /* + the one too long */
    assert_int_equal(st.lost_first_seq, first_missing);
    assert_int_equal(st.lost_last_seq, N); /* the too long one, seq N, last */
}

static void test_full_disk(void **state)
{
    (void)state;
    record_t r;
    char err[ERR_LEN];
    assert_int_equal(record_open(&r, "/dev/full", 1 << 16, err), 0);
    static uint8_t buf[RECORD_MAX_DATA];
    for (int k = 0; k < 10; k++) assert_int_equal(record_put(&r, "RIG_STATE", k, buf, message(buf, 100 + k, 200)), 0);
    assert_int_equal(record_sync(&r), -1);
    for (int k = 10; k < 15; k++)
        assert_int_equal(record_put(&r, "RIG_COMMAND", k, buf, message(buf, 100 + k, 200)), 0);
    assert_int_equal(record_sync(&r), -1);
    record_stats_t st;
    record_stats(&r, &st);
    assert_int_equal(st.write_errno, ENOSPC);
    assert_string_equal(st.write_error, strerror(ENOSPC)); /* taken by the writer, not the loop */
    assert_int_equal(record_lost(&r), 15);
    assert_int_equal(st.failed_at, 0);
    assert_int_equal(st.events, 0);
    assert_int_equal(st.unwritten, 15);
    assert_string_equal(st.failed_channel, "RIG_STATE"); /* the event it failed at: the first */
    assert_int_equal(st.failed_seq, 100);
    assert_int_equal(record_close(&r), -1);
}

/* The loop's own record (lockstep): each event is in the file when record_put returns (its size
 * is the events' sum, read back by the independent reader), with no writer thread; a full disk
 * fails the put that failed, at once, and every later one. */
static void test_in_loop(void **state)
{
    (void)state;
    record_t r;
    char err[ERR_LEN];
    const char *path = path_of("in_loop.lcm");
    assert_int_equal(record_open_in_loop(&r, path, RECORD_MIN_RING * 4, err), 0);
    static uint8_t buf[RECORD_MAX_DATA];
    long size = 0;
    for (int k = 0; k < 500; k++) {
        int len = message_of(buf, k);
        assert_int_equal(record_put(&r, channel_of(k), 1000000 + k, buf, len), 0);
        size += 28 + (long)strlen(channel_of(k)) + len; /* the event's header, its channel, the data */
        FILE *f = fopen(path, "rb");
        assert_non_null(f);
        fseek(f, 0, SEEK_END);
        assert_int_equal(ftell(f), size); /* written, not waiting in the ring */
        fclose(f);
    }
    assert_int_equal(record_sync(&r), 0);
    assert_int_equal(record_close(&r), 0);
    assert_stream(path, 500);

    assert_int_equal(record_open_in_loop(&r, "/dev/full", RECORD_MIN_RING, err), 0);
    assert_int_equal(record_put(&r, "RIG_STATE", 0, buf, message(buf, 7, 200)), -1); /* the first fails */
    assert_int_equal(record_sync(&r), -1);
    assert_int_equal(record_put(&r, "RIG_STATE", 1, buf, message(buf, 8, 200)), -1);
    record_stats_t st;
    record_stats(&r, &st);
    assert_int_equal(st.write_errno, ENOSPC);
    assert_int_equal(st.failed_seq, 7);
    assert_int_equal(st.unwritten, 2);
    assert_int_equal(record_close(&r), -1);
}

static void test_open_errors(void **state)
{
    (void)state;
    record_t r;
    char err[ERR_LEN];
    assert_int_equal(record_open(&r, path_of("x.lcm"), RECORD_MIN_RING - 1, err), -1);
    assert_non_null(strstr(err, "ring of 4095 bytes: at least 4096"));
    assert_int_equal(record_open(&r, "/nonexistent-dir/x.lcm", 1 << 16, err), -1);
    assert_string_equal(err, "/nonexistent-dir/x.lcm: cannot create: No such file or directory");
    assert_int_equal(record_put(NULL, "A", 0, "", 0), 0);
    assert_int_equal(record_close(NULL), 0);
}

static int setup(void **state)
{
    (void)state;
    return tmpdir_make("record");
}

static int teardown(void **state)
{
    (void)state;
    return tmpdir_remove();
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_round_trip),
        cmocka_unit_test(test_stats_before_close),
        cmocka_unit_test(test_overflow_counted_exactly),
        cmocka_unit_test(test_full_disk),
        cmocka_unit_test(test_in_loop),
        cmocka_unit_test(test_open_errors),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
