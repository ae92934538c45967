/* promise_chain.h - what a lockstep controller knows of a target stream ahead of the plant's
 * time. Each target takes effect at its utime and promises the next one's (next_utime; -1:
 * the last). The stream is known up to a time when, from the target in effect (or the stream's
 * announced start: its teleop's hello), every promised target has come: a target that arrived
 * before the one promised before it (a network that reorders) does not count until the gap
 * closes. The controller answers a state only once the stream is known up to the state's time,
 * so that what it computes does not depend on how fast, or in which order, targets travel.
 * A gap given up on (a lost datagram, after controller.lockstep_wait_us) is stepped over. */
#ifndef HILRIG_PROMISE_CHAIN_H
#define HILRIG_PROMISE_CHAIN_H

#include <stdbool.h>
#include <stdint.h>

#define PROMISE_CHAIN_CAPACITY 64 /* links ahead of the target in effect (a queue's worth) */

typedef struct {
    int64_t utime, next_utime;
} promise_link_t;

typedef struct {
    promise_link_t ahead[PROMISE_CHAIN_CAPACITY]; /* received, not yet in effect, by utime */
    int num_ahead;
    int64_t expect_us; /* the promise of the target in effect, or the announced start; -1: none owed */
    bool known;        /* a target came, or the start was announced */
    int64_t gap_us;    /* a promise given up on; -1: none */
    int64_t overflowed;
} promise_chain_t;

void promise_chain_init(promise_chain_t *c);
/* The stream announces it starts at FROM_US: owed from then (ignored once a target came). */
void promise_chain_announce(promise_chain_t *c, int64_t from_us);
/* A target accepted: it takes effect at UTIME and promises NEXT_UTIME (<= UTIME: nothing). */
void promise_chain_add(promise_chain_t *c, int64_t utime, int64_t next_utime);
/* The plant's time is NOW_US: the links due by then are in effect, the latest's promise owed. */
void promise_chain_advance(promise_chain_t *c, int64_t now_us);
/* True when nothing owed by NOW_US is missing. */
bool promise_chain_ready(const promise_chain_t *c, int64_t now_us);
/* Steps over the first missing promise (its target is not coming). */
void promise_chain_give_up(promise_chain_t *c);
/* The stream begun again (a restarted sender): what was owed is forgotten. */
void promise_chain_restart(promise_chain_t *c);

#endif
