/* controller/alpha: the alpha-output law on the flexible arm (docs/sources.md, flexarm
 * §5.1, target 14b), against references built here:
 *   - the plant discretised exactly (zero-order hold: expm of the augmented [[A, b], [0, 0]] T,
 *     by scaling and squaring written here) and the law's difference equation derived here in a
 *     minimal realisation, closed into one matrix whose eigenvalues (lib/sim/linalg.h) decide
 *     stability;
 *   - the CVODE plant (lib/sim/sim.h) driven at 1 kHz by the law through a zero-order hold, whose
 *     energy (T + V, zero at rest whatever the hub angle) decides stability from the run;
 *   - the model's own strain outputs for the gauge fit.
 * Run from the repository root (make test does): config/flexarm.yaml is read. Lines starting
 * "# " report the numbers. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "laws/alpha.h"
#include "core/config.h"
#include "sim/linalg.h"
#include "sim/models/models.h"
#include "sim/sim.h"
#include "config_testing.h"

#define RIG "config/flexarm.yaml"
#define PERIOD_US 1000
#define T_S 1e-3
#define STEP_REF (M_PI / 2)
#define MAXZ (FLEXARM_MAX_NX + 2 * FLEXARM_MAX_MODES + 1)

static char err[ERR_LEN];

/* --- the plant ------------------------------------------------------------------------------- */

/* The shipped TAB 7.1 rig file with the linear model (7.1), 3 clamped-payload modes (as §7.5),
 * four gauges [assumption: the rig file has two, too few for three modes], and friction off
 * unless FRICTION (b_m = 0.05, kappa_e = 0.001 as shipped). MODES overrides the mode count. */
static void load(rig_model_t *rm, int friction, int modes)
{
    char modes_set[32];
    snprintf(modes_set, sizeof modes_set, "model.modes=%d", modes);
    const char *sets[] = {
        "model.dynamics=linear",
        "model.shapes=cp",
        modes_set,
        "model.gauges=4",
        "model.gauge1.position=0.05",
        "model.gauge2.position=0.40",
        "model.gauge3.position=0.75",
        "model.gauge4.position=1.05",
        friction ? "model.hub.friction=0.05" : "model.hub.friction=0",
        friction ? "model.beam.damping=0.001" : "model.beam.damping=0",
    };
    if (test_models_load(rm, "flexarm", RIG, sets, sizeof sets / sizeof sets[0], err)) fail_msg("%s", err);
}

static alpha_params_t law_params(double alpha, double k)
{
    alpha_params_t p;
    alpha_default_params(&p);
    p.alpha = alpha;
    p.k = k;
    p.tau_f = 0.02;
    return p;
}

static void init_law(alpha_t *a, const alpha_params_t *p, const flexarm_params_t *m)
{
    if (alpha_init(a, p, m, err)) fail_msg("%s", err);
}

/* --- matrices (row-major, n <= MAXZ) ------------------------------------------------------------ */

static void matmul(int n, const double *a, const double *b, double *c)
{
    double t[MAXZ * MAXZ];
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) {
            double s = 0;
            for (int k = 0; k < n; k++) s += a[i * n + k] * b[k * n + j];
            t[i * n + j] = s;
        }
    memcpy(c, t, sizeof(double) * (size_t)(n * n));
}

/* e^M by scaling and squaring: M / 2^s with norm <= 1/8, Taylor to 20 terms, squared back. */
static void expm(int n, const double *m, double *e)
{
    double norm = 0;
    for (int i = 0; i < n; i++) {
        double r = 0;
        for (int j = 0; j < n; j++) r += fabs(m[i * n + j]);
        if (r > norm) norm = r;
    }
    int s = 0;
    while (norm > 0.125) {
        norm /= 2;
        s++;
    }
    double a[MAXZ * MAXZ], term[MAXZ * MAXZ];
    for (int i = 0; i < n * n; i++) a[i] = m[i] / ldexp(1, s);
    for (int i = 0; i < n * n; i++) e[i] = term[i] = (i % (n + 1) == 0);
    for (int k = 1; k <= 20; k++) {
        matmul(n, term, a, term);
        for (int i = 0; i < n * n; i++) term[i] /= k;
        for (int i = 0; i < n * n; i++) e[i] += term[i];
    }
    for (int i = 0; i < s; i++) matmul(n, e, e, e);
}

/* Exact ZOH discretisation of the model's linear dx = A x + b tau over T: PHI (nx x nx), GAM (nx). */
static void discretise(const flexarm_params_t *p, double t, double *phi, double *gam)
{
    const flexarm_derived_t *d = &p->d;
    int nx = d->nx, n = nx + 1;
    double m[MAXZ * MAXZ] = { 0 }, e[MAXZ * MAXZ];
    for (int i = 0; i < nx; i++) {
        for (int j = 0; j < nx; j++) m[i * n + j] = d->a[i][j] * t;
        m[i * n + nx] = d->b[i] * t;
    }
    expm(n, m, e);
    for (int i = 0; i < nx; i++) {
        for (int j = 0; j < nx; j++) phi[i * nx + j] = e[i * n + j];
        gam[i] = e[i * n + nx];
    }
}

/* Rows over x: q_alpha = theta + (alpha/L) phi_L^T q_f and y_alpha, its rate. */
static void alpha_rows(const flexarm_params_t *p, double alpha, double *cq, double *cv)
{
    const flexarm_derived_t *d = &p->d;
    for (int i = 0; i < d->nx; i++) cq[i] = cv[i] = 0;
    cq[0] = cv[d->n] = 1;
    for (int i = 0; i < d->nu; i++) {
        cq[1 + i] = alpha / p->beam_length * d->phi_l[i];
        cv[d->n + 1 + i] = cq[1 + i];
    }
}

