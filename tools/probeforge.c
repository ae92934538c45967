/* rig-probeforge: attacks an authenticated tele-echography link, to test that nothing but the
 * expert's signed, fresh stream moves the arm (controller/probe_intake.h). It listens to
 * RIG_PROBE_TARGET and keeps what the genuine teleop sends; once that stream has been quiet for
 * --quiet-ms, it sends COUNT attacks at RATE on the same channel, in turn:
 *   unsigned        a fresh, new target (3 deg from the arm's orientation, engage set);
 *   random code     the same with random bytes as its code;
 *   other key       the same signed with a key of its own;
 *   altered         a captured genuine message with one field changed after signing;
 *   replayed        a captured genuine message sent again as it was.
 *   rig-probeforge --lcm-url URL [--prefix P] [--count N] [--rate HZ] [--quiet-ms MS]
 * Prints how many of each it sent. Exit 1 when no genuine message was heard. */
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "core/bus.h"
#include "core/link_auth.h"
#include "core/msg.h"
#include "sim/probe_geometry.h"
#include "rig_probe_target_t.h"
#include "core/tick.h"
#include "forge_random.h"

#define CAPTURE 1024
#define KINDS 5

static rig_probe_target_t captured[CAPTURE];
static int num_captured;
static int64_t last_heard_us, state_utime = -1, max_seq = -1;
static double psi, theta, phi;

static void on_target(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    rig_probe_target_t m;
    if (msg_probe_target_decode(&m, rbuf->data, seal_strip(rbuf->data, (int)rbuf->data_size)) || link_unsigned(&m))
        return;
    if (*(int *)user) return; /* attacking: our own messages come back */
    if (num_captured < CAPTURE) captured[num_captured++] = m;
    if (m.seq > max_seq) max_seq = m.seq;
    last_heard_us = tick_monotonic_us();
}

static void on_state(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    msg_state_t s;
    if (msg_state_decode(&s, rbuf->data, seal_strip(rbuf->data, (int)rbuf->data_size)) || s.num_aux < 3) return;
    state_utime = s.utime;
    psi = s.aux[0], theta = s.aux[1], phi = s.aux[2];
}

static uint64_t rng = 0x2545f4914f6cdd1dull;
static uint64_t next_random(void) { return forge_random(&rng); }

typedef struct {
    const char *url, *prefix;
    long count;
    double rate, quiet_ms;
} options_t;

/* The command line into O: 0, or the exit status 2 after a message. */
static int take_options(int argc, char **argv, options_t *o)
{
    static const struct option opts[] = { { "lcm-url", 1, 0, 'u' }, { "prefix", 1, 0, 'p' },   { "count", 1, 0, 'n' },
                                          { "rate", 1, 0, 'r' },    { "quiet-ms", 1, 0, 'q' }, { 0, 0, 0, 0 } };
    for (int c; (c = getopt_long(argc, argv, "", opts, NULL)) != -1;) {
        switch (c) {
        case 'u': o->url = optarg; break;
        case 'p': o->prefix = optarg; break;
        case 'n': o->count = atol(optarg); break;
        case 'r': o->rate = atof(optarg); break;
        case 'q': o->quiet_ms = atof(optarg); break;
        default:
            fprintf(stderr,
                    "usage: rig-probeforge --lcm-url URL [--prefix P] [--count N] [--rate HZ] [--quiet-ms MS]\n");
            return 2;
        }
    }
    if (o->count < 1 || !(o->rate > 0)) {
        fprintf(stderr, "rig-probeforge: --count and --rate must be positive\n");
        return 2;
    }
    return 0;
}

/* Attack K, of kind K % KINDS (OTHER: the key of its own). */
static rig_probe_target_t forge(long k, const link_key_t *other)
{
    int kind = (int)(k % KINDS);
    rig_probe_target_t m;
    if (kind < 3) { /* a plausible new target: 3 deg off the arm, fresh, engage */
        m = (rig_probe_target_t){ .utime = state_utime + 10000,
                                  .seq = max_seq + 1 + k,
                                  .psi = psi + 0.0524,
                                  .theta = theta,
                                  .phi = phi,
                                  .contact_force = 1.0,
                                  .engage = 1 };
        if (kind == 1)
            for (size_t i = 0; i < sizeof m.mac; i++) m.mac[i] = (int8_t)(next_random() | 1);
        if (kind == 2) link_sign(other, &m);
    } else {
        m = captured[next_random() % (uint64_t)num_captured];
        if (kind == 3) {
            switch (k / KINDS % 5) {
            case 0: m.utime = state_utime + 10000; break;
            case 1: m.seq = max_seq + 1 + k; break;
            case 2: m.psi += 0.0524; break;
            case 3: m.contact_force += 1; break;
            default: m.engage = !m.engage;
            }
        }
    }
    return m;
}

/* O's COUNT attacks at its RATE on CH_TARGET; SENT counts those published, by kind. */
static void attack(lcm_t *lcm, const char *ch_target, const options_t *o, long sent[KINDS])
{
    link_key_t other;
    for (int i = 0; i < LINK_KEY_BYTES; i++) other.key[i] = (unsigned char)next_random();
    uint8_t buf[512];
    int64_t period_us = (int64_t)(1e6 / o->rate), next = tick_monotonic_us();
    for (long k = 0; k < o->count; k++) {
        rig_probe_target_t m = forge(k, &other);
        int n = rig_probe_target_t_encode(buf, 0, sizeof buf, &m);
        if (n > 0 && lcm_publish(lcm, ch_target, buf, n) == 0) sent[k % KINDS]++;
        next += period_us;
        for (int64_t wait; (wait = next - tick_monotonic_us()) > 0;) bus_handle(lcm, wait);
    }
}

int main(int argc, char **argv)
{
    options_t o = { .url = NULL, .prefix = "", .count = 10000, .rate = 2000, .quiet_ms = 300 };
    int rc = take_options(argc, argv, &o);
    if (rc) return rc;
    char err[ERR_LEN], ch_target[BUS_CHANNEL_LEN], ch_state[BUS_CHANNEL_LEN];
    lcm_t *lcm = bus_open(bus_url(o.url), err);
    if (!lcm) {
        fprintf(stderr, "rig-probeforge: %s\n", err);
        return 1;
    }
    int attacking = 0;
    lcm_subscribe(lcm, bus_channel(ch_target, o.prefix, "RIG_PROBE_TARGET"), on_target, &attacking);
    lcm_subscription_set_queue_capacity(
        lcm_subscribe(lcm, bus_channel(ch_state, o.prefix, "RIG_STATE"), on_state, NULL), 1);

    /* wait for the genuine stream, then for its end */
    while (!num_captured || tick_monotonic_us() - last_heard_us < (int64_t)(o.quiet_ms * 1e3) || state_utime < 0)
        if (bus_handle(lcm, 100000) < 0) return 1;
    attacking = 1;

    long sent[KINDS] = { 0 };
    static const char *const names[KINDS] = { "unsigned", "random code", "other key", "altered", "replayed" };
    attack(lcm, ch_target, &o, sent);
    printf("rig-probeforge: captured %d genuine; sent", num_captured);
    long total = 0;
    for (int i = 0; i < KINDS; i++) {
        printf(" %s %ld,", names[i], sent[i]);
        total += sent[i];
    }
    printf(" total %ld\n", total);
    lcm_destroy(lcm);
    return 0;
}
