#include "sim/models/models.h"
#include <stdio.h>
#include <string.h>

typedef struct {
    const char *kind;
    const config_field_t *(*fields)(size_t *n);
    int (*init)(model_t *m, void *params, char err[ERR_LEN]);
    size_t offset; /* of the params in rig_model_t */
} entry_t;

#define ENTRY(name) \
    { \
#name, name##_config_fields, (int (*)(model_t *, void *, char *))name##_init, offsetof(rig_model_t, p.name) \
    }
static const entry_t entries[] = {
    ENTRY(dcaxis), ENTRY(probe), ENTRY(exo2), ENTRY(twolink), ENTRY(penducobot), ENTRY(flexarm),
};
#define NUM_ENTRIES (sizeof entries / sizeof entries[0])

static const entry_t *find(const char *kind)
{
    for (size_t i = 0; i < NUM_ENTRIES; i++)
        if (!strcmp(entries[i].kind, kind)) return &entries[i];
    return NULL;
}

int models_load(rig_model_t *rm, const char *kind, const config_doc_t *doc, char err[ERR_LEN])
{
    memset(rm, 0, sizeof *rm);
    const entry_t *e = find(kind);
    if (!e) {
        char known[256] = "";
        for (size_t i = 0; i < NUM_ENTRIES; i++)
            snprintf(known + strlen(known), sizeof known - strlen(known), " %s", entries[i].kind);
        return err_set(err, "%s: rig.model = %s: unknown model (known:%s)", doc->path, kind, known);
    }
    size_t num_fields;
    const config_field_t *fields = e->fields(&num_fields);
    void *params = (char *)rm + e->offset;
    if (config_load_section(doc, "model", params, fields, num_fields, err)) return -1;
    if (e->init(&rm->model, params, err)) return err_wrap(err, "%s", doc->path);
    return 0;
}

void models_print(FILE *out, const rig_model_t *rm)
{
    const entry_t *e = find(rm->model.kind);
    if (!e) return;
    size_t n;
    const config_field_t *fields = e->fields(&n);
    config_print(out, (const char *)rm + e->offset, fields, n);
}

double models_motor_ratio(const rig_model_t *rm, int j)
{
    if (!strcmp(rm->model.kind, "dcaxis")) return dcaxis_ratio(&rm->p.dcaxis);
    if (!strcmp(rm->model.kind, "probe")) return probe_ratio(&rm->p.probe, j);
    return 1;
}
