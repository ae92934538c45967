#include "modes.h"
#include "rig_status_t.h"

void modes_init(modes_t *m)
{
    m->mode = RIG_STATUS_T_MODE_DISABLED;
    m->fault = 0;
}

bool modes_handle(modes_t *m, modes_event_t event, int32_t fault_bits)
{
    switch (event) {
    case MODES_ENABLE:
        if (m->mode == RIG_STATUS_T_MODE_ENABLED) return true;
        if (m->mode != RIG_STATUS_T_MODE_DISABLED) return false;
        m->mode = RIG_STATUS_T_MODE_ENABLED;
        return true;
    case MODES_DISABLE:
        if (m->mode == RIG_STATUS_T_MODE_ENABLED) m->mode = RIG_STATUS_T_MODE_DISABLED;
        return m->mode == RIG_STATUS_T_MODE_DISABLED;
    case MODES_ESTOP: m->mode = RIG_STATUS_T_MODE_ESTOP; return true;
    case MODES_RESET:
        if (m->mode == RIG_STATUS_T_MODE_FAULT || m->mode == RIG_STATUS_T_MODE_ESTOP) {
            m->mode = RIG_STATUS_T_MODE_DISABLED;
            m->fault = 0;
        }
        return true;
    case MODES_FAULT:
        m->fault |= fault_bits;
        if (m->mode != RIG_STATUS_T_MODE_ESTOP) m->mode = RIG_STATUS_T_MODE_FAULT;
        return true;
    }
    return false;
}

bool modes_enabled(const modes_t *m) { return m->mode == RIG_STATUS_T_MODE_ENABLED; }