/* The passive law derived here: C(s) = K s/(1 + tau_f s) by Tustin, s = (2/T)(z - 1)/(z + 1),
 *   C(z) = c (z - 1)/(z - a),  a = (2 tau_f - T)/(2 tau_f + T),  c = 2K/(2 tau_f + T),
 * in the minimal realisation s_(k+1) = a s_k - c (1 - a) e_k, u_k = s_k + c e_k, e = r - CQ x
 * (CQ: the q_alpha the law sees, as a row over the plant's x), closed with
 * x_(k+1) = PHI x_k + GAM u_k. z = (x, s): nx + 1 states. */
static int closed_loop_passive_row(const flexarm_params_t *p, const double *cq, double k, double tau_f, double t,
                                   double *acl)
{
    int nx = p->d.nx, n = nx + 1;
    double phi[MAXZ * MAXZ], gam[MAXZ];
    discretise(p, t, phi, gam);
    double a = (2 * tau_f - t) / (2 * tau_f + t), c = 2 * k / (2 * tau_f + t);
    for (int i = 0; i < nx; i++) {
        for (int j = 0; j < nx; j++) acl[i * n + j] = phi[i * nx + j] - c * gam[i] * cq[j];
        acl[i * n + nx] = gam[i];
    }
    for (int j = 0; j < nx; j++) acl[nx * n + j] = c * (1 - a) * cq[j];
    acl[nx * n + nx] = a;
    return n;
}

/* ... with the true q_alpha, sampled every T s */
static int closed_loop_passive(const flexarm_params_t *p, double alpha, double k, double tau_f, double t, double *acl)
{
    double cq[MAXZ], cv[MAXZ];
    alpha_rows(p, alpha, cq, cv);
    return closed_loop_passive_row(p, cq, k, tau_f, t, acl);
}

/* The pd law, u = kp (r - q_alpha) - kd y_alpha. RATES_FROM_GAUGES: y_alpha from the filtered
 * backward difference of q_f, d_k = b d_(k-1) + (1 - b)(q_k - q_(k-1))/T, b = e^(-2 pi fc T):
 * z = (x, q_(k-1), d_(k-1)); otherwise the true rates, z = x. */
static int closed_loop_pd(const flexarm_params_t *p, double alpha, double kp, double kd, int rates_from_gauges,
                          double fc, double *acl)
{
    const flexarm_derived_t *d = &p->d;
    int nx = d->nx, nu = d->nu, n = rates_from_gauges ? nx + 2 * nu : nx;
    double phi[MAXZ * MAXZ], gam[MAXZ], cq[MAXZ], cv[MAXZ];
    discretise(p, T_S, phi, gam);
    alpha_rows(p, alpha, cq, cv);
    /* u = -F z (reference 0): the rows of F */
    double f[MAXZ] = { 0 };
    double b = exp(-2 * M_PI * fc * T_S), g = alpha / p->beam_length;
    for (int j = 0; j < n * n; j++) acl[j] = 0;
    if (!rates_from_gauges) {
        for (int j = 0; j < nx; j++) f[j] = kp * cq[j] + kd * cv[j];
    } else {
        /* d_k = b d_(k-1) + (1-b)/T (S x_k - q_(k-1));  y_alpha = theta_dot + g phi_L^T d_k */
        for (int j = 0; j < nx; j++) f[j] = kp * cq[j];
        f[d->n] += kd;
        for (int i = 0; i < nu; i++) {
            double w = kd * g * d->phi_l[i];
            f[1 + i] += w * (1 - b) / T_S;
            f[nx + i] += -w * (1 - b) / T_S;
            f[nx + nu + i] += w * b;
        }
        for (int i = 0; i < nu; i++) {
            acl[(nx + i) * n + 1 + i] = 1;                  /* q_k */
            acl[(nx + nu + i) * n + 1 + i] = (1 - b) / T_S; /* d_k */
            acl[(nx + nu + i) * n + nx + i] = -(1 - b) / T_S;
            acl[(nx + nu + i) * n + nx + nu + i] = b;
        }
    }
    for (int i = 0; i < nx; i++) {
        for (int j = 0; j < nx; j++) acl[i * n + j] = phi[i * nx + j];
        for (int j = 0; j < n; j++) acl[i * n + j] -= gam[i] * f[j];
    }
    return n;
}

/* Stability from the eigenvalues: the largest |z| apart from, when STRUCTURAL_ONE, the
 * eigenvalue at z = 1 that the passive law leaves (the s of C(s) cancels the plant's integrator:
 * the hub's absolute position is not fed back); it must be there to 1e-8. Returns the spectral
 * radius of the rest; *RATE = ln(radius)/T, 1/s, for a sampling period T. */
static double spectral_radius(int n, const double *acl, int structural_one, double t, double *rate)
{
    double re[MAXZ], im[MAXZ];
    assert_int_equal(linalg_eigenvalues(n, acl, re, im), 0);
    int skip = -1;
    if (structural_one) {
        double best = INFINITY;
        for (int i = 0; i < n; i++) {
            double dist = hypot(re[i] - 1, im[i]);
            if (dist < best) {
                best = dist;
                skip = i;
            }
        }
        if (!(best < 1e-8)) fail_msg("no eigenvalue at z = 1 (closest %.3g away)", best);
    }
    double rho = 0;
    for (int i = 0; i < n; i++)
        if (i != skip && hypot(re[i], im[i]) > rho) rho = hypot(re[i], im[i]);
    *rate = log(rho) / t;
    return rho;
}

/* --- simulated runs ------------------------------------------------------------------------------- */

enum { SOURCE_GAUGES, SOURCE_MODAL };

typedef struct {
    double settling;        /* last time the tip L theta + v(L) is outside 5 % of L r about L r, s */
    double settling2;       /* the same for a 2 % band (the digest's §5.1 table) */
    double overshoot;       /* of the tip, % of L r */
    double e_early, e_late; /* peak energy T + V over [1, 2] s and over the last second, J */
    double rate;            /* ln(E(last s)/E(second-to-last s)) / 2, 1/s: the amplitude's rate */
    double final_q_alpha;   /* rad */
    double peak_torque;     /* N m */
} run_t;

