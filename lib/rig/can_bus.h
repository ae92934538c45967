/* can_bus.h - the rig's CAN section (can_rig.h) as lib/canopen objects, for both ends of the bus:
 * the plant's master (a co_master_t with one CiA 402 drive per actuated joint, in the joints'
 * order, then the strain-gauge amplifier) and each of rig-candrive's virtual nodes (a
 * co_node_config_t). Both take the drives' ranges (CAN_RIG_MAX_*) and the lockstep object
 * (CAN_RIG_IDX_LOCKSTEP, written by the master when C->sync_overflow is set) from can_rig.h, so
 * the two ends cannot disagree on them. */
#ifndef HILRIG_CAN_BUS_H
#define HILRIG_CAN_BUS_H

#include "canopen/co_eds.h"
#include "canopen/co_master.h"
#include "canopen/co_node.h"
#include "rig/can_rig.h"

/* The master of C at a cycle of PERIOD_US on the interface BUS (named in messages; it must
 * outlive M), its frames into TX. Lockstep when C->sync_overflow is set. */
void can_bus_master_init(co_master_t *m, const can_rig_t *c, int64_t period_us, const char *bus, co_txq_t *tx);
/* The virtual node of JOINT (a drive), or of the gauge amplifier when JOINT is NULL. */
co_node_config_t can_bus_node_config(const can_rig_t *c, const can_rig_joint_t *joint, int64_t period_us);

/* The EDS (or DCF) each node of C names (can.joint.NAME.eds, can.gauges.eds) against what the
 * master M (can_bus_master_init of C) will do to the node, before the bus is opened: the file reads
 * (co_eds_load), a DCF's NodeID and Baudrate are the rig's, [DeviceInfo] allows the rig's bit rate,
 * and every SDO write and PDO mapping passes co_eds_check_uses. 0, or -1 with one line naming the
 * key, the file:line, the node and the object:
 *   can.joint.R1.eds: config/eds/x.eds:203: [6060] AccessType=ro: node 1: 0x6060:0 (Modes of
 *   operation) is not writable: the master writes it by SDO (9) */
int can_bus_check_eds(const co_master_t *m, const can_rig_t *c, char err[ERR_LEN]);

/* rig-candrive's node NC built from the EDS at PATH (KEY names where it was given, for messages):
 * the values co_node takes from its configuration are the EDS's (DCF: ParameterValue, else
 * DefaultValue): 0x1017 heartbeat, 0x1006 SYNC period, a drive's 0x1400 sub 5 RPDO timeout and
 * 0x6060 mode, the symmetric limits of 0x6071 and 0x60FF; the SYNC-clock object only when the EDS
 * has 0x2100. Then the node's dictionary, as co_node builds it, must be the EDS's entry by entry
 * (co_eds_check_od). 0, or -1 with one line naming the key, the file:line, the node and the object. */
int can_bus_node_from_eds(co_node_config_t *nc, const char *path, const char *key, char err[ERR_LEN]);

#endif
