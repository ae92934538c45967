#include "canopen/co_master.h"
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include "canopen/co_socket.h"

#define POLL_US 1000 /* the start-up's waits need no finer */

static bool is_drive(const co_master_node_t *nd) { return nd->mode != 0; }

/* The budget: one SYNC (with its counter byte in lockstep), each node's PDOs every cycle, every
 * node's heartbeat. */
static void budget(co_master_t *m)
{
    uint32_t period = (uint32_t)m->cfg.period_us;
    co_busload_init(&m->load, m->cfg.bitrate);
    co_busload_add(&m->load, m->cfg.sync_overflow ? 1 : 0, 1, period);
    for (int i = 0; i < m->num_nodes; i++) {
        const co_master_node_t *nd = &m->node[i];
        if (is_drive(nd)) co_busload_add(&m->load, nd->rpdo.length, 1, period);
        for (int t = 0; t < nd->num_tpdo; t++) co_busload_add(&m->load, nd->tpdo[t].length, 1, period);
    }
    co_busload_add(&m->load, 1, (unsigned)m->num_nodes, (uint32_t)m->cfg.heartbeat_ms * 1000);
}

void co_master_init(co_master_t *m, const co_master_config_t *cfg, co_txq_t *tx)
{
    memset(m, 0, sizeof *m);
    m->cfg = *cfg;
    if (!m->cfg.bus) m->cfg.bus = "CAN";
    m->tx = tx;
    co_nmt_master_init(&m->nmt);
    co_hb_consumer_init(&m->hb);
    co_emcy_consumer_init(&m->emcy);
    co_sync_producer_init(&m->sync, 0, cfg->lockstep ? cfg->sync_overflow : 0); /* one per cycle, sent by hand */
    budget(m);
}

static co_master_node_t *add_node(co_master_t *m, uint8_t id, int8_t mode)
{
    if (m->num_nodes == CO_MASTER_NODES_MAX) return NULL;
    co_master_node_t *nd = &m->node[m->num_nodes++];
    memset(nd, 0, sizeof *nd);
    nd->id = id;
    nd->mode = mode;
    co_sdo_client_init(&nd->sdo, id, m->cfg.sdo_timeout_ms * 1000);
    return nd;
}

static void add_write(co_master_node_t *nd, uint16_t index, uint8_t sub, uint8_t size, uint32_t value)
{
    if (nd->num_writes < CO_MASTER_WRITES_MAX)
        nd->write[nd->num_writes++] = (co_sdo_write_t){ index, sub, size, value };
}

static void add_pdo_writes(co_master_node_t *nd, const co_pdo_t *pdo, uint16_t comm, uint16_t map)
{
    nd->num_writes += co_pdo_config_writes(pdo, comm, map, nd->write + nd->num_writes,
                                           CO_MASTER_WRITES_MAX - nd->num_writes);
}

/* What every node gets after its PDOs: heartbeat, SYNC; in lockstep the SYNC counter, then the
 * nodes' SYNC clock. */
static void common_writes(const co_master_t *m, co_master_node_t *nd)
{
    add_write(nd, CO_IDX_HB_PRODUCER, 0, 2, m->cfg.heartbeat_ms);
    add_write(nd, CO_IDX_SYNC_COB_ID, 0, 4, CO_COB_SYNC);
    add_write(nd, CO_IDX_SYNC_PERIOD, 0, 4, (uint32_t)m->cfg.period_us);
    if (m->cfg.lockstep) {
        add_write(nd, CO_IDX_SYNC_OVERFLOW, 0, 1, m->cfg.sync_overflow);
        if (m->cfg.sync_clock_index) add_write(nd, m->cfg.sync_clock_index, 0, 1, 1);
    }
}

