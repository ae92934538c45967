/* config_testing.h - the loaders as the tests call them: a file and its overrides read into a
 * document, then one section (or all, or a model) loaded from it, as a process does. An error
 * from either step is the call's error. */
#ifndef HILRIG_CONFIG_TESTING_H
#define HILRIG_CONFIG_TESTING_H

#include "core/config.h"
#include "sim/models/models.h"

static config_doc_t test_doc; /* large: static, as in the processes */

static inline int test_config_load(void *target, const config_field_t *fields, size_t num_fields, const char *path,
                                   const char *const *sets, size_t num_sets, char err[ERR_LEN])
{
    return config_doc_read(&test_doc, path, sets, num_sets, err) ||
                   config_load(&test_doc, target, fields, num_fields, err)
               ? -1
               : 0;
}

static inline int test_config_load_section(void *target, const config_field_t *fields, size_t num_fields,
                                           const char *path, const char *section, const char *const *sets,
                                           size_t num_sets, char err[ERR_LEN])
{
    return config_doc_read(&test_doc, path, sets, num_sets, err) ||
                   config_load_section(&test_doc, section, target, fields, num_fields, err)
               ? -1
               : 0;
}

static inline int test_models_load(rig_model_t *rm, const char *kind, const char *path, const char *const *sets,
                                   size_t num_sets, char err[ERR_LEN])
{
    return config_doc_read(&test_doc, path, sets, num_sets, err) || models_load(rm, kind, &test_doc, err) ? -1 : 0;
}

#endif
