/* CAN over UDP multicast (co_udpmc, co_socket's udpmc:// transport): the datagram byte by byte
 * against msgpack's specification (the bytes written out here by hand from its type table:
 * fixmap 0x8N, fixstr 0xA0+len, nil 0xC0, false/true 0xC2/0xC3, uint8 0xCC, uint16 0xCD,
 * uint32 0xCE, float64 0xCB, bin8 0xC4), the other spellings a msgpack writer may choose, every
 * refusal of a hostile datagram, and two sockets on one group (each hears the other, not itself). */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <sys/socket.h>
#include <linux/can/error.h>
#include "canopen/co_socket.h"
#include "canopen/co_udpmc.h"
#include "testing.h"

/* The keys of python-can's pack_message, in its order, as fixstr: 0xA0 + length, then the text.
 * (Strings are split after each \x escape: the next letter would be read as a hex digit.) */
#define TIMESTAMP \
    "\xa9" \
    "timestamp"
#define ARB_ID \
    "\xae" \
    "arbitration_id"
#define EXTENDED \
    "\xae" \
    "is_extended_id"
#define REMOTE \
    "\xaf" \
    "is_remote_frame"
#define ERROR \
    "\xae" \
    "is_error_frame"
#define CHANNEL \
    "\xa7" \
    "channel"
#define DLC \
    "\xa3" \
    "dlc"
#define DATA \
    "\xa4" \
    "data"
#define FD \
    "\xa5" \
    "is_fd"
#define BRS \
    "\xae" \
    "bitrate_switch"
#define ESI \
    "\xb5" \
    "error_state_indicator"
#define FALSE "\xc2"
#define TRUE "\xc3"
#define TAIL FD FALSE BRS FALSE ESI FALSE

static void encoded_is(const struct can_frame *f, double t, const char *want, size_t want_len)
{
    uint8_t buf[CO_UDPMC_MAX_DATAGRAM];
    size_t n = co_udpmc_encode(f, t, buf, sizeof buf);
    assert_int_equal(n, want_len);
    for (size_t i = 0; i < n; i++)
        if (buf[i] != (uint8_t)want[i]) fail_msg("byte %zu: 0x%02X, want 0x%02X", i, buf[i], (uint8_t)want[i]);
    struct can_frame back;
    assert_null(co_udpmc_decode(buf, n, &back));
    assert_int_equal(back.can_id, f->can_id);
    assert_int_equal(back.len, f->len);
    if (!(f->can_id & CAN_RTR_FLAG)) assert_memory_equal(back.data, f->data, f->len);
}

#define ENCODED_IS(f, t, lit) encoded_is(f, t, lit, sizeof lit - 1)

