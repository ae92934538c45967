#include "laws/alpha.h"
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "laws/law.h"
#include "sim/linalg.h"

static const char *const FORM_NAME[] = { "passive", "pd" };
#define NUM_FORMS (int)(sizeof FORM_NAME / sizeof FORM_NAME[0])

/* Column-scaled condition number of [phi_i''(x_g)] above which the gauges are said not to
 * separate the modes: the fit would amplify a 1e-6 strain error into O(1) coordinates. */
#define ALPHA_MAX_GAUGE_CONDITION 1e6

/* --- configuration ------------------------------------------------------------------------------ */

#define OFF(member) offsetof(alpha_params_t, member)
#define NUM(key, member, lo, hi, dflt) CONFIG_FIELD_DOUBLE(alpha_params_t, key, member, lo, hi, dflt)
#define BIG 1e12
static const config_field_t fields[] = {
    NUM("law.alpha.alpha", alpha, 0, 1, NULL),
    { "law.alpha.form", CONFIG_STRING, OFF(form), sizeof(((alpha_params_t *)0)->form), 0, 0, "passive" },
    NUM("law.alpha.K", k, DBL_MIN, BIG, "10"),
    NUM("law.alpha.tau_f", tau_f, DBL_MIN, 1e3, "0.02"),
    NUM("law.alpha.kp", kp, 0, BIG, "0"),
    NUM("law.alpha.kd", kd, 0, BIG, "0"),
    NUM("law.alpha.margin", margin, 0, 1, "0.05"),
    { "law.alpha.force", CONFIG_BOOL, OFF(force), 0, 0, 0, "false" },
    NUM("law.alpha.rate_cutoff_hz", rate_cutoff_hz, DBL_MIN, 1e6, "100"),
    NUM("law.alpha.torque_limit", torque_limit, 0, BIG, "0"),
};

const config_field_t *alpha_config_fields(size_t *n)
{
    *n = sizeof fields / sizeof fields[0];
    return fields;
}

void alpha_default_params(alpha_params_t *p)
{
    memset(p, 0, sizeof *p);
    p->alpha = NAN;
    snprintf(p->form, sizeof p->form, "passive");
    p->k = 10;
    p->tau_f = 0.02;
    p->margin = 0.05;
    p->rate_cutoff_hz = 100;
}

/* --- init ---------------------------------------------------------------------------------------- */

static int bad(char err[ERR_LEN], const char *key, double value, const char *why)
{
    snprintf(err, ERR_LEN, "alpha: %s = %g: %s", key, value, why);
    return -1;
}

/* The law's own parameters, against the design (form, ranges); sets a->form. */
static int check_params(alpha_t *a, const alpha_params_t *p, char err[ERR_LEN])
{
    a->form = -1;
    for (int i = 0; i < NUM_FORMS; i++)
        if (!strcmp(p->form, FORM_NAME[i])) a->form = i;
    if (a->form < 0) {
        snprintf(err, ERR_LEN, "alpha: law.alpha.form = %s: unknown (passive or pd)", p->form);
        return -1;
    }
    if (!(p->alpha >= 0 && p->alpha <= 1)) return bad(err, "law.alpha.alpha", p->alpha, "must be in [0, 1]");
    if (!(p->k > 0) || !isfinite(p->k)) return bad(err, "law.alpha.K", p->k, "must be > 0");
    if (!(p->tau_f > 0) || !isfinite(p->tau_f)) return bad(err, "law.alpha.tau_f", p->tau_f, "must be > 0 s");
    if (a->form == ALPHA_FORM_PD) {
        if (!(p->kp > 0) || !isfinite(p->kp))
            return bad(err, "law.alpha.kp", p->kp, "must be > 0 with law.alpha.form = pd");
        if (!(p->kd >= 0) || !isfinite(p->kd))
            return bad(err, "law.alpha.kd", p->kd, "must be >= 0 with law.alpha.form = pd");
    }
    if (!(p->margin >= 0 && p->margin < 1)) return bad(err, "law.alpha.margin", p->margin, "must be in [0, 1)");
    if (!(p->rate_cutoff_hz > 0) || !isfinite(p->rate_cutoff_hz))
        return bad(err, "law.alpha.rate_cutoff_hz", p->rate_cutoff_hz, "must be > 0 Hz");
    if (!(p->torque_limit >= 0))
        return bad(err, "law.alpha.torque_limit", p->torque_limit, "must be >= 0 (0: no limit)");
    return 0;
}

