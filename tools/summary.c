/* summary.c - rig-summary: the one-line demo summary of a one-axis run, from its LCM log.
 *
 *   rig-summary --log LOG [--prefix P] [--joint N] [--label TEXT] [--json FILE]
 *
 * The demo plays a joint-target script: hold, one position STEP a -> b at t0, hold, then a SCAN
 * (a target that keeps moving). From RIG_STATE and RIG_JOINT_TARGET this reports the step's 5 %
 * response time and overshoot, the scan's RMS and maximum tracking error, the peak |applied|
 * (armature voltage on the DC axis) and the plant fault bits seen (the first state's COMMAND_STALE
 * is the start-up, not a fault: no command can precede it), e.g.
 *
 *   R1 step 10.0 deg: t5% 44.1 ms, overshoot 0.3 % | scan RMS error 0.52 deg (max 1.1 deg) | peak voltage 24.0 V
 *
 * The reference of a state is the target, among all logged, with the latest utime <= the
 * state's utime: targets are sent ahead of time (teleop.lead_us) and take effect at their utime,
 * so log order says nothing about when they apply.
 *
 * Exit status: 0 ok, 1 no states, no step, a step that did not settle or a log error, 2 usage. */
#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/bus.h"
#include "core/logread.h"
#include "core/msg.h"
#include "log_tool.h"

#define PROGRAM "rig-summary"
#define NAME_LEN 64
#define STEP_EPS 1e-9 /* a target change smaller than this is numerical noise, not a step */
#define BAND 0.05     /* settling band, fraction of the step size */
#define DEG (180.0 / M_PI)

/* One state of the selected joint, and the reference in force at its utime. */
typedef struct {
    int64_t utime, seq;
    double q, applied, ref;
    int32_t fault;
} sample_t;

/* One target for the selected joint; ORDER (position in the log) breaks utime ties: the later
 * message wins, as it would in the controller. */
typedef struct {
    int64_t utime, order;
    double pos, vel; /* vel: feed-forward, NaN when the target has none */
} target_t;

typedef struct {
    double t5_s; /* NaN: did not settle */
    double overshoot_pct;
} step_metrics_t;

typedef struct {
    double rms, max; /* NaN with no samples */
    size_t samples;
} track_error_t;

/* ---- the computations: pure functions over sorted arrays ------------------------------------ */

/* Index of the first target at or after FROM (>= 1) whose position differs from the one before
 * it, or N when there is none. */
static size_t next_change(const target_t *t, size_t n, size_t from)
{
    /* a feed-forward that starts moving is a change too: the scan starts with its velocity */
    for (size_t i = from < 1 ? 1 : from; i < n; i++) {
        double dv = fabs(t[i].vel - t[i - 1].vel);
        if (fabs(t[i].pos - t[i - 1].pos) > STEP_EPS || dv > STEP_EPS || isnan(t[i].vel) != isnan(t[i - 1].vel))
            return i;
    }
    return n;
}

/* Sets each state's reference to the last target taking effect at or before it (NaN before the
 * first target). Both arrays are sorted by utime, so one merge pass does it. */
static void assign_reference(sample_t *s, size_t ns, const target_t *t, size_t nt)
{
    size_t k = 0; /* targets [0, k) have taken effect */
    for (size_t i = 0; i < ns; i++) {
        while (k < nt && t[k].utime <= s[i].utime) k++;
        s[i].ref = k ? t[k - 1].pos : NAN;
    }
}

/* Step a -> b at T0_US over the states S[0..N) of the step window (utime >= t0).
 * t5: the response stays inside b +- 5 % |b - a| from the first sample after the last one
 * outside it; that sample's time minus t0. NaN when the last sample is still outside.
 * Overshoot: the largest excursion past b in the step's direction, in % of |b - a|. */
static step_metrics_t step_metrics(const sample_t *s, size_t n, double a, double b, int64_t t0_us)
{
    double size = fabs(b - a), dir = b > a ? 1.0 : -1.0, peak = 0.0;
    size_t inside = 0; /* first sample of the final run inside the band */
    for (size_t i = 0; i < n; i++) {
        if (!(fabs(s[i].q - b) <= BAND * size)) inside = i + 1; /* NaN counts as outside */
        double past = (s[i].q - b) * dir;
        if (past > peak) peak = past;
    }
    step_metrics_t m;
    m.t5_s = inside < n ? (double)(s[inside].utime - t0_us) * 1e-6 : NAN;
    m.overshoot_pct = peak / size * 100.0;
    return m;
}

