#include "core/msg.h"
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

static int fits(int32_t n, int cap) { return n >= 0 && n <= cap; }

_Static_assert(SEAL_REASONS == 5, "rig.refused_t has a count per seal_reason_t");

int msg_refused_from_seal(msg_refused_t *out, const seal_t *seal, const seal_channel_t *kinds, int n)
{
    for (int i = 0; i < n; i++) {
        snprintf(out[i].channel, MSG_CHANNEL_LEN, "%s", seal_channel_name(kinds[i]));
        memcpy(out[i].count, seal->refused[kinds[i]], sizeof out[i].count);
    }
    return n;
}

void msg_refused_lcm(rig_refused_t *view, const msg_refused_t *r, int n)
{
    for (int i = 0; i < n; i++)
        view[i] = (rig_refused_t){ .channel = (char *)r[i].channel,
                                   .unauthenticated = r[i].count[SEAL_UNSIGNED],
                                   .forged = r[i].count[SEAL_FORGED],
                                   .replayed = r[i].count[SEAL_REPLAYED],
                                   .malformed = r[i].count[SEAL_MALFORMED],
                                   .foreign = r[i].count[SEAL_FOREIGN] };
}

void msg_record_health(msg_record_health_t *h, const record_stats_t *st, const char *process, int64_t utime)
{
    h->utime = utime;
    snprintf(h->process, sizeof h->process, "%s", process);
    h->ring_bytes = st->capacity;
    h->high_water = st->high_water;
    h->events = st->events;
    h->overflows = st->overflows;
    snprintf(h->overflow_channel, sizeof h->overflow_channel, "%s", st->lost_channel);
    h->overflow_first_seq = st->lost_first_seq;
    h->overflow_last_seq = st->lost_last_seq;
    snprintf(h->write_error, sizeof h->write_error, "%s", st->write_error);
    snprintf(h->failed_channel, sizeof h->failed_channel, "%s", st->failed_channel);
    h->failed_seq = st->failed_seq;
    h->unwritten = st->unwritten;
}

/* ---- encoding: lcm-gen's encoders, which allocate nothing, pointed at our arrays ------------- */

/* A field list's counts within their capacities and its strings ended within theirs (lcm-gen's
 * encoder takes strlen of each), then the lcm-gen struct that points at ours. */
#define ENC_CHECK_SCALAR(type, name)
#define ENC_CHECK_STRING(name, cap) \
    if (!memchr(s->name, '\0', cap)) return -1;
#define ENC_CHECK_STRUCT(type, name)
#define ENC_CHECK_COUNT(name, cap) \
    if (!fits(s->name, cap)) return -1;
#define ENC_CHECK_DOUBLES(name, count, cap)
#define ENC_CHECK_STRINGS(name, count, cap, len) \
    char *name##_text[cap]; \
    for (int i = 0; i < s->count; i++) { \
        if (!memchr(s->name[i], '\0', len)) return -1; \
        name##_text[i] = (char *)s->name[i]; \
    }
#define ENC_CHECK_STRUCTS(kind, name, count, cap) \
    rig_##kind##_t name##_view[cap]; \
    msg_##kind##_lcm(name##_view, s->name, s->count);
#define ENC_CHECKS(FIELDS) \
    FIELDS(ENC_CHECK_SCALAR, ENC_CHECK_STRING, ENC_CHECK_STRUCT, ENC_CHECK_COUNT, ENC_CHECK_DOUBLES, \
           ENC_CHECK_STRINGS, ENC_CHECK_STRUCTS)

#define ENC_POINT_SCALAR(type, name) .name = s->name,
#define ENC_POINT_STRING(name, cap) .name = (char *)s->name,
#define ENC_POINT_STRUCT(type, name) .name = s->name,
#define ENC_POINT_COUNT(name, cap) .name = s->name,
#define ENC_POINT_DOUBLES(name, count, cap) .name = (double *)s->name,
#define ENC_POINT_STRINGS(name, count, cap, len) .name = name##_text,
#define ENC_POINT_STRUCTS(kind, name, count, cap) .name = name##_view,
#define ENC_POINTS(FIELDS) \
    FIELDS(ENC_POINT_SCALAR, ENC_POINT_STRING, ENC_POINT_STRUCT, ENC_POINT_COUNT, ENC_POINT_DOUBLES, \
           ENC_POINT_STRINGS, ENC_POINT_STRUCTS)

void msg_record_health_lcm(rig_record_health_t *view, const msg_record_health_t *r, int n)
{
    for (int i = 0; i < n; i++) {
        const msg_record_health_t *s = &r[i];
        view[i] = (rig_record_health_t){ ENC_POINTS(MSG_RECORD_HEALTH_FIELDS) };
    }
}

