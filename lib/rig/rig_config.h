/* rig_config.h - one rig's YAML file (config/<rig>.yaml) as a struct. Every process loads the
 * whole file, so a typo anywhere is caught by whichever process starts first. */
#ifndef HILRIG_RIG_CONFIG_H
#define HILRIG_RIG_CONFIG_H

#include <stdbool.h>
#include <stdint.h>
#include "core/config.h"
#include "sim/models/models.h"
#include "core/pid.h"

typedef struct {
    double deadzone;       /* fraction of the half range read as 0 */
    double max_rate;       /* rad/s at full deflection (psi, theta, phi) */
    double max_force_rate; /* N/s at full deflection */
} rig_joystick_t;

typedef struct {
    config_doc_t doc; /* the file and its --set overrides, read once: every loader
                         (the laws, the CAN section) takes its keys from here */
    char name[32];
    char model_kind[16];     /* which plant model: lib/sim/models/models.h */
    int64_t period_us;       /* the plant's tick */
    char channel_prefix[32]; /* prepended to every RIG_* channel */
    rig_model_t model;       /* the `model:` section: the sim integrates it, the controller
                                takes the transmission (and later feed-forward) from it */

    struct {
        int64_t watchdog_us;        /* command older than this: zero actuation */
        int64_t lockstep_resend_us; /* lockstep: republish the state this often while waiting */
        double duration_s;          /* stop after this much sim time; 0 = run until signalled */
        char scenario[256];         /* force profile CSV (time, <force>...), relative to the config */
        double rtol, atol;          /* CVODE tolerances */
        pid_gains_t drive_speed;    /* the drive's own speed loop (MODE_VELOCITY commands);
                                       kp = 0: the drive takes no speed commands */
        int64_t max_force_lead_us;  /* a RIG_FORCE dated further after the plant's time is refused */
        double max_force;           /* a RIG_FORCE value beyond +-max_force (N) is refused */

        /* a controller gone (issue 12, W6, W7); 0 in the file: automatic */
        int64_t controller_timeout_us; /* states unanswered this long: FAULT_CONTROLLER_LOST latched until
                                          the operator's reset or enable (0: the larger of
                                          controller.state_timeout_us and watchdog_us + 10 ticks) */
        int64_t lockstep_timeout_us;   /* lockstep: no answer for this long: say so, exit 1 (0: 10 x
                                          controller.lockstep_wait_us) */
    } plant;

    struct {
        pid_gains_t position;     /* joint rad -> joint speed reference rad/s */
        pid_gains_t speed;        /* motor rad/s -> armature voltage V */
        int64_t state_timeout_us; /* no state for this long while enabled: FAULT */
        int64_t status_period_us; /* RIG_STATUS period, state time base */
        bool start_enabled;       /* enable at start-up, as if an operator had */
        char law[24];             /* lib/laws/law.h: cascade, stiffness, ... */
        char laws[96];            /* others RIG_OPERATOR may select, comma-separated */
        double acceleration_ff;   /* cascade: output per motor rad/s^2 of target acceleration */
        char speed_loop[16];      /* cascade: "controller", or "drive" (send MODE_VELOCITY) */
        int64_t lockstep_wait_us; /* lockstep: longest wait for a promised target (wall) */
        int64_t max_lead_us;      /* a target dated further after the state time is refused */
    } controller;

    struct {
        double rate_hz;          /* target stream rate */
        int64_t lead_us;         /* targets are sent this long before they take effect */
        char script[256];        /* CSV script, relative to the config file's folder */
        bool feed_forward;       /* send the script's slope as target velocity */
        bool loop;               /* play the script again and again (time keeps running) */
        rig_joystick_t joystick; /* --joystick: the sticks' rates */
    } teleop;

    struct {
        int64_t ring_bytes; /* --record: the ring between the loop and the record's writer (lib/core/record.h) */
    } record;

    struct {
        char auth_key[256];      /* the rig's bus key file (lib/core/seal.h), relative to the config;
                                   "" = a bus without a key: seals name senders, prove nothing */
        int64_t auth_window_us;  /* an authenticated message older (or further ahead) than this: refused */
        bool lanes;              /* the state and the command on ports of their own (core/bus.h) */
        int64_t claim_us;        /* how long a process listens at start for another rig under its prefix */
        int64_t peer_timeout_us; /* --wait-peers: how long it waits for its peers (rig/peers.h) */
    } bus;

    struct {
        char auth_key[256]; /* teleop <-> controller shared key file (lib/core/link_auth.h),
                               relative to the config; "" = unauthenticated */
    } link;
} rig_config_t;

/* The sections rig_config_load reads (besides model: and law:, which their owners read). */
#define RIG_CONFIG_SECTIONS "rig,plant,controller,teleop,bus,link,can,record"

/* Reads PATH and OVERRIDES into cfg->doc, then loads the rig's sections and its model from it.
 * Returns 0, or -1 with a one-line message naming file, key and value. */
int rig_config_load(rig_config_t *cfg, const char *path, const char *const *overrides, size_t num_overrides,
                    char err[ERR_LEN]);

void rig_config_print(FILE *out, const rig_config_t *cfg);

#endif
