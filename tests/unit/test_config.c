/* lib/config (generic table loader) and lib/rig_config (the rig schema) against YAML files
 * written to a temporary folder, with expected values and error lines checked by hand.
 * Run from the repository root (make test does): the shipped config/probe-r1.yaml is read. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <ftw.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include "core/config.h"
#include "rig/rig_config.h"
#include "config_testing.h"
#include "testing.h"

static char err[ERR_LEN];
static rig_config_t cfg;

/* A complete minimal rig file: every required key, no optional one. Line numbers matter to
 * the tests below (resistance is line 6, inductance 7, supply_voltage 12). */
static const char BASE[] = "rig: {name: bench, model: dcaxis}\n" /*  1 */
                           "model:\n"                            /*  2 */
                           "  joint: J1\n"                       /*  3 */
                           "  # the DC motor axis\n"             /*  4 */
                           "  motor:\n"                          /*  5 */
                           "    resistance: 2.5\n"               /*  6 */
                           "    inductance: 1.0e-3\n"            /*  7 */
                           "    back_emf: 0.02\n"                /*  8 */
                           "    torque_constant: 0.03\n"         /*  9 */
                           "    inertia: 1.0e-5\n"               /* 10 */
                           "    viscous_friction: 0\n"           /* 11 */
                           "    supply_voltage: 12\n"            /* 12 */
                           "  transmission:\n"                   /* 13 */
                           "    reducer: 0.1\n"                  /* 14 */
                           "    pulley_in: 0.01\n"               /* 15 */
                           "    pulley_out: 0.02\n"              /* 16 */
                           "controller:\n"                       /* 17 */
                           "  position:\n"                       /* 18 */
                           "    kp: 10\n"                        /* 19 */
                           "    limit: 5\n"                      /* 20 */
                           "  speed:\n"                          /* 21 */
                           "    kp: 0.5\n"                       /* 22 */
                           "    limit: 12\n";                    /* 23 */

static int setup(void **state) { return tmpdir_make("config"); }
static int teardown(void **state) { return tmpdir_remove(); }

/* BASE with the single occurrence of OLD replaced by NEW (OLD must occur exactly once). */
static const char *base_with(const char *old, const char *new)
{
    static char text[4096];
    const char *at = strstr(BASE, old);
    assert_non_null(at);
    assert_null(strstr(at + 1, old));
    snprintf(text, sizeof text, "%.*s%s%s", (int)(at - BASE), BASE, new, at + strlen(old));
    return text;
}

/* Every error must be a single line: no newline anywhere in the message. */
static void assert_one_line(const char *msg)
{
    assert_true(msg[0] != '\0');
    assert_null(strchr(msg, '\n'));
}

/* Loads TEXT (written as NAME) with OVERRIDES; expects failure and returns the error. */
static int lines_of(const char *text)
{
    int n = 0;
    for (; *text; text++) n += *text == '\n';
    return n;
}

static const char *load_fails(const char *name, const char *text, const char *const *ov, size_t nov)
{
    const char *path = write_file(name, text);
    memset(err, 0, sizeof err);
    assert_int_equal(rig_config_load(&cfg, path, ov, nov, err), -1);
    assert_one_line(err);
    return path;
}

/* ---- rig_config_load: happy paths ------------------------------------------------------ */

/* The shipped file loads and every value matches the file text (doubles: strtod and the
 * compiler round the same decimal literal identically, so equality is exact). */
