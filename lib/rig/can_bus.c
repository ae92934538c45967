#include "rig/can_bus.h"

void can_bus_master_init(co_master_t *m, const can_rig_t *c, int64_t period_us, const char *bus, co_txq_t *tx)
{
    co_master_config_t cfg = {
        .bus = bus,
        .bitrate = (uint32_t)c->bitrate,
        .period_us = period_us,
        .boot_timeout_ms = c->boot_timeout_ms,
        .sdo_timeout_ms = c->sdo_timeout_ms,
        .transition_timeout_ms = c->transition_timeout_ms,
        .tpdo_timeout_ms = c->tpdo_timeout_ms,
        .heartbeat_ms = (uint16_t)c->heartbeat_ms,
        .heartbeat_timeout_ms = (uint16_t)c->heartbeat_timeout_ms,
        .rpdo_timeout_ms = (uint16_t)c->rpdo_timeout_ms,
        .lockstep = c->sync_overflow != 0,
        .sync_overflow = c->sync_overflow,
        .sync_clock_index = CAN_RIG_IDX_LOCKSTEP,
    };
    co_master_init(m, &cfg, tx);
    for (int j = 0; j < c->num_joints; j++)
        co_master_add_drive(m, (uint8_t)c->joint[j].node, c->joint[j].mode, CAN_RIG_MAX_PERMILLE, CAN_RIG_MAX_VELOCITY);
    if (c->num_gauges) co_master_add_inputs(m, (uint8_t)c->gauge_node, (unsigned)c->num_gauges);
}

co_node_config_t can_bus_node_config(const can_rig_t *c, const can_rig_joint_t *joint, int64_t period_us)
{
    return (co_node_config_t){
        .id = (uint8_t)(joint ? joint->node : c->gauge_node),
        .mode = joint ? joint->mode : 0,
        .num_inputs = joint ? 0 : (uint8_t)c->num_gauges,
        .heartbeat_ms = (uint16_t)c->heartbeat_ms,
        .sync_period_us = (uint32_t)period_us,
        .rpdo_timeout_ms = (uint16_t)c->rpdo_timeout_ms,
        .torque_limit = CAN_RIG_MAX_PERMILLE,
        .velocity_limit = CAN_RIG_MAX_VELOCITY,
        .sync_clock_index = CAN_RIG_IDX_LOCKSTEP,
    };
}
