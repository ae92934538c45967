/* lib/sim/rotation_interp.h against references built here: exp against the rotation by the angle
 * about z carried onto the axis by an orthonormal frame (no Rodrigues), log as its inverse from
 * tiny angles to pi, the angle accurate near 0; the interpolants through their samples, exact
 * on a fixed axis (slerp off by the known chord error of a quadratic, Catmull-Rom not at all),
 * the angular velocity's jump at a sample of a scan-like path (slerp's the change of rate,
 * Catmull-Rom's far smaller), two samples (both the geodesic), a segment of no length. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#define TESTING_SEED 0x0e1c0d1e5c0a7eedull
#include "testing.h"
#include <math.h>
#include <string.h>
#include "sim/rotation_interp.h"

static void mul(const double a[3][3], const double b[3][3], double out[3][3])
{
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) out[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
}

static double matrix_error(const double a[3][3], const double b[3][3])
{
    double e = 0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) e = fmax(e, fabs(a[i][j] - b[i][j]));
    return e;
}

/* The rotation by ANGLE about the unit AXIS as F Rz(angle) F^T, F an orthonormal frame whose
 * third column is the axis. */
static void about_axis(const double axis[3], double angle, double r[3][3])
{
    double e1[3] = { 1, 0, 0 };
    if (fabs(axis[0]) > 0.9) e1[0] = 0, e1[1] = 1;
    double d = e1[0] * axis[0] + e1[1] * axis[1] + e1[2] * axis[2], x[3], n = 0;
    for (int i = 0; i < 3; i++) x[i] = e1[i] - d * axis[i], n += x[i] * x[i];
    for (int i = 0; i < 3; i++) x[i] /= sqrt(n);
    double y[3] = { axis[1] * x[2] - axis[2] * x[1], axis[2] * x[0] - axis[0] * x[2], axis[0] * x[1] - axis[1] * x[0] };
    double f[3][3], rz[3][3] = { { cos(angle), -sin(angle), 0 }, { sin(angle), cos(angle), 0 }, { 0, 0, 1 } }, t[3][3];
    for (int i = 0; i < 3; i++) f[i][0] = x[i], f[i][1] = y[i], f[i][2] = axis[i];
    mul(f, rz, t);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) r[i][j] = t[i][0] * f[j][0] + t[i][1] * f[j][1] + t[i][2] * f[j][2];
}

static void random_axis(double a[3])
{
    double n;
    do {
        n = 0;
        for (int i = 0; i < 3; i++) a[i] = uniform(-1, 1), n += a[i] * a[i];
    } while (n < 0.01 || n > 1);
    for (int i = 0; i < 3; i++) a[i] /= sqrt(n);
}

static void exp_and_log_against_an_axis_frame(void **unused)
{
    const double angles[] = { 0, 1e-12, 1e-6, 0.01, 0.5, 1.5, 2.5, 3.0, M_PI - 1e-4, M_PI - 1e-9 };
    double worst_exp = 0, worst_log = 0, worst_log_pi = 0;
    for (int n = 0; n < 200; n++) {
        double axis[3], want[3][3], got[3][3], v[3], back[3];
        random_axis(axis);
        double angle = angles[n % 10];
        for (int i = 0; i < 3; i++) v[i] = angle * axis[i];
        about_axis(axis, angle, want);
        so3_exp(v, got);
        worst_exp = fmax(worst_exp, matrix_error(got, want));
        so3_log(want, back);
        double e = 0;
        for (int i = 0; i < 3; i++) e = fmax(e, fabs(back[i] - v[i]));
        if (angle > 3) worst_log_pi = fmax(worst_log_pi, e);
        else worst_log = fmax(worst_log, e);
    }
    print_message("|exp - frame| %.2e, |log - v| %.2e (up to 3 rad), %.2e (to pi - 1e-9)\n", worst_exp, worst_log,
                  worst_log_pi);
    assert_true(worst_exp < 1e-14);
    assert_true(worst_log < 1e-13);
    /* near pi the axis comes from R's symmetric part: to sqrt(eps) of the rotation's entries */
    assert_true(worst_log_pi < 1e-7);
}

static void angle_is_accurate_near_zero(void **unused)
{
    double axis[3] = { 0.6, 0, 0.8 }, a[3][3], b[3][3], r[3][3];
    random_axis(axis);
    about_axis(axis, 0.7, a);
    about_axis(axis, 1e-10, r);
    mul(a, r, b);
    assert_close(so3_angle(a, b), 1e-10, 1e-5, 0, "angle of a 1e-10 rad rotation");
    assert_close(so3_angle(b, a), 1e-10, 1e-5, 0, "and back");
    assert_true(so3_angle(a, a) == 0);
    about_axis(axis, 2.9, r);
    mul(a, r, b);
    assert_close(so3_angle(a, b), 2.9, 1e-13, 0, "angle of 2.9 rad");
}

/* About a fixed axis, the angle a quadratic c t^2 + d t, sampled every H: Catmull-Rom's interior
 * segments are exact; slerp is off by the chord's c (t - t_k)(t_{k+1} - t), c h^2 / 4 at mid-segment. */
