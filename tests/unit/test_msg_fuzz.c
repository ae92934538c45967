/* Fuzzing the bounded decoders of core/msg (every message type) and the log reader of
 * core/logread, FUZZ_CASES cases each. The seeds are valid encodings (empty, full to the
 * capacities, random), and the cases: every truncation and one trailing byte (refused, always:
 * lcm's encoding has no valid proper prefix), every int32 position set to a hostile length (-1,
 * 2^31-1, INT32_MIN, a capacity + 1, ...), every terminator replaced and a NUL put in every
 * byte, then random bit flips, byte writes and random bytes behind the right fingerprint.
 * The references: a message the decoder accepts encodes back, with lcm-gen's encoder, to exactly
 * the input bytes; a refused one leaves the output struct as it was, byte for byte, and says
 * why; the log reader's events are those of an independent walk of the format (logread.h).
 * The normal build runs it as a unit test; tests/integration/msg_fuzz.sh builds it under ASan
 * and UBSan (a crash aborts it) and runs it again. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <fcntl.h>
#include <lcm/lcm.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "core/logread.h"
#include "core/msg.h"
#define TESTING_SEED 0x5eed0f0dd5c0ffeeull
#include "testing.h"

#define FUZZ_CASES 100000
#define MAX_LEN (2 * MSG_MAX_BYTES)

static uint64_t draw(void)
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return rng_state * 2685821657736338717ull;
}
static int below(int n) { return (int)(draw() % (uint64_t)n); }
static double any_double(void)
{
    uint64_t bits = draw();
    double d;
    memcpy(&d, &bits, sizeof d); /* NaNs and infinities too: the wire keeps every bit */
    return below(4) ? uniform(-10, 10) : d;
}
/* A string of 0 to CAP - 1 characters, none NUL, in TEXT[CAP]. */
static void any_string(char *text, int cap, int kind)
{
    int n = kind == 0 ? 0 : kind == 1 ? cap - 1 : below(cap);
    for (int i = 0; i < n; i++) text[i] = (char)(1 + below(255));
    text[n] = '\0';
}
/* A count of 0 (kind 0), CAP (kind 1) or in between */
static int any_count(int cap, int kind) { return kind == 0 ? 0 : kind == 1 ? cap : below(cap + 1); }

/* Who and what was refused (RIG_STATE and RIG_STATUS carry them; SOURCE: RIG_STATUS.plant). */
static void any_refusals(char *source, char *second, int32_t *num, msg_refused_t *refused, int kind)
{
    if (source) any_string(source, MSG_SOURCE_LEN, kind);
    any_string(second, MSG_SOURCE_LEN, kind);
    *num = any_count(MSG_MAX_REFUSED, kind);
    for (int i = 0; i < *num; i++) {
        any_string(refused[i].channel, MSG_CHANNEL_LEN, kind);
        for (int r = 0; r < SEAL_REASONS; r++) refused[i].count[r] = (int64_t)draw();
    }
}

/* ---- the message types: a random valid message, and lcm-gen's encoder as the reference ------- */

static void make_state(void *p, int kind)
{
    msg_state_t *s = p;
    s->utime = (int64_t)draw(), s->seq = (int64_t)draw(), s->backend = (int8_t)draw();
    s->num_joints = any_count(MSG_MAX_JOINTS, kind);
    for (int j = 0; j < s->num_joints; j++) {
        any_string(s->joint_name[j], MSG_NAME_LEN, kind);
        s->position[j] = any_double(), s->velocity[j] = any_double(), s->effort[j] = any_double();
        s->current[j] = any_double(), s->applied[j] = any_double();
    }
    s->applied_mode = (int8_t)draw();
    s->num_strain = any_count(MSG_MAX_SENSORS, kind);
    s->num_force = any_count(MSG_MAX_SENSORS, kind);
    s->num_aux = any_count(MSG_MAX_SENSORS, kind);
    for (int i = 0; i < MSG_MAX_SENSORS; i++) s->strain[i] = any_double(), s->force[i] = any_double();
    for (int i = 0; i < MSG_MAX_SENSORS; i++) s->aux[i] = any_double();
    s->command_seq = (int64_t)draw(), s->fault = (int32_t)draw(), s->fault_node = (int32_t)draw();
    any_string(s->fault_reason, MSG_REASON_LEN, kind);
    any_refusals(NULL, s->second_source, &s->num_refused, s->refused, kind);
}

