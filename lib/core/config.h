/* config.h - YAML files loaded into caller-owned structs through a table of fields.
 *
 * A file is flattened into dotted keys ("plant.motor.resistance"); each key must match one
 * field of the table, each field must be given (unless it has a default), and each value must
 * parse as the field's type and lie in its range. Every error is one line naming the file,
 * the key and the value:   config/probe.yaml:12: plant.motor.resistnce = 4.1: unknown key
 * Overrides "KEY=VALUE" (the --set option) replace or add values before validation. */
#ifndef HILRIG_CONFIG_H
#define HILRIG_CONFIG_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

typedef enum { CONFIG_DOUBLE, CONFIG_INT, CONFIG_BOOL, CONFIG_STRING } config_type_t;

typedef struct {
    const char   *key;        /* dotted path */
    config_type_t type;
    size_t        offset;     /* of a double, int64_t, bool or char[size] in the target struct */
    size_t        size;       /* CONFIG_STRING: capacity of the char array */
    double        min, max;   /* inclusive range for numbers */
    const char   *fallback;   /* value used when the key is absent; NULL: the key is required */
} config_field_t;

#define CONFIG_ERROR_LEN 512

/* Loads PATH into TARGET. Returns 0, or -1 with a one-line message in ERR. */
int config_load(void *target, const config_field_t *fields, size_t num_fields, const char *path,
                const char *const *overrides, size_t num_overrides, char err[CONFIG_ERROR_LEN]);
/* The same for the keys under SECTION only ("model": every "model.*" key, and overrides of
 * such keys); the rest of the file is some other table's business and is not checked here. */
int config_load_section(void *target, const config_field_t *fields, size_t num_fields,
                        const char *path, const char *section, const char *const *overrides,
                        size_t num_overrides, char err[CONFIG_ERROR_LEN]);
/* ... and for every key but those under SECTION (which may list several: "model,law"). */
int config_load_except(void *target, const config_field_t *fields, size_t num_fields,
                       const char *path, const char *section, const char *const *overrides,
                       size_t num_overrides, char err[CONFIG_ERROR_LEN]);

/* An overlay file (a scenario): a YAML file whose keys are any other file's dotted keys. Its
 * entries become "KEY=VALUE" strings in STORAGE (one after the other), pointed to by
 * SETS[*num_sets...], to pass as overrides. Returns 0, or -1 with the reason in ERR. */
int config_read_overlay(const char *path, char *storage, size_t storage_len, const char **sets,
                        size_t max_sets, size_t *num_sets, char err[CONFIG_ERROR_LEN]);

/* Prints every field of TARGET as "key = value", one a line, in table order. */
void config_print(FILE *out, const void *target, const config_field_t *fields, size_t num_fields);

#endif
