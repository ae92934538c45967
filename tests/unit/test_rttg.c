/* controller/rttg against Jlassi (2013) Part III ch.2 (seed 001, digest
 * docs/sources.md, comanipulation §2 and §9 targets 1-6, 15). References are independent of
 * the module: the quintic's derivatives by central differences and its peaks by grid search,
 * the event times from the force laws solved by hand (asin) or by bisection on the continuous
 * first-order filter's closed-form response, path lengths from the phase durations.
 * Where the digest corrects the thesis (Table 2.1's fall line), the test follows the digest and
 * says so. Run from the repository root. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#define TESTING_SEED 0x10b6944f7f752888ull
#include "testing.h"
#include "rttg_testing.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "laws/rttg.h"
#include "config_testing.h"

#define T_US 1000
#define DT 1e-3

/* ---- helpers ------------------------------------------------------------------------------- */


static void assert_near(double a, double b, double tol, const char *what)
{
    if (!(fabs(a - b) <= tol)) fail_msg("%s: %.17g != %.17g (|diff| %.3g > %.3g)", what, a, b, fabs(a - b), tol);
}

static rttg_t make(const rttg_params_t *p)
{
    rttg_t r;
    char err[ERR_LEN] = "";
    if (rttg_init(&r, p, err)) fail_msg("rttg_init: %s", err);
    return r;
}

static double vnorm(const double v[2]) { return hypot(v[0], v[1]); }

/* the quintic blend, written out independently of the module */
static double blend(double s) { return s <= 0 ? 0 : s >= 1 ? 1 : 10 * pow(s, 3) - 15 * pow(s, 4) + 6 * pow(s, 5); }

static char *write_temp(const char *text)
{
    static char path[64];
    snprintf(path, sizeof path, "/tmp/test_rttg_%d.yaml", (int)getpid());
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
    return path;
}

/* ---- configuration ------------------------------------------------------------------------- */

static void config_table(void **unused)
{
    size_t n;
    const config_field_t *fields = rttg_config_fields(&n);
    assert_int_equal(n, RTTG_NUM_CONFIG_FIELDS);
    for (size_t i = 0; i < n; i++) assert_int_equal(strncmp(fields[i].key, "law.rttg.", 9), 0);

    /* defaults: the two-arm robot's thresholds and durations (III.4.3.1-2) */
    rttg_params_t p;
    memset(&p, 0, sizeof p);
    char err[ERR_LEN] = "";
    char *path = write_temp("law:\n  rttg:\n    V0: 0.2\n");
    if (test_config_load_section(&p, fields, n, path, "law.rttg", NULL, 0, err)) fail_msg("%s", err);
    assert_float_equal(p.f_th, 1.0, 0);
    assert_float_equal(p.f_th_minus, 0.75, 0);
    assert_float_equal(p.eps_rise, 0.3, 0);
    assert_float_equal(p.eps_fall, 0.3, 0);
    assert_float_equal(p.filter_hz, 20, 0);
    assert_float_equal(p.V0, 0.2, 0);
    rttg_t r;
    assert_int_equal(rttg_init(&r, &p, err), 0);

    /* the penducobot's (III.3.3) */
    path = write_temp("law:\n  rttg:\n    f_th: 4.475\n    f_th_minus: 4.475\n    eps_rise: 0.6\n"
                      "    eps_fall: 0.3\n    filter_hz: 0\n");
    if (test_config_load_section(&p, fields, n, path, "law.rttg", NULL, 0, err)) fail_msg("%s", err);
    assert_float_equal(p.f_th, 4.475, 0);
    assert_float_equal(p.V0, 0.1, 0); /* [assumption] default */
    assert_int_equal(rttg_init(&r, &p, err), 0);

    /* a typo is caught by the loader */
    path = write_temp("law:\n  rttg:\n    f_thh: 1\n");
    assert_int_equal(test_config_load_section(&p, fields, n, path, "law.rttg", NULL, 0, err), -1);
    assert_non_null(strstr(err, "law.rttg.f_thh"));

    /* target 15: a configured V0 above the ISO 10218 0.25 m/s is refused at init, naming the key */
    path = write_temp("law:\n  rttg:\n    V0: 0.3\n");
    if (test_config_load_section(&p, fields, n, path, "law.rttg", NULL, 0, err)) fail_msg("%s", err);
    assert_int_equal(rttg_init(&r, &p, err), -1);
    assert_non_null(strstr(err, "law.rttg.V0"));
    assert_non_null(strstr(err, "0.25"));
    unlink(path);
}

