/* script.h - a CSV script of joint targets: a header "time,<joint>...", then rows
 * "t_seconds,value..." in SI units with non-decreasing times. Between rows the target is
 * interpolated linearly; two rows at the same time make a step (the later row wins from then on).
 * Lines starting with '#' are comments. */
#ifndef HILRIG_SCRIPT_H
#define HILRIG_SCRIPT_H

#include <stdint.h>
#include "core/err.h"

#define SCRIPT_MAX_COLUMNS 8

typedef struct {
    int num_columns; /* joints */
    char names[SCRIPT_MAX_COLUMNS][16];
    int num_rows;
    int64_t *time_us; /* num_rows */
    double *value;    /* num_rows * num_columns */
} script_t;

/* Returns 0, or -1 with "FILE:LINE: reason" in ERR. */
int script_load(script_t *s, const char *path, char err[ERR_LEN]);
void script_free(script_t *s);
int64_t script_end_us(const script_t *s);
/* Values at T_US (clamped to the first/last row) into OUT[num_columns], and into RATE (if not
 * NULL) the slope per second of the segment that starts at or before T_US: 0 before the first
 * and after the last row; at the time of a step, the slope of the segment after it. */
void script_sample(const script_t *s, int64_t t_us, double *out, double *rate);

#endif
