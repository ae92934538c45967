#include "laws/rttg.h"
#include <math.h>
#include <stdio.h>
#include <string.h>

static const config_field_t fields[] = { RTTG_CONFIG_FIELDS(0) };

_Static_assert(sizeof fields / sizeof fields[0] == RTTG_NUM_CONFIG_FIELDS, "RTTG_NUM_CONFIG_FIELDS");

const config_field_t *rttg_config_fields(size_t *n)
{
    *n = sizeof fields / sizeof fields[0];
    return fields;
}

int rttg_check(const rttg_params_t *p, char err[ERR_LEN])
{
    /* the config table's ranges, for params filled by hand */
    for (size_t i = 0; i < sizeof fields / sizeof fields[0]; i++) {
        double v = *(const double *)((const char *)p + fields[i].offset);
        if (!isfinite(v) || v < fields[i].min || v > fields[i].max) {
            snprintf(err, ERR_LEN, "%s = %g: must be in %s%g, %g]", fields[i].key, v,
                     fields[i].min > 0 && fields[i].min < 1e-300 ? "(" : "[",
                     fields[i].min < 1e-300 ? 0 : fields[i].min, fields[i].max);
            return -1;
        }
    }
    if (p->f_th_minus > p->f_th) {
        snprintf(err, ERR_LEN,
                 "law.rttg.f_th_minus = %g: must be at most law.rttg.f_th = %g "
                 "(the stop threshold is the hysteresis' lower one)",
                 p->f_th_minus, p->f_th);
        return -1;
    }
    if (!isfinite(p->radius) || p->radius < 0) {
        snprintf(err, ERR_LEN, "rttg radius = %g: must be >= 0 (0: planar variant)", p->radius);
        return -1;
    }
    if (!isfinite(p->speed_limit) || p->speed_limit < 0) {
        snprintf(err, ERR_LEN, "rttg speed_limit = %g: must be >= 0 (0: ISO 10218's %g m/s)", p->speed_limit,
                 RTTG_ISO_SPEED_LIMIT);
        return -1;
    }
    double limit = p->speed_limit > 0 ? p->speed_limit : RTTG_ISO_SPEED_LIMIT;
    if (p->V0 > limit) {
        snprintf(err, ERR_LEN,
                 "law.rttg.V0 = %g: the cruise speed of the interaction point "
                 "(m/s) must not exceed %g m/s%s",
                 p->V0, limit, p->speed_limit > 0 ? "" : " (ISO 10218 collaborative limit, Jlassi III.2.1.2)");
        return -1;
    }
    return 0;
}

void rttg_profile(double vi, double vf, double period, double tau, double *v, double *dv, double *ddv, double *dist)
{
    double val, d1 = 0, d2 = 0, d;
    if (tau <= 0) {
        val = vi;
        d = 0;
    } else if (tau >= period) {
        val = vf;
        d = period * (vi + vf) / 2 + vf * (tau - period);
    } else {
        double s = tau / period, dv_ = vf - vi, s2 = s * s, c = 1 - s;
        val = vi + dv_ * s2 * s * (10 - 15 * s + 6 * s2);
        d1 = dv_ / period * 30 * s2 * c * c;
        d2 = dv_ / (period * period) * 60 * s * c * (1 - 2 * s);
        d = period * (vi * s + dv_ * s2 * s2 * (2.5 - 3 * s + s2));
    }
    if (v) *v = val;
    if (dv) *dv = d1;
    if (ddv) *ddv = d2;
    if (dist) *dist = d;
}

static rttg_phase_t phase_of(bool moving, double tau, double period)
{
    if (moving) return tau < period ? RTTG_RISE : RTTG_CRUISE;
    return tau < period ? RTTG_FALL : RTTG_STOP;
}

static bool is_signed(const rttg_t *r) { return r->p.radius > 0; }

static double since(const rttg_t *r)
{
    return (double)(r->t_us - r->t0_us) / 1e6; /* exact integer difference, one rounding */
}

/* The output at TAU after the segment's start, position X; THETA_RATE: the direction's rate. */
static void fill(const rttg_t *r, double tau, const double x[2], double theta_rate, unsigned events, rttg_out_t *o)
{
    double v, dv;
    rttg_profile(r->vi, r->vf, r->period, tau, &v, &dv, NULL, NULL);
    o->profile = v;
    if (is_signed(r)) {
        o->x[0] = x[0];
        o->v[0] = v;
        o->a[0] = dv;
        o->x[1] = o->v[1] = o->a[1] = 0;
        o->speed = fabs(v) * r->p.radius;
        o->direction[0] = r->u[0];
        o->direction[1] = 0;
    } else {
        const double *u = r->u;
        for (int i = 0; i < 2; i++) {
            o->x[i] = x[i];
            o->v[i] = v * u[i];
            o->direction[i] = u[i];
        }
        o->a[0] = dv * u[0] - v * theta_rate * u[1];
        o->a[1] = dv * u[1] + v * theta_rate * u[0];
        o->speed = fabs(v);
    }
    o->force[0] = r->ff[0];
    o->force[1] = r->ff[1];
    o->since_event = tau;
    o->phase = phase_of(r->moving, tau, r->period);
    o->events = events;
}

