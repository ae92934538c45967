/* measure.h - what a model's outputs look like on the bus: the measured part of RIG_STATE
 * (joints, strain, forces, aux) from model_output(), for the plant and for anything that runs a
 * law on a model without the bus (tests, the law bench). */
#ifndef HILRIG_MEASURE_H
#define HILRIG_MEASURE_H

#include "sim/model.h"
#include "core/msg.h"

/* Fills S's joints (nq), applied inputs U (nu; NaN for passive joints, which come last), and
 * the sensor arrays from the model at state X with inputs U and forces F. */
void measure_state(msg_state_t *s, const model_t *m, const double *x, const double *u, const double *f);

#endif
