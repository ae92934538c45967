/* rig-relay: carries one channel between two LCM buses (or two channels of one), as a link
 * between the expert's site and the patient's would, with the delay, jitter and loss a test
 * wants to inject, and an optional cut (no message through) over a time window.
 *   rig-relay --from URL --from-channel CH --to URL --to-channel CH [--delay-ms D]
 *             [--jitter-ms J] [--loss P] [--cut-from S --cut-to S] [--seed N] [--duration S]
 * Either end may be udp://HOST:PORT instead of an LCM URL: the bridge between two sites, whose
 * multicast buses do not reach each other. A pair of relays carries a channel across: at one
 * site --to udp://OTHER-SITE:PORT, at the other --from udp://:PORT (binds PORT; only datagrams
 * naming --from-channel are taken). One datagram per message: channel length (1 byte), channel,
 * the LCM payload as published. UDP, not TCP: a late target is worth less than the next one.
 * Times are from the relay's start. Counts forwarded, dropped and cut messages on exit.
 *
 * Or a hub, as a network switch between hosts is (issue 15: one rig's processes each on a bus
 * of its own, as on hosts of their own):
 *   rig-relay --hub URL1,URL2[,URL3...] [--delay-ms D] [--jitter-ms J] [--loss P] [--seed N]
 *             [--duration S] [--channels REGEX]
 * Every message heard on bus i on a channel matching REGEX (LCM's, the whole name; default .*)
 * is published on every other bus j after D ms plus a jitter uniform in [-J, +J] ms drawn per
 * message and destination (so the jitter reorders), or lost with probability P, drawn per
 * message and destination too. What the hub publishes on bus j comes back to it on bus j (the
 * multicast loop-back) and is not forwarded again: per bus a table of what it published there
 * and has not heard back yet, by channel, length and a keyed hash of the bytes (SipHash), with a
 * count (a lockstep plant resends identical states: each copy is published, each comes back),
 * one taken off when the same message is heard there. Fixed tables, nothing allocated per
 * message; a message that finds no room is dropped and counted as overflowed. An entry not
 * heard back within HUB_ECHO_TIMEOUT_US (the hub's own socket dropped its copy) is forgotten and
 * counted as never heard back. Counts per bus on exit. */
#include <netdb.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>
#include <errno.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "core/bus.h"
#include "core/tick.h"
#include <sodium.h>

/* --- the hub's core: no network, tested off it (tests/unit/test_relay_hub.c) --------------- */
#define HUB_MAX_BUSES 8
#define HUB_MAX_MSG 8192   /* the longest message a hub carries (the rig's: 4096 + the seal) */
#define HUB_CHANNEL_LEN 64 /* LCM's longest channel name, 63, and its NUL */
#define HUB_SLOTS 2048     /* messages held at once (each once, for all its destinations) */
#define HUB_RELEASES (HUB_SLOTS * (HUB_MAX_BUSES - 1))
#define HUB_ECHO_CAP 4096                /* per bus, a power of two */
#define HUB_ECHO_LOAD (HUB_ECHO_CAP / 2) /* distinct messages awaited back at once, per bus */
#define HUB_ECHO_TIMEOUT_US 10000000     /* not heard back after 10 s: its copy was dropped */

typedef struct {
    uint64_t hash;       /* of the channel and the bytes */
    int64_t last_us;     /* when the newest copy was published */
    uint32_t len, count; /* count 0: a free place */
    char channel[HUB_CHANNEL_LEN];
} hub_echo_t;

/* What the hub published on one bus and has not heard back: open addressing, linear probing,
 * deletion by backward shift (no tombstones: a table that lives for days stays short). */
typedef struct {
    hub_echo_t e[HUB_ECHO_CAP];
    int used;
} hub_echo_table_t;

