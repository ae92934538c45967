/* scenario.h - the time profiles that drive a simulated run: a CSV script (lib/core/script.h) whose
 * columns name the model's external forces and, for open-loop runs, its actuated joints (their
 * input in the model's actuation unit). Shared by the plant and the simulation bench. */
#ifndef HILRIG_SCENARIO_H
#define HILRIG_SCENARIO_H

#include <stdbool.h>
#include <stdint.h>
#include "sim/model.h"
#include "core/script.h"
#include "core/err.h"

typedef struct {
    script_t script;
    int force_column[MODEL_MAX_F]; /* model force -> script column, -1: none (0 N) */
    int input_column[MODEL_MAX_U]; /* actuator -> script column, -1: none (0) */
} scenario_t;

/* PATH "" gives an empty scenario (all zero). Joint columns are refused unless INPUTS.
 * Returns 0, or -1 with "FILE...: reason" in ERR. */
int scenario_load(scenario_t *s, const char *path, const model_t *m, bool inputs, char err[ERR_LEN]);
void scenario_free(scenario_t *s);
/* The profile's forces F[nf] and actuator inputs U[nu] at T_US. */
void scenario_at(const scenario_t *s, const model_t *m, int64_t t_us, double *u, double *f);

#endif
