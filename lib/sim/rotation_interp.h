/* rotation_interp.h - a rotation between timed samples of it (the expert's probe frame between
 * the stream's 100 Hz targets, for rig-scansummary), and the SO(3) logarithm and exponential it
 * is made of. Rotations are row-major 3 x 3; a rotation vector is axis * angle (rad).
 *
 * Between samples K and K+1 the interpolant lives in the chart at sample K: the neighbours are
 * taken relative to it, p_j = log(R_K^T R_j) (so p_K = 0), a curve p(t) is drawn through them,
 * and R(t) = R_K exp(p(t)).
 *   ROTATION_SLERP        p(t) = u p_{K+1}, u = (t - t_K) / (t_{K+1} - t_K): the geodesic at a
 *                         constant rate; its angular velocity jumps at every sample.
 *   ROTATION_CATMULL_ROM  the cubic Hermite from p_K = 0 to p_{K+1} with the Catmull-Rom tangents
 *                         (p_{K+1} - p_{K-1}) / (t_{K+1} - t_{K-1}) at K and (p_{K+2} - p_K) /
 *                         (t_{K+2} - t_K) at K+1 (the secant of the segment where a neighbour is
 *                         missing: the first and last). Through every sample; its angular velocity
 *                         is continuous at the samples but for the change of chart (a term of
 *                         second order in the rotation between two samples); exact for a
 *                         rotation about a fixed axis whose angle is a quadratic in time sampled
 *                         uniformly. */
#ifndef HILRIG_ROTATION_INTERP_H
#define HILRIG_ROTATION_INTERP_H

#include <stddef.h>
#include "sim/so3.h" /* the log and exp it is made of */

typedef enum { ROTATION_SLERP, ROTATION_CATMULL_ROM } rotation_interp_t;

typedef struct {
    double t;       /* s, increasing from one knot to the next */
    double r[3][3]; /* the rotation at t */
} rotation_knot_t;

/* The rotation at time T on segment K (knots K and K+1 of KNOTS[0..N-1], N >= 2, K <= N - 2),
 * T clamped to the segment. A segment of no length (t_{K+1} <= t_K) gives knot K's rotation. */
void rotation_interp_at(const rotation_knot_t *knots, size_t n, size_t k, double t, rotation_interp_t kind,
                        double out[3][3]);

#endif