static void fixed_axis_quadratic(void **unused)
{
    enum { N = 12 };
    const double h = 0.01, c = 3.0, d = 0.4;
    double axis[3];
    random_axis(axis);
    rotation_knot_t k[N];
    for (int i = 0; i < N; i++) {
        k[i].t = 1.0 + i * h;
        about_axis(axis, c * (i * h) * (i * h) + d * (i * h), k[i].r);
    }
    double worst_cr = 0;
    for (size_t s = 1; s + 2 < N; s++)
        for (int j = 0; j <= 10; j++) {
            double t = k[s].t + j * h / 10, tau = t - 1.0, want[3][3], got[3][3];
            about_axis(axis, c * tau * tau + d * tau, want);
            rotation_interp_at(k, N, s, t, ROTATION_CATMULL_ROM, got);
            worst_cr = fmax(worst_cr, so3_angle(got, want));
            if (j == 5) {
                rotation_interp_at(k, N, s, t, ROTATION_SLERP, got);
                assert_close(so3_angle(got, want), c * h * h / 4, 1e-6, 0, "slerp's chord error at mid-segment");
            }
            if (j == 0 || j == 10) { /* through the samples, both kinds */
                rotation_interp_at(k, N, s, t, ROTATION_SLERP, got);
                assert_true(so3_angle(got, k[s + (j == 10)].r) < 1e-14);
            }
        }
    print_message("Catmull-Rom on a fixed-axis quadratic: worst %.2e rad\n", worst_cr);
    assert_true(worst_cr < 1e-13);
}

/* The body angular velocity R^T dR/dt (as a vector), by central differences at T on segment S. */
static void body_rate(const rotation_knot_t *k, size_t n, size_t s, double t, rotation_interp_t kind, double w[3])
{
    const double dt = 1e-6;
    double a[3][3], b[3][3], m[3][3];
    rotation_interp_at(k, n, s, t - dt, kind, a);
    rotation_interp_at(k, n, s, t + dt, kind, b);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) m[i][j] = a[0][i] * b[0][j] + a[1][i] * b[1][j] + a[2][i] * b[2][j];
    so3_log(m, w);
    for (int i = 0; i < 3; i++) w[i] /= 2 * dt;
}

/* A path like the shipped scan (ZXZ: psi, theta sweeping, phi held) at 100 Hz: the jump of the
 * angular velocity across a sample, relative to the rate, is slerp's change of rate between
 * two segments (about h |w'| / |w|), and a small fraction of that for Catmull-Rom. */
static void rate_is_continuous_at_the_samples(void **unused)
{
    enum { N = 40 };
    const double h = 0.01;
    rotation_knot_t k[N];
    for (int i = 0; i < N; i++) {
        double t = 0.7 + i * h, psi = 0.8 + 0.44 * sin(2 * M_PI * t / 6), theta = 0.55 + 0.14 * sin(2 * M_PI * t / 3);
        double z[3] = { 0, 0, 1 }, x[3] = { 1, 0, 0 }, a[3][3], b[3][3], c[3][3], ab[3][3];
        about_axis(z, psi, a);
        about_axis(x, theta, b);
        about_axis(z, 0.8, c);
        mul(a, b, ab);
        mul(ab, c, k[i].r);
        k[i].t = t;
    }
    double jump[2] = { 0, 0 };
    for (int kind = 0; kind < 2; kind++)
        for (size_t s = 2; s + 3 < N; s++) {
            double left[3], right[3], d = 0, r = 0;
            /* just before sample s+1 on segment s, just after it on segment s+1 */
            body_rate(k, N, s, k[s + 1].t - 2e-6, kind, left);
            body_rate(k, N, s + 1, k[s + 1].t + 2e-6, kind, right);
            for (int i = 0; i < 3; i++) d += (left[i] - right[i]) * (left[i] - right[i]), r += right[i] * right[i];
            jump[kind] = fmax(jump[kind], sqrt(d / r));
        }
    print_message("worst relative jump of the angular velocity at a sample: slerp %.2e, Catmull-Rom %.2e\n", jump[0],
                  jump[1]);
    assert_true(jump[0] > 1e-3);          /* slerp steps its rate at every sample */
    assert_true(jump[1] < jump[0] / 100); /* Catmull-Rom: the change of chart only */
}

static void two_samples_and_a_segment_of_no_length(void **unused)
{
    double axis[3], got[3][3], slerp[3][3];
    random_axis(axis);
    rotation_knot_t k[3];
    k[0].t = 0, k[1].t = 0.01, k[2].t = 0.01;
    about_axis(axis, 0.2, k[0].r);
    about_axis(axis, 0.25, k[1].r);
    about_axis(axis, 0.9, k[2].r);
    /* two samples: the Hermite with both tangents the secant is the geodesic */
    rotation_interp_at(k, 2, 0, 0.004, ROTATION_CATMULL_ROM, got);
    rotation_interp_at(k, 2, 0, 0.004, ROTATION_SLERP, slerp);
    assert_true(matrix_error(got, slerp) < 1e-15);
    double want[3][3];
    about_axis(axis, 0.22, want);
    assert_true(so3_angle(got, want) < 1e-14);
    /* outside the segment: clamped to its ends */
    rotation_interp_at(k, 2, 0, -1, ROTATION_CATMULL_ROM, got);
    assert_true(so3_angle(got, k[0].r) < 1e-15);
    rotation_interp_at(k, 2, 0, 5, ROTATION_CATMULL_ROM, got);
    assert_true(so3_angle(got, k[1].r) < 1e-14);
    /* a segment of no length: its first sample, whatever T */
    rotation_interp_at(k, 3, 1, 0.01, ROTATION_CATMULL_ROM, got);
    assert_true(matrix_error(got, k[1].r) == 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(exp_and_log_against_an_axis_frame),
        cmocka_unit_test(angle_is_accurate_near_zero),
        cmocka_unit_test(fixed_axis_quadratic),
        cmocka_unit_test(rate_is_continuous_at_the_samples),
        cmocka_unit_test(two_samples_and_a_segment_of_no_length),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
