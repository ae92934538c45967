#include "core/seal.h"
#include <sodium.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>
#include "core/link_auth.h"

_Static_assert(SEAL_KEY_BYTES >= crypto_generichash_KEYBYTES_MIN && SEAL_KEY_BYTES <= crypto_generichash_KEYBYTES_MAX,
               "seal key size");

#define DOMAIN "hilrig.seal.1" /* names the layout: change it with the layout */
#define AT_ROLE 4
#define AT_PID 5
#define AT_NONCE 9
#define AT_COUNTER 17
#define AT_SENT 25
#define AT_MAC 33
_Static_assert(AT_MAC + 32 == SEAL_BYTES, "seal layout");

#define CHANNEL_NAME(id, name) name,
static const char *const channel_names[] = { SEAL_CHANNELS(CHANNEL_NAME) };
static const char *const reason_names[] = { "unauthenticated", "forged", "replayed", "malformed", "foreign" };
static const char *const role_names[] = { "anonymous", "plant", "controller", "teleop", "operator", "force", "tool" };

/* Who may publish on each channel (a key holder claiming another role is refused as forged);
 * SEAL_TOOL stands for scripts and tools that drive a rig on purpose (rig-teleop's peers). */
static bool may_publish(seal_channel_t kind, uint8_t role)
{
    switch (kind) {
    case SEAL_CH_STATE: return role == SEAL_PLANT;
    case SEAL_CH_RECORD: return role == SEAL_PLANT || role == SEAL_TELEOP;
    case SEAL_CH_COMMAND:
    case SEAL_CH_STATUS: return role == SEAL_CONTROLLER;
    case SEAL_CH_JOINT_TARGET:
    case SEAL_CH_PROBE_TARGET: return role == SEAL_TELEOP || role == SEAL_TOOL;
    case SEAL_CH_OPERATOR: return role == SEAL_OPERATOR;
    case SEAL_CH_FORCE: return role == SEAL_FORCE || role == SEAL_TOOL;
    case SEAL_CH_HELLO: return role == SEAL_PLANT || role == SEAL_CONTROLLER || role == SEAL_TELEOP;
    default: return false;
    }
}

static void put_be(uint8_t *p, uint64_t v, int n)
{
    for (int i = 0; i < n; i++) p[i] = (uint8_t)(v >> (8 * (n - 1 - i)));
}

static uint64_t get_be(const uint8_t *p, int n)
{
    uint64_t v = 0;
    for (int i = 0; i < n; i++) v = v << 8 | p[i];
    return v;
}

/* The code over the domain, the channel, the encoding and the seal up to its code: keyed
 * BLAKE2b-256 (libsodium's crypto_generichash with the key: a MAC, and 3.5 times cheaper than
 * HMAC-SHA-512-256 on a message of the 1 kHz path, rig-sealbench). The keyed state, the domain hashed in, is
 * made once in seal_init and copied for each message. */
static void code(const seal_t *s, const char *channel, const uint8_t *msg, int len, uint8_t out[32])
{
    crypto_generichash_state st;
    memcpy(&st, s->keyed_state, sizeof st);
    size_t clen = strnlen(channel, 255);
    uint8_t clen_byte = (uint8_t)clen;
    crypto_generichash_update(&st, &clen_byte, 1);
    crypto_generichash_update(&st, (const uint8_t *)channel, clen);
    crypto_generichash_update(&st, msg, (unsigned long long)len + AT_MAC); /* encoding + seal head */
    crypto_generichash_final(&st, out, 32);
}