/* RMS and maximum of |reference - q| over S[0..N). */
static track_error_t tracking_error(const sample_t *s, size_t n)
{
    track_error_t e = { NAN, NAN, n };
    if (n == 0) return e;
    double sum2 = 0.0, max = 0.0;
    for (size_t i = 0; i < n; i++) {
        double err = s[i].ref - s[i].q;
        sum2 += err * err;
        if (!(fabs(err) <= max)) max = fabs(err); /* a NaN error shows up as NaN */
    }
    e.rms = sqrt(sum2 / (double)n);
    e.max = max;
    return e;
}

/* First state with utime >= T (states sorted by utime). */
static size_t first_at(const sample_t *s, size_t n, int64_t t)
{
    size_t lo = 0, hi = n;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (s[mid].utime < t) lo = mid + 1;
        else hi = mid;
    }
    return lo;
}

static int cmp_sample(const void *pa, const void *pb)
{
    const sample_t *a = pa, *b = pb;
    if (a->utime != b->utime) return a->utime < b->utime ? -1 : 1;
    return (a->seq > b->seq) - (a->seq < b->seq);
}

static int cmp_target(const void *pa, const void *pb)
{
    const target_t *a = pa, *b = pb;
    if (a->utime != b->utime) return a->utime < b->utime ? -1 : 1;
    return (a->order > b->order) - (a->order < b->order);
}

/* Sorts by (utime, seq) and drops repeats: in lockstep the plant republishes a state until the
 * controller answers, and each copy would otherwise count again in the RMS. Returns the count. */
static size_t sort_unique_states(sample_t *s, size_t n)
{
    if (n == 0) return 0;
    qsort(s, n, sizeof *s, cmp_sample);
    size_t out = 1;
    for (size_t i = 1; i < n; i++)
        if (s[i].seq != s[out - 1].seq || s[i].utime != s[out - 1].utime) s[out++] = s[i];
    return out;
}

/* ---- reading the log ------------------------------------------------------------------------- */

typedef struct {
    const char *path;
    const char *states_path; /* --states: the states from this log instead */
    char state_channel[BUS_CHANNEL_LEN], target_channel[BUS_CHANNEL_LEN];
    int32_t joint; /* index into the state's and the target's arrays */
    char joint_name[NAME_LEN];
    sample_t *states;
    size_t num_states, cap_states;
    target_t *targets;
    size_t num_targets, cap_targets;
} run_t;

/* -1 after a message: EV does not decode as TYPE. */
static int not_decoded(const run_t *r, const logread_event_t *ev, const char *type, const char *why)
{
    return log_tool_undecoded(PROGRAM, r->path, ev, type, why);
}

/* 0 when a message of EV with NUM_JOINTS joints has the selected one, else -1 after a message. */
static int has_joint(const run_t *r, const logread_event_t *ev, int32_t num_joints)
{
    if (num_joints > r->joint) return 0;
    fprintf(stderr, "%s: %s: event %" PRId64 " on %s has %d joints, no joint %d\n", PROGRAM, r->path, ev->eventnum,
            ev->channel, (int)num_joints, (int)r->joint);
    return -1;
}

typedef struct {
    run_t *run;
    const char *spec; /* --joint */
} joint_query_t;

#define JOINT_RESOLVED 1 /* stops the reading */

/* The first state resolves --joint: JOINT_RESOLVED, or -1 after a message. */
static int resolve_on_state(void *user, const logread_event_t *ev)
{
    joint_query_t *q = user;
    run_t *r = q->run;
    const char *spec = q->spec;
    static msg_state_t m;
    char why[ERR_LEN];
    if (strcmp(ev->channel, r->state_channel) != 0) return 0;
    if (msg_state_decode_why(&m, ev->data, ev->datalen, why)) return not_decoded(r, ev, "rig_state_t", why);

    int rc = JOINT_RESOLVED;
    char *end;
    long idx = strtol(spec, &end, 10);
    if (*spec == '\0' || *end != '\0') {
        for (idx = 0; idx < m.num_joints && strcmp(m.joint_name[idx], spec) != 0; idx++) {}
    }
    if (idx < 0 || idx >= m.num_joints) {
        fprintf(stderr, "%s: %s: no joint '%s'; the states have %d:", PROGRAM, r->path, spec, (int)m.num_joints);
        for (int32_t j = 0; j < m.num_joints; j++) fprintf(stderr, " %d=%s", (int)j, m.joint_name[j]);
        fputc('\n', stderr);
        rc = -1;
    } else {
        r->joint = (int32_t)idx;
        snprintf(r->joint_name, NAME_LEN, "%s", m.joint_name[idx][0] ? m.joint_name[idx] : spec);
    }
    return rc;
}

