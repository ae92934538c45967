/* can_rig.h - the rig file's `can:` section: how the rig's joints and strain gauges sit on a CAN
 * bus (CiA 402 drives, one node per actuated joint, and a strain-gauge amplifier node), shared by
 * the plant's CAN backend (the master) and rig-candrive (the virtual drives), and the unit
 * conversions between the drives' integers and the rig's SI values.
 *
 *   can:
 *     interface: vcan0             # SocketCAN interface
 *     bitrate: 1000000             # bit/s (default 1 Mbit/s)
 *     bus_load_limit: 0.8          # worst-case load refused above this fraction (default 0.8)
 *     boot_timeout_ms: 2000        # boot-up after reset communication; operational after start
 *     sdo_timeout_ms: 200          # per expedited SDO transfer
 *     transition_timeout_ms: 500   # per CiA 402 transition
 *     heartbeat_ms: 100            # the nodes' heartbeat producer period (0x1017)
 *     heartbeat_timeout_ms: 300    # the master's consumer timeout per node (0x1016)
 *     rpdo_timeout_ms: 20          # the drives' RPDO receive timeout (0x1400 sub 5): -> Fault
 *                                  #   (in lockstep counted in SYNC periods, 0x1006)
 *     tpdo_timeout_ms: 5000        # lockstep: the wall-time wait for a SYNC's TPDOs -> FAULT_BUS
 *     joint:
 *       R1:                        # one per actuated joint, by the model's joint name
 *         node: 1
 *         mode: csv                # cst | csv | csp (0x6060): takes MODE_TORQUE | _VELOCITY | _POSITION
 *         counts_per_rev: 4096     # encoder counts per motor revolution (0x6064, 0x606C, 0x60FF, 0x607A)
 *         gear_ratio: 0            # joint speed / motor speed; 0 = the model's (models_motor_ratio)
 *         rated_torque: 0.1        # N m at the joint: 0x6071 and 0x6077 are per mille of it
 *         position_kp: 0           # 1/s: the drive's CSP position loop (joint rad -> rad/s)
 *         eds: eds/hilrig-drive.eds  # the node's CiA 306 EDS or DCF, relative to the rig file ("": none):
 *                                  #   the master checks what it writes and maps against it before the
 *                                  #   bus opens; rig-candrive builds the node from it
 *     gauges:                      # rigs whose model has strain gauges only
 *       node: 10
 *       counts_per_strain: 1.0e7   # 0x6401 sub 1..n (int16) counts per unit strain
 *       eds: eds/hilrig-gauges.eds # the amplifier's EDS, as a joint's
 *
 * Positions are in encoder counts of the motor shaft, velocities in counts per second, torques
 * in per mille of the rated torque, strains in amplifier counts: all rounded to the nearest
 * integer and clamped to the object's type (torque and velocity: to the ranges below). */
#ifndef HILRIG_CAN_RIG_H
#define HILRIG_CAN_RIG_H

#include <stdbool.h>
#include <stdint.h>
#include "canopen/co_busload.h"
#include "core/config.h"
#include "sim/models/models.h"

#define CAN_RIG_MAX_JOINTS MODEL_MAX_U
#define CAN_RIG_MAX_GAUGES 8 /* two TPDOs of four int16 */
static_assert(CAN_RIG_MAX_GAUGES <= MODEL_MAX_SENSORS, "the drives' gauges are the model's sensors");
static_assert(CAN_RIG_MAX_JOINTS <= MSG_MAX_JOINTS, "the CAN rig's joints must fit RIG_STATE");
/* The drives' target and actual ranges (0x6071/0x6077 per mille, 0x60FF/0x606C counts/s): the
 * conversions clamp to them, the dictionaries refuse values beyond them. */
#define CAN_RIG_MAX_PERMILLE 32000
#define CAN_RIG_MAX_VELOCITY (1 << 30)

/* Lockstep over CAN (rig-plant --backend can --lockstep): the master writes 1 to this
 * manufacturer object of rig-candrive (u8; 0 = real time, the default and after reset
 * communication): the master's SYNC is then the drives' clock. The drive counts its RPDO timeout
 * in SYNC periods (0x1006) instead of wall time and its missed SYNCs by the SYNC counter (0x1019,
 * CAN_RIG_SYNC_OVERFLOW) instead of the gaps between them; heartbeats stay in wall time. A real
 * drive has no such object: its SDO abort refuses lockstep, which a real arm cannot follow. */
