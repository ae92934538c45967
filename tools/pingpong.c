/* rig-pingpong - raw LCM round-trip baseline, no rig logic: what the bus alone costs.
 *
 *   rig-pingpong --echo [--lcm-url URL] [--channel NAME] [--idle-s S] [--rt]
 *   rig-pingpong --count N --size BYTES [--period-us P] [--lcm-url URL] [--channel NAME] [--rt] [--json FILE]
 *
 * The echo republishes every message on PING_<NAME> unchanged on PONG_<NAME>. The pinger sends
 * N raw messages (the first 8 bytes are the sequence number, big-endian), one at a time, and
 * times each until its pong comes back, on CLOCK_MONOTONIC. A pong that does not come back
 * within 1 s counts as lost and the run goes on.
 *
 * Back to back (the default), each ping leaves as soon as the last pong is in: both ends stay
 * hot. With --period-us P each ping leaves at an absolute deadline P apart (clock_nanosleep
 * TIMER_ABSTIME on CLOCK_MONOTONIC, as the plant's tick), so both ends sleep between round
 * trips and wake cold, as every hop of the rig does: the fair floor for the rig's 1 kHz path.
 * A deadline already a whole period past when the last round trip ends is skipped and counted
 * as missed, as the plant counts its ticks.
 *
 * Example (two shells, or & the first):
 *   rig-pingpong --echo --lcm-url 'udpm://239.255.76.67:7791?ttl=0' &
 *   rig-pingpong --count 20000 --size 200 --lcm-url 'udpm://239.255.76.67:7791?ttl=0'
 */
#include <errno.h>
#include <getopt.h>
#include <signal.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lcm/lcm.h>

#include "core/bus.h"
#include "core/tick.h"
#include "core/timing.h"

#define PROG "rig-pingpong"
#define DEFAULT_CHANNEL "RIG"
#define RT_PRIORITY 80          /* the same as the cyclictest baseline in make bench */
#define PONG_TIMEOUT_US 1000000 /* per round trip; longer counts as lost */
#define WARMUP_US 5000000       /* the echo must answer within this */
#define WARMUP_TRIPS 100        /* untimed round trips: page in caches, sockets, threads */
#define MAX_LOST_IN_ROW 5       /* then the echo is gone: stop rather than wait 1 s per ping */
#define MAX_SIZE (1 << 20)
#define SEQ_BYTES 8
#define MAX_PERIOD_US 1000000 /* the pong timeout: a longer period measures nothing more */

static volatile sig_atomic_t stop;
static void on_signal(int sig)
{
    (void)sig;
    stop = 1;
}

static void usage(FILE *out)
{
    fprintf(
        out,
        "usage: " PROG " --echo [--lcm-url URL] [--channel NAME] [--idle-s S] [--rt]\n"
        "       " PROG " --count N --size BYTES [--period-us P] [--lcm-url URL] [--channel NAME] [--rt]\n"
        "                   [--json FILE]\n"
        "Raw LCM ping-pong baseline: the round-trip time of the bus alone.\n"
        "  --echo          republish every message on PING_NAME unchanged on PONG_NAME\n"
        "  --idle-s S      echo: exit after S seconds without a ping (default 30)\n"
        "  --count N       send N pings, one at a time, each waiting up to 1 s for its pong\n"
        "  --size BYTES    ping size, %d..%d (the first 8 bytes are the sequence number)\n"
        "  --period-us P   send each ping at an absolute deadline P us apart, 1..%d (default: back\n"
        "                  to back); deadlines passed by a whole period are skipped and counted as missed\n"
        "  --channel NAME  channels PING_NAME and PONG_NAME (default " DEFAULT_CHANNEL ")\n"
        "  --lcm-url URL   LCM URL (default $LCM_DEFAULT_URL, else " BUS_DEFAULT_URL ")\n"
        "  --rt            SCHED_FIFO priority %d and mlockall (warns and goes on if refused)\n"
        "  --json FILE     also write {\"count\",\"p50\",\"p99\",\"p999\",\"max\",\"mean\",\"lost\"} (us) to FILE;\n"
        "                  paced, also \"period_us\", \"missed\" and the send \"lateness\"\n"
        "  --help          this text\n",
        SEQ_BYTES, MAX_SIZE, MAX_PERIOD_US, RT_PRIORITY);
}

static void bad_usage(const char *msg, const char *arg)
{
    fprintf(stderr, PROG ": %s%s%s\n", msg, arg ? ": " : "", arg ? arg : "");
    usage(stderr);
    exit(2);
}