static void refused_parameters(void **unused)
{
    char err[ERR_LEN];
    rttg_t r;
    struct {
        rttg_params_t p;
        const char *key;
    } bad[] = {
        { rttg_test_params(1, 1.5, 0.2, 0.3, 0.3, 0), "law.rttg.f_th_minus" }, /* stop above start */
        { rttg_test_params(0, 0, 0.2, 0.3, 0.3, 0), "law.rttg.f_th" },
        { rttg_test_params(1, 0.75, 0, 0.3, 0.3, 0), "law.rttg.V0" },
        { rttg_test_params(1, 0.75, 0.2500001, 0.3, 0.3, 0), "law.rttg.V0" }, /* ISO bound */
        { rttg_test_params(1, 0.75, 0.2, 0, 0.3, 0), "law.rttg.eps_rise" },
        { rttg_test_params(1, 0.75, 0.2, 0.3, NAN, 0), "law.rttg.eps_fall" },
        { rttg_test_params(1, 0.75, 0.2, 0.3, 0.3, -1), "law.rttg.filter_hz" },
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        err[0] = 0;
        assert_int_equal(rttg_init(&r, &bad[i].p, err), -1);
        if (!strstr(err, bad[i].key)) fail_msg("case %zu: '%s' does not name %s", i, err, bad[i].key);
    }
    rttg_params_t p = rttg_test_params(1, 0.75, 0.25, 0.3, 0.3, 0); /* the bound itself is allowed */
    assert_int_equal(rttg_init(&r, &p, err), 0);
    p.radius = -1;
    assert_int_equal(rttg_init(&r, &p, err), -1);
    /* the signed variant: V0 is the tip speed, so omega0 = V0 / L; 0.25 m/s at L = 5 is allowed */
    p.radius = 5;
    assert_int_equal(rttg_init(&r, &p, err), 0);
    assert_float_equal(r.vmax, 0.05, 1e-15);
}

/* ---- target 1: the quintic rise ------------------------------------------------------------ */

static void quintic_rise(void **unused)
{
    const double T = 0.6; /* V0 = 1, eps_r = 0.6 s, event at 0 */
    double v, a, j, d;
    rttg_profile(0, 1, T, 0.3, &v, NULL, NULL, NULL);
    assert_near(v, 0.5, 1e-12, "V(0.3)");
    rttg_profile(0, 1, T, 0.6, &v, &a, &j, &d);
    assert_near(v, 1, 1e-12, "V(0.6)");
    assert_near(d, 0.3, 1e-12, "distance over the rise = V0 T / 2");
    assert_near(a, 0, 1e-12, "a(0.6)");
    assert_near(j, 0, 1e-12, "j(0.6)");
    rttg_profile(0, 1, T, 0, &v, &a, &j, &d);
    assert_true(v == 0 && a == 0 && j == 0 && d == 0);
    for (double t = 0.6; t < 3; t += 0.37) {
        rttg_profile(0, 1, T, t, &v, &a, &j, &d);
        assert_near(v, 1, 1e-15, "V(t >= 0.6)");
        assert_near(d, 0.3 + (t - 0.6), 1e-12, "distance in cruise");
    }
    /* the ends of the open interval: a, j -> 0 (C2 joins with the stop and cruise phases) */
    rttg_profile(0, 1, T, 1e-7, &v, &a, &j, NULL);
    assert_true(fabs(a) < 1e-11 && fabs(j) < 1e-4);
    rttg_profile(0, 1, T, T - 1e-7, &v, &a, &j, NULL);
    assert_true(fabs(a) < 1e-11 && fabs(j) < 1e-4);

    /* independent: the closed form against the printed quintic, a and j against central
     * differences, distance against Simpson, peaks by grid search */
    double amax = 0, tamax = 0, jmax = 0, tj1 = 0, tj2 = 0, jmin = 0;
    const double h = 1e-5;
    for (int k = 1; k < 6000; k++) {
        double t = k * 1e-4, vp, vm, ap, am;
        rttg_profile(0, 1, T, t, &v, &a, &j, &d);
        assert_near(v, blend(t / T), 1e-14, "V = printed quintic");
        rttg_profile(0, 1, T, t + h, &vp, &ap, NULL, NULL);
        rttg_profile(0, 1, T, t - h, &vm, &am, NULL, NULL);
        assert_near(a, (vp - vm) / (2 * h), 1e-7, "a = dV/dt");
        assert_near(j, (ap - am) / (2 * h), 1e-5, "j = da/dt");
        if (a > amax) amax = a, tamax = t;
        if (t < 0.3 && j > jmax) jmax = j, tj1 = t;
        if (t > 0.3 && j < jmin) jmin = j, tj2 = t;
    }
    assert_near(amax, 3.125, 1e-9, "peak acceleration 1.875 V0 / T");
    assert_near(tamax, 0.3, 1e-9, "at T / 2");
    assert_near(jmax, 16.04, 0.005, "peak jerk (10 / sqrt 3) V0 / T^2");
    assert_near(jmax, 10 / sqrt(3) / (T * T), 1e-6, "peak jerk, exact");
    assert_near(-jmin, jmax, 1e-6, "symmetric jerk");
    assert_near(tj1, 0.1268, 1e-4, "first jerk peak");
    assert_near(tj2, 0.4732, 1e-4, "second jerk peak");
    /* Simpson on V over the rise: 0.300 */
    double s = 0;
    const int n = 600;
    for (int k = 0; k <= n; k++) {
        double t = T * k / n;
        s += (k == 0 || k == n ? 1 : k % 2 ? 4 : 2) * blend(t / T);
    }
    assert_near(s * T / n / 3, 0.3, 1e-12, "Simpson distance");
}

