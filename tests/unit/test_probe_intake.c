/* Which RIG_PROBE_TARGET may reach the probe law (controller/probe_intake.h), and the link's
 * message authentication (lib/core/link_auth.h). The code is checked against HMAC-SHA-512 truncated
 * to 32 bytes computed by Python's hmac/hashlib (an implementation nobody here wrote) over the
 * documented layout; then 10 000 forged and replayed messages of every kind, none of which may
 * change the target the law sees. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include "testing.h"
#include "controller/probe_intake.h"
#include "core/limits.h"

#define TIMEOUT_US 100000

static link_key_t key_a, key_b;

static void keys(void)
{
    for (int i = 0; i < LINK_KEY_BYTES; i++) {
        key_a.key[i] = (unsigned char)i;
        key_b.key[i] = (unsigned char)(i * 7 + 1);
    }
}

static rig_probe_target_t target(int64_t utime, int64_t seq)
{
    return (rig_probe_target_t){ .utime = utime,
                                 .seq = seq,
                                 .psi = uniform(-3, 3),
                                 .theta = uniform(0, 1.5),
                                 .phi = uniform(-3, 3),
                                 .contact_force = uniform(0, 5),
                                 .engage = 1 };
}

static void mac_matches_hmac_sha512_256(void **state)
{
    keys();
    /* python3: hmac.new(bytes(range(32)), b'hilrig.probe_target.2\0' + struct.pack('<qqdddd',
     *   1700000000123456, 42, 0.5, -0.25, 1.0, 3.0) + b'\1' + struct.pack('<q', 1700000000133456),
     *   hashlib.sha512).digest()[:32] */
    static const char *want = "7dac3d87143b9a7ebaf3e7dc72d501f2e815f525daf737df33d3bdd1c812d17f";
    rig_probe_target_t m = { .utime = 1700000000123456,
                             .seq = 42,
                             .psi = 0.5,
                             .theta = -0.25,
                             .phi = 1.0,
                             .contact_force = 3.0,
                             .engage = 1,
                             .next_utime = 1700000000133456 };
    assert_true(link_unsigned(&m));
    link_sign(&key_a, &m);
    char hex[65];
    for (int i = 0; i < 32; i++) sprintf(hex + 2 * i, "%02x", (unsigned char)m.mac[i]);
    assert_string_equal(hex, want);
    assert_false(link_unsigned(&m));
    assert_true(link_verify(&key_a, &m));
    assert_false(link_verify(&key_b, &m));
}

static void unauthenticated_drops_duplicates_and_reordered(void **state)
{
    probe_intake_t in;
    probe_intake_init(&in, NULL, TIMEOUT_US, LIMIT_TIME_US);
    assert_null(probe_intake_newest(&in));
    rig_probe_target_t a = target(10000, 5), b = target(20000, 6);
    assert_int_equal(probe_intake_offer(&in, &a, 0), PROBE_ACCEPTED);
    assert_int_equal(probe_intake_offer(&in, &b, 0), PROBE_ACCEPTED);
    assert_int_equal(probe_intake_offer(&in, &b, 0), PROBE_DUPLICATE); /* the same again, waiting: a resend */
    rig_probe_target_t a2 = a;
    a2.psi += 0.1; /* seq 5 again, but another target: not new */
    assert_int_equal(probe_intake_offer(&in, &a2, 0), PROBE_OUT_OF_ORDER);
    assert_int_equal(probe_intake_at(&in, 10000)->psi, a.psi); /* the copy changed nothing */
    rig_probe_target_t nan = target(30000, 7);
    nan.theta = NAN;
    assert_int_equal(probe_intake_offer(&in, &nan, 0), PROBE_INVALID);
    assert_int_equal(probe_intake_newest(&in)->seq, 6);
    /* a teleop started again counts from 0, a stream timeout later: a new stream */
    rig_probe_target_t again = target(20000 + TIMEOUT_US + 1, 0);
    assert_int_equal(probe_intake_offer(&in, &again, 0), PROBE_ACCEPTED);
    assert_int_equal(in.count[PROBE_ACCEPTED], 3);
    assert_int_equal(in.count[PROBE_OUT_OF_ORDER], 1);
    assert_int_equal(in.count[PROBE_DUPLICATE], 1);
    assert_int_equal(in.count[PROBE_INVALID], 1);
}

