#include "live.h"
#include <errno.h>
#include <math.h>
#include <poll.h>
#include <stdio.h>
#include <string.h>
#include <termios.h>
#include <unistd.h>
#include "core/bus.h"
#include "rig/cli.h"
#include "joystick.h"
#include "keys.h"
#include "core/msg.h"
#include "rig_probe_target_t.h"
#include "rig_status_t.h"
#include "core/tick.h"

#define DEG (180 / M_PI)
#define SCREEN_PERIOD_US 100000

typedef struct {
    const live_options_t *o;
    char ch_state[BUS_CHANNEL_LEN], ch_status[BUS_CHANNEL_LEN], ch_probe[BUS_CHANNEL_LEN];
    pose_t pose, robot;
    double robot_force;
    bool have_state;
    int64_t state_utime, state_wall_us;
    char controller[64]; /* mode, law and engagement from RIG_STATUS */
    int64_t status_wall_us;
    int64_t seq;
    struct termios saved;
    bool raw;
    bool holding;         /* the plant is silent: nothing streamed */
    seal_binding_t plant; /* the plant shown (the first heard; another once it is silent) */
} live_t;

static void on_state(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    live_t *l = user;
    msg_state_t s;
    seal_sender_t from;
    int len = seal_open(l->o->seal, SEAL_CH_STATE, channel, rbuf->data, (int)rbuf->data_size, tick_wall_us(), &from);
    if (len < 0 || msg_state_decode(&s, rbuf->data, len) || s.num_aux < 3) return;
    bool silent = l->have_state && tick_wall_us() - l->state_wall_us > l->o->cfg->controller.state_timeout_us;
    if (!seal_follow(&l->plant, &from, silent)) return; /* the robot shown is one plant's */
    l->robot = (pose_t){ s.aux[0], s.aux[1], s.aux[2], 0, false };
    l->robot_force = s.num_force ? s.force[0] : NAN;
    l->state_utime = s.utime;
    l->state_wall_us = tick_wall_us();
    l->have_state = true;
}

static void on_status(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    live_t *l = user;
    msg_status_t m;
    int len = seal_open(l->o->seal, SEAL_CH_STATUS, channel, rbuf->data, (int)rbuf->data_size, tick_wall_us(), NULL);
    if (len < 0 || msg_status_decode(&m, rbuf->data, len)) return;
    static const char *const modes[] = { "DISABLED", "ENABLED", "FAULT", "ESTOP" };
    double engaged = NAN;
    for (int i = 0; i < m.num_values; i++)
        if (!strcmp(m.value_name[i], "engaged")) engaged = m.value[i];
    snprintf(l->controller, sizeof l->controller, "%s %s%s", m.mode >= 0 && m.mode < 4 ? modes[m.mode] : "?", m.law,
             isnan(engaged)  ? ""
             : engaged > 0.5 ? ", engaged"
                             : ", not engaged");
    l->status_wall_us = tick_wall_us();
}

/* The plant silent for controller.state_timeout_us (issue 12, D4): said once on stderr, and nothing
 * is streamed (the controller keeps the last target) until states come again; HELD is the pose
 * at the start of the hold. */
static bool holding(live_t *l, pose_t *held)
{
    int64_t silence = tick_wall_us() - l->state_wall_us;
    bool silent = silence > l->o->cfg->controller.state_timeout_us;
    if (silent && !l->holding) {
        fprintf(stderr,
                "rig-teleop: no state from the plant for %lld ms: holding the last target, streaming stopped\r\n",
                (long long)(silence / 1000));
        *held = l->pose;
    } else if (!silent && l->holding) {
        fprintf(stderr, "rig-teleop: states again: streaming on from the held pose\r\n");
    }
    l->holding = silent;
    return silent;
}

