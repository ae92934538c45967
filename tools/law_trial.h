/* law_trial.h - a rig's control law stepping on states of the rig's own model, off the bus: the
 * law enabled on the model's initial state and asked to move every joint 0.01 rad from there,
 * the model integrated over each tick with the law's inputs, saturated. A law that follows the
 * expert's probe stream (the probe law) gets one: 100 Hz samples of a 0.5 Hz sweep of the joints
 * from there, through the direct model, each sent one period ahead, engaged. What rig-lawbench times,
 * and what tests/unit/test_noalloc.c counts the allocations of: one loop for both. Header-only
 * (each tools/NAME.c is a program of its own, linked from its one object). */
#ifndef HILRIG_LAW_TRIAL_H
#define HILRIG_LAW_TRIAL_H

#include <math.h>
#include <stdint.h>
#include "laws/law.h"
#include "laws/probe_law.h"
#include "sim/measure.h"
#include "sim/probe_geometry.h"
#include "sim/sim.h"

typedef struct {
    law_t *law;
    const model_t *model;
    sim_t *sim;
    msg_state_t state; /* the latest, measured on the model */
    double q_ref[MSG_MAX_JOINTS], qd_ref[MSG_MAX_JOINTS], u[MODEL_MAX_U], f[MODEL_MAX_F];
    double probe_alpha, q0[3];         /* the probe stream: the wrist's alpha (0: none), the sweep's start */
    probe_target_in_t probe_target[2]; /* the sample in effect, the one ahead */
} law_trial_t;

/* LAW enabled on the state of SIM (M's integration, at its initial state), the references set. */
static inline void law_trial_start(law_trial_t *t, law_t *law, const model_t *m, sim_t *sim)
{
    *t = (law_trial_t){ .law = law, .model = m, .sim = sim, .state = { .num_joints = m->nq } };
    measure_state(&t->state, m, sim_state(sim), t->u, t->f);
    double hold[MSG_MAX_JOINTS];
    law_enable(law, &t->state, hold);
    for (int j = 0; j < m->nq; j++) {
        t->q_ref[j] = t->state.position[j] + 0.01;
        t->qd_ref[j] = NAN;
    }
}

/* A probe stream for the law, on a wrist of ALPHA (the rig's model.probe.alpha). */
static inline void law_trial_probe_stream(law_trial_t *t, double alpha)
{
    t->probe_alpha = alpha;
    for (int j = 0; j < 3; j++) t->q0[j] = t->state.position[j];
}

static inline probe_target_in_t law_trial_probe_sample(const law_trial_t *t, int64_t utime)
{
    double w = sin(M_PI * (double)utime * 1e-6),
           q[3] = { t->q0[0] + 0.01 + 0.2 * w, t->q0[1] + 0.1 * w, t->q0[2] - 0.15 * w };
    probe_euler_t e = probe_direct(t->probe_alpha, q);
    return (probe_target_in_t){ .utime = utime,
                                .seq = utime / 10000,
                                .psi = e.psi,
                                .theta = e.theta,
                                .phi = e.phi,
                                .contact_force = 1.0,
                                .engage = true };
}

/* The law's step of DT_US on the latest state: its inputs into t->u. */
static inline void law_trial_step(law_trial_t *t, int64_t dt_us)
{
    if (t->probe_alpha != 0) {
        int64_t in_effect = t->state.utime / 10000 * 10000;
        t->probe_target[0] = law_trial_probe_sample(t, in_effect);
        t->probe_target[1] = law_trial_probe_sample(t, in_effect + 10000);
        t->law->probe_target = &t->probe_target[0];
        t->law->probe_ahead = &t->probe_target[1];
        t->law->probe_ahead_count = 1;
    }
    law_step(t->law, dt_us, &t->state, t->q_ref, t->qd_ref, t->qd_ref, t->u);
}

/* The inputs saturated, the model integrated to T_END_S with them and its state measured; -1
 * with ERR when the integration fails. */
static inline int law_trial_advance(law_trial_t *t, double t_end_s, char err[ERR_LEN])
{
    const model_t *m = t->model;
    if (m->saturate) m->saturate(m, t->u, t->u);
    if (sim_advance(t->sim, t_end_s, t->u, t->f, err)) return -1;
    measure_state(&t->state, m, sim_state(t->sim), t->u, t->f);
    t->state.utime = (int64_t)llround(t_end_s * 1e6);
    return 0;
}

#endif
