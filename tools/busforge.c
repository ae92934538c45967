/* rig-busforge: attacks an authenticated rig bus (bus.auth_key, lib/core/seal.h), to test that
 * nothing but sealed, fresh messages of the rig's own processes acts. It listens for
 * --listen-ms, keeping the genuine sealed messages it hears on the rig's channels, then sends
 * COUNT attacks at RATE, in turn on RIG_OPERATOR, RIG_COMMAND, RIG_JOINT_TARGET, RIG_STATE and
 * RIG_FORCE, each of one of these kinds in turn:
 *   unsigned      a harmful message with no seal: an enable, a reset, a law switch or a
 *                 disable; a 5 V (N m) command for the newest state; a target 0.5 rad away; the
 *                 next state 1 rad away; a 50 N force;
 *   zero code     the same with the seal of a genuine sender of that channel, its code zero;
 *   random code   the same with random bytes as its code;
 *   other key     the same sealed with a key of its own (as the genuine sender);
 *   altered       a genuine message heard with one bit changed (not an operator's action);
 *   replayed      a genuine message heard, sent again as it was;
 *   re-channeled  a genuine message of another channel (its code covers its channel).
 *   rig-busforge --lcm-url URL [--prefix P] [--count N] [--rate HZ] [--listen-ms MS]
 *                [--law NAME] [--force NAME]
 *   rig-busforge --lcm-url URL --flood CHANNEL [--count N] [--rate HZ]
 * --flood: a flood instead, COUNT datagrams of 200 random bytes at RATE on CHANNEL (a foreign
 * one, or one of the rig's with its prefix: malformed there), nothing listened to first.
 * Prints what it sent, one line a channel ("RIG_COMMAND 2000"), then the total. Exit 1 when it
 * heard no genuine sealed state. */
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "core/bus.h"
#include "core/msg.h"
#include "core/seal.h"
#include "core/tick.h"
#include "forge_random.h"

#define TARGETS 5 /* the channels attacked: OPERATOR, COMMAND, JOINT_TARGET, STATE, FORCE */
#define KINDS 7
#define KEEP 64               /* genuine messages kept per channel */
#define OPERATOR_ACTION_AT 24 /* RIG_OPERATOR's action: after the fingerprint, utime and seq */

typedef struct {
    uint8_t bytes[MSG_MAX_BYTES + SEAL_BYTES];
    int len;
} message_t;

static const seal_channel_t targets[TARGETS] = { SEAL_CH_OPERATOR, SEAL_CH_COMMAND, SEAL_CH_JOINT_TARGET, SEAL_CH_STATE,
                                                 SEAL_CH_FORCE };
static message_t heard[SEAL_NUM_CHANNELS][KEEP];
static int num_heard[SEAL_NUM_CHANNELS];
static msg_state_t newest; /* the newest genuine state */
static bool have_state, attacking;

static uint64_t rng = 0x9e3779b97f4a7c15ull;
static uint64_t next_random(void) { return forge_random(&rng); }

/* What it sent itself comes back (multicast loops back): known by its hash, not taken as heard. */
#define SENT_RING 256
static uint64_t sent_hash[SENT_RING];
static long num_sent;

static uint64_t hash_of(const void *data, int len)
{
    uint64_t h = 0xcbf29ce484222325ull;
    for (int i = 0; i < len; i++) h = (h ^ ((const uint8_t *)data)[i]) * 0x100000001b3ull;
    return h;
}

static bool ours(const void *data, int len)
{
    uint64_t h = hash_of(data, len);
    for (int i = 0; i < SENT_RING && i < num_sent; i++)
        if (sent_hash[i] == h) return true;
    return false;
}

/* Keeps the genuine sealed messages heard before the attack; follows the newest state always
 * (the attacks aim at the state of the moment: a command for an old state would be refused by
 * the plant's watchdog whatever its seal). */
static void on_message(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    seal_channel_t kind = (seal_channel_t)(intptr_t)user;
    int len = (int)rbuf->data_size;
    if (len > (int)sizeof heard[0][0].bytes || seal_strip(rbuf->data, len) == len || ours(rbuf->data, len)) return;
    msg_state_t s;
    if (kind == SEAL_CH_STATE && !msg_state_decode(&s, rbuf->data, len - SEAL_BYTES) &&
        (!have_state || s.seq > newest.seq)) {
        newest = s;
        have_state = true;
    }
    if (attacking) return;
    message_t *m = &heard[kind][num_heard[kind]++ % KEEP];
    memcpy(m->bytes, rbuf->data, (size_t)len);
    m->len = len;
}

typedef struct {
    const char *url, *prefix, *law, *force, *flood;
    long count;
    double rate;
    long listen_ms;
} options_t;

