/* backend_sim.c - the simulated arm: the rig's model (rig.model, lib/sim/models/) integrated with
 * CVODE, the drive's speed loop (lib/sim/drive_loop.h) for MODE_VELOCITY commands, external forces
 * from the scenario's profile (plant.scenario) plus RIG_FORCE, each taking effect at its utime.
 *   real time: ticks paced by clock_nanosleep; a command switches the held input at the moment
 *              it arrives (the zero-order hold is piecewise within a tick);
 *   lockstep:  state k is published, the plant waits for the command computed from it
 *              (plant_lockstep_wait, shared with the CAN backend), then integrates one tick:
 *              deterministic and faster than real time. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <errno.h>
#include <string.h>
#include <unistd.h>
#include "sim/drive_loop.h"
#include "sim/measure.h"
#include "force_queue.h"
#include "plant.h"
#include "sim/scenario.h"
#include "sim/sim.h"
#include "core/tick.h"

typedef struct {
    sim_t *sim;
    double u[MODEL_MAX_U]; /* actuator inputs held now, after saturation */
    scenario_t scenario;   /* force profile, and the inputs of an open-loop run */
    bool open_loop;        /* --open-loop: actuators follow the scenario, no controller */
    drive_loop_t drive;    /* the drive's speed loop, for MODE_VELOCITY commands */
    double f_script[MODEL_MAX_F], f_bus[MODEL_MAX_F], f[MODEL_MAX_F]; /* f = script + bus */
    force_queue_t forces;                                             /* RIG_FORCE waiting for their utime */
    int64_t rejected_forces;
    const model_t *model;
    const plant_t *plant; /* its clock: a RIG_FORCE is bounded by the plant's time */
    seal_t *seal;         /* the plant's */
    lcm_subscription_t *force_sub;
} sim_backend_t;

/* RIG_FORCE is rare (an operator, a scenario tool): decoded whole and bounded (core/msg.h),
 * then copied into the queue, which refuses a value beyond plant.max_force or a time more than
 * plant.max_force_lead_us after the newest tick's. */
static void on_force(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    sim_backend_t *sb = user;
    msg_force_t f;
    int len = seal_open(sb->seal, SEAL_CH_FORCE, channel, rbuf->data, (int)rbuf->data_size, tick_wall_us(), NULL);
    if (len < 0) return; /* refused, and counted by the seal */
    if (msg_force_decode(&f, rbuf->data, len)) {
        seal_refuse(sb->seal, SEAL_CH_FORCE, SEAL_MALFORMED);
        sb->rejected_forces++;
        return;
    }
    char *names[MSG_MAX_FORCES];
    for (int i = 0; i < f.num_values; i++) names[i] = f.name[i];
    const rig_force_t msg = { f.utime, f.seq, f.num_values, names, f.value };
    int64_t now = sb->plant->wall0_us + plant_tick_us(sb->plant, sb->plant->k);
    if (force_queue_push(&sb->forces, sb->model, &msg, now)) sb->rejected_forces++;
}

/* The external forces from sim time T_US on: the scenario's profile plus the RIG_FORCE values
 * that have taken effect (each holds until replaced). */
static void update_forces(sim_backend_t *sb, plant_t *p, int64_t t_us)
{
    const model_t *m = p->model;
    scenario_at(&sb->scenario, m, t_us, NULL, sb->f_script);
    int64_t now = p->wall0_us + t_us;
    force_queue_apply(&sb->forces, now, sb->f_bus);
    for (int j = 0; j < m->nf; j++) sb->f[j] = sb->f_script[j] + sb->f_bus[j];
}

/* The drive's own speed loop on the simulated motor: VALUE holds joint speed references on
 * entry and actuator inputs on return. */
static void drive_speed_loop(sim_backend_t *sb, plant_t *p, double *value)
{
    const model_t *m = p->model;
    model_output_t out;
    m->output(m, sim_state(sb->sim), sb->u, sb->f, &out);
    double ratio[MODEL_MAX_U];
    for (int j = 0; j < m->nu; j++) ratio[j] = models_motor_ratio(&p->cfg.model, j);
    int64_t now = (int64_t)llround(sim_time(sb->sim) * 1e6);
    drive_loop_step(&sb->drive, m->nu, now, p->cfg.period_us, ratio, out.velocity, value, value);
    p->mode = m->actuation;
}

