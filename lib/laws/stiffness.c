#include "laws/stiffness.h"
#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>
#include "laws/law.h"

static const config_field_t fields[] = {
    { "law.stiffness.k1", CONFIG_DOUBLE, offsetof(stiffness_params_t, stiffness[0]), 0, 1, 1e6, "500" },
    { "law.stiffness.k2", CONFIG_DOUBLE, offsetof(stiffness_params_t, stiffness[1]), 0, 1, 1e6, "500" },
    { "law.stiffness.damping", CONFIG_DOUBLE, offsetof(stiffness_params_t, damping), 0, 0.05, 5, "0.7" },
    { "law.stiffness.gamma0", CONFIG_DOUBLE, offsetof(stiffness_params_t, posture[0]), 0, -10, 10, NULL },
    { "law.stiffness.delta0", CONFIG_DOUBLE, offsetof(stiffness_params_t, posture[1]), 0, -10, 10, NULL },
};

const config_field_t *stiffness_config_fields(size_t *n)
{
    *n = sizeof fields / sizeof fields[0];
    return fields;
}

int stiffness_init(stiffness_t *law, const stiffness_params_t *p, const exo2_params_t *model, char err[ERR_LEN])
{
    memset(law, 0, sizeof *law);
    law->model = model;
    law->p = *p;
    law->q0[0] = p->posture[0];
    law->q0[1] = p->posture[1];
    law->f0[0] = model->operating_force[0];
    law->f0[1] = model->operating_force[1];
    exo2_linear_t lin;
    exo2_linearise(model, law->q0, law->f0, &lin);
    for (int i = 0; i < 2; i++) {
        double h = fabs(lin.ht[i][1]); /* the Z_F column */
        if (h < 1e-9) {
            snprintf(err, ERR_LEN,
                     "stiffness: Z_F does not move joint %d at the operating point: no stiffness to design", i + 1);
            return -1;
        }
        law->omega[i] = sqrt(p->stiffness[i] * h);
        law->u0[i] = lin.u0[i];
        for (int j = 0; j < 2; j++) {
            law->kp[i][j] = lin.at[i][j] + (i == j ? law->omega[i] * law->omega[i] : 0);
            law->kv[i][j] = i == j ? 2 * p->damping * law->omega[i] : 0;
        }
    }
    return 0;
}

void stiffness_step(stiffness_t *law, int64_t dt_us, const double q[2], const double qd[2], const double q_ref[2],
                    const double qd_ref[2], double torque[2])
{
    double u[2], a[2][2], b[2], c[2];
    for (int i = 0; i < 2; i++)
        u[i] = law->u0[i] + law->kp[i][0] * (q_ref[0] - q[0]) + law->kp[i][1] * (q_ref[1] - q[1]) +
               law->kv[i][0] * (qd_ref[0] - qd[0]) + law->kv[i][1] * (qd_ref[1] - qd[1]);
    exo2_mass_matrix(law->model, q, a);
    exo2_coriolis(law->model, q, qd, b);
    exo2_gravity(law->model, q, c);
    double dt = (double)dt_us * 1e-6;
    bool above = false;
    for (int i = 0; i < 2; i++) {
        double t = b[i] + c[i] + a[i][0] * u[0] + a[i][1] * u[1];
        torque[i] = exo2_clamp_torque(law->model, t);
        if (fabs(torque[i]) > law->peak_torque) law->peak_torque = fabs(torque[i]);
        above |= fabs(torque[i]) > law->model->continuous_torque;
    }
    if (above) law->time_above_s += dt;
}

/* ---- the controller's view (law.h) ------------------------------------------------------------ */

static int stiffness_law_init(law_t *law, const rig_config_t *cfg, char err[ERR_LEN])
{
    size_t n;
    const config_field_t *fields = stiffness_config_fields(&n);
    stiffness_params_t p = { 0 };
    if (config_load_section(&cfg->doc, law->ops->sections, &p, fields, n, err)) return -1;
    if (stiffness_init(law->state, &p, &cfg->model.p.exo2, err)) return err_wrap(err, "%s", cfg->doc.path);
    return 0;
}

static int stiffness_law_step(law_t *law, int64_t dt_us, const msg_state_t *s, const double *q_ref,
                              const double *qd_ref, const double *qdd_ref, double *u)
{
    double qd[2] = { isfinite(qd_ref[0]) ? qd_ref[0] : 0, isfinite(qd_ref[1]) ? qd_ref[1] : 0 };
    stiffness_step(law->state, dt_us, s->position, s->velocity, q_ref, qd, u);
    return 0;
}

static void stiffness_law_status(const law_t *law, double *value)
{
    const stiffness_t *st = law->state;
    double v[4] = { st->time_above_s, st->peak_torque, st->omega[0], st->omega[1] };
    memcpy(value, v, sizeof v);
}

static const char *const stiffness_values[] = { "time_above_continuous_s", "peak_torque", "omega_gamma",
                                                "omega_delta" };
const law_ops_t stiffness_law_ops = {
    .name = "stiffness",
    .model = "exo2",
    .sections = "law.stiffness",
    .state_size = sizeof(stiffness_t),
    .num_values = 4,
    .value_name = stiffness_values,
    .init = stiffness_law_init,
    .step = stiffness_law_step,
    .status = stiffness_law_status,
};