co_master_node_t *co_master_add_drive(co_master_t *m, uint8_t id, int8_t mode, int16_t torque_limit,
                                      int32_t velocity_limit)
{
    co_master_node_t *nd = add_node(m, id, mode);
    if (!nd) return NULL;
    co_od_entry_t e[] = {
        CO_OD_VAR(CO_IDX_CONTROLWORD, 0, CO_OD_RW | CO_OD_PDO, &nd->controlword),
        CO_OD_VAR(CO_IDX_TARGET_TORQUE, 0, CO_OD_RW | CO_OD_PDO, &nd->target_torque),
        CO_OD_VAR(CO_IDX_TARGET_VELOCITY, 0, CO_OD_RW | CO_OD_PDO, &nd->target_velocity),
        CO_OD_VAR(CO_IDX_TARGET_POSITION, 0, CO_OD_RW | CO_OD_PDO, &nd->target_position),
        CO_OD_VAR(CO_IDX_STATUSWORD, 0, CO_OD_RW | CO_OD_PDO, &nd->statusword),
        CO_OD_VAR(CO_IDX_POSITION_ACTUAL, 0, CO_OD_RW | CO_OD_PDO, &nd->position),
        /* what no drive may report: counted as out of range and ignored */
        CO_OD_RANGE(CO_IDX_VELOCITY_ACTUAL, 0, CO_OD_RW | CO_OD_PDO, &nd->velocity, -velocity_limit, velocity_limit),
        CO_OD_RANGE(CO_IDX_TORQUE_ACTUAL, 0, CO_OD_RW | CO_OD_PDO, &nd->torque, -torque_limit, torque_limit),
    };
    _Static_assert(sizeof e / sizeof e[0] <= CO_MASTER_INPUTS_MAX, "a drive's mirrors fit the node's entries");
    memcpy(nd->entry, e, sizeof e);
    nd->od = (co_od_t){ nd->entry, sizeof e / sizeof e[0] };
    uint32_t target = mode == CO_402_MODE_CST   ? CO_PDO_MAP(CO_IDX_TARGET_TORQUE, 0, 16)
                      : mode == CO_402_MODE_CSP ? CO_PDO_MAP(CO_IDX_TARGET_POSITION, 0, 32)
                                                : CO_PDO_MAP(CO_IDX_TARGET_VELOCITY, 0, 32);
    uint32_t rmap[] = { CO_PDO_MAP(CO_IDX_CONTROLWORD, 0, 16), target };
    uint32_t t0[] = { CO_PDO_MAP(CO_IDX_STATUSWORD, 0, 16), CO_PDO_MAP(CO_IDX_POSITION_ACTUAL, 0, 32) };
    uint32_t t1[] = { CO_PDO_MAP(CO_IDX_VELOCITY_ACTUAL, 0, 32), CO_PDO_MAP(CO_IDX_TORQUE_ACTUAL, 0, 16) };
    co_pdo_init(&nd->rpdo, &nd->od, true, CO_COB_RPDO(0, id), 1);
    co_pdo_set_mapping(&nd->rpdo, rmap, 2);
    nd->rpdo.event_timer_ms = m->cfg.rpdo_timeout_ms;
    co_pdo_init(&nd->tpdo[0], &nd->od, false, CO_COB_TPDO(0, id), 1);
    co_pdo_set_mapping(&nd->tpdo[0], t0, 2);
    co_pdo_init(&nd->tpdo[1], &nd->od, false, CO_COB_TPDO(1, id), 1);
    co_pdo_set_mapping(&nd->tpdo[1], t1, 2);
    nd->num_tpdo = 2;
    co_402_master_init(&nd->cia, id, m->cfg.transition_timeout_ms * 1000);

    add_write(nd, CO_IDX_MODE, 0, 1, (uint32_t)(uint8_t)mode);
    add_pdo_writes(nd, &nd->rpdo, CO_IDX_RPDO_COMM, CO_IDX_RPDO_MAP);
    for (int t = 0; t < 2; t++)
        add_pdo_writes(nd, &nd->tpdo[t], (uint16_t)(CO_IDX_TPDO_COMM + t), (uint16_t)(CO_IDX_TPDO_MAP + t));
    common_writes(m, nd);
    budget(m);
    return nd;
}

co_master_node_t *co_master_add_inputs(co_master_t *m, uint8_t id, unsigned count)
{
    if (count == 0 || count > CO_MASTER_INPUTS_MAX) return NULL;
    co_master_node_t *nd = add_node(m, id, 0);
    if (!nd) return NULL;
    nd->num_inputs = (uint8_t)count;
    for (unsigned i = 0; i < count; i++)
        nd->entry[i] = (co_od_entry_t)CO_OD_VAR(CO_IDX_ANALOG_INPUT_16, i + 1, CO_OD_RW | CO_OD_PDO, &nd->input[i]);
    nd->od = (co_od_t){ nd->entry, count };
    nd->num_tpdo = (int)(count + 3) / 4;
    for (int t = 0; t < nd->num_tpdo; t++) {
        uint32_t map[4];
        unsigned n = 0;
        for (unsigned i = 4 * (unsigned)t; i < count && i < 4 * (unsigned)t + 4; i++)
            map[n++] = CO_PDO_MAP(CO_IDX_ANALOG_INPUT_16, i + 1, 16);
        co_pdo_init(&nd->tpdo[t], &nd->od, false, CO_COB_TPDO(t, id), 1);
        co_pdo_set_mapping(&nd->tpdo[t], map, n);
        add_pdo_writes(nd, &nd->tpdo[t], (uint16_t)(CO_IDX_TPDO_COMM + t), (uint16_t)(CO_IDX_TPDO_MAP + t));
    }
    common_writes(m, nd);
    budget(m);
    return nd;
}

