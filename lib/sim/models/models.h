/* models.h - every plant model by name: the rig file says `rig.model: KIND`, and this loads the
 * `model:` section into that model's parameters and initialises it. */
#ifndef HILRIG_MODELS_H
#define HILRIG_MODELS_H

#include "core/config.h"
#include "sim/models/dcaxis.h"
#include "sim/models/exo2.h"
#include "sim/models/flexarm.h"
#include "sim/model.h"
#include "sim/models/penducobot.h"
#include "sim/models/probe.h"
#include "sim/models/twolink.h"

typedef struct {
    model_t model;
    union {
        dcaxis_params_t dcaxis;
        probe_params_t probe;
        exo2_params_t exo2;
        twolink_params_t twolink;
        penducobot_params_t penducobot;
        flexarm_params_t flexarm;
    } p;
} rig_model_t;

/* Returns 0, or -1 with a one-line message (unknown kind: the known ones are listed). */
int models_load(rig_model_t *rm, const char *kind, const config_doc_t *doc, char err[ERR_LEN]);
/* Joint speed / motor speed of actuated joint J, for loops that close speed on the motor
 * shaft (the cascade); 1 where the model has no transmission (torque actuators). */
double models_motor_ratio(const rig_model_t *rm, int j);
/* Prints the model's parameters as "key = value" lines (--print-config). */
void models_print(FILE *out, const rig_model_t *rm);

#endif
