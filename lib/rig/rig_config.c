#include "rig/rig_config.h"
#include <float.h>
#include <limits.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#define NUM(key, member, lo, hi, dflt) CONFIG_FIELD_DOUBLE(rig_config_t, key, member, lo, hi, dflt)
#define INT(key, member, lo, hi, dflt) CONFIG_FIELD_INT(rig_config_t, key, member, lo, hi, dflt)
#define BOOL(key, member, dflt) CONFIG_FIELD_BOOL(rig_config_t, key, member, dflt)
#define STR(key, member, dflt) CONFIG_FIELD_STRING(rig_config_t, key, member, dflt)
#define POS DBL_MIN /* strictly positive */
#define BIG 1e12

#define PID(prefix, member) \
    NUM(prefix ".kp", member.kp, -BIG, BIG, NULL), NUM(prefix ".ki", member.ki, -BIG, BIG, "0"), \
        NUM(prefix ".kd", member.kd, -BIG, BIG, "0"), NUM(prefix ".derivative_hz", member.derivative_hz, 0, 1e6, "0"), \
        NUM(prefix ".limit", member.limit, POS, BIG, NULL)

static const config_field_t rig_fields[] = {
    STR("rig.name", name, NULL),
    STR("rig.model", model_kind, NULL),
    INT("rig.period_us", period_us, 100, 1000000, "1000"),
    STR("rig.channel_prefix", channel_prefix, ""),

    INT("plant.watchdog_us", plant.watchdog_us, 1, 10000000, "5000"),
    INT("plant.lockstep_resend_us", plant.lockstep_resend_us, 1000, 10000000, "100000"),
    INT("plant.controller_timeout_us", plant.controller_timeout_us, 0, 60000000, "0"),
    INT("plant.lockstep_timeout_us", plant.lockstep_timeout_us, 0, 3600000000, "0"),
    NUM("plant.duration_s", plant.duration_s, 0, 1e7, "0"),
    STR("plant.scenario", plant.scenario, ""),
    NUM("plant.rtol", plant.rtol, 1e-14, 1e-2, "1e-8"),
    NUM("plant.atol", plant.atol, 1e-16, 1, "1e-10"),
    NUM("plant.drive.speed.kp", plant.drive_speed.kp, 0, BIG, "0"),
    NUM("plant.drive.speed.ki", plant.drive_speed.ki, 0, BIG, "0"),
    NUM("plant.drive.speed.limit", plant.drive_speed.limit, 0, BIG, "0"),
    INT("plant.max_force_lead_us", plant.max_force_lead_us, 0, 3600000000, "10000000"),
    NUM("plant.max_force", plant.max_force, POS, 1e9, "1000"),

    PID("controller.position", controller.position),
    PID("controller.speed", controller.speed),
    INT("controller.state_timeout_us", controller.state_timeout_us, 1000, 60000000, "50000"),
    INT("controller.status_period_us", controller.status_period_us, 1000, 10000000, "20000"),
    BOOL("controller.start_enabled", controller.start_enabled, "false"),
    STR("controller.law", controller.law, "cascade"),
    STR("controller.laws", controller.laws, ""),
    STR("controller.speed_loop", controller.speed_loop, "controller"),
    NUM("controller.acceleration_ff", controller.acceleration_ff, -BIG, BIG, "0"),
    INT("controller.lockstep_wait_us", controller.lockstep_wait_us, 1000, 60000000, "1000000"),
    INT("controller.max_lead_us", controller.max_lead_us, 1000, 3600000000, "1000000"),

    INT("record.ring_bytes", record.ring_bytes, 4096, 1073741824, "1048576"),

    NUM("teleop.rate_hz", teleop.rate_hz, 0.1, 10000, "100"),
    INT("teleop.lead_us", teleop.lead_us, 0, 10000000, "10000"),
    STR("teleop.script", teleop.script, ""),
    BOOL("teleop.feed_forward", teleop.feed_forward, "false"),
    BOOL("teleop.loop", teleop.loop, "false"),
    NUM("teleop.joystick.deadzone", teleop.joystick.deadzone, 0, 0.9, "0.1"),
    NUM("teleop.joystick.max_rate", teleop.joystick.max_rate, 1e-3, 10, "0.5"),
    NUM("teleop.joystick.max_force_rate", teleop.joystick.max_force_rate, 1e-3, 100, "2.0"),
    STR("bus.auth_key", bus.auth_key, ""),
    INT("bus.auth_window_us", bus.auth_window_us, 1000, 60000000, "1000000"),
    BOOL("bus.lanes", bus.lanes, "false"),
    INT("bus.claim_us", bus.claim_us, 0, 60000000, "100000"),
    INT("bus.peer_timeout_us", bus.peer_timeout_us, 100000, 3600000000, "10000000"),
    STR("link.auth_key", link.auth_key, ""),
};

