#include "node.h"
#include <string.h>

/* CiA 301 0x1000: device profile in the low word; 0x0192 = 402 (drives), 0x0194 = 404 (measuring
 * devices); 0x0002 in the high word: servo drive. */
#define DEVICE_DRIVE 0x00020192u
#define DEVICE_GAUGE 0x00000194u

static uint32_t target_map(const node_t *n)
{
    switch (n->mode) {
    case CO_402_MODE_CST: return CO_PDO_MAP(CO_IDX_TARGET_TORQUE, 0, 16);
    case CO_402_MODE_CSP: return CO_PDO_MAP(CO_IDX_TARGET_POSITION, 0, 32);
    default:              return CO_PDO_MAP(CO_IDX_TARGET_VELOCITY, 0, 32);
    }
}

/* The communication defaults (and after reset communication): the predefined connection set,
 * synchronous on every SYNC, the mapping the configured mode wants. */
static void comm_defaults(node_t *n, int64_t period_us)
{
    uint8_t id = n->id;
    co_hb_producer_init(&n->hb, id, (uint16_t)n->rig->heartbeat_ms);
    co_emcy_producer_init(&n->emcy, id);
    co_sync_consumer_init(&n->sync, (uint32_t)period_us);
    n->lockstep = n->sync_overflow = 0;
    if (n->joint) {
        co_pdo_init(&n->rpdo, &n->od, false, CO_COB_RPDO(0, id), 1);
        uint32_t rmap[] = { CO_PDO_MAP(CO_IDX_CONTROLWORD, 0, 16), target_map(n) };
        co_pdo_set_mapping(&n->rpdo, rmap, 2);
        n->rpdo.event_timer_ms = (uint16_t)n->rig->rpdo_timeout_ms;
        co_pdo_init(&n->tpdo[0], &n->od, true, CO_COB_TPDO(0, id), 1);
        co_pdo_init(&n->tpdo[1], &n->od, true, CO_COB_TPDO(1, id), 1);
        uint32_t t0[] = { CO_PDO_MAP(CO_IDX_STATUSWORD, 0, 16), CO_PDO_MAP(CO_IDX_POSITION_ACTUAL, 0, 32) };
        uint32_t t1[] = { CO_PDO_MAP(CO_IDX_VELOCITY_ACTUAL, 0, 32), CO_PDO_MAP(CO_IDX_TORQUE_ACTUAL, 0, 16) };
        co_pdo_set_mapping(&n->tpdo[0], t0, 2);
        co_pdo_set_mapping(&n->tpdo[1], t1, 2);
        n->num_tpdo = 2;
    } else {
        n->num_tpdo = (n->analog_count + 3) / 4;
        for (int t = 0; t < n->num_tpdo; t++) {
            co_pdo_init(&n->tpdo[t], &n->od, true, CO_COB_TPDO(t, id), 1);
            uint32_t map[4];
            unsigned count = 0;
            for (int g = 4 * t; g < n->analog_count && g < 4 * t + 4; g++)
                map[count++] = CO_PDO_MAP(CO_IDX_ANALOG_INPUT_16, g + 1, 16);
            co_pdo_set_mapping(&n->tpdo[t], map, count);
        }
    }
}

static void add(node_t *n, co_od_entry_t e) { if (n->od.count < NODE_OD_MAX) n->od.entry[n->od.count++] = e; }

/* 0x6060: the drive runs the new mode from the next SYNC on (CST only on a torque model is the
 * configuration's business: can_rig_check). */
static uint32_t on_mode(void *ctx, const co_od_entry_t *e, uint32_t value)
{
    node_t *n = ctx;
    n->mode_display = (int8_t)value;
    return 0;
}

