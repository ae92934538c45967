#include "laws/law.h"
#include <math.h>
#include <stdio.h>
#include <string.h>

static int need_model(const rig_config_t *cfg, const char *path, const char *law, const char *kind,
                      char err[ERR_LEN])
{
    if (!strcmp(cfg->model.model.kind, kind)) return 0;
    return err_set(err, "%s: controller.law = %s: needs rig.model = %s (it is %s)", path, law,
             kind, cfg->model.model.kind);
}

int law_init(law_t *law, const rig_config_t *cfg, const char *name, char err[ERR_LEN])
{
    const char *path = cfg->doc.path;
    memset(law, 0, sizeof *law);
    const model_t *m = &cfg->model.model;
    law->nq = m->nq;
    law->nu = m->nu;
    law->mode = m->actuation;
    if (!strcmp(name, "cascade")) {
        law->sections = "";   /* its gains live in controller.position/speed */
        if (!strcmp(cfg->controller.speed_loop, "drive")) {
            law->drive_speed_loop = true;
            law->mode = RIG_COMMAND_T_MODE_VELOCITY;
        } else if (strcmp(cfg->controller.speed_loop, "controller")) {
            return err_set(err, "%s: controller.speed_loop = %s: expected controller or drive", path,
                     cfg->controller.speed_loop);
        }
        law->kind = LAW_CASCADE;
        law->name = "cascade";
        for (int j = 0; j < m->nu; j++) {
            cascade_init(&law->u.axis[j], &cfg->controller.position, &cfg->controller.speed,
                         models_motor_ratio(&cfg->model, j));
            law->u.axis[j].acceleration_ff = cfg->controller.acceleration_ff;
        }
        return 0;
    }
    if (!strcmp(name, "stiffness")) {
        if (need_model(cfg, path, name, "exo2", err)) return -1;
        size_t n;
        const config_field_t *fields = stiffness_config_fields(&n);
        stiffness_params_t p = { 0 };
        law->sections = "law.stiffness";
        if (config_load_section(&cfg->doc, law->sections, &p, fields, n, err)) return -1;
        if (stiffness_init(&law->u.stiffness, &p, &cfg->model.p.exo2, err, ERR_LEN))
            return err_wrap(err, "%s", path);
        law->kind = LAW_STIFFNESS;
        law->name = "stiffness";
        law->num_values = 4;
        law->value_name[0] = "time_above_continuous_s";
        law->value_name[1] = "peak_torque";
        law->value_name[2] = "omega_gamma";
        law->value_name[3] = "omega_delta";
        return 0;
    }
    if (!strcmp(name, "alpha")) {
        if (need_model(cfg, path, name, "flexarm", err)) return -1;
        size_t n;
        const config_field_t *fields = alpha_config_fields(&n);
        alpha_params_t p = { 0 };
        law->sections = "law.alpha";
        if (config_load_section(&cfg->doc, law->sections, &p, fields, n, err)) return -1;
        if (alpha_init(&law->u.alpha, &p, &cfg->model.p.flexarm, err, ERR_LEN))
            return err_wrap(err, "%s", path);
        law->kind = LAW_ALPHA;
        law->name = "alpha";
        static const char *const names[] = { "alpha", "alpha_c", "q_alpha", "y_alpha", "tip_deflection",
                                             "tip_position", "fit_residual", "saturated" };
        law->num_values = 8;
        for (int i = 0; i < 8; i++) law->value_name[i] = names[i];
        return 0;
    }
    if (!strcmp(name, "comanip")) {   /* the RTTG feeding the rig's co-manipulation law */
        size_t n;
        int rc;
        law->sections = "law.rttg,law.comanip";
        if (!strcmp(m->kind, "twolink")) {
            comanip_twolink_params_t p = { 0 };   /* fields outside the table (speed_limit) stay 0 */
            const config_field_t *fields = comanip_twolink_config_fields(&n);
            if (config_load_section(&cfg->doc, law->sections, &p, fields, n, err)) return -1;
            rc = comanip_twolink_init(&law->u.twolink, &p, &cfg->model.p.twolink, err, ERR_LEN);
            law->kind = LAW_COMANIP_TWOLINK;
        } else if (!strcmp(m->kind, "penducobot")) {
            comanip_penducobot_params_t p = { 0 };
            const config_field_t *fields = comanip_penducobot_config_fields(&n);
            if (config_load_section(&cfg->doc, law->sections, &p, fields, n, err)) return -1;
            rc = comanip_penducobot_init(&law->u.penducobot, &p, &cfg->model.p.penducobot, err, ERR_LEN);
            law->kind = LAW_COMANIP_PENDUCOBOT;
        } else {
            return err_set(err, "%s: controller.law = comanip: needs rig.model = twolink or penducobot (it is %s)",
                     path, m->kind);
        }
        if (rc) 
            return err_wrap(err, "%s", path);
        law->name = "comanip";
        static const char *const names[] = { "phase", "speed", "rises", "falls", "saturated", "speed_violations" };
        law->num_values = 6;
        for (int i = 0; i < 6; i++) law->value_name[i] = names[i];
        return 0;
    }
    if (!strcmp(name, "probe")) {
        if (need_model(cfg, path, name, "probe", err)) return -1;
        size_t n;
        const config_field_t *fields = probe_law_config_fields(&n);
        probe_law_params_t p = { 0 };
        law->sections = "law.probe";
        if (config_load_section(&cfg->doc, law->sections, &p, fields, n, err)) return -1;
        if (probe_law_init(&law->u.probe, &p, &cfg->model.p.probe, &cfg->controller.position,
                           &cfg->controller.speed, err, ERR_LEN))
            return err_wrap(err, "%s", path);
        law->kind = LAW_PROBE;
        law->name = "probe";
        static const char *const names[] = { "engaged", "angle_deg", "stale", "projected" };
        law->num_values = 4;
        for (int i = 0; i < 4; i++) law->value_name[i] = names[i];
        return 0;
    }
    return err_set(err, "%s: controller.law = %s: unknown law (known: cascade stiffness alpha comanip probe)", path, name);
}

