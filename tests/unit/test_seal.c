/* core/seal: the layout against the documented one (each field at its offset, the code against
 * libsodium's one-shot keyed BLAKE2b over bytes assembled here), and opening: a genuine message
 * once, then each way of refusing it (no seal, zero code, any byte changed, another channel,
 * key or role, a replay, a date outside the window), each counted under its reason; a bus
 * without a key; the replay window over reordering; one source bound at a time. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>
#include <sodium.h>
#include <sys/stat.h>
#include <unistd.h>
#include "testing.h"
#include "core/seal.h"

#define WINDOW 1000000
#define NOW 1700000000000000ll
#define CH "LABRIG_COMMAND"

static char dir[64];

static const char *key_file(const char *name, int fill, int bytes, mode_t mode)
{
    static char path[128];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "w");
    for (int i = 0; i < bytes; i++) fputc((i * 7 + fill) & 0xff, f);
    fclose(f);
    chmod(path, mode);
    return path;
}

static int setup(void **state)
{
    snprintf(dir, sizeof dir, "/tmp/hilrig-seal-XXXXXX");
    return mkdtemp(dir) ? 0 : -1;
}

static int teardown(void **state)
{
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    return system(cmd);
}

static void init(seal_t *s, seal_role_t role, const char *key)
{
    char err[ERR_LEN];
    assert_int_equal(seal_init(s, role, key, WINDOW, err), 0);
}

static uint64_t be(const uint8_t *p, int n)
{
    uint64_t v = 0;
    for (int i = 0; i < n; i++) v = v << 8 | p[i];
    return v;
}

/* a message of LEN bytes sealed by S at T */
static int sealed(seal_t *s, const char *channel, uint8_t *buf, int len, int64_t t)
{
    for (int i = 0; i < len; i++) buf[i] = (uint8_t)(i * 31 + 5);
    return seal_append(s, channel, buf, len, 512, t);
}

static void the_layout_is_the_documented_one(void **state)
{
    seal_t s;
    const char *key = key_file("a.key", 1, 32, 0600);
    init(&s, SEAL_CONTROLLER, key);
    uint8_t buf[512];
    assert_int_equal(sealed(&s, CH, buf, 100, NOW), 100 + SEAL_BYTES);
    assert_int_equal(sealed(&s, CH, buf, 100, NOW + 7), 100 + SEAL_BYTES);
    const uint8_t *t = buf + 100;
    assert_memory_equal(t, "HRS1", 4);
    assert_int_equal(t[4], SEAL_CONTROLLER);
    assert_int_equal(be(t + 5, 4), (uint64_t)getpid());
    assert_true(be(t + 9, 8) != 0);
    assert_int_equal(be(t + 17, 8), 2); /* the second message */
    assert_int_equal(be(t + 25, 8), (uint64_t)(NOW + 7));
    /* the code: keyed BLAKE2b-256 over domain (with its NUL), channel length and name, encoding, seal head */
    uint8_t layout[256];
    size_t n = 0;
    memcpy(layout, "hilrig.seal.1", 14), n = 14;
    layout[n++] = (uint8_t)strlen(CH);
    memcpy(layout + n, CH, strlen(CH)), n += strlen(CH);
    memcpy(layout + n, buf, 100 + 33), n += 133;
    unsigned char k[32], mac[32];
    for (int i = 0; i < 32; i++) k[i] = (uint8_t)((i * 7 + 1) & 0xff);
    crypto_generichash(mac, 32, layout, n, k, 32);
    assert_memory_equal(t + 33, mac, 32);
    assert_int_equal(seal_strip(buf, 100 + SEAL_BYTES), 100);
    assert_int_equal(seal_strip(buf, 100), 100);
    assert_int_equal(seal_sent_us(buf, 100 + SEAL_BYTES), NOW + 7);                 /* as be(t + 25, 8) above */
    assert_int_equal(seal_sent_us(buf, 100), -1);                                   /* no seal there */
    assert_int_equal(seal_sent_us(buf, SEAL_BYTES - 1), -1);                        /* too short for one */
    assert_int_equal(seal_append(&s, CH, buf, 100, 100 + SEAL_BYTES - 1, NOW), -1); /* no room */
}

