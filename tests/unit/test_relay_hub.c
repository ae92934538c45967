/* rig-relay's hub (tools/relay.c, --hub) off the network: its echo table counts identical copies
 * and finds every entry again after deletions among colliding ones; a message heard on one bus
 * reaches every other bus exactly once, through a fake network that loops each publication back
 * to the hub late and out of order, and never comes back to its own bus, a burst of 1000
 * identical ones included; the release order is the order of the drawn times, within the
 * delay and jitter; loss and a full pool are counted per destination; the same seed, the same
 * schedule. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <string.h>
#define RELAY_HUB_CORE_ONLY
#include "tools/relay.c"
#include "testing.h"

static hub_t hub, other;
static const unsigned char key[crypto_shorthash_KEYBYTES] = { 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15 };

static uint64_t hash_of(const char *channel, const char *bytes)
{
    return hub_hash(&hub, channel, bytes, (uint32_t)strlen(bytes));
}

static void echo_counts_copies(void **state)
{
    (void)state;
    hub_init(&hub, 2, 0, 0, 0, 1, key);
    hub_echo_table_t *t = &hub.echo[0];
    uint64_t a = hash_of("RIG_STATE", "state 7"), b = hash_of("RIG_STATE", "state 8"),
             c = hash_of("RIG_COMMAND", "state 7");
    assert_true(a != b && a != c); /* the channel is hashed too */
    for (int i = 0; i < 3; i++) assert_int_equal(echo_add(t, "RIG_STATE", 7, a, i), 0);
    assert_int_equal(t->used, 1); /* one entry, three copies */
    assert_false(echo_take(t, "RIG_STATE", 7, b));
    assert_false(echo_take(t, "RIG_COMMAND", 7, a)); /* another channel, even with the hash */
    assert_false(echo_take(t, "RIG_STATE", 8, a));   /* another length */
    for (int i = 0; i < 3; i++) assert_true(echo_take(t, "RIG_STATE", 7, a));
    assert_false(echo_take(t, "RIG_STATE", 7, a)); /* a fourth is not the hub's */
    assert_int_equal(t->used, 0);
}

/* Entries whose hashes all start their probe at one place (and some at the table's end, so the
 * run wraps), deleted in a random order: after each deletion every entry left is found, every
 * deleted one is not (a plain list is the reference). */
static void echo_deletes_among_collisions(void **state)
{
    (void)state;
    enum { N = 300 };
    static hub_echo_table_t t;
    memset(&t, 0, sizeof t);
    uint64_t h[N];
    bool in[N];
    for (int i = 0; i < N; i++) {
        uint32_t home = i % 3 == 0 ? HUB_ECHO_CAP - 2 : i % 3 == 1 ? 5 : 7;
        h[i] = (uint64_t)(i + 1) * HUB_ECHO_CAP + home;
        assert_int_equal(echo_add(&t, "C", 1, h[i], 0), 0);
        in[i] = true;
    }
    assert_int_equal(t.used, N);
    for (int left = N; left > 0; left--) {
        int k = (int)uniform(0, N);
        while (!in[k]) k = (k + 1) % N;
        assert_true(echo_take(&t, "C", 1, h[k]));
        in[k] = false;
        for (int i = 0; i < N; i++) assert_int_equal(echo_find(&t, "C", 1, h[i]) >= 0, in[i]);
    }
    assert_int_equal(t.used, 0);
    for (int i = 0; i < HUB_ECHO_CAP; i++) assert_int_equal(t.e[i].count, 0);
}

