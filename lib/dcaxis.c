#include "dcaxis.h"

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

void dcaxis_derivative(const dcaxis_params_t *p, const double x[DCAXIS_NX], double u,
                       double dx[DCAXIS_NX])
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

double dcaxis_electrical_time_constant(const dcaxis_params_t *p)
{
    return p->inductance / p->resistance;
}

double dcaxis_mechanical_time_constant(const dcaxis_params_t *p)
{
    return p->resistance * p->inertia / (p->back_emf * p->torque_constant);
}