/* alpha_c for this model (its shapes, modes and payload), frictionless pole/zero coincidence:
 * alpha must stay below it by the margin unless forced. */
static int check_alpha_critical(alpha_t *a, const alpha_params_t *p, const flexarm_params_t *model, char err[ERR_LEN])
{
    double ac = flexarm_alpha_critical(model);
    if (isnan(ac)) {
        snprintf(err, ERR_LEN, "alpha: flexarm_alpha_critical failed (eigensolver)");
        return -1;
    }
    a->status.alpha = p->alpha;
    a->status.alpha_c = ac;
    if (p->alpha >= ac - p->margin) {
        if (!p->force) {
            snprintf(err, ERR_LEN,
                     "alpha: law.alpha.alpha = %g: must be below alpha_c - law.alpha.margin = %.4f - %g = %.4f "
                     "(alpha_c: the model's critical alpha, %s shapes, %d modes; past it y_alpha is not "
                     "passive and the loop can go unstable); set law.alpha.force = true to run anyway",
                     p->alpha, ac, p->margin, ac - p->margin, model->shapes, a->nu);
            return -1;
        }
        a->status.forced = true;
    }
    return 0;
}

/* The condition number of the NG x NU matrix M with its columns scaled to unit norm (NORM):
 * sqrt of the eigenvalue ratio of S^T S; INFINITY when a column is zero or the solver fails. */
static double scaled_condition(int ng, int nu, const double *m, const double *norm)
{
    double scaled[FLEXARM_MAX_GAUGES * FLEXARM_MAX_MODES];
    double sts[FLEXARM_MAX_MODES * FLEXARM_MAX_MODES], re[FLEXARM_MAX_MODES], im[FLEXARM_MAX_MODES];
    int rank_ok = 1;
    for (int i = 0; i < nu; i++) rank_ok &= norm[i] > 0;
    double cond = INFINITY;
    if (rank_ok) {
        for (int g = 0; g < ng; g++)
            for (int i = 0; i < nu; i++) scaled[g * nu + i] = m[g * nu + i] / norm[i];
        for (int i = 0; i < nu; i++)
            for (int j = 0; j < nu; j++) {
                double s = 0;
                for (int g = 0; g < ng; g++) s += scaled[g * nu + i] * scaled[g * nu + j];
                sts[i * nu + j] = s;
            }
        if (linalg_eigenvalues(nu, sts, re, im) == 0) {
            double lo = INFINITY, hi = 0;
            for (int i = 0; i < nu; i++) {
                if (re[i] < lo) lo = re[i];
                if (re[i] > hi) hi = re[i];
            }
            if (lo > 0) cond = sqrt(hi / lo);
        }
    }
    return cond;
}