static long long parse_int(const char *s, const char *opt, long long lo, long long hi)
{
    char *end;
    errno = 0;
    long long v = strtoll(s, &end, 10);
    if (errno || end == s || *end || v < lo || v > hi) {
        char msg[ERR_LEN];
        snprintf(msg, sizeof msg, "%s wants an integer in %lld..%lld", opt, lo, hi);
        bad_usage(msg, s);
    }
    return v;
}

static void put_seq(uint8_t *p, uint64_t seq)
{
    for (int i = 0; i < SEQ_BYTES; i++) p[i] = (uint8_t)(seq >> (56 - 8 * i));
}

static uint64_t get_seq(const uint8_t *p)
{
    uint64_t seq = 0;
    for (int i = 0; i < SEQ_BYTES; i++) seq = (seq << 8) | p[i];
    return seq;
}

static lcm_t *open_bus(const char *url)
{
    char err[ERR_LEN];
    lcm_t *lcm = bus_open(url, err);
    if (!lcm) {
        fprintf(stderr, PROG ": %s\n", err);
        exit(1);
    }
    return lcm;
}

static lcm_subscription_t *subscribe(lcm_t *lcm, const char *channel, lcm_msg_handler_t fn, void *user)
{
    lcm_subscription_t *sub = lcm_subscribe(lcm, channel, fn, user);
    if (!sub) {
        fprintf(stderr, PROG ": cannot subscribe to %s\n", channel);
        exit(1);
    }
    /* Only the newest message matters; LCM's default queue of 30 would hide backlog as latency. */
    lcm_subscription_set_queue_capacity(sub, 1);
    return sub;
}

static void catch_signals(void)
{
    /* No SA_RESTART: a signal must break the wait in bus_handle at once. */
    struct sigaction sa = { .sa_handler = on_signal };
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

/* Call before lcm_create: LCM's receive thread inherits the scheduling policy of its creator. */
static void request_realtime(bool rt)
{
    char err[ERR_LEN];
    if (rt && tick_request_realtime(RT_PRIORITY, err) != 0) fprintf(stderr, PROG ": warning: %s\n", err);
}

/* --- echo ------------------------------------------------------------------------------------ */

typedef struct {
    lcm_t *lcm;
    const char *pong;
    int64_t last_us; /* monotonic time of the last ping, for the idle exit */
    int64_t echoed;
} echo_t;

static void on_ping(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)channel;
    echo_t *e = user;
    e->last_us = tick_monotonic_us();
    if (lcm_publish(e->lcm, e->pong, rbuf->data, rbuf->data_size) == 0) e->echoed++;
}

static int run_echo(const char *url, const char *ping, const char *pong, int64_t idle_s, bool rt)
{
    request_realtime(rt);
    lcm_t *lcm = open_bus(url);
    echo_t e = { .lcm = lcm, .pong = pong, .last_us = tick_monotonic_us() };
    lcm_subscription_t *sub = subscribe(lcm, ping, on_ping, &e);
    fprintf(stderr, PROG ": echoing %s -> %s on %s (exits after %lld s idle)\n", ping, pong, url, (long long)idle_s);

    int rc = 0;
    while (!stop) {
        if (bus_handle(lcm, 200000) < 0) {
            fprintf(stderr, PROG ": LCM receive failed on %s\n", url);
            rc = 1;
            break;
        }
        if (tick_monotonic_us() - e.last_us > idle_s * 1000000) {
            fprintf(stderr, PROG ": no ping for %lld s, exiting\n", (long long)idle_s);
            break;
        }
    }
    fprintf(stderr, PROG ": echoed %lld messages\n", (long long)e.echoed);
    lcm_unsubscribe(lcm, sub);
    lcm_destroy(lcm);
    return rc;
}

/* --- pinger ---------------------------------------------------------------------------------- */

typedef struct {
    uint64_t want;   /* sequence of the ping in flight */
    bool got;        /* its pong has arrived */
    int64_t recv_us; /* monotonic time it arrived */
    int64_t strays;  /* pongs of another sequence (late answers to lost pings) */
} pinger_t;

static void on_pong(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    int64_t now = tick_monotonic_us(); /* first thing: the handler's own cost is not RTT */
    (void)channel;
    pinger_t *p = user;
    if (rbuf->data_size >= SEQ_BYTES && get_seq(rbuf->data) == p->want) {
        p->got = true;
        p->recv_us = now;
    } else {
        p->strays++;
    }
}

/* Publishes BUF with sequence SEQ and waits up to TIMEOUT_US for its pong.
 * Returns the RTT in us, -1 if lost, -2 on an LCM error. Allocates nothing. */
