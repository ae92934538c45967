/* limits.h - the rig's capacities, one place each. The messages (core/msg.h), the models
 * (sim/model.h), the CAN mapping (rig/can_rig.h), the laws (laws/law.h) and the tools size their
 * arrays from these; where a higher layer's array is copied into a lower layer's, the higher
 * layer's header asserts at compile time that it fits (static_assert: C11's _Static_assert
 * through <assert.h>, and C++'s own, since the Eigen code includes the model headers). */
#ifndef HILRIG_LIMITS_H
#define HILRIG_LIMITS_H

#include <assert.h>

#define LIMIT_JOINTS 8   /* joints in a RIG_STATE, actuated joints in a RIG_COMMAND */
#define LIMIT_SENSORS 16 /* strain gauges and force sensors in a RIG_STATE */
#define LIMIT_FORCES 8   /* external force components a model takes (RIG_FORCE) */
#define LIMIT_VALUES 8   /* a law's named values in RIG_STATUS */

#endif