/* --- faults --------------------------------------------------------------------------------- */

static void raise_fault(co_master_t *m, unsigned bit, int node, const char *reason)
{
    if (!m->faults) { /* the first one since the clear names it */
        m->fault_node = node;
        snprintf(m->fault_reason, sizeof m->fault_reason, "%s", reason);
        co_master_disable(m);
    }
    m->faults |= bit;
}

void co_master_disable(co_master_t *m)
{
    for (int i = 0; i < m->num_nodes; i++)
        if (is_drive(&m->node[i])) co_402_master_want(&m->node[i].cia, CO_402_WANT_DISABLED, false);
}

static void want_enabled(co_master_t *m)
{
    for (int i = 0; i < m->num_nodes; i++)
        if (is_drive(&m->node[i])) co_402_master_want(&m->node[i].cia, CO_402_WANT_ENABLED, true);
}

void co_master_clear_faults(co_master_t *m)
{
    m->faults = 0;
    m->fault_node = 0;
    m->fault_reason[0] = 0;
    want_enabled(m);
}

void co_master_check(co_master_t *m)
{
    char why[CO_MASTER_REASON_LEN];
    for (int i = 0; i < m->num_nodes; i++) {
        const co_hb_slot_t *s = co_hb_consumer_slot(&m->hb, m->node[i].id);
        if (s && s->state == CO_HB_LATE) {
            snprintf(why, sizeof why, "node %u: heartbeat lost: none for %lld ms (consumer timeout %lld ms)",
                     m->node[i].id, (long long)(s->silent_us / 1000), (long long)m->cfg.heartbeat_timeout_ms);
            raise_fault(m, CO_MASTER_FAULT_BUS, m->node[i].id, why);
        }
    }
    for (int i = 0; i < m->num_nodes; i++) {
        co_master_node_t *nd = &m->node[i];
        if (!is_drive(nd)) continue;
        co_402_state_t s = co_402_state(nd->statusword);
        if ((s == CO_402_FAULT || s == CO_402_FAULT_REACTION_ACTIVE) && !nd->cia.reset_fault) {
            snprintf(why, sizeof why, "node %u: drive in %s (statusword 0x%04X)", nd->id, co_402_state_name(s),
                     nd->statusword);
            raise_fault(m, CO_MASTER_FAULT_DRIVE, nd->id, why);
        } else if (nd->cia.status == CO_402_MASTER_FAILED) {
            raise_fault(m, CO_MASTER_FAULT_DRIVE, nd->id, nd->cia.error);
        }
    }
}

/* --- frames in ------------------------------------------------------------------------------ */

bool co_master_receive(co_master_t *m, const struct can_frame *f)
{
    co_can_error_t e = co_can_error(f);
    if (e != CO_CAN_NO_ERROR) {
        if (e == CO_CAN_BUS_OFF) {
            char why[CO_MASTER_REASON_LEN];
            m->bus_off_frames++;
            snprintf(why, sizeof why, "%s: bus-off (error frame 0x%08X)", m->cfg.bus, (unsigned)f->can_id);
            raise_fault(m, CO_MASTER_FAULT_BUS, 0, why);
        }
        return true;
    }
    bool used = co_nmt_master_receive(&m->nmt, f);
    used |= co_hb_consumer_receive(&m->hb, f);
    if (co_emcy_consumer_receive(&m->emcy, f)) {
        used = true;
        m->emcys++;
        uint8_t node = m->emcy.last_node;
        if (m->emcy.node[node].code != CO_EMCY_NO_ERROR) {
            char why[CO_MASTER_REASON_LEN];
            co_emcy_describe(&m->emcy, node, why, sizeof why);
            raise_fault(m, CO_MASTER_FAULT_DRIVE, node, why);
        }
    }
    for (int i = 0; i < m->num_nodes; i++) used |= co_sdo_client_receive(&m->node[i].sdo, f);
    for (int i = 0; i < m->num_nodes; i++)
        for (int t = 0; t < m->node[i].num_tpdo; t++) used |= co_pdo_receive(&m->node[i].tpdo[t], f);
    if (!used) m->not_for_master++;
    return used;
}

