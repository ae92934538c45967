/* so3.h - rotations as 3x3 row-major matrices and their log map: the rotation vector w (axis
 * times angle, |w| in [0, pi]) with R = exp([w]x). What an interpolation on SO(3) needs. */
#ifndef HILRIG_SO3_H
#define HILRIG_SO3_H

/* R = exp([w]x) (Rodrigues). */
void so3_exp(const double w[3], double r[3][3]);
/* The rotation vector of R; accurate near 0 and near pi (where the axis is taken from R + I). */
void so3_log(const double r[3][3], double w[3]);
/* OUT = A B; OUT may not alias A or B. */
void so3_mul(const double a[3][3], const double b[3][3], double out[3][3]);
/* OUT = A^T B: B seen from A. */
void so3_between(const double a[3][3], const double b[3][3], double out[3][3]);
/* The angle of A^T B, in [0, pi]. */
double so3_angle_between(const double a[3][3], const double b[3][3]);

#endif