/* the gauges: curvature = 2 eps / t, q_f = pinv(ddphi) curvature */
static int init_gauges(alpha_t *a, const flexarm_params_t *model, char err[ERR_LEN])
{
    const flexarm_derived_t *d = &model->d;
    if (a->ng < a->nu) {
        snprintf(err, ERR_LEN,
                 "alpha: model.gauges = %d: the law needs at least model.modes = %d strain gauges to "
                 "estimate the modal coordinates",
                 a->ng, a->nu);
        return -1;
    }
    if (!(model->beam_thickness > 0))
        return bad(err, "model.beam.thickness", model->beam_thickness, "must be > 0 for the strain gauges");
    a->curvature_per_strain = 2 / model->beam_thickness;
    int ng = a->ng, nu = a->nu;
    double m[FLEXARM_MAX_GAUGES * FLEXARM_MAX_MODES];
    double norm[FLEXARM_MAX_MODES] = { 0 };
    for (int g = 0; g < ng; g++)
        for (int i = 0; i < nu; i++) {
            a->ddphi[g][i] = d->gauge_ddphi[g][i];
            m[g * nu + i] = d->gauge_ddphi[g][i];
            norm[i] += m[g * nu + i] * m[g * nu + i];
        }
    for (int i = 0; i < nu; i++) norm[i] = sqrt(norm[i]);
    double cond = scaled_condition(ng, nu, m, norm);
    if (!(cond < ALPHA_MAX_GAUGE_CONDITION)) {
        int n = snprintf(err, ERR_LEN, "alpha: model.gauge1..%d.position =", ng);
        for (int g = 0; g < ng && n < ERR_LEN; g++)
            n += snprintf(err + n, (size_t)(ERR_LEN - n), " %g", model->gauge_position[g]);
        if (n < ERR_LEN)
            snprintf(err + n, (size_t)(ERR_LEN - n),
                     ": the gauges do not separate the %d modes (condition number %.3g)", nu, cond);
        return -1;
    }
    a->gauge_condition = cond;
    for (int g = 0; g < ng; g++) {
        double e[FLEXARM_MAX_GAUGES] = { 0 }, col[FLEXARM_MAX_MODES];
        e[g] = 1;
        if (linalg_solve(ng, nu, m, e, col)) {
            snprintf(err, ERR_LEN, "alpha: the gauge least-squares fit failed (linalg_solve)");
            return -1;
        }
        for (int i = 0; i < nu; i++) a->pinv[i][g] = col[i] * a->curvature_per_strain;
    }
    return 0;
}

int alpha_init(alpha_t *a, const alpha_params_t *p, const flexarm_params_t *model, char err[ERR_LEN])
{
    memset(a, 0, sizeof *a);
    a->p = *p;
    const flexarm_derived_t *d = &model->d;
    if (check_params(a, p, err)) return -1;
    if (d->nu < 1 || d->nu > FLEXARM_MAX_MODES || !(model->beam_length > 0)) {
        snprintf(err, ERR_LEN, "alpha: the flexarm model is not initialised (flexarm_init)");
        return -1;
    }
    a->nu = d->nu;
    a->ng = (int)model->gauges;
    a->length = model->beam_length;
    for (int i = 0; i < a->nu; i++) a->phi_l[i] = d->phi_l[i];
    if (check_alpha_critical(a, p, model, err)) return -1;
    return init_gauges(a, model, err);
}

/* --- per tick ------------------------------------------------------------------------------------ */

static double clamp(double u, double limit) { return limit > 0 ? (u > limit ? limit : u < -limit ? -limit : u) : u; }

static int finite_all(const double *v, int n)
{
    for (int i = 0; i < n; i++)
        if (!isfinite(v[i])) return 0;
    return 1;
}

double alpha_estimate(const alpha_t *a, const double *strain, int num_strain, double *qf)
{
    if (num_strain != a->ng || (a->ng > 0 && !strain)) return NAN;
    double v = 0;
    for (int i = 0; i < a->nu; i++) {
        double q = 0;
        for (int g = 0; g < a->ng; g++) q += a->pinv[i][g] * strain[g];
        qf[i] = q;
        v += a->phi_l[i] * q;
    }
    return v;
}

static double fit_residual(const alpha_t *a, const double *strain, const double *qf)
{
    if (a->ng <= a->nu) return 0;
    double s = 0;
    for (int g = 0; g < a->ng; g++) {
        double r = a->curvature_per_strain * strain[g];
        for (int i = 0; i < a->nu; i++) r -= a->ddphi[g][i] * qf[i];
        s += r * r;
    }
    return sqrt(s / a->ng);
}