typedef struct {
    long heard;      /* messages from the bus's own processes (not the hub's echoes) */
    long forwarded;  /* published on it by the hub */
    long lost;       /* drawn lost on the way to it */
    long echoes;     /* the hub's own publications heard back on it, not forwarded again */
    long overflowed; /* dropped on the way to it: no room to hold it or to await its echo */
    long missing;    /* published on it and never heard back (HUB_ECHO_TIMEOUT_US) */
    long too_long;   /* heard on it, longer than HUB_MAX_MSG or its channel than 63: not forwarded */
    long failed;     /* LCM refused to publish it */
} hub_counts_t;

typedef struct {
    uint32_t len;
    int refs; /* destinations still to publish it on; 0: free */
    uint64_t hash;
    char channel[HUB_CHANNEL_LEN];
    uint8_t data[HUB_MAX_MSG];
} hub_slot_t;

typedef struct {
    int64_t release_us;
    uint64_t order; /* ties in arrival order */
    int slot, bus;
} hub_release_t;

typedef struct {
    int num_buses;
    int64_t delay_us, jitter_us;
    double loss;
    uint64_t rng;
    unsigned char key[crypto_shorthash_KEYBYTES];
    hub_slot_t slot[HUB_SLOTS];
    int free_slot[HUB_SLOTS], num_free;
    hub_release_t heap[HUB_RELEASES]; /* a binary min-heap by (release_us, order) */
    int heap_len;
    uint64_t order;
    hub_echo_table_t echo[HUB_MAX_BUSES];
    hub_counts_t count[HUB_MAX_BUSES];
} hub_t;

enum { HUB_FORWARDED, HUB_ECHO, HUB_TOO_LONG };

/* Publishes on BUS: 0, or -1 when it could not. RELEASE_US is when it was due. */
typedef int (*hub_publish_fn)(void *user, int bus, const char *channel, const void *data, uint32_t len,
                              int64_t release_us);

/* KEY: the hash's, crypto_shorthash_KEYBYTES (NULL: random). SEED: the draws' (not 0). */
static void hub_init(hub_t *h, int num_buses, int64_t delay_us, int64_t jitter_us, double loss, uint64_t seed,
                     const unsigned char *key)
{
    h->num_buses = num_buses, h->delay_us = delay_us, h->jitter_us = jitter_us, h->loss = loss;
    h->rng = seed ? seed : 1;
    if (key) memcpy(h->key, key, sizeof h->key);
    else randombytes_buf(h->key, sizeof h->key);
    for (int i = 0; i < HUB_SLOTS; i++) h->slot[i].refs = 0, h->free_slot[i] = HUB_SLOTS - 1 - i;
    h->num_free = HUB_SLOTS, h->heap_len = 0, h->order = 0;
    memset(h->echo, 0, sizeof h->echo);
    memset(h->count, 0, sizeof h->count);
}

static double hub_uniform01(hub_t *h)
{
    h->rng ^= h->rng >> 12;
    h->rng ^= h->rng << 25;
    h->rng ^= h->rng >> 27;
    return (double)((h->rng * 2685821657736338717ull) >> 11) / 9007199254740992.0;
}

static uint64_t hub_hash(const hub_t *h, const char *channel, const void *data, uint32_t len)
{
    unsigned char out[crypto_shorthash_BYTES];
    /* SipHash of the channel with its NUL, then of the bytes, the first folded into the key */
    unsigned char key[crypto_shorthash_KEYBYTES];
    crypto_shorthash(out, (const unsigned char *)channel, strlen(channel) + 1, h->key);
    for (size_t i = 0; i < sizeof key; i++) key[i] = h->key[i] ^ out[i % sizeof out];
    crypto_shorthash(out, data, len, key);
    uint64_t v;
    memcpy(&v, out, sizeof v);
    return v;
}

/* Where CHANNEL, LEN, HASH is in T, or -1. */
static int echo_find(const hub_echo_table_t *t, const char *channel, uint32_t len, uint64_t hash)
{
    for (uint32_t i = (uint32_t)hash & (HUB_ECHO_CAP - 1);; i = (i + 1) & (HUB_ECHO_CAP - 1)) {
        const hub_echo_t *e = &t->e[i];
        if (!e->count) return -1;
        if (e->hash == hash && e->len == len && !strcmp(e->channel, channel)) return (int)i;
    }
}

