#include "promise_chain.h"
#include <string.h>

void promise_chain_init(promise_chain_t *c) { *c = (promise_chain_t){ .expect_us = -1, .gap_us = -1 }; }

void promise_chain_restart(promise_chain_t *c)
{
    int64_t overflowed = c->overflowed;
    promise_chain_init(c);
    c->overflowed = overflowed;
}

void promise_chain_announce(promise_chain_t *c, int64_t from_us)
{
    if (c->known || c->num_ahead || from_us < 0) return;
    c->expect_us = from_us;
    c->known = true;
}

static int64_t promise_of(int64_t utime, int64_t next_utime) { return next_utime > utime ? next_utime : -1; }

void promise_chain_add(promise_chain_t *c, int64_t utime, int64_t next_utime)
{
    if (c->num_ahead == PROMISE_CHAIN_CAPACITY) { /* the oldest go: the chain is then owed from the next */
        memmove(c->ahead, c->ahead + 1, sizeof c->ahead[0] * (PROMISE_CHAIN_CAPACITY - 1));
        c->num_ahead--;
        c->overflowed++;
    }
    int i = c->num_ahead++;
    for (; i > 0 && c->ahead[i - 1].utime > utime; i--) c->ahead[i] = c->ahead[i - 1];
    c->ahead[i] = (promise_link_t){ utime, next_utime };
    c->known = true;
}

/* Where the chain breaks: the first promise not yet kept by a received link, -1 when none is
 * owed (nothing announced, or the stream's end: a link after that begins the chain anew). A
 * given-up gap is stepped over. */
static int64_t first_missing(const promise_chain_t *c)
{
    int64_t expect = c->expect_us;
    for (int i = 0; i < c->num_ahead; i++) {
        const promise_link_t *l = &c->ahead[i];
        if (expect >= 0 && l->utime < expect) continue; /* off the chain (a sender begun again): not owed */
        if (expect >= 0 && l->utime > expect && expect != c->gap_us) break;
        expect = promise_of(l->utime, l->next_utime);
    }
    return expect >= 0 && expect == c->gap_us ? -1 : expect;
}

void promise_chain_advance(promise_chain_t *c, int64_t now_us)
{
    int due = 0;
    while (due < c->num_ahead && c->ahead[due].utime <= now_us) due++;
    if (!due) return;
    const promise_link_t *last = &c->ahead[due - 1];
    if (c->expect_us < 0 || last->utime >= c->expect_us || c->expect_us == c->gap_us)
        c->expect_us = promise_of(last->utime, last->next_utime);
    memmove(c->ahead, c->ahead + due, sizeof c->ahead[0] * (size_t)(c->num_ahead - due));
    c->num_ahead -= due;
}

bool promise_chain_ready(const promise_chain_t *c, int64_t now_us)
{
    int64_t missing = first_missing(c);
    return missing < 0 || missing > now_us;
}

void promise_chain_give_up(promise_chain_t *c) { c->gap_us = first_missing(c); }