/* Starts at rest at theta = 0, enables the law there (reference 0, torque 0), then steps the
 * reference to pi/2 for DURATION s: every 1 ms the law reads the plant's state or outputs and
 * its torque is held (ZOH) by sim_advance over the next 1 ms. SOURCE_GAUGES: the law gets the
 * plant's strain outputs; SOURCE_MODAL: the plant's modal state (its first nu coordinates, when
 * the plant RM has more modes than the law's model: the rest stay unmodelled). NOISE adds
 * uniform strain noise of that amplitude (deterministic LCG). */
static run_t run(rig_model_t *rm, alpha_t *a, int source, double duration, double noise)
{
    const flexarm_params_t *p = &rm->p.flexarm;
    const flexarm_derived_t *d = &p->d;
    double x0[MODEL_MAX_X] = { 0 };
    sim_t *sim = sim_create(&rm->model, x0, 1e-8, 1e-10, err);
    if (!sim) fail_msg("%s", err);
    model_output_t out;
    uint64_t lcg = 12345;
    double lr = p->beam_length * STEP_REF, tau = 0;
    run_t r = { 0 };
    long steps = lround(duration / T_S);
    double e_prev_s = 0, e_last_s = 0;
    for (long k = 0; k <= steps; k++) {
        const double *x = sim_state(sim);
        double t = k * T_S;
        rm->model.output(&rm->model, x, &tau, NULL, &out);
        for (int g = 0; g < out.num_strain; g++) {
            lcg = lcg * 6364136223846793005ULL + 1442695040888963407ULL;
            out.strain[g] += noise * (2.0 * (double)(lcg >> 11) / 9007199254740992.0 - 1);
        }
        /* the law sees only its own modes in the modal source */
        const double *qf = x + 1, *qfd = x + d->n + 1;
        double ref = k == 0 ? 0 : STEP_REF;
        int rc;
        if (k == 0)
            rc = source == SOURCE_GAUGES ? alpha_enable(a, x[0], x[d->n], out.strain, out.num_strain, 0, 0)
                                         : alpha_enable_modal(a, x[0], x[d->n], qf, qfd, 0, 0);
        else
            rc = source == SOURCE_GAUGES
                     ? alpha_step(a, PERIOD_US, x[0], x[d->n], out.strain, out.num_strain, ref, &tau)
                     : alpha_step_modal(a, PERIOD_US, x[0], x[d->n], qf, qfd, ref, &tau);
        assert_int_equal(rc, 0);
        if (fabs(tau) > r.peak_torque) r.peak_torque = fabs(tau);
        double tip = out.position[0] * p->beam_length + out.aux[FLEXARM_AUX_TIP_DEFLECTION];
        if (fabs(tip - lr) > 0.05 * lr) r.settling = t;
        if (fabs(tip - lr) > 0.02 * lr) r.settling2 = t;
        double os = 100 * (tip - lr) / lr;
        if (os > r.overshoot) r.overshoot = os;
        double energy = flexarm_energy(p, x);
        if (t >= 1 && t <= 2 && energy > r.e_early) r.e_early = energy;
        if (t > duration - 1 && energy > r.e_late) r.e_late = energy;
        if (t > duration - 2 && t <= duration - 1 && energy > e_prev_s) e_prev_s = energy;
        if (t > duration - 1) e_last_s = fmax(e_last_s, energy);
        r.final_q_alpha = a->status.q_alpha;
        if (k < steps && sim_advance(sim, (k + 1) * T_S, &tau, NULL, err)) fail_msg("%s", err);
    }
    r.rate = log(e_last_s / e_prev_s) / 2;
    sim_destroy(sim);
    return r;
}

/* Stability from a run: the energy T + V (zero at rest whatever the hub angle) over the last
 * second is below 1 % of its [1, 2] s peak (a noise floor may stop its fall), or below that peak
 * and still falling; above it and growing is unstable; anything else is no verdict (the test
 * fails). */
static int sim_stable(const run_t *r)
{
    if (r->e_late < 1e-2 * r->e_early || (r->e_late < r->e_early && r->rate < 0)) return 1;
    if (r->e_late > r->e_early && r->rate > 0) return 0;
    fail_msg("run gives no verdict: E late/early %.3g, late rate %.3g 1/s", r->e_late / r->e_early, r->rate);
    return -1;
}

/* --- tests ----------------------------------------------------------------------------------- */

static void config_fields(void **unused)
{
    size_t n;
    const config_field_t *f = alpha_config_fields(&n);
    const char *want[] = { "law.alpha.alpha",       "law.alpha.form",  "law.alpha.K",
                           "law.alpha.tau_f",       "law.alpha.kp",    "law.alpha.kd",
                           "law.alpha.margin",      "law.alpha.force", "law.alpha.rate_cutoff_hz",
                           "law.alpha.torque_limit" };
    assert_int_equal(n, sizeof want / sizeof want[0]);
    for (size_t i = 0; i < n; i++) assert_string_equal(f[i].key, want[i]);

    char path[] = "/tmp/test_alpha_law_XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    FILE *fp = fdopen(fd, "w");
    fprintf(fp, "model:\n  modes: 3\nlaw:\n  alpha:\n    alpha: 0.8\n    K: 5\n");
    fclose(fp);
    alpha_params_t p, def;
    memset(&p, 0, sizeof p);
    if (test_config_load_section(&p, f, n, path, "law", NULL, 0, err)) fail_msg("%s", err);
    alpha_default_params(&def);
    assert_float_equal(p.alpha, 0.8, 0);
    assert_float_equal(p.k, 5, 0);
    assert_string_equal(p.form, def.form); /* the fallbacks are alpha_default_params' */
    assert_float_equal(p.tau_f, def.tau_f, 0);
    assert_float_equal(p.kp, def.kp, 0);
    assert_float_equal(p.kd, def.kd, 0);
    assert_float_equal(p.margin, def.margin, 0);
    assert_false(p.force);
    assert_float_equal(p.rate_cutoff_hz, def.rate_cutoff_hz, 0);
    assert_float_equal(p.torque_limit, def.torque_limit, 0);
    const char *over[] = { "law.alpha.force=true", "law.alpha.form=pd" };
    if (test_config_load_section(&p, f, n, path, "law", over, 2, err)) fail_msg("%s", err);
    assert_true(p.force);
    assert_string_equal(p.form, "pd");
    const char *outside[] = { "law.alpha.alpha=1.5" };
    assert_int_equal(test_config_load_section(&p, f, n, path, "law", outside, 1, err), -1);
    assert_non_null(strstr(err, "law.alpha.alpha"));
    const char *typo[] = { "law.alpha.tauf=0.1" };
    assert_int_equal(test_config_load_section(&p, f, n, path, "law", typo, 1, err), -1);
    assert_non_null(strstr(err, "law.alpha.tauf"));
    fp = fopen(path, "w");
    fprintf(fp, "law:\n  alpha:\n    K: 5\n"); /* law.alpha.alpha has no fallback */
    fclose(fp);
    assert_int_equal(test_config_load_section(&p, f, n, path, "law", NULL, 0, err), -1);
    assert_non_null(strstr(err, "law.alpha.alpha"));
    unlink(path);
}