static void echo_table_full_and_expiry(void **state)
{
    (void)state;
    static hub_echo_table_t t;
    memset(&t, 0, sizeof t);
    for (int i = 0; i < HUB_ECHO_LOAD; i++) assert_int_equal(echo_add(&t, "C", 4, (uint64_t)i * 7919, i), 0);
    assert_int_equal(echo_add(&t, "C", 4, 0xdeadbeef, 0), -1);      /* no room for one more */
    assert_int_equal(echo_add(&t, "C", 4, 7919, HUB_ECHO_LOAD), 0); /* another copy of one in it: yes */
    /* entry i was last published at i (entry 1 at HUB_ECHO_LOAD): those before 1000 are forgotten,
     * entry 1's two copies kept */
    long copies = echo_expire(&t, 1000 + 100, 100);
    assert_int_equal(copies, 1000 - 1);
    assert_int_equal(t.used, HUB_ECHO_LOAD - 999);
    assert_true(echo_find(&t, "C", 4, 0) < 0);
    assert_true(echo_find(&t, "C", 4, 7919) >= 0);
    for (int i = 1000; i < HUB_ECHO_LOAD; i++) assert_true(echo_find(&t, "C", 4, (uint64_t)i * 7919) >= 0);
}

/* A fake network of NB buses: what the hub publishes on bus j reaches every listener on j (a
 * process there) and comes back to the hub on j LOOP_US later (0 to 300 us, drawn: echoes come
 * back out of order and interleaved with new messages). */
enum { NB = 3, MAX_PENDING = 20000, PAYLOAD = 48 };
typedef struct {
    int64_t at_us;
    int bus;
    char channel[16];
    uint32_t len;
    char data[PAYLOAD];
} pending_t;
static pending_t pending[MAX_PENDING];
static int num_pending;
static long heard_on[NB][8]; /* by bus and by message (data[0] - 'a') */
static int64_t net_now;

static int net_publish(void *user, int bus, const char *channel, const void *data, uint32_t len, int64_t release_us)
{
    (void)user;
    assert_true(release_us <= net_now);
    assert_true(num_pending < MAX_PENDING && len <= PAYLOAD);
    pending_t *p = &pending[num_pending++];
    p->at_us = net_now + (int64_t)uniform(0, 300);
    p->bus = bus, p->len = len;
    snprintf(p->channel, sizeof p->channel, "%s", channel);
    memcpy(p->data, data, len);
    return 0;
}

/* A process on BUS publishes: its bus's listeners and the hub hear it. */
static void process_publishes(int bus, const char *channel, const char *text)
{
    heard_on[bus][text[0] - 'a']++;
    assert_int_equal(hub_heard(&hub, bus, channel, text, (uint32_t)strlen(text), net_now), HUB_FORWARDED);
}

/* Runs the network until nothing is held nor on the way, in steps of 50 us. */
static void net_settle(void)
{
    for (int steps = 0; steps < 100000; steps++) {
        net_now += 50;
        hub_release(&hub, net_now, net_publish, NULL);
        for (int i = 0; i < num_pending;) {
            pending_t *p = &pending[i];
            if (p->at_us > net_now) {
                i++;
                continue;
            }
            heard_on[p->bus][p->data[0] - 'a']++;
            hub_heard(&hub, p->bus, p->channel, p->data, p->len, net_now);
            *p = pending[--num_pending]; /* (out of order, as a loaded host's socket may) */
        }
        if (!num_pending && !hub.heap_len) return;
    }
    fail_msg("the hub never settled: %d held, %d on the way", hub.heap_len, num_pending);
}

static void once_on_every_other_bus(void **state)
{
    (void)state;
    hub_init(&hub, NB, 2000, 2000, 0, 99, key);
    memset(heard_on, 0, sizeof heard_on);
    net_now = 0, num_pending = 0;
    process_publishes(0, "RIG_STATE", "a: a state");
    net_settle();
    for (int b = 0; b < NB; b++) assert_int_equal(heard_on[b][0], 1); /* once on 1 and 2, never again on 0 */
    assert_int_equal(hub.count[0].heard, 1);
    assert_int_equal(hub.count[0].forwarded, 0);
    assert_int_equal(hub.count[0].echoes, 0);
    for (int b = 1; b < NB; b++) {
        assert_int_equal(hub.count[b].forwarded, 1);
        assert_int_equal(hub.count[b].echoes, 1);
        assert_int_equal(hub.count[b].heard, 0);
    }
    /* the same bytes again from bus 1's process (a resend): a message of its own, carried again */
    process_publishes(1, "RIG_STATE", "a: a state");
    net_settle();
    assert_int_equal(heard_on[0][0], 2);
    assert_int_equal(heard_on[1][0], 2);
    assert_int_equal(heard_on[2][0], 2);
    for (int b = 0; b < NB; b++) assert_int_equal(hub.echo[b].used, 0);
}