/* One more copy awaited back: 0, or -1 when T is full. */
static int echo_add(hub_echo_table_t *t, const char *channel, uint32_t len, uint64_t hash, int64_t now_us)
{
    int at = echo_find(t, channel, len, hash);
    if (at >= 0) {
        t->e[at].count++, t->e[at].last_us = now_us;
        return 0;
    }
    if (t->used >= HUB_ECHO_LOAD) return -1;
    uint32_t i = (uint32_t)hash & (HUB_ECHO_CAP - 1);
    while (t->e[i].count) i = (i + 1) & (HUB_ECHO_CAP - 1);
    hub_echo_t *e = &t->e[i];
    e->hash = hash, e->len = len, e->count = 1, e->last_us = now_us;
    memcpy(e->channel, channel, strlen(channel) + 1); /* shorter than HUB_CHANNEL_LEN: hub_heard */
    t->used++;
    return 0;
}

/* Frees place AT, moving back the entries after it that their probe would no longer reach. */
static void echo_delete(hub_echo_table_t *t, uint32_t at)
{
    const uint32_t mask = HUB_ECHO_CAP - 1;
    uint32_t hole = at;
    for (uint32_t j = (at + 1) & mask; t->e[j].count; j = (j + 1) & mask) {
        uint32_t home = (uint32_t)t->e[j].hash & mask;
        /* e[j] may fill the hole unless its home lies cyclically in (hole, j] */
        bool stays = hole <= j ? (home > hole && home <= j) : (home > hole || home <= j);
        if (!stays) t->e[hole] = t->e[j], hole = j;
    }
    t->e[hole].count = 0;
    t->used--;
}

/* One copy heard back: true when T awaited it (taken off), false when it is not the hub's. */
static bool echo_take(hub_echo_table_t *t, const char *channel, uint32_t len, uint64_t hash)
{
    int at = echo_find(t, channel, len, hash);
    if (at < 0) return false;
    if (--t->e[at].count == 0) echo_delete(t, (uint32_t)at);
    return true;
}

/* Forgets what T awaits since before NOW_US - TIMEOUT_US; returns the copies forgotten. */
static long echo_expire(hub_echo_table_t *t, int64_t now_us, int64_t timeout_us)
{
    long copies = 0;
    for (uint32_t i = 0; i < HUB_ECHO_CAP;) {
        hub_echo_t *e = &t->e[i];
        if (e->count && now_us - e->last_us > timeout_us) {
            copies += e->count;
            echo_delete(t, i); /* what moved into place I is looked at next */
        } else {
            i++;
        }
    }
    return copies;
}

static bool heap_before(const hub_release_t *a, const hub_release_t *b)
{
    return a->release_us < b->release_us || (a->release_us == b->release_us && a->order < b->order);
}

static void heap_push(hub_t *h, hub_release_t r)
{
    int i = h->heap_len++;
    while (i > 0 && heap_before(&r, &h->heap[(i - 1) / 2])) {
        h->heap[i] = h->heap[(i - 1) / 2];
        i = (i - 1) / 2;
    }
    h->heap[i] = r;
}

static hub_release_t heap_pop(hub_t *h)
{
    hub_release_t top = h->heap[0], last = h->heap[--h->heap_len];
    int i = 0;
    for (;;) {
        int c = 2 * i + 1;
        if (c >= h->heap_len) break;
        if (c + 1 < h->heap_len && heap_before(&h->heap[c + 1], &h->heap[c])) c++;
        if (!heap_before(&h->heap[c], &last)) break;
        h->heap[i] = h->heap[c];
        i = c;
    }
    if (h->heap_len) h->heap[i] = last;
    return top;
}

/* A message heard on BUS at NOW_US: the hub's own coming back (HUB_ECHO, taken off the table),
 * one to hold for every other bus (HUB_FORWARDED; some may be lost or find no room, counted), or
 * one it cannot carry (HUB_TOO_LONG). */