void node_init(node_t *n, const can_rig_t *rig, const can_rig_joint_t *joint, int64_t period_us, co_txq_t *tx)
{
    memset(n, 0, sizeof *n);
    n->rig = rig;
    n->joint = joint;
    n->id = (uint8_t)(joint ? joint->node : rig->gauge_node);
    n->od = (co_od_t){ n->entry, 0 };
    n->device_type = joint ? DEVICE_DRIVE : DEVICE_GAUGE;
    add(n, (co_od_entry_t)CO_OD_VAR(CO_IDX_DEVICE_TYPE, 0, CO_OD_R, &n->device_type));
    add(n, (co_od_entry_t)CO_OD_VAR(CO_IDX_ERROR_REGISTER, 0, CO_OD_R, &n->emcy.error_register));
    add(n, (co_od_entry_t)CO_OD_RANGE(CO_IDX_SYNC_COB_ID, 0, CO_OD_RW, &n->sync.cob_id, 0x080, 0x080));
    add(n, (co_od_entry_t)CO_OD_VAR(CO_IDX_SYNC_PERIOD, 0, CO_OD_RW, &n->sync.period_us));
    add(n, (co_od_entry_t)CO_OD_VAR(CO_IDX_HB_PRODUCER, 0, CO_OD_RW, &n->hb.period_ms));
    add(n, (co_od_entry_t)CO_OD_RANGE(CO_IDX_SYNC_OVERFLOW, 0, CO_OD_RW, &n->sync_overflow, 0, 240));
    add(n, (co_od_entry_t)CO_OD_RANGE(CAN_RIG_IDX_LOCKSTEP, 0, CO_OD_RW, &n->lockstep, 0, 1));
    if (joint) {
        n->mode = n->mode_display = joint->mode;
        add(n, (co_od_entry_t)CO_OD_VAR(CO_IDX_CONTROLWORD, 0, CO_OD_RW | CO_OD_PDO, &n->controlword));
        add(n, (co_od_entry_t)CO_OD_VAR(CO_IDX_STATUSWORD, 0, CO_OD_R | CO_OD_PDO, &n->statusword));
        co_od_entry_t mode = CO_OD_RANGE(CO_IDX_MODE, 0, CO_OD_RW, &n->mode, CO_402_MODE_CSP, CO_402_MODE_CST);
        mode.on_write = on_mode;
        mode.ctx = n;
        add(n, mode);
        add(n, (co_od_entry_t)CO_OD_VAR(CO_IDX_MODE_DISPLAY, 0, CO_OD_R, &n->mode_display));
        add(n, (co_od_entry_t)CO_OD_VAR(CO_IDX_POSITION_ACTUAL, 0, CO_OD_R | CO_OD_PDO, &n->position));
        add(n, (co_od_entry_t)CO_OD_VAR(CO_IDX_VELOCITY_ACTUAL, 0, CO_OD_R | CO_OD_PDO, &n->velocity));
        add(n, (co_od_entry_t)CO_OD_VAR(CO_IDX_TORQUE_ACTUAL, 0, CO_OD_R | CO_OD_PDO, &n->torque));
        add(n, (co_od_entry_t)CO_OD_RANGE(CO_IDX_TARGET_TORQUE, 0, CO_OD_RW | CO_OD_PDO, &n->target_torque,
                                          -CAN_RIG_MAX_PERMILLE, CAN_RIG_MAX_PERMILLE));
        add(n, (co_od_entry_t)CO_OD_RANGE(CO_IDX_TARGET_VELOCITY, 0, CO_OD_RW | CO_OD_PDO, &n->target_velocity,
                                          -CAN_RIG_MAX_VELOCITY, CAN_RIG_MAX_VELOCITY));
        add(n, (co_od_entry_t)CO_OD_VAR(CO_IDX_TARGET_POSITION, 0, CO_OD_RW | CO_OD_PDO, &n->target_position));
        co_402_drive_init(&n->drive);
    } else {
        n->analog_count = (uint8_t)rig->num_gauges;
        add(n, (co_od_entry_t)CO_OD_VAR(CO_IDX_ANALOG_INPUT_16, 0, CO_OD_R, &n->analog_count));
        for (int g = 0; g < rig->num_gauges; g++)
            add(n, (co_od_entry_t)CO_OD_VAR(CO_IDX_ANALOG_INPUT_16, g + 1, CO_OD_R | CO_OD_PDO, &n->analog[g]));
    }
    comm_defaults(n, period_us);
    if (joint) n->od.count += co_pdo_od_entries(&n->rpdo, CO_IDX_RPDO_COMM, CO_IDX_RPDO_MAP, n->entry + n->od.count,
                                                NODE_OD_MAX - n->od.count);
    for (int t = 0; t < n->num_tpdo; t++)
        n->od.count += co_pdo_od_entries(&n->tpdo[t], (uint16_t)(CO_IDX_TPDO_COMM + t), (uint16_t)(CO_IDX_TPDO_MAP + t),
                                         n->entry + n->od.count, NODE_OD_MAX - n->od.count);
    co_sdo_server_init(&n->sdo, n->id, &n->od);
    co_nmt_slave_init(&n->nmt, n->id, tx);
    n->statusword = n->joint ? co_402_statusword(n->drive.state) : 0;
}

