#include "sim/scenario.h"
#include <stdio.h>
#include <string.h>

int scenario_load(scenario_t *s, const char *path, const model_t *m, bool inputs, char err[ERR_LEN])
{
    memset(s, 0, sizeof *s);
    for (int j = 0; j < MODEL_MAX_F; j++) s->force_column[j] = -1;
    for (int j = 0; j < MODEL_MAX_U; j++) s->input_column[j] = -1;
    if (!path || !path[0]) return 0;
    if (script_load(&s->script, path, err)) return -1;
    for (int c = 0; c < s->script.num_columns; c++) {
        const char *name = s->script.names[c];
        int force = -1, input = -1;
        for (int j = 0; j < m->nf; j++)
            if (!strcmp(name, m->force_name[j])) force = j;
        for (int j = 0; j < m->nu; j++)
            if (!strcmp(name, m->joint_name[j])) input = j;
        if (force >= 0) s->force_column[force] = c;
        else if (input >= 0 && inputs) s->input_column[input] = c;
        else {
            snprintf(err, ERR_LEN, "%s: column '%s' is not a force of model %s%s", path, name, m->kind,
                     input >= 0 ? " (joint inputs need an open-loop run)" : " nor an actuated joint");
            scenario_free(s);
            return -1;
        }
    }
    return 0;
}

void scenario_free(scenario_t *s) { script_free(&s->script); }

void scenario_at(const scenario_t *s, const model_t *m, int64_t t_us, double *u, double *f)
{
    double row[SCRIPT_MAX_COLUMNS] = { 0 };
    if (s->script.num_rows) script_sample(&s->script, t_us, row, NULL);
    for (int j = 0; f && j < m->nf; j++) f[j] = s->force_column[j] >= 0 ? row[s->force_column[j]] : 0;
    for (int j = 0; u && j < m->nu; j++) u[j] = s->input_column[j] >= 0 ? row[s->input_column[j]] : 0;
}