static void shipped_probe_config(void **state)
{
    memset(err, 0, sizeof err);
    int rc = rig_config_load(&cfg, "config/probe-r1.yaml", NULL, 0, err);
    if (rc) print_error("%s\n", err);
    assert_int_equal(rc, 0);
    assert_string_equal(cfg.name, "probe-r1");
    assert_string_equal(cfg.model.p.dcaxis.joint, "R1");
    assert_int_equal(cfg.period_us, 1000);
    assert_string_equal(cfg.channel_prefix, "");
    assert_float_equal(cfg.model.p.dcaxis.resistance, 4.1, 0);
    assert_float_equal(cfg.model.p.dcaxis.inductance, 0.18e-3, 0);
    assert_float_equal(cfg.model.p.dcaxis.back_emf, 1.6e-2, 0);
    assert_float_equal(cfg.model.p.dcaxis.torque_constant, 1.6e-2, 0);
    assert_float_equal(cfg.model.p.dcaxis.inertia, 8.6e-6, 0);
    assert_float_equal(cfg.model.p.dcaxis.viscous_friction, 0.0, 0);
    assert_float_equal(cfg.model.p.dcaxis.supply_voltage, 24.0, 0);
    assert_float_equal(cfg.model.p.dcaxis.reducer, 0.0325732899, 0);
    assert_float_equal(cfg.model.p.dcaxis.pulley_in, 0.013, 0);
    assert_float_equal(cfg.model.p.dcaxis.pulley_out, 0.042, 0);
    assert_int_equal(cfg.plant.watchdog_us, 5000);
    assert_int_equal(cfg.plant.lockstep_resend_us, 100000);
    assert_float_equal(cfg.plant.rtol, 1.0e-8, 0);
    assert_float_equal(cfg.plant.atol, 1.0e-10, 0);
    assert_float_equal(cfg.controller.position.kp, 55.0, 0);
    assert_float_equal(cfg.controller.position.ki, 0.0, 0);
    assert_float_equal(cfg.controller.position.derivative_hz, 100.0, 0);
    assert_float_equal(cfg.controller.position.limit, 13.0, 0);
    assert_float_equal(cfg.controller.speed.kp, 0.551, 0);
    assert_float_equal(cfg.controller.speed.ki, 4.0, 0);
    assert_float_equal(cfg.controller.speed.derivative_hz, 0.0, 0); /* default: not in the file */
    assert_float_equal(cfg.controller.speed.limit, 24.0, 0);
    assert_int_equal(cfg.controller.state_timeout_us, 50000);
    assert_int_equal(cfg.controller.status_period_us, 20000);
    assert_false(cfg.controller.start_enabled);
    assert_float_equal(cfg.teleop.rate_hz, 100.0, 0);
    assert_int_equal(cfg.teleop.lead_us, 10000);
    assert_true(cfg.teleop.feed_forward);
    /* relative to the config file's folder, not to the working directory */
    assert_string_equal(cfg.teleop.script, "config/probe-demo.csv");
}

/* A file with only the required keys: given values read back, every optional key takes the
 * default documented in lib/rig/rig_config.c's table. */
static void defaults_fill_absent_keys(void **state)
{
    const char *path = write_file("minimal.yaml", BASE);
    assert_int_equal(rig_config_load(&cfg, path, NULL, 0, err), 0);
    assert_string_equal(cfg.name, "bench");
    assert_string_equal(cfg.model.p.dcaxis.joint, "J1");
    assert_float_equal(cfg.model.p.dcaxis.resistance, 2.5, 0);
    assert_float_equal(cfg.model.p.dcaxis.torque_constant, 0.03, 0);
    assert_float_equal(cfg.controller.speed.kp, 0.5, 0);
    /* defaults */
    assert_int_equal(cfg.period_us, 1000);
    assert_string_equal(cfg.channel_prefix, "");
    assert_float_equal(cfg.model.p.dcaxis.initial_position, 0.0, 0);
    assert_int_equal(cfg.plant.watchdog_us, 5000);
    assert_int_equal(cfg.plant.lockstep_resend_us, 100000);
    assert_float_equal(cfg.plant.duration_s, 0.0, 0);
    assert_float_equal(cfg.plant.rtol, 1e-8, 0);
    assert_float_equal(cfg.plant.atol, 1e-10, 0);
    assert_float_equal(cfg.controller.position.ki, 0.0, 0);
    assert_float_equal(cfg.controller.position.kd, 0.0, 0);
    assert_float_equal(cfg.controller.position.derivative_hz, 0.0, 0);
    assert_int_equal(cfg.controller.state_timeout_us, 50000);
    assert_int_equal(cfg.controller.status_period_us, 20000);
    assert_false(cfg.controller.start_enabled);
    assert_float_equal(cfg.teleop.rate_hz, 100.0, 0);
    assert_int_equal(cfg.teleop.lead_us, 10000);
    assert_false(cfg.teleop.feed_forward);
    assert_string_equal(cfg.teleop.script, ""); /* empty stays empty: not turned into "dir/" */
}

/* teleop.script: a relative path is joined to the config's folder, an absolute one is kept. */
static void script_path_resolution(void **state)
{
    char text[4096], expect[512];
    snprintf(text, sizeof text, "%steleop:\n  script: scans/a.csv\n", BASE);
    const char *path = write_file("rel.yaml", text);
    assert_int_equal(rig_config_load(&cfg, path, NULL, 0, err), 0);
    snprintf(expect, sizeof expect, "%s/scans/a.csv", tmpdir);
    assert_string_equal(cfg.teleop.script, expect);

    snprintf(text, sizeof text, "%steleop:\n  script: /abs/b.csv\n", BASE);
    path = write_file("abs.yaml", text);
    assert_int_equal(rig_config_load(&cfg, path, NULL, 0, err), 0);
    assert_string_equal(cfg.teleop.script, "/abs/b.csv");
}

