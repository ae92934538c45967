/* co_pdo.c - PDO mapping, encoding, decoding, and its SDO configuration. */
#include "canopen/co_pdo.h"

#include <string.h>

void co_pdo_init(co_pdo_t *p, const co_od_t *od, bool tx, uint32_t cob_id, uint8_t trans_type)
{
    *p = (co_pdo_t){ .od = od, .tx = tx, .comm_count = 5, .cob_id = cob_id, .trans_type = trans_type };
}

bool co_pdo_valid(const co_pdo_t *p)
{
    return !(p->cob_id & CO_PDO_COB_INVALID) && p->trans_type >= 1 && p->trans_type <= 240;
}

uint32_t co_pdo_set_mapping(co_pdo_t *p, const uint32_t *map, unsigned count)
{
    if (count > CO_PDO_MAP_MAX) return CO_SDO_ABORT_MAP_LENGTH;
    co_od_entry_t *mapped[CO_PDO_MAP_MAX];
    unsigned bits = 0;
    for (unsigned i = 0; i < count; i++) {
        uint32_t abort = co_od_lookup(p->od, (uint16_t)(map[i] >> 16), (uint8_t)(map[i] >> 8), &mapped[i]);
        if (abort) return CO_SDO_ABORT_NO_OBJECT;
        const co_od_entry_t *e = mapped[i];
        if (!(e->flags & CO_OD_PDO) || !(e->flags & (p->tx ? CO_OD_R : CO_OD_W))) return CO_SDO_ABORT_NOT_MAPPABLE;
        if ((map[i] & 0xFF) != 8u * e->size) return CO_SDO_ABORT_LENGTH;
        bits += map[i] & 0xFF;
    }
    if (bits > 64) return CO_SDO_ABORT_MAP_LENGTH;
    for (unsigned i = 0; i < count; i++) {
        p->map[i] = map[i];
        p->mapped[i] = mapped[i];
    }
    p->map_count = (uint8_t)count;
    p->length = (uint8_t)(bits / 8);
    return 0;
}

/* SDO writes to the records, following CiA 301's procedure for changing a mapping. */
static uint32_t on_write(void *ctx, const co_od_entry_t *e, uint32_t value)
{
    co_pdo_t *p = ctx;
    bool enabled = !(p->cob_id & CO_PDO_COB_INVALID);
    if (e->data == &p->cob_id) {
        if (value & 0x3FFFF800u) return CO_SDO_ABORT_RANGE; /* 11-bit identifiers only */
        if (enabled && !(value & CO_PDO_COB_INVALID) && value != p->cob_id) return CO_SDO_ABORT_RANGE;
        return 0;
    }
    if (e->data == &p->trans_type) return value >= 1 && value <= 240 ? 0 : CO_SDO_ABORT_RANGE;
    if (e->data == &p->event_timer_ms) return 0;
    if (enabled) return CO_SDO_ABORT_STATE; /* disable the PDO first */
    if (e->data == &p->map_count)
        return value > CO_PDO_MAP_MAX ? CO_SDO_ABORT_MAP_LENGTH : co_pdo_set_mapping(p, p->map, value);
    return p->map_count ? CO_SDO_ABORT_STATE : 0; /* entries: with count 0 */
}

unsigned co_pdo_od_entries(co_pdo_t *p, uint16_t comm_index, uint16_t map_index, co_od_entry_t *out, unsigned max)
{
    co_od_entry_t all[6 + CO_PDO_MAP_MAX] = {
        CO_OD_VAR(comm_index, 0, CO_OD_R, &p->comm_count),  CO_OD_VAR(comm_index, 1, CO_OD_RW, &p->cob_id),
        CO_OD_VAR(comm_index, 2, CO_OD_RW, &p->trans_type), CO_OD_VAR(comm_index, 5, CO_OD_RW, &p->event_timer_ms),
        CO_OD_VAR(map_index, 0, CO_OD_RW, &p->map_count),
    };
    unsigned n = 5;
    for (unsigned i = 0; i < CO_PDO_MAP_MAX; i++)
        all[n++] = (co_od_entry_t)CO_OD_VAR(map_index, (uint8_t)(i + 1), CO_OD_RW, &p->map[i]);
    for (unsigned i = 0; i < n; i++) {
        if (i == 0) continue; /* sub 0 of comm: read-only */
        all[i].on_write = on_write;
        all[i].ctx = p;
    }
    if (n > max) n = max;
    memcpy(out, all, n * sizeof all[0]);
    return n;
}

