#include "sim/models/probe.h"
#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>
#include "sim/probe_geometry.h"
#include "rig_command_t.h"

#define NUM(key, member, lo, hi, dflt) CONFIG_FIELD_DOUBLE(probe_params_t, key, member, lo, hi, dflt)
#define POS DBL_MIN

static const config_field_t fields[] = {
    NUM("model.motor.resistance", motor.resistance, POS, 1e12, NULL),
    NUM("model.motor.inductance", motor.inductance, POS, 1e12, NULL),
    NUM("model.motor.back_emf", motor.back_emf, POS, 1e12, NULL),
    NUM("model.motor.torque_constant", motor.torque_constant, POS, 1e12, NULL),
    NUM("model.motor.viscous_friction", motor.viscous_friction, 0, 1e12, NULL),
    NUM("model.motor.supply_voltage", motor.supply_voltage, POS, 1e12, NULL),
    NUM("model.transmission.reducer", motor.reducer, POS, 1e3, NULL),
    NUM("model.transmission.pulley_in", motor.pulley_in, POS, 10, NULL),
    NUM("model.transmission.pulley_out", motor.pulley_out, POS, 10, NULL),
    NUM("model.inertia.r1", inertia[PROBE_R1], POS, 1e3, NULL),
    NUM("model.inertia.r2", inertia[PROBE_R2], POS, 1e3, NULL),
    NUM("model.inertia.r3", inertia[PROBE_R3], POS, 1e3, NULL),
    NUM("model.inertia.t", inertia[PROBE_T], POS, 1e3, NULL),
    NUM("model.geometry.alpha", alpha, 0, M_PI / 2, NULL),
    NUM("model.stops.r1_min", stop_min[0], -10, 10, NULL),
    NUM("model.stops.r1_max", stop_max[0], -10, 10, NULL),
    NUM("model.stops.r2_min", stop_min[1], -10, 10, NULL),
    NUM("model.stops.r2_max", stop_max[1], -10, 10, NULL),
    NUM("model.stops.stiffness", stop_stiffness, POS, 1e12, NULL),
    NUM("model.stops.damping", stop_damping, 0, 1e12, NULL),
    NUM("model.translation.lead", lead, POS, 1, NULL),
    NUM("model.translation.carriage_mass", carriage_mass, 0, 1e3, NULL),
    NUM("model.skin.position", skin_position, -1, 1, NULL),
    NUM("model.skin.stiffness", skin_stiffness, POS, 1e12, NULL),
    NUM("model.skin.damping", skin_damping, 0, 1e12, NULL),
    NUM("model.initial.r1", initial[PROBE_R1], -10, 10, "0"),
    NUM("model.initial.r2", initial[PROBE_R2], -10, 10, NULL),
    NUM("model.initial.r3", initial[PROBE_R3], -100, 100, "0"),
    NUM("model.initial.t", initial[PROBE_T], -1, 1, "0"),
};

const config_field_t *probe_config_fields(size_t *n)
{
    *n = sizeof fields / sizeof fields[0];
    return fields;
}

double probe_ratio(const probe_params_t *p, int axis)
{
    return axis == PROBE_T ? p->lead / (2 * M_PI) : dcaxis_ratio(&p->motor);
}

/* Joint position and rate of axis A from the state. */
static double joint_q(const probe_params_t *p, const double *x, int a)
{
    return p->initial[a] + probe_ratio(p, a) * x[3 * a + DCAXIS_THETA];
}

static double joint_qd(const probe_params_t *p, const double *x, int a)
{
    return probe_ratio(p, a) * x[3 * a + DCAXIS_W];
}

/* The stop torque at joint A (R1 or R2) in its current regime: a spring-damper that only
 * pushes back into the range. */
static double stop_torque(const probe_params_t *p, const double *x, int a)
{
    int side = p->stop_engaged[a];
    if (!side) return 0;
    double limit = side > 0 ? p->stop_max[a] : p->stop_min[a];
    double t = -p->stop_stiffness * (joint_q(p, x, a) - limit) - p->stop_damping * joint_qd(p, x, a);
    return side > 0 ? fmin(t, 0) : fmax(t, 0);
}

/* The skin's push on the probe (>= 0 N, along -T) in the current regime. */
static double contact_force(const probe_params_t *p, const double *x)
{
    if (!p->in_contact) return 0;
    double depth = joint_q(p, x, PROBE_T) - p->skin_position;
    return fmax(0, p->skin_stiffness * depth + p->skin_damping * joint_qd(p, x, PROBE_T));
}

static void derivative(const model_t *m, const double *x, const double *u, const double *f, double *dx)
{
    const probe_params_t *p = m->params;
    for (int a = 0; a < PROBE_AXES; a++) {
        const double *xa = x + 3 * a;
        double *da = dx + 3 * a;
        double load = a < 2 ? stop_torque(p, x, a) : a == PROBE_T ? -contact_force(p, x) : 0;
        const dcaxis_params_t *mp = &p->motor;
        da[DCAXIS_I] = (u[a] - mp->resistance * xa[DCAXIS_I] - mp->back_emf * xa[DCAXIS_W]) / mp->inductance;
        /* a joint torque (force) F reaches the motor shaft as ratio * F: the same power */
        da[DCAXIS_W] = (mp->torque_constant * xa[DCAXIS_I] - mp->viscous_friction * xa[DCAXIS_W] +
                        probe_ratio(p, a) * load) /
                       p->inertia_total[a];
        da[DCAXIS_THETA] = xa[DCAXIS_W];
    }
}