/* 1000 identical messages from bus 0 and 500 from bus 2 while they travel: every one arrives once
 * on each other bus (the table counts copies; membership would pass the first and drop the rest,
 * or forward the 999 later echoes). */
static void burst_of_identical(void **state)
{
    (void)state;
    hub_init(&hub, NB, 2000, 2000, 0, 7, key);
    memset(heard_on, 0, sizeof heard_on);
    net_now = 0, num_pending = 0;
    for (int i = 0; i < 1000; i++) {
        process_publishes(0, "RIG_STATE", "b: the same state, resent");
        if (i % 2) process_publishes(2, "RIG_COMMAND", "c: the same command");
        if (i % 10 == 0) { /* time passes now and then: echoes come back during the burst */
            net_now += 100;
            hub_release(&hub, net_now, net_publish, NULL);
        }
    }
    net_settle();
    for (int b = 0; b < NB; b++) assert_int_equal(heard_on[b][1], 1000);
    for (int b = 0; b < NB; b++) assert_int_equal(heard_on[b][2], 500);
    assert_int_equal(hub.count[1].forwarded, 1500);
    assert_int_equal(hub.count[1].echoes, 1500);
    assert_int_equal(hub.count[0].echoes, 500);
    assert_int_equal(hub.count[2].echoes, 1000);
    for (int b = 0; b < NB; b++) assert_int_equal(hub.count[b].overflowed + hub.count[b].lost, 0);
    assert_int_equal(hub.num_free, HUB_SLOTS);
}

static int64_t arrival[4000], released[4000];
static int order_of[4000], num_released;

static int record_release(void *user, int bus, const char *channel, const void *data, uint32_t len, int64_t release_us)
{
    int id;
    memcpy(&id, data, sizeof id);
    order_of[num_released++] = id;
    released[id] = release_us;
    return 0;
}

/* 2000 messages 10 us apart, one destination: published in the order of their drawn times (each
 * within delay +- jitter of its arrival), the mean jitter near 0, some overtaking others; without
 * jitter in arrival order. */
static void release_order(void **state)
{
    (void)state;
    enum { N = 2000 };
    const int64_t delay = 2000, jitter = 2000;
    hub_init(&hub, 2, delay, jitter, 0, 12345, key);
    num_released = 0;
    int64_t now = 0;
    for (int i = 0; i < N; i++) {
        arrival[i] = now;
        assert_int_equal(hub_heard(&hub, 0, "RIG_JOINT_TARGET", &i, sizeof i, now), HUB_FORWARDED);
        now += 10;
        hub_release(&hub, now, record_release, NULL);
    }
    while (hub.heap_len) hub_release(&hub, now += 10, record_release, NULL);
    assert_int_equal(num_released, N);
    double sum = 0;
    int overtaken = 0;
    for (int k = 0; k < N; k++) {
        int id = order_of[k];
        int64_t d = released[id] - arrival[id] - delay;
        assert_true(d >= -jitter && d <= jitter);
        sum += (double)d;
        if (k) assert_true(released[order_of[k - 1]] <= released[id]);
        if (k && order_of[k - 1] > id) overtaken++;
    }
    print_message("# mean jitter %.1f us (uniform in +-%lld: sd of the mean %.0f); %d overtaken\n", sum / N,
                  (long long)jitter, (double)jitter / sqrt(3.0 * N), overtaken);
    assert_true(fabs(sum / N) < 5 * (double)jitter / sqrt(3.0 * N));
    assert_true(overtaken > N / 4);

    hub_init(&hub, 2, delay, 0, 0, 12345, key);
    num_released = 0;
    for (int i = 0; i < 100; i++) hub_heard(&hub, 0, "RIG_JOINT_TARGET", &i, sizeof i, i / 10); /* ties */
    hub_release(&hub, 1000000, record_release, NULL);
    for (int k = 0; k < 100; k++) assert_int_equal(order_of[k], k);
}

