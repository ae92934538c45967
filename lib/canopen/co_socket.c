/* co_socket.c - raw SocketCAN. */
#include "canopen/co_socket.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>
#include <sys/socket.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>

#define RCVBUF_BYTES (1 << 20) /* ~ 1 s of a saturated 1 Mbit/s bus */

int co_socket_open(co_socket_t *s, const char *ifname, char err[ERR_LEN])
{
    *s = (co_socket_t){ .fd = -1 };
    if (!ifname || !*ifname || strlen(ifname) >= sizeof s->ifname) {
        snprintf(err, ERR_LEN, "CAN interface '%s': not a valid interface name", ifname ? ifname : "");
        return -1;
    }
    snprintf(s->ifname, sizeof s->ifname, "%s", ifname);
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
    int rcvbuf = RCVBUF_BYTES; /* FORCE passes rmem_max when allowed (root); else capped */
    if (setsockopt(fd, SOL_SOCKET, SO_RCVBUFFORCE, &rcvbuf, sizeof rcvbuf))
        setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    can_err_mask_t mask = CAN_ERR_BUSOFF | CAN_ERR_RESTARTED | CAN_ERR_CRTL | CAN_ERR_TX_TIMEOUT | CAN_ERR_ACK;
    struct sockaddr_can addr = { .can_family = AF_CAN, .can_ifindex = (int)index };
    if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &mask, sizeof mask) ||
        bind(fd, (struct sockaddr *)&addr, sizeof addr)) {
        snprintf(err, ERR_LEN, "CAN interface %s: %s", ifname, strerror(errno));
        close(fd);
        return -1;
    }
    s->fd = fd;
    return 0;
}

void co_socket_close(co_socket_t *s)
{
    if (s->fd >= 0) close(s->fd);
    s->fd = -1;
}

int co_socket_read(co_socket_t *s, struct can_frame *f)
{
    ssize_t n = read(s->fd, f, sizeof *f);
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
    ssize_t n = write(s->fd, f, sizeof *f);
    if (n == (ssize_t)sizeof *f) {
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
