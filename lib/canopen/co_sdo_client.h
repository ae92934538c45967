/* co_sdo_client.h - the master's SDO client for one node: one expedited transfer at a time
 * (upload or download of 1, 2 or 4 bytes), a timeout on the answer, and an error message that
 * names the node, index:subindex, the object and the abort reason.
 *
 *   co_sdo_client_download(&c, 0x6060, 0, 9, 1, &tx);          // CSV
 *   while (co_sdo_client_process(&c, dt_us, &tx) == CO_SDO_BUSY) {
 *       send(&tx); read frames -> co_sdo_client_receive(&c, &frame);
 *   }
 *   if (c.status == CO_SDO_FAILED) fprintf(stderr, "%s\n", c.error);
 */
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
    unsigned size;  /* bytes written, or read (0 if the server did not say) */
    int64_t waited_us;
    uint32_t abort_code;        /* from the server, or CO_SDO_ABORT_TIMEOUT */
    uint32_t ignored;           /* frames on 0x580+node that were not the awaited answer */
    const co_sdo_write_t *list; /* a download list in progress */
    unsigned list_count, list_next;
    char error[192];
} co_sdo_client_t;

void co_sdo_client_init(co_sdo_client_t *c, uint8_t node, int64_t timeout_us);
/* Start a transfer (its request goes into TX). -1 when one is still BUSY or SIZE is not
 * 1, 2 or 4 (with the reason in c->error). */
int co_sdo_client_download(co_sdo_client_t *c, uint16_t index, uint8_t subindex, uint32_t value, unsigned size,
                           co_txq_t *tx);
int co_sdo_client_upload(co_sdo_client_t *c, uint16_t index, uint8_t subindex, co_txq_t *tx);
/* Downloads LIST[0..COUNT) one after the other (LIST must outlive the transfer); the status is
 * BUSY until the last is done, FAILED at the first that fails (c->error names it). */
int co_sdo_client_download_list(co_sdo_client_t *c, const co_sdo_write_t *list, unsigned count, co_txq_t *tx);
/* True when F is on this client's COB-ID (used or counted as ignored). */
bool co_sdo_client_receive(co_sdo_client_t *c, const struct can_frame *f);
/* Advances the timeout; on expiry the transfer fails and an abort goes to the server. Starts
 * the next download of a list when the previous one is done. */
co_sdo_status_t co_sdo_client_process(co_sdo_client_t *c, int64_t dt_us, co_txq_t *tx);

#endif