static int hub_heard(hub_t *h, int bus, const char *channel, const void *data, uint32_t len, int64_t now_us)
{
    hub_counts_t *c = &h->count[bus];
    if (len > HUB_MAX_MSG || strlen(channel) >= HUB_CHANNEL_LEN) {
        c->too_long++;
        return HUB_TOO_LONG;
    }
    uint64_t hash = hub_hash(h, channel, data, len);
    if (echo_take(&h->echo[bus], channel, len, hash)) {
        c->echoes++;
        return HUB_ECHO;
    }
    c->heard++;
    int s = -1;
    for (int j = 0; j < h->num_buses; j++) {
        if (j == bus) continue;
        if (hub_uniform01(h) < h->loss) {
            h->count[j].lost++;
            continue;
        }
        int64_t jitter = (int64_t)((2 * hub_uniform01(h) - 1) * (double)h->jitter_us);
        if (s < 0) {
            if (!h->num_free) {
                h->count[j].overflowed++;
                continue;
            }
            s = h->free_slot[--h->num_free];
            hub_slot_t *m = &h->slot[s];
            m->len = len, m->hash = hash, m->refs = 0;
            memcpy(m->channel, channel, strlen(channel) + 1);
            memcpy(m->data, data, len);
        }
        h->slot[s].refs++;
        heap_push(h, (hub_release_t){ now_us + h->delay_us + jitter, h->order++, s, j });
    }
    return HUB_FORWARDED;
}

/* Publishes what is due at NOW_US, in release order, each entered in its bus's table before it
 * is published (its echo may be handled before the publication returns). Returns the time until
 * the next is due, or -1 when nothing is held. */
static int64_t hub_release(hub_t *h, int64_t now_us, hub_publish_fn publish, void *user)
{
    while (h->heap_len && h->heap[0].release_us <= now_us) {
        hub_release_t r = heap_pop(h);
        hub_slot_t *m = &h->slot[r.slot];
        hub_echo_table_t *t = &h->echo[r.bus];
        if (echo_add(t, m->channel, m->len, m->hash, now_us)) {
            h->count[r.bus].overflowed++;
        } else if (publish(user, r.bus, m->channel, m->data, m->len, r.release_us)) {
            echo_take(t, m->channel, m->len, m->hash);
            h->count[r.bus].failed++;
        } else {
            h->count[r.bus].forwarded++;
        }
        if (--m->refs == 0) h->free_slot[h->num_free++] = r.slot;
    }
    return h->heap_len ? h->heap[0].release_us - now_us : -1;
}

/* Forgets, on every bus, the copies not heard back within TIMEOUT_US. */
static void hub_expire(hub_t *h, int64_t now_us, int64_t timeout_us)
{
    for (int b = 0; b < h->num_buses; b++) h->count[b].missing += echo_expire(&h->echo[b], now_us, timeout_us);
}

#ifndef RELAY_HUB_CORE_ONLY
/* --- one channel: --from --to ---------------------------------------------------------------- */

#define RING 4096
#define MAX_MSG 4096

typedef struct {
    int64_t release_us;
    int len;
    uint8_t data[MAX_MSG];
} held_t;

static held_t ring[RING];
static int head, count;
static int64_t start_us, delay_us, jitter_us, cut_from_us = -1, cut_to_us = -1;
static double loss;
static long forwarded, lost, cut, overflow;
static uint64_t rng = 0x9e3779b97f4a7c15ull;
static volatile sig_atomic_t stop;

static double uniform01(void)
{
    rng ^= rng >> 12;
    rng ^= rng << 25;
    rng ^= rng >> 27;
    return (double)((rng * 2685821657736338717ull) >> 11) / 9007199254740992.0;
}

static void take(const void *data, size_t len)
{
    int64_t now = tick_monotonic_us() - start_us;
    if (now >= cut_from_us && now < cut_to_us) {
        cut++;
        return;
    }
    if (uniform01() < loss) {
        lost++;
        return;
    }
    if (count == RING || len > MAX_MSG) {
        overflow++;
        return;
    }
    held_t *h = &ring[(head + count++) % RING];
    h->release_us = now + delay_us + (int64_t)((2 * uniform01() - 1) * (double)jitter_us);
    h->len = (int)len;
    memcpy(h->data, data, len);
}

