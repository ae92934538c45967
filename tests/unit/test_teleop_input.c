/* The live expert's inputs (teleop/keys.h, teleop/joystick.h, teleop/pose.h): key bytes,
 * arrow escape sequences split anywhere, evdev events and their scaling, against values worked
 * out by hand from the documented mapping. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include <math.h>
#include <string.h>
#include "testing.h"
#include "teleop/joystick.h"
#include "teleop/keys.h"

#define DEG (M_PI / 180)

static pose_t feed(const char *bytes, pose_t p, const pose_t *robot, int *quits)
{
    keys_t k = { 0 };
    for (const char *c = bytes; *c; c++) {
        key_action_t a = keys_feed(&k, (unsigned char)*c);
        if (a == KEYS_QUIT) ++*quits;
        keys_apply(&k, a, &p, robot);
    }
    return p;
}

static void keys_nudge_engage_sync_quit(void **state)
{
    pose_t start = { 0.5, 1.0, -0.5, 1.0, false }, robot = { 0.1, 0.2, 0.3, 0, false };
    int quits = 0;
    /* psi: 3 x l, 1 x j, 1 x L = +2 + 5 deg; theta: i i k I = +1 + 5; phi: o U = 1 - 5;
     * force: + + - = +0.5; one space: engage on */
    pose_t p = feed("llljLiikIoU++- ", start, &robot, &quits);
    assert_close(p.psi, 0.5 + 7 * DEG, 1e-12, 1, "psi");
    assert_close(p.theta, 1.0 + 6 * DEG, 1e-12, 1, "theta");
    assert_close(p.phi, -0.5 - 4 * DEG, 1e-12, 1, "phi");
    assert_close(p.force, 1.5, 1e-12, 1, "force");
    assert_true(p.engage);
    assert_int_equal(quits, 0);
    /* r takes the robot's orientation (not its force, not engage); q quits; unknown keys do nothing */
    p = feed("xr zq", p, &robot, &quits);
    assert_close(p.psi, 0.1, 1e-15, 1, "psi synced");
    assert_close(p.theta, 0.2, 1e-15, 1, "theta synced");
    assert_close(p.phi, 0.3, 1e-15, 1, "phi synced");
    assert_close(p.force, 1.5, 1e-15, 1, "force kept");
    assert_false(p.engage); /* the second space */
    assert_int_equal(quits, 1);
}

static void arrows_are_escape_sequences_split_anywhere(void **state)
{
    pose_t start = { 0, 1.0, 0, 0, false }, robot = start;
    int quits = 0;
    /* right right up left down down: psi +1, theta -1; also the application-mode form ESC O A */
    pose_t p = feed("\033[C\033[C\033[A\033[D\033[B\033[B\033OA", start, &robot, &quits);
    assert_close(p.psi, 1 * DEG, 1e-12, 1, "psi");
    assert_close(p.theta, 1.0, 1e-12, 1, "theta");
    /* byte by byte through one decoder: the same */
    keys_t k = { 0 };
    pose_t q = start;
    const char *seq = "\033[C";
    assert_int_equal(keys_feed(&k, (unsigned char)seq[0]), KEYS_NONE);
    assert_int_equal(keys_feed(&k, (unsigned char)seq[1]), KEYS_NONE);
    key_action_t a = keys_feed(&k, (unsigned char)seq[2]);
    assert_int_equal(a, KEYS_NUDGE);
    keys_apply(&k, a, &q, &robot);
    assert_close(q.psi, 1 * DEG, 1e-12, 1, "psi one arrow");
    /* ESC followed by something else is not an arrow, and the byte after is itself again */
    assert_int_equal(keys_feed(&k, 0x1b), KEYS_NONE);
    assert_int_equal(keys_feed(&k, 'x'), KEYS_UNKNOWN);
    assert_int_equal(keys_feed(&k, 'l'), KEYS_NUDGE);
}

