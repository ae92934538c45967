/* co_socket.h - the one module that touches the kernel: a raw SocketCAN socket, non-blocking,
 * with a large receive buffer (vcan drops bursts otherwise) and error frames enabled (bus-off,
 * restarted, controller state, TX timeout), and the decoding of those error frames.
 *
 * ENOBUFS (the interface's TX queue is full; 10 frames by default): co_socket_write() counts it
 * and returns 0 without retrying; co_socket_flush() sends a queue in order up to the first
 * refusal and keeps the rest in the queue, for the caller to retry in its next cycle or drop
 * (periodic PDOs are replaced by the next cycle's; NMT/SDO frames must be kept). */
#ifndef HILRIG_CO_SOCKET_H
#define HILRIG_CO_SOCKET_H

#include "core/err.h"
#include <net/if.h>
#include "canopen/co_frame.h"

typedef struct {
    int fd;
    char ifname[IF_NAMESIZE];
    uint32_t rx_frames, tx_frames, error_frames, enobufs;
} co_socket_t;

/* 0, or -1 with ERR naming the interface and the errno text (no CAN in the kernel: the socket
 * family; no such interface: its name). */
int co_socket_open(co_socket_t *s, const char *ifname, char err[ERR_LEN]);
void co_socket_close(co_socket_t *s);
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