/* Resolves --joint (an index or a joint name) against the first state, which names the joints.
 * Returns 0, 1 when the log has no state at all (where a damaged log stops is said), or -1 after
 * a message. */
static int resolve_joint(run_t *r, const char *spec)
{
    joint_query_t q = { r, spec };
    int rc = log_tool_read(PROGRAM, r->states_path ? r->states_path : r->path, resolve_on_state, &q, NULL, NULL);
    return rc == JOINT_RESOLVED ? 0 : rc == 0 ? 1 : -1;
}

static int add_state(run_t *r, const logread_event_t *ev)
{
    static msg_state_t m;
    char why[ERR_LEN];
    if (msg_state_decode_why(&m, ev->data, ev->datalen, why)) return not_decoded(r, ev, "rig_state_t", why);
    int rc = has_joint(r, ev, m.num_joints);
    if (rc == 0)
        rc = log_tool_grow(PROGRAM, (void **)&r->states, &r->cap_states, r->num_states + 1, sizeof *r->states, 4096);
    if (rc == 0) {
        r->states[r->num_states++] = (sample_t){
            .utime = m.utime,
            .seq = m.seq,
            .q = m.position[r->joint],
            .applied = m.applied[r->joint],
            .ref = NAN,
            .fault = m.fault,
        };
    }
    return rc;
}

static int add_target(run_t *r, const logread_event_t *ev)
{
    msg_joint_target_t m;
    char why[ERR_LEN];
    if (msg_joint_target_decode_why(&m, ev->data, ev->datalen, why))
        return not_decoded(r, ev, "rig_joint_target_t", why);
    int rc = has_joint(r, ev, m.num_joints);
    if (rc == 0)
        rc = log_tool_grow(PROGRAM, (void **)&r->targets, &r->cap_targets, r->num_targets + 1, sizeof *r->targets,
                           4096);
    if (rc == 0) {
        r->targets[r->num_targets] = (target_t){
            .utime = m.utime,
            .order = (int64_t)r->num_targets,
            .pos = m.position[r->joint],
            .vel = m.velocity[r->joint],
        };
        r->num_targets++;
    }
    return rc;
}

typedef struct {
    run_t *run;
    bool states, targets; /* which to take from this log */
} events_query_t;

static int add_event(void *user, const logread_event_t *ev)
{
    events_query_t *q = user;
    if (q->states && strcmp(ev->channel, q->run->state_channel) == 0) return add_state(q->run, ev);
    if (q->targets && strcmp(ev->channel, q->run->target_channel) == 0) return add_target(q->run, ev);
    return 0;
}

/* The states (from r->states_path when given: the plant's own record) and the targets. */
static int read_log(run_t *r)
{
    events_query_t states = { r, true, false }, both = { r, !r->states_path, true };
    int rc = r->states_path ? log_tool_read(PROGRAM, r->states_path, add_event, &states, NULL, NULL) : 0;
    return rc ? rc : log_tool_read(PROGRAM, r->path, add_event, &both, NULL, NULL);
}

/* The fault bits of state S that are faults: the first state (seq 0) is published before any
 * command can exist (a command answers a state), so its COMMAND_STALE is the start-up, not a
 * command gone stale; from the second state on it is one. */
static int32_t start_up_fault_cleared(const sample_t *s)
{
    return s->seq == 0 ? s->fault & ~RIG_STATE_T_FAULT_COMMAND_STALE : s->fault;
}

/* ---- output ---------------------------------------------------------------------------------- */

static void fault_names(char *out, size_t len, int32_t bits)
{
    static const char *const names[] = {
        "COMMAND_STALE", "COMMAND_INVALID", "STALE_CONTROLLER", "LIMIT", "DRIVE", "BUS"
    };
    size_t used = 0;
    out[0] = '\0';
    for (int i = 0; i < 6; i++)
        if (bits & (1 << i))
            used += snprintf(out + used, used < len ? len - used : 0, "%s%s", used ? "," : "", names[i]);
}

static void json_string(FILE *f, const char *s)
{
    fputc('"', f);
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\') fprintf(f, "\\%c", c);
        else if (c < 0x20) fprintf(f, "\\u%04x", c);
        else fputc(c, f);
    }
    fputc('"', f);
}

/* JSON has no NaN: a quantity that could not be measured is null. */
static void json_number(FILE *f, double v)
{
    if (isfinite(v)) fprintf(f, "%.17g", v);
    else fputs("null", f);
}

