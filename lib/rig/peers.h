/* peers.h - who else is on the bus under this rig's prefix: every rig process says hello on
 * RIG_HELLO (its role, its rig's name, its host and pid, what it streams) and hears the others'.
 *   - A process started with --wait-peers waits, before its first tick, until the peers it
 *     names are heard and each of them has heard all the others of that set (and it): the
 *     lockstep start, and one part of a rig per host (scripts/launch.sh --only). It gives up
 *     after bus.peer_timeout_us with a message that names the URL, what it waited for, what it
 *     heard and the likely causes.
 *   - At start every process listens bus.claim_us for another rig under its prefix (another
 *     rig.name, or a second process of its own role): it then refuses to start, naming the
 *     prefix and the other. Those already running answer a newcomer's hello at once. Of two
 *     that conflict the younger (later started_us) goes: at start it refuses, and one that
 *     started all the same (it heard nothing in its claim: a lost datagram) is evicted when it
 *     hears the older's hello of once a second, and ends; only in its first PEERS_EVICTABLE_US:
 *     a rig that runs is never ended by a datagram. bus.claim_us = 0: no claim, a conflict is
 *     only counted (the tests of the runtime defences use it).
 * A hello is sealed and opened like every message (seal.h), decoded bounded (msg.h), checked
 * whole (role, lengths, times), and refused and counted otherwise. Nothing here allocates; the
 * loop calls peers_process, which publishes at most one hello per call. */
#ifndef HILRIG_PEERS_H
#define HILRIG_PEERS_H

#include <lcm/lcm.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include "core/bus.h"
#include "core/err.h"
#include "core/msg.h"
#include "core/seal.h"

#define PEERS_MAX 4                    /* one per role of a rig: plant, controller, teleop */
#define PEERS_WAITING_PERIOD_US 100000 /* hello while waiting */
#define PEERS_PERIOD_US 1000000        /* hello once running */
#define PEERS_GONE_US 3000000          /* a peer silent this long may be replaced (a restart) */
/* how long after its start an older process's hello may still evict one: two of the older's
 * hellos of once a second. Later a conflict is only counted, so that no datagram (a forged
 * hello, on a bus without a key) can end a rig that runs */
#define PEERS_EVICTABLE_US 2500000

typedef struct {
    seal_sender_t who;
    msg_hello_t hello;
    int64_t heard_us; /* wall clock */
} peer_t;

typedef struct {
    lcm_t *lcm;
    seal_t *seal;
    char channel[BUS_CHANNEL_LEN];
    char prefix[BUS_CHANNEL_LEN];
    msg_hello_t self;
    peer_t peer[PEERS_MAX]; /* by role */
    int64_t next_us;        /* next hello due (wall) */
    int64_t period_us;
    int64_t last_answer_us;
    bool answer;                /* a newcomer was heard: hello at once */
    int64_t refused;            /* malformed or out of bounds */
    int64_t others;             /* hellos from another rig, or a second process of a role */
    peer_t other;               /* the newest of them */
    bool claims;                /* bus.claim_us > 0: an older process in conflict evicts this one */
    bool evicted;               /* an older one is here: this process must go (peers_why says why) */
    int64_t evictable_until_us; /* wall: while starting, and PEERS_EVICTABLE_US after */
    peer_t evictor;
    int publish_errno; /* the last failed hello's errno (no route for multicast), 0: none */
    void (*on_peer)(void *user, const msg_hello_t *h); /* a peer of this rig said hello */
    void *user;
} peers_t;

/* Why this process must go (evicted): "prefix 'P' on URL is taken: the plant of rig ...". */
const char *peers_why(const peers_t *p, const char *url, char err[ERR_LEN]);

/* ,"hello":{"heard":BITS,"others":N,"refused":N,"evicted":B} for a stats JSON. */
void peers_json(FILE *f, const peers_t *p);

/* Bits of msg_hello_t.heard / roles: 1 << seal role. */
#define PEER_BIT(role) (1u << (role))

/* Subscribes to PREFIX's RIG_HELLO on LCM as ROLE of rig RIG_NAME. Returns 0, or -1 with ERR. */
int peers_init(peers_t *p, lcm_t *lcm, seal_t *seal, const char *prefix, seal_role_t role, const char *rig_name,
               bool lockstep, char err[ERR_LEN]);
/* Teleop: it streams KIND (RIG_HELLO_T_STREAM_*) from FROM_US on. */
void peers_set_stream(peers_t *p, int8_t kind, int64_t from_us);
/* Says hello when one is due at WALL_US (at most one per call); nothing before peers_init. */
void peers_process(peers_t *p, int64_t wall_us);
/* The roles heard (PEER_BIT each). */
unsigned peers_heard(const peers_t *p);
/* True when every role in ROLES is heard and has heard all the others of ROLES and this one. */
bool peers_complete(const peers_t *p, unsigned roles);
/* ROLES ("plant,controller,teleop", any of them) into *BITS: 0, or -1 with ERR naming the bad one. */
int peers_parse_roles(const char *list, unsigned *bits, char err[ERR_LEN]);
/* The start: hello and listen for at least CLAIM_US, until every role of ROLES is complete
 * (peers_complete), at most TIMEOUT_US, or STOP() says so. 0; 1 stopped; -1 with ERR: another
 * rig under the prefix, or the peers not heard in time (ERR names URL and the likely causes). */
int peers_start(peers_t *p, unsigned roles, int64_t claim_us, int64_t timeout_us, const char *url, bool (*stop)(void),
                char err[ERR_LEN]);

#endif