/* --- the cycle ------------------------------------------------------------------------------ */

void co_master_sync(co_master_t *m)
{
    for (int i = 0; i < m->num_nodes; i++)
        for (int t = 0; t < m->node[i].num_tpdo; t++) m->node[i].tpdo_at_sync[t] = m->node[i].tpdo[t].received;
    co_sync_producer_send(&m->sync, m->tx);
}

bool co_master_tpdos_in(const co_master_t *m)
{
    for (int i = 0; i < m->num_nodes; i++)
        for (int t = 0; t < m->node[i].num_tpdo; t++)
            if (m->node[i].tpdo[t].received == m->node[i].tpdo_at_sync[t]) return false;
    return true;
}

void co_master_take_cycle(co_master_t *m)
{
    for (int i = 0; i < m->num_nodes; i++)
        for (int t = 0; t < m->node[i].num_tpdo; t++)
            if (m->node[i].tpdo[t].received == m->node[i].tpdo_at_sync[t]) m->node[i].tpdo_late[t]++;
}

bool co_master_tpdo_timeout(co_master_t *m, int64_t cycle)
{
    for (int i = 0; i < m->num_nodes; i++) {
        const co_master_node_t *nd = &m->node[i];
        for (int t = 0; t < nd->num_tpdo; t++) {
            if (nd->tpdo[t].received != nd->tpdo_at_sync[t]) continue;
            char why[CO_MASTER_REASON_LEN];
            snprintf(why, sizeof why, "node %u: TPDO 0x%03X of SYNC %lld not received within %lld ms (lockstep)",
                     nd->id, (unsigned)(nd->tpdo[t].cob_id & CAN_SFF_MASK), (long long)cycle,
                     (long long)m->cfg.tpdo_timeout_ms);
            raise_fault(m, CO_MASTER_FAULT_BUS, nd->id, why);
            m->tpdo_timeouts++;
            return true;
        }
    }
    return false;
}

static void push_rpdo(co_master_t *m, co_master_node_t *nd)
{
    struct can_frame f;
    co_pdo_encode(&nd->rpdo, &f);
    co_txq_push(m->tx, f.can_id, f.len, f.data);
}

void co_master_send_rpdos(co_master_t *m)
{
    for (int i = 0; i < m->num_nodes; i++) {
        co_master_node_t *nd = &m->node[i];
        if (!is_drive(nd)) continue;
        nd->controlword = co_402_master_step(&nd->cia, nd->statusword, m->cfg.period_us);
        push_rpdo(m, nd);
        nd->rpdo.sent++;
    }
}

void co_master_shutdown(co_master_t *m)
{
    for (int i = 0; i < m->num_nodes; i++) {
        co_master_node_t *nd = &m->node[i];
        if (!is_drive(nd)) continue;
        nd->controlword = CO_402_CW_DISABLE_VOLTAGE;
        nd->target_torque = 0;
        nd->target_velocity = 0;
        push_rpdo(m, nd);
    }
}

void co_master_tpdo_counts(const co_master_t *m, uint32_t *wrong_length, uint32_t *out_of_range, uint32_t *late)
{
    *wrong_length = *out_of_range = *late = 0;
    for (int i = 0; i < m->num_nodes; i++)
        for (int t = 0; t < m->node[i].num_tpdo; t++) {
            *wrong_length += m->node[i].tpdo[t].wrong_length;
            *out_of_range += m->node[i].tpdo[t].out_of_range;
            *late += m->node[i].tpdo_late[t];
        }
}

/* --- start-up ------------------------------------------------------------------------------- */

static int fail(co_master_t *m, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(m->error, sizeof m->error, fmt, ap);
    va_end(ap);
    m->phase = CO_MASTER_FAILED;
    return -1;
}

