/* live.h - the expert at the keyboard (--interactive) or on a gamepad (--joystick DEV): streams
 * RIG_PROBE_TARGET at teleop.rate_hz in real time from a pose the keys nudge or the sticks
 * drive, starting from the robot's achieved orientation (RIG_STATE aux psi, theta, phi) with
 * engage off. The interactive screen shows the streamed values, the link (age of the newest
 * state, the controller's mode and engagement from RIG_STATUS) and the robot's orientation. A
 * plant silent for controller.state_timeout_us is said on stderr and nothing is streamed (the
 * pose held) until states come again. */
#ifndef HILRIG_LIVE_H
#define HILRIG_LIVE_H

#include <lcm/lcm.h>
#include <stdbool.h>
#include "core/link_auth.h"
#include "core/record_report.h"
#include "core/seal.h"
#include "rig/rig_config.h"

typedef struct {
    const rig_config_t *cfg;
    lcm_t *lcm;
    lcm_t *lcm_state;        /* the state's lane (core/bus.h; without lanes: lcm) */
    const char *url;         /* shown on the screen */
    const link_key_t *key;   /* sign with it; NULL: unsigned */
    seal_t *seal;            /* the bus's (core/seal.h) */
    bool interactive;        /* keys and screen on the terminal */
    const char *joystick;    /* evdev device, or NULL */
    record_t *record;        /* --record: what it publishes (NULL: none) */
    record_report_t *report; /* the record's health on RIG_RECORD */
} live_options_t;

/* Runs until q, SIGINT/SIGTERM or the joystick goes away. Returns 0, or 1/2 after a message on
 * stderr (2: the terminal or the device cannot be used). */
int live_run(const live_options_t *o);

#endif
