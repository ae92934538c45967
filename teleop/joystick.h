/* joystick.h - a Linux gamepad or joystick (evdev, /dev/input/event*) as the expert's probe:
 * sticks give orientation and force RATES, buttons toggle engage and synchronise.
 *   ABS_X: psi rate        ABS_Y: theta rate (up = +)     ABS_RX: phi rate
 *   ABS_RY: force rate (up = +)
 *   BTN_SOUTH (A) / BTN_TRIGGER: engage on/off     BTN_EAST (B) / BTN_THUMB: take the robot's orientation
 * Axis ranges come from the device (EVIOCGABS); a source that has none (a FIFO in tests)
 * uses the range of a 16-bit stick. Within DEADZONE of centre (fraction of the half range) an
 * axis reads 0, beyond it the rate rises linearly to its maximum at full deflection. */
#ifndef HILRIG_JOYSTICK_H
#define HILRIG_JOYSTICK_H

#include <linux/input.h>
#include <stdbool.h>
#include "pose.h"
#include "core/err.h"

enum { JOY_PSI, JOY_THETA, JOY_PHI, JOY_FORCE, JOY_AXES };

typedef struct {
    int fd;
    int32_t min[JOY_AXES], max[JOY_AXES];
    double deflection[JOY_AXES];      /* -1..1 */
    int engage_presses, sync_presses; /* not yet applied */
    long events, ignored;
} joystick_t;

/* Opens PATH non-blocking; -1 with a message naming the device (and, for a device without
 * sticks, what it lacks). */
int joystick_open(joystick_t *j, const char *path, char err[ERR_LEN]);
void joystick_close(joystick_t *j);
/* Reads what is waiting; -1 when the device is gone (unplugged). */
int joystick_poll(joystick_t *j);
/* One event (what joystick_poll feeds; tests call it directly). */
void joystick_event(joystick_t *j, const struct input_event *e);
/* Moves P by the sticks over DT seconds (MAX_RATE rad/s, MAX_FORCE_RATE N/s at full deflection),
 * and applies the buttons pressed since the last call (ROBOT: the achieved orientation). */
void joystick_apply(joystick_t *j, double dt, double deadzone, double max_rate, double max_force_rate, pose_t *p,
                    const pose_t *robot);

#endif