void rttg_reset(rttg_t *r, const double x0[2])
{
    r->t_us = r->t0_us = 0;
    r->moving = false;
    r->vi = r->vf = r->period = 0;
    r->anchor[0] = r->x[0] = x0[0];
    r->anchor[1] = r->x[1] = is_signed(r) ? 0 : x0[1];
    r->dist = 0;
    r->u[0] = r->u[1] = 0;
    r->ff[0] = r->ff[1] = r->ff_rate[0] = r->ff_rate[1] = 0;
    fill(r, 0, r->x, 0, 0, &r->out);
}

void rttg_hold(rttg_t *r, const double x[2])
{
    r->moving = false;
    r->t0_us = r->t_us;
    r->vi = r->vf = r->period = 0;
    r->anchor[0] = r->x[0] = x[0];
    r->anchor[1] = r->x[1] = is_signed(r) ? 0 : x[1];
    r->dist = 0;
    fill(r, 0, r->x, 0, 0, &r->out);
}

int rttg_init(rttg_t *r, const rttg_params_t *p, char err[ERR_LEN])
{
    if (rttg_check(p, err)) return -1;
    memset(r, 0, sizeof *r);
    r->p = *p;
    r->vmax = p->radius > 0 ? p->V0 / p->radius : p->V0;
    double zero[2] = { 0, 0 };
    rttg_reset(r, zero);
    return 0;
}

/* Bad input counts as none: a negative tick is no tick, a non-finite force no intent (the robot stops). */
static unsigned sanitize(int64_t *dt_us, double *fx, double *fy)
{
    unsigned events = 0;
    if (*dt_us < 0) {
        *dt_us = 0;
        events |= RTTG_EVENT_BAD_INPUT;
    }
    if (!isfinite(*fx) || !isfinite(*fy)) {
        *fx = *fy = 0;
        events |= RTTG_EVENT_BAD_INPUT;
    }
    return events;
}

/* first-order low-pass F_f' = wc (F - F_f), exact for the sample held over the tick that
 * ends with it; its rate (1 - a) / (a T) (F - F_f) is the discrete filter's own (exact on a
 * ramp, where wc (F - F_f) would be low by wc a T / (1 - a), 6 % at 20 Hz and 1 kHz) */
static void filter_force(rttg_t *r, double dt, const double f[2])
{
    if (r->p.filter_hz > 0) {
        double wc = 2 * M_PI * r->p.filter_hz, a = exp(-wc * dt);
        for (int i = 0; i < 2; i++) {
            r->ff[i] = a * r->ff[i] + (1 - a) * f[i];
            if (dt > 0) r->ff_rate[i] = -expm1(-wc * dt) / (a * dt) * (f[i] - r->ff[i]);
        }
    } else {
        for (int i = 0; i < 2; i++) {
            r->ff[i] = f[i];
            r->ff_rate[i] = 0;
        }
    }
}

/* What the automaton decides on this tick's filtered force. */
typedef struct {
    int start;       /* sense of a start event, 0: none */
    bool stop;       /* a stop event */
    bool moving_now; /* the discrete state after the events */
    double mag;      /* |F_f| (planar) or the signed F_f */
    double unew[2];  /* the motion direction after this tick */
} rttg_trigger_t;

/* the automaton: a Schmitt trigger on the filtered force */
static rttg_trigger_t trigger(const rttg_t *r, bool planar)
{
    const rttg_params_t *p = &r->p;
    rttg_trigger_t t = { 0 };
    t.mag = planar ? hypot(r->ff[0], r->ff[1]) : r->ff[0];
    if (planar) {
        if (!r->moving && t.mag >= p->f_th) t.start = 1;
        else if (r->moving && t.mag < p->f_th_minus) t.stop = true;
    } else {
        if (!r->moving) t.start = t.mag >= p->f_th ? 1 : t.mag <= -p->f_th ? -1 : 0;
        else if (r->u[0] * t.mag < p->f_th_minus) t.stop = true;
    }
    t.moving_now = t.start ? true : t.stop ? false : r->moving;
    t.unew[0] = r->u[0];
    t.unew[1] = r->u[1];
    if (planar && t.moving_now) { /* |F_f| >= f_th_minus > 0 here */
        t.unew[0] = r->ff[0] / t.mag;
        t.unew[1] = r->ff[1] / t.mag;
    }
    return t;
}