/* 10 000 attacks on an authenticated stream; the newest target must stay the last genuine one. */
static void ten_thousand_forged_or_replayed_change_nothing(void **state)
{
    keys();
    probe_intake_t in;
    probe_intake_init(&in, &key_a, TIMEOUT_US, LIMIT_TIME_US);
    enum { GENUINE = 200, ATTACKS = 10000 };
    static rig_probe_target_t sent[GENUINE];
    int64_t now = 1700000000000000;
    for (int k = 0; k < GENUINE; k++) { /* the expert's stream at 100 Hz */
        sent[k] = target(now, k);
        link_sign(&key_a, &sent[k]);
        assert_int_equal(probe_intake_offer(&in, &sent[k], now), PROBE_ACCEPTED);
        now += 10000;
    }
    const probe_target_in_t held = in.newest;
    int64_t expect[PROBE_VERDICTS] = { 0 };
    for (int k = 0; k < ATTACKS; k++) {
        rig_probe_target_t m;
        probe_verdict_t want;
        int kind = k % 6;
        if (kind == 0) { /* unsigned, fresh and new */
            m = target(now, GENUINE + k);
            want = PROBE_UNSIGNED;
        } else if (kind == 1) { /* random code */
            m = target(now, GENUINE + k);
            for (size_t i = 0; i < sizeof m.mac; i++) m.mac[i] = (int8_t)(uniform(0, 256));
            m.mac[0] |= 1;
            want = PROBE_FORGED;
        } else if (kind == 2) { /* signed with another key */
            m = target(now, GENUINE + k);
            link_sign(&key_b, &m);
            want = PROBE_FORGED;
        } else if (kind == 3) { /* a genuine message with one field altered after signing */
            m = sent[(int)uniform(0, GENUINE)];
            switch (k / 6 % 8) {
            case 0: m.utime = now; break;
            case 1: m.seq += GENUINE + k; break;
            case 2: m.psi += 1e-9; break;
            case 3: m.theta = -m.theta; break;
            case 4: m.phi += 0.1; break;
            case 5: m.contact_force += 1; break;
            case 6: m.next_utime += 1; break;
            default: m.engage = !m.engage;
            }
            want = PROBE_FORGED;
        } else if (kind == 4) { /* replayed at once: a seq already seen, still fresh */
            m = sent[GENUINE - 1 - (int)uniform(0, 5)];
            want = PROBE_REPLAYED;
        } else { /* replayed later: any capture, played once the stream is old */
            m = sent[(int)uniform(0, GENUINE)];
            want = PROBE_REPLAYED;
        }
        /* the late replays arrive after the stream timeout; everything else within it */
        int64_t at = kind == 5 ? now + 2 * TIMEOUT_US : now;
        probe_verdict_t got = probe_intake_offer(&in, &m, at);
        if (got != want)
            fail_msg("attack %d (kind %d): %s, expected %s", k, kind, probe_verdict_name(got),
                     probe_verdict_name(want));
        expect[want]++;
    }
    assert_int_equal(in.count[PROBE_ACCEPTED], GENUINE);
    for (int v = PROBE_INVALID; v < PROBE_VERDICTS; v++) assert_int_equal(in.count[v], expect[v]);
    assert_memory_equal(&in.newest, &held, sizeof held);
    /* and the genuine stream goes on */
    rig_probe_target_t next = target(now, GENUINE);
    link_sign(&key_a, &next);
    assert_int_equal(probe_intake_offer(&in, &next, now), PROBE_ACCEPTED);
    /* a genuine teleop restarted later (seq from 0, fresh utime) is a new stream */
    rig_probe_target_t restarted = target(now + 5 * TIMEOUT_US, 0);
    link_sign(&key_a, &restarted);
    assert_int_equal(probe_intake_offer(&in, &restarted, now + 5 * TIMEOUT_US), PROBE_ACCEPTED);
}