unsigned co_pdo_config_writes(const co_pdo_t *p, uint16_t comm_index, uint16_t map_index, co_sdo_write_t *out,
                              unsigned max)
{
    co_sdo_write_t all[6 + CO_PDO_MAP_MAX];
    unsigned n = 0;
    all[n++] = (co_sdo_write_t){ comm_index, 1, 4, p->cob_id | CO_PDO_COB_INVALID };
    all[n++] = (co_sdo_write_t){ map_index, 0, 1, 0 };
    for (unsigned i = 0; i < p->map_count; i++)
        all[n++] = (co_sdo_write_t){ map_index, (uint8_t)(i + 1), 4, p->map[i] };
    all[n++] = (co_sdo_write_t){ map_index, 0, 1, p->map_count };
    all[n++] = (co_sdo_write_t){ comm_index, 2, 1, p->trans_type };
    all[n++] = (co_sdo_write_t){ comm_index, 5, 2, p->event_timer_ms };
    all[n++] = (co_sdo_write_t){ comm_index, 1, 4, p->cob_id };
    if (n > max) n = max;
    memcpy(out, all, n * sizeof all[0]);
    return n;
}

bool co_pdo_encode(const co_pdo_t *p, struct can_frame *f)
{
    if (!co_pdo_valid(p)) return false;
    memset(f, 0, sizeof *f);
    f->can_id = p->cob_id & CAN_SFF_MASK;
    f->len = p->length;
    unsigned at = 0;
    for (unsigned i = 0; i < p->map_count; i++) {
        co_put_le(f->data + at, co_od_get(p->mapped[i]), p->mapped[i]->size);
        at += p->mapped[i]->size;
    }
    return true;
}

bool co_pdo_sync(co_pdo_t *p, co_txq_t *tx)
{
    struct can_frame f;
    if (!p->tx || !co_pdo_valid(p) || ++p->syncs < p->trans_type) return false;
    p->syncs = 0;
    co_pdo_encode(p, &f);
    if (!co_txq_push(tx, f.can_id, f.len, f.data)) return false;
    p->sent++;
    return true;
}

bool co_pdo_receive(co_pdo_t *p, const struct can_frame *f)
{
    if (p->tx || !co_pdo_valid(p) || co_frame_cob(f) != (int)(p->cob_id & CAN_SFF_MASK)) return false;
    if (f->len != p->length) {
        p->wrong_length++;
        return true;
    }
    uint32_t raw[CO_PDO_MAP_MAX];
    unsigned at = 0;
    for (unsigned i = 0; i < p->map_count; i++) { /* all values checked, then stored */
        raw[i] = co_get_le(f->data + at, p->mapped[i]->size);
        at += p->mapped[i]->size;
        if (co_od_check(p->mapped[i], raw[i])) {
            p->out_of_range++;
            return true;
        }
    }
    for (unsigned i = 0; i < p->map_count; i++) co_od_set(p->mapped[i], raw[i]);
    p->received++;
    p->seen = true;
    p->timed_out = false;
    p->silent_us = 0;
    return true;
}

bool co_pdo_process(co_pdo_t *p, int64_t dt_us)
{
    if (p->tx || !p->event_timer_ms || !p->seen || p->timed_out) return false;
    p->silent_us += dt_us;
    if (p->silent_us <= (int64_t)p->event_timer_ms * 1000) return false;
    p->timed_out = true;
    p->timeouts++;
    return true;
}
