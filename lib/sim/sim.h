/* sim.h - a plant model (model.h) integrated with SUNDIALS CVODE: BDF, dense Newton with the
 * model's analytic Jacobian (or CVODE's difference quotients without one), root finding on the
 * model's event functions. Inputs are held constant between calls (zero-order hold) and the
 * integrator restarts where they change or an event fires, since the right-hand side is
 * discontinuous there. Allocates at create only. */
#ifndef HILRIG_SIM_H
#define HILRIG_SIM_H

#include "sim/model.h"
#include "core/err.h"

typedef struct sim sim_t;

/* NULL with a message naming the SUNDIALS call that failed. */
sim_t *sim_create(model_t *model, const double *x0, double rtol, double atol, char err[ERR_LEN]);
void sim_destroy(sim_t *sim);
/* Holds actuator inputs U and external forces F (may be NULL when the model has none) from the
 * current time to T_END (seconds). Returns 0, or -1 with the CVODE error. */
int sim_advance(sim_t *sim, double t_end, const double *u, const double *f, char err[ERR_LEN]);
double sim_time(const sim_t *sim);
const double *sim_state(const sim_t *sim);
long sim_steps(const sim_t *sim);     /* internal CVODE steps taken */
long sim_rhs_evals(const sim_t *sim); /* right-hand-side evaluations (bench) */
long sim_events(const sim_t *sim);    /* event-function zero crossings handled */

#endif