static void on_message(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    take(rbuf->data, rbuf->data_size);
}

/* One end of the link: an LCM bus, or a UDP socket (udp://HOST:PORT; HOST empty to bind). */
typedef struct {
    lcm_t *lcm;
    int fd;
    struct sockaddr_storage peer;
    socklen_t peer_len;
} end_t;

static int open_end(end_t *e, const char *url, bool receive, char err[ERR_LEN])
{
    e->lcm = NULL, e->fd = -1;
    if (strncmp(url, "udp://", 6)) {
        e->lcm = bus_open(url, err);
        return e->lcm ? 0 : -1;
    }
    char host[256];
    snprintf(host, sizeof host, "%s", url + 6);
    char *colon = strrchr(host, ':');
    if (!colon || !colon[1]) {
        snprintf(err, ERR_LEN, "%s: a UDP end is udp://HOST:PORT", url);
        return -1;
    }
    *colon = 0;
    struct addrinfo *ai,
        hints = { .ai_family = AF_UNSPEC, .ai_socktype = SOCK_DGRAM, .ai_flags = receive ? AI_PASSIVE : 0 };
    int rc = getaddrinfo(host[0] ? host : NULL, colon + 1, &hints, &ai);
    if (rc) {
        snprintf(err, ERR_LEN, "%s: %s", url, gai_strerror(rc));
        return -1;
    }
    e->fd = socket(ai->ai_family, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (e->fd < 0 || (receive && bind(e->fd, ai->ai_addr, ai->ai_addrlen))) {
        snprintf(err, ERR_LEN, "%s: %s", url, strerror(errno));
        freeaddrinfo(ai);
        return -1;
    }
    memcpy(&e->peer, ai->ai_addr, ai->ai_addrlen);
    e->peer_len = ai->ai_addrlen;
    freeaddrinfo(ai);
    return 0;
}

static long foreign; /* datagrams naming another channel */

/* Waits up to WAIT_US for a message at IN (taken if it is on CHANNEL). */
static void receive(end_t *in, const char *channel, int64_t wait_us)
{
    if (in->lcm) {
        bus_handle(in->lcm, wait_us);
        return;
    }
    struct pollfd p = { in->fd, POLLIN, 0 };
    if (poll(&p, 1, (int)((wait_us + 999) / 1000)) <= 0) return;
    uint8_t d[MAX_MSG + 256];
    ssize_t n = recv(in->fd, d, sizeof d, 0);
    size_t len = strlen(channel);
    if (n < 1 || (size_t)n < 1 + (size_t)d[0] || d[0] != len || memcmp(d + 1, channel, len)) {
        foreign++;
        return;
    }
    take(d + 1 + len, (size_t)n - 1 - len);
}

static void send_to(end_t *out, const char *channel, const void *data, int len)
{
    if (out->lcm) {
        lcm_publish(out->lcm, channel, data, (unsigned)len);
        return;
    }
    uint8_t d[MAX_MSG + 256];
    size_t cl = strlen(channel);
    d[0] = (uint8_t)cl;
    memcpy(d + 1, channel, cl);
    memcpy(d + 1 + cl, data, (size_t)len);
    sendto(out->fd, d, 1 + cl + (size_t)len, 0, (struct sockaddr *)&out->peer, out->peer_len);
}

static void on_signal(int sig) { stop = 1; }

typedef struct {
    const char *from, *to, *from_ch, *to_ch;
    double duration;
    const char *hub, *channels; /* --hub URL1,URL2,...: a hub; CHANNELS its regex */
} options_t;

static bool hub_options_valid(const options_t *o);

/* The command line into O and the link's settings: true, or false with the exit status in
 * *STATUS (0 after --help, 2 after a message). */
static bool take_options(int argc, char **argv, options_t *o, int *status)
{
    *status = 2;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--help")) {
            printf(
                "usage: rig-relay --from URL --from-channel CH --to URL --to-channel CH (URL: LCM, or udp://HOST:PORT) "
                "[--delay-ms D] [--jitter-ms J] [--loss P] [--cut-from S --cut-to S] [--seed N] [--duration S]\n"
                "       rig-relay --hub URL1,URL2[,URL3...] (up to %d LCM buses) [--delay-ms D] [--jitter-ms J] "
                "[--loss P] [--seed N] [--duration S] [--channels REGEX]\n",
                HUB_MAX_BUSES);
            *status = 0;
            return false;
        }
        if (!v) {
            fprintf(stderr, "rig-relay: %s needs a value\n", a);
            return false;
        }
        if (!strcmp(a, "--from")) o->from = v;
        else if (!strcmp(a, "--to")) o->to = v;
        else if (!strcmp(a, "--from-channel")) o->from_ch = v;
        else if (!strcmp(a, "--to-channel")) o->to_ch = v;
        else if (!strcmp(a, "--delay-ms")) delay_us = (int64_t)(atof(v) * 1000);
        else if (!strcmp(a, "--jitter-ms")) jitter_us = (int64_t)(atof(v) * 1000);
        else if (!strcmp(a, "--loss")) loss = atof(v);
        else if (!strcmp(a, "--cut-from")) cut_from_us = (int64_t)(atof(v) * 1e6);
        else if (!strcmp(a, "--cut-to")) cut_to_us = (int64_t)(atof(v) * 1e6);
        else if (!strcmp(a, "--seed")) rng = strtoull(v, NULL, 0) | 1;
        else if (!strcmp(a, "--duration")) o->duration = atof(v);
        else if (!strcmp(a, "--hub")) o->hub = v;
        else if (!strcmp(a, "--channels")) o->channels = v;
        else {
            fprintf(stderr, "rig-relay: unknown option %s\n", a);
            return false;
        }
        i++;
    }
    if (o->hub || o->channels) return hub_options_valid(o);
    if (!o->from || !o->to || !o->from_ch || !o->to_ch || loss < 0 || loss > 1 || delay_us < 0 || jitter_us < 0 ||
        jitter_us > delay_us || strlen(o->from_ch) > 255 || strlen(o->to_ch) > 255) {
        fprintf(stderr, "rig-relay: need --from, --to, --from-channel, --to-channel (up to 255 characters); "
                        "0 <= loss <= 1; 0 <= jitter <= delay\n");
        return false;
    }
    return true;
}