static void make_command(void *p, int kind)
{
    msg_command_t *c = p;
    c->utime = (int64_t)draw(), c->seq = (int64_t)draw(), c->state_seq = (int64_t)draw(), c->mode = (int8_t)draw();
    c->num_joints = any_count(MSG_MAX_JOINTS, kind);
    for (int j = 0; j < MSG_MAX_JOINTS; j++) c->value[j] = any_double();
}

static void make_joint_target(void *p, int kind)
{
    msg_joint_target_t *t = p;
    t->utime = (int64_t)draw(), t->seq = (int64_t)draw(), t->next_utime = (int64_t)draw();
    t->num_joints = any_count(MSG_MAX_JOINTS, kind);
    for (int j = 0; j < MSG_MAX_JOINTS; j++)
        t->position[j] = any_double(), t->velocity[j] = any_double(), t->acceleration[j] = any_double();
}

static void make_operator(void *p, int kind)
{
    msg_operator_t *o = p;
    o->utime = (int64_t)draw(), o->seq = (int64_t)draw(), o->action = (int8_t)draw();
    any_string(o->law, MSG_LAW_LEN, kind);
}

static int encode_operator(const void *p, void *buf, int maxlen)
{
    const msg_operator_t *o = p;
    rig_operator_t m = { .utime = o->utime, .seq = o->seq, .action = o->action, .law = (char *)o->law };
    return rig_operator_t_encode(buf, 0, maxlen, &m);
}

static void make_force(void *p, int kind)
{
    msg_force_t *f = p;
    f->utime = (int64_t)draw(), f->seq = (int64_t)draw();
    f->num_values = any_count(MSG_MAX_FORCES, kind);
    for (int i = 0; i < f->num_values; i++)
        any_string(f->name[i], MSG_FORCE_NAME_LEN, kind), f->value[i] = any_double();
}

static int encode_force(const void *p, void *buf, int maxlen)
{
    const msg_force_t *f = p;
    char *names[MSG_MAX_FORCES];
    for (int i = 0; i < f->num_values && i < MSG_MAX_FORCES; i++) names[i] = (char *)f->name[i];
    rig_force_t m = {
        .utime = f->utime, .seq = f->seq, .num_values = f->num_values, .name = names, .value = (double *)f->value
    };
    return rig_force_t_encode(buf, 0, maxlen, &m);
}

static void make_record_health(void *p, int kind)
{
    msg_record_health_t *h = p;
    int64_t *counters[] = { &h->utime,      &h->seq,       &h->ring_bytes,         &h->high_water,
                            &h->events,     &h->overflows, &h->overflow_first_seq, &h->overflow_last_seq,
                            &h->failed_seq, &h->unwritten };
    for (size_t i = 0; i < sizeof counters / sizeof *counters; i++) *counters[i] = (int64_t)draw();
    any_string(h->process, MSG_PROCESS_LEN, kind);
    any_string(h->overflow_channel, RECORD_MAX_CHANNEL + 1, kind);
    any_string(h->write_error, MSG_ERROR_LEN, kind);
    any_string(h->failed_channel, RECORD_MAX_CHANNEL + 1, kind);
}

static void make_status(void *p, int kind)
{
    msg_status_t *s = p;
    int64_t *counters[] = { &s->utime,           &s->seq,
                            &s->last_state_seq,  &s->rejected_state,
                            &s->rejected_target, &s->rejected_operator,
                            &s->probe_accepted,  &s->probe_unsigned,
                            &s->probe_forged,    &s->probe_replayed,
                            &s->missed_states,   &s->missed_deadlines };
    for (size_t i = 0; i < sizeof counters / sizeof *counters; i++) *counters[i] = (int64_t)draw();
    s->mode = (int8_t)draw(), s->fault = (int32_t)draw();
    any_string(s->law, MSG_LAW_LEN, kind);
    rig_timing_t *timings[] = { &s->lateness, &s->compute };
    for (int i = 0; i < 2; i++)
        *timings[i] = (rig_timing_t){ (int64_t)draw(), (int32_t)draw(), (int32_t)draw(), (int32_t)draw(),
                                      (int32_t)draw() };
    s->num_values = any_count(MSG_MAX_VALUES, kind);
    for (int i = 0; i < s->num_values; i++)
        any_string(s->value_name[i], MSG_VALUE_NAME_LEN, kind), s->value[i] = any_double();
    any_refusals(s->plant, s->second_source, &s->num_refused, s->refused, kind);
    s->num_records = any_count(MSG_MAX_RECORDS, kind);
    for (int i = 0; i < s->num_records; i++) make_record_health(&s->records[i], kind);
}

