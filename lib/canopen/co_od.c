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

static bool is_bytes(const co_od_entry_t *e) { return e->flags & CO_OD_BYTES; }

uint32_t co_od_capacity(const co_od_entry_t *e) { return is_bytes(e) ? e->capacity : e->size; }

/* The entry an SDO write may change, or the abort code. */
static uint32_t writable(const co_od_t *od, uint16_t index, uint8_t subindex, co_od_entry_t **e)
{
    uint32_t abort = co_od_lookup(od, index, subindex, e);
    if (abort) return abort;
    return ((*e)->flags & CO_OD_W) ? 0 : CO_SDO_ABORT_READ_ONLY;
}

/* A byte object's new value: all of it or nothing. */
static uint32_t store_bytes(co_od_entry_t *e, const uint8_t *data, uint32_t len)
{
    if (len > e->capacity) return CO_SDO_ABORT_TOO_LONG;
    uint32_t abort = e->on_write_bytes ? e->on_write_bytes(e->ctx, e, data, len) : 0;
    if (abort) return abort;
    if (len) memcpy(e->data, data, len);
    e->length = len;
    return 0;
}

static uint32_t store_value(co_od_entry_t *e, uint32_t raw, unsigned len)
{
    if (len && len != e->size) return CO_SDO_ABORT_LENGTH;
    if (e->size < 4) { /* size not given: the low bytes are the value */
        if (!len) raw &= (1u << (8 * e->size)) - 1;
        else if (raw >> (8 * e->size)) return CO_SDO_ABORT_LENGTH;
    }
    uint32_t abort = co_od_check(e, raw);
    if (abort) return abort;
    if (e->on_write && (abort = e->on_write(e->ctx, e, raw))) return abort;
    co_od_set(e, raw);
    return 0;
}

uint32_t co_od_write(const co_od_t *od, uint16_t index, uint8_t subindex, uint32_t raw, unsigned len)
{
    co_od_entry_t *e = NULL;
    uint32_t abort = writable(od, index, subindex, &e);
    if (abort) return abort;
    if (!is_bytes(e)) return store_value(e, raw, len);
    uint8_t b[4];
    co_put_le(b, raw, 4);
    return store_bytes(e, b, len ? len : 4);
}

uint32_t co_od_write_bytes(const co_od_t *od, uint16_t index, uint8_t subindex, const uint8_t *data, uint32_t len)
{
    co_od_entry_t *e = NULL;
    uint32_t abort = writable(od, index, subindex, &e);
    if (abort) return abort;
    if (is_bytes(e)) return store_bytes(e, data, len);
    return len == e->size ? store_value(e, co_get_le(data, len), len) : CO_SDO_ABORT_LENGTH;
}

/* The entry an SDO read may read, or the abort code. */
static uint32_t readable(const co_od_t *od, uint16_t index, uint8_t subindex, co_od_entry_t **e)
{
    uint32_t abort = co_od_lookup(od, index, subindex, e);
    if (abort) return abort;
    return ((*e)->flags & CO_OD_R) ? 0 : CO_SDO_ABORT_WRITE_ONLY;
}

uint32_t co_od_read(const co_od_t *od, uint16_t index, uint8_t subindex, uint32_t *raw, unsigned *len)
{
    co_od_entry_t *e = NULL;
    uint32_t abort = readable(od, index, subindex, &e);
    if (abort) return abort;
    if (!is_bytes(e)) {
        *raw = co_od_get(e);
        *len = e->size;
    } else if (e->length <= 4) {
        *raw = co_get_le(e->data, e->length);
        *len = e->length;
    } else {
        return CO_SDO_ABORT_LENGTH;
    }
    return 0;
}

uint32_t co_od_read_bytes(const co_od_t *od, uint16_t index, uint8_t subindex, uint8_t *buf, uint32_t cap,
                          uint32_t *len)
{
    co_od_entry_t *e = NULL;
    uint32_t abort = readable(od, index, subindex, &e);
    if (abort) return abort;
    uint32_t n = is_bytes(e) ? e->length : e->size;
    if (n > cap) return CO_SDO_ABORT_OUT_OF_MEMORY;
    if (is_bytes(e) && n) memcpy(buf, e->data, n);
    else if (!is_bytes(e)) co_put_le(buf, co_od_get(e), n);
    *len = n;
    return 0;
}
