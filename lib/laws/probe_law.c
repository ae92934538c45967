#include "laws/probe_law.h"
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>
#include "core/limits.h"
#include "laws/law.h"
#include "sim/so3.h"

#define OFF(m) offsetof(probe_law_params_t, m)
#define STR_(x) #x
#define STR(x) STR_(x)
static const config_field_t fields[] = {
    { "law.probe.engage_angle", CONFIG_DOUBLE, OFF(engage_angle), 0, 0, M_PI, "0.08726646259971647" }, /* 5 deg */
    { "law.probe.stream_timeout_us", CONFIG_INT, OFF(stream_timeout_us), 0, 1000, 10000000,
      STR(PROBE_STREAM_TIMEOUT_US) },
    { "law.probe.max_speed", CONFIG_DOUBLE, OFF(max_speed), 0, 1e-3, 100, "2.0" },
    { "law.probe.max_acceleration", CONFIG_DOUBLE, OFF(max_acceleration), 0, 1e-3, 1e4, "20.0" },
    { "law.probe.force_gain", CONFIG_DOUBLE, OFF(force_gain), 0, 0, 1, "0.002" },
    { "law.probe.max_travel_speed", CONFIG_DOUBLE, OFF(max_travel_speed), 0, 1e-4, 1, "0.02" },
    /* 0: the samples sent ahead (teleop.lead_us) carry the interpolation; a live expert on a
     * slow link wants its delay plus jitter here (docs/teleop.md) */
    { "law.probe.playout_us", CONFIG_INT, OFF(playout_us), 0, 0, 1000000, "0" },
};

const config_field_t *probe_law_config_fields(size_t *n)
{
    *n = sizeof fields / sizeof fields[0];
    return fields;
}

int probe_law_init(probe_law_t *law, const probe_law_params_t *p, const probe_params_t *model,
                   const pid_gains_t *position, const pid_gains_t *speed, char err[ERR_LEN])
{
    memset(law, 0, sizeof *law);
    law->p = *p;
    law->model = model;
    law->stops = (probe_stops_t){ model->stop_min[0], model->stop_max[0], model->stop_min[1], model->stop_max[1] };
    for (int a = 0; a < PROBE_AXES; a++) cascade_init(&law->axis[a], position, speed, probe_ratio(model, a));
    probe_stream_init(&law->stream, p->stream_timeout_us);
    return 0;
}

void probe_law_enable(probe_law_t *law, const msg_state_t *s)
{
    for (int a = 0; a < PROBE_AXES; a++) {
        cascade_enable(&law->axis[a], s->position[a], s->velocity[a]);
        law->set[a] = s->position[a];
        law->rate[a] = 0;
    }
    law->engaged = false;
}

static double clampd(double v, double lo, double hi) { return v < lo ? lo : v > hi ? hi : v; }

/* Moves set-point A towards GOAL, which moves at GOAL_RATE, within the speed and acceleration
 * limits; a goal at rest (GOAL_RATE 0) is approached as before: at most at the speed from which
 * the acceleration limit stops it there. Once on the goal it tracks it. */
static void limit_towards(probe_law_t *law, int a, double goal, double goal_rate, double dt)
{
    double e = goal - law->set[a], amax = law->p.max_acceleration;
    /* brake in time relative to the moving goal: |v - goal_rate| <= sqrt(2 amax |e|) */
    double brake = sqrt(2 * amax * fabs(e));
    double v = clampd(e / dt, goal_rate - brake, goal_rate + brake);
    v = clampd(v, -law->p.max_speed, law->p.max_speed);
    v = clampd(v, law->rate[a] - amax * dt, law->rate[a] + amax * dt);
    law->rate[a] = v;
    law->set[a] += v * dt;
}