/* Sends to OUT on TO_CH whatever is due at NOW, in release order (jitter may reorder: as a
 * network can). Returns how long until the next is due, at most 1 ms. */
static int64_t release_due(end_t *out, const char *to_ch, int64_t now)
{
    int64_t wait = 1000;
    for (int k = 0; k < count;) {
        held_t *h = &ring[(head + k) % RING];
        if (h->release_us <= now) {
            send_to(out, to_ch, h->data, h->len);
            forwarded++;
            ring[(head + k) % RING] = ring[head]; /* remove: move the head entry into its slot */
            head = (head + 1) % RING;
            count--;
        } else {
            if (h->release_us - now < wait) wait = h->release_us - now;
            k++;
        }
    }
    return wait;
}

/* --- the hub: --hub URL1,URL2,... ------------------------------------------------------------ */
static hub_t hub;
static lcm_t *hub_lcm[HUB_MAX_BUSES];
static char hub_url[HUB_MAX_BUSES][BUS_URL_LEN];
static int hub_index[HUB_MAX_BUSES];

/* A and B name one bus: the same URL but for its options (udpm://ADDR:PORT?ttl=0). */
static bool same_bus(const char *a, const char *b)
{
    size_t la = strcspn(a, "?"), lb = strcspn(b, "?");
    return la == lb && !memcmp(a, b, la);
}