bool node_operational(const node_t *n) { return n->nmt.state == CO_NMT_OPERATIONAL; }

bool node_receive(node_t *n, const struct can_frame *f, bool *sync, co_txq_t *tx)
{
    bool used = false;
    if (co_nmt_slave_receive(&n->nmt, f, tx)) {
        used = true;
        if (n->nmt.reset) {                /* back to the defaults; the PDO objects keep their place in the OD */
            comm_defaults(n, n->sync.period_us);
            n->nmt.reset = 0;
        }
    }
    used |= co_sdo_server_receive(&n->sdo, f, tx);
    uint8_t before = n->sync.counter;
    if (co_sync_consumer_receive(&n->sync, f)) {
        *sync = true;
        used = true;
        /* the counter runs 1..overflow: a jump is SYNCs lost (the first one only starts it) */
        if (n->sync_overflow >= 2 && f->len == 1 && before)
            n->sync_counter_missed += (uint32_t)((n->sync.counter - before - 1 + 2 * n->sync_overflow) % n->sync_overflow);
    }
    if (n->joint && node_operational(n)) used |= co_pdo_receive(&n->rpdo, f);
    return used;
}

void node_fault(node_t *n, uint16_t code, co_txq_t *tx)
{
    co_emcy_producer_send(&n->emcy, code, NULL, tx);
    if (n->joint) co_402_drive_fault(&n->drive, code);
}

bool node_process(node_t *n, int64_t dt_us, co_txq_t *tx)
{
    co_hb_producer_process(&n->hb, dt_us, (uint8_t)n->nmt.state, tx);
    if (!n->lockstep) co_sync_consumer_process(&n->sync, dt_us);
    if (!n->joint) return false;
    bool timeout = !n->lockstep && node_operational(n) && co_pdo_process(&n->rpdo, dt_us);
    if (timeout) node_fault(n, CO_EMCY_RPDO_TIMEOUT, tx);
    /* the drive brakes at once (no ramp): a quick stop or fault reaction ends in the same step */
    co_402_drive_step(&n->drive, n->controlword, true);
    n->statusword = co_402_statusword(n->drive.state) | CO_402_SW_REMOTE;
    return timeout;
}

bool node_sync(node_t *n, co_txq_t *tx)
{
    bool timeout = n->joint && n->lockstep && node_operational(n) && co_pdo_process(&n->rpdo, n->sync.period_us);
    if (timeout) node_fault(n, CO_EMCY_RPDO_TIMEOUT, tx);
    return timeout;
}

uint32_t node_sync_missed(const node_t *n) { return co_sync_consumer_missed(&n->sync) + n->sync_counter_missed; }

void node_send_tpdos(node_t *n, co_txq_t *tx)
{
    if (!node_operational(n)) return;
    for (int t = 0; t < n->num_tpdo; t++) co_pdo_sync(&n->tpdo[t], tx);
}
