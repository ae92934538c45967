/* co_od.h - a small object dictionary: a caller-owned table of entries, each pointing at the
 * caller's own variable (uint8_t/uint16_t/uint32_t or their signed twins, by SIZE). SDO and PDO
 * read and write through it; the dictionary holds no values of its own.
 *
 *   static uint16_t controlword; static int32_t target;
 *   co_od_entry_t e[] = {
 *       CO_OD_VAR(0x6040, 0, CO_OD_RW | CO_OD_PDO, &controlword),
 *       CO_OD_RANGE(0x607A, 0, CO_OD_RW | CO_OD_PDO, &target, -1000000, 1000000),
 *   };
 *   co_od_t od = { e, 2 };
 * Errors are SDO abort codes (0 = fine), named by co_sdo_abort_name(). */
#ifndef HILRIG_CO_OD_H
#define HILRIG_CO_OD_H

#include <stdbool.h>
#include <stdint.h>

enum {
    CO_OD_R = 1, /* readable */
    CO_OD_W = 2, /* writable */
    CO_OD_RW = 3,
    CO_OD_PDO = 4,    /* may be mapped to a PDO */
    CO_OD_SIGNED = 8, /* the variable is intN_t: range and PDO values are sign-extended */
    CO_OD_RANGE = 16, /* min..max applies to writes (SDO and RPDO) */
};

typedef struct co_od_entry co_od_entry_t;
/* Called on an SDO write before the value is stored: returns 0 to accept, or an abort code. */
typedef uint32_t (*co_od_write_fn)(void *ctx, const co_od_entry_t *e, uint32_t value);

struct co_od_entry {
    uint16_t index;
    uint8_t subindex;
    uint8_t size;            /* bytes: 1, 2 or 4 */
    uint8_t flags;           /* CO_OD_* */
    void *data;              /* the caller's variable, SIZE bytes */
    int64_t min, max;        /* with CO_OD_RANGE */
    co_od_write_fn on_write; /* optional */
    void *ctx;
};

/* An entry for VAR, size and signedness taken from its type (an integer lvalue's address). */
#define CO_OD_SIGNED_OF(ptr) ((__typeof__(*(ptr)))-1 < (__typeof__(*(ptr)))1 ? CO_OD_SIGNED : 0)
#define CO_OD_VAR(idx, sub, access, ptr) \
    { \
        .index = (idx), .subindex = (sub), .size = sizeof *(ptr), .flags = (uint8_t)((access) | CO_OD_SIGNED_OF(ptr)), \
        .data = (ptr) \
    }
#define CO_OD_RANGE(idx, sub, access, ptr, lo, hi) \
    { \
        .index = (idx), .subindex = (sub), .size = sizeof *(ptr), \
        .flags = (uint8_t)((access) | CO_OD_SIGNED_OF(ptr) | CO_OD_RANGE), .data = (ptr), .min = (lo), .max = (hi) \
    }

typedef struct {
    co_od_entry_t *entry;
    unsigned count;
} co_od_t;

co_od_entry_t *co_od_find(const co_od_t *od, uint16_t index, uint8_t subindex);
/* Abort code of the lookup alone: 0, CO_SDO_ABORT_NO_OBJECT, or CO_SDO_ABORT_NO_SUBINDEX. */
uint32_t co_od_lookup(const co_od_t *od, uint16_t index, uint8_t subindex, co_od_entry_t **e);

/* The stored value, zero-extended to 32 bits (raw bits of a signed variable). */
uint32_t co_od_get(const co_od_entry_t *e);
/* The value as a number: sign-extended for CO_OD_SIGNED entries. */
int64_t co_od_number(const co_od_entry_t *e, uint32_t raw);
/* 0 when RAW is within the entry's range (or it has none), else CO_SDO_ABORT_RANGE. */
uint32_t co_od_check(const co_od_entry_t *e, uint32_t raw);
/* Stores without checks (the caller checked). */
void co_od_set(co_od_entry_t *e, uint32_t raw);

/* The SDO services: access rights, length (LEN bytes given; 0 = the entry's own size), range,
 * write callback, then store. Returns 0 or an abort code. */
uint32_t co_od_write(const co_od_t *od, uint16_t index, uint8_t subindex, uint32_t raw, unsigned len);
uint32_t co_od_read(const co_od_t *od, uint16_t index, uint8_t subindex, uint32_t *raw, unsigned *len);

#endif
