/* lib/rig/peers: the rig's processes heard on RIG_HELLO, on one memq:// handle (every hello
 * published there reaches every subscriber of it): who has heard whom, against the order the
 * hellos were said in; another rig and a second controller under the prefix; hostile hellos
 * refused and counted; the roles' list parsed, bad ones named. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <string.h>
#include "core/bus.h"
#include "core/tick.h"
#include "rig/peers.h"

typedef struct {
    seal_t seal;
    peers_t peers;
} proc_t;

static void start(proc_t *p, lcm_t *lcm, seal_role_t role, const char *rig)
{
    char err[ERR_LEN];
    assert_int_equal(seal_init(&p->seal, role, "", 1000000, err), 0);
    assert_int_equal(peers_init(&p->peers, lcm, &p->seal, "P_", role, rig, true, err), 0);
}

static void drain(lcm_t *lcm)
{
    while (lcm_handle_timeout(lcm, 0) > 0) {}
}

static void hear_each_other_in_two_rounds(void **state)
{
    char err[ERR_LEN];
    lcm_t *lcm = bus_open("memq://", err);
    assert_non_null(lcm);
    static proc_t plant, controller, teleop;
    start(&plant, lcm, SEAL_PLANT, "probe");
    start(&controller, lcm, SEAL_CONTROLLER, "probe");
    start(&teleop, lcm, SEAL_TELEOP, "probe");
    unsigned all = PEER_BIT(SEAL_CONTROLLER) | PEER_BIT(SEAL_TELEOP);
    assert_false(peers_complete(&plant.peers, all));
    assert_true(peers_complete(&plant.peers, 0)); /* waiting for nobody */
    int64_t now = tick_wall_us();
    peers_process(&teleop.peers, now); /* teleop first: the others hear it, it hears nobody */
    drain(lcm);
    assert_int_equal(peers_heard(&controller.peers), PEER_BIT(SEAL_TELEOP));
    assert_int_equal(peers_heard(&teleop.peers), 0);
    peers_process(&controller.peers, now); /* answers the newcomer at once, as the plant does */
    peers_process(&plant.peers, now);
    drain(lcm);
    /* the plant heard both, but teleop's hello said it had heard nobody: not complete yet */
    assert_int_equal(peers_heard(&plant.peers), all);
    assert_false(peers_complete(&plant.peers, all));
    peers_process(&teleop.peers, now + 20000); /* it heard two newcomers: answers (10 ms after its last) */
    peers_process(&controller.peers, now + 20000);
    drain(lcm);
    assert_true(peers_complete(&plant.peers, all));
    assert_true(peers_complete(&teleop.peers, PEER_BIT(SEAL_CONTROLLER)));
    assert_int_equal(plant.peers.others, 0);
    lcm_destroy(lcm);
}

/* Another rig under the prefix: the younger (a later started_us) refuses to start, naming the
 * prefix and the older, which only counts it. */
static void another_rig_the_younger_goes(void **state)
{
    char err[ERR_LEN];
    lcm_t *lcm = bus_open("memq://", err);
    static proc_t plant, exo2;
    start(&plant, lcm, SEAL_PLANT, "probe");
    start(&exo2, lcm, SEAL_CONTROLLER, "exo2");
    exo2.peers.self.started_us = plant.peers.self.started_us + 1; /* exo2 came second */
    plant.peers.claims = exo2.peers.claims = true;                /* as peers_start sets it */
    peers_process(&exo2.peers, tick_wall_us());
    drain(lcm);
    assert_int_equal(plant.peers.others, 1); /* heard, counted, not a peer, and the plant stays */
    assert_int_equal(peers_heard(&plant.peers), 0);
    assert_string_equal(plant.peers.other.hello.rig, "exo2");
    assert_false(plant.peers.evicted);
    /* exo2 hears the plant's answer: it must go, and says why */
    peers_process(&plant.peers, tick_wall_us());
    assert_int_equal(peers_start(&exo2.peers, 0, 50000, 1000000, "memq://", NULL, err), -1);
    assert_true(exo2.peers.evicted);
    assert_non_null(strstr(err, "prefix 'P_' on memq:// is taken: the plant of rig 'probe' (host "));
    /* the plant, started before, stays through its own start */
    assert_int_equal(peers_start(&plant.peers, 0, 50000, 1000000, "memq://", NULL, err), 0);
    lcm_destroy(lcm);
}

/* Two controllers of one rig, the second younger, which hears the first's hello: it counts it,
 * and is not evicted (CLAIMS false: bus.claim_us = 0; or past EVICTABLE_UNTIL_US). */
static void younger_hears_older(bool claims, int64_t evictable_until_us)
{
    char err[ERR_LEN];
    lcm_t *lcm = bus_open("memq://", err);
    static proc_t first, second;
    start(&first, lcm, SEAL_CONTROLLER, "probe");
    start(&second, lcm, SEAL_CONTROLLER, "probe");
    second.peers.self.pid++; /* another process (one pid in this test) */
    second.peers.self.started_us = first.peers.self.started_us + 1;
    second.peers.claims = claims;
    second.peers.evictable_until_us = evictable_until_us;
    peers_process(&first.peers, tick_wall_us());
    drain(lcm);
    assert_int_equal(second.peers.others, 1);
    assert_false(second.peers.evicted);
    lcm_destroy(lcm);
}

/* A second controller of the same rig: the peers count it; of the two controllers the younger is
 * evicted whenever it hears the older (a claim that heard nothing, then the older's hello), the
 * older is not; without a claim (bus.claim_us = 0) nobody is. */