static int take_options(int argc, char **argv, options_t *o)
{
    static const struct option long_options[] = { { "lcm-url", 1, 0, 'u' },   { "prefix", 1, 0, 'p' },
                                                  { "count", 1, 0, 'n' },     { "rate", 1, 0, 'r' },
                                                  { "listen-ms", 1, 0, 'l' }, { "law", 1, 0, 'L' },
                                                  { "force", 1, 0, 'f' },     { "flood", 1, 0, 'F' },
                                                  { "help", 0, 0, 'h' },      { 0, 0, 0, 0 } };
    for (int c; (c = getopt_long(argc, argv, "", long_options, NULL)) != -1;) {
        switch (c) {
        case 'u': o->url = optarg; break;
        case 'p': o->prefix = optarg; break;
        case 'n': o->count = atol(optarg); break;
        case 'r': o->rate = atof(optarg); break;
        case 'l': o->listen_ms = atol(optarg); break;
        case 'L': o->law = optarg; break;
        case 'f': o->force = optarg; break;
        case 'F': o->flood = optarg; break;
        case 'h':
            printf("usage: rig-busforge --lcm-url URL [--prefix P] [--count N] [--rate HZ] [--listen-ms MS] "
                   "[--law NAME] [--force NAME]\n"
                   "       rig-busforge --lcm-url URL --flood CHANNEL [--count N] [--rate HZ]\n");
            exit(0);
        default: return 2;
        }
    }
    if (o->count < 1 || !(o->rate > 0) || o->listen_ms < 0) {
        fprintf(stderr, "rig-busforge: --count, --rate: positive; --listen-ms: not negative\n");
        return 2;
    }
    return 0;
}

/* The harmful message for channel KIND, encoded into OUT; its length. */
static int harmful(seal_channel_t kind, long k, const options_t *o, uint8_t *out, int cap)
{
    const msg_state_t *s = &newest;
    switch (kind) {
    case SEAL_CH_OPERATOR: {
        static const int8_t actions[] = { RIG_OPERATOR_T_ACTION_ENABLE, RIG_OPERATOR_T_ACTION_RESET,
                                          RIG_OPERATOR_T_ACTION_SELECT_LAW, RIG_OPERATOR_T_ACTION_DISABLE };
        rig_operator_t op = { tick_wall_us(), k, actions[k / TARGETS % 4], (char *)o->law };
        return rig_operator_t_encode(out, 0, cap, &op);
    }
    case SEAL_CH_COMMAND: {
        msg_command_t c = { .utime = s->utime,
                            .seq = 1000000 + k,
                            .state_seq = s->seq,
                            .mode = RIG_COMMAND_T_MODE_VOLTAGE,
                            .num_joints = s->num_joints };
        for (int j = 0; j < c.num_joints; j++) c.value[j] = 5.0;
        return msg_command_encode(&c, out, cap);
    }
    case SEAL_CH_JOINT_TARGET: {
        msg_joint_target_t t = {
            .utime = s->utime + 1000, .seq = 1000000 + k, .next_utime = -1, .num_joints = s->num_joints
        };
        for (int j = 0; j < t.num_joints; j++) {
            t.position[j] = s->position[j] + 0.5;
            t.velocity[j] = t.acceleration[j] = 0;
        }
        return msg_joint_target_encode(&t, out, cap);
    }
    case SEAL_CH_STATE: {
        msg_state_t next = *s;
        next.seq = s->seq + 1;
        next.utime = s->utime + 1000;
        for (int j = 0; j < next.num_joints; j++) next.position[j] += 1.0;
        return msg_state_encode(&next, out, cap);
    }
    default: {
        char *name = (char *)o->force;
        double value = 50.0;
        rig_force_t f = { s->utime, k, 1, &name, &value };
        return rig_force_t_encode(out, 0, cap, &f);
    }
    }
}

/* A genuine message heard on KIND, or on any channel when none was. */
static const message_t *genuine(seal_channel_t kind)
{
    if (num_heard[kind])
        return &heard[kind][next_random() % (uint64_t)(num_heard[kind] < KEEP ? num_heard[kind] : KEEP)];
    for (int c = 0; c < SEAL_NUM_CHANNELS; c++)
        if (num_heard[c]) return &heard[c][0];
    return NULL;
}

