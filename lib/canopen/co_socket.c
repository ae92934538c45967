/* co_socket.c - raw SocketCAN, and CAN over UDP multicast (python-can's udp_multicast). */
#include "canopen/co_socket.h"
#include "canopen/co_udpmc.h"

#include <arpa/inet.h>
#include <errno.h>
#include <inttypes.h>
#include <net/if.h>
#include <netinet/in.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include <sys/socket.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>

#define RCVBUF_BYTES (1 << 20) /* ~ 1 s of a saturated 1 Mbit/s bus */
#define UDPMC_SCHEME "udpmc://"

static void set_rcvbuf(int fd)
{
    int rcvbuf = RCVBUF_BYTES; /* FORCE passes rmem_max when allowed (root); else capped */
    if (setsockopt(fd, SOL_SOCKET, SO_RCVBUFFORCE, &rcvbuf, sizeof rcvbuf))
        setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
}

static uint64_t addr_key(const struct sockaddr_in *a) { return (uint64_t)a->sin_addr.s_addr << 16 | a->sin_port; }

/* "udpmc://[GROUP][:PORT][?ttl=N]" -> GROUP, PORT, TTL; -1 with ERR naming the part */
static int parse_udpmc(const char *url, struct sockaddr_in *group, int *ttl, char err[ERR_LEN])
{
    const char *p = url + strlen(UDPMC_SCHEME);
    char host[64] = CO_UDPMC_DEFAULT_GROUP;
    long port = CO_UDPMC_DEFAULT_PORT;
    *ttl = 1; /* python-can's hop_limit: the link, no router */
    if (*p == '[' || strstr(p, "::") || strchr(p, ':') != strrchr(p, ':'))
        return err_set(err, "CAN bus %s: IPv6 groups are not supported (an IPv4 group, e.g. %s)", url,
                       CO_UDPMC_DEFAULT_GROUP);
    size_t hl = strcspn(p, ":?");
    if (hl >= sizeof host) return err_set(err, "CAN bus %s: the group is too long", url);
    if (hl) memcpy(host, p, hl), host[hl] = 0;
    p += hl;
    char *end;
    if (*p == ':') {
        port = strtol(p + 1, &end, 10);
        if (end == p + 1 || port < 1 || port > 65535 || (*end && *end != '?'))
            return err_set(err, "CAN bus %s: port '%.*s' is not 1..65535", url, (int)strcspn(p + 1, "?"), p + 1);
        p = end;
    }
    if (*p == '?') {
        long t = strncmp(p, "?ttl=", 5) ? -1 : strtol(p + 5, &end, 10);
        if (t < 0 || t > 255 || end == p + 5 || *end)
            return err_set(err, "CAN bus %s: '%s' is not an option (the one option is ?ttl=0..255)", url, p);
        *ttl = (int)t;
    }
    *group = (struct sockaddr_in){ .sin_family = AF_INET, .sin_port = htons((uint16_t)port) };
    if (inet_pton(AF_INET, host, &group->sin_addr) != 1)
        return err_set(err, "CAN bus %s: '%s' is not an IPv4 address", url, host);
    if (!IN_MULTICAST(ntohl(group->sin_addr.s_addr)))
        return err_set(err, "CAN bus %s: %s is not a multicast group (224.0.0.0/4)", url, host);
    return 0;
}

static int open_udpmc(co_socket_t *s, const char *url, char err[ERR_LEN])
{
    struct sockaddr_in group;
    int ttl, one = 1;
    if (parse_udpmc(url, &group, &ttl, err)) return -1;
    char where[32];
    snprintf(where, sizeof where, "%s:%u", inet_ntoa(group.sin_addr), ntohs(group.sin_port));
    /* receive: bound to the group's port, shared with every other member on this host */
    int rx = socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (rx < 0) return err_set(err, "CAN bus %s: socket: %s", url, strerror(errno));
    struct ip_mreqn join = { .imr_multiaddr = group.sin_addr };
    struct sockaddr_in bind_addr = { .sin_family = AF_INET, .sin_port = group.sin_port, .sin_addr = group.sin_addr };
    if (setsockopt(rx, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) ||
        setsockopt(rx, SOL_SOCKET, SO_REUSEPORT, &one, sizeof one) ||
        bind(rx, (struct sockaddr *)&bind_addr, sizeof bind_addr)) {
        err_set(err, "CAN bus %s: bind %s: %s", url, where, strerror(errno));
        close(rx);
        return -1;
    }
    if (setsockopt(rx, IPPROTO_IP, IP_ADD_MEMBERSHIP, &join, sizeof join)) {
        err_set(err, "CAN bus %s: joining %s: %s%s", url, where, strerror(errno),
                errno == ENODEV ? " (no interface for multicast: add a route, e.g. ip route add 224.0.0.0/4 dev lo)"
                                : "");
        close(rx);
        return -1;
    }
    set_rcvbuf(rx);
    /* send: a socket of its own, so that its address marks our datagrams when they loop back */
    int tx = socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    struct sockaddr_in self;
    socklen_t self_len = sizeof self;
    if (tx < 0 || setsockopt(tx, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl) ||
        setsockopt(tx, IPPROTO_IP, IP_MULTICAST_LOOP, &one, sizeof one) ||
        connect(tx, (struct sockaddr *)&group, sizeof group) || getsockname(tx, (struct sockaddr *)&self, &self_len)) {
        err_set(err, "CAN bus %s: sending to %s: %s%s", url, where, strerror(errno),
                errno == ENETUNREACH ? " (no route to the group: add one, e.g. ip route add 224.0.0.0/4 dev lo)" : "");
        if (tx >= 0) close(tx);
        close(rx);
        return -1;
    }
    s->fd = rx;
    s->send_fd = tx;
    s->udpmc = true;
    s->self_addr = addr_key(&self);
    return 0;
}