/* A relative file name in the rig file is relative to the rig file, so a rig folder can move whole. */
static int relative_to_config(const char *path, const char *key, char *value, size_t size, char err[ERR_LEN])
{
    char joined[PATH_MAX + 256];
    if (config_path_join(path, value, joined, sizeof joined)) {
        snprintf(err, ERR_LEN, "%.100s...: config path too long", path);
        return -1;
    }
    if (strlen(joined) >= size) {
        snprintf(err, ERR_LEN, "%s: %s = %s: path too long", path, key, value);
        return -1;
    }
    snprintf(value, size, "%s", joined);
    return 0;
}

/* The plant's two limits on a controller that is gone (issue 12, W6 and W7), 0 = automatic. The
 * latch must not come before the watchdog zeroes; the lockstep wait must outlast the controller's
 * own longest wait for a target (it answers a state only after it). */
static int supervision_limits(rig_config_t *cfg, const char *path, char err[ERR_LEN])
{
    int64_t *latch = &cfg->plant.controller_timeout_us, *lockstep = &cfg->plant.lockstep_timeout_us;
    /* as long as the controller bears a silent plant (controller.state_timeout_us), and a few
     * ticks past the watchdog at least */
    int64_t automatic = cfg->plant.watchdog_us + 10 * cfg->period_us;
    if (!*latch) *latch = automatic > cfg->controller.state_timeout_us ? automatic : cfg->controller.state_timeout_us;
    else if (*latch < cfg->plant.watchdog_us)
        return err_set(err,
                       "%s: plant.controller_timeout_us = %lld: below plant.watchdog_us = %lld: the plant would "
                       "declare its controller lost before it stops applying its commands",
                       path, (long long)*latch, (long long)cfg->plant.watchdog_us);
    if (!*lockstep) *lockstep = 10 * cfg->controller.lockstep_wait_us;
    else if (*lockstep <= cfg->controller.lockstep_wait_us)
        return err_set(err,
                       "%s: plant.lockstep_timeout_us = %lld: not over controller.lockstep_wait_us = %lld: a "
                       "controller waiting for a late target would be taken for a dead one",
                       path, (long long)*lockstep, (long long)cfg->controller.lockstep_wait_us);
    return 0;
}

int rig_config_load(rig_config_t *cfg, const char *path, const char *const *overrides, size_t num_overrides,
                    char err[ERR_LEN])
{
    memset(cfg, 0, sizeof *cfg);
    if (config_doc_read(&cfg->doc, path, overrides, num_overrides, err) ||
        config_load_except(&cfg->doc, "model,law,can", cfg, rig_fields, sizeof rig_fields / sizeof rig_fields[0],
                           err) ||
        models_load(&cfg->model, cfg->model_kind, &cfg->doc, err))
        return -1;
    /* the watchdog holds a command to the end of the tick it is applied in: a limit under the
     * tick would zero every command (issue 12: it was accepted) */
    if (cfg->plant.watchdog_us < cfg->period_us)
        return err_set(err,
                       "%s: plant.watchdog_us = %lld: below the tick (rig.period_us = %lld): every command would "
                       "be stale before it is applied",
                       path, (long long)cfg->plant.watchdog_us, (long long)cfg->period_us);
    /* the controller bounds a target's date by its newest state time, which the teleop's may pass
     * by a tick: the stream's own lead must fit with two ticks to spare */
    if (cfg->controller.max_lead_us < cfg->teleop.lead_us + 2 * cfg->period_us)
        return err_set(err,
                       "%s: controller.max_lead_us = %lld: below teleop.lead_us = %lld plus two ticks "
                       "(rig.period_us = %lld): the stream's own targets would be refused",
                       path, (long long)cfg->controller.max_lead_us, (long long)cfg->teleop.lead_us,
                       (long long)cfg->period_us);
    if (supervision_limits(cfg, path, err)) return -1;
    if (relative_to_config(path, "teleop.script", cfg->teleop.script, sizeof cfg->teleop.script, err) ||
        relative_to_config(path, "plant.scenario", cfg->plant.scenario, sizeof cfg->plant.scenario, err) ||
        relative_to_config(path, "bus.auth_key", cfg->bus.auth_key, sizeof cfg->bus.auth_key, err) ||
        relative_to_config(path, "link.auth_key", cfg->link.auth_key, sizeof cfg->link.auth_key, err))
        return -1;
    return 0;
}

void rig_config_print(FILE *out, const rig_config_t *cfg)
{
    config_print(out, cfg, rig_fields, sizeof rig_fields / sizeof rig_fields[0]);
    models_print(out, &cfg->model);
}
