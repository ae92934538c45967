/* dcaxis.h - a DC-motor axis: armature circuit, rotor, reducer and pulleys, viscous friction.
 *
 *   u = R i + L di/dt + k_e w_m,   J dw_m/dt = k_c i - b w_m,   dtheta_m/dt = w_m
 *   joint angle q = ratio * theta_m, ratio = -(D_out/D_in) * r   (probe axis 1: -0.01008)
 * State x = (i, w_m, theta_m); input u = armature voltage, clamped to +-supply. */
#ifndef HILRIG_DCAXIS_H
#define HILRIG_DCAXIS_H

#include "core/config.h"
#include "sim/model.h"

typedef struct {
    double resistance;       /* R, ohm */
    double inductance;       /* L, H */
    double back_emf;         /* k_e, V/(rad/s) */
    double torque_constant;  /* k_c, N m/A */
    double inertia;          /* J_eq at the motor shaft, kg m^2 */
    double viscous_friction; /* b at the motor shaft, N m s/rad */
    double supply_voltage;   /* amplifier saturation, V */
    double reducer;          /* r = output/input speed of the gearbox */
    double pulley_in;        /* D_in, on the reducer output, m */
    double pulley_out;       /* D_out, on the joint, m */
    double initial_position; /* joint angle at t = 0, rad */
    char joint[16];          /* joint name */
} dcaxis_params_t;

enum { DCAXIS_I, DCAXIS_W, DCAXIS_THETA, DCAXIS_NX };

double dcaxis_ratio(const dcaxis_params_t *p); /* joint speed / motor speed */
double dcaxis_clamp_voltage(const dcaxis_params_t *p, double u);
void dcaxis_derivative(const dcaxis_params_t *p, const double x[DCAXIS_NX], double u, double dx[DCAXIS_NX]);
/* A = d(dx)/dx, row-major; the model is linear so it does not depend on x. */
void dcaxis_jacobian(const dcaxis_params_t *p, double a[DCAXIS_NX][DCAXIS_NX]);
double dcaxis_electrical_time_constant(const dcaxis_params_t *p); /* L/R */
double dcaxis_mechanical_time_constant(const dcaxis_params_t *p); /* R J/(k_e k_c) */

/* The rig file's model.* keys for a DC-motor axis. */
const config_field_t *dcaxis_config_fields(size_t *n);
/* One joint driven in voltage; outputs joint angle, rate, torque and motor current. */
int dcaxis_init(model_t *m, dcaxis_params_t *p, char err[ERR_LEN]);

#endif
