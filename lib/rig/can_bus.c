#include "rig/can_bus.h"
#include <stdio.h>
#include <string.h>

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

/* One node's EDS against the master's node ND: -1 with ERR (the file's line, not yet the key). */
static int check_node(const co_eds_t *eds, const co_master_node_t *nd, const can_rig_t *c, char err[ERR_LEN])
{
    unsigned kbit = (unsigned)(c->bitrate / 1000);
    if (eds->node_id && eds->node_id != nd->id)
        return err_set(err, "%s:%u: [DeviceComissioning] NodeID=%d: the rig's node is %u", eds->path, eds->node_id_line,
                       eds->node_id, nd->id);
    if (eds->baudrate_kbit && eds->baudrate_kbit != kbit)
        return err_set(err, "%s:%u: [DeviceComissioning] Baudrate=%lld: node %u: the rig's bus runs at %u kbit/s",
                       eds->path, eds->baudrate_line, (long long)eds->baudrate_kbit, nd->id, kbit);
    int bit = co_eds_baudrate_bit(kbit);
    if (bit >= 0 && eds->baudrates && !(eds->baudrates & 1u << bit))
        return err_set(err,
                       "%s:%u: [DeviceInfo] BaudRate_%u: node %u: not supported (not 1), and the rig's bus "
                       "runs at %u kbit/s",
                       eds->path, eds->device_info_line, kbit, nd->id, kbit);
    co_eds_use_t use[CO_MASTER_USES_MAX];
    unsigned n = co_master_node_uses(nd, use, CO_MASTER_USES_MAX);
    return co_eds_check_uses(eds, nd->id, use, n, err);
}

int can_bus_check_eds(const co_master_t *m, const can_rig_t *c, char err[ERR_LEN])
{
    for (int i = 0; i < m->num_nodes && i <= c->num_joints; i++) {
        bool gauges = i == c->num_joints;
        const char *path = gauges ? c->gauge_eds : c->joint[i].eds;
        if (!path[0]) continue;
        co_eds_t eds;
        int rc = co_eds_load(&eds, path, err);
        if (rc == 0) {
            rc = check_node(&eds, &m->node[i], c, err);
            co_eds_free(&eds);
        }
        if (rc) {
            if (gauges) return err_wrap(err, "can.gauges.eds");
            return err_wrap(err, "can.joint.%s.eds", c->joint[i].name);
        }
    }
    return 0;
}

/* The value of INDEX:SUB as the node's (1 with it, 0 when the EDS has none). */
static int eds_number(const co_eds_t *eds, uint16_t index, uint8_t sub, int node, int64_t *v, char err[ERR_LEN])
{
    const co_eds_object_t *o = co_eds_find(eds, index, sub);
    return o ? co_eds_number(eds, o, node, v, err) : 0;
}

/* A target's range, symmetric in co_node: -limit .. limit, 0 for none. */
static int eds_limit(const co_eds_t *eds, uint16_t index, int node, int32_t max, int32_t *limit, char err[ERR_LEN])
{
    const co_eds_object_t *o = co_eds_find(eds, index, 0);
    *limit = 0;
    if (!o || (!o->value[CO_EDS_KEY_LOW] && !o->value[CO_EDS_KEY_HIGH])) return 0;
    int64_t lo = 0, hi = 0;
    if (co_eds_key_number(eds, o, CO_EDS_KEY_LOW, node, &lo, err) < 0 ||
        co_eds_key_number(eds, o, CO_EDS_KEY_HIGH, node, &hi, err) < 0)
        return -1;
    if (!o->value[CO_EDS_KEY_LOW] || !o->value[CO_EDS_KEY_HIGH] || lo != -hi || hi <= 0 || hi > max)
        return err_set(err, "%s:%u: [%s] LowLimit..HighLimit: rig-candrive's node takes -L .. L (0 < L <= %d) only",
                       eds->path, o->line, o->section, max);
    *limit = (int32_t)hi;
    return 0;
}

static int node_from_eds(co_node_config_t *nc, const co_eds_t *eds, char err[ERR_LEN])
{
    static co_node_t scratch; /* start-up only: the node as co_node builds it, to compare */
    static co_txq_t tx;
    int node = nc->id;
    int64_t v;
    int rc;
    if ((rc = eds_number(eds, CO_IDX_HB_PRODUCER, 0, node, &v, err)) < 0) return -1;
    if (rc) nc->heartbeat_ms = (uint16_t)v;
    if ((rc = eds_number(eds, CO_IDX_SYNC_PERIOD, 0, node, &v, err)) < 0) return -1;
    if (rc) nc->sync_period_us = (uint32_t)v;
    nc->sync_clock_index = co_eds_find(eds, CAN_RIG_IDX_LOCKSTEP, 0) ? CAN_RIG_IDX_LOCKSTEP : 0;
    if (nc->mode) {
        if ((rc = eds_number(eds, CO_IDX_RPDO_COMM, 5, node, &v, err)) < 0) return -1;
        if (rc) nc->rpdo_timeout_ms = (uint16_t)v;
        if ((rc = eds_number(eds, CO_IDX_MODE, 0, node, &v, err)) < 0) return -1;
        if (rc && v != CO_402_MODE_CSP && v != CO_402_MODE_CSV && v != CO_402_MODE_CST) {
            const co_eds_object_t *o = co_eds_find(eds, CO_IDX_MODE, 0);
            co_eds_key_t k;
            const char *text = co_eds_value_text(o, &k);
            return err_set(err, "%s:%u: [%s] %s=%s: node %d: rig-candrive's drive runs CSP (8), CSV (9) or CST (10)",
                           eds->path, o->key_line[k], o->section, co_eds_key_name(k), text, node);
        }
        if (rc) nc->mode = (int8_t)v;
        int32_t torque, velocity;
        if (eds_limit(eds, CO_IDX_TARGET_TORQUE, node, INT16_MAX, &torque, err) ||
            eds_limit(eds, CO_IDX_TARGET_VELOCITY, node, INT32_MAX, &velocity, err))
            return -1;
        nc->torque_limit = (int16_t)torque;
        nc->velocity_limit = velocity;
    }
    co_node_init(&scratch, nc, &tx);
    co_txq_clear(&tx);
    return co_eds_check_od(eds, &scratch.od, node, err);
}

int can_bus_node_from_eds(co_node_config_t *nc, const char *path, const char *key, char err[ERR_LEN])
{
    co_eds_t eds;
    int rc = co_eds_load(&eds, path, err);
    if (rc == 0) {
        rc = node_from_eds(nc, &eds, err);
        co_eds_free(&eds);
    }
    return rc ? err_wrap(err, "%s", key) : 0;
}
