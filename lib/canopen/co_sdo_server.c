/* co_sdo_server.c - expedited and segmented SDO (CiA 301 7.2.4.3), server side. */
#include "canopen/co_sdo_server.h"

#include <string.h>

/* client command specifiers (the request's top 3 bits) */
enum { CCS_DOWNLOAD_SEGMENT = 0, CCS_DOWNLOAD = 1, CCS_UPLOAD = 2, CCS_UPLOAD_SEGMENT = 3, CCS_ABORT = 4 };

void co_sdo_server_init(co_sdo_server_t *s, uint8_t node, const co_od_t *od)
{
    *s = (co_sdo_server_t){ .node = node, .od = od, .timeout_us = CO_SDO_SERVER_TIMEOUT_US };
}

static void push(const co_sdo_server_t *s, co_txq_t *tx, const uint8_t d[8])
{
    co_txq_push(tx, CO_COB_SDO_TX + s->node, 8, d);
}

static void begin(co_sdo_server_t *s, co_sdo_server_state_t state, uint32_t size)
{
    s->state = state;
    s->size = size;
    s->toggle = 0;
    s->offset = 0;
    s->idle_us = 0;
}

/* The abort for a value of LEN bytes the entry (CAPACITY) or the buffer cannot take, or 0. */
static uint32_t length_abort(uint32_t capacity, uint32_t len)
{
    if (len > capacity) return CO_SDO_ABORT_TOO_LONG;
    return len > CO_SDO_SERVER_BUF ? CO_SDO_ABORT_OUT_OF_MEMORY : 0;
}

static uint32_t initiate_download(co_sdo_server_t *s, const uint8_t *d, co_txq_t *tx)
{
    uint8_t cmd = d[0];
    bool expedited = cmd & 0x02, size_indicated = cmd & 0x01;
    uint32_t abort = 0;
    if (expedited) {
        unsigned len = size_indicated ? 4u - ((cmd >> 2) & 3u) : 0; /* 0: size not indicated */
        abort = co_od_write(s->od, s->index, s->subindex, co_get_le(d + 4, len ? len : 4), len);
    } else { /* segmented: the entry is checked now, written at the last segment */
        co_od_entry_t *e = NULL;
        uint32_t size = size_indicated ? co_get_u32(d + 4) : 0;
        if (!(abort = co_od_lookup(s->od, s->index, s->subindex, &e)) && !(e->flags & CO_OD_W))
            abort = CO_SDO_ABORT_READ_ONLY;
        if (!abort && !(abort = length_abort(co_od_capacity(e), size))) {
            begin(s, CO_SDO_SERVER_DOWNLOAD, size);
            s->size_indicated = size_indicated;
            s->capacity = co_od_capacity(e);
        }
    }
    if (!abort) co_sdo_push(tx, CO_COB_SDO_TX + s->node, 0x60, s->index, s->subindex, 0);
    return abort;
}

static uint32_t download_segment(co_sdo_server_t *s, const uint8_t *d, co_txq_t *tx)
{
    if (s->state != CO_SDO_SERVER_DOWNLOAD) return CO_SDO_ABORT_COMMAND;
    uint8_t cmd = d[0], toggle = (cmd >> 4) & 1;
    if (toggle != s->toggle) return CO_SDO_ABORT_TOGGLE;
    uint32_t bytes = 7u - ((cmd >> 1) & 7u), len = s->offset + bytes;
    uint32_t abort = length_abort(s->capacity, len);
    if (!abort && s->size_indicated && len > s->size) abort = CO_SDO_ABORT_TOO_LONG;
    if (abort) return abort;
    memcpy(s->buf + s->offset, d + 1, bytes);
    s->offset = len;
    if (cmd & 0x01) { /* the last segment: now the value is whole */
        if (s->size_indicated && len < s->size) return CO_SDO_ABORT_TOO_SHORT;
        if ((abort = co_od_write_bytes(s->od, s->index, s->subindex, s->buf, len))) return abort;
        s->state = CO_SDO_SERVER_IDLE;
    }
    push(s, tx, (const uint8_t[8]){ (uint8_t)(0x20 | toggle << 4) });
    s->toggle ^= 1;
    s->idle_us = 0;
    return 0;
}

