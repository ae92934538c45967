/* probe_geometry.h - the tele-echography probe holder's spherical wrist (seed DS03, digest
 * ../shared/reference/probe.md): axis 2 tilted by alpha from axis 1, axis 3 by alpha from axis 2,
 *   R_S = Rz(theta1) Rx(alpha) Rz(theta2) Rx(alpha) Rz(theta3),
 * and the probe orientation as ZXZ Euler angles, R_S = Rz(psi) Rx(theta) Rz(phi). Angles in rad. */
#ifndef HILRIG_PROBE_GEOMETRY_H
#define HILRIG_PROBE_GEOMETRY_H

typedef struct { double psi, theta, phi; } probe_euler_t;

/* R_S, row-major, from the joint angles q[3]. */
void probe_rotation(double alpha, const double q[3], double r[3][3]);
/* The probe axis z_S = R_S e_z. */
void probe_axis(double alpha, const double q[3], double z[3]);
/* ZXZ angles of a rotation, theta in [0, pi]. At theta = 0 (the folded-arm singularity) only
 * psi + phi is defined: psi is then set to SINGULAR_PSI and phi carries the rest. */
probe_euler_t probe_euler_zxz(const double r[3][3]);
#define PROBE_SINGULAR_PSI 1.5707963267948966   /* the seed's curves show psi = phi = 90 deg there */
/* The direct geometric model: joint angles -> probe orientation. */
probe_euler_t probe_direct(double alpha, const double q[3]);

#endif
