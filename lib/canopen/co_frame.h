/* co_frame.h - what every CANopen object shares: COB-IDs, object indices, error and abort codes
 * with readable names, little-endian packing, the frame checks, and the small transmit queue the
 * objects write their frames into (the caller sends them: a socket, or another object in a test).
 *
 * The subset is CiA 301 (NMT, SYNC, EMCY, heartbeat, expedited and segmented SDO, PDO) and
 * CiA 402 (drive state machine, cyclic synchronous modes) on classical CAN with 11-bit
 * identifiers. */
#ifndef HILRIG_CO_FRAME_H
#define HILRIG_CO_FRAME_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <linux/can.h>

#define CO_NODE_MAX 127 /* node-IDs are 1..127 */

/* Function codes: COB-ID = function code + node-ID (NMT and SYNC carry no node). */
enum {
    CO_COB_NMT = 0x000,
    CO_COB_SYNC = 0x080,
    CO_COB_EMCY = 0x080,
    CO_COB_TPDO1 = 0x180,
    CO_COB_TPDO2 = 0x280,
    CO_COB_TPDO3 = 0x380,
    CO_COB_TPDO4 = 0x480,
    CO_COB_RPDO1 = 0x200,
    CO_COB_RPDO2 = 0x300,
    CO_COB_RPDO3 = 0x400,
    CO_COB_RPDO4 = 0x500,
    CO_COB_SDO_TX = 0x580, /* server -> client */
    CO_COB_SDO_RX = 0x600, /* client -> server */
    CO_COB_HEARTBEAT = 0x700,
};
/* PDO number N = 0..3 */
#define CO_COB_TPDO(n, node) (0x180u + 0x100u * (n) + (node))
#define CO_COB_RPDO(n, node) (0x200u + 0x100u * (n) + (node))

/* Object indices used by the subset. */
enum {
    CO_IDX_DEVICE_TYPE = 0x1000,
    CO_IDX_ERROR_REGISTER = 0x1001,
    CO_IDX_SYNC_COB_ID = 0x1005,
    CO_IDX_SYNC_PERIOD = 0x1006, /* communication cycle period, us */
    CO_IDX_DEVICE_NAME = 0x1008, /* manufacturer device name, VISIBLE_STRING */
    CO_IDX_HW_VERSION = 0x1009,  /* manufacturer hardware version, VISIBLE_STRING */
    CO_IDX_SW_VERSION = 0x100A,  /* manufacturer software version, VISIBLE_STRING */
    CO_IDX_HB_CONSUMER = 0x1016, /* sub n: node << 16 | timeout ms */
    CO_IDX_HB_PRODUCER = 0x1017, /* ms */
    CO_IDX_SYNC_OVERFLOW = 0x1019,
    CO_IDX_RPDO_COMM = 0x1400, /* + PDO number */
    CO_IDX_RPDO_MAP = 0x1600,
    CO_IDX_TPDO_COMM = 0x1800,
    CO_IDX_TPDO_MAP = 0x1A00,
    CO_IDX_ANALOG_INPUT_16 = 0x6401, /* CiA 404/401: sub n, int16 */
    CO_IDX_CONTROLWORD = 0x6040,
    CO_IDX_STATUSWORD = 0x6041,
    CO_IDX_QUICK_STOP_CODE = 0x605A,
    CO_IDX_MODE = 0x6060, /* modes of operation */
    CO_IDX_MODE_DISPLAY = 0x6061,
    CO_IDX_POSITION_ACTUAL = 0x6064,
    CO_IDX_VELOCITY_ACTUAL = 0x606C,
    CO_IDX_TARGET_TORQUE = 0x6071,
    CO_IDX_TORQUE_ACTUAL = 0x6077,
    CO_IDX_TARGET_POSITION = 0x607A,
    CO_IDX_TARGET_VELOCITY = 0x60FF,
};

/* EMCY error codes (CiA 301 / 402). */
enum {
    CO_EMCY_NO_ERROR = 0x0000, /* error reset */
    CO_EMCY_GENERIC = 0x1000,
    CO_EMCY_CURRENT = 0x2000,
    CO_EMCY_VOLTAGE = 0x3000,
    CO_EMCY_TEMPERATURE = 0x4000,
    CO_EMCY_DEVICE_HW = 0x5000,
    CO_EMCY_SOFTWARE = 0x6000,
    CO_EMCY_COMMUNICATION = 0x8100,
    CO_EMCY_CAN_OVERRUN = 0x8110,
    CO_EMCY_CAN_PASSIVE = 0x8120,
    CO_EMCY_HEARTBEAT = 0x8130, /* life guard / heartbeat error */
    CO_EMCY_BUS_OFF_RECOVERED = 0x8140,
    CO_EMCY_PDO_LENGTH = 0x8210, /* PDO not processed due to length error */
    CO_EMCY_RPDO_TIMEOUT = 0x8250,
    CO_EMCY_FOLLOWING_ERROR = 0x8611,
    CO_EMCY_EXTERNAL = 0x9000,
};