static int64_t total(const seal_t *s, seal_reason_t why)
{
    int64_t n = 0;
    for (int c = 0; c < SEAL_NUM_CHANNELS; c++) n += s->refused[c][why];
    return n;
}

static void a_genuine_message_opens_once_and_every_alteration_is_refused(void **state)
{
    const char *key = key_file("b.key", 2, 32, 0600);
    seal_t tx, rx, other_key, teleop;
    init(&tx, SEAL_CONTROLLER, key);
    init(&rx, SEAL_PLANT, key);
    init(&teleop, SEAL_TELEOP, key);
    init(&other_key, SEAL_CONTROLLER, key_file("c.key", 3, 32, 0600));
    uint8_t buf[512], copy[512];
    int n = sealed(&tx, CH, buf, 80, NOW);
    seal_sender_t from;
    assert_int_equal(seal_open(&rx, SEAL_CH_COMMAND, CH, buf, n, NOW + 10, &from), 80);
    assert_true(seal_same(&from, &tx.self));
    /* the same bytes again: replayed */
    assert_int_equal(seal_open(&rx, SEAL_CH_COMMAND, CH, buf, n, NOW + 20, NULL), -1);
    assert_int_equal(rx.refused[SEAL_CH_COMMAND][SEAL_REPLAYED], 1);
    /* every byte changed, one at a time: forged (or, in the magic, unsigned: no seal found) */
    n = sealed(&tx, CH, buf, 80, NOW);
    for (int i = 0; i < n; i++) {
        memcpy(copy, buf, (size_t)n);
        copy[i] ^= 0x40;
        assert_int_equal(seal_open(&rx, SEAL_CH_COMMAND, CH, copy, n, NOW, NULL), -1);
    }
    assert_int_equal(rx.refused[SEAL_CH_COMMAND][SEAL_UNSIGNED], 4);
    assert_int_equal(rx.refused[SEAL_CH_COMMAND][SEAL_FORGED], n - 4);
    /* another channel (a command replayed as a target), another key, a role not of the channel */
    assert_int_equal(seal_open(&rx, SEAL_CH_COMMAND, "LABRIG_COMMANDS", buf, n, NOW, NULL), -1);
    int m = sealed(&other_key, CH, copy, 80, NOW);
    assert_int_equal(seal_open(&rx, SEAL_CH_COMMAND, CH, copy, m, NOW, NULL), -1);
    m = sealed(&teleop, CH, copy, 80, NOW);
    assert_int_equal(seal_open(&rx, SEAL_CH_COMMAND, CH, copy, m, NOW, NULL), -1);
    assert_int_equal(rx.refused[SEAL_CH_COMMAND][SEAL_FORGED], n - 4 + 3);
    /* the untouched one still opens (nothing above was taken as seen) */
    assert_int_equal(seal_open(&rx, SEAL_CH_COMMAND, CH, buf, n, NOW, NULL), 80);
    /* no seal, a zero code, a cut seal: unsigned */
    assert_int_equal(seal_open(&rx, SEAL_CH_COMMAND, CH, buf, 80, NOW, NULL), -1);
    memcpy(copy, buf, (size_t)n);
    memset(copy + 80 + 33, 0, 32);
    assert_int_equal(seal_open(&rx, SEAL_CH_COMMAND, CH, copy, n, NOW, NULL), -1);
    assert_int_equal(seal_open(&rx, SEAL_CH_COMMAND, CH, buf, n - 1, NOW, NULL), -1);
    assert_int_equal(seal_open(&rx, SEAL_CH_COMMAND, CH, buf, 0, NOW, NULL), -1);
    assert_int_equal(rx.refused[SEAL_CH_COMMAND][SEAL_UNSIGNED], 4 + 4);
    /* the refusals were all on RIG_COMMAND */
    assert_int_equal(total(&rx, SEAL_FORGED) + total(&rx, SEAL_UNSIGNED) + total(&rx, SEAL_REPLAYED),
                     rx.refused[SEAL_CH_COMMAND][SEAL_FORGED] + 8 + 1);
}