/* q_alpha, y_alpha and the tip from the modal state; fills the status. */
static double observe(alpha_t *a, double theta, double theta_dot, const double *qf, const double *qfd)
{
    double v = 0, vd = 0;
    for (int i = 0; i < a->nu; i++) {
        v += a->phi_l[i] * qf[i];
        vd += a->phi_l[i] * qfd[i];
    }
    alpha_status_t *s = &a->status;
    s->tip_deflection = v;
    s->tip_velocity = vd;
    s->tip_position = a->length * theta + v;
    s->q_alpha = theta + a->p.alpha * v / a->length;
    s->y_alpha = theta_dot + a->p.alpha * vd / a->length;
    return s->q_alpha;
}

static void start(alpha_t *a, double theta, double theta_dot, const double *qf, const double *qfd, double reference,
                  double torque)
{
    for (int i = 0; i < a->nu; i++) {
        a->qf[i] = a->qf_prev[i] = qf[i];
        a->qfd[i] = qfd ? qfd[i] : 0;
    }
    double q_alpha = observe(a, theta, theta_dot, a->qf, a->qfd);
    a->e_prev = isnan(reference) ? 0 : reference - q_alpha;
    a->u_prev = torque;
    a->status.error = 0;
    a->status.torque = torque;
    a->status.steps = a->status.saturated = 0;
    a->enabled = true;
}

/* The law on the (estimated or given) modal state in a->qf, a->qfd. */
static double law(alpha_t *a, double dt, double theta, double theta_dot, double reference)
{
    double q_alpha = observe(a, theta, theta_dot, a->qf, a->qfd);
    double e = reference - q_alpha, u;
    if (a->form == ALPHA_FORM_PASSIVE) {
        double tf = a->p.tau_f;
        double pole = (2 * tf - dt) / (2 * tf + dt), gain = 2 * a->p.k / (2 * tf + dt);
        u = pole * a->u_prev + gain * (e - a->e_prev);
        a->u_prev = u;
    } else {
        u = a->p.kp * e - a->p.kd * a->status.y_alpha;
        a->u_prev = u;
    }
    a->e_prev = e;
    double out = clamp(u, a->p.torque_limit);
    alpha_status_t *s = &a->status;
    s->error = e;
    s->torque = out;
    s->steps++;
    if (out != u) s->saturated++;
    return out;
}

int alpha_enable(alpha_t *a, double theta, double theta_dot, const double *strain, int num_strain, double reference,
                 double torque)
{
    double qf[FLEXARM_MAX_MODES];
    if (!isfinite(theta) || !isfinite(theta_dot) || !isfinite(torque) || isinf(reference)) return -1;
    if (num_strain != a->ng || (a->ng > 0 && !finite_all(strain, num_strain))) return -1;
    alpha_estimate(a, strain, num_strain, qf);
    a->status.fit_residual = fit_residual(a, strain, qf);
    start(a, theta, theta_dot, qf, NULL, reference, torque);
    return 0;
}

int alpha_enable_modal(alpha_t *a, double theta, double theta_dot, const double *qf, const double *qfd,
                       double reference, double torque)
{
    if (!isfinite(theta) || !isfinite(theta_dot) || !isfinite(torque) || isinf(reference)) return -1;
    if (!qf || !qfd || !finite_all(qf, a->nu) || !finite_all(qfd, a->nu)) return -1;
    a->status.fit_residual = 0;
    start(a, theta, theta_dot, qf, qfd, reference, torque);
    return 0;
}

int alpha_step(alpha_t *a, int64_t dt_us, double theta, double theta_dot, const double *strain, int num_strain,
               double reference, double *torque)
{
    *torque = 0;
    if (!a->enabled || dt_us <= 0 || !isfinite(theta) || !isfinite(theta_dot) || !isfinite(reference)) return -1;
    if (num_strain != a->ng || (a->ng > 0 && !finite_all(strain, num_strain))) return -1;
    double dt = (double)dt_us * 1e-6, qf[FLEXARM_MAX_MODES];
    alpha_estimate(a, strain, num_strain, qf);
    double b = exp(-2 * M_PI * a->p.rate_cutoff_hz * dt);
    for (int i = 0; i < a->nu; i++) {
        a->qfd[i] = b * a->qfd[i] + (1 - b) * (qf[i] - a->qf_prev[i]) / dt;
        a->qf[i] = a->qf_prev[i] = qf[i];
    }
    a->status.fit_residual = fit_residual(a, strain, qf);
    *torque = law(a, dt, theta, theta_dot, reference);
    return 0;
}