/* --hub's list into hub_url: how many, or -1 with ERR naming the URL at fault. */
static int hub_split(const char *list, char err[ERR_LEN])
{
    int n = 0;
    for (const char *p = list;;) {
        const char *end = strchr(p, ',');
        size_t len = end ? (size_t)(end - p) : strlen(p);
        if (!len) return err_set(err, "--hub %s: an empty URL (URL1,URL2,...)", list);
        if (n == HUB_MAX_BUSES) return err_set(err, "--hub %s: more than %d buses", list, HUB_MAX_BUSES);
        if (len >= BUS_URL_LEN) return err_set(err, "--hub: %.40s...: longer than %d characters", p, BUS_URL_LEN - 1);
        memcpy(hub_url[n], p, len);
        hub_url[n][len] = 0;
        if (!strncmp(hub_url[n], "udp://", 6))
            return err_set(err, "--hub %s: a hub joins LCM buses (udp:// is for --from or --to)", hub_url[n]);
        for (int k = 0; k < n; k++)
            if (same_bus(hub_url[k], hub_url[n]))
                return err_set(err, "--hub: %s and %s are one bus (a hub joins different ones)", hub_url[k],
                               hub_url[n]);
        n++;
        if (!end) break;
        p = end + 1;
    }
    if (n < 2) return err_set(err, "--hub %s: a hub joins two buses or more (URL1,URL2,...)", list);
    return n;
}

static bool hub_options_valid(const options_t *o)
{
    const char *why = NULL;
    if (!o->hub) why = "--channels is --hub's";
    else if (o->from || o->to || o->from_ch || o->to_ch)
        why = "--hub takes no --from, --to, --from-channel, --to-channel";
    else if (cut_from_us >= 0 || cut_to_us >= 0) why = "--cut-from and --cut-to are the one-channel relay's";
    else if (loss < 0 || loss > 1 || delay_us < 0 || jitter_us < 0 || jitter_us > delay_us)
        why = "need 0 <= loss <= 1; 0 <= jitter <= delay";
    if (why) fprintf(stderr, "rig-relay: %s\n", why);
    return !why;
}

static void on_hub_message(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    hub_heard(&hub, *(const int *)user, channel, rbuf->data, rbuf->data_size, tick_monotonic_us() - start_us);
}

static int hub_publish(void *user, int bus, const char *channel, const void *data, uint32_t len, int64_t release_us)
{
    return lcm_publish(hub_lcm[bus], channel, data, len) ? -1 : 0;
}

