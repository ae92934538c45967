/* co_master.h - a CANopen master for CiA 402 drives in a cyclic synchronous mode and analog input
 * nodes (CiA 404), the master-side objects of lib/canopen put together: the bus budget, NMT,
 * the configuration by SDO, the heartbeat and EMCY consumers, the SYNC producer, the PDOs over
 * mirrors of the nodes' objects, the CiA 402 walk, and the faults latched with their node and
 * reason. Like co_node_t and CANopenNode's CO_process: no socket, time injected, frames out into
 * the caller's co_txq_t.
 *
 *   co_master_t m; co_txq_t tx = {0};
 *   co_master_init(&m, &cfg, &tx);
 *   co_master_add_drive(&m, 1, CO_402_MODE_CSV, 32000, 1 << 30);  // the nodes, in order
 *   check m.load (co_busload_check); co_master_start(&m);
 *   while ((rc = co_master_process(&m, dt_us, &next_us)) > 0) { send tx; frames -> co_master_receive; }
 *   if (rc < 0) fail(m.error);          // "node 3: ...", naming the step
 *   each cycle: co_master_sync(&m); frames -> co_master_receive; co_master_tpdos_in(&m) ...
 *               the targets into m.node[i].target_*; co_master_send_rpdos(&m); co_master_check(&m);
 *
 * Start-up (co_master_process): NMT reset communication and every node's boot-up; every node's
 * device name (0x1008, segmented SDO upload; a node without one is fine, device_name ""); the
 * configuration by SDO, every node at once (0x6060, RPDO1 0x1400/0x1600 with the RPDO timeout in
 * sub 5, TPDO1/2 0x1800/0x1A00, 0x1017, 0x1005/0x1006, in lockstep 0x1019 and the SYNC-clock
 * object); the heartbeat consumer; NMT start and every node operational; the CiA 402 walk to
 * Operation enabled (one fault reset allowed), a SYNC and the RPDOs each period (in lockstep no
 * faster than each SYNC's TPDOs come, up to tpdo_timeout_ms). Every wait has a timeout whose
 * message names the node and the step.
 * Faults (the first since the last co_master_clear_faults names node and reason; the drives are
 * then walked to disabled): bus-off and heartbeat loss are CO_MASTER_FAULT_BUS, an EMCY, a drive
 * in Fault or a failed CiA 402 walk CO_MASTER_FAULT_DRIVE. */
#ifndef HILRIG_CO_MASTER_H
#define HILRIG_CO_MASTER_H

#include "canopen/co_busload.h"
#include "canopen/co_cia402.h"
#include "canopen/co_eds.h"
#include "canopen/co_emcy.h"
#include "canopen/co_heartbeat.h"
#include "canopen/co_nmt.h"
#include "canopen/co_pdo.h"
#include "canopen/co_sdo_client.h"
#include "canopen/co_sync.h"

#define CO_MASTER_NODES_MAX CO_HB_CONSUMER_MAX /* one heartbeat consumer slot each */
#define CO_MASTER_INPUTS_MAX 8                 /* two TPDOs of four int16 */
#define CO_MASTER_WRITES_MAX 48
#define CO_MASTER_REASON_LEN 160
#define CO_MASTER_NAME_MAX 128 /* the longest device name (0x1008) taken */

typedef struct {
    const char *bus; /* the interface, named in messages ("vcan0") */
    uint32_t bitrate;
    int64_t period_us; /* the cycle: one SYNC each */
    int64_t boot_timeout_ms, sdo_timeout_ms, transition_timeout_ms, tpdo_timeout_ms;
    uint16_t heartbeat_ms;         /* the nodes' producers (0x1017) */
    uint16_t heartbeat_timeout_ms; /* the master's consumer */
    uint16_t rpdo_timeout_ms;      /* the drives' RPDO timeout (0x1400 sub 5) */
    /* lockstep: the SYNC is the nodes' clock. The master sends SYNCs with a counter
     * (sync_overflow, 0x1019) and writes 1 to each node's SYNC-clock object (sync_clock_index);
     * the enable walk waits for each SYNC's TPDOs. */
    bool lockstep;
    uint8_t sync_overflow;
    uint16_t sync_clock_index;
} co_master_config_t;

typedef struct {
    uint8_t id;
    int8_t mode; /* CO_402_MODE_* of a drive; 0: an analog input node */
    /* mirrors of a drive's objects: targets to set before co_master_send_rpdos, actuals read */
    uint16_t controlword, statusword;
    int16_t target_torque, torque;
    int32_t target_velocity, target_position, position, velocity;
    /* an input node's 0x6401 sub 1..num_inputs */
    uint8_t num_inputs;
    int16_t input[CO_MASTER_INPUTS_MAX];

    co_od_entry_t entry[CO_MASTER_INPUTS_MAX];
    co_od_t od;
    co_pdo_t rpdo, tpdo[2]; /* a drive's RPDO1 (sent), its or an input node's TPDOs (received) */
    int num_tpdo;
    uint32_t tpdo_at_sync[2]; /* tpdo[i].received when the last SYNC went out */
    uint32_t tpdo_late[2];    /* SYNCs whose cycle was taken without the TPDO */
    co_402_master_t cia;
    co_sdo_client_t sdo;
    co_sdo_write_t write[CO_MASTER_WRITES_MAX];
    unsigned num_writes;
    char device_name[CO_MASTER_NAME_MAX + 1]; /* 0x1008 read at start-up; "" when the node has none */
} co_master_node_t;

