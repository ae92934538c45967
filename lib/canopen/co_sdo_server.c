/* co_sdo_server.c - expedited SDO (CiA 301 7.2.4.3). */
#include "canopen/co_sdo_server.h"

enum { CCS_DOWNLOAD = 1, CCS_UPLOAD = 2, CCS_ABORT = 4 };

void co_sdo_server_init(co_sdo_server_t *s, uint8_t node, const co_od_t *od)
{
    *s = (co_sdo_server_t){ .node = node, .od = od };
}

static uint32_t download(const co_sdo_server_t *s, const uint8_t *d)
{
    uint8_t cmd = d[0];
    if (!(cmd & 0x02)) return CO_SDO_ABORT_COMMAND;           /* segmented: not in the subset */
    unsigned len = (cmd & 0x01) ? 4u - ((cmd >> 2) & 3u) : 0; /* 0: size not indicated */
    return co_od_write(s->od, co_get_u16(d + 1), d[3], co_get_le(d + 4, len ? len : 4), len);
}

bool co_sdo_server_receive(co_sdo_server_t *s, const struct can_frame *f, co_txq_t *tx)
{
    if (co_frame_cob(f) != CO_COB_SDO_RX + s->node) return false;
    if (f->len != 8) {
        s->malformed++;
        return true;
    }
    const uint8_t *d = f->data;
    uint16_t index = co_get_u16(d + 1);
    uint8_t sub = d[3];
    uint32_t cob = CO_COB_SDO_TX + s->node, abort = 0;
    switch (d[0] >> 5) {
    case CCS_ABORT: /* the client gave up: no answer */ s->client_aborts++; return true;
    case CCS_DOWNLOAD:
        if (!(abort = download(s, d))) co_sdo_push(tx, cob, 0x60, index, sub, 0);
        break;
    case CCS_UPLOAD: {
        uint32_t raw = 0;
        unsigned len = 0;
        if (!(abort = co_od_read(s->od, index, sub, &raw, &len)))
            co_sdo_push(tx, cob, (uint8_t)(0x43 | (4 - len) << 2), index, sub, raw);
        break;
    }
    default: abort = CO_SDO_ABORT_COMMAND;
    }
    s->requests++;
    if (abort) {
        s->aborts++;
        s->last_abort = abort;
        co_sdo_push(tx, cob, 0x80, index, sub, abort);
    }
    return true;
}
