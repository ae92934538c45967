/* lib/can_rig: the rig file's can: section (values, defaults, and every error naming the file,
 * the key and the value), the unit conversions against values computed by hand, their round
 * trips within half a count, and the bus budget against practice.md's frame sizes.
 * Run from the repository root (make test does): the shipped rig files are read too. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "rig/can_rig.h"
#include "canopen/co_cia402.h"
#include "rig_command_t.h"
#include "rig/rig_config.h"
#include "testing.h"

static char dir[64], err[ERR_LEN];
static rig_config_t cfg;
static can_rig_t can;

/* A dcaxis rig: ratio = -(pulley_in / pulley_out) * reducer = -(0.01 / 0.02) * 0.1 = -0.05. */
static const char RIG[] = "rig: {name: bench, model: dcaxis}\n" /*  1 */
                          "model:\n"                            /*  2 */
                          "  joint: J1\n"                       /*  3 */
                          "  motor: {resistance: 2.5, inductance: 1.0e-3, back_emf: 0.02, torque_constant: 0.03,\n"
                          "          inertia: 1.0e-5, viscous_friction: 0, supply_voltage: 12}\n" /*  5 */
                          "  transmission: {reducer: 0.1, pulley_in: 0.01, pulley_out: 0.02}\n"   /*  6 */
                          "controller:\n"                                                         /*  7 */
                          "  position: {kp: 10, limit: 5}\n"                                      /*  8 */
                          "  speed: {kp: 0.5, limit: 12}\n"                                       /*  9 */
                          "can:\n"                                                                /* 10 */
                          "  interface: vcan0\n"                                                  /* 11 */
                          "  joint:\n"                                                            /* 12 */
                          "    J1:\n"                                                             /* 13 */
                          "      node: 3\n"                                                       /* 14 */
                          "      mode: csv\n"                                                     /* 15 */
                          "      counts_per_rev: 1000\n"                                          /* 16 */
                          "      rated_torque: 2.0\n";                                            /* 17 */

static int setup(void **state)
{
    snprintf(dir, sizeof dir, "/tmp/hilrig-test-can-rig-XXXXXX");
    return mkdtemp(dir) ? 0 : -1;
}

static int teardown(void **state)
{
    char path[128];
    snprintf(path, sizeof path, "%s/rig.yaml", dir);
    unlink(path);
    return rmdir(dir);
}

/* Writes RIG with OLD replaced by NEW (NULL: as is) and loads rig and can section. */
static int load(const char *old, const char *new, const char *const *sets, size_t nsets)
{
    char text[4096], path[128];
    const char *at = old ? strstr(RIG, old) : NULL;
    if (old) assert_non_null(at);
    if (at) snprintf(text, sizeof text, "%.*s%s%s", (int)(at - RIG), RIG, new, at + strlen(old));
    else snprintf(text, sizeof text, "%s", RIG);
    snprintf(path, sizeof path, "%s/rig.yaml", dir);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
    memset(err, 0, sizeof err);
    if (rig_config_load(&cfg, path, sets, nsets, err)) return -1;
    int rc = can_rig_load(&can, &cfg.model, &cfg.doc, err);
    if (rc) assert_null(strchr(err, '\n'));
    return rc;
}

static void values_and_defaults(void **state)
{
    int rc = load(NULL, NULL, NULL, 0);
    if (rc) print_error("%s\n", err);
    assert_int_equal(rc, 0);
    assert_string_equal(can.interface, "vcan0");
    assert_int_equal(can.bitrate, 1000000);
    assert_true(can.bus_load_limit == 0.8);
    assert_int_equal(can.tpdo_timeout_ms, 5000); /* the lockstep master's wait for a SYNC's TPDOs */
    assert_int_equal(can.sync_overflow, 0);      /* set by the master in lockstep, not a key */
    assert_int_equal(can.num_joints, 1);
    assert_int_equal(can.num_gauges, 0);
    assert_string_equal(can.joint[0].name, "J1");
    assert_int_equal(can.joint[0].node, 3);
    assert_int_equal(can.joint[0].mode, CO_402_MODE_CSV);
    assert_int_equal(can.joint[0].command_mode, RIG_COMMAND_T_MODE_VELOCITY);
    assert_close(can.joint[0].gear_ratio, -0.05, 1e-15, 0, "gear ratio from the model");
    assert_int_equal(can_rig_command_mode(&can), RIG_COMMAND_T_MODE_VELOCITY);
    const char *sets[] = { "can.joint.J1.mode=cst", "can.bitrate=500000" };
    assert_int_equal(load(NULL, NULL, sets, 2), 0);
    assert_int_equal(can.joint[0].mode, CO_402_MODE_CST);
    assert_int_equal(can.bitrate, 500000);
}