/* alpha_c from the model: 0.8804 for TAB 7.1, 3 cp modes (digest §4.4 caveat, target 8: the
 * pole/zero coincidence, not the thesis's 0.918). alpha >= alpha_c - margin is refused with a
 * message naming the key, the value and alpha_c; force = true accepts it. */
static void alpha_c_refusal(void **unused)
{
    static rig_model_t rm;
    static alpha_t a;
    load(&rm, 0, 3);
    alpha_params_t p = law_params(0.8, 10);
    init_law(&a, &p, &rm.p.flexarm);
    assert_float_equal(a.status.alpha_c, 0.8804, 1e-3);
    assert_float_equal(a.status.alpha_c, flexarm_alpha_critical(&rm.p.flexarm), 0);
    assert_false(a.status.forced);
    print_message("# alpha_c = %.5f (TAB 7.1, cp, nu = 3, frictionless); margin %.2f; gauges at 0.05 0.40 0.75 "
                  "1.05 m: condition number %.2f\n",
                  a.status.alpha_c, p.margin, a.gauge_condition);
    assert_true(a.gauge_condition >= 1 && a.gauge_condition < 100);

    const double refused[] = { 0.9, 0.85, 0.8804, 1.0 };
    for (size_t i = 0; i < sizeof refused / sizeof refused[0]; i++) {
        p = law_params(refused[i], 10);
        assert_int_equal(alpha_init(&a, &p, &rm.p.flexarm, err), -1);
        char value[32];
        snprintf(value, sizeof value, "= %g", refused[i]);
        if (!strstr(err, "law.alpha.alpha") || !strstr(err, value) || !strstr(err, "0.880") ||
            !strstr(err, "law.alpha.force"))
            fail_msg("unclear refusal: %s", err);
    }
    print_message("# refused: %s\n", err);
    p = law_params(0.9, 10);
    p.force = true;
    init_law(&a, &p, &rm.p.flexarm);
    assert_true(a.status.forced);
    /* a zero margin moves the bound to alpha_c itself */
    p = law_params(0.87, 10);
    p.margin = 0;
    init_law(&a, &p, &rm.p.flexarm);
    assert_false(a.status.forced);
    /* the payload matters: no payload, alpha_c is another number (the law uses the model's) */
    static rig_model_t light;
    const char *sets[] = { "model.dynamics=linear", "model.payload.mass=0", "model.payload.inertia=0", "model.gauges=3",
                           "model.gauge3.position=0.9" };
    if (test_models_load(&light, "flexarm", RIG, sets, 5, err)) fail_msg("%s", err);
    p = law_params(0.5, 10);
    init_law(&a, &p, &light.p.flexarm);
    assert_float_equal(a.status.alpha_c, flexarm_alpha_critical(&light.p.flexarm), 0);
    assert_true(fabs(a.status.alpha_c - 0.8804) > 0.01);
    print_message("# alpha_c without payload = %.4f\n", a.status.alpha_c);
}