static void encoding_byte_by_byte(void **unused)
{
    /* SYNC (0x080: above 127, so uint8), no data, at 1.5 s (float64 0x3FF8000000000000) */
    struct can_frame sync = { .can_id = 0x080 };
    ENCODED_IS(&sync, 1.5,
               "\x8b" TIMESTAMP "\xcb\x3f\xf8\0\0\0\0\0\0" ARB_ID
               "\xcc\x80" EXTENDED FALSE REMOTE FALSE ERROR FALSE CHANNEL "\xc0" DLC "\x00" DATA "\xc4\x00" TAIL);
    /* an SDO request to node 1 (0x601: uint16), 8 bytes, at 0 s */
    struct can_frame sdo = { .can_id = 0x601, .len = 8, .data = { 0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0 } };
    ENCODED_IS(&sdo, 0.0,
               "\x8b" TIMESTAMP "\xcb\0\0\0\0\0\0\0\0" ARB_ID
               "\xcd\x06\x01" EXTENDED FALSE REMOTE FALSE ERROR FALSE CHANNEL "\xc0" DLC "\x08" DATA
               "\xc4\x08\x40\x08\x10\x00\0\0\0\0" TAIL);
    /* a heartbeat of node 5 (0x705), 1 byte: 0x7F, pre-operational */
    struct can_frame hb = { .can_id = 0x705, .len = 1, .data = { 0x7F } };
    ENCODED_IS(&hb, 0.0,
               "\x8b" TIMESTAMP "\xcb\0\0\0\0\0\0\0\0" ARB_ID
               "\xcd\x07\x05" EXTENDED FALSE REMOTE FALSE ERROR FALSE CHANNEL "\xc0" DLC "\x01" DATA
               "\xc4\x01\x7f" TAIL);
    /* a 29-bit identifier (uint32), a remote frame with dlc 2 and no data, a small id (fixint) */
    struct can_frame ext = { .can_id = 0x12345678 | CAN_EFF_FLAG, .len = 2, .data = { 1, 2 } };
    ENCODED_IS(&ext, 0.0,
               "\x8b" TIMESTAMP "\xcb\0\0\0\0\0\0\0\0" ARB_ID
               "\xce\x12\x34\x56\x78" EXTENDED TRUE REMOTE FALSE ERROR FALSE CHANNEL "\xc0" DLC "\x02" DATA
               "\xc4\x02\x01\x02" TAIL);
    struct can_frame rtr = { .can_id = 0x05 | CAN_RTR_FLAG, .len = 2 };
    ENCODED_IS(&rtr, 0.0,
               "\x8b" TIMESTAMP "\xcb\0\0\0\0\0\0\0\0" ARB_ID "\x05" EXTENDED FALSE REMOTE TRUE ERROR FALSE CHANNEL
               "\xc0" DLC "\x02" DATA "\xc4\x00" TAIL);
    /* a bus-off error frame, as python-can's socketcan reads one: arbitration_id = the class bits */
    struct can_frame off = { .can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF, .len = CAN_ERR_DLC };
    ENCODED_IS(&off, 0.0,
               "\x8b" TIMESTAMP "\xcb\0\0\0\0\0\0\0\0" ARB_ID "\x40" EXTENDED FALSE REMOTE FALSE ERROR TRUE CHANNEL
               "\xc0" DLC "\x08" DATA "\xc4\x08\0\0\0\0\0\0\0\0" TAIL);
    /* no classical frame: nothing */
    struct can_frame long_frame = { .can_id = 1, .len = 9 };
    uint8_t buf[CO_UDPMC_MAX_DATAGRAM];
    assert_int_equal(co_udpmc_encode(&long_frame, 0, buf, sizeof buf), 0);
    assert_int_equal(co_udpmc_encode(&sdo, 0, buf, 40), 0); /* does not fit */
}

static const char *decoded(const char *lit, size_t len, struct can_frame *f)
{
    return co_udpmc_decode((const uint8_t *)lit, len, f);
}
#define DECODED(lit, f) decoded(lit, sizeof lit - 1, f)

static void other_spellings(void **unused)
{
    struct can_frame f;
    /* the fewest keys: can.Message's defaults fill the rest (is_extended_id true, dlc = data's length) */
    assert_null(DECODED("\x82" ARB_ID "\x7f" DATA "\xc4\x01\x2a", &f));
    assert_int_equal(f.can_id, 0x7F | CAN_EFF_FLAG);
    assert_int_equal(f.len, 1);
    assert_int_equal(f.data[0], 0x2A);
    /* keys in another order, a map16 header, an int64 id, an integer timestamp, a float32 one,
     * a str8 key, a channel string, data as bin16 */
    assert_null(DECODED("\xde\x00\x05" DATA "\xc5\x00\x02\x0a\x0b"
                        "\xd9\x0e"
                        "is_extended_id" FALSE "\xae"
                        "arbitration_id"
                        "\xd3\0\0\0\0\0\0\x01\x81" TIMESTAMP "\x05" CHANNEL "\xa4"
                        "vcan",
                        &f));
    assert_int_equal(f.can_id, 0x181);
    assert_int_equal(f.len, 2);
    assert_int_equal(f.data[1], 0x0B);
    assert_null(DECODED("\x83" ARB_ID "\x01" EXTENDED FALSE TIMESTAMP "\xca\x3f\x80\0\0", &f));
    assert_int_equal(f.can_id, 1);
    assert_int_equal(f.len, 0);
    /* data nil (can.Message(data=None)): no data */
    assert_null(DECODED("\x83" ARB_ID "\x01" EXTENDED FALSE DATA "\xc0", &f));
    assert_int_equal(f.len, 0);
}

