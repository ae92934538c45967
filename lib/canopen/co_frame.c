/* co_frame.c - names, packing, frame checks, transmit queue. */
#include "canopen/co_frame.h"

#include <string.h>

const char *co_index_name(uint16_t index)
{
    switch (index) {
    case CO_IDX_DEVICE_TYPE: return "device type";
    case CO_IDX_ERROR_REGISTER: return "error register";
    case CO_IDX_SYNC_COB_ID: return "SYNC COB-ID";
    case CO_IDX_SYNC_PERIOD: return "communication cycle period";
    case CO_IDX_DEVICE_NAME: return "manufacturer device name";
    case CO_IDX_HW_VERSION: return "manufacturer hardware version";
    case CO_IDX_SW_VERSION: return "manufacturer software version";
    case CO_IDX_HB_CONSUMER: return "consumer heartbeat time";
    case CO_IDX_HB_PRODUCER: return "producer heartbeat time";
    case CO_IDX_SYNC_OVERFLOW: return "synchronous counter overflow";
    case CO_IDX_CONTROLWORD: return "controlword";
    case CO_IDX_STATUSWORD: return "statusword";
    case CO_IDX_QUICK_STOP_CODE: return "quick stop option code";
    case CO_IDX_MODE: return "modes of operation";
    case CO_IDX_MODE_DISPLAY: return "modes of operation display";
    case CO_IDX_POSITION_ACTUAL: return "position actual value";
    case CO_IDX_VELOCITY_ACTUAL: return "velocity actual value";
    case CO_IDX_TARGET_TORQUE: return "target torque";
    case CO_IDX_TORQUE_ACTUAL: return "torque actual value";
    case CO_IDX_TARGET_POSITION: return "target position";
    case CO_IDX_TARGET_VELOCITY: return "target velocity";
    case CO_IDX_ANALOG_INPUT_16: return "analog input 16-bit";
    }
    if (index >= 0x1400 && index < 0x1600) return "RPDO communication parameter";
    if (index >= 0x1600 && index < 0x1800) return "RPDO mapping parameter";
    if (index >= 0x1800 && index < 0x1A00) return "TPDO communication parameter";
    if (index >= 0x1A00 && index < 0x1C00) return "TPDO mapping parameter";
    if (index >= 0x2000 && index < 0x6000) return "manufacturer-specific object";
    return "object";
}

const char *co_emcy_name(uint16_t code)
{
    switch (code) {
    case CO_EMCY_NO_ERROR: return "error reset or no error";
    case CO_EMCY_CAN_OVERRUN: return "CAN overrun (objects lost)";
    case CO_EMCY_CAN_PASSIVE: return "CAN in error passive mode";
    case CO_EMCY_HEARTBEAT: return "life guard or heartbeat error";
    case CO_EMCY_BUS_OFF_RECOVERED: return "recovered from bus off";
    case CO_EMCY_PDO_LENGTH: return "PDO not processed due to length error";
    case CO_EMCY_RPDO_TIMEOUT: return "RPDO timeout";
    case CO_EMCY_FOLLOWING_ERROR: return "following error";
    }
    switch (code >> 12) { /* the error classes of CiA 301 table 21 */
    case 0x1: return "generic error";
    case 0x2: return "current";
    case 0x3: return "voltage";
    case 0x4: return "temperature";
    case 0x5: return "device hardware";
    case 0x6: return "device software";
    case 0x7: return "additional modules";
    case 0x8: return code >> 8 == 0x81 ? "communication" : code >> 8 == 0x82 ? "protocol error" : "monitoring";
    case 0x9: return "external error";
    case 0xF: return code >> 8 == 0xFF ? "device specific" : "additional functions";
    }
    return "unknown error code";
}

