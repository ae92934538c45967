/* scansummary.c - rig-scansummary: how well the probe holder followed an expert's scan, from a
 * run's logs.
 *
 *   rig-scansummary --log LOG [--states STATES] [--prefix P] [--settle S] [--json FILE]
 *
 * The reference of a state is the RIG_PROBE_TARGET in force at its utime (the latest with
 * utime <= the state's; LOG), the achieved orientation is RIG_STATE aux psi, theta, phi (the
 * model's direct geometric model; STATES, default LOG: in lockstep pass the plant's lossless
 * states.lcm). Orientation error = the rotation angle between the two frames, over the states
 * from the first one within the law's 5 deg engagement cone with engage set; contact-force
 * error = |measured - set-point| over the last SETTLE seconds (default 1) of the run, where the
 * force loop has had time to settle after T's approach to the skin. E.g.
 *
 *   probe scan: orientation error RMS 0.595 deg, max 1.857 deg (from 0.00 s, 7001 states) | contact force
 *   error RMS 0.004 N, max 0.011 N (last 1.0 s, set-point 3.00 N)      (one line)
 *
 * Exit status: 0 ok, 1 no states, no targets, never engaged or a log error, 2 usage. */
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "core/bus.h"
#include "core/logread.h"
#include "core/msg.h"
#include "sim/probe_geometry.h"
#include "rig_probe_target_t.h"

#define PROGRAM "rig-scansummary"
#define ENGAGE_ANGLE (5 * M_PI / 180)
#define DEG (180 / M_PI)

typedef struct {
    int64_t utime;
    double psi, theta, phi, force;
    bool engage;
} sample_t;

static int grow(sample_t **v, size_t *cap, size_t n)
{
    if (n < *cap) return 0;
    size_t c = *cap ? 2 * *cap : 4096;
    sample_t *p = realloc(*v, c * sizeof *p);
    if (!p) return -1;
    *v = p, *cap = c;
    return 0;
}

static int by_utime(const void *a, const void *b)
{
    int64_t x = ((const sample_t *)a)->utime, y = ((const sample_t *)b)->utime;
    return (x > y) - (x < y);
}

/* Reads CHANNEL's messages from PATH into V: states (aux orientation, force0) or targets. */
static int read_log(const char *path, const char *channel, bool states, sample_t **v, size_t *n)
{
    char err[ERR_LEN];
    logread_t *log = logread_open(path, err);
    if (!log) {
        fprintf(stderr, PROGRAM ": %s\n", err);
        return -1;
    }
    size_t cap = 0;
    logread_event_t ev;
    while (logread_next(log, &ev) == 1) {
        if (!strcmp(ev.channel, channel) && !grow(v, &cap, *n)) {
            sample_t *s = &(*v)[*n];
            if (states) {
                static msg_state_t m;
                if (!msg_state_decode(&m, ev.data, (int)ev.datalen) && m.num_aux >= 3) {
                    *s = (sample_t){ m.utime, m.aux[0], m.aux[1], m.aux[2], m.num_force ? m.force[0] : NAN, false };
                    ++*n;
                }
            } else {
                rig_probe_target_t m;
                if (!msg_probe_target_decode(&m, ev.data, (int)ev.datalen)) {
                    *s = (sample_t){ m.utime, m.psi, m.theta, m.phi, m.contact_force, m.engage };
                    ++*n;
                }
            }
        }
    }
    /* the samples before damage are good: say where it starts and go on with them */
    if (logread_damaged(log)) fprintf(stderr, PROGRAM ": %s\n", logread_damage(log, err));
    logread_close(log);
    qsort(*v, *n, sizeof **v, by_utime);
    return 0;
}

static double angle_between(const sample_t *a, const sample_t *b)
{
    double ra[3][3], rb[3][3], tr = 0;
    probe_rotation_of_euler((probe_euler_t){ a->psi, a->theta, a->phi }, ra);
    probe_rotation_of_euler((probe_euler_t){ b->psi, b->theta, b->phi }, rb);
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++) tr += ra[k][i] * rb[k][i];
    return acos(fmin(fmax((tr - 1) / 2, -1), 1));
}

static void usage(FILE *f)
{
    fprintf(f, "usage: " PROGRAM " --log LOG [--states STATES] [--prefix P] [--settle S] [--json FILE]\n"
               "How well the probe followed the expert's scan: orientation and contact-force errors.\n");
}

