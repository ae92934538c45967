/* co_od.h - a small object dictionary: a caller-owned table of entries, each pointing at the
 * caller's own variable (uint8_t/uint16_t/uint32_t or their signed twins, by SIZE), or at the
 * caller's buffer of a byte object (VISIBLE_STRING, OCTET_STRING, DOMAIN: a capacity, and the
 * current length kept in the entry). SDO and PDO read and write through it; the dictionary holds
 * no values of its own.
 *
 *   static uint16_t controlword; static int32_t target; static uint8_t tag[64];
 *   co_od_entry_t e[] = {
 *       CO_OD_VAR(0x6040, 0, CO_OD_RW | CO_OD_PDO, &controlword),
 *       CO_OD_RANGE(0x607A, 0, CO_OD_RW | CO_OD_PDO, &target, -1000000, 1000000),
 *       CO_OD_CONST_STRING(0x1008, 0, "my drive"),
 *       CO_OD_BYTES(0x2110, 0, CO_OD_RW, CO_OD_DOMAIN, tag, sizeof tag, 0),
 *   };
 *   co_od_t od = { e, 4 };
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
    CO_OD_BYTES = 32, /* a byte object: DATA is a buffer of CAPACITY bytes, LENGTH of them current */
};

/* The data types of byte objects (CiA 301 table 44, the index of their DEFTYPE). */
enum { CO_OD_VISIBLE_STRING = 0x09, CO_OD_OCTET_STRING = 0x0A, CO_OD_DOMAIN = 0x0F };

typedef struct co_od_entry co_od_entry_t;
/* Called on an SDO write before the value is stored: returns 0 to accept, or an abort code. */
typedef uint32_t (*co_od_write_fn)(void *ctx, const co_od_entry_t *e, uint32_t value);
/* The same for a byte object, with the LEN bytes that would be stored (the whole new value). */
typedef uint32_t (*co_od_write_bytes_fn)(void *ctx, const co_od_entry_t *e, const uint8_t *data, uint32_t len);

struct co_od_entry {
    uint16_t index;
    uint8_t subindex;
    uint8_t size;            /* bytes: 1, 2 or 4; 0 for a byte object */
    uint8_t flags;           /* CO_OD_* */
    uint8_t type;            /* a byte object's CO_OD_VISIBLE_STRING, _OCTET_STRING or _DOMAIN */
    void *data;              /* the caller's variable, SIZE bytes; a byte object's buffer */
    int64_t min, max;        /* with CO_OD_RANGE */
    co_od_write_fn on_write; /* optional */
    void *ctx;
    /* a byte object: its buffer's size, and how many bytes of it are the value */
    uint32_t capacity, length;
    co_od_write_bytes_fn on_write_bytes; /* optional, called with CTX */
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

/* A byte object of TYPE over BUF (CAP bytes, LEN of them the initial value). */
#define CO_OD_BYTES(idx, sub, access, data_type, buf, cap, len) \
    { \
        .index = (idx), .subindex = (sub), .flags = (uint8_t)((access) | CO_OD_BYTES), .type = (data_type), \
        .data = (buf), .capacity = (cap), .length = (len) \
    }
/* A read-only VISIBLE_STRING over a string literal (without its NUL). Never written: no CO_OD_W,
 * so the cast of the literal's constness is never acted on. */
#define CO_OD_CONST_STRING(idx, sub, literal) \
    CO_OD_BYTES(idx, sub, CO_OD_R, CO_OD_VISIBLE_STRING, (void *)(uintptr_t)("" literal), sizeof(literal) - 1, \
                sizeof(literal) - 1)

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
 * write callback, then store. Returns 0 or an abort code. On a byte object they move up to 4
 * bytes, little-endian (an expedited transfer's): co_od_write stores LEN bytes (4 when 0),
 * co_od_read reads a value of at most 4 bytes (longer: CO_SDO_ABORT_LENGTH). */
uint32_t co_od_write(const co_od_t *od, uint16_t index, uint8_t subindex, uint32_t raw, unsigned len);
uint32_t co_od_read(const co_od_t *od, uint16_t index, uint8_t subindex, uint32_t *raw, unsigned *len);

/* The same as bytes, for any entry (a numeric one's value little-endian, its SIZE bytes): what a
 * segmented transfer moves. co_od_write_bytes stores all LEN bytes or none: a byte object takes
 * up to its capacity (more: CO_SDO_ABORT_TOO_LONG), a numeric entry exactly its size (else
 * CO_SDO_ABORT_LENGTH). co_od_read_bytes copies the value into BUF of CAP bytes (longer:
 * CO_SDO_ABORT_OUT_OF_MEMORY) and says its length in *LEN. */
uint32_t co_od_write_bytes(const co_od_t *od, uint16_t index, uint8_t subindex, const uint8_t *data, uint32_t len);
uint32_t co_od_read_bytes(const co_od_t *od, uint16_t index, uint8_t subindex, uint8_t *buf, uint32_t cap,
                          uint32_t *len);
/* The most bytes an SDO write may bring: a byte object's capacity, a numeric entry's size. */
uint32_t co_od_capacity(const co_od_entry_t *e);

#endif
