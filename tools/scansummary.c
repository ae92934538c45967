/* scansummary.c - rig-scansummary: how well the probe holder followed an expert's scan, from a
 * run's logs.
 *
 *   rig-scansummary --log LOG [--states STATES] [--prefix P] [--target-prefix P] [--settle S]
 *                   [--engage-settle S] [--config RIG.yaml [--set KEY=VALUE]...]
 *                   [--interp catmull-rom|slerp] [--window rect|hann] [--json FILE]
 *                   [--series FILE.csv] [--spectrum FILE.csv]
 *
 * The expert's stream is LOG's RIG_PROBE_TARGET (under --target-prefix, default --prefix: a
 * relayed run names the expert's own channel, EXPERT_), the states STATES' RIG_STATE (default
 * LOG; in lockstep pass the plant's lossless states.lcm). The figures:
 *
 * - The held error (as before): each state against the target in force at its utime (the latest
 *   with utime <= the state's), the achieved orientation RIG_STATE aux psi, theta, phi, from the
 *   first state within the law's 5 deg engagement cone with engage set (the engagement).
 * - The error against the expert's motion: the stream's samples (their utime) interpolated to
 *   each state's utime on SO(3) (--interp: Catmull-Rom, the default, a cubic on the rotation
 *   relative to the previous sample's, or slerp; lib/sim/rotation_interp.h; the last sample held
 *   after the stream ends) against the robot's probe frame from its joints R1-R3 through the
 *   direct model (lib/sim/probe_geometry.h, alpha from --config's model.geometry.alpha, else the
 *   seed's 22.5 deg, checked against the aux angles the plant computed), RMS and peak over the
 *   states from the engagement + ENGAGE_SETTLE (default 1.5 s) to the end; the held error over
 *   the same states beside it.
 * - The joint acceleration spectrum over that same stretch: the states' velocities on a uniform
 *   grid at the states' period (linear between states, for a real-time log missing some),
 *   differenced (a[i] = (v[i] - v[i-1]) / period), the mean removed, windowed (--window: rect,
 *   the default and the issue's, or Hann), zero-padded to a power of two, a radix-2 FFT (lib/sim/spectrum.h);
 *   per joint the mean square in 90-110 Hz (the teleop's 100 Hz steps) over that in 0.1-10 Hz
 *   (the intended motion), the same from 10 Hz to Nyquist (a jittered stream's steps spread out
 *   of the 100 Hz band), and the peak |acceleration| and |velocity|; the worst joints named.
 * - The contact-force error: |measured - set-point| over the last SETTLE seconds (default 1) of
 *   the run, where the force loop has had time to settle after T's approach to the skin.
 *
 * One line, e.g. (wrapped here)
 *   probe scan: orientation error RMS 0.703 deg, max 2.350 deg (from 0.00 s, 8001 states) | contact force
 *   error RMS 0.002 N, max 0.004 N (last 1.0 s, set-point 3.00 N) | vs the expert's motion (catmull-rom)
 *   from 1.50 s: RMS 0.687 deg, peak 1.407 deg (held: RMS 0.617, peak 1.407) | acceleration 90-110 Hz /
 *   0.1-10 Hz (rect): R1 85.3x, R2 24.5x, R3 97.5x, T 2.18x, worst R3; above 10 Hz worst R3 101x
 * --json FILE: the same figures; --series FILE: per state from the first target, t (s from the
 * first state), the error against the expert's motion and the held error (deg); --spectrum
 * FILE: per frequency bin, the PSD of each joint's acceleration ((unit/s^2)^2/Hz).
 *
 * Exit status: 0 ok, 1 no states, no targets, never engaged, no state after the settle time,
 * joints or aux angles that do not fit the probe model, or a log error, 2 usage or a --config that does
 * not load or is not the probe holder. */
#include <getopt.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "core/bus.h"
#include "core/logread.h"
#include "core/msg.h"
#include "rig/rig_config.h"
#include "sim/probe_geometry.h"
#include "sim/rotation_interp.h"
#include "sim/spectrum.h"
#include "rig_probe_target_t.h"