/* ---- target 2: the quintic fall ------------------------------------------------------------ */

static void quintic_fall(void **unused)
{
    const double T = 0.3; /* V0 = 1, eps_f = 0.3 s */
    double v, a, d, amin = 0, tmin = 0, prev = 1;
    rttg_profile(1, 0, T, 0.15, &v, NULL, NULL, NULL);
    assert_near(v, 0.5, 1e-12, "V(0.15)");
    rttg_profile(1, 0, T, 0.3, &v, NULL, NULL, &d);
    assert_near(v, 0, 1e-12, "V(0.3)");
    assert_near(d, 0.15, 1e-12, "distance over the fall");
    for (int k = 1; k <= 3000; k++) {
        double t = k * 1e-4;
        rttg_profile(1, 0, T, t, &v, &a, NULL, NULL);
        /* the correct expression V0 (1 - b(s)); Table 2.1's printed V0 b(s) would rise to 1 */
        assert_near(v, 1 - blend(t / T), 1e-14, "V = V0 (1 - b)");
        assert_true(v <= prev + 1e-15); /* monotone down: never the printed (rising) line */
        prev = v;
        if (a < amin) amin = a, tmin = t;
    }
    assert_near(amin, -6.25, 1e-9, "minimum acceleration");
    assert_near(tmin, 0.15, 1e-9, "at T / 2");

    /* the generator's fall from cruise: the same numbers at 1 kHz, V0 scaled to 0.25 m/s */
    rttg_params_t p = rttg_test_params(1, 0.75, 0.25, 0.3, 0.3, 0);
    rttg_t r = make(&p);
    double push[2] = { 2, 0 }, none[2] = { 0, 0 };
    rttg_out_t o;
    for (int k = 0; k < 500; k++) rttg_step(&r, T_US, push, &o);
    assert_int_equal(o.phase, RTTG_CRUISE);
    double x0 = o.x[0];
    rttg_step(&r, T_US, none, &o);
    assert_true(o.events & RTTG_EVENT_FALL);
    assert_near(o.speed, 0.25, 1e-15, "fall starts at V0");
    double x_fall = o.x[0];
    for (int k = 0; k < 150; k++) rttg_step(&r, T_US, none, &o);
    assert_near(o.speed, 0.125, 1e-12, "V(eps_f / 2) = V0 / 2");
    assert_int_equal(o.phase, RTTG_FALL);
    for (int k = 0; k < 150; k++) rttg_step(&r, T_US, none, &o);
    assert_true(o.events & RTTG_EVENT_STOP);
    assert_int_equal(o.phase, RTTG_STOP);
    assert_near(o.speed, 0, 0, "stopped");
    assert_near(o.x[0] - x_fall, 0.15 * 0.25, 1e-12, "fall distance V0 eps_f / 2, exact");
    assert_true(x_fall - x0 > 0);
}

/* ---- the generator at 1 kHz: closed form, not integrated ---------------------------------- */

static void generator_rise_exact(void **unused)
{
    rttg_params_t p = rttg_test_params(1, 0.75, 0.25, 0.6, 0.3, 0);
    rttg_t r = make(&p);
    double f[2] = { 0, 3 };
    rttg_out_t o;
    assert_int_equal(r.out.phase, RTTG_STOP);
    rttg_step(&r, T_US, f, &o);
    assert_true(o.events & RTTG_EVENT_RISE);
    assert_int_equal(o.phase, RTTG_RISE);
    double euler = 0, x_euler = o.x[1];
    for (int k = 1; k <= 1000; k++) {
        rttg_step(&r, T_US, f, &o);
        double t = k * DT, v = 0.25 * blend(t / 0.6);
        assert_near(o.speed, v, 1e-14, "V = V0 b(t / eps_r) at every sample");
        assert_near(o.v[0], 0, 0, "along the force");
        double d = t < 0.6 ? 0.25 * 0.6 * (2.5 * pow(t / 0.6, 4) - 3 * pow(t / 0.6, 5) + pow(t / 0.6, 6))
                           : 0.25 * (0.3 + t - 0.6);
        assert_near(o.x[1], d, 1e-13, "X_d = the exact integral");
        euler += o.v[1] * DT; /* the thesis' explicit Euler */
        if (k == 300) assert_near(o.speed, 0.125, 1e-14, "V_p(0.3) = V0 / 2");
        if (k == 600) {
            assert_true(o.events & RTTG_EVENT_CRUISE);
            assert_int_equal(o.phase, RTTG_CRUISE);
            assert_near(o.x[1], 0.3 * 0.25, 1e-13, "rise distance 0.300 V0");
        }
    }
    /* Euler drifts by one sample's worth (within the digest's 1e-3 V0), the closed form does not */
    assert_near(x_euler + euler, o.x[1], 1e-3 * 0.25, "Euler within 1e-3");
    assert_true(fabs(x_euler + euler - o.x[1]) > 1e-5 * 0.25);
}

