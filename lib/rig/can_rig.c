#include "rig/can_rig.h"
#include "rig/can_bus.h"
#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>
#include "canopen/co_cia402.h"
#include "rig_command_t.h"

#define POS DBL_MIN /* strictly positive, as in the rig tables */
#define BIG 1e12
#define MAX_FIELDS (11 + 7 * CAN_RIG_MAX_JOINTS + 3)
#define KEY_LEN 64

/* The table depends on the model (a block of keys per joint name, the gauges' only when it has
 * gauges), so it is built at load time; configuration is loaded once, before any loop runs. */
static config_field_t fields[MAX_FIELDS];
static char keys[MAX_FIELDS][KEY_LEN];
static size_t num_fields;

static void field(const char *key, config_type_t type, size_t offset, size_t size, double lo, double hi,
                  const char *fallback)
{
    snprintf(keys[num_fields], KEY_LEN, "%s", key);
    fields[num_fields] = (config_field_t){ keys[num_fields], type, offset, size, lo, hi, fallback };
    num_fields++;
}

#define OFF(member) offsetof(can_rig_t, member)
#define JOFF(j, member) (OFF(joint) + (size_t)(j) * sizeof(can_rig_joint_t) + offsetof(can_rig_joint_t, member))

static void build_table(const model_t *m, bool gauges)
{
    num_fields = 0;
    field("can.interface", CONFIG_STRING, OFF(interface), sizeof((can_rig_t *)0)->interface, 0, 0, "can0");
    field("can.bitrate", CONFIG_INT, OFF(bitrate), 0, 10000, 1000000, "1000000");
    field("can.bus_load_limit", CONFIG_DOUBLE, OFF(bus_load_limit), 0, POS, 1, "0.8");
    field("can.boot_timeout_ms", CONFIG_INT, OFF(boot_timeout_ms), 0, 1, 600000, "3000");
    field("can.sdo_timeout_ms", CONFIG_INT, OFF(sdo_timeout_ms), 0, 1, 60000, "200");
    field("can.transition_timeout_ms", CONFIG_INT, OFF(transition_timeout_ms), 0, 1, 60000, "500");
    field("can.heartbeat_ms", CONFIG_INT, OFF(heartbeat_ms), 0, 1, 65535, "100");
    field("can.heartbeat_timeout_ms", CONFIG_INT, OFF(heartbeat_timeout_ms), 0, 1, 65535, "300");
    field("can.rpdo_timeout_ms", CONFIG_INT, OFF(rpdo_timeout_ms), 0, 0, 65535, "20");
    field("can.tpdo_timeout_ms", CONFIG_INT, OFF(tpdo_timeout_ms), 0, 1, 600000, "5000");
    for (int j = 0; j < m->nu; j++) {
        char k[KEY_LEN];
#define JKEY(leaf) (snprintf(k, sizeof k, "can.joint.%s." leaf, m->joint_name[j]), k)
        field(JKEY("node"), CONFIG_INT, JOFF(j, node), 0, 1, 127, NULL);
        field(JKEY("mode"), CONFIG_STRING, JOFF(j, mode_name), sizeof((can_rig_joint_t *)0)->mode_name, 0, 0, NULL);
        field(JKEY("counts_per_rev"), CONFIG_DOUBLE, JOFF(j, counts_per_rev), 0, POS, BIG, NULL);
        field(JKEY("gear_ratio"), CONFIG_DOUBLE, JOFF(j, gear_ratio), 0, -BIG, BIG, "0");
        field(JKEY("rated_torque"), CONFIG_DOUBLE, JOFF(j, rated_torque), 0, POS, BIG, NULL);
        field(JKEY("position_kp"), CONFIG_DOUBLE, JOFF(j, position_kp), 0, 0, BIG, "0");
        field(JKEY("eds"), CONFIG_FILE, JOFF(j, eds), sizeof((can_rig_joint_t *)0)->eds, 0, 0, "");
#undef JKEY
    }
    if (gauges) {
        field("can.gauges.node", CONFIG_INT, OFF(gauge_node), 0, 1, 127, NULL);
        field("can.gauges.counts_per_strain", CONFIG_DOUBLE, OFF(counts_per_strain), 0, POS, BIG, NULL);
        field("can.gauges.eds", CONFIG_FILE, OFF(gauge_eds), sizeof((can_rig_t *)0)->gauge_eds, 0, 0, "");
    }
}

