#include "probe_geometry.h"
#include <math.h>
#include <string.h>

static void mul(const double a[3][3], const double b[3][3], double out[3][3])
{
    double t[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) t[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
    memcpy(out, t, sizeof t);
}

static void rz(double a, double r[3][3])
{
    double c = cos(a), s = sin(a), m[3][3] = { { c, -s, 0 }, { s, c, 0 }, { 0, 0, 1 } };
    memcpy(r, m, sizeof m);
}

static void rx(double a, double r[3][3])
{
    double c = cos(a), s = sin(a), m[3][3] = { { 1, 0, 0 }, { 0, c, -s }, { 0, s, c } };
    memcpy(r, m, sizeof m);
}

void probe_rotation(double alpha, const double q[3], double r[3][3])
{
    double t[3][3];
    rz(q[0], r);
    rx(alpha, t); mul(r, t, r);
    rz(q[1], t);  mul(r, t, r);
    rx(alpha, t); mul(r, t, r);
    rz(q[2], t);  mul(r, t, r);
}

void probe_axis(double alpha, const double q[3], double z[3])
{
    double r[3][3];
    probe_rotation(alpha, q, r);
    for (int i = 0; i < 3; i++) z[i] = r[i][2];
}

probe_euler_t probe_euler_zxz(const double r[3][3])
{
    /* Rz(psi) Rx(theta) Rz(phi): r22 = cos theta, (r02, r12) = sin theta (sin psi, -cos psi),
     * (r20, r21) = sin theta (sin phi, cos phi) */
    probe_euler_t e;
    double c = fmax(-1.0, fmin(1.0, r[2][2]));
    e.theta = acos(c);
    double s = sin(e.theta);
    if (s > 1e-9) {
        e.psi = atan2(r[0][2], -r[1][2]);
        e.phi = atan2(r[2][0], r[2][1]);
    } else {   /* R = Rz(psi + phi) (theta = 0) or Rz(psi) Rx(pi) Rz(phi) */
        e.psi = PROBE_SINGULAR_PSI;
        double sum = atan2(r[1][0], r[0][0]);
        e.phi = c > 0 ? sum - e.psi : e.psi - sum;
    }
    return e;
}

probe_euler_t probe_direct(double alpha, const double q[3])
{
    double r[3][3];
    probe_rotation(alpha, q, r);
    return probe_euler_zxz(r);
}
