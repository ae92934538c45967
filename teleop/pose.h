/* pose.h - what a live expert source (keys, joystick) holds: the dummy probe's orientation
 * (ZXZ Euler angles, rad), the contact-force set-point (N) and engage; nudged by keys, driven
 * at rates by a joystick, and synchronised to the robot's achieved orientation on request (the
 * law engages only when the two agree). */
#ifndef HILRIG_POSE_H
#define HILRIG_POSE_H

#include <stdbool.h>

#define POSE_MAX_FORCE 20.0 /* N: more than a probe on skin needs */

typedef struct {
    double psi, theta, phi, force;
    bool engage;
} pose_t;

/* Keeps THETA in [0, pi] (ZXZ), PSI and PHI in (-pi, pi], FORCE in [0, POSE_MAX_FORCE]. */
void pose_normalise(pose_t *p);

/* D_PSI, D_THETA, D_PHI (rad) and D_FORCE (N) added, then normalised. */
void pose_nudge(pose_t *p, double d_psi, double d_theta, double d_phi, double d_force);

#endif
