#include "sim/measure.h"
#include <math.h>
#include <string.h>

void measure_state(msg_state_t *s, const model_t *m, const double *x, const double *u, const double *f)
{
    model_output_t out;
    m->output(m, x, u, f, &out);
    s->num_joints = m->nq;
    for (int j = 0; j < m->nq; j++) {
        s->position[j] = out.position[j];
        s->velocity[j] = out.velocity[j];
        s->effort[j] = out.effort[j];
        s->current[j] = out.current[j];
        s->applied[j] = j < m->nu ? u[j] : NAN; /* actuated joints come first */
    }
    s->num_strain = out.num_strain;
    memcpy(s->strain, out.strain, sizeof(double) * (size_t)out.num_strain);
    s->num_force = out.num_force;
    memcpy(s->force, out.force, sizeof(double) * (size_t)out.num_force);
    s->num_aux = out.num_aux;
    memcpy(s->aux, out.aux, sizeof(double) * (size_t)out.num_aux);
}
