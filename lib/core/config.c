#include "core/config.h"
#include "core/err.h"
#include <errno.h>
#include <fcntl.h>
#include <float.h>
#include <libgen.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <yaml.h>

#define MAX_DEPTH 8


static const config_entry_t *find(const config_doc_t *f, const char *key)
{
    for (size_t i = 0; i < f->count; i++)
        if (strcmp(f->entries[i].key, key) == 0) return &f->entries[i];
    return NULL;
}

static int add(config_doc_t *f, const char *key, const char *value, const char *origin, bool replace, char *err)
{
    if (strlen(key) >= CONFIG_KEY_LEN)
        return err_set(err, "%s: %.60s...: key longer than %d characters", origin, key, CONFIG_KEY_LEN - 1);
    if (strlen(value) >= CONFIG_VALUE_LEN)
        return err_set(err, "%s: %s = %.60s...: value longer than %d characters", origin, key, value,
                       CONFIG_VALUE_LEN - 1);
    config_entry_t *e = (config_entry_t *)find(f, key);
    if (e && !replace) return err_set(err, "%s: %s = %s: key given twice", origin, key, value);
    if (!e) {
        if (f->count == CONFIG_MAX_ENTRIES)
            return err_set(err, "%s: %s: more than %d keys", origin, key, CONFIG_MAX_ENTRIES);
        e = &f->entries[f->count++];
    }
    snprintf(e->key, CONFIG_KEY_LEN, "%s", key);
    snprintf(e->value, CONFIG_VALUE_LEN, "%s", value);
    snprintf(e->origin, CONFIG_VALUE_LEN, "%s", origin);
    return 0;
}

/* Walks the YAML event stream, keeping the path of mapping keys, and records each scalar. */
static int flatten(config_doc_t *f, const char *path, FILE *in, char *err)
{
    yaml_parser_t parser;
    yaml_event_t ev;
    char stack[MAX_DEPTH][CONFIG_KEY_LEN];
    bool expect_key[MAX_DEPTH];
    int depth = -1, rc = 0;
    char pending[CONFIG_KEY_LEN] = ""; /* key waiting for its value at the current depth */

    yaml_parser_initialize(&parser);
    yaml_parser_set_input_file(&parser, in);
    for (bool done = false; !done && rc == 0;) {
        if (!yaml_parser_parse(&parser, &ev)) {
            rc = err_set(err, "%s:%zu: not valid YAML: %s", path, parser.problem_mark.line + 1,
                         parser.problem ? parser.problem : "parse error");
            break;
        }
        unsigned line = (unsigned)ev.start_mark.line + 1;
        char origin[CONFIG_VALUE_LEN], full[CONFIG_KEY_LEN];
        snprintf(origin, sizeof origin, "%s:%u", path, line);
        switch (ev.type) {
        case YAML_MAPPING_START_EVENT:
            if (depth + 1 >= MAX_DEPTH) {
                rc = err_set(err, "%s: nested deeper than %d", origin, MAX_DEPTH);
                break;
            }
            depth++;
            snprintf(stack[depth], CONFIG_KEY_LEN, "%s", depth == 0 ? "" : pending);
            expect_key[depth] = true;
            break;
        case YAML_MAPPING_END_EVENT:
            depth--;
            if (depth >= 0) expect_key[depth] = true;
            break;
        case YAML_SCALAR_EVENT: {
            const char *text = (const char *)ev.data.scalar.value;
            if (depth < 0) {
                rc = err_set(err, "%s: %s: expected a mapping of keys", origin, text);
                break;
            }
            if (expect_key[depth]) {
                if (depth == 0) snprintf(pending, CONFIG_KEY_LEN, "%s", text);
                else snprintf(pending, CONFIG_KEY_LEN, "%s.%s", stack[depth], text);
                expect_key[depth] = false;
            } else {
                snprintf(full, CONFIG_KEY_LEN, "%s", pending);
                rc = add(f, full, text, origin, false, err);
                expect_key[depth] = true;
            }
            break;
        }
        case YAML_SEQUENCE_START_EVENT:
            rc = err_set(err, "%s: %s = [...]: lists are not supported here", origin, pending);
            break;
        case YAML_ALIAS_EVENT: rc = err_set(err, "%s: %s: aliases are not supported", origin, pending); break;
        case YAML_STREAM_END_EVENT: done = true; break;
        default: break;
        }
        yaml_event_delete(&ev);
    }
    yaml_parser_delete(&parser);
    return rc;
}

static size_t edit_distance(const char *a, const char *b)
{
    size_t la = strlen(a), lb = strlen(b), row[CONFIG_KEY_LEN + 1];
    if (lb > CONFIG_KEY_LEN) return lb;
    for (size_t j = 0; j <= lb; j++) row[j] = j;
    for (size_t i = 1; i <= la; i++) {
        size_t diag = row[0];
        row[0] = i;
        for (size_t j = 1; j <= lb; j++) {
            size_t up = row[j];
            size_t best = diag + (a[i - 1] != b[j - 1]);
            if (up + 1 < best) best = up + 1;
            if (row[j - 1] + 1 < best) best = row[j - 1] + 1;
            row[j] = best;
            diag = up;
        }
    }
    return row[lb];
}