typedef struct {
    const char *label;
    const char *joint;
    double from, to;
    int64_t t0_us;
    step_metrics_t step;
    track_error_t scan;
    double peak_applied;
    int32_t faults;
    size_t faulted_states; /* states with any fault bit */
    size_t missing;        /* seq gaps: states the logger did not record */
    size_t states;
} summary_t;

static void print_line(const summary_t *s)
{
    if (s->label) printf("%s: ", s->label);
    printf("%s step %.1f deg: ", s->joint, (s->to - s->from) * DEG);
    if (isnan(s->step.t5_s)) printf("t5%% did not settle");
    else printf("t5%% %.1f ms", s->step.t5_s * 1e3);
    printf(", overshoot %.1f %% | ", s->step.overshoot_pct);
    if (s->scan.samples) printf("scan RMS error %.3g deg (max %.3g deg)", s->scan.rms * DEG, s->scan.max * DEG);
    else printf("no scan");
    printf(" | peak voltage %.1f V", s->peak_applied);
    if (s->faults) {
        char names[128];
        fault_names(names, sizeof names, s->faults);
        printf(" | faults %s in %zu state%s", names, s->faulted_states, s->faulted_states == 1 ? "" : "s");
    }
    if (s->missing) printf(" | the log misses %zu of %zu states", s->missing, s->states + s->missing);
    putchar('\n');
}

static int write_json(const char *path, const summary_t *s)
{
    FILE *f = strcmp(path, "-") == 0 ? stdout : fopen(path, "w");
    if (!f) {
        fprintf(stderr, "%s: %s: %s\n", PROGRAM, path, strerror(errno));
        return -1;
    }
    fputs("{\"label\":", f);
    if (s->label) json_string(f, s->label);
    else fputs("null", f);
    fputs(",\"joint\":", f);
    json_string(f, s->joint);
    fputs(",\"step\":{\"from\":", f);
    json_number(f, s->from);
    fputs(",\"to\":", f);
    json_number(f, s->to);
    fprintf(f, ",\"t0_us\":%" PRId64 ",\"t5_s\":", s->t0_us);
    json_number(f, s->step.t5_s);
    fputs(",\"overshoot_pct\":", f);
    json_number(f, s->step.overshoot_pct);
    fputs("},\"scan\":{\"rms_rad\":", f);
    json_number(f, s->scan.rms);
    fputs(",\"max_rad\":", f);
    json_number(f, s->scan.max);
    fprintf(f, ",\"samples\":%zu},\"peak_voltage\":", s->scan.samples);
    json_number(f, s->peak_applied);
    fprintf(f, ",\"faults\":%d,\"faulted_states\":%zu,\"states\":%zu,\"missing_states\":%zu}\n", (int)s->faults,
            s->faulted_states, s->states, s->missing);

    int rc = ferror(f) ? -1 : 0;
    if (f == stdout ? fflush(f) != 0 : fclose(f) != 0) rc = -1;
    if (rc) fprintf(stderr, "%s: writing %s: %s\n", PROGRAM, path, strerror(errno));
    return rc;
}

/* ---- main ------------------------------------------------------------------------------------ */

static void usage(FILE *f)
{
    log_tool_usage(f, PROGRAM, "--log LOG [--states LOG] [--prefix P] [--joint N] [--label TEXT] [--json FILE]",
                   "One-line summary of a one-axis step + scan run from its LCM log: 5 % response time\n"
                   "and overshoot of the first target step, RMS and max tracking error over the scan\n"
                   "(from the second target change to the end), peak |applied| and plant faults.\n"
                   "  --log LOG      the LCM log (lcm-logger) of the run\n"
                   "  --states LOG   take the states from this log instead (the plant's own --record)\n"
                   "  --prefix P     channel prefix of the rig (channel_prefix in its config)\n"
                   "  --joint N      joint index or name (default 0)\n"
                   "  --label TEXT   printed before the summary and stored in the JSON\n"
                   "  --json FILE    also write the numbers as JSON (rad, s, V; '-' for stdout)\n"
                   "  --help         this text\n"
                   "Exit status: 0 ok; 1 no states, no step, a step that did not settle, or a log error;\n"
                   "2 bad usage.\n");
}

typedef struct {
    const char *prefix, *joint, *label, *json;
} options_t;

/* The command line into R and O: true, or false with the exit status in *STATUS (0 after
 * --help, 2 after a usage message). */
