/* modes.h - the controller's mode machine.
 *
 *   DISABLED --enable--> ENABLED --disable--> DISABLED
 *   any --estop--> ESTOP          any --fault--> FAULT (bits latched)
 *   FAULT | ESTOP --reset--> DISABLED (bits cleared)
 * Enabling is only possible from DISABLED, so leaving FAULT or ESTOP always takes an explicit
 * reset followed by an explicit enable. */
#ifndef HILRIG_MODES_H
#define HILRIG_MODES_H

#include <stdbool.h>
#include <stdint.h>

typedef enum { MODES_ENABLE, MODES_DISABLE, MODES_ESTOP, MODES_RESET, MODES_FAULT } modes_event_t;

typedef struct {
    int8_t mode;   /* rig_status_t MODE_* */
    int32_t fault; /* rig_status_t FAULT_* latched */
} modes_t;

void modes_init(modes_t *m);
/* Returns true if the event was accepted (a transition or a harmless repeat), false if refused
 * (e.g. enable while in FAULT). FAULT_BITS only with MODES_FAULT. */
bool modes_handle(modes_t *m, modes_event_t event, int32_t fault_bits);
bool modes_enabled(const modes_t *m);

#endif