static const config_field_t *field_of(const config_field_t *fields, size_t n, const char *key)
{
    for (size_t i = 0; i < n; i++)
        if (strcmp(fields[i].key, key) == 0) return &fields[i];
    return NULL;
}

static int unknown_key(char *err, const config_entry_t *e, const config_field_t *fields, size_t n)
{
    const char *best = NULL;
    size_t best_d = 4; /* suggest only near misses */
    for (size_t i = 0; i < n; i++) {
        size_t d = edit_distance(e->key, fields[i].key);
        if (d < best_d) {
            best_d = d;
            best = fields[i].key;
        }
    }
    if (best) return err_set(err, "%s: %s = %s: unknown key (did you mean '%s'?)", e->origin, e->key, e->value, best);
    return err_set(err, "%s: %s = %s: unknown key", e->origin, e->key, e->value);
}

int config_path_join(const char *config_path, const char *value, char *out, size_t size)
{
    char dir[PATH_MAX];
    int n;
    if (!value[0] || value[0] == '/') n = snprintf(out, size, "%s", value);
    else if ((size_t)snprintf(dir, sizeof dir, "%s", config_path) >= sizeof dir) return -1;
    else n = snprintf(out, size, "%s/%s", dirname(dir), value);
    return n < 0 || (size_t)n >= size ? -1 : 0;
}

/* A readable regular file at PATH; NULL, or why not (in WHY). */
static const char *readable_file(const char *path, char *why, size_t whylen)
{
    int fd = open(path, O_RDONLY | O_NONBLOCK);
    struct stat st;
    if (fd < 0 || fstat(fd, &st) || !S_ISREG(st.st_mode)) {
        snprintf(why, whylen, "names no readable file (%s: %s)", path, fd < 0 ? strerror(errno) : "not a regular file");
        if (fd >= 0) close(fd);
        return why;
    }
    close(fd);
    return NULL;
}

/* Converts VALUE into the field's slot (a file name relative to CONFIG_PATH); returns a reason on
 * failure, NULL on success. */
static const char *store(void *target, const config_field_t *fl, const char *value, const char *config_path, char *why,
                         size_t whylen)
{
    char *slot = (char *)target + fl->offset, *end;
    errno = 0;
    switch (fl->type) {
    case CONFIG_DOUBLE: {
        double v = strtod(value, &end);
        if (end == value || *end || errno == ERANGE || !isfinite(v)) return "is not a finite number";
        if (v < fl->min || v > fl->max) {
            if (fl->min == DBL_MIN) /* the tables' way of saying "strictly positive" */
                snprintf(why, whylen, "is out of range (0, %g]", fl->max);
            else snprintf(why, whylen, "is out of range [%g, %g]", fl->min, fl->max);
            return why;
        }
        memcpy(slot, &v, sizeof v);
        return NULL;
    }
    case CONFIG_INT: {
        long long v = strtoll(value, &end, 10);
        if (end == value || *end || errno == ERANGE) return "is not an integer";
        if ((double)v < fl->min || (double)v > fl->max) {
            snprintf(why, whylen, "is out of range [%.0f, %.0f]", fl->min, fl->max);
            return why;
        }
        int64_t i = v;
        memcpy(slot, &i, sizeof i);
        return NULL;
    }
    case CONFIG_BOOL: {
        bool b;
        if (!strcmp(value, "true")) b = true;
        else if (!strcmp(value, "false")) b = false;
        else return "is not a boolean (true or false)";
        memcpy(slot, &b, sizeof b);
        return NULL;
    }
    case CONFIG_STRING:
        if (strlen(value) >= fl->size) {
            snprintf(why, whylen, "is longer than %zu characters", fl->size - 1);
            return why;
        }
        memcpy(slot, value, strlen(value) + 1);
        return NULL;
    case CONFIG_FILE:
        if (config_path_join(config_path, value, slot, fl->size)) {
            snprintf(why, whylen, "is a path longer than %zu characters", fl->size - 1);
            return why;
        }
        return slot[0] ? readable_file(slot, why, whylen) : NULL;
    }
    return "has an unsupported type";
}

/* Which keys a load checks: all (no section), those under SECTION, or all but those. */
typedef struct {
    const char *section;
    bool except;
} scope_t;

static bool under(const char *key, const char *section, size_t n)
{
    return strncmp(key, section, n) == 0 && key[n] == '.';
}

/* SECTION may list several, comma-separated ("model,law"). */
static bool in_scope(const char *key, scope_t scope)
{
    if (!scope.section) return true;
    bool in_any = false;
    for (const char *s = scope.section; *s;) {
        size_t n = strcspn(s, ",");
        in_any |= under(key, s, n);
        s += n + (s[n] == ',');
    }
    return in_any != scope.except;
}

