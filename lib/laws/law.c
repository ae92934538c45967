#include "laws/law.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The registry: each law defines NAME_law_ops in its own file; adding one is one word here.
 * The order is the one the unknown-law message lists them in. */
#define LAWS(X) X(cascade) X(stiffness) X(alpha) X(comanip_twolink) X(comanip_penducobot) X(probe)

#define DECLARE(name) extern const law_ops_t name##_law_ops;
#define ENTRY(name) &name##_law_ops,
LAWS(DECLARE)
static const law_ops_t *const registry[] = { LAWS(ENTRY) };
#define NUM_LAWS (sizeof registry / sizeof registry[0])

/* The entry for NAME on MODEL; NULL with the message when there is none. */
static const law_ops_t *find(const char *name, const char *model, const char *path, char err[ERR_LEN])
{
    char models[128] = "", known[128] = "";
    for (size_t i = 0; i < NUM_LAWS; i++) {
        const law_ops_t *o = registry[i];
        if (i == 0 || strcmp(o->name, registry[i - 1]->name))
            snprintf(known + strlen(known), sizeof known - strlen(known), "%s%s", i ? " " : "", o->name);
        if (strcmp(o->name, name)) continue;
        if (!o->model || !strcmp(o->model, model)) return o;
        snprintf(models + strlen(models), sizeof models - strlen(models), "%s%s", models[0] ? " or " : "", o->model);
    }
    if (models[0]) err_set(err, "%s: controller.law = %s: needs rig.model = %s (it is %s)", path, name, models, model);
    else err_set(err, "%s: controller.law = %s: unknown law (known: %s)", path, name, known);
    return NULL;
}

int law_init(law_t *law, const rig_config_t *cfg, const char *name, char err[ERR_LEN])
{
    memset(law, 0, sizeof *law);
    const model_t *m = &cfg->model.model;
    const law_ops_t *ops = find(name, m->kind, cfg->doc.path, err);
    if (!ops) return -1;
    law->state = calloc(1, ops->state_size);
    if (!law->state) return err_set(err, "%s: controller.law = %s: out of memory", cfg->doc.path, name);
    law->ops = ops;
    law->name = ops->name;
    law->nq = m->nq;
    law->nu = m->nu;
    law->mode = m->actuation;
    law->num_values = ops->num_values;
    law->value_name = ops->value_name;
    if (ops->init(law, cfg, err)) {
        law_close(law);
        return -1;
    }
    return 0;
}

void law_close(law_t *law)
{
    free(law->state);
    memset(law, 0, sizeof *law);
}

void law_enable(law_t *law, const msg_state_t *s, double *hold)
{
    for (int j = 0; j < law->nq; j++) hold[j] = s->position[j];
    if (law->ops->enable) law->ops->enable(law, s, hold);
}

int law_step(law_t *law, int64_t dt_us, const msg_state_t *s, const double *q_ref, const double *qd_ref,
             const double *qdd_ref, double *u)
{
    int rc = law->ops->step(law, dt_us, s, q_ref, qd_ref, qdd_ref, u);
    if (law->ops->status) law->ops->status(law, law->value);
    return rc;
}

int law_check_sections(const law_t *laws, int num_laws, const config_doc_t *doc, char err[ERR_LEN])
{
    /* every law.* key must belong to a law in use: a typo'd subsection would be ignored otherwise */
    char scope[512] = RIG_CONFIG_SECTIONS ",model";
    for (int i = 0; i < num_laws; i++)
        if (laws[i].ops->sections[0])
            snprintf(scope + strlen(scope), sizeof scope - strlen(scope), ",%s", laws[i].ops->sections);
    return config_load_except(doc, scope, NULL, NULL, 0, err);
}