/* The stream's promise: a lockstep controller waits for a target promised by the state's time. */
static void promised_target_is_waited_for(void **state)
{
    probe_intake_t in;
    probe_intake_init(&in, NULL, TIMEOUT_US, LIMIT_TIME_US);
    assert_true(probe_intake_ready(&in, 0)); /* no stream: nothing to wait for */
    rig_probe_target_t a = target(10000, 0);
    a.next_utime = 20000;
    assert_int_equal(probe_intake_offer(&in, &a, 0), PROBE_ACCEPTED);
    assert_true(probe_intake_ready(&in, 19999));
    assert_false(probe_intake_ready(&in, 20000));  /* due, not come */
    rig_probe_target_t refused = target(20000, 0); /* a duplicate seq keeps no promise */
    refused.next_utime = -1;
    assert_int_equal(probe_intake_offer(&in, &refused, 0), PROBE_OUT_OF_ORDER);
    assert_false(probe_intake_ready(&in, 20000));
    rig_probe_target_t b = target(20000, 1);
    b.next_utime = -1; /* the last of a script */
    assert_int_equal(probe_intake_offer(&in, &b, 0), PROBE_ACCEPTED);
    assert_true(probe_intake_ready(&in, 1000000));
    rig_probe_target_t c = target(30000, 2);
    c.next_utime = 40000;
    probe_intake_offer(&in, &c, 0);
    assert_false(probe_intake_ready(&in, 50000));
    probe_intake_give_up(&in); /* the sender died */
    assert_true(probe_intake_ready(&in, 50000));
}

/* A network that reorders: a target overtaken by a later one is still taken while it has not
 * taken effect (lockstep needs every promised target); once the later one is in effect, or for
 * a copy of one waiting, it is out of order as before. */
static void overtaken_target_is_taken_until_its_time(void **state)
{
    probe_intake_t in;
    probe_intake_init(&in, NULL, TIMEOUT_US, LIMIT_TIME_US);
    rig_probe_target_t m[4];
    for (int k = 0; k < 4; k++) {
        m[k] = target(10000 * (k + 1), k);
        m[k].next_utime = 10000 * (k + 2);
    }
    assert_int_equal(probe_intake_offer(&in, &m[0], 0), PROBE_ACCEPTED);
    assert_int_equal(probe_intake_offer(&in, &m[2], 0), PROBE_ACCEPTED);
    assert_false(probe_intake_ready(&in, 20000)); /* 1 promised, not come */
    assert_int_equal(probe_intake_offer(&in, &m[1], 0), PROBE_ACCEPTED);
    assert_int_equal(probe_intake_offer(&in, &m[1], 0), PROBE_DUPLICATE); /* a copy: waiting already */
    assert_true(probe_intake_ready(&in, 39999));
    assert_int_equal(probe_intake_newest(&in)->seq, 2);
    for (int k = 0; k < 3; k++) assert_int_equal(probe_intake_at(&in, 10000 * (k + 1))->seq, k);
    rig_probe_target_t late = target(15000, 1); /* its time has passed: out of order */
    assert_int_equal(probe_intake_offer(&in, &late, 30000), PROBE_OUT_OF_ORDER);
    assert_int_equal(probe_intake_offer(&in, &m[3], 30000), PROBE_ACCEPTED);
    assert_int_equal(probe_intake_at(&in, 40000)->seq, 3);
}

/* Targets are sent ahead: the law sees the one whose time has come, not the newest. */
static void the_target_in_effect_is_the_one_due(void **state)
{
    probe_intake_t in;
    probe_intake_init(&in, NULL, TIMEOUT_US, LIMIT_TIME_US);
    assert_null(probe_intake_at(&in, 0));
    for (int k = 0; k < 3; k++) { /* 0, 10, 20 ms, all sent at once (a 20 ms lead) */
        rig_probe_target_t m = target(10000 * k, k);
        assert_int_equal(probe_intake_offer(&in, &m, 0), PROBE_ACCEPTED);
    }
    assert_int_equal(probe_intake_newest(&in)->seq, 2);
    assert_int_equal(probe_intake_at(&in, 0)->seq, 0);
    assert_int_equal(probe_intake_at(&in, 9999)->seq, 0);
    assert_int_equal(probe_intake_at(&in, 10000)->seq, 1);
    assert_int_equal(probe_intake_at(&in, 35000)->seq, 2);
    assert_int_equal(probe_intake_at(&in, 99999)->seq, 2); /* held: the law judges its age */
    /* a sender far ahead: the oldest pending are dropped, counted */
    for (int k = 3; k < 3 + PROBE_INTAKE_QUEUE + 2; k++) {
        rig_probe_target_t m = target(10000 * k, k);
        probe_intake_offer(&in, &m, 0);
    }
    assert_int_equal(in.overflowed, 2);
    assert_int_equal(probe_intake_at(&in, 1000000)->seq, 3 + PROBE_INTAKE_QUEUE + 1);
}