/* Reads the file at PATH (and no more than that: a YAML stream of mappings of scalars). */
static int read_file(config_doc_t *doc, const char *path, char err[ERR_LEN])
{
    memset(doc, 0, sizeof *doc);
    if (strlen(path) >= sizeof doc->path)
        return err_set(err, "%.60s...: path longer than %zu characters", path, sizeof doc->path - 1);
    snprintf(doc->path, sizeof doc->path, "%s", path);
    FILE *in = fopen(path, "r");
    if (!in) return err_set(err, "%s: cannot open: %s", path, strerror(errno));
    int rc = flatten(doc, path, in, err);
    fclose(in);
    return rc;
}

int config_doc_read(config_doc_t *doc, const char *path, const char *const *overrides, size_t num_overrides,
                    char err[ERR_LEN])
{
    if (read_file(doc, path, err)) return -1;
    for (size_t i = 0; i < num_overrides; i++) {
        const char *eq = strchr(overrides[i], '=');
        if (!eq || eq == overrides[i]) return err_set(err, "--set %s: expected KEY=VALUE", overrides[i]);
        char key[CONFIG_KEY_LEN];
        if ((size_t)(eq - overrides[i]) >= CONFIG_KEY_LEN)
            return err_set(err, "--set: %.60s...: key longer than %d characters", overrides[i], CONFIG_KEY_LEN - 1);
        snprintf(key, sizeof key, "%.*s", (int)(eq - overrides[i]), overrides[i]);
        if (add(doc, key, eq + 1, "--set", true, err)) return -1;
    }
    return 0;
}

static int load(const config_doc_t *doc, scope_t scope, void *target, const config_field_t *fields, size_t num_fields,
                char err[ERR_LEN])
{
    for (size_t i = 0; i < doc->count; i++)
        if (in_scope(doc->entries[i].key, scope) && !field_of(fields, num_fields, doc->entries[i].key))
            return unknown_key(err, &doc->entries[i], fields, num_fields);

    for (size_t i = 0; i < num_fields; i++) {
        const config_field_t *fl = &fields[i];
        const config_entry_t *e = find(doc, fl->key);
        const char *value = e ? e->value : fl->fallback;
        if (!value) return err_set(err, "%s: %s = (missing): required key not given", doc->path, fl->key);
        char why[PATH_MAX + 64];
        const char *reason = store(target, fl, value, doc->path, why, sizeof why);
        if (reason) return err_set(err, "%s: %s = %s: value %s", e ? e->origin : doc->path, fl->key, value, reason);
    }
    return 0;
}

int config_load(const config_doc_t *doc, void *target, const config_field_t *fields, size_t num_fields,
                char err[ERR_LEN])
{
    return load(doc, (scope_t){ NULL, false }, target, fields, num_fields, err);
}

int config_load_section(const config_doc_t *doc, const char *section, void *target, const config_field_t *fields,
                        size_t num_fields, char err[ERR_LEN])
{
    return load(doc, (scope_t){ section, false }, target, fields, num_fields, err);
}

int config_load_except(const config_doc_t *doc, const char *sections, void *target, const config_field_t *fields,
                       size_t num_fields, char err[ERR_LEN])
{
    return load(doc, (scope_t){ sections, true }, target, fields, num_fields, err);
}

void config_print(FILE *out, const void *target, const config_field_t *fields, size_t num_fields)
{
    for (size_t i = 0; i < num_fields; i++) {
        const char *slot = (const char *)target + fields[i].offset;
        fprintf(out, "%s = ", fields[i].key);
        switch (fields[i].type) {
        case CONFIG_DOUBLE: {
            double v;
            memcpy(&v, slot, sizeof v);
            fprintf(out, "%.17g\n", v);
            break;
        }
        case CONFIG_INT: {
            int64_t v;
            memcpy(&v, slot, sizeof v);
            fprintf(out, "%lld\n", (long long)v);
            break;
        }
        case CONFIG_BOOL: {
            bool v;
            memcpy(&v, slot, sizeof v);
            fprintf(out, "%s\n", v ? "true" : "false");
            break;
        }
        case CONFIG_STRING:
        case CONFIG_FILE: fprintf(out, "%s\n", slot); break;
        }
    }
}

int config_read_overlay(const char *path, char *storage, size_t storage_len, const char **sets, size_t max_sets,
                        size_t *num_sets, char err[ERR_LEN])
{
    static config_doc_t overlay; /* large; read once, before any loop runs */
    if (read_file(&overlay, path, err)) return -1;
    size_t used = 0;
    for (size_t i = 0; i < overlay.count; i++) {
        const config_entry_t *e = &overlay.entries[i];
        size_t need = strlen(e->key) + strlen(e->value) + 2;
        if (*num_sets == max_sets || used + need > storage_len)
            return err_set(err, "%s: %s: too many keys for one overlay", e->origin, e->key);
        snprintf(storage + used, need, "%s=%s", e->key, e->value);
        sets[(*num_sets)++] = storage + used;
        used += need;
    }
    return 0;
}
