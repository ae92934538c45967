/* model_testing.h - the checks every model's tests make the same way: the analytic state
 * Jacobian against central differences of the derivative, and a config table's refusals
 * (an override out of range or misspelt, a file missing a required key). Include after
 * cmocka.h and testing.h. */
#ifndef HILRIG_MODEL_TESTING_H
#define HILRIG_MODEL_TESTING_H

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>
#include "config_testing.h"
#include "sim/model.h"

/* M's jacobian at X, U, F against central differences (h = 1e-6) of its derivative, each entry
 * within 1e-6 relative to max(|reference|, 10). Returns the worst such error. */
static inline double check_jacobian_by_differences(model_t *m, const double *x, const double *u, const double *f)
{
    int nx = m->nx;
    double a[MODEL_MAX_X * MODEL_MAX_X], worst = 0;
    m->jacobian(m, x, u, f, a);
    for (int c = 0; c < nx; c++) {
        double h = 1e-6, xp[MODEL_MAX_X], xm[MODEL_MAX_X], dp[MODEL_MAX_X], dm[MODEL_MAX_X];
        memcpy(xp, x, sizeof(double) * (size_t)nx);
        memcpy(xm, x, sizeof(double) * (size_t)nx);
        xp[c] += h;
        xm[c] -= h;
        m->derivative(m, xp, u, f, dp);
        m->derivative(m, xm, u, f, dm);
        for (int r = 0; r < nx; r++) {
            double ref = (dp[r] - dm[r]) / (2 * h);
            worst = fmax(worst, fabs(a[r * nx + c] - ref) / fmax(fabs(ref), 10));
            assert_close(a[r * nx + c], ref, 1e-6, 10, "d(dx)/dx");
        }
    }
    return worst;
}

/* M as a two-joint arm fills it (arm2): KIND, NU torque inputs, joints JOINT0 JOINT1, forces
 * "F_x" "F_y", torque actuation, PARAMS kept, derivative, jacobian and output, no saturate
 * (the thesis gives no torque limits), no roots. */
static inline void check_arm2_model(const model_t *m, const void *params, const char *kind, int nu, const char *joint0,
                                    const char *joint1)
{
    assert_string_equal(m->kind, kind);
    assert_int_equal(m->nx, 4);
    assert_int_equal(m->nq, 2);
    assert_int_equal(m->nu, nu);
    assert_int_equal(m->nf, 2);
    assert_string_equal(m->joint_name[0], joint0);
    assert_string_equal(m->joint_name[1], joint1);
    assert_string_equal(m->force_name[0], "F_x");
    assert_string_equal(m->force_name[1], "F_y");
    assert_int_equal(m->actuation, 1); /* RIG_COMMAND_T_MODE_TORQUE */
    assert_ptr_equal(m->params, params);
    assert_non_null(m->derivative);
    assert_non_null(m->jacobian);
    assert_null(m->saturate);
    assert_non_null(m->output);
    assert_int_equal(m->nroots, 0);
}

/* Column C of a tip Jacobian J against the central difference (XP - XM) / 2H of the tip at q +- H e_c. */
static inline void check_jacobian_column(double j[2][2], int c, const double xp[2], const double xm[2], double h)
{
    for (int r = 0; r < 2; r++) assert_close(j[r][c], (xp[r] - xm[r]) / (2 * h), 1e-8, 5, "J");
}

/* The tip's bias acceleration A = Jdot qd against (J(q + H qd) - J(q - H qd)) qd / 2H (JP, JM). */
static inline void check_bias_acceleration(const double a[2], double jp[2][2], double jm[2][2], const double qd[2],
                                           double h)
{
    for (int r = 0; r < 2; r++) {
        double ref = ((jp[r][0] - jm[r][0]) * qd[0] + (jp[r][1] - jm[r][1]) * qd[1]) / (2 * h);
        assert_close(a[r], ref, 1e-7, 20, "Jdot qd");
    }
}

/* Loading SECTION of PATH into TARGET with the one override SET fails, naming WHAT. */
static inline void expect_override_refused(void *target, const config_field_t *fields, size_t n, const char *path,
                                           const char *section, const char *set, const char *what)
{
    char err[ERR_LEN];
    const char *sets[] = { set };
    assert_int_equal(test_config_load_section(target, fields, n, path, section, sets, 1, err), -1);
    assert_non_null(strstr(err, what));
}

/* A file of TEXT (a temporary named after NAME) that lacks a key of SECTION without a fallback
 * fails to load, saying "required key". */
static inline void expect_missing_key_refused(void *target, const config_field_t *fields, size_t n, const char *name,
                                              const char *section, const char *text)
{
    char err[ERR_LEN], path[64];
    snprintf(path, sizeof path, "/tmp/hilrig-test-%s-XXXXXX", name);
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    size_t len = strlen(text);
    assert_int_equal(write(fd, text, len), (ssize_t)len);
    close(fd);
    assert_int_equal(test_config_load_section(target, fields, n, path, section, NULL, 0, err), -1);
    assert_non_null(strstr(err, "required key"));
    unlink(path);
}

#endif