/* ---- target 3: the automaton with hysteresis ----------------------------------------------- */

typedef struct {
    double t_rise, t_fall, t_cruise, t_stop, length;
    int rises, falls, bad_phase;
} run_t;

/* |F| = 3 sin(pi t / 10) along DIR for t in [0, 10], then 0; 12 s at 1 kHz */
static run_t sinusoid_run(const rttg_params_t *p, double v0)
{
    rttg_t r = make(p);
    run_t run = { -1, -1, -1, -1, 0, 0, 0, 0 };
    double dir[2] = { cos(2.0), sin(2.0) };
    rttg_out_t o;
    double xprev[2] = { 0, 0 };
    rttg_phase_t last = RTTG_STOP;
    for (int k = 1; k <= 12000; k++) {
        double t = k * DT, m = t <= 10 ? 3 * sin(M_PI * t / 10) : 0;
        double f[2] = { m * dir[0], m * dir[1] };
        rttg_step(&r, T_US, f, &o);
        run.length += hypot(o.x[0] - xprev[0], o.x[1] - xprev[1]);
        xprev[0] = o.x[0];
        xprev[1] = o.x[1];
        if (o.events & RTTG_EVENT_RISE) run.t_rise = t, run.rises++;
        if (o.events & RTTG_EVENT_FALL) run.t_fall = t, run.falls++;
        if (o.events & RTTG_EVENT_CRUISE) run.t_cruise = t;
        if (o.events & RTTG_EVENT_STOP) run.t_stop = t;
        /* the fixed cycle stop -> rise -> cruise -> fall -> stop */
        if (o.phase != last && o.phase != (rttg_phase_t)((last + 1) % 4)) run.bad_phase++;
        last = o.phase;
        assert_true(o.speed <= v0 * (1 + 1e-15));
    }
    return run;
}

static void hysteresis_events(void **unused)
{
    rttg_params_t p = rttg_test_params(1, 0.75, 0.25, 0.3, 0.3, 0); /* the thesis' automaton: no filter */
    run_t run = sinusoid_run(&p, 0.25);
    double t_rise = 10 / M_PI * asin(1.0 / 3), t_fall = 10 - 10 / M_PI * asin(0.25);
    assert_near(t_rise, 1.0817, 1e-4, "digest's rise time");
    assert_near(t_fall, 9.1957, 1e-4, "digest's fall time");
    print_message("hysteresis: rise %.3f s, cruise %.3f s, fall %.3f s, stop %.3f s, path %.6f m = %.4f V0\n",
                  run.t_rise, run.t_cruise, run.t_fall, run.t_stop, run.length, run.length / 0.25);
    assert_int_equal(run.rises, 1);
    assert_int_equal(run.falls, 1);
    assert_int_equal(run.bad_phase, 0);
    assert_near(run.t_rise, t_rise, DT, "rise event within one sample");
    assert_near(run.t_fall, t_fall, DT, "fall event within one sample");
    assert_near(run.t_cruise, t_rise + 0.3, DT, "cruise from 1.3817 s");
    assert_near(run.t_stop, t_fall + 0.3, DT, "stop from 9.4957 s");
    assert_near(run.length, 8.1140 * 0.25, 2e-3 * 0.25, "path length 8.1140 V0");
    /* exactly V0 (t_f - t_r) on the sample grid: the rise and fall each lose eps / 2 */
    assert_near(run.length, 0.25 * (run.t_fall - run.t_rise), 1e-12, "path length, exact");

    /* with a single 1 N threshold the fall comes at 10 - (10 / pi) asin(1/3) instead */
    p.f_th_minus = 1;
    run = sinusoid_run(&p, 0.25);
    assert_near(run.t_fall, 10 - t_rise, DT, "no hysteresis: falls at 1 N");
}

/* the continuous first-order response to A sin(w t) from rest: the filter's reference */
static double filtered_sine(double amp, double w, double wc, double t)
{
    double r = w / wc;
    return amp / (1 + r * r) * (sin(w * t) - r * cos(w * t) + r * exp(-wc * t));
}