static void dates_outside_the_window_are_replays(void **state)
{
    const char *key = key_file("d.key", 4, 32, 0600);
    seal_t tx, rx;
    init(&tx, SEAL_OPERATOR, key);
    init(&rx, SEAL_PLANT, key);
    const char *ch = "RIG_OPERATOR";
    const int64_t sent[] = { NOW - WINDOW, NOW + WINDOW, INT64_MIN, INT64_MAX, 0, -1 };
    uint8_t buf[512];
    for (size_t i = 0; i < sizeof sent / sizeof sent[0]; i++) {
        int n = sealed(&tx, ch, buf, 30, sent[i]);
        assert_int_equal(seal_open(&rx, SEAL_CH_OPERATOR, ch, buf, n, NOW, NULL), -1);
    }
    assert_int_equal(rx.refused[SEAL_CH_OPERATOR][SEAL_REPLAYED], 6);
    int n = sealed(&tx, ch, buf, 30, NOW - WINDOW + 1);
    assert_int_equal(seal_open(&rx, SEAL_CH_OPERATOR, ch, buf, n, NOW, NULL), 30);
    n = sealed(&tx, ch, buf, 30, NOW + WINDOW - 1);
    assert_int_equal(seal_open(&rx, SEAL_CH_OPERATOR, ch, buf, n, NOW, NULL), 30);
}

static void reordered_messages_open_once_within_the_window(void **state)
{
    const char *key = key_file("e.key", 5, 32, 0600);
    seal_t tx, rx;
    init(&tx, SEAL_PLANT, key);
    init(&rx, SEAL_CONTROLLER, key);
    enum { N = 100 };
    static uint8_t msgs[N][512];
    int len[N];
    for (int i = 0; i < N; i++) len[i] = sealed(&tx, "RIG_STATE", msgs[i], 40, NOW);
    /* 99 first, then 98 .. 36 (within 64 of the top) open, 35 and older do not */
    assert_int_equal(seal_open(&rx, SEAL_CH_STATE, "RIG_STATE", msgs[99], len[99], NOW, NULL), 40);
    for (int i = 98; i >= 0; i--) {
        int rc = seal_open(&rx, SEAL_CH_STATE, "RIG_STATE", msgs[i], len[i], NOW, NULL);
        assert_int_equal(rc, 99 - i < 64 ? 40 : -1);
    }
    for (int i = 99; i >= 36; i--) /* and each once */
        assert_int_equal(seal_open(&rx, SEAL_CH_STATE, "RIG_STATE", msgs[i], len[i], NOW, NULL), -1);
    assert_int_equal(rx.refused[SEAL_CH_STATE][SEAL_REPLAYED], 36 + 64);
}

static void many_senders_each_keep_their_counters(void **state)
{
    const char *key = key_file("f.key", 6, 32, 0600);
    enum { SENDERS = SEAL_PEERS };
    static seal_t tx[SENDERS];
    seal_t rx;
    init(&rx, SEAL_CONTROLLER, key);
    uint8_t buf[512];
    for (int round = 0; round < 3; round++)
        for (int i = 0; i < SENDERS; i++) {
            if (!round) init(&tx[i], SEAL_TELEOP, key);
            int n = sealed(&tx[i], "RIG_JOINT_TARGET", buf, 20, NOW + round);
            assert_int_equal(seal_open(&rx, SEAL_CH_JOINT_TARGET, "RIG_JOINT_TARGET", buf, n, NOW + round, NULL), 20);
            assert_int_equal(seal_open(&rx, SEAL_CH_JOINT_TARGET, "RIG_JOINT_TARGET", buf, n, NOW + round, NULL), -1);
        }
    assert_int_equal(rx.refused[SEAL_CH_JOINT_TARGET][SEAL_REPLAYED], 3 * SENDERS);
}