static int64_t round_trip(lcm_t *lcm, const char *ping, pinger_t *p, uint8_t *buf, int size, uint64_t seq,
                          int64_t timeout_us)
{
    put_seq(buf, seq);
    p->want = seq;
    p->got = false;
    int64_t sent = tick_monotonic_us();
    if (lcm_publish(lcm, ping, buf, size) != 0) return -2;
    int64_t deadline = sent + timeout_us;
    while (!p->got && !stop) {
        int64_t left = deadline - tick_monotonic_us();
        if (left <= 0) return -1;
        if (bus_handle(lcm, left) < 0) return -2;
    }
    return p->got ? p->recv_us - sent : -1;
}

/* What a paced run adds to a back-to-back one: its period, the deadlines it missed, and how late
 * the pinger itself woke for each ping (its own floor, as cyclictest's). */
typedef struct {
    int64_t period_us; /* 0: back to back */
    int64_t missed;
    timing_summary_t lateness;
} pacing_t;

static int write_json(const char *path, const timing_summary_t *s, int64_t sent, int64_t lost, int size,
                      const pacing_t *pace)
{
    FILE *f = fopen(path, "w");
    if (!f) {
        fprintf(stderr, PROG ": cannot write %s: %s\n", path, strerror(errno));
        return -1;
    }
    fprintf(f,
            "{\"count\": %lld, \"p50\": %lld, \"p99\": %lld, \"p999\": %lld, \"max\": %lld, \"mean\": %.1f, "
            "\"lost\": %lld, \"sent\": %lld, \"size\": %d, ",
            (long long)s->count, (long long)s->p50, (long long)s->p99, (long long)s->p999, (long long)s->max, s->mean,
            (long long)lost, (long long)sent, size);
    if (pace->period_us > 0) {
        const timing_summary_t *l = &pace->lateness;
        fprintf(f,
                "\"period_us\": %lld, \"missed\": %lld, \"lateness\": {\"count\": %lld, \"p50\": %lld, "
                "\"p99\": %lld, \"p999\": %lld, \"max\": %lld}, ",
                (long long)pace->period_us, (long long)pace->missed, (long long)l->count, (long long)l->p50,
                (long long)l->p99, (long long)l->p999, (long long)l->max);
    }
    fprintf(f, "\"unit\": \"us\"}\n");
    if (fclose(f) != 0) {
        fprintf(stderr, PROG ": cannot write %s: %s\n", path, strerror(errno));
        return -1;
    }
    return 0;
}

static timing_hist_t hist, send_lateness; /* ~12 kB each: static rather than on the stack */

static int run_ping(const char *url, const char *ping, const char *pong, long long count, int size, int64_t period_us,
                    bool rt, const char *json)
{
    request_realtime(rt);
    uint8_t *buf = malloc(size);
    if (!buf) {
        fprintf(stderr, PROG ": out of memory for a %d-byte message\n", size);
        return 1;
    }
    for (int i = 0; i < size; i++) buf[i] = (uint8_t)i; /* any payload; not checked */

    lcm_t *lcm = open_bus(url);
    pinger_t p = { 0 };
    lcm_subscription_t *sub = subscribe(lcm, pong, on_pong, &p);
    uint64_t seq = 0;
    int rc = 0;

    /* Warm-up: the echo may still be starting, so ping every 100 ms until one comes back. */
    int64_t give_up = tick_monotonic_us() + WARMUP_US;
    int64_t r = -1;
    while (!stop && r == -1 && tick_monotonic_us() < give_up) r = round_trip(lcm, ping, &p, buf, size, seq++, 100000);
    if (r == -2) goto lcm_error;
    if (r < 0 && !stop) {
        fprintf(stderr,
                PROG ": no pong on %s within %d s of pinging %s on %s: is '" PROG
                     " --echo --lcm-url \"%s\" --channel %s' running? If it is, multicast is not "
                     "looped back: 'ip route add 239.0.0.0/8 dev lo'\n",
                pong, WARMUP_US / 1000000, ping, url, url, ping + 5);
        rc = 1;
        goto out;
    }
    for (int i = 0; i < WARMUP_TRIPS && !stop; i++)
        if (round_trip(lcm, ping, &p, buf, size, seq++, PONG_TIMEOUT_US) == -2) goto lcm_error;

    timing_init(&hist);
    timing_init(&send_lateness);
    pacing_t pace = { .period_us = period_us };
    tick_t tick;
    if (period_us > 0) tick_init(&tick, period_us, tick_monotonic_us());
    int64_t sent = 0, lost = 0, in_row = 0;
    for (long long i = 0; i < count && !stop && in_row < MAX_LOST_IN_ROW; i++) {
        if (period_us > 0) timing_add(&send_lateness, tick_wait(&tick, &pace.missed));
        r = round_trip(lcm, ping, &p, buf, size, seq++, PONG_TIMEOUT_US);
        if (r == -2) goto lcm_error;
        if (stop) break; /* an interrupted wait is not a loss */
        sent++;
        if (r < 0) {
            lost++;
            in_row++;
        } else {
            timing_add(&hist, r);
            in_row = 0;
        }
    }

    timing_summary_t s = timing_summary(&hist);
    printf("pingpong: %lld round trips, RTT p50 %lld us p99 %lld us p99.9 %lld us max %lld us, "
           "lost %lld",
           (long long)s.count, (long long)s.p50, (long long)s.p99, (long long)s.p999, (long long)s.max,
           (long long)lost);
    if (period_us > 0) {
        pace.lateness = timing_summary(&send_lateness);
        printf("; paced every %lld us: missed %lld deadlines, send lateness p50 %lld us p99 %lld us",
               (long long)period_us, (long long)pace.missed, (long long)pace.lateness.p50,
               (long long)pace.lateness.p99);
    }
    printf("\n");
    fflush(stdout);
    if (json && write_json(json, &s, sent, lost, size, &pace) != 0) rc = 1;
    if (stop) {
        fprintf(stderr, PROG ": interrupted after %lld of %lld pings\n", (long long)sent, count);
        rc = 1;
    } else if (in_row >= MAX_LOST_IN_ROW) {
        fprintf(stderr,
                PROG ": %d pongs in a row lost after %lld of %lld pings: the echo on %s "
                     "stopped answering\n",
                MAX_LOST_IN_ROW, (long long)sent, count, url);
        rc = 1;
    }
    goto out;

lcm_error:
    fprintf(stderr, PROG ": LCM publish/receive failed on %s\n", url);
    rc = 1;
out:
    lcm_unsubscribe(lcm, sub);
    lcm_destroy(lcm);
    free(buf);
    return rc;
}