/* A relative script name that fits the field alone but not once joined to the folder is an
 * error naming the key, not a silently truncated path. */
static void script_path_too_long(void **state)
{
    char name[251], text[4096];
    memset(name, 'x', 250);
    name[250] = '\0';
    snprintf(text, sizeof text, "%steleop:\n  script: %s\n", BASE, name);
    const char *path = load_fails("long.yaml", text, NULL, 0);
    assert_non_null(strstr(err, path));
    assert_non_null(strstr(err, "teleop.script"));
    assert_non_null(strstr(err, "too long"));
}

/* ---- rig_config_load: errors ----------------------------------------------------------- */

/* A typo'd key: FILE:LINE, full dotted key, value, and the near-miss suggestion. */
static void typo_key_named_with_suggestion(void **state)
{
    const char *path = load_fails("typo.yaml", base_with("resistance: 2.5", "resistnce: 2.5"), NULL, 0);
    char expect[ERR_LEN];
    snprintf(expect, sizeof expect,
             "%s:6: model.motor.resistnce = 2.5: unknown key (did you mean 'model.motor.resistance'?)", path);
    assert_string_equal(err, expect);
}

/* An unknown key nowhere near a real one gets no (misleading) suggestion. */
static void unknown_key_without_suggestion(void **state)
{
    char text[4096], expect[ERR_LEN];
    snprintf(text, sizeof text, "%scompletely:\n  unrelated: 7\n", BASE);
    const char *path = load_fails("unknown.yaml", text, NULL, 0);
    snprintf(expect, sizeof expect, "%s:25: completely.unrelated = 7: unknown key", path);
    assert_string_equal(err, expect);
}

/* A required key left out: file, key, "missing". */
static void missing_required_key(void **state)
{
    const char *path = load_fails("missing.yaml", base_with("    inductance: 1.0e-3\n", ""), NULL, 0);
    char expect[ERR_LEN];
    snprintf(expect, sizeof expect, "%s: model.motor.inductance = (missing): required key not given", path);
    assert_string_equal(err, expect);
}

/* An empty file is not accepted: the first required key is reported missing. */
static void empty_file_reports_missing(void **state)
{
    const char *path = load_fails("empty.yaml", "", NULL, 0);
    assert_non_null(strstr(err, path));
    assert_non_null(strstr(err, "rig.name"));
    assert_non_null(strstr(err, "missing"));
}

/* Wrong-typed values: a word for a double, a fraction for an int, YAML-1.1 'yes' for a bool. */
static void wrong_types(void **state)
{
    char expect[ERR_LEN];
    const char *path = load_fails("type1.yaml", base_with("inductance: 1.0e-3", "inductance: abc"), NULL, 0);
    snprintf(expect, sizeof expect, "%s:7: model.motor.inductance = abc: value is not a finite number", path);
    assert_string_equal(err, expect);

    char text[4096];
    snprintf(text, sizeof text, "%splant:\n  watchdog_us: 5.5\n", BASE);
    path = load_fails("type2.yaml", text, NULL, 0);
    snprintf(expect, sizeof expect, "%s:25: plant.watchdog_us = 5.5: value is not an integer", path);
    assert_string_equal(err, expect);

    snprintf(text, sizeof text, "%s  start_enabled: yes\n", BASE); /* under controller: */
    path = load_fails("type3.yaml", text, NULL, 0);
    snprintf(expect, sizeof expect, "%s:24: controller.start_enabled = yes: value is not a boolean (true or false)",
             path);
    assert_string_equal(err, expect);

    /* non-finite spellings strtod would accept are refused too */
    path = load_fails("type4.yaml", base_with("inductance: 1.0e-3", "inductance: inf"), NULL, 0);
    assert_non_null(strstr(err, "model.motor.inductance = inf"));
    path = load_fails("type5.yaml", base_with("inductance: 1.0e-3", "inductance: 1e999"), NULL, 0);
    assert_non_null(strstr(err, "model.motor.inductance = 1e999"));
    /* an empty value is not zero */
    path = load_fails("type6.yaml", base_with("inductance: 1.0e-3", "inductance:"), NULL, 0);
    assert_non_null(strstr(err, "model.motor.inductance = :"));
}

