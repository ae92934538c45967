/* co_sdo_client.c - expedited SDO transfers, client side. */
#include "canopen/co_sdo_client.h"

#include <stdio.h>

void co_sdo_client_init(co_sdo_client_t *c, uint8_t node, int64_t timeout_us)
{
    *c = (co_sdo_client_t){ .node = node, .timeout_us = timeout_us };
}

static int start(co_sdo_client_t *c, bool upload, uint16_t index, uint8_t subindex)
{
    if (c->status == CO_SDO_BUSY) {
        snprintf(c->error, sizeof c->error, "node %u: SDO %s 0x%04X:%02X requested while 0x%04X:%02X is in progress",
                 c->node, upload ? "upload" : "download", index, subindex, c->index, c->subindex);
        return -1;
    }
    c->status = CO_SDO_BUSY;
    c->upload = upload;
    c->index = index;
    c->subindex = subindex;
    c->waited_us = 0;
    c->abort_code = 0;
    c->error[0] = 0;
    return 0;
}

static int send_download(co_sdo_client_t *c, uint16_t index, uint8_t subindex, uint32_t value, unsigned size,
                         co_txq_t *tx)
{
    if (size != 1 && size != 2 && size != 4) {
        snprintf(c->error, sizeof c->error,
                 "node %u: SDO download 0x%04X:%02X: size %u bytes (expedited takes 1, 2 or 4)", c->node, index,
                 subindex, size);
        return -1;
    }
    if (start(c, false, index, subindex)) return -1;
    c->value = value;
    c->size = size;
    co_sdo_push(tx, CO_COB_SDO_RX + c->node, (uint8_t)(0x23 | (4 - size) << 2), index, subindex, value);
    return 0;
}

int co_sdo_client_download(co_sdo_client_t *c, uint16_t index, uint8_t subindex, uint32_t value, unsigned size,
                           co_txq_t *tx)
{
    if (send_download(c, index, subindex, value, size, tx)) return -1;
    c->list = NULL;
    return 0;
}

int co_sdo_client_upload(co_sdo_client_t *c, uint16_t index, uint8_t subindex, co_txq_t *tx)
{
    if (start(c, true, index, subindex)) return -1;
    c->list = NULL;
    c->value = 0;
    c->size = 0;
    co_sdo_push(tx, CO_COB_SDO_RX + c->node, 0x40, index, subindex, 0);
    return 0;
}

int co_sdo_client_download_list(co_sdo_client_t *c, const co_sdo_write_t *list, unsigned count, co_txq_t *tx)
{
    if (!count) {
        c->status = CO_SDO_DONE;
        return 0;
    }
    if (send_download(c, list[0].index, list[0].subindex, list[0].value, list[0].size, tx)) return -1;
    c->list = list;
    c->list_count = count;
    c->list_next = 1;
    return 0;
}

/* "node 3: SDO download 0x6060:00 (modes of operation)" and the reason */
static void fail(co_sdo_client_t *c, uint32_t abort, const char *why)
{
    c->status = CO_SDO_FAILED;
    c->abort_code = abort;
    snprintf(c->error, sizeof c->error, "node %u: SDO %s 0x%04X:%02X (%s): %s 0x%08X (%s)", c->node,
             c->upload ? "upload" : "download", c->index, c->subindex, co_index_name(c->index), why, abort,
             co_sdo_abort_name(abort));
}

bool co_sdo_client_receive(co_sdo_client_t *c, const struct can_frame *f)
{
    if (co_frame_cob(f) != CO_COB_SDO_TX + c->node) return false;
    const uint8_t *d = f->data;
    if (c->status != CO_SDO_BUSY || f->len != 8 || co_get_u16(d + 1) != c->index || d[3] != c->subindex) {
        c->ignored++;
        return true;
    }
    uint8_t cmd = d[0];
    if (cmd == 0x80) {
        fail(c, co_get_u32(d + 4), "aborted by the drive:");
    } else if (!c->upload && cmd == 0x60) {
        c->status = CO_SDO_DONE;
    } else if (c->upload && (cmd & 0xE2) == 0x42) { /* expedited upload response */
        c->size = (cmd & 0x01) ? 4u - ((cmd >> 2) & 3u) : 0;
        c->value = co_get_le(d + 4, c->size ? c->size : 4);
        c->status = CO_SDO_DONE;
    } else if (c->upload && (cmd & 0xE2) == 0x40) {
        fail(c, CO_SDO_ABORT_COMMAND, "the drive answered with a segmented transfer (not in the subset):");
    } else {
        c->ignored++; /* not an answer to this request */
    }
    return true;
}

co_sdo_status_t co_sdo_client_process(co_sdo_client_t *c, int64_t dt_us, co_txq_t *tx)
{
    if (c->status == CO_SDO_DONE && c->list && c->list_next < c->list_count) {
        const co_sdo_write_t *w = &c->list[c->list_next++];
        if (send_download(c, w->index, w->subindex, w->value, w->size, tx)) return c->status = CO_SDO_FAILED;
        return c->status; /* its request goes out now: the time before is not its wait */
    }
    if (c->status != CO_SDO_BUSY) return c->status;
    c->waited_us += dt_us;
    if (c->waited_us >= c->timeout_us) {
        co_sdo_push(tx, CO_COB_SDO_RX + c->node, 0x80, c->index, c->subindex, CO_SDO_ABORT_TIMEOUT);
        char why[64];
        snprintf(why, sizeof why, "no answer within %lld ms:", (long long)(c->timeout_us / 1000));
        fail(c, CO_SDO_ABORT_TIMEOUT, why);
    }
    return c->status;
}