static void rejects_bad_params(void **unused)
{
    static rig_model_t rm, shipped;
    static alpha_t a;
    load(&rm, 0, 3);
    alpha_params_t p;
#define REJECT(stmt, key) \
    do { \
        p = law_params(0.5, 10); \
        stmt; \
        assert_int_equal(alpha_init(&a, &p, &rm.p.flexarm, err), -1); \
        if (!strstr(err, key)) fail_msg("message '%s' does not name %s", err, key); \
    } while (0)
    REJECT(p.alpha = NAN, "law.alpha.alpha");
    REJECT(p.alpha = -0.1, "law.alpha.alpha");
    REJECT(snprintf(p.form, sizeof p.form, "lqr"), "law.alpha.form");
    REJECT(p.k = 0, "law.alpha.K");
    REJECT(p.tau_f = 0, "law.alpha.tau_f");
    REJECT(snprintf(p.form, sizeof p.form, "pd"), "law.alpha.kp"); /* kp = 0 */
    REJECT((snprintf(p.form, sizeof p.form, "pd"), p.kp = 1, p.kd = -1), "law.alpha.kd");
    REJECT(p.margin = -0.01, "law.alpha.margin");
    REJECT(p.rate_cutoff_hz = 0, "law.alpha.rate_cutoff_hz");
    REJECT(p.torque_limit = -1, "law.alpha.torque_limit");
#undef REJECT
    /* 2 gauges for 3 modes: too few (the shipped rig file has 4, which it accepts) */
    if (test_models_load(&shipped, "flexarm", RIG, NULL, 0, err)) fail_msg("%s", err);
    p = law_params(0.5, 10);
    assert_int_equal(alpha_init(&a, &p, &shipped.p.flexarm, err), 0);
    const char *two[] = { "model.gauges=2" };
    if (test_models_load(&shipped, "flexarm", RIG, two, 1, err)) fail_msg("%s", err);
    assert_int_equal(alpha_init(&a, &p, &shipped.p.flexarm, err), -1);
    assert_non_null(strstr(err, "model.gauges = 2"));
    print_message("# two gauges: %s\n", err);
    /* three gauges at one place cannot separate three modes */
    const char *same[] = { "model.gauges=3", "model.gauge1.position=0.3", "model.gauge2.position=0.3",
                           "model.gauge3.position=0.3" };
    if (test_models_load(&shipped, "flexarm", RIG, same, 4, err)) fail_msg("%s", err);
    assert_int_equal(alpha_init(&a, &p, &shipped.p.flexarm, err), -1);
    assert_non_null(strstr(err, "model.gauge1..3.position"));
    print_message("# coincident gauges: %s\n", err);

    /* per-step failures: -1, torque 0, nothing changed */
    init_law(&a, &p, &rm.p.flexarm);
    double strain[4] = { 0 }, tau = 1;
    assert_int_equal(alpha_step(&a, PERIOD_US, 0, 0, strain, 4, 0, &tau), -1); /* not enabled */
    assert_float_equal(tau, 0, 0);
    assert_int_equal(alpha_enable(&a, 0, 0, strain, 3, 0, 0), -1); /* wrong count */
    assert_int_equal(alpha_enable(&a, NAN, 0, strain, 4, 0, 0), -1);
    assert_int_equal(alpha_enable(&a, 0, 0, strain, 4, NAN, 0), 0); /* NaN: hold */
    alpha_t before = a;
    tau = 1;
    assert_int_equal(alpha_step(&a, 0, 0, 0, strain, 4, 0, &tau), -1);
    assert_float_equal(tau, 0, 0);
    assert_int_equal(alpha_step(&a, PERIOD_US, 0, 0, strain, 2, 0, &tau), -1);
    assert_int_equal(alpha_step(&a, PERIOD_US, 0, INFINITY, strain, 4, 0, &tau), -1);
    strain[2] = NAN;
    assert_int_equal(alpha_step(&a, PERIOD_US, 0, 0, strain, 4, 0, &tau), -1);
    assert_int_equal(alpha_step(&a, PERIOD_US, 0, 0, strain, 4, NAN, &tau), -1);
    double qf[3] = { 0 }, qfd[3] = { 0, NAN, 0 };
    assert_int_equal(alpha_step_modal(&a, PERIOD_US, 0, 0, qf, qfd, 0, &tau), -1);
    assert_memory_equal(&a.status, &before.status, sizeof a.status);
    assert_memory_equal(a.qf, before.qf, sizeof a.qf);
    assert_memory_equal(a.qfd, before.qfd, sizeof a.qfd);
    assert_float_equal(a.u_prev, before.u_prev, 0);
    assert_float_equal(a.e_prev, before.e_prev, 0);
    strain[2] = 0;
    assert_int_equal(alpha_step(&a, PERIOD_US, 0, 0, strain, 4, 0, &tau), 0);
    assert_float_equal(tau, 0, 0);
}

/* The gauge fit against the model's own strain outputs: exact with gauges >= modes of the same
 * shapes (1e-9 relative); with 5 plant modes and a 3-mode law the fit sees the rest
 * (spillover) and reports a residual. */
static void gauge_estimate(void **unused)
{
    static rig_model_t rm, rm5;
    static alpha_t a;
    load(&rm, 0, 3);
    const flexarm_params_t *fp = &rm.p.flexarm;
    alpha_params_t p = law_params(0.5, 10);
    init_law(&a, &p, fp);
    double x[MODEL_MAX_X] = { 0 }, tau = 0, qf[FLEXARM_MAX_MODES];
    model_output_t out;
    const double trial[3][3] = { { 0.1, 0, 0 }, { 0, -0.01, 0 }, { 0.05, 0.004, -0.001 } };
    for (int k = 0; k < 3; k++) {
        for (int i = 0; i < 3; i++) x[1 + i] = trial[k][i];
        rm.model.output(&rm.model, x, &tau, NULL, &out);
        double v = alpha_estimate(&a, out.strain, out.num_strain, qf);
        double scale = 0;
        for (int i = 0; i < 3; i++) scale = fmax(scale, fabs(trial[k][i]));
        for (int i = 0; i < 3; i++) assert_float_equal(qf[i], trial[k][i], 1e-9 * scale);
        assert_float_equal(v, out.aux[FLEXARM_AUX_TIP_DEFLECTION], 1e-9 * fabs(out.aux[FLEXARM_AUX_TIP_DEFLECTION]));
        assert_int_equal(alpha_enable(&a, 0.2, 0, out.strain, out.num_strain, NAN, 0), 0);
        assert_true(a.status.fit_residual < 1e-9);
        assert_float_equal(a.status.tip_deflection, v, 0);
        assert_float_equal(a.status.q_alpha, 0.2 + 0.5 * v / fp->beam_length, 1e-15);
        assert_float_equal(a.status.tip_position, 0.2 * fp->beam_length + v, 1e-15);
    }
    assert_true(isnan(alpha_estimate(&a, out.strain, 3, qf)));

    load(&rm5, 0, 5);
    double x5[MODEL_MAX_X] = { 0 };
    x5[1] = 0.05;
    x5[5] = 0.002; /* the fifth mode, unknown to a 3-mode law */
    rm5.model.output(&rm5.model, x5, &tau, NULL, &out);
    double v = alpha_estimate(&a, out.strain, out.num_strain, qf);
    assert_int_equal(alpha_enable(&a, 0, 0, out.strain, out.num_strain, NAN, 0), 0);
    assert_true(a.status.fit_residual > 1e-3);
    print_message("# spillover: mode 5 at 0.002 reads as q_f = %.4g %.4g %.4g, v(L) %.4g m (true %.4g), "
                  "residual %.3g 1/m\n",
                  qf[0], qf[1], qf[2], v, out.aux[FLEXARM_AUX_TIP_DEFLECTION], a.status.fit_residual);
}

/* The module is the difference equation analysed: driven on the exactly discretised plant, its
 * trajectory equals the closed-loop matrix's iteration (1e-9 relative), passive and pd (true and
 * filtered rates). Also the bumpless start. */