void co_master_start(co_master_t *m)
{
    co_nmt_master_command(&m->nmt, CO_NMT_RESET_COMM, 0, m->tx); /* every node boots again */
    for (int i = 0; i < m->num_nodes; i++)
        co_nmt_master_wait_bootup(&m->nmt, m->node[i].id, m->cfg.boot_timeout_ms * 1000, "reset communication");
    m->phase = CO_MASTER_BOOT;
}

/* Every node's configuration at once. */
static void configure(co_master_t *m)
{
    for (int i = 0; i < m->num_nodes; i++) {
        co_master_node_t *nd = &m->node[i];
        co_sdo_client_init(&nd->sdo, nd->id, m->cfg.sdo_timeout_ms * 1000);
        co_sdo_client_download_list(&nd->sdo, nd->write, nd->num_writes, m->tx);
    }
    m->phase = CO_MASTER_CONFIGURE;
}

/* Every node's device name at once (0x1008, segmented: longer than 4 bytes). */
static void identify(co_master_t *m)
{
    for (int i = 0; i < m->num_nodes; i++) {
        co_master_node_t *nd = &m->node[i];
        nd->device_name[0] = 0;
        co_sdo_client_init(&nd->sdo, nd->id, m->cfg.sdo_timeout_ms * 1000);
        co_sdo_client_upload_bytes(&nd->sdo, CO_IDX_DEVICE_NAME, 0, (uint8_t *)nd->device_name, CO_MASTER_NAME_MAX,
                                   m->tx);
    }
    m->phase = CO_MASTER_IDENTIFY;
}

/* 0x1008 is optional (CiA 301): "object does not exist" leaves the name empty; any other abort,
 * or one midway, fails the start-up. */
static int identify_step(co_master_t *m, int64_t dt_us)
{
    int busy = 0;
    for (int i = 0; i < m->num_nodes; i++) {
        co_sdo_client_t *c = &m->node[i].sdo;
        co_sdo_status_t s = co_sdo_client_process(c, dt_us, m->tx);
        if (s == CO_SDO_FAILED && (c->segmented || c->abort_code != CO_SDO_ABORT_NO_OBJECT))
            return fail(m, "identification (device name): %s", c->error);
        if (s == CO_SDO_DONE) {
            /* a VISIBLE_STRING holds 0x20..0x7E (CiA 301): anything else from the bus is shown as
             * '?', so that a drive's name cannot write control codes into the operator's log */
            char *name = m->node[i].device_name;
            name[c->size] = 0;
            for (unsigned k = 0; k < c->size; k++)
                if (name[k] < 0x20 || name[k] > 0x7E) name[k] = '?';
        }
        busy += s == CO_SDO_BUSY;
    }
    if (!busy) configure(m);
    return 1;
}

static int configure_step(co_master_t *m, int64_t dt_us)
{
    int busy = 0;
    for (int i = 0; i < m->num_nodes; i++) {
        co_sdo_status_t s = co_sdo_client_process(&m->node[i].sdo, dt_us, m->tx);
        if (s == CO_SDO_FAILED) return fail(m, "configuration: %s", m->node[i].sdo.error);
        busy += s == CO_SDO_BUSY;
    }
    if (busy) return 1;
    /* heartbeats watched from here on; operational */
    for (int i = 0; i < m->num_nodes; i++)
        co_hb_consumer_set(&m->hb, (unsigned)i, m->node[i].id, m->cfg.heartbeat_timeout_ms);
    co_nmt_master_command(&m->nmt, CO_NMT_START, 0, m->tx);
    for (int i = 0; i < m->num_nodes; i++)
        co_nmt_master_wait_state(&m->nmt, m->node[i].id, CO_NMT_OPERATIONAL, m->cfg.boot_timeout_ms * 1000, "start");
    m->phase = CO_MASTER_START;
    return 1;
}

/* One cycle of the CiA 402 walk at the cycle's period: controlwords and the mirrors' targets,
 * SYNC. In lockstep also no faster than the drives answer (a SYNC's TPDOs before the next SYNC,
 * up to tpdo_timeout_ms), so that no TPDO of the walk comes after the run's first SYNC. */
