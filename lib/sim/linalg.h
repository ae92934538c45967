/* linalg.h - the dense linear algebra the C code needs, done by Eigen behind a C interface.
 * Matrices are row-major double arrays. Returns 0, or -1 when the solver does not converge or
 * the matrix is singular. Allocates (not for the 1 kHz path). */
#ifndef HILRIG_LINALG_H
#define HILRIG_LINALG_H

#ifdef __cplusplus
extern "C" {
#endif

/* Eigenvalues of the n x n matrix A: real parts in RE[n], imaginary parts in IM[n]. */
int linalg_eigenvalues(int n, const double *a, double *re, double *im);
/* Least-squares solution of the m x n system A x = b (m >= n: exact when square). */
int linalg_solve(int m, int n, const double *a, const double *b, double *x);

#ifdef __cplusplus
}
#endif
#endif