/* Decides the input held from now on, for the tick that starts at TICK_US. */
static void decide_input(sim_backend_t *sb, plant_t *p, int64_t tick_us)
{
    const model_t *m = p->model;
    double value[MSG_MAX_JOINTS];
    if (sb->open_loop) {
        scenario_at(&sb->scenario, m, tick_us, value, NULL);
        p->mode = m->actuation;
        p->command_seq = -1;
    } else {
        p->mode = watchdog_output(&p->wd, tick_us, value, &p->command_seq);
    }
    if (p->mode == RIG_COMMAND_T_MODE_VELOCITY) drive_speed_loop(sb, p, value);
    else drive_loop_stop(&sb->drive);
    if (p->estop || p->mode != m->actuation) {
        p->mode = RIG_COMMAND_T_MODE_DISABLED;
        for (int j = 0; j < m->nu; j++) value[j] = 0;
    }
    if (m->saturate) m->saturate(m, value, sb->u);
    else memcpy(sb->u, value, sizeof(double) * (size_t)m->nu);
}

/* Integrates to T_US with the input held; a failure names the tick and what was held. */
static int integrate(sim_backend_t *sb, plant_t *p, int64_t t_us)
{
    double t = (double)t_us * 1e-6;
    if (t <= sim_time(sb->sim) || sim_advance(sb->sim, t, sb->u, sb->f, p->err) == 0) return 0;
    const model_t *m = p->model;
    char held[160] = "";
    for (int j = 0; j < m->nu; j++)
        snprintf(held + strlen(held), sizeof held - strlen(held), "%su%d = %g", j ? ", " : "", j, sb->u[j]);
    for (int j = 0; j < m->nf; j++)
        snprintf(held + strlen(held), sizeof held - strlen(held), ", %s = %g", m->force_name[j], sb->f[j]);
    return err_wrap(p->err, "tick %lld (%s)", (long long)p->k, held);
}

/* Integrates to T_US. A command is applied only until its state's time plus plant.watchdog_us,
 * in sim time too: past it (ticks slept through in real time), zero from there on (issue 12,
 * D11: a 200 ms stall was integrated with the old command). In lockstep the limit is never
 * reached within the one tick integrated. */
static int advance(sim_backend_t *sb, plant_t *p, int64_t t_us)
{
    if (!sb->open_loop && p->mode != RIG_COMMAND_T_MODE_DISABLED) {
        int64_t until = watchdog_expiry_us(&p->wd);
        if (t_us > until) {
            if (integrate(sb, p, until)) return -1;
            decide_input(sb, p, until); /* stale from there: zero */
        }
    }
    return integrate(sb, p, t_us);
}

static void publish(sim_backend_t *sb, plant_t *p)
{
    measure_state(&p->state, p->model, sim_state(sb->sim), sb->u, sb->f);
    plant_publish(p);
}

/* Real time: offers the pending command; if accepted, the input switches at its arrival time,
 * so the tick is integrated piecewise. The command answering the newest state is the tick's
 * last input change (forces and an e-stop take effect at tick boundaries, an older answer is
 * refused, a second answer to one state never comes): the rest of the tick is integrated at
 * once, so that at the deadline the state goes out with nothing left to do (issue 14). The same
 * two integrations as at the deadline, earlier: the same result. */
static int take_command(sim_backend_t *sb, plant_t *p, int64_t tick_us)
{
    if (!plant_offer_command(p)) return 0;
    int64_t end = tick_us + p->cfg.period_us;
    int64_t at = p->arrival_mono_us - p->start_mono_us;
    if (at > end) at = end;
    if (advance(sb, p, at)) return -1;
    decide_input(sb, p, tick_us);
    return p->wd.command.state_seq == p->k ? advance(sb, p, end) : 0;
}

/* Real time: datagrams until the tick's deadline, which a timer in the same poll keeps
 * (absolute, on CLOCK_MONOTONIC: no timeout computed and then slept twice); past the tick's
 * budget of datagrams, or stopping, a plain sleep to the deadline. */
static int run_realtime(sim_backend_t *sb, plant_t *p)
{
    tick_t tick;
    int timer = tick_timer_open(p->err);
    if (timer < 0) return -1;
    plant_start_real_time(p, &tick);
    publish(sb, p);
    int rc = 0;
    while (!plant_done(p)) {
        int64_t tick_us = plant_tick_us(p, p->k);
        bool due = false;
        if (tick_timer_arm(timer, tick_deadline_us(&tick))) {
            rc = err_set(p->err, "timerfd_settime: %s", strerror(errno));
            break;
        }
        for (int n; !due && !cli_stopping() && plant_may_handle(p); p->handled++) {
            if ((n = bus_handle_until(&p->rx, timer)) < 0) {
                rc = err_set(p->err, "LCM receive failed");
                break;
            }
            due = n == 2;
            if (p->pending && take_command(sb, p, tick_us)) {
                rc = -1;
                break;
            }
        }
        if (rc) break;
        int64_t late = due ? tick_account(&tick, tick_monotonic_us(), &p->missed) : tick_wait(&tick, &p->missed);
        timing_add(&p->lateness, late);
        p->woke_mono_us = tick_monotonic_us();
        int64_t next = tick.count - 1; /* skips ticks the process slept through */
        if (advance(sb, p, plant_tick_us(p, next))) {
            rc = -1;
            break;
        }
        timing_add(&p->integrate_after_wake, tick_monotonic_us() - p->woke_mono_us);
        p->k = next;
        decide_input(sb, p, plant_tick_us(p, p->k));
        update_forces(sb, p, plant_tick_us(p, p->k));
        publish(sb, p);
    }
    close(timer);
    return rc;
}