int seal_init(seal_t *s, seal_role_t role, const char *key_path, int64_t window_us, char err[ERR_LEN])
{
    memset(s, 0, sizeof *s);
    if (sodium_init() < 0) return err_set(err, "libsodium failed to initialise");
    if (key_path && key_path[0]) {
        if (key_file_load(s->key, key_path, "bus key", err)) return -1;
        s->keyed = true;
        _Static_assert(sizeof s->keyed_state >= sizeof(crypto_generichash_state), "seal keyed state");
        crypto_generichash_state st;
        crypto_generichash_init(&st, s->key, SEAL_KEY_BYTES, 32);
        crypto_generichash_update(&st, (const uint8_t *)DOMAIN, sizeof DOMAIN);
        memcpy(s->keyed_state, &st, sizeof st);
    }
    s->window_us = window_us;
    s->self.role = (uint8_t)role;
    s->self.pid = (uint32_t)getpid();
    do randombytes_buf(&s->self.nonce, sizeof s->self.nonce);
    while (!s->self.nonce); /* zero means no seal */
    return 0;
}

int seal_append(seal_t *s, const char *channel, uint8_t *buf, int len, int cap, int64_t wall_us)
{
    if (len < 0 || cap - len < SEAL_BYTES) return -1;
    uint8_t *t = buf + len;
    memcpy(t, SEAL_MAGIC, 4);
    t[AT_ROLE] = s->self.role;
    put_be(t + AT_PID, s->self.pid, 4);
    put_be(t + AT_NONCE, s->self.nonce, 8);
    put_be(t + AT_COUNTER, ++s->counter, 8);
    put_be(t + AT_SENT, (uint64_t)wall_us, 8);
    if (s->keyed) code(s, channel, buf, len, t + AT_MAC);
    else memset(t + AT_MAC, 0, 32);
    return len + SEAL_BYTES;
}

int seal_publish_recorded(seal_t *s, lcm_t *lcm, const char *channel, const void *data, int len, int64_t wall_us,
                          record_t *record, int64_t record_us)
{
    uint8_t buf[SEAL_MAX_BYTES + SEAL_BYTES];
    if (len < 0 || len > SEAL_MAX_BYTES) return -1;
    memcpy(buf, data, (size_t)len);
    int n = seal_append(s, channel, buf, len, (int)sizeof buf, wall_us);
    if (n < 0) return -1;
    int rc = lcm_publish(lcm, channel, buf, (unsigned)n);
    record_put(record, channel, record_us, buf, n);
    return rc;
}

int seal_publish(seal_t *s, lcm_t *lcm, const char *channel, const void *data, int len, int64_t wall_us)
{
    return seal_publish_recorded(s, lcm, channel, data, len, wall_us, NULL, 0);
}

static bool has_seal(const uint8_t *data, int len)
{
    return len >= SEAL_BYTES && !memcmp(data + len - SEAL_BYTES, SEAL_MAGIC, 4);
}

int seal_strip(const void *data, int len) { return has_seal(data, len) ? len - SEAL_BYTES : len; }

int64_t seal_sent_us(const void *data, int len)
{
    return has_seal(data, len) ? (int64_t)get_be((const uint8_t *)data + len - SEAL_BYTES + AT_SENT, 8) : -1;
}

static int refuse(seal_t *s, seal_channel_t kind, seal_reason_t why)
{
    seal_refuse(s, kind, why);
    return -1;
}

/* The peer's slot: its own, else the one heard from longest ago. */
static seal_peer_t *peer_of(seal_t *s, const seal_sender_t *who, bool *known)
{
    seal_peer_t *oldest = &s->peers[0];
    for (int i = 0; i < SEAL_PEERS; i++) {
        seal_peer_t *p = &s->peers[i];
        if (seal_same(&p->who, who)) {
            *known = true;
            return p;
        }
        if (p->last_us < oldest->last_us) oldest = p;
    }
    *known = false;
    return oldest;
}

