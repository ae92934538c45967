#include "sim/drive_loop.h"

bool drive_loop_configured(const pid_gains_t *g) { return g->kp > 0 && g->limit > 0; }

void drive_loop_init(drive_loop_t *d, const pid_gains_t *gains) { *d = (drive_loop_t){ .gains = *gains }; }

void drive_loop_stop(drive_loop_t *d) { d->active = false; }

void drive_loop_step(drive_loop_t *d, int n, int64_t now_us, int64_t first_dt_us, const double *ratio,
                     const double *velocity, const double *speed_ref, double *out)
{
    for (int j = 0; j < n; j++) {
        double motor_speed = velocity[j] / ratio[j];
        if (!d->active) {
            pid_init(&d->pid[j], &d->gains);
            pid_reset(&d->pid[j], motor_speed, 0);
        }
        out[j] = pid_step(&d->pid[j], d->active ? now_us - d->last_us : first_dt_us, speed_ref[j] / ratio[j],
                          motor_speed);
    }
    d->active = true;
    d->last_us = now_us;
}
