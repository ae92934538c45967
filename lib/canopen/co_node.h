/* co_node.h - a CANopen slave node: the objects of lib/canopen put together the way a device
 * runs them, like CANopenNode's CO_t. A node is a CiA 402 drive in a cyclic synchronous mode
 * (controlword + target in RPDO1; statusword + position in TPDO1, velocity + torque in TPDO2) or
 * an analog input node (CiA 404: 0x6401 sub 1..n, int16, four a TPDO). Its dictionary points at
 * the node's own variables; the application (a plant model behind a virtual drive, a test) sets
 * the actual values and reads the targets.
 *
 *   co_node_t n; co_txq_t tx = {0};
 *   co_node_init(&n, &(co_node_config_t){ .id = 1, .mode = CO_402_MODE_CSV, ... }, &tx);
 *   for every frame:  if (co_node_receive(&n, &f) & CO_NODE_RX_SYNC) { co_node_sync(&n);
 *                         n.position = ...; co_node_send_tpdos(&n, &tx); }
 *   every few ms:     co_node_process(&n, dt_us, &next_us);
 *   send what is in tx.
 *
 * Besides its process data every node has its identity as strings (0x1008 device name, 0x1009
 * hardware and 0x100A software version, read-only VISIBLE_STRINGs longer than 4 bytes: read by
 * segmented SDO) and a scratch domain (CO_NODE_IDX_SCRATCH, up to CO_NODE_SCRATCH_MAX bytes,
 * empty at start, kept across NMT resets) that nothing in the node reads: an area to write and
 * read back by SDO (a test of a client's segmented transfers, a tag of the operator's).
 *
 * The node boots (boot-up frame), answers SDO, follows NMT (a reset brings the communication
 * parameters back to their defaults), sends heartbeats, runs its PDOs while operational, faults
 * on an RPDO timeout (EMCY 0x8250) and steps the CiA 402 state machine with the controlword.
 * Optionally a manufacturer object (SYNC_CLOCK_INDEX, u8) puts it on the SYNC clock: the RPDO
 * timeout then counts SYNC periods (0x1006) and missed SYNCs are counted by the SYNC counter
 * (0x1019) alone, so a slow master's SYNC is no lost one; heartbeats stay on the wall clock. */
#ifndef HILRIG_CO_NODE_H
#define HILRIG_CO_NODE_H

#include "canopen/co_cia402.h"
#include "canopen/co_emcy.h"
#include "canopen/co_heartbeat.h"
#include "canopen/co_nmt.h"
#include "canopen/co_pdo.h"
#include "canopen/co_sdo_server.h"
#include "canopen/co_sync.h"

#define CO_NODE_OD_MAX 96
#define CO_NODE_INPUTS_MAX 8 /* two TPDOs of four int16 */
#define CO_NODE_TPDO_MAX 2
#define CO_NODE_IDX_SCRATCH 0x2110 /* DOMAIN, rw */
#define CO_NODE_SCRATCH_MAX 64
/* 0x1008 of a drive and of an input node, 0x1009, 0x100A */
#define CO_NODE_DRIVE_NAME "hilrig virtual CiA 402 drive"
#define CO_NODE_INPUTS_NAME "hilrig virtual CiA 404 analog input"
#define CO_NODE_HW_VERSION "none (virtual device)"
#define CO_NODE_SW_VERSION "hilrig lib/canopen co_node (unversioned)"

typedef struct {
    uint8_t id;
    int8_t mode;               /* CO_402_MODE_*: a drive; 0: an analog input node */
    uint8_t num_inputs;        /* an input node's 0x6401 subs (1..CO_NODE_INPUTS_MAX) */
    uint16_t heartbeat_ms;     /* 0x1017 default */
    uint32_t sync_period_us;   /* 0x1006 default */
    uint16_t rpdo_timeout_ms;  /* drives: 0x1400 sub 5 default */
    int16_t torque_limit;      /* drives: 0x6071 accepts -limit..limit (0: no range) */
    int32_t velocity_limit;    /* drives: 0x60FF accepts -limit..limit (0: no range) */
    uint16_t sync_clock_index; /* the manufacturer object that selects the SYNC clock, 0: none */
} co_node_config_t;

typedef struct {
    co_node_config_t cfg;
    co_txq_t *tx;
    /* the dictionary's variables */
    uint32_t device_type;
    uint16_t controlword, statusword;
    int8_t mode, mode_display;
    int32_t position, velocity, target_velocity, target_position;
    int16_t torque, target_torque;
    uint8_t input_count;
    int16_t input[CO_NODE_INPUTS_MAX];
    uint8_t sync_clock, sync_overflow;    /* both 0 after reset communication */
    uint32_t sync_counter_missed;         /* SYNCs skipped by the counter */
    uint8_t scratch[CO_NODE_SCRATCH_MAX]; /* CO_NODE_IDX_SCRATCH's bytes (its length: the entry's) */

    co_od_entry_t entry[CO_NODE_OD_MAX];
    co_od_t od;
    co_sdo_server_t sdo;
    co_nmt_slave_t nmt;
    co_hb_producer_t hb;
    co_emcy_producer_t emcy;
    co_sync_consumer_t sync;
    co_402_drive_t drive;
    co_pdo_t rpdo, tpdo[CO_NODE_TPDO_MAX];
    int num_tpdo;
} co_node_t;

/* What a frame was to the node (co_node_receive). */
enum { CO_NODE_RX_USED = 1, CO_NODE_RX_SYNC = 2 };

/* Builds the node of CFG; it boots at once (its boot-up frame into TX, where every frame of the
 * node goes). */
void co_node_init(co_node_t *n, const co_node_config_t *cfg, co_txq_t *tx);
bool co_node_is_drive(const co_node_t *n);
bool co_node_operational(const co_node_t *n);
/* Gives F to every object of the node: CO_NODE_RX_USED when one used it, | CO_NODE_RX_SYNC when
 * it was a SYNC (the caller then calls co_node_sync, updates the actual values and sends the
 * TPDOs). */
int co_node_receive(co_node_t *n, const struct can_frame *f);
/* After a SYNC: on the SYNC clock the RPDO timeout advances one period; the drive steps with the
 * controlword the last RPDO brought. True when the RPDO timed out (EMCY sent, drive faulted). */
bool co_node_sync(co_node_t *n);
/* Advances the wall-time timers by DT_US: heartbeat, the SDO server's transfer timeout and, off
 * the SYNC clock, the SYNC gap and the RPDO timeout; steps the drive. *NEXT_US (may be NULL):
 * when the node next needs a call. True when the RPDO timed out, as co_node_sync. */
bool co_node_process(co_node_t *n, int64_t dt_us, int64_t *next_us);
/* The SYNC's TPDOs from the variables into TX (the node's queue, or one the caller delays);
 * nothing unless operational. */
void co_node_send_tpdos(co_node_t *n, co_txq_t *tx);
/* An internal fault: EMCY CODE, and a drive goes to Fault. */
void co_node_fault(co_node_t *n, uint16_t code);
/* SYNCs missed so far: by the gaps (wall clock) and by the counter. */
uint32_t co_node_sync_missed(const co_node_t *n);

#endif