int alpha_step_modal(alpha_t *a, int64_t dt_us, double theta, double theta_dot, const double *qf, const double *qfd,
                     double reference, double *torque)
{
    *torque = 0;
    if (!a->enabled || dt_us <= 0 || !isfinite(theta) || !isfinite(theta_dot) || !isfinite(reference)) return -1;
    if (!qf || !qfd || !finite_all(qf, a->nu) || !finite_all(qfd, a->nu)) return -1;
    for (int i = 0; i < a->nu; i++) {
        a->qf[i] = a->qf_prev[i] = qf[i];
        a->qfd[i] = qfd[i];
    }
    *torque = law(a, (double)dt_us * 1e-6, theta, theta_dot, reference);
    return 0;
}

/* ---- the controller's view (law.h) ------------------------------------------------------------ */

typedef struct {
    alpha_t alpha;
    alpha_status_t reported; /* RIG_STATUS: as of the last step that succeeded (zero before) */
} alpha_law_t;

static int alpha_law_init(law_t *law, const rig_config_t *cfg, char err[ERR_LEN])
{
    size_t n;
    const config_field_t *fields = alpha_config_fields(&n);
    alpha_params_t p = { 0 };
    if (config_load_section(&cfg->doc, law->ops->sections, &p, fields, n, err)) return -1;
    alpha_law_t *a = law->state;
    if (alpha_init(&a->alpha, &p, &cfg->model.p.flexarm, err)) return err_wrap(err, "%s", cfg->doc.path);
    return 0;
}

static void alpha_law_enable(law_t *law, const msg_state_t *s, double *hold)
{
    alpha_t *a = &((alpha_law_t *)law->state)->alpha;
    /* hold q_alpha, not theta: holding theta would step by alpha v(L)/L at enable */
    alpha_enable(a, s->position[0], s->velocity[0], s->strain, s->num_strain, NAN, 0);
    hold[0] = a->status.q_alpha;
}

static int alpha_law_step(law_t *law, int64_t dt_us, const msg_state_t *s, const double *q_ref, const double *qd_ref,
                          const double *qdd_ref, double *u)
{
    alpha_law_t *a = law->state;
    if (alpha_step(&a->alpha, dt_us, s->position[0], s->velocity[0], s->strain, s->num_strain, q_ref[0], &u[0]))
        return -1;
    a->reported = a->alpha.status;
    return 0;
}

static void alpha_law_status(const law_t *law, double *value)
{
    const alpha_status_t *st = &((const alpha_law_t *)law->state)->reported;
    double v[8] = { st->alpha,          st->alpha_c,      st->q_alpha,      st->y_alpha,
                    st->tip_deflection, st->tip_position, st->fit_residual, (double)st->saturated };
    memcpy(value, v, sizeof v);
}

static const char *const alpha_values[] = { "alpha",          "alpha_c",      "q_alpha",      "y_alpha",
                                            "tip_deflection", "tip_position", "fit_residual", "saturated" };
const law_ops_t alpha_law_ops = {
    .name = "alpha",
    .model = "flexarm",
    .sections = "law.alpha",
    .state_size = sizeof(alpha_law_t),
    .num_values = 8,
    .value_name = alpha_values,
    .init = alpha_law_init,
    .enable = alpha_law_enable,
    .step = alpha_law_step,
    .status = alpha_law_status,
};

const alpha_t *alpha_of_law(const law_t *law)
{
    return law->ops == &alpha_law_ops ? &((const alpha_law_t *)law->state)->alpha : NULL;
}
