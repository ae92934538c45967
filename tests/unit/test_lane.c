/* lib/core/lane: LCM's wire format read without LCM, against LCM itself (liblcm publishes on a
 * real udpm socket, the lane reads it: a message in one datagram and one in three fragments,
 * byte for byte), and datagrams built by hand that it must refuse: every one counted, none
 * handed over. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <poll.h>
#include <string.h>
#include "core/lane.h"

static uint8_t got[LANE_MAX_MESSAGE];
static uint32_t got_size;
static int got_count;
static void on_message(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)user;
    assert_string_equal(channel, "RIG_STATE");
    memcpy(got, rbuf->data, rbuf->data_size);
    got_size = rbuf->data_size;
    got_count++;
}

static void put32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; i++) p[i] = (uint8_t)(v >> (24 - 8 * i));
}

/* A message in one datagram, built by hand: the header, the channel, the payload. */
static int one(uint8_t *d, const char *channel, const char *payload)
{
    put32(d, 0x4c433032u);
    put32(d + 4, 7);
    size_t c = strlen(channel) + 1, n = strlen(payload);
    memcpy(d + 8, channel, c);
    memcpy(d + 8 + c, payload, n);
    return (int)(8 + c + n);
}

/* Fragment NUMBER of FRAGMENTS of a SIZE-byte message, its bytes at OFFSET. */
static int frag(uint8_t *d, uint32_t seqno, uint32_t size, uint32_t offset, int number, int fragments,
                const char *channel, const uint8_t *bytes, int n)
{
    put32(d, 0x4c433033u);
    put32(d + 4, seqno);
    put32(d + 8, size);
    put32(d + 12, offset);
    d[16] = (uint8_t)(number >> 8), d[17] = (uint8_t)number, d[18] = (uint8_t)(fragments >> 8),
    d[19] = (uint8_t)fragments;
    int at = 20;
    if (channel) memcpy(d + at, channel, strlen(channel) + 1), at += (int)strlen(channel) + 1;
    memcpy(d + at, bytes, (size_t)n);
    return at + n;
}

static void parses_and_refuses_by_hand(void **state)
{
    (void)state;
    static lane_t l;
    memset(&l, 0, sizeof l);
    strcpy(l.channel, "RIG_STATE");
    l.next_fragment = -1;
    uint8_t d[256], bytes[100];
    const uint8_t *data;
    uint32_t size;
    assert_int_equal(lane_take(&l, d, one(d, "RIG_STATE", "hello"), &data, &size), 1);
    assert_int_equal(size, 5);
    assert_memory_equal(data, "hello", 5);
    assert_int_equal(lane_take(&l, d, one(d, "RIG_COMMAND", "x"), &data, &size), -1); /* not the lane's */
    assert_int_equal(lane_take(&l, d, one(d, "RIG_STATE_X", "x"), &data, &size), -1);
    int n = one(d, "RIG_STATE", "");
    assert_int_equal(lane_take(&l, d, n - 1, &data, &size), -1); /* the channel's NUL cut off */
    assert_int_equal(lane_take(&l, d, 7, &data, &size), -1);     /* shorter than a header */
    put32(d, 0x12345678u);
    assert_int_equal(lane_take(&l, d, 20, &data, &size), -1); /* another magic */
    for (int i = 0; i < 100; i++) bytes[i] = (uint8_t)(i * 7);
    /* three fragments of a 100-byte message, in order: whole */
    assert_int_equal(lane_take(&l, d, frag(d, 9, 100, 0, 0, 3, "RIG_STATE", bytes, 40), &data, &size), 0);
    assert_int_equal(lane_take(&l, d, frag(d, 9, 100, 40, 1, 3, NULL, bytes + 40, 40), &data, &size), 0);
    assert_int_equal(lane_take(&l, d, frag(d, 9, 100, 80, 2, 3, NULL, bytes + 80, 20), &data, &size), 1);
    assert_int_equal(size, 100);
    assert_memory_equal(data, bytes, 100);
    /* refused: out of order, another seqno, past the size, too big, without its first, short */
    assert_int_equal(lane_take(&l, d, frag(d, 10, 100, 0, 0, 3, "RIG_STATE", bytes, 40), &data, &size), 0);
    assert_int_equal(lane_take(&l, d, frag(d, 10, 100, 80, 2, 3, NULL, bytes + 80, 20), &data, &size), -1);
    assert_int_equal(lane_take(&l, d, frag(d, 10, 100, 40, 1, 3, NULL, bytes + 40, 40), &data, &size), -1);
    assert_int_equal(lane_take(&l, d, frag(d, 11, 100, 0, 0, 3, "RIG_STATE", bytes, 40), &data, &size), 0);
    assert_int_equal(lane_take(&l, d, frag(d, 12, 100, 40, 1, 3, NULL, bytes + 40, 40), &data, &size), -1);
    assert_int_equal(lane_take(&l, d, frag(d, 13, 60, 0, 0, 2, "RIG_STATE", bytes, 40), &data, &size), 0);
    assert_int_equal(lane_take(&l, d, frag(d, 13, 60, 40, 1, 2, NULL, bytes + 40, 40), &data, &size), -1);
    assert_int_equal(lane_take(&l, d, frag(d, 14, LANE_MAX_MESSAGE + 1, 0, 0, 2, "RIG_STATE", bytes, 40), &data, &size),
                     -1);
    assert_int_equal(lane_take(&l, d, frag(d, 15, 100, 40, 1, 3, NULL, bytes + 40, 40), &data, &size), -1);
    assert_int_equal(lane_take(&l, d, frag(d, 16, 100, 0, 0, 3, "RIG_COMMAND", bytes, 40), &data, &size), -1);
    assert_int_equal(lane_take(&l, d, 19, &data, &size), -1);
    /* a message whose fragments fall short of its size */
    assert_int_equal(lane_take(&l, d, frag(d, 17, 100, 0, 0, 2, "RIG_STATE", bytes, 40), &data, &size), 0);
    assert_int_equal(lane_take(&l, d, frag(d, 17, 100, 40, 1, 2, NULL, bytes + 40, 40), &data, &size), -1);
}

