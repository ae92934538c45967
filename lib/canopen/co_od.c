/* co_od.c - lookup, typed access, and the checks of an SDO write. */
#include "canopen/co_od.h"
#include "canopen/co_frame.h"

#include <string.h>

co_od_entry_t *co_od_find(const co_od_t *od, uint16_t index, uint8_t subindex)
{
    co_od_entry_t *e = NULL;
    return co_od_lookup(od, index, subindex, &e) ? NULL : e;
}

uint32_t co_od_lookup(const co_od_t *od, uint16_t index, uint8_t subindex, co_od_entry_t **e)
{
    bool index_seen = false;
    for (unsigned i = 0; i < od->count; i++) {
        if (od->entry[i].index != index) continue;
        index_seen = true;
        if (od->entry[i].subindex == subindex) {
            *e = &od->entry[i];
            return 0;
        }
    }
    return index_seen ? CO_SDO_ABORT_NO_SUBINDEX : CO_SDO_ABORT_NO_OBJECT;
}

uint32_t co_od_get(const co_od_entry_t *e)
{
    switch (e->size) {
    case 1: return *(const uint8_t *)e->data;
    case 2: return *(const uint16_t *)e->data;
    case 4: return *(const uint32_t *)e->data;
    }
    return 0;
}

void co_od_set(co_od_entry_t *e, uint32_t raw)
{
    switch (e->size) {
    case 1: *(uint8_t *)e->data = (uint8_t)raw; break;
    case 2: *(uint16_t *)e->data = (uint16_t)raw; break;
    case 4: *(uint32_t *)e->data = raw; break;
    }
}

int64_t co_od_number(const co_od_entry_t *e, uint32_t raw)
{
    if (!(e->flags & CO_OD_SIGNED)) return raw;
    switch (e->size) {
    case 1: return (int8_t)raw;
    case 2: return (int16_t)raw;
    default: return (int32_t)raw;
    }
}

uint32_t co_od_check(const co_od_entry_t *e, uint32_t raw)
{
    if (!(e->flags & CO_OD_RANGE)) return 0;
    int64_t v = co_od_number(e, raw);
    return v < e->min || v > e->max ? CO_SDO_ABORT_RANGE : 0;
}

uint32_t co_od_write(const co_od_t *od, uint16_t index, uint8_t subindex, uint32_t raw, unsigned len)
{
    co_od_entry_t *e = NULL;
    uint32_t abort = co_od_lookup(od, index, subindex, &e);
    if (abort) return abort;
    if (!(e->flags & CO_OD_W)) return CO_SDO_ABORT_READ_ONLY;
    if (len && len != e->size) return CO_SDO_ABORT_LENGTH;
    if (e->size < 4) { /* size not given: the low bytes are the value */
        if (!len) raw &= (1u << (8 * e->size)) - 1;
        else if (raw >> (8 * e->size)) return CO_SDO_ABORT_LENGTH;
    }
    if ((abort = co_od_check(e, raw))) return abort;
    if (e->on_write && (abort = e->on_write(e->ctx, e, raw))) return abort;
    co_od_set(e, raw);
    return 0;
}

uint32_t co_od_read(const co_od_t *od, uint16_t index, uint8_t subindex, uint32_t *raw, unsigned *len)
{
    co_od_entry_t *e = NULL;
    uint32_t abort = co_od_lookup(od, index, subindex, &e);
    if (abort) return abort;
    if (!(e->flags & CO_OD_R)) return CO_SDO_ABORT_WRITE_ONLY;
    *raw = co_od_get(e);
    *len = e->size;
    return 0;
}