static void make_probe_target(void *p, int kind)
{
    rig_probe_target_t *m = p;
    m->utime = (int64_t)draw(), m->seq = (int64_t)draw(), m->next_utime = (int64_t)draw();
    m->psi = any_double(), m->theta = any_double(), m->phi = any_double(), m->contact_force = any_double();
    m->engage = (int8_t)draw();
    for (size_t i = 0; i < sizeof m->mac; i++) m->mac[i] = kind == 0 ? 0 : (uint8_t)draw();
}

static int encode_probe_target(const void *p, void *buf, int maxlen)
{
    return rig_probe_target_t_encode(buf, 0, maxlen, (const rig_probe_target_t *)p);
}

typedef struct {
    const char *name, *channel;
    size_t size;
    void (*make)(void *msg, int kind); /* kind 0: empty, 1: full to the capacities, else random */
    int (*encode)(const void *msg, void *buf, int maxlen);
    int (*decode)(void *msg, const void *buf, int len);
    int (*decode_why)(void *msg, const void *buf, int len, char why[ERR_LEN]);
} fuzz_type_t;

#define TYPE(name, type, channel, encode) \
    { \
#name, channel, sizeof(type), make_##name, (int (*)(const void *, void *, int))encode, \
            (int (*)(void *, const void *, int))msg_##name##_decode, \
            (int (*)(void *, const void *, int, char *))msg_##name##_decode_why \
    }

static const fuzz_type_t types[] = {
    TYPE(state, msg_state_t, "RIG_STATE", msg_state_encode),
    TYPE(command, msg_command_t, "RIG_COMMAND", msg_command_encode),
    TYPE(joint_target, msg_joint_target_t, "RIG_JOINT_TARGET", msg_joint_target_encode),
    TYPE(operator, msg_operator_t, "RIG_OPERATOR", encode_operator),
    TYPE(force, msg_force_t, "RIG_FORCE", encode_force),
    TYPE(status, msg_status_t, "RIG_STATUS", msg_status_encode),
    TYPE(record_health, msg_record_health_t, "RIG_RECORD", msg_record_health_encode),
    TYPE(probe_target, rig_probe_target_t, "RIG_PROBE_TARGET", encode_probe_target),
};
#define NUM_TYPES (int)(sizeof types / sizeof *types)

/* ---- one case, against the references ------------------------------------------------------- */

typedef struct {
    int64_t cases, accepted, refused;
} tally_t;

enum { EITHER, MUST_REFUSE, MUST_ACCEPT };

static _Alignas(max_align_t) uint8_t out[sizeof(msg_state_t) + sizeof(msg_status_t)];
static _Alignas(max_align_t) uint8_t before[sizeof out];

static void run_case(const fuzz_type_t *t, const uint8_t *buf, int len, int expect, tally_t *tally)
{
    for (size_t i = 0; i < t->size; i++) out[i] = before[i] = (uint8_t)(0xa5 ^ i);
    char why[ERR_LEN] = "";
    int rc = (tally->cases & 1) ? t->decode_why(out, buf, len, why) : t->decode(out, buf, len);
    tally->cases++;
    if (rc == 0) {
        tally->accepted++;
        if (expect == MUST_REFUSE)
            fail_msg("%s: case %lld of %d bytes accepted", t->name, (long long)tally->cases, len);
        static uint8_t again[MAX_LEN];
        int n = t->encode(out, again, sizeof again);
        if (n != len || memcmp(again, buf, (size_t)len))
            fail_msg("%s: case %lld accepted, but encodes back to %d bytes, not its %d", t->name,
                     (long long)tally->cases, n, len);
    } else {
        tally->refused++;
        if (expect == MUST_ACCEPT) fail_msg("%s: a valid message of %d bytes refused", t->name, len);
        if (memcmp(out, before, t->size))
            fail_msg("%s: case %lld refused, but the output changed", t->name, (long long)tally->cases);
        if ((tally->cases & 1) == 0 && !why[0])
            fail_msg("%s: case %lld refused without a reason", t->name, (long long)tally->cases);
    }
}

static int seed_bytes(const fuzz_type_t *t, int kind, uint8_t *buf)
{
    static _Alignas(max_align_t) uint8_t msg[sizeof out];
    memset(msg, 0, sizeof msg);
    t->make(msg, kind);
    int n = t->encode(msg, buf, MSG_MAX_BYTES);
    assert_true(n > 8);
    return n;
}