static void difference_equation(void **unused)
{
    static rig_model_t rm;
    static alpha_t a;
    load(&rm, 1, 3);
    const flexarm_params_t *fp = &rm.p.flexarm;
    const flexarm_derived_t *d = &fp->d;
    int nx = d->nx, nu = d->nu;
    double phi[MAXZ * MAXZ], gam[MAXZ], acl[MAXZ * MAXZ];
    discretise(fp, T_S, phi, gam);
    for (int form = 0; form < 3; form++) {
        alpha_params_t p = law_params(0.8, 10);
        if (form > 0) {
            snprintf(p.form, sizeof p.form, "pd");
            p.kp = 5;
            p.kd = 1;
        }
        init_law(&a, &p, fp);
        int n = form == 0 ? closed_loop_passive(fp, 0.8, 10, 0.02, T_S, acl)
                          : closed_loop_pd(fp, 0.8, p.kp, p.kd, form == 2, p.rate_cutoff_hz, acl);
        /* initial state off rest, reference 0: the matrix iteration needs zero error memory */
        double x[MAXZ] = { 0 }, z[MAXZ] = { 0 }, tau = 0;
        x[0] = 0.3;
        x[1] = 0.02;
        x[nx - 1] = 0.5;
        memcpy(z, x, sizeof(double) * (size_t)nx);
        model_output_t out;
        if (form == 2) { /* z's q_(k-1) = q at enable, d = 0 */
            for (int i = 0; i < nu; i++) z[nx + i] = x[1 + i];
            rm.model.output(&rm.model, x, &tau, NULL, &out);
            assert_int_equal(alpha_enable(&a, x[0], x[d->n], out.strain, out.num_strain, 0, 0), 0);
        } else {
            /* passive: s_0 = u_prev - c e_prev with e_prev from enable (reference 0) */
            assert_int_equal(alpha_enable_modal(&a, x[0], x[d->n], x + 1, x + d->n + 1, 0, 0), 0);
            if (form == 0) {
                double c = 2 * 10 / (2 * 0.02 + T_S), cq[MAXZ], cv[MAXZ], qa = 0;
                alpha_rows(fp, 0.8, cq, cv);
                for (int j = 0; j < nx; j++) qa += cq[j] * x[j];
                z[nx] = -c * (0 - qa);
            }
        }
        double worst = 0;
        for (int k = 0; k < 2000; k++) {
            int rc;
            if (form == 2) {
                rm.model.output(&rm.model, x, &tau, NULL, &out);
                rc = alpha_step(&a, PERIOD_US, x[0], x[d->n], out.strain, out.num_strain, 0, &tau);
            } else {
                rc = alpha_step_modal(&a, PERIOD_US, x[0], x[d->n], x + 1, x + d->n + 1, 0, &tau);
            }
            assert_int_equal(rc, 0);
            double xn[MAXZ], zn[MAXZ], scale = 0;
            for (int i = 0; i < nx; i++) {
                xn[i] = gam[i] * tau;
                for (int j = 0; j < nx; j++) xn[i] += phi[i * nx + j] * x[j];
            }
            for (int i = 0; i < n; i++) {
                zn[i] = 0;
                for (int j = 0; j < n; j++) zn[i] += acl[i * n + j] * z[j];
            }
            memcpy(x, xn, sizeof(double) * (size_t)nx);
            memcpy(z, zn, sizeof(double) * (size_t)n);
            for (int i = 0; i < nx; i++) scale = fmax(scale, fabs(z[i]));
            for (int i = 0; i < nx; i++) worst = fmax(worst, fabs(x[i] - z[i]) / scale);
        }
        print_message("# difference equation, form %s%s: max rel. deviation from the matrix %.1e\n", p.form,
                      form == 2   ? " (gauge rates)"
                      : form == 1 ? " (true rates)"
                                  : "",
                      worst);
        assert_true(worst < 1e-9);
    }

    /* bumpless: enabled with a torque applied and an error already there, the first output is
     * that torque decayed by the filter pole (no kick), and with the error constant it decays */
    alpha_params_t p = law_params(0.8, 10);
    init_law(&a, &p, fp);
    double qf[3] = { 0.01, 0, 0 }, qfd[3] = { 0 }, tau;
    assert_int_equal(alpha_enable_modal(&a, 0.1, 0, qf, qfd, 0.5, 2.0), 0);
    double pole = (2 * 0.02 - T_S) / (2 * 0.02 + T_S);
    assert_int_equal(alpha_step_modal(&a, PERIOD_US, 0.1, 0, qf, qfd, 0.5, &tau), 0);
    assert_float_equal(tau, 2.0 * pole, 1e-12);
    assert_int_equal(alpha_step_modal(&a, PERIOD_US, 0.1, 0, qf, qfd, 0.5, &tau), 0);
    assert_float_equal(tau, 2.0 * pole * pole, 1e-12);
    /* the clamp */
    p.torque_limit = 3;
    init_law(&a, &p, fp);
    assert_int_equal(alpha_enable_modal(&a, 0, 0, qf, qfd, NAN, 0), 0);
    assert_int_equal(alpha_step_modal(&a, PERIOD_US, 0, 0, qf, qfd, 1.0, &tau), 0);
    assert_float_equal(tau, 3, 0);
    assert_int_equal(a.status.saturated, 1);
}

