/* limits.h - the rig's capacities, one place each. The messages (core/msg.h), the models
 * (sim/model.h), the CAN mapping (rig/can_rig.h), the laws (laws/law.h) and the tools size their
 * arrays from these; where a higher layer's array is copied into a lower layer's, the higher
 * layer's header asserts at compile time that it fits (static_assert: C11's _Static_assert
 * through <assert.h>, and C++'s own, since the Eigen code includes the model headers). */
#ifndef HILRIG_LIMITS_H
#define HILRIG_LIMITS_H

#include <assert.h>
#include <stdbool.h>
#include <stdint.h>

#define LIMIT_JOINTS 8   /* joints in a RIG_STATE, actuated joints in a RIG_COMMAND */
#define LIMIT_SENSORS 16 /* strain gauges and force sensors in a RIG_STATE */
#define LIMIT_FORCES 8   /* external force components a model takes (RIG_FORCE) */
#define LIMIT_VALUES 8   /* a law's named values in RIG_STATUS */

/* The times (utime, us) and sequence numbers a message may carry: 0 .. 2^62 (146 000 years of
 * us). Outside, the value is forged or corrupt; inside, the sum or difference of two, or of one
 * and a configured duration, stays within int64 (issue 12, D9: one forged utime overflowed). */
#define LIMIT_TIME_US (INT64_C(1) << 62)
static inline bool limit_time_ok(int64_t t) { return t >= 0 && t <= LIMIT_TIME_US; }
/* Whether LATER lies more than BOUND_US (>= 0) after EARLIER, for any two int64: the difference
 * is taken in uint64, where it cannot overflow. */
static inline bool limit_ahead_by_more(int64_t later, int64_t earlier, int64_t bound_us)
{
    return later > earlier && (uint64_t)later - (uint64_t)earlier > (uint64_t)bound_us;
}

#endif
