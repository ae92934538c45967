/* one_shot.h - what rig-operator and rig-force share: one message, sealed (lib/core/seal.h) as
 * their role with the bus key of --key FILE (the rig's bus.auth_key; none: a bus without a
 * key), published once on PREFIX NAME. */
#ifndef HILRIG_ONE_SHOT_H
#define HILRIG_ONE_SHOT_H

#include <stdio.h>
#include "core/bus.h"
#include "core/seal.h"
#include "core/tick.h"

/* The exit status: 0 sent, 2 the key file is wrong, 1 the bus failed (said on stderr). */
static inline int one_shot_send(const char *program, const char *url, const char *prefix, const char *key,
                                seal_role_t role, const char *name, const void *encoding, int len)
{
    char err[ERR_LEN], channel[BUS_CHANNEL_LEN];
    static seal_t seal;
    if (seal_init(&seal, role, key, 1, err)) {
        fprintf(stderr, "%s: --key: %s\n", program, err);
        return 2;
    }
    lcm_t *lcm = bus_open(bus_url(url), err);
    if (!lcm) {
        fprintf(stderr, "%s: %s\n", program, err);
        return 1;
    }
    int rc = seal_publish(&seal, lcm, bus_channel(channel, prefix, name), encoding, len, tick_wall_us());
    lcm_destroy(lcm);
    if (rc) fprintf(stderr, "%s: publish on %s failed\n", program, channel);
    return rc ? 1 : 0;
}

#endif
