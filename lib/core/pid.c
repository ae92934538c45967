#include "core/pid.h"
#include <math.h>
#include <string.h>

static double clamp(double u, double limit) { return u > limit ? limit : u < -limit ? -limit : u; }

void pid_init(pid_state_t *pid, const pid_gains_t *gains)
{
    memset(pid, 0, sizeof *pid);
    pid->g = *gains;
}

void pid_reset(pid_state_t *pid, double measurement, double output)
{
    /* The integrator carries the output, so enabling at rest continues from OUTPUT. */
    pid->integral = pid->g.ki != 0 ? clamp(output, pid->g.limit) : 0;
    pid->derivative = 0;
    pid->last_measurement = measurement;
    pid->primed = 1;
}

double pid_step(pid_state_t *pid, int64_t dt_us, double reference, double measurement)
{
    const pid_gains_t *g = &pid->g;
    double dt = (double)dt_us * 1e-6;
    double e = reference - measurement;

    if (g->kd != 0 && g->derivative_hz > 0 && pid->primed && dt > 0) {
        double a = exp(-2 * M_PI * g->derivative_hz * dt);
        double rate = (measurement - pid->last_measurement) / dt;
        pid->derivative = a * pid->derivative - g->kd * (1 - a) * rate;
    }
    pid->last_measurement = measurement;
    pid->primed = 1;

    double unclamped_without_i = g->kp * e + pid->derivative;
    double candidate = pid->integral + g->ki * dt * e;
    double u = unclamped_without_i + candidate;
    /* Conditional integration: keep the new integral unless it drives a clamped output further. */
    int pushing_out = (u > g->limit && e > 0) || (u < -g->limit && e < 0);
    if (!pushing_out) pid->integral = candidate;
    return clamp(unclamped_without_i + pid->integral, g->limit);
}