static void put_be32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; i++) p[i] = (uint8_t)(v >> (24 - 8 * i));
}

static const uint32_t hostile_lengths[] = { 0xffffffffu,
                                            0x7fffffffu,
                                            0x80000000u,
                                            0,
                                            1,
                                            2,
                                            MSG_MAX_JOINTS + 1,
                                            MSG_MAX_SENSORS + 1,
                                            MSG_MAX_VALUES + 1,
                                            MSG_NAME_LEN + 1,
                                            MSG_LAW_LEN + 1,
                                            MSG_REASON_LEN + 1,
                                            0x10000 };
#define NUM_HOSTILE (int)(sizeof hostile_lengths / sizeof *hostile_lengths)
#define NUM_SEEDS 8

/* The systematic cases around one valid encoding SEED[N]. */
static void around_seed(const fuzz_type_t *t, const uint8_t *seed, int n, tally_t *tally)
{
    static uint8_t buf[MAX_LEN];
    run_case(t, seed, n, MUST_ACCEPT, tally);
    for (int cut = 0; cut < n; cut++) run_case(t, seed, cut, MUST_REFUSE, tally);
    memcpy(buf, seed, (size_t)n);
    buf[n] = (uint8_t)draw();
    run_case(t, buf, n + 1, MUST_REFUSE, tally);
    for (int at = 8; at + 4 <= n; at++)
        for (int h = 0; h < NUM_HOSTILE; h++) {
            memcpy(buf, seed, (size_t)n);
            put_be32(buf + at, hostile_lengths[h]);
            run_case(t, buf, n, EITHER, tally);
        }
    for (int at = 8; at < n; at++) {
        memcpy(buf, seed, (size_t)n);
        buf[at] = buf[at] ? 0 : 'x'; /* a terminator gone, or a NUL inside a string */
        run_case(t, buf, n, EITHER, tally);
    }
}

/* A random case: a seed with bits flipped or bytes written, or random bytes behind the type's
 * fingerprint. */
static void random_case(const fuzz_type_t *t, uint8_t seeds[][MSG_MAX_BYTES], const int *lens, tally_t *tally)
{
    static uint8_t buf[MAX_LEN];
    int s = below(NUM_SEEDS), n = lens[s];
    memcpy(buf, seeds[s], (size_t)n);
    switch (below(4)) {
    case 0:
        for (int k = 1 + below(4); k > 0; k--) buf[8 + below(n - 8)] ^= (uint8_t)(1u << below(8));
        break;
    case 1:
        for (int k = 1 + below(3); k > 0; k--) buf[8 + below(n - 8)] = (uint8_t)draw();
        break;
    case 2: /* a hostile length anywhere, and perhaps cut short */
        if (n >= 12) put_be32(buf + 8 + below(n - 11), hostile_lengths[below(NUM_HOSTILE)]);
        if (below(2)) n = 8 + below(n - 7);
        break;
    default:
        n = 8 + below(below(2) ? 64 : MSG_MAX_BYTES);
        for (int i = 8; i < n; i++) buf[i] = (uint8_t)draw();
    }
    run_case(t, buf, n, EITHER, tally);
}

static void fuzz_type(const fuzz_type_t *t)
{
    static uint8_t seeds[NUM_SEEDS][MSG_MAX_BYTES];
    int lens[NUM_SEEDS];
    tally_t tally = { 0 };
    for (int k = 0; k < NUM_SEEDS; k++) {
        lens[k] = seed_bytes(t, k, seeds[k]);
        around_seed(t, seeds[k], lens[k], &tally);
    }
    int64_t systematic = tally.cases;
    /* at least FUZZ_CASES, and at least half as many random cases as that */
    while (tally.cases < FUZZ_CASES || tally.cases < systematic + FUZZ_CASES / 2) random_case(t, seeds, lens, &tally);
    printf("# fuzz %s: %lld cases (%lld around %d seeds, the rest random), %lld accepted, %lld refused, 0 mismatches\n",
           t->name, (long long)tally.cases, (long long)systematic, NUM_SEEDS, (long long)tally.accepted,
           (long long)tally.refused);
    assert_true(tally.accepted > NUM_SEEDS && tally.refused > NUM_SEEDS);
}