/* Out of range: key, value and the range; integer ranges print as integers. */
static void out_of_range(void **state)
{
    char expect[ERR_LEN];
    const char *path = load_fails("range1.yaml", base_with("resistance: 2.5", "resistance: -4.1"), NULL, 0);
    assert_non_null(strstr(err, path));
    assert_non_null(strstr(err, ":6: model.motor.resistance = -4.1: value is out of range "));
    assert_non_null(strstr(err, ", 1e+12]"));
    /* strictly positive: zero is out too */
    load_fails("range2.yaml", base_with("resistance: 2.5", "resistance: 0"), NULL, 0);
    assert_non_null(strstr(err, "model.motor.resistance = 0: value is out of range"));

    char text[4096];
    snprintf(text, sizeof text, "%s", base_with("model: dcaxis}", "model: dcaxis, period_us: 50}"));
    path = load_fails("range3.yaml", text, NULL, 0);
    snprintf(expect, sizeof expect, "%s:1: rig.period_us = 50: value is out of range [100, 1000000]", path);
    assert_string_equal(err, expect);

    /* a watchdog under the tick (1000 us) would zero every command: refused; at the tick, held */
    const char *short_watchdog[] = { "plant.watchdog_us=999" };
    path = load_fails("range4.yaml", BASE, short_watchdog, 1);
    snprintf(expect, sizeof expect,
             "%s: plant.watchdog_us = 999: below the tick (rig.period_us = 1000): every command would be stale "
             "before it is applied",
             path);
    assert_string_equal(err, expect);
    const char *at_tick[] = { "plant.watchdog_us=1000" };
    assert_int_equal(rig_config_load(&cfg, path, at_tick, 1, err), 0);
    /* a target lead bound under the stream's own lead (+ two ticks) would refuse the stream */
    const char *short_lead[] = { "teleop.lead_us=20000", "controller.max_lead_us=21999" };
    path = load_fails("range5.yaml", BASE, short_lead, 2);
    snprintf(expect, sizeof expect,
             "%s: controller.max_lead_us = 21999: below teleop.lead_us = 20000 plus two ticks (rig.period_us = "
             "1000): the stream's own targets would be refused",
             path);
    assert_string_equal(err, expect);
    const char *lead_fits[] = { "teleop.lead_us=20000", "controller.max_lead_us=22000" };
    assert_int_equal(rig_config_load(&cfg, path, lead_fits, 2, err), 0);
    const char *no_force[] = { "plant.max_force=0" };
    path = load_fails("range6.yaml", BASE, no_force, 1);
    assert_non_null(strstr(err, "plant.max_force = 0: value is out of range"));
    const char *past_lead[] = { "plant.max_force_lead_us=-1" };
    path = load_fails("range7.yaml", BASE, past_lead, 1);
    assert_non_null(strstr(err, "plant.max_force_lead_us = -1: value is out of range"));
    /* the record's ring (lib/core/record.h): at least RECORD_MIN_RING, 1 MiB by default */
    snprintf(text, sizeof text, "%srecord: {ring_bytes: 100}\n", BASE);
    path = load_fails("range8.yaml", text, NULL, 0);
    snprintf(expect, sizeof expect, "%s:%d: record.ring_bytes = 100: value is out of range [4096, 1073741824]", path,
             lines_of(BASE) + 1);
    assert_string_equal(err, expect);
    assert_int_equal(rig_config_load(&cfg, path, (const char *[]){ "record.ring_bytes=4096" }, 1, err), 0);
    assert_int_equal(cfg.record.ring_bytes, 4096);
}

/* The plant's limits on a lost controller (issue 12, W6, W7): automatic by default (the larger of
 * the controller's state timeout and the watchdog plus 10 ticks; 10 controller lockstep waits),
 * and refused below what they must outlast, naming the file, both keys and both values. */
