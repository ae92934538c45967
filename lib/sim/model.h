/* model.h - the plant models behind one interface. The plant integrates derivative() with
 * CVODE; the controller can evaluate the same functions (feed-forward, estimation); rig-modal
 * linearises them. A model is a caller-owned struct filled by its NAME_init(); its parameters
 * come from the rig file's `model:` section through the model's own config field table.
 *
 * Conventions: SI units; state x = (q, qdot, internal states...) in the order the model
 * documents; u = actuator inputs (one per actuated joint, in the model's actuation mode),
 * already saturated by saturate(); f = external force components, named in force_name
 * (RIG_FORCE carries them by name). Functions never allocate and never print. */
#ifndef HILRIG_MODEL_H
#define HILRIG_MODEL_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include "core/config.h"
#include "core/limits.h"
#include "core/msg.h"

#define MODEL_MAX_X 64                  /* states */
#define MODEL_MAX_Q LIMIT_JOINTS        /* joints reported in RIG_STATE */
#define MODEL_MAX_U LIMIT_JOINTS        /* actuator inputs */
#define MODEL_MAX_F LIMIT_FORCES        /* external force components */
#define MODEL_MAX_SENSORS LIMIT_SENSORS /* strain gauges, force sensors */
/* the plant copies a model's output into RIG_STATE, the controller a command into its inputs */
static_assert(MODEL_MAX_Q <= MSG_MAX_JOINTS, "a model's joints must fit RIG_STATE");
static_assert(MODEL_MAX_U <= MSG_MAX_JOINTS, "a model's actuator inputs must fit RIG_COMMAND");
static_assert(MODEL_MAX_SENSORS <= MSG_MAX_SENSORS, "a model's sensors must fit RIG_STATE");

typedef struct {
    double position[MODEL_MAX_Q], velocity[MODEL_MAX_Q];
    double effort[MODEL_MAX_Q];  /* actuator torque/force at the joint; NaN if not actuated */
    double current[MODEL_MAX_Q]; /* motor current; NaN where not modelled */
    int num_strain;
    double strain[MODEL_MAX_SENSORS]; /* surface strain at the configured gauges */
    int num_force;
    double force[MODEL_MAX_SENSORS]; /* measured forces (contact, human, ...) */
    int num_aux;
    double aux[MODEL_MAX_SENSORS]; /* other named outputs (tip deflection, ...): aux_name */
} model_output_t;

typedef struct model model_t;
struct model {
    const char *kind;   /* "dcaxis", "exo2", "flexarm", ... */
    int nx, nq, nu, nf; /* states, joints, actuator inputs, force inputs */
    const char *joint_name[MODEL_MAX_Q];
    const char *force_name[MODEL_MAX_F];
    const char *aux_name[MODEL_MAX_SENSORS];
    int8_t actuation;       /* rig_command_t MODE_* the actuators take */
    void *params;           /* the model's own parameter struct */
    double x0[MODEL_MAX_X]; /* initial state, from the parameters (init fills it) */

    /* dx = f(x, u, f) */
    void (*derivative)(const model_t *m, const double *x, const double *u, const double *f, double *dx);
    /* d(dx)/dx, row-major nx * nx; NULL: the integrator differences derivative() */
    void (*jacobian)(const model_t *m, const double *x, const double *u, const double *f, double *a);
    /* clamps the commanded inputs to what the actuators deliver; NULL: no limit */
    void (*saturate)(const model_t *m, const double *u_in, double *u_out);
    void (*output)(const model_t *m, const double *x, const double *u, const double *f, model_output_t *out);

    /* Discontinuities (end stops, contact): nroots functions g_i(x) whose zero crossings the
     * integrator locates exactly (CVODE root finding) and then calls on_root() so the model
     * can switch its regime (e.g. engage the stop spring) without chattering. */
    int nroots;
    void (*roots)(const model_t *m, const double *x, double *g);
    void (*on_root)(model_t *m, const double *x, const int *crossed);

    /* rig-modal: the model's own analysis as JSON members, each written as ,"name":value
     * (NULL: the generic linearisation is all there is). */
    void (*modal_json)(const model_t *m, FILE *out);
};

#endif