int main(int argc, char **argv)
{
    enum { OPT_ECHO = 1, OPT_COUNT, OPT_SIZE, OPT_PERIOD, OPT_URL, OPT_CHANNEL, OPT_IDLE, OPT_RT, OPT_JSON, OPT_HELP };
    static const struct option opts[] = {
        { "echo", no_argument, NULL, OPT_ECHO },
        { "count", required_argument, NULL, OPT_COUNT },
        { "size", required_argument, NULL, OPT_SIZE },
        { "period-us", required_argument, NULL, OPT_PERIOD },
        { "lcm-url", required_argument, NULL, OPT_URL },
        { "channel", required_argument, NULL, OPT_CHANNEL },
        { "idle-s", required_argument, NULL, OPT_IDLE },
        { "rt", no_argument, NULL, OPT_RT },
        { "json", required_argument, NULL, OPT_JSON },
        { "help", no_argument, NULL, OPT_HELP },
        { NULL, 0, NULL, 0 },
    };
    bool echo = false, rt = false;
    long long count = -1, size = -1, idle_s = 30, period_us = 0;
    const char *url = NULL, *name = DEFAULT_CHANNEL, *json = NULL;

    opterr = 0; /* our own message, then the usage */
    int c;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (c) {
        case OPT_ECHO: echo = true; break;
        case OPT_COUNT: count = parse_int(optarg, "--count", 1, 1000000000LL); break;
        case OPT_SIZE: size = parse_int(optarg, "--size", SEQ_BYTES, MAX_SIZE); break;
        case OPT_PERIOD: period_us = parse_int(optarg, "--period-us", 1, MAX_PERIOD_US); break;
        case OPT_URL: url = optarg; break;
        case OPT_CHANNEL: name = optarg; break;
        case OPT_IDLE: idle_s = parse_int(optarg, "--idle-s", 1, 86400); break;
        case OPT_RT: rt = true; break;
        case OPT_JSON: json = optarg; break;
        case OPT_HELP: usage(stdout); return 0;
        default: bad_usage(optopt ? "option needs a value" : "unknown option", argv[optind - 1]);
        }
    }
    if (optind < argc) bad_usage("unexpected argument", argv[optind]);
    if (echo && (count >= 0 || size >= 0 || json)) bad_usage("--echo takes no --count, --size or --json", NULL);
    if (echo && period_us > 0) bad_usage("--echo takes no --period-us", NULL);
    if (!echo && (count < 0 || size < 0)) bad_usage("need --echo, or --count N and --size BYTES", NULL);
    if (!*name || strlen(name) > BUS_CHANNEL_LEN - 6) bad_usage("bad --channel", name);

    char ping[BUS_CHANNEL_LEN], pong[BUS_CHANNEL_LEN];
    snprintf(ping, sizeof ping, "PING_%s", name);
    snprintf(pong, sizeof pong, "PONG_%s", name);
    url = bus_url(url);
    catch_signals();

    if (echo) return run_echo(url, ping, pong, idle_s, rt);
    return run_ping(url, ping, pong, count, (int)size, period_us, rt, json);
}
