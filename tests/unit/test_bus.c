/* lib/core/bus: the lanes' URLs (bus_lane_url) worked out by hand, with every URL it must refuse,
 * and a wait on several handles (bus_set_t) on memq://, where each handle is a queue of its own:
 * a message on any of them is handled, each handle once, another descriptor comes first. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <string.h>
#include <unistd.h>
#include "core/bus.h"

static void lane_urls(void **state)
{
    (void)state;
    char out[BUS_URL_LEN], err[ERR_LEN];
    assert_int_equal(bus_lane_url(out, "udpm://239.255.76.67:7667?ttl=0", BUS_LANE_STATE, err), 0);
    assert_string_equal(out, "udpm://239.255.76.67:7668?ttl=0");
    assert_int_equal(bus_lane_url(out, "udpm://239.255.76.67:7667?ttl=1&recv_buf_size=2097152", BUS_LANE_COMMAND, err),
                     0);
    assert_string_equal(out, "udpm://239.255.76.67:7669?ttl=1&recv_buf_size=2097152");
    assert_int_equal(bus_lane_url(out, "udpm://239.1.2.3:65533", BUS_LANE_COMMAND, err), 0);
    assert_string_equal(out, "udpm://239.1.2.3:65535");
}

static void lane_urls_refused(void **state)
{
    (void)state;
    static const struct {
        const char *url, *says;
    } bad[] = {
        { "memq://", "is not udpm://ADDR:PORT" },
        { "udpm://239.1.2.3", "is not udpm://ADDR:PORT" },
        { "udpm://239.1.2.3:", "is not udpm://ADDR:PORT" },
        { "udpm://239.1.2.3:76x7", "is not udpm://ADDR:PORT" },
        { "udpm://239.1.2.3:0", "is not udpm://ADDR:PORT" },
        { "udpm://239.1.2.3:65534", "port 65534 + lane 2 is past 65535" },
        { "tcpq://127.0.0.1:7700", "is not udpm://ADDR:PORT" },
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        char out[BUS_URL_LEN], err[ERR_LEN] = "";
        assert_int_equal(bus_lane_url(out, bad[i].url, BUS_LANE_COMMAND, err), -1);
        assert_non_null(strstr(err, bad[i].url)); /* the message names the URL */
        assert_non_null(strstr(err, bad[i].says));
    }
    char longurl[BUS_URL_LEN + 8], out[BUS_URL_LEN], err[ERR_LEN];
    memset(longurl, 'a', sizeof longurl);
    memcpy(longurl, "udpm://239.1.2.3:99?", 20);
    longurl[sizeof longurl - 1] = '\0';
    assert_int_equal(bus_lane_url(out, longurl, BUS_LANE_STATE, err), -1);
    assert_non_null(strstr(err, "too long"));
}

static int handled[2];
static void on_message(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)rbuf, (void)channel;
    handled[*(int *)user]++;
}

static void set_waits_on_every_handle(void **state)
{
    (void)state;
    char err[ERR_LEN];
    lcm_t *a = bus_open("memq://", err), *b = bus_open("memq://", err);
    assert_non_null(a);
    assert_non_null(b);
    int ia = 0, ib = 1;
    lcm_subscribe(a, "A", on_message, &ia);
    lcm_subscribe(b, "B", on_message, &ib);
    bus_set_t set = { 0 };
    bus_set_add(&set, a);
    bus_set_add(&set, a); /* without lanes a lane is the bus itself: once */
    bus_set_add(&set, NULL);
    bus_set_add(&set, b);
    assert_int_equal(set.num, 2);
    uint8_t byte = 1;
    assert_int_equal(bus_set_handle(&set, -1, 0), 0); /* nothing: timed out */
    assert_int_equal(lcm_publish(b, "B", &byte, 1), 0);
    assert_int_equal(bus_set_handle(&set, -1, 1000000), 1);
    assert_int_equal(handled[1], 1);
    assert_int_equal(lcm_publish(a, "A", &byte, 1), 0);
    assert_int_equal(lcm_publish(b, "B", &byte, 1), 0);
    assert_int_equal(bus_set_handle(&set, -1, 1000000), 1); /* both ready: both handled */
    assert_int_equal(handled[0], 1);
    assert_int_equal(handled[1], 2);
    int pipefd[2];
    assert_int_equal(pipe(pipefd), 0);
    assert_int_equal(write(pipefd[1], &byte, 1), 1);
    assert_int_equal(lcm_publish(a, "A", &byte, 1), 0);
    assert_int_equal(bus_set_handle(&set, pipefd[0], 1000000), 2); /* the other descriptor first, unread */
    assert_int_equal(handled[0], 1);
    assert_int_equal(bus_set_handle(&set, pipefd[0], 1000000), 2);
    assert_int_equal(read(pipefd[0], &byte, 1), 1);
    assert_int_equal(bus_set_handle(&set, pipefd[0], 1000000), 1); /* then the message */
    assert_int_equal(handled[0], 2);
    close(pipefd[0]);
    close(pipefd[1]);
    assert_int_equal(bus_set_handle(&set, pipefd[0], 1000000), -1); /* not a descriptor: an error, never a hang */
    lcm_destroy(a);
    lcm_destroy(b);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(lane_urls),
        cmocka_unit_test(lane_urls_refused),
        cmocka_unit_test(set_waits_on_every_handle),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