static double crossing(double amp, double w, double wc, double level, double lo, double hi)
{
    /* bisection on a bracket where the response crosses LEVEL once */
    double flo = filtered_sine(amp, w, wc, lo) - level;
    for (int i = 0; i < 100; i++) {
        double mid = 0.5 * (lo + hi), fm = filtered_sine(amp, w, wc, mid) - level;
        if ((fm > 0) == (flo > 0)) lo = mid, flo = fm;
        else hi = mid;
    }
    return 0.5 * (lo + hi);
}

static void filter_delay(void **unused)
{
    /* with the default 20 Hz filter the events come at the filtered force's crossings */
    rttg_params_t p = rttg_test_params(1, 0.75, 0.25, 0.3, 0.3, 20);
    run_t run = sinusoid_run(&p, 0.25);
    double w = M_PI / 10, wc = 2 * M_PI * 20;
    double tr = crossing(3, w, wc, 1.0, 0.5, 2.0), tf = crossing(3, w, wc, 0.75, 8.5, 9.9);
    assert_int_equal(run.rises, 1);
    assert_int_equal(run.falls, 1);
    assert_near(run.t_rise, tr, DT, "filtered rise");
    assert_near(run.t_fall, tf, DT, "filtered fall");
    /* the delay is about 1 / wc on a slow ramp */
    assert_near(run.t_rise - 10 / M_PI * asin(1.0 / 3), 1 / wc, 2 * DT, "filter lag");
}

/* ---- target 4: no chattering --------------------------------------------------------------- */

static int noisy_transitions(double f_th_minus, double fc, int *falls)
{
    rttg_params_t p = rttg_test_params(1, f_th_minus, 0.25, 0.3, 0.3, fc);
    rttg_t r = make(&p);
    rng_state = 0x1234567ull;
    rttg_out_t o;
    for (int k = 1; k <= 500; k++) { /* a clean ramp up to 1.0 N */
        double f[2] = { 1.0 * k / 500, 0 };
        rttg_step(&r, T_US, f, &o);
    }
    int rises = 0;
    *falls = 0;
    for (int k = 0; k < 5000; k++) { /* 5 s of 1.0 + U(-0.1, 0.1) N */
        double f[2] = { 1.0 + uniform(-0.1, 0.1), 0 };
        rttg_step(&r, T_US, f, &o);
        rises += !!(o.events & RTTG_EVENT_RISE);
        *falls += !!(o.events & RTTG_EVENT_FALL);
    }
    return (int)r.rises;
}

static void no_chattering(void **unused)
{
    int falls;
    /* hysteresis 1 / 0.75 N: exactly one entry into Sigma_mouv, none back */
    assert_int_equal(noisy_transitions(0.75, 0, &falls), 1);
    assert_int_equal(falls, 0);
    assert_int_equal(noisy_transitions(0.75, 20, &falls), 1);
    assert_int_equal(falls, 0);
    /* a single 1 N threshold chatters, with the filter or without */
    int rises = noisy_transitions(1.0, 0, &falls);
    assert_true(rises > 100 && falls > 100);
    rises = noisy_transitions(1.0, 20, &falls);
    assert_true(rises > 10 && falls > 10);
}

/* ---- target 5: colinearity ----------------------------------------------------------------- */

static void colinearity(void **unused)
{
    rttg_params_t p = rttg_test_params(1, 0.75, 0.25, 0.3, 0.3, 0);
    rttg_t r = make(&p);
    double f[2] = { -2, 2 };
    rttg_out_t o;
    for (int k = 0; k < 400; k++) rttg_step(&r, T_US, f, &o);
    assert_int_equal(o.phase, RTTG_CRUISE);
    assert_near(o.v[0], -0.25 * M_SQRT1_2, 1e-9 * 0.25, "Xd' = V0 (-0.7071, 0.7071): x");
    assert_near(o.v[1], 0.25 * M_SQRT1_2, 1e-9 * 0.25, "y (atan would flip the sense)");

    /* random forces above the threshold, with the default filter: colinear with the filtered
     * force, same sense, |Xd'| = V0 in cruise */
    p.filter_hz = 20;
    r = make(&p);
    double ang = 0.3;
    int cruising = 0;
    for (int k = 0; k < 20000; k++) {
        ang += uniform(-0.05, 0.05);
        double m = uniform(1.5, 30);
        double fk[2] = { m * cos(ang), m * sin(ang) };
        rttg_step(&r, T_US, fk, &o);
        if (o.phase != RTTG_CRUISE) continue;
        cruising++;
        double nf = vnorm(o.force), nv = vnorm(o.v);
        double cross = o.v[0] * o.force[1] - o.v[1] * o.force[0];
        double dot = o.v[0] * o.force[0] + o.v[1] * o.force[1];
        assert_true(fabs(cross) <= 1e-9 * nv * nf);
        assert_true(dot > 0);
        assert_near(nv, 0.25, 1e-9 * 0.25, "|Xd'| = V0");
    }
    assert_true(cruising > 19000);
}