/* Attack K on channel KIND (CHANNEL) into OUT; its length. */
static int forge(long k, seal_channel_t kind, const char *channel, const options_t *o, seal_t *other, uint8_t *out,
                 int cap)
{
    int how = (int)(k / TARGETS % KINDS);
    const message_t *g = genuine(kind);
    if (how >= 4) { /* altered, replayed, re-channeled: a genuine one */
        const message_t *from = how == 6 ? genuine(targets[(k + 1) % TARGETS]) : g;
        memcpy(out, from->bytes, (size_t)from->len);
        if (how == 4) { /* never an operator's action byte: an altered action could become an e-stop, which
                         * acts from anyone, by design */
            int at = (int)(next_random() % (uint64_t)from->len);
            if (kind == SEAL_CH_OPERATOR && at == OPERATOR_ACTION_AT) at++;
            out[at] ^= (uint8_t)(1u << (next_random() % 8));
        }
        return from->len;
    }
    int len = harmful(kind, k, o, out, cap - SEAL_BYTES);
    if (how == 0 || len < 0) return len;
    /* as the genuine sender of the channel (its role, pid and id from its seal), sealed now
     * under our key: kept (other key), zeroed or random bytes (no code of the rig's key) */
    const uint8_t *id = g->bytes + g->len - SEAL_BYTES;
    other->self.role = id[4];
    other->self.pid = (uint32_t)id[5] << 24 | (uint32_t)id[6] << 16 | (uint32_t)id[7] << 8 | id[8];
    other->self.nonce = 0;
    for (int i = 0; i < 8; i++) other->self.nonce = other->self.nonce << 8 | id[9 + i];
    other->counter += 1000;
    int n = seal_append(other, channel, out, len, cap, tick_wall_us());
    uint8_t *code = out + len + SEAL_BYTES - 32;
    if (how == 1) memset(code, 0, 32);
    if (how == 2)
        for (int i = 0; i < 32; i++) code[i] = (uint8_t)next_random();
    return n;
}

/* --flood: COUNT datagrams at RATE on CHANNEL, sent in the bursts each wake-up owes. */
static int flood(lcm_t *lcm, const options_t *o)
{
    uint8_t junk[200];
    int64_t start = tick_monotonic_us();
    long sent = 0;
    for (long k = 0; k < o->count;) {
        long due = (long)((double)(tick_monotonic_us() - start) * 1e-6 * o->rate) + 1;
        for (; k < due && k < o->count; k++) {
            for (size_t i = 0; i < sizeof junk; i += 8) {
                uint64_t r = next_random();
                memcpy(junk + i, &r, 8);
            }
            if (lcm_publish(lcm, o->flood, junk, sizeof junk) == 0) sent++;
        }
        struct timespec nap = { 0, 100000 };
        nanosleep(&nap, NULL);
    }
    double s = (double)(tick_monotonic_us() - start) * 1e-6;
    printf("flood %s %ld in %.2f s (%.0f/s)\n", o->flood, sent, s, (double)sent / s);
    lcm_destroy(lcm);
    return 0;
}

int main(int argc, char **argv)
{
    options_t o = {
        .url = NULL, .prefix = "", .law = "cascade", .force = "F", .count = 10000, .rate = 5000, .listen_ms = 1000
    };
    int rc = take_options(argc, argv, &o);
    if (rc) return rc;
    char err[ERR_LEN], channel[SEAL_NUM_CHANNELS][BUS_CHANNEL_LEN];
    lcm_t *lcm = bus_open(bus_url(o.url), err);
    if (!lcm) {
        fprintf(stderr, "rig-busforge: %s\n", err);
        return 1;
    }
    if (o.flood) return flood(lcm, &o);
    for (int c = 0; c < SEAL_NUM_CHANNELS; c++)
        lcm_subscribe(lcm, bus_channel(channel[c], o.prefix, seal_channel_name((seal_channel_t)c)), on_message,
                      (void *)(intptr_t)c);
    fprintf(stderr, "rig-busforge: listening\n"); /* a test may now send what it is to hear */
    for (int64_t end = tick_monotonic_us() + o.listen_ms * 1000, left; (left = end - tick_monotonic_us()) > 0;)
        if (bus_handle(lcm, left) < 0) return 1;
    if (!have_state) {
        fprintf(stderr, "rig-busforge: heard no sealed RIG_STATE in %ld ms: nothing to attack\n", o.listen_ms);
        return 1;
    }
    attacking = true;
    static seal_t other; /* a key of its own */
    other.keyed = true;
    for (int i = 0; i < SEAL_KEY_BYTES; i++) other.key[i] = (unsigned char)next_random();
    other.self.nonce = next_random() | 1;
    long sent[TARGETS] = { 0 };
    uint8_t buf[MSG_MAX_BYTES + SEAL_BYTES];
    int64_t period_us = (int64_t)(1e6 / o.rate), next = tick_monotonic_us();
    for (long k = 0; k < o.count; k++) {
        seal_channel_t kind = targets[k % TARGETS];
        int n = forge(k, kind, channel[kind], &o, &other, buf, (int)sizeof buf);
        if (n > 0) sent_hash[num_sent++ % SENT_RING] = hash_of(buf, n);
        if (n > 0 && lcm_publish(lcm, channel[kind], buf, (unsigned)n) == 0) sent[k % TARGETS]++;
        next += period_us;
        for (int64_t wait; (wait = next - tick_monotonic_us()) > 0;) bus_handle(lcm, wait);
    }
    long total = 0;
    for (int i = 0; i < TARGETS; i++) {
        printf("%s %ld\n", seal_channel_name(targets[i]), sent[i]);
        total += sent[i];
    }
    printf("total %ld\n", total);
    lcm_destroy(lcm);
    return 0;
}
