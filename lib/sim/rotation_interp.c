#include "sim/rotation_interp.h"
#include <math.h>
#include <string.h>
#include "sim/so3.h"


/* log(R_K^T R_J): knot J in the chart at knot K. */
static void chart(const rotation_knot_t *knots, size_t k, size_t j, double p[3])
{
    double m[3][3];
    so3_between(knots[k].r, knots[j].r, m);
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