static void a_bus_without_a_key_refuses_nothing_and_still_names_the_sender(void **state)
{
    seal_t tx, rx;
    init(&tx, SEAL_CONTROLLER, NULL);
    init(&rx, SEAL_PLANT, "");
    uint8_t buf[512];
    int n = sealed(&tx, CH, buf, 50, NOW);
    for (int i = 0; i < 32; i++) assert_int_equal(buf[50 + 33 + i], 0);
    seal_sender_t from;
    assert_int_equal(seal_open(&rx, SEAL_CH_COMMAND, CH, buf, n, NOW, &from), 50);
    assert_true(seal_same(&from, &tx.self));
    assert_int_equal(seal_open(&rx, SEAL_CH_COMMAND, CH, buf, n, NOW, &from), 50);  /* replays: not checked */
    assert_int_equal(seal_open(&rx, SEAL_CH_COMMAND, CH, buf, 50, NOW, &from), 50); /* no seal: anonymous */
    assert_int_equal(from.nonce, 0);
    char name[SEAL_NAME_LEN];
    assert_string_equal(seal_sender_name(&from, name), "anonymous (no seal)");
    seal_sender_name(&tx.self, name);
    assert_non_null(strstr(name, "controller pid "));
    for (int r = 0; r < SEAL_REASONS; r++) assert_int_equal(total(&rx, (seal_reason_t)r), 0);
}

static void one_source_is_bound_until_unbound(void **state)
{
    seal_binding_t b = { 0 };
    seal_sender_t a = { SEAL_CONTROLLER, 10, 111 }, c = { SEAL_CONTROLLER, 10, 222 };
    assert_true(seal_bind(&b, &a));
    assert_true(seal_bind(&b, &a));
    assert_false(seal_bind(&b, &c));
    assert_false(seal_bind(&b, &c));
    assert_int_equal(b.foreign, 2);
    assert_true(seal_same(&b.last_other, &c));
    seal_unbind(&b);
    assert_true(seal_bind(&b, &c));
    assert_false(seal_bind(&b, &a));
}

/* teleop follows one plant's clock: another's states are refused while the one followed
 * speaks, and taken once it has gone silent (a plant restarted) */
static void a_follower_gives_way_only_to_silence(void **state)
{
    seal_binding_t b = { 0 };
    seal_sender_t rig = { SEAL_PLANT, 10, 111 }, intruder = { SEAL_PLANT, 11, 222 },
                  restarted = { SEAL_PLANT, 12, 333 };
    assert_true(seal_follow(&b, &rig, false));
    assert_false(seal_follow(&b, &intruder, false));
    assert_true(seal_follow(&b, &rig, false));
    assert_int_equal(b.foreign, 1);
    assert_true(seal_follow(&b, &rig, true)); /* silent, then heard again: still the one */
    assert_true(seal_follow(&b, &restarted, true));
    assert_false(seal_follow(&b, &rig, false));
    assert_true(seal_same(&b.who, &restarted));
}

static void key_file_errors_name_the_bus_key(void **state)
{
    seal_t s;
    char err[ERR_LEN];
    const char *p = key_file("short.key", 0, 16, 0600);
    assert_int_equal(seal_init(&s, SEAL_PLANT, p, WINDOW, err), -1);
    assert_non_null(strstr(err, "the bus key has 16 bytes"));
    assert_non_null(strstr(err, p));
    p = key_file("open.key", 0, 32, 0640);
    assert_int_equal(seal_init(&s, SEAL_PLANT, p, WINDOW, err), -1);
    assert_non_null(strstr(err, "readable by others"));
    assert_int_equal(seal_init(&s, SEAL_PLANT, "/nonexistent/bus.key", WINDOW, err), -1);
    assert_non_null(strstr(err, "/nonexistent/bus.key: cannot open the bus key"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(the_layout_is_the_documented_one),
        cmocka_unit_test(a_genuine_message_opens_once_and_every_alteration_is_refused),
        cmocka_unit_test(dates_outside_the_window_are_replays),
        cmocka_unit_test(reordered_messages_open_once_within_the_window),
        cmocka_unit_test(many_senders_each_keep_their_counters),
        cmocka_unit_test(a_bus_without_a_key_refuses_nothing_and_still_names_the_sender),
        cmocka_unit_test(one_source_is_bound_until_unbound),
        cmocka_unit_test(a_follower_gives_way_only_to_silence),
        cmocka_unit_test(key_file_errors_name_the_bus_key),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