static void analytic_acceleration_and_frozen_fall(void **unused)
{
    /* a force turning at 0.5 rad/s: Xd'' = V' u + V theta' u_perp, against differences of Xd' */
    rttg_params_t p = rttg_test_params(1, 0.75, 0.25, 0.3, 0.3, 20);
    rttg_t r = make(&p);
    rttg_out_t o, prev;
    memset(&prev, 0, sizeof prev);
    double worst = 0;
    for (int k = 1; k <= 3000; k++) {
        double t = k * DT, f[2] = { 3 * cos(0.5 * t), 3 * sin(0.5 * t) };
        rttg_step(&r, T_US, f, &o);
        if (k > 100 && k % 7 == 0) { /* a = (v_k - v_{k-1}) / dt + O(dt) */
            double ax = (o.v[0] - prev.v[0]) / DT, ay = (o.v[1] - prev.v[1]) / DT;
            worst = fmax(worst, hypot(ax - o.a[0], ay - o.a[1]));
        }
        prev = o;
    }
    /* the O(dt) difference: jerk ~ 5.8 V0 / eps^2 = 16 m/s^3 -> 16 mm/s^2 per ms; centripetal 0.125 m/s^2 */
    assert_true(worst < 0.02);
    assert_int_equal(o.phase, RTTG_CRUISE);
    assert_near(hypot(o.a[0], o.a[1]), 0.25 * 0.5, 1e-3, "centripetal V0 theta'");
    /* the fall keeps the last motion direction whatever the (sub-threshold) force does */
    double u[2] = { o.direction[0], o.direction[1] }, u_fall[2] = { 0, 0 };
    int falls = 0;
    for (int k = 0; k < 400; k++) {
        double f[2] = { uniform(-0.5, 0.5), uniform(-0.5, 0.5) };
        rttg_out_t before = o;
        rttg_step(&r, T_US, f, &o);
        if (o.events & RTTG_EVENT_FALL) { /* frozen at the last direction in motion */
            falls++;
            assert_near(o.direction[0], before.direction[0], 0, "the last motion direction x");
            assert_near(o.direction[1], before.direction[1], 0, "y");
            assert_true(hypot(o.direction[0] - u[0], o.direction[1] - u[1]) < 0.2);
            u[0] = o.direction[0];
            u[1] = o.direction[1];
            u_fall[0] = u[0];
        }
        if (o.phase == RTTG_FALL && o.speed > 0) {
            assert_near(o.v[0] / o.speed, u[0], 1e-12, "frozen x");
            assert_near(o.v[1] / o.speed, u[1], 1e-12, "frozen y");
            assert_near(o.a[0] * u[1] - o.a[1] * u[0], 0, 1e-12, "no turning in the fall");
        }
    }
    assert_int_equal(falls, 1);
    assert_true(u_fall[0] != 0);
    assert_int_equal(o.phase, RTTG_STOP);
}

/* ---- target 6: signed thresholds (penducobot) ---------------------------------------------- */

static void signed_thresholds(void **unused)
{
    const double L = 5;
    rttg_params_t p = rttg_test_params(4.475, 4.475, 0.25, 0.6, 0.3, 0);
    p.radius = L;
    assert_near(L * p.f_th, 22.375, 1e-12, "equivalent torque threshold L f_th");
    double omega0 = 0.25 / L;
    struct {
        double f;
        double sense;
    } cases[] = { { 5, 1 }, { -5, -1 }, { 4, 0 }, { -4, 0 }, { 4.474, 0 }, { -4.474, 0 }, { 4.475, 1 } };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        rttg_t r = make(&p);
        double x0[2] = { -M_PI / 4, 0 };
        rttg_reset(&r, x0);
        rttg_out_t o;
        for (int k = 0; k < 1000; k++) rttg_step_signed(&r, T_US, cases[i].f, &o);
        if (cases[i].sense == 0) {
            assert_int_equal(o.phase, RTTG_STOP);
            assert_int_equal(r.rises, 0);
            assert_true(o.x[0] == -M_PI / 4 && o.v[0] == 0);
        } else {
            assert_int_equal(o.phase, RTTG_CRUISE);
            assert_near(o.v[0], cases[i].sense * omega0, 1e-15, "omega0~ = sign <F, v> |omega0|");
            assert_near(o.direction[0], cases[i].sense, 0, "sense");
            assert_near(o.speed, 0.25, 1e-15, "tip speed L |theta'| = V0");
            /* theta_d exact: rise 0.3 omega0, then cruise for 1 s - 0.6 s */
            assert_near(o.x[0] + M_PI / 4, cases[i].sense * omega0 * (0.3 + 0.999 - 0.6), 1e-14, "theta_d");
        }
    }
    /* the thesis' stops: h_f+ (F falls below +f_th) and h_r- (F rises above -f_th) */
    rttg_t r = make(&p);
    rttg_out_t o;
    for (int k = 0; k < 1000; k++) rttg_step_signed(&r, T_US, -6, &o);
    rttg_step_signed(&r, T_US, -4.4, &o);
    assert_true(o.events & RTTG_EVENT_FALL);
    for (int k = 0; k < 400; k++) rttg_step_signed(&r, T_US, 0, &o);
    assert_int_equal(o.phase, RTTG_STOP);
    /* a planar step on a signed generator is refused */
    double f2[2] = { 1, 1 };
    assert_int_equal(rttg_step(&r, T_US, f2, &o), -1);
    rttg_params_t q = rttg_test_params(1, 0.75, 0.25, 0.3, 0.3, 0);
    rttg_t planar = make(&q);
    assert_int_equal(rttg_step_signed(&planar, T_US, 5, &o), -1);
    assert_int_equal(planar.t_us, 0);
}

