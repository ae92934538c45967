/* law.h - the controller's laws behind one dispatcher: the rig file's controller.law picks
 * one, its `law:` section holds its parameters (the cascade's gains stay in
 * controller.position/speed). Every law: init from the config, enable (bumpless, from the
 * measured state), step once per state with time injected; no allocation per step. */
#ifndef HILRIG_LAW_H
#define HILRIG_LAW_H

#include <stdint.h>
#include "laws/alpha.h"
#include "laws/cascade.h"
#include "laws/comanip.h"
#include "laws/probe_law.h"
#include "core/limits.h"
#include "core/msg.h"
#include "rig/rig_config.h"
#include "laws/stiffness.h"

#define LAW_MAX_VALUES LIMIT_VALUES

typedef enum { LAW_CASCADE, LAW_STIFFNESS, LAW_ALPHA, LAW_COMANIP_TWOLINK, LAW_COMANIP_PENDUCOBOT, LAW_PROBE } law_kind_t;

typedef struct {
    law_kind_t kind;
    const char *name;
    const char *sections;             /* its config sections ("law.stiffness"; "" for none) */
    int nq, nu;                       /* joints measured, actuators driven */
    int8_t mode;                      /* rig_command_t MODE_* of its output */
    bool drive_speed_loop;            /* cascade: the drive closes speed, we send MODE_VELOCITY */
    union {
        cascade_t axis[MSG_MAX_JOINTS];
        stiffness_t stiffness;
        alpha_t alpha;
        comanip_twolink_t twolink;
        comanip_penducobot_t penducobot;
        probe_law_t probe;
    } u;
    /* the expert's latest probe target (RIG_PROBE_TARGET), for the probe law */
    const probe_target_in_t *probe_target;
    /* what RIG_STATUS reports of the law */
    int num_values;
    const char *value_name[LAW_MAX_VALUES];
    double value[LAW_MAX_VALUES];
} law_t;

/* Returns 0, or -1 with a one-line message naming the file, the key and the value. */
/* NAME: cascade, stiffness, alpha or comanip (the rig file's controller.law, or one of
 * controller.laws). */
int  law_init(law_t *law, const rig_config_t *cfg, const char *name, char err[ERR_LEN]);
/* Bumpless start; HOLD[nq] gets the reference that holds the rig where it is (the joint
 * positions; the alpha law's q_alpha). */
/* Refuses law.* keys that none of LAWS reads (a typo'd law name, a law not in use). */
int  law_check_sections(const law_t *laws, int num_laws, const config_doc_t *doc, char err[ERR_LEN]);
void law_enable(law_t *law, const msg_state_t *s, double *hold);
/* U[nu] from the state and the references (Q_REF, QD_REF, QDD_REF[nq]; NaN = none). Returns
 * 0, or -1 when the law cannot use the state (U is then zero: the caller faults). */
int  law_step(law_t *law, int64_t dt_us, const msg_state_t *s, const double *q_ref,
              const double *qd_ref, const double *qdd_ref, double *u);

#endif