/* the position over (t_prev, t] at TAU into the old segment, in closed form */
static void advance_position(rttg_t *r, double tau, bool planar, const rttg_trigger_t *t)
{
    double dist;
    rttg_profile(r->vi, r->vf, r->period, tau, NULL, NULL, NULL, &dist);
    if (planar) {
        double w[2] = { r->u[0], r->u[1] }; /* fall, stop, or the last motion direction */
        if (r->moving && t->moving_now) {
            double s0 = r->u[0] + t->unew[0], s1 = r->u[1] + t->unew[1], n = hypot(s0, s1);
            w[0] = n > 1e-9 ? s0 / n : t->unew[0];
            w[1] = n > 1e-9 ? s1 / n : t->unew[1];
        }
        double dd = dist - r->dist;
        r->x[0] += dd * w[0];
        r->x[1] += dd * w[1];
    } else {
        r->x[0] = r->anchor[0] + dist;
    }
    r->dist = dist;
}

/* an event at TAU into the old segment: the new segment starts where the old one is (V_i := V) */
static unsigned begin_segment(rttg_t *r, double tau, bool planar, const rttg_trigger_t *t)
{
    double vnow;
    rttg_profile(r->vi, r->vf, r->period, tau, &vnow, NULL, NULL, NULL);
    r->vi = vnow;
    r->t0_us = r->t_us;
    r->dist = 0;
    r->anchor[0] = r->x[0];
    r->anchor[1] = r->x[1];
    if (t->start) {
        r->moving = true;
        r->vf = t->start * r->vmax;
        r->period = r->p.eps_rise;
        if (planar) {
            r->u[0] = t->unew[0];
            r->u[1] = t->unew[1];
        } else {
            r->u[0] = t->start;
        }
        r->rises++;
        return RTTG_EVENT_RISE;
    }
    /* the direction (sense) stays frozen through the fall */
    r->moving = false;
    r->vf = 0;
    r->period = r->p.eps_fall;
    r->falls++;
    return RTTG_EVENT_FALL;
}

/* the safety invariant |Xd'| <= V0 holds by construction; keep it enforced regardless */
static void enforce_speed_limit(rttg_t *r)
{
    double V0 = r->p.V0;
    if (!(r->out.speed <= V0 * (1 + 1e-12))) {
        double k = V0 / r->out.speed;
        for (int i = 0; i < 2; i++) r->out.v[i] *= k;
        r->out.profile *= k;
        r->out.speed = V0;
        r->violations++;
    }
}

static int step(rttg_t *r, int64_t dt_us, double fx, double fy, rttg_out_t *out)
{
    const bool planar = !is_signed(r);
    unsigned events = sanitize(&dt_us, &fx, &fy);
    double f[2] = { fx, planar ? fy : 0 };
    double tau_prev = since(r);
    r->t_us += dt_us;
    filter_force(r, (double)dt_us / 1e6, f);

    rttg_trigger_t t = trigger(r, planar);
    double tau = since(r);
    advance_position(r, tau, planar, &t);
    if (t.start || t.stop) {
        events |= begin_segment(r, tau, planar, &t);
        tau = 0;
    } else {
        if (planar && r->moving) {
            r->u[0] = t.unew[0];
            r->u[1] = t.unew[1];
        }
        if (tau_prev < r->period && tau >= r->period) events |= r->moving ? RTTG_EVENT_CRUISE : RTTG_EVENT_STOP;
    }

    /* the direction's rate, from the filter's ODE: theta_h' = (F_f x F_f') / |F_f|^2 */
    double theta_rate = 0;
    if (planar && r->moving && r->p.filter_hz > 0)
        theta_rate = (r->ff[0] * r->ff_rate[1] - r->ff[1] * r->ff_rate[0]) / (t.mag * t.mag);

    fill(r, tau, r->x, theta_rate, events, &r->out);
    enforce_speed_limit(r);
    if (events & RTTG_EVENT_BAD_INPUT) r->bad_inputs++;
    if (out) *out = r->out;
    return events & RTTG_EVENT_BAD_INPUT ? -1 : 0;
}

int rttg_step(rttg_t *r, int64_t dt_us, const double force[2], rttg_out_t *out)
{
    if (is_signed(r)) {
        if (out) *out = r->out;
        return -1;
    }
    return step(r, dt_us, force[0], force[1], out);
}

int rttg_step_signed(rttg_t *r, int64_t dt_us, double force, rttg_out_t *out)
{
    if (!is_signed(r)) {
        if (out) *out = r->out;
        return -1;
    }
    return step(r, dt_us, force, 0, out);
}

void rttg_sample(const rttg_t *r, double ahead_s, rttg_out_t *out)
{
    double tau = since(r) + ahead_s, dist, x[2];
    rttg_profile(r->vi, r->vf, r->period, tau, NULL, NULL, NULL, &dist);
    if (is_signed(r)) {
        x[0] = r->anchor[0] + dist;
        x[1] = 0;
    } else {
        for (int i = 0; i < 2; i++) x[i] = r->x[i] + (dist - r->dist) * r->u[i];
    }
    fill(r, tau, x, 0, 0, out);
}
