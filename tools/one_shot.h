/* one_shot.h - what rig-operator and rig-force share: one message, sealed (lib/core/seal.h) as
 * their role with the bus key of --key FILE (the rig's bus.auth_key; none: a bus without a
 * key), published once on PREFIX NAME, and added to RECORD (lib/core/record.h; NULL: none). */
#ifndef HILRIG_ONE_SHOT_H
#define HILRIG_ONE_SHOT_H

#include <stdio.h>
#include "core/bus.h"
#include "core/seal.h"
#include "core/tick.h"

/* The exit status: 0 sent, 2 the key file is wrong, 1 the bus failed (said on stderr). */
static inline int one_shot_send(const char *program, const char *url, const char *prefix, const char *key,
                                seal_role_t role, const char *name, const void *encoding, int len,
                                const char *record_path)
{
    char err[ERR_LEN], channel[BUS_CHANNEL_LEN];
    static seal_t seal;
    static record_t record;
    if (seal_init(&seal, role, key, 1, err)) {
        fprintf(stderr, "%s: --key: %s\n", program, err);
        return 2;
    }
    lcm_t *lcm = bus_open(bus_url(url), err);
    if (!lcm) {
        fprintf(stderr, "%s: %s\n", program, err);
        return 1;
    }
    if (record_path && record_open_append(&record, record_path, RECORD_MIN_RING, err)) {
        fprintf(stderr, "%s: --record %s\n", program, err);
        lcm_destroy(lcm);
        return 1;
    }
    int64_t now = tick_wall_us();
    int rc = seal_publish_recorded(&seal, lcm, bus_channel(channel, prefix, name), encoding, len, now,
                                   record_path ? &record : NULL, now);
    lcm_destroy(lcm);
    if (rc) fprintf(stderr, "%s: publish on %s failed\n", program, channel);
    if (record_close(&record)) rc = -1; /* said */
    return rc ? 1 : 0;
}

#endif