static void saturate(const model_t *m, const double *u_in, double *u_out)
{
    const probe_params_t *p = m->params;
    for (int a = 0; a < PROBE_AXES; a++) u_out[a] = dcaxis_clamp_voltage(&p->motor, u_in[a]);
}

static void roots(const model_t *m, const double *x, double *g)
{
    const probe_params_t *p = m->params;
    g[PROBE_ROOT_R1_MAX] = joint_q(p, x, PROBE_R1) - p->stop_max[0];
    g[PROBE_ROOT_R1_MIN] = joint_q(p, x, PROBE_R1) - p->stop_min[0];
    g[PROBE_ROOT_R2_MAX] = joint_q(p, x, PROBE_R2) - p->stop_max[1];
    g[PROBE_ROOT_R2_MIN] = joint_q(p, x, PROBE_R2) - p->stop_min[1];
    g[PROBE_ROOT_SKIN] = joint_q(p, x, PROBE_T) - p->skin_position;
}

/* CROSSED[i] is +1 where g_i rose through zero, -1 where it fell. */
static void on_root(model_t *m, const double *x, const int *crossed)
{
    probe_params_t *p = m->params;
    for (int a = 0; a < 2; a++) {
        int hi = crossed[2 * a], lo = crossed[2 * a + 1];
        if (hi) p->stop_engaged[a] = hi > 0 ? +1 : 0; /* into the max stop, or back out */
        if (lo) p->stop_engaged[a] = lo < 0 ? -1 : 0;
    }
    if (crossed[PROBE_ROOT_SKIN]) p->in_contact = crossed[PROBE_ROOT_SKIN] > 0;
}

static void output(const model_t *m, const double *x, const double *u, const double *f, model_output_t *out)
{
    const probe_params_t *p = m->params;
    for (int a = 0; a < PROBE_AXES; a++) {
        double ratio = probe_ratio(p, a);
        out->position[a] = joint_q(p, x, a);
        out->velocity[a] = joint_qd(p, x, a);
        out->effort[a] = p->motor.torque_constant * x[3 * a + DCAXIS_I] / ratio; /* ideal transmission */
        out->current[a] = x[3 * a + DCAXIS_I];
    }
    double q[3] = { out->position[0], out->position[1], out->position[2] };
    probe_euler_t e = probe_direct(p->alpha, q);
    out->num_aux = 3;
    out->aux[0] = e.psi;
    out->aux[1] = e.theta;
    out->aux[2] = e.phi;
    out->num_strain = 0;
    out->num_force = 1;
    out->force[0] = contact_force(p, x);
}

int probe_init(model_t *m, probe_params_t *p, char err[ERR_LEN])
{
    for (int a = 0; a < 2; a++) {
        if (p->stop_min[a] >= p->stop_max[a]) {
            snprintf(err, ERR_LEN, "probe: model.stops.r%d_min must be below r%d_max", a + 1, a + 1);
            return -1;
        }
        if (p->initial[a] <= p->stop_min[a] || p->initial[a] >= p->stop_max[a]) {
            snprintf(err, ERR_LEN, "probe: model.initial.r%d = %g is not inside its stops (%g, %g)", a + 1,
                     p->initial[a], p->stop_min[a], p->stop_max[a]);
            return -1;
        }
        p->stop_engaged[a] = 0;
    }
    if (p->initial[PROBE_T] >= p->skin_position) {
        snprintf(err, ERR_LEN, "probe: model.initial.t = %g must start off the skin (< model.skin.position = %g)",
                 p->initial[PROBE_T], p->skin_position);
        return -1;
    }
    p->in_contact = 0;
    p->motor.inertia = p->inertia[PROBE_R1]; /* for dcaxis_* helpers on axis 1 */
    for (int a = 0; a < PROBE_AXES; a++) p->inertia_total[a] = p->inertia[a];
    double r_t = probe_ratio(p, PROBE_T);
    p->inertia_total[PROBE_T] += p->carriage_mass * r_t * r_t; /* the carriage seen at the motor */
    static const char *const names[PROBE_AXES] = { "R1", "R2", "R3", "T" };
    *m = (model_t){
        .kind = "probe",
        .nx = 3 * PROBE_AXES,
        .nq = PROBE_AXES,
        .nu = PROBE_AXES,
        .nf = 0,
        .actuation = RIG_COMMAND_T_MODE_VOLTAGE,
        .params = p,
        .derivative = derivative,
        .jacobian = NULL,
        .saturate = saturate,
        .output = output,
        .nroots = PROBE_ROOTS,
        .roots = roots,
        .on_root = on_root,
        .aux_name = { "psi", "theta", "phi" },
    };
    for (int a = 0; a < PROBE_AXES; a++) m->joint_name[a] = names[a];
    return 0;
}
