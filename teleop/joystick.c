#include "joystick.h"
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/ioctl.h>
#include <unistd.h>

static const int codes[JOY_AXES] = { ABS_X, ABS_Y, ABS_RX, ABS_RY };
static const double sign[JOY_AXES] = { 1, -1, 1, -1 }; /* evdev's Y grows downwards */

int joystick_open(joystick_t *j, const char *path, char err[ERR_LEN])
{
    memset(j, 0, sizeof *j);
    for (int a = 0; a < JOY_AXES; a++) j->min[a] = -32768, j->max[a] = 32767;
    j->fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (j->fd < 0) {
        snprintf(err, ERR_LEN, "%s: cannot open the joystick: %s%s", path, strerror(errno),
                 errno == EACCES ? " (add yourself to the 'input' group)" : "");
        return -1;
    }
    unsigned long abs_bits = 0;
    if (ioctl(j->fd, EVIOCGBIT(EV_ABS, sizeof abs_bits), &abs_bits) < 0) return 0; /* not a device: defaults */
    if (!(abs_bits & (1ul << ABS_X)) || !(abs_bits & (1ul << ABS_Y))) {
        snprintf(err, ERR_LEN, "%s: not a joystick or gamepad (no ABS_X/ABS_Y stick)", path);
        close(j->fd);
        return -1;
    }
    for (int a = 0; a < JOY_AXES; a++) {
        struct input_absinfo info;
        if ((abs_bits & (1ul << codes[a])) && ioctl(j->fd, EVIOCGABS(codes[a]), &info) == 0 &&
            info.maximum > info.minimum)
            j->min[a] = info.minimum, j->max[a] = info.maximum;
    }
    return 0;
}

void joystick_close(joystick_t *j)
{
    if (j->fd >= 0) close(j->fd);
    j->fd = -1;
}

void joystick_event(joystick_t *j, const struct input_event *e)
{
    j->events++;
    if (e->type == EV_ABS) {
        for (int a = 0; a < JOY_AXES; a++) {
            if (e->code != codes[a]) continue;
            double mid = 0.5 * ((double)j->min[a] + j->max[a]), half = 0.5 * ((double)j->max[a] - j->min[a]);
            j->deflection[a] = fmin(fmax(((double)e->value - mid) / half, -1), 1);
            return;
        }
    } else if (e->type == EV_KEY && (e->code == BTN_SOUTH || e->code == BTN_TRIGGER)) {
        j->engage_presses += e->value == 1; /* presses, not releases (0) or repeats (2) */
        return;
    } else if (e->type == EV_KEY && (e->code == BTN_EAST || e->code == BTN_THUMB)) {
        j->sync_presses += e->value == 1;
        return;
    } else if (e->type == EV_SYN) {
        return;
    }
    j->ignored++;
}

int joystick_poll(joystick_t *j)
{
    struct input_event e[16];
    for (;;) {
        ssize_t n = read(j->fd, e, sizeof e);
        if (n < 0) return errno == EAGAIN || errno == EINTR ? 0 : -1;
        if (n == 0) return -1; /* end of file: the writer of a FIFO closed it */
        for (ssize_t i = 0; i < n / (ssize_t)sizeof e[0]; i++) joystick_event(j, &e[i]);
    }
}

static double shaped(double x, double deadzone)
{
    double m = fabs(x);
    return m <= deadzone ? 0 : copysign((m - deadzone) / (1 - deadzone), x);
}

void joystick_apply(joystick_t *j, double dt, double deadzone, double max_rate, double max_force_rate, pose_t *p,
                    const pose_t *robot)
{
    double r[JOY_AXES];
    for (int a = 0; a < JOY_AXES; a++) r[a] = sign[a] * shaped(j->deflection[a], deadzone) * dt;
    pose_nudge(p, r[JOY_PSI] * max_rate, r[JOY_THETA] * max_rate, r[JOY_PHI] * max_rate, r[JOY_FORCE] * max_force_rate);
    if (j->engage_presses % 2) p->engage = !p->engage;
    if (j->sync_presses) p->psi = robot->psi, p->theta = robot->theta, p->phi = robot->phi;
    j->engage_presses = j->sync_presses = 0;
}