/* Issue 12, D6 for probe targets and D9: a utime at the int64 limits is refused as invalid before
 * any arithmetic on it (INT64_MAX overflowed the restart test, INT64_MIN the age: the UBSan build
 * aborted), signed or not; dated past the lead from the plant's time, refused; accepted before the
 * first state and past the lead at it, dropped (counted). The stream goes on. */
static void far_future_and_limits_refused(void **state)
{
    keys();
    enum { LEAD = 1000000 };
    for (int authenticated = 0; authenticated < 2; authenticated++) {
        probe_intake_t in;
        probe_intake_init(&in, authenticated ? &key_a : NULL, TIMEOUT_US, LEAD);
        const int64_t limits[] = { INT64_MAX, INT64_MIN, INT64_MAX - 1, INT64_MIN + 1, -1, LIMIT_TIME_US + 1 };
        for (int n = 0; n < 2; n++) /* before the first state, and after */
            for (size_t i = 0; i < sizeof limits / sizeof limits[0]; i++) {
                rig_probe_target_t m = target(limits[i], (int64_t)i + 1);
                if (authenticated) link_sign(&key_a, &m);
                assert_int_equal(probe_intake_offer(&in, &m, n ? 5000 : -1), PROBE_INVALID);
            }
        rig_probe_target_t early = target(LIMIT_TIME_US, 1); /* no state yet: no lead to bound it */
        if (authenticated) link_sign(&key_a, &early);
        assert_int_equal(probe_intake_offer(&in, &early, -1), PROBE_ACCEPTED);
        assert_null(probe_intake_at(&in, 0)); /* the first state */
        assert_int_equal(in.dropped, 1);
        for (int k = 0; k < 100; k++) {
            int64_t now = 1000 * k;
            rig_probe_target_t far = target(now + LEAD + 1, 1000 + 2 * k);
            if (authenticated) link_sign(&key_a, &far);
            assert_int_equal(probe_intake_offer(&in, &far, now), PROBE_INVALID);
            rig_probe_target_t m = target(now + 10000, 1000 + 2 * k + 1);
            if (authenticated) link_sign(&key_a, &m);
            assert_int_equal(probe_intake_offer(&in, &m, now), PROBE_ACCEPTED);
            if (k >= 10) assert_int_equal(probe_intake_at(&in, now)->seq, 1000 + 2 * (k - 10) + 1);
        }
        assert_int_equal(in.count[PROBE_INVALID], 12 + 100);
        assert_int_equal(in.overflowed, 0);
    }
}

static char dir[64];

static const char *key_file(const char *name, int bytes, mode_t mode)
{
    static char path[128];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "w");
    for (int i = 0; i < bytes; i++) fputc(i, f);
    fclose(f);
    chmod(path, mode);
    return path;
}

static void key_file_errors_name_the_file_and_the_fault(void **state)
{
    snprintf(dir, sizeof dir, "/tmp/hilrig-key-XXXXXX");
    assert_non_null(mkdtemp(dir));
    link_key_t k;
    char err[ERR_LEN];
    assert_int_equal(link_key_load(&k, key_file("good", 32, 0600), err), 0);
    assert_memory_equal(k.key, key_a.key, 32);
    const char *p = key_file("short", 31, 0600);
    assert_int_equal(link_key_load(&k, p, err), -1);
    assert_non_null(strstr(err, p));
    assert_non_null(strstr(err, "31 bytes"));
    p = key_file("open", 32, 0644);
    assert_int_equal(link_key_load(&k, p, err), -1);
    assert_non_null(strstr(err, "readable by others"));
    assert_int_equal(link_key_load(&k, "/nonexistent/link.key", err), -1);
    assert_non_null(strstr(err, "/nonexistent/link.key"));
    assert_non_null(strstr(err, "No such file"));
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    assert_int_equal(system(cmd), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(mac_matches_hmac_sha512_256),
        cmocka_unit_test(unauthenticated_drops_duplicates_and_reordered),
        cmocka_unit_test(ten_thousand_forged_or_replayed_change_nothing),
        cmocka_unit_test(promised_target_is_waited_for),
        cmocka_unit_test(overtaken_target_is_taken_until_its_time),
        cmocka_unit_test(the_target_in_effect_is_the_one_due),
        cmocka_unit_test(far_future_and_limits_refused),
        cmocka_unit_test(key_file_errors_name_the_file_and_the_fault),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
