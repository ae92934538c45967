/* probe_intake.h - which RIG_PROBE_TARGET the probe law may see. Every message is checked
 * before it replaces the newest target; a refused one is counted by reason and changes nothing.
 *   - invalid: a non-finite field, a utime outside 0 .. LIMIT_TIME_US (core/limits.h), or more
 *     than max_lead_us after the plant's time (a far-future target would hold a place in the
 *     queue for good; one accepted before the first state is dropped at it);
 *   - authenticated mode (a key): unsigned (no code), forged (the code does not verify: wrong
 *     key, altered field), replayed (authentic but not new, as below, or older than the stream
 *     timeout against the plant's clock: a capture played back later);
 *   - duplicate (unauthenticated): the very target waiting or in effect again (a lockstep teleop
 *     sends again what is not yet in effect when the plant sends a state again); not a refusal;
 *   - out of order (unauthenticated): not new, i.e. seq not above the newest (duplicate,
 *     reordered), unless the stream restarted (a teleop begun again counts from 0: its utime
 *     lies a stream timeout beyond the newest target's). A target overtaken on the way by a
 *     later one is still new while it has not taken effect: seq above the target in effect's,
 *     utime after the plant's time, and not already waiting (a network may reorder; lockstep
 *     needs every target the stream promised, promise_chain.h).
 * Freshness by age needs the sender's utime on the plant's time base: in real time that is the
 * wall clock of both sites (NTP keeps them well within the 100 ms default); in lockstep it is
 * sim time, which starts at 0 each run, so age cannot tell an earlier run's capture. */
#ifndef HILRIG_PROBE_INTAKE_H
#define HILRIG_PROBE_INTAKE_H

#include <stdbool.h>
#include <stdint.h>
#include "core/link_auth.h"
#include "laws/probe_law.h"
#include "promise_chain.h"
#include "rig_probe_target_t.h"

typedef enum {
    PROBE_ACCEPTED,
    PROBE_INVALID,
    PROBE_OUT_OF_ORDER,
    PROBE_UNSIGNED,
    PROBE_FORGED,
    PROBE_REPLAYED,
    PROBE_DUPLICATE, /* unauthenticated: a copy of a target waiting or in effect (a lockstep resend) */
    PROBE_VERDICTS
} probe_verdict_t;

#define PROBE_INTAKE_QUEUE 16 /* targets sent ahead (teleop.lead_us) wait here for their utime */

typedef struct {
    const link_key_t *key; /* NULL: unauthenticated */
    int64_t stream_timeout_us;
    probe_target_in_t newest;                      /* the newest accepted; seq -1: none yet */
    promise_chain_t chain;                         /* what the stream owes ahead of the plant's time */
    probe_target_in_t pending[PROBE_INTAKE_QUEUE]; /* accepted, utime still ahead, in utime order */
    int num_pending;
    probe_target_in_t current; /* the one in effect; seq -1: none yet */
    int64_t overflowed;        /* pending targets dropped (a sender far ahead) */
    int64_t max_lead_us;       /* how far after the plant's time a target may take effect */
    int64_t dropped;           /* accepted before the first state, past its lead: dropped at it */
    int64_t count[PROBE_VERDICTS];
} probe_intake_t;

void probe_intake_init(probe_intake_t *in, const link_key_t *key, int64_t stream_timeout_us, int64_t max_lead_us);

/* Offers M at plant time NOW_US (the newest state's utime; < 0 before the first state). */
probe_verdict_t probe_intake_offer(probe_intake_t *in, const rig_probe_target_t *m, int64_t now_us);

/* False while the stream has promised a target due by NOW_US that has not come: a lockstep
 * controller waits for it, so that what it computes does not depend on scheduling. */
bool probe_intake_ready(const probe_intake_t *in, int64_t now_us);
/* Stops waiting for the promised target (its sender died, or the datagram was lost). */
void probe_intake_give_up(probe_intake_t *in);
/* The stream's sender announced its first target at FROM_US (its hello): owed from then. */
void probe_intake_expect(probe_intake_t *in, int64_t from_us);

/* The newest accepted target, or NULL. */
const probe_target_in_t *probe_intake_newest(const probe_intake_t *in);
/* The targets waiting (sent ahead of the one in effect), in utime order, up to UNTIL_US: *N of
 * them. After probe_intake_at. */
const probe_target_in_t *probe_intake_ahead(const probe_intake_t *in, int64_t until_us, int *n);

/* The target in effect at NOW_US (the latest accepted with utime <= NOW_US), or NULL: targets
 * are sent ahead of the time they take effect, as joint targets are (controller/targets.h).
 * Pending targets more than max_lead_us after NOW_US are dropped (counted in dropped). */
const probe_target_in_t *probe_intake_at(probe_intake_t *in, int64_t now_us);

const char *probe_verdict_name(probe_verdict_t v);

#endif
