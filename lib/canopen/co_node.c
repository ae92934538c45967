#include "canopen/co_node.h"
#include <string.h>

/* CiA 301 0x1000: device profile in the low word; 0x0192 = 402 (drives), 0x0194 = 404 (measuring
 * devices); 0x0002 in the high word: servo drive. */
#define DEVICE_DRIVE 0x00020192u
#define DEVICE_INPUTS 0x00000194u

bool co_node_is_drive(const co_node_t *n) { return n->cfg.mode != 0; }
bool co_node_operational(const co_node_t *n) { return n->nmt.state == CO_NMT_OPERATIONAL; }

static uint32_t target_map(const co_node_t *n)
{
    switch (n->mode) {
    case CO_402_MODE_CST: return CO_PDO_MAP(CO_IDX_TARGET_TORQUE, 0, 16);
    case CO_402_MODE_CSP: return CO_PDO_MAP(CO_IDX_TARGET_POSITION, 0, 32);
    default: return CO_PDO_MAP(CO_IDX_TARGET_VELOCITY, 0, 32);
    }
}

/* The communication defaults (and after reset communication): the predefined connection set,
 * synchronous on every SYNC, the mapping the configured mode wants. */
static void comm_defaults(co_node_t *n, uint32_t period_us)
{
    uint8_t id = n->cfg.id;
    co_hb_producer_init(&n->hb, id, n->cfg.heartbeat_ms);
    co_emcy_producer_init(&n->emcy, id);
    co_sync_consumer_init(&n->sync, period_us);
    n->sync_clock = n->sync_overflow = 0;
    if (co_node_is_drive(n)) {
        co_pdo_init(&n->rpdo, &n->od, false, CO_COB_RPDO(0, id), 1);
        uint32_t rmap[] = { CO_PDO_MAP(CO_IDX_CONTROLWORD, 0, 16), target_map(n) };
        co_pdo_set_mapping(&n->rpdo, rmap, 2);
        n->rpdo.event_timer_ms = n->cfg.rpdo_timeout_ms;
        co_pdo_init(&n->tpdo[0], &n->od, true, CO_COB_TPDO(0, id), 1);
        co_pdo_init(&n->tpdo[1], &n->od, true, CO_COB_TPDO(1, id), 1);
        uint32_t t0[] = { CO_PDO_MAP(CO_IDX_STATUSWORD, 0, 16), CO_PDO_MAP(CO_IDX_POSITION_ACTUAL, 0, 32) };
        uint32_t t1[] = { CO_PDO_MAP(CO_IDX_VELOCITY_ACTUAL, 0, 32), CO_PDO_MAP(CO_IDX_TORQUE_ACTUAL, 0, 16) };
        co_pdo_set_mapping(&n->tpdo[0], t0, 2);
        co_pdo_set_mapping(&n->tpdo[1], t1, 2);
        n->num_tpdo = 2;
    } else {
        n->num_tpdo = (n->input_count + 3) / 4;
        for (int t = 0; t < n->num_tpdo; t++) {
            co_pdo_init(&n->tpdo[t], &n->od, true, CO_COB_TPDO(t, id), 1);
            uint32_t map[4];
            unsigned count = 0;
            for (int g = 4 * t; g < n->input_count && g < 4 * t + 4; g++)
                map[count++] = CO_PDO_MAP(CO_IDX_ANALOG_INPUT_16, g + 1, 16);
            co_pdo_set_mapping(&n->tpdo[t], map, count);
        }
    }
}

static void add(co_node_t *n, co_od_entry_t e)
{
    if (n->od.count < CO_NODE_OD_MAX) n->od.entry[n->od.count++] = e;
}

/* A target within +-LIMIT, or any value when LIMIT is 0. */
static co_od_entry_t target_entry(uint16_t index, int16_t *v16, int32_t *v32, int32_t limit)
{
    co_od_entry_t e = v16 ? (co_od_entry_t)CO_OD_VAR(index, 0, CO_OD_RW | CO_OD_PDO, v16)
                          : (co_od_entry_t)CO_OD_VAR(index, 0, CO_OD_RW | CO_OD_PDO, v32);
    if (limit) {
        e.flags |= CO_OD_RANGE;
        e.min = -limit;
        e.max = limit;
    }
    return e;
}

