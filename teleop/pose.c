#include "pose.h"
#include <math.h>

static double wrap(double a) { return a - 2 * M_PI * ceil((a - M_PI) / (2 * M_PI)); } /* (-pi, pi] */

void pose_normalise(pose_t *p)
{
    /* theta is an angle (wrap it), and a negative one is the frame (psi + pi, -theta, phi + pi) */
    p->theta = wrap(p->theta);
    if (p->theta < 0) p->theta = -p->theta, p->psi += M_PI, p->phi += M_PI;
    p->psi = wrap(p->psi);
    p->phi = wrap(p->phi);
    p->force = fmin(fmax(p->force, 0), POSE_MAX_FORCE);
}

void pose_nudge(pose_t *p, double d_psi, double d_theta, double d_phi, double d_force)
{
    p->psi += d_psi, p->theta += d_theta, p->phi += d_phi, p->force += d_force;
    pose_normalise(p);
}
