#include "laws/cascade.h"
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <string.h>
#include "laws/law.h"

void cascade_init(cascade_t *c, const pid_gains_t *position, const pid_gains_t *speed, double ratio)
{
    pid_init(&c->position, position);
    pid_init(&c->speed, speed);
    c->ratio = ratio;
    c->speed_reference = 0;
}

void cascade_enable(cascade_t *c, double q, double qdot)
{
    pid_reset(&c->position, q, 0);
    pid_reset(&c->speed, qdot / c->ratio, 0);
    c->speed_reference = 0;
}

double cascade_speed_reference(cascade_t *c, int64_t dt_us, double q_ref, double qdot_ff, double q)
{
    double w_ref = pid_step(&c->position, dt_us, q_ref, q);
    if (isfinite(qdot_ff)) w_ref += qdot_ff;
    double limit = c->position.g.limit;
    w_ref = w_ref > limit ? limit : w_ref < -limit ? -limit : w_ref;
    c->speed_reference = w_ref;
    return w_ref;
}

double cascade_step(cascade_t *c, int64_t dt_us, double q_ref, double qdot_ff, double q, double qdot)
{
    return cascade_step_ff(c, dt_us, q_ref, qdot_ff, NAN, q, qdot);
}

double cascade_step_ff(cascade_t *c, int64_t dt_us, double q_ref, double qdot_ff, double qddot_ff, double q,
                       double qdot)
{
    double w_ref = cascade_speed_reference(c, dt_us, q_ref, qdot_ff, q);
    double u = pid_step(&c->speed, dt_us, w_ref / c->ratio, qdot / c->ratio);
    if (c->acceleration_ff != 0 && isfinite(qddot_ff)) { /* the torque the motion needs, ahead */
        double limit = c->speed.g.limit;
        u += c->acceleration_ff * qddot_ff / c->ratio;
        u = u > limit ? limit : u < -limit ? -limit : u;
    }
    return u;
}

/* ---- the controller's cascade law (law.h): one cascade per actuated axis --------------------- */

typedef struct {
    bool drive_speed_loop; /* the drive closes speed, we send MODE_VELOCITY */
    cascade_t axis[MSG_MAX_JOINTS];
} cascade_law_t;

static int cascade_law_init(law_t *law, const rig_config_t *cfg, char err[ERR_LEN])
{
    cascade_law_t *c = law->state;
    if (!strcmp(cfg->controller.speed_loop, "drive")) {
        c->drive_speed_loop = true;
        law->mode = RIG_COMMAND_T_MODE_VELOCITY;
    } else if (strcmp(cfg->controller.speed_loop, "controller")) {
        return err_set(err, "%s: controller.speed_loop = %s: expected controller or drive", cfg->doc.path,
                       cfg->controller.speed_loop);
    }
    for (int j = 0; j < law->nu; j++) {
        cascade_init(&c->axis[j], &cfg->controller.position, &cfg->controller.speed,
                     models_motor_ratio(&cfg->model, j));
        c->axis[j].acceleration_ff = cfg->controller.acceleration_ff;
    }
    return 0;
}

static void cascade_law_enable(law_t *law, const msg_state_t *s, double *hold)
{
    cascade_law_t *c = law->state;
    for (int j = 0; j < law->nu; j++) cascade_enable(&c->axis[j], s->position[j], s->velocity[j]);
}

static int cascade_law_step(law_t *law, int64_t dt_us, const msg_state_t *s, const double *q_ref, const double *qd_ref,
                            const double *qdd_ref, double *u)
{
    cascade_law_t *c = law->state;
    for (int j = 0; j < law->nu; j++)
        u[j] = c->drive_speed_loop ? cascade_speed_reference(&c->axis[j], dt_us, q_ref[j], qd_ref[j], s->position[j])
                                   : cascade_step_ff(&c->axis[j], dt_us, q_ref[j], qd_ref[j], qdd_ref[j],
                                                     s->position[j], s->velocity[j]);
    return 0;
}

const law_ops_t cascade_law_ops = {
    .name = "cascade",
    .sections = "", /* its gains live in controller.position/speed */
    .state_size = sizeof(cascade_law_t),
    .init = cascade_law_init,
    .enable = cascade_law_enable,
    .step = cascade_law_step,
};
