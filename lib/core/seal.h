/* seal.h - who sent a message on the rig's bus, and may it act. Every message a rig process
 * publishes on a RIG_* channel ends in a seal of SEAL_BYTES after its LCM encoding: the sender
 * (role, process id, a random number drawn at start), a counter, the wall-clock time it was
 * sent and, on an authenticated bus (bus.auth_key: a file of 32 random bytes shared by the
 * rig's hosts), a code (keyed BLAKE2b-256, libsodium's crypto_generichash) over the channel's name, the
 * encoding and the seal. A receiver opens each message before decoding it: on an
 * authenticated bus it refuses one without a code (unsigned), with a code that does not
 * verify or from a role that does not publish on that channel (forged), and one already seen,
 * older than bus.auth_window_us or dated after it (replayed); each refusal is counted per
 * channel and reason, and RIG_STATE / RIG_STATUS carry the counts.
 *
 * Why a trailer and not fields of each type: the encoding stays the type's own, so lcm-spy,
 * lcm-logplayer, lcm-gen's Python and Java decoders and older logs read every message as
 * before (their decoders stop at the last field and ignore the seal), and one piece of code
 * seals every channel. The seal's layout is fixed and versioned (SEAL_MAGIC), big-endian:
 *   magic[4] role[1] pid[4] nonce[8] counter[8] sent_us[8] mac[32]
 * and the code covers "hilrig.seal.1", the channel (length byte, bytes), the encoding and the
 * seal up to the code. On a bus without a key the seal carries the same sender (the code is
 * zero) and nothing is refused for lack of one: the sender then names a second controller or
 * plant but proves nothing. Nothing here allocates; sealing or opening costs one keyed hash
 * (about 0.7 us for a RIG_STATE here: rig-sealbench, make bench). */
#ifndef HILRIG_SEAL_H
#define HILRIG_SEAL_H

#include <lcm/lcm.h>
#include <stdbool.h>
#include <stdint.h>
#include "core/err.h"
#include "core/record.h"

#define SEAL_BYTES 65
#define SEAL_MAGIC "HRS1"
#define SEAL_KEY_BYTES 32
#define SEAL_PEERS 16       /* senders whose counters a receiver remembers */
#define SEAL_NAME_LEN 48    /* "controller pid 4242 id 5f3a9c0112ab34cd" */
#define SEAL_MAX_BYTES 4096 /* longest encoding seal_publish takes */

typedef enum {
    SEAL_ANYONE,
    SEAL_PLANT,
    SEAL_CONTROLLER,
    SEAL_TELEOP,
    SEAL_OPERATOR,
    SEAL_FORCE,
    SEAL_TOOL,
    SEAL_ROLES
} seal_role_t;

/* The rig's channels, without the rig's prefix. */
#define SEAL_CHANNELS(X) \
    X(STATE, "RIG_STATE") \
    X(COMMAND, "RIG_COMMAND") \
    X(JOINT_TARGET, "RIG_JOINT_TARGET") \
    X(PROBE_TARGET, "RIG_PROBE_TARGET") \
    X(OPERATOR, "RIG_OPERATOR") \
    X(FORCE, "RIG_FORCE") \
    X(STATUS, "RIG_STATUS") \
    X(RECORD, "RIG_RECORD") \
    X(HELLO, "RIG_HELLO")
#define SEAL_CHANNEL_ENUM(id, name) SEAL_CH_##id,
typedef enum { SEAL_CHANNELS(SEAL_CHANNEL_ENUM) SEAL_NUM_CHANNELS } seal_channel_t;
#undef SEAL_CHANNEL_ENUM

/* Why a message was refused. MALFORMED and FOREIGN are the receiver's to count (seal_refuse):
 * it did not decode or validate; it came from another source than the one bound (seal_bind). */
typedef enum { SEAL_UNSIGNED, SEAL_FORGED, SEAL_REPLAYED, SEAL_MALFORMED, SEAL_FOREIGN, SEAL_REASONS } seal_reason_t;

typedef struct {
    uint8_t role; /* seal_role_t; SEAL_ANYONE (and all zero): no seal */
    uint32_t pid;
    uint64_t nonce;
} seal_sender_t;

