/* law.h - the controller's laws behind one table of operations, as the plant models are behind
 * model_t (sim/model.h): the rig file's controller.law (or one of controller.laws) names one,
 * its `law:` section holds its parameters (the cascade's gains stay in controller.position/speed).
 * A law is its own files (its state struct and its law_ops_t) and one line of LAWS (law.c).
 * Every law: init from the config, its state allocated there once; enable (bumpless, from the
 * measured state); step once per state with time injected; status, the values RIG_STATUS
 * reports. Nothing allocates after law_init. */
#ifndef HILRIG_LAW_H
#define HILRIG_LAW_H

#include <stddef.h>
#include <stdint.h>
#include "core/limits.h"
#include "core/msg.h"
#include "rig/rig_config.h"
#include "core/err.h"

#define LAW_MAX_VALUES LIMIT_VALUES

typedef struct law law_t;
struct probe_target_in; /* laws/probe_law.h */

typedef struct {
    const char *name; /* controller.law: cascade, stiffness, alpha, comanip, probe */
    /* the rig.model it runs on; NULL: any (a name may have one entry per model: comanip) */
    const char *model;
    const char *sections; /* its config sections ("law.stiffness"; "" for none) */
    size_t state_size;    /* its own struct, zeroed and held in law->state */
    int num_values;       /* what status() reports, named */
    const char *const *value_name;
    /* From the rig file (cfg->doc) into law->state (may set law->mode,
     * law->probe_stream_timeout_us). Returns 0, or -1 with a one-line message naming the file,
     * the key and the value. */
    int (*init)(law_t *law, const rig_config_t *cfg, char err[ERR_LEN]);
    /* Bumpless start; HOLD[nq] holds the joint positions and may be changed (alpha: q_alpha).
     * NULL: nothing to reset (the stiffness law's first step is bumpless by construction). */
    void (*enable)(law_t *law, const msg_state_t *s, double *hold);
    /* U[nu]; 0, or -1 when the law cannot use the state. */
    int (*step)(law_t *law, int64_t dt_us, const msg_state_t *s, const double *q_ref, const double *qd_ref,
                const double *qdd_ref, double *u);
    /* VALUE[num_values] as of the last step; NULL when num_values is 0. */
    void (*status)(const law_t *law, double *value);
} law_ops_t;

struct law {
    const law_ops_t *ops;
    const char *name;                /* ops->name */
    int nq, nu;                      /* joints measured, actuators driven */
    int8_t mode;                     /* rig_command_t MODE_* of its output */
    void *state;                     /* the law's own struct, ops->state_size bytes */
    int64_t probe_stream_timeout_us; /* a law that follows RIG_PROBE_TARGET: how long one holds; else 0 */
    /* the expert's probe target in effect (RIG_PROBE_TARGET), for the probe law; NULL: none yet;
     * and those sent ahead of it, in utime order */
    const struct probe_target_in *probe_target, *probe_ahead;
    int probe_ahead_count;
    /* what RIG_STATUS reports of the law, refreshed by each law_step */
    int num_values;
    const char *const *value_name;
    double value[LAW_MAX_VALUES];
};

/* NAME: cascade, stiffness, alpha, comanip or probe (the rig file's controller.law, or one of
 * controller.laws). Allocates the law's state (law_close frees it). Returns 0, or -1 with a
 * one-line message naming the file, the key and the value (nothing is then held). */
int law_init(law_t *law, const rig_config_t *cfg, const char *name, char err[ERR_LEN]);
/* Frees the state of an initialised law (a zeroed law_t too); LAW may then be initialised again. */
void law_close(law_t *law);
/* Refuses law.* keys that none of LAWS reads (a typo'd law name, a law not in use). */
int law_check_sections(const law_t *laws, int num_laws, const config_doc_t *doc, char err[ERR_LEN]);
/* Bumpless start; HOLD[nq] gets the reference that holds the rig where it is (the joint
 * positions; the alpha law's q_alpha). */
void law_enable(law_t *law, const msg_state_t *s, double *hold);
/* U[nu] from the state and the references (Q_REF, QD_REF, QDD_REF[nq]; NaN = none), then the
 * status values. Returns 0, or -1 when the law cannot use the state (the caller faults and
 * sends zero). */
int law_step(law_t *law, int64_t dt_us, const msg_state_t *s, const double *q_ref, const double *qd_ref,
             const double *qdd_ref, double *u);

#endif
