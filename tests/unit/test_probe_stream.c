/* The expert's motion between stream samples (laws/probe_stream.h) and the SO(3) maps under it
 * (sim/so3.h), against closed forms: exp of an axis-angle vector is Rodrigues' rotation about
 * a coordinate axis; a rotation with constant angular acceleration about a fixed axis,
 * R(t) = R0 exp(a (w0 t + c t^2 / 2)), is reproduced between its 100 Hz samples (the parabola
 * tangent is exact for it, and a cubic holds a quadratic); the angular velocity is continuous
 * across samples; past the newest sample the motion goes on for one period, then holds; samples
 * further apart than the break are not joined. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <string.h>
#include "laws/probe_law.h"
#include "laws/probe_stream.h"
#include "sim/probe_geometry.h"
#include "sim/so3.h"
#include "testing.h"

static void rz(double a, double r[3][3])
{
    double m[3][3] = { { cos(a), -sin(a), 0 }, { sin(a), cos(a), 0 }, { 0, 0, 1 } };
    memcpy(r, m, sizeof m);
}

static void exp_and_log(void **unused)
{
    double r[3][3], want[3][3], w[3];
    for (double a = -3.1; a <= 3.1; a += 0.05) { /* about z: Rz(a), through 0 and up to near pi */
        so3_exp((double[3]){ 0, 0, a }, r);
        rz(a, want);
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) assert_close(r[i][j], want[i][j], 1e-14, 1, "exp about z");
        so3_log(r, w);
        assert_close(w[2], a, 1e-12, 1, "log about z");
        assert_close(fabs(w[0]) + fabs(w[1]), 0, 1e-12, 1, "log: the other components");
    }
    for (int k = 0; k < 20000; k++) { /* random vectors: log(exp(w)) = w, for |w| < pi */
        double v[3] = { uniform(-1, 1), uniform(-1, 1), uniform(-1, 1) },
               n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        double th = k % 4 == 0 ? uniform(0, 1e-5) : k % 4 == 1 ? uniform(M_PI - 1e-3, M_PI - 1e-7) : uniform(0, M_PI);
        for (int i = 0; i < 3; i++) v[i] *= th / n;
        so3_exp(v, r);
        double rt[3][3];
        so3_between(r, r, rt); /* R^T R = I */
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) assert_close(rt[i][j], i == j, 1e-13, 1, "exp is a rotation");
        so3_log(r, w);
        for (int i = 0; i < 3; i++) assert_close(w[i], v[i], 1e-7, 1, "log(exp(w)) = w");
        assert_close(so3_angle(r, (double[3][3]){ { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 } }), th, 1e-6, 1, "the angle");
    }
}

/* The motion of the test: R(t) = R0 exp(axis (w0 t + c t^2 / 2)), t in s */
static const double axis[3] = { 0.48, -0.6, 0.64 }, w0 = 0.9, c = -1.7;
static double r0[3][3];

static bool turning; /* the second motion: R(t) = R0 Rz(1.1 t) Rx(0.7 t + 0.2 t^2), its axis turning */

static void motion(double t, double r[3][3])
{
    if (turning) {
        double z[3][3], x[3][3], zx[3][3];
        so3_exp((double[3]){ 0, 0, 1.1 * t }, z);
        so3_exp((double[3]){ 0.7 * t + 0.2 * t * t, 0, 0 }, x);
        so3_mul(z, x, zx);
        so3_mul(r0, zx, r);
        return;
    }
    double th = w0 * t + c * t * t / 2, w[3] = { axis[0] * th, axis[1] * th, axis[2] * th }, e[3][3];
    so3_exp(w, e);
    so3_mul(r0, e, r);
}

static probe_target_in_t sample_at(int64_t utime)
{
    double r[3][3];
    motion((double)utime * 1e-6, r);
    probe_euler_t e = probe_euler_zxz(r);
    return (probe_target_in_t){ .utime = utime, .seq = utime / 10000, .psi = e.psi, .theta = e.theta, .phi = e.phi };
}

/* The angular velocity (body frame, rad/s) of the stream's motion at T, by a central difference of H us. */
static void velocity(probe_stream_t *st, int64_t t, int64_t h, double w[3])
{
    double a[3][3], b[3][3], rel[3][3];
    probe_stream_at(st, t - h, a);
    probe_stream_at(st, t + h, b);
    so3_between(a, b, rel);
    so3_log(rel, w);
    for (int i = 0; i < 3; i++) w[i] /= 2 * (double)h * 1e-6;
}

static double follow_motion(double *worst_jump);

static void reproduces_a_smooth_motion(void **unused)
{
    double jump, worst;
    turning = false;
    worst = follow_motion(&jump);
    print_message("fixed axis: worst rotation error %.3g rad, worst velocity jump at a sample %.3g rad/s\n", worst,
                  jump);
    assert_true(worst < 1e-9); /* exact (a quadratic in the log, fixed axis) but for rounding */
    assert_true(jump < 1e-3);  /* over a 200 us central difference the acceleration gives ~3e-4 */
    turning = true;
    worst = follow_motion(&jump);
    print_message("turning axis: worst rotation error %.3g rad, worst velocity jump at a sample %.3g rad/s\n", worst,
                  jump);
    /* the cubic's error, O(dt^3) of the motion's third derivative (~ 1 rad/s^3 here): 1e-6 of 1e-2 s^3 */
    assert_true(worst < 2e-7);
    assert_true(jump < 2e-3);
    turning = false;
}

/* Feeds the motion's samples as the controller does (each tick the target in effect and the one
 * sent ahead, 10 ms), evaluates it each ms: the worst error after the first two samples. */
