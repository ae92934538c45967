/* node.h - one virtual CANopen node of rig-candrive: a CiA 402 drive (one actuated joint) or the
 * strain-gauge amplifier (analog inputs 0x6401). Its object dictionary points at its own
 * variables; the SDO server, NMT slave, heartbeat and EMCY producers, SYNC consumer, RPDO (drives)
 * and TPDOs are lib/canopen objects. The plant model behind the drives is main.c's business:
 * the node only holds the values the bus sees. */
#ifndef CANDRIVE_NODE_H
#define CANDRIVE_NODE_H

#include "rig/can_rig.h"
#include "canopen/co_cia402.h"
#include "canopen/co_emcy.h"
#include "canopen/co_heartbeat.h"
#include "canopen/co_nmt.h"
#include "canopen/co_pdo.h"
#include "canopen/co_sdo_server.h"
#include "canopen/co_sync.h"

#define NODE_OD_MAX 96

typedef struct {
    uint8_t id;
    const can_rig_joint_t *joint;       /* NULL: the gauge amplifier */
    const can_rig_t *rig;

    /* the dictionary's variables */
    uint32_t device_type;
    uint16_t controlword, statusword;
    int8_t   mode, mode_display;
    int32_t  position, velocity, target_velocity, target_position;
    int16_t  torque, target_torque;
    uint8_t  analog_count;
    int16_t  analog[CAN_RIG_MAX_GAUGES];
    /* lockstep (CAN_RIG_IDX_LOCKSTEP, written by the master; 0 after reset communication): the
     * SYNC is the drive's clock. The RPDO timeout counts SYNC periods, missed SYNCs are counted
     * by the counter (0x1019) alone: a slow SYNC is no lost one. */
    uint8_t  lockstep, sync_overflow;
    uint32_t sync_counter_missed;       /* SYNCs skipped by the counter */

    co_od_entry_t entry[NODE_OD_MAX];
    co_od_t  od;
    co_sdo_server_t sdo;
    co_nmt_slave_t nmt;
    co_hb_producer_t hb;
    co_emcy_producer_t emcy;
    co_sync_consumer_t sync;
    co_402_drive_t drive;
    co_pdo_t rpdo, tpdo[2];
    int      num_tpdo;
} node_t;

/* A drive for JOINT (node id from it), or the gauge node when JOINT is NULL. Boots: its boot-up
 * frame goes into TX. */
void node_init(node_t *n, const can_rig_t *rig, const can_rig_joint_t *joint, int64_t period_us, co_txq_t *tx);
/* Gives F to every object of the node; true when the node used it. After an NMT reset the
 * communication parameters are back to their defaults. Sets *SYNC when F was a SYNC. */
bool node_receive(node_t *n, const struct can_frame *f, bool *sync, co_txq_t *tx);
/* Advances the node's wall-time timers by DT_US (heartbeat; in real time also the SYNC gap and
 * the RPDO timeout); steps the drive's state machine with its controlword. Returns true when the
 * RPDO timed out (an EMCY went into TX and the drive faulted). */
bool node_process(node_t *n, int64_t dt_us, co_txq_t *tx);
/* A SYNC came (after node_receive said so): in lockstep the RPDO timeout advances one SYNC
 * period (0x1006). Returns true when it timed out, as node_process. */
bool node_sync(node_t *n, co_txq_t *tx);
/* SYNCs missed so far: by the gaps (real time) and by the counter. */
uint32_t node_sync_missed(const node_t *n);
bool node_operational(const node_t *n);
/* The SYNC's TPDOs, from the variables (operational nodes only). */
void node_send_tpdos(node_t *n, co_txq_t *tx);
/* An internal fault: EMCY CODE, drive to Fault (drives only). */
void node_fault(node_t *n, uint16_t code, co_txq_t *tx);

#endif
