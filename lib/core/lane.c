#include "core/lane.h"
#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>
#include "core/tick.h"

#define MAGIC_ONE 0x4c433032u   /* "LC02": a message in one datagram */
#define MAGIC_FRAGS 0x4c433033u /* "LC03": a fragment */
#define ONE_HEADER 8
#define FRAG_HEADER 20

static uint32_t be32(const uint8_t *p)
{
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}
static uint16_t be16(const uint8_t *p) { return (uint16_t)(p[0] << 8 | p[1]); }

/* The channel NUL-terminated at P (at most LEN bytes) is the lane's: its length + 1, or -1. */
static int channel_at(const lane_t *l, const uint8_t *p, int len)
{
    const uint8_t *nul = memchr(p, 0, (size_t)(len < BUS_CHANNEL_LEN ? len : BUS_CHANNEL_LEN));
    if (!nul || strcmp((const char *)p, l->channel)) return -1;
    return (int)(nul - p) + 1;
}

int lane_take(lane_t *l, const uint8_t *d, int len, const uint8_t **data, uint32_t *size)
{
    if (len < ONE_HEADER) return -1;
    uint32_t magic = be32(d), seqno = be32(d + 4);
    if (magic == MAGIC_ONE) {
        int ch = channel_at(l, d + ONE_HEADER, len - ONE_HEADER);
        if (ch < 0) return -1;
        *data = d + ONE_HEADER + ch;
        *size = (uint32_t)(len - ONE_HEADER - ch);
        return 1;
    }
    if (magic != MAGIC_FRAGS || len < FRAG_HEADER) return -1;
    uint32_t msg_size = be32(d + 8), offset = be32(d + 12);
    int number = be16(d + 16), fragments = be16(d + 18);
    const uint8_t *p = d + FRAG_HEADER;
    int n = len - FRAG_HEADER;
    if (number == 0) { /* a message begins: its channel, then its first bytes */
        int ch = channel_at(l, p, n);
        if (ch < 0 || fragments < 2 || msg_size > LANE_MAX_MESSAGE || offset != 0) return l->next_fragment = -1, -1;
        l->seqno = seqno, l->size = msg_size, l->got = 0, l->fragments_left = (uint32_t)fragments;
        l->next_fragment = 0;
        p += ch, n -= ch;
    } else if (l->next_fragment != number || seqno != l->seqno || (uint32_t)fragments != l->fragments_left + number) {
        l->next_fragment = -1; /* out of order, or of another message: the one under way is lost */
        return -1;
    }
    if (offset != l->got || (uint64_t)offset + (uint64_t)n > l->size) return l->next_fragment = -1, -1;
    memcpy(l->message + offset, p, (size_t)n);
    l->got += (uint32_t)n;
    l->fragments_left--;
    l->next_fragment++;
    if (l->fragments_left > 0) return 0;
    l->next_fragment = -1;
    if (l->got != l->size) return -1;
    *data = l->message;
    *size = l->size;
    return 1;
}

/* ADDR and PORT of udpm://ADDR:PORT[?...]; 0, or -1. */
static int parse_url(const char *url, struct in_addr *addr, int *port)
{
    char host[64];
    if (strncmp(url, "udpm://", 7)) return -1;
    const char *colon = strchr(url + 7, ':');
    if (!colon || colon - (url + 7) >= (long)sizeof host) return -1;
    memcpy(host, url + 7, (size_t)(colon - (url + 7)));
    host[colon - (url + 7)] = '\0';
    char *end;
    long p = strtol(colon + 1, &end, 10);
    if (end == colon + 1 || (*end && *end != '?') || p < 1 || p > 65535 || inet_pton(AF_INET, host, addr) != 1)
        return -1;
    *port = (int)p;
    return 0;
}

int lane_open(lane_t *l, const char *lane_url, const char *channel, lcm_msg_handler_t handler, void *user,
              char err[ERR_LEN])
{
    memset(l, 0, sizeof *l);
    l->fd = -1;
    l->next_fragment = -1;
    struct in_addr group;
    int port;
    if (parse_url(lane_url, &group, &port)) return err_set(err, "lane '%s': not udpm://ADDR:PORT", lane_url);
    if (strlen(channel) >= BUS_CHANNEL_LEN) return err_set(err, "lane '%s': channel too long", lane_url);
    snprintf(l->channel, sizeof l->channel, "%s", channel);
    l->handler = handler;
    l->user = user;
    int fd = socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0), one = 1;
    struct sockaddr_in at = { .sin_family = AF_INET, .sin_port = htons((uint16_t)port), .sin_addr.s_addr = INADDR_ANY };
    struct ip_mreq join = { .imr_multiaddr = group, .imr_interface.s_addr = INADDR_ANY };
    int rcvbuf = 2 * 1024 * 1024;
    if (fd < 0 || setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) ||
        bind(fd, (struct sockaddr *)&at, sizeof at) ||
        setsockopt(fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &join, sizeof join)) {
        err_set(err, "lane '%s': %s", lane_url, strerror(errno));
        if (fd >= 0) close(fd);
        return -1;
    }
    (void)setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf); /* a burst waits, best effort */
    l->fd = fd;
    return 0;
}

int lane_handle(lane_t *l)
{
    ssize_t n = recv(l->fd, l->datagram, sizeof l->datagram, 0);
    if (n < 0) return errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR ? 0 : -1;
    const uint8_t *data;
    uint32_t size;
    int rc = lane_take(l, l->datagram, (int)n, &data, &size);
    if (rc < 0) l->refused++;
    if (rc <= 0) return 1;
    l->received++;
    lcm_recv_buf_t rbuf = { (void *)data, size, tick_wall_us(), NULL };
    l->handler(&rbuf, l->channel, l->user);
    return 1;
}

void lane_json(FILE *f, const lane_t *l)
{
    fprintf(f, ",\"lane\":{\"channel\":\"%s\",\"received\":%lld,\"refused\":%lld}", l->channel, (long long)l->received,
            (long long)l->refused);
}

void lane_close(lane_t *l)
{
    if (l->fd >= 0) close(l->fd);
    l->fd = -1;
}