#define PROGRAM "rig-scansummary"
#define ENGAGE_ANGLE (5 * M_PI / 180)
#define DEG (180 / M_PI)
#define SEED_ALPHA (22.5 / DEG)  /* the seed's angle between successive axes (probe.md) */
#define AUX_TOLERANCE 1e-6       /* rad: the plant's aux angles vs this direct model (rounding: 1e-15) */
#define LOW_BAND_HZ 0.1, 10.0    /* the intended motion */
#define HIGH_BAND_HZ 90.0, 110.0 /* around the teleop's 100 Hz */
#define BROADBAND_FROM_HZ 10.0   /* to the Nyquist frequency: a jittered stream's steps are not at 100 Hz */
#define MAX_SETS 32

typedef struct {
    int64_t utime, seq;
    double q[3];              /* R1, R2, R3 */
    double psi, theta, phi;   /* aux: the plant's direct model */
    double force;             /* force0, NaN when none */
    double v[MSG_MAX_JOINTS]; /* every joint's velocity */
} state_t;

typedef struct {
    int64_t utime, order; /* ORDER (position in the log) breaks utime ties: the later one stands */
    double psi, theta, phi, force;
    bool engage;
} target_t;

typedef struct {
    state_t *s;
    size_t n, cap;
    int joints; /* of the first state */
    char name[MSG_MAX_JOINTS][MSG_NAME_LEN];
    int r[3]; /* indices of R1, R2, R3 */
} states_t;

typedef struct {
    target_t *t;
    size_t n, cap;
} targets_t;

static int grow(void **v, size_t *cap, size_t n, size_t size)
{
    if (n < *cap) return 0;
    size_t c = *cap ? 2 * *cap : 4096;
    void *p = realloc(*v, c * size);
    if (!p) return -1;
    *v = p, *cap = c;
    return 0;
}

static int by_utime_then_seq(const void *a, const void *b)
{
    const state_t *x = a, *y = b;
    return x->utime != y->utime ? (x->utime > y->utime) - (x->utime < y->utime) : (x->seq > y->seq) - (x->seq < y->seq);
}

static int by_utime_then_order(const void *a, const void *b)
{
    const target_t *x = a, *y = b;
    return x->utime != y->utime ? (x->utime > y->utime) - (x->utime < y->utime)
                                : (x->order > y->order) - (x->order < y->order);
}

/* The state M adds to ST: the joints named R1-R3 found in the first one, the same joints after.
 * -1 after a message, -2 out of memory. */
static int add_state(states_t *st, const msg_state_t *m, const char *path)
{
    if (st->n == 0) {
        st->joints = m->num_joints;
        for (int j = 0; j < m->num_joints; j++) snprintf(st->name[j], MSG_NAME_LEN, "%s", m->joint_name[j]);
        for (int a = 0; a < 3; a++) {
            char want[3] = { 'R', (char)('1' + a), 0 };
            st->r[a] = -1;
            for (int j = 0; j < m->num_joints; j++)
                if (!strcmp(m->joint_name[j], want)) st->r[a] = j;
            if (st->r[a] < 0) {
                fprintf(stderr, PROGRAM ": %s: RIG_STATE has no joint %s (the probe holder's R1, R2, R3)\n", path,
                        want);
                return -1;
            }
        }
    } else if (m->num_joints != st->joints) {
        fprintf(stderr, PROGRAM ": %s: state seq %" PRId64 " has %d joints, the first had %d\n", path, m->seq,
                (int)m->num_joints, st->joints);
        return -1;
    }
    if (grow((void **)&st->s, &st->cap, st->n, sizeof *st->s)) return -2;
    state_t *s = &st->s[st->n++];
    s->utime = m->utime, s->seq = m->seq;
    for (int a = 0; a < 3; a++) s->q[a] = m->position[st->r[a]];
    s->psi = m->aux[0], s->theta = m->aux[1], s->phi = m->aux[2];
    s->force = m->num_force ? m->force[0] : NAN;
    for (int j = 0; j < m->num_joints; j++) s->v[j] = m->velocity[j];
    return 0;
}