int main(int argc, char **argv)
{
    const char *log = NULL, *states_path = NULL, *prefix = "", *json = NULL;
    double settle = 1.0;
    static const struct option opts[] = { { "log", 1, 0, 'l' },    { "states", 1, 0, 's' }, { "prefix", 1, 0, 'p' },
                                          { "settle", 1, 0, 't' }, { "json", 1, 0, 'j' },   { "help", 0, 0, 'h' },
                                          { 0, 0, 0, 0 } };
    for (int o; (o = getopt_long(argc, argv, "", opts, NULL)) != -1;) {
        switch (o) {
        case 'l': log = optarg; break;
        case 's': states_path = optarg; break;
        case 'p': prefix = optarg; break;
        case 't': settle = atof(optarg); break;
        case 'j': json = optarg; break;
        case 'h': usage(stdout); return 0;
        default: usage(stderr); return 2;
        }
    }
    if (!log || optind < argc || !(settle > 0)) {
        usage(stderr);
        return 2;
    }
    char ch_state[BUS_CHANNEL_LEN], ch_target[BUS_CHANNEL_LEN];
    sample_t *s = NULL, *t = NULL;
    size_t ns = 0, nt = 0;
    if (read_log(states_path ? states_path : log, bus_channel(ch_state, prefix, "RIG_STATE"), true, &s, &ns) ||
        read_log(log, bus_channel(ch_target, prefix, "RIG_PROBE_TARGET"), false, &t, &nt))
        return 1;
    if (!ns || !nt) {
        fprintf(stderr, PROGRAM ": %s: %s\n", !ns ? (states_path ? states_path : log) : log,
                !ns ? "no RIG_STATE with the probe's orientation (aux psi, theta, phi)" : "no RIG_PROBE_TARGET");
        return 1;
    }
    double sum2 = 0, max = 0, fsum2 = 0, fmax_err = 0, setpoint = NAN;
    size_t n = 0, nf = 0, k = 0;
    int64_t engaged_at = -1, end = s[ns - 1].utime;
    for (size_t i = 0; i < ns; i++) {
        while (k + 1 < nt && t[k + 1].utime <= s[i].utime) k++;
        if (t[k].utime > s[i].utime) continue; /* before the first target */
        double a = angle_between(&t[k], &s[i]);
        if (engaged_at < 0 && t[k].engage && a < ENGAGE_ANGLE) engaged_at = s[i].utime;
        if (engaged_at >= 0) {
            sum2 += a * a;
            max = fmax(max, a);
            n++;
        }
        if (s[i].utime >= end - (int64_t)(settle * 1e6) && isfinite(s[i].force)) {
            double e = fabs(s[i].force - t[k].force);
            fsum2 += e * e, fmax_err = fmax(fmax_err, e), nf++, setpoint = t[k].force;
        }
    }
    if (engaged_at < 0) {
        fprintf(stderr, PROGRAM ": %s: the probe never came within 5 deg of an engaged target\n", log);
        return 1;
    }
    double rms = sqrt(sum2 / (double)n) * DEG, frms = nf ? sqrt(fsum2 / (double)nf) : NAN;
    printf("probe scan: orientation error RMS %.3f deg, max %.3f deg (from %.2f s, %zu states) | contact force error "
           "RMS %.3f N, max %.3f N (last %.1f s, set-point %.2f N)\n",
           rms, max * DEG, (double)(engaged_at - s[0].utime) * 1e-6, n, frms, fmax_err, settle, setpoint);
    if (json) {
        FILE *f = fopen(json, "w");
        if (!f) {
            fprintf(stderr, PROGRAM ": cannot write %s\n", json);
            return 1;
        }
        fprintf(f,
                "{\"orientation_error_deg\":{\"rms\":%.6g,\"max\":%.6g,\"states\":%zu,\"from_s\":%.6g},"
                "\"contact_force_error_n\":{\"rms\":%.6g,\"max\":%.6g,\"last_s\":%.6g,\"setpoint\":%.6g}}\n",
                rms, max * DEG, n, (double)(engaged_at - s[0].utime) * 1e-6, frms, fmax_err, settle, setpoint);
        fclose(f);
    }
    free(s);
    free(t);
    return 0;
}