static int hub_main(const options_t *o)
{
    char err[ERR_LEN];
    int n = hub_split(o->hub, err), status = 0;
    if (n < 0) {
        fprintf(stderr, "rig-relay: %s\n", err);
        return 2;
    }
    if (sodium_init() < 0) {
        fprintf(stderr, "rig-relay: libsodium failed to initialise\n");
        return 1;
    }
    hub_init(&hub, n, delay_us, jitter_us, loss, rng, NULL);
    const char *regex = o->channels ? o->channels : ".*";
    for (int i = 0; i < n && !status; i++) {
        lcm_subscription_t *sub;
        hub_index[i] = i;
        if (!(hub_lcm[i] = bus_open(hub_url[i], err))) {
            fprintf(stderr, "rig-relay: --hub %s\n", err);
            status = 1;
        } else if (!(sub = lcm_subscribe(hub_lcm[i], regex, on_hub_message, &hub_index[i]))) {
            fprintf(stderr, "rig-relay: --channels %s: LCM refused it (not a regular expression?)\n", regex);
            status = 2;
        } else {
            /* a burst waits in LCM's queue (its default of 30 drops the rest), not longer than the hub can hold */
            lcm_subscription_set_queue_capacity(sub, HUB_SLOTS);
        }
    }
    struct pollfd pfd[HUB_MAX_BUSES];
    for (int i = 0; i < n && !status; i++) pfd[i] = (struct pollfd){ lcm_get_fileno(hub_lcm[i]), POLLIN, 0 };
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    start_us = tick_monotonic_us();
    bool start_failed = status != 0;
    if (!status) fprintf(stderr, "rig-relay: ready, a hub of %d buses (channels %s): %s\n", n, regex, o->hub);
    int64_t end_us = o->duration > 0 ? (int64_t)(o->duration * 1e6) : INT64_MAX, swept_us = 0;
    while (!stop && !status) {
        int64_t now = tick_monotonic_us() - start_us;
        if (now >= end_us) break;
        int64_t wait = hub_release(&hub, now, hub_publish, NULL);
        if (now - swept_us >= 1000000) hub_expire(&hub, now, HUB_ECHO_TIMEOUT_US), swept_us = now;
        if (wait < 0 || wait > 100000) wait = 100000;
        if (wait > end_us - now) wait = end_us - now;
        struct timespec ts = { wait / 1000000, (wait % 1000000) * 1000 };
        int ready = ppoll(pfd, (nfds_t)n, &ts, NULL);
        if (ready < 0 && errno != EINTR) {
            fprintf(stderr, "rig-relay: poll: %s\n", strerror(errno));
            status = 1;
        }
        for (int i = 0; i < n && ready > 0; i++)
            if ((pfd[i].revents & POLLIN) && lcm_handle(hub_lcm[i])) {
                fprintf(stderr, "rig-relay: --hub %s: LCM failed to receive\n", hub_url[i]);
                status = 1;
            }
    }
    for (int i = 0; i < n; i++) {
        const hub_counts_t *c = &hub.count[i];
        char more[160] = "";
        size_t at = 0;
        if (c->missing) at += (size_t)snprintf(more + at, sizeof more - at, ", %ld never heard back", c->missing);
        if (c->too_long && at < sizeof more)
            at += (size_t)snprintf(more + at, sizeof more - at, ", %ld too long to carry", c->too_long);
        if (c->failed && at < sizeof more) snprintf(more + at, sizeof more - at, ", %ld failed to publish", c->failed);
        if (!start_failed)
            fprintf(stderr,
                    "rig-relay: bus %d %s: %ld heard, %ld forwarded to it, %ld lost, %ld echoes suppressed, %ld "
                    "overflowed%s\n",
                    i + 1, hub_url[i], c->heard, c->forwarded, c->lost, c->echoes, c->overflowed, more);
        if (hub_lcm[i]) lcm_destroy(hub_lcm[i]);
    }
    if (hub.heap_len) fprintf(stderr, "rig-relay: %d held at the end, not published\n", hub.heap_len);
    return status;
}

int main(int argc, char **argv)
{
    options_t o = { .duration = 0 };
    int status;
    if (!take_options(argc, argv, &o, &status)) return status;
    if (o.hub) return hub_main(&o);
    char err[ERR_LEN];
    end_t in, out;
    if (open_end(&in, o.from, true, err)) {
        fprintf(stderr, "rig-relay: --from %s\n", err);
        return 1;
    }
    if (!strcmp(o.from, o.to) && in.lcm) out = in; /* two channels of one bus */
    else if (open_end(&out, o.to, false, err)) {
        fprintf(stderr, "rig-relay: --to %s\n", err);
        return 1;
    }
    if (in.lcm) lcm_subscribe(in.lcm, o.from_ch, on_message, NULL);
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    start_us = tick_monotonic_us();
    fprintf(stderr, "rig-relay: ready, %s -> %s\n", o.from_ch, o.to_ch);
    while (!stop && (o.duration <= 0 || tick_monotonic_us() - start_us < (int64_t)(o.duration * 1e6)))
        receive(&in, o.from_ch, release_due(&out, o.to_ch, tick_monotonic_us() - start_us));
    fprintf(stderr, "rig-relay: %ld forwarded, %ld lost, %ld cut, %ld overflowed%s\n", forwarded, lost, cut, overflow,
            foreign ? ", some datagrams for other channels ignored" : "");
    if (out.lcm && out.lcm != in.lcm) lcm_destroy(out.lcm);
    if (in.lcm) lcm_destroy(in.lcm);
    if (in.fd >= 0) close(in.fd);
    if (out.fd >= 0) close(out.fd);
    return 0;
}
#endif /* RELAY_HUB_CORE_ONLY */