/* Reads CHANNEL's messages from PATH: states (into ST) or targets (into TG). */
static int read_log(const char *path, const char *channel, states_t *st, targets_t *tg)
{
    char err[ERR_LEN];
    logread_t *log = logread_open(path, err);
    if (!log) {
        fprintf(stderr, PROGRAM ": %s\n", err);
        return -1;
    }
    logread_event_t ev;
    int rc = 0;
    while (!rc && logread_next(log, &ev) == 1) {
        if (strcmp(ev.channel, channel) != 0) continue;
        if (st) {
            static msg_state_t m;
            if (!msg_state_decode(&m, ev.data, (int)ev.datalen) && m.num_aux >= 3) rc = add_state(st, &m, path);
        } else {
            rig_probe_target_t m;
            if (msg_probe_target_decode(&m, ev.data, (int)ev.datalen)) continue;
            if (grow((void **)&tg->t, &tg->cap, tg->n, sizeof *tg->t)) rc = -2;
            else
                tg->t[tg->n] = (target_t){ m.utime, (int64_t)tg->n, m.psi, m.theta, m.phi, m.contact_force, m.engage },
                tg->n++;
        }
    }
    /* the samples before damage are good: say where it starts and go on with them */
    if (logread_damaged(log)) fprintf(stderr, PROGRAM ": %s\n", logread_damage(log, err));
    logread_close(log);
    if (rc) {
        if (rc == -2) fprintf(stderr, PROGRAM ": %s: out of memory for its %s\n", path, channel);
        return -1;
    }
    /* in time order, once each: lockstep republishes a state while it waits; of targets dated
     * alike the later one stands */
    size_t kept = 0;
    if (st) {
        qsort(st->s, st->n, sizeof *st->s, by_utime_then_seq);
        for (size_t i = 0; i < st->n; i++)
            if (!kept || st->s[i].seq != st->s[kept - 1].seq) st->s[kept++] = st->s[i];
        st->n = kept;
    } else {
        qsort(tg->t, tg->n, sizeof *tg->t, by_utime_then_order);
        for (size_t i = 0; i < tg->n; i++) {
            if (kept && tg->t[i].utime == tg->t[kept - 1].utime) kept--;
            tg->t[kept++] = tg->t[i];
        }
        tg->n = kept;
    }
    return 0;
}

static void rotation_of(double psi, double theta, double phi, double r[3][3])
{
    probe_rotation_of_euler((probe_euler_t){ psi, theta, phi }, r);
}

typedef struct {
    double sum2, max;
    size_t n;
} error_stats_t;

static void add_error(error_stats_t *e, double a) { e->sum2 += a * a, e->max = fmax(e->max, a), e->n++; }

static double rms_deg(const error_stats_t *e) { return e->n ? sqrt(e->sum2 / (double)e->n) * DEG : NAN; }

typedef struct {
    double ratio, low_rms, high_rms, peak_acceleration, peak_velocity;
    double broadband_ratio, broadband_rms; /* BROADBAND_FROM_HZ .. Nyquist, over the low band */
} joint_spectrum_t;

typedef struct {
    size_t samples, nfft, filled; /* filled: grid points inside a gap of the states (> 1.5 periods) */
    double period_s;
    double *psd[MSG_MAX_JOINTS]; /* nfft / 2 + 1 each */
    joint_spectrum_t joint[MSG_MAX_JOINTS];
    int worst, worst_broadband;
} spectrum_t;

