/* rig-can - candump and cansend for the rig's CAN buses (lib/canopen/co_socket.h): a SocketCAN
 * interface or udpmc://GROUP:PORT, the bus of machines without kernel CAN, where can-utils
 * cannot go. Frames are written and read in candump's log format (candump -L):
 *
 *   rig-can dump BUS [--count N] [--seconds S]   one line per frame: (SECONDS.MICROS) BUS ID#DATA
 *   rig-can send BUS FRAME...                    FRAME as cansend takes it: 123#11223344 (11-bit),
 *                                                12345678#.. (29-bit), 123#R (remote), 20000040#..
 *                                                (an error frame: CAN_ERR_FLAG and its class bits)
 * The stamps are the kernel's, taken when the sender queued the frame (co_socket_stamps). dump
 * ends after N frames, S seconds, or SIGINT/SIGTERM; at the end it says on stderr what it read
 * and what it refused (udpmc datagrams that were no frame). */
#include <errno.h>
#include <inttypes.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "canopen/co_socket.h"

static volatile sig_atomic_t stop;
static void on_signal(int sig) { stop = sig; }

static int usage(void)
{
    fprintf(stderr, "usage: rig-can dump BUS [--count N] [--seconds S]\n"
                    "       rig-can send BUS FRAME...   (FRAME: 123#DEADBEEF, 12345678#00, 123#R)\n"
                    "BUS: a SocketCAN interface (vcan0) or udpmc://GROUP:PORT[?ttl=N]\n");
    return 2;
}

