/* pid.h - discrete PID for 1 kHz loops: derivative on the measurement through a first-order
 * filter, output clamp, and anti-windup by conditional integration (the integrator does not move
 * while the output is clamped in the direction the error pushes it).
 *
 *   u_k = kp e_k + I_k + D_k,      e_k = r_k - y_k
 *   I_k = I_{k-1} + ki T e_k       (skipped when u would saturate further)
 *   D_k = a D_{k-1} - kd (1 - a) (y_k - y_{k-1}) / T,   a = exp(-2 pi fc T)
 * Caller-owned struct, time injected: pid_step(pid, dt_us, ...). */
#ifndef HILRIG_PID_H
#define HILRIG_PID_H

#include <stdint.h>

typedef struct {
    double kp, ki, kd;    /* u per unit error, per unit error-second, per unit error/second */
    double derivative_hz; /* derivative filter cut-off; 0 = derivative off */
    double limit;         /* |u| <= limit */
} pid_gains_t;

typedef struct {
    pid_gains_t g;
    double integral, derivative, last_measurement;
    int primed; /* last_measurement valid */
} pid_state_t;

void pid_init(pid_state_t *pid, const pid_gains_t *gains);
/* Bumpless start: the next step outputs OUTPUT (clamped) for zero error at MEASUREMENT. */
void pid_reset(pid_state_t *pid, double measurement, double output);
double pid_step(pid_state_t *pid, int64_t dt_us, double reference, double measurement);

#endif
