/* can_bus.h - the rig's CAN section (can_rig.h) as lib/canopen objects, for both ends of the bus:
 * the plant's master (a co_master_t with one CiA 402 drive per actuated joint, in the joints'
 * order, then the strain-gauge amplifier) and each of rig-candrive's virtual nodes (a
 * co_node_config_t). Both take the drives' ranges (CAN_RIG_MAX_*) and the lockstep object
 * (CAN_RIG_IDX_LOCKSTEP, written by the master when C->sync_overflow is set) from can_rig.h, so
 * the two ends cannot disagree on them. */
#ifndef HILRIG_CAN_BUS_H
#define HILRIG_CAN_BUS_H

#include "canopen/co_master.h"
#include "canopen/co_node.h"
#include "rig/can_rig.h"

/* The master of C at a cycle of PERIOD_US on the interface BUS (named in messages; it must
 * outlive M), its frames into TX. Lockstep when C->sync_overflow is set. */
void can_bus_master_init(co_master_t *m, const can_rig_t *c, int64_t period_us, const char *bus, co_txq_t *tx);
/* The virtual node of JOINT (a drive), or of the gauge amplifier when JOINT is NULL. */
co_node_config_t can_bus_node_config(const can_rig_t *c, const can_rig_joint_t *joint, int64_t period_us);

#endif
