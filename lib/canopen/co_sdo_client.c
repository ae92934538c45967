/* co_sdo_client.c - expedited and segmented SDO transfers (CiA 301 7.2.4.3), client side. */
#include "canopen/co_sdo_client.h"

#include <stdio.h>
#include <string.h>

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
    c->dest = NULL;
    c->src = NULL;
    c->capacity = c->total = c->offset = c->in_flight = 0;
    c->size_indicated = c->segmented = c->next_due = false;
    c->toggle = 0;
    c->segment = 0;
    return 0;
}

static void send(co_sdo_client_t *c, co_txq_t *tx, uint8_t command, uint32_t data)
{
    co_sdo_push(tx, CO_COB_SDO_RX + c->node, command, c->index, c->subindex, data);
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
    send(c, tx, (uint8_t)(0x23 | (4 - size) << 2), value);
    return 0;
}

int co_sdo_client_download(co_sdo_client_t *c, uint16_t index, uint8_t subindex, uint32_t value, unsigned size,
                           co_txq_t *tx)
{
    if (send_download(c, index, subindex, value, size, tx)) return -1;
    c->list = NULL;
    return 0;
}

int co_sdo_client_download_bytes(co_sdo_client_t *c, uint16_t index, uint8_t subindex, const uint8_t *data,
                                 uint32_t len, co_txq_t *tx)
{
    if (start(c, false, index, subindex)) return -1;
    c->list = NULL;
    c->src = data;
    c->total = c->size = len;
    c->value = 0;
    if (len >= 1 && len <= 4) send(c, tx, (uint8_t)(0x23 | (4 - len) << 2), co_get_le(data, len));
    else send(c, tx, 0x21, len); /* segmented, size indicated */
    return 0;
}

static int start_upload(co_sdo_client_t *c, uint16_t index, uint8_t subindex, uint8_t *buf, uint32_t capacity,
                        co_txq_t *tx)
{
    if (start(c, true, index, subindex)) return -1;
    c->list = NULL;
    c->value = 0;
    c->size = 0;
    c->dest = buf;
    c->capacity = capacity;
    send(c, tx, 0x40, 0);
    return 0;
}

int co_sdo_client_upload(co_sdo_client_t *c, uint16_t index, uint8_t subindex, co_txq_t *tx)
{
    return start_upload(c, index, subindex, NULL, sizeof c->value_bytes, tx);
}