int co_socket_open(co_socket_t *s, const char *name, char err[ERR_LEN])
{
    *s = (co_socket_t){ .fd = -1, .send_fd = -1 };
    if (name && !strncmp(name, UDPMC_SCHEME, strlen(UDPMC_SCHEME))) {
        if (strlen(name) >= sizeof s->name)
            return err_set(err, "CAN bus %.80s...: longer than %zu characters", name, sizeof s->name - 1);
        snprintf(s->name, sizeof s->name, "%s", name);
        return open_udpmc(s, name, err);
    }
    const char *ifname = name;
    if (!ifname || !*ifname || strlen(ifname) >= IF_NAMESIZE) {
        snprintf(err, ERR_LEN, "CAN interface '%s': not a valid interface name (or udpmc://GROUP:PORT)",
                 ifname ? ifname : "");
        return -1;
    }
    snprintf(s->name, sizeof s->name, "%s", ifname);
    int fd = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
    if (fd < 0) {
        snprintf(err, ERR_LEN, "CAN interface %s: socket(PF_CAN, CAN_RAW): %s%s", ifname, strerror(errno),
                 errno == EAFNOSUPPORT ? " (the kernel has no CAN support: modprobe can-raw)" : "");
        return -1;
    }
    unsigned index = if_nametoindex(ifname);
    if (!index) {
        snprintf(err, ERR_LEN, "CAN interface %s: %s (create it, e.g. ip link add dev %s type vcan)", ifname,
                 strerror(errno), ifname);
        close(fd);
        return -1;
    }
    set_rcvbuf(fd);
    can_err_mask_t mask = CAN_ERR_BUSOFF | CAN_ERR_RESTARTED | CAN_ERR_CRTL | CAN_ERR_TX_TIMEOUT | CAN_ERR_ACK;
    struct sockaddr_can addr = { .can_family = AF_CAN, .can_ifindex = (int)index };
    if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &mask, sizeof mask) ||
        bind(fd, (struct sockaddr *)&addr, sizeof addr)) {
        snprintf(err, ERR_LEN, "CAN interface %s: %s", ifname, strerror(errno));
        close(fd);
        return -1;
    }
    s->fd = s->send_fd = fd;
    return 0;
}

void co_socket_close(co_socket_t *s)
{
    if (s->send_fd >= 0 && s->send_fd != s->fd) close(s->send_fd);
    if (s->fd >= 0) close(s->fd);
    s->fd = s->send_fd = -1;
}

/* recvmsg: the datagram (or frame), its sender, and the kernel's stamp when asked for */
static ssize_t receive(co_socket_t *s, void *buf, size_t cap, struct sockaddr_in *from, socklen_t *from_len)
{
    struct iovec iov = { buf, cap };
    union {
        char bytes[CMSG_SPACE(sizeof(struct timespec))];
        struct cmsghdr align;
    } control;
    struct msghdr msg = { .msg_name = from,
                          .msg_namelen = from ? *from_len : 0,
                          .msg_iov = &iov,
                          .msg_iovlen = 1,
                          .msg_control = s->stamps ? control.bytes : NULL,
                          .msg_controllen = s->stamps ? sizeof control.bytes : 0 };
    /* udpmc: MSG_TRUNC returns a datagram's whole length, so one longer than any frame's is
     * refused as such rather than read cut short */
    ssize_t n = recvmsg(s->fd, &msg, from ? MSG_TRUNC : 0);
    if (n < 0) return n;
    if (from_len) *from_len = msg.msg_namelen;
    for (struct cmsghdr *c = s->stamps ? CMSG_FIRSTHDR(&msg) : NULL; c; c = CMSG_NXTHDR(&msg, c))
        if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
            struct timespec ts;
            memcpy(&ts, CMSG_DATA(c), sizeof ts);
            s->stamp_ns = (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
        }
    return n;
}

int co_socket_stamps(co_socket_t *s, char err[ERR_LEN])
{
    int one = 1;
    if (setsockopt(s->fd, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one))
        return err_set(err, "CAN %s: SO_TIMESTAMPNS: %s", s->name, strerror(errno));
    s->stamps = true;
    return 0;
}