void law_enable(law_t *law, const msg_state_t *s, double *hold)
{
    for (int j = 0; j < law->nq; j++) hold[j] = s->position[j];
    if (law->kind == LAW_CASCADE)
        for (int j = 0; j < law->nu; j++) cascade_enable(&law->u.axis[j], s->position[j], s->velocity[j]);
    if (law->kind == LAW_ALPHA) {
        /* hold q_alpha, not theta: holding theta would step by alpha v(L)/L at enable */
        alpha_enable(&law->u.alpha, s->position[0], s->velocity[0], s->strain, s->num_strain, NAN, 0);
        hold[0] = law->u.alpha.status.q_alpha;
    }
    if (law->kind == LAW_PROBE) probe_law_enable(&law->u.probe, s);
    if (law->kind == LAW_COMANIP_TWOLINK) comanip_twolink_reset(&law->u.twolink, s->position);
    if (law->kind == LAW_COMANIP_PENDUCOBOT) {   /* the pendulum's reference: hanging, on its nearest turn */
        double a = s->position[1];
        comanip_penducobot_reset(&law->u.penducobot, s->position[0],
                                 3 * M_PI / 2 + 2 * M_PI * round((a - 3 * M_PI / 2) / (2 * M_PI)));
    }
    /* the stiffness law has no internal state: its first step is bumpless by construction */
}

/* The RTTG's view, for RIG_STATUS. */
static void rttg_values(law_t *law, const rttg_t *r, long saturated)
{
    double v[6] = { (double)r->out.phase, r->out.speed, (double)r->rises, (double)r->falls, (double)saturated,
                    (double)r->violations };
    memcpy(law->value, v, sizeof v);
}

int law_step(law_t *law, int64_t dt_us, const msg_state_t *s, const double *q_ref,
             const double *qd_ref, const double *qdd_ref, double *u)
{
    switch (law->kind) {
    case LAW_CASCADE:
        for (int j = 0; j < law->nu; j++)
            u[j] = law->drive_speed_loop
                 ? cascade_speed_reference(&law->u.axis[j], dt_us, q_ref[j], qd_ref[j], s->position[j])
                 : cascade_step_ff(&law->u.axis[j], dt_us, q_ref[j], qd_ref[j], qdd_ref[j], s->position[j],
                                   s->velocity[j]);
        break;
    case LAW_STIFFNESS: {
        stiffness_t *st = &law->u.stiffness;
        double qd[2] = { isfinite(qd_ref[0]) ? qd_ref[0] : 0, isfinite(qd_ref[1]) ? qd_ref[1] : 0 };
        stiffness_step(st, dt_us, s->position, s->velocity, q_ref, qd, u);
        law->value[0] = st->time_above_s;
        law->value[1] = st->peak_torque;
        law->value[2] = st->omega[0];
        law->value[3] = st->omega[1];
        break;
    }
    case LAW_ALPHA: {
        alpha_t *a = &law->u.alpha;
        if (alpha_step(a, dt_us, s->position[0], s->velocity[0], s->strain, s->num_strain, q_ref[0], &u[0]))
            return -1;
        const alpha_status_t *st = &a->status;
        double v[8] = { st->alpha, st->alpha_c, st->q_alpha, st->y_alpha, st->tip_deflection,
                        st->tip_position, st->fit_residual, (double)st->saturated };
        memcpy(law->value, v, sizeof v);
        break;
    }
    case LAW_PROBE: {
        probe_law_t *p = &law->u.probe;
        probe_law_step(p, dt_us, s, law->probe_target, u);
        double v[4] = { p->engaged, p->angle * 180 / M_PI, p->stale, p->projected };
        memcpy(law->value, v, sizeof v);
        break;
    }
    case LAW_COMANIP_TWOLINK: {
        comanip_twolink_t *c = &law->u.twolink;
        double f[2];   /* the sensor turns with the last link: the law wants the base frame */
        twolink_force_from_sensor(s->position, s->force, f);
        int rc = comanip_twolink_step(c, dt_us, s->position, s->velocity, f, u);
        rttg_values(law, &c->rttg, c->saturated);
        if (rc) return -1;
        break;
    }
    case LAW_COMANIP_PENDUCOBOT: {
        comanip_penducobot_t *c = &law->u.penducobot;
        double f[2];
        penducobot_force_from_sensor(s->position, s->force, f);
        int rc = comanip_penducobot_step(c, dt_us, s->position, s->velocity, f, &u[0]);
        rttg_values(law, &c->rttg, c->saturated);
        if (rc) return -1;
        break;
    }
    }
    return 0;
}

int law_check_sections(const law_t *laws, int num_laws, const config_doc_t *doc, char err[ERR_LEN])
{
    /* every law.* key must belong to a law in use: a typo'd subsection would be ignored otherwise */
    char scope[512] = RIG_CONFIG_SECTIONS ",model";
    for (int i = 0; i < num_laws; i++)
        if (laws[i].sections[0]) snprintf(scope + strlen(scope), sizeof scope - strlen(scope), ",%s", laws[i].sections);
    return config_load_except(doc, scope, NULL, NULL, 0, err);
}