int co_sdo_client_upload_bytes(co_sdo_client_t *c, uint16_t index, uint8_t subindex, uint8_t *buf, uint32_t capacity,
                               co_txq_t *tx)
{
    return start_upload(c, index, subindex, buf, capacity, tx);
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

/* "node 3: SDO download 0x6060:00 (modes of operation)", where a segmented transfer was, and the
 * reason */
static void fail(co_sdo_client_t *c, uint32_t abort, const char *why)
{
    char where[64] = "";
    if (c->segmented) {
        char of[24] = "";
        if (!c->upload || c->size_indicated) snprintf(of, sizeof of, " of %u", (unsigned)c->total);
        snprintf(where, sizeof where, "segment %u after %u%s bytes: ", c->segment + 1, (unsigned)c->offset, of);
    }
    c->status = CO_SDO_FAILED;
    c->abort_code = abort;
    snprintf(c->error, sizeof c->error, "node %u: SDO %s 0x%04X:%02X (%s): %s%s 0x%08X (%s)", c->node,
             c->upload ? "upload" : "download", c->index, c->subindex, co_index_name(c->index), where, why, abort,
             co_sdo_abort_name(abort));
}

/* The request for the next co_sdo_client_process to send. */
static void due(co_sdo_client_t *c, const uint8_t d[8])
{
    memcpy(c->next, d, 8);
    c->next_due = true;
}

/* The client ends the transfer: the server is told. */
static void abort_transfer(co_sdo_client_t *c, uint32_t abort, const char *why)
{
    uint8_t d[8] = { 0x80 };
    co_put_u16(d + 1, c->index);
    d[3] = c->subindex;
    co_put_u32(d + 4, abort);
    due(c, d);
    fail(c, abort, why);
}

static uint8_t *dest(co_sdo_client_t *c) { return c->dest ? c->dest : c->value_bytes; }

static void upload_done(co_sdo_client_t *c, unsigned size)
{
    c->size = size;
    if (!c->dest) c->value = co_get_le(c->value_bytes, size);
    c->status = CO_SDO_DONE;
}

static void upload_answer(co_sdo_client_t *c, uint8_t cmd, const uint8_t *d)
{
    char why[96];
    if (cmd & 0x02) { /* expedited: the whole value is here (4 bytes when the size is not said) */
        unsigned len = (cmd & 0x01) ? 4u - ((cmd >> 2) & 3u) : 4;
        if (len > c->capacity) {
            snprintf(why, sizeof why, "the drive answered %u bytes, more than the buffer's %u:", len,
                     (unsigned)c->capacity);
            return fail(c, CO_SDO_ABORT_TOO_LONG, why); /* the transfer is over: nothing to abort */
        }
        memcpy(dest(c), d + 4, len);
        upload_done(c, len);
        if (!(cmd & 0x01) && !c->dest) c->size = 0; /* a value of a size the server did not say */
        return;
    }
    c->size_indicated = cmd & 0x01;
    c->total = c->size_indicated ? co_get_u32(d + 4) : 0;
    if (c->total > c->capacity) {
        snprintf(why, sizeof why,
                 "the drive announces %u bytes, more than the buffer's %u (abort sent):", (unsigned)c->total,
                 (unsigned)c->capacity);
        return abort_transfer(c, CO_SDO_ABORT_TOO_LONG, why);
    }
    c->segmented = true;
    due(c, (const uint8_t[8]){ 0x60 }); /* the first segment, toggle 0 */
}

static void upload_segment(co_sdo_client_t *c, uint8_t cmd, const uint8_t *seg)
{
    char why[96];
    if (((cmd >> 4) & 1) != c->toggle) return abort_transfer(c, CO_SDO_ABORT_TOGGLE, "wrong toggle bit (abort sent):");
    uint32_t bytes = 7u - ((cmd >> 1) & 7u), len = c->offset + bytes;
    if (len > c->capacity) {
        snprintf(why, sizeof why, "more bytes than the buffer's %u (abort sent):", (unsigned)c->capacity);
        return abort_transfer(c, CO_SDO_ABORT_TOO_LONG, why);
    }
    if (c->size_indicated && len > c->total)
        return abort_transfer(c, CO_SDO_ABORT_TOO_LONG, "more bytes than the drive announced (abort sent):");
    memcpy(dest(c) + c->offset, seg, bytes);
    c->offset = len;
    c->segment++;
    if (!(cmd & 0x01)) {
        c->toggle ^= 1;
        due(c, (const uint8_t[8]){ (uint8_t)(0x60 | c->toggle << 4) });
    } else if (c->size_indicated && len < c->total) {
        abort_transfer(c, CO_SDO_ABORT_TOO_SHORT, "the last segment came early (abort sent):");
    } else {
        upload_done(c, len);
    }
}

/* The next segment of a download, DATA[offset..]: 7 bytes, or what is left and the end. */
static void download_segment(co_sdo_client_t *c)
{
    uint32_t left = c->total - c->offset, bytes = left > 7 ? 7 : left;
    uint8_t d[8] = { (uint8_t)(c->toggle << 4 | (7 - bytes) << 1 | (bytes == left)) };
    if (bytes) memcpy(d + 1, c->src + c->offset, bytes);
    c->in_flight = bytes;
    due(c, d);
}

static void download_answer(co_sdo_client_t *c, uint8_t cmd)
{
    if (c->segmented) { /* a segment's answer */
        if (((cmd >> 4) & 1) != c->toggle)
            return abort_transfer(c, CO_SDO_ABORT_TOGGLE, "wrong toggle bit (abort sent):");
        c->offset += c->in_flight;
        c->in_flight = 0;
        c->segment++;
        c->toggle ^= 1;
    } else if (!c->src || (c->total >= 1 && c->total <= 4)) { /* expedited: done */
        c->status = CO_SDO_DONE;
        return;
    } else {
        c->segmented = true;
    }
    if (c->segment && c->offset == c->total) c->status = CO_SDO_DONE;
    else download_segment(c);
}

bool co_sdo_client_receive(co_sdo_client_t *c, const struct can_frame *f)
{
    if (co_frame_cob(f) != CO_COB_SDO_TX + c->node) return false;
    const uint8_t *d = f->data;
    if (c->status != CO_SDO_BUSY || f->len != 8 || c->next_due) {
        c->ignored++;
        return true;
    }
    uint8_t cmd = d[0], scs = cmd >> 5;
    bool ours = co_get_u16(d + 1) == c->index && d[3] == c->subindex; /* a segment names no object */
    if (cmd == 0x80 && ours) fail(c, co_get_u32(d + 4), "aborted by the drive:");
    else if (c->segmented && c->upload && scs == 0) upload_segment(c, cmd, d + 1);
    else if (c->segmented && !c->upload && scs == 1) download_answer(c, cmd);
    else if (!c->segmented && ours && !c->upload && cmd == 0x60) download_answer(c, cmd);
    else if (!c->segmented && ours && c->upload && scs == 2) upload_answer(c, cmd, d);
    else c->ignored++; /* not an answer to this request */
    return true;
}

co_sdo_status_t co_sdo_client_process(co_sdo_client_t *c, int64_t dt_us, co_txq_t *tx)
{
    if (c->next_due) { /* goes out now: the time before is not its wait */
        co_txq_push(tx, CO_COB_SDO_RX + c->node, 8, c->next);
        c->next_due = false;
        c->waited_us = 0;
        return c->status;
    }
    if (c->status == CO_SDO_DONE && c->list && c->list_next < c->list_count) {
        const co_sdo_write_t *w = &c->list[c->list_next++];
        if (send_download(c, w->index, w->subindex, w->value, w->size, tx)) return c->status = CO_SDO_FAILED;
        return c->status; /* its request goes out now: the time before is not its wait */
    }
    if (c->status != CO_SDO_BUSY) return c->status;
    c->waited_us += dt_us;
    if (c->waited_us >= c->timeout_us) {
        send(c, tx, 0x80, CO_SDO_ABORT_TIMEOUT);
        char why[64];
        snprintf(why, sizeof why, "no answer within %lld ms:", (long long)(c->timeout_us / 1000));
        fail(c, CO_SDO_ABORT_TIMEOUT, why);
    }
    return c->status;
}