typedef enum {
    CO_MASTER_IDLE,
    CO_MASTER_BOOT,
    CO_MASTER_IDENTIFY,
    CO_MASTER_CONFIGURE,
    CO_MASTER_START,
    CO_MASTER_ENABLE,
    CO_MASTER_RUN,
    CO_MASTER_FAILED,
} co_master_phase_t;

enum { CO_MASTER_FAULT_BUS = 1, CO_MASTER_FAULT_DRIVE = 2 };

typedef struct {
    co_master_config_t cfg;
    co_txq_t *tx;
    co_master_node_t node[CO_MASTER_NODES_MAX];
    int num_nodes;
    co_busload_t load; /* the budget of the cycle, from the nodes added */
    co_nmt_master_t nmt;
    co_hb_consumer_t hb;
    co_emcy_consumer_t emcy;
    co_sync_producer_t sync;
    co_master_phase_t phase;
    int64_t enable_due_us, enable_waited_us;
    unsigned faults; /* CO_MASTER_FAULT_* held */
    int fault_node;  /* of the first fault since the last clear (0: the bus) */
    char fault_reason[CO_MASTER_REASON_LEN];
    uint32_t not_for_master, bus_off_frames, emcys, tpdo_timeouts;
    char error[320]; /* why the start-up failed */
} co_master_t;

void co_master_init(co_master_t *m, const co_master_config_t *cfg, co_txq_t *tx);
/* A drive in MODE (its actual torque and velocity beyond +-TORQUE_LIMIT, +-VELOCITY_LIMIT are
 * refused as out of range), or an input node of COUNT inputs; NULL when full. */
co_master_node_t *co_master_add_drive(co_master_t *m, uint8_t id, int8_t mode, int16_t torque_limit,
                                      int32_t velocity_limit);
co_master_node_t *co_master_add_inputs(co_master_t *m, uint8_t id, unsigned count);

/* Begins the start-up (NMT reset communication into TX). */
void co_master_start(co_master_t *m);
/* Advances time by DT_US, after the frames that came meanwhile went to co_master_receive (as
 * CO_process: an SDO answer or a heartbeat waiting to be read is not timed out for the wait),
 * and runs the start-up: > 0 while starting, 0 once running (the drives enabled), -1 when the
 * start-up failed (m->error). *NEXT_US (may be NULL): when the master next needs a call. */
int co_master_process(co_master_t *m, int64_t dt_us, int64_t *next_us);
/* A frame from the bus (error frames included): true when an object of the master used it,
 * else counted in not_for_master. A bus-off error frame or an EMCY is latched as a fault. */
bool co_master_receive(co_master_t *m, const struct can_frame *f);

/* --- the cycle --- */
/* SYNC now; the TPDOs awaited from here on are this SYNC's. */
void co_master_sync(co_master_t *m);
/* Has every TPDO of the last SYNC come? */
bool co_master_tpdos_in(const co_master_t *m);
/* The cycle's state is taken now: the TPDOs of the last SYNC not in are counted late. */
void co_master_take_cycle(co_master_t *m);
/* Lockstep: the TPDOs of SYNC CYCLE did not all come in time: FAULT_BUS naming the first node
 * missing. False when none was missing. */
bool co_master_tpdo_timeout(co_master_t *m, int64_t cycle);
/* One RPDO per drive: the CiA 402 walk's controlword and the targets set in the mirrors. */
void co_master_send_rpdos(co_master_t *m);
/* Level checks: heartbeats lost, drives in Fault or failing their walk. */
void co_master_check(co_master_t *m);
/* The operator's reset: the faults cleared, the drives walked back to enabled (a fault reset). */
void co_master_clear_faults(co_master_t *m);
/* The end: drives walked to disabled (co_master_disable), or a last RPDO each that disables the
 * voltage with zero targets (co_master_shutdown). */
void co_master_disable(co_master_t *m);
void co_master_shutdown(co_master_t *m);
/* Malformed TPDOs (wrong length, out of range) and late ones, summed over the nodes. */
void co_master_tpdo_counts(const co_master_t *m, uint32_t *wrong_length, uint32_t *out_of_range, uint32_t *late);

/* What the master does to node ND's objects, for a check against the node's EDS before the bus
 * is opened (co_eds_check_uses): the read of 0x1008 (optional), every SDO write of its
 * configuration, every object its RPDOs (written by PDO) and TPDOs (read by PDO) map. Returns how
 * many (at most MAX into OUT). */
unsigned co_master_node_uses(const co_master_node_t *nd, co_eds_use_t *out, unsigned max);
#define CO_MASTER_USES_MAX (1 + CO_MASTER_WRITES_MAX + 3 * CO_PDO_MAP_MAX)

#endif