/* ---- continuity on interrupted transients -------------------------------------------------- */

static void interrupted_transients(void **unused)
{
    rttg_params_t p = rttg_test_params(1, 0.75, 0.25, 0.6, 0.3, 0);
    rttg_t r = make(&p);
    /* push; release at 0.12 s into the rise; push again 0.1 s into the fall; then hold */
    double prev = 0, amax_rise = 1.875 * 0.25 / 0.6, amax_fall = 1.875 * 0.25 / 0.3;
    rttg_out_t o;
    double v_at_release = -1;
    for (int k = 1; k <= 2000; k++) {
        double m = k < 120 ? 2 : k < 220 ? 0 : 2;
        double f[2] = { m, 0 };
        rttg_step(&r, T_US, f, &o);
        if (k == 120) {
            assert_true(o.events & RTTG_EVENT_FALL);
            v_at_release = o.speed;
        }
        if (k == 220) assert_true(o.events & RTTG_EVENT_RISE);
        /* continuous: no sample-to-sample jump beyond the transients' peak acceleration */
        assert_true(fabs(o.speed - prev) <= fmax(amax_rise, amax_fall) * DT + 1e-15);
        prev = o.speed;
    }
    /* V_i := V_p at the event: the fall started from the rise's value, not from V0 (Fig. 3.3's
     * stored omega0) -- that would be a jump of V0 - V_p */
    double v_rise;
    rttg_profile(0, 0.25, 0.6, 0.119, &v_rise, NULL, NULL, NULL);
    assert_near(v_at_release, v_rise, 1e-15, "fall from the current V_p");
    assert_true(v_at_release < 0.25 * 0.1);
    assert_int_equal(o.phase, RTTG_CRUISE);
    assert_int_equal(r.rises, 2);
    assert_int_equal(r.falls, 1);

    /* the signed variant reversing: +6 N then -6 N at once; theta_d' continuous through zero */
    rttg_params_t s = rttg_test_params(4.475, 4.475, 0.25, 0.6, 0.3, 0);
    s.radius = 5;
    r = make(&s);
    double w0 = 0.05, pv = 0, vmin = 1;
    for (int k = 1; k <= 3000; k++) {
        rttg_step_signed(&r, T_US, k < 1000 ? 6 : -6, &o);
        assert_true(fabs(o.v[0] - pv) <= 1.875 * 2 * w0 / 0.3 * DT + 1e-15);
        assert_true(fabs(o.v[0]) <= w0 * (1 + 1e-15));
        pv = o.v[0];
        vmin = fmin(vmin, o.v[0]);
    }
    assert_near(o.v[0], -w0, 1e-15, "cruising clockwise");
    assert_near(vmin, -w0, 1e-15, "");
}

/* ---- target 15: the speed bound over any force history ------------------------------------- */