/* Target 14b: TAB 7.1, linear, 3 cp modes, C(s) = 10 s/(1 + 0.02 s) on r - q_alpha, pi/2 step.
 * Without friction alpha = 0.5 and 0.8 are stable and alpha = 0.9 unstable (at K = 5 too, and
 * for every K in 0.5-50); with b_m = 0.05, B_ff = kappa_e K_ff, alpha = 0.8 is stable, and
 * alpha = 0.9 stable at K = 5 and unstable at K = 10 (digest §5.1 table, continuous time; here
 * at 1 kHz with the ZOH). Decided twice, from the closed-loop eigenvalues and from a CVODE run
 * (sim_stable); the two must agree, and the run's late rate (ln of the peak energy over the last
 * second to that over the second before, / 2) must match the eigenvalues' ln(radius)/T within
 * 15 %. From rest without friction q_alpha ends exactly at r (1e-6).
 * The digest's numbers are continuous-time and computed by the digest ([X], not the thesis's):
 * tip overshoot within 1.5 points; the tip's 2 % settling within 10 %, not less, because the
 * 1 kHz sampling moves alpha = 0.8's slowest pole from -3.42 to -2.53 1/s (0.824 s here; the same
 * loop sampled at 10 kHz gives the digest's 0.756 s); the frictionless K = 5 growth rate +0.81 1/s
 * against this loop's eigenvalues at 10 kHz, within 2 %. */
static void target_14b(void **unused)
{
    static rig_model_t rm;
    static alpha_t a;
    /* the digest's continuous-time numbers (§5.1 table, [X]): tip overshoot %, tip 2 % settling s,
     * growth rate 1/s; NAN where it gives none */
    const struct {
        double alpha, k;
        int friction, stable;
        double overshoot, settling2, rate;
    } cases[] = {
        { 0.5, 10, 0, 1, 36, 1.03, NAN }, { 0.8, 10, 0, 1, 35, 0.76, NAN }, { 0.9, 10, 0, 0, NAN, NAN, NAN },
        { 0.9, 5, 0, 0, NAN, NAN, 0.81 }, { 0.8, 10, 1, 1, 30, 0.61, NAN }, { 0.9, 5, 1, 1, 27, NAN, NAN },
        { 0.9, 10, 1, 0, NAN, NAN, NAN },
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        load(&rm, cases[c].friction, 3);
        double acl[MAXZ * MAXZ], rate;
        int n = closed_loop_passive(&rm.p.flexarm, cases[c].alpha, cases[c].k, 0.02, T_S, acl);
        double rho = spectral_radius(n, acl, 1, T_S, &rate);
        int eig_stable = rho < 1;
        alpha_params_t p = law_params(cases[c].alpha, cases[c].k);
        p.force = true;
        init_law(&a, &p, &rm.p.flexarm);
        run_t r = run(&rm, &a, SOURCE_GAUGES, eig_stable ? 5 : 8, 0);
        int sim_ok = sim_stable(&r);
        print_message("# target 14b %s alpha %.1f K %2.0f: eig radius %.6f (rate %+.3f 1/s) %s; "
                      "run E late/early %.1e (rate %+.3f 1/s) %s; tip overshoot %.1f %%, settling 5 %% %.3f s, "
                      "2 %% %.3f s; peak torque %.0f N m, final q_alpha %.4f\n",
                      cases[c].friction ? "friction    " : "frictionless", cases[c].alpha, cases[c].k, rho, rate,
                      eig_stable ? "stable" : "UNSTABLE", r.e_late / r.e_early, r.rate, sim_ok ? "stable" : "UNSTABLE",
                      r.overshoot, r.settling, r.settling2, r.peak_torque, r.final_q_alpha);
        assert_int_equal(eig_stable, sim_ok);
        assert_int_equal(eig_stable, cases[c].stable);
        assert_float_equal(r.rate, rate, 0.15 * fabs(rate));
        if (eig_stable && !cases[c].friction) /* frictionless: the final value is exact */
            assert_float_equal(r.final_q_alpha, STEP_REF, 1e-6);
        /* the digest's continuous-time numbers, within what 1 kHz sampling and the ZOH move them */
        if (!isnan(cases[c].overshoot)) assert_float_equal(r.overshoot, cases[c].overshoot, 1.5);
        if (!isnan(cases[c].settling2)) assert_float_equal(r.settling2, cases[c].settling2, 0.10 * cases[c].settling2);
        if (!isnan(cases[c].rate)) { /* continuous-time limit: the same loop sampled at 10 kHz */
            double rate_ct;
            n = closed_loop_passive(&rm.p.flexarm, cases[c].alpha, cases[c].k, 0.02, 1e-4, acl);
            spectral_radius(n, acl, 1, 1e-4, &rate_ct);
            print_message("# target 14b: growth rate at 10 kHz %.3f 1/s (digest, continuous: %.2f)\n", rate_ct,
                          cases[c].rate);
            assert_float_equal(rate_ct, cases[c].rate, 0.02 * cases[c].rate);
        }
    }
    /* the digest: frictionless alpha = 0.9 is unstable for every K tested (0.5-50); so here,
     * eigenvalues only, at 1 kHz */
    load(&rm, 0, 3);
    const double gains[] = { 0.5, 1, 2, 5, 10, 20, 50 };
    for (size_t i = 0; i < sizeof gains / sizeof gains[0]; i++) {
        double acl[MAXZ * MAXZ], rate;
        int n = closed_loop_passive(&rm.p.flexarm, 0.9, gains[i], 0.02, T_S, acl);
        double rho = spectral_radius(n, acl, 1, T_S, &rate);
        print_message("# target 14b frictionless alpha 0.9 K %4.1f: eig radius %.6f (rate %+.3f 1/s)\n", gains[i], rho,
                      rate);
        assert_true(rho > 1);
    }
}

/* The gauge estimate against the true modal state: the tip settling time (5 % band of
 * L theta + v(L) about L pi/2) within 10 %.
 * (a) Target setting: frictionless 3-mode plant, 3-mode law: the fit is exact, the runs agree.
 * (b) Spillover: a 5-mode plant with the rig file's damping (b_m = 0.05, kappa_e = 0.001) under
 *     the 3-mode law, 1e-6 strain noise; the true-state run feeds the plant's first 3 modal
 *     coordinates. Also decided by the eigenvalues, with the q_alpha the law really sees: its
 *     row over the plant's modes probed through alpha_estimate on the plant's own strains.
 * (c) The same spillover without any damping is unstable (the fit reads modes 4-5 into v(L)
 *     with tens of times their true weight, and an undamped mode tolerates no non-passive
 *     feedback): eigenvalues and run agree on that too. */
