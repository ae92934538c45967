#include "sim/models/dcaxis.h"
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <float.h>
#include "rig_command_t.h"

double dcaxis_ratio(const dcaxis_params_t *p)
{
    /* the pulley stage reverses the direction: Omega_S / Omega_r = -D_in / D_out */
    return -(p->pulley_in / p->pulley_out) * p->reducer;
}

double dcaxis_clamp_voltage(const dcaxis_params_t *p, double u)
{
    if (u > p->supply_voltage) return p->supply_voltage;
    if (u < -p->supply_voltage) return -p->supply_voltage;
    return u;
}

void dcaxis_derivative(const dcaxis_params_t *p, const double x[DCAXIS_NX], double u, double dx[DCAXIS_NX])
{
    double i = x[DCAXIS_I], w = x[DCAXIS_W];
    dx[DCAXIS_I] = (u - p->resistance * i - p->back_emf * w) / p->inductance;
    dx[DCAXIS_W] = (p->torque_constant * i - p->viscous_friction * w) / p->inertia;
    dx[DCAXIS_THETA] = w;
}

void dcaxis_jacobian(const dcaxis_params_t *p, double a[DCAXIS_NX][DCAXIS_NX])
{
    double l = p->inductance, j = p->inertia;
    double rows[DCAXIS_NX][DCAXIS_NX] = {
        { -p->resistance / l, -p->back_emf / l, 0 },
        { p->torque_constant / j, -p->viscous_friction / j, 0 },
        { 0, 1, 0 },
    };
    for (int r = 0; r < DCAXIS_NX; r++)
        for (int c = 0; c < DCAXIS_NX; c++) a[r][c] = rows[r][c];
}

double dcaxis_electrical_time_constant(const dcaxis_params_t *p) { return p->inductance / p->resistance; }

double dcaxis_mechanical_time_constant(const dcaxis_params_t *p)
{
    return p->resistance * p->inertia / (p->back_emf * p->torque_constant);
}

#define NUM(key, member, lo, hi, dflt) \
    { \
        key, CONFIG_DOUBLE, offsetof(dcaxis_params_t, member), 0, lo, hi, dflt \
    }
static const config_field_t fields[] = {
    { "model.joint", CONFIG_STRING, offsetof(dcaxis_params_t, joint), sizeof(((dcaxis_params_t *)0)->joint), 0, 0,
      NULL },
    NUM("model.motor.resistance", resistance, DBL_MIN, 1e12, NULL),
    NUM("model.motor.inductance", inductance, DBL_MIN, 1e12, NULL),
    NUM("model.motor.back_emf", back_emf, DBL_MIN, 1e12, NULL),
    NUM("model.motor.torque_constant", torque_constant, DBL_MIN, 1e12, NULL),
    NUM("model.motor.inertia", inertia, DBL_MIN, 1e12, NULL),
    NUM("model.motor.viscous_friction", viscous_friction, 0, 1e12, NULL),
    NUM("model.motor.supply_voltage", supply_voltage, DBL_MIN, 1e12, NULL),
    NUM("model.transmission.reducer", reducer, DBL_MIN, 1e3, NULL),
    NUM("model.transmission.pulley_in", pulley_in, DBL_MIN, 10, NULL),
    NUM("model.transmission.pulley_out", pulley_out, DBL_MIN, 10, NULL),
    NUM("model.initial_position", initial_position, -1e3, 1e3, "0"),
};

const config_field_t *dcaxis_config_fields(size_t *n)
{
    *n = sizeof fields / sizeof fields[0];
    return fields;
}

static void derivative(const model_t *m, const double *x, const double *u, const double *f, double *dx)
{
    dcaxis_derivative(m->params, x, u[0], dx);
}

static void jacobian(const model_t *m, const double *x, const double *u, const double *f, double *a)
{
    dcaxis_jacobian(m->params, (double(*)[DCAXIS_NX])a);
}

static void saturate(const model_t *m, const double *u_in, double *u_out)
{
    u_out[0] = dcaxis_clamp_voltage(m->params, u_in[0]);
}

static void output(const model_t *m, const double *x, const double *u, const double *f, model_output_t *out)
{
    const dcaxis_params_t *p = m->params;
    double ratio = dcaxis_ratio(p);
    out->position[0] = p->initial_position + ratio * x[DCAXIS_THETA];
    out->velocity[0] = ratio * x[DCAXIS_W];
    out->effort[0] = p->torque_constant * x[DCAXIS_I] / ratio; /* ideal transmission */
    out->current[0] = x[DCAXIS_I];
    out->num_strain = out->num_force = out->num_aux = 0;
}

int dcaxis_init(model_t *m, dcaxis_params_t *p, char err[ERR_LEN])
{
    if (!p->joint[0]) {
        snprintf(err, ERR_LEN, "dcaxis: model.joint is empty");
        return -1;
    }
    *m = (model_t){
        .kind = "dcaxis",
        .nx = DCAXIS_NX,
        .nq = 1,
        .nu = 1,
        .nf = 0,
        .joint_name = { p->joint },
        .actuation = RIG_COMMAND_T_MODE_VOLTAGE,
        .params = p,
        .derivative = derivative,
        .jacobian = jacobian,
        .saturate = saturate,
        .output = output,
    };
    m->x0[DCAXIS_THETA] = 0; /* the joint offset is initial_position, so the motor starts at 0 */
    return 0;
}
