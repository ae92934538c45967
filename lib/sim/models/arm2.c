#include "sim/models/arm2.h"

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