void probe_law_step(probe_law_t *law, int64_t dt_us, const msg_state_t *s, const probe_target_in_t *target,
                    const probe_target_in_t *ahead, int n_ahead, double *u)
{
    double dt = (double)dt_us * 1e-6, alpha = law->model->alpha;
    double actual[3][3], wanted[3][3];
    probe_rotation(alpha, s->position, actual);
    int64_t t_follow = s->utime - law->p.playout_us;
    if (target) probe_stream_offer(&law->stream, target, 1, t_follow);
    probe_stream_offer(&law->stream, ahead, n_ahead, t_follow);
    /* the age without overflow, whatever the times (issue 12, D9: a forged utime at the limits) */
    law->stale = !target || limit_ahead_by_more(s->utime, target->utime, law->p.stream_timeout_us);
    law->followed = target ? probe_stream_at(&law->stream, t_follow, wanted) : PROBE_STREAM_NONE;
    if (target) law->angle = so3_angle(wanted, actual);
    /* engaging needs agreement; a stale stream only holds, so that when it comes back the arm
     * resumes (through the rate limiter: no jump) instead of waiting for the expert to meet it */
    if (!target || !target->engage) law->engaged = false;
    else if (!law->engaged && !law->stale && law->angle < law->p.engage_angle) law->engaged = true;
    bool follow = law->engaged && !law->stale;

    double goal[3] = { law->set[0], law->set[1], law->set[2] }, goal_rate[3] = { 0, 0, 0 }; /* hold */
    if (follow) {
        law->projected = probe_inverse(&law->stops, alpha, wanted, law->set, goal) != 0;
        double later[3][3], goal_later[3];
        probe_stream_at(&law->stream, t_follow + dt_us, later);
        probe_inverse(&law->stops, alpha, later, goal, goal_later);
        for (int a = 0; a < 3; a++) goal_rate[a] = (goal_later[a] - goal[a]) / dt;
    }
    double rate_before[3] = { law->rate[0], law->rate[1], law->rate[2] };
    for (int a = 0; a < 3; a++) limit_towards(law, a, goal[a], goal_rate[a], dt);
    /* T: admittance on the contact force while engaged, else hold */
    double vt = follow ? clampd(law->p.force_gain * (target->contact_force - s->force[0]), -law->p.max_travel_speed,
                                law->p.max_travel_speed)
                       : 0;
    law->rate[3] = vt;
    law->set[3] += vt * dt;
    /* the set-point moved at RATE over the tick just ended: its speed now is half a tick of its
     * acceleration further */
    for (int a = 0; a < 3; a++) {
        double ff = law->rate[a] + (law->rate[a] - rate_before[a]) / 2;
        u[a] = cascade_step(&law->axis[a], dt_us, law->set[a], ff, s->position[a], s->velocity[a]);
    }
    u[3] = cascade_step(&law->axis[3], dt_us, law->set[3], law->rate[3], s->position[3], s->velocity[3]);
}

/* ---- the controller's view (law.h) ------------------------------------------------------------ */

static int probe_law_ops_init(law_t *law, const rig_config_t *cfg, char err[ERR_LEN])
{
    size_t n;
    const config_field_t *fields = probe_law_config_fields(&n);
    probe_law_params_t p = { 0 };
    if (config_load_section(&cfg->doc, law->ops->sections, &p, fields, n, err)) return -1;
    probe_law_t *pl = law->state;
    if (probe_law_init(pl, &p, &cfg->model.p.probe, &cfg->controller.position, &cfg->controller.speed, err))
        return err_wrap(err, "%s", cfg->doc.path);
    law->probe_stream_timeout_us = pl->p.stream_timeout_us;
    return 0;
}

static void probe_law_ops_enable(law_t *law, const msg_state_t *s, double *hold) { probe_law_enable(law->state, s); }

static int probe_law_ops_step(law_t *law, int64_t dt_us, const msg_state_t *s, const double *q_ref,
                              const double *qd_ref, const double *qdd_ref, double *u)
{
    probe_law_step(law->state, dt_us, s, law->probe_target, law->probe_ahead, law->probe_ahead_count, u);
    return 0;
}

static void probe_law_ops_status(const law_t *law, double *value)
{
    const probe_law_t *p = law->state;
    double v[4] = { p->engaged, p->angle * 180 / M_PI, p->stale, p->projected };
    memcpy(value, v, sizeof v);
}

static const char *const probe_values[] = { "engaged", "angle_deg", "stale", "projected" };
const law_ops_t probe_law_ops = {
    .name = "probe",
    .model = "probe",
    .sections = "law.probe",
    .state_size = sizeof(probe_law_t),
    .num_values = 4,
    .value_name = probe_values,
    .init = probe_law_ops_init,
    .enable = probe_law_ops_enable,
    .step = probe_law_ops_step,
    .status = probe_law_ops_status,
};
