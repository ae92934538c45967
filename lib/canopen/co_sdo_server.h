/* co_sdo_server.h - the slave's SDO server (CiA 301 7.2.4.3) on the object dictionary:
 * expedited upload and download (up to 4 bytes) and segmented ones (any length up to
 * CO_SDO_SERVER_BUF), one transfer at a time. Block transfers and unknown commands are answered
 * with an abort (0x05040001). Requests are frames 0x600+node of 8 bytes; shorter ones are counted
 * as malformed and not answered.
 *
 * Segmented download: the segments are gathered in the server's buffer and stored only when the
 * last one has come and the length is right (the entry sees all of the new value or none of it).
 * Segmented upload: the value is copied at the initiate request, so that every segment comes from
 * the same value. A transfer ends at its last segment, on an abort from either side, when the
 * client is silent for timeout_us (co_sdo_server_process sends the abort 0x05040000), or when an
 * initiate request starts another (its client gave up and its abort was lost). */
#ifndef HILRIG_CO_SDO_SERVER_H
#define HILRIG_CO_SDO_SERVER_H

#include "canopen/co_frame.h"
#include "canopen/co_od.h"

#define CO_SDO_SERVER_BUF 256            /* the longest value a segmented transfer moves */
#define CO_SDO_SERVER_TIMEOUT_US 1000000 /* the default wait for the client's next segment */

typedef enum { CO_SDO_SERVER_IDLE, CO_SDO_SERVER_DOWNLOAD, CO_SDO_SERVER_UPLOAD } co_sdo_server_state_t;

typedef struct {
    uint8_t node;
    const co_od_t *od;
    int64_t timeout_us; /* the wait for the client's next request in a segmented transfer */
    /* the segmented transfer in progress */
    co_sdo_server_state_t state;
    uint16_t index; /* of the transfer in progress, or of the last request that named one */
    uint8_t subindex;
    uint8_t toggle;      /* of the next segment */
    bool size_indicated; /* download: the client gave the size */
    uint32_t size;       /* download: the size indicated; upload: the value's length */
    uint32_t capacity;   /* download: what the entry takes (co_od_capacity) */
    uint32_t offset;     /* bytes moved so far */
    int64_t idle_us;     /* since the client's last request */
    uint8_t buf[CO_SDO_SERVER_BUF];

    uint32_t requests;      /* well-formed requests answered (segments included) */
    uint32_t aborts;        /* of which answered by an abort */
    uint32_t malformed;     /* on our COB-ID but not 8 bytes: ignored */
    uint32_t client_aborts; /* abort requests from the client (not answered) */
    uint32_t timeouts;      /* transfers aborted for the client's silence */
    uint32_t superseded;    /* transfers ended by a new initiate request */
    uint32_t last_abort;    /* the last abort code sent */
} co_sdo_server_t;

/* Timeout CO_SDO_SERVER_TIMEOUT_US (change s->timeout_us after). */
void co_sdo_server_init(co_sdo_server_t *s, uint8_t node, const co_od_t *od);
/* Answers a request into TX. True when the frame was a request to this server. */
bool co_sdo_server_receive(co_sdo_server_t *s, const struct can_frame *f, co_txq_t *tx);
/* Advances the transfer's timeout; on expiry the abort 0x05040000 goes into TX and the transfer
 * ends (true). */
bool co_sdo_server_process(co_sdo_server_t *s, int64_t dt_us, co_txq_t *tx);

#endif