static void errors_name_file_key_value(void **state)
{
    assert_int_equal(load("      node: 3\n", "      nod: 3\n", NULL, 0), -1);
    assert_non_null(strstr(err, "rig.yaml:14: can.joint.J1.nod = 3: unknown key (did you mean 'can.joint.J1.node'?)"));
    assert_int_equal(load("      mode: csv\n", "      mode: speed\n", NULL, 0), -1);
    assert_non_null(strstr(err, "can.joint.J1.mode = speed: expected cst, csv or csp"));
    assert_int_equal(load("      node: 3\n", "      node: 128\n", NULL, 0), -1);
    assert_non_null(strstr(err, "rig.yaml:14: can.joint.J1.node = 128: value is out of range [1, 127]"));
    assert_int_equal(load("      node: 3\n", "", NULL, 0), -1);
    assert_non_null(strstr(err, "can.joint.J1.node = (missing): required key not given"));
    assert_int_equal(load("    J1:\n", "    J2:\n", NULL, 0), -1); /* not the model's joint */
    assert_non_null(strstr(err, "can.joint.J2.node = 3: unknown key"));
    assert_int_equal(load("  interface: vcan0\n", "  interface: vcan0\n  gauges: {node: 9}\n", NULL, 0), -1);
    assert_non_null(strstr(err, "can.gauges.node = 9: unknown key")); /* the model has no gauges */
    const char *wrong_ratio[] = { "can.joint.J1.gear_ratio=0.05" };
    assert_int_equal(load(NULL, NULL, wrong_ratio, 1), -1);
    assert_non_null(
        strstr(err, "can.joint.J1.gear_ratio = 0.050000000000000003: the model's transmission gives -0.05"));
    const char *hb[] = { "can.heartbeat_timeout_ms=100" };
    assert_int_equal(load(NULL, NULL, hb, 1), -1);
    assert_non_null(strstr(err, "can.heartbeat_timeout_ms = 100: not longer than can.heartbeat_ms = 100"));
}

/* can.joint.NAME.eds: a file relative to the rig file's folder that must be readable (CONFIG_FILE). */
static void eds_path(void **state)
{
    assert_int_equal(load("      rated_torque: 2.0\n", "      rated_torque: 2.0\n      eds: drive.eds\n", NULL, 0), -1);
    char want[ERR_LEN];
    snprintf(want, sizeof want,
             "%s/rig.yaml:18: can.joint.J1.eds = drive.eds: value names no readable file "
             "(%s/drive.eds: No such file or directory)",
             dir, dir);
    assert_string_equal(err, want);
    char path[128];
    snprintf(path, sizeof path, "%s/drive.eds", dir);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fclose(f);
    assert_int_equal(load("      rated_torque: 2.0\n", "      rated_torque: 2.0\n      eds: drive.eds\n", NULL, 0), 0);
    assert_string_equal(can.joint[0].eds, path); /* the rig file's folder, not the working directory */
    assert_int_equal(load(NULL, NULL, NULL, 0), 0);
    assert_string_equal(can.joint[0].eds, "");               /* none */
    snprintf(want, sizeof want, "can.joint.J1.eds=%s", dir); /* a folder is no file */
    const char *sets[] = { want };
    assert_int_equal(load(NULL, NULL, sets, 1), -1);
    assert_non_null(strstr(err, "--set: can.joint.J1.eds = /tmp/hilrig-test-can-rig-"));
    assert_non_null(strstr(err, ": not a regular file)"));
    unlink(path);
}

