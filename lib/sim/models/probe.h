/* probe.h - the tele-echography probe holder (seed DS03, docs/sources.md, probe):
 * rotary axes R1, R2, R3 of the spherical wrist and the translation T along the probe axis,
 * each a DC motor driven in voltage (lib/sim/models/dcaxis.h), with
 *  - stiff end stops on R1 and R2 (spring-damper at the joint, switched on and off at the exact
 *    crossing by the integrator's root finding: no chattering, no missed stop),
 *  - the probe pressed on a patient's skin by T: a unilateral spring-damper, whose force is the
 *    measured contact force.
 * The axes are dynamically independent: the seed refers each body chain to its motor as one
 * inertia J_eq [assumption for R2, R3 and T, which the seed does not give]. The probe
 * orientation (psi, theta, phi) is an output (lib/sim/probe_geometry.h).
 * State x = (i, w_m, theta_m) for R1, R2, R3, T in that order; u = 4 armature voltages. */
#ifndef HILRIG_PROBE_H
#define HILRIG_PROBE_H

#include "core/config.h"
#include "sim/models/dcaxis.h"
#include "sim/model.h"

enum { PROBE_R1, PROBE_R2, PROBE_R3, PROBE_T, PROBE_AXES };
enum { PROBE_ROOT_R1_MAX, PROBE_ROOT_R1_MIN, PROBE_ROOT_R2_MAX, PROBE_ROOT_R2_MIN, PROBE_ROOT_SKIN, PROBE_ROOTS };

typedef struct {
    dcaxis_params_t motor;           /* motor, reducer and pulleys of the rotary axes (axis 1's) */
    double inertia[PROBE_AXES];      /* J_eq at each motor shaft, kg m^2 (T: motor only) */
    double alpha;                    /* tilt between successive rotary axes, rad */
    double stop_min[2], stop_max[2]; /* R1 and R2 joint stops, rad (R3 turns freely) */
    double stop_stiffness;           /* N m/rad at the joint */
    double stop_damping;             /* N m s/rad at the joint */
    double lead;                     /* T ball-screw lead, m per motor revolution */
    double carriage_mass;            /* kg moved by T (probe, carriage) */
    double skin_position;            /* T travel at which the probe touches the skin, m */
    double skin_stiffness;           /* N/m */
    double skin_damping;             /* N s/m */
    double initial[PROBE_AXES];      /* joint positions at t = 0: rad, rad, rad, m */

    /* regimes, switched at the roots (the integrator owns the timing) */
    int stop_engaged[2];              /* R1, R2: +1 at the max stop, -1 at the min stop, 0 free */
    int in_contact;                   /* probe on the skin */
    double inertia_total[PROBE_AXES]; /* at each motor shaft, the carriage's mass included */
} probe_params_t;

const config_field_t *probe_config_fields(size_t *n);
int probe_init(model_t *m, probe_params_t *p, char err[ERR_LEN]);
/* Joint speed / motor speed of axis A (rad/rad for R1..R3, m/rad for T). */
double probe_ratio(const probe_params_t *p, int axis);

#endif
