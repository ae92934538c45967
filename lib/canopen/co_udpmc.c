/* co_udpmc.c - python-can's udp_multicast datagram (msgpack), both ways. Only the msgpack types
 * a can.Message can hold are read: nil, bool, int, float, str, bin; anything else is refused. */
#include "canopen/co_udpmc.h"

#include <math.h>
#include <stdbool.h>
#include <string.h>

/* ---- encoding -------------------------------------------------------------------------------- */

typedef struct {
    uint8_t *p;
    size_t len, cap;
} writer_t;

static void put(writer_t *w, const void *bytes, size_t n)
{
    if (w->len + n <= w->cap) memcpy(w->p + w->len, bytes, n);
    w->len += n; /* past CAP: counted, not written; the caller sees the overflow */
}

static void put_byte(writer_t *w, uint8_t b) { put(w, &b, 1); }

static void put_be(writer_t *w, uint64_t v, unsigned bytes)
{
    for (unsigned i = bytes; i-- > 0;) put_byte(w, (uint8_t)(v >> (8 * i)));
}

static void put_key(writer_t *w, const char *key)
{
    size_t n = strlen(key); /* all keys are < 32 bytes: fixstr */
    put_byte(w, (uint8_t)(0xA0 | n));
    put(w, key, n);
}

static void put_bool(writer_t *w, const char *key, bool v)
{
    put_key(w, key);
    put_byte(w, v ? 0xC3 : 0xC2);
}

static void put_uint(writer_t *w, const char *key, uint32_t v) /* msgpack's shortest form */
{
    put_key(w, key);
    if (v < 0x80) put_byte(w, (uint8_t)v);
    else if (v <= 0xFF) put_byte(w, 0xCC), put_be(w, v, 1);
    else if (v <= 0xFFFF) put_byte(w, 0xCD), put_be(w, v, 2);
    else put_byte(w, 0xCE), put_be(w, v, 4);
}

size_t co_udpmc_encode(const struct can_frame *f, double timestamp_s, uint8_t *buf, size_t cap)
{
    if (f->len > CAN_MAX_DLEN) return 0;
    bool error = f->can_id & CAN_ERR_FLAG, extended = f->can_id & CAN_EFF_FLAG, remote = f->can_id & CAN_RTR_FLAG;
    uint32_t id = f->can_id & (extended || error ? CAN_EFF_MASK : CAN_SFF_MASK);
    writer_t w = { buf, 0, cap < CO_UDPMC_MAX_DATAGRAM ? cap : CO_UDPMC_MAX_DATAGRAM };
    uint64_t bits;
    memcpy(&bits, &timestamp_s, sizeof bits);
    put_byte(&w, 0x8B); /* a map of 11 */
    put_key(&w, "timestamp");
    put_byte(&w, 0xCB), put_be(&w, bits, 8);
    put_uint(&w, "arbitration_id", id);
    put_bool(&w, "is_extended_id", extended);
    put_bool(&w, "is_remote_frame", remote);
    put_bool(&w, "is_error_frame", error);
    put_key(&w, "channel");
    put_byte(&w, 0xC0);
    put_uint(&w, "dlc", f->len);
    put_key(&w, "data");
    unsigned n = remote ? 0 : f->len;
    put_byte(&w, 0xC4), put_byte(&w, (uint8_t)n), put(&w, f->data, n);
    put_bool(&w, "is_fd", false);
    put_bool(&w, "bitrate_switch", false);
    put_bool(&w, "error_state_indicator", false);
    return w.len <= w.cap ? w.len : 0;
}

/* ---- decoding -------------------------------------------------------------------------------- */

typedef enum { V_NIL, V_BOOL, V_INT, V_FLOAT, V_STR, V_BIN } value_kind_t;

typedef struct {
    value_kind_t kind;
    bool negative; /* V_INT below zero */
    uint64_t u;    /* V_INT magnitude as read (two's complement when negative), V_BOOL */
    double d;      /* V_FLOAT */
    const uint8_t *bytes;
    size_t n; /* V_STR, V_BIN */
} value_t;

