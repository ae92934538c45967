#include "laws/cascade.h"
#include <math.h>

void cascade_init(cascade_t *c, const pid_gains_t *position, const pid_gains_t *speed, double ratio)
{
    pid_init(&c->position, position);
    pid_init(&c->speed, speed);
    c->ratio = ratio;
    c->speed_reference = 0;
}

void cascade_enable(cascade_t *c, double q, double qdot)
{
    pid_reset(&c->position, q, 0);
    pid_reset(&c->speed, qdot / c->ratio, 0);
    c->speed_reference = 0;
}

double cascade_speed_reference(cascade_t *c, int64_t dt_us, double q_ref, double qdot_ff, double q)
{
    double w_ref = pid_step(&c->position, dt_us, q_ref, q);
    if (isfinite(qdot_ff)) w_ref += qdot_ff;
    double limit = c->position.g.limit;
    w_ref = w_ref > limit ? limit : w_ref < -limit ? -limit : w_ref;
    c->speed_reference = w_ref;
    return w_ref;
}

double cascade_step(cascade_t *c, int64_t dt_us, double q_ref, double qdot_ff, double q, double qdot)
{
    return cascade_step_ff(c, dt_us, q_ref, qdot_ff, NAN, q, qdot);
}

double cascade_step_ff(cascade_t *c, int64_t dt_us, double q_ref, double qdot_ff, double qddot_ff,
                       double q, double qdot)
{
    double w_ref = cascade_speed_reference(c, dt_us, q_ref, qdot_ff, q);
    double u = pid_step(&c->speed, dt_us, w_ref / c->ratio, qdot / c->ratio);
    if (c->acceleration_ff != 0 && isfinite(qddot_ff)) {   /* the torque the motion needs, ahead */
        double limit = c->speed.g.limit;
        u += c->acceleration_ff * qddot_ff / c->ratio;
        u = u > limit ? limit : u < -limit ? -limit : u;
    }
    return u;
}
