#include "core/record_report.h"
#include <stdio.h>
#include <string.h>

void record_report_init(record_report_t *rr, record_t *record, const char *process, const char *prefix)
{
    memset(rr, 0, sizeof *rr);
    rr->record = record;
    snprintf(rr->process, sizeof rr->process, "%s", process);
    bus_channel(rr->channel, prefix, seal_channel_name(SEAL_CH_RECORD));
    rr->next_us = INT64_MIN; /* the first at once: the record's size is news too */
}

int record_report_process(record_report_t *rr, seal_t *seal, lcm_t *lcm, int64_t now_us, int64_t wall_us)
{
    if (!rr->record || !rr->record->open || !lcm) return 0;
    int64_t lost = record_lost(rr->record); /* every tick: two loads; the whole snapshot when due */
    if (now_us < rr->next_us && !(lost > 0 && rr->lost == 0)) return 0;
    rr->lost = lost;
    record_stats_t st;
    record_stats(rr->record, &st);
    rr->next_us = now_us + RECORD_REPORT_PERIOD_US;
    msg_record_health(&rr->health, &st, rr->process, now_us);
    int n = msg_record_health_encode(&rr->health, rr->buf, sizeof rr->buf);
    rr->health.seq++;
    if (n <= 0) return 0;
    seal_publish(seal, lcm, rr->channel, rr->buf, n, wall_us);
    return 1;
}