static void pose_stays_a_valid_zxz_frame(void **state)
{
    /* theta below 0 is (psi + pi, -theta, phi + pi); force clamped to [0, max] */
    pose_t p = { 0.2, 0.01, 0.3, 0.2, false };
    pose_nudge(&p, 0, -0.03, 0, -1);
    assert_close(p.theta, 0.02, 1e-12, 1, "theta reflected");
    assert_close(p.psi, 0.2 + M_PI - 2 * M_PI, 1e-12, 1, "psi + pi, wrapped");
    assert_close(p.phi, 0.3 + M_PI - 2 * M_PI, 1e-12, 1, "phi + pi, wrapped");
    assert_close(p.force, 0, 1e-15, 1, "force floor");
    pose_nudge(&p, 0, 0, 0, 100);
    assert_close(p.force, POSE_MAX_FORCE, 1e-15, 1, "force ceiling");
    /* random nudges never leave the ranges */
    for (int i = 0; i < 10000; i++) {
        pose_nudge(&p, uniform(-4, 4), uniform(-4, 4), uniform(-4, 4), uniform(-30, 30));
        assert_true(p.theta >= 0 && p.theta <= M_PI);
        assert_true(p.psi > -M_PI - 1e-12 && p.psi <= M_PI + 1e-12);
        assert_true(p.phi > -M_PI - 1e-12 && p.phi <= M_PI + 1e-12);
    }
}

static struct input_event ev(int type, int code, int value)
{
    return (struct input_event){ .type = (unsigned short)type, .code = (unsigned short)code, .value = value };
}

static void joystick_rates_deadzone_and_buttons(void **state)
{
    joystick_t j;
    memset(&j, 0, sizeof j);
    j.fd = -1;
    for (int a = 0; a < JOY_AXES; a++) j.min[a] = -32768, j.max[a] = 32767;
    pose_t p = { 0, 1.0, 0, 0, false }, robot = { 0.4, 0.5, 0.6, 0, false };
    /* X at +full: psi at +max_rate; Y at -half (stick up): theta up at (0.5 - 0.1)/0.9 of max;
     * RX inside the deadzone: nothing; RY up full: force at max_force_rate */
    struct input_event e[] = { ev(EV_ABS, ABS_X, 32767),   ev(EV_ABS, ABS_Y, -16384), ev(EV_ABS, ABS_RX, 3000),
                               ev(EV_ABS, ABS_RY, -32768), ev(EV_SYN, SYN_REPORT, 0), ev(EV_KEY, BTN_SOUTH, 1),
                               ev(EV_KEY, BTN_SOUTH, 0),   ev(EV_MSC, MSC_SCAN, 5) };
    for (size_t i = 0; i < sizeof e / sizeof e[0]; i++) joystick_event(&j, &e[i]);
    assert_int_equal(j.events, 8);
    assert_int_equal(j.ignored, 1); /* the MSC event */
    joystick_apply(&j, 0.5, 0.1, 0.4, 2.0, &p, &robot);
    double mid = -0.5, half = 32767.5;
    double x = (32767 - mid) / half, y = (-16384 - mid) / half;
    assert_close(p.psi, 0.5 * 0.4 * (x - 0.1) / 0.9, 1e-12, 1, "psi");
    assert_close(p.theta, 1.0 + 0.5 * 0.4 * (-y - 0.1) / 0.9, 1e-12, 1, "theta");
    assert_close(p.phi, 0, 1e-15, 1, "phi in the deadzone");
    assert_close(p.force, 0.5 * 2.0, 1e-12, 1, "force");
    assert_true(p.engage); /* one press (the release does not count) */
    /* a second press toggles it off; B takes the robot's orientation */
    struct input_event b[] = { ev(EV_KEY, BTN_SOUTH, 1), ev(EV_KEY, BTN_EAST, 1), ev(EV_ABS, ABS_X, 0),
                               ev(EV_ABS, ABS_Y, 0), ev(EV_ABS, ABS_RY, 0) };
    for (size_t i = 0; i < sizeof b / sizeof b[0]; i++) joystick_event(&j, &b[i]);
    joystick_apply(&j, 0.5, 0.1, 0.4, 2.0, &p, &robot);
    assert_false(p.engage);
    assert_close(p.psi, 0.4, 1e-15, 1, "psi synced");
    assert_close(p.theta, 0.5, 1e-15, 1, "theta synced");
}

static void joystick_open_names_the_device(void **state)
{
    joystick_t j;
    char err[ERR_LEN];
    assert_int_equal(joystick_open(&j, "/nonexistent/event7", err), -1);
    assert_non_null(strstr(err, "/nonexistent/event7"));
    assert_non_null(strstr(err, "No such file"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(keys_nudge_engage_sync_quit),    cmocka_unit_test(arrows_are_escape_sequences_split_anywhere),
        cmocka_unit_test(pose_stays_a_valid_zxz_frame),   cmocka_unit_test(joystick_rates_deadzone_and_buttons),
        cmocka_unit_test(joystick_open_names_the_device),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