static void hostile_datagrams_refused(void **unused)
{
    static const struct {
        const char *bytes;
        size_t len;
        const char *why;
    } bad[] = {
#define BAD(lit, why) { lit, sizeof lit - 1, why }
        BAD("", "empty"),
        BAD("\x91\x01", "not a msgpack map"),       /* an array */
        BAD("\x81" ARB_ID, "truncated"),            /* the value is missing */
        BAD("\x81" ARB_ID "\xcd\x06", "truncated"), /* half a uint16 */
        BAD("\x81\xaf"
            "arbitration_i",
            "truncated"), /* the key runs past the end */
        BAD("\x81"
            "\xa3"
            "foo"
            "\x01",
            "unknown key (not an argument of can.Message)"),
        BAD("\x81\x01\x01", "a key that is not a string"),
        BAD("\x82" ARB_ID "\x01" ARB_ID "\x02", "a key given twice"),
        BAD("\x81" ARB_ID "\xa1"
            "x",
            "a value of the wrong type for its key"),
        BAD("\x81" EXTENDED "\x01", "a value of the wrong type for its key"),
        BAD("\x81" DATA "\x91\x01", "a msgpack type a can.Message does not hold (array, map, ext)"),
        BAD("\x81" ARB_ID "\x01"
            "\x00",
            "bytes after the map"),
        BAD("\x82" ARB_ID "\x01" FD TRUE, "CAN FD (classical CAN only)"),
        BAD("\x82" ARB_ID "\x01" BRS TRUE, "CAN FD (classical CAN only)"),
        BAD("\x83" ARB_ID "\x01" REMOTE TRUE ERROR TRUE, "a remote frame and an error frame at once"),
        BAD("\x82" ARB_ID "\x01" TIMESTAMP "\xcb\x7f\xf0\0\0\0\0\0\0", "a timestamp that is not finite"),
        BAD("\x81" ARB_ID "\xff", "a negative arbitration_id"),
        BAD("\x82" ARB_ID "\xcd\x08\x00" EXTENDED FALSE, "an arbitration_id beyond its 11 or 29 bits"),
        BAD("\x81" ARB_ID "\xce\x20\0\0\0", "an arbitration_id beyond its 11 or 29 bits"),
        BAD("\x82" ARB_ID "\x01" DATA "\xc4\x09\0\0\0\0\0\0\0\0\0", "more than 8 data bytes"),
        BAD("\x82" ARB_ID "\x01" DLC "\x09", "a dlc above 8"),
        BAD("\x82" ARB_ID "\x01" DLC "\xff", "a negative dlc"),
        BAD("\x83" ARB_ID "\x01" DLC "\x02" DATA "\xc4\x01\x00", "dlc differs from the data's length"),
        BAD("\x83" ARB_ID "\x01" REMOTE TRUE DATA "\xc4\x01\x00", "dlc differs from the data's length"),
        BAD("\x8f", "truncated"), /* 15 keys announced, none there */
        BAD("\xde\x00\x11", "more keys than a can.Message has"),
        BAD("\x81" DATA "\xc6\xff\xff\xff\xff", "truncated"), /* a bin32 of 4 GB */
#undef BAD
    };
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
        struct can_frame f = { .can_id = 0x123, .len = 3 };
        const char *why = co_udpmc_decode((const uint8_t *)bad[i].bytes, bad[i].len, &f);
        if (!why || strcmp(why, bad[i].why))
            fail_msg("case %zu: '%s', want '%s'", i, why ? why : "(taken)", bad[i].why);
        assert_int_equal(f.can_id, 0x123); /* nothing reaches the frame */
    }
    uint8_t big[CO_UDPMC_MAX_DATAGRAM + 1] = { 0x80 };
    struct can_frame f;
    assert_string_equal(co_udpmc_decode(big, sizeof big, &f), "longer than any frame's datagram");
}

