/* co_socket.h - the one module that touches the kernel: a CAN bus, non-blocking, with a large
 * receive buffer (vcan drops bursts otherwise), and the decoding of error frames. Two transports:
 *   - NAME an interface ("can0", "vcan0"): a raw SocketCAN socket, error frames enabled (bus-off,
 *     restarted, controller state, TX timeout);
 *   - NAME "udpmc://[GROUP][:PORT][?ttl=N]": frames over UDP multicast in python-can's
 *     udp_multicast format (co_udpmc.h; defaults 239.74.163.2:43113, ttl 1), a bus for tests and
 *     development machines without kernel CAN. Every member of the group receives every frame
 *     but its own (a sending socket of its own, whose address marks our datagrams as they come
 *     back); a datagram that is not a valid frame is counted (refused) and skipped. It is no CAN:
 *     no arbitration, no acknowledge, anyone on the host or the link (ttl) can send on it.
 *
 * ENOBUFS (the interface's TX queue is full; 10 frames by default): co_socket_write() counts it
 * and returns 0 without retrying; co_socket_flush() sends a queue in order up to the first
 * refusal and keeps the rest in the queue, for the caller to retry in its next cycle or drop
 * (periodic PDOs are replaced by the next cycle's; NMT/SDO frames must be kept). */
#ifndef HILRIG_CO_SOCKET_H
#define HILRIG_CO_SOCKET_H

#include "core/err.h"
#include <stdbool.h>
#include "canopen/co_frame.h"

#define CO_SOCKET_NAME_MAX 64

typedef struct {
    int fd;      /* to poll for frames */
    int send_fd; /* udpmc: the sending socket; SocketCAN: fd */
    bool udpmc;
    char name[CO_SOCKET_NAME_MAX]; /* as opened */
    uint32_t rx_frames, tx_frames, error_frames, enobufs;
    uint32_t refused;        /* udpmc: datagrams that were no valid frame */
    const char *refused_why; /* the last one's reason */
    uint32_t own;            /* udpmc: our own frames, looped back, skipped */
    uint64_t self_addr;      /* udpmc: the sending socket's address and port */
    bool stamps;             /* co_socket_stamps() was called */
    int64_t stamp_ns;        /* then: the kernel's stamp of the last frame read (CLOCK_REALTIME) */
} co_socket_t;

/* 0, or -1 with ERR naming the interface or URL and the cause (no CAN in the kernel: the socket
 * family; no such interface: its name; a bad URL: the part; no route to the group: the route to
 * add). */
int co_socket_open(co_socket_t *s, const char *ifname, char err[ERR_LEN]);
void co_socket_close(co_socket_t *s);
/* Asks for the kernel's stamp of each frame read (stamp_ns): on vcan and udpmc it is taken when
 * the sender queues the frame, so a capture sorted by it is in the order frames were sent. */
int co_socket_stamps(co_socket_t *s, char err[ERR_LEN]);
/* 1 with a frame (error frames included: see co_can_error()), 0 when none is waiting, -1 on
 * error (errno). */
int co_socket_read(co_socket_t *s, struct can_frame *f);
/* 1 sent, 0 refused for now (ENOBUFS/EAGAIN, counted), -1 on error (errno). */
int co_socket_write(co_socket_t *s, const struct can_frame *f);
/* Sends Q's frames in order; removes those sent. Returns how many, or -1 on error. */
int co_socket_flush(co_socket_t *s, co_txq_t *q);

typedef enum {
    CO_CAN_NO_ERROR, /* not an error frame */
    CO_CAN_BUS_OFF,
    CO_CAN_RESTARTED, /* the controller came back from bus-off */
    CO_CAN_ERROR_PASSIVE,
    CO_CAN_RX_OVERFLOW,
    CO_CAN_ERROR_WARNING,
    CO_CAN_ERROR_ACTIVE, /* back to error active */
    CO_CAN_TX_TIMEOUT,
    CO_CAN_NO_ACK,
    CO_CAN_PROTOCOL,
    CO_CAN_OTHER_ERROR,
} co_can_error_t;

/* The most serious condition an error frame reports (CO_CAN_NO_ERROR for other frames). */
co_can_error_t co_can_error(const struct can_frame *f);
const char *co_can_error_name(co_can_error_t e);

#endif