static int count_only(void *user, int bus, const char *channel, const void *data, uint32_t len, int64_t release_us)
{
    return 0;
}

static void loss_and_overflow_counted(void **state)
{
    (void)state;
    enum { N = 5000 };
    hub_init(&hub, 3, 0, 0, 0.3, 3, key);
    for (int i = 0; i < N; i++) { /* (identical: no echo comes back here, and one entry counts them all) */
        hub_heard(&hub, 0, "X", "same", 4, i);
        hub_release(&hub, i, count_only, NULL);
    }
    for (int b = 1; b < 3; b++) {
        const hub_counts_t *c = &hub.count[b];
        print_message("# bus %d: %ld lost of %d at p = 0.3 (expected 1500 +- 32)\n", b, c->lost, N);
        assert_int_equal(c->lost + c->forwarded, N);
        assert_true(labs(c->lost - 1500) < 5 * 32);
    }
    /* nothing released: the pool fills; each message after it is overflowed on both destinations */
    hub_init(&hub, 3, 1000000, 0, 0, 3, key);
    for (int i = 0; i < HUB_SLOTS + 10; i++) hub_heard(&hub, 0, "X", &i, sizeof i, 0);
    assert_int_equal(hub.count[1].overflowed, 10);
    assert_int_equal(hub.count[2].overflowed, 10);
    assert_int_equal(hub.heap_len, 2 * HUB_SLOTS);
    assert_int_equal(hub_release(&hub, 999999, count_only, NULL), 1);
    assert_int_equal(hub_release(&hub, 1000000, count_only, NULL), -1);
    assert_int_equal(hub.count[1].forwarded, HUB_SLOTS);
    assert_int_equal(hub.num_free, HUB_SLOTS);
    hub_init(&hub, 3, 1000000, 0, 0, 3, key);
    static uint8_t big[HUB_MAX_MSG + 1];
    assert_int_equal(hub_heard(&hub, 1, "X", big, sizeof big, 0), HUB_TOO_LONG);
    assert_int_equal(hub.count[1].too_long, 1);
    assert_int_equal(hub_heard(&hub, 1, "X", big, HUB_MAX_MSG, 0), HUB_FORWARDED);
    /* an echo never heard back is forgotten after the timeout, counted */
    hub_release(&hub, 1000000, count_only, NULL);
    hub_expire(&hub, 1000000 + HUB_ECHO_TIMEOUT_US, HUB_ECHO_TIMEOUT_US);
    assert_int_equal(hub.count[0].missing, 0);
    hub_expire(&hub, 1000001 + HUB_ECHO_TIMEOUT_US, HUB_ECHO_TIMEOUT_US);
    assert_int_equal(hub.count[0].missing, 1);
    assert_int_equal(hub.count[2].missing, 1);
}

static void same_seed_same_schedule(void **state)
{
    (void)state;
    hub_init(&hub, 4, 3000, 2500, 0.1, 42, key);
    hub_init(&other, 4, 3000, 2500, 0.1, 42, NULL); /* the hash's key does not matter */
    for (int i = 0; i < 1000; i++) {
        hub_heard(&hub, i % 4, "X", &i, sizeof i, i * 7);
        hub_heard(&other, i % 4, "X", &i, sizeof i, i * 7);
    }
    assert_int_equal(hub.heap_len, other.heap_len);
    while (hub.heap_len) {
        hub_release_t a = heap_pop(&hub), b = heap_pop(&other);
        assert_true(a.release_us == b.release_us && a.bus == b.bus && a.order == b.order);
    }
    for (int b = 0; b < 4; b++) assert_int_equal(hub.count[b].lost, other.count[b].lost);
}

int main(void)
{
    if (sodium_init() < 0) return 1;
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(echo_counts_copies),         cmocka_unit_test(echo_deletes_among_collisions),
        cmocka_unit_test(echo_table_full_and_expiry), cmocka_unit_test(once_on_every_other_bus),
        cmocka_unit_test(burst_of_identical),         cmocka_unit_test(release_order),
        cmocka_unit_test(loss_and_overflow_counted),  cmocka_unit_test(same_seed_same_schedule),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