/* Taken once: the counter is new (above the top, or in the window and not yet seen). */
static bool fresh(seal_t *s, const seal_sender_t *who, uint64_t counter, int64_t wall_us)
{
    bool known;
    seal_peer_t *p = peer_of(s, who, &known);
    if (!known) {
        *p = (seal_peer_t){ .who = *who, .top = counter, .window = 1, .last_us = wall_us };
        return true;
    }
    if (counter > p->top) {
        uint64_t shift = counter - p->top;
        p->window = shift >= 64 ? 1 : (p->window << shift) | 1;
        p->top = counter;
    } else {
        uint64_t back = p->top - counter;
        if (back >= 64 || (p->window >> back & 1)) return false;
        p->window |= 1ull << back;
    }
    p->last_us = wall_us;
    return true;
}

int seal_open(seal_t *s, seal_channel_t kind, const char *channel, const void *data, int len, int64_t wall_us,
              seal_sender_t *from)
{
    const uint8_t *m = data;
    seal_sender_t who = { 0 };
    if (!has_seal(m, len)) {
        if (s->keyed) return refuse(s, kind, SEAL_UNSIGNED);
        if (from) *from = who;
        return len;
    }
    int body = len - SEAL_BYTES;
    const uint8_t *t = m + body;
    who.role = t[AT_ROLE];
    who.pid = (uint32_t)get_be(t + AT_PID, 4);
    who.nonce = get_be(t + AT_NONCE, 8);
    if (s->keyed) {
        static const uint8_t zero[32];
        if (!memcmp(t + AT_MAC, zero, 32)) return refuse(s, kind, SEAL_UNSIGNED);
        uint8_t expected[32];
        code(s, channel, m, body, expected);
        if (crypto_verify_32(expected, t + AT_MAC) || !may_publish(kind, who.role)) return refuse(s, kind, SEAL_FORGED);
        int64_t sent = (int64_t)get_be(t + AT_SENT, 8);
        /* both bounds before subtracting: a forged date cannot overflow, a genuine one is near */
        bool dated = sent > wall_us - s->window_us && sent < wall_us + s->window_us;
        if (!dated || !fresh(s, &who, get_be(t + AT_COUNTER, 8), wall_us)) return refuse(s, kind, SEAL_REPLAYED);
    }
    if (from) *from = who;
    return body;
}

void seal_refuse(seal_t *s, seal_channel_t kind, seal_reason_t why)
{
    if ((unsigned)kind < SEAL_NUM_CHANNELS && (unsigned)why < SEAL_REASONS) s->refused[kind][why]++;
}

const char *seal_channel_name(seal_channel_t kind)
{
    return (unsigned)kind < SEAL_NUM_CHANNELS ? channel_names[kind] : "?";
}

const char *seal_reason_name(seal_reason_t why) { return (unsigned)why < SEAL_REASONS ? reason_names[why] : "?"; }

const char *seal_role_name(seal_role_t role) { return (unsigned)role < SEAL_ROLES ? role_names[role] : "unknown"; }

const char *seal_sender_name(const seal_sender_t *who, char out[SEAL_NAME_LEN])
{
    if (!who->nonce) snprintf(out, SEAL_NAME_LEN, "anonymous (no seal)");
    else
        snprintf(out, SEAL_NAME_LEN, "%s pid %u id %016llx", seal_role_name((seal_role_t)who->role), (unsigned)who->pid,
                 (unsigned long long)who->nonce);
    return out;
}

bool seal_same(const seal_sender_t *a, const seal_sender_t *b)
{
    return a->role == b->role && a->pid == b->pid && a->nonce == b->nonce;
}

bool seal_bind(seal_binding_t *b, const seal_sender_t *from)
{
    if (!b->bound) {
        b->bound = true;
        b->who = *from;
        return true;
    }
    if (seal_same(&b->who, from)) return true;
    b->foreign++;
    b->last_other = *from;
    return false;
}

bool seal_follow(seal_binding_t *b, const seal_sender_t *from, bool bound_silent)
{
    if (b->bound && bound_silent && !seal_same(&b->who, from)) seal_unbind(b);
    return seal_bind(b, from);
}

void seal_unbind(seal_binding_t *b) { b->bound = false; }