static void second_controller_the_younger_is_evicted(void **state)
{
    char err[ERR_LEN];
    lcm_t *lcm = bus_open("memq://", err);
    static proc_t plant, first, second;
    start(&plant, lcm, SEAL_PLANT, "probe");
    start(&first, lcm, SEAL_CONTROLLER, "probe");
    start(&second, lcm, SEAL_CONTROLLER, "probe");
    second.peers.self.pid++; /* another process (one pid in this test) */
    second.peers.self.started_us = first.peers.self.started_us + 1;
    first.peers.claims = second.peers.claims = true;
    peers_process(&first.peers, tick_wall_us());
    drain(lcm);
    assert_int_equal(peers_heard(&plant.peers), PEER_BIT(SEAL_CONTROLLER));
    assert_true(second.peers.evicted); /* it heard the older */
    assert_non_null(strstr(peers_why(&second.peers, "memq://", err),
                           "prefix 'P_' on memq:// is taken: the controller of rig 'probe'"));
    peers_process(&second.peers, tick_wall_us());
    drain(lcm);
    assert_int_equal(plant.peers.others, 1); /* a second controller while the first speaks */
    assert_int_equal(plant.peers.other.hello.pid, second.peers.self.pid);
    assert_int_equal(first.peers.others, 1);
    assert_false(first.peers.evicted);
    lcm_destroy(lcm);
    /* running past PEERS_EVICTABLE_US: a conflict is counted only (no datagram ends a rig that runs) */
    younger_hears_older(true, tick_wall_us() - 1);
    /* no claim: counted only */
    younger_hears_older(false, INT64_MAX);
}

/* Hellos that do not validate change nothing and are counted. */
static void hostile_hellos_refused(void **state)
{
    char err[ERR_LEN];
    lcm_t *lcm = bus_open("memq://", err);
    static proc_t plant;
    start(&plant, lcm, SEAL_PLANT, "probe");
    msg_hello_t bad[] = {
        { .role = 9, .rig = "probe", .host = "h", .pid = 1, .stream_from_us = -1 },                /* no such role */
        { .role = -1, .rig = "probe", .host = "h", .pid = 1, .stream_from_us = -1 },               /* nor this */
        { .role = 2, .rig = "", .host = "h", .pid = 1, .stream_from_us = -1 },                     /* no rig */
        { .role = 2, .rig = "probe", .host = "h", .pid = 0, .stream_from_us = -1 },                /* no pid */
        { .role = 2, .rig = "probe", .host = "h", .pid = 1, .heard = 0x40, .stream_from_us = -1 }, /* heard what? */
        { .role = 3, .rig = "probe", .host = "h", .pid = 1, .stream = 7, .stream_from_us = -1 },   /* streams what? */
        { .role = 3, .rig = "probe", .host = "h", .pid = 1, .stream = 2, .stream_from_us = -5 },   /* before time */
        { .role = 2, .seq = -1, .rig = "probe", .host = "h", .pid = 1, .stream_from_us = -1 },     /* seq */
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        uint8_t buf[512];
        int n = msg_hello_encode(&bad[i], buf, sizeof buf);
        assert_true(n > 0);
        lcm_publish(lcm, "P_RIG_HELLO", buf, (unsigned)n);
    }
    uint8_t junk[40] = { 0xde, 0xad };
    lcm_publish(lcm, "P_RIG_HELLO", junk, sizeof junk);
    drain(lcm);
    assert_int_equal(plant.peers.refused, 9);
    assert_int_equal(peers_heard(&plant.peers), 0);
    assert_int_equal(plant.peers.others, 0);
    assert_int_equal(plant.seal.refused[SEAL_CH_HELLO][SEAL_MALFORMED], 9);
    lcm_destroy(lcm);
}

static void nobody_heard_names_what_and_why(void **state)
{
    char err[ERR_LEN];
    lcm_t *lcm = bus_open("memq://", err);
    static proc_t plant;
    start(&plant, lcm, SEAL_PLANT, "probe");
    int64_t t0 = tick_monotonic_us();
    assert_int_equal(
        peers_start(&plant.peers, PEER_BIT(SEAL_CONTROLLER), 0, 150000, "udpm://239.255.76.67:7667?ttl=0", NULL, err),
        -1);
    assert_true(tick_monotonic_us() - t0 >= 150000); /* it waited its timeout, not forever (no upper bound asserted) */
    assert_non_null(strstr(err, "no controller heard on udpm://239.255.76.67:7667?ttl=0 (P_RIG_HELLO) within 0.1 s"));
    assert_non_null(strstr(err, "ttl=0 keeps every datagram on this host"));
    lcm_destroy(lcm);
}

static void roles_parsed(void **state)
{
    char err[ERR_LEN];
    unsigned bits;
    assert_int_equal(peers_parse_roles("controller,teleop", &bits, err), 0);
    assert_int_equal(bits, PEER_BIT(SEAL_CONTROLLER) | PEER_BIT(SEAL_TELEOP));
    assert_int_equal(peers_parse_roles("plant", &bits, err), 0);
    assert_int_equal(bits, PEER_BIT(SEAL_PLANT));
    assert_int_equal(peers_parse_roles("plant,operator", &bits, err), -1);
    assert_string_equal(err, "'operator' is not a role (plant, controller, teleop)");
    assert_int_equal(peers_parse_roles("contro", &bits, err), -1);
    assert_int_equal(peers_parse_roles("plant,", &bits, err), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(hear_each_other_in_two_rounds),
        cmocka_unit_test(another_rig_the_younger_goes),
        cmocka_unit_test(second_controller_the_younger_is_evicted),
        cmocka_unit_test(hostile_hellos_refused),
        cmocka_unit_test(nobody_heard_names_what_and_why),
        cmocka_unit_test(roles_parsed),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