#define FUZZ_TEST(type_name) \
    static void fuzz_##type_name(void **unused) \
    { \
        for (int i = 0; i < NUM_TYPES; i++) \
            if (!strcmp(types[i].name, #type_name)) fuzz_type(&types[i]); \
    }
FUZZ_TEST(state)
FUZZ_TEST(command)
FUZZ_TEST(joint_target)
FUZZ_TEST(operator)
FUZZ_TEST(force)
FUZZ_TEST(status)
FUZZ_TEST(record_health)
FUZZ_TEST(probe_target)

/* ---- the log reader -------------------------------------------------------------------------- */

#define LOG_HEADER 28
#define SYNC 0xEDA1DA01u

static uint64_t get_be(const uint8_t *p, int n)
{
    uint64_t v = 0;
    for (int i = 0; i < n; i++) v = v << 8 | p[i];
    return v;
}

static void put_be(uint8_t *p, uint64_t v, int n)
{
    for (int i = 0; i < n; i++) p[i] = (uint8_t)(v >> (8 * (n - 1 - i)));
}

/* A log of EVENTS valid messages of every type on their channels, every other one sealed as the
 * processes publish them (core/seal.h: the log keeps the seal, the reader cuts it off), into LOG;
 * its length. */
static int seed_log(uint8_t *log, int cap, int events)
{
    static seal_t seal;
    char err[ERR_LEN];
    assert_int_equal(seal_init(&seal, SEAL_TOOL, NULL, 1000000, err), 0);
    int len = 0;
    for (int e = 0; e < events; e++) {
        const fuzz_type_t *t = &types[e % NUM_TYPES];
        uint8_t data[MSG_MAX_BYTES + SEAL_BYTES];
        int n = seed_bytes(t, 2 + below(NUM_SEEDS - 2), data);
        if (e % 2) n = seal_append(&seal, t->channel, data, n, sizeof data, 1700000000000000 + e);
        assert_true(n > 0);
        int clen = (int)strlen(t->channel);
        if (len + LOG_HEADER + clen + n > cap) break;
        put_be(log + len, SYNC, 4);
        put_be(log + len + 4, (uint64_t)e, 8);
        put_be(log + len + 12, draw(), 8);
        put_be(log + len + 20, (uint64_t)clen, 4);
        put_be(log + len + 24, (uint64_t)n, 4);
        memcpy(log + len + LOG_HEADER, t->channel, (size_t)clen);
        memcpy(log + len + LOG_HEADER + clen, data, (size_t)n);
        len += LOG_HEADER + clen + n;
    }
    return len;
}

static char log_path[128];
static int log_fd = -1; /* the file each case is written to, in memory where there is /dev/shm */
static int64_t log_cases, log_events, log_damaged, log_sealed;

/* LOG[LEN] written to a file and read with logread, each event checked against the format walked
 * here, and decoded as the tools do (by channel): the same events, then the same end. */
static void run_log_case(const uint8_t *log, int len)
{
    assert_int_equal(ftruncate(log_fd, 0), 0);
    assert_int_equal(pwrite(log_fd, log, (size_t)len, 0), len);
    char err[ERR_LEN];
    logread_t *r = logread_open(log_path, err);
    assert_non_null(r);
    logread_event_t ev;
    int off = 0;
    int64_t count = 0;
    for (;;) {
        /* the reference: the next whole, well-formed event, or the end */
        bool whole = len - off >= LOG_HEADER;
        int32_t clen = 0, dlen = 0;
        if (whole) {
            clen = (int32_t)get_be(log + off + 20, 4), dlen = (int32_t)get_be(log + off + 24, 4);
            whole = get_be(log + off, 4) == SYNC && clen >= 1 && clen <= LCM_MAX_CHANNEL_NAME_LENGTH && dlen >= 0 &&
                    dlen <= LOGREAD_MAX_DATA && (int64_t)LOG_HEADER + clen + dlen <= len - off;
        }
        int got = logread_next(r, &ev);
        if (!whole) {
            assert_int_equal(got, 0);
            break;
        }
        assert_int_equal(got, 1);
        assert_int_equal(ev.offset, off);
        assert_int_equal(ev.eventnum, (int64_t)get_be(log + off + 4, 8));
        assert_int_equal(ev.timestamp, (int64_t)get_be(log + off + 12, 8));
        assert_int_equal(ev.recorded_len, dlen);
        /* the seal, if the data ends in one, cut off: its magic SEAL_BYTES from the end */
        bool sealed = dlen >= SEAL_BYTES && !memcmp(log + off + LOG_HEADER + clen + dlen - SEAL_BYTES, SEAL_MAGIC, 4);
        assert_int_equal(ev.datalen, sealed ? dlen - SEAL_BYTES : dlen);
        assert_memory_equal(ev.channel, log + off + LOG_HEADER, (size_t)clen);
        assert_int_equal(ev.channel[clen], '\0');
        if (dlen) assert_memory_equal(ev.data, log + off + LOG_HEADER + clen, (size_t)dlen);
        for (int i = 0; i < NUM_TYPES; i++)
            if (!strcmp(ev.channel, types[i].channel)) {
                tally_t unused = { 0 };
                run_case(&types[i], ev.data, ev.datalen, EITHER, &unused);
            }
        off += LOG_HEADER + clen + dlen;
        count++;
        log_sealed += sealed;
    }
    assert_int_equal(logread_events(r), count);
    assert_int_equal(logread_damaged(r), off != len);
    assert_int_equal(logread_damage_offset(r), off != len ? off : -1);
    if (off != len) assert_true(strstr(logread_damage(r, err), "at byte") != NULL);
    logread_close(r);
    log_cases++;
    log_events += count;
    log_damaged += off != len;
}

static void fuzz_logread(void **unused)
{
    static uint8_t seed[8192], log[8192];
    int n = seed_log(seed, sizeof seed, 4);
    run_log_case(seed, n);
    assert_int_equal(log_events, 4);
    assert_int_equal(log_sealed, 2);
    assert_int_equal(log_damaged, 0);
    for (int cut = 0; cut < n; cut++) run_log_case(seed, cut); /* every tear */
    /* hostile header fields of every event: sync, channel length, data length */
    static const uint32_t hostile[] = {
        0xffffffffu, 0x7fffffffu, 0x80000000u, 0, 1, LCM_MAX_CHANNEL_NAME_LENGTH + 1, LOGREAD_MAX_DATA + 1, 100000
    };
    for (int off = 0; off + LOG_HEADER <= n;) {
        int next = off + LOG_HEADER + (int)get_be(seed + off + 20, 4) + (int)get_be(seed + off + 24, 4);
        for (int field = 0; field < 3; field++)
            for (size_t h = 0; h < sizeof hostile / sizeof *hostile; h++) {
                memcpy(log, seed, (size_t)n);
                put_be(log + off + (field == 0 ? 0 : 16 + 4 * field), hostile[h], 4);
                run_log_case(log, n);
            }
        off = next;
    }
    while (log_cases < FUZZ_CASES) {
        int len = n;
        memcpy(log, seed, (size_t)n);
        switch (below(3)) {
        case 0:
            for (int k = 1 + below(4); k > 0; k--) log[below(n)] ^= (uint8_t)(1u << below(8));
            break;
        case 1:
            for (int k = 1 + below(3); k > 0; k--) log[below(n)] = (uint8_t)draw();
            len = below(n + 1);
            break;
        default: /* random bytes behind a sync word */
            len = 4 + below(256);
            put_be(log, SYNC, 4);
            for (int i = 4; i < len; i++) log[i] = (uint8_t)draw();
        }
        run_log_case(log, len);
    }
    printf("# fuzz logread: %lld cases, %lld events read (%lld sealed), %lld logs damaged, 0 mismatches\n",
           (long long)log_cases, (long long)log_events, (long long)log_sealed, (long long)log_damaged);
}

static int make_dir(void **unused)
{
    if (tmpdir_make("msg-fuzz")) return -1;
    snprintf(log_path, sizeof log_path, "%s/fuzz.lcm", tmpdir);
    if (access("/dev/shm", W_OK) == 0)
        snprintf(log_path, sizeof log_path, "/dev/shm/hilrig-msg-fuzz-%d.lcm", (int)getpid());
    log_fd = open(log_path, O_RDWR | O_CREAT | O_TRUNC, 0600);
    return log_fd < 0 ? -1 : 0;
}

static int remove_dir(void **unused)
{
    close(log_fd);
    unlink(log_path);
    tmpdir_remove();
    return 0;
}

int main(void)
{
    setvbuf(stdout, NULL, _IOLBF, 0);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(fuzz_state),        cmocka_unit_test(fuzz_command),       cmocka_unit_test(fuzz_joint_target),
        cmocka_unit_test(fuzz_operator),     cmocka_unit_test(fuzz_force),         cmocka_unit_test(fuzz_status),
        cmocka_unit_test(fuzz_probe_target), cmocka_unit_test(fuzz_record_health), cmocka_unit_test(fuzz_logread),
    };
    return cmocka_run_group_tests(tests, make_dir, remove_dir);
}
