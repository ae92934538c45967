/* co_pdo.h - process data objects on SYNC (transmission type 1..240: every n-th SYNC).
 *
 * A PDO maps up to 8 dictionary entries of 8, 16 or 32 bits (64 bits at most) to one frame.
 * Its communication record (0x1400/0x1800 + n: COB-ID, transmission type, event timer) and
 * mapping record (0x1600/0x1A00 + n) are fields of co_pdo_t, so that:
 *  - a slave puts them in its dictionary (co_pdo_od_entries) and a master configures them by
 *    SDO, with the CiA 301 procedure the write callbacks enforce (disable the COB-ID, mapping
 *    count 0, entries, count, enable);
 *  - a master builds the same PDO over a dictionary of its own mirror variables
 *    (co_pdo_set_mapping) and gets the SDO writes that configure the drive's twin
 *    (co_pdo_config_writes).
 * A TPDO (tx = true) is encoded from the dictionary and sent on SYNC; an RPDO is decoded into
 * the dictionary when it arrives: all of its values, or none if the frame's length is not the
 * mapping's or a value is out of its entry's range (counted). The RPDO event timer is the
 * receive timeout (CiA 301 v4.2), watched from the first frame on.
 * Run PDOs only while the node is operational (the caller knows the NMT state). */
#ifndef HILRIG_CO_PDO_H
#define HILRIG_CO_PDO_H

#include "canopen/co_frame.h"
#include "canopen/co_od.h"
#include "canopen/co_sdo_client.h"

#define CO_PDO_MAP_MAX 8
#define CO_PDO_COB_INVALID 0x80000000u /* COB-ID bit 31: PDO not valid */
/* a mapping entry: index, subindex, length in bits */
#define CO_PDO_MAP(index, sub, bits) ((uint32_t)(index) << 16 | (uint32_t)(sub) << 8 | (bits))

typedef struct {
    const co_od_t *od;
    bool tx; /* TPDO of the node that owns OD, else RPDO */
    /* communication record */
    uint8_t comm_count;      /* sub 0 (5) */
    uint32_t cob_id;         /* sub 1 */
    uint8_t trans_type;      /* sub 2: 1..240 */
    uint16_t event_timer_ms; /* sub 5: RPDO receive timeout, 0 = none */
    /* mapping record */
    uint8_t map_count;            /* sub 0 */
    uint32_t map[CO_PDO_MAP_MAX]; /* sub 1..8 */
    /* the mapping resolved against OD */
    co_od_entry_t *mapped[CO_PDO_MAP_MAX];
    uint8_t length; /* bytes */
    uint8_t syncs;  /* since the last transmission */
    int64_t silent_us;
    bool seen, timed_out;
    uint32_t sent, received, wrong_length, out_of_range, timeouts;
} co_pdo_t;

void co_pdo_init(co_pdo_t *p, const co_od_t *od, bool tx, uint32_t cob_id, uint8_t trans_type);
/* Checks and installs a mapping: 0, or the abort code (CO_SDO_ABORT_NO_OBJECT, _NOT_MAPPABLE
 * for an entry without CO_OD_PDO or the wrong access for the direction, _LENGTH when the bits
 * are not the entry's size, _MAP_LENGTH beyond 64 bits); the old mapping stays on failure. */
uint32_t co_pdo_set_mapping(co_pdo_t *p, const uint32_t *map, unsigned count);
bool co_pdo_valid(const co_pdo_t *p);

/* The dictionary entries of both records into OUT (comm index, e.g. 0x1400 + n, and map
 * index); returns how many (13; fewer when MAX is smaller). */
unsigned co_pdo_od_entries(co_pdo_t *p, uint16_t comm_index, uint16_t map_index, co_od_entry_t *out, unsigned max);
/* The SDO downloads that give the remote PDO at COMM_INDEX/MAP_INDEX this PDO's COB-ID,
 * transmission type, timer and mapping, in the order CiA 301 asks; returns how many (at most
 * 7 + CO_PDO_MAP_MAX; fewer when MAX is smaller). */
unsigned co_pdo_config_writes(const co_pdo_t *p, uint16_t comm_index, uint16_t map_index, co_sdo_write_t *out,
                              unsigned max);

/* TPDO: the frame from the current values. False when the PDO is not valid. */
bool co_pdo_encode(const co_pdo_t *p, struct can_frame *f);
/* TPDO: a SYNC came (or, on the master, was sent): sends the PDO when its turn is due. */
bool co_pdo_sync(co_pdo_t *p, co_txq_t *tx);
/* RPDO: true when F is on this PDO's COB-ID (applied, or counted as malformed and ignored). */
bool co_pdo_receive(co_pdo_t *p, const struct can_frame *f);
/* RPDO: advances the receive timeout; true in the call where it expires (once until the next
 * frame comes: recovery clears p->timed_out). */
bool co_pdo_process(co_pdo_t *p, int64_t dt_us);

#endif
