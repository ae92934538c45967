/* co_sdo_server.h - the slave's SDO server: expedited upload and download (up to 4 bytes) on
 * the object dictionary; every other request is answered with an abort (segmented and block
 * transfers: 0x05040001). Requests are frames 0x600+node of 8 bytes; shorter ones are counted
 * as malformed and not answered. */
#ifndef HILRIG_CO_SDO_SERVER_H
#define HILRIG_CO_SDO_SERVER_H

#include "canopen/co_frame.h"
#include "canopen/co_od.h"

typedef struct {
    uint8_t node;
    const co_od_t *od;
    uint32_t requests;      /* well-formed requests answered */
    uint32_t aborts;        /* of which answered by an abort */
    uint32_t malformed;     /* on our COB-ID but not 8 bytes: ignored */
    uint32_t client_aborts; /* abort requests from the client (not answered) */
    uint32_t last_abort;    /* the last abort code sent */
} co_sdo_server_t;

void co_sdo_server_init(co_sdo_server_t *s, uint8_t node, const co_od_t *od);
/* Answers a request into TX. True when the frame was a request to this server. */
bool co_sdo_server_receive(co_sdo_server_t *s, const struct can_frame *f, co_txq_t *tx);

#endif
