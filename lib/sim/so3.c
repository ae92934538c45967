/* so3.c - exp and log of rotations. */
#include "sim/so3.h"

#include <math.h>

void so3_exp(const double w[3], double r[3][3])
{
    double th2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2], th = sqrt(th2);
    /* sin(th)/th and (1 - cos th)/th^2, by their series below 1e-4 rad (no 0/0) */
    double a = th < 1e-4 ? 1 - th2 / 6 : sin(th) / th, b = th < 1e-4 ? 0.5 - th2 / 24 : (1 - cos(th)) / th2;
    double k[3][3] = { { 0, -w[2], w[1] }, { w[2], 0, -w[0] }, { -w[1], w[0], 0 } };
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double kk = 0;
            for (int m = 0; m < 3; m++) kk += k[i][m] * k[m][j];
            r[i][j] = (i == j) + a * k[i][j] + b * kk;
        }
}

void so3_log(const double r[3][3], double w[3])
{
    double c = (r[0][0] + r[1][1] + r[2][2] - 1) / 2;
    c = c > 1 ? 1 : c < -1 ? -1 : c;
    double th = acos(c), v[3] = { r[2][1] - r[1][2], r[0][2] - r[2][0], r[1][0] - r[0][1] };
    if (th < 1e-4) { /* w = vee(R - R^T) / 2 (1 + th^2/6) */
        for (int i = 0; i < 3; i++) w[i] = v[i] / 2 * (1 + th * th / 6);
        return;
    }
    if (M_PI - th > 1e-3) {
        double f = th / (2 * sin(th));
        for (int i = 0; i < 3; i++) w[i] = v[i] * f;
        return;
    }
    /* near pi v vanishes: the axis from the symmetric part, (R + R^T)/2 = cos th I + (1 - cos th) a a^T,
     * its largest diagonal term's column; v gives the sign */
    int k = r[0][0] >= r[1][1] && r[0][0] >= r[2][2] ? 0 : r[1][1] >= r[2][2] ? 1 : 2;
    double a[3], ak = sqrt((r[k][k] - c) / (1 - c));
    for (int i = 0; i < 3; i++) a[i] = i == k ? ak : (r[i][k] + r[k][i]) / 2 / ((1 - c) * ak);
    double s = a[0] * v[0] + a[1] * v[1] + a[2] * v[2] < 0 ? -1 : 1;
    for (int i = 0; i < 3; i++) w[i] = s * th * a[i];
}

void so3_mul(const double a[3][3], const double b[3][3], double out[3][3])
{
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) out[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
}

void so3_between(const double a[3][3], const double b[3][3], double out[3][3])
{
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) out[i][j] = a[0][i] * b[0][j] + a[1][i] * b[1][j] + a[2][i] * b[2][j];
}

double so3_angle_between(const double a[3][3], const double b[3][3])
{
    double tr = 0;
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++) tr += a[k][i] * b[k][i];
    double c = (tr - 1) / 2;
    return acos(c > 1 ? 1 : c < -1 ? -1 : c);
}