static void speed_bound_invariant(void **unused)
{
    rng_state = 0xfeedbeefull;
    for (int variant = 0; variant < 4; variant++) {
        rttg_params_t p = rttg_test_params(uniform(0.5, 5), 0, 0.25, uniform(0.01, 1), uniform(0.01, 1),
                                           variant % 2 ? 0 : uniform(1, 200));
        p.f_th_minus = p.f_th * uniform(0.3, 1);
        if (variant >= 2) p.radius = uniform(0.5, 6);
        rttg_t r = make(&p);
        double f[2] = { 0, 0 };
        int bad = 0;
        for (int k = 0; k < 50000; k++) {
            double u = uniform(0, 1);
            if (u < 0.01) f[0] = uniform(-1e6, 1e6), f[1] = uniform(-1e6, 1e6); /* spikes */
            else if (u < 0.02) f[0] = f[1] = 0;                                 /* release */
            else f[0] += uniform(-1, 1), f[1] += uniform(-1, 1);                /* wander */
            double g[2] = { f[0], f[1] };
            if (uniform(0, 1) < 0.001) g[k % 2] = k % 3 ? NAN : INFINITY; /* sensor fault */
            int64_t dt = 1000 + (int64_t)uniform(-300, 300);              /* jitter */
            rttg_out_t o;
            int rc = p.radius > 0 ? rttg_step_signed(&r, dt, g[0], &o) : rttg_step(&r, dt, g, &o);
            bad += rc != 0;
            double tip = p.radius > 0 ? p.radius * fabs(o.v[0]) : vnorm(o.v);
            if (!(tip <= 0.25 * (1 + 1e-12)) || !(o.speed <= 0.25 * (1 + 1e-12)))
                fail_msg("variant %d, sample %d: |Xd'| = %.17g > V0", variant, k, tip);
            assert_true(isfinite(o.x[0]) && isfinite(o.x[1]) && isfinite(o.a[0]) && isfinite(o.a[1]));
        }
        assert_int_equal(r.violations, 0);
        assert_true(bad > 0 && r.bad_inputs == bad);
        assert_true(r.rises > 10);
    }
    /* a non-finite force counts as none: the robot stops */
    rttg_params_t p = rttg_test_params(1, 0.75, 0.25, 0.3, 0.3, 0);
    rttg_t r = make(&p);
    double push[2] = { 3, 0 }, bad[2] = { NAN, 1 };
    rttg_out_t o;
    for (int k = 0; k < 500; k++) rttg_step(&r, T_US, push, &o);
    assert_int_equal(rttg_step(&r, T_US, bad, &o), -1);
    assert_true(o.events & RTTG_EVENT_FALL && o.events & RTTG_EVENT_BAD_INPUT);
    assert_int_equal(rttg_step(&r, -5, push, &o), -1); /* negative dt: no time passes */
    assert_int_equal(r.t_us, 501000);
}

/* ---- time injection, sampling ahead, hold -------------------------------------------------- */

static void time_injection_and_sampling(void **unused)
{
    rttg_params_t p = rttg_test_params(1, 0.75, 0.25, 0.6, 0.3, 0);
    rttg_t r = make(&p);
    double f[2] = { 0, 2 };
    rttg_out_t o, ahead;
    int64_t t = 0;
    rttg_step(&r, 500, f, &o); /* the event at t = 500 us */
    t = 500;
    for (int k = 0; k < 900; k++) {
        int64_t dt = k % 2 ? 1250 : 700; /* irregular ticks */
        rttg_sample(&r, dt / 1e6, &ahead);
        rttg_step(&r, dt, f, &o);
        t += dt;
        double tau = (t - 500) / 1e6, v;
        rttg_profile(0, 0.25, 0.6, tau, &v, NULL, NULL, NULL);
        assert_near(o.speed, v, 1e-15, "profile at the accumulated time");
        assert_near(ahead.v[1], o.v[1], 1e-15, "sample ahead = the next step (no event)");
        assert_near(ahead.x[1], o.x[1], 1e-15, "");
        assert_near(ahead.a[1], o.a[1], 1e-15, "");
    }
    /* a zero tick changes nothing */
    rttg_out_t again;
    rttg_step(&r, 0, f, &again);
    assert_near(again.x[1], o.x[1], 0, "dt = 0");
    /* hold: stop at once where asked, the next push restarts from zero speed */
    double here[2] = { 1, 2 };
    rttg_hold(&r, here);
    assert_int_equal(r.out.phase, RTTG_STOP);
    assert_true(r.out.speed == 0 && r.out.x[0] == 1 && r.out.x[1] == 2);
    rttg_step(&r, T_US, f, &o);
    assert_true(o.events & RTTG_EVENT_RISE);
    assert_near(o.speed, 0, 0, "restart from rest");
    rttg_step(&r, T_US, f, &o);
    assert_true(o.speed > 0 && o.x[1] > 2);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(config_table),          cmocka_unit_test(refused_parameters),
        cmocka_unit_test(quintic_rise),          cmocka_unit_test(quintic_fall),
        cmocka_unit_test(generator_rise_exact),  cmocka_unit_test(hysteresis_events),
        cmocka_unit_test(filter_delay),          cmocka_unit_test(no_chattering),
        cmocka_unit_test(colinearity),           cmocka_unit_test(analytic_acceleration_and_frozen_fall),
        cmocka_unit_test(signed_thresholds),     cmocka_unit_test(interrupted_transients),
        cmocka_unit_test(speed_bound_invariant), cmocka_unit_test(time_injection_and_sampling),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