/* 0x6060: the drive runs the new mode from the next SYNC on. */
static uint32_t on_mode(void *ctx, const co_od_entry_t *e, uint32_t value)
{
    co_node_t *n = ctx;
    n->mode_display = (int8_t)value;
    return 0;
}

void co_node_init(co_node_t *n, const co_node_config_t *cfg, co_txq_t *tx)
{
    memset(n, 0, sizeof *n);
    n->cfg = *cfg;
    n->tx = tx;
    n->od = (co_od_t){ n->entry, 0 };
    bool drive = co_node_is_drive(n);
    n->device_type = drive ? DEVICE_DRIVE : DEVICE_INPUTS;
    add(n, (co_od_entry_t)CO_OD_VAR(CO_IDX_DEVICE_TYPE, 0, CO_OD_R, &n->device_type));
    add(n, (co_od_entry_t)CO_OD_VAR(CO_IDX_ERROR_REGISTER, 0, CO_OD_R, &n->emcy.error_register));
    add(n, (co_od_entry_t)CO_OD_RANGE(CO_IDX_SYNC_COB_ID, 0, CO_OD_RW, &n->sync.cob_id, 0x080, 0x080));
    add(n, (co_od_entry_t)CO_OD_VAR(CO_IDX_SYNC_PERIOD, 0, CO_OD_RW, &n->sync.period_us));
    add(n, (co_od_entry_t)CO_OD_VAR(CO_IDX_HB_PRODUCER, 0, CO_OD_RW, &n->hb.period_ms));
    add(n, (co_od_entry_t)CO_OD_RANGE(CO_IDX_SYNC_OVERFLOW, 0, CO_OD_RW, &n->sync_overflow, 0, 240));
    add(n, drive ? (co_od_entry_t)CO_OD_CONST_STRING(CO_IDX_DEVICE_NAME, 0, CO_NODE_DRIVE_NAME)
                 : (co_od_entry_t)CO_OD_CONST_STRING(CO_IDX_DEVICE_NAME, 0, CO_NODE_INPUTS_NAME));
    add(n, (co_od_entry_t)CO_OD_CONST_STRING(CO_IDX_HW_VERSION, 0, CO_NODE_HW_VERSION));
    add(n, (co_od_entry_t)CO_OD_CONST_STRING(CO_IDX_SW_VERSION, 0, CO_NODE_SW_VERSION));
    add(n,
        (co_od_entry_t)CO_OD_BYTES(CO_NODE_IDX_SCRATCH, 0, CO_OD_RW, CO_OD_DOMAIN, n->scratch, sizeof n->scratch, 0));
    if (cfg->sync_clock_index)
        add(n, (co_od_entry_t)CO_OD_RANGE(cfg->sync_clock_index, 0, CO_OD_RW, &n->sync_clock, 0, 1));
    if (drive) {
        n->mode = n->mode_display = cfg->mode;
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
        add(n, target_entry(CO_IDX_TARGET_TORQUE, &n->target_torque, NULL, cfg->torque_limit));
        add(n, target_entry(CO_IDX_TARGET_VELOCITY, NULL, &n->target_velocity, cfg->velocity_limit));
        add(n, (co_od_entry_t)CO_OD_VAR(CO_IDX_TARGET_POSITION, 0, CO_OD_RW | CO_OD_PDO, &n->target_position));
        co_402_drive_init(&n->drive);
    } else {
        n->input_count = cfg->num_inputs > CO_NODE_INPUTS_MAX ? CO_NODE_INPUTS_MAX : cfg->num_inputs;
        add(n, (co_od_entry_t)CO_OD_VAR(CO_IDX_ANALOG_INPUT_16, 0, CO_OD_R, &n->input_count));
        for (int g = 0; g < n->input_count; g++)
            add(n, (co_od_entry_t)CO_OD_VAR(CO_IDX_ANALOG_INPUT_16, g + 1, CO_OD_R | CO_OD_PDO, &n->input[g]));
    }
    comm_defaults(n, cfg->sync_period_us);
    if (drive)
        n->od.count += co_pdo_od_entries(&n->rpdo, CO_IDX_RPDO_COMM, CO_IDX_RPDO_MAP, n->entry + n->od.count,
                                         CO_NODE_OD_MAX - n->od.count);
    for (int t = 0; t < n->num_tpdo; t++)
        n->od.count += co_pdo_od_entries(&n->tpdo[t], (uint16_t)(CO_IDX_TPDO_COMM + t), (uint16_t)(CO_IDX_TPDO_MAP + t),
                                         n->entry + n->od.count, CO_NODE_OD_MAX - n->od.count);
    co_sdo_server_init(&n->sdo, cfg->id, &n->od);
    co_nmt_slave_init(&n->nmt, cfg->id, tx);
    n->statusword = drive ? co_402_statusword(n->drive.state) : 0;
}