static void publish(live_t *l)
{
    rig_probe_target_t m = { .utime = tick_wall_us(),
                             .seq = l->seq++,
                             .psi = l->pose.psi,
                             .theta = l->pose.theta,
                             .phi = l->pose.phi,
                             .contact_force = l->pose.force,
                             .engage = l->pose.engage,
                             .next_utime = -1 }; /* live: nothing promised */
    if (l->o->key) link_sign(l->o->key, &m);
    uint8_t buf[256];
    int n = rig_probe_target_t_encode(buf, 0, sizeof buf, &m);
    int64_t now = tick_wall_us();
    if (n > 0) seal_publish_recorded(l->o->seal, l->o->lcm, l->ch_probe, buf, n, now, l->o->record, now);
    record_report_process(l->o->report, l->o->seal, l->o->lcm, now, now);
}

static void draw(const live_t *l)
{
    int64_t now = tick_wall_us();
    printf("\033[H\033[2J");
    printf("rig-teleop interactive: %s on %s%s\r\n\r\n", l->o->cfg->name, l->o->url, l->o->key ? " (signed)" : "");
    printf("streamed  psi %8.2f deg  theta %7.2f deg  phi %8.2f deg  force %5.2f N  engage %s  seq %lld\r\n",
           l->pose.psi * DEG, l->pose.theta * DEG, l->pose.phi * DEG, l->pose.force, l->pose.engage ? "ON " : "OFF",
           (long long)l->seq);
    if (l->have_state)
        printf("robot     psi %8.2f deg  theta %7.2f deg  phi %8.2f deg  force %5.2f N  (t %.3f s)\r\n",
               l->robot.psi * DEG, l->robot.theta * DEG, l->robot.phi * DEG, l->robot_force, l->state_utime * 1e-6);
    else printf("robot     no RIG_STATE yet\r\n");
    double state_age_ms = l->have_state ? (double)(now - l->state_wall_us) / 1e3 : INFINITY;
    printf("link      state %s (%.0f ms old) | controller %s\r\n", state_age_ms < 100 ? "live" : "LOST", state_age_ms,
           l->controller[0] && now - l->status_wall_us < 500000 ? l->controller : "silent");
    printf("\r\nkeys: arrows or j/l psi, i/k theta, u/o phi (capitals: 5 deg)  +/- force  space engage\r\n"
           "      r take the robot's orientation  q quit\r\n");
    fflush(stdout);
}

static int raw_terminal(live_t *l)
{
    if (!isatty(STDIN_FILENO) || !isatty(STDOUT_FILENO)) {
        fprintf(stderr, "rig-teleop: --interactive needs a terminal on stdin and stdout\n");
        return -1;
    }
    struct termios t;
    tcgetattr(STDIN_FILENO, &l->saved);
    t = l->saved;
    cfmakeraw(&t);
    t.c_oflag |= OPOST; /* keep \n -> \r\n for messages from elsewhere */
    tcsetattr(STDIN_FILENO, TCSANOW, &t);
    l->raw = true;
    return 0;
}

