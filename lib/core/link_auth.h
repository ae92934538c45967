/* link_auth.h - authenticated teleoperation: the expert's stream crosses networks, so each
 * RIG_PROBE_TARGET can carry a message authentication code (libsodium crypto_auth,
 * HMAC-SHA-512-256) with a key shared by the two sites (link.auth_key, a file of 32 random
 * bytes: `head -c 32 /dev/urandom > link.key; chmod 600 link.key`).
 *
 * The code covers a fixed, versioned byte layout of the fields (not the LCM encoding), so it
 * means the same whatever carries the message. Authenticity only: freshness (replays) is the
 * receiver's job, from seq and utime (controller/probe_intake.h). */
#ifndef HILRIG_LINK_AUTH_H
#define HILRIG_LINK_AUTH_H

#include <stdbool.h>
#include "rig_probe_target_t.h"
#include "core/err.h"

#define LINK_KEY_BYTES 32

typedef struct {
    unsigned char key[LINK_KEY_BYTES];
} link_key_t;

/* Reads a key file (the WHAT: "link key", "bus key") at PATH into KEY: exactly 32 bytes, not
 * readable by group or others. Returns 0, or -1 with a message naming the file and what is wrong. */
int key_file_load(unsigned char key[LINK_KEY_BYTES], const char *path, const char *what, char err[ERR_LEN]);

/* Reads the key file at PATH: exactly 32 bytes, not readable by group or others. Returns 0, or
 * -1 with a message naming the file and what is wrong. */
int link_key_load(link_key_t *k, const char *path, char err[ERR_LEN]);

/* Fills m->mac. */
void link_sign(const link_key_t *k, rig_probe_target_t *m);

/* true when m->mac is all zero (the sender did not sign). */
bool link_unsigned(const rig_probe_target_t *m);

/* true when m->mac is the code of m's fields under K (constant-time comparison). */
bool link_verify(const link_key_t *k, const rig_probe_target_t *m);

#endif
