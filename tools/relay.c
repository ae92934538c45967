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
 * Times are from the relay's start. Counts forwarded, dropped and cut messages on exit. */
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
} options_t;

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
                "[--delay-ms D] [--jitter-ms J] [--loss P] [--cut-from S --cut-to S] [--seed N] [--duration S]\n");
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
        else {
            fprintf(stderr, "rig-relay: unknown option %s\n", a);
            return false;
        }
        i++;
    }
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

int main(int argc, char **argv)
{
    options_t o = { .duration = 0 };
    int status;
    if (!take_options(argc, argv, &o, &status)) return status;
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