/* Random frames survive the round trip; mutations of their datagrams (bytes flipped, cut,
 * lengthened) either are refused or give a frame CAN can carry: never a crash, never a frame
 * out of range. */
static void fuzzed_datagrams(void **unused)
{
    uint8_t buf[CO_UDPMC_MAX_DATAGRAM + 8];
    unsigned refused = 0, taken = 0;
    for (int i = 0; i < 200000; i++) {
        struct can_frame f = { .len = (uint8_t)uniform(0, 9) }, back;
        unsigned kind = (unsigned)uniform(0, 4);
        f.can_id = kind == 0   ? (canid_t)uniform(0, 0x800)
                   : kind == 1 ? (canid_t)uniform(0, 0x20000000) | CAN_EFF_FLAG
                   : kind == 2 ? (canid_t)uniform(0, 0x800) | CAN_RTR_FLAG
                               : (canid_t)uniform(0, 0x800) | CAN_ERR_FLAG;
        for (int b = 0; b < 8; b++) f.data[b] = b < f.len && kind != 2 ? (uint8_t)uniform(0, 256) : 0;
        size_t n = co_udpmc_encode(&f, uniform(0, 2e9), buf, sizeof buf);
        assert_true(n > 0);
        assert_null(co_udpmc_decode(buf, n, &back));
        assert_int_equal(back.can_id, f.can_id);
        assert_int_equal(back.len, f.len);
        assert_memory_equal(back.data, f.data, kind == 2 ? 0 : f.len);
        for (int m = (int)uniform(1, 4); m > 0; m--) {
            double what = uniform(0, 1);
            if (what < 0.6) buf[(size_t)uniform(0, (double)n)] = (uint8_t)uniform(0, 256);
            else if (what < 0.8) n = (size_t)uniform(0, (double)n);
            else if (n < sizeof buf) buf[n++] = (uint8_t)uniform(0, 256);
        }
        if (co_udpmc_decode(buf, n, &back)) {
            refused++;
            continue;
        }
        taken++;
        assert_true(back.len <= CAN_MAX_DLEN);
        canid_t id = back.can_id & ~(CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG);
        assert_true(id <= (back.can_id & CAN_EFF_FLAG ? CAN_EFF_MASK : CAN_SFF_MASK));
        assert_false((back.can_id & CAN_RTR_FLAG) && (back.can_id & CAN_ERR_FLAG));
    }
    print_message("fuzz: 200000 round trips; of their mutations %u refused, %u taken (in range)\n", refused, taken);
    assert_true(refused > 100000); /* most mutations break the datagram: the checks are reached */
}

static void url_errors_are_named(void **unused)
{
    co_socket_t s;
    char err[ERR_LEN];
    static const char *const bad[][2] = {
        { "udpmc://239.74.163.2:0", "port '0' is not 1..65535" },
        { "udpmc://239.74.163.2:70000", "port '70000' is not 1..65535" },
        { "udpmc://239.74.163.2:12x", "port '12x' is not 1..65535" },
        { "udpmc://10.0.0.1:43113", "10.0.0.1 is not a multicast group (224.0.0.0/4)" },
        { "udpmc://ff15::1", "IPv6 groups are not supported" },
        { "udpmc://[ff15::1]:43113", "IPv6 groups are not supported" },
        { "udpmc://nohost:43113", "'nohost' is not an IPv4 address" },
        { "udpmc://239.74.163.2:43113?ttl=", "'?ttl=' is not an option" },
        { "udpmc://239.74.163.2:43113?ttl=1&&&&&&&&&&&&&&&&&&&&&&&&&&&&&&&&", "longer than 63 characters" },
        { "udpmc://239.74.163.2?hops=1", "'?hops=1' is not an option (the one option is ?ttl=0..255)" },
        { "udpmc://239.74.163.2?ttl=300", "'?ttl=300' is not an option" },
    };
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
        assert_int_equal(co_socket_open(&s, bad[i][0], err), -1);
        if (!strstr(err, bad[i][0]) || !strstr(err, bad[i][1])) fail_msg("%s: '%s'", bad[i][0], err);
        assert_int_equal(s.fd, -1);
    }
}

