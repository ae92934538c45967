#include "sim/probe_geometry.h"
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
    rx(alpha, t);
    mul(r, t, r);
    rz(q[1], t);
    mul(r, t, r);
    rx(alpha, t);
    mul(r, t, r);
    rz(q[2], t);
    mul(r, t, r);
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
    } else { /* R = Rz(psi + phi) (theta = 0) or Rz(psi) Rx(pi) Rz(phi) */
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

void probe_rotation_of_euler(probe_euler_t e, double r[3][3])
{
    double t[3][3];
    rz(e.psi, r);
    rx(e.theta, t);
    mul(r, t, r);
    rz(e.phi, t);
    mul(r, t, r);
}

static double wrap_near(double a, double ref) /* a + 2 pi k nearest ref */
{
    return a + 2 * M_PI * round((ref - a) / (2 * M_PI));
}

static double clampd(double v, double lo, double hi) { return v < lo ? lo : v > hi ? hi : v; }

/* theta1 and theta3 for a given theta2 (the probe axis fixes theta1, the rest theta3). */
static void solve_13(double alpha, const double r[3][3], double q2, const double q_now[3], double q[3])
{
    double a[3][3], t[3][3];
    /* w = Rx(alpha) Rz(q2) Rx(alpha) e_z: the probe axis before the turn theta1 */
    rx(alpha, a);
    rz(q2, t);
    mul(a, t, a);
    rx(alpha, t);
    mul(a, t, a);
    double wx = a[0][2], wy = a[1][2], zx = r[0][2], zy = r[1][2];
    if (hypot(wx, wy) < 1e-9 || hypot(zx, zy) < 1e-12) q[0] = q_now[0]; /* singular: keep theta1 */
    else q[0] = atan2(zy, zx) - atan2(wy, wx);
    q[0] = wrap_near(q[0], q_now[0]);
    q[1] = q2;
    /* Rz(theta3) = (Rz(theta1) Rx Rz(theta2) Rx)^T R */
    double b[3][3];
    rz(q[0], b);
    mul(b, a, b);
    double c00 = 0, c10 = 0;
    for (int k = 0; k < 3; k++) {
        c00 += b[k][0] * r[k][0];
        c10 += b[k][1] * r[k][0];
    }
    q[2] = wrap_near(atan2(c10, c00), q_now[2]);
}

static double rotation_error(double alpha, const double q[3], const double r[3][3])
{
    double m[3][3], e = 0;
    probe_rotation(alpha, q, m);
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++) e = fmax(e, fabs(m[i][k] - r[i][k]));
    return e;
}

int probe_inverse(const probe_stops_t *stops, double alpha, const double r[3][3], const double q_now[3], double q[3])
{
    /* cos theta = cos^2 alpha - sin^2 alpha cos theta2 (seed Q12) */
    double ca = cos(alpha), sa = sin(alpha);
    double c2 = (ca * ca - fmax(-1.0, fmin(1.0, r[2][2]))) / (sa * sa);
    bool projected = c2 > 1 || c2 < -1;
    double base = acos(clampd(c2, -1, 1));       /* aspect A: theta2 in [0, pi] */
    double cand2[2] = { base, 2 * M_PI - base }; /* aspect B: theta2 in [pi, 2 pi] */
    double best[3] = { 0 }, best_cost = INFINITY;
    for (int k = 0; k < 2; k++) {
        double q2 = clampd(cand2[k], stops->q2_min, stops->q2_max);
        double c[3];
        solve_13(alpha, r, q2, q_now, c);
        bool out1 = c[0] < stops->q1_min || c[0] > stops->q1_max;
        if (out1) { /* the other turn of theta1 may be inside */
            double alt = c[0] - 2 * M_PI * (c[0] > stops->q1_max ? 1 : -1);
            if (alt >= stops->q1_min && alt <= stops->q1_max) c[0] = alt, out1 = false;
        }
        if (out1) c[0] = clampd(c[0], stops->q1_min, stops->q1_max);
        if (out1 || q2 != cand2[k]) { /* re-solve theta3 for the joints held at a stop */
            double keep[3] = { c[0], q2, q_now[2] };
            double m[3][3], t[3][3];
            rz(c[0], m);
            rx(alpha, t);
            mul(m, t, m);
            rz(q2, t);
            mul(m, t, m);
            rx(alpha, t);
            mul(m, t, m);
            double c00 = 0, c10 = 0;
            for (int i = 0; i < 3; i++) {
                c00 += m[i][0] * r[i][0];
                c10 += m[i][1] * r[i][0];
            }
            keep[2] = wrap_near(atan2(c10, c00), q_now[2]);
            memcpy(c, keep, sizeof keep);
        }
        /* prefer an exact solution, then the nearest to where the arm is */
        double miss = rotation_error(alpha, c, r) > 1e-9 ? 1e6 : 0;
        double cost = miss + fabs(c[0] - q_now[0]) + fabs(c[1] - q_now[1]) + fabs(c[2] - q_now[2]);
        if (cost < best_cost) {
            best_cost = cost;
            memcpy(best, c, sizeof best);
        }
    }
    memcpy(q, best, sizeof best);
    return projected || rotation_error(alpha, q, r) > 1e-9;
}

int probe_euler_jacobian(double alpha, const double q[3], double j[3][3])
{
    /* joint axes in the base frame: e_z, Rz(q1) Rx(alpha) e_z, Rz(q1) Rx Rz(q2) Rx e_z */
    double m[3][3], t[3][3], axis[3][3];
    axis[0][0] = 0, axis[0][1] = 0, axis[0][2] = 1;
    rz(q[0], m);
    rx(alpha, t);
    mul(m, t, m);
    for (int i = 0; i < 3; i++) axis[1][i] = m[i][2];
    rz(q[1], t);
    mul(m, t, m);
    rx(alpha, t);
    mul(m, t, m);
    for (int i = 0; i < 3; i++) axis[2][i] = m[i][2];
    probe_euler_t e = probe_direct(alpha, q);
    double st = sin(e.theta);
    if (fabs(st) < 1e-9) return -1;
    /* omega = psi' e_z + theta' Rz(psi) e_x + phi' Rz(psi) Rx(theta) e_z; inverted:
     *   theta' = w . (cos psi, sin psi, 0)
     *   phi'   = w . (sin psi, -cos psi, 0) / sin theta   [(sin th sin psi, -sin th cos psi, cos th) is the probe axis]
     *   psi'   = w_z - phi' cos theta */
    double cp = cos(e.psi), sp = sin(e.psi), ct = cos(e.theta);
    for (int k = 0; k < 3; k++) {
        const double *w = axis[k];
        double thd = w[0] * cp + w[1] * sp;
        double phd = (w[0] * sp - w[1] * cp) / st;
        double psd = w[2] - phd * ct;
        j[0][k] = psd;
        j[1][k] = thd;
        j[2][k] = phd;
    }
    return 0;
}