int co_node_receive(co_node_t *n, const struct can_frame *f)
{
    int rx = 0;
    if (co_nmt_slave_receive(&n->nmt, f, n->tx)) {
        rx = CO_NODE_RX_USED;
        if (n->nmt.reset) { /* back to the defaults; the PDO objects keep their place in the OD */
            comm_defaults(n, n->sync.period_us);
            n->nmt.reset = 0;
        }
    }
    if (co_sdo_server_receive(&n->sdo, f, n->tx)) rx |= CO_NODE_RX_USED;
    uint8_t before = n->sync.counter;
    if (co_sync_consumer_receive(&n->sync, f)) {
        rx |= CO_NODE_RX_USED | CO_NODE_RX_SYNC;
        /* the counter runs 1..overflow: a jump is SYNCs lost (the first one only starts it) */
        if (n->sync_overflow >= 2 && f->len == 1 && before) {
            int jump = n->sync.counter - before - 1 + 2 * n->sync_overflow;
            n->sync_counter_missed += (uint32_t)(jump % n->sync_overflow);
        }
    }
    if (co_node_is_drive(n) && co_node_operational(n) && co_pdo_receive(&n->rpdo, f)) rx |= CO_NODE_RX_USED;
    return rx;
}

void co_node_fault(co_node_t *n, uint16_t code)
{
    co_emcy_producer_send(&n->emcy, code, NULL, n->tx);
    if (co_node_is_drive(n)) co_402_drive_fault(&n->drive, code);
}

/* The drive brakes at once (no ramp): a quick stop or fault reaction ends in the same step. */
static void step_drive(co_node_t *n)
{
    co_402_drive_step(&n->drive, n->controlword, true);
    n->statusword = co_402_statusword(n->drive.state) | CO_402_SW_REMOTE;
}

bool co_node_process(co_node_t *n, int64_t dt_us, int64_t *next_us)
{
    co_hb_producer_process(&n->hb, dt_us, (uint8_t)n->nmt.state, n->tx);
    co_sdo_server_process(&n->sdo, dt_us, n->tx);
    if (next_us) *next_us = n->hb.period_ms ? (int64_t)n->hb.period_ms * 1000 - n->hb.elapsed_us : INT64_MAX;
    if (next_us && n->sdo.state != CO_SDO_SERVER_IDLE && n->sdo.timeout_us - n->sdo.idle_us < *next_us)
        *next_us = n->sdo.timeout_us - n->sdo.idle_us;
    if (!n->sync_clock) co_sync_consumer_process(&n->sync, dt_us);
    if (!co_node_is_drive(n)) return false;
    bool watched = !n->sync_clock && co_node_operational(n);
    bool timeout = watched && co_pdo_process(&n->rpdo, dt_us);
    if (timeout) co_node_fault(n, CO_EMCY_RPDO_TIMEOUT);
    if (next_us && watched && n->rpdo.event_timer_ms && n->rpdo.seen && !n->rpdo.timed_out) {
        int64_t left = (int64_t)n->rpdo.event_timer_ms * 1000 - n->rpdo.silent_us;
        if (left < *next_us) *next_us = left;
    }
    if (next_us && *next_us < 0) *next_us = 0;
    step_drive(n);
    return timeout;
}

bool co_node_sync(co_node_t *n)
{
    if (!co_node_is_drive(n)) return false;
    bool timeout = n->sync_clock && co_node_operational(n) && co_pdo_process(&n->rpdo, n->sync.period_us);
    if (timeout) co_node_fault(n, CO_EMCY_RPDO_TIMEOUT);
    step_drive(n); /* the new controlword */
    return timeout;
}

uint32_t co_node_sync_missed(const co_node_t *n) { return co_sync_consumer_missed(&n->sync) + n->sync_counter_missed; }

void co_node_send_tpdos(co_node_t *n, co_txq_t *tx)
{
    if (!co_node_operational(n)) return;
    for (int t = 0; t < n->num_tpdo; t++) co_pdo_sync(&n->tpdo[t], tx);
}