/* Each type's encoder, from its field list. */
#define ENCODER(name, FIELDS) \
    int msg_##name##_encode(const msg_##name##_t *s, void *buf, int maxlen) \
    { \
        ENC_CHECKS(FIELDS) \
        rig_##name##_t m = { ENC_POINTS(FIELDS) }; \
        return rig_##name##_t_encode(buf, 0, maxlen, &m); \
    }
ENCODER(state, MSG_STATE_FIELDS)
ENCODER(command, MSG_COMMAND_FIELDS)
ENCODER(joint_target, MSG_JOINT_TARGET_FIELDS)
ENCODER(operator, MSG_OPERATOR_FIELDS)
ENCODER(hello, MSG_HELLO_FIELDS)
ENCODER(force, MSG_FORCE_FIELDS)
ENCODER(status, MSG_STATUS_FIELDS)
ENCODER(record_health, MSG_RECORD_HEALTH_FIELDS)

/* ---- decoding: bounded, into a copy ---------------------------------------------------------- */

/* Where a decoder is in its buffer, and, when the caller asked (WHY not NULL), why it stopped. */
typedef struct {
    const void *buf;
    int len, pos;
    char *why;
} reader_t;

__attribute__((format(printf, 3, 4))) static int refuse(reader_t *r, const char *field, const char *fmt, ...)
{
    if (!r->why) return -1; /* the 1 kHz path: nothing formatted */
    char reason[ERR_LEN / 2];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(reason, sizeof reason, fmt, ap);
    va_end(ap);
    err_set(r->why, "%s: %s (at byte %d of %d)", field, reason, r->pos, r->len);
    return -1;
}

#define TAKE(call) \
    do { \
        if ((call) < 0) return -1; \
    } while (0)

/* N elements of an lcm core type (int8_t, int32_t, int64_t, double, byte) from lcm's own
 * decoders, which check the room left. */
#define READER(lcm_type, type) \
    static int read_##lcm_type(reader_t *r, type *p, int n, const char *field) \
    { \
        int got = __##lcm_type##_decode_array(r->buf, r->pos, r->len - r->pos, p, n); \
        if (got < 0) \
            return refuse(r, field, "%d bytes for %d " #lcm_type ", %d left", n * (int)sizeof(type), n, \
                          r->len - r->pos); \
        r->pos += got; \
        return 0; \
    }
READER(int8_t, int8_t)
READER(int32_t, int32_t)
READER(int64_t, int64_t)
READER(double, double)
READER(byte, uint8_t)

static int read_fingerprint(reader_t *r, int64_t expected)
{
    int64_t hash;
    TAKE(read_int64_t(r, &hash, 1, "fingerprint"));
    if (hash != expected) {
        r->pos -= 8;
        return refuse(r, "fingerprint", "0x%016llx, not this type's 0x%016llx", (unsigned long long)hash,
                      (unsigned long long)expected);
    }
    return 0;
}

/* An array length: 0 to CAP. */
static int read_count(reader_t *r, int32_t *n, int cap, const char *field)
{
    TAKE(read_int32_t(r, n, 1, field));
    if (fits(*n, cap)) return 0;
    r->pos -= 4;
    return refuse(r, field, "count %d outside 0..%d", (int)*n, cap);
}

/* A string as lcm encodes it: int32 length including the NUL, then the bytes; CAP bytes at OUT.
 * One string, ended: its NUL last and nowhere before. */
static int read_string(reader_t *r, char *out, int cap, const char *field)
{
    int32_t length;
    TAKE(read_int32_t(r, &length, 1, field));
    r->pos -= 4;
    if (length < 1 || length > cap) return refuse(r, field, "string length %d outside 1..%d", (int)length, cap);
    if (length > r->len - r->pos - 4)
        return refuse(r, field, "string of %d bytes, %d left", (int)length, r->len - r->pos - 4);
    const char *text = (const char *)r->buf + r->pos + 4;
    if (text[length - 1] != '\0') return refuse(r, field, "string of %d bytes without its NUL", (int)length);
    if (memchr(text, '\0', (size_t)length - 1))
        return refuse(r, field, "string of %d bytes with a NUL inside", (int)length);
    memcpy(out, text, (size_t)length);
    r->pos += 4 + length;
    return 0;
}

/* The whole buffer, and nothing after. */
static int read_end(reader_t *r)
{
    if (r->pos == r->len) return 0;
    return refuse(r, "end", "%d bytes after the message", r->len - r->pos);
}

/* rig.timing_t nested in RIG_STATUS: no fingerprint of its own. */
#define TIMING_FIELDS(SCALAR, STRING, STRUCT, COUNT, DOUBLES, STRINGS, STRUCTS) \
    SCALAR(int64_t, count) \
    SCALAR(int32_t, p50) \
    SCALAR(int32_t, p99) \
    SCALAR(int32_t, p999) \
    SCALAR(int32_t, max)