static void supervision_limits(void **state)
{
    char expect[2 * ERR_LEN + 256];
    const char *path = write_file("superv.yaml", BASE);
    assert_int_equal(rig_config_load(&cfg, path, NULL, 0, err), 0);
    assert_int_equal(cfg.plant.controller_timeout_us, 50000);
    assert_int_equal(cfg.plant.lockstep_timeout_us, 10000000);
    const char *slow[] = { "plant.watchdog_us=45000", "controller.lockstep_wait_us=3000000" };
    assert_int_equal(rig_config_load(&cfg, path, slow, 2, err), 0);
    assert_int_equal(cfg.plant.controller_timeout_us, 45000 + 10 * 1000);
    assert_int_equal(cfg.plant.lockstep_timeout_us, 30000000);
    const char *patient[] = { "controller.state_timeout_us=500000" }; /* bears a silent plant 0.5 s */
    assert_int_equal(rig_config_load(&cfg, path, patient, 1, err), 0);
    assert_int_equal(cfg.plant.controller_timeout_us, 500000);
    const char *set[] = { "plant.controller_timeout_us=5000", "plant.lockstep_timeout_us=1000001" };
    assert_int_equal(rig_config_load(&cfg, path, set, 2, err), 0); /* at the watchdog, just over the wait */
    assert_int_equal(cfg.plant.controller_timeout_us, 5000);
    assert_int_equal(cfg.plant.lockstep_timeout_us, 1000001);

    const char *early[] = { "plant.controller_timeout_us=4999" };
    load_fails("superv.yaml", BASE, early, 1);
    snprintf(expect, sizeof expect,
             "%s: plant.controller_timeout_us = 4999: below plant.watchdog_us = 5000: the plant would declare its "
             "controller lost before it stops applying its commands",
             path);
    assert_string_equal(err, expect);
    const char *impatient[] = { "plant.lockstep_timeout_us=1000000" };
    load_fails("superv.yaml", BASE, impatient, 1);
    snprintf(expect, sizeof expect,
             "%s: plant.lockstep_timeout_us = 1000000: not over controller.lockstep_wait_us = 1000000: a controller "
             "waiting for a late target would be taken for a dead one",
             path);
    assert_string_equal(err, expect);
    const char *negative[] = { "plant.lockstep_timeout_us=-1" };
    load_fails("superv.yaml", BASE, negative, 1);
    assert_non_null(strstr(err, "plant.lockstep_timeout_us = -1: value is out of range"));
}

/* The bounds are inclusive: both ends of an int range load. */
static void range_bounds_inclusive(void **state)
{
    const char *path = write_file("bounds.yaml", base_with("model: dcaxis}", "model: dcaxis, period_us: 100}"));
    assert_int_equal(rig_config_load(&cfg, path, NULL, 0, err), 0);
    assert_int_equal(cfg.period_us, 100);
    path = write_file("bounds2.yaml", base_with("model: dcaxis}", "model: dcaxis, period_us: 1000000}"));
    const char *over_a_tick[] = { "plant.watchdog_us=2000000",        /* the default 5 ms is under it */
                                  "controller.max_lead_us=3000000" }; /* the default 1 s too */
    assert_int_equal(rig_config_load(&cfg, path, over_a_tick, 2, err), 0);
    assert_int_equal(cfg.period_us, 1000000);
}

/* --set replaces a file value, adds an absent one (even a required one), last --set wins. */
static void overrides_take_effect(void **state)
{
    const char *path = write_file("ov.yaml", BASE);
    const char *ov[] = { "model.motor.supply_voltage=48", "plant.watchdog_us=7000", "rig.name=first", "rig.name=second",
                         "controller.start_enabled=true" };
    assert_int_equal(rig_config_load(&cfg, path, ov, 5, err), 0);
    assert_float_equal(cfg.model.p.dcaxis.supply_voltage, 48.0, 0);
    assert_int_equal(cfg.plant.watchdog_us, 7000);
    assert_string_equal(cfg.name, "second");
    assert_true(cfg.controller.start_enabled);
    assert_float_equal(cfg.model.p.dcaxis.resistance, 2.5, 0); /* untouched keys keep the file's value */

    path = write_file("ov2.yaml", base_with("    inductance: 1.0e-3\n", ""));
    const char *add[] = { "model.motor.inductance=2e-3" };
    assert_int_equal(rig_config_load(&cfg, path, add, 1, err), 0);
    assert_float_equal(cfg.model.p.dcaxis.inductance, 2e-3, 0);

    /* a value containing '=' splits at the first one */
    const char *eq[] = { "rig.name=a=b" };
    path = write_file("ov3.yaml", BASE);
    assert_int_equal(rig_config_load(&cfg, path, eq, 1, err), 0);
    assert_string_equal(cfg.name, "a=b");
}

