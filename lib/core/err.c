#include "core/err.h"
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

static void one_line(char *s)
{
    for (; *s; s++) /* a value with a newline must not break the one-line error */
        if ((unsigned char)*s < ' ') *s = ' ';
}

int err_set(char err[ERR_LEN], const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, ERR_LEN, fmt, ap);
    va_end(ap);
    one_line(err);
    return -1;
}

int err_wrap(char err[ERR_LEN], const char *fmt, ...)
{
    char cause[ERR_LEN];
    memcpy(cause, err, ERR_LEN);
    cause[ERR_LEN - 1] = '\0';
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(err, ERR_LEN, fmt, ap);
    va_end(ap);
    if (n >= 0 && n < ERR_LEN) snprintf(err + n, ERR_LEN - (size_t)n, ": %s", cause);
    one_line(err);
    return -1;
}
