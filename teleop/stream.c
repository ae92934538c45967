#include "stream.h"
#include <math.h>
#include <stdio.h>
#include <string.h>

static const char *const probe_columns[] = { "psi", "theta", "phi", "force", "engage" };

static int64_t sample_time_us(const stream_t *s, int64_t n)
{
    return (int64_t)llround((double)n * 1e6 / s->cfg.rate_hz);
}

/* Stream time of sample N: its slot, but the script's end itself for the last one. */
static int64_t stream_time_us(const stream_t *s, int64_t n)
{
    return n == s->end_sample && !s->cfg.loop ? script_end_us(s->cfg.script) : sample_time_us(s, n);
}

/* The script's time at stream time TS: the same, or wrapped when looping. */
static int64_t script_time(const stream_t *s, int64_t ts)
{
    int64_t end = script_end_us(s->cfg.script);
    return s->cfg.loop && end > 0 ? ts % end : ts;
}

/* When the sample after the current one takes effect (the stream's promise); -1 after the last. */
static int64_t next_utime(const stream_t *s)
{
    if (!s->cfg.loop && s->sample >= s->end_sample) return -1;
    return s->start_us + stream_time_us(s, s->sample + 1);
}

int stream_init(stream_t *s, const stream_config_t *cfg, char err[ERR_LEN])
{
    memset(s, 0, sizeof *s);
    s->cfg = *cfg;
    const script_t *sc = cfg->script;
    const model_t *m = cfg->model;
    if (!(cfg->rate_hz > 0)) { return err_set(err, "teleop.rate_hz must be > 0 (is %g)", cfg->rate_hz); }
    s->probe = sc->num_columns == 5;
    for (int j = 0; s->probe && j < 5; j++) s->probe = !strcmp(sc->names[j], probe_columns[j]);
    bool match = s->probe || sc->num_columns == m->nq;
    for (int j = 0; match && !s->probe && j < m->nq; j++) match = !strcmp(sc->names[j], m->joint_name[j]);
    if (!match) {
        char want[128] = "time";
        for (int j = 0; j < m->nq; j++)
            snprintf(want + strlen(want), sizeof want - strlen(want), ",%s", m->joint_name[j]);
        return err_set(err,
                       "columns must be '%s' (or time,psi,theta,phi,force,engage) for rig %s "
                       "(found %d columns, first '%s')",
                       want, cfg->rig_name, sc->num_columns, sc->names[0]);
    }
    s->target.num_joints = m->nq;
    for (int j = 0; j < m->nq; j++) s->target.velocity[j] = s->target.acceleration[j] = NAN;
    s->end_sample = cfg->loop ? INT64_MAX : (int64_t)ceil((double)script_end_us(sc) * cfg->rate_hz / 1e6);
    s->start_us = 0;
    return 0;
}

void stream_start(stream_t *s, int64_t start_us)
{
    s->start_us = start_us;
    s->sample = 0;
}

void stream_shift(stream_t *s, int64_t dt_us) { s->start_us += dt_us; }

bool stream_done(const stream_t *s) { return s->sample > s->end_sample; }

int64_t stream_due_us(const stream_t *s)
{
    if (stream_done(s)) return INT64_MAX;
    return s->start_us + stream_time_us(s, s->sample) - s->cfg.lead_us;
}

int64_t stream_sent(const stream_t *s) { return s->sample; }

static void send_probe(stream_t *s, int64_t ts)
{
    double v[SCRIPT_MAX_COLUMNS];
    script_sample(s->cfg.script, script_time(s, ts), v, NULL);
    rig_probe_target_t m = { .utime = s->start_us + ts,
                             .seq = s->sample,
                             .psi = v[0],
                             .theta = v[1],
                             .phi = v[2],
                             .contact_force = v[3],
                             .engage = v[4] > 0.5,
                             .next_utime = next_utime(s) };
    s->cfg.probe_target(s->cfg.user, &m);
}

static void send_joints(stream_t *s, int64_t ts)
{
    msg_joint_target_t *t = &s->target;
    bool ff = s->cfg.feed_forward;
    script_sample(s->cfg.script, script_time(s, ts), t->position, ff ? t->velocity : NULL);
    if (ff) {
        /* acceleration: the change of the script's slope across half a sample either side */
        int64_t h = sample_time_us(s, 1) / 2;
        double pos[SCRIPT_MAX_COLUMNS], before[SCRIPT_MAX_COLUMNS], after[SCRIPT_MAX_COLUMNS];
        script_sample(s->cfg.script, script_time(s, ts - h), pos, before);
        script_sample(s->cfg.script, script_time(s, ts + h), pos, after);
        for (int j = 0; j < t->num_joints; j++) t->acceleration[j] = (after[j] - before[j]) / (2 * (double)h * 1e-6);
    }
    t->utime = s->start_us + ts;
    t->seq = s->sample;
    t->next_utime = next_utime(s);
    s->cfg.joint_target(s->cfg.user, t);
}

int64_t stream_process(stream_t *s, int64_t now_us)
{
    for (; stream_due_us(s) <= now_us && !stream_done(s); s->sample++) {
        int64_t ts = stream_time_us(s, s->sample);
        if (s->probe) send_probe(s, ts);
        else send_joints(s, ts);
    }
    return stream_due_us(s);
}
