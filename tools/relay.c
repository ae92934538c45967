/* rig-relay: carries one channel between two LCM buses (or two channels of one), as a link
 * between the expert's site and the patient's would, with the delay, jitter and loss a test
 * wants to inject, and an optional cut (no message through) over a time window.
 *   rig-relay --from URL --from-channel CH --to URL --to-channel CH [--delay-ms D]
 *             [--jitter-ms J] [--loss P] [--cut-from S --cut-to S] [--seed N] [--duration S]
 * Times are from the relay's start. Counts forwarded, dropped and cut messages on exit. */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "bus.h"
#include "tick.h"

#define RING 4096
#define MAX_MSG 4096

typedef struct { int64_t release_us; int len; uint8_t data[MAX_MSG]; } held_t;

static held_t ring[RING];
static int head, count;
static int64_t start_us, delay_us, jitter_us, cut_from_us = -1, cut_to_us = -1;
static double loss;
static long forwarded, lost, cut, overflow;
static uint64_t rng = 0x9e3779b97f4a7c15ull;
static volatile sig_atomic_t stop;

static double uniform01(void)
{
    rng ^= rng >> 12; rng ^= rng << 25; rng ^= rng >> 27;
    return (double)((rng * 2685821657736338717ull) >> 11) / 9007199254740992.0;
}

static void on_message(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    int64_t now = tick_monotonic_us() - start_us;
    if (now >= cut_from_us && now < cut_to_us) { cut++; return; }
    if (uniform01() < loss) { lost++; return; }
    if (count == RING || rbuf->data_size > MAX_MSG) { overflow++; return; }
    held_t *h = &ring[(head + count++) % RING];
    h->release_us = now + delay_us + (int64_t)((2 * uniform01() - 1) * (double)jitter_us);
    h->len = (int)rbuf->data_size;
    memcpy(h->data, rbuf->data, rbuf->data_size);
}

static void on_signal(int sig) { stop = 1; }

int main(int argc, char **argv)
{
    const char *from = NULL, *to = NULL, *from_ch = NULL, *to_ch = NULL;
    double duration = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--help")) { printf("usage: rig-relay --from URL --from-channel CH --to URL --to-channel CH "
                                            "[--delay-ms D] [--jitter-ms J] [--loss P] [--cut-from S --cut-to S] [--seed N] [--duration S]\n"); return 0; }
        if (!v) { fprintf(stderr, "rig-relay: %s needs a value\n", a); return 2; }
        if (!strcmp(a, "--from")) from = v;
        else if (!strcmp(a, "--to")) to = v;
        else if (!strcmp(a, "--from-channel")) from_ch = v;
        else if (!strcmp(a, "--to-channel")) to_ch = v;
        else if (!strcmp(a, "--delay-ms")) delay_us = (int64_t)(atof(v) * 1000);
        else if (!strcmp(a, "--jitter-ms")) jitter_us = (int64_t)(atof(v) * 1000);
        else if (!strcmp(a, "--loss")) loss = atof(v);
        else if (!strcmp(a, "--cut-from")) cut_from_us = (int64_t)(atof(v) * 1e6);
        else if (!strcmp(a, "--cut-to")) cut_to_us = (int64_t)(atof(v) * 1e6);
        else if (!strcmp(a, "--seed")) rng = strtoull(v, NULL, 0) | 1;
        else if (!strcmp(a, "--duration")) duration = atof(v);
        else { fprintf(stderr, "rig-relay: unknown option %s\n", a); return 2; }
        i++;
    }
    if (!from || !to || !from_ch || !to_ch || loss < 0 || loss > 1 || delay_us < 0 || jitter_us < 0 || jitter_us > delay_us) {
        fprintf(stderr, "rig-relay: need --from, --to, --from-channel, --to-channel; 0 <= loss <= 1; 0 <= jitter <= delay\n");
        return 2;
    }
    char err[512];
    lcm_t *in = bus_open(from, err, sizeof err), *out = in && strcmp(from, to) ? bus_open(to, err, sizeof err) : in;
    if (!in || !out) { fprintf(stderr, "rig-relay: %s\n", err); return 1; }
    lcm_subscribe(in, from_ch, on_message, NULL);
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    start_us = tick_monotonic_us();
    fprintf(stderr, "rig-relay: ready, %s -> %s\n", from_ch, to_ch);
    while (!stop && (duration <= 0 || tick_monotonic_us() - start_us < (int64_t)(duration * 1e6))) {
        int64_t now = tick_monotonic_us() - start_us, wait = 1000;
        /* release whatever is due, in release order (jitter may reorder: as a network can) */
        for (int k = 0; k < count;) {
            held_t *h = &ring[(head + k) % RING];
            if (h->release_us <= now) {
                lcm_publish(out, to_ch, h->data, (unsigned)h->len);
                forwarded++;
                ring[(head + k) % RING] = ring[head];   /* remove: move the head entry into its slot */
                head = (head + 1) % RING;
                count--;
            } else {
                if (h->release_us - now < wait) wait = h->release_us - now;
                k++;
            }
        }
        bus_handle(in, wait);
    }
    fprintf(stderr, "rig-relay: %ld forwarded, %ld lost, %ld cut, %ld overflowed\n", forwarded, lost, cut, overflow);
    if (out != in) lcm_destroy(out);
    lcm_destroy(in);
    return 0;
}
