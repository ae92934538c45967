/* arm2.h - what the two-joint arms (twolink, penducobot) share: their mass matrix has the form
 * [[a, k cos(q2 - q1)], [k cos(q2 - q1), b]], so both solve a 2x2 system and build the state
 * Jacobian of (q, qd) the same way. The 2x2 solve serves the exoskeleton (exo2.c) too. */
#ifndef HILRIG_ARM2_H
#define HILRIG_ARM2_H

/* X = A^-1 B (Cramer); X may be B. */
void arm2_solve(double a[2][2], const double b[2], double x[2]);

/* The 4x4 state Jacobian A (row-major) of qdd = M(q)^-1 r(q, qd): DR[col] holds d r / d x_col
 * without the inertia term, which this adds: dM/dq1 qdd = KS (qdd2, qdd1), dM/dq2 qdd = -that,
 * KS = k sin(q2 - q1). */
void arm2_state_jacobian(double mass[2][2], double ks, const double qdd[2], double dr[4][2], double a[16]);

#endif