/* --set failures: unknown key, no '=', empty key, bad value; each names --set. */
static void override_errors(void **state)
{
    const char *unknown[] = { "model.motor.supply_votage=48" };
    load_fails("ove1.yaml", BASE, unknown, 1);
    assert_string_equal(err, "--set: model.motor.supply_votage = 48: unknown key "
                             "(did you mean 'model.motor.supply_voltage'?)");

    const char *noeq[] = { "model.motor.supply_voltage" };
    load_fails("ove2.yaml", BASE, noeq, 1);
    assert_string_equal(err, "--set model.motor.supply_voltage: expected KEY=VALUE");

    const char *nokey[] = { "=48" };
    load_fails("ove3.yaml", BASE, nokey, 1);
    assert_string_equal(err, "--set =48: expected KEY=VALUE");

    const char *bad[] = { "model.motor.resistance=-1" };
    load_fails("ove4.yaml", BASE, bad, 1);
    assert_non_null(strstr(err, "--set: model.motor.resistance = -1: value is out of range"));
}

/* A key given twice (libyaml itself accepts that) is an error at the second occurrence. */
static void duplicate_key(void **state)
{
    const char *path = load_fails(
        "dup.yaml", base_with("    inductance: 1.0e-3\n", "    inductance: 1.0e-3\n    resistance: 3\n"), NULL, 0);
    char expect[ERR_LEN];
    snprintf(expect, sizeof expect, "%s:8: model.motor.resistance = 3: key given twice", path);
    assert_string_equal(err, expect);

    /* the same key reached through a second 'model:' block is a duplicate too */
    char text[4096];
    snprintf(text, sizeof text, "%smodel:\n  motor:\n    resistance: 9\n", BASE);
    path = load_fails("dup2.yaml", text, NULL, 0);
    assert_non_null(strstr(err, "model.motor.resistance = 9: key given twice"));
}

/* Invalid YAML: file, the line the parser stopped at (hand-checked), "not valid YAML". */
static void invalid_yaml_has_line(void **state)
{
    /* line 3 is indented less than its sibling on line 2 but more than its parent */
    const char *path = load_fails("bad.yaml", "rig:\n  name: a\n joint: b\n", NULL, 0);
    char expect[256];
    snprintf(expect, sizeof expect, "%s:3: not valid YAML", path);
    assert_int_equal(strncmp(err, expect, strlen(expect)), 0);

    /* unclosed flow mapping: the parser reaches end of input on line 4 */
    path = load_fails("bad2.yaml", "rig:\n  name: a\n  joint: {b: 1\n", NULL, 0);
    snprintf(expect, sizeof expect, "%s:4: not valid YAML", path);
    assert_int_equal(strncmp(err, expect, strlen(expect)), 0);
}

/* Structures outside the schema's model: a list, an alias, a bare scalar document. */
static void unsupported_yaml_shapes(void **state)
{
    const char *path = load_fails("list.yaml", base_with("{name: bench,", "{name: [a, b],"), NULL, 0);
    char expect[ERR_LEN];
    snprintf(expect, sizeof expect, "%s:1: rig.name = [...]: lists are not supported here", path);
    assert_string_equal(err, expect);

    load_fails("alias.yaml", base_with("  joint: J1\n", "  joint: &j J1\n  other: *j\n"), NULL, 0);
    assert_non_null(strstr(err, ":4: model.other: aliases are not supported"));

    path = load_fails("scalar.yaml", "just a sentence\n", NULL, 0);
    snprintf(expect, sizeof expect, "%s:1: just a sentence: expected a mapping of keys", path);
    assert_string_equal(err, expect);

    load_fails("deep.yaml", "a:\n b:\n  c:\n   d:\n    e:\n     f:\n      g:\n       h:\n        i: 1\n", NULL, 0);
    assert_non_null(strstr(err, ":9: nested deeper than 8"));
}

/* A missing file: the path and the OS reason. */
static void missing_file(void **state)
{
    char path[256], expect[ERR_LEN];
    snprintf(path, sizeof path, "%s/does-not-exist.yaml", tmpdir);
    assert_int_equal(rig_config_load(&cfg, path, NULL, 0, err), -1);
    snprintf(expect, sizeof expect, "%s: cannot open: No such file or directory", path);
    assert_string_equal(err, expect);
}

/* A value holding a newline (a YAML double-quoted "\n") must not break the one-line rule of
 * the error that quotes it. */
static void error_with_newline_in_value_is_one_line(void **state)
{
    load_fails("nl.yaml", base_with("resistance: 2.5", "resistance: \"2.5\\nohm\""), NULL, 0);
    assert_non_null(strstr(err, "model.motor.resistance"));
}

/* A string value longer than any buffer (300 characters for the 256-byte teleop.script) must
 * be refused, not stored silently cut to 255 characters. */