#define CAN_RIG_IDX_LOCKSTEP 0x2100
#define CAN_RIG_SYNC_OVERFLOW 240 /* 0x1019 in lockstep: SYNCs carry a counter 1..240 */

typedef struct {
    char name[16]; /* the model's joint name */
    int64_t node;
    char mode_name[8];
    int8_t mode;         /* CO_402_MODE_CST, _CSV, _CSP */
    int8_t command_mode; /* rig_command_t MODE_TORQUE, _VELOCITY, _POSITION */
    double counts_per_rev;
    double gear_ratio; /* resolved: never 0 */
    double rated_torque;
    double position_kp;
    char eds[256]; /* the node's EDS/DCF, resolved against the rig file's folder; "": none */
} can_rig_joint_t;

typedef struct {
    char interface[64]; /* an interface name or a udpmc:// URL (co_socket.h) */
    int64_t bitrate;
    double bus_load_limit;
    int64_t boot_timeout_ms, sdo_timeout_ms, transition_timeout_ms;
    int64_t heartbeat_ms, heartbeat_timeout_ms, rpdo_timeout_ms, tpdo_timeout_ms;
    uint8_t sync_overflow; /* 0x1019, not a key: the master sets it (lockstep) */
    int num_joints;        /* the model's actuated joints (nu) */
    can_rig_joint_t joint[CAN_RIG_MAX_JOINTS];
    int num_gauges; /* the model's strain gauges; 0: no amplifier node */
    int64_t gauge_node;
    double counts_per_strain;
    char gauge_eds[256]; /* the amplifier's EDS/DCF; "": none */
} can_rig_t;

/* Loads the `can:` section of DOC (the rig file with its --set overrides) for the rig's model RM (its joint
 * names, gauges and transmission). Returns 0, or -1 with one line naming file:line, key and
 * value (or the key and why). */
int can_rig_load(can_rig_t *c, const rig_model_t *rm, const config_doc_t *doc, char err[ERR_LEN]);

/* The checks that need the rest of the rig: a mode the model can be driven in (CST needs a
 * torque-actuated model, CSV the drive's speed loop plant.drive.speed, CSP also position_kp),
 * one command mode for all joints (RIG_COMMAND has one). MODEL_ACTUATION is
 * the model's MODE_*, DRIVE_SPEED_OK whether plant.drive.speed is configured. */
int can_rig_check(const can_rig_t *c, const char *path, int8_t model_actuation, bool drive_speed_ok, char err[ERR_LEN]);

/* The command mode every joint takes (checked equal by can_rig_check). */
int8_t can_rig_command_mode(const can_rig_t *c);
const char *can_rig_mode_object_name(int8_t co402_mode); /* "0x6071 target torque", ... */

/* The bus budget at a cycle of PERIOD_US: one SYNC (with its counter byte when sync_overflow);
 * per joint one RPDO (controlword + target)
 * and two TPDOs (statusword + position; velocity + torque); the gauges' TPDOs (four a frame);
 * every node's heartbeat. */
void can_rig_busload(const can_rig_t *c, int64_t period_us, co_busload_t *b);
unsigned can_rig_rpdo_bytes(const can_rig_joint_t *j); /* 4 (CST) or 6 */
int can_rig_num_nodes(const can_rig_t *c);             /* joints + the gauge node */

/* Unit conversions (J: a joint's record). */
int32_t can_rig_position_counts(const can_rig_joint_t *j, double q_rad);
double can_rig_position_rad(const can_rig_joint_t *j, int32_t counts);
int32_t can_rig_velocity_counts(const can_rig_joint_t *j, double qd_rad_s);
double can_rig_velocity_rad(const can_rig_joint_t *j, int32_t counts_per_s);
int16_t can_rig_torque_permille(const can_rig_joint_t *j, double torque_nm);
double can_rig_torque_nm(const can_rig_joint_t *j, int16_t permille);
int16_t can_rig_strain_counts(const can_rig_t *c, double strain);
double can_rig_strain(const can_rig_t *c, int16_t counts);

#endif