/* Two members of one group on this host: each frame reaches the other member, not its sender;
 * a datagram that is no frame (sent by a third, raw UDP socket) is counted and skipped. */
static void two_members_hear_each_other(void **unused)
{
    const char *off = getenv("HILRIG_TEST_PORT_OFFSET");
    unsigned port = 7899 + (off ? (unsigned)atoi(off) : 0);
    char url[64], err[ERR_LEN];
    snprintf(url, sizeof url, "udpmc://239.74.163.2:%u?ttl=0", port);
    co_socket_t a, b;
    if (co_socket_open(&a, url, err) || co_socket_open(&b, url, err)) fail_msg("%s", err);
    struct can_frame out = { .can_id = 0x181, .len = 3, .data = { 1, 2, 3 } }, in;
    for (int i = 0; i < 20; i++) {
        out.data[0] = (uint8_t)i;
        assert_int_equal(co_socket_write(i % 2 ? &b : &a, &out), 1);
    }
    /* a foreign datagram: valid msgpack, not a frame */
    int raw = socket(AF_INET, SOCK_DGRAM, 0);
    struct sockaddr_in g = { .sin_family = AF_INET, .sin_port = htons((uint16_t)port) };
    inet_pton(AF_INET, "239.74.163.2", &g.sin_addr);
    int zero = 0;
    setsockopt(raw, IPPROTO_IP, IP_MULTICAST_TTL, &zero, sizeof zero);
    assert_int_equal(sendto(raw,
                            "\x81\xa3"
                            "foo\x01",
                            6, 0, (struct sockaddr *)&g, sizeof g),
                     6);
    close(raw);
    /* read until all has come (softirq delivers it; a loaded host may take its time), 10 s at most */
    int got_a = 0, got_b = 0;
    for (int waits = 0; (got_a < 10 || got_b < 10 || a.refused + b.refused < 2) && waits < 1000; waits++) {
        struct pollfd fds[2] = { { .fd = a.fd, .events = POLLIN }, { .fd = b.fd, .events = POLLIN } };
        poll(fds, 2, 10);
        while (co_socket_read(&a, &in) == 1) {
            assert_int_equal(in.data[0] % 2, 1); /* only b's */
            got_a++;
        }
        while (co_socket_read(&b, &in) == 1) {
            assert_int_equal(in.data[0] % 2, 0);
            assert_memory_equal(in.data + 1, out.data + 1, 2);
            got_b++;
        }
    }
    assert_int_equal(got_a, 10);
    assert_int_equal(got_b, 10);
    assert_int_equal(a.own, 10);
    assert_int_equal(b.own, 10);
    assert_int_equal(a.refused, 1);
    assert_int_equal(b.refused, 1);
    assert_string_equal(a.refused_why, "unknown key (not an argument of can.Message)");
    assert_int_equal(a.rx_frames, 10);
    assert_int_equal(a.tx_frames, 10);
    co_socket_close(&a);
    co_socket_close(&b);
    assert_int_equal(a.fd, -1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(encoding_byte_by_byte),     cmocka_unit_test(other_spellings),
        cmocka_unit_test(hostile_datagrams_refused), cmocka_unit_test(fuzzed_datagrams),
        cmocka_unit_test(url_errors_are_named),      cmocka_unit_test(two_members_hear_each_other),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