typedef struct {
    seal_sender_t who;
    uint64_t top;    /* highest counter taken */
    uint64_t window; /* bit i: counter top - i taken */
    int64_t last_us; /* when it was last heard (wall) */
} seal_peer_t;

typedef struct {
    bool keyed;
    unsigned char key[SEAL_KEY_BYTES];
    unsigned char keyed_state[384] __attribute__((aligned(64))); /* the code's state after the key and
                                                                   the domain (seal.c) */
    int64_t window_us;
    seal_sender_t self;
    uint64_t counter;
    seal_peer_t peers[SEAL_PEERS];
    int64_t refused[SEAL_NUM_CHANNELS][SEAL_REASONS];
} seal_t;

/* Seals as ROLE. KEY_PATH "" or NULL: a bus without a key. WINDOW_US: how old (or how far
 * ahead of this host's clock) an authenticated message may be. Returns 0, or -1 with the reason
 * (the key file: missing, not 32 bytes, readable by others). */
int seal_init(seal_t *s, seal_role_t role, const char *key_path, int64_t window_us, char err[ERR_LEN]);

/* Appends the seal to the LEN-byte encoding in BUF (CAP bytes of room) for CHANNEL (its full
 * name, prefix included), sent at WALL_US. Returns the sealed length, or -1 if it does not fit. */
int seal_append(seal_t *s, const char *channel, uint8_t *buf, int len, int cap, int64_t wall_us);
/* seal_append into a buffer of its own, then lcm_publish. Returns lcm_publish's result, or -1. */
int seal_publish(seal_t *s, lcm_t *lcm, const char *channel, const void *data, int len, int64_t wall_us);
/* seal_publish, and the sealed bytes (what was published) put into RECORD (NULL: none) at
 * RECORD_US (lib/core/record.h: no allocation, no system call). */
int seal_publish_recorded(seal_t *s, lcm_t *lcm, const char *channel, const void *data, int len, int64_t wall_us,
                          record_t *record, int64_t record_us);

/* Opens a message received on CHANNEL (of kind KIND) at WALL_US. Returns the length of its LCM
 * encoding (the seal cut off), or -1 refused and counted. FROM, if not NULL, gets the sender
 * (all zero for a message without a seal on a bus without a key). */
int seal_open(seal_t *s, seal_channel_t kind, const char *channel, const void *data, int len, int64_t wall_us,
              seal_sender_t *from);
/* Counts a refusal the receiver made itself (MALFORMED, FOREIGN). */
void seal_refuse(seal_t *s, seal_channel_t kind, seal_reason_t why);

/* The encoding's length if DATA ends in a seal, else LEN: for readers of logs, which take the
 * message as it was recorded (freshness means nothing there) and keep it for what it says. */
int seal_strip(const void *data, int len);
/* When DATA's seal says it was sent (wall clock, us), or -1 if DATA does not end in a seal: for
 * readers of logs (rig-logmerge orders the processes' records by it). */
int64_t seal_sent_us(const void *data, int len);

/* The channel kind's name ("RIG_COMMAND"), a reason's ("unauthenticated", ...), a role's ("plant"). */
const char *seal_channel_name(seal_channel_t kind);
const char *seal_reason_name(seal_reason_t why);
const char *seal_role_name(seal_role_t role);
/* "controller pid 4242 id 5f3a9c0112ab34cd", or "anonymous (no seal)". */
const char *seal_sender_name(const seal_sender_t *who, char out[SEAL_NAME_LEN]);
bool seal_same(const seal_sender_t *a, const seal_sender_t *b);

/* One source at a time on a channel: the first sender offered is bound; another is refused
 * until seal_unbind (an operator action). */
typedef struct {
    bool bound;
    seal_sender_t who;
    int64_t foreign;          /* messages from another source, refused */
    seal_sender_t last_other; /* the newest of them */
} seal_binding_t;

/* true when FROM is (now) the bound source. */
bool seal_bind(seal_binding_t *b, const seal_sender_t *from);
/* seal_bind for a follower no operator hands over (teleop and the plant it takes its clock from):
 * the bound source gives way to another once it has been silent (BOUND_SILENT, the caller's
 * judgement: a plant restarted). true when FROM is (now) the bound source. */
bool seal_follow(seal_binding_t *b, const seal_sender_t *from, bool bound_silent);
void seal_unbind(seal_binding_t *b);

#endif