static double seen_row(const rig_model_t *plant, alpha_t *a, double alpha, double *cq)
{
    const flexarm_params_t *fp = &plant->p.flexarm;
    const flexarm_derived_t *d = &fp->d;
    double x[MODEL_MAX_X] = { 0 }, tau = 0, qf[FLEXARM_MAX_MODES], worst = 0;
    model_output_t out;
    for (int j = 0; j < d->nx; j++) cq[j] = 0;
    cq[0] = 1;
    for (int j = 0; j < d->nu; j++) {
        x[1 + j] = 1;
        plant->model.output(&plant->model, x, &tau, NULL, &out);
        x[1 + j] = 0;
        cq[1 + j] = alpha / fp->beam_length * alpha_estimate(a, out.strain, out.num_strain, qf);
        worst = fmax(worst, fabs(cq[1 + j] / (alpha / fp->beam_length * d->phi_l[j])));
    }
    return worst; /* the largest ratio seen/true of a mode's weight in q_alpha */
}

static void gauges_vs_true_state(void **unused)
{
    static rig_model_t plant, law_model;
    static alpha_t a;
    const struct {
        int modes, friction;
        double alpha, noise;
        int stable;
    } cases[] = {
        { 3, 0, 0.5, 0, 1 }, { 3, 0, 0.8, 0, 1 }, { 5, 1, 0.5, 1e-6, 1 }, { 5, 1, 0.8, 1e-6, 1 }, { 5, 0, 0.5, 0, 0 },
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        load(&plant, cases[c].friction, cases[c].modes);
        load(&law_model, cases[c].friction, 3); /* the law's model: 3 cp modes */
        alpha_params_t p = law_params(cases[c].alpha, 10);
        init_law(&a, &p, &law_model.p.flexarm);
        double cq[MAXZ], acl[MAXZ * MAXZ], rate;
        double ratio = seen_row(&plant, &a, cases[c].alpha, cq);
        int n = closed_loop_passive_row(&plant.p.flexarm, cq, 10, 0.02, T_S, acl);
        double rho = spectral_radius(n, acl, 1, T_S, &rate);
        run_t est = run(&plant, &a, SOURCE_GAUGES, 4, cases[c].noise);
        print_message("# gauges vs true state, plant %d modes%s, alpha %.1f%s: eig radius %.6f %s, run %s",
                      cases[c].modes, cases[c].friction ? " damped" : " undamped", cases[c].alpha,
                      cases[c].noise > 0 ? ", 1e-6 strain noise" : "", rho, rho < 1 ? "stable" : "UNSTABLE",
                      sim_stable(&est) ? "stable" : "UNSTABLE");
        assert_int_equal(rho < 1, sim_stable(&est));
        assert_int_equal(rho < 1, cases[c].stable);
        if (!cases[c].stable) {
            print_message(" (max weight seen/true %.1f)\n", ratio);
            assert_true(ratio > 10);
            continue;
        }
        init_law(&a, &p, &law_model.p.flexarm);
        run_t truth = run(&plant, &a, SOURCE_MODAL, 4, 0);
        print_message("; tip settling %.3f s vs %.3f s true (%+.1f %%), overshoot %.1f %% vs %.1f %%\n", est.settling,
                      truth.settling, 100 * (est.settling / truth.settling - 1), est.overshoot, truth.overshoot);
        assert_true(truth.settling > 0.2 && truth.settling < 3);
        assert_float_equal(est.settling, truth.settling, 0.10 * truth.settling);
    }
}

/* The pd form (kp = 5 N m/rad, kd = 1.5 N m s/rad [chosen here]) with rates from the gauges'
 * filtered difference: eigenvalues and the run agree, stable at alpha = 0.8, and the tip
 * settling within 10 % of the true-rate run. */
static void pd_form(void **unused)
{
    static rig_model_t rm;
    static alpha_t a;
    load(&rm, 0, 3);
    const double alphas[] = { 0.5, 0.8 };
    for (int i = 0; i < 2; i++) {
        alpha_params_t p = law_params(alphas[i], 10);
        snprintf(p.form, sizeof p.form, "pd");
        p.kp = 5;
        p.kd = 1.5;
        double acl[MAXZ * MAXZ], rate_true, rate_gauge;
        int n = closed_loop_pd(&rm.p.flexarm, alphas[i], p.kp, p.kd, 0, p.rate_cutoff_hz, acl);
        double rho_true = spectral_radius(n, acl, 0, T_S, &rate_true);
        n = closed_loop_pd(&rm.p.flexarm, alphas[i], p.kp, p.kd, 1, p.rate_cutoff_hz, acl);
        double rho_gauge = spectral_radius(n, acl, 0, T_S, &rate_gauge);
        init_law(&a, &p, &rm.p.flexarm);
        run_t truth = run(&rm, &a, SOURCE_MODAL, 5, 0);
        init_law(&a, &p, &rm.p.flexarm);
        run_t est = run(&rm, &a, SOURCE_GAUGES, 5, 0);
        print_message("# pd alpha %.1f: eig radius %.6f (true rates), %.6f (gauge rates, %g Hz filter); "
                      "run E late/early %.1e / %.1e; tip settling %.3f s vs %.3f s true, overshoot %.0f %%\n",
                      alphas[i], rho_true, rho_gauge, p.rate_cutoff_hz, truth.e_late / truth.e_early,
                      est.e_late / est.e_early, est.settling, truth.settling, est.overshoot);
        assert_int_equal(rho_true < 1, sim_stable(&truth));
        assert_int_equal(rho_gauge < 1, sim_stable(&est));
        assert_true(rho_gauge < 1);
        assert_float_equal(est.settling, truth.settling, 0.10 * truth.settling);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(config_fields),        cmocka_unit_test(alpha_c_refusal),
        cmocka_unit_test(rejects_bad_params),   cmocka_unit_test(gauge_estimate),
        cmocka_unit_test(difference_equation),  cmocka_unit_test(target_14b),
        cmocka_unit_test(gauges_vs_true_state), cmocka_unit_test(pd_form),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
