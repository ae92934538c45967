/* The probe holder's inverse geometric model (lib/sim/probe_geometry.h) against the direct model,
 * by comparing rotation matrices (the reference: no Euler-angle algebra shared): identity over
 * 10 000 random reachable orientations in both aspects, continuity across the singularity and
 * the aspect boundary, stops never passed for targets all over the sphere, and the analytic
 * Jacobian against central differences. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#define TESTING_SEED 0x584f6d633f2e12a7ull
#include "testing.h"
#include <math.h>
#include <string.h>
#include "sim/probe_geometry.h"

#define DEG (M_PI / 180)
static const double alpha = 22.5 * DEG;
static const probe_stops_t stops = { -165 * DEG, 165 * DEG, 20 * DEG, 340 * DEG };

static double matrix_error(const double a[3][3], const double b[3][3])
{
    double e = 0;
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++) e = fmax(e, fabs(a[i][k] - b[i][k]));
    return e;
}

/* Random joints inside the stops: their rotation, inverted from a start in the same aspect,
 * gives the same rotation to 1e-9, and the same aspect; from the other aspect's side the other
 * solution, which gives the same rotation too. */
static void inverse_of_direct_both_aspects(void **unused)
{
    double worst = 0;
    int other_aspect = 0;
    for (int n = 0; n < 10000; n++) {
        double q[3] = { uniform(-165, 165) * DEG, uniform(20, 340) * DEG, uniform(-180, 180) * DEG }, r[3][3];
        probe_rotation(alpha, q, r);
        double near[3] = { q[0] + 0.01, q[1] + 0.01, q[2] - 0.01 }, got[3], g[3][3];
        assert_int_equal(probe_inverse(&stops, alpha, r, near, got), 0);
        probe_rotation(alpha, got, g);
        worst = fmax(worst, matrix_error(g, r));
        assert_true((got[1] < M_PI) == (q[1] < M_PI));
        assert_float_equal(got[0], q[0], 1e-7);
        /* from the mirror configuration: the other aspect, when it is inside the stops */
        double mirror[3] = { q[0], 2 * M_PI - q[1], q[2] };
        if (probe_inverse(&stops, alpha, r, mirror, got) == 0 && (got[1] < M_PI) != (q[1] < M_PI)) {
            probe_rotation(alpha, got, g);
            worst = fmax(worst, matrix_error(g, r));
            other_aspect++;
        }
    }
    print_message("worst |R(inverse(R)) - R| %.2e over 10000 (+%d in the other aspect)\n", worst, other_aspect);
    assert_true(worst < 1e-9);
    assert_true(other_aspect > 1000);
}

/* The probe tilted through the cone's apex (theta = 0, the folded arm), R = Rx(tilt) Rz(0.1)
 * with tilt from +40 to -40 deg: a continuous rotation whose ZXZ psi flips by pi at the apex.
 * The joints cross the aspect boundary (theta2 through pi) and each moves by no more than a
 * degree per 0.08 deg of path: no jump. */
static void continuous_across_the_singularity(void **unused)
{
    double q[3] = { 0.3, 120 * DEG, 0.2 }, r[3][3];
    double prev[3];
    memcpy(prev, q, sizeof q);
    double worst_step = 0, worst_err = 0;
    for (int k = 0; k <= 1000; k++) {
        /* the axis tilts from +40 deg to -40 deg about the x axis through the apex: 0.08 deg per sample */
        double tilt = (40 - 0.08 * k) * DEG;
        probe_euler_t e = { 0, tilt, 0.1 }; /* a negative theta is just Rx(tilt) */
        probe_rotation_of_euler(e, r);
        double got[3], g[3][3];
        probe_inverse(&stops, alpha, r, prev, got);
        probe_rotation(alpha, got, g);
        if (fabs(tilt) > 1e-6) worst_err = fmax(worst_err, matrix_error(g, r));
        if (k == 0) assert_true(got[1] < M_PI);
        if (k == 1000) assert_true(got[1] > M_PI); /* crossed into the other aspect */
        for (int j = 0; k > 0 && j < 3; j++) worst_step = fmax(worst_step, fabs(got[j] - prev[j]));
        memcpy(prev, got, sizeof got);
    }
    print_message("largest joint step %.4f deg per 0.08 deg of path; worst rotation error %.2e\n", worst_step / DEG,
                  worst_err);
    assert_true(worst_err < 1e-9);
    assert_true(worst_step < 1 * DEG); /* theta2 moves ~2.6x the tilt near the apex; never a jump */
}

/* Targets all over the sphere, from anywhere: the joints returned are always inside the stops;
 * a reachable target is reached, an unreachable one is flagged. */
static void never_past_the_stops(void **unused)
{
    int flagged = 0;
    for (int n = 0; n < 10000; n++) {
        probe_euler_t e = { uniform(-M_PI, M_PI), acos(uniform(-1, 1)), uniform(-M_PI, M_PI) };
        double r[3][3], g[3][3], now[3] = { uniform(-165, 165) * DEG, uniform(20, 340) * DEG, 0 }, got[3];
        probe_rotation_of_euler(e, r);
        int rc = probe_inverse(&stops, alpha, r, now, got);
        assert_true(got[0] >= stops.q1_min - 1e-12 && got[0] <= stops.q1_max + 1e-12);
        assert_true(got[1] >= stops.q2_min - 1e-12 && got[1] <= stops.q2_max + 1e-12);
        probe_rotation(alpha, got, g);
        if (rc == 0) assert_true(matrix_error(g, r) < 1e-9);
        flagged += rc;
    }
    print_message("%d of 10000 random orientations flagged unreachable (theta > 44.3 deg or behind the theta1 stops)\n",
                  flagged);
    assert_true(flagged > 7000); /* the cone of half-angle 44.3 deg is ~14 % of the sphere */
}

static void jacobian_against_differences(void **unused)
{
    for (int n = 0; n < 200; n++) {
        double q[3] = { uniform(-3, 3), uniform(30, 330) * DEG, uniform(-3, 3) }, j[3][3];
        if (probe_euler_jacobian(alpha, q, j)) continue;
        for (int k = 0; k < 3; k++) {
            double qp[3], qm[3], h = 1e-6;
            memcpy(qp, q, sizeof q);
            memcpy(qm, q, sizeof q);
            qp[k] += h;
            qm[k] -= h;
            probe_euler_t ep = probe_direct(alpha, qp), em = probe_direct(alpha, qm);
            double d[3] = { remainder(ep.psi - em.psi, 2 * M_PI) / (2 * h), (ep.theta - em.theta) / (2 * h),
                            remainder(ep.phi - em.phi, 2 * M_PI) / (2 * h) };
            for (int i = 0; i < 3; i++) assert_close(j[i][k], d[i], 1e-5, 1.0, "d(psi, theta, phi)/dq");
        }
    }
    double folded[3] = { 0.2, M_PI, 0.1 }, j[3][3];
    assert_int_equal(probe_euler_jacobian(alpha, folded, j), -1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(inverse_of_direct_both_aspects),
        cmocka_unit_test(continuous_across_the_singularity),
        cmocka_unit_test(never_past_the_stops),
        cmocka_unit_test(jacobian_against_differences),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