static int by_value(const void *a, const void *b)
{
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

/* The acceleration spectrum of every joint over the states S[from..N-1]. -1 after a message. */
static int acceleration_spectrum(const states_t *st, size_t from, spectrum_window_t window, spectrum_t *out)
{
    const state_t *s = st->s + from;
    size_t n = st->n - from;
    if (n < 2) {
        fprintf(stderr, PROGRAM ": %zu state after the settle time: too few for a spectrum\n", n);
        return -1;
    }
    int64_t *steps = malloc((n - 1) * sizeof *steps);
    if (!steps) return -1;
    for (size_t i = 1; i < n; i++) steps[i - 1] = s[i].utime - s[i - 1].utime;
    qsort(steps, n - 1, sizeof *steps, by_value);
    int64_t period = steps[(n - 2) / 2]; /* the median (the lower middle one): a real-time log may miss a few */
    free(steps);
    if (period <= 0) {
        fprintf(stderr, PROGRAM ": the states' period is %" PRId64 " us\n", period);
        return -1;
    }
    size_t grid = (size_t)((s[n - 1].utime - s[0].utime) / period) + 1, samples = grid - 1;
    size_t nfft = spectrum_length(samples);
    if (samples < 3 || !nfft) {
        fprintf(stderr, PROGRAM ": %zu accelerations after the settle time: too few for a spectrum\n", samples);
        return -1;
    }
    double *v = malloc(grid * sizeof *v), *a = malloc(samples * sizeof *a), *re = malloc(nfft * sizeof *re),
           *im = malloc(nfft * sizeof *im);
    int rc = v && a && re && im ? 0 : -1;
    *out = (spectrum_t){ .samples = samples, .nfft = nfft, .period_s = (double)period * 1e-6 };
    for (int j = 0; !rc && j < st->joints; j++) {
        double peak_v = 0;
        for (size_t i = 0; i < n; i++) peak_v = fmax(peak_v, fabs(s[i].v[j]));
        size_t k = 0;
        for (size_t i = 0; i < grid; i++) { /* the velocity at grid time i, linear between states */
            int64_t t = s[0].utime + (int64_t)i * period;
            while (k + 2 < n && s[k + 1].utime <= t) k++;
            const state_t *p = &s[k], *q = &s[k + 1];
            double f = fmin(fmax((double)(t - p->utime) / (double)(q->utime - p->utime), 0), 1);
            v[i] = p->v[j] + f * (q->v[j] - p->v[j]);
            if (j == 0 && f > 0 && f < 1 && q->utime - p->utime > 3 * period / 2) out->filled++;
        }
        double peak_a = 0;
        for (size_t i = 1; i < grid; i++) {
            a[i - 1] = (v[i] - v[i - 1]) / out->period_s;
            peak_a = fmax(peak_a, fabs(a[i - 1]));
        }
        out->psd[j] = malloc((nfft / 2 + 1) * sizeof *out->psd[j]);
        if (!out->psd[j] || !spectrum_psd(a, samples, out->period_s, window, re, im, out->psd[j])) {
            rc = -1;
            break;
        }
        double lo = spectrum_band(out->psd[j], nfft, out->period_s, LOW_BAND_HZ);
        double hi = spectrum_band(out->psd[j], nfft, out->period_s, HIGH_BAND_HZ);
        double bb = spectrum_band(out->psd[j], nfft, out->period_s, BROADBAND_FROM_HZ, 0.5 / out->period_s);
        out->joint[j] = (joint_spectrum_t){ lo > 0 ? hi / lo : INFINITY, sqrt(lo), sqrt(hi), peak_a, peak_v,
                                            lo > 0 ? bb / lo : INFINITY, sqrt(bb) };
        if (out->joint[j].ratio > out->joint[out->worst].ratio) out->worst = j;
        if (out->joint[j].broadband_ratio > out->joint[out->worst_broadband].broadband_ratio) out->worst_broadband = j;
    }
    if (rc) fprintf(stderr, PROGRAM ": the spectrum of %zu accelerations: out of memory\n", samples);
    free(v), free(a), free(re), free(im);
    return rc;
}

static void usage(FILE *f)
{
    fprintf(f, "usage: " PROGRAM " --log LOG [--states STATES] [--prefix P] [--target-prefix P] [--settle S]\n"
               "         [--engage-settle S] [--config RIG.yaml [--set KEY=VALUE]...] [--interp catmull-rom|slerp]\n"
               "         [--window rect|hann] [--json FILE] [--series FILE.csv] [--spectrum FILE.csv]\n"
               "How well the probe followed the expert's scan: the orientation error held and against the expert's\n"
               "motion, the joint acceleration spectrum (90-110 Hz over 0.1-10 Hz), the contact-force error.\n");
}

/* JSON has no infinity: a band with no energy at all gives null. */
static void json_number(FILE *f, double x)
{
    if (isfinite(x)) fprintf(f, "%.9g", x);
    else fputs("null", f);
}

static FILE *open_out(const char *path)
{
    FILE *f = fopen(path, "w");
    if (!f) fprintf(stderr, PROGRAM ": cannot write %s\n", path);
    return f;
}

typedef struct {
    const char *log, *states, *prefix, *target_prefix, *json, *config, *series, *spectrum;
    const char *sets[MAX_SETS];
    size_t num_sets;
    double settle, engage_settle;
    rotation_interp_t interp;
    spectrum_window_t window;
} options_t;

/* The names of the enums' values, in their order. */
static const char *const interp_names[2] = { [ROTATION_SLERP] = "slerp", [ROTATION_CATMULL_ROM] = "catmull-rom" };
static const char *const window_names[2] = { [SPECTRUM_RECT] = "rect", [SPECTRUM_HANN] = "hann" };

/* Which of NAMES VALUE is, or -1 after a message naming OPTION. */
static int name_index(const char *option, const char *value, const char *const names[2])
{
    for (int i = 0; i < 2; i++)
        if (!strcmp(value, names[i])) return i;
    fprintf(stderr, PROGRAM ": %s %s: %s or %s\n", option, value, names[0], names[1]);
    return -1;
}

/* 0 to go on, else the exit status (0 after --help). */
static int parse(int argc, char **argv, options_t *o)
{
    int k;
    *o = (options_t){ .prefix = "", .settle = 1.0, .engage_settle = 1.5, .interp = ROTATION_CATMULL_ROM };
    static const struct option opts[] = {
        { "log", 1, 0, 'l' },           { "states", 1, 0, 's' }, { "prefix", 1, 0, 'p' },
        { "target-prefix", 1, 0, 'P' }, { "settle", 1, 0, 't' }, { "engage-settle", 1, 0, 'e' },
        { "config", 1, 0, 'c' },        { "set", 1, 0, 'S' },    { "interp", 1, 0, 'i' },
        { "window", 1, 0, 'w' },        { "json", 1, 0, 'j' },   { "series", 1, 0, 'r' },
        { "spectrum", 1, 0, 'f' },      { "help", 0, 0, 'h' },   { 0, 0, 0, 0 }
    };
    for (int c; (c = getopt_long(argc, argv, "", opts, NULL)) != -1;) {
        switch (c) {
        case 'l': o->log = optarg; break;
        case 's': o->states = optarg; break;
        case 'p': o->prefix = optarg; break;
        case 'P': o->target_prefix = optarg; break;
        case 't': o->settle = atof(optarg); break;
        case 'e': o->engage_settle = atof(optarg); break;
        case 'c': o->config = optarg; break;
        case 'S':
            if (o->num_sets == MAX_SETS) {
                fprintf(stderr, PROGRAM ": more than %d --set\n", MAX_SETS);
                return 2;
            }
            o->sets[o->num_sets++] = optarg;
            break;
        case 'i':
            if ((k = name_index("--interp", optarg, interp_names)) < 0) return 2;
            o->interp = (rotation_interp_t)k;
            break;
        case 'w':
            if ((k = name_index("--window", optarg, window_names)) < 0) return 2;
            o->window = (spectrum_window_t)k;
            break;
        case 'j': o->json = optarg; break;
        case 'r': o->series = optarg; break;
        case 'f': o->spectrum = optarg; break;
        case 'h': usage(stdout); return -1;
        default: usage(stderr); return 2;
        }
    }
    if (!o->log || optind < argc || !(o->settle > 0) || !(o->engage_settle >= 0) || (o->num_sets && !o->config)) {
        usage(stderr);
        return 2;
    }
    if (!o->target_prefix) o->target_prefix = o->prefix;
    if (!o->states) o->states = o->log;
    return 0;
}

/* The angle between the probe holder's axes: --config's model.geometry.alpha, else the seed's. */
static int geometry_alpha(const options_t *o, double *alpha)
{
    *alpha = SEED_ALPHA;
    if (!o->config) return 0;
    static rig_config_t cfg;
    char err[ERR_LEN];
    if (rig_config_load(&cfg, o->config, o->sets, o->num_sets, err)) {
        fprintf(stderr, PROGRAM ": %s\n", err);
        return -1;
    }
    if (strcmp(cfg.model_kind, "probe") != 0) {
        fprintf(stderr, PROGRAM ": %s: rig.model is %s, not the probe holder (probe)\n", o->config, cfg.model_kind);
        return -1;
    }
    *alpha = cfg.model.p.probe.alpha;
    return 0;
}

/* The robot's frame of each state from its joints, checked against the plant's own direct model
 * (aux): a wrong alpha would measure another robot. */
static int robot_frames(const states_t *st, double alpha, const char *path, double (*robot)[3][3])
{
    for (size_t i = 0; i < st->n; i++) {
        const state_t *s = &st->s[i];
        double aux[3][3];
        probe_rotation(alpha, s->q, robot[i]);
        rotation_of(s->psi, s->theta, s->phi, aux);
        double off = so3_angle(aux, robot[i]);
        if (!(off <= AUX_TOLERANCE)) {
            fprintf(stderr,
                    PROGRAM ": %s: state seq %" PRId64 ": the direct model of R1-R3 with alpha = %.6g rad is %.3g deg "
                            "from the plant's aux psi, theta, phi: not this rig's geometry (--config RIG.yaml)\n",
                    path, s->seq, alpha, off * DEG);
            return -1;
        }
    }
    return 0;
}

typedef struct {
    error_stats_t whole;          /* held target vs aux, from the engagement */
    error_stats_t expert, held;   /* vs the robot's frame, from engagement + settle */
    double fsum2, fmax, setpoint; /* contact force, the last SETTLE s */
    size_t nf;
    int64_t engaged_at; /* -1: never */
    size_t from;        /* the first state of the settled stretch; N: none */
} tracking_t;

/* Every state against the expert's stream; the per-state errors to SERIES when given. */
static void track(const options_t *o, const states_t *st, const double (*robot)[3][3], const targets_t *tg,
                  const rotation_knot_t *knots, FILE *series, tracking_t *out)
{
    const state_t *s = st->s;
    const target_t *t = tg->t;
    size_t ns = st->n, nt = tg->n, k = 0;
    int64_t end = s[ns - 1].utime;
    *out = (tracking_t){ .setpoint = NAN, .engaged_at = -1, .from = ns };
    for (size_t i = 0; i < ns; i++) {
        while (k + 1 < nt && t[k + 1].utime <= s[i].utime) k++;
        if (t[k].utime > s[i].utime) continue; /* before the first target */
        double aux[3][3], x[3][3];
        rotation_of(s[i].psi, s[i].theta, s[i].phi, aux);
        double a = so3_angle(knots[k].r, aux), h = so3_angle(knots[k].r, robot[i]);
        if (out->engaged_at < 0 && t[k].engage && a < ENGAGE_ANGLE) out->engaged_at = s[i].utime;
        if (out->engaged_at >= 0) add_error(&out->whole, a);
        if (k + 1 < nt) rotation_interp_at(knots, nt, k, (double)(s[i].utime - t[0].utime) * 1e-6, o->interp, x);
        else memcpy(x, knots[nt - 1].r, sizeof x); /* the stream has ended: its last sample stands */
        double ex = so3_angle(x, robot[i]);
        if (out->engaged_at >= 0 && s[i].utime >= out->engaged_at + (int64_t)llround(o->engage_settle * 1e6)) {
            if (out->from == ns) out->from = i;
            add_error(&out->expert, ex);
            add_error(&out->held, h);
        }
        if (series) fprintf(series, "%.6f,%.9g,%.9g\n", (double)(s[i].utime - s[0].utime) * 1e-6, ex * DEG, h * DEG);
        if (s[i].utime >= end - (int64_t)(o->settle * 1e6) && isfinite(s[i].force)) {
            double fe = fabs(s[i].force - t[k].force);
            out->fsum2 += fe * fe, out->fmax = fmax(out->fmax, fe), out->nf++, out->setpoint = t[k].force;
        }
    }
}

static void write_json(FILE *f, const options_t *o, double alpha, const tracking_t *tr, double engaged_s,
                       const states_t *st, const spectrum_t *sp)
{
    double frms = tr->nf ? sqrt(tr->fsum2 / (double)tr->nf) : NAN;
    fprintf(f,
            "{\"orientation_error_deg\":{\"rms\":%.6g,\"max\":%.6g,\"states\":%zu,\"from_s\":%.6g},"
            "\"contact_force_error_n\":{\"rms\":%.6g,\"max\":%.6g,\"last_s\":%.6g,\"setpoint\":%.6g},\n",
            rms_deg(&tr->whole), tr->whole.max * DEG, tr->whole.n, engaged_s, frms, tr->fmax, o->settle, tr->setpoint);
    fprintf(f,
            " \"tracking_deg\":{\"interpolation\":\"%s\",\"alpha\":%.17g,\"engaged_s\":%.6g,\"settle_s\":%.6g,"
            "\"from_s\":%.9g,\"states\":%zu,\"expert\":{\"rms\":%.9g,\"max\":%.9g},\"held\":{\"rms\":%.9g,"
            "\"max\":%.9g}},\n",
            interp_names[o->interp], alpha, engaged_s, o->engage_settle, engaged_s + o->engage_settle, tr->expert.n,
            rms_deg(&tr->expert), tr->expert.max * DEG, rms_deg(&tr->held), tr->held.max * DEG);
    fprintf(f,
            " \"acceleration_spectrum\":{\"source\":\"velocity differenced\",\"window\":\"%s\",\"period_s\":%.9g,"
            "\"samples\":%zu,\"fft_points\":%zu,\"filled\":%zu,\"low_band_hz\":[%g,%g],\"high_band_hz\":[%g,%g],"
            "\"broadband_from_hz\":%g,\"worst\":\"%s\",\"worst_ratio\":",
            window_names[o->window], sp->period_s, sp->samples, sp->nfft, sp->filled, LOW_BAND_HZ, HIGH_BAND_HZ,
            BROADBAND_FROM_HZ, st->name[sp->worst]);
    json_number(f, sp->joint[sp->worst].ratio);
    fprintf(f, ",\"worst_broadband\":\"%s\",\"worst_broadband_ratio\":", st->name[sp->worst_broadband]);
    json_number(f, sp->joint[sp->worst_broadband].broadband_ratio);
    fprintf(f, ",\"joints\":[");
    for (int j = 0; j < st->joints; j++) {
        const joint_spectrum_t *js = &sp->joint[j];
        fprintf(f, "%s\n  {\"name\":\"%s\",\"ratio\":", j ? "," : "", st->name[j]);
        json_number(f, js->ratio);
        fprintf(f, ",\"low_rms\":%.9g,\"high_rms\":%.9g,\"broadband_ratio\":", js->low_rms, js->high_rms);
        json_number(f, js->broadband_ratio);
        fprintf(f, ",\"broadband_rms\":%.9g,\"peak_acceleration\":%.9g,\"peak_velocity\":%.9g}", js->broadband_rms,
                js->peak_acceleration, js->peak_velocity);
    }
    fprintf(f, "]}}\n");
}

static void write_spectrum(FILE *f, const states_t *st, const spectrum_t *sp)
{
    fprintf(f, "hz");
    for (int j = 0; j < st->joints; j++) fprintf(f, ",%s", st->name[j]);
    fprintf(f, "\n");
    for (size_t b = 0; b <= sp->nfft / 2; b++) {
        fprintf(f, "%.9g", (double)b / ((double)sp->nfft * sp->period_s));
        for (int j = 0; j < st->joints; j++) fprintf(f, ",%.9g", sp->psd[j][b]);
        fprintf(f, "\n");
    }
}

int main(int argc, char **argv)
{
    options_t o;
    int status = parse(argc, argv, &o);
    if (status) return status < 0 ? 0 : status;
    double alpha;
    if (geometry_alpha(&o, &alpha)) return 2;
    char ch_state[BUS_CHANNEL_LEN], ch_target[BUS_CHANNEL_LEN];
    states_t st = { 0 };
    targets_t tg = { 0 };
    if (read_log(o.states, bus_channel(ch_state, o.prefix, "RIG_STATE"), &st, NULL) ||
        read_log(o.log, bus_channel(ch_target, o.target_prefix, "RIG_PROBE_TARGET"), NULL, &tg))
        return 1;
    if (!st.n || !tg.n) {
        fprintf(stderr, PROGRAM ": %s: %s\n", !st.n ? o.states : o.log,
                !st.n ? "no RIG_STATE with the probe's orientation (aux psi, theta, phi)" : "no RIG_PROBE_TARGET");
        return 1;
    }
    double(*robot)[3][3] = malloc(st.n * sizeof *robot);
    rotation_knot_t *knots = malloc(tg.n * sizeof *knots);
    if (!robot || !knots) {
        fprintf(stderr, PROGRAM ": out of memory for %zu states and %zu targets\n", st.n, tg.n);
        return 1;
    }
    if (robot_frames(&st, alpha, o.states, robot)) return 1;
    for (size_t k = 0; k < tg.n; k++) {
        knots[k].t = (double)(tg.t[k].utime - tg.t[0].utime) * 1e-6;
        rotation_of(tg.t[k].psi, tg.t[k].theta, tg.t[k].phi, knots[k].r);
    }
    FILE *fs = o.series ? open_out(o.series) : NULL;
    if (o.series && !fs) return 1;
    if (fs) fprintf(fs, "t_s,expert_error_deg,held_error_deg\n");
    tracking_t tr;
    track(&o, &st, (const double(*)[3][3])robot, &tg, knots, fs, &tr);
    if (fs) fclose(fs);
    if (tr.engaged_at < 0) {
        fprintf(stderr, PROGRAM ": %s: the probe never came within 5 deg of an engaged target\n", o.log);
        return 1;
    }
    double engaged_s = (double)(tr.engaged_at - st.s[0].utime) * 1e-6;
    if (tr.from == st.n) {
        fprintf(stderr, PROGRAM ": no state %.3g s after the engagement at %.2f s (the states end at %.2f s)\n",
                o.engage_settle, engaged_s, (double)(st.s[st.n - 1].utime - st.s[0].utime) * 1e-6);
        return 1;
    }
    spectrum_t sp;
    if (acceleration_spectrum(&st, tr.from, o.window, &sp)) return 1;
    printf("probe scan: orientation error RMS %.3f deg, max %.3f deg (from %.2f s, %zu states) | contact force error "
           "RMS %.3f N, max %.3f N (last %.1f s, set-point %.2f N) | vs the expert's motion (%s) from %.2f s: RMS "
           "%.3f deg, peak %.3f deg (held: RMS %.3f, peak %.3f) | acceleration 90-110 Hz / 0.1-10 Hz (%s):",
           rms_deg(&tr.whole), tr.whole.max * DEG, engaged_s, tr.whole.n, tr.nf ? sqrt(tr.fsum2 / (double)tr.nf) : NAN,
           tr.fmax, o.settle, tr.setpoint, interp_names[o.interp], engaged_s + o.engage_settle, rms_deg(&tr.expert),
           tr.expert.max * DEG, rms_deg(&tr.held), tr.held.max * DEG, window_names[o.window]);
    for (int j = 0; j < st.joints; j++) printf("%s %s %.3gx", j ? "," : "", st.name[j], sp.joint[j].ratio);
    printf(", worst %s; above %g Hz worst %s %.3gx\n", st.name[sp.worst], BROADBAND_FROM_HZ,
           st.name[sp.worst_broadband], sp.joint[sp.worst_broadband].broadband_ratio);
    if (sp.filled)
        fprintf(stderr, PROGRAM ": %zu of the spectrum's %zu velocity samples fall in gaps between states\n", sp.filled,
                sp.samples + 1);
    int rc = 0;
    FILE *f = o.json ? open_out(o.json) : NULL;
    if (o.json && !f) rc = 1;
    if (f) write_json(f, &o, alpha, &tr, engaged_s, &st, &sp), fclose(f);
    f = o.spectrum ? open_out(o.spectrum) : NULL;
    if (o.spectrum && !f) rc = 1;
    if (f) write_spectrum(f, &st, &sp), fclose(f);
    for (int j = 0; j < st.joints; j++) free(sp.psd[j]);
    free(robot), free(knots), free(st.s), free(tg.t);
    return rc;
}