static bool take_options(int argc, char **argv, run_t *r, options_t *o, int *status)
{
    static const struct option options[] = {
        { "log", required_argument, NULL, 'l' },    { "states", required_argument, NULL, 's' },
        { "prefix", required_argument, NULL, 'p' }, { "joint", required_argument, NULL, 'j' },
        { "label", required_argument, NULL, 'L' },  { "json", required_argument, NULL, 'J' },
        { "help", no_argument, NULL, 'h' },         { NULL, 0, NULL, 0 },
    };
    *status = 2;
    int c;
    while ((c = getopt_long(argc, argv, "h", options, NULL)) != -1) {
        switch (c) {
        case 'l': r->path = optarg; break;
        case 's': r->states_path = optarg; break;
        case 'p': o->prefix = optarg; break;
        case 'j': o->joint = optarg; break;
        case 'L': o->label = optarg; break;
        case 'J': o->json = optarg; break;
        case 'h':
            usage(stdout);
            *status = 0;
            return false;
        default: usage(stderr); return false;
        }
    }
    if (optind != argc || !r->path) {
        fprintf(stderr, "%s: %s\n", PROGRAM, r->path ? "unexpected argument" : "--log is required");
        usage(stderr);
        return false;
    }
    return true;
}

/* The step and the scan of the run into S; *SCANNED: the targets go on changing after the step.
 * -1 after a message when the targets never change. */
static int measure(run_t *r, summary_t *s, bool *scanned)
{
    size_t ns = sort_unique_states(r->states, r->num_states);
    size_t nt = r->num_targets;
    if (nt) qsort(r->targets, nt, sizeof *r->targets, cmp_target);

    size_t i_step = next_change(r->targets, nt, 1);
    if (i_step >= nt) {
        fprintf(stderr, "%s: no target change in %s (%zu targets on %s)\n", PROGRAM, r->path, nt, r->target_channel);
        return -1;
    }
    size_t i_scan = next_change(r->targets, nt, i_step + 1);
    assign_reference(r->states, ns, r->targets, nt);

    s->from = r->targets[i_step - 1].pos;
    s->to = r->targets[i_step].pos;
    s->t0_us = r->targets[i_step].utime;
    s->states = ns;
    *scanned = i_scan < nt;
    /* The step window runs to the start of the scan, the scan from there to the end. */
    size_t w0 = first_at(r->states, ns, s->t0_us);
    size_t w1 = *scanned ? first_at(r->states, ns, r->targets[i_scan].utime) : ns;
    s->step = step_metrics(r->states + w0, w1 - w0, s->from, s->to, s->t0_us);
    s->scan = *scanned ? tracking_error(r->states + w1, ns - w1) : (track_error_t){ NAN, NAN, 0 };
    for (size_t i = 0; i < ns; i++) {
        if (fabs(r->states[i].applied) > s->peak_applied) s->peak_applied = fabs(r->states[i].applied);
        int32_t fault = start_up_fault_cleared(&r->states[i]);
        s->faults |= fault;
        s->faulted_states += fault != 0;
        if (i > 0 && r->states[i].seq > r->states[i - 1].seq + 1)
            s->missing += (size_t)(r->states[i].seq - r->states[i - 1].seq - 1);
    }
    return 0;
}

int main(int argc, char **argv)
{
    run_t r = { .path = NULL };
    options_t o = { .prefix = "", .joint = "0" };
    int status;
    if (!take_options(argc, argv, &r, &o, &status)) return status;
    bus_channel(r.state_channel, o.prefix, "RIG_STATE");
    bus_channel(r.target_channel, o.prefix, "RIG_JOINT_TARGET");

    int rc = resolve_joint(&r, o.joint);
    if (rc == 1) fprintf(stderr, "%s: %s: no states on %s\n", PROGRAM, r.path, r.state_channel);
    if (rc != 0 || read_log(&r) != 0) return 1;
    summary_t s = { .label = o.label, .joint = r.joint_name };
    bool scanned;
    if (measure(&r, &s, &scanned)) return 1;

    print_line(&s);
    rc = o.json ? write_json(o.json, &s) : 0;
    if (isnan(s.step.t5_s)) {
        fprintf(stderr, "%s: %s: the step did not settle inside +-%.0f %% of %.17g rad before %s\n", PROGRAM, r.path,
                BAND * 100, s.to, scanned ? "the scan" : "the end of the log");
        rc = -1;
    }
    free(r.states);
    free(r.targets);
    if (fflush(stdout) != 0) rc = -1;
    return rc == 0 ? 0 : 1;
}