typedef struct {
    const uint8_t *p;
    size_t len, at;
} reader_t;

static bool take(reader_t *r, size_t n, const uint8_t **out)
{
    if (r->len - r->at < n) return false;
    *out = r->p + r->at;
    r->at += n;
    return true;
}

static bool take_be(reader_t *r, unsigned bytes, uint64_t *v)
{
    const uint8_t *b;
    if (!take(r, bytes, &b)) return false;
    *v = 0;
    for (unsigned i = 0; i < bytes; i++) *v = *v << 8 | b[i];
    return true;
}

/* A str or bin of N bytes, N read from LEN_BYTES bytes (fixstr: LEN_BYTES 0, N given) */
static const char *take_bytes(reader_t *r, unsigned len_bytes, uint64_t n, value_t *v)
{
    if (len_bytes && !take_be(r, len_bytes, &n)) return "truncated";
    if (n > r->len || !take(r, (size_t)n, &v->bytes)) return "truncated";
    v->n = (size_t)n;
    return NULL;
}

/* One value of the types a can.Message holds; NULL, or why not. */
static const char *read_value(reader_t *r, value_t *v)
{
    const uint8_t *b;
    if (!take(r, 1, &b)) return "truncated";
    uint8_t t = *b;
    *v = (value_t){ .kind = V_INT };
    if (t <= 0x7F) return v->u = t, NULL;
    if (t >= 0xE0) return v->negative = true, v->u = (uint64_t)(int64_t)(int8_t)t, NULL;
    if ((t & 0xE0) == 0xA0) return v->kind = V_STR, take_bytes(r, 0, t & 0x1F, v);
    uint64_t x;
    switch (t) {
    case 0xC0: v->kind = V_NIL; return NULL;
    case 0xC2:
    case 0xC3: v->kind = V_BOOL, v->u = t & 1; return NULL;
    case 0xCC:
    case 0xCD:
    case 0xCE:
    case 0xCF: return take_be(r, 1u << (t - 0xCC), &v->u) ? NULL : "truncated";
    case 0xD0:
    case 0xD1:
    case 0xD2:
    case 0xD3: {
        unsigned bytes = 1u << (t - 0xD0);
        if (!take_be(r, bytes, &x)) return "truncated";
        if (bytes < 8 && x >> (8 * bytes - 1)) x |= ~0ull << (8 * bytes); /* sign-extend */
        v->negative = (int64_t)x < 0;
        v->u = x;
        return NULL;
    }
    case 0xCA: {
        float fl;
        if (!take_be(r, 4, &x)) return "truncated";
        uint32_t x32 = (uint32_t)x;
        memcpy(&fl, &x32, sizeof fl);
        v->kind = V_FLOAT, v->d = fl;
        return NULL;
    }
    case 0xCB:
        if (!take_be(r, 8, &x)) return "truncated";
        v->kind = V_FLOAT;
        memcpy(&v->d, &x, sizeof v->d);
        return NULL;
    case 0xD9:
    case 0xDA:
    case 0xDB: v->kind = V_STR; return take_bytes(r, 1u << (t - 0xD9), 0, v);
    case 0xC4:
    case 0xC5:
    case 0xC6: v->kind = V_BIN; return take_bytes(r, 1u << (t - 0xC4), 0, v);
    }
    return "a msgpack type a can.Message does not hold (array, map, ext)";
}

enum {
    K_TIMESTAMP,
    K_ID,
    K_EXTENDED,
    K_REMOTE,
    K_ERROR,
    K_CHANNEL,
    K_DLC,
    K_DATA,
    K_FD,
    K_BRS,
    K_ESI,
    K_COUNT,
};
static const char *const key_names[K_COUNT] = {
    "timestamp", "arbitration_id", "is_extended_id", "is_remote_frame", "is_error_frame",        "channel",
    "dlc",       "data",           "is_fd",          "bitrate_switch",  "error_state_indicator",
};