/* Lockstep, one tick: the input decided at t_k, the model integrated to t_k+1, state k+1 out. */
static int lockstep_tick(sim_backend_t *sb, plant_t *p)
{
    decide_input(sb, p, plant_tick_us(p, p->k));
    if (advance(sb, p, plant_tick_us(p, p->k + 1))) return -1;
    p->k++;
    update_forces(sb, p, plant_tick_us(p, p->k));
    publish(sb, p);
    return 0;
}

static int run_lockstep(sim_backend_t *sb, plant_t *p)
{
    publish(sb, p);
    while (sb->open_loop && !plant_done(p)) /* nothing to wait for: as fast as the model goes */
        if (lockstep_tick(sb, p)) return -1;
    while (!plant_done(p)) {
        int rc = plant_lockstep_wait(p, -1, NULL, NULL);
        if (rc <= 0) return rc;
        if (lockstep_tick(sb, p)) return -1;
    }
    return 0;
}

static void sim_close(void *backend, plant_t *p)
{
    sim_backend_t *sb = backend;
    if (sb->force_sub) lcm_unsubscribe(p->lcm, sb->force_sub);
    sim_destroy(sb->sim);
    scenario_free(&sb->scenario);
    free(sb);
}

static void *sim_open(plant_t *p, int *status)
{
    const model_t *m = p->model;
    sim_backend_t *sb = calloc(1, sizeof *sb);
    if (!sb) {
        snprintf(p->err, sizeof p->err, "out of memory");
        *status = 1;
        return NULL;
    }
    sb->model = m;
    sb->plant = p;
    force_queue_init(&sb->forces, p->cfg.plant.max_force_lead_us, p->cfg.plant.max_force);
    sb->open_loop = cli_extra(&p->cli, "--open-loop") != NULL;
    sb->seal = &p->seal;
    sb->force_sub = lcm_subscribe(p->lcm, p->ch_force, on_force, sb);
    char why[ERR_LEN];
    if (scenario_load(&sb->scenario, p->cfg.plant.scenario, m, sb->open_loop, why)) {
        err_set(p->err, "plant.scenario: %s", why);
        sim_close(sb, p);
        *status = 2;
        return NULL;
    }
    update_forces(sb, p, 0);
    sb->sim = sim_create(p->model, m->x0, p->cfg.plant.rtol, p->cfg.plant.atol, p->err);
    if (!sb->sim) {
        sim_close(sb, p);
        *status = 1;
        return NULL;
    }
    /* a drive with its own speed loop (plant.drive.speed) also takes speed commands */
    uint32_t modes = 1u << m->actuation;
    drive_loop_init(&sb->drive, &p->cfg.plant.drive_speed);
    if (drive_loop_configured(&p->cfg.plant.drive_speed)) modes |= 1u << RIG_COMMAND_T_MODE_VELOCITY;
    watchdog_init(&p->wd, p->cfg.plant.watchdog_us, p->cfg.period_us, m->nu, modes);
    p->state.backend = RIG_STATE_T_BACKEND_SIM;
    *status = 0;
    return sb;
}

static int sim_run(void *backend, plant_t *p)
{
    sim_backend_t *sb = backend;
    return p->cli.lockstep ? run_lockstep(sb, p) : run_realtime(sb, p);
}

static void sim_stats(const void *backend, const plant_t *p, FILE *f)
{
    const sim_backend_t *sb = backend;
    fprintf(f, ",\"rhs_evals\":%ld,\"steps\":%ld,\"events\":%ld,\"rejected_forces\":%lld,\"sim_s\":%.6f",
            sim_rhs_evals(sb->sim), sim_steps(sb->sim), sim_events(sb->sim), (long long)sb->rejected_forces,
            sim_time(sb->sim));
}

const plant_backend_t plant_backend_sim = { "sim", sim_open, sim_run, sim_stats, sim_close };