static int model_gauges(const model_t *m)
{
    double u[MODEL_MAX_U] = { 0 }, f[MODEL_MAX_F] = { 0 };
    model_output_t out;
    m->output(m, m->x0, u, f, &out);
    return out.num_strain;
}

int can_rig_load(can_rig_t *c, const rig_model_t *rm, const config_doc_t *doc, char err[ERR_LEN])
{
    const model_t *m = &rm->model;
    const char *path = doc->path;
    memset(c, 0, sizeof *c);
    int gauges = model_gauges(m);
    if (gauges > CAN_RIG_MAX_GAUGES) {
        return err_set(err, "%s: can: the model has %d strain gauges, one amplifier node takes %d", path, gauges,
                       CAN_RIG_MAX_GAUGES);
    }
    build_table(m, gauges > 0);
    if (config_load_section(doc, "can", c, fields, num_fields, err)) return -1;
    c->num_joints = m->nu;
    c->num_gauges = gauges;
    for (int j = 0; j < m->nu; j++) {
        can_rig_joint_t *jt = &c->joint[j];
        snprintf(jt->name, sizeof jt->name, "%s", m->joint_name[j]);
        if (!strcmp(jt->mode_name, "cst")) jt->mode = CO_402_MODE_CST, jt->command_mode = RIG_COMMAND_T_MODE_TORQUE;
        else if (!strcmp(jt->mode_name, "csv"))
            jt->mode = CO_402_MODE_CSV, jt->command_mode = RIG_COMMAND_T_MODE_VELOCITY;
        else if (!strcmp(jt->mode_name, "csp"))
            jt->mode = CO_402_MODE_CSP, jt->command_mode = RIG_COMMAND_T_MODE_POSITION;
        else {
            return err_set(err, "%s: can.joint.%s.mode = %s: expected cst, csv or csp", path, jt->name, jt->mode_name);
        }
        /* the model's transmission wins; a model without one (ratio 1) takes the file's */
        double model_ratio = models_motor_ratio(rm, j);
        if (jt->gear_ratio == 0) {
            jt->gear_ratio = model_ratio;
        } else if (model_ratio != 1 && fabs(jt->gear_ratio - model_ratio) > 1e-9 * fabs(model_ratio)) {
            return err_set(err,
                           "%s: can.joint.%s.gear_ratio = %.17g: the model's transmission gives %.17g "
                           "(leave it 0)",
                           path, jt->name, jt->gear_ratio, model_ratio);
        }
        for (int i = 0; i < j; i++)
            if (c->joint[i].node == jt->node) {
                return err_set(err, "%s: can.joint.%s.node = %lld: also joint %s's node", path, jt->name,
                               (long long)jt->node, c->joint[i].name);
            }
        if (gauges && c->gauge_node == jt->node) {
            return err_set(err, "%s: can.gauges.node = %lld: also joint %s's node", path, (long long)c->gauge_node,
                           jt->name);
        }
    }
    if (c->heartbeat_timeout_ms <= c->heartbeat_ms) {
        return err_set(err, "%s: can.heartbeat_timeout_ms = %lld: not longer than can.heartbeat_ms = %lld", path,
                       (long long)c->heartbeat_timeout_ms, (long long)c->heartbeat_ms);
    }
    return 0;
}