static void long_string_value_is_refused(void **state)
{
    char name[301], text[4096];
    memset(name, 'x', 300);
    name[0] = '/';
    name[300] = '\0';
    snprintf(text, sizeof text, "%steleop:\n  script: %s\n", BASE, name);
    const char *path = write_file("longabs.yaml", text);
    int rc = rig_config_load(&cfg, path, NULL, 0, err);
    if (rc == 0) print_error("accepted; teleop.script holds %zu characters\n", strlen(cfg.teleop.script));
    assert_int_equal(rc, -1);
    assert_one_line(err);
    assert_non_null(strstr(err, "teleop.script"));
}

/* A config whose own path is longer than 255 characters: the relative script must resolve
 * in that file's folder (or fail as too long), never in some truncated ancestor. */
static void long_config_path_resolves_in_its_folder(void **state)
{
    char dir[512], sub[251], text[4096];
    memset(sub, 'd', 250);
    sub[250] = '\0';
    snprintf(dir, sizeof dir, "%s/%s", tmpdir, sub);
    assert_int_equal(mkdir(dir, 0700), 0);
    snprintf(text, sizeof text, "%steleop:\n  script: s.csv\n", BASE);
    char name[300];
    snprintf(name, sizeof name, "%s/c.yaml", sub);
    const char *path = write_file(name, text);
    assert_true(strlen(path) > 255);
    if (rig_config_load(&cfg, path, NULL, 0, err) == 0) {
        char expect[1024];
        snprintf(expect, sizeof expect, "%s/s.csv", dir);
        assert_string_equal(cfg.teleop.script, expect); /* cannot fit: so this must not happen */
    } else {
        assert_one_line(err);
        assert_non_null(strstr(err, "teleop.script"));
    }
}

/* ---- config_load with a table of our own ----------------------------------------------- */

typedef struct {
    double d;
    int64_t i;
    bool b;
    char s[8];
} own_t;

static const config_field_t own_fields[] = {
    { "group.d", CONFIG_DOUBLE, offsetof(own_t, d), 0, -1.0, 10.0, "2.5" },
    { "group.i", CONFIG_INT, offsetof(own_t, i), 0, -5, 5, NULL },
    { "b", CONFIG_BOOL, offsetof(own_t, b), 0, 0, 0, "true" },
    { "s", CONFIG_STRING, offsetof(own_t, s), sizeof(((own_t *)0)->s), 0, 0, "dflt" },
};
#define NOWN (sizeof own_fields / sizeof own_fields[0])

static int own_load(own_t *o, const char *name, const char *text)
{
    const char *path = write_file(name, text);
    memset(o, 0x5a, sizeof *o);
    memset(err, 0, sizeof err);
    return test_config_load(o, own_fields, NOWN, path, NULL, 0, err);
}

/* Absent keys take their fallback (parsed as the field's type); given ones their value. */
static void generic_fallbacks(void **state)
{
    own_t o;
    assert_int_equal(own_load(&o, "own1.yaml", "group:\n  i: -3\n"), 0);
    assert_float_equal(o.d, 2.5, 0);
    assert_int_equal(o.i, -3);
    assert_true(o.b);
    assert_string_equal(o.s, "dflt");

    assert_int_equal(own_load(&o, "own2.yaml", "group:\n  i: 5\n  d: 10\nb: false\ns: \"1234567\"\n"), 0);
    assert_float_equal(o.d, 10.0, 0);
    assert_int_equal(o.i, 5);
    assert_false(o.b);
    assert_string_equal(o.s, "1234567"); /* 7 characters + NUL fills char[8] exactly */
}

/* CONFIG_STRING one character over capacity, CONFIG_INT just outside its range (both ends),
 * and an integer too large for int64: each an error naming key and value. */
static void generic_errors(void **state)
{
    own_t o;
    char expect[ERR_LEN], path[256];
    assert_int_equal(own_load(&o, "own3.yaml", "group:\n  i: 0\ns: \"12345678\"\n"), -1);
    assert_one_line(err);
    snprintf(path, sizeof path, "%s/own3.yaml", tmpdir);
    snprintf(expect, sizeof expect, "%s:3: s = 12345678: value is longer than 7 characters", path);
    assert_string_equal(err, expect);

    assert_int_equal(own_load(&o, "own4.yaml", "group:\n  i: 6\n"), -1);
    snprintf(path, sizeof path, "%s/own4.yaml", tmpdir);
    snprintf(expect, sizeof expect, "%s:2: group.i = 6: value is out of range [-5, 5]", path);
    assert_string_equal(err, expect);

    assert_int_equal(own_load(&o, "own5.yaml", "group:\n  i: -6\n"), -1);
    assert_non_null(strstr(err, "group.i = -6: value is out of range [-5, 5]"));

    assert_int_equal(own_load(&o, "own6.yaml", "group:\n  i: 99999999999999999999\n"), -1);
    assert_non_null(strstr(err, "group.i = 99999999999999999999: value is not an integer"));

    assert_int_equal(own_load(&o, "own7.yaml", "group:\n  i: 0\n  d: 10.000001\n"), -1);
    assert_non_null(strstr(err, "group.d = 10.000001: value is out of range [-1, 10]"));

    /* required key with no fallback */
    assert_int_equal(own_load(&o, "own8.yaml", "b: true\n"), -1);
    assert_non_null(strstr(err, "group.i = (missing): required key not given"));
    assert_one_line(err);
}