/* Waits for the lane's datagrams for up to a second (a real socket), handling each. */
static void handle_for(lane_t *l, int want)
{
    for (int i = 0; i < 100 && got_count < want; i++) {
        struct pollfd p = { l->fd, POLLIN, 0 };
        if (poll(&p, 1, 10) > 0)
            while (lane_handle(l) >= 0 && got_count < want) {
                struct pollfd q = { l->fd, POLLIN, 0 };
                if (poll(&q, 1, 0) <= 0) break;
            }
    }
}

static void reads_what_liblcm_sends(void **state)
{
    (void)state;
    const char *url = "udpm://239.255.76.67:7811?ttl=0";
    lcm_t *lcm = lcm_create(url);
    if (!lcm) skip(); /* no multicast route on this machine */
    static lane_t l;
    char err[ERR_LEN];
    assert_int_equal(lane_open(&l, url, "RIG_STATE", on_message, NULL, err), 0);
    static uint8_t small[300], big[3000];
    for (size_t i = 0; i < sizeof big; i++) big[i] = (uint8_t)(i * 31 + 5);
    memcpy(small, big + 100, sizeof small);
    assert_int_equal(lcm_publish(lcm, "RIG_COMMAND", small, sizeof small), 0); /* not the lane's */
    assert_int_equal(lcm_publish(lcm, "RIG_STATE", small, sizeof small), 0);
    handle_for(&l, 1);
    assert_int_equal(got_count, 1);
    assert_int_equal(got_size, sizeof small);
    assert_memory_equal(got, small, sizeof small);
    assert_int_equal(lcm_publish(lcm, "RIG_STATE", big, sizeof big), 0); /* past 1400 bytes: fragments */
    handle_for(&l, 2);
    assert_int_equal(got_count, 2);
    assert_int_equal(got_size, sizeof big);
    assert_memory_equal(got, big, sizeof big);
    assert_int_equal(l.received, 2);
    assert_int_equal(l.refused, 1); /* the command */
    lane_close(&l);
    lcm_destroy(lcm);
    assert_int_equal(lane_open(&l, "udpm://239.255.76.67:99999", "RIG_STATE", on_message, NULL, err), -1);
    assert_non_null(strstr(err, "udpm://239.255.76.67:99999"));
    assert_int_equal(lane_open(&l, "memq://", "RIG_STATE", on_message, NULL, err), -1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(parses_and_refuses_by_hand),
        cmocka_unit_test(reads_what_liblcm_sends),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
