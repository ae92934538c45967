/* config.h - YAML files loaded into caller-owned structs through a table of fields.
 *
 * A file is flattened into dotted keys ("plant.motor.resistance"); each key must match one
 * field of the table, each field must be given (unless it has a default), and each value must
 * parse as the field's type and lie in its range. Every error is one line naming the file,
 * the key and the value:   config/probe.yaml:12: plant.motor.resistnce = 4.1: unknown key
 * Overrides "KEY=VALUE" (the --set option) replace or add values before validation. The file
 * and its overrides are read once into a config_doc_t that the loaders share. */
#ifndef HILRIG_CONFIG_H
#define HILRIG_CONFIG_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include "core/err.h"

/* CONFIG_FILE: a file name, stored as a path relative to the config file's folder unless absolute
 * (so a rig folder can move whole), that must name a readable file; "" = none. */
typedef enum { CONFIG_DOUBLE, CONFIG_INT, CONFIG_BOOL, CONFIG_STRING, CONFIG_FILE } config_type_t;

typedef struct {
    const char *key; /* dotted path */
    config_type_t type;
    size_t offset;        /* of a double, int64_t, bool or char[size] in the target struct */
    size_t size;          /* CONFIG_STRING, CONFIG_FILE: capacity of the char array */
    double min, max;      /* inclusive range for numbers */
    const char *fallback; /* value used when the key is absent; NULL: the key is required */
} config_field_t;

/* Table rows for MEMBER of the target struct TYPE: the offset (and a string's capacity) come from it. */
#define CONFIG_FIELD_DOUBLE(type, key, member, lo, hi, dflt) \
    { \
        key, CONFIG_DOUBLE, offsetof(type, member), 0, lo, hi, dflt \
    }
#define CONFIG_FIELD_INT(type, key, member, lo, hi, dflt) \
    { \
        key, CONFIG_INT, offsetof(type, member), 0, lo, hi, dflt \
    }
#define CONFIG_FIELD_BOOL(type, key, member, dflt) \
    { \
        key, CONFIG_BOOL, offsetof(type, member), 0, 0, 0, dflt \
    }
#define CONFIG_FIELD_STRING(type, key, member, dflt) \
    { \
        key, CONFIG_STRING, offsetof(type, member), sizeof(((type *)0)->member), 0, 0, dflt \
    }

#define CONFIG_MAX_ENTRIES 256
#define CONFIG_KEY_LEN 128
#define CONFIG_VALUE_LEN 256

typedef struct {
    char key[CONFIG_KEY_LEN];
    char value[CONFIG_VALUE_LEN];
    char origin[CONFIG_VALUE_LEN]; /* "file:line" or "--set" */
} config_entry_t;

/* A file and its overrides, read once: every loader of a process takes its keys from here
 * (about 160 kB: keep it static or inside a static struct, as rig_config_t does). */
typedef struct {
    char path[4096]; /* PATH_MAX */
    config_entry_t entries[CONFIG_MAX_ENTRIES];
    size_t count;
} config_doc_t;

/* Reads PATH into DOC, then OVERRIDES ("KEY=VALUE", the --set options) replace or add values.
 * Returns 0, or -1 with a one-line message in ERR. */
int config_doc_read(config_doc_t *doc, const char *path, const char *const *overrides, size_t num_overrides,
                    char err[ERR_LEN]);

/* Loads DOC's keys into TARGET: each key must match a field, each field without a default must
 * be given. Returns 0, or -1 with a one-line message in ERR. */
int config_load(const config_doc_t *doc, void *target, const config_field_t *fields, size_t num_fields,
                char err[ERR_LEN]);
/* The same for the keys under SECTION only ("model": every "model.*" key); the rest of the
 * file is some other table's business and is not checked here. */
int config_load_section(const config_doc_t *doc, const char *section, void *target, const config_field_t *fields,
                        size_t num_fields, char err[ERR_LEN]);
/* ... and for every key but those under SECTIONS (which may list several: "model,law"). */
int config_load_except(const config_doc_t *doc, const char *sections, void *target, const config_field_t *fields,
                       size_t num_fields, char err[ERR_LEN]);

/* An overlay file (a scenario): a YAML file whose keys are any other file's dotted keys. Its
 * entries become "KEY=VALUE" strings in STORAGE (one after the other), pointed to by
 * SETS[*num_sets...], to pass as overrides. Returns 0, or -1 with the reason in ERR. */
int config_read_overlay(const char *path, char *storage, size_t storage_len, const char **sets, size_t max_sets,
                        size_t *num_sets, char err[ERR_LEN]);

/* VALUE, a file name given in the config file CONFIG_PATH, as a path: relative to that file's
 * folder unless absolute (or ""). -1 when it does not fit in SIZE bytes. */
int config_path_join(const char *config_path, const char *value, char *out, size_t size);

/* Prints every field of TARGET as "key = value", one a line, in table order. */
void config_print(FILE *out, const void *target, const config_field_t *fields, size_t num_fields);

#endif