/* The next datagram that is a frame from another member; 0 when none is waiting. */
static int read_udpmc(co_socket_t *s, struct can_frame *f)
{
    for (;;) {
        uint8_t buf[CO_UDPMC_MAX_DATAGRAM + 1];
        struct sockaddr_in from;
        socklen_t from_len = sizeof from;
        ssize_t n = receive(s, buf, sizeof buf, &from, &from_len);
        if (n < 0) return errno == EAGAIN || errno == EWOULDBLOCK ? 0 : -1;
        if (from_len == sizeof from && addr_key(&from) == s->self_addr) {
            s->own++;
            continue;
        }
        const char *why = co_udpmc_decode(buf, (size_t)n < sizeof buf ? (size_t)n : sizeof buf, f);
        if (why) {
            s->refused++;
            s->refused_why = why;
            continue;
        }
        if (f->can_id & CAN_ERR_FLAG) s->error_frames++;
        else s->rx_frames++;
        return 1;
    }
}

int co_socket_read(co_socket_t *s, struct can_frame *f)
{
    if (s->udpmc) return read_udpmc(s, f);
    ssize_t n = receive(s, f, sizeof *f, NULL, NULL);
    if (n == (ssize_t)sizeof *f) {
        if (f->can_id & CAN_ERR_FLAG) s->error_frames++;
        else s->rx_frames++;
        return 1;
    }
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return 0;
    if (n >= 0) errno = EMSGSIZE;
    return -1;
}

int co_socket_write(co_socket_t *s, const struct can_frame *f)
{
    uint8_t buf[CO_UDPMC_MAX_DATAGRAM];
    size_t len = sizeof *f;
    const void *out = f;
    if (s->udpmc) {
        struct timespec now;
        clock_gettime(CLOCK_REALTIME, &now); /* a sender's stamp, as python-can's; receivers take their own */
        if (!(len = co_udpmc_encode(f, (double)now.tv_sec + now.tv_nsec * 1e-9, buf, sizeof buf))) {
            errno = EINVAL;
            return -1;
        }
        out = buf;
    }
    ssize_t n = write(s->send_fd, out, len);
    if (n == (ssize_t)len) {
        s->tx_frames++;
        return 1;
    }
    if (n < 0 && (errno == ENOBUFS || errno == EAGAIN || errno == EWOULDBLOCK)) {
        s->enobufs++;
        return 0;
    }
    if (n >= 0) errno = EIO;
    return -1;
}

int co_socket_flush(co_socket_t *s, co_txq_t *q)
{
    unsigned sent = 0;
    int rc = 1;
    while (sent < q->count && (rc = co_socket_write(s, &q->frame[sent])) == 1) sent++;
    co_txq_drop_front(q, sent);
    return rc < 0 ? -1 : (int)sent;
}

co_can_error_t co_can_error(const struct can_frame *f)
{
    if (!(f->can_id & CAN_ERR_FLAG)) return CO_CAN_NO_ERROR;
    uint32_t c = f->can_id & CAN_ERR_MASK;
    uint8_t ctrl = f->len > 1 ? f->data[1] : 0;
    if (c & CAN_ERR_BUSOFF) return CO_CAN_BUS_OFF;
    if (c & CAN_ERR_RESTARTED) return CO_CAN_RESTARTED;
    if (c & CAN_ERR_CRTL) {
        if (ctrl & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) return CO_CAN_ERROR_PASSIVE;
        if (ctrl & (CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW)) return CO_CAN_RX_OVERFLOW;
        if (ctrl & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) return CO_CAN_ERROR_WARNING;
        if (ctrl & CAN_ERR_CRTL_ACTIVE) return CO_CAN_ERROR_ACTIVE;
    }
    if (c & CAN_ERR_TX_TIMEOUT) return CO_CAN_TX_TIMEOUT;
    if (c & CAN_ERR_ACK) return CO_CAN_NO_ACK;
    if (c & (CAN_ERR_PROT | CAN_ERR_BUSERROR)) return CO_CAN_PROTOCOL;
    return CO_CAN_OTHER_ERROR;
}

const char *co_can_error_name(co_can_error_t e)
{
    switch (e) {
    case CO_CAN_NO_ERROR: return "no error";
    case CO_CAN_BUS_OFF: return "bus-off";
    case CO_CAN_RESTARTED: return "controller restarted after bus-off";
    case CO_CAN_ERROR_PASSIVE: return "error passive";
    case CO_CAN_RX_OVERFLOW: return "controller buffer overflow";
    case CO_CAN_ERROR_WARNING: return "error warning level";
    case CO_CAN_ERROR_ACTIVE: return "back to error active";
    case CO_CAN_TX_TIMEOUT: return "transmit timeout";
    case CO_CAN_NO_ACK: return "no acknowledge (no other node on the bus?)";
    case CO_CAN_PROTOCOL: return "protocol violation";
    case CO_CAN_OTHER_ERROR: return "other error";
    }
    return "invalid";
}