static void checks_against_the_rig(void **state)
{
    assert_int_equal(load(NULL, NULL, NULL, 0), 0);
    /* CSV on a voltage axis needs the drive's speed loop */
    assert_int_equal(can_rig_check(&can, "rig.yaml", RIG_COMMAND_T_MODE_VOLTAGE, false, err), -1);
    assert_non_null(
        strstr(err, "rig.yaml: can.joint.J1.mode = csv: the drive's speed loop plant.drive.speed is not configured"));
    assert_int_equal(can_rig_check(&can, "rig.yaml", RIG_COMMAND_T_MODE_VOLTAGE, true, err), 0);
    const char *cst[] = { "can.joint.J1.mode=cst" };
    assert_int_equal(load(NULL, NULL, cst, 1), 0);
    assert_int_equal(can_rig_check(&can, "rig.yaml", RIG_COMMAND_T_MODE_VOLTAGE, true, err), -1);
    assert_non_null(strstr(err, "can.joint.J1.mode = cst: cyclic synchronous torque needs a torque-actuated model"));
    const char *csp[] = { "can.joint.J1.mode=csp" };
    assert_int_equal(load(NULL, NULL, csp, 1), 0);
    assert_int_equal(can_rig_check(&can, "rig.yaml", RIG_COMMAND_T_MODE_VOLTAGE, true, err), -1);
    assert_non_null(strstr(err, "needs the drive's position loop (position_kp > 0)"));
}

/* Hand-computed: counts per joint rad = 1000 / (2 pi * -0.05) = -3183.0988618...;
 * torque per mille of 2 N m; strain 1e7 counts per unit. */
static void conversions_by_hand(void **state)
{
    assert_int_equal(load(NULL, NULL, NULL, 0), 0);
    const can_rig_joint_t *j = &can.joint[0];
    assert_int_equal(can_rig_position_counts(j, 0.5), -1592); /* -1591.549 */
    assert_int_equal(can_rig_position_counts(j, -0.5), 1592);
    assert_int_equal(can_rig_velocity_counts(j, 2.0), -6366); /* -6366.198 */
    assert_close(can_rig_position_rad(j, -1592), 0.50014160, 1e-7, 0, "-1592 counts");
    assert_close(can_rig_velocity_rad(j, 3183), -0.99996892, 1e-7, 0, "3183 counts/s");
    assert_int_equal(can_rig_torque_permille(j, 0.5), 250);
    assert_int_equal(can_rig_torque_permille(j, -1.2345), -617); /* -617.25 */
    assert_close(can_rig_torque_nm(j, -617), -1.234, 1e-12, 0, "-617 per mille");
    assert_int_equal(can_rig_torque_permille(j, 100.0), CAN_RIG_MAX_PERMILLE); /* clamped */
    assert_int_equal(can_rig_torque_permille(j, -100.0), -CAN_RIG_MAX_PERMILLE);
    assert_int_equal(can_rig_velocity_counts(j, -1e9), CAN_RIG_MAX_VELOCITY);
    assert_int_equal(can_rig_torque_permille(j, NAN), 0);
    assert_int_equal(can_rig_position_counts(j, 1e9), INT32_MIN); /* clamped (negative ratio) */
    can.counts_per_strain = 1e7;
    assert_int_equal(can_rig_strain_counts(&can, 1.5e-4), 1500);
    assert_int_equal(can_rig_strain_counts(&can, -2.44e-5), -244);
    assert_int_equal(can_rig_strain_counts(&can, 1e-2), 32767);
    assert_close(can_rig_strain(&can, -244), -2.44e-5, 1e-12, 0, "-244 counts");
}

/* Round trips lose at most half a count. */
static void round_trips(void **state)
{
    assert_int_equal(load(NULL, NULL, NULL, 0), 0);
    const can_rig_joint_t *j = &can.joint[0];
    can.counts_per_strain = 1e7;
    double per_rad = fabs(1000 / (2 * M_PI * 0.05));
    for (int i = 0; i < 100000; i++) {
        double q = uniform(-100, 100), qd = uniform(-600, 600), tau = uniform(-60, 60), eps = uniform(-3e-3, 3e-3);
        /* within the ranges: |tau| < 32000 per mille of 2 N m = 64 N m, |qd| * 3183 < 2^30 */
        if (fabs(can_rig_position_rad(j, can_rig_position_counts(j, q)) - q) > 0.5 / per_rad + 1e-12)
            fail_msg("q %g", q);
        if (fabs(can_rig_velocity_rad(j, can_rig_velocity_counts(j, qd)) - qd) > 0.5 / per_rad + 1e-12)
            fail_msg("qd %g", qd);
        if (fabs(can_rig_torque_nm(j, can_rig_torque_permille(j, tau)) - tau) > 0.5 * 2.0 / 1000 + 1e-12)
            fail_msg("tau %g", tau);
        if (fabs(can_rig_strain(&can, can_rig_strain_counts(&can, eps)) - eps) > 0.5e-7 + 1e-15)
            fail_msg("eps %g", eps);
        /* and an integer comes back as itself */
        int32_t n = (int32_t)uniform(-2e9, 2e9);
        if (can_rig_position_counts(j, can_rig_position_rad(j, n)) != n) fail_msg("counts %d", n);
    }
}