/* SDO abort codes (CiA 301). */
enum {
    CO_SDO_ABORT_TOGGLE = 0x05030000u,
    CO_SDO_ABORT_TIMEOUT = 0x05040000u,
    CO_SDO_ABORT_COMMAND = 0x05040001u,       /* client/server command specifier not valid */
    CO_SDO_ABORT_OUT_OF_MEMORY = 0x05040005u, /* (the server's buffer) */
    CO_SDO_ABORT_UNSUPPORTED = 0x06010000u,   /* unsupported access to an object */
    CO_SDO_ABORT_WRITE_ONLY = 0x06010001u,    /* attempt to read a write only object */
    CO_SDO_ABORT_READ_ONLY = 0x06010002u,     /* attempt to write a read only object */
    CO_SDO_ABORT_NO_OBJECT = 0x06020000u,
    CO_SDO_ABORT_NOT_MAPPABLE = 0x06040041u,
    CO_SDO_ABORT_MAP_LENGTH = 0x06040042u, /* mapped objects exceed the PDO length */
    CO_SDO_ABORT_LENGTH = 0x06070010u,     /* data type does not match, length mismatch */
    CO_SDO_ABORT_TOO_LONG = 0x06070012u,   /* length of service parameter too high */
    CO_SDO_ABORT_TOO_SHORT = 0x06070013u,  /* length of service parameter too low */
    CO_SDO_ABORT_NO_SUBINDEX = 0x06090011u,
    CO_SDO_ABORT_RANGE = 0x06090030u, /* value range of parameter exceeded */
    CO_SDO_ABORT_GENERAL = 0x08000000u,
    CO_SDO_ABORT_STATE = 0x08000022u, /* not possible in the present device state */
};

/* Readable names for error messages ("" never: unknown values get a generic name). */
const char *co_index_name(uint16_t index);
const char *co_emcy_name(uint16_t code);
const char *co_sdo_abort_name(uint32_t code);

/* Little-endian access to frame data. */
static inline uint16_t co_get_u16(const uint8_t *p) { return (uint16_t)(p[0] | p[1] << 8); }
static inline uint32_t co_get_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}
static inline void co_put_u16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
}
static inline void co_put_u32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; i++) p[i] = (uint8_t)(v >> (8 * i));
}
/* SIZE bytes (1..4), little-endian, zero-extended */
uint32_t co_get_le(const uint8_t *p, unsigned size);
void co_put_le(uint8_t *p, uint32_t v, unsigned size);

/* A frame any CANopen object may read: classical data frame, 11-bit identifier, length 0..8
 * (no RTR, no error frame, no extended id, no DLC 9..15). Its COB-ID, or -1 when it is not one. */
int co_frame_cob(const struct can_frame *f);

/* Heartbeat/boot-up frame (0x701..0x77F, 1 byte): true with the node and the NMT state byte. */
bool co_frame_heartbeat(const struct can_frame *f, uint8_t *node, uint8_t *state);

/* The frames an object produced in one call, for the caller to send in order. */
#define CO_TXQ_SIZE 64
typedef struct {
    struct can_frame frame[CO_TXQ_SIZE];
    unsigned count;
    uint32_t overflows; /* frames refused because the queue was full */
} co_txq_t;

static inline void co_txq_clear(co_txq_t *q) { q->count = 0; }
/* Appends a data frame; false (and counted) when full. DATA may be NULL for LEN 0. */
bool co_txq_push(co_txq_t *q, uint32_t cob, unsigned len, const uint8_t *data);
/* Removes the first N frames (those sent), keeping the rest in order. */
void co_txq_drop_front(co_txq_t *q, unsigned n);

/* An SDO frame (always 8 bytes): command byte, index, subindex, 4 data bytes (a segment frame
 * has no index and subindex: co_txq_push its 8 bytes). */
bool co_sdo_push(co_txq_t *q, uint32_t cob, uint8_t command, uint16_t index, uint8_t subindex, uint32_t data);

#endif
