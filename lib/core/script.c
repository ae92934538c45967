#include "core/script.h"
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int fail(char err[ERR_LEN], const char *path, int line, const char *why, const char *text)
{
    return err_set(err, "%s:%d: %s: %s", path, line, why, text);
}

static void chomp(char *line) { line[strcspn(line, "\r\n")] = '\0'; }

/* Where a line stands in the file, for its error message. */
typedef struct {
    const char *path;
    int lineno;
    const char *copy; /* the line as read (the parsers cut theirs) */
} script_where_t;

static int fail_at(char err[ERR_LEN], const script_where_t *w, const char *why)
{
    return fail(err, w->path, w->lineno, why, w->copy);
}

/* "time, NAME, ...": the joint columns' names. */
static int parse_header(script_t *s, char *line, const script_where_t *w, char err[ERR_LEN])
{
    char *tok = strtok(line, ",");
    if (!tok || strcmp(tok, "time") != 0) return fail_at(err, w, "header must start with 'time'");
    while ((tok = strtok(NULL, ","))) {
        tok += strspn(tok, " \t"); /* "time, R1" names R1 */
        tok[strcspn(tok, " \t")] = '\0';
        if (s->num_columns == SCRIPT_MAX_COLUMNS || !*tok || strlen(tok) >= sizeof s->names[0])
            return fail_at(err, w, "too many or too long column names");
        snprintf(s->names[s->num_columns++], sizeof s->names[0], "%s", tok);
    }
    if (s->num_columns == 0) return fail_at(err, w, "no joint columns");
    return 0;
}

/* Room for one more row: the capacity doubles (from 256). */
static int reserve_row(script_t *s, int *capacity, const script_where_t *w, char err[ERR_LEN])
{
    if (s->num_rows < *capacity) return 0;
    *capacity = *capacity ? 2 * *capacity : 256;
    int64_t *t = realloc(s->time_us, sizeof *t * (size_t)*capacity);
    double *v = realloc(s->value, sizeof *v * (size_t)*capacity * (size_t)s->num_columns);
    if (!t || !v) {
        free(t ? t : s->time_us);
        free(v ? v : s->value);
        s->time_us = NULL;
        s->value = NULL;
        return fail_at(err, w, "out of memory");
    }
    s->time_us = t;
    s->value = v;
    return 0;
}

/* One row: the time and one finite number per joint, times never going backwards. */
static int parse_row(script_t *s, char *line, const script_where_t *w, char err[ERR_LEN])
{
    char *p = line, *end;
    double fields[SCRIPT_MAX_COLUMNS + 1];
    int n = 0;
    for (; n <= s->num_columns; n++) {
        errno = 0;
        fields[n] = strtod(p, &end);
        if (end == p || errno || !isfinite(fields[n])) break;
        p = end + strspn(end, " \t");
        if (*p == ',') p++;
        else if (*p == '\0') {
            n++;
            break;
        } else {
            n = -1;
            break;
        }
    }
    if (n != s->num_columns + 1 || *p != '\0') return fail_at(err, w, "expected time and one finite number per joint");
    int64_t t_us = llround(fields[0] * 1e6);
    if (t_us < 0 || (s->num_rows && t_us < s->time_us[s->num_rows - 1]))
        return fail_at(err, w, "time goes backwards or is negative");
    s->time_us[s->num_rows] = t_us;
    memcpy(&s->value[(size_t)s->num_rows * (size_t)s->num_columns], &fields[1],
           sizeof(double) * (size_t)s->num_columns);
    s->num_rows++;
    return 0;
}

int script_load(script_t *s, const char *path, char err[ERR_LEN])
{
    memset(s, 0, sizeof *s);
    FILE *f = fopen(path, "r");
    if (!f) {
        snprintf(err, ERR_LEN, "%s: cannot open: %s", path, strerror(errno));
        return -1;
    }
    char *line = NULL, copy[1024];
    size_t line_cap = 0;
    int capacity = 0, rc = 0;
    script_where_t w = { path, 0, copy };
    while (rc == 0 && getline(&line, &line_cap, f) >= 0) { /* whole lines, however long */
        w.lineno++;
        chomp(line);
        if (line[0] == '#' || line[strspn(line, " \t")] == '\0') continue;
        snprintf(copy, sizeof copy, "%s", line);
        if (s->num_columns == 0) rc = parse_header(s, line, &w, err);
        else rc = reserve_row(s, &capacity, &w, err) || parse_row(s, line, &w, err) ? -1 : 0;
    }
    free(line);
    fclose(f);
    if (rc == 0 && s->num_rows == 0) rc = fail(err, path, w.lineno, "no rows", "(end of file)");
    if (rc) script_free(s);
    return rc;
}

void script_free(script_t *s)
{
    free(s->time_us);
    free(s->value);
    s->time_us = NULL;
    s->value = NULL;
    s->num_rows = 0;
}

int64_t script_end_us(const script_t *s) { return s->time_us[s->num_rows - 1]; }

void script_sample(const script_t *s, int64_t t_us, double *out, double *rate)
{
    int n = s->num_columns;
    if (rate)
        for (int j = 0; j < n; j++) rate[j] = 0;
    /* the last row at or before t (binary search; rows at equal times: the last of them) */
    int lo = 0, hi = s->num_rows - 1;
    if (t_us < s->time_us[0]) {
        memcpy(out, s->value, sizeof(double) * (size_t)n);
        return;
    }
    while (lo < hi) {
        int mid = (lo + hi + 1) / 2;
        if (s->time_us[mid] <= t_us) lo = mid;
        else hi = mid - 1;
    }
    const double *a = &s->value[(size_t)lo * (size_t)n];
    if (lo == s->num_rows - 1) {
        memcpy(out, a, sizeof(double) * (size_t)n);
        return;
    }
    const double *b = a + n;
    double span_s = (double)(s->time_us[lo + 1] - s->time_us[lo]) * 1e-6;
    double f = (double)(t_us - s->time_us[lo]) * 1e-6 / span_s;
    for (int j = 0; j < n; j++) {
        out[j] = a[j] + f * (b[j] - a[j]);
        if (rate) rate[j] = (b[j] - a[j]) / span_s;
    }
}
