/* record_report.h - RIG_RECORD: a process's record of what it publishes (core/record.h), said on
 * the bus so that a lab sees a loss while the run goes on (RIG_STATUS carries the plant's and
 * teleop's as the controller heard them). Published once a second by the caller's clock, and at
 * once when the first event is lost; not put into the record it reports on (it would count
 * itself, and a lockstep plant's record holds its states alone): the bus logger keeps them.
 * Caller-owned, time injected; nothing here allocates. */
#ifndef HILRIG_RECORD_REPORT_H
#define HILRIG_RECORD_REPORT_H

#include <lcm/lcm.h>
#include <stdint.h>
#include "core/bus.h"
#include "core/msg.h"

#define RECORD_REPORT_PERIOD_US 1000000

typedef struct {
    record_t *record; /* NULL, or not open: nothing is published */
    char process[MSG_PROCESS_LEN];
    char channel[BUS_CHANNEL_LEN];
    int64_t next_us; /* the next one is due then (the caller's clock) */
    int64_t lost;    /* events lost at the last report */
    msg_record_health_t health;
    uint8_t buf[1024];
} record_report_t;

/* Reports RECORD of PROCESS ("plant", "teleop") on PREFIX's RIG_RECORD. */
void record_report_init(record_report_t *rr, record_t *record, const char *process, const char *prefix);
/* At NOW_US of the caller's clock (sim time in lockstep), WALL_US for the seal: publishes through
 * SEAL on LCM when due. Returns 1 when it published, else 0. */
int record_report_process(record_report_t *rr, seal_t *seal, lcm_t *lcm, int64_t now_us, int64_t wall_us);

#endif
