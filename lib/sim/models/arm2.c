#include "sim/models/arm2.h"
#include <math.h>
#include <stdio.h>
#include "rig_command_t.h"

int arm2_check_fields(const config_field_t *fields, size_t n, const void *params, char err[ERR_LEN])
{
    for (size_t i = 0; i < n; i++) {
        double v = *(const double *)((const char *)params + fields[i].offset);
        if (!isfinite(v) || v < fields[i].min || v > fields[i].max) {
            snprintf(err, ERR_LEN, "%s = %g: must be in %s%g, %g]", fields[i].key, v, fields[i].min > 0 ? "(" : "[",
                     fields[i].min > 0 ? 0 : fields[i].min, fields[i].max);
            return -1;
        }
    }
    return 0;
}

void arm2_mass_matrix(double a, double b, double k, const double q[2], double mass[2][2])
{
    double kc = k * cos(q[1] - q[0]);
    mass[0][0] = a;
    mass[0][1] = kc;
    mass[1][0] = kc;
    mass[1][1] = b;
}

void arm2_coriolis(double k, const double q[2], const double qd[2], double c[2][2])
{
    double ks = k * sin(q[1] - q[0]);
    c[0][0] = 0;
    c[0][1] = -ks * qd[1];
    c[1][0] = ks * qd[0];
    c[1][1] = 0;
}

void arm2_friction(double f1, double f2, const double qd[2], double wf[2])
{
    double c1 = -f1 * qd[0];
    double c2 = f2 * (qd[1] - qd[0]);
    wf[0] = c1 + c2;
    wf[1] = -c2;
}

void arm2_right_hand_side(const double u[2], const double th[2], const double wf[2], double c[2][2], const double qd[2],
                          const double g[2], double r[2])
{
    for (int i = 0; i < 2; i++) r[i] = u[i] + th[i] + wf[i] - (c[i][0] * qd[0] + c[i][1] * qd[1]) - g[i];
}

void arm2_torques(double mass[2][2], const double qdd[2], const double r0[2], double tau[2])
{
    for (int i = 0; i < 2; i++) tau[i] = mass[i][0] * qdd[0] + mass[i][1] * qdd[1] - r0[i];
}

double arm2_kinetic_energy(double mass[2][2], const double qd[2])
{
    return 0.5 * (mass[0][0] * qd[0] * qd[0] + 2 * mass[0][1] * qd[0] * qd[1] + mass[1][1] * qd[1] * qd[1]);
}

void arm2_to_frame(double angle, const double f[2], double h[2])
{
    double c = cos(angle), s = sin(angle);
    h[0] = c * f[0] + s * f[1];
    h[1] = -s * f[0] + c * f[1];
}

void arm2_from_frame(double angle, const double h[2], double f[2])
{
    double c = cos(angle), s = sin(angle);
    f[0] = c * h[0] - s * h[1];
    f[1] = s * h[0] + c * h[1];
}

void arm2_output(const double *x, const double *f, int sensor_joint, model_output_t *out)
{
    for (int i = 0; i < 2; i++) {
        out->position[i] = x[i];
        out->velocity[i] = x[2 + i];
        out->current[i] = NAN;
    }
    out->num_strain = 0;
    out->num_force = 2;
    double zero[2] = { 0, 0 };
    arm2_to_frame(x[sensor_joint], f ? f : zero, out->force);
    out->num_aux = 0;
}


void arm2_solve(double a[2][2], const double b[2], double x[2])
{
    double det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    double x0 = (a[1][1] * b[0] - a[0][1] * b[1]) / det;
    double x1 = (a[0][0] * b[1] - a[1][0] * b[0]) / det;
    x[0] = x0; /* X may be B */
    x[1] = x1;
}

void arm2_state_jacobian(double mass[2][2], double ks, const double qdd[2], double dr[4][2], double a[16])
{
    dr[0][0] -= ks * qdd[1];
    dr[0][1] -= ks * qdd[0];
    dr[1][0] += ks * qdd[1];
    dr[1][1] += ks * qdd[0];
    for (int i = 0; i < 16; i++) a[i] = 0;
    a[0 * 4 + 2] = 1;
    a[1 * 4 + 3] = 1;
    for (int col = 0; col < 4; col++) {
        double d[2];
        arm2_solve(mass, dr[col], d);
        a[2 * 4 + col] = d[0];
        a[3 * 4 + col] = d[1];
    }
}

void arm2_jacobian(const arm2_terms_t *t, double mass[2][2], const double qdd[2], const double q[2], const double qd[2],
                   const double *f, double a[16])
{
    double k = t->coupling, s = sin(q[1] - q[0]), co = cos(q[1] - q[0]);
    double fx = f ? f[0] : 0, fy = f ? f[1] : 0;
    double f1 = t->friction[0], f2 = t->friction[1], g = t->gravity;
    /* dr/dq1, dr/dq2 (Coriolis, gravity, human force) and dr/dqd1, dr/dqd2 (friction, Coriolis) */
    double dr[4][2] = {
        { -k * co * qd[1] * qd[1] + t->gravity_moment[0] * g * sin(q[0]), k * co * qd[0] * qd[0] },
        { k * co * qd[1] * qd[1], -k * co * qd[0] * qd[0] + t->gravity_moment[1] * g * sin(q[1]) },
        { -(f1 + f2), f2 - 2 * k * s * qd[0] },
        { f2 + 2 * k * s * qd[1], -f2 },
    };
    for (int i = 0; i < 2; i++)
        if (t->lever[i] != 0) dr[i][i] += t->lever[i] * (-cos(q[i]) * fx - sin(q[i]) * fy);
    arm2_state_jacobian(mass, k * s, qdd, dr, a);
}

void arm2_model(model_t *m, const char *kind, int nu, const char *joint0, const char *joint1, void *params)
{
    *m = (model_t){
        .kind = kind,
        .nx = 4,
        .nq = 2,
        .nu = nu,
        .nf = 2,
        .joint_name = { joint0, joint1 },
        .force_name = { "F_x", "F_y" },
        .actuation = RIG_COMMAND_T_MODE_TORQUE,
        .params = params,
        .saturate = NULL,
    };
}
