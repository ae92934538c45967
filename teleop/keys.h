/* keys.h - the interactive terminal's keys, decoded byte by byte (arrow keys arrive as the
 * escape sequences ESC [ A..D, which may be split across reads):
 *   left/right or j/l   psi  -/+ 1 deg      (capitals J L I K U O: 5 deg)
 *   up/down or i/k      theta +/- 1 deg
 *   u/o                 phi  -/+ 1 deg
 *   + / -               contact force +/- 0.5 N
 *   space               engage on/off
 *   r                   take the robot's achieved orientation (to engage: within 5 deg)
 *   q                   quit */
#ifndef HILRIG_KEYS_H
#define HILRIG_KEYS_H

#include "pose.h"

#define KEYS_STEP_DEG 1.0
#define KEYS_BIG_DEG 5.0
#define KEYS_FORCE_N 0.5

typedef enum { KEYS_NONE, KEYS_NUDGE, KEYS_ENGAGE, KEYS_SYNC, KEYS_QUIT, KEYS_UNKNOWN } key_action_t;

typedef struct {
    int escape;  /* bytes of an escape sequence seen so far */
    double d[4]; /* KEYS_NUDGE: psi, theta, phi (rad), force (N) */
} keys_t;

/* One byte in; what it means once complete (KEYS_NONE while a sequence is incomplete). */
key_action_t keys_feed(keys_t *k, unsigned char c);

/* Applies ACTION (from keys_feed on K) to P; ROBOT is the achieved orientation for KEYS_SYNC. */
void keys_apply(const keys_t *k, key_action_t action, pose_t *p, const pose_t *robot);

#endif
