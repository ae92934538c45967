/* drive_loop.h - the speed loop a drive closes itself in velocity mode (CiA 402 CSV), on the
 * motor shaft: joint speed references in, actuator inputs (what the model takes: armature
 * voltage, torque) out, a PI per joint with the gains plant.drive.speed. The sim backend runs it
 * on the simulated motor at each decision (each tick, and when a command arrives within one);
 * rig-candrive runs it at each SYNC. One piece of code, so that both drives are the same drive.
 *
 * Each decision integrates over the time since the previous one (the first over FIRST_DT_US);
 * the loop starts bumplessly from zero output at the measured speed, and again after
 * drive_loop_stop(). Caller-owned, time injected, no allocation. */
#ifndef HILRIG_DRIVE_LOOP_H
#define HILRIG_DRIVE_LOOP_H

#include <stdbool.h>
#include <stdint.h>
#include "sim/model.h"
#include "core/pid.h"

typedef struct {
    pid_gains_t gains;
    pid_state_t pid[MODEL_MAX_U];
    bool active;     /* a decision was taken since the last stop */
    int64_t last_us; /* the time of the last decision */
} drive_loop_t;

/* Whether GAINS make a speed loop (kp > 0 and limit > 0): a drive without one takes no speed
 * commands. */
bool drive_loop_configured(const pid_gains_t *gains);
void drive_loop_init(drive_loop_t *d, const pid_gains_t *gains);
void drive_loop_stop(drive_loop_t *d);
/* One decision at NOW_US for N joints: SPEED_REF[j] joint rad/s, VELOCITY[j] the measured joint
 * speed, RATIO[j] joint speed / motor speed; OUT[j] the actuator input (OUT may be SPEED_REF). */
void drive_loop_step(drive_loop_t *d, int n, int64_t now_us, int64_t first_dt_us, const double *ratio,
                     const double *velocity, const double *speed_ref, double *out);

#endif
