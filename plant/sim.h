/* sim.h - a plant model integrated with SUNDIALS CVODE (BDF, dense Newton, analytic Jacobian),
 * its input held constant between calls (zero-order hold). The integrator is re-initialised
 * whenever the input changes, since the right-hand side is discontinuous there. */
#ifndef HILRIG_SIM_H
#define HILRIG_SIM_H

typedef struct {
    int   nx, nu;
    const void *params;
    void (*derivative)(const void *params, const double *x, const double *u, double *dx);
    void (*jacobian)(const void *params, const double *x, const double *u, double *a_rowmajor);
} sim_model_t;

typedef struct sim sim_t;

/* NULL with a message naming the SUNDIALS call that failed. */
sim_t *sim_create(const sim_model_t *model, const double *x0, double rtol, double atol,
                  char *err, int errlen);
void   sim_destroy(sim_t *sim);
/* Holds U from the current time to T_END (seconds). Returns 0, or -1 with the CVODE error. */
int    sim_advance(sim_t *sim, double t_end, const double *u, char *err, int errlen);
double sim_time(const sim_t *sim);
const double *sim_state(const sim_t *sim);
long   sim_steps(const sim_t *sim);       /* internal CVODE steps taken, for diagnostics */

#endif