/* practice.md: a SYNC is 47..55 bits, a 6-byte PDO 95..115, a 1-byte heartbeat 55..65. One CSV
 * axis at 1 ms: SYNC + RPDO(6) + 2 TPDO(6) = 332..400 bits, heartbeat 55..65 bits per 100 ms. */
static void bus_budget(void **state)
{
    assert_int_equal(load(NULL, NULL, NULL, 0), 0);
    co_busload_t b;
    can_rig_busload(&can, 1000, &b);
    assert_close(co_busload_worst(&b), (55 + 3 * 115 + 65 / 100.0) / 1000, 1e-12, 0, "worst, CSV axis");
    assert_close(co_busload_nominal(&b), (47 + 3 * 95 + 55 / 100.0) / 1000, 1e-12, 0, "nominal, CSV axis");
    assert_close(b.frames_per_s, 4000 + 10, 1e-12, 0, "frames per second");
    const char *cst[] = { "can.joint.J1.mode=cst" }; /* 4-byte RPDO: 79..95 bits */
    assert_int_equal(load(NULL, NULL, cst, 1), 0);
    can_rig_busload(&can, 1000, &b);
    assert_close(co_busload_worst(&b), (55 + 95 + 2 * 115 + 65 / 100.0) / 1000, 1e-12, 0, "worst, CST axis");
    /* lockstep: the SYNC carries its counter (0x1019), one byte: 55..65 bits instead of 47..55 */
    can.sync_overflow = 240;
    can_rig_busload(&can, 1000, &b);
    assert_close(co_busload_worst(&b), (65 + 95 + 2 * 115 + 65 / 100.0) / 1000, 1e-12, 0, "worst, SYNC with counter");
    assert_close(co_busload_nominal(&b), (55 + 79 + 2 * 95 + 55 / 100.0) / 1000, 1e-12, 0,
                 "nominal, SYNC with counter");
}

/* The shipped rigs: probe-r1 (one CSV axis), flexarm (CST hub, four gauges on one node: one
 * 8-byte TPDO), probe (four CSV axes: 4 x 345 + 55 bits per ms = 143 %, over any limit). */
static void shipped_rigs(void **state)
{
    static const char *const rigs[] = { "config/probe-r1.yaml", "config/flexarm.yaml", "config/probe.yaml" };
    for (int i = 0; i < 3; i++) {
        assert_int_equal(rig_config_load(&cfg, rigs[i], NULL, 0, err), 0);
        int rc = can_rig_load(&can, &cfg.model, &cfg.doc, err);
        if (rc) print_error("%s\n", err);
        assert_int_equal(rc, 0);
    }
    assert_int_equal(can.num_joints, 4);
    co_busload_t b;
    can_rig_busload(&can, 1000, &b);
    assert_close(co_busload_worst(&b), (55 + 4 * 345 + 4 * 65 / 100.0) / 1000, 1e-12, 0, "probe: 4 CSV axes");
    assert_int_equal(co_busload_check(&b, can.bus_load_limit, err), -1);
    assert_int_equal(rig_config_load(&cfg, "config/flexarm.yaml", NULL, 0, err), 0);
    assert_int_equal(can_rig_load(&can, &cfg.model, &cfg.doc, err), 0);
    assert_int_equal(can.num_gauges, 4);
    assert_int_equal(can.joint[0].mode, CO_402_MODE_CST);
    assert_int_equal(can_rig_check(&can, "flexarm", cfg.model.model.actuation, false, err), 0);
    can_rig_busload(&can, 1000, &b);
    assert_close(co_busload_worst(&b), (55 + 95 + 2 * 115 + 135 + 2 * 65 / 100.0) / 1000, 1e-12, 0, "flexarm");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(values_and_defaults),
        cmocka_unit_test(errors_name_file_key_value),
        cmocka_unit_test(eds_path),
        cmocka_unit_test(checks_against_the_rig),
        cmocka_unit_test(conversions_by_hand),
        cmocka_unit_test(round_trips),
        cmocka_unit_test(bus_budget),
        cmocka_unit_test(shipped_rigs),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