/* A field list's decoder, field by field in wire order, into OUT. */
#define DEC_SCALAR(type, name) TAKE(read_##type(r, &out->name, 1, #name));
#define DEC_STRING(name, cap) TAKE(read_string(r, out->name, cap, #name));
#define DEC_STRUCT(type, name) TAKE(read_##type(r, &out->name, #name));
#define DEC_COUNT(name, cap) TAKE(read_count(r, &out->name, cap, #name));
#define DEC_DOUBLES(name, count, cap) TAKE(read_double(r, out->name, out->count, #name));
#define DEC_STRINGS(name, count, cap, len) \
    for (int i = 0; i < out->count; i++) TAKE(read_string(r, out->name[i], len, #name));
#define DEC_STRUCTS(kind, name, count, cap) \
    for (int i = 0; i < out->count; i++) TAKE(read_##kind(r, &out->name[i], #name));
#define DEC_FIELDS(FIELDS) FIELDS(DEC_SCALAR, DEC_STRING, DEC_STRUCT, DEC_COUNT, DEC_DOUBLES, DEC_STRINGS, DEC_STRUCTS)

static int read_rig_timing_t(reader_t *r, rig_timing_t *out, const char *field)
{
    (void)field;
    DEC_FIELDS(TIMING_FIELDS)
    return 0;
}

/* rig.refused_t, an element of RIG_STATE.refused and RIG_STATUS.refused: its counts by reason. */
static int read_refused(reader_t *r, msg_refused_t *out, const char *field)
{
    TAKE(read_string(r, out->channel, MSG_CHANNEL_LEN, field));
    return read_int64_t(r, out->count, SEAL_REASONS, field);
}

/* rig.record_health_t nested in RIG_STATUS.records: no fingerprint of its own. */
static int read_record_health(reader_t *r, msg_record_health_t *out, const char *field)
{
    (void)field;
    DEC_FIELDS(MSG_RECORD_HEALTH_FIELDS)
    return 0;
}

/* RIG_PROBE_TARGET, read into lcm-gen's struct; its code (mac) after the fields. */
#define PROBE_TARGET_FIELDS(SCALAR, STRING, STRUCT, COUNT, DOUBLES, STRINGS, STRUCTS) \
    SCALAR(int64_t, utime) \
    SCALAR(int64_t, seq) \
    SCALAR(double, psi) \
    SCALAR(double, theta) \
    SCALAR(double, phi) \
    SCALAR(double, contact_force) \
    SCALAR(int8_t, engage) \
    SCALAR(int64_t, next_utime)

/* Each type's decoder: its fingerprint, its fields, then the end of the buffer. */
#define DECODER(name, type, FIELDS, ...) \
    static int decode_##name(reader_t *r, type *out) \
    { \
        TAKE(read_fingerprint(r, __rig_##name##_t_get_hash())); \
        DEC_FIELDS(FIELDS) \
        __VA_ARGS__ \
        return read_end(r); \
    }
DECODER(state, msg_state_t, MSG_STATE_FIELDS)
DECODER(command, msg_command_t, MSG_COMMAND_FIELDS)
DECODER(joint_target, msg_joint_target_t, MSG_JOINT_TARGET_FIELDS)
DECODER(operator, msg_operator_t, MSG_OPERATOR_FIELDS)
DECODER(hello, msg_hello_t, MSG_HELLO_FIELDS)
DECODER(force, msg_force_t, MSG_FORCE_FIELDS)
DECODER(status, msg_status_t, MSG_STATUS_FIELDS)
DECODER(record_health, msg_record_health_t, MSG_RECORD_HEALTH_FIELDS)
DECODER(probe_target, rig_probe_target_t, PROBE_TARGET_FIELDS,
        TAKE(read_byte(r, out->mac, (int)sizeof out->mac, "mac"));)

/* Each decoder fills a copy and hands it over whole: a message refused half-way leaves nothing
 * of itself in the caller's state. */
#define DECODERS(name, type) \
    int msg_##name##_decode_why(type *out, const void *buf, int len, char why[ERR_LEN]) \
    { \
        type copy = { 0 }; \
        reader_t r = { .buf = buf, .len = len, .pos = 0, .why = why }; \
        if (decode_##name(&r, &copy)) return -1; \
        memcpy(out, &copy, sizeof copy); \
        return 0; \
    } \
    int msg_##name##_decode(type *out, const void *buf, int len) \
    { \
        return msg_##name##_decode_why(out, buf, len, NULL); \
    }

DECODERS(state, msg_state_t)
DECODERS(command, msg_command_t)
DECODERS(joint_target, msg_joint_target_t)
DECODERS(operator, msg_operator_t)
DECODERS(hello, msg_hello_t)
DECODERS(force, msg_force_t)
DECODERS(status, msg_status_t)
DECODERS(record_health, msg_record_health_t)
DECODERS(probe_target, rig_probe_target_t)