/* Overrides reach a generic table too, and are validated like file values. */
static void generic_overrides(void **state)
{
    own_t o;
    const char *path = write_file("own9.yaml", "group:\n  i: 1\n");
    const char *ov[] = { "group.i=-5", "s=set" };
    assert_int_equal(test_config_load(&o, own_fields, NOWN, path, ov, 2, err), 0);
    assert_int_equal(o.i, -5);
    assert_string_equal(o.s, "set");
    const char *bad[] = { "s=waytoolong" };
    assert_int_equal(test_config_load(&o, own_fields, NOWN, path, bad, 1, err), -1);
    assert_string_equal(err, "--set: s = waytoolong: value is longer than 7 characters");
}

/* The file and its overrides are read once: each section then loads from the document, with
 * the overrides in it, even after the file is gone; a section's unknown key is still that
 * section's error, and another section's keys are not. */
static void document_read_once(void **state)
{
    own_t o;
    static config_doc_t doc;
    const char *path = write_file("own10.yaml", "group:\n  i: 1\nother:\n  typo: 3\n");
    const char *ov[] = { "group.i=4", "s=doc" };
    assert_int_equal(config_doc_read(&doc, path, ov, 2, err), 0);
    assert_int_equal(unlink(path), 0);
    memset(&o, 0, sizeof o);
    assert_int_equal(config_load_except(&doc, "other", &o, own_fields, NOWN, err), 0);
    assert_int_equal(o.i, 4);
    assert_string_equal(o.s, "doc");
    assert_int_equal(config_load_except(&doc, "other", &o, own_fields, NOWN, err), 0); /* and again */
    assert_int_equal(o.i, 4);
    assert_int_equal(config_load_section(&doc, "other", &o, own_fields, NOWN, err), -1);
    assert_non_null(strstr(err, "other.typo = 3: unknown key"));
    assert_non_null(strstr(err, path));
    const char *no_eq[] = { "group.i" };
    assert_int_equal(config_doc_read(&doc, "/nonexistent.yaml", NULL, 0, err), -1);
    assert_string_equal(err, "/nonexistent.yaml: cannot open: No such file or directory");
    path = write_file("own11.yaml", "group:\n  i: 1\n");
    assert_int_equal(config_doc_read(&doc, path, no_eq, 1, err), -1);
    assert_string_equal(err, "--set group.i: expected KEY=VALUE");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(shipped_probe_config),
        cmocka_unit_test(defaults_fill_absent_keys),
        cmocka_unit_test(script_path_resolution),
        cmocka_unit_test(script_path_too_long),
        cmocka_unit_test(typo_key_named_with_suggestion),
        cmocka_unit_test(unknown_key_without_suggestion),
        cmocka_unit_test(missing_required_key),
        cmocka_unit_test(empty_file_reports_missing),
        cmocka_unit_test(wrong_types),
        cmocka_unit_test(out_of_range),
        cmocka_unit_test(supervision_limits),
        cmocka_unit_test(range_bounds_inclusive),
        cmocka_unit_test(overrides_take_effect),
        cmocka_unit_test(override_errors),
        cmocka_unit_test(duplicate_key),
        cmocka_unit_test(invalid_yaml_has_line),
        cmocka_unit_test(unsupported_yaml_shapes),
        cmocka_unit_test(missing_file),
        cmocka_unit_test(error_with_newline_in_value_is_one_line),
        cmocka_unit_test(long_string_value_is_refused),
        cmocka_unit_test(long_config_path_resolves_in_its_folder),
        cmocka_unit_test(generic_fallbacks),
        cmocka_unit_test(generic_errors),
        cmocka_unit_test(generic_overrides),
        cmocka_unit_test(document_read_once),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
