/* probe_geometry.h - the tele-echography probe holder's spherical wrist (seed DS03, digest
 * docs/sources.md, probe): axis 2 tilted by alpha from axis 1, axis 3 by alpha from axis 2,
 *   R_S = Rz(theta1) Rx(alpha) Rz(theta2) Rx(alpha) Rz(theta3),
 * and the probe orientation as ZXZ Euler angles, R_S = Rz(psi) Rx(theta) Rz(phi). Angles in rad. */
#ifndef HILRIG_PROBE_GEOMETRY_H
#define HILRIG_PROBE_GEOMETRY_H

#include <stdbool.h>

typedef struct {
    double psi, theta, phi;
} probe_euler_t;

/* R_S, row-major, from the joint angles q[3]. */
void probe_rotation(double alpha, const double q[3], double r[3][3]);
/* The probe axis z_S = R_S e_z. */
void probe_axis(double alpha, const double q[3], double z[3]);
/* ZXZ angles of a rotation, theta in [0, pi]. At theta = 0 (the folded-arm singularity) only
 * psi + phi is defined: psi is then set to SINGULAR_PSI and phi carries the rest. */
probe_euler_t probe_euler_zxz(const double r[3][3]);
#define PROBE_SINGULAR_PSI 1.5707963267948966 /* the seed's curves show psi = phi = 90 deg there */
/* The direct geometric model: joint angles -> probe orientation. */
probe_euler_t probe_direct(double alpha, const double q[3]);
/* Rz(psi) Rx(theta) Rz(phi). */
void probe_rotation_of_euler(probe_euler_t e, double r[3][3]);

/* Joint stops: theta1 in [q1_min, q1_max], theta2 in [q2_min, q2_max] (theta2 measured from the
 * stretched arm, in (0, 2 pi): the seed's [20, 340] deg); theta3 turns freely. */
typedef struct {
    double q1_min, q1_max, q2_min, q2_max;
} probe_stops_t;

/* The inverse geometric model: joint angles Q (inside the stops) giving the probe rotation R.
 * Of the solutions (two aspects, theta2 below or above pi, and the 2 pi turns of theta1 and
 * theta3) it returns the one nearest Q_NOW, so a continuous orientation path gives continuous
 * joints, across the aspect boundary too. At the folded-arm singularity (theta = 0) only
 * theta1 + theta3 is defined: theta1 stays at Q_NOW's. A rotation the stops cannot reach is
 * projected to the nearest reachable one (theta2 or theta1 held at its stop) and the call
 * returns 1; 0 when R is reached exactly. */
int probe_inverse(const probe_stops_t *stops, double alpha, const double r[3][3], const double q_now[3], double q[3]);
/* The analytic Jacobian d(psi, theta, phi)/d(theta1, theta2, theta3), row-major; singular at
 * theta = 0 (where psi and phi are not separately defined). Returns -1 there (|sin theta| < 1e-9). */
int probe_euler_jacobian(double alpha, const double q[3], double j[3][3]);

#endif