static int key_of(const value_t *k)
{
    for (int i = 0; i < K_COUNT; i++)
        if (strlen(key_names[i]) == k->n && !memcmp(key_names[i], k->bytes, k->n)) return i;
    return -1;
}

/* Whether V has the type key K takes. */
static bool typed(int k, const value_t *v)
{
    switch (k) {
    case K_TIMESTAMP: return v->kind == V_FLOAT || v->kind == V_INT;
    case K_ID:
    case K_DLC: return v->kind == V_INT;
    case K_CHANNEL: return v->kind == V_NIL || v->kind == V_INT || v->kind == V_STR;
    case K_DATA: return v->kind == V_BIN || v->kind == V_NIL;
    default: return v->kind == V_BOOL;
    }
}

const char *co_udpmc_decode(const uint8_t *buf, size_t len, struct can_frame *f)
{
    if (len > CO_UDPMC_MAX_DATAGRAM) return "longer than any frame's datagram";
    reader_t r = { buf, len, 0 };
    const uint8_t *b;
    uint64_t count;
    if (!take(&r, 1, &b)) return "empty";
    if ((*b & 0xF0) == 0x80) count = *b & 0x0F;
    else if (*b == 0xDE) {
        if (!take_be(&r, 2, &count)) return "truncated";
    } else return "not a msgpack map";
    if (count > 16) return "more keys than a can.Message has";
    value_t val[K_COUNT];
    bool seen[K_COUNT] = { false };
    const char *why;
    for (uint64_t i = 0; i < count; i++) {
        value_t key, v;
        if ((why = read_value(&r, &key))) return why;
        if (key.kind != V_STR) return "a key that is not a string";
        int k = key_of(&key);
        if (k < 0) return "unknown key (not an argument of can.Message)";
        if (seen[k]) return "a key given twice";
        if ((why = read_value(&r, &v))) return why;
        if (!typed(k, &v)) return "a value of the wrong type for its key";
        seen[k] = true;
        val[k] = v;
    }
    if (r.at != len) return "bytes after the map";

    bool flag[K_COUNT] = { [K_EXTENDED] = true }; /* can.Message's defaults */
    for (int k = K_EXTENDED; k < K_COUNT; k++)
        if (seen[k] && val[k].kind == V_BOOL) flag[k] = val[k].u;
    if (flag[K_FD] || flag[K_BRS] || flag[K_ESI]) return "CAN FD (classical CAN only)";
    if (flag[K_REMOTE] && flag[K_ERROR]) return "a remote frame and an error frame at once";
    if (seen[K_TIMESTAMP] && val[K_TIMESTAMP].kind == V_FLOAT && !isfinite(val[K_TIMESTAMP].d))
        return "a timestamp that is not finite";
    uint64_t id = seen[K_ID] ? val[K_ID].u : 0;
    if (seen[K_ID] && val[K_ID].negative) return "a negative arbitration_id";
    if (id > (flag[K_EXTENDED] ? CAN_EFF_MASK : CAN_SFF_MASK)) return "an arbitration_id beyond its 11 or 29 bits";
    size_t n = seen[K_DATA] && val[K_DATA].kind == V_BIN ? val[K_DATA].n : 0;
    if (n > CAN_MAX_DLEN) return "more than 8 data bytes";
    uint64_t dlc = seen[K_DLC] ? val[K_DLC].u : n;
    if (seen[K_DLC] && val[K_DLC].negative) return "a negative dlc";
    if (dlc > CAN_MAX_DLEN) return "a dlc above 8";
    if (flag[K_REMOTE] ? n != 0 : dlc != n) return "dlc differs from the data's length";

    *f = (struct can_frame){ .len = (uint8_t)dlc };
    f->can_id = (canid_t)id | (flag[K_EXTENDED] ? CAN_EFF_FLAG : 0) | (flag[K_REMOTE] ? CAN_RTR_FLAG : 0) |
                (flag[K_ERROR] ? CAN_ERR_FLAG : 0);
    if (n) memcpy(f->data, val[K_DATA].bytes, n);
    return NULL;
}
