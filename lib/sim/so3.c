/* so3.c - exp and log of rotations. */
#include "sim/so3.h"

#include <math.h>

/* sin(angle) axis and cos(angle) of R. */
static void sine_cosine(const double r[3][3], double w[3], double *s, double *c)
{
    w[0] = (r[2][1] - r[1][2]) / 2, w[1] = (r[0][2] - r[2][0]) / 2, w[2] = (r[1][0] - r[0][1]) / 2;
    *s = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    *c = (r[0][0] + r[1][1] + r[2][2] - 1) / 2;
}

void so3_log(const double r[3][3], double v[3])
{
    double w[3], s, c;
    sine_cosine(r, w, &s, &c);
    double angle = atan2(s, c);
    if (c >= 0 || s > 1e-3) { /* w / s is the axis to eps / s */
        double f = s > 0 ? angle / s : 1;
        for (int i = 0; i < 3; i++) v[i] = f * w[i];
        return;
    }
    /* near pi, w vanishes: (R + R^T) / 2 - c I = (1 - c) n n^T; the largest diagonal gives n best,
     * and w = s n its sign */
    int m = 0;
    for (int i = 1; i < 3; i++)
        if (r[i][i] > r[m][m]) m = i;
    double n[3], nm = sqrt(fmax(r[m][m] - c, 0) / (1 - c));
    for (int i = 0; i < 3; i++) n[i] = i == m ? nm : (r[i][m] + r[m][i]) / 2 / ((1 - c) * nm);
    double dot = n[0] * w[0] + n[1] * w[1] + n[2] * w[2];
    for (int i = 0; i < 3; i++) v[i] = (dot < 0 ? -angle : angle) * n[i];
}

void so3_exp(const double v[3], double r[3][3])
{
    double a = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    /* R = I + sin(a)/a K + (1 - cos a)/a^2 K^2, the second as 2 sin^2(a/2)/a^2: no cancellation */
    double half = a / 2, sa = a > 0 ? sin(a) / a : 1, ca = a > 0 ? 0.5 * pow(sin(half) / half, 2) : 0.5;
    double k[3][3] = { { 0, -v[2], v[1] }, { v[2], 0, -v[0] }, { -v[1], v[0], 0 } };
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double k2 = k[i][0] * k[0][j] + k[i][1] * k[1][j] + k[i][2] * k[2][j];
            r[i][j] = (i == j) + sa * k[i][j] + ca * k2;
        }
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

double so3_angle(const double a[3][3], const double b[3][3])
{
    double m[3][3], w[3], s, c;
    so3_between(a, b, m);
    sine_cosine(m, w, &s, &c);
    return atan2(s, c);
}