static int enable_step(co_master_t *m, int64_t dt_us)
{
    m->enable_due_us -= dt_us;
    if (m->enable_due_us > 0) return 1;
    if (m->cfg.lockstep && !co_master_tpdos_in(m) && (m->enable_waited_us += dt_us) < m->cfg.tpdo_timeout_ms * 1000)
        return 1;
    m->enable_waited_us = 0;
    if (m->enable_due_us < 0) m->enable_due_us = 0;
    m->enable_due_us += m->cfg.period_us;
    int busy = 0;
    for (int i = 0; i < m->num_nodes; i++) {
        co_master_node_t *nd = &m->node[i];
        if (!is_drive(nd)) continue;
        nd->controlword = co_402_master_step(&nd->cia, nd->statusword, m->cfg.period_us);
        if (nd->cia.status == CO_402_MASTER_FAILED) return fail(m, "CiA 402 enable: %s", nd->cia.error);
        busy += nd->cia.status != CO_402_MASTER_DONE;
    }
    if (!busy) { /* every drive said Operation enabled: the run's first SYNC is next */
        m->phase = CO_MASTER_RUN;
        return 0;
    }
    for (int i = 0; i < m->num_nodes; i++)
        if (is_drive(&m->node[i])) push_rpdo(m, &m->node[i]);
    co_master_sync(m);
    return 1;
}

int co_master_process(co_master_t *m, int64_t dt_us, int64_t *next_us)
{
    co_hb_consumer_process_received(&m->hb, dt_us);
    int64_t next = POLL_US;
    int rc = 1;
    switch (m->phase) {
    case CO_MASTER_IDLE: break;
    case CO_MASTER_BOOT:
        if ((rc = co_nmt_master_process(&m->nmt, dt_us)) < 0) rc = fail(m, "%s", m->nmt.error);
        else if (rc == 0) {
            identify(m);
            rc = 1;
        }
        break;
    case CO_MASTER_IDENTIFY: rc = identify_step(m, dt_us); break;
    case CO_MASTER_CONFIGURE: rc = configure_step(m, dt_us); break;
    case CO_MASTER_START:
        if ((rc = co_nmt_master_process(&m->nmt, dt_us)) < 0) rc = fail(m, "%s", m->nmt.error);
        else if (rc == 0) { /* CiA 402: Operation enabled, a fault left from before reset once */ want_enabled(m);
            m->enable_due_us = 0;
            m->phase = CO_MASTER_ENABLE;
            rc = 1;
        }
        break;
    case CO_MASTER_ENABLE:
        rc = enable_step(m, dt_us);
        if (rc > 0 && m->enable_due_us > 0 && m->enable_due_us < next) next = m->enable_due_us;
        break;
    case CO_MASTER_RUN:
        rc = 0;
        next = m->cfg.period_us;
        break;
    case CO_MASTER_FAILED: rc = -1; break;
    }
    if (next_us) *next_us = next;
    return rc;
}

/* --- what the master does to each node, for its EDS ---------------------------------------- */

static unsigned pdo_uses(const co_pdo_t *pdo, co_eds_use_kind_t kind, uint8_t number, co_eds_use_t *out, unsigned n,
                         unsigned max)
{
    for (unsigned i = 0; i < pdo->map_count && n < max; i++)
        out[n++] = (co_eds_use_t){ .index = (uint16_t)(pdo->map[i] >> 16),
                                   .subindex = (uint8_t)(pdo->map[i] >> 8),
                                   .size = (uint8_t)((pdo->map[i] & 0xFF) / 8),
                                   .kind = kind,
                                   .pdo = number };
    return n;
}

unsigned co_master_node_uses(const co_master_node_t *nd, co_eds_use_t *out, unsigned max)
{
    unsigned n = 0;
    if (n < max) /* the identification: a node without a device name is fine */
        out[n++] = (co_eds_use_t){ .index = CO_IDX_DEVICE_NAME, .kind = CO_EDS_SDO_READ, .optional = true };
    for (unsigned i = 0; i < nd->num_writes && n < max; i++) {
        const co_sdo_write_t *w = &nd->write[i];
        out[n++] = (co_eds_use_t){ .index = w->index,
                                   .subindex = w->subindex,
                                   .size = w->size,
                                   .kind = CO_EDS_SDO_WRITE,
                                   .has_value = true,
                                   .value = w->value };
    }
    if (is_drive(nd)) n = pdo_uses(&nd->rpdo, CO_EDS_RPDO, 1, out, n, max);
    for (int t = 0; t < nd->num_tpdo; t++) n = pdo_uses(&nd->tpdo[t], CO_EDS_TPDO, (uint8_t)(t + 1), out, n, max);
    return n;
}