const char *co_sdo_abort_name(uint32_t code)
{
    switch (code) {
    case CO_SDO_ABORT_TOGGLE: return "toggle bit not alternated";
    case CO_SDO_ABORT_TIMEOUT: return "SDO protocol timed out";
    case CO_SDO_ABORT_COMMAND: return "command specifier not valid or unknown";
    case CO_SDO_ABORT_OUT_OF_MEMORY: return "out of memory";
    case CO_SDO_ABORT_UNSUPPORTED: return "unsupported access to an object";
    case CO_SDO_ABORT_WRITE_ONLY: return "attempt to read a write only object";
    case CO_SDO_ABORT_READ_ONLY: return "attempt to write a read only object";
    case CO_SDO_ABORT_NO_OBJECT: return "object does not exist in the object dictionary";
    case CO_SDO_ABORT_NOT_MAPPABLE: return "object cannot be mapped to the PDO";
    case CO_SDO_ABORT_MAP_LENGTH: return "number and length of mapped objects exceed PDO length";
    case CO_SDO_ABORT_LENGTH: return "data type does not match, length of service parameter does not match";
    case CO_SDO_ABORT_TOO_LONG: return "data type does not match, length too high";
    case CO_SDO_ABORT_TOO_SHORT: return "data type does not match, length too low";
    case CO_SDO_ABORT_NO_SUBINDEX: return "sub-index does not exist";
    case CO_SDO_ABORT_RANGE: return "value range of parameter exceeded";
    case 0x06090031u: return "value of parameter written too high";
    case 0x06090032u: return "value of parameter written too low";
    case CO_SDO_ABORT_GENERAL: return "general error";
    case 0x08000020u: return "data cannot be transferred or stored";
    case 0x08000021u: return "data cannot be transferred because of local control";
    case CO_SDO_ABORT_STATE: return "data cannot be transferred because of the present device state";
    }
    return "unknown abort code";
}

uint32_t co_get_le(const uint8_t *p, unsigned size)
{
    uint32_t v = 0;
    for (unsigned i = 0; i < size && i < 4; i++) v |= (uint32_t)p[i] << (8 * i);
    return v;
}

void co_put_le(uint8_t *p, uint32_t v, unsigned size)
{
    for (unsigned i = 0; i < size && i < 4; i++) p[i] = (uint8_t)(v >> (8 * i));
}

int co_frame_cob(const struct can_frame *f)
{
    if (f->can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) return -1;
    if (f->can_id > CAN_SFF_MASK || f->len > CAN_MAX_DLEN) return -1;
    return (int)f->can_id;
}

bool co_frame_heartbeat(const struct can_frame *f, uint8_t *node, uint8_t *state)
{
    int cob = co_frame_cob(f);
    if (cob <= CO_COB_HEARTBEAT || cob > CO_COB_HEARTBEAT + CO_NODE_MAX || f->len != 1) return false;
    *node = (uint8_t)(cob - CO_COB_HEARTBEAT);
    *state = f->data[0];
    return true;
}

bool co_txq_push(co_txq_t *q, uint32_t cob, unsigned len, const uint8_t *data)
{
    if (q->count >= CO_TXQ_SIZE || len > CAN_MAX_DLEN) {
        q->overflows++;
        return false;
    }
    struct can_frame *f = &q->frame[q->count++];
    memset(f, 0, sizeof *f);
    f->can_id = cob & CAN_SFF_MASK;
    f->len = (uint8_t)len;
    if (len) memcpy(f->data, data, len);
    return true;
}

void co_txq_drop_front(co_txq_t *q, unsigned n)
{
    if (n >= q->count) {
        q->count = 0;
        return;
    }
    memmove(q->frame, q->frame + n, (q->count - n) * sizeof q->frame[0]);
    q->count -= n;
}

bool co_sdo_push(co_txq_t *q, uint32_t cob, uint8_t command, uint16_t index, uint8_t subindex, uint32_t data)
{
    uint8_t d[8] = { command };
    co_put_u16(d + 1, index);
    d[3] = subindex;
    co_put_u32(d + 4, data);
    return co_txq_push(q, cob, 8, d);
}