static double follow_motion(double *worst_jump)
{
    probe_rotation_of_euler((probe_euler_t){ 0.8, 0.55, 0.8 }, r0);
    probe_stream_t st;
    probe_stream_init(&st, 100000);
    double worst = 0, jump = 0;
    for (int64_t now = 0; now <= 2000000; now += 1000) {
        int64_t in_effect = now / 10000 * 10000;
        probe_target_in_t t[2] = { sample_at(in_effect), sample_at(in_effect + 10000) };
        probe_stream_offer(&st, t, 2, now);
        assert_in_range(st.n, 1, 4);
        double r[3][3], want[3][3];
        assert_int_equal(probe_stream_at(&st, now, r), now == 0 ? PROBE_STREAM_HELD : PROBE_STREAM_INTERPOLATED);
        motion((double)now * 1e-6, want);
        if (now >= 20000) worst = fmax(worst, so3_angle(r, want)); /* the tangents have 2 samples */
        if (now >= 30000 && now % 10000 == 0) { /* C1 at a sample: the velocity just before = just after */
            double before[3], after[3];
            velocity(&st, now - 200, 100, before);
            velocity(&st, now + 200, 100, after);
            for (int i = 0; i < 3; i++) jump = fmax(jump, fabs(after[i] - before[i]));
        }
    }
    *worst_jump = jump;
    return worst;
}

static void extrapolates_one_period_then_holds(void **unused)
{
    probe_rotation_of_euler((probe_euler_t){ 0.8, 0.55, 0.8 }, r0);
    probe_stream_t st;
    probe_stream_init(&st, 100000);
    probe_target_in_t t[3] = { sample_at(0), sample_at(10000), sample_at(20000) };
    probe_stream_offer(&st, t, 3, 20000);
    double r[3][3], at_end[3][3], last[3][3], want[3][3];
    probe_rotation_of_euler((probe_euler_t){ t[2].psi, t[2].theta, t[2].phi }, last);
    assert_int_equal(probe_stream_at(&st, 25000, r), PROBE_STREAM_EXTRAPOLATED);
    motion(0.025, want);
    /* the parabola's slope carries it on; the motion's own acceleration c is left: c (5 ms)^2 / 2 = 2.1e-5 */
    assert_true(fabs(so3_angle(r, want) - fabs(c) * 0.005 * 0.005 / 2) < 2e-6);
    assert_int_equal(probe_stream_at(&st, 30000, at_end), PROBE_STREAM_EXTRAPOLATED);
    assert_int_equal(probe_stream_at(&st, 45000, r), PROBE_STREAM_HELD);
    assert_true(so3_angle(r, at_end) < 1e-12); /* held where the period ended */
    assert_true(so3_angle(r, last) > 1e-4);
    /* before the first sample: the first */
    assert_int_equal(probe_stream_at(&st, -5000, r), PROBE_STREAM_HELD);
    motion(0, want);
    assert_true(so3_angle(r, want) < 1e-12);
    probe_stream_t empty;
    probe_stream_init(&empty, 100000);
    assert_int_equal(probe_stream_at(&empty, 0, r), PROBE_STREAM_NONE);
}

static void samples_apart_are_not_joined(void **unused)
{
    probe_rotation_of_euler((probe_euler_t){ 0.8, 0.55, 0.8 }, r0);
    probe_stream_t st;
    probe_stream_init(&st, 100000);
    /* a stream cut for 0.5 s, then a sample elsewhere: held until it, then it */
    probe_target_in_t a = sample_at(0), b = sample_at(500000);
    probe_stream_offer(&st, (probe_target_in_t[]){ a, b }, 2, 0);
    double r[3][3], ra[3][3], rb[3][3];
    motion(0, ra);
    motion(0.5, rb);
    assert_int_equal(probe_stream_at(&st, 250000, r), PROBE_STREAM_HELD);
    assert_true(so3_angle(r, ra) < 1e-12);
    assert_int_equal(probe_stream_at(&st, 500000, r), PROBE_STREAM_HELD); /* the newest, nothing to carry it on */
    assert_true(so3_angle(r, rb) < 1e-12);
}

static void known_samples_and_order(void **unused)
{
    probe_rotation_of_euler((probe_euler_t){ 0.8, 0.55, 0.8 }, r0);
    probe_stream_t st;
    probe_stream_init(&st, 100000);
    /* out of order, twice over: kept once each, in time order */
    probe_target_in_t t[6] = { sample_at(30000), sample_at(10000), sample_at(20000),
                               sample_at(10000), sample_at(0),     sample_at(30000) };
    probe_stream_offer(&st, t, 6, 0);
    assert_int_equal(st.n, 4);
    for (int i = 0; i < 4; i++) assert_int_equal(st.sample[i].utime, 10000 * i);
    /* time goes on: only the two before the one in effect stay */
    probe_stream_offer(&st, NULL, 0, 35000);
    assert_int_equal(st.n, 3);
    assert_int_equal(st.sample[0].utime, 10000);
    /* more than it holds: the oldest go, the newest stay */
    for (int k = 0; k < 3 * PROBE_STREAM_SAMPLES; k++) {
        probe_target_in_t s = sample_at(40000 + 10000 * k);
        probe_stream_offer(&st, &s, 1, 35000);
    }
    assert_int_equal(st.n, PROBE_STREAM_SAMPLES);
    assert_int_equal(st.sample[PROBE_STREAM_SAMPLES - 1].utime, 40000 + 10000 * (3 * PROBE_STREAM_SAMPLES - 1));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(exp_and_log),
        cmocka_unit_test(reproduces_a_smooth_motion),
        cmocka_unit_test(extrapolates_one_period_then_holds),
        cmocka_unit_test(samples_apart_are_not_joined),
        cmocka_unit_test(known_samples_and_order),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
