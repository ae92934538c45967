/* co_sdo_client.h - the master's SDO client for one node (CiA 301 7.2.4.3): one transfer at a
 * time, expedited (a value of 1, 2 or 4 bytes) or segmented (bytes from or into the caller's
 * buffer, any length), a timeout on each answer, and an error message that names the node,
 * index:subindex, the object, the segment and the bytes so far, and the abort reason.
 *
 *   co_sdo_client_download(&c, 0x6060, 0, 9, 1, &tx);          // CSV
 *   while (co_sdo_client_process(&c, dt_us, &tx) == CO_SDO_BUSY) {
 *       send(&tx); read frames -> co_sdo_client_receive(&c, &frame);
 *   }
 *   if (c.status == CO_SDO_FAILED) fprintf(stderr, "%s\n", c.error);
 *
 * co_sdo_client_receive has no frame queue: the request an answer calls for (the next segment,
 * or an abort) goes out at the next co_sdo_client_process, whose wait starts then. */
#ifndef HILRIG_CO_SDO_CLIENT_H
#define HILRIG_CO_SDO_CLIENT_H

#include "canopen/co_frame.h"

typedef enum { CO_SDO_IDLE, CO_SDO_BUSY, CO_SDO_DONE, CO_SDO_FAILED } co_sdo_status_t;

/* One download of a configuration list (see co_sdo_client_download_list, co_pdo_config_writes). */
typedef struct {
    uint16_t index;
    uint8_t subindex;
    uint8_t size; /* bytes: 1, 2 or 4 */
    uint32_t value;
} co_sdo_write_t;

typedef struct {
    uint8_t node;
    int64_t timeout_us;
    co_sdo_status_t status;
    bool upload;
    uint16_t index;
    uint8_t subindex;
    uint32_t value; /* written, or read (zero-extended) when DONE */
    unsigned size;  /* bytes written, or read (0 if an expedited answer did not say) */
    int64_t waited_us;
    uint32_t abort_code;        /* from the server, or the client's own (sent to the server) */
    uint32_t ignored;           /* frames on 0x580+node that were not the awaited answer */
    const co_sdo_write_t *list; /* a download list in progress */
    unsigned list_count, list_next;
    /* bytes: the caller's (NULL: the value's own 4 bytes), and the segmented phase */
    uint8_t *dest;            /* upload: where the bytes go, CAPACITY of them */
    const uint8_t *src;       /* download: the bytes, TOTAL of them */
    uint32_t capacity, total; /* an upload's TOTAL: the size the server indicated, if it did */
    bool size_indicated;
    bool segmented;   /* the initiate was answered: segments are moving */
    uint8_t toggle;   /* of the segment in progress */
    unsigned segment; /* segments done */
    uint32_t offset;  /* bytes done (a download's: answered) */
    uint32_t in_flight;
    uint8_t value_bytes[4];
    uint8_t next[8]; /* the request an answer called for, sent by co_sdo_client_process */
    bool next_due;
    char error[256];
} co_sdo_client_t;

void co_sdo_client_init(co_sdo_client_t *c, uint8_t node, int64_t timeout_us);
/* Start a transfer (its request goes into TX). -1 when one is still BUSY or SIZE is not
 * 1, 2 or 4 (with the reason in c->error). */
int co_sdo_client_download(co_sdo_client_t *c, uint16_t index, uint8_t subindex, uint32_t value, unsigned size,
                           co_txq_t *tx);
/* An upload of a value (c->value, c->size): expedited, or segmented when the server answers so
 * (a value of more than 4 bytes then fails with CO_SDO_ABORT_TOO_LONG). */
int co_sdo_client_upload(co_sdo_client_t *c, uint16_t index, uint8_t subindex, co_txq_t *tx);
/* Downloads LIST[0..COUNT) one after the other (LIST must outlive the transfer); the status is
 * BUSY until the last is done, FAILED at the first that fails (c->error names it). */
int co_sdo_client_download_list(co_sdo_client_t *c, const co_sdo_write_t *list, unsigned count, co_txq_t *tx);
/* Bytes: DATA[0..LEN) (kept by the caller until the transfer ends) expedited when LEN is 1..4,
 * else segmented with the size indicated. */
int co_sdo_client_download_bytes(co_sdo_client_t *c, uint16_t index, uint8_t subindex, const uint8_t *data,
                                 uint32_t len, co_txq_t *tx);
/* Into BUF of CAPACITY bytes (the caller's until the transfer ends); DONE with c->size bytes in
 * it. More than CAPACITY (indicated, or sent) fails with CO_SDO_ABORT_TOO_LONG, sent to the
 * server while the transfer runs; fewer than the server indicated with CO_SDO_ABORT_TOO_SHORT. */
int co_sdo_client_upload_bytes(co_sdo_client_t *c, uint16_t index, uint8_t subindex, uint8_t *buf, uint32_t capacity,
                               co_txq_t *tx);
/* True when F is on this client's COB-ID (used or counted as ignored). */
bool co_sdo_client_receive(co_sdo_client_t *c, const struct can_frame *f);
/* Sends the request an answer called for; advances the timeout: on expiry the transfer fails and
 * an abort goes to the server. Starts the next download of a list when the previous one is done. */
co_sdo_status_t co_sdo_client_process(co_sdo_client_t *c, int64_t dt_us, co_txq_t *tx);

#endif