static uint32_t initiate_upload(co_sdo_server_t *s, co_txq_t *tx)
{
    uint32_t len = 0, abort = co_od_read_bytes(s->od, s->index, s->subindex, s->buf, sizeof s->buf, &len);
    if (abort) return abort;
    uint32_t cob = CO_COB_SDO_TX + s->node;
    if (len >= 1 && len <= 4) { /* expedited, size indicated */
        co_sdo_push(tx, cob, (uint8_t)(0x43 | (4 - len) << 2), s->index, s->subindex, co_get_le(s->buf, len));
    } else { /* segmented, size indicated (0 bytes too: expedited cannot say 0) */
        co_sdo_push(tx, cob, 0x41, s->index, s->subindex, len);
        begin(s, CO_SDO_SERVER_UPLOAD, len);
    }
    return 0;
}

static uint32_t upload_segment(co_sdo_server_t *s, const uint8_t *d, co_txq_t *tx)
{
    if (s->state != CO_SDO_SERVER_UPLOAD) return CO_SDO_ABORT_COMMAND;
    uint8_t toggle = (d[0] >> 4) & 1;
    if (toggle != s->toggle) return CO_SDO_ABORT_TOGGLE;
    uint32_t bytes = s->size - s->offset > 7 ? 7 : s->size - s->offset;
    bool last = s->offset + bytes == s->size;
    uint8_t out[8] = { (uint8_t)(toggle << 4 | (7 - bytes) << 1 | last) };
    memcpy(out + 1, s->buf + s->offset, bytes);
    push(s, tx, out);
    s->offset += bytes;
    s->toggle ^= 1;
    s->idle_us = 0;
    if (last) s->state = CO_SDO_SERVER_IDLE;
    return 0;
}

bool co_sdo_server_receive(co_sdo_server_t *s, const struct can_frame *f, co_txq_t *tx)
{
    if (co_frame_cob(f) != CO_COB_SDO_RX + s->node) return false;
    if (f->len != 8) {
        s->malformed++;
        return true;
    }
    const uint8_t *d = f->data;
    unsigned ccs = d[0] >> 5;
    if (ccs == CCS_ABORT) { /* the client gave up: no answer, the transfer ends */
        s->client_aborts++;
        s->state = CO_SDO_SERVER_IDLE;
        return true;
    }
    /* every request but a segment names its object and ends a transfer in progress; a segment
     * request's abort names the transfer's object, or the last one (its client may still wait) */
    if (ccs != CCS_DOWNLOAD_SEGMENT && ccs != CCS_UPLOAD_SEGMENT) {
        if (s->state != CO_SDO_SERVER_IDLE) s->superseded++;
        s->state = CO_SDO_SERVER_IDLE;
        s->index = co_get_u16(d + 1);
        s->subindex = d[3];
    }
    uint32_t abort;
    switch (ccs) {
    case CCS_DOWNLOAD: abort = initiate_download(s, d, tx); break;
    case CCS_DOWNLOAD_SEGMENT: abort = download_segment(s, d, tx); break;
    case CCS_UPLOAD: abort = initiate_upload(s, tx); break;
    case CCS_UPLOAD_SEGMENT: abort = upload_segment(s, d, tx); break;
    default: abort = CO_SDO_ABORT_COMMAND; /* block transfers: not in the subset */
    }
    s->requests++;
    if (abort) {
        s->aborts++;
        s->last_abort = abort;
        s->state = CO_SDO_SERVER_IDLE;
        co_sdo_push(tx, CO_COB_SDO_TX + s->node, 0x80, s->index, s->subindex, abort);
    }
    return true;
}

bool co_sdo_server_process(co_sdo_server_t *s, int64_t dt_us, co_txq_t *tx)
{
    if (s->state == CO_SDO_SERVER_IDLE) return false;
    s->idle_us += dt_us;
    if (s->idle_us < s->timeout_us) return false;
    s->timeouts++;
    s->last_abort = CO_SDO_ABORT_TIMEOUT;
    s->state = CO_SDO_SERVER_IDLE;
    co_sdo_push(tx, CO_COB_SDO_TX + s->node, 0x80, s->index, s->subindex, CO_SDO_ABORT_TIMEOUT);
    return true;
}