int live_run(const live_options_t *o)
{
    static live_t l;
    memset(&l, 0, sizeof l);
    l.o = o;
    const char *prefix = o->cfg->channel_prefix;
    lcm_subscription_set_queue_capacity(
        lcm_subscribe(o->lcm_state, bus_channel(l.ch_state, prefix, "RIG_STATE"), on_state, &l), 1);
    lcm_subscription_set_queue_capacity(
        lcm_subscribe(o->lcm, bus_channel(l.ch_status, prefix, "RIG_STATUS"), on_status, &l), 1);
    bus_channel(l.ch_probe, prefix, "RIG_PROBE_TARGET");

    joystick_t joy = { .fd = -1 };
    char err[ERR_LEN];
    if (o->joystick && joystick_open(&joy, o->joystick, err)) {
        fprintf(stderr, "rig-teleop: %s\n", err);
        return 2;
    }
    if (o->interactive && raw_terminal(&l)) {
        joystick_close(&joy);
        return 2;
    }

    /* the pose starts where the robot is, so that engaging needs no search */
    int64_t give_up = tick_monotonic_us() + 10000000;
    if (!o->interactive) fprintf(stderr, "rig-teleop: waiting for RIG_STATE\n");
    while (!l.have_state && !cli_stopping() && tick_monotonic_us() < give_up) {
        if (o->interactive) draw(&l);
        bus_handle(o->lcm_state, SCREEN_PERIOD_US);
    }
    int rc = 0;
    bool quit = false;
    if (!l.have_state) {
        if (!cli_stopping()) fprintf(stderr, "rig-teleop: no RIG_STATE with the probe's orientation in 10 s\r\n");
        rc = cli_stopping() ? 0 : 1;
        goto out;
    }
    l.pose = l.robot;
    pose_normalise(&l.pose);

    const rig_joystick_t *p = &o->cfg->teleop.joystick;
    int64_t period_us = (int64_t)llround(1e6 / o->cfg->teleop.rate_hz), next = tick_monotonic_us(), next_draw = next,
            last_apply = next;
    keys_t keys = { 0 };
    pose_t held = l.pose;
    while (!quit && !cli_stopping()) {
        struct pollfd fds[4] = { { lcm_get_fileno(o->lcm), POLLIN, 0 },
                                 { o->interactive ? STDIN_FILENO : -1, POLLIN, 0 },
                                 { joy.fd, POLLIN, 0 },
                                 { o->lcm_state != o->lcm ? lcm_get_fileno(o->lcm_state) : -1, POLLIN, 0 } };
        int64_t wait = next - tick_monotonic_us();
        if (wait > 0 && poll(fds, 4, (int)((wait + 999) / 1000)) < 0 && errno != EINTR) {
            rc = 1;
            break;
        }
        if (fds[0].revents & POLLIN) lcm_handle(o->lcm);
        if (fds[3].revents & POLLIN) lcm_handle(o->lcm_state);
        if (fds[1].revents & POLLIN) {
            unsigned char c[32];
            ssize_t n = read(STDIN_FILENO, c, sizeof c);
            for (ssize_t i = 0; i < n; i++) {
                key_action_t a = keys_feed(&keys, c[i]);
                if (a == KEYS_QUIT) quit = true;
                keys_apply(&keys, a, &l.pose, &l.robot);
            }
        }
        if (joy.fd >= 0 && (fds[2].revents & (POLLIN | POLLHUP | POLLERR)) && joystick_poll(&joy) < 0) {
            fprintf(stderr, "rig-teleop: %s: the joystick went away\r\n", o->joystick);
            rc = 1;
            break;
        }
        int64_t now = tick_monotonic_us();
        if (now < next) continue;
        if (holding(&l, &held)) { /* the pose waits where it was, whatever the keys or sticks do */
            l.pose = held;
            next = now + period_us;
            last_apply = now; /* no sweep of the held time's stick on the way out */
            if (o->interactive && now >= next_draw) {
                draw(&l);
                next_draw = now + SCREEN_PERIOD_US;
            }
            continue;
        }
        if (joy.fd >= 0)
            joystick_apply(&joy, (double)(now - last_apply) * 1e-6, p->deadzone, p->max_rate, p->max_force_rate,
                           &l.pose, &l.robot);
        last_apply = now;
        publish(&l);
        next += period_us;
        if (next < now) next = now + period_us; /* after a stall: no burst */
        if (o->interactive && now >= next_draw) {
            draw(&l);
            next_draw = now + SCREEN_PERIOD_US;
        }
    }
out:
    if (l.raw) {
        tcsetattr(STDIN_FILENO, TCSANOW, &l.saved);
        printf("\r\n");
    }
    joystick_close(&joy);
    if (!rc) fprintf(stderr, "rig-teleop: %s after %lld targets\n", quit ? "quit" : "stopped", (long long)l.seq);
    return rc;
}