static int hex_digit(char c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

/* cansend's syntax; -1 when TEXT is not a frame */
static int parse_frame(const char *text, struct can_frame *f)
{
    *f = (struct can_frame){ 0 };
    const char *hash = strchr(text, '#');
    size_t id_len = hash ? (size_t)(hash - text) : 0;
    if (id_len != 3 && id_len != 8) return -1;
    uint32_t id = 0;
    for (size_t i = 0; i < id_len; i++) {
        int d = hex_digit(text[i]);
        if (d < 0) return -1;
        id = id << 4 | (uint32_t)d;
    }
    if (id_len == 3 && id > CAN_SFF_MASK) return -1;
    if (id_len == 8 && (id & ~(CAN_ERR_FLAG | CAN_EFF_MASK))) return -1;
    f->can_id = id_len == 3 ? id : id & CAN_ERR_FLAG ? id : id | CAN_EFF_FLAG;
    const char *p = hash + 1;
    if (*p == 'R' && !(f->can_id & CAN_ERR_FLAG)) {
        f->can_id |= CAN_RTR_FLAG;
        if (p[1] && (p[1] < '0' || p[1] > '8' || p[2])) return -1;
        f->len = p[1] ? (uint8_t)(p[1] - '0') : 0;
        return 0;
    }
    while (*p) {
        if (*p == '.') { /* cansend's optional separators */
            p++;
            continue;
        }
        int hi = hex_digit(p[0]), lo = p[0] ? hex_digit(p[1]) : -1;
        if (hi < 0 || lo < 0 || f->len == CAN_MAX_DLEN) return -1;
        f->data[f->len++] = (uint8_t)(hi << 4 | lo);
        p += 2;
    }
    return 0;
}

static void print_frame(const co_socket_t *s, const struct can_frame *f)
{
    int64_t ns = s->stamp_ns;
    if (!ns) {
        struct timespec now;
        clock_gettime(CLOCK_REALTIME, &now);
        ns = (int64_t)now.tv_sec * 1000000000 + now.tv_nsec;
    }
    char id[16];
    if (f->can_id & (CAN_EFF_FLAG | CAN_ERR_FLAG))
        snprintf(id, sizeof id, "%08X", f->can_id & (CAN_ERR_FLAG | CAN_EFF_MASK));
    else snprintf(id, sizeof id, "%03X", f->can_id & CAN_SFF_MASK);
    printf("(%" PRId64 ".%06" PRId64 ") %s %s#", ns / 1000000000, ns % 1000000000 / 1000, s->name, id);
    if (f->can_id & CAN_RTR_FLAG) {
        if (f->len) printf("R%u", f->len);
        else putchar('R');
    } else {
        for (unsigned i = 0; i < f->len; i++) printf("%02X", f->data[i]);
    }
    putchar('\n');
}

static int dump(co_socket_t *s, long count, double seconds)
{
    char err[ERR_LEN];
    if (co_socket_stamps(s, err)) {
        fprintf(stderr, "rig-can: %s\n", err);
        return 1;
    }
    struct timespec t0, now;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    long got = 0;
    int rc = 0;
    while (!stop && (count <= 0 || got < count)) {
        clock_gettime(CLOCK_MONOTONIC, &now);
        double left = seconds > 0 ? seconds - (double)(now.tv_sec - t0.tv_sec) - (now.tv_nsec - t0.tv_nsec) * 1e-9 : 1;
        if (left <= 0) break;
        struct pollfd p = { .fd = s->fd, .events = POLLIN };
        if (poll(&p, 1, left < 0.1 ? (int)(left * 1000) + 1 : 100) < 0 && errno != EINTR) break;
        struct can_frame f;
        int r;
        while ((count <= 0 || got < count) && (r = co_socket_read(s, &f)) == 1) {
            print_frame(s, &f);
            got++;
        }
        if (r < 0) {
            fprintf(stderr, "rig-can: %s: read: %s\n", s->name, strerror(errno));
            rc = 1;
            break;
        }
        fflush(stdout);
    }
    fflush(stdout);
    fprintf(stderr, "rig-can: %s: %ld frames (%u error frames), %u refused%s%s\n", s->name, got, s->error_frames,
            s->refused, s->refused ? ", the last: " : "", s->refused ? s->refused_why : "");
    return rc;
}

static int send_frames(co_socket_t *s, int n, char **text)
{
    struct can_frame f[n];
    for (int i = 0; i < n; i++)
        if (parse_frame(text[i], &f[i])) {
            fprintf(stderr, "rig-can: '%s' is not a frame (123#DEADBEEF, 12345678#00, 123#R)\n", text[i]);
            return 2;
        }
    for (int i = 0; i < n; i++) {
        int r;
        for (int tries = 0; (r = co_socket_write(s, &f[i])) == 0 && tries < 1000; tries++) {
            struct pollfd p = { .fd = s->send_fd, .events = POLLOUT };
            poll(&p, 1, 10); /* the queue is full: wait for room, 10 s at most */
        }
        if (r != 1) {
            fprintf(stderr, "rig-can: %s: send %s: %s\n", s->name, text[i],
                    r ? strerror(errno) : "queue full for 10 s");
            return 1;
        }
    }
    return 0;
}

int main(int argc, char **argv)
{
    if (argc < 3) return usage();
    const char *verb = argv[1];
    long count = 0;
    double seconds = 0;
    if (!strcmp(verb, "dump")) {
        for (int i = 3; i < argc; i++) {
            char *end = NULL;
            if (i + 1 < argc && !strcmp(argv[i], "--count")) count = strtol(argv[++i], &end, 10);
            else if (i + 1 < argc && !strcmp(argv[i], "--seconds")) seconds = strtod(argv[++i], &end);
            if (!end || *end || count < 0 || seconds < 0) {
                fprintf(stderr, "rig-can dump: '%s' (--count N, --seconds S)\n", argv[i]);
                return 2;
            }
        }
    } else if (strcmp(verb, "send") || argc < 4) {
        return usage();
    }
    co_socket_t s;
    char err[ERR_LEN];
    if (co_socket_open(&s, argv[2], err)) {
        fprintf(stderr, "rig-can: %s\n", err);
        return 2;
    }
    struct sigaction sa = { .sa_handler = on_signal };
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    int rc = !strcmp(verb, "dump") ? dump(&s, count, seconds) : send_frames(&s, argc - 3, argv + 3);
    co_socket_close(&s);
    return rc;
}