int can_rig_check(const can_rig_t *c, const char *path, int8_t model_actuation, bool drive_speed_ok, char err[ERR_LEN])
{
    for (int j = 0; j < c->num_joints; j++) {
        const can_rig_joint_t *jt = &c->joint[j];
        const char *why = NULL;
        if (jt->mode == CO_402_MODE_CST && model_actuation != RIG_COMMAND_T_MODE_TORQUE)
            why = "cyclic synchronous torque needs a torque-actuated model";
        else if (jt->mode != CO_402_MODE_CST && !drive_speed_ok)
            why = "the drive's speed loop plant.drive.speed is not configured (kp and limit > 0)";
        else if (jt->mode == CO_402_MODE_CSP && !(jt->position_kp > 0))
            why = "cyclic synchronous position needs the drive's position loop (position_kp > 0)";
        else if (jt->command_mode != c->joint[0].command_mode)
            why = "RIG_COMMAND has one mode for all joints: give every joint the same mode";
        if (why) { return err_set(err, "%s: can.joint.%s.mode = %s: %s", path, jt->name, jt->mode_name, why); }
    }
    return 0;
}

int8_t can_rig_command_mode(const can_rig_t *c) { return c->num_joints ? c->joint[0].command_mode : 0; }

const char *can_rig_mode_object_name(int8_t mode)
{
    switch (mode) {
    case CO_402_MODE_CST: return "0x6071 target torque";
    case CO_402_MODE_CSV: return "0x60FF target velocity";
    case CO_402_MODE_CSP: return "0x607A target position";
    }
    return "no target";
}

unsigned can_rig_rpdo_bytes(const can_rig_joint_t *j) { return j->mode == CO_402_MODE_CST ? 4 : 6; }

int can_rig_num_nodes(const can_rig_t *c) { return c->num_joints + (c->num_gauges > 0); }

/* The master's own budget (co_master_t), so that the check and the cycle cannot disagree. */
void can_rig_busload(const can_rig_t *c, int64_t period_us, co_busload_t *b)
{
    co_master_t m;
    co_txq_t tx = { .count = 0 };
    can_bus_master_init(&m, c, period_us, NULL, &tx);
    *b = m.load;
}

static int32_t to_i32(double v)
{
    if (!(v == v)) return 0; /* NaN: nothing to say */
    v = nearbyint(v);
    return v >= 2147483647.0 ? INT32_MAX : v <= -2147483648.0 ? INT32_MIN : (int32_t)v;
}

static int16_t to_i16(double v)
{
    if (!(v == v)) return 0;
    v = nearbyint(v);
    return v >= 32767.0 ? INT16_MAX : v <= -32768.0 ? INT16_MIN : (int16_t)v;
}

/* counts per joint radian: motor revolutions per joint radian times counts per revolution */
static double counts_per_rad(const can_rig_joint_t *j) { return j->counts_per_rev / (2 * M_PI * j->gear_ratio); }

int32_t can_rig_position_counts(const can_rig_joint_t *j, double q) { return to_i32(q * counts_per_rad(j)); }
double can_rig_position_rad(const can_rig_joint_t *j, int32_t counts) { return counts / counts_per_rad(j); }
static double clamp(double v, double limit) { return v > limit ? limit : v < -limit ? -limit : v; }

int32_t can_rig_velocity_counts(const can_rig_joint_t *j, double qd)
{
    return to_i32(clamp(qd * counts_per_rad(j), CAN_RIG_MAX_VELOCITY));
}
double can_rig_velocity_rad(const can_rig_joint_t *j, int32_t counts) { return counts / counts_per_rad(j); }
int16_t can_rig_torque_permille(const can_rig_joint_t *j, double tau)
{
    return to_i16(clamp(tau / j->rated_torque * 1000, CAN_RIG_MAX_PERMILLE));
}
double can_rig_torque_nm(const can_rig_joint_t *j, int16_t permille) { return permille * j->rated_torque / 1000; }
int16_t can_rig_strain_counts(const can_rig_t *c, double strain) { return to_i16(strain * c->counts_per_strain); }
double can_rig_strain(const can_rig_t *c, int16_t counts) { return counts / c->counts_per_strain; }
