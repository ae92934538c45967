/* co_cia402.h - the CiA 402 drive state machine, both sides.
 *
 * Slave: co_402_drive_t follows the controlword (0x6040) and its own faults, and gives the
 * statusword (0x6041, bits 0-6 per CiA 402 table 30; the caller may add bits 7-15):
 *
 *   Not ready to switch on --(auto)--> Switch on disabled --shutdown--> Ready to switch on
 *   --switch on--> Switched on --enable operation--> Operation enabled
 *   Operation enabled --quick stop--> Quick stop active --(stopped)--> Switch on disabled
 *   any --fault--> Fault reaction active --(stopped)--> Fault --fault reset (bit 7 rising)-->
 *   Switch on disabled; disable voltage / shutdown / disable operation step back down.
 *
 * Master: co_402_state() decodes a statusword; co_402_master_t, given the wanted state, gives
 * the next controlword each cycle, and fails with an error naming the node and the transition
 * when the drive does not move within the timeout. */
#ifndef HILRIG_CO_CIA402_H
#define HILRIG_CO_CIA402_H

#include <stdbool.h>
#include <stdint.h>

typedef enum {
    CO_402_UNKNOWN, /* statusword matching no state */
    CO_402_NOT_READY,
    CO_402_SWITCH_ON_DISABLED,
    CO_402_READY, /* ready to switch on */
    CO_402_SWITCHED_ON,
    CO_402_OPERATION_ENABLED,
    CO_402_QUICK_STOP_ACTIVE,
    CO_402_FAULT_REACTION_ACTIVE,
    CO_402_FAULT,
} co_402_state_t;

/* Controlword commands (bits 0-3; bit 7 fault reset) */
enum {
    CO_402_CW_SHUTDOWN = 0x0006,
    CO_402_CW_SWITCH_ON = 0x0007, /* also: disable operation */
    CO_402_CW_ENABLE_OPERATION = 0x000F,
    CO_402_CW_DISABLE_VOLTAGE = 0x0000,
    CO_402_CW_QUICK_STOP = 0x0002,
    CO_402_CW_FAULT_RESET = 0x0080,
};

/* Statusword bits */
enum {
    CO_402_SW_READY = 1 << 0,
    CO_402_SW_SWITCHED_ON = 1 << 1,
    CO_402_SW_OP_ENABLED = 1 << 2,
    CO_402_SW_FAULT = 1 << 3,
    CO_402_SW_VOLTAGE = 1 << 4,
    CO_402_SW_QUICK_STOP = 1 << 5, /* 0 = quick stop active */
    CO_402_SW_ON_DISABLED = 1 << 6,
    CO_402_SW_WARNING = 1 << 7,
    CO_402_SW_REMOTE = 1 << 9,
    CO_402_SW_TARGET_REACHED = 1 << 10,
};

/* Modes of operation (0x6060) */
enum { CO_402_MODE_CSP = 8, CO_402_MODE_CSV = 9, CO_402_MODE_CST = 10 };

const char *co_402_state_name(co_402_state_t s);
const char *co_402_mode_name(int8_t mode);
co_402_state_t co_402_state(uint16_t statusword);
/* Bits 0-6 of the statusword of state S (voltage enabled set where power is on). */
uint16_t co_402_statusword(co_402_state_t s);

/* --- slave --- */
typedef struct {
    co_402_state_t state;
    uint16_t last_controlword;
    bool fault_pending;  /* a fault came: enter fault reaction at the next step */
    uint16_t fault_code; /* the EMCY code of the fault (for the caller to send) */
    uint32_t transitions;
} co_402_drive_t;

void co_402_drive_init(co_402_drive_t *d);
/* An internal fault (the caller sends the EMCY with CODE). */
void co_402_drive_fault(co_402_drive_t *d, uint16_t code);
/* One step with the current controlword; MOTION_STOPPED tells the end of a quick stop or a
 * fault reaction (the drive's own braking). Returns the new state. */
co_402_state_t co_402_drive_step(co_402_drive_t *d, uint16_t controlword, bool motion_stopped);
/* Does the drive follow its targets (operation enabled) / is the power stage on at all? */
bool co_402_drive_follows_targets(const co_402_drive_t *d);
bool co_402_drive_powered(const co_402_drive_t *d);

/* --- master --- */
typedef enum { CO_402_WANT_DISABLED, CO_402_WANT_ENABLED } co_402_want_t;
typedef enum { CO_402_MASTER_BUSY, CO_402_MASTER_DONE, CO_402_MASTER_FAILED } co_402_master_status_t;

typedef struct {
    uint8_t node;
    int64_t timeout_us; /* per transition */
    co_402_want_t want;
    bool reset_fault;     /* a fault reset was asked for (once) */
    co_402_state_t state; /* from the last statusword */
    uint16_t controlword; /* the last one given */
    int64_t in_state_us;
    co_402_master_status_t status;
    char error[160];
} co_402_master_t;

void co_402_master_init(co_402_master_t *m, uint8_t node, int64_t timeout_us);
/* The wanted state; RESET_FAULT asks for one fault reset on the way (a drive in Fault is
 * otherwise reported as FAILED and left there). Clears a previous failure. */
void co_402_master_want(co_402_master_t *m, co_402_want_t want, bool reset_fault);
/* One cycle: the statusword received, the time since the last call; returns the controlword
 * to send (bits 0-3 and 7; the caller may add mode-specific bits 4-6, 8). */
uint16_t co_402_master_step(co_402_master_t *m, uint16_t statusword, int64_t dt_us);

#endif
