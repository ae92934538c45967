/* so3.h - rotations as 3x3 row-major matrices and their log map: the rotation vector w (axis
 * times angle, |w| in [0, pi]) with R = exp([w]x). What an interpolation on SO(3) needs. */
#ifndef HILRIG_SO3_H
#define HILRIG_SO3_H

/* R = exp([w]x) (Rodrigues). */
void so3_exp(const double w[3], double r[3][3]);
/* The rotation vector of R, angle in [0, pi] (atan2 of its sine and cosine; near pi the axis
 * from R's symmetric part). */
void so3_log(const double r[3][3], double w[3]);
/* OUT = A B; OUT may not alias A or B. */
void so3_mul(const double a[3][3], const double b[3][3], double out[3][3]);
/* OUT = A^T B: B seen from A. */
void so3_between(const double a[3][3], const double b[3][3], double out[3][3]);
/* The angle of the rotation from A to B (of A^T B), rad in [0, pi]; accurate near 0 (atan2 of
 * the sine and the cosine, where acos of the trace would lose half the digits). */
double so3_angle(const double a[3][3], const double b[3][3]);

#endif
