#include "sim/rotation_interp.h"
#include <math.h>
#include <string.h>

/* A^T B: the rotation from A to B in A's frame. */
static void relative(const double a[3][3], const double b[3][3], double out[3][3])
{
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) out[i][j] = a[0][i] * b[0][j] + a[1][i] * b[1][j] + a[2][i] * b[2][j];
}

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

double so3_angle(const double a[3][3], const double b[3][3])
{
    double m[3][3], w[3], s, c;
    relative(a, b, m);
    sine_cosine(m, w, &s, &c);
    return atan2(s, c);
}

/* log(R_K^T R_J): knot J in the chart at knot K. */
static void chart(const rotation_knot_t *knots, size_t k, size_t j, double p[3])
{
    double m[3][3];
    relative(knots[k].r, knots[j].r, m);
    so3_log(m, p);
}

void rotation_interp_at(const rotation_knot_t *knots, size_t n, size_t k, double t, rotation_interp_t kind,
                        double out[3][3])
{
    double t0 = knots[k].t, t1 = knots[k + 1].t, h = t1 - t0;
    if (!(h > 0)) {
        memcpy(out, knots[k].r, sizeof knots[k].r);
        return;
    }
    double u = fmin(fmax((t - t0) / h, 0), 1), p1[3], p[3];
    chart(knots, k, k + 1, p1);
    if (kind == ROTATION_SLERP) {
        for (int i = 0; i < 3; i++) p[i] = u * p1[i];
    } else {
        double m0[3], m1[3], prev[3], next[3];
        if (k > 0) chart(knots, k, k - 1, prev);
        if (k + 2 < n) chart(knots, k, k + 2, next);
        for (int i = 0; i < 3; i++) {
            m0[i] = k > 0 ? (p1[i] - prev[i]) / (t1 - knots[k - 1].t) : p1[i] / h;
            m1[i] = k + 2 < n ? next[i] / (knots[k + 2].t - t0) : p1[i] / h;
        }
        /* the Hermite basis: p(0) = 0, p(1) = p1, tangents h m0 and h m1 in u */
        double h10 = u * (u - 1) * (u - 1), h01 = u * u * (3 - 2 * u), h11 = u * u * (u - 1);
        for (int i = 0; i < 3; i++) p[i] = h10 * h * m0[i] + h01 * p1[i] + h11 * h * m1[i];
    }
    double e[3][3];
    so3_exp(p, e);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            out[i][j] = knots[k].r[i][0] * e[0][j] + knots[k].r[i][1] * e[1][j] + knots[k].r[i][2] * e[2][j];
}
