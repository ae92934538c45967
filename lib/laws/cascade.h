/* cascade.h - cascaded loops for one axis, as on the probe holder's axis card:
 *   position PID (joint rad -> joint speed reference, rad/s, plus optional feed-forward)
 *   -> speed PI on the motor shaft (motor rad/s -> armature voltage, clamped to the supply).
 * The joint-to-motor ratio converts between the two (negative on the probe: the pulleys
 * reverse the direction). Caller-owned, time injected, no allocation. */
#ifndef HILRIG_CASCADE_H
#define HILRIG_CASCADE_H

#include <stdint.h>
#include "core/pid.h"

typedef struct {
    pid_state_t position, speed;
    double ratio;           /* joint speed / motor speed */
    double acceleration_ff; /* output per motor rad/s^2 of reference acceleration (0: none) */
    double speed_reference; /* last joint speed reference, rad/s (for status and tests) */
} cascade_t;

void cascade_init(cascade_t *c, const pid_gains_t *position, const pid_gains_t *speed, double ratio);
/* Bumpless enable at rest or in motion: both loops start from zero output at the measurement. */
void cascade_enable(cascade_t *c, double q, double qdot);
/* The position loop alone (the speed loop runs in the drive): the joint speed reference. */
double cascade_speed_reference(cascade_t *c, int64_t dt_us, double q_ref, double qdot_ff, double q);
/* One tick: returns the armature voltage. QDOT_FF is added to the speed reference unless NaN. */
double cascade_step(cascade_t *c, int64_t dt_us, double q_ref, double qdot_ff, double q, double qdot);
/* The same with an acceleration feed-forward QDDOT_FF (NaN: none), scaled by acceleration_ff. */
double cascade_step_ff(cascade_t *c, int64_t dt_us, double q_ref, double qdot_ff, double qddot_ff, double q,
                       double qdot);

#endif
